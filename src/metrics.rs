//! Tracking and demand metrics (MODEL.md §6).

use rustfft::num_complex::Complex;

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

/// The paper's frequency-domain RMS error (MODEL.md §6):
/// `E = sqrt(mean_k (|A_k| − |A_rk|)²) / max_k |A_rk|` over single-sided DFT magnitudes of
/// equal-length signals. Returns NaN for an empty or all-zero reference.
pub fn frequency_domain_error(a: &[f64], a_ref: &[f64]) -> f64 {
    assert_eq!(a.len(), a_ref.len(), "E compares signals of equal length");
    let (m, mr) = (dft_magnitudes(a), dft_magnitudes(a_ref));
    let peak = mr.iter().fold(0.0f64, |p, v| p.max(*v));
    let mean_sq = m.iter().zip(&mr).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / m.len() as f64;
    if peak > 0.0 {
        mean_sq.sqrt() / peak
    } else {
        f64::NAN
    }
}

/// Normalised time-domain RMS error `sqrt(Σ(a − a_r)² / Σ a_r²)` (MODEL.md §6).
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
}
