//! `dlst iterate`: identify the table with noise, then iterate the drive of a record until the
//! specimen table reproduces it; the drive is written as a record any master plays with
//! `signal.file = drive.csv`, `signal.pga = 0`, `signal.compression = 1`.

use crate::lab::{frf_csv, read_frf, record_csv, table_csv, NoiseArgs, SourceArgs, UpdateArgs};
use crate::report::sig;
use crate::run::Resolved;
use crate::{figures, Fail, ModelArgs};
use clap::Args;
use dlst::case::{LabMetrics, ModelTable, Spectra};
use dlst::identify::identify;
use dlst::iterate::{iterate, IterateError, Outcome, Row, Settings, Table, Unreachable};
use dlst::signal::Reference;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct IterateArgs {
    #[command(flatten)]
    pub source: SourceArgs,
    /// Drive updates at most (the runs are one more: the first plays the target itself)
    #[arg(short = 'n', long, value_name = "N", default_value_t = 5)]
    pub iterations: usize,
    /// Stop once the NRMSE of the specimen table is at or below this (fraction, 0 = never)
    #[arg(long, value_name = "FRACTION", default_value_t = 0.0)]
    pub tolerance: f64,
    #[command(flatten)]
    pub update: UpdateArgs,
    /// Times a step that made the error grow is halved (a line search on the gain) before the
    /// iteration stops and keeps the best drive
    #[arg(long, value_name = "N", default_value_t = dlst::iterate::Settings::default().halvings)]
    pub halvings: usize,
    /// Use this frequency response (f_Hz,magnitude,phase_deg,coherence) instead of identifying
    #[arg(long, value_name = "FILE")]
    pub frf: Option<PathBuf>,
    #[command(flatten)]
    pub noise: NoiseArgs,
    /// Where to write the best drive: a record (time s, acceleration m/s2) in table time
    #[arg(short, long, value_name = "FILE", default_value = "dlst-drive.csv")]
    pub out: PathBuf,
    /// Where to write the table of the iterations (the same as on stderr)
    #[arg(long, value_name = "FILE", default_value = "dlst-iterations.csv")]
    pub table: PathBuf,
    /// Also write time, target, drive and achieved acceleration of the best drive
    #[arg(long, value_name = "FILE")]
    pub series: Option<PathBuf>,
    /// Also write a summary (CSV name,value: the best run's metrics, why it stopped, what the
    /// table cannot follow)
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Also write the identified frequency response
    #[arg(long, value_name = "FILE")]
    pub frf_out: Option<PathBuf>,
    /// Also draw the error against the iteration, target vs achieved and the spectra
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
}

const HEADER: [&str; 9] =
    ["iteration", "E", "NRMSE", "NRMSE_aligned", "delay_s", "peak_error", "capacity_use", "drive_peak", "gain"];

/// A row of the iteration table: fractions, seconds, m/s²; the most-used capacity's share; the
/// gain of the step that made the drive.
fn numbers(r: &Row) -> Vec<f64> {
    let cap = r.limiting.as_ref().map_or(f64::NAN, |c| c.ratio());
    vec![r.iteration as f64, r.e, r.nrmse, r.aligned_nrmse, r.delay, r.peak_error, cap, r.drive_peak, r.gain]
}

/// The table as text, one line per run (percent, ms).
pub fn rows_text(rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "  {:>4} {:>5} {:>10} {:>10} {:>10} {:>9} {:>11} {:>28}",
        "iter", "gain", "E %", "NRMSE %", "aligned %", "delay ms", "peak m/s2", "most-used capacity"
    );
    for r in rows {
        let cap = r.limiting.as_ref().map_or("–".into(), |c| format!("{} {:.1} %", c.name, 100.0 * c.ratio()));
        let _ = writeln!(
            out,
            "  {:>4} {:>5} {:>10} {:>10} {:>10} {:>9} {:>11} {:>28}",
            r.iteration,
            if r.iteration == 0 { "–".to_string() } else { sig(r.gain, 3) },
            sig(100.0 * r.e, 4),
            sig(100.0 * r.nrmse, 4),
            sig(100.0 * r.aligned_nrmse, 4),
            sig(1e3 * r.delay, 4),
            sig(r.peak_error, 4),
            cap
        );
    }
    out
}

/// What the table cannot follow, in words.
pub fn unreachable_text(u: &Unreachable) -> String {
    format!(
        "content the table cannot follow: {} % of the target's energy (below the band {} %, above the band or the \
         loop's reach {} %, poor coherence {} %) and the first sample (the table starts at rest: {} % NRMSE); together \
         they leave an NRMSE floor of {} %",
        sig(100.0 * u.share, 3),
        sig(100.0 * u.below, 3),
        sig(100.0 * u.above, 3),
        sig(100.0 * u.incoherent, 3),
        sig(100.0 * u.start, 3),
        sig(100.0 * u.floor, 3)
    )
}

pub fn main(args: &IterateArgs) -> Result<(), Fail> {
    let Resolved { config, source, record, .. } = args.source.resolve(&args.model)?;
    let target = Reference::from_record(&record, &config.signal).map_err(|e| Fail::Model(e.to_string()))?;
    let dt = target.dt;
    let mut table =
        ModelTable::new(&config.params, config.signal.f_split, dt).map_err(|e| Fail::Model(e.to_string()))?;
    let response = match &args.frf {
        Some(path) => read_frf(path)?,
        None => {
            let noise = args.noise.noise(&target.a, dt);
            let id = identify(&mut table, &noise, args.noise.segment(dt)?).map_err(Fail::Model)?;
            eprintln!(
                "identified with noise of {} m/s2 RMS, {} … {} Hz, {} s (seed {}), resolution {} Hz",
                sig(noise.rms, 4),
                sig(noise.band.0, 4),
                sig(noise.band.1, 4),
                noise.duration,
                noise.seed,
                args.noise.resolution
            );
            id.response
        }
    };
    if let Some(path) = &args.frf_out {
        crate::write_output(path, frf_csv(&response).as_bytes())?;
    }
    let settings = Settings {
        halvings: args.halvings,
        ..args.update.settings(config.params.tvc.f0, args.iterations, args.tolerance)
    };
    eprintln!(
        "dlst iterate: record {} ({} samples at {} s, table time), gain {}, up to {} iterations",
        source.label,
        target.a.len(),
        sig(dt, 6),
        settings.gain,
        settings.iterations
    );
    let result = iterate(&mut table, &target.a, dt, &response, &settings);
    let rows = match &result {
        Ok(out) => out.rows.clone(),
        Err(IterateError::Capacity { rows, .. }) => rows.clone(),
        Err(_) => Vec::new(),
    };
    if !rows.is_empty() {
        eprint!("{}", rows_text(&rows));
        let csv = table_csv(&HEADER, &rows.iter().map(numbers).collect::<Vec<_>>());
        crate::write_output(&args.table, csv.as_bytes())?;
    }
    let out: Outcome = result.map_err(|e| Fail::Model(e.to_string()))?;
    let best = &out.rows[out.best];
    eprintln!("stopped: {}", out.stop);
    eprintln!("{}", unreachable_text(&out.unreachable));
    crate::write_output(&args.out, record_csv(dt, &out.drive).as_bytes())?;
    let lab = LabMetrics::of(&out.played.achieved, &target.a, dt);
    let spectra = Spectra::of(&out.played.achieved, &target.a, dt);
    println!(
        "best drive: iteration {}: E {} %, NRMSE {} % (delay-aligned {} %), delay {} ms, correlation {}, PGA error {} %, \
         response spectrum within ±10 % over {} % of 0.01–5 s and {} % of 0.02–2 s",
        best.iteration,
        sig(100.0 * best.e, 4),
        sig(100.0 * best.nrmse, 4),
        sig(100.0 * best.aligned_nrmse, 4),
        sig(1e3 * best.delay, 4),
        sig(lab.correlation, 8),
        sig(100.0 * lab.pga_error, 4),
        sig(100.0 * spectra.share(), 4),
        sig(100.0 * spectra.share_within((0.02, 2.0)), 4),
    );
    println!(
        "wrote {} (play it with signal.file = {}, signal.pga = 0, signal.compression = 1) and {}",
        args.out.display(),
        args.out.display(),
        args.table.display()
    );
    if let Some(path) = &args.summary {
        let u = &out.unreachable;
        let mut text = String::from("name,value\n");
        for (name, v) in [
            ("best_iteration", best.iteration as f64),
            ("runs", out.rows.len() as f64),
            ("E", best.e),
            ("NRMSE", best.nrmse),
            ("NRMSE_aligned", best.aligned_nrmse),
            ("delay_s", best.delay),
            ("peak_error", best.peak_error),
            ("correlation", lab.correlation),
            ("pga_error", lab.pga_error),
            ("spectrum_share", spectra.share()),
            ("spectrum_share_0.02-2s", spectra.share_within((0.02, 2.0))),
            ("capacity_use", best.limiting.as_ref().map_or(f64::NAN, |c| c.ratio())),
            ("unreachable_share", u.share),
            ("unreachable_below", u.below),
            ("unreachable_above", u.above),
            ("unreachable_incoherent", u.incoherent),
            ("unreachable_start", u.start),
            ("unreachable_floor", u.floor),
        ] {
            let _ = writeln!(text, "{name},{}", crate::report::csv_num(v));
        }
        let _ = writeln!(text, "stop,{}", crate::report::csv_field(&out.stop.to_string()));
        crate::write_output(path, text.as_bytes())?;
    }
    if let Some(path) = &args.series {
        let cols: Vec<Vec<f64>> = (0..target.a.len())
            .map(|k| vec![k as f64 * dt, target.a[k], out.drive[k], out.played.achieved[k]])
            .collect();
        crate::write_output(path, table_csv(&["time", "target", "drive", "achieved"], &cols).as_bytes())?;
    }
    if let Some(png) = &args.png {
        let first = table.play(&target.a).map_err(Fail::Model)?.achieved;
        let title = format!("drive iteration: {} (gain {})", source.label, settings.gain);
        figures::iteration_figure(&title, &out.rows, dt, &target.a, &first, &out.played.achieved, &spectra)
            .save(png)
            .map_err(Fail::Model)?;
        println!("wrote {}", png.display());
    }
    Ok(())
}
