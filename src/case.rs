//! One whole test case: record → reference → design → stability check → simulation sampled at
//! the record's table-time steps → metrics (docs/MODEL.md §4–§6, §8).

use crate::capacity::{Check, CHECKS, PER_ACTUATOR};
use crate::design::{design, Design, DesignError};
use crate::iterate::{CapacityUse, Played, Table};
use crate::lti::EigenError;
use crate::metrics::{correlation, frequency_domain_error, nrmse, peak, peak_error, pga_error, Tracking};
use crate::params::{HydraulicsModel, Layout, Params};
use crate::plant::{ClosedLoop, Output, NW, NY};
use crate::records::Record;
use crate::signal::{fft_split, Reference, SignalError, SignalParams};
use crate::sim::{Excitation, Simulation};
use crate::spectrum::{default_periods, pseudo_acceleration, share_within, BAND, DAMPING, PERIOD_RANGE};
use nalgebra::Complex;
use std::fmt;
use std::sync::Arc;

/// Why a case cannot be run.
#[derive(Clone, Debug, PartialEq)]
pub enum CaseError {
    Design(DesignError),
    Signal(SignalError),
    Eigen(EigenError),
    /// The coupled closed loop has an eigenvalue with a non-negative real part.
    Unstable {
        eigenvalue: Complex<f64>,
    },
    /// The nonlinear model stopped: a chamber volume went to zero or below (docs/MODEL.md §10).
    Fault(String),
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CaseError::Design(e) => e.fmt(f),
            CaseError::Signal(e) => e.fmt(f),
            CaseError::Eigen(e) => e.fmt(f),
            CaseError::Unstable { eigenvalue } => write!(
                f,
                "the coupled closed loop is unstable: eigenvalue {:.4} {:+.4}i rad/s has a non-negative real part; \
                 {UNSTABLE_REMEDIES}",
                eigenvalue.re, eigenvalue.im
            ),
            CaseError::Fault(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for CaseError {}

impl From<DesignError> for CaseError {
    fn from(e: DesignError) -> Self {
        CaseError::Design(e)
    }
}

impl From<SignalError> for CaseError {
    fn from(e: SignalError) -> Self {
        CaseError::Signal(e)
    }
}

impl From<EigenError> for CaseError {
    fn from(e: EigenError) -> Self {
        CaseError::Eigen(e)
    }
}

/// What to change when the coupled closed loop is unstable (docs/MODEL.md §3): slower loops, or
/// loops designed for the masses they carry.
pub const UNSTABLE_REMEDIES: &str = "remedies: lower tvc.omega_a (slower, better-damped loops); design each loop for \
     the mass it carries (lower.designMass = 0 is m1: a lower loop designed for m1 + m2 destabilises the DLST from \
     m2/m1 ≈ 2; pin upper.designMass to the specimen the controller was tuned for); with m2/m1 near 4 use strategy 1";

/// The eigenvalue with the largest real part, if it is not in the open left half plane.
pub fn unstable_eigenvalue(eigenvalues: &[Complex<f64>]) -> Option<Complex<f64>> {
    eigenvalues.iter().copied().max_by(|a, b| a.re.total_cmp(&b.re)).filter(|e| e.re >= 0.0)
}

/// Demands on one actuator against its capacities (docs/MODEL.md §6).
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorDemand {
    /// Peak piston displacement relative to the cylinder (m) and the stroke (m).
    pub stroke: f64,
    pub stroke_capacity: f64,
    /// Peak force (N) and `A·(Ps − Pr)` (N).
    pub force: f64,
    pub force_capacity: f64,
    /// Peak load flow (m³/s) and the valve's `Kq` (m³/s).
    pub flow: f64,
    pub flow_capacity: f64,
    /// Peak spool opening (1 = fully open).
    pub spool: f64,
    /// Peak chamber pressure `max(Pa, Pb)` (Pa) and the supply pressure `Ps` (Pa): a chamber
    /// above `Ps` is a load driving the piston (in the nonlinear model; the linear one's chambers
    /// are `(Ps + Pr)/2 ± PL/2`).
    pub pressure: f64,
    pub pressure_capacity: f64,
}

/// Metrics of one run (docs/MODEL.md §6).
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// E of the specimen-carrying table (DLST upper, or the EHST) against the whole reference.
    pub e_table: f64,
    /// E of the DLST lower table against `a_low`.
    pub e_lower: Option<f64>,
    pub nrmse_table: f64,
    pub nrmse_lower: Option<f64>,
    /// Peak acceleration error of the specimen-carrying table (m/s²).
    pub peak_error_table: f64,
    /// `max|u1|` (m).
    pub max_u_lower: f64,
    /// `max|u2 − u1|` (m), DLST.
    pub max_relative: Option<f64>,
    pub lower: ActuatorDemand,
    pub upper: Option<ActuatorDemand>,
    /// The laboratory tracking metrics of the specimen-carrying table against the reference (the
    /// response spectra, which cost more than the run's other metrics together, are
    /// [`CaseResult::spectra`], computed where they are used).
    pub lab: LabMetrics,
}

impl ActuatorDemand {
    /// `(demand, capacity)` in the order of [`PER_ACTUATOR`] (stroke, force, flow, spool).
    fn pairs(&self) -> [(f64, f64); PER_ACTUATOR] {
        [
            (self.stroke, self.stroke_capacity),
            (self.force, self.force_capacity),
            (self.flow, self.flow_capacity),
            (self.spool, 1.0),
        ]
    }
}

impl Metrics {
    /// The capacities the run exceeded, named as the checks of [`CHECKS`] (`lower.stroke`,
    /// `upper.F`, …); empty when the demands fit the tables. The linear model runs on past a
    /// capacity, a real actuator would not, so such a run's metrics describe no real table.
    pub fn over_capacity(&self) -> Vec<CapacityUse> {
        let sides = std::iter::once(&self.lower).chain(self.upper.as_ref());
        let pairs = sides.flat_map(|d| d.pairs());
        CHECKS
            .iter()
            .zip(pairs)
            .filter(|(_, (peak, capacity))| peak > capacity)
            .map(|(c, (peak, capacity))| CapacityUse { name: c.name().into(), unit: c.unit.into(), peak, capacity })
            .collect()
    }
}

/// What labs judge a replication by, beside E and the NRMSE: the specimen-carrying table's
/// acceleration against the reference `a` (and its response spectrum, [`Spectra`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LabMetrics {
    /// Delay `τ` (s): lag of the cross-correlation peak (`> 0`: the table lags).
    pub delay: f64,
    /// NRMSE after moving the achieved motion back by `τ` (the error that is not delay).
    pub aligned_nrmse: f64,
    /// Pearson correlation coefficient.
    pub correlation: f64,
    /// `(max|a| − max|a_ref|) / max|a_ref|`.
    pub pga_error: f64,
}

/// Response spectra (m/s²) of achieved and reference acceleration at `periods` (s, table time).
#[derive(Clone, Debug, PartialEq)]
pub struct Spectra {
    pub periods: Vec<f64>,
    pub achieved: Vec<f64>,
    pub reference: Vec<f64>,
}

impl Spectra {
    /// The spectra of `a` and `a_ref` (every `dt`) over the metrics' periods, 0.01–5 s.
    pub fn of(a: &[f64], a_ref: &[f64], dt: f64) -> Self {
        let periods = default_periods();
        let achieved = pseudo_acceleration(a, dt, &periods, DAMPING);
        let reference = pseudo_acceleration(a_ref, dt, &periods, DAMPING);
        Spectra { periods, achieved, reference }
    }

    /// Share of the periods in `range` (s) where the achieved spectrum is within ±10 %.
    pub fn share_within(&self, range: (f64, f64)) -> f64 {
        share_within(&self.periods, &self.achieved, &self.reference, BAND, range)
    }

    /// Share (0…1) of all the periods (0.01–5 s) where the achieved spectrum is within ±10 %:
    /// the metrics' spectrum share.
    pub fn share(&self) -> f64 {
        self.share_within(PERIOD_RANGE)
    }
}

impl LabMetrics {
    /// The laboratory metrics of `a` against `a_ref`, sampled every `dt`.
    pub fn of(a: &[f64], a_ref: &[f64], dt: f64) -> Self {
        let (delay, aligned_nrmse) = Tracking::new(a_ref, dt).delay_and_aligned_nrmse(a);
        LabMetrics { delay, aligned_nrmse, correlation: correlation(a, a_ref), pga_error: pga_error(a, a_ref) }
    }
}

/// A finished run: outputs sampled at `t_k = k·dt`, `k = 0 … N−1`, and its metrics.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub design: Design,
    pub reference: Reference,
    pub eigenvalues: Vec<Complex<f64>>,
    /// `samples[k][o as usize]` is output `o` at `t_k`.
    pub samples: Vec<[f64; NY]>,
    pub metrics: Metrics,
}

impl CaseResult {
    /// The time series of one output.
    pub fn series(&self, o: Output) -> Vec<f64> {
        series(&self.samples, o)
    }

    /// The response spectra of the specimen-carrying table and of the reference.
    pub fn spectra(&self) -> Spectra {
        Spectra::of(&self.series(Output::TableA), &self.reference.a, self.reference.dt)
    }
}

/// Runs `record` through the table `p` with the designed controllers (docs/MODEL.md §3 design masses).
pub fn run_case(p: &Params, signal: &SignalParams, record: &Record) -> Result<CaseResult, CaseError> {
    let design = design(p)?;
    let reference = Reference::from_record(record, signal)?;
    run_designed(p, &design, reference)
}

/// Runs a prepared reference through plant `p` controlled with `design` (which may have been
/// made for another plant). Refuses unstable loops rather than returning a blow-up.
pub fn run_designed(p: &Params, design: &Design, reference: Reference) -> Result<CaseResult, CaseError> {
    let (reference, eigenvalues, samples) = simulate(p, design, reference, true, |_| Simulation::outputs)?;
    let metrics = metrics(p, &samples, &reference);
    Ok(CaseResult { design: design.clone(), reference, eigenvalues, samples, metrics })
}

/// What [`simulate`] gives back: the reference, the eigenvalues and the sampled outputs.
type Simulated<R> = (Reference, Vec<Complex<f64>>, Vec<R>);

/// The run of [`run_designed`] without the metrics: the reference back, the eigenvalues (when
/// `check`, after refusing an unstable loop) and at each of the reference's samples what the
/// reader made by `reader` (from the simulation, before it runs) reads.
fn simulate<R, G: FnMut(&Simulation) -> R>(
    p: &Params,
    design: &Design,
    reference: Reference,
    check: bool,
    reader: impl FnOnce(&Simulation) -> G,
) -> Result<Simulated<R>, CaseError> {
    let n = reference.a.len();
    let dt = reference.dt;
    // Shared with the simulation (not copied) and taken back once it is done.
    let shared = Arc::new(reference);
    let mut sim = Simulation::new(p, design, Excitation::Record(shared.clone()));
    let eigenvalues = if check { stable(sim.eigenvalues()?)? } else { Vec::new() };
    let mut read = reader(&sim);
    let mut samples = Vec::with_capacity(n);
    for k in 0..n {
        if k > 0 {
            sim.advance(dt);
        }
        samples.push(read(&sim));
    }
    if let Some(fault) = sim.fault() {
        return Err(CaseError::Fault(fault.to_string()));
    }
    drop(sim);
    let reference = Arc::try_unwrap(shared).unwrap_or_else(|r| (*r).clone());
    Ok((reference, eigenvalues, samples))
}

/// The Rust model as a [`Table`] for drive identification and iteration: a drive is played as
/// a record with `signal.pga = 0` and `signal.compression = 1` (exactly what the model does with
/// a drive written as a record), split at `f_split`; the run gives the specimen-carrying
/// table's acceleration and the stroke, force, flow and spool demands of each actuator.
#[derive(Clone, Debug)]
pub struct ModelTable {
    params: Params,
    design: Design,
    f_split: f64,
    dt: f64,
}

impl ModelTable {
    /// The table `p` with its designed controllers, playing drives sampled every `dt` (s);
    /// refuses an infeasible design or an unstable loop.
    pub fn new(p: &Params, f_split: f64, dt: f64) -> Result<Self, CaseError> {
        let design = design(p)?;
        stable(Simulation::new(p, &design, Excitation::Stream { f_split }).eigenvalues()?)?;
        SignalParams { pga: 0.0, compression: 1.0, f_split }.validate()?;
        Ok(ModelTable { params: p.clone(), design, f_split, dt })
    }

    /// The signal parameters a drive is played with: no scaling, no compression.
    pub fn drive_signal(&self) -> SignalParams {
        SignalParams { pga: 0.0, compression: 1.0, f_split: self.f_split }
    }

    /// Plays `drive` and reads `outputs` at every sample (`samples[k][i]` = `outputs[i]` at
    /// `t_k = k·dt`).
    pub fn run<const K: usize>(&self, drive: &[f64], outputs: [Output; K]) -> Result<Vec<[f64; K]>, CaseError> {
        let (low, high) = fft_split(drive, self.dt, self.f_split);
        let reference = Reference { dt: self.dt, a: drive.to_vec(), low, high };
        let reader = |sim: &Simulation| {
            let selection = sim.selection(outputs);
            move |sim: &Simulation| sim.selected(&selection)
        };
        Ok(simulate(&self.params, &self.design, reference, false, reader)?.2)
    }
}

/// What a played drive is read for: the specimen-carrying table's acceleration, then the
/// quantities of [`CHECKS`] (in its order).
const PLAYED: [Output; 1 + CHECKS.len()] = {
    let mut outputs = [Output::TableA; 1 + CHECKS.len()];
    let mut i = 0;
    while i < CHECKS.len() {
        outputs[i + 1] = CHECKS[i].quantity;
        i += 1;
    }
    outputs
};

impl Table for ModelTable {
    /// The run of `drive`: the acceleration and the demands against the capacities of the
    /// layout's actuators ([`CHECKS`]).
    fn play(&mut self, drive: &[f64]) -> Result<Played, String> {
        let samples = self.run(drive, PLAYED).map_err(|e| e.to_string())?;
        let column = |i: usize| samples.iter().map(move |s| s[i]);
        let actuators = if self.params.layout == Layout::Dlst { 2 } else { 1 };
        let capacities = CHECKS[..actuators * PER_ACTUATOR]
            .iter()
            .enumerate()
            .map(|(i, c)| CapacityUse {
                name: c.name().into(),
                unit: c.unit.into(),
                peak: column(i + 1).fold(0.0, |p, v| p.max(v.abs())),
                capacity: (c.capacity)(&self.params),
            })
            .collect();
        Ok(Played { achieved: column(0).collect(), capacities })
    }
}

/// A run made elsewhere (e.g. the FMU through an importer, or a `dlst run` CSV read back) judged
/// as [`run_designed`] judges its own: the design for `p`, the stability check of the coupled
/// loop, then the metrics of `samples` (`samples[k]` = the outputs at `t_k = k·reference.dt`)
/// against the `reference` they tracked. The same samples give the same numbers.
pub fn assess(p: &Params, reference: Reference, samples: Vec<[f64; NY]>) -> Result<CaseResult, CaseError> {
    let design = design(p)?;
    // The loop Simulation::new builds for a record (no streaming split): its eigenvalues.
    let eigenvalues = stable(match p.hydraulics {
        HydraulicsModel::Linear => ClosedLoop::new(p, &design, None).linear_system().eigenvalues()?,
        HydraulicsModel::Nonlinear => {
            let cl = ClosedLoop::nonlinear(p, &design, None);
            cl.linearise(&cl.rest(), &[0.0; NW]).eigenvalues()?
        }
    })?;
    if samples.is_empty() || samples.len() != reference.a.len() {
        return Err(CaseError::Signal(SignalError(format!(
            "the run has {} samples of the outputs for a reference of {} samples; a run needs at least one",
            samples.len(),
            reference.a.len()
        ))));
    }
    let metrics = metrics(p, &samples, &reference);
    Ok(CaseResult { design, reference, eigenvalues, samples, metrics })
}

/// `eigenvalues` if all are in the open left half plane, else the unstable one as the error.
fn stable(eigenvalues: Vec<Complex<f64>>) -> Result<Vec<Complex<f64>>, CaseError> {
    match unstable_eigenvalue(&eigenvalues) {
        Some(eigenvalue) => Err(CaseError::Unstable { eigenvalue }),
        None => Ok(eigenvalues),
    }
}

/// The time series of output `o` in `samples`.
fn series(samples: &[[f64; NY]], o: Output) -> Vec<f64> {
    samples.iter().map(|s| s[o as usize]).collect()
}

/// Peaks of one actuator's checks ([`CHECKS`], in the order of [`PER_ACTUATOR`]) and their
/// capacities, and of its chambers `(a, b)` against its supply pressure `ps`.
fn demand(p: &Params, samples: &[[f64; NY]], checks: &[Check], chambers: (Output, Output), ps: f64) -> ActuatorDemand {
    let [stroke, force, flow, spool]: [(f64, f64); PER_ACTUATOR] =
        std::array::from_fn(|i| (peak(&series(samples, checks[i].quantity)), (checks[i].capacity)(p)));
    let pressure = samples.iter().map(|s| s[chambers.0 as usize].max(s[chambers.1 as usize])).fold(f64::MIN, f64::max);
    ActuatorDemand {
        stroke: stroke.0,
        stroke_capacity: stroke.1,
        force: force.0,
        force_capacity: force.1,
        flow: flow.0,
        flow_capacity: flow.1,
        spool: spool.0,
        pressure,
        pressure_capacity: ps,
    }
}

fn metrics(p: &Params, samples: &[[f64; NY]], reference: &Reference) -> Metrics {
    use Output::*;
    let s = |o| series(samples, o);
    let table_a = s(TableA);
    let a = &reference.a;
    let (lower_checks, upper_checks) = CHECKS.split_at(PER_ACTUATOR);
    let lower = demand(p, samples, lower_checks, (LowerPa, LowerPb), p.lower.Ps);
    let dlst = p.layout == Layout::Dlst;
    let (e_lower, nrmse_lower, max_relative, upper) = if dlst {
        let a1 = s(LowerA);
        let rel = s(RelativeU);
        let up = demand(p, samples, upper_checks, (UpperPa, UpperPb), p.upper.Ps);
        (
            Some(frequency_domain_error(&a1, &reference.low)),
            Some(nrmse(&a1, &reference.low)),
            Some(peak(&rel)),
            Some(up),
        )
    } else {
        (None, None, None, None)
    };
    Metrics {
        e_table: frequency_domain_error(&table_a, a),
        e_lower,
        nrmse_table: nrmse(&table_a, a),
        nrmse_lower,
        peak_error_table: peak_error(&table_a, a),
        max_u_lower: lower.stroke,
        max_relative,
        lower,
        upper,
        lab: LabMetrics::of(&table_a, a, reference.dt),
    }
}
