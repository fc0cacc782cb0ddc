//! Tracking and demand metrics (docs/MODEL.md §6), and the laboratory tracking metrics labs report
//! beside them: delay, delay-aligned NRMSE, correlation coefficient, PGA error (the response
//! spectra are in [`crate::spectrum`]).
//!
//! ```
//! use dlst::metrics::{advance, aligned_nrmse, delay, frequency_domain_error, nrmse};
//!
//! let record = dlst::synthetic::default_record();
//! let (target, dt) = (&record.accel, record.dt);
//! // The same motion 2.5 samples late: a large NRMSE, a small amplitude error E, the delay found,
//! // and no error left once the delay is taken out.
//! let late = advance(target, -2.5);
//! assert!(nrmse(&late, target) > 0.1);
//! assert!(frequency_domain_error(&late, target) < 0.01);
//! let tau = delay(&late, target, dt);
//! assert!((tau - 2.5 * dt).abs() < 0.01 * dt);
//! assert!(aligned_nrmse(&late, target, dt, tau) < 0.01);
//! ```

use rustfft::num_complex::Complex;
use std::f64::consts::PI;

/// Single-sided DFT magnitudes `|X_k|`, `k = 0 … N/2` (unnormalised).
pub fn dft_magnitudes(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let mut buf: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v, 0.0)).collect();
    crate::fft::forward(&mut buf);
    buf.truncate(n / 2 + 1);
    buf.iter().map(|c| c.norm()).collect()
}

/// The paper's frequency-domain RMS error (docs/MODEL.md §6):
/// `E = sqrt(mean_k (|A_k| − |A_rk|)²) / max_k |A_rk|` over single-sided DFT magnitudes of
/// equal-length signals. Returns NaN for an empty or all-zero reference.
pub fn frequency_domain_error(a: &[f64], a_ref: &[f64]) -> f64 {
    assert_eq!(a.len(), a_ref.len(), "E compares signals of equal length");
    e_of_magnitudes(&dft_magnitudes(a), &dft_magnitudes(a_ref))
}

/// E from the DFT magnitudes of the signal, `m`, and of the reference, `mr`.
fn e_of_magnitudes(m: &[f64], mr: &[f64]) -> f64 {
    let peak = mr.iter().fold(0.0f64, |p, v| p.max(*v));
    let mean_sq = m.iter().zip(mr).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / m.len() as f64;
    if peak > 0.0 {
        mean_sq.sqrt() / peak
    } else {
        f64::NAN
    }
}

/// Normalised time-domain RMS error `sqrt(Σ(a − a_r)² / Σ a_r²)` (docs/MODEL.md §6).
pub fn nrmse(a: &[f64], a_ref: &[f64]) -> f64 {
    assert_eq!(a.len(), a_ref.len(), "NRMSE compares signals of equal length");
    let num: f64 = a.iter().zip(a_ref).map(|(x, y)| (x - y).powi(2)).sum();
    let den: f64 = a_ref.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

/// `max |x|`.
pub fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |p, v| p.max(v.abs()))
}

/// `max |a − a_r|`.
pub fn peak_error(a: &[f64], a_ref: &[f64]) -> f64 {
    a.iter().zip(a_ref).fold(0.0f64, |p, (x, y)| p.max((x - y).abs()))
}

/// Single-sided amplitude spectrum of `x` sampled at `dt`: frequencies (Hz) and amplitudes
/// `2·|X_k|/N` (the DC and Nyquist bins `|X_k|/N`), so a sine of amplitude `F` shows as `F`
/// (the force spectra of the paper's Figs. 11 and 13).
pub fn amplitude_spectrum(x: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    let mags = dft_magnitudes(x);
    let freq = (0..mags.len()).map(|k| k as f64 / (n as f64 * dt)).collect();
    let amp = mags
        .iter()
        .enumerate()
        .map(|(k, m)| if k == 0 || 2 * k == n { m / n as f64 } else { 2.0 * m / n as f64 })
        .collect();
    (freq, amp)
}

/// Length of the zero-padded transforms of the delay metrics: at least `2n` (a linear, not
/// circular, correlation at every lag), a power of two.
fn padded_len(n: usize) -> usize {
    (2 * n).next_power_of_two()
}

/// The DFT of `x` zero-padded to `m` points.
fn padded_spectrum(x: &[f64], m: usize) -> Vec<Complex<f64>> {
    let mut buf = vec![Complex::new(0.0, 0.0); m];
    buf.iter_mut().zip(x).for_each(|(b, &v)| b.re = v);
    crate::fft::forward(&mut buf);
    buf
}

/// The inverse DFT (normalised) of `spec`, in place.
fn inverse(spec: &mut [Complex<f64>]) {
    spec.iter_mut().for_each(|c| *c = c.conj());
    crate::fft::forward(spec);
    let m = spec.len() as f64;
    spec.iter_mut().for_each(|c| *c = c.conj() / m);
}

/// Signed frequency index of bin `j` of an `m`-point DFT.
fn signed(j: usize, m: usize) -> f64 {
    if 2 * j <= m {
        j as f64
    } else {
        j as f64 - m as f64
    }
}

/// The delay `τ` (s) of `a` against `a_ref`: the lag of the peak of their cross-correlation,
/// `a(t) ≈ a_ref(t − τ)` (`τ > 0` when `a` lags behind). The integer-lag peak is refined to a
/// fraction of a sample by Newton steps on the band-limited (trigonometric) interpolation of the
/// cross-correlation, because a TVC's delay is a few samples and half a sample at 20 Hz is
/// already a 6 % amplitude error. NaN for empty or all-zero signals.
pub fn delay(a: &[f64], a_ref: &[f64], dt: f64) -> f64 {
    assert_eq!(a.len(), a_ref.len(), "the delay compares signals of equal length");
    Tracking::new(a_ref, dt).delay_of(a, &padded_spectrum(a, padded_len(a.len())))
}

/// Comparisons of several signals with one reference (the runs of a drive iteration): the
/// reference's transforms are made once, and each signal's padded DFT serves both its delay
/// and its delay-aligned NRMSE.
#[derive(Clone, Debug)]
pub struct Tracking<'a> {
    reference: &'a [f64],
    dt: f64,
    /// The reference's DFT zero-padded to [`padded_len`].
    padded: Vec<Complex<f64>>,
    /// Its unpadded single-sided DFT magnitudes (for E).
    magnitudes: Vec<f64>,
}

impl<'a> Tracking<'a> {
    /// Comparisons with `reference`, sampled every `dt`.
    pub fn new(reference: &'a [f64], dt: f64) -> Self {
        let padded = padded_spectrum(reference, padded_len(reference.len()));
        Tracking { reference, dt, padded, magnitudes: Vec::new() }
    }

    /// Also ready for [`Self::frequency_domain_error`].
    pub fn with_magnitudes(mut self) -> Self {
        self.magnitudes = dft_magnitudes(self.reference);
        self
    }

    /// The paper's E of `a` ([`frequency_domain_error`]); needs [`Self::with_magnitudes`].
    pub fn frequency_domain_error(&self, a: &[f64]) -> f64 {
        assert_eq!(a.len(), self.reference.len(), "E compares signals of equal length");
        assert_eq!(self.magnitudes.len(), a.len() / 2 + 1, "Tracking::with_magnitudes first");
        e_of_magnitudes(&dft_magnitudes(a), &self.magnitudes)
    }

    /// `(τ, delay-aligned NRMSE)` of `a` ([`delay`], [`aligned_nrmse`]).
    pub fn delay_and_aligned_nrmse(&self, a: &[f64]) -> (f64, f64) {
        assert_eq!(a.len(), self.reference.len(), "the delay compares signals of equal length");
        let spectrum = padded_spectrum(a, self.padded.len());
        let tau = self.delay_of(a, &spectrum);
        (tau, aligned(spectrum, a.len(), self.reference, tau / self.dt))
    }

    /// The delay of `a`, whose padded DFT is `sa`.
    fn delay_of(&self, a: &[f64], sa: &[Complex<f64>]) -> f64 {
        let n = a.len();
        if n == 0 || peak(a) == 0.0 || peak(self.reference) == 0.0 {
            return f64::NAN;
        }
        let m = sa.len();
        // P_j = conj(R_j)·A_j: its inverse DFT is c[l] = Σ_k a_ref[k]·a[k + l].
        let p: Vec<Complex<f64>> = sa.iter().zip(&self.padded).map(|(x, r)| r.conj() * x).collect();
        let mut c = p.clone();
        inverse(&mut c);
        let lag = |j: usize| signed(j, m);
        let (best, _) = c
            .iter()
            .enumerate()
            .filter(|(j, _)| lag(*j).abs() < n as f64)
            .fold((0, f64::NEG_INFINITY), |(bj, bv), (j, v)| if v.re > bv { (j, v.re) } else { (bj, bv) });
        // Derivatives of c(l) = (1/m) Σ_j P_j·e^{iθ_j·l}, θ_j = 2π·j/m (signed j). The signals are
        // real, so P_{m−j} = conj(P_j) and the sum is twice the real part over j = 1 … m/2 − 1 (the
        // DC bin adds nothing to the derivatives; the Nyquist bin's phase is undefined and left
        // out). The phasors e^{iθ_j·l} are rotated bin by bin, renormalised every 256 bins.
        let derivatives = |l: f64| {
            let (mut d1, mut d2) = (0.0, 0.0);
            let step = Complex::from_polar(1.0, 2.0 * PI * l / m as f64);
            let mut z = step;
            for (j, pj) in p.iter().enumerate().take(m / 2).skip(1) {
                let th = 2.0 * PI * j as f64 / m as f64;
                let e = z * pj;
                d1 -= 2.0 * th * e.im;
                d2 -= 2.0 * th * th * e.re;
                z *= step;
                if j % 256 == 0 {
                    z /= z.norm();
                }
            }
            (d1, d2)
        };
        let l0 = lag(best);
        let mut l = l0;
        for _ in 0..6 {
            let (d1, d2) = derivatives(l);
            if d2.is_nan() || d2 >= 0.0 {
                break;
            }
            let step = (-d1 / d2).clamp(-0.5, 0.5);
            l = (l + step).clamp(l0 - 1.0, l0 + 1.0);
            if step.abs() < 1e-9 {
                break;
            }
        }
        l * self.dt
    }
}

/// `a` advanced by `shift` samples (may be fractional): `a(t + shift·dt)`, by a phase ramp on
/// its zero-padded DFT (band-limited interpolation; no wrap-around within the record).
pub fn advance(a: &[f64], shift: f64) -> Vec<f64> {
    let n = a.len();
    if n == 0 {
        return Vec::new();
    }
    advanced(padded_spectrum(a, padded_len(n)), n, shift)
}

/// The first `n` samples of the signal whose padded DFT is `s`, advanced by `shift` samples.
fn advanced(mut s: Vec<Complex<f64>>, n: usize, shift: f64) -> Vec<f64> {
    let m = s.len();
    // Bin j turns by e^{iθ_j·shift}, θ_j = 2π·j/m, bin m − j by its conjugate. The phasor is
    // rotated bin by bin and set exactly every 256 bins (a sine and cosine per bin cost more
    // than the transforms).
    let angle = |j: usize| 2.0 * PI * j as f64 * shift / m as f64;
    let step = Complex::from_polar(1.0, angle(1));
    let mut z = Complex::new(1.0, 0.0);
    for j in 0..=m / 2 {
        if j % 256 == 0 {
            z = Complex::from_polar(1.0, angle(j));
        }
        if 2 * j == m {
            // The Nyquist bin of a real signal has no defined phase: keep it real.
            s[j] = Complex::new(s[j].re * z.re, 0.0);
        } else {
            s[j] *= z;
            if j > 0 {
                s[m - j] *= z.conj();
            }
        }
        z *= step;
    }
    inverse(&mut s);
    s.truncate(n);
    s.iter().map(|c| c.re).collect()
}

/// The NRMSE of `a` against `a_ref` after `a` is moved back by its delay `tau` (s), over the
/// samples where both exist (the first or last `|τ|/dt` are left out): the error that is not delay.
pub fn aligned_nrmse(a: &[f64], a_ref: &[f64], dt: f64, tau: f64) -> f64 {
    assert_eq!(a.len(), a_ref.len(), "NRMSE compares signals of equal length");
    if !tau.is_finite() || a.is_empty() {
        return f64::NAN;
    }
    aligned(padded_spectrum(a, padded_len(a.len())), a.len(), a_ref, tau / dt)
}

/// The aligned NRMSE of the `n`-sample signal whose padded DFT is `s`, late by `shift` samples.
fn aligned(s: Vec<Complex<f64>>, n: usize, a_ref: &[f64], shift: f64) -> f64 {
    if !shift.is_finite() {
        return f64::NAN;
    }
    let cut = shift.abs().ceil() as usize;
    if cut >= n {
        return f64::NAN;
    }
    let aligned = advanced(s, n, shift);
    let range = if shift >= 0.0 { 0..n - cut } else { cut..n };
    nrmse(&aligned[range.clone()], &a_ref[range])
}

/// Pearson correlation coefficient of `a` and `a_ref` (no shift).
pub fn correlation(a: &[f64], a_ref: &[f64]) -> f64 {
    assert_eq!(a.len(), a_ref.len(), "the correlation compares signals of equal length");
    let n = a.len() as f64;
    let (ma, mr) = (a.iter().sum::<f64>() / n, a_ref.iter().sum::<f64>() / n);
    let (mut sar, mut saa, mut srr) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(a_ref) {
        let (dx, dy) = (x - ma, y - mr);
        sar += dx * dy;
        saa += dx * dx;
        srr += dy * dy;
    }
    sar / (saa * srr).sqrt()
}

/// Relative PGA error `(max|a| − max|a_ref|) / max|a_ref|` (signed: > 0 overshoots).
pub fn pga_error(a: &[f64], a_ref: &[f64]) -> f64 {
    let r = peak(a_ref);
    (peak(a) - r) / r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_of_known_signals() {
        let n = 400;
        let dt = 0.01;
        let r: Vec<f64> = (0..n).map(|k| (2.0 * std::f64::consts::PI * 5.0 * k as f64 * dt).sin()).collect();
        assert_eq!(frequency_domain_error(&r, &r), 0.0);
        let half: Vec<f64> = r.iter().map(|v| 0.5 * v).collect();
        // One bin of n/2+1 differs by half the peak: E = 0.5/sqrt(n/2+1).
        let e = frequency_domain_error(&half, &r);
        assert!((e - 0.5 / ((n / 2 + 1) as f64).sqrt()).abs() < 1e-12);
        assert!((nrmse(&half, &r) - 0.5).abs() < 1e-12);
        let (f, a) = amplitude_spectrum(&r, dt);
        let k = a.iter().enumerate().max_by(|x, y| x.1.total_cmp(y.1)).unwrap().0;
        assert!((f[k] - 5.0).abs() < 1e-12 && (a[k] - 1.0).abs() < 1e-12);
        assert!((peak(&r) - 1.0).abs() < 1e-3);
        assert!((peak_error(&half, &r) - peak(&r) / 2.0).abs() < 1e-15);
    }

    /// A known shift of a broadband signal (whole and fractional samples, both directions) is
    /// recovered, and the aligned NRMSE of a pure delay is round-off.
    #[test]
    fn delay_recovers_a_known_shift() {
        let n = 3000;
        let dt = 0.002;
        // A smooth, broadband reference: a sum of incommensurate sines under a window.
        let x = |t: f64| {
            let w = (PI * t / (n as f64 * dt)).sin().powi(2);
            w * [1.3, 4.7, 11.1, 23.9, 41.3]
                .iter()
                .enumerate()
                .map(|(i, f)| (2.0 * PI * f * t + i as f64).sin())
                .sum::<f64>()
        };
        let r: Vec<f64> = (0..n).map(|k| x(k as f64 * dt)).collect();
        for tau in [0.0, 0.006, 0.0071, -0.0043, 0.0333] {
            let a: Vec<f64> = (0..n).map(|k| x(k as f64 * dt - tau)).collect();
            let est = delay(&a, &r, dt);
            assert!((est - tau).abs() < 1e-3 * dt, "τ = {tau}: estimated {est}");
            let e = aligned_nrmse(&a, &r, dt, est);
            assert!(e < 1e-4, "τ = {tau}: aligned NRMSE {e}");
            if tau != 0.0 {
                assert!(nrmse(&a, &r) > 100.0 * e);
            }
        }
        assert!((correlation(&r, &r) - 1.0).abs() < 1e-12);
        let neg: Vec<f64> = r.iter().map(|v| -2.0 * v).collect();
        assert!((correlation(&neg, &r) + 1.0).abs() < 1e-12);
        assert!((pga_error(&neg, &r) - 1.0).abs() < 1e-12);
    }
}
