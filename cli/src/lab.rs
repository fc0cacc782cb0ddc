//! What `dlst identify`, `dlst iterate` and `dlst drive-update` share: the options of the
//! identification noise and of the drive update, and the files they read and write — records
//! (two columns: time s, acceleration m/s², what every master reads as `signal.file`) and
//! frequency responses (`f_Hz, magnitude, phase_deg, coherence`).

use crate::report::csv_num;
use crate::Fail;
use clap::Args;
use dlst::identify::{FrequencyResponse, Noise, RESOLUTION};
use dlst::iterate::Settings;
use dlst::records::read_record;
use rustfft::num_complex::Complex;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The record and case (`dlst identify`, `dlst iterate`), resolved as `dlst run` does.
#[derive(Args, Debug, Clone)]
pub struct SourceArgs {
    /// The record: a file (.AT2, time/acceleration CSV), taft, loma-prieta, el-centro, kobe, or
    /// builtin; scaled and compressed as in `dlst run` (identify: the noise takes its sample step)
    #[arg(short, long, value_name = "RECORD")]
    pub record: Option<String>,
    /// Apply case N (1-11) on top of the parameters
    #[arg(long, value_name = "N")]
    pub case: Option<u32>,
    /// Folder of the named records [default: $DLST_MOTIONS, else the working directory]
    #[arg(long, value_name = "DIR")]
    pub motions: Option<PathBuf>,
}

impl SourceArgs {
    /// The configuration and record, with `model`'s settings.
    pub fn resolve(&self, model: &crate::ModelArgs) -> Result<crate::run::Resolved, Fail> {
        crate::run::resolve(self.record.as_deref(), self.case, self.motions.as_deref(), model)
    }
}

/// The identification noise (`dlst identify`, `dlst iterate`).
#[derive(Args, Debug, Clone)]
pub struct NoiseArgs {
    /// Noise RMS acceleration (m/s2) [default: --level × the target's RMS]
    #[arg(long, value_name = "M/S2")]
    pub rms: Option<f64>,
    /// Noise RMS relative to the target's RMS, when --rms is not given
    #[arg(long, value_name = "FRACTION", default_value_t = dlst::identify::LEVEL)]
    pub level: f64,
    /// Noise band LOW,HIGH (Hz, table time) [default: 2 × resolution up to the Nyquist frequency]
    #[arg(long, value_name = "LOW,HIGH", value_parser = parse_band)]
    pub noise_band: Option<(f64, f64)>,
    /// Frequency resolution of the Welch estimate (Hz): segments of 1/resolution seconds
    #[arg(long, value_name = "HZ", default_value_t = RESOLUTION)]
    pub resolution: f64,
    /// Length of the noise run (s, table time)
    #[arg(long, value_name = "S", default_value_t = dlst::identify::DURATION)]
    pub noise_duration: f64,
    /// Seed of the noise generator (the same seed gives the same noise)
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
}

impl NoiseArgs {
    /// The noise for a target sampled every `dt`.
    pub fn noise(&self, target: &[f64], dt: f64) -> Noise {
        let mut n = Noise::for_target(target, dt);
        n.band = self.noise_band.unwrap_or((2.0 * self.resolution, n.band.1));
        n.rms = self.rms.unwrap_or(self.level * n.rms / dlst::identify::LEVEL);
        n.duration = self.noise_duration;
        n.seed = self.seed;
        n
    }

    /// The Welch segment (samples) at step `dt`.
    pub fn segment(&self, dt: f64) -> Result<usize, Fail> {
        if !(self.resolution > 0.0 && self.resolution.is_finite()) {
            return Err(Fail::Usage(format!("--resolution {} Hz must be positive", self.resolution)));
        }
        Ok(dlst::identify::segment_for(self.resolution, dt))
    }
}

/// The drive update (`dlst iterate`, `dlst drive-update`).
#[derive(Args, Debug, Clone)]
pub struct UpdateArgs {
    /// Gain g of the update, 0 < g <= 1 (the error falls by about 1 - g per iteration)
    #[arg(long, value_name = "G", default_value_t = 0.8)]
    pub gain: f64,
    /// Regularisation of the inverse: conj(H) / (|H|^2 + eps * max|H|^2)
    #[arg(long, value_name = "EPS", default_value_t = 1e-3)]
    pub epsilon: f64,
    /// Frequencies LOW,HIGH (Hz) the drive is corrected in [default: tvc.f0 (the signal generator's corner) up]
    #[arg(long, value_name = "LOW,HIGH", value_parser = parse_band)]
    pub band: Option<(f64, f64)>,
    /// Frequencies where the identified coherence is below this are not corrected
    #[arg(long, value_name = "GAMMA2", default_value_t = 0.9)]
    pub min_coherence: f64,
}

impl UpdateArgs {
    /// The iteration settings (`f0` = the signal generator's corner, the band's default low end).
    pub fn settings(&self, f0: f64, iterations: usize, tolerance: f64) -> Settings {
        Settings {
            gain: self.gain,
            iterations,
            tolerance,
            epsilon: self.epsilon,
            band: self.band.unwrap_or((f0, f64::INFINITY)),
            min_coherence: self.min_coherence,
            ..Settings::default()
        }
    }
}

/// `LOW,HIGH` in Hz.
fn parse_band(text: &str) -> Result<(f64, f64), String> {
    let bad = || format!("\"{text}\" is not LOW,HIGH in Hz (for example 0.5,200)");
    let (a, b) = text.split_once(',').ok_or_else(bad)?;
    let (a, b) = (a.trim().parse::<f64>().map_err(|_| bad())?, b.trim().parse::<f64>().map_err(|_| bad())?);
    if !(a >= 0.0 && b > a) {
        return Err(format!("{text}: the band needs 0 <= LOW < HIGH"));
    }
    Ok((a, b))
}

/// A record file: `time,accel` and one row `t_k = k·dt, value` per sample, full precision.
pub fn record_csv(dt: f64, values: &[f64]) -> String {
    let mut out = String::with_capacity(values.len() * 40);
    out.push_str("time,accel\n");
    for (k, v) in values.iter().enumerate() {
        let _ = writeln!(out, "{},{}", csv_num(k as f64 * dt), csv_num(*v));
    }
    out
}

/// Reads a two-column record (time s, acceleration m/s²) as the model reads `signal.file`.
pub fn read_series(path: &Path, what: &str) -> Result<(f64, Vec<f64>), Fail> {
    let r = read_record(path, None).map_err(|e| Fail::Model(format!("{what}: {e}")))?;
    Ok((r.dt, r.accel))
}

/// The frequency-response file: `f_Hz,magnitude,phase_deg,coherence`.
pub fn frf_csv(h: &FrequencyResponse) -> String {
    let mut out = String::from("f_Hz,magnitude,phase_deg,coherence\n");
    for ((f, h), c) in h.f.iter().zip(&h.h).zip(&h.coherence) {
        let _ =
            writeln!(out, "{},{},{},{}", csv_num(*f), csv_num(h.norm()), csv_num(h.arg().to_degrees()), csv_num(*c));
    }
    out
}

/// Reads a frequency-response file written by [`frf_csv`] (or a lab's, in the same columns):
/// evenly increasing frequencies, magnitude ≥ 0, phase in degrees, coherence 0…1.
pub fn read_frf(path: &Path) -> Result<FrequencyResponse, Fail> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| Fail::Model(format!("cannot read {name}: {e}")))?;
    let mut r = FrequencyResponse { f: Vec::new(), h: Vec::new(), coherence: Vec::new() };
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || (i == 0 && line.starts_with(|c: char| c.is_alphabetic())) {
            continue;
        }
        let v: Vec<f64> = line.split(',').map(|x| x.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| {
            Fail::Model(format!("{name}:{}: not four numbers f_Hz,magnitude,phase_deg,coherence", i + 1))
        })?;
        let ok = v.len() == 4
            && v.iter().all(|x| x.is_finite())
            && v[1] >= 0.0
            && (0.0..=1.0).contains(&v[3])
            && r.f.last().is_none_or(|&f| v[0] > f);
        if !ok {
            return Err(Fail::Model(format!(
                "{name}:{}: expected f_Hz (increasing), magnitude >= 0, phase_deg, coherence in 0..1",
                i + 1
            )));
        }
        r.f.push(v[0]);
        r.h.push(Complex::from_polar(v[1], v[2].to_radians()));
        r.coherence.push(v[3]);
    }
    if r.f.len() < 2 {
        return Err(Fail::Model(format!("{name}: fewer than 2 frequencies")));
    }
    Ok(r)
}

/// A CSV table: header line and rows (numbers as [`csv_num`]).
pub fn table_csv(header: &[&str], rows: &[Vec<f64>]) -> String {
    let mut out = header.join(",");
    out.push('\n');
    for r in rows {
        out.push_str(&r.iter().map(|v| csv_num(*v)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frf_files_round_trip() {
        let h = FrequencyResponse {
            f: vec![0.0, 0.25, 0.5],
            h: vec![Complex::new(1.0, 0.0), Complex::new(0.3, -0.4), Complex::new(-0.1, 0.02)],
            coherence: vec![0.0, 0.99, 1.0],
        };
        let path = std::env::temp_dir().join(format!("dlst-frf-{}.csv", std::process::id()));
        std::fs::write(&path, frf_csv(&h)).unwrap();
        let back = read_frf(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(back.f, h.f);
        for (a, b) in back.h.iter().zip(&h.h) {
            assert!((a - b).norm() < 1e-14);
        }
        assert_eq!(parse_band("0.5, 200").unwrap(), (0.5, 200.0));
        assert!(parse_band("200,0.5").is_err());
    }
}
