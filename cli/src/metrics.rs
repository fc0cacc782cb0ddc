//! `dlst metrics`: the metrics row of a run made elsewhere — a CSV of the outputs over time, as
//! `dlst run --out` writes it or as an importer records DLST.fmu — computed by the library code
//! of `dlst run --metrics-csv` (`dlst::case::assess`), so a sweep of FMU runs reports the numbers
//! `dlst run` would, from one implementation.

#[path = "npy.rs"]
mod npy;

use crate::cases;
use crate::report::{self, Outcome, Variant};
use crate::settings;
use crate::{Fail, MetricsArgs};
use dlst::case::assess;
use dlst::plant::{Output, NY, OUTPUTS};
use dlst::signal::Reference;
use std::io::Read;
use std::path::Path;

/// Largest deviation of a time stamp from the uniform grid `t_0 + k·dt`, as a fraction of `dt`.
const GRID_TOLERANCE: f64 = 1e-6;

/// The outputs of one run read from CSV text.
#[derive(Debug, PartialEq)]
pub struct Table {
    /// Sample step (s); 0 when there are no samples.
    pub dt: f64,
    /// `samples[k][o as usize]` is output `o` at `t_k`.
    pub samples: Vec<[f64; NY]>,
}

impl Table {
    /// The reference the run tracked: its outputs `ref.a`, `ref.a_low`, `ref.a_high`.
    pub fn reference(&self) -> Reference {
        let column = |o: Output| self.samples.iter().map(|s| s[o as usize]).collect();
        Reference { dt: self.dt, a: column(Output::RefA), low: column(Output::RefALow), high: column(Output::RefAHigh) }
    }
}

/// The columns the metrics read: `time`, then every output in [`OUTPUTS`] order.
fn wanted() -> Vec<&'static str> {
    std::iter::once("time").chain(OUTPUTS.iter().map(|o| o.name())).collect()
}

/// The index of each wanted name in `names`: each must appear once (other names are ignored).
fn locate(names: &[&str], wanted: &[&str]) -> Result<Vec<usize>, String> {
    let mut missing = Vec::new();
    let mut at = Vec::with_capacity(wanted.len());
    for w in wanted {
        let mut hits = names.iter().enumerate().filter(|(_, n)| *n == w).map(|(i, _)| i);
        match (hits.next(), hits.next()) {
            (Some(_), Some(_)) => return Err(format!("column {w} appears twice")),
            (Some(i), None) => at.push(i),
            (None, _) => missing.push(*w),
        }
    }
    match missing.as_slice() {
        [] => Ok(at),
        ["time"] => Err("there is no time column".into()),
        _ => Err(format!(
            "the output columns {} are missing; the metrics need time and every output of the FMU (record them all)",
            missing.join(", ")
        )),
    }
}

/// Parses the outputs of a run: a NumPy `.npy` file of a structured array (an importer's result
/// saved with `numpy.save`, recognised by its magic bytes) or CSV text. Either names `time` and
/// every output (other columns are ignored) and holds one row per sample on a uniform time grid.
pub fn parse(bytes: &[u8]) -> Result<Table, String> {
    let columns =
        if bytes.starts_with(npy::MAGIC) { npy::columns(bytes, &wanted())? } else { csv_columns(bytes, &wanted())? };
    let (time, outputs) = columns.split_first().expect("time is wanted");
    let samples = (0..time.len())
        .map(|k| {
            let mut s = [0.0; NY];
            for (o, c) in outputs.iter().enumerate() {
                s[o] = c[k];
                if !c[k].is_finite() {
                    return Err(format!("sample {k}: {} = {} is not finite", OUTPUTS[o].name(), c[k]));
                }
            }
            Ok(s)
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok(Table { dt: uniform_step(time)?, samples })
}

/// One CSV header field without surrounding spaces and double quotes (fmpy quotes its names).
fn unquote(field: &str) -> &str {
    let f = field.trim();
    f.strip_prefix('"').and_then(|f| f.strip_suffix('"')).unwrap_or(f)
}

/// The `wanted` columns of CSV text with a header line.
fn csv_columns(bytes: &[u8], wanted: &[&str]) -> Result<Vec<Vec<f64>>, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "neither a .npy file nor UTF-8 CSV text")?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or("the CSV is empty: expected a header with time and the outputs")?;
    let names: Vec<&str> = header.split(',').map(unquote).collect();
    let at = locate(&names, wanted)?;
    let mut columns = vec![Vec::new(); wanted.len()];
    for (i, line) in lines {
        let fields: Vec<&str> = line.split(',').collect();
        for (column, &c) in columns.iter_mut().zip(&at) {
            let field = fields.get(c).map_or("", |f| f.trim());
            let v = field
                .parse::<f64>()
                .map_err(|_| format!("line {}: {} = \"{field}\" is not a number", i + 1, names[c]))?;
            column.push(v);
        }
    }
    Ok(columns)
}

/// The step of the uniform time grid `times` (0 for no samples).
fn uniform_step(times: &[f64]) -> Result<f64, String> {
    match times {
        [] => return Ok(0.0),
        [_] => return Err("there is a single sample; a run has at least two".into()),
        _ => {}
    }
    let dt = times[1] - times[0];
    if !dt.is_finite() || dt <= 0.0 {
        return Err(format!("time does not increase: {} s, then {} s", times[0], times[1]));
    }
    for (k, &t) in times.iter().enumerate() {
        let off = t - (times[0] + k as f64 * dt);
        if !off.is_finite() || off.abs() > GRID_TOLERANCE * dt {
            return Err(format!(
                "sample {k} is at t = {t} s, {off:e} s off the uniform grid of step {dt} s: the metrics need the \
                 outputs at the reference's sample times (step signal.sample_step)"
            ));
        }
    }
    Ok(dt)
}

fn read_input(path: &Path) -> Result<Vec<u8>, Fail> {
    if path.as_os_str() == "-" {
        let mut bytes = Vec::new();
        std::io::stdin().read_to_end(&mut bytes).map_err(|e| Fail::Model(format!("cannot read stdin: {e}")))?;
        return Ok(bytes);
    }
    std::fs::read(path).map_err(|e| Fail::Model(format!("cannot read {}: {e}", path.display())))
}

pub fn main(args: &MetricsArgs) -> Result<(), Fail> {
    let sets = args.model.settings();
    let (case, config) = cases::case_config(&sets, args.case)?;
    settings::validate(&config)?;
    let bytes = read_input(&args.input)?;
    let table = parse(&bytes).map_err(|e| Fail::Model(format!("{}: {e}", args.input.display())))?;
    let label = args.label.clone().unwrap_or_else(|| args.input.display().to_string());
    let (n, dt) = (table.samples.len(), table.dt);
    let reference = table.reference();
    let achieved: Vec<f64> = table.samples.iter().map(|s| s[Output::TableA as usize]).collect();
    let target = args.plot.as_ref().map(|_| reference.a.clone());
    let (outcome, _) = report::classify(&config, assess(&config.params, reference, table.samples));
    let row = cases::row(case.as_ref(), &label, config.clone(), n, dt, outcome.clone());
    cases::write_rows(&args.out, &[row])?;
    let Outcome::Ok { metrics, spectra, max_u2, .. } = &outcome else {
        return Err(Fail::Model(outcome.message(config.params.hydraulics)));
    };
    let mut text = format!(
        "dlst metrics: {} ({n} samples at dt = {} s)\n{}",
        Variant::of(&config.params).describe(),
        report::sig(dt, 6),
        report::metrics_text(metrics, spectra, *max_u2)
    );
    if let (Some(png), Some(target)) = (&args.plot, target) {
        let title = format!("dlst metrics: {}, {label}", Variant::of(&config.params).describe());
        crate::figures::run_figure(&title, dt, &target, &achieved, spectra).save(png).map_err(Fail::Model)?;
        text.push_str(&format!(
            "wrote {} (response spectra with the ±10 % band, acceleration around the peak)\n",
            png.display()
        ));
    }
    if args.out.as_os_str() == "-" {
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(quote: bool, times: &[f64]) -> String {
        let q = |n: &str| if quote { format!("\"{n}\"") } else { n.to_string() };
        let mut names = vec![q("time"), q("F_ext")];
        names.extend(OUTPUTS.iter().map(|o| q(o.name())));
        let mut text = names.join(",") + "\n";
        for (k, t) in times.iter().enumerate() {
            let values: Vec<String> = (0..NY + 1).map(|o| format!("{}", (k * 100 + o) as f64 * 0.5)).collect();
            text += &format!("{t},{}\n", values.join(","));
        }
        text
    }

    #[test]
    fn reads_plain_and_quoted_headers_and_ignores_other_columns() {
        for quote in [false, true] {
            let t = parse(csv(quote, &[0.0, 0.002, 0.004]).as_bytes()).unwrap();
            assert_eq!(t.dt, 0.002);
            assert_eq!(t.samples.len(), 3);
            // Column 0 after time is F_ext (ignored); output o is column o + 1.
            assert_eq!(t.samples[2][Output::TableA as usize], (200 + Output::TableA as usize + 1) as f64 * 0.5);
            assert_eq!(t.reference().a[1], (100 + Output::RefA as usize + 1) as f64 * 0.5);
        }
    }

    #[test]
    fn refuses_what_is_not_a_run_on_a_uniform_grid() {
        let e = parse(b"time,table.a\n0,1\n").unwrap_err();
        assert!(e.contains("output columns") && e.contains("lower.u"), "{e}");
        assert!(parse(csv(false, &[0.0, 0.002, 0.0045]).as_bytes()).unwrap_err().contains("off the uniform grid"));
        assert!(parse(csv(false, &[0.0]).as_bytes()).unwrap_err().contains("single sample"));
        let bad = csv(false, &[0.0, 0.002]).replace("\n0.002,", "\nabc,");
        assert!(parse(bad.as_bytes()).unwrap_err().contains("line 3"), "{}", parse(bad.as_bytes()).unwrap_err());
        assert_eq!(parse(csv(false, &[]).as_bytes()).unwrap().samples.len(), 0);
    }
}
