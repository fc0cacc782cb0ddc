//! Reference-signal processing (MODEL.md §4): PGA scaling, time compression, the FFT split and
//! the causal complementary split used when the reference is streamed.

use crate::records::Record;
use rustfft::num_complex::Complex;
use std::fmt;

/// How the record becomes the table reference (MODEL.md §4 steps 2–4).
#[derive(Clone, Debug, PartialEq)]
pub struct SignalParams {
    /// Target peak acceleration (m/s²); 0 leaves the record unscaled.
    pub pga: f64,
    /// Time compression ratio `c ≥ 1`: `dt_table = dt_record / c`.
    pub compression: f64,
    /// Split frequency (Hz) between the lower and upper tables.
    pub f_split: f64,
}

impl Default for SignalParams {
    fn default() -> Self {
        SignalParams { pga: 8.0, compression: 5.0, f_split: 15.0 }
    }
}

/// A signal parameter out of its range.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalError(pub String);

impl fmt::Display for SignalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SignalError {}

impl SignalParams {
    /// Checks the ranges of MODEL.md §4 / INTERFACE.md.
    pub fn validate(&self) -> Result<(), SignalError> {
        if !(self.pga.is_finite() && self.pga >= 0.0) {
            return Err(SignalError(format!("signal.pga = {} must be ≥ 0 (0 = unscaled)", self.pga)));
        }
        if !(self.compression.is_finite() && self.compression >= 1.0) {
            return Err(SignalError(format!("signal.compression = {} must be ≥ 1", self.compression)));
        }
        if !(self.f_split.is_finite() && self.f_split > 0.0) {
            return Err(SignalError(format!("signal.f_split = {} Hz must be positive", self.f_split)));
        }
        Ok(())
    }
}

/// The sampled table reference: the scaled, compressed record and its two split parts, sampled
/// every `dt` seconds of table time; `low[k] + high[k] == a[k]` to round-off.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    pub dt: f64,
    pub a: Vec<f64>,
    pub low: Vec<f64>,
    pub high: Vec<f64>,
}

impl Reference {
    /// Builds the reference of MODEL.md §4 from a record: scale → compress → split.
    pub fn from_record(record: &Record, p: &SignalParams) -> Result<Self, SignalError> {
        p.validate()?;
        if record.accel.len() < 2 || !(record.dt.is_finite() && record.dt > 0.0) {
            return Err(SignalError(format!("record {} has fewer than 2 samples or no valid dt", record.name)));
        }
        let a = scale_to_pga(&record.accel, p.pga)
            .ok_or_else(|| SignalError(format!("record {} is all zero: cannot scale to a PGA", record.name)))?;
        let dt = record.dt / p.compression;
        let (low, high) = fft_split(&a, dt, p.f_split);
        Ok(Reference { dt, a, low, high })
    }

    /// Table-time duration `N·dt` (s).
    pub fn duration(&self) -> f64 {
        self.a.len() as f64 * self.dt
    }
}

/// Scales `a` so that `max|a| = pga`; `pga = 0` returns it unscaled. `None` for an all-zero record.
pub fn scale_to_pga(a: &[f64], pga: f64) -> Option<Vec<f64>> {
    if pga == 0.0 {
        return Some(a.to_vec());
    }
    let peak = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    (peak > 0.0).then(|| a.iter().map(|x| x * pga / peak).collect())
}

/// Frequency (Hz) of DFT bin `k` of an `n`-point transform at sample step `dt`, folded so that
/// the bins above `n/2` carry their negative-frequency magnitude.
pub fn bin_frequency(k: usize, n: usize, dt: f64) -> f64 {
    k.min(n - k) as f64 / (n as f64 * dt)
}

/// Splits `a` at `f_split` (MODEL.md §4 step 4): FFT, keep the bins at or below `f_split` for the
/// low part and the others for the high part, IFFT both. No padding, no window; the bin at exactly
/// `f_split` goes to the low part. Both parts come from their own inverse transform, so that
/// `low + high = a` is a property of the partition (checked by the tests), not a definition.
///
/// Memory: one complex buffer of the record's length (16 bytes per sample) is transformed in
/// place twice; only the bins of the smaller part are set aside meanwhile (for a 15 Hz split of
/// a 500 Hz table signal, 6 % of them), rather than holding two full spectra. Records longer
/// than [`CACHED_PLAN_MAX`] are transformed with plans made for this call and dropped after it.
/// The two results are allocated before the buffers that die with the call, so that those are
/// freed from the top of the heap rather than leaving a hole under long-lived data.
pub fn fft_split(a: &[f64], dt: f64, f_split: f64) -> (Vec<f64>, Vec<f64>) {
    let n = a.len();
    let (mut first, mut second) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let (forward, inverse): (Box<dyn Fn(&mut [Complex<f64>])>, Box<dyn Fn(&mut [Complex<f64>])>) = if n <= CACHED_PLAN_MAX {
        (Box::new(crate::fft::forward), Box::new(crate::fft::inverse))
    } else {
        let mut planner = rustfft::FftPlanner::new();
        let (f, i) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
        (Box::new(move |b: &mut [Complex<f64>]| f.process(b)), Box::new(move |b: &mut [Complex<f64>]| i.process(b)))
    };
    let mut buf: Vec<Complex<f64>> = a.iter().map(|&x| Complex::new(x, 0.0)).collect();
    forward(&mut buf);
    // A relative tolerance keeps a bin that is f_split up to round-off in the low part.
    let edge = f_split * (1.0 + 1e-12);
    let is_low: Vec<bool> = (0..n).map(|k| bin_frequency(k, n, dt) <= edge).collect();
    let n_low = is_low.iter().filter(|&&l| l).count();
    // The part whose bins are fewer is set aside; the other is transformed first.
    let aside_is_low = n_low <= n - n_low;
    let aside: Vec<(usize, Complex<f64>)> = (0..n).filter(|&k| is_low[k] == aside_is_low).map(|k| (k, buf[k])).collect();
    drop(is_low);
    for &(k, _) in &aside {
        buf[k] = Complex::new(0.0, 0.0);
    }
    let scale = 1.0 / n as f64;
    let real = |buf: &mut Vec<Complex<f64>>, out: &mut Vec<f64>| {
        inverse(buf);
        out.extend(buf.iter().map(|c| c.re * scale));
    };
    real(&mut buf, &mut first);
    buf.fill(Complex::new(0.0, 0.0));
    for (k, c) in aside {
        buf[k] = c;
    }
    real(&mut buf, &mut second);
    if aside_is_low {
        (second, first)
    } else {
        (first, second)
    }
}

/// Longest record whose FFT plans the split leaves in the per-thread planner of `crate::fft`
/// for reuse. The plans of a length take about 32 bytes per sample (twiddles of the forward and
/// the inverse transform): kept for every length a thread ever saw, those of one 2²⁰-sample
/// record would pin 32 MiB for the life of the process, twice what the FMU instance itself
/// keeps. Planning costs about one transform (45 of 170 ms for a 2²⁰-point split); up to this
/// length the plans take at most 2 MiB and are kept (Bluestein plans of awkward lengths cost
/// more to make than to run).
pub const CACHED_PLAN_MAX: usize = 1 << 16;

/// Damping ratios of the two sections of a 4th-order Butterworth low-pass: `sin(π/8)`, `sin(3π/8)`.
pub const BUTTERWORTH4_ZETA: [f64; 2] = [0.382_683_432_365_089_8, 0.923_879_532_511_286_7];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_is_a_partition_of_the_spectrum() {
        let dt = 0.002;
        let n = 1000;
        // 5 Hz + 15 Hz (exactly a bin: k = 15·n·dt = 30) + 40 Hz.
        let a: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                (2.0 * std::f64::consts::PI * 5.0 * t).sin()
                    + 0.5 * (2.0 * std::f64::consts::PI * 15.0 * t).cos()
                    + 0.25 * (2.0 * std::f64::consts::PI * 40.0 * t).sin()
            })
            .collect();
        let (low, high) = fft_split(&a, dt, 15.0);
        for k in 0..n {
            let t = k as f64 * dt;
            let want_low = (2.0 * std::f64::consts::PI * 5.0 * t).sin() + 0.5 * (2.0 * std::f64::consts::PI * 15.0 * t).cos();
            assert!((low[k] - want_low).abs() < 1e-12);
            assert!((low[k] + high[k] - a[k]).abs() < 1e-12);
        }
    }

    #[test]
    fn pga_scaling() {
        let a = vec![0.1, -0.4, 0.2];
        let s = scale_to_pga(&a, 8.0).unwrap();
        assert_eq!(s.iter().fold(0.0f64, |m, x| m.max(x.abs())), 8.0);
        assert_eq!(scale_to_pga(&a, 0.0).unwrap(), a);
        assert!(scale_to_pga(&[0.0, 0.0], 8.0).is_none());
    }

    #[test]
    fn bad_signal_parameters() {
        for p in [
            SignalParams { pga: -1.0, ..Default::default() },
            SignalParams { compression: 0.5, ..Default::default() },
            SignalParams { f_split: 0.0, ..Default::default() },
            SignalParams { f_split: f64::NAN, ..Default::default() },
        ] {
            assert!(p.validate().is_err());
        }
    }
}
