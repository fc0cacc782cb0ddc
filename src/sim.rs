//! Step-by-step simulation of a closed loop: set parameters → [`Simulation::new`] →
//! [`Simulation::set_inputs`] / [`Simulation::advance`] → [`Simulation::output`].
//!
//! Each call to `advance(h)` is cut at the record's sample times and each piece is integrated
//! exactly ([`crate::lti`]), so a run gives the same result however it is cut into steps.
//! `F_ext` and `a_in` are held constant over a step from the value set before it (zero-order hold).

use crate::design::Design;
use crate::lti::{Discrete, EigenError, LinearSystem};
use crate::params::Params;
use crate::plant::{ClosedLoop, Input, Output, FIRST_ORDER_HOLD, NW, NY};
use crate::signal::Reference;
use nalgebra::{Complex, DVector};
use std::sync::Arc;

/// Where the reference comes from (MODEL.md §4).
#[derive(Clone, Debug, PartialEq)]
pub enum Excitation {
    /// A whole record, split by FFT beforehand and linearly interpolated between samples
    /// (shared, so that saving an FMU state does not copy the record).
    Record(Arc<Reference>),
    /// `a_in` streamed step by step and split causally at `f_split` (Hz).
    Stream { f_split: f64 },
}

/// Low mantissa bits cleared from a step length before it is discretised: steps that differ
/// only by round-off in `t_end − t` share one discretisation (the cache stays small), and the
/// matrices depend on the step's value alone, never on which step length was seen first, so a
/// restored FMU state continues bit-identically. The error is below 2⁻⁴⁰ ≈ 10⁻¹² of a step.
const STEP_QUANTUM_BITS: u32 = 12;

/// The step length actually integrated for a requested `h > 0`.
fn quantize(h: f64) -> f64 {
    f64::from_bits(h.to_bits() & !((1u64 << STEP_QUANTUM_BITS) - 1))
}

/// Sample-time boundaries closer than this fraction of `dt` to a step's start or end are not cut:
/// a master that accumulates `t += h` drifts from the exact grid by ~10⁻¹⁰ s over a long run, and
/// cutting there would make round-off slivers (each a new matrix exponential). Not cutting moves
/// the kink of the piecewise-linear reference by at most 10⁻⁶ of a sample step.
const BOUNDARY_SNAP: f64 = 1e-6;

/// How many step lengths keep their discretisation (a run with aligned steps uses one or two).
const CACHE_SIZE: usize = 8;

/// A running closed loop.
#[derive(Clone, Debug)]
pub struct Simulation {
    sys: LinearSystem,
    /// `[C | D]` column-major: all outputs are one matrix–vector product with `[x; w]`, whose
    /// column-by-column accumulation vectorises (a row-by-row dot product is one long chain of
    /// dependent additions).
    output_matrix: Vec<f64>,
    excitation: Excitation,
    x: DVector<f64>,
    t: f64,
    held: [f64; NW],
    cache: Vec<Discrete>,
    w0: DVector<f64>,
    w1: DVector<f64>,
    scratch: DVector<f64>,
    dw: DVector<f64>,
}

impl Simulation {
    /// A loop at rest at `t = 0`: plant `p` controlled with `design`'s gains.
    pub fn new(p: &Params, design: &Design, excitation: Excitation) -> Self {
        let stream = match &excitation {
            Excitation::Record(_) => None,
            Excitation::Stream { f_split } => Some(*f_split),
        };
        let sys = ClosedLoop::new(p, design, stream).linear_system();
        let n = sys.n_states();
        let output_matrix = sys.c.iter().chain(sys.d.iter()).copied().collect();
        Simulation {
            sys,
            output_matrix,
            excitation,
            x: DVector::zeros(n),
            t: 0.0,
            held: [0.0; NW],
            cache: Vec::with_capacity(CACHE_SIZE),
            w0: DVector::zeros(NW),
            w1: DVector::zeros(NW),
            scratch: DVector::zeros(n),
            dw: DVector::zeros(NW),
        }
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The state vector (in the order of [`ClosedLoop::states`]).
    pub fn state(&self) -> &[f64] {
        self.x.as_slice()
    }

    /// Restores a state saved with [`Self::state`] at time `t`; `false` if the length is wrong.
    pub fn restore(&mut self, t: f64, state: &[f64], f_ext: f64, a_in: f64) -> bool {
        if state.len() != self.x.len() {
            return false;
        }
        self.x.copy_from_slice(state);
        self.t = t;
        self.set_inputs(f_ext, a_in);
        true
    }

    /// The external force (N) and streamed reference (m/s²) held from now on.
    pub fn set_inputs(&mut self, f_ext: f64, a_in: f64) {
        self.held[Input::FExt as usize] = f_ext;
        self.held[Input::AIn as usize] = a_in;
    }

    /// The held inputs `(F_ext, a_in)`.
    pub fn inputs(&self) -> (f64, f64) {
        (self.held[Input::FExt as usize], self.held[Input::AIn as usize])
    }

    /// The linear system being simulated.
    pub fn system(&self) -> &LinearSystem {
        &self.sys
    }

    /// Coupled closed-loop eigenvalues (both loops, isolation layer, signal generators and, when
    /// streaming, the split filter). All real parts negative ⇔ the parameter set is stable.
    pub fn eigenvalues(&self) -> Result<Vec<Complex<f64>>, EigenError> {
        self.sys.eigenvalues()
    }

    /// Record duration in table time (s), `None` when streaming.
    pub fn duration(&self) -> Option<f64> {
        match &self.excitation {
            Excitation::Record(r) => Some(r.duration()),
            Excitation::Stream { .. } => None,
        }
    }

    /// Advances by `h > 0` seconds.
    pub fn advance(&mut self, h: f64) {
        let t_end = self.t + h;
        while self.t < t_end {
            let seg_end = self.next_boundary(t_end);
            self.segment(seg_end);
        }
    }

    /// End of the next piece: the next record sample time, or `t_end`.
    fn next_boundary(&self, t_end: f64) -> f64 {
        let Excitation::Record(r) = &self.excitation else { return t_end };
        if self.t >= r.duration() {
            return t_end;
        }
        let k = (self.t / r.dt + BOUNDARY_SNAP).floor();
        let boundary = (k + 1.0) * r.dt;
        if boundary >= t_end - BOUNDARY_SNAP * r.dt {
            t_end
        } else {
            boundary
        }
    }

    fn segment(&mut self, t_end: f64) {
        let h = quantize(t_end - self.t);
        let idx = match self.cache.iter().position(|d| d.h == h) {
            Some(i) => i,
            None => {
                if self.cache.len() == CACHE_SIZE {
                    self.cache.remove(0);
                }
                self.cache.push(self.sys.discretize(h, &FIRST_ORDER_HOLD));
                self.cache.len() - 1
            }
        };
        fill_inputs(&self.excitation, &self.held, self.t, &mut self.w0);
        fill_inputs(&self.excitation, &self.held, t_end, &mut self.w1);
        self.cache[idx].step(&mut self.x, &self.w0, &self.w1, &mut self.scratch, &mut self.dw);
        self.t = t_end;
    }

    /// Output `o` at the current time (with the inputs held now).
    pub fn output(&self, o: Output) -> f64 {
        let mut w = [0.0; NW];
        inputs_at(&self.excitation, &self.held, self.t, &mut w);
        self.output_row(o as usize, &w)
    }

    fn output_row(&self, row: usize, w: &[f64; NW]) -> f64 {
        self.x.iter().chain(w).enumerate().map(|(j, z)| self.output_matrix[j * NY + row] * z).sum()
    }

    /// Every output at the current time, indexed by [`Output`].
    pub fn outputs(&self) -> [f64; NY] {
        let mut w = [0.0; NW];
        inputs_at(&self.excitation, &self.held, self.t, &mut w);
        let mut y = [0.0; NY];
        for (column, z) in self.output_matrix.chunks_exact(NY).zip(self.x.iter().chain(&w)) {
            for (yi, c) in y.iter_mut().zip(column) {
                *yi += c * z;
            }
        }
        y
    }
}

fn fill_inputs(e: &Excitation, held: &[f64; NW], t: f64, w: &mut DVector<f64>) {
    let mut a = [0.0; NW];
    inputs_at(e, held, t, &mut a);
    w.copy_from_slice(&a);
}

/// Inputs at time `t`: the record parts interpolated (zero after the record), the held rest.
fn inputs_at(e: &Excitation, held: &[f64; NW], t: f64, w: &mut [f64; NW]) {
    *w = *held;
    if let Excitation::Record(r) = e {
        w[Input::ALow as usize] = interpolate(&r.low, r.dt, t);
        w[Input::AHigh as usize] = interpolate(&r.high, r.dt, t);
    }
}

/// Linear interpolation of samples `s` (at `k·dt`) at `t`, with `s[N] = 0` and zero beyond
/// (MODEL.md §4 step 5).
pub fn interpolate(s: &[f64], dt: f64, t: f64) -> f64 {
    let pos = t / dt;
    if pos < 0.0 {
        return 0.0;
    }
    let k = pos.floor();
    let frac = pos - k;
    let k = k as usize;
    let at = |i: usize| s.get(i).copied().unwrap_or(0.0);
    at(k) * (1.0 - frac) + at(k + 1) * frac
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_ramps_to_zero_after_the_record() {
        let s = [1.0, 3.0];
        assert_eq!(interpolate(&s, 0.5, 0.25), 2.0);
        assert_eq!(interpolate(&s, 0.5, 0.75), 1.5);
        assert_eq!(interpolate(&s, 0.5, 1.0), 0.0);
        assert_eq!(interpolate(&s, 0.5, 7.0), 0.0);
    }
}
