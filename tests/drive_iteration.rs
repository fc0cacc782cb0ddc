//! Drive identification and iteration: identification against the linear model's own frequency
//! response, the MTS convergence rule, the targets on Taft, and the nonlinear servo-hydraulics.

mod common;

use dlst::case::{ModelTable, Spectra};
use dlst::design::design;
use dlst::identify::{identify, segment_for, Noise, RESOLUTION};
use dlst::iterate::{iterate, Outcome, Settings, Stop};
use dlst::params::{HydraulicsModel, Layout, Params};
use dlst::plant::{Input, Output};
use dlst::records::read_record;
use dlst::signal::{Reference, SignalParams};
use dlst::sim::{Excitation, Simulation};
use std::f64::consts::PI;

/// The Taft reference at the defaults (PGA 8 m/s², c = 5), if the record is there.
fn taft() -> Option<Reference> {
    taft_at(SignalParams::default().pga)
}

/// The Taft reference scaled to `pga` (m/s², c = 5).
fn taft_at(pga: f64) -> Option<Reference> {
    let path = common::motion("RSN15_KERN_TAF021.AT2")?;
    let record = read_record(&path, None).unwrap();
    Some(Reference::from_record(&record, &SignalParams { pga, ..SignalParams::default() }).unwrap())
}

fn nonlinear() -> Params {
    Params { hydraulics: HydraulicsModel::Nonlinear, ..Params::default() }
}

/// Identify with the library's default noise, then iterate with `settings`.
fn identify_and_iterate(p: &Params, reference: &Reference, settings: &Settings) -> Outcome {
    let dt = reference.dt;
    let mut table = ModelTable::new(p, SignalParams::default().f_split, dt).unwrap();
    let noise = Noise::for_target(&reference.a, dt);
    let id = identify(&mut table, &noise, segment_for(RESOLUTION, dt)).unwrap();
    iterate(&mut table, &reference.a, dt, &id.response, settings).unwrap()
}

/// Where the noise run has high coherence, the identified H is the model's own frequency
/// response computed from its state-space matrices (the drive's FFT split sends the bins up to
/// `f_split` to the lower-part input, the rest to the high-part input), times the `sinc²` of
/// the linear interpolation between samples that the model applies to its reference.
#[test]
fn identification_recovers_the_models_frequency_response() {
    for layout in [Layout::Dlst, Layout::Ehst] {
        let p = Params { layout, ..Params::default() };
        let (dt, f_split) = (0.002, SignalParams::default().f_split);
        let mut table = ModelTable::new(&p, f_split, dt).unwrap();
        let noise = Noise { dt, duration: 60.0, band: (0.5, 250.0), rms: 0.5, seed: 11 };
        let id = identify(&mut table, &noise, segment_for(RESOLUTION, dt)).unwrap();
        let zeros = || vec![0.0; 2];
        let idle = Reference { dt: 1.0, a: zeros(), low: zeros(), high: zeros() };
        let sim = Simulation::new(&p, &design(&p).unwrap(), Excitation::Record(idle.into()));
        let mut worst: f64 = 0.0;
        let mut compared = 0;
        for ((&f, h), &c) in id.response.f.iter().zip(&id.response.h).zip(&id.response.coherence) {
            // Away from the split (a Welch bin there mixes both inputs) and the band's edges.
            if !(1.0..=100.0).contains(&f) || (f - f_split).abs() < 1.0 || c < 0.999 {
                continue;
            }
            let input = if f <= f_split { Input::ALow } else { Input::AHigh };
            let g = sim.system().frequency_response(2.0 * PI * f, input as usize, Output::TableA as usize);
            let x = PI * f * dt;
            let exact = g * (x.sin() / x).powi(2);
            worst = worst.max((h - exact).norm() / exact.norm());
            compared += 1;
        }
        println!("{layout:?}: {compared} frequencies, worst relative difference {worst:.2e}");
        assert!(compared > 300, "{layout:?}: only {compared} frequencies with high coherence");
        assert!(worst < 5e-3, "{layout:?}: identified H differs from the model's by {worst:.2e} (relative)");
    }
}

/// MTS: with an accurately identified H on a linear table, the error falls by (1 − g) per
/// iteration (as long as it is well above the floor of what the table cannot follow).
#[test]
fn error_falls_by_one_minus_g_per_iteration() {
    let Some(reference) = taft() else { return };
    for gain in [0.5, 0.8] {
        let s = Settings { gain, iterations: 3, ..Settings::default() };
        let out = identify_and_iterate(&Params::default(), &reference, &s);
        for w in out.rows.windows(2) {
            let ratio = w[1].nrmse / w[0].nrmse;
            assert!(
                (ratio - (1.0 - gain)).abs() < 0.02,
                "g = {gain}: iteration {} error ratio {ratio:.4}",
                w[1].iteration
            );
        }
    }
}

/// The targets on Taft at the defaults (g = 0.8, 5 iterations): DLST strategy 1 E ≤ 0.02 %
/// (ten times below the paper's 0.19 %), raw and delay-aligned NRMSE ≤ 0.5 %, response spectrum
/// within ±10 % over ≥ 95 % of the periods 0.02–2 s; EHST raw NRMSE ≤ 1 %.
#[test]
fn taft_targets_at_the_defaults() {
    let Some(reference) = taft() else { return };
    let s = Settings::default();
    assert_eq!((s.gain, s.iterations), (0.8, 5));
    let dlst = identify_and_iterate(&Params::default(), &reference, &s);
    let best = &dlst.rows[dlst.best];
    assert!(best.iteration <= 5);
    assert!(best.e <= 2e-4, "E = {:.4} %", 100.0 * best.e);
    assert!(best.nrmse <= 5e-3 && best.aligned_nrmse <= 5e-3, "{best:?}");
    let share = Spectra::of(&dlst.played.achieved, &reference.a, reference.dt).share_within((0.02, 2.0));
    assert!(share >= 0.95, "spectrum inside ±10 % over {:.1} % of 0.02–2 s", 100.0 * share);
    let ehst = identify_and_iterate(&Params { layout: Layout::Ehst, ..Params::default() }, &reference, &s);
    assert!(ehst.rows[ehst.best].nrmse <= 1e-2, "EHST NRMSE {:.3} %", 100.0 * ehst.rows[ehst.best].nrmse);
    // What the table cannot follow is measured, and it bounds the error from below.
    for out in [&dlst, &ehst] {
        assert!(out.unreachable.floor <= out.rows[out.best].nrmse, "{:?}", out.unreachable);
    }
}

/// Nonlinear servo-hydraulics (docs/MODEL.md §10): the H identified with noise at 10 % of the
/// test level still describes the table at the test level (the orifice law's flow gain changes
/// little at these load pressures), so the first iterations shrink the error by close to the
/// MTS rate 1 − g = 0.2 and Taft meets the target, raw NRMSE ≤ 5 % within 8 iterations, by a
/// wide margin (0.04 %, near the 0.03 % floor of the first sample).
#[test]
fn nonlinear_hydraulics_taft_target_within_eight_iterations() {
    let Some(reference) = taft() else { return };
    let s = Settings { iterations: 8, ..Settings::default() };
    let out = identify_and_iterate(&nonlinear(), &reference, &s);
    let best = &out.rows[out.best];
    assert!(best.iteration <= 8 && best.nrmse <= 0.05, "{best:?}");
    for w in out.rows.windows(2).take(3) {
        let ratio = w[1].nrmse / w[0].nrmse;
        assert!((0.15..0.3).contains(&ratio), "iteration {}: error ratio {ratio:.3}", w[1].iteration);
    }
    assert!(best.nrmse < 3.0 * out.unreachable.floor, "{best:?} vs floor {:?}", out.unreachable);
    assert!(out.played.limiting().unwrap().ratio() <= 1.0);
}

/// Where a capacity limits the iteration it says which: Taft at 12 m/s² asks
/// the nonlinear upper valve for more than full opening once the drive is close (the spool
/// limit), so the iteration stops there, names upper.xv and keeps the best drive that fits —
/// which still meets the 5 % target.
#[test]
fn nonlinear_hydraulics_stop_at_the_spool_limit_and_keep_the_best_drive() {
    let Some(reference) = taft_at(12.0) else { return };
    let s = Settings { iterations: 8, ..Settings::default() };
    let out = identify_and_iterate(&nonlinear(), &reference, &s);
    let Stop::Capacity { at, exceeded } = &out.stop else { panic!("expected a capacity stop, got {:?}", out.stop) };
    assert_eq!(exceeded.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["upper.xv"]);
    assert!(exceeded[0].ratio() > 1.0 && *at == out.rows.len() - 1, "{:?}", out.rows);
    let kept = out.played.limiting().unwrap();
    assert!(kept.ratio() <= 1.0 && kept.ratio() > 0.95, "{kept}");
    assert!(out.rows[out.best].nrmse <= 0.05, "{:?}", out.rows[out.best]);
}
