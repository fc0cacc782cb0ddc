//! The nonlinear servo-hydraulics (docs/MODEL.md §10) against the linear model and hand
//! calculations: linearisation, small-amplitude agreement, the end cushion, the cavitation
//! floor, step independence and convergence of its internal grid.

mod common;

use dlst::case::run_case;
use dlst::design::design;
use dlst::params::{HydraulicsModel, Layout, Params};
use dlst::plant::{ClosedLoop, Output, State, NW, NY, OUTPUTS};
use dlst::records::{read_record, Record};
use dlst::signal::{Reference, SignalParams};
use dlst::sim::{Excitation, Simulation};

fn taft() -> Option<Record> {
    common::motion("RSN15_KERN_TAF021.AT2").map(|p| read_record(&p, None).unwrap())
}

/// Taft, or the built-in record when the ground motions are missing (and not under CI).
fn taft_or_synthetic() -> Record {
    taft().unwrap_or_else(dlst::synthetic::default_record)
}

fn nonlinear(p: Params) -> Params {
    Params { hydraulics: HydraulicsModel::Nonlinear, ..p }
}

/// `sqrt(Σ(a − b)²/Σb²)`.
fn nrmse(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

/// Linearised at rest (`xv = 0`, `Pa = Pb = (Ps + Pr)/2`, `y = 0`, no friction) the nonlinear
/// loop is the linear one: in load-pressure coordinates (`PL = Pa − Pb`) its Jacobian and input
/// matrix are the linear model's `A` and `B` entry by entry, and the common-mode pressure
/// `Pa + Pb` is neutral and acts on nothing.
#[test]
fn the_jacobian_at_rest_is_the_linear_model() {
    for layout in [Layout::Dlst, Layout::Ehst] {
        for stream in [None, Some(15.0)] {
            let mut p = Params { layout, ..Params::default() };
            p.upper.Pr = 0.3e6;
            p.lower.Pr = 0.1e6;
            let d = design(&p).unwrap();
            let lin = ClosedLoop::new(&p, &d, stream).linear_system();
            let cl = ClosedLoop::nonlinear(&p, &d, stream);
            let rest = cl.rest();
            let jac = cl.linearise(&rest, &[0.0; NW]);
            assert_eq!(jac.a.shape(), lin.a.shape());
            let mut worst = 0.0f64;
            for i in 0..lin.a.nrows() {
                let row_scale = lin.a.row(i).iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for j in 0..lin.a.ncols() {
                    worst = worst.max((jac.a[(i, j)] - lin.a[(i, j)]).abs() / row_scale);
                }
                for k in 0..NW {
                    worst = worst.max((jac.b[(i, k)] - lin.b[(i, k)]).abs() / row_scale.max(lin.b[(i, k)].abs()));
                }
            }
            assert!(worst < 1e-7, "{layout:?} {stream:?}: worst relative deviation {worst:e}");
            // Raising both chamber pressures together changes no rate at rest.
            let mut common = rest;
            common[State::Pl1 as usize] += 1e3;
            common[State::Pb1 as usize] += 1e3;
            assert_eq!(cl.eval(&common, &[0.0; NW]).0, cl.eval(&rest, &[0.0; NW]).0, "{layout:?} {stream:?}");
        }
    }
}

/// Every output of a whole-record run of `p` at the record's samples.
fn run(p: &Params, reference: &Reference) -> Vec<[f64; NY]> {
    let mut sim = Simulation::new(p, &design(p).unwrap(), Excitation::Record(reference.clone().into()));
    let mut out = vec![sim.outputs()];
    for _ in 1..reference.a.len() {
        sim.advance(reference.dt);
        out.push(sim.outputs());
    }
    assert_eq!(sim.fault(), None);
    out
}

fn series(samples: &[[f64; NY]], o: Output) -> Vec<f64> {
    samples.iter().map(|s| s[o as usize]).collect()
}

/// At small amplitude the two models are the same table (docs/MODEL.md §10: ≈ 1e-3 NRMSE at PGA
/// 0.05 m/s² on Taft); at PGA 8 the orifice law shows.
#[test]
fn small_amplitude_runs_agree_with_the_linear_model() {
    let record = taft_or_synthetic();
    for layout in [Layout::Dlst, Layout::Ehst] {
        let p = Params { layout, ..Params::default() };
        let small = SignalParams { pga: 0.05, ..SignalParams::default() };
        let reference = Reference::from_record(&record, &small).unwrap();
        let (lin, non) = (run(&p, &reference), run(&nonlinear(p.clone()), &reference));
        for o in [Output::TableA, Output::LowerA, Output::TableU, Output::LowerF] {
            let e = nrmse(&series(&non, o), &series(&lin, o));
            println!("{layout:?} {o:?}: NRMSE {e:e}");
            assert!(e < 2e-3, "{layout:?} {o:?}: NRMSE {e:e}");
        }
    }
    let p = Params::default();
    let reference = Reference::from_record(&record, &SignalParams::default()).unwrap();
    let (lin, non) = (run(&p, &reference), run(&nonlinear(p), &reference));
    let e = nrmse(&series(&non, Output::UpperF), &series(&lin, Output::UpperF));
    println!("PGA 8, upper.F: NRMSE {e:e}");
    assert!(e > 1e-2, "the orifice law is visible at PGA 8: {e:e}");
}

/// Taft without compression asks the EHST for 293 mm on a 250 mm stroke: the nonlinear table
/// stops on its end cushion, a few mm beyond the stroke, and no chamber empties.
#[test]
fn the_piston_stops_at_the_end_cushion() {
    let Some(record) = taft() else { return };
    let p = Params { layout: Layout::Ehst, ..Params::default() };
    let signal = SignalParams { compression: 1.0, ..SignalParams::default() };
    let linear = run_case(&p, &signal, &record).unwrap();
    let non = run_case(&nonlinear(p.clone()), &signal, &record).unwrap();
    let (demand, reached) = (linear.metrics.max_u_lower, non.metrics.max_u_lower);
    println!("linear demand {demand} m, nonlinear {reached} m on a {} m stroke", p.lower.stroke);
    assert!(demand > 0.28, "{demand}");
    assert!(reached > p.lower.stroke - 0.01 && reached < p.lower.stroke + 0.005, "{reached}");
}

/// No chamber pressure goes below 0 Pa, even with a low supply pressure on Taft at PGA 8
/// (where the upper table's load drives its piston).
#[test]
fn chamber_pressures_never_fall_below_zero() {
    let record = taft_or_synthetic();
    let mut p = nonlinear(Params::default());
    p.upper.Ps = 5e6;
    let reference = Reference::from_record(&record, &SignalParams::default()).unwrap();
    let out = run(&p, &reference);
    let mut lowest = f64::INFINITY;
    for o in [Output::LowerPa, Output::LowerPb, Output::UpperPa, Output::UpperPb] {
        lowest = lowest.min(series(&out, o).iter().copied().fold(f64::INFINITY, f64::min));
    }
    let peak_force = series(&out, Output::UpperF).iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!("lowest chamber pressure {lowest} Pa; upper peak force {:.3}·A·Ps", peak_force / (p.upper.A * p.upper.Ps));
    assert!(lowest >= 0.0, "{lowest}");
    assert!(peak_force > 0.9 * p.upper.A * p.upper.Ps, "the upper actuator saturates at 5 MPa");
}

/// Outputs at the common times of runs cut into steps of `h` (the last step to `duration`).
fn stepped(p: &Params, reference: &Reference, h: f64, duration: f64) -> [f64; NY] {
    let mut sim = Simulation::new(p, &design(p).unwrap(), Excitation::Record(reference.clone().into()));
    let steps = (duration / h).floor() as usize;
    for _ in 0..steps {
        sim.advance(h);
    }
    let rest = duration - sim.time();
    if rest > 1e-12 {
        sim.advance(rest);
    }
    sim.outputs()
}

/// Largest deviation of `a` from `b` per output, relative to that output's scale in `scale`.
fn deviation(a: &[f64; NY], b: &[f64; NY], scale: &[f64; NY]) -> f64 {
    OUTPUTS
        .iter()
        .map(|&o| o as usize)
        .filter(|&i| scale[i] > 0.0)
        .map(|i| (a[i] - b[i]).abs() / scale[i])
        .fold(0.0, f64::max)
}

/// The internal grid is the record's: communication steps from 0.1 ms to 50 ms and one step
/// over the whole record end in the same state.
#[test]
fn the_communication_step_does_not_change_the_nonlinear_result() {
    let record = taft_or_synthetic();
    let reference = Reference::from_record(&record, &SignalParams::default()).unwrap();
    let p = nonlinear(Params::default());
    let duration = reference.duration();
    let samples = run(&p, &reference);
    let mut scale = [0.0f64; NY];
    for s in &samples {
        for (m, v) in scale.iter_mut().zip(s) {
            *m = m.max(v.abs());
        }
    }
    let fine = stepped(&p, &reference, 1e-4, duration);
    for h in [1.3e-3, 0.0123, 0.05, duration] {
        let d = deviation(&stepped(&p, &reference, h, duration), &fine, &scale);
        println!("h = {h}: max relative deviation {d:e}");
        assert!(d < 1e-6, "h = {h}: {d:e}");
    }
}

/// Halving `hydraulics.h_max` from its default (the internal step itself: the stiff chamber
/// rates are integrated exponentially) changes the outputs of the Taft case by less than 1e-6
/// (relative L2). On Taft only: the error is ≈ h² from the valve law's kinks, so it depends on
/// the record (1.0·10⁻⁶ in table.a on the built-in synthetic one, docs/MODEL.md §10).
#[test]
fn halving_h_max_converges() {
    let Some(record) = taft() else { return };
    let reference = Reference::from_record(&record, &SignalParams::default()).unwrap();
    let p = nonlinear(Params::default());
    let coarse = run(&p, &reference);
    let fine = run(&Params { h_max: 0.5 * p.h_max, ..p.clone() }, &reference);
    for o in [Output::TableA, Output::LowerA, Output::UpperF, Output::LowerF, Output::UpperPa] {
        let e = nrmse(&series(&coarse, o), &series(&fine, o));
        println!("{o:?}: relative L2 {e:e}");
        assert!(e < 1e-6, "{o:?}: {e:e}");
    }
}

/// Coulomb friction holds a piston whose net force is below `Fc`, in the whole table: with each
/// actuator's seal friction above the most its pressures can push, `Fc = 1.2·A·(Ps − Pr)`, the
/// tables only creep, at about the friction law's regularisation velocity `v_c·atanh(1/1.2)`
/// (1.2 mm/s; the upper piston's net force also has the isolation layer's and the creeping lower
/// table's share: 1.4 % more, measured), instead of playing the record (0.16 m/s).
#[test]
fn coulomb_friction_holds_the_table_that_its_actuators_cannot_move() {
    let reference = Reference::from_record(&taft_or_synthetic(), &SignalParams::default()).unwrap();
    let free = nonlinear(Params::default());
    let mut held = free.clone();
    for s in [&mut held.lower, &mut held.upper] {
        s.friction_Fc = 1.2 * s.A * (s.Ps - s.Pr);
    }
    let creep = dlst::hydraulics::FRICTION_VELOCITY * (1.0f64 / 1.2).atanh();
    let peak = |samples: &[[f64; NY]], f: &dyn Fn(&[f64; NY]) -> f64| {
        samples.iter().map(f).fold(0.0f64, |m, x| m.max(x.abs()))
    };
    let lower = |s: &[f64; NY]| s[Output::LowerV as usize];
    let relative = |s: &[f64; NY]| s[Output::UpperV as usize] - s[Output::LowerV as usize];
    let (free, held) = (run(&free, &reference), run(&held, &reference));
    for (what, f) in [("lower piston", &lower as &dyn Fn(&[f64; NY]) -> f64), ("upper piston", &relative)] {
        let (moving, creeping) = (peak(&free, f), peak(&held, f));
        println!("{what}: peak velocity {moving:.3e} m/s free, {creeping:.3e} m/s held (creep bound {creep:.3e})");
        assert!(creeping <= 1.1 * creep, "{what} moves at {creeping:e} m/s, above the creep {creep:e} m/s");
        assert!(
            moving > 10.0 * creep,
            "{what}: the free table must move ({moving:e} m/s) for the test to mean anything"
        );
    }
}

/// The peak chamber pressure of the metrics: in the linear model `(Ps + Pr)/2 + max|PL|/2` of
/// the load pressure; in the nonlinear model, with a weak upper supply (`upper.Ps` = 5 MPa on
/// Taft), a load that drives the piston pushes a chamber above `Ps` (docs/MODEL.md §10: ≈ 1.26·Ps).
#[test]
fn the_peak_chamber_pressure_is_reported_against_the_supply() {
    let record = taft_or_synthetic();
    let signal = SignalParams::default();
    let p = Params::default();
    let linear = run_case(&p, &signal, &record).unwrap();
    let pl = linear.samples.iter().map(|s| s[Output::UpperPl as usize].abs()).fold(0.0f64, f64::max);
    let up = linear.metrics.upper.as_ref().unwrap();
    assert_eq!(up.pressure_capacity, p.upper.Ps);
    let want = 0.5 * (p.upper.Ps + p.upper.Pr) + 0.5 * pl;
    assert!((up.pressure - want).abs() <= 1e-9 * want, "{} vs {want}", up.pressure);
    let Some(record) = taft() else { return };
    let mut weak = nonlinear(p);
    weak.upper.Ps = 5e6;
    let up = run_case(&weak, &signal, &record).unwrap().metrics.upper.unwrap();
    println!("upper chamber peak {:.4} × Ps", up.pressure / up.pressure_capacity);
    assert!(up.pressure > 1.1 * up.pressure_capacity, "{} of Ps {}", up.pressure, up.pressure_capacity);
}
