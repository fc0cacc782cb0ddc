//! What a run may ask of the tables: the actuators' capacities (stroke, force, flow, spool
//! opening — docs/MODEL.md §6 demands), checked as running peaks and warned about once each, and the
//! physical bounds beyond which a response is a divergence, not a motion ([`Monitor`]).
//!
//! [`CHECKS`] is the one table of capacities: the FMU's `*_peak` outputs and its warnings, and the
//! demand columns of a whole case ([`crate::case`]) are made from it.

use crate::config::Prepared;
use crate::eng::eng;
use crate::params::{HydraulicsModel, Params};
use crate::plant::{Input, Output};
use crate::sim::{Selection, Simulation};

/// One checked quantity.
pub struct Check {
    /// FMU output holding the running peak of `|quantity|`.
    pub peak_name: &'static str,
    pub unit: &'static str,
    /// What is checked and how, for the documentation and the warning.
    pub what: &'static str,
    pub quantity: Output,
    pub capacity: fn(&Params) -> f64,
    /// How the capacity is computed from the parameters.
    pub capacity_name: &'static str,
    /// What the nonlinear model (docs/MODEL.md §10) does at this limit: the table saturates there.
    pub saturation: &'static str,
}

impl Check {
    /// The checked quantity's short name, e.g. `lower.stroke`, `upper.F` (its peak's name without
    /// `_peak`).
    pub fn name(&self) -> &'static str {
        self.peak_name.strip_suffix("_peak").unwrap_or(self.peak_name)
    }
}

/// Checks per actuator, in this order: stroke, force, flow, spool opening.
pub const PER_ACTUATOR: usize = 4;

/// The table of checks: the lower (EHST) actuator's, then the upper's, each in the order of
/// [`PER_ACTUATOR`].
#[rustfmt::skip]
pub const CHECKS: [Check; 2 * PER_ACTUATOR] = [
    Check { peak_name: "lower.stroke_peak", unit: "m", what: "lower (EHST) actuator stroke max|lower.u|", quantity: Output::LowerU, capacity: |p| p.lower.stroke, capacity_name: "lower.stroke", saturation: STROKE },
    Check { peak_name: "lower.F_peak", unit: "N", what: "lower actuator force max|lower.F|", quantity: Output::LowerF, capacity: |p| p.lower.A * (p.lower.Ps - p.lower.Pr), capacity_name: "lower.A·(lower.Ps − lower.Pr)", saturation: FORCE },
    Check { peak_name: "lower.Q_peak", unit: "m3/s", what: "lower load flow max|lower.Q|", quantity: Output::LowerQ, capacity: |p| p.lower.Kq, capacity_name: "lower.Kq", saturation: FLOW },
    Check { peak_name: "lower.xv_peak", unit: "1", what: "lower spool opening max|lower.xv| (saturation)", quantity: Output::LowerXv, capacity: |_| 1.0, capacity_name: "1 (fully open)", saturation: SPOOL },
    Check { peak_name: "upper.stroke_peak", unit: "m", what: "upper actuator stroke max|relative.u|", quantity: Output::RelativeU, capacity: |p| p.upper.stroke, capacity_name: "upper.stroke", saturation: STROKE },
    Check { peak_name: "upper.F_peak", unit: "N", what: "upper actuator force max|upper.F|", quantity: Output::UpperF, capacity: |p| p.upper.A * (p.upper.Ps - p.upper.Pr), capacity_name: "upper.A·(upper.Ps − upper.Pr)", saturation: FORCE },
    Check { peak_name: "upper.Q_peak", unit: "m3/s", what: "upper load flow max|upper.Q|", quantity: Output::UpperQ, capacity: |p| p.upper.Kq, capacity_name: "upper.Kq", saturation: FLOW },
    Check { peak_name: "upper.xv_peak", unit: "1", what: "upper spool opening max|upper.xv| (saturation)", quantity: Output::UpperXv, capacity: |_| 1.0, capacity_name: "1 (fully open)", saturation: SPOOL },
];

const STROKE: &str = "the piston is on its end cushion, the table stops there";
const FORCE: &str = "the chamber pressures are at the supply and return pressures; only a load that drives the \
                     piston (or the cushion) can push the force beyond";
const FLOW: &str = "only a load that drives the piston raises the flow beyond the valve's rated flow";
const SPOOL: &str = "the valve ports are fully open, the flow saturates";

/// How a run used one capacity.
#[derive(Clone)]
pub struct Reached {
    pub check: &'static Check,
    /// Peak of `|quantity|` and the capacity.
    pub peak: f64,
    pub capacity: f64,
    /// Time (s) the capacity was exceeded, counting each sample beyond it as one sample step.
    pub time_over: f64,
    /// First sample time (s) beyond it.
    pub first: Option<f64>,
}

impl Reached {
    /// What the table does beyond the capacity ([`consequence`]).
    pub fn consequence(&self, model: HydraulicsModel) -> String {
        consequence(self.check, model)
    }
}

/// What the model does beyond a check's capacity: the nonlinear one saturates there
/// ([`Check::saturation`]), the linear one does not.
pub fn consequence(c: &Check, model: HydraulicsModel) -> String {
    match model {
        HydraulicsModel::Linear => "the linear model goes on, a real actuator would not".into(),
        HydraulicsModel::Nonlinear => format!("the nonlinear model saturates here: {}", c.saturation),
    }
}

/// The capacity checks of the actuators of `p`'s layout over a run sampled every `dt`
/// (`samples[k]` = the outputs at `k·dt`).
pub fn reached(p: &Params, samples: &[[f64; crate::plant::NY]], dt: f64) -> Vec<Reached> {
    let actuators = if p.layout == crate::params::Layout::Dlst { 2 } else { 1 };
    CHECKS[..actuators * PER_ACTUATOR]
        .iter()
        .map(|check| {
            let capacity = (check.capacity)(p);
            let values = samples.iter().map(|s| s[check.quantity as usize].abs());
            let peak = values.clone().fold(0.0, f64::max);
            let over = values.clone().filter(|&v| v > capacity).count();
            let first = values.clone().position(|v| v > capacity).map(|k| k as f64 * dt);
            Reached { check, peak, capacity, time_over: over as f64 * dt, first }
        })
        .collect()
}

/// The capacity of every check for one parameter set (computed once per run, not per step).
pub fn capacities(p: &Params) -> [f64; CHECKS.len()] {
    CHECKS.each_ref().map(|c| (c.capacity)(p))
}

/// Running peaks and which capacities have been warned about.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Peaks {
    pub values: [f64; CHECKS.len()],
    /// Bit `i` set once check `i` has been reported.
    pub warned: u8,
}

impl Peaks {
    /// Updates the peaks with `quantities` (check `i`'s output in slot `i`) at time `t` against
    /// `capacities` ([`capacities`]) and returns a warning for each capacity exceeded for the
    /// first time. Called after every step: the comparisons are branch-free, the warnings
    /// formatted apart.
    #[inline]
    pub fn update(
        &mut self,
        capacities: &[f64; CHECKS.len()],
        t: f64,
        quantities: &[f64; CHECKS.len()],
        model: HydraulicsModel,
    ) -> Vec<String> {
        let mut exceeded = 0u8;
        let y = quantities.map(f64::abs);
        for (i, (&v, &capacity)) in y.iter().zip(capacities).enumerate() {
            self.values[i] = self.values[i].max(v);
            exceeded |= u8::from(v > capacity) << i;
        }
        let new = exceeded & !self.warned;
        if new == 0 {
            return Vec::new();
        }
        self.warned |= new;
        warnings(new, capacities, t, &y, model)
    }
}

/// The warnings of the checks in the bit set `new`, given `|quantity|` of each check.
#[cold]
fn warnings(
    new: u8,
    capacities: &[f64; CHECKS.len()],
    t: f64,
    y: &[f64; CHECKS.len()],
    model: HydraulicsModel,
) -> Vec<String> {
    let checks = CHECKS.iter().zip(capacities).enumerate().filter(|(i, _)| new & (1 << i) != 0);
    checks
        .map(|(i, (c, capacity))| {
            let consequence = consequence(c, model);
            format!(
                "{} = {} exceeds its capacity {} = {} at t = {t:.6} s (reported once; {consequence})",
                c.what,
                eng(y[i], c.unit),
                c.capacity_name,
                eng(*capacity, c.unit)
            )
        })
        .collect()
}

/// A demand against its capacity as a person reads it, "293.4 mm of 250.0 mm (117.4 %)"; a
/// dimensionless demand (the spool, capacity 1 = fully open) is its share of the capacity,
/// "260.0 % of full opening", not "2.6 1 of 1 1".
///
/// ```
/// use dlst::capacity::demand_text;
///
/// assert_eq!(demand_text(0.29343, 0.25, "m"), "293.4 mm of 250.0 mm (117.4 %)");
/// assert_eq!(demand_text(2.598, 1.0, "1"), "259.8 % of full opening");
/// ```
pub fn demand_text(peak: f64, capacity: f64, unit: &str) -> String {
    if unit == "1" {
        format!("{} of full opening", eng(peak / capacity, "1"))
    } else {
        format!("{} of {} ({:.1} %)", eng(peak, unit), eng(capacity, unit), 100.0 * peak / capacity)
    }
}

/// Responses beyond this many strokes (or supply pressures) are not physical: the run has
/// diverged (an unstable parameter set, a diverging coupling).
pub const WATCHDOG_FACTOR: f64 = 100.0;

/// What the watchdog bounds: an output, and the parameter bounding it with that one's name.
type Watched = (Output, fn(&Params) -> f64, &'static str);
const WATCHED: [Watched; 4] = [
    (Output::LowerU, |p| p.lower.stroke, "lower.stroke"),
    (Output::RelativeU, |p| p.upper.stroke, "upper.stroke"),
    (Output::LowerPl, |p| p.lower.Ps, "lower.Ps"),
    (Output::UpperPl, |p| p.upper.Ps, "upper.Ps"),
];

/// The outputs read after every step ([`Monitor`]), each once: the quantities of the capacity
/// checks in the order of [`CHECKS`] (slot `i` is check `i`'s), then those of [`WATCHED`] that
/// are not among them; how many; and the slot of each of [`WATCHED`].
const WATCH_LIST: ([Output; CHECKS.len() + WATCHED.len()], usize, [usize; WATCHED.len()]) = {
    let mut outputs = [Output::LowerU; CHECKS.len() + WATCHED.len()];
    let mut n = 0;
    while n < CHECKS.len() {
        outputs[n] = CHECKS[n].quantity;
        n += 1;
    }
    let mut slots = [0; WATCHED.len()];
    let mut w = 0;
    while w < WATCHED.len() {
        let mut i = 0;
        while i < n && outputs[i] as usize != WATCHED[w].0 as usize {
            i += 1;
        }
        if i == n {
            outputs[n] = WATCHED[w].0;
            n += 1;
        }
        slots[w] = i;
        w += 1;
    }
    (outputs, n, slots)
};
const N_WATCHED: usize = WATCH_LIST.1;

/// The checks of one prepared run, read after every step: the watchdog (finite state, bounds of
/// [`WATCHDOG_FACTOR`] × stroke or supply pressure) and the capacity peaks.
#[derive(Clone, Debug)]
pub struct Monitor {
    /// The outputs read after every step ([`WATCH_LIST`]).
    watched: Selection<N_WATCHED>,
    /// The watchdog's bounds on [`WATCHED`]: `WATCHDOG_FACTOR ×` the bound.
    limits: [f64; WATCHED.len()],
    /// The capacity of every check ([`CHECKS`]).
    capacities: [f64; CHECKS.len()],
    max_real_part: f64,
    model: HydraulicsModel,
}

impl Monitor {
    pub fn new(p: &Prepared) -> Self {
        Monitor {
            watched: p.sim.selection(std::array::from_fn(|i| WATCH_LIST.0[i])),
            limits: WATCHED.map(|(_, bound, _)| WATCHDOG_FACTOR * bound(&p.params)),
            capacities: capacities(&p.params),
            max_real_part: p.max_real_part,
            model: p.params.hydraulics,
        }
    }

    /// Checks `sim` at its current time, a record sample ([`Simulation::advance_observed`]):
    /// `Err` names the fault or the quantity that left physical bounds; otherwise updates
    /// `peaks` and returns the capacity warnings reached here. `start_time` places the
    /// messages on the importer's time axis.
    #[inline]
    pub fn check(&self, sim: &Simulation, peaks: &mut Peaks, start_time: f64) -> Result<Vec<String>, String> {
        let y = sim.selected(&self.watched);
        self.check_physical(sim, &y, start_time)?;
        let quantities = y[..CHECKS.len()].try_into().expect("one per check");
        Ok(peaks.update(&self.capacities, start_time + sim.time(), quantities, self.model))
    }

    /// The watchdog alone (a step's end between record samples).
    pub fn watchdog(&self, sim: &Simulation, start_time: f64) -> Result<(), String> {
        self.check_physical(sim, &sim.selected(&self.watched), start_time)
    }

    /// The watchdog, given `y` = the watched outputs now.
    fn check_physical(&self, sim: &Simulation, y: &[f64; N_WATCHED], start_time: f64) -> Result<(), String> {
        if let Some(fault) = sim.fault() {
            return Err(fault.to_string());
        }
        if let Some(i) = sim.non_finite_state() {
            return Err(format!("state {i} of the closed loop became non-finite"));
        }
        for ((&(o, _, bound_name), &limit), &slot) in WATCHED.iter().zip(&self.limits).zip(&WATCH_LIST.2) {
            let v = y[slot];
            if v.abs() > limit {
                return Err(format!(
                    "{} = {} exceeds {WATCHDOG_FACTOR} × {bound_name} = {} at t = {:.6} s: {}",
                    o.name(),
                    eng(v, o.unit()),
                    eng(limit, o.unit()),
                    start_time + sim.time(),
                    self.why_diverging(sim.input(Input::FExt))
                ));
            }
        }
        Ok(())
    }

    /// What a response beyond physical bounds means. A stable loop alone stays bounded, so if
    /// it grows while a specimen force acts, the growth comes round through `F_ext`: the
    /// explicit coupling with the specimen model, not the table, is unstable.
    #[cold]
    fn why_diverging(&self, f_ext: f64) -> String {
        let (m, force) = (self.max_real_part, eng(f_ext, "N"));
        if m >= 0.0 {
            format!("the closed loop is diverging (closedLoop.maxRealPart = {m:.4} 1/s)")
        } else if f_ext != 0.0 {
            format!(
                "the coupling with the specimen is unstable at this step: use a smaller step or an \
                 iterative/Jacobian scheme (the table alone is stable, closedLoop.maxRealPart = {m:.4} 1/s; \
                 F_ext = {force})"
            )
        } else {
            format!(
                "the reference drives the stable table beyond physical bounds (closedLoop.maxRealPart = {m:.4} 1/s)"
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::NY;

    /// Time beyond a capacity counts the samples beyond it; the first is where it starts; the
    /// EHST has the lower actuator's checks only.
    #[test]
    fn reached_limits_are_timed_from_the_samples() {
        let p = Params { layout: crate::params::Layout::Ehst, ..Params::default() };
        let dt = 0.01;
        let samples: Vec<[f64; NY]> = (0..100)
            .map(|k| {
                let mut s = [0.0; NY];
                s[Output::LowerU as usize] = if (40..55).contains(&k) { -0.26 } else { 0.1 };
                s
            })
            .collect();
        let r = reached(&p, &samples, dt);
        assert_eq!(r.len(), PER_ACTUATOR);
        assert_eq!((r[0].peak, r[0].capacity, r[0].first), (0.26, 0.25, Some(0.4)));
        assert!((r[0].time_over - 0.15).abs() < 1e-12);
        assert!(r[1..].iter().all(|r| r.first.is_none() && r.time_over == 0.0));
        assert!(r[0].consequence(HydraulicsModel::Nonlinear).contains("end cushion"));
    }

    /// Every watched output is read once: the checks' quantities in their slots, the watchdog's
    /// outputs where they are (two of them are checks' quantities too).
    #[test]
    fn the_watch_list_holds_each_output_once() {
        let (outputs, n, slots) = WATCH_LIST;
        for (i, c) in CHECKS.iter().enumerate() {
            assert_eq!(outputs[i], c.quantity);
        }
        for (w, &slot) in WATCHED.iter().zip(&slots) {
            assert_eq!(outputs[slot], w.0);
        }
        let distinct: std::collections::HashSet<_> = outputs[..n].iter().map(|&o| o as usize).collect();
        assert_eq!((distinct.len(), n), (10, 10));
    }
}
