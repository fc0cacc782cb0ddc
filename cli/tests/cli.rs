//! The `dlst` command-line tool, run as a process: CSV and metrics of `run`,
//! the rows of `cases`, the numbers of `design`, and the errors and exit codes of bad options.

mod common;

use dlst::case::run_case;
use dlst::params::{Layout, Params};
use dlst::plant::OUTPUTS;
use dlst::signal::{Reference, SignalParams};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

include!("../../tests/common/user_text.rs");

fn dlst(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dlst"))
        .args(args)
        // The named records come from the folder the tests use.
        .env("DLST_MOTIONS", common::motions_folder())
        .output()
        .expect("the dlst binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dlst-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `name value …` lines of the printed metrics/design, as `(name, value)`.
fn values(text: &str) -> Vec<(String, f64)> {
    text.lines()
        .filter_map(|l| {
            let mut it = l.split_whitespace();
            let name = it.next()?;
            let value = it.next()?.parse::<f64>().ok()?;
            Some((name.to_string(), value))
        })
        .collect()
}

fn value(text: &str, name: &str) -> f64 {
    values(text).into_iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no line for {name} in:\n{text}")).1
}

/// Parses a CSV without quoted fields: header and rows.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (header, lines.map(|l| l.split(',').map(String::from).collect()).collect())
}

/// Rows of the metrics CSV as maps (the message column may hold quoted commas; it is last).
fn read_metrics(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    assert_eq!(header.last().map(String::as_str), Some("message"));
    lines
        .map(|l| {
            let n = header.len() - 1;
            let fields: Vec<&str> = l.splitn(n + 1, ',').collect();
            assert_eq!(fields.len(), n + 1, "row {l}");
            header.iter().cloned().zip(fields.into_iter().map(String::from)).collect()
        })
        .collect()
}

fn assert_rel(got: f64, want: f64, tol: f64, what: &str) {
    assert!(((got - want) / want).abs() <= tol, "{what}: got {got}, want {want}");
}

#[test]
fn run_builtin_writes_every_output_and_prints_the_metrics() {
    let dir = scratch("run-builtin");
    let out = dir.join("run.csv");
    let o = dlst(&["run", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);

    // The same case through the library.
    let record = dlst::synthetic::default_record();
    let lib = run_case(&Params::default(), &SignalParams::default(), &record).unwrap();
    let n = lib.samples.len();
    assert_eq!(n, Reference::from_record(&record, &SignalParams::default()).unwrap().a.len());

    let (header, rows) = read_csv(&out);
    let want: Vec<String> =
        std::iter::once("time".to_string()).chain(OUTPUTS.iter().map(|o| o.name().to_string())).collect();
    assert_eq!(header, want);
    assert_eq!(rows.len(), n, "one row per reference sample");
    let dt = lib.reference.dt;
    for (k, row) in rows.iter().enumerate().step_by(97) {
        let t: f64 = row[0].parse().unwrap();
        assert!((t - k as f64 * dt).abs() <= 1e-12 * (1.0 + t));
        for (j, cell) in row[1..].iter().enumerate() {
            let v: f64 = cell.parse().unwrap();
            // Shortest round-trip text: the very numbers of the library.
            assert_eq!(v, lib.samples[k][j], "row {k}, {}", header[j + 1]);
        }
    }

    let m = &lib.metrics;
    assert_rel(value(&text, "E_table"), 100.0 * m.e_table, 1e-4, "E_table");
    assert_rel(value(&text, "E_lower"), 100.0 * m.e_lower.unwrap(), 1e-4, "E_lower");
    assert_rel(value(&text, "NRMSE_table"), 100.0 * m.nrmse_table, 1e-4, "NRMSE_table");
    assert_rel(value(&text, "NRMSE_lower"), 100.0 * m.nrmse_lower.unwrap(), 1e-4, "NRMSE_lower");
    assert_rel(value(&text, "peak_error_table"), m.peak_error_table, 1e-4, "peak error");
    assert_rel(value(&text, "max_u1"), 1e3 * m.max_u_lower, 1e-4, "max_u1");
    assert_rel(value(&text, "max_rel"), 1e3 * m.max_relative.unwrap(), 1e-4, "max_rel");
    let up = m.upper.as_ref().unwrap();
    assert_rel(value(&text, "upper.stroke"), 1e3 * up.stroke, 1e-4, "upper stroke");
    assert_rel(value(&text, "upper.force"), 1e-3 * up.force, 1e-4, "upper force");
    assert_rel(value(&text, "upper.flow"), 1e3 * up.flow, 1e-4, "upper flow");
    assert_rel(value(&text, "upper.spool"), 100.0 * up.spool, 1e-4, "upper spool (% of full opening)");
    assert_rel(value(&text, "lower.force"), 1e-3 * m.lower.force, 1e-4, "lower force");
    // Capacities: A·(Ps − Pr) = 0.02·21e6 N = 420 kN, stroke 250 mm, Kq 18.2 L/s.
    assert!(text.lines().any(|l| l.contains("lower.force") && l.contains("420.00")), "{text}");
    assert!(text.lines().any(|l| l.contains("lower.stroke") && l.contains("250.00")), "{text}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn run_short_two_column_csv_record_ehst_with_metrics_row() {
    let dir = scratch("run-csv");
    // 300 samples at 0.01 s: a decaying 2 Hz + 20 Hz burst (time s, acceleration m/s²).
    let record = dir.join("burst.csv");
    let mut text = String::from("time,acc\n");
    for k in 0..300 {
        let t = k as f64 * 0.01;
        let a = (-(t - 1.5).powi(2)).exp()
            * ((2.0 * std::f64::consts::PI * 2.0 * t).sin() + 0.3 * (2.0 * std::f64::consts::PI * 20.0 * t).sin());
        text.push_str(&format!("{t},{a}\n"));
    }
    std::fs::write(&record, text).unwrap();
    let out = dir.join("run.csv");
    let row = dir.join("row.csv");
    let o = dlst(&[
        "run",
        "--record",
        s(&record),
        "--layout",
        "ehst",
        "--set",
        "signal.compression=2",
        "--out",
        s(&out),
        "--metrics-csv",
        s(&row),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_csv(&out);
    assert_eq!(header.len(), 1 + OUTPUTS.len());
    assert_eq!(rows.len(), 300);
    let t_last: f64 = rows[299][0].parse().unwrap();
    assert!((t_last - 299.0 * 0.005).abs() < 1e-12, "dt = 0.01 s / c = 2");
    // EHST: upper outputs are zero and table.* equals lower.*.
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for r in &rows {
        assert_eq!(r[col("upper.u")], "0");
        assert_eq!(r[col("table.a")], r[col("lower.a")]);
    }
    let e = value(&stdout(&o), "E_table");
    assert!(e > 0.0 && e < 100.0, "E_table {e} %");
    assert!(!stdout(&o).contains("E_lower"), "no lower table in the EHST");

    let metrics = read_metrics(&row);
    assert_eq!(metrics.len(), 1);
    let m = &metrics[0];
    assert_eq!(m["status"], "ok");
    assert_eq!(m["variant"], "ehst");
    assert_eq!(m["samples"], "300");
    assert_eq!(m["E_lower"], "");
    let e_row: f64 = m["E_table"].parse().unwrap();
    assert_rel(100.0 * e_row, e, 1e-4, "the row and the print agree");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn csv_to_stdout_sends_the_metrics_to_stderr() {
    let o = dlst(&["run", "--set", "signal.compression=20", "--out", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("time,table.u,"), "{}", &out[..80.min(out.len())]);
    assert!(stderr(&o).contains("E_table"));
}

#[test]
fn cases_restricted_writes_one_row_per_case_record_variant() {
    let dir = scratch("cases-restricted");
    let out = dir.join("cases.csv");
    let o = dlst(&[
        "cases",
        "--records",
        "builtin",
        "--cases",
        "3,10-11,5",
        "--variants",
        "s1,s2,ehst",
        "--out",
        s(&out),
        "--jobs",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_metrics(&out);
    assert_eq!(rows.len(), 4 * 3, "{}", stdout(&o));
    let header = std::fs::read_to_string(&out).unwrap().lines().next().unwrap().to_string();
    for column in [
        "case",
        "record",
        "variant",
        "status",
        "E_table",
        "E_lower",
        "max_u1",
        "max_rel",
        "upper_stroke",
        "max_real_part",
        "message",
    ] {
        assert!(header.split(',').any(|h| h == column), "column {column} in {header}");
    }
    // Order: case, record, variant as given.
    let key: Vec<(String, String)> = rows.iter().map(|r| (r["case"].clone(), r["variant"].clone())).collect();
    assert_eq!(key[0], ("3".into(), "s1".into()));
    assert_eq!(key[2], ("3".into(), "ehst".into()));
    assert_eq!(key[3].0, "10");
    assert_eq!(key[9].0, "5");
    for r in &rows {
        let (case, variant) = (r["case"].as_str(), r["variant"].as_str());
        let c: f64 = r["compression"].parse().unwrap();
        let m2: f64 = r["m2"].parse().unwrap();
        match case {
            "3" => assert!(c == 5.0 && m2 == 10_000.0),
            "10" => assert_eq!(c, 1.0),
            "11" => assert_eq!(c, 2.5),
            "5" => assert_eq!(m2, 40_000.0),
            other => panic!("case {other}"),
        }
        // Case 5 with strategy 2 is unstable (docs/MODEL.md §3): a row, with the eigenvalue.
        if case == "5" && variant == "s2" {
            assert_eq!(r["status"], "unstable");
            assert!(r["max_real_part"].parse::<f64>().unwrap() > 0.0);
            assert!(r["message"].contains("unstable"));
            assert_eq!(r["E_table"], "");
        } else {
            // A demand above its capacity column is flagged, with its metrics; the built-in record
            // uncompressed (case 10) asks for more stroke than the tables have.
            let num = |k: &str| r[k].parse::<f64>().ok();
            let over = ["lower", "upper"].iter().any(|side| {
                ["stroke", "force", "flow"].iter().any(|q| {
                    match (num(&format!("{side}_{q}")), num(&format!("{side}_{q}_cap"))) {
                        (Some(d), Some(c)) => d > c,
                        _ => false,
                    }
                }) || num(&format!("{side}_spool")).is_some_and(|x| x > 1.0)
            });
            let want = if over { "over-capacity" } else { "ok" };
            assert_eq!(r["status"], want, "case {case} {variant}: {}", r["message"]);
            assert_eq!(r["message"].contains("exceeds"), over, "{}", r["message"]);
            assert!(over || case != "10", "case 10 {variant} within capacity");
            assert!(!r["E_table"].is_empty());
            assert!(r["max_real_part"].parse::<f64>().unwrap() < 0.0);
        }
        let layout = if variant == "ehst" { "1" } else { "2" };
        assert_eq!(r["layout"], layout);
    }
    assert!(stdout(&o).contains("1 unstable"), "{}", stdout(&o));
    let _ = std::fs::remove_dir_all(dir);
}

/// `--hydraulics linear,nonlinear` runs every case with both models (a `hydraulics` column);
/// without compression the nonlinear table stops at its stroke where the linear one overruns
/// it, and `dlst run` says which limits were reached.
#[test]
fn cases_run_both_hydraulics_models_and_run_prints_the_limits() {
    let dir = scratch("cases-hydraulics");
    let out = dir.join("cases.csv");
    let o = dlst(&[
        "cases",
        "--records",
        "builtin",
        "--cases",
        "3,10",
        "--variants",
        "ehst",
        "--hydraulics",
        "linear,nonlinear",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_metrics(&out);
    let key: Vec<(&str, &str)> = rows.iter().map(|r| (r["case"].as_str(), r["hydraulics"].as_str())).collect();
    assert_eq!(key, [("3", "linear"), ("3", "nonlinear"), ("10", "linear"), ("10", "nonlinear")]);
    // Case 10 (compression 1) asks for more stroke than the lower actuator has.
    let status: Vec<&str> = rows.iter().map(|r| r["status"].as_str()).collect();
    assert_eq!(status, ["ok", "ok", "over-capacity", "over-capacity"], "{}", stdout(&o));
    assert!(rows[2]["message"].contains("the linear model runs on"), "{}", rows[2]["message"]);
    assert!(rows[3]["message"].contains("the nonlinear table saturates there"), "{}", rows[3]["message"]);
    let stroke = |i: usize| rows[i]["max_u1"].parse::<f64>().unwrap();
    let cap: f64 = rows[2]["lower_stroke_cap"].parse().unwrap();
    assert!(stroke(2) > cap + 0.01, "linear demand {} beyond the stroke", stroke(2));
    assert!(stroke(3) < cap + 0.005, "nonlinear {} stops at the stroke", stroke(3));

    let o = dlst(&[
        "run",
        "--record",
        "builtin",
        "--layout",
        "ehst",
        "--set",
        "hydraulics=nonlinear",
        "--set",
        "signal.compression=1",
        "--out",
        s(&dir.join("run.csv")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("limits (nonlinear servo-hydraulics)"), "{text}");
    assert!(text.contains("REACHED lower (EHST) actuator stroke") && text.contains("end cushion"), "{text}");
    // In engineering units, the spool as its share of the full opening (not "2.6 1 of 1 1").
    assert!(text.contains(" mm of 250.0 mm (") && text.contains(" kN of "), "{text}");
    assert!(text.contains("(saturation): peak ") && text.contains(" % of full opening"), "{text}");
    assert!(!text.contains(" m3/s of ") && !text.contains(" 1 of "), "{text}");
    expect_error(&["cases", "--hydraulics", "quadratic"], 2, &["\"quadratic\"", "2 (nonlinear)"]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn cases_full_run_on_the_four_records() {
    if common::motion("RSN15_KERN_TAF021.AT2").is_none()
        || common::motion("RSN753_LOMAP_CLS000-hor1.AT2").is_none()
        || common::motion("RSN6_IMPVALL.I_I-ELC180.AT2").is_none()
        || common::motion("RSN1106_KOBE_KJM000.AT2").is_none()
    {
        return;
    }
    let dir = scratch("cases-full");
    let out = dir.join("cases.csv");
    let started = std::time::Instant::now();
    let o = dlst(&["cases", "--out", s(&out)]);
    println!("dlst cases (full, 176 runs) took {:.2} s in this build", started.elapsed().as_secs_f64());
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = read_metrics(&out);
    assert_eq!(rows.len(), 11 * 4 * 4);
    let unstable: Vec<_> = rows.iter().filter(|r| r["status"] == "unstable").collect();
    // Exactly strategy 2 at m2/m1 = 4 (case 5), on every record.
    assert_eq!(unstable.len(), 4, "{}", stdout(&o));
    assert!(unstable.iter().all(|r| r["case"] == "5" && r["variant"] == "s2"));
    assert!(rows.iter().all(|r| ["ok", "over-capacity", "unstable"].contains(&r["status"].as_str())));
    // The Taft row of case 3, strategy 1, is the docs/MODEL.md §8 figure.
    let taft = rows.iter().find(|r| r["case"] == "3" && r["record"] == "taft" && r["variant"] == "s1").unwrap();
    let e: f64 = taft["E_table"].parse().unwrap();
    assert!((e * 100.0 - 1.21).abs() < 0.3, "E upper {e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn design_prints_the_model_md_section_7_numbers() {
    let o = dlst(&["design"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = stdout(&o);
    for (name, want) in common::MODEL_MD_DESIGN {
        assert_rel(value(&t, name), want, 1e-3, name);
    }
    for name in ["lower.zeta_h", "lower.Kaff", "lower.Kvff", "lower.Kdff", "upper.Kdff", "isolation.T"] {
        assert!(value(&t, name).is_finite(), "{name}");
    }
    // Kdff = Kdfb (unit static gain); the bandwidth is beyond ωa and positive.
    assert_eq!(value(&t, "lower.Kdff"), value(&t, "lower.Kdfb"));
    for side in ["lower", "upper"] {
        let bw = value(&t, &format!("{side}.bandwidth"));
        assert!(bw > 50.0 && bw < 5000.0, "{side} bandwidth {bw}");
        assert!(t.contains(&format!("{side}.poles")));
    }
    assert!(value(&t, "closedLoop.maxRealPart") < 0.0);
    assert!(t.lines().any(|l| l.trim_start().starts_with("closedLoop.stable") && l.contains("true")), "{t}");

    let o = dlst(&["design", "--layout", "ehst"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = stdout(&o);
    assert_rel(value(&t, "lower.omega_h"), 68.3, 1e-3, "EHST ωh");
    assert_rel(value(&t, "lower.omega_b"), 432.9, 1e-3, "EHST ωb");
    assert_rel(value(&t, "lower.omega_c"), 406.1, 1e-3, "EHST ωc");
    assert!(!t.contains("upper.omega_h"), "the EHST has one loop");
    let ehst = dlst::design::design(&Params { layout: Layout::Ehst, ..Params::default() }).unwrap().lower;
    assert_rel(value(&t, "lower.Kafb"), ehst.gains.Kafb, 1e-5, "EHST Kafb");

    // Strategy 2 at m2/m1 = 4: the design exists, the coupled loop is unstable (docs/MODEL.md §3).
    let o = dlst(&["design", "--strategy", "2", "--set", "m2=40000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = stdout(&o);
    assert!(value(&t, "closedLoop.maxRealPart") > 0.0);
    assert!(t.contains("UNSTABLE"));
}

/// Runs `args`, expects exit code `code` and an error message containing every `needle`.
fn expect_error(args: &[&str], code: i32, needles: &[&str]) {
    let o = dlst(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "dlst {args:?}: {err}");
    assert!(err.starts_with("error: "), "dlst {args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "dlst {args:?}: \"{n}\" not in: {err}");
    }
}

#[test]
fn bad_options_are_clear_errors_with_the_right_exit_code() {
    let dir = scratch("errors");
    let out = dir.join("x.csv");
    let o = s(&out);
    // Usage errors: exit code 2.
    expect_error(&["run", "--set", "m3=1", "--out", o], 2, &["unknown parameter \"m3\"", "m1", "m2"]);
    expect_error(&["run", "--set", "Kq=1", "--out", o], 2, &["lower.Kq", "upper.Kq"]);
    expect_error(&["run", "--set", "m1=abc", "--out", o], 2, &["\"abc\" is not a number", "m1"]);
    expect_error(&["run", "--set", "layout=3", "--out", o], 2, &["\"3\"", "1 (EHST), 2 (DLST)"]);
    expect_error(&["run", "--set", "m2", "--out", o], 2, &["NAME=VALUE"]);
    expect_error(&["run", "--set", "lower.omega_h=1", "--out", o], 2, &["calculated parameter"]);
    expect_error(&["run", "--layout", "ehst", "--set", "layout=2", "--out", o], 2, &["given twice"]);
    expect_error(&["run", "--bogus"], 2, &["--bogus"]);
    expect_error(&["run", "--strategy", "3"], 2, &["'3'"]);
    expect_error(&["cases", "--cases", "12"], 2, &["\"12\""]);
    expect_error(&["cases", "--variants", "s3"], 2, &["\"s3\"", "s1-nobc"]);
    // Model errors: exit code 1.
    // In engineering units (the unit from the variable table).
    expect_error(&["run", "--set", "m2=-5", "--out", o], 1, &["m2 = -5.000 kg must be positive"]);
    expect_error(&["design", "--set", "lower.A=0"], 1, &["lower.A = 0 m² must be positive"]);
    expect_error(&["run", "--set", "lower.Ps=-2.1e7", "--out", o], 1, &["lower.Ps = -21.00 MPa must be positive"]);
    expect_error(
        &["run", "--set", "upper.Pr=3e7", "--out", o],
        1,
        &["upper.Pr = 30.00 MPa must be below upper.Ps = 21.00 MPa"],
    );
    expect_error(&["run", "--set", "tvc.zeta_a=20", "--out", o], 1, &["tvc.zeta_a = 20 is a damping ratio above 10"]);
    expect_error(&["run", "--set", "tvc.omega_a=2000", "--out", o], 1, &["infeasible", "2000"]);
    expect_error(&["design", "--set", "tvc.omega_a=2000"], 1, &["infeasible", "lower"]);
    let missing = dir.join("no-such-record.AT2");
    expect_error(&["run", "--record", s(&missing), "--out", o], 1, &["no-such-record.AT2", "cannot read"]);
    expect_error(&["cases", "--records", &format!("builtin,{}", s(&missing)), "--out", o], 1, &["no-such-record.AT2"]);
    expect_error(
        &["run", "--strategy", "2", "--set", "m2=40000", "--out", o],
        1,
        &["unstable", "eigenvalue", "lower tvc.omega_a", "upper.designMass"],
    );
    expect_error(&["run", "--set", "signal.compression=0.5", "--out", o], 1, &["signal.compression = 0.5"]);
    assert!(!out.exists(), "a failed run writes no CSV");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn help_documents_every_option() {
    for (cmd, options) in [
        (
            "run",
            &[
                "--record",
                "--case",
                "--out",
                "--metrics-csv",
                "--motions",
                "--layout",
                "--strategy",
                "--no-base-compensation",
                "--set",
            ][..],
        ),
        (
            "cases",
            &["--records", "--cases", "--variants", "--out", "--jobs", "--no-progress", "--motions", "--set"][..],
        ),
        ("design", &["--layout", "--strategy", "--no-base-compensation", "--set"][..]),
    ] {
        let o = dlst(&[cmd, "--help"]);
        assert!(o.status.success());
        let t = stdout(&o);
        for opt in options {
            assert!(t.contains(opt), "dlst {cmd} --help lacks {opt}");
        }
        // --set's long help lists the parameter names.
        assert!(t.contains("signal.f_split") && t.contains("upper.zeta_v"), "dlst {cmd} --help");
    }
    let o = dlst(&["--help"]);
    let t = stdout(&o);
    for sub in ["run", "cases", "design", "params", "Exit codes"] {
        assert!(t.contains(sub), "dlst --help lacks {sub}");
    }
}

/// The subcommands `dlst --help` lists (its "Commands:" section), without `help`.
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

#[test]
fn help_names_no_local_folders_and_cites_docs_model_md() {
    let top = stdout(&dlst(&["--help"]));
    let commands = subcommands(&top);
    assert!(commands.len() >= 6 && commands.iter().any(|c| c == "iterate"), "{commands:?}");
    let mut problems = local_reference_problems("dlst --help", &top);
    problems.extend(local_reference_problems("dlst -h", &stdout(&dlst(&["-h"]))));
    for c in &commands {
        let o = dlst(&[c, "--help"]);
        assert!(o.status.success(), "dlst {c} --help");
        problems.extend(local_reference_problems(&format!("dlst {c} --help"), &stdout(&o)));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn params_lists_the_fmu_parameters_with_defaults() {
    let o = dlst(&["params"]);
    assert!(o.status.success());
    let t = stdout(&o);
    let defaults = dlst::config::Config::default();
    for v in dlst::fmi::variables::variables() {
        if let dlst::fmi::variables::Access::RealParam { get, .. } = &v.access {
            let line = t.lines().find(|l| l.split_whitespace().next() == Some(v.name.as_str()));
            let line = line.unwrap_or_else(|| panic!("{} not listed", v.name));
            let listed: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
            assert_eq!(listed, get(&defaults), "{}", v.name);
        }
    }
    assert!(t.contains("layout") && t.contains("baseCompensation") && t.contains("signal.file"));
}

/// The fields of the one row of a metrics CSV, by column name.
fn only_row(path: &Path) -> std::collections::HashMap<String, String> {
    let mut rows = read_metrics(path);
    assert_eq!(rows.len(), 1, "{}", path.display());
    rows.remove(0)
}

/// `dlst metrics` on the outputs `dlst run --out` wrote gives the row `dlst run --metrics-csv`
/// wrote (numbers to 1e-12: the CSV's ref.a is the output, which is low + high to round-off);
/// `signal.seed = 0` is the default record, `signal.seed = 3` another one.
#[test]
fn metrics_of_a_run_csv_reproduce_the_run_row_and_seeds_select_records() {
    let dir = scratch("metrics");
    let run = |name: &str, extra: &[&str]| {
        let (out, row) = (dir.join(format!("{name}.csv")), dir.join(format!("{name}.row.csv")));
        let mut args = vec!["run", "--out", s(&out), "--metrics-csv", s(&row), "--set", "signal.compression=2"];
        args.extend(extra);
        let o = dlst(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        (out, row)
    };
    let (out, row) = run("default", &["--layout", "ehst"]);
    let (_, zero) = run("zero", &["--layout", "ehst", "--set", "signal.seed=0"]);
    let (_, three) = run("three", &["--layout", "ehst", "--set", "signal.seed=3"]);
    assert_eq!(std::fs::read(&row).unwrap(), std::fs::read(&zero).unwrap(), "seed 0 is the default record");
    assert_ne!(only_row(&row)["E_table"], only_row(&three)["E_table"], "seed 3 is another record");

    let again = dir.join("again.row.csv");
    let o = dlst(&[
        "metrics",
        "--input",
        s(&out),
        "--layout",
        "ehst",
        "--set",
        "signal.compression=2",
        "--label",
        "builtin",
        "--out",
        s(&again),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("E_table"), "the metrics are printed: {}", stdout(&o));
    let (want, got) = (only_row(&row), only_row(&again));
    for (name, w) in &want {
        let g = &got[name];
        match (w.parse::<f64>(), g.parse::<f64>()) {
            (Ok(w), Ok(g)) => assert!((g - w).abs() <= 1e-12 * w.abs(), "{name}: {g} vs {w}"),
            _ => assert_eq!(g, w, "{name}"),
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// A parameter set that cannot run still gets its row (status, eigenvalue), before the outputs
/// are even looked at; outputs that are missing or off the sample grid are refused by name.
#[test]
fn metrics_rows_for_runs_that_cannot_be_and_refused_inputs() {
    let dir = scratch("metrics-errors");
    let mut header = vec!["time".to_string()];
    header.extend(OUTPUTS.iter().map(|o| format!("\"{}\"", o.name())));
    let empty = dir.join("empty.csv");
    std::fs::write(&empty, header.join(",") + "\n").unwrap();
    let row = dir.join("row.csv");
    let o = dlst(&["metrics", "--input", s(&empty), "--strategy", "2", "--set", "m2=40000", "--out", s(&row)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let r = only_row(&row);
    assert_eq!(r["status"], "unstable");
    assert!(r["max_real_part"].parse::<f64>().unwrap() >= 0.0);
    let o = dlst(&["metrics", "--input", s(&empty), "--out", s(&row)]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(only_row(&row)["status"], "error");
    assert!(stderr(&o).contains("0 samples"), "{}", stderr(&o));

    let partial = dir.join("partial.csv");
    std::fs::write(&partial, "time,table.a,ref.a\n0,0,0\n0.002,1,1\n").unwrap();
    expect_error(&["metrics", "--input", s(&partial)], 1, &["output columns", "lower.u"]);
    expect_error(&["metrics", "--input", s(&dir.join("none.csv"))], 1, &["cannot read"]);
    expect_error(&["metrics", "--input", s(&empty), "--set", "signal.seed=x"], 2, &["not an integer"]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn params_lists_the_integer_seed() {
    let t = stdout(&dlst(&["params"]));
    let line = t.lines().find(|l| l.split_whitespace().next() == Some("signal.seed")).expect("signal.seed listed");
    assert!(line.contains("[Integer]") && line.split_whitespace().nth(1) == Some("0"), "{line}");
}

/// `--layout` and `--strategy` read their values as `--set` does (item name in any case, or the
/// code): `EHST`, `Ehst` and `1` are the same run; a wrong value lists the items.
#[test]
fn layout_and_strategy_shortcuts_take_any_case_like_set() {
    let dir = scratch("layout-case");
    let e_of = |args: &[&str]| {
        let out = dir.join("x.csv");
        let mut all = vec!["run", "--set", "signal.compression=20", "--out", s(&out)];
        all.extend_from_slice(args);
        let o = dlst(&all);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        value(&stdout(&o), "E_table")
    };
    let ehst = e_of(&["--set", "layout=EHST"]);
    for spelling in ["EHST", "Ehst", "ehst", "1"] {
        assert_eq!(e_of(&["--layout", spelling]), ehst, "--layout {spelling}");
    }
    assert_eq!(e_of(&["--strategy", "strategy2"]), e_of(&["--strategy", "2"]));
    expect_error(&["run", "--layout", "double"], 2, &["\"double\" is not one of 1 (EHST), 2 (DLST)"]);
    let _ = std::fs::remove_dir_all(dir);
}

/// A run past a capacity says so (a line of `dlst run`, status `over-capacity` with its metrics
/// and what was exceeded in the row); a run within them says that too. The built-in record
/// uncompressed asks for more than the 250 mm stroke.
#[test]
fn capacity_exceedances_are_flagged_in_run_and_in_the_row() {
    let dir = scratch("over-capacity");
    let (out, row) = (dir.join("x.csv"), dir.join("row.csv"));
    let o = dlst(&["run", "--set", "signal.compression=1", "--out", s(&out), "--metrics-csv", s(&row)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = stdout(&o).lines().find(|l| l.starts_with("capacity:")).unwrap_or_default().to_string();
    assert!(line.contains("OVER CAPACITY") && line.contains("lower.stroke") && line.contains("of 250.0 mm"), "{line}");
    let m = &read_metrics(&row)[0];
    assert_eq!(m["status"], "over-capacity");
    assert!(m["message"].contains("lower.stroke"), "{}", m["message"]);
    assert!(m["E_table"].parse::<f64>().unwrap() > 0.0, "an over-capacity row keeps its metrics");
    let o = dlst(&["run", "--out", s(&out), "--metrics-csv", s(&row)]);
    assert!(stdout(&o).contains("capacity: every demand within its capacity"), "{}", stdout(&o));
    assert_eq!(read_metrics(&row)[0]["status"], "ok");
    let _ = std::fs::remove_dir_all(dir);
}

/// `signal.units = g`: a CSV in g is converted by standard gravity; `dlst run` echoes the
/// record's own PGA and duration (before scaling and compression).
#[test]
fn run_echoes_the_record_as_recorded_in_its_units() {
    let dir = scratch("units");
    let record = dir.join("in_g.csv");
    let text: String = (0..400).map(|k| format!("{},{}\n", k as f64 * 0.01, 0.25 * (0.05 * k as f64).sin())).collect();
    std::fs::write(&record, text).unwrap();
    let peak = (0..400).map(|k| (0.25 * (0.05 * k as f64).sin()).abs()).fold(0.0, f64::max);
    let echoed = |units: &str| {
        let out = dir.join("x.csv");
        let o = dlst(&["run", "--record", s(&record), "--set", &format!("signal.units={units}"), "--out", s(&out)]);
        assert!(o.status.success(), "{}", stderr(&o));
        let line = stdout(&o).lines().find(|l| l.starts_with("record:")).unwrap().to_string();
        let after = |key: &str| -> f64 {
            let rest = &line[line.find(key).unwrap_or_else(|| panic!("{key} in {line}")) + key.len()..];
            rest.split_whitespace().next().unwrap().parse().unwrap()
        };
        (after("signal.record_pga = "), after("signal.record_duration = "))
    };
    let (pga, duration) = echoed("m/s2");
    assert_rel(pga, peak, 1e-4, "PGA in m/s2");
    assert_eq!(duration, 4.0);
    let (pga, _) = echoed("G");
    assert_rel(pga, peak * 9.80665, 1e-4, "PGA of a record in g");
    let _ = std::fs::remove_dir_all(dir);
}

/// Every `dlst` command line of the README names a command and options that its `--help`
/// documents, so the README and the help cannot drift apart.
#[test]
fn readme_commands_are_those_of_the_help() {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../README.md")).unwrap();
    let top = stdout(&dlst(&["--help"]));
    let mut checked = 0;
    for line in readme.lines().map(str::trim).filter(|l| l.starts_with("dlst ")) {
        let words: Vec<&str> = line.split('#').next().unwrap().split_whitespace().collect();
        let command = words[1];
        assert!(top.contains(&format!("  {command} ")), "README: `{line}`: no command {command} in dlst --help");
        let help = stdout(&dlst(&[command, "--help"]));
        for option in words.iter().filter(|w| w.starts_with("--")) {
            let option = option.split('=').next().unwrap();
            assert!(help.contains(option), "README: `{line}`: {option} is not in dlst {command} --help");
        }
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} dlst lines in the README");
}

/// Width and height of a PNG file (its IHDR chunk).
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn metrics_plot_draws_the_figure_of_run_plot_from_a_recorded_run() {
    let dir = scratch("metrics-plot");
    let (out, run_png, metrics_png) = (dir.join("run.csv"), dir.join("run.png"), dir.join("metrics.png"));
    let o = dlst(&["run", "--out", s(&out), "--plot", s(&run_png)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = dlst(&["metrics", "--input", s(&out), "--out", s(&dir.join("row.csv")), "--plot", s(&metrics_png)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("response spectra with the ±10 % band"), "{}", stdout(&o));
    assert_eq!(png_size(&metrics_png), png_size(&run_png), "the same two panels");
    // A recording without samples has no spectra: no figure, and the row says why.
    let empty = dir.join("empty.csv");
    std::fs::write(&empty, std::fs::read_to_string(&out).unwrap().lines().next().unwrap().to_string() + "\n").unwrap();
    let none = dir.join("none.png");
    let o = dlst(&["metrics", "--input", s(&empty), "--out", s(&dir.join("row2.csv")), "--plot", s(&none)]);
    assert!(!o.status.success());
    assert!(!none.exists());
}
