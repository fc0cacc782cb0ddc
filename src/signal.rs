//! Reference-signal processing (MODEL.md §4): PGA scaling, time compression, the FFT split and
//! the causal complementary split used when the reference is streamed.

use crate::records::Record;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::fmt;
use std::sync::Arc;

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
        let (dt, a) = table_samples(record.clone(), p)?;
        let (low, high) = split(a.clone(), dt, p.f_split);
        Ok(Reference { dt, a, low, high })
    }

    /// Table-time duration `N·dt` (s).
    pub fn duration(&self) -> f64 {
        self.a.len() as f64 * self.dt
    }
}

/// The two parts of a [`Reference`] without the scaled record: all that a simulation reads.
#[derive(Clone, Debug, PartialEq)]
pub struct Parts {
    pub dt: f64,
    pub low: Vec<f64>,
    pub high: Vec<f64>,
}

impl Parts {
    /// The parts of [`Reference::from_record`] (the same numbers), consuming the record: its
    /// samples are scaled and transformed in their own buffer, which becomes one of the parts,
    /// so that the record is never copied (see the memory notes of [`fft_split`]).
    pub fn from_record(record: Record, p: &SignalParams) -> Result<Self, SignalError> {
        let (dt, a) = table_samples(record, p)?;
        let (low, high) = split(a, dt, p.f_split);
        Ok(Parts { dt, low, high })
    }

    /// Table-time duration `N·dt` (s).
    pub fn duration(&self) -> f64 {
        self.low.len() as f64 * self.dt
    }
}

/// MODEL.md §4 steps 2–3 after checking `p` and the record: the table time step, and the
/// record's samples scaled in place.
fn table_samples(record: Record, p: &SignalParams) -> Result<(f64, Vec<f64>), SignalError> {
    p.validate()?;
    if record.accel.len() < 2 || !(record.dt.is_finite() && record.dt > 0.0) {
        return Err(SignalError(format!("record {} has fewer than 2 samples or no valid dt", record.name)));
    }
    let mut a = record.accel;
    if !scale_in_place(&mut a, p.pga) {
        return Err(SignalError(format!("record {} is all zero: cannot scale to a PGA", record.name)));
    }
    Ok((record.dt / p.compression, a))
}

/// Scales `a` so that `max|a| = pga`; `pga = 0` returns it unscaled. `None` for an all-zero record.
pub fn scale_to_pga(a: &[f64], pga: f64) -> Option<Vec<f64>> {
    let mut a = a.to_vec();
    scale_in_place(&mut a, pga).then_some(a)
}

/// [`scale_to_pga`] in place; `false` (and `a` unchanged) for an all-zero record.
fn scale_in_place(a: &mut [f64], pga: f64) -> bool {
    if pga == 0.0 {
        return true;
    }
    let peak = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if peak > 0.0 {
        a.iter_mut().for_each(|x| *x = *x * pga / peak);
    }
    peak > 0.0
}

/// Frequency (Hz) of DFT bin `k` of an `n`-point transform at sample step `dt`, folded so that
/// the bins above `n/2` carry their negative-frequency magnitude.
pub fn bin_frequency(k: usize, n: usize, dt: f64) -> f64 {
    k.min(n - k) as f64 / (n as f64 * dt)
}

const ZERO: Complex<f64> = Complex::new(0.0, 0.0);

/// Splits `a` at `f_split` (MODEL.md §4 step 4): FFT, keep the bins at or below `f_split` for the
/// low part and the others for the high part, IFFT both. No padding, no window; the bin at exactly
/// `f_split` goes to the low part. Both parts come from inverse transforms of their own bins (for
/// odd lengths the real and imaginary parts of one), so that `low + high = a` is a property of
/// the partition (checked by the tests), not a definition.
///
/// Memory (`n` samples, even): a copy of the record is transformed in its own buffer, which
/// becomes one of the parts, and a half spectrum (`n/2 + 1` complex: the record's size) is the
/// only other large buffer; the bins of the smaller part are set aside meanwhile (for a 15 Hz
/// split of a 500 Hz table signal, 6 % of them). The transforms are real ([`RealDft`]): one
/// complex plan of `n/2` points, the record's size again, serves all three, out of place (no
/// scratch). The peak is thus 4 × the record's size (the two parts, the spectrum, the plan;
/// 32.5 MiB at 2²⁰ samples) on top of the record the caller keeps; [`Parts::from_record`]
/// splits the record itself, so that its peak is just that. Odd lengths take two complex
/// transforms of `n` points instead ([`split_odd`]). Records longer than [`CACHED_PLAN_MAX`] are
/// transformed with a plan made for this call and dropped after it.
/// The second part is allocated before the buffers that die with the call, so that those are
/// freed from the top of the heap rather than leaving a hole under long-lived data.
pub fn fft_split(a: &[f64], dt: f64, f_split: f64) -> (Vec<f64>, Vec<f64>) {
    split(a.to_vec(), dt, f_split)
}

/// Bins with a frequency up to this are in the low part: a relative tolerance keeps a bin that
/// is `f_split` up to round-off there.
fn edge(f_split: f64) -> f64 {
    f_split * (1.0 + 1e-12)
}

/// The forward FFT plan of `len` points: the per-thread cached one up to [`CACHED_PLAN_MAX`].
fn forward_plan(len: usize) -> Arc<dyn Fft<f64>> {
    if len <= CACHED_PLAN_MAX {
        crate::fft::plan(len)
    } else {
        FftPlanner::new().plan_fft_forward(len)
    }
}

/// [`fft_split`] of an owned record, whose buffer becomes one of the parts.
fn split(mut a: Vec<f64>, dt: f64, f_split: f64) -> (Vec<f64>, Vec<f64>) {
    let n = a.len();
    if n % 2 == 1 {
        return split_odd(a, dt, f_split);
    }
    let mut second = vec![0.0; n];
    let mut dft = RealDft::new(n);
    let mut spectrum = vec![ZERO; n / 2 + 1];
    dft.forward(&mut a, &mut spectrum);
    let edge = edge(f_split);
    let n_low = (0..spectrum.len()).take_while(|&k| bin_frequency(k, n, dt) <= edge).count();
    // The part whose bins are fewer is set aside; the other is transformed first, into `a`.
    let aside_is_low = 2 * n_low <= spectrum.len();
    let aside_bins = if aside_is_low { 0..n_low } else { n_low..spectrum.len() };
    let aside = spectrum[aside_bins.clone()].to_vec();
    spectrum[aside_bins.clone()].fill(ZERO);
    dft.inverse(&mut spectrum, &mut a);
    spectrum.fill(ZERO);
    spectrum[aside_bins].copy_from_slice(&aside);
    drop(aside);
    dft.inverse(&mut spectrum, &mut second);
    if aside_is_low {
        (second, a)
    } else {
        (a, second)
    }
}

/// [`split`] of an odd number of samples, which cannot be packed in pairs: one complex transform
/// forward and one back for both parts at once. With `X` the spectrum of `a` and `L`, `H` those
/// of the parts (each `X` on its bins, zero elsewhere, and Hermitian), `L + i·H` is `X` with its
/// high bins multiplied by `i`, and its inverse transform is `low + i·high`. The inverse is the
/// forward transform of the conjugate, conjugated.
fn split_odd(mut a: Vec<f64>, dt: f64, f_split: f64) -> (Vec<f64>, Vec<f64>) {
    let n = a.len();
    let mut high = vec![0.0; n];
    let fft = forward_plan(n);
    let mut scratch = vec![ZERO; fft.get_inplace_scratch_len()];
    let mut z: Vec<_> = a.iter().map(|&v| Complex::new(v, 0.0)).collect();
    fft.process_with_scratch(&mut z, &mut scratch);
    let edge = edge(f_split);
    for (k, v) in z.iter_mut().enumerate() {
        // conj(X) on a low bin, conj(i·X) = (−Im X, −Re X) on a high one.
        *v = if bin_frequency(k, n, dt) <= edge { v.conj() } else { Complex::new(-v.im, -v.re) };
    }
    fft.process_with_scratch(&mut z, &mut scratch);
    let scale = 1.0 / n as f64;
    for ((l, h), c) in a.iter_mut().zip(&mut high).zip(&z) {
        (*l, *h) = (c.re * scale, -c.im * scale);
    }
    (a, high)
}

/// Real DFTs of one even length `n` by one forward complex FFT plan of `n/2` points, which
/// transforms the samples packed in pairs, `z[m] = x[2m] + i·x[2m+1]`; the half spectrum follows
/// from `Z[k]` and `Z[n/2 − k]` (half the work and the memory of a complex transform of the
/// record). An inverse is the forward transform of the conjugate, conjugated, so that the one
/// plan serves both directions.
struct RealDft {
    n: usize,
    fft: Arc<dyn Fft<f64>>,
    scratch: Vec<Complex<f64>>,
    twiddles: Twiddles,
}

impl RealDft {
    fn new(n: usize) -> Self {
        assert!(n % 2 == 0, "RealDft of an odd length {n}");
        let fft = forward_plan(n / 2);
        RealDft { n, scratch: vec![ZERO; fft.get_outofplace_scratch_len()], fft, twiddles: Twiddles::new(n) }
    }

    /// The half spectrum `X[0 ..= n/2]` of `x` (unnormalised) into `spectrum`; `x` is overwritten.
    fn forward(&mut self, x: &mut [f64], spectrum: &mut [Complex<f64>]) {
        let half = self.n / 2;
        self.fft.process_outofplace_with_scratch(as_complex(x), &mut spectrum[..half], &mut self.scratch);
        // With E, O the spectra of the even and odd samples: Z[k] = E[k] + i·O[k] and
        // conj Z[half − k] = E[k] − i·O[k] (Z[half] = Z[0]); X[k] = E[k] + w^k·O[k] and
        // X[half − k] = conj(E[k] − w^k·O[k]), w = e^{−2πi/n}.
        for k in 0..=half / 2 {
            let j = half - k;
            let (zk, zj) = (spectrum[k], spectrum[if k == 0 { 0 } else { j }]);
            let even = (zk + zj.conj()) * 0.5;
            let odd = (zk - zj.conj()) * Complex::new(0.0, -0.5);
            let t = self.twiddles.get(k) * odd;
            spectrum[k] = even + t;
            spectrum[j] = (even - t).conj();
        }
    }

    /// `x` (normalised) from its half spectrum `X[0 ..= n/2]`; `spectrum` is overwritten.
    fn inverse(&mut self, spectrum: &mut [Complex<f64>], x: &mut [f64]) {
        let scale = 1.0 / self.n as f64;
        let half = self.n / 2;
        // The packed spectrum 2·Z[k] = s + i·d (the inverse of the forward step's relations),
        // and 2·Z[half − k] = conj s + i·conj d; written conjugated.
        for k in 0..=half / 2 {
            let j = half - k;
            let (xk, xj) = (spectrum[k], spectrum[j]);
            let s = xk + xj.conj();
            let d = (xk - xj.conj()) * self.twiddles.get(k).conj();
            let i_d = Complex::new(-d.im, d.re);
            spectrum[k] = (s + i_d).conj();
            spectrum[j] = s - i_d;
        }
        self.fft.process_outofplace_with_scratch(&mut spectrum[..half], as_complex(x), &mut self.scratch);
        // x[2m] + i·x[2m+1] = conj(result[m]) / n (the 1/2 of Z folded in).
        for pair in x.chunks_exact_mut(2) {
            pair[0] *= scale;
            pair[1] *= -scale;
        }
    }
}

/// `x` as the complex numbers `x[2m] + i·x[2m+1]`, in place (`x.len()` even).
fn as_complex(x: &mut [f64]) -> &mut [Complex<f64>] {
    // SAFETY: `Complex<f64>` is `#[repr(C)]` with fields `re`, `im` (num-complex documents it
    // as layout-compatible with `[f64; 2]`): same alignment as f64, twice the size; the slice
    // borrows `x` mutably for its whole lifetime.
    unsafe { std::slice::from_raw_parts_mut(x.as_mut_ptr().cast(), x.len() / 2) }
}

/// `w^k = e^{−2πik/n}` for `k ≤ n/4` as the product of a coarse and a fine table entry (about
/// `√n` entries rather than `n/4`: 4 MiB less at 2²⁰ samples; within 2 ulp of `sin_cos`).
struct Twiddles {
    bits: u32,
    fine: Vec<Complex<f64>>,
    coarse: Vec<Complex<f64>>,
}

impl Twiddles {
    fn new(n: usize) -> Self {
        let quarter = n / 4;
        let bits = (usize::BITS - quarter.leading_zeros()).div_ceil(2);
        let w = |k: usize| {
            let (s, c) = (-2.0 * std::f64::consts::PI * k as f64 / n as f64).sin_cos();
            Complex::new(c, s)
        };
        let fine = (0..1 << bits).map(w).collect();
        let coarse = (0..=quarter >> bits).map(|i| w(i << bits)).collect();
        Twiddles { bits, fine, coarse }
    }

    fn get(&self, k: usize) -> Complex<f64> {
        self.coarse[k >> self.bits] * self.fine[k & ((1 << self.bits) - 1)]
    }
}

/// Longest record whose FFT plan the split leaves in the per-thread planner of `crate::fft`
/// for reuse. The plan of a record takes about 8 bytes per sample (the twiddles of `n/2`
/// points; 16 for odd lengths): kept for every length a thread ever saw, that of one
/// 2²⁰-sample record would pin 8 MiB for the life of the process, half of what the FMU
/// instance itself keeps. Planning costs about one transform; up to this length the plans take
/// at most 1 MiB and are kept (Bluestein plans of awkward lengths cost more to make than to run).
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

    /// The packed real transforms equal a direct DFT, forward and back (with `n/2` odd and even,
    /// and a non-power of two, incl. the shortest).
    #[test]
    fn real_dft_is_the_dft() {
        for n in [2usize, 6, 8, 30, 64, 1000] {
            let x: Vec<f64> = (0..n).map(|k| ((k * 7919) % 113) as f64 / 50.0 - 1.0).collect();
            let mut dft = RealDft::new(n);
            let (mut work, mut spectrum) = (x.clone(), vec![ZERO; n / 2 + 1]);
            dft.forward(&mut work, &mut spectrum);
            let scale: f64 = x.iter().map(|v| v.abs()).sum();
            for (k, got) in spectrum.iter().enumerate() {
                let want: Complex<f64> = x
                    .iter()
                    .enumerate()
                    .map(|(j, &v)| v * Complex::from_polar(1.0, -2.0 * std::f64::consts::PI * (j * k % n) as f64 / n as f64))
                    .sum();
                assert!((got - want).norm() < 1e-13 * scale, "n = {n}, bin {k}: {got} vs {want}");
            }
            let mut back = vec![0.0; n];
            dft.inverse(&mut spectrum, &mut back);
            for (b, v) in back.iter().zip(&x) {
                assert!((b - v).abs() < 1e-14, "n = {n}: {b} vs {v}");
            }
        }
    }

    /// Both paths of the split (packed real transforms for even lengths, one complex transform
    /// each way for odd ones) equal the definition evaluated directly: a DFT, the bins at or
    /// below `f_split` for the low part and the rest for the high part, an inverse DFT of each.
    #[test]
    fn split_is_the_direct_definition_for_odd_and_even_lengths() {
        let dt = 0.002;
        for n in [3usize, 7, 8, 301, 998, 999] {
            let a: Vec<f64> = (0..n).map(|k| ((k * 7919) % 113) as f64 / 50.0 - 1.0).collect();
            let w = |jk: usize| Complex::from_polar(1.0, -2.0 * std::f64::consts::PI * (jk % n) as f64 / n as f64);
            let x: Vec<Complex<f64>> = (0..n).map(|k| a.iter().enumerate().map(|(j, &v)| v * w(j * k)).sum()).collect();
            let part = |low: bool| -> Vec<f64> {
                (0..n)
                    .map(|j| {
                        let bins = (0..n).filter(|&k| (bin_frequency(k, n, dt) <= 15.0) == low);
                        bins.map(|k| x[k] * w(j * k).conj()).sum::<Complex<f64>>().re / n as f64
                    })
                    .collect()
            };
            let (low, high) = fft_split(&a, dt, 15.0);
            for (got, want) in [(&low, part(true)), (&high, part(false))] {
                for (g, w) in got.iter().zip(&want) {
                    assert!((g - w).abs() < 1e-12, "n = {n}: {g} vs {w}");
                }
            }
            for k in 0..n {
                assert!((low[k] + high[k] - a[k]).abs() < 1e-13, "n = {n}");
            }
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
