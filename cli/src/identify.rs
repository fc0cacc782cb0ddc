//! `dlst identify`: the table's frequency response from the drive to the specimen-table
//! acceleration, estimated from a noise run as a lab measures it (Welch H1 and coherence).

use crate::lab::{frf_csv, read_series, record_csv, NoiseArgs, SourceArgs};
use crate::report::sig;
use crate::run::Resolved;
use crate::{figures, Fail, ModelArgs};
use clap::Args;
use dlst::case::ModelTable;
use dlst::identify::{identify, welch_h1, FrequencyResponse, Noise};
use dlst::signal::Reference;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct IdentifyArgs {
    #[command(flatten)]
    pub source: SourceArgs,
    #[command(flatten)]
    pub noise: NoiseArgs,
    /// Where to write the estimate: f_Hz, magnitude, phase_deg, coherence
    #[arg(short, long, value_name = "FILE", default_value = "dlst-frf.csv")]
    pub out: PathBuf,
    /// Also draw the Bode plot and the coherence into this PNG
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Also write the noise drive as a record (time s, acceleration m/s2), to play elsewhere
    #[arg(long, value_name = "FILE")]
    pub write_noise: Option<PathBuf>,
    /// Estimate from a run made elsewhere instead of running the model: DRIVE,ACHIEVED, two
    /// records (time s, acceleration m/s2) on one time grid
    #[arg(long, value_name = "DRIVE,ACHIEVED")]
    pub from_run: Option<String>,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// The estimate from two records on one grid.
fn from_run(spec: &str, args: &NoiseArgs) -> Result<(f64, FrequencyResponse), Fail> {
    let (d, a) = spec
        .split_once(',')
        .ok_or_else(|| Fail::Usage(format!("--from-run {spec}: give DRIVE,ACHIEVED (two record files)")))?;
    let (dt, x) = read_series(Path::new(d.trim()), "--from-run drive")?;
    let (dt2, y) = read_series(Path::new(a.trim()), "--from-run achieved")?;
    if x.len() != y.len() || (dt - dt2).abs() > 1e-9 * dt {
        return Err(Fail::Model(format!(
            "--from-run: the drive ({} samples at {dt} s) and the achieved record ({} at {dt2} s) are not on one grid",
            x.len(),
            y.len()
        )));
    }
    let segment = args.segment(dt)?;
    let skip = ((2.0 * dlst::identify::RAMP / dt).round() as usize).min(x.len());
    if x.len() - skip < 2 * segment {
        return Err(Fail::Model(format!(
            "--from-run: {} samples hold fewer than 3 Welch segments of {segment} (resolution {} Hz)",
            x.len(),
            args.resolution
        )));
    }
    Ok((dt, welch_h1(&x[skip..], &y[skip..], dt, segment)))
}

pub fn main(args: &IdentifyArgs) -> Result<(), Fail> {
    let (response, what) = match &args.from_run {
        Some(spec) => {
            let (dt, h) = from_run(spec, &args.noise)?;
            (h, format!("from the run {spec} (dt = {dt} s)"))
        }
        None => {
            let Resolved { config, source, record, .. } = args.source.resolve(&args.model)?;
            let target = Reference::from_record(&record, &config.signal).map_err(|e| Fail::Model(e.to_string()))?;
            let dt = target.dt;
            let noise: Noise = args.noise.noise(&target.a, dt);
            let mut table =
                ModelTable::new(&config.params, config.signal.f_split, dt).map_err(|e| Fail::Model(e.to_string()))?;
            let id = identify(&mut table, &noise, args.noise.segment(dt)?).map_err(Fail::Model)?;
            if let Some(path) = &args.write_noise {
                crate::write_output(path, record_csv(dt, &id.noise).as_bytes())?;
                println!("wrote {} (the noise drive: {} samples at {dt} s)", path.display(), id.noise.len());
            }
            let limiting = id.capacities.iter().max_by(|a, b| a.ratio().total_cmp(&b.ratio()));
            let what = format!(
                "noise {} RMS, {} … {} Hz, {} s, seed {} at dt = {dt} s (record {}){}",
                dlst::eng::eng(noise.rms, "m/s2"),
                sig(noise.band.0, 4),
                sig(noise.band.1, 4),
                sig(noise.duration, 4),
                noise.seed,
                source.label,
                limiting.map(|c| format!("; most-used capacity {c}")).unwrap_or_default()
            );
            (id.response, what)
        }
    };
    crate::write_output(&args.out, frf_csv(&response).as_bytes())?;
    let coherent = response.coherence.iter().filter(|&&c| c >= 0.9).count();
    println!("dlst identify: {what}");
    println!(
        "wrote {} ({} frequencies, 0 … {} Hz in steps of {} Hz; coherence >= 0.9 at {coherent})",
        args.out.display(),
        response.f.len(),
        sig(response.f.last().copied().unwrap_or(0.0), 6),
        sig(response.f.get(1).copied().unwrap_or(0.0), 6)
    );
    if let Some(png) = &args.png {
        figures::frf_figure("identified frequency response (Welch H1)", &response).save(png).map_err(Fail::Model)?;
        println!("wrote {}", png.display());
    }
    Ok(())
}
