//! `dlst drive-update`: one step of the drive iteration from files, for a table that runs
//! elsewhere (an FMU coupled with a specimen in Python, a real table): compares the achieved
//! acceleration with the target (the laboratory metrics) and, with `--out`, writes the next drive.

use crate::lab::{read_frf, read_series, record_csv, UpdateArgs};
use crate::report::{csv_num, sig};
use crate::Fail;
use clap::Args;
use dlst::case::{LabMetrics, Spectra};
use dlst::iterate::{transform_len, unreachable, update, InverseFilter};
use dlst::metrics::{frequency_domain_error, nrmse, peak_error};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct DriveUpdateArgs {
    /// The target acceleration: a record (time s, acceleration m/s2) in table time
    #[arg(long, value_name = "FILE")]
    pub target: PathBuf,
    /// What the table achieved with the drive, on the target's time grid
    #[arg(long, value_name = "FILE")]
    pub achieved: PathBuf,
    /// The drive that was played [default: the target, the first drive]
    #[arg(long, value_name = "FILE")]
    pub drive: Option<PathBuf>,
    /// The identified frequency response (f_Hz,magnitude,phase_deg,coherence); needed for --out
    #[arg(long, value_name = "FILE")]
    pub frf: Option<PathBuf>,
    #[command(flatten)]
    pub update: UpdateArgs,
    /// The signal generator's corner (Hz), the default low end of --band
    #[arg(long, value_name = "HZ", default_value_t = 0.1)]
    pub f0: f64,
    /// Where to write the next drive (a record)
    #[arg(short, long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Also write the metrics as a CSV (header and one row)
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
}

pub fn main(args: &DriveUpdateArgs) -> Result<(), Fail> {
    let (dt, target) = read_series(&args.target, "--target")?;
    let (dt_a, achieved) = read_series(&args.achieved, "--achieved")?;
    let (dt_d, drive) = match &args.drive {
        Some(p) => read_series(p, "--drive")?,
        None => (dt, target.clone()),
    };
    let n = target.len();
    for (what, len, step) in [("--achieved", achieved.len(), dt_a), ("--drive", drive.len(), dt_d)] {
        if len != n || (step - dt).abs() > 1e-9 * dt {
            return Err(Fail::Model(format!(
                "{what} has {len} samples at {step} s, the target {n} at {dt} s: they must share one time grid"
            )));
        }
    }
    let lab = LabMetrics::of(&achieved, &target, dt);
    let spectra = Spectra::of(&achieved, &target, dt);
    let values = [
        ("E", frequency_domain_error(&achieved, &target)),
        ("NRMSE", nrmse(&achieved, &target)),
        ("NRMSE_aligned", lab.aligned_nrmse),
        ("delay_s", lab.delay),
        ("peak_error", peak_error(&achieved, &target)),
        ("correlation", lab.correlation),
        ("pga_error", lab.pga_error),
        ("spectrum_share", spectra.share()),
        ("spectrum_share_0.02-2s", spectra.share_within((0.02, 2.0))),
    ];
    for (name, v) in values {
        println!("  {name:<24} {}", sig(v, 6));
    }
    if let Some(path) = &args.report {
        let header: Vec<&str> = values.iter().map(|v| v.0).collect();
        let row: Vec<String> = values.iter().map(|v| csv_num(v.1)).collect();
        crate::write_output(path, format!("{}\n{}\n", header.join(","), row.join(",")).as_bytes())?;
    }
    if let Some(out) = &args.out {
        let frf = args.frf.as_ref().ok_or_else(|| Fail::Usage("--out needs --frf (the identified response)".into()))?;
        let response = read_frf(frf)?;
        let settings = args.update.settings(args.f0, 1, 0.0);
        if !(settings.gain > 0.0 && settings.gain <= 1.0) {
            return Err(Fail::Usage(format!("--gain {} must be in 0 < g <= 1", settings.gain)));
        }
        let filter = InverseFilter::new(&response, transform_len(n), dt, &settings);
        let next = update(&drive, &target, &achieved, &filter, settings.gain);
        crate::write_output(out, record_csv(dt, &next).as_bytes())?;
        println!("{}", crate::iterate::unreachable_text(&unreachable(&target, &filter)));
        println!("wrote {}", out.display());
    }
    Ok(())
}
