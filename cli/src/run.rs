//! `dlst run`: one case → a CSV of every output at the reference sample times, and the metrics
//! of docs/MODEL.md §6 on stdout.

use crate::cases::{self, CaseDef};
use crate::motions;
use crate::report::{self, csv_num, sig, Outcome, Variant};
use crate::settings;
use crate::{Fail, ModelArgs, RunArgs};
use dlst::config::Config;
use dlst::plant::{NY, OUTPUTS};
use dlst::records::Record;
use std::fmt::Write as _;
use std::path::Path;

/// The CSV text: `time` and every output of docs/INTERFACE.md but the running peaks, one row per
/// reference sample.
pub fn csv(dt: f64, samples: &[[f64; NY]]) -> String {
    let mut out = String::with_capacity(samples.len() * NY * 22);
    out.push_str("time");
    for o in OUTPUTS {
        out.push(',');
        out.push_str(o.name());
    }
    out.push('\n');
    for (k, s) in samples.iter().enumerate() {
        out.push_str(&csv_num(k as f64 * dt));
        for &v in s {
            out.push(',');
            out.push_str(&csv_num(v));
        }
        out.push('\n');
    }
    out
}

/// A run's configuration and record as `dlst run` resolves them (also `identify`, `iterate`).
pub struct Resolved {
    pub config: Config,
    pub case: Option<CaseDef>,
    pub source: motions::Source,
    pub record: Record,
}

/// Defaults, `--set` and the shortcuts, the case, then the record (`--record` or `signal.file`,
/// short names in the ground-motion folder), validated.
pub fn resolve(
    record: Option<&str>,
    case: Option<u32>,
    motions_dir: Option<&Path>,
    model: &ModelArgs,
) -> Result<Resolved, Fail> {
    let sets = model.settings();
    let dir = motions::motions_dir(motions_dir);
    let (case, mut config) = cases::case_config(&sets, case)?;
    // --record is signal.file, resolved (short names in the ground-motion folder).
    let source = match (record, config.record.file.is_empty()) {
        (Some(_), false) => {
            return Err(Fail::Usage("give the record once: --record or --set signal.file, not both".into()));
        }
        (Some(r), true) => motions::resolve(r, &dir)?,
        (None, true) => motions::Source { label: motions::BUILTIN.into(), path: None },
        (None, false) => {
            motions::Source { label: config.record.file.clone(), path: Some(config.record.file.clone().into()) }
        }
    };
    if let Some(p) = &source.path {
        config.record.file = p.display().to_string();
    }
    settings::validate(&config)?;
    let record = motions::load(&source, &config)?;
    Ok(Resolved { config, case, source, record })
}

/// Which capacities the run reached, for how long and from when, and what the model does there.
fn limits_text(p: &dlst::params::Params, samples: &[[f64; NY]], dt: f64) -> String {
    use dlst::choice::Choice;
    let mut text = format!("\nlimits ({} servo-hydraulics)\n", p.hydraulics.item_name());
    for r in dlst::capacity::reached(p, samples, dt) {
        let c = r.check;
        let demand = dlst::capacity::demand_text(r.peak, r.capacity, c.unit);
        let usage = match c.unit {
            "1" => format!("{}: peak {demand}", c.what),
            _ => format!("{}: peak {demand}, capacity {}", c.what, c.capacity_name),
        };
        let _ = match r.first {
            Some(first) => writeln!(
                text,
                "  REACHED {usage}: beyond it for {} s from t = {} s; {}",
                sig(r.time_over, 4),
                sig(first, 6),
                r.consequence(p.hydraulics)
            ),
            None => writeln!(text, "  ok      {usage}"),
        };
    }
    text
}

pub fn main(args: &RunArgs) -> Result<(), Fail> {
    let Resolved { config, case, source, record } =
        resolve(args.record.as_deref(), args.case, args.motions.as_deref(), &args.model)?;

    let (outcome, result) = report::run(&config, &record);
    let result = match (outcome.clone(), result) {
        (Outcome::Ok { .. }, Some(r)) => r,
        (o, _) => {
            // Still write the metrics row, so a sweep by script sees why.
            if let Some(path) = &args.metrics_csv {
                let row = cases::row(
                    case.as_ref(),
                    &source.label,
                    config.clone(),
                    record.accel.len(),
                    record.dt / config.signal.compression,
                    o.clone(),
                );
                cases::write_rows(path, &[row])?;
            }
            return Err(Fail::Model(o.message(config.params.hydraulics)));
        }
    };
    let reference = &result.reference;
    let to_stdout = args.out.as_os_str() == "-";
    let data = csv(reference.dt, &result.samples);
    crate::write_output(&args.out, data.as_bytes())?;

    let p = &config.params;
    let mut text = String::new();
    let what = match &case {
        Some(c) => format!("{}; {}", Variant::of(p).describe(), c.describe()),
        None => Variant::of(p).describe().to_string(),
    };
    let _ = writeln!(text, "dlst run: {what}");
    let _ = writeln!(
        text,
        "record: {} ({} samples at {} s; as recorded: signal.record_pga = {} m/s2 ({} g), signal.record_duration = \
         {} s)",
        record.name,
        record.accel.len(),
        record.dt,
        sig(record.pga(), 5),
        sig(record.pga() / dlst::records::G, 4),
        sig(record.duration(), 6),
    );
    let _ = writeln!(
        text,
        "played: {}, compressed c = {}, f_split = {} Hz; table time: dt = {} s, signal.duration = {} s",
        match config.signal.pga {
            0.0 => "unscaled (signal.pga = 0)".to_string(),
            pga => format!("scaled to PGA {pga} m/s2"),
        },
        config.signal.compression,
        config.signal.f_split,
        sig(reference.dt, 6),
        sig(reference.duration(), 6),
    );
    let d = report::dominant(&result.eigenvalues);
    let _ = writeln!(
        text,
        "closed loop: stable, largest eigenvalue real part {} 1/s ({} states)",
        sig(d.re, 6),
        result.eigenvalues.len()
    );
    if !to_stdout {
        let _ = writeln!(
            text,
            "wrote {} ({} rows × {} columns: time and every output but the running peaks, SI units)",
            args.out.display(),
            result.samples.len(),
            NY + 1
        );
    }
    let Outcome::Ok { metrics, spectra, max_u2, .. } = &outcome else { unreachable!("checked above") };
    match report::over_capacity_text(metrics, config.params.hydraulics) {
        Some(over) => {
            let _ = writeln!(text, "capacity: OVER CAPACITY: {over}");
        }
        None => {
            let _ = writeln!(text, "capacity: every demand within its capacity");
        }
    }
    let _ = writeln!(text, "\nmetrics (docs/MODEL.md §6)");
    text.push_str(&report::metrics_text(metrics, spectra, *max_u2));
    text.push_str(&limits_text(p, &result.samples, reference.dt));
    if to_stdout {
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    if let Some(png) = &args.plot {
        let title = format!("dlst run: {what}, record {}", source.label);
        let achieved = result.series(dlst::plant::Output::TableA);
        crate::figures::run_figure(&title, reference.dt, &reference.a, &achieved, spectra)
            .save(png)
            .map_err(Fail::Model)?;
        let note =
            format!("wrote {} (response spectra with the ±10 % band, acceleration around the peak)\n", png.display());
        if to_stdout {
            eprint!("{note}");
        } else {
            print!("{note}");
        }
    }
    if let Some(path) = &args.metrics_csv {
        let row = cases::row(case.as_ref(), &source.label, config.clone(), reference.a.len(), reference.dt, outcome);
        cases::write_rows(path, &[row])?;
    }
    Ok(())
}
