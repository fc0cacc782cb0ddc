//! Offline drive iteration: the signal fed to the table's controller (the *drive*) is corrected,
//! run after run, until the achieved table acceleration matches the target — what labs do
//! before a test (MTS online/offline iteration; transfer-function iteration, Spencer & Yang 1998).
//!
//! With `H` the frequency response from drive to achieved acceleration, identified from a noise
//! run ([`crate::identify`]), the drive starts as the target, `D₀ = T`, and each run's error
//! corrects it through a regularised inverse of `H`:
//!
//! ```text
//! D_{k+1} = D_k + g · IFFT( W · FFT(T − R_k) ),   W = conj(H) / (|H|² + ε·max|H|²)
//! ```
//!
//! With an exact `H` on a linear table the error falls by `(1 − g)` per iteration. The table is
//! anything that plays a drive ([`Table`]): the Rust model, the nonlinear one, an FMU through
//! Python, a real table. Content the table cannot follow — below `band.0` (the signal
//! generator's corner), where `|H|² < ε·max|H|²` (above the loop's bandwidth), where the
//! coherence is poor, or outside the identified band — is left out of the correction, so the
//! drive does not grow there, and is measured instead ([`Unreachable`]): it bounds the error.
//!
//! ```
//! use dlst::identify::FrequencyResponse;
//! use dlst::iterate::{iterate, Played, Settings};
//! use rustfft::num_complex::Complex;
//! // A "table" that halves and delays its drive by one sample, and the H a lab would identify.
//! let dt = 0.01;
//! let f: Vec<f64> = (0..=64).map(|k| k as f64 / (128.0 * dt)).collect();
//! let h = f.iter().map(|f| Complex::from_polar(0.5, -2.0 * std::f64::consts::PI * f * dt)).collect();
//! let response = FrequencyResponse { f, h, coherence: vec![1.0; 65] };
//! let mut table = |d: &[f64]| -> Result<Played, String> {
//!     let achieved = (0..d.len()).map(|k| if k > 0 { 0.5 * d[k - 1] } else { 0.0 }).collect();
//!     Ok(Played { achieved, capacities: vec![] })
//! };
//! let target: Vec<f64> = (0..500).map(|k| (0.05 * k as f64).sin() * (k as f64 / 500.0 * 3.1416).sin()).collect();
//! let settings = Settings { band: (0.2, 50.0), ..Settings::default() };
//! let out = iterate(&mut table, &target, dt, &response, &settings).unwrap();
//! assert!(out.rows[out.best].nrmse < 1e-2 * out.rows[0].nrmse);
//! ```

use crate::capacity::demand_text;
use crate::identify::FrequencyResponse;
use crate::metrics::{dft_magnitudes, nrmse, peak_error, Tracking};
use rustfft::num_complex::Complex;
use std::fmt;

/// One capacity of the table and how much of it a run used.
#[derive(Clone, Debug, PartialEq)]
pub struct CapacityUse {
    /// What is limited, e.g. `upper.stroke` or `lower.F`.
    pub name: String,
    /// Unit of `peak` and `capacity` (SI).
    pub unit: String,
    /// Largest demand over the run.
    pub peak: f64,
    pub capacity: f64,
}

impl CapacityUse {
    /// `peak / capacity` (1 = all of it).
    pub fn ratio(&self) -> f64 {
        self.peak / self.capacity
    }
}

impl fmt::Display for CapacityUse {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.name, demand_text(self.peak, self.capacity, &self.unit))
    }
}

/// What one run of a drive gave: the achieved acceleration of the specimen-carrying table on
/// the drive's sample grid (same length), and the demands against the table's capacities.
#[derive(Clone, Debug, PartialEq)]
pub struct Played {
    pub achieved: Vec<f64>,
    pub capacities: Vec<CapacityUse>,
}

impl Played {
    /// The capacity used the most, if any.
    pub fn limiting(&self) -> Option<&CapacityUse> {
        self.capacities.iter().max_by(|a, b| a.ratio().total_cmp(&b.ratio()))
    }
}

/// A table that plays drives: a drive in, sampled every `dt` (table time, m/s²), the run out.
/// Any `FnMut(&[f64]) -> Result<Played, String>` is one.
pub trait Table {
    fn play(&mut self, drive: &[f64]) -> Result<Played, String>;
}

impl<F: FnMut(&[f64]) -> Result<Played, String>> Table for F {
    fn play(&mut self, drive: &[f64]) -> Result<Played, String> {
        self(drive)
    }
}

/// How to iterate.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Gain `g`, `0 < g ≤ 1`.
    pub gain: f64,
    /// Updates of the drive at most (the runs are one more: the first plays the target).
    pub iterations: usize,
    /// Stop once the (raw) NRMSE is at or below this (fraction; 0 = run all iterations).
    pub tolerance: f64,
    /// Regularisation `ε` of the inverse, relative to `max|H|²`.
    pub epsilon: f64,
    /// Frequencies (Hz) the drive may be corrected in; outside, the drive stays the target.
    pub band: (f64, f64),
    /// Frequencies where the identified coherence is below this are not corrected.
    pub min_coherence: f64,
    /// How many times a step that made the error grow may be halved (a line search on `g`)
    /// before the iteration stops; 0 = stop at the first growth.
    pub halvings: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            gain: 0.8,
            iterations: 5,
            tolerance: 0.0,
            epsilon: 1e-3,
            band: (0.1, f64::INFINITY),
            min_coherence: 0.9,
            halvings: 2,
        }
    }
}

impl Settings {
    fn validate(&self) -> Result<(), String> {
        if !(self.gain > 0.0 && self.gain <= 1.0) {
            return Err(format!("gain g = {} must be in 0 < g ≤ 1", self.gain));
        }
        if self.tolerance.is_nan() || self.tolerance < 0.0 {
            return Err(format!("tolerance = {} must be ≥ 0", self.tolerance));
        }
        if !(self.epsilon > 0.0 && self.epsilon.is_finite()) {
            return Err(format!("regularisation ε = {} must be positive", self.epsilon));
        }
        if !(self.band.0 >= 0.0 && self.band.1 > self.band.0) {
            return Err(format!("band {} … {} Hz must have 0 ≤ low < high", self.band.0, self.band.1));
        }
        if !(0.0..=1.0).contains(&self.min_coherence) {
            return Err(format!("minimum coherence {} must be in 0 … 1", self.min_coherence));
        }
        Ok(())
    }
}

/// Why a frequency cannot be corrected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Limit {
    /// Below the band's low end (the signal generator's corner).
    Low,
    /// Above the band, outside the identified frequencies, or `|H|² < ε·max|H|²`.
    High,
    /// Identified coherence below the minimum.
    Coherence,
}

/// The regularised inverse of `H` on the bins of an `m`-point DFT at step `dt`, zero at the
/// bins that are not corrected.
#[derive(Clone, Debug)]
pub struct InverseFilter {
    /// `W_j` for `j = 0 … m−1` (Hermitian: the upper half mirrors the lower).
    w: Vec<Complex<f64>>,
    /// `H_j` identified (zero where unknown), for the error floor.
    h: Vec<Complex<f64>>,
    /// `None` where corrected, else why not (lower half `0 … m/2`).
    limit: Vec<Option<Limit>>,
}

impl InverseFilter {
    /// The filter for `m`-point transforms of signals sampled every `dt`.
    pub fn new(response: &FrequencyResponse, m: usize, dt: f64, s: &Settings) -> Self {
        let half = m / 2;
        let f_max = response.f.last().copied().unwrap_or(0.0);
        let coherent = |i: usize| response.coherence[i] >= s.min_coherence;
        let in_band = |f: f64| f >= s.band.0 && f <= s.band.1 && f <= f_max;
        let max_h2 = (0..response.f.len())
            .filter(|&i| in_band(response.f[i]) && coherent(i))
            .map(|i| response.h[i].norm_sqr())
            .fold(0.0, f64::max);
        let reg = s.epsilon * max_h2;
        let mut w = vec![Complex::new(0.0, 0.0); m];
        let mut h = vec![Complex::new(0.0, 0.0); m];
        let mut limit = vec![Some(Limit::High); half + 1];
        for j in 0..=half {
            let f = j as f64 / (m as f64 * dt);
            let (hj, gamma2) = match response.at(f) {
                Some(v) => v,
                None => continue,
            };
            h[j] = hj;
            limit[j] = if f < s.band.0 {
                Some(Limit::Low)
            } else if !in_band(f) || hj.norm_sqr() < reg || max_h2 == 0.0 {
                Some(Limit::High)
            } else if gamma2 < s.min_coherence {
                Some(Limit::Coherence)
            } else {
                None
            };
            if limit[j].is_none() {
                w[j] = hj.conj() / (hj.norm_sqr() + reg);
            }
        }
        for j in half + 1..m {
            w[j] = w[m - j].conj();
            h[j] = h[m - j].conj();
        }
        // The Nyquist bin of a real signal is real.
        if m % 2 == 0 {
            w[half].im = 0.0;
        }
        InverseFilter { w, h, limit }
    }

    /// The filter's transform length.
    pub fn len(&self) -> usize {
        self.w.len()
    }

    /// Whether it has no bins (never, for a filter made by [`Self::new`] with `m > 0`).
    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }
}

/// The transform length for records of `n` samples: zero-padded to at least `2n` so that the
/// correction's advance (the inverse of the table's delay) and its spread do not wrap around
/// from the record's start to its end.
pub fn transform_len(n: usize) -> usize {
    (2 * n).next_power_of_two()
}

/// One drive update: `drive + gain·IFFT(W·FFT(target − achieved))`, all of one length.
pub fn update(drive: &[f64], target: &[f64], achieved: &[f64], filter: &InverseFilter, gain: f64) -> Vec<f64> {
    let n = drive.len();
    assert!(target.len() == n && achieved.len() == n, "drive, target and achieved must have one length");
    let m = filter.len();
    assert!(m >= n, "the filter is for records of up to {m} samples");
    let mut e = vec![Complex::new(0.0, 0.0); m];
    for (e, (t, r)) in e.iter_mut().zip(target.iter().zip(achieved)) {
        e.re = t - r;
    }
    crate::fft::forward(&mut e);
    for (e, w) in e.iter_mut().zip(&filter.w) {
        *e = (*e * w).conj();
    }
    // Inverse DFT as the conjugate of the forward DFT of the conjugate.
    crate::fft::forward(&mut e);
    let scale = gain / m as f64;
    drive.iter().zip(&e).map(|(d, c)| d + scale * c.re).collect()
}

/// How much of the target the table cannot follow, and the error that leaves.
#[derive(Clone, Debug, PartialEq)]
pub struct Unreachable {
    /// Share (0…1) of the target's energy at frequencies that are not corrected.
    pub share: f64,
    /// Of it: below the band's low end, above the band or the loop's reach, poor coherence.
    pub below: f64,
    pub above: f64,
    pub incoherent: f64,
    /// The NRMSE of the first sample alone: the table starts at rest, so a target that does not
    /// start at zero is missed there whatever the drive (`|T₀| / ‖T‖`).
    pub start: f64,
    /// The NRMSE those frequencies and the first sample leave when the drive there stays the
    /// target: `sqrt(Σ |(1 − H)·T|² / Σ |T|² + start²)` over them (`H` as identified, 0 where not).
    pub floor: f64,
}

/// The content of `target` that `filter` does not correct ([`Unreachable`]).
pub fn unreachable(target: &[f64], filter: &InverseFilter) -> Unreachable {
    let m = filter.len();
    let mut spec = vec![Complex::new(0.0, 0.0); m];
    spec.iter_mut().zip(target).for_each(|(s, &t)| s.re = t);
    crate::fft::forward(&mut spec);
    let (mut total, mut floor) = (0.0, 0.0);
    let mut parts = [0.0; 3];
    for (j, s) in spec.iter().enumerate().take(m / 2 + 1) {
        // Both halves of the spectrum count, the DC and Nyquist bins once.
        let weight = if j == 0 || 2 * j == m { 1.0 } else { 2.0 };
        let e = weight * s.norm_sqr();
        total += e;
        if let Some(why) = filter.limit[j] {
            parts[why as usize] += e;
            floor += weight * ((Complex::new(1.0, 0.0) - filter.h[j]) * s).norm_sqr();
        }
    }
    if total == 0.0 {
        return Unreachable { share: 0.0, below: 0.0, above: 0.0, incoherent: 0.0, start: 0.0, floor: 0.0 };
    }
    // Parseval: Σ_k T_k² = total / m.
    let start = target.first().map_or(0.0, |t0| t0 * t0 / (total / m as f64)).sqrt();
    Unreachable {
        share: parts.iter().sum::<f64>() / total,
        below: parts[Limit::Low as usize] / total,
        above: parts[Limit::High as usize] / total,
        incoherent: parts[Limit::Coherence as usize] / total,
        start,
        floor: (floor / total + start * start).sqrt(),
    }
}

/// The tracking of one run (one row of the iteration table).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// 0 = the target played as it is.
    pub iteration: usize,
    /// The paper's frequency-domain error, NRMSE, delay (s), delay-aligned NRMSE, peak error (m/s²).
    pub e: f64,
    pub nrmse: f64,
    pub delay: f64,
    pub aligned_nrmse: f64,
    pub peak_error: f64,
    /// The capacity used the most in this run, if the table reports any.
    pub limiting: Option<CapacityUse>,
    /// Peak of the drive (m/s²).
    pub drive_peak: f64,
    /// The gain of the step that made this drive (0 for the target itself): `g`, or less after
    /// a step that made the error grow was halved.
    pub gain: f64,
}

impl Row {
    /// The row of `played` against the target of `tracking`.
    fn new(iteration: usize, gain: f64, drive: &[f64], tracking: &Tracking, target: &[f64], played: &Played) -> Self {
        let a = &played.achieved;
        let (tau, aligned_nrmse) = tracking.delay_and_aligned_nrmse(a);
        Row {
            iteration,
            e: tracking.frequency_domain_error(a),
            nrmse: nrmse(a, target),
            delay: tau,
            aligned_nrmse,
            peak_error: peak_error(a, target),
            limiting: played.limiting().cloned(),
            drive_peak: crate::metrics::peak(drive),
            gain,
        }
    }
}

/// Why the iteration stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// All the iterations asked for were run.
    Iterations,
    /// The NRMSE reached the tolerance.
    Tolerance,
    /// Iteration `at` made the error grow (after the halvings of its step the settings allow);
    /// the best drive is kept. `at_floor` tells whether the error had reached the floor of what
    /// the table can follow (then the growth is round-off and leakage) or not (then `H` does not
    /// describe the table: poor coherence, a nonlinearity).
    ErrorGrew { at: usize, at_floor: bool },
    /// The drive of iteration `at` needs more than the table has (`exceeded`); it is not given
    /// out, the best drive within the capacities is kept: a better replication needs a table
    /// with more of that capacity.
    Capacity { at: usize, exceeded: Vec<CapacityUse> },
}

impl fmt::Display for Stop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stop::Iterations => f.write_str("all iterations run"),
            Stop::Tolerance => f.write_str("the NRMSE reached the tolerance"),
            Stop::ErrorGrew { at, at_floor: true } => write!(
                f,
                "iteration {at} made the error grow: the error is at the floor of the content the table cannot \
                 follow; the best drive is kept"
            ),
            Stop::ErrorGrew { at, at_floor: false } => write!(
                f,
                "iteration {at} made the error grow although it is above the floor of what the table cannot follow: \
                 the identified H does not describe the table well enough (poor coherence, a nonlinearity, or a \
                 changed specimen); the best drive is kept — lower the gain or identify again at the test level"
            ),
            Stop::Capacity { at, exceeded } => {
                let what: Vec<String> = exceeded.iter().map(ToString::to_string).collect();
                write!(
                    f,
                    "the drive of iteration {at} exceeds the table's capacity: {}; it is not written — the best drive \
                     within the capacities is kept (closer tracking needs more of that capacity)",
                    what.join(", ")
                )
            }
        }
    }
}

/// The result of an iteration.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// One row per run, the target's first.
    pub rows: Vec<Row>,
    /// Index in `rows` of the best run (lowest NRMSE).
    pub best: usize,
    /// The best drive and what it achieved.
    pub drive: Vec<f64>,
    pub played: Played,
    pub stop: Stop,
    pub unreachable: Unreachable,
}

/// Why no drive came out.
#[derive(Clone, Debug)]
pub enum IterateError {
    /// The settings or signals are unusable.
    Settings(String),
    /// The table could not play a drive.
    Table { iteration: usize, message: String },
    /// The target itself (iteration 0) needs more than the table has: no drive is given out
    /// (a later drive that does is [`Stop::Capacity`]).
    Capacity { iteration: usize, exceeded: Vec<CapacityUse>, rows: Vec<Row> },
}

impl fmt::Display for IterateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IterateError::Settings(m) => f.write_str(m),
            IterateError::Table { iteration, message } => write!(f, "run {iteration} of the drive failed: {message}"),
            IterateError::Capacity { iteration, exceeded, .. } => {
                let what: Vec<String> = exceeded.iter().map(ToString::to_string).collect();
                let which = if *iteration == 0 {
                    "the target itself".to_string()
                } else {
                    format!("the drive of iteration {iteration}")
                };
                write!(f, "{which} exceeds the table's capacity: {}; no drive written", what.join(", "))
            }
        }
    }
}

impl std::error::Error for IterateError {}

/// Iterates the drive of `target` (sampled every `dt`) on `table`, with `response` the
/// identified drive → achieved frequency response ([module docs](self)).
pub fn iterate(
    table: &mut impl Table,
    target: &[f64],
    dt: f64,
    response: &FrequencyResponse,
    settings: &Settings,
) -> Result<Outcome, IterateError> {
    settings.validate().map_err(IterateError::Settings)?;
    if target.len() < 2 || dft_magnitudes(target).iter().all(|&v| v == 0.0) {
        return Err(IterateError::Settings("the target has fewer than 2 samples or is all zero".into()));
    }
    let n = target.len();
    let filter = InverseFilter::new(response, transform_len(n), dt, settings);
    let unreachable = unreachable(target, &filter);
    let tracking = Tracking::new(target, dt).with_magnitudes();
    let mut rows: Vec<Row> = Vec::new();
    let mut drive = target.to_vec();
    let mut best: Option<(usize, Vec<f64>, Played)> = None;
    let mut stop = Stop::Iterations;
    // The gain of the step that made `drive`, and the halvings of a step left.
    let (mut gain, mut halvings) = (0.0, settings.halvings);
    for k in 0..=settings.iterations {
        let played = table.play(&drive).map_err(|message| IterateError::Table { iteration: k, message })?;
        if played.achieved.len() != n || played.achieved.iter().any(|v| !v.is_finite()) {
            return Err(IterateError::Table {
                iteration: k,
                message: format!(
                    "the table returned {} samples (or non-finite ones) for a drive of {n}",
                    played.achieved.len()
                ),
            });
        }
        let row = Row::new(k, gain, &drive, &tracking, target, &played);
        let exceeded: Vec<CapacityUse> = played.capacities.iter().filter(|c| c.ratio() > 1.0).cloned().collect();
        rows.push(row.clone());
        if !exceeded.is_empty() {
            if k == 0 {
                return Err(IterateError::Capacity { iteration: k, exceeded, rows });
            }
            stop = Stop::Capacity { at: k, exceeded };
            break;
        }
        let best_nrmse = best.as_ref().map_or(f64::INFINITY, |(b, _, _)| rows[*b].nrmse);
        if row.nrmse > best_nrmse {
            let at_floor = best_nrmse <= 1.5 * unreachable.floor + 1e-12;
            if !at_floor && halvings > 0 && k < settings.iterations {
                // A line search on g: the step from the best drive went too far for this table
                // (H identified at another level of a nonlinear table, or off somewhere), so
                // take half of it, and keep the smaller gain from then on.
                halvings -= 1;
                gain /= 2.0;
                let (_, from, _) = best.as_ref().expect("a best run before a growth");
                drive = from.iter().zip(&drive).map(|(b, d)| b + 0.5 * (d - b)).collect();
                continue;
            }
            stop = Stop::ErrorGrew { at: k, at_floor };
            break;
        }
        if k == 0 {
            gain = settings.gain;
        }
        let next = (k < settings.iterations && row.nrmse > settings.tolerance)
            .then(|| update(&drive, target, &played.achieved, &filter, gain));
        best = Some((k, std::mem::take(&mut drive), played));
        match next {
            Some(d) => drive = d,
            None => {
                if row.nrmse <= settings.tolerance {
                    stop = Stop::Tolerance;
                }
                break;
            }
        }
    }
    let (best, drive, played) = best.expect("the first run is always kept");
    Ok(Outcome { rows, best, drive, played, stop, unreachable })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A known linear "table": a delay of `lag` samples and a first-order low-pass.
    fn table(lag: usize, pole: f64) -> impl FnMut(&[f64]) -> Result<Played, String> {
        move |d: &[f64]| {
            let mut y = vec![0.0; d.len()];
            let mut state = 0.0;
            for k in 0..d.len() {
                let x = if k >= lag { d[k - lag] } else { 0.0 };
                state = pole * state + (1.0 - pole) * x;
                y[k] = state;
            }
            Ok(Played { achieved: y, capacities: vec![] })
        }
    }

    /// The exact frequency response of [`table`] on a fine grid.
    fn exact(lag: usize, pole: f64, dt: f64, bins: usize) -> FrequencyResponse {
        let f: Vec<f64> = (0..=bins).map(|k| k as f64 / (2.0 * bins as f64 * dt)).collect();
        let h = f
            .iter()
            .map(|&f| {
                let z = Complex::from_polar(1.0, -2.0 * PI * f * dt);
                (1.0 - pole) * z.powu(lag as u32) / (1.0 - pole * z)
            })
            .collect();
        FrequencyResponse { f, h, coherence: vec![1.0; bins + 1] }
    }

    fn windowed_target(n: usize, dt: f64) -> Vec<f64> {
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let w = (PI * k as f64 / n as f64).sin().powi(2);
                w * ((2.0 * PI * 1.3 * t).sin() + 0.5 * (2.0 * PI * 7.1 * t).cos() + 0.2 * (2.0 * PI * 19.0 * t).sin())
            })
            .collect()
    }

    /// The update undoes the table exactly where `H` is exact: with g = 1 one step is enough.
    #[test]
    fn one_full_step_with_an_exact_h_converges() {
        let (dt, n) = (0.005, 2000);
        let target = windowed_target(n, dt);
        let h = exact(3, 0.6, dt, 4096);
        let s = Settings { gain: 1.0, iterations: 1, band: (0.0, 1e9), epsilon: 1e-9, ..Settings::default() };
        let out = iterate(&mut table(3, 0.6), &target, dt, &h, &s).unwrap();
        assert!(out.rows[0].nrmse > 0.1, "{:?}", out.rows[0]);
        assert!(out.rows[1].nrmse < 1e-3, "{:?}", out.rows[1]);
    }

    /// A drive that needs more than the table has is not given out: the iteration stops, names
    /// what it exceeds and keeps the best drive within the capacities.
    #[test]
    fn a_drive_beyond_capacity_stops_the_iteration_with_the_limit() {
        let (dt, n) = (0.005, 1000);
        let target = windowed_target(n, dt);
        let h = exact(2, 0.5, dt, 2048);
        let mut inner = table(2, 0.5);
        let mut limited = |d: &[f64]| {
            let mut p = inner(d)?;
            let peak = crate::metrics::peak(d);
            p.capacities.push(CapacityUse { name: "drive".into(), unit: "m/s2".into(), peak, capacity: 1.68 });
            Ok(p)
        };
        let s = Settings { gain: 1.0, iterations: 3, band: (0.0, 1e9), ..Settings::default() };
        let out = iterate(&mut limited, &target, dt, &h, &s).unwrap();
        let Stop::Capacity { at, exceeded } = &out.stop else { panic!("expected a capacity stop, got {:?}", out.stop) };
        assert!(*at >= 1 && out.rows.len() == at + 1 && out.best == at - 1, "{:?}", out.rows);
        assert_eq!(exceeded[0].name, "drive");
        assert!(exceeded[0].ratio() > 1.0 && out.played.limiting().unwrap().ratio() <= 1.0);
        assert!(crate::metrics::peak(&out.drive) <= 1.68);
        let text = out.stop.to_string();
        assert!(text.contains("exceeds the table's capacity: drive") && text.contains("best drive"), "{text}");
        // The target itself beyond the capacity: no drive at all.
        let mut tight = |d: &[f64]| {
            let mut p = table(2, 0.5)(d)?;
            let peak = crate::metrics::peak(d);
            p.capacities.push(CapacityUse { name: "drive".into(), unit: "m/s2".into(), peak, capacity: 0.5 });
            Ok(p)
        };
        match iterate(&mut tight, &target, dt, &h, &s) {
            Err(e @ IterateError::Capacity { iteration: 0, .. }) => {
                assert!(e.to_string().contains("no drive written"), "{e}")
            }
            other => panic!("expected the target to be refused, got {other:?}"),
        }
    }

    /// A line search on g: with an H that says the table is 1/0.3 times weaker than it is, the
    /// effective gain is 0.8/0.3 ≈ 2.7 and the error grows by |1 − 2.7| = 1.7 per full step;
    /// half that step (1.33: error × 0.33) converges. Without halvings it stops at once.
    #[test]
    fn a_step_that_makes_the_error_grow_is_halved() {
        let (dt, n) = (0.005, 2000);
        let target = windowed_target(n, dt);
        let mut h = exact(3, 0.6, dt, 4096);
        h.h.iter_mut().for_each(|v| *v *= 0.3);
        let s = Settings { iterations: 8, band: (0.0, 1e9), epsilon: 1e-9, ..Settings::default() };
        let stiff = iterate(&mut table(3, 0.6), &target, dt, &h, &Settings { halvings: 0, ..s.clone() }).unwrap();
        assert_eq!(stiff.stop, Stop::ErrorGrew { at: 1, at_floor: false });
        let out = iterate(&mut table(3, 0.6), &target, dt, &h, &s).unwrap();
        let gains: Vec<f64> = out.rows.iter().map(|r| r.gain).collect();
        assert_eq!(&gains[..3], &[0.0, 0.8, 0.4], "{:?}", out.rows);
        let (first, best) = (out.rows[0].nrmse, out.rows[out.best].nrmse);
        // Six steps of error × 1/3 after the halving.
        assert!(best < 1e-2 * first, "{first} → {best}: {:?}", out.rows);
    }

    /// A wrong `H` (sign flipped) makes the error grow however short the step: after the two
    /// halvings the iteration stops and keeps the target.
    #[test]
    fn a_growing_error_stops_the_iteration_and_keeps_the_best_drive() {
        let (dt, n) = (0.005, 1000);
        let target = windowed_target(n, dt);
        let mut h = exact(2, 0.5, dt, 2048);
        h.h.iter_mut().for_each(|v| *v = -*v);
        let s = Settings { band: (0.0, 1e9), ..Settings::default() };
        let out = iterate(&mut table(2, 0.5), &target, dt, &h, &s).unwrap();
        assert_eq!(out.stop, Stop::ErrorGrew { at: 3, at_floor: false });
        assert_eq!(out.rows.iter().map(|r| r.gain).collect::<Vec<_>>(), [0.0, 0.8, 0.4, 0.2]);
        assert_eq!(out.best, 0);
        assert_eq!(out.drive, target);
        assert!(out.stop.to_string().contains("best drive is kept"));
    }

    /// Content outside the band is not corrected, and measured: a target made of a 0.3 Hz and
    /// a 5 Hz part, band from 1 Hz: the 0.3 Hz part's share is the unreachable share.
    #[test]
    fn unreachable_content_is_measured_not_chased() {
        let (dt, n) = (0.01, 4000);
        let low: Vec<f64> = (0..n).map(|k| (2.0 * PI * 0.3 * k as f64 * dt).sin()).collect();
        let high: Vec<f64> = (0..n).map(|k| 2.0 * (2.0 * PI * 5.0 * k as f64 * dt).sin()).collect();
        let target: Vec<f64> = low.iter().zip(&high).map(|(a, b)| a + b).collect();
        let h = exact(1, 0.3, dt, 4096);
        let s = Settings { band: (1.0, 1e9), ..Settings::default() };
        let filter = InverseFilter::new(&h, transform_len(n), dt, &s);
        let u = unreachable(&target, &filter);
        // Energies 1/2 and 4/2 of the two sines (whole periods): share 1/5.
        assert!((u.share - 0.2).abs() < 0.01 && (u.below - u.share).abs() < 1e-12, "{u:?}");
        let out = iterate(&mut table(1, 0.3), &target, dt, &h, &s).unwrap();
        let best = &out.rows[out.best];
        assert!(best.nrmse < 1.2 * u.floor && best.nrmse > 0.8 * u.floor, "{best:?} vs floor {}", u.floor);
    }
}
