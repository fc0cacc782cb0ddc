//! Step-by-step simulation of a closed loop: set parameters → [`Simulation::new`] →
//! [`Simulation::set_inputs`] / [`Simulation::advance`] → [`Simulation::output`].
//!
//! Each call to `advance(h)` is cut at the record's sample times and each piece is integrated
//! exactly ([`crate::lti`]), so a run gives the same result however it is cut into steps.
//! `F_ext` and `a_in` are [`Ramp`]s from the time they are set: held (zero-order hold) unless a
//! rate is given, then integrated as ramps, exactly in the linear model.

use crate::design::Design;
use crate::hydraulics::Chambers;
use crate::lti::{Discrete, EigenError, LinearSystem};
use crate::params::{HydraulicsModel, Params};
use crate::plant::{ClosedLoop, Input, Output, Rate, State, CHAMBER_PRESSURES, FIRST_ORDER_HOLD, NW, NX, NY};
use crate::signal::{Parts, Reference};
use nalgebra::Complex;
use std::sync::Arc;

/// Where the reference comes from (docs/MODEL.md §4).
#[derive(Clone, Debug, PartialEq)]
pub enum Excitation {
    /// A whole record, split by FFT beforehand and linearly interpolated between samples
    /// (shared, so that saving an FMU state does not copy the record).
    Record(Arc<Reference>),
    /// The split record as an FMU instance keeps it ([`Parts::from_record`]: 12 bytes per
    /// sample instead of the 24 of a [`Reference`], the high part in single precision).
    Parts(Arc<Parts>),
    /// `a_in` streamed step by step and split causally at `f_split` (Hz).
    Stream { f_split: f64 },
}

/// The inputs a master sets (`F_ext`, `a_in`), each a [`Ramp`]; the others are the record's.
pub const RAMPED: [Input; 2] = [Input::FExt, Input::AIn];

/// An input a master sets, from the time `since` (s, simulation time) it was set: the ramp
/// `value + rate·(t − since)` until it is set again. With `rate = 0` it is held (zero-order hold)
/// and its value is `value` itself, to the bit. A master that knows the input's derivative at a
/// communication point (FMI's input derivatives) gives it as the rate: over a step the input is
/// then first-order, which the linear model integrates exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ramp {
    pub value: f64,
    /// Rate (unit of the input per second).
    pub rate: f64,
    pub since: f64,
}

impl Ramp {
    /// A held value.
    pub fn held(value: f64) -> Ramp {
        Ramp { value, rate: 0.0, since: 0.0 }
    }

    /// The value at time `t`.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        if self.rate == 0.0 {
            self.value
        } else {
            self.value + self.rate * (t - self.since)
        }
    }

    /// The same input function: equal to the bit (a held value's `since` does not matter).
    fn same(&self, other: &Ramp) -> bool {
        let bits = |r: &Ramp| (r.value.to_bits(), r.rate.to_bits(), if r.rate == 0.0 { 0 } else { r.since.to_bits() });
        bits(self) == bits(other)
    }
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
/// `t + h` is off the exact grid by round-off, and cutting there would make round-off slivers
/// (each a new matrix exponential). A step that ends this close to a sample time ends exactly
/// on it instead, so the simulation's time is back on the grid at every sample it reaches and
/// round-off cannot accumulate: summing `t += dt` alone drifts by more than 10⁻⁶·dt after
/// ~3·10⁵ samples (670 s of a 2 ms record, or 1 ms steps for 377 s), after which every step
/// would cut a sliver and compute two exponentials. The kink of the piecewise-linear reference
/// or the step's end moves by at most 10⁻⁶ of a sample step.
const BOUNDARY_SNAP: f64 = 1e-6;

/// How many step lengths keep their discretisation (a run with aligned steps uses one or two).
const CACHE_SIZE: usize = 8;

/// The record samples a simulation reads (docs/MODEL.md §4 step 5), shared with the caller.
#[derive(Clone, Debug)]
enum Samples {
    /// Exact `f64` parts (the Rust API's).
    Reference(Arc<Reference>),
    /// The record and its high part in `f32` (an FMU instance's).
    Parts(Arc<Parts>),
}

impl Samples {
    fn dt(&self) -> f64 {
        match self {
            Samples::Reference(r) => r.dt,
            Samples::Parts(p) => p.dt(),
        }
    }

    fn len(&self) -> usize {
        match self {
            Samples::Reference(r) => r.low.len(),
            Samples::Parts(p) => p.len(),
        }
    }

    /// `(low, high)` of sample `k`, zero past the end.
    #[inline]
    fn get(&self, k: usize) -> (f64, f64) {
        match self {
            Samples::Reference(r) => (at(&r.low, k), at(&r.high, k)),
            Samples::Parts(p) => p.get(k).unwrap_or((0.0, 0.0)),
        }
    }

    /// Both parts interpolated at `t` (as [`interpolate`]).
    #[inline]
    fn interpolate(&self, t: f64) -> (f64, f64) {
        match grid(t, self.dt(), self.len()) {
            Ok((k, frac)) => {
                let ((l0, h0), (l1, h1)) = (self.get(k), self.get(k + 1));
                (l0 * (1.0 - frac) + l1 * frac, h0 * (1.0 - frac) + h1 * frac)
            }
            Err(v) => (v, v),
        }
    }

    /// The rates of both parts at `t` (1/s): the slope of the segment ahead of `t` (a sample time
    /// within [`BOUNDARY_SNAP`] counts as reached), 0 outside the record.
    fn slope(&self, t: f64) -> (f64, f64) {
        let (dt, n) = (self.dt(), self.len());
        let k = floor(t / dt + BOUNDARY_SNAP);
        if !(k >= 0.0 && k < n as f64) {
            return (0.0, 0.0);
        }
        let k = k as usize;
        let ((l0, h0), (l1, h1)) = (self.get(k), self.get(k + 1));
        ((l1 - l0) / dt, (h1 - h0) / dt)
    }

    /// `N·dt` (as [`Reference::duration`]).
    fn duration(&self) -> f64 {
        self.len() as f64 * self.dt()
    }
}

/// Length of the `[x; w; 1]` buffer of a linear simulation (≥ `NX + NW + 1`, a power of two so
/// that masked indices need no bounds check). The constant 1 carries the outputs' offsets.
const Z_LEN: usize = 32;
const _: () = assert!(NX + NW < Z_LEN && Z_LEN.is_power_of_two());

/// Rows of the output matrix padded to a multiple of 4 (whole AVX registers).
const NY_PAD: usize = 28;
const _: () = assert!(NY <= NY_PAD && NY_PAD % 4 == 0);

/// `[C | D | y₀]` twice: its nonzero entries row by row, for one output (most are one state or
/// a short combination; the matrix is 85 % zeros), and dense column-major, for all of them at
/// once (23 columns of 28 rows, accumulated in registers: 4× faster than the sparse rows).
#[derive(Clone, Debug)]
struct OutputRows {
    /// `(column of [x; w; 1], coefficient)`; row `i` is `entries[start[i]..start[i + 1]]`, in
    /// column order.
    entries: Vec<(usize, f64)>,
    start: [usize; NY + 1],
    /// Column `j` of `[C | D | y₀]` is `dense[j·NY_PAD..][..NY]`, zero-padded.
    dense: Vec<f64>,
}

impl OutputRows {
    fn new(sys: &LinearSystem, y0: &[f64; NY]) -> Self {
        let n = sys.n_states();
        let mut entries = Vec::new();
        let mut start = [0; NY + 1];
        for i in 0..NY {
            entries.extend((0..n).map(|j| (j, sys.c[(i, j)])).filter(|e| e.1 != 0.0));
            entries.extend((0..NW).map(|j| (n + j, sys.d[(i, j)])).filter(|e| e.1 != 0.0));
            entries.extend((y0[i] != 0.0).then_some((n + NW, y0[i])));
            start[i + 1] = entries.len();
        }
        let mut dense = vec![0.0; (n + NW + 1) * NY_PAD];
        for (j, column) in dense.chunks_exact_mut(NY_PAD).enumerate() {
            for (i, v) in column.iter_mut().take(NY).enumerate() {
                *v = if j < n {
                    sys.c[(i, j)]
                } else if j < n + NW {
                    sys.d[(i, j - n)]
                } else {
                    y0[i]
                };
            }
        }
        OutputRows { entries, start, dense }
    }

    /// Every row of `C·x + D·w + y₀`: the same values as [`Self::eval`] to the bit (both sum the
    /// nonzero terms in column order from `+0`; zero terms do not change such a sum).
    fn all(&self, z: &[f64; Z_LEN]) -> [f64; NY] {
        #[cfg(target_arch = "x86_64")]
        if crate::lti::has_avx() {
            // SAFETY: the CPU has AVX (checked at run time).
            return unsafe { dense_avx(&self.dense, z) };
        }
        dense(&self.dense, z)
    }

    /// Row `i` of `C·x + D·w + y₀`, summed in column order as the dense product is (the
    /// left-out terms are zeros, so the value is the same to the bit).
    #[inline]
    fn eval(&self, i: usize, z: &[f64; Z_LEN]) -> f64 {
        let mut s = 0.0;
        for &(j, c) in &self.entries[self.start[i]..self.start[i + 1]] {
            s += c * z[j & (Z_LEN - 1)];
        }
        s
    }
}

/// A fixed selection of `K` outputs evaluated together ([`Simulation::selection`]): their
/// nonzero `[C | D | y₀]` coefficients in one flat list (linear model). For the few outputs read
/// after every step (an FMU's watchdog and capacity checks, a dozen terms for ten outputs): one
/// short loop instead of a row lookup per output or the dense product of all of them.
#[derive(Clone, Debug)]
pub struct Selection<const K: usize> {
    /// `(slot in the result, column of [x; w; 1], coefficient)`, each slot's terms in column order.
    terms: Vec<(usize, usize, f64)>,
    /// The outputs themselves (the nonlinear model reads them from its output vector).
    outputs: [Output; K],
}

#[inline(always)]
fn dense(m: &[f64], z: &[f64; Z_LEN]) -> [f64; NY] {
    let mut y = [0.0; NY_PAD];
    crate::lti::accumulate_n(&mut y, m, z, true);
    y[..NY].try_into().expect("NY rows")
}

/// [`dense`] compiled with AVX (no FMA: the same rounding as the portable code).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn dense_avx(m: &[f64], z: &[f64; Z_LEN]) -> [f64; NY] {
    dense(m, z)
}

/// The linear loop (docs/MODEL.md §2) advanced by its exact discretisation ([`crate::lti`]).
#[derive(Clone, Debug)]
struct Exact {
    sys: LinearSystem,
    outputs: OutputRows,
    /// Number of states.
    n: usize,
    /// `[x; w; 1]` (zero-padded): the state, then the inputs at `t` (`inputs_at(t)`), kept up
    /// to date so that outputs are read straight from it and each step interpolates only at its
    /// end, then the constant 1 of the outputs' offsets.
    z: [f64; Z_LEN],
    cache: Vec<Discrete>,
    /// The same step lengths' discretisations for pieces over which `F_ext` or `a_in` ramps:
    /// their `Γ₁` columns from an exponential with every input first-order hold, the rest those
    /// of `cache`, so that held inputs are integrated to the bit as without any ramp.
    ramped: Vec<Discrete>,
}

/// The index in `cache` of the discretisation over `h`, made by `make` if it is not there (the
/// oldest is dropped when the cache is full).
fn cached(cache: &mut Vec<Discrete>, h: f64, make: impl FnOnce() -> Discrete) -> usize {
    if let Some(i) = cache.iter().position(|d| d.h == h) {
        return i;
    }
    if cache.len() == CACHE_SIZE {
        cache.remove(0);
    }
    cache.push(make());
    cache.len() - 1
}

impl Exact {
    fn new(cl: ClosedLoop) -> Self {
        let sys = cl.linear_system();
        let n = sys.n_states();
        assert!(n + NW < Z_LEN && n <= NX);
        let outputs = OutputRows::new(&sys, &cl.output_offset());
        let mut z = [0.0; Z_LEN];
        z[n + NW] = 1.0;
        Exact { sys, outputs, n, z, cache: Vec::with_capacity(CACHE_SIZE), ramped: Vec::new() }
    }

    /// The inputs part of `z`.
    fn w(&self) -> [f64; NW] {
        self.z[self.n..self.n + NW].try_into().expect("NW inputs")
    }

    fn set_w(&mut self, w: [f64; NW]) {
        self.z[self.n..self.n + NW].copy_from_slice(&w);
    }

    /// Integrates the piece `[t, t_end]` whose end inputs are `w1`; `requested` is the step's
    /// length when this is its last piece. A last piece that is the whole step up to the
    /// round-off of `t_end − t` (a few ulp of `t`, which grow with `t`) is integrated over the
    /// requested length itself, so that a run of equal steps uses one discretisation however
    /// long it is (it took three for a 10 s run of 1 ms steps).
    fn segment(&mut self, t: f64, t_end: f64, requested: Option<f64>, w1: [f64; NW]) {
        let piece = t_end - t;
        let roundoff = 8.0 * f64::EPSILON * t_end.abs();
        let h = quantize(match requested {
            Some(h) if (piece - h).abs() <= roundoff => h,
            _ => piece,
        });
        let idx = cached(&mut self.cache, h, || self.sys.discretize(h, &FIRST_ORDER_HOLD));
        let w0 = self.w();
        let mut dw = [0.0; NW];
        for ((d, a), b) in dw.iter_mut().zip(&w1).zip(&w0) {
            *d = a - b;
        }
        let ramps = RAMPED.iter().any(|&i| dw[i as usize] != 0.0);
        let discrete = if ramps {
            let held = &self.cache[idx];
            let sys = &self.sys;
            let j = cached(&mut self.ramped, h, || {
                let mut d = sys.discretize(h, &[true; NW]);
                d.phi.copy_from(&held.phi);
                d.gamma0.copy_from(&held.gamma0);
                for i in (0..NW).filter(|&i| FIRST_ORDER_HOLD[i]) {
                    d.gamma1.set_column(i, &held.gamma1.column(i));
                }
                d
            });
            &self.ramped[j]
        } else {
            &self.cache[idx]
        };
        let n = self.n;
        let mut x = [0.0; NX];
        x[..n].copy_from_slice(&self.z[..n]);
        discrete.step_into(&x[..n], &w0, &dw, &mut self.z[..n]);
        self.set_w(w1);
    }
}

/// RK4's real-axis stability limit is `h·|λ| ≤ 2.785`; the internal step keeps `h·|λ| ≤ 2`
/// for the stiffest mode of the explicit part that [`ClosedLoop::stiffness`] bounds.
const RK4_STABLE: f64 = 2.0;

/// The nonlinear loop (docs/MODEL.md §10) integrated with an exponential RK4 (Cox–Matthews
/// ETDRK4) whose linear part is the diagonal of the chamber pressures' own rates, taken at the
/// start of each step ([`ClosedLoop::pressure_decay`]): those rates are the loop's stiff part
/// (up to ≈ 10⁵ 1/s where an open orifice's pressure drop is in its laminar band) and are
/// integrated exactly, every other state by classical RK4 (to which the method reduces where
/// the diagonal is 0). The internal grid is fixed by the record (its sample step divided into
/// equal steps ≤ `hydraulics.h_max` and within RK4's stability limit for the explicit part),
/// never by the communication step: the state is kept at the last grid point and the state at
/// the simulation's time is one partial step from it, so a run gives the same result however
/// it is cut into steps. A change of the set inputs (value or rate) is the only thing that puts
/// a grid point where the master stepped (there the inputs jump).
#[derive(Clone, Debug)]
struct ExpRk4 {
    cl: ClosedLoop<Chambers>,
    states: Vec<State>,
    /// The linearisation at rest (eigenvalues, [`Simulation::system`]).
    sys: LinearSystem,
    /// Internal step (s): the record's sample step / `per_sample`, or when streaming the bound
    /// itself on a grid from `t = 0`.
    h: f64,
    /// The state at the last grid point and its time.
    base: [f64; NX],
    t_base: f64,
    /// The state and outputs at the simulation's time.
    x: [f64; NX],
    y: [f64; NY],
    /// `base` in the order of `states`, then `t_base`: what [`Simulation::state`] returns.
    packed: Vec<f64>,
    /// Why the integration stopped (a chamber volume ≤ 0), with the time.
    fault: Option<String>,
    /// Per output, the nonzero gains `∂y/∂x` and `∂y/∂w` of those affine in both
    /// ([`Rate::Affine`], [`Simulation::output_rate`]).
    gains: Vec<Gains>,
}

/// `(∂y/∂x by state, ∂y/∂w by input index)` of one output, nonzero entries.
type Gains = (Vec<(State, f64)>, Vec<(usize, f64)>);

/// [`ExpRk4::gains`], probed with unit changes of each state and input from rest: exact for the
/// affine outputs (their differences are exact, e.g. a pressure state of 10⁷ Pa plus 1 Pa).
fn affine_gains(cl: &ClosedLoop<Chambers>, states: &[State]) -> Vec<Gains> {
    let (rest, w0) = (cl.rest(), [0.0; NW]);
    let y0 = cl.eval(&rest, &w0).1;
    let probe = |x: &[f64; NX], w: &[f64; NW]| {
        let y = cl.eval(x, w).1;
        std::array::from_fn::<f64, NY, _>(|i| y[i] - y0[i])
    };
    let by_state: Vec<(State, [f64; NY])> = states
        .iter()
        .map(|&s| {
            let mut x = rest;
            x[s as usize] += 1.0;
            (s, probe(&x, &w0))
        })
        .collect();
    let by_input: Vec<[f64; NY]> = (0..NW)
        .map(|j| {
            let mut w = w0;
            w[j] = 1.0;
            probe(&rest, &w)
        })
        .collect();
    crate::plant::OUTPUTS
        .iter()
        .map(|&o| {
            let i = o as usize;
            if o.rate() != Rate::Affine {
                return (Vec::new(), Vec::new());
            }
            let states = by_state.iter().map(|(s, d)| (*s, d[i])).filter(|e| e.1 != 0.0).collect();
            let inputs = by_input.iter().enumerate().map(|(j, d)| (j, d[i])).filter(|e| e.1 != 0.0).collect();
            (states, inputs)
        })
        .collect()
}

/// The ETDRK4 coefficients of the chamber pressures with own rates `λ` (≤ 0) over a step `h`,
/// from `φₖ(z) = Σⱼ zʲ/(j + k)!` at `z = λh` and `z/2`: `e^{z/2}`, `q = h/2·φ₁(z/2)` and the
/// weights `h·(φ₁ − 3φ₂ + 4φ₃)`, `h·(2φ₂ − 4φ₃)` (each middle stage), `h·(4φ₃ − φ₂)` at `z`.
/// For `λ = 0` they are classical RK4's 1, h/2, h/6, h/3, h/6.
#[derive(Clone, Copy, Debug)]
struct Weights {
    e_half: [f64; 4],
    q: [f64; 4],
    b1: [f64; 4],
    b23: [f64; 4],
    b4: [f64; 4],
}

/// Below this `|z/2|` the φ functions are summed as series (9 terms leave < 10⁻¹⁶), above by
/// their closed forms `φₖ₊₁ = (φₖ − 1/k!)/w`, which cancel for small `w`.
const PHI_SERIES: f64 = 0.125;

/// `1/(j + 3)!` for `j = 0 … 8`: the series of `φ₃`.
const PHI3_SERIES: [f64; 9] = [
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
];

/// `(e^w, φ₁(w), φ₂(w), φ₃(w))` by their series, `φ₃` in Estrin's scheme and the others as
/// `φₖ = Σⱼ₌₀^{2−k} wʲ/(j + k)! + w^{3−k}·φ₃`: each a few operations deep instead of a 12-term
/// Horner chain, which sat on the step's critical path (the first stage needs `φ₁`).
#[inline(always)]
fn phi_series(w: f64) -> (f64, f64, f64, f64) {
    let c = PHI3_SERIES;
    let w2 = w * w;
    let (w3, w4) = (w2 * w, w2 * w2);
    let low = (c[0] + c[1] * w) + (c[2] + c[3] * w) * w2;
    let high = (c[4] + c[5] * w) + (c[6] + c[7] * w) * w2;
    let p3 = (low + high * w4) + c[8] * (w4 * w4);
    let p2 = 0.5 + w * p3;
    let p1 = (1.0 + 0.5 * w) + w2 * p3;
    let e = (1.0 + w + 0.5 * w2) + w3 * p3;
    (e, p1, p2, p3)
}

impl Weights {
    #[inline(always)]
    fn new(h: f64, lambda: &[f64; 4]) -> Self {
        let w = lambda.map(|l| 0.5 * h * l);
        let (mut e, mut p1, mut p2, mut p3) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
        if w.iter().all(|w| w.abs() < PHI_SERIES) {
            // The usual case (slow pressures): four independent series, side by side.
            for k in 0..4 {
                (e[k], p1[k], p2[k], p3[k]) = phi_series(w[k]);
            }
        } else {
            for k in 0..4 {
                (e[k], p1[k], p2[k], p3[k]) = phi(w[k]);
            }
        }
        let mut out = Weights { e_half: e, q: [0.0; 4], b1: [0.0; 4], b23: [0.0; 4], b4: [0.0; 4] };
        for k in 0..4 {
            // At z = 2w: φₖ(2w) = 2⁻ᵏ·(e^w·φₖ(w) + Σⱼ₌₁ᵏ φⱼ(w)/(k − j)!), free of cancellation.
            let phi1 = 0.5 * (e[k] * p1[k] + p1[k]);
            let phi2 = 0.25 * (e[k] * p2[k] + p1[k] + p2[k]);
            let phi3 = 0.125 * (e[k] * p3[k] + 0.5 * p1[k] + p2[k] + p3[k]);
            out.q[k] = 0.5 * h * p1[k];
            out.b1[k] = h * (phi1 - 3.0 * phi2 + 4.0 * phi3);
            out.b23[k] = h * (2.0 * phi2 - 4.0 * phi3);
            out.b4[k] = h * (4.0 * phi3 - phi2);
        }
        out
    }
}

/// `(e^w, φ₁(w), φ₂(w), φ₃(w))`: the series below [`PHI_SERIES`], the closed forms above.
fn phi(w: f64) -> (f64, f64, f64, f64) {
    if w.abs() < PHI_SERIES {
        phi_series(w)
    } else {
        let p1 = w.exp_m1() / w;
        let p2 = (p1 - 1.0) / w;
        (w.exp(), p1, p2, (p2 - 0.5) / w)
    }
}

impl ExpRk4 {
    fn new(p: &Params, cl: ClosedLoop<Chambers>, dt: Option<f64>) -> Self {
        let rest = cl.rest();
        let sys = cl.linearise(&rest, &[0.0; NW]);
        let bound = p.h_max.min(RK4_STABLE / cl.stiffness());
        let h = match dt {
            Some(dt) => dt / (dt / bound).ceil(),
            None => bound,
        };
        let states = cl.states();
        let gains = affine_gains(&cl, &states);
        let mut r = ExpRk4 {
            states,
            sys,
            h,
            base: rest,
            t_base: 0.0,
            x: rest,
            y: [0.0; NY],
            packed: Vec::new(),
            fault: None,
            gains,
            cl,
        };
        r.pack();
        r
    }

    fn pack(&mut self) {
        self.packed.clear();
        self.packed.extend(self.states.iter().map(|&s| self.base[s as usize]));
        self.packed.push(self.t_base);
    }

    /// One ETDRK4 step of length `h` from `x` at `t`, inputs `w(t)`: with `N(u) = f(u) − λ·(u − x)`
    /// (`λ` the pressures' own rates at `x`, 0 elsewhere, where this is classical RK4),
    /// `a = x + q·f(x)`, `b = x + q·N(a)`, `c = x + e_half·(a − x) + q·(2·N(b) − f(x))`,
    /// `x⁺ = x + b1·f(x) + b23·(N(a) + N(b)) + b4·N(c)`.
    #[inline(always)]
    fn step(&self, x: &[f64; NX], t: f64, h: f64, w: &impl Fn(f64) -> [f64; NW]) -> [f64; NX] {
        let lambda = self.cl.pressure_decay(x);
        let p = CHAMBER_PRESSURES.map(|s| s as usize);
        let wt = Weights::new(h, &lambda);
        #[inline(always)]
        fn residual(
            cl: &ClosedLoop<Chambers>,
            lambda: &[f64; 4],
            x: &[f64; NX],
            w: &[f64; NW],
            u: &[f64; NX],
        ) -> [f64; NX] {
            let mut f = cl.eval(u, w).0;
            for (k, s) in CHAMBER_PRESSURES.into_iter().enumerate() {
                let i = s as usize;
                f[i] -= lambda[k] * (u[i] - x[i]);
            }
            f
        }
        let f = |w: &[f64; NW], u: &[f64; NX]| residual(&self.cl, &lambda, x, w, u);
        let (w0, w_mid, w1) = (w(t), w(t + 0.5 * h), w(t + h));
        let n1 = self.cl.eval(x, &w0).0;
        let mut a = *x;
        for i in 0..NX {
            a[i] += 0.5 * h * n1[i];
        }
        for (k, &i) in p.iter().enumerate() {
            a[i] = x[i] + wt.q[k] * n1[i];
        }
        let n2 = f(&w_mid, &a);
        let mut b = *x;
        for i in 0..NX {
            b[i] += 0.5 * h * n2[i];
        }
        for (k, &i) in p.iter().enumerate() {
            b[i] = x[i] + wt.q[k] * n2[i];
        }
        let n3 = f(&w_mid, &b);
        let mut c = *x;
        for i in 0..NX {
            c[i] += h * n3[i];
        }
        for (k, &i) in p.iter().enumerate() {
            c[i] = x[i] + wt.e_half[k] * (a[i] - x[i]) + wt.q[k] * (2.0 * n3[i] - n1[i]);
        }
        let n4 = f(&w1, &c);
        let mut next = *x;
        for i in 0..NX {
            next[i] += h / 6.0 * (n1[i] + 2.0 * (n2[i] + n3[i]) + n4[i]);
        }
        // docs/MODEL.md §10: a chamber pressure never falls below 0; the rates' floor alone lets
        // one step overshoot it.
        for (k, &i) in p.iter().enumerate() {
            let v = x[i] + wt.b1[k] * n1[i] + wt.b23[k] * (n2[i] + n3[i]) + wt.b4[k] * n4[i];
            next[i] = v.max(0.0);
        }
        next
    }

    /// Integrates from the last grid point to `end` over the internal grid `origin + j·h`
    /// (the grid ends at `boundary`, the next record sample, if any).
    fn integrate(
        &mut self,
        end: f64,
        origin: f64,
        boundary: Option<f64>,
        w: &impl Fn(f64) -> [f64; NW],
        w_end: [f64; NW],
    ) {
        if self.fault.is_none() {
            #[cfg(target_arch = "x86_64")]
            if crate::lti::has_avx() {
                // SAFETY: the CPU has AVX (checked at run time).
                unsafe { self.grid_avx(end, origin, boundary, w) };
            } else {
                self.grid(end, origin, boundary, w);
            }
            #[cfg(not(target_arch = "x86_64"))]
            self.grid(end, origin, boundary, w);
        }
        self.pack();
        self.y = self.cl.eval(&self.x, &w_end).1;
    }

    /// [`Self::grid`] compiled with AVX: its three-operand forms save the register copies of
    /// the rates' scalar code (no FMA, so the arithmetic and its rounding are the portable
    /// code's on every machine).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn grid_avx(&mut self, end: f64, origin: f64, boundary: Option<f64>, w: &impl Fn(f64) -> [f64; NW]) {
        self.grid(end, origin, boundary, w)
    }

    /// The steps of [`Self::integrate`] (without a fault).
    #[inline(always)]
    fn grid(&mut self, end: f64, origin: f64, boundary: Option<f64>, w: &impl Fn(f64) -> [f64; NW]) {
        let snap = BOUNDARY_SNAP * self.h;
        loop {
            let j = floor((self.t_base - origin) / self.h + BOUNDARY_SNAP) + 1.0;
            let mut g = origin + j * self.h;
            if let Some(b) = boundary {
                if g > b - snap {
                    g = b;
                }
            }
            if g > end + snap {
                self.x = self.step(&self.base, self.t_base, end - self.t_base, w);
                break;
            }
            let g = if g >= end - snap { end } else { g };
            self.base = self.step(&self.base, self.t_base, g - self.t_base, w);
            self.t_base = g;
            if let Some((actuator, chamber, y)) = self.cl.empty_chamber(&self.base) {
                self.fault = Some(format!(
                    "{actuator} chamber {chamber:?} volume V0 {} A·y ≤ 0 at y = {:.1} mm, t = {g:.6} s: the piston has \
                     passed the end of its cylinder (end cushions too soft for this run; raise {actuator}.stop.k)",
                    if chamber == crate::hydraulics::Chamber::A { "+" } else { "−" },
                    1e3 * y
                ));
                self.x = self.base;
                break;
            }
            if g == end {
                self.x = self.base;
                break;
            }
        }
    }
}

/// How a simulation advances: the exact discretisation of the linear loop or the exponential
/// RK4 on the nonlinear one. The linear engine stays inline (its `[x; w; 1]` buffer is read on every output
/// and step: no pointer to follow on the hot path); a simulation is one per run.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
enum Engine {
    Exact(Exact),
    ExpRk4(Box<ExpRk4>),
}

/// A running closed loop.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// `None` when streaming.
    record: Option<Samples>,
    t: f64,
    /// The inputs a master sets, indexed by [`Input`] (the record parts' entries are unused).
    ramps: [Ramp; NW],
    engine: Engine,
}

impl Simulation {
    /// A loop at rest at `t = 0`: plant `p` (its servo-hydraulics model, docs/MODEL.md §2 or §10)
    /// controlled with `design`'s gains.
    pub fn new(p: &Params, design: &Design, excitation: Excitation) -> Self {
        let (stream, record) = match excitation {
            Excitation::Record(r) => (None, Some(Samples::Reference(r))),
            Excitation::Parts(p) => (None, Some(Samples::Parts(p))),
            Excitation::Stream { f_split } => (Some(f_split), None),
        };
        let engine = match p.hydraulics {
            HydraulicsModel::Linear => Engine::Exact(Exact::new(ClosedLoop::new(p, design, stream))),
            HydraulicsModel::Nonlinear => Engine::ExpRk4(Box::new(ExpRk4::new(
                p,
                ClosedLoop::nonlinear(p, design, stream),
                record.as_ref().map(Samples::dt),
            ))),
        };
        let mut sim = Simulation { record, t: 0.0, ramps: [Ramp::default(); NW], engine };
        sim.refresh_inputs();
        sim
    }

    /// Brings the outputs up to date with the inputs at the current time.
    fn refresh_inputs(&mut self) {
        let w = self.inputs_at(self.t);
        match &mut self.engine {
            Engine::Exact(e) => e.set_w(w),
            Engine::ExpRk4(r) => r.y = r.cl.eval(&r.x, &w).1,
        }
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The state to save and [`Self::restore`]: the loop's states in the order of
    /// [`ClosedLoop::states`]; for the nonlinear model those at its last internal grid point,
    /// followed by that point's time.
    pub fn state(&self) -> &[f64] {
        match &self.engine {
            Engine::Exact(e) => &e.z[..e.n],
            Engine::ExpRk4(r) => &r.packed,
        }
    }

    /// Whether every state at the current time is finite (else the index of one that is not).
    pub fn non_finite_state(&self) -> Option<usize> {
        let x = match &self.engine {
            Engine::Exact(e) => &e.z[..e.n],
            Engine::ExpRk4(r) => &r.x[..],
        };
        // One sum instead of a test per value: `v·0` is NaN exactly when `v` is not finite.
        if x.iter().fold(0.0, |s, v| s + v * 0.0) != 0.0 {
            return Some(x.iter().position(|v| !v.is_finite()).unwrap_or(0));
        }
        None
    }

    /// Why the simulation cannot go on (a chamber volume ≤ 0 in the nonlinear model), if so.
    pub fn fault(&self) -> Option<&str> {
        match &self.engine {
            Engine::Exact(_) => None,
            Engine::ExpRk4(r) => r.fault.as_deref(),
        }
    }

    /// Restores a state saved with [`Self::state`] at time `t`, with the inputs `f_ext` and
    /// `a_in`; `false` if it does not fit.
    pub fn restore(&mut self, t: f64, state: &[f64], f_ext: Ramp, a_in: Ramp) -> bool {
        self.ramps[Input::FExt as usize] = f_ext;
        self.ramps[Input::AIn as usize] = a_in;
        let (record, ramps) = (&self.record, self.ramps);
        match &mut self.engine {
            Engine::Exact(e) => {
                if state.len() != e.n {
                    return false;
                }
                e.z[..e.n].copy_from_slice(state);
            }
            Engine::ExpRk4(r) => {
                let n = r.states.len();
                let Some((&t_base, x)) = state.split_last().filter(|(_, x)| x.len() == n) else { return false };
                if !(t_base <= t && t - t_base <= r.h * (1.0 + BOUNDARY_SNAP)) {
                    return false;
                }
                let mut base = [0.0; NX];
                for (&s, &v) in r.states.iter().zip(x) {
                    base[s as usize] = v;
                }
                r.base = base;
                r.t_base = t_base;
                r.fault = None;
                let (_, _, w) = stage_inputs(record, ramps, t_base);
                r.x = if t == t_base { base } else { r.step(&base, t_base, t - t_base, &w) };
                r.pack();
            }
        }
        self.t = t;
        self.refresh_inputs();
        true
    }

    /// The external force (N) and streamed reference (m/s²) held from now on.
    pub fn set_inputs(&mut self, f_ext: f64, a_in: f64) {
        self.set_ramps(Ramp::held(f_ext), Ramp::held(a_in));
    }

    /// The external force (N) and streamed reference (m/s²) from now on, as ramps.
    pub fn set_ramps(&mut self, f_ext: Ramp, a_in: Ramp) {
        let new = [(Input::FExt as usize, f_ext), (Input::AIn as usize, a_in)];
        if new.iter().all(|(i, r)| self.ramps[*i].same(r)) {
            return;
        }
        if let Engine::ExpRk4(r) = &mut self.engine {
            // The inputs jump here: the state now is where the next steps start.
            r.base = r.x;
            r.t_base = self.t;
            r.pack();
        }
        for (i, r) in new {
            self.ramps[i] = r;
        }
        self.refresh_inputs();
    }

    /// The value of an input a master sets (`F_ext`, `a_in`) now.
    pub fn input(&self, input: Input) -> f64 {
        self.ramps[input as usize].at(self.t)
    }

    /// `∂y/∂w_input` at the current instant, indexed by [`Output`]: how much each output moves
    /// when `input` is changed now, before the next step (the direct feedthrough a coupling
    /// master must solve with). Exact in both models: the column of `D` of the linear loop, and
    /// the nonlinear one's outputs are affine in the inputs at a given state (accelerations are
    /// forces over masses, the valve commands feed accelerations back linearly).
    pub fn feedthrough(&self, input: Input) -> [f64; NY] {
        std::array::from_fn(|i| self.system().d[(i, input as usize)])
    }

    /// The linear system being simulated (the nonlinear model: its linearisation at rest).
    pub fn system(&self) -> &LinearSystem {
        match &self.engine {
            Engine::Exact(e) => &e.sys,
            Engine::ExpRk4(r) => &r.sys,
        }
    }

    /// Coupled closed-loop eigenvalues (both loops, isolation layer, signal generators and, when
    /// streaming, the split filter; the nonlinear model linearised at rest). All real parts
    /// negative ⇔ the parameter set is stable (at rest).
    pub fn eigenvalues(&self) -> Result<Vec<Complex<f64>>, EigenError> {
        self.system().eigenvalues()
    }

    /// Record duration in table time (s), `None` when streaming.
    pub fn duration(&self) -> Option<f64> {
        self.record.as_ref().map(Samples::duration)
    }

    /// The internal step of the nonlinear model (s), `None` for the linear one (exact).
    pub fn internal_step(&self) -> Option<f64> {
        match &self.engine {
            Engine::Exact(_) => None,
            Engine::ExpRk4(r) => Some(r.h),
        }
    }

    /// Advances by `h > 0` seconds.
    pub fn advance(&mut self, h: f64) {
        let _ = self.advance_observed(h, |_| Ok::<(), std::convert::Infallible>(()));
    }

    /// Advances by `h > 0` seconds and calls `observe` at every record sample time reached
    /// (when streaming, at the step's end): what is checked there is the same for any
    /// communication step. An `Err` of `observe` stops the step there and is returned.
    pub fn advance_observed<E>(&mut self, h: f64, mut observe: impl FnMut(&Self) -> Result<(), E>) -> Result<(), E> {
        let t_end = self.t + h;
        loop {
            let (end, last, sample) = self.next_boundary(t_end);
            let w1 = self.inputs_at(end);
            match &mut self.engine {
                Engine::Exact(e) => e.segment(self.t, end, last.then_some(h), w1),
                Engine::ExpRk4(r) => {
                    let (record, ramps) = (&self.record, self.ramps);
                    let (origin, boundary, w) = stage_inputs(record, ramps, r.t_base);
                    r.integrate(end, origin, boundary, &w, w1);
                }
            }
            self.t = end;
            if sample {
                observe(self)?;
            }
            if last {
                return Ok(());
            }
        }
    }

    /// End of the next piece, whether it is the step's last and whether it ends on a sample:
    /// the next record sample time (also when the step ends within [`BOUNDARY_SNAP`] of it), or
    /// `t_end` (a sample when streaming).
    fn next_boundary(&self, t_end: f64) -> (f64, bool, bool) {
        let Some(r) = &self.record else { return (t_end, true, true) };
        let dt = r.dt();
        let k = floor(self.t / dt + BOUNDARY_SNAP);
        let boundary = (k + 1.0) * dt;
        let snap = BOUNDARY_SNAP * dt;
        if boundary < t_end - snap {
            (boundary, false, true)
        } else if boundary <= t_end + snap {
            (boundary, true, true)
        } else {
            (t_end, true, false)
        }
    }

    /// Inputs at time `t`: the record parts interpolated (zero after the record), the ramps' values.
    fn inputs_at(&self, t: f64) -> [f64; NW] {
        inputs_at(&self.record, self.ramps, t)
    }

    /// Rates of the inputs now (per second): the record parts' slopes ahead, the ramps' rates.
    fn input_rates(&self) -> [f64; NW] {
        let mut r = self.ramps.map(|r| r.rate);
        if let Some(record) = &self.record {
            (r[Input::ALow as usize], r[Input::AHigh as usize]) = record.slope(self.t);
        }
        r
    }

    /// The time derivative of output `o` now, along the trajectory ahead (the record's segment
    /// ahead, the ramps' rates): `None` where the model does not give it exactly
    /// ([`Output::rate`]). The linear loop gives every output's, `ẏ = C·(A·x + B·w) + D·ẇ`; the
    /// nonlinear one those affine in the state and the inputs ([`Rate::Affine`]),
    /// `ẏ = ∂y/∂x·f(x, w) + ∂y/∂w·ẇ` with constant gains.
    pub fn output_rate(&self, o: Output) -> Option<f64> {
        let rates = self.input_rates();
        match &self.engine {
            Engine::Exact(e) => {
                let (sys, n, z) = (&e.sys, e.n, &e.z);
                let w = &z[n..n + NW];
                let mut y = 0.0;
                for j in 0..n {
                    let c = sys.c[(o as usize, j)];
                    if c != 0.0 {
                        let dx: f64 = (0..n).map(|k| sys.a[(j, k)] * z[k]).sum::<f64>()
                            + (0..NW).map(|k| sys.b[(j, k)] * w[k]).sum::<f64>();
                        y += c * dx;
                    }
                }
                Some(y + (0..NW).map(|k| sys.d[(o as usize, k)] * rates[k]).sum::<f64>())
            }
            Engine::ExpRk4(r) if o.rate() == Rate::Affine => {
                let dx = r.cl.eval(&r.x, &self.inputs_at(self.t)).0;
                let (states, inputs) = &r.gains[o as usize];
                let from_states: f64 = states.iter().map(|&(s, c)| c * dx[s as usize]).sum();
                Some(from_states + inputs.iter().map(|&(i, c)| c * rates[i]).sum::<f64>())
            }
            Engine::ExpRk4(_) => None,
        }
    }

    /// Output `o` at the current time (with the inputs held now).
    pub fn output(&self, o: Output) -> f64 {
        match &self.engine {
            Engine::Exact(e) => e.outputs.eval(o as usize, &e.z),
            Engine::ExpRk4(r) => r.y[o as usize],
        }
    }

    /// Every output at the current time, indexed by [`Output`].
    pub fn outputs(&self) -> [f64; NY] {
        match &self.engine {
            Engine::Exact(e) => e.outputs.all(&e.z),
            Engine::ExpRk4(r) => r.y,
        }
    }

    /// The selection of `outputs`, to be read with [`Self::selected`].
    pub fn selection<const K: usize>(&self, outputs: [Output; K]) -> Selection<K> {
        let terms = match &self.engine {
            Engine::Exact(e) => {
                let rows = &e.outputs;
                outputs
                    .iter()
                    .enumerate()
                    .flat_map(|(k, &o)| {
                        rows.entries[rows.start[o as usize]..rows.start[o as usize + 1]]
                            .iter()
                            .map(move |&(j, c)| (k, j, c))
                    })
                    .collect()
            }
            Engine::ExpRk4(_) => Vec::new(),
        };
        Selection { terms, outputs }
    }

    /// The selected outputs at the current time, each the same to the bit as [`Self::output`]
    /// (the same terms summed in the same order from `+0`).
    #[inline]
    pub fn selected<const K: usize>(&self, s: &Selection<K>) -> [f64; K] {
        match &self.engine {
            Engine::Exact(e) => {
                let mut y = [0.0; K];
                for &(k, j, c) in &s.terms {
                    if let Some(v) = y.get_mut(k) {
                        *v += c * e.z[j & (Z_LEN - 1)];
                    }
                }
                y
            }
            Engine::ExpRk4(r) => s.outputs.map(|o| r.y[o as usize]),
        }
    }
}

/// Inputs at time `t`: the record parts interpolated (zero after the record), the `ramps` values.
#[inline]
fn inputs_at(record: &Option<Samples>, ramps: [Ramp; NW], t: f64) -> [f64; NW] {
    let mut w = [0.0; NW];
    for i in RAMPED {
        w[i as usize] = ramps[i as usize].at(t);
    }
    if let Some(r) = record {
        (w[Input::ALow as usize], w[Input::AHigh as usize]) = r.interpolate(t);
    }
    w
}

/// The inputs the nonlinear engine's stages see from the grid point `t_base` on: the start and
/// end of the record sample interval holding it (`None` when streaming) and the inputs over it,
/// affine in time there (interpolated from the interval's ends, not looked up in the record per
/// stage, 7 % of a step). The same for a run and for a state restored at `t_base`, so that it
/// continues bit for bit; outputs read the record itself ([`inputs_at`]).
fn stage_inputs(
    record: &Option<Samples>,
    ramps: [Ramp; NW],
    t_base: f64,
) -> (f64, Option<f64>, impl Fn(f64) -> [f64; NW]) {
    let (origin, boundary, dt) = match record {
        Some(rec) => {
            let dt = rec.dt();
            let k = floor(t_base / dt + BOUNDARY_SNAP);
            (k * dt, Some((k + 1.0) * dt), dt)
        }
        None => (0.0, None, 1.0),
    };
    let w0 = inputs_at(record, ramps, origin);
    let w1 = boundary.map_or(w0, |b| inputs_at(record, ramps, b));
    let mut slope = [0.0; NW];
    for i in 0..NW {
        slope[i] = (w1[i] - w0[i]) / dt;
    }
    // The set inputs are ramps of their own (also when streaming, without a sample interval).
    for i in RAMPED {
        slope[i as usize] = ramps[i as usize].rate;
    }
    let w = move |t: f64| {
        let mut w = w0;
        for i in 0..NW {
            w[i] += (t - origin) * slope[i];
        }
        w
    };
    (origin, boundary, w)
}

/// `x.floor()`; `as` truncation for `x ≥ 0` (the same value, without the libm call that
/// baseline x86-64 needs for `floor`; through `i64`, one instruction each way, where `u64`
/// takes a dozen).
#[inline]
fn floor(x: f64) -> f64 {
    if (0.0..9.0e15).contains(&x) {
        (x as i64) as f64
    } else {
        x.floor()
    }
}

/// Where `t` is on a grid of `n` samples `dt` apart: `Ok((k, frac))` with `t = (k + frac)·dt`,
/// `0 ≤ frac < 1`, `k < n`; outside the record the value there, `Err(0)` (`Err(NaN)` for a NaN `t`).
#[inline]
fn grid(t: f64, dt: f64, n: usize) -> Result<(usize, f64), f64> {
    let pos = t / dt;
    // Also `pos` NaN, which the comparisons below would not catch.
    if !(pos >= 0.0) {
        return Err(if pos.is_nan() { f64::NAN } else { 0.0 });
    }
    if pos >= n as f64 {
        return Err(0.0);
    }
    let k = floor(pos);
    Ok((k as usize, pos - k))
}

/// Sample `k` of `s`, zero past the end.
#[inline]
fn at(s: &[f64], k: usize) -> f64 {
    s.get(k).copied().unwrap_or(0.0)
}

/// Linear interpolation of samples `s` (at `k·dt`) at `t`, with `s[N] = 0` and zero beyond
/// (docs/MODEL.md §4 step 5).
pub fn interpolate(s: &[f64], dt: f64, t: f64) -> f64 {
    match grid(t, dt, s.len()) {
        Ok((k, frac)) => at(s, k) * (1.0 - frac) + at(s, k + 1) * frac,
        Err(v) => v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ETDRK4 weights: classical RK4's where the rate is 0, the φ functions' closed forms
    /// elsewhere (to round-off on both sides of the series' range), and the exact solution of
    /// `P' = λ·(P − P*)` in one step however stiff (`λh` to −10⁴).
    #[test]
    fn exponential_weights() {
        let h = 1e-4;
        let w = Weights::new(h, &[0.0; 4]);
        assert_eq!((w.e_half[0], w.q[0]), (1.0, 0.5 * h));
        for (got, want) in [(w.b1[0], h / 6.0), (w.b23[0], h / 3.0), (w.b4[0], h / 6.0)] {
            assert!((got - want).abs() < 1e-15 * want, "{got} {want}");
        }
        for z in [-1e-6, -0.01, -0.249, -0.251, -1.0, -7.0, -100.0, -1e4] {
            let w = Weights::new(h, &[z / h, 0.0, 0.0, 0.0]);
            // Closed forms in f64 lose ≈ ε/|z|³ in φ₃: compared only where they are good to 10⁻¹².
            if z <= -0.01 {
                let phi1 = z.exp_m1() / z;
                let phi2 = (phi1 - 1.0) / z;
                let phi3 = (phi2 - 0.5) / z;
                // Relative to the size of the terms that cancel in each weight.
                let tol = 1e-12f64.max(1e-15 / z.abs().powi(3)) * h * (phi1 + 3.0 * phi2 + 4.0 * phi3);
                let close = |a: f64, b: f64| (a - b).abs() <= tol;
                let e = (0.5 * z).exp();
                assert!((w.e_half[0] - e).abs() <= 1e-12 * e, "z {z}: e_half");
                assert!(close(w.b1[0], h * (phi1 - 3.0 * phi2 + 4.0 * phi3)), "z {z}: b1");
                assert!(close(w.b23[0], h * (2.0 * phi2 - 4.0 * phi3)), "z {z}: b23");
                assert!(close(w.b4[0], h * (4.0 * phi3 - phi2)), "z {z}: b4");
            }
            // u' = λ(u − u*) with the weights of one step: f = λ(u − u*), N = −λu* + λ·x = f(x)
            // at every stage, so u⁺ = x + (b1 + 2·b23 + b4)·f(x) must equal u* + e^z·(x − u*).
            let (x, target) = (1.0, 3.0);
            let f = z / h * (x - target);
            let next = x + (w.b1[0] + 2.0 * w.b23[0] + w.b4[0]) * f;
            let exact = target + z.exp() * (x - target);
            assert!((next - exact).abs() < 1e-13, "z {z}: {next} vs {exact}");
        }
    }

    /// A chamber in the laminar band of a fully open valve near the stroke end, the stiffest
    /// state the loop has (`λ ≈ −8.2·10⁴ 1/s`, `λh ≈ −8.2` at `h = 10⁻⁴ s`, where one classical
    /// RK4 step amplifies an error 150-fold): ten exponential steps of `h_max` follow a 100 times
    /// finer integration as the chamber leaves the band (the piston accelerates).
    #[test]
    fn the_stiff_chamber_mode_is_stable_at_h_max() {
        let p = Params { hydraulics: HydraulicsModel::Nonlinear, ..Params::default() };
        let d = crate::design::design(&p).unwrap();
        let cl = ClosedLoop::nonlinear(&p, &d, None);
        let r = ExpRk4::new(&p, cl, Some(0.002));
        assert_eq!(r.h, p.h_max, "the chamber pressures no longer bound the step");
        let (lower, _) = r.cl.actuators();
        let (ps, _) = lower.supply();
        let mut x = r.cl.rest();
        x[State::Xv1 as usize] = 1.0;
        x[State::U1 as usize] = -0.99 * lower.stroke;
        x[State::U2 as usize] = x[State::U1 as usize];
        x[State::Pl1 as usize] = ps - 0.5e-4 * ps;
        let lambda = r.cl.pressure_decay(&x)[0];
        assert!(lambda * r.h < -8.0, "λh = {}", lambda * r.h);
        let w = |_: f64| [0.0; NW];
        let (mut coarse, mut fine) = (x, x);
        for k in 0..10 {
            coarse = r.step(&coarse, k as f64 * r.h, r.h, &w);
            for j in 0..100 {
                let h = r.h / 100.0;
                fine = r.step(&fine, k as f64 * r.h + j as f64 * h, h, &w);
            }
            let (pc, pf) = (coarse[State::Pl1 as usize], fine[State::Pl1 as usize]);
            assert!((pc - pf).abs() < 1e-5 * ps, "step {k}: Pa {pc} Pa, finer {pf} Pa");
        }
    }

    /// Summing `t += h` drifts off the sample grid by more than `BOUNDARY_SNAP·dt` after ~3·10⁵
    /// samples; steps that end at a sample time must end exactly on it, or every later step cuts
    /// a round-off sliver (and computes new matrix exponentials). And equal steps share one
    /// discretisation however far `t` grows (the round-off of `t_end − t` grows with it).
    fn exact(sim: &Simulation) -> &Exact {
        match &sim.engine {
            Engine::Exact(e) => e,
            Engine::ExpRk4(_) => panic!("the linear model"),
        }
    }

    #[test]
    fn long_runs_stay_on_the_sample_grid() {
        let p = Params::default();
        let d = crate::design::design(&p).unwrap();
        let dt = 0.002;
        for (n, h) in [(350_000usize, dt), (200_000, 0.001)] {
            let zeros = vec![0.0; n];
            let reference = Reference { dt, a: zeros.clone(), low: zeros.clone(), high: zeros };
            let mut sim = Simulation::new(&p, &d, Excitation::Record(Arc::new(reference)));
            let steps = (n as f64 * dt / h).round() as usize;
            let mut exponentials = 0;
            for _ in 0..steps {
                let before = exact(&sim).cache.last().map(|c| c.h);
                sim.advance(h);
                exponentials += usize::from(exact(&sim).cache.last().map(|c| c.h) != before);
            }
            assert_eq!(sim.time(), n as f64 * dt, "h = {h}");
            assert_eq!(exponentials, 1, "h = {h}: {exponentials} discretisations");
        }
    }

    /// The sparse outputs and selections are the dense `C·x + D·w` (summed in column order) to
    /// the bit.
    #[test]
    fn sparse_outputs_are_the_dense_product() {
        let p = Params::default();
        let d = crate::design::design(&p).unwrap();
        let n = 64;
        let a: Vec<f64> = (0..n).map(|k| ((k * 7919) % 61) as f64 / 7.0 - 4.0).collect();
        let reference = Reference {
            dt: 0.002,
            a: a.clone(),
            low: a.iter().map(|v| 0.5 * v).collect(),
            high: a.iter().map(|v| 0.5 * v).collect(),
        };
        let mut sim = Simulation::new(&p, &d, Excitation::Record(Arc::new(reference)));
        sim.set_inputs(1234.5, 0.0);
        for _ in 0..40 {
            sim.advance(0.0015);
            let y = sim.outputs();
            let w = sim.inputs_at(sim.time());
            let z: Vec<f64> = sim.state().iter().chain(&w).chain(&[1.0]).copied().collect();
            let (sys, n) = (sim.system(), sim.system().n_states());
            let y0 = ClosedLoop::new(&p, &d, None).output_offset();
            for (i, &yi) in y.iter().enumerate().take(NY) {
                let mut dense = 0.0;
                for (j, zj) in z.iter().enumerate() {
                    let c = if j < n {
                        sys.c[(i, j)]
                    } else if j < n + NW {
                        sys.d[(i, j - n)]
                    } else {
                        y0[i]
                    };
                    dense += c * zj;
                }
                assert_eq!(yi.to_bits(), dense.to_bits(), "output {i}");
                assert_eq!(sim.output(crate::plant::OUTPUTS[i]).to_bits(), dense.to_bits());
            }
            let picked = [crate::plant::OUTPUTS[3], crate::plant::OUTPUTS[NY - 1], crate::plant::OUTPUTS[3]];
            let selected = sim.selected(&sim.selection(picked));
            for (v, o) in selected.iter().zip(picked) {
                assert_eq!(v.to_bits(), y[o as usize].to_bits(), "{o:?}");
            }
        }
    }

    #[test]
    fn interpolation_ramps_to_zero_after_the_record() {
        let s = [1.0, 3.0];
        assert_eq!(interpolate(&s, 0.5, 0.25), 2.0);
        assert_eq!(interpolate(&s, 0.5, 0.75), 1.5);
        assert_eq!(interpolate(&s, 0.5, 1.0), 0.0);
        assert_eq!(interpolate(&s, 0.5, 7.0), 0.0);
    }
}
