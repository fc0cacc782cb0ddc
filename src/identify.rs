//! Identification of a table's frequency response the way a lab measures it: play seeded,
//! band-limited random noise as the drive, record the achieved acceleration, and estimate
//! `H1 = S_xy / S_xx` and the coherence `γ² = |S_xy|² / (S_xx·S_yy)` with Welch's averaged,
//! Hann-windowed, half-overlapping segments. Nothing here looks at the table's equations:
//! the same code identifies the Rust model, an FMU run from Python, or measurements.
//!
//! ```
//! use dlst::identify::{band_limited_noise, welch_h1, Noise};
//! let noise = Noise { dt: 0.002, duration: 40.0, band: (0.5, 100.0), rms: 1.0, seed: 7 };
//! let x = band_limited_noise(&noise);
//! // A "table" that delays by two samples.
//! let y: Vec<f64> = (0..x.len()).map(|k| if k >= 2 { x[k - 2] } else { 0.0 }).collect();
//! let h = welch_h1(&x, &y, noise.dt, 1024);
//! let (h10, coherence) = h.at(10.0).unwrap();
//! assert!((h10.norm() - 1.0).abs() < 1e-2 && coherence > 0.99);
//! ```

use crate::iterate::{CapacityUse, Table};
use rustfft::num_complex::Complex;
use std::f64::consts::PI;

/// Band-limited Gaussian noise: white noise from a seeded generator, its DFT zeroed outside
/// `band`, scaled to the RMS, with half-second cosine ramps at both ends so that the table
/// starts and stops smoothly.
#[derive(Clone, Debug, PartialEq)]
pub struct Noise {
    /// Sample step (s, table time).
    pub dt: f64,
    /// Length (s).
    pub duration: f64,
    /// Frequencies `(low, high)` (Hz) the noise has.
    pub band: (f64, f64),
    /// RMS acceleration (m/s²).
    pub rms: f64,
    pub seed: u64,
}

/// Length of the ramps at both ends of the noise (s).
pub const RAMP: f64 = 0.5;

/// Frequency resolution of the identification by default (Hz): segments of ≈ 4 s.
pub const RESOLUTION: f64 = 0.25;

/// Noise level by default, relative to the RMS of the target (labs identify at 5–10 % of the
/// test level).
pub const LEVEL: f64 = 0.1;

/// Length of the noise run by default (s): ≈ 18 averages of [`RESOLUTION`]'s segments.
pub const DURATION: f64 = 40.0;

impl Noise {
    /// The noise a lab would identify with before iterating `target` (sampled every `dt`):
    /// [`LEVEL`] × its RMS, from two resolution steps (the lowest frequency Welch resolves
    /// well) up to the Nyquist frequency, [`DURATION`] long, seed 1.
    pub fn for_target(target: &[f64], dt: f64) -> Self {
        let rms = (target.iter().map(|v| v * v).sum::<f64>() / target.len().max(1) as f64).sqrt();
        Noise { dt, duration: DURATION, band: (2.0 * RESOLUTION, 0.5 / dt), rms: LEVEL * rms, seed: 1 }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }

    /// Whether it has no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The Nyquist frequency `1/(2·dt)` (Hz).
    pub fn nyquist(&self) -> f64 {
        0.5 / self.dt
    }

    /// Checks that the noise can be made: positive step, RMS and a band inside `(0, Nyquist]`.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return Err(format!("the sample step dt = {} s must be positive", self.dt));
        }
        if !(self.rms > 0.0 && self.rms.is_finite()) {
            return Err(format!("the noise RMS {} m/s2 must be positive", self.rms));
        }
        let (lo, hi) = self.band;
        if !(lo > 0.0 && hi > lo && hi <= self.nyquist() * (1.0 + 1e-12)) {
            return Err(format!(
                "the noise band {lo} … {hi} Hz cannot be played at dt = {} s: it must satisfy 0 < low < high ≤ {} Hz \
                 (the Nyquist frequency of the sample step)",
                self.dt,
                self.nyquist()
            ));
        }
        if self.duration < 4.0 * RAMP + 1.0 / lo {
            return Err(format!(
                "a noise run of {} s is too short for a band from {lo} Hz: it needs at least {} s",
                self.duration,
                4.0 * RAMP + 1.0 / lo
            ));
        }
        Ok(())
    }
}

/// SplitMix64: a small, fast, well-mixed seeded generator (no dependency of the FMU library).
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `(0, 1]`.
    fn uniform(&mut self) -> f64 {
        ((self.next() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// The noise of `spec` (`spec.len()` samples). Deterministic: the same spec gives the same bits.
///
/// # Panics
/// If `spec` does not [validate](Noise::validate).
pub fn band_limited_noise(spec: &Noise) -> Vec<f64> {
    spec.validate().unwrap_or_else(|e| panic!("{e}"));
    let n = spec.len();
    let mut g = SplitMix(spec.seed);
    let mut buf: Vec<Complex<f64>> = (0..n).map(|_| Complex::new(g.normal(), 0.0)).collect();
    crate::fft::forward(&mut buf);
    for (j, c) in buf.iter_mut().enumerate() {
        let f = crate::signal::bin_frequency(j, n, spec.dt);
        if f < spec.band.0 || f > spec.band.1 {
            *c = Complex::new(0.0, 0.0);
        }
    }
    // Inverse: conjugate, forward, conjugate (the scale is set by the RMS below).
    buf.iter_mut().for_each(|c| *c = c.conj());
    crate::fft::forward(&mut buf);
    let ramp = ((RAMP / spec.dt).round() as usize).min(n / 2);
    let mut x: Vec<f64> = buf.iter().map(|c| c.re).collect();
    for k in 0..ramp {
        let w = 0.5 - 0.5 * (PI * k as f64 / ramp as f64).cos();
        x[k] *= w;
        x[n - 1 - k] *= w;
    }
    let rms = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    x.iter().map(|v| v * spec.rms / rms).collect()
}

/// A frequency response estimated at frequencies `f` (Hz, `0, df, 2·df, …`) with its coherence.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyResponse {
    pub f: Vec<f64>,
    pub h: Vec<Complex<f64>>,
    pub coherence: Vec<f64>,
}

impl FrequencyResponse {
    /// `(H, γ²)` at `f`, linearly interpolated (real and imaginary parts) between the estimated
    /// frequencies; `None` outside them.
    pub fn at(&self, f: f64) -> Option<(Complex<f64>, f64)> {
        let (first, last) = (*self.f.first()?, *self.f.last()?);
        if !(f >= first && f <= last) {
            return None;
        }
        let i = self.f.partition_point(|&x| x <= f).clamp(1, self.f.len().max(2) - 1);
        if self.f.len() == 1 {
            return Some((self.h[0], self.coherence[0]));
        }
        let (f0, f1) = (self.f[i - 1], self.f[i]);
        let w = if f1 > f0 { (f - f0) / (f1 - f0) } else { 0.0 };
        let h = self.h[i - 1] * (1.0 - w) + self.h[i] * w;
        let c = self.coherence[i - 1] * (1.0 - w) + self.coherence[i] * w;
        Some((h, c))
    }
}

/// Welch's H1 estimate of the response from `x` to `y` (both sampled every `dt`): Hann-windowed
/// segments of `segment` samples, half overlapping, averaged; frequencies `k/(segment·dt)`,
/// `k = 0 … segment/2`.
///
/// # Panics
/// If the signals differ in length or hold fewer than one segment.
pub fn welch_h1(x: &[f64], y: &[f64], dt: f64, segment: usize) -> FrequencyResponse {
    assert_eq!(x.len(), y.len(), "Welch: input and output of one length");
    assert!(segment >= 4 && x.len() >= segment, "Welch: at least one segment of ≥ 4 samples");
    let half = segment / 2;
    let window: Vec<f64> = (0..segment).map(|k| 0.5 - 0.5 * (2.0 * PI * k as f64 / segment as f64).cos()).collect();
    let (mut sxx, mut syy) = (vec![0.0; half + 1], vec![0.0; half + 1]);
    let mut sxy = vec![Complex::new(0.0, 0.0); half + 1];
    let plan = crate::fft::plan(segment);
    let (mut bx, mut by) = (vec![Complex::new(0.0, 0.0); segment], vec![Complex::new(0.0, 0.0); segment]);
    let mut start = 0;
    while start + segment <= x.len() {
        for k in 0..segment {
            bx[k] = Complex::new(x[start + k] * window[k], 0.0);
            by[k] = Complex::new(y[start + k] * window[k], 0.0);
        }
        crate::fft::process(&*plan, &mut bx);
        crate::fft::process(&*plan, &mut by);
        for j in 0..=half {
            sxx[j] += bx[j].norm_sqr();
            syy[j] += by[j].norm_sqr();
            sxy[j] += bx[j].conj() * by[j];
        }
        start += half;
    }
    let f = (0..=half).map(|j| j as f64 / (segment as f64 * dt)).collect();
    let h = sxy.iter().zip(&sxx).map(|(c, &p)| if p > 0.0 { c / p } else { Complex::new(0.0, 0.0) }).collect();
    let coherence = (0..=half)
        .map(|j| {
            let d = sxx[j] * syy[j];
            if d > 0.0 {
                (sxy[j].norm_sqr() / d).min(1.0)
            } else {
                0.0
            }
        })
        .collect();
    FrequencyResponse { f, h, coherence }
}

/// The Welch segment (samples, a power of two) that resolves `resolution` Hz at step `dt`.
pub fn segment_for(resolution: f64, dt: f64) -> usize {
    ((1.0 / (resolution * dt)).round().max(4.0) as usize).next_power_of_two()
}

/// An identification: the noise played, what the table did, and the estimate.
#[derive(Clone, Debug)]
pub struct Identification {
    pub noise: Vec<f64>,
    pub achieved: Vec<f64>,
    pub capacities: Vec<CapacityUse>,
    pub response: FrequencyResponse,
}

/// Plays `spec`'s noise on `table` and estimates its response with segments of `segment`
/// samples. The noise must fit the table: a run that exceeds a capacity is an error that says
/// the RMS the table can run in this band (scaled by the most-used capacity: exact for a linear
/// table, a first guess for a nonlinear one). The first [`RAMP`]·2 seconds are left out of the
/// estimate (the start-up transient).
pub fn identify(table: &mut impl Table, spec: &Noise, segment: usize) -> Result<Identification, String> {
    spec.validate()?;
    let df = 1.0 / (segment as f64 * spec.dt);
    if spec.band.0 < df {
        return Err(format!(
            "the noise band starts at {} Hz, below the {df:.4} Hz that segments of {segment} samples resolve: \
             raise the band's low end to ≥ {df:.4} Hz or refine the resolution",
            spec.band.0
        ));
    }
    let skip = ((2.0 * RAMP / spec.dt).round() as usize).min(spec.len());
    let usable = spec.len() - skip;
    if usable < 2 * segment {
        return Err(format!(
            "a noise run of {} s holds fewer than 3 Welch segments of {} s: make it at least {} s long",
            spec.duration,
            segment as f64 * spec.dt,
            (2 * segment + skip) as f64 * spec.dt
        ));
    }
    let noise = band_limited_noise(spec);
    let played = table.play(&noise)?;
    if played.achieved.len() != noise.len() {
        return Err(format!("the table returned {} samples for {} of noise", played.achieved.len(), noise.len()));
    }
    if let Some(limit) = played.limiting().filter(|c| c.ratio() > 1.0) {
        return Err(format!(
            "noise of {} m/s2 RMS in {} … {} Hz exceeds the table's capacity: {limit}; in this band the table can \
             run at most ≈ {:.4} m/s2 RMS",
            spec.rms,
            spec.band.0,
            spec.band.1,
            spec.rms / limit.ratio()
        ));
    }
    let response = welch_h1(&noise[skip..], &played.achieved[skip..], spec.dt, segment);
    Ok(Identification { noise, achieved: played.achieved, capacities: played.capacities, response })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_seeded_band_limited_and_scaled() {
        let spec = Noise { dt: 0.002, duration: 20.0, band: (2.0, 30.0), rms: 0.7, seed: 3 };
        let x = band_limited_noise(&spec);
        assert_eq!(x, band_limited_noise(&spec));
        assert_ne!(x, band_limited_noise(&Noise { seed: 4, ..spec.clone() }));
        let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
        assert!((rms - 0.7).abs() < 1e-12);
        // Energy outside the band is what the ramps spread: well below 1 %.
        let (f, a) = crate::metrics::amplitude_spectrum(&x, spec.dt);
        let total: f64 = a.iter().map(|v| v * v).sum();
        let outside: f64 = f.iter().zip(&a).filter(|(f, _)| **f < 1.5 || **f > 31.0).map(|(_, v)| v * v).sum();
        assert!(outside < 1e-3 * total, "{}", outside / total);
    }

    #[test]
    fn bands_the_table_cannot_play_are_refused_with_what_it_can() {
        let spec = Noise { dt: 0.002, duration: 20.0, band: (1.0, 300.0), rms: 1.0, seed: 1 };
        assert!(spec.validate().unwrap_err().contains("≤ 250 Hz"));
        let mut table = |d: &[f64]| {
            let peak = crate::metrics::peak(d);
            Ok(crate::iterate::Played {
                achieved: d.to_vec(),
                capacities: vec![CapacityUse { name: "stroke".into(), unit: "m".into(), peak, capacity: 1.0 }],
            })
        };
        let spec = Noise { band: (1.0, 100.0), rms: 2.0, ..spec };
        let err = identify(&mut table, &spec, 512).unwrap_err();
        assert!(err.contains("at most") && err.contains("stroke"), "{err}");
        let err = identify(&mut table, &Noise { band: (0.2, 100.0), rms: 0.1, ..spec }, 512).unwrap_err();
        assert!(err.contains("resolve"), "{err}");
    }

    #[test]
    fn interpolation_between_estimated_frequencies() {
        let r = FrequencyResponse {
            f: vec![0.0, 1.0, 2.0],
            h: vec![Complex::new(1.0, 0.0), Complex::new(0.0, 1.0), Complex::new(-1.0, 0.0)],
            coherence: vec![1.0, 0.5, 1.0],
        };
        let (h, c) = r.at(0.5).unwrap();
        assert!((h - Complex::new(0.5, 0.5)).norm() < 1e-15 && (c - 0.75).abs() < 1e-15);
        assert_eq!(r.at(2.0).unwrap().0, Complex::new(-1.0, 0.0));
        assert!(r.at(2.5).is_none() && r.at(-0.1).is_none());
    }
}
