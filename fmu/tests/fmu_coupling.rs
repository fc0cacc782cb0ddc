//! The coupling interface of the packaged FMU as a structural master uses it: the declared
//! `<ModelStructure><Outputs>` dependencies are exactly the outputs that move when an input is
//! changed at the same communication point (no step in between), and
//! `fmi2GetDirectionalDerivative` is that move (∂table.a/∂F_ext = 1/m2 for the DLST, 1/(m1 + m2)
//! for the EHST).

mod common;

use common::*;
use fmi::fmi2::instance::Common;
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;
use std::collections::BTreeSet;

/// Configurations whose feedthrough differs: the layouts, strategy 2, base compensation, and a
/// streamed reference (`a_in` feeds through only then).
fn configurations() -> Vec<(&'static str, Vec<(&'static str, Value)>)> {
    vec![
        ("DLST strategy 1", vec![]),
        ("EHST", vec![("layout", Value::Int(1))]),
        ("DLST strategy 2", vec![("strategy", Value::Int(2))]),
        ("base compensation", vec![("baseCompensation", Value::Bool(true))]),
        ("EHST streamed", vec![("layout", Value::Int(1)), ("signal.source", Value::Int(2))]),
        ("DLST streamed", vec![("signal.source", Value::Int(2))]),
        ("strategy 2 streamed", vec![("strategy", Value::Int(2)), ("signal.source", Value::Int(2))]),
        ("DLST nonlinear", vec![("hydraulics", Value::Int(2))]),
        (
            "EHST nonlinear streamed",
            vec![("layout", Value::Int(1)), ("hydraulics", Value::Int(2)), ("signal.source", Value::Int(2))],
        ),
    ]
}

const INPUTS: [&str; 2] = ["F_ext", "a_in"];

/// `(output, inputs it is declared to depend on)` from the parsed model description.
fn declared() -> Vec<(&'static str, BTreeSet<&'static str>)> {
    let md = fmu().model_description();
    let name = |index: u32| md.get_model_variables().nth(index as usize - 1).expect("an index").name.as_str();
    let unknowns = &md.model_structure.outputs.unknowns;
    unknowns.iter().map(|u| (name(u.index), u.dependencies.iter().map(|&d| name(d)).collect())).collect()
}

/// `(initial unknown, variables it is declared to depend on)` of the outputs.
fn declared_initial() -> Vec<(&'static str, BTreeSet<&'static str>)> {
    let md = fmu().model_description();
    let variable = |index: u32| md.get_model_variables().nth(index as usize - 1).expect("an index");
    let unknowns = &md.model_structure.initial_unknowns.unknowns;
    unknowns
        .iter()
        .filter(|u| variable(u.index).causality == Causality::Output)
        .map(|u| (variable(u.index).name.as_str(), u.dependencies.iter().map(|&d| variable(d).name.as_str()).collect()))
        .collect()
}

/// An instance of `params` a little into the run, with both inputs nonzero.
fn running(name: &str, params: &[(&str, Value)]) -> Sim {
    let mut s = Sim::with(name, params);
    s.set("F_ext", &Value::Real(3.0e3));
    s.set("a_in", &Value::Real(0.5));
    s.advance(50);
    s
}

/// Every output of the model description is listed, each input dependency is an input, and in
/// every configuration an output that moves at once when an input changes is declared to depend
/// on it; over all configurations every declared dependency is seen (so none is spurious).
#[test]
fn declared_dependencies_are_the_outputs_that_move_at_the_same_instant() {
    let declared = declared();
    assert_eq!(declared.iter().map(|(o, _)| *o).collect::<Vec<_>>(), output_names());
    let mut seen: BTreeSet<(&str, &str)> = BTreeSet::new();
    for (config, params) in configurations() {
        let mut s = running(config, &params);
        for input in INPUTS {
            let before: Vec<f64> = declared.iter().map(|(o, _)| s.real(o)).collect();
            let x = s.real(input);
            s.set(input, &Value::Real(x + 1.0e3));
            for ((o, deps), b) in declared.iter().zip(&before) {
                let moved = s.real(o) != *b;
                assert!(!moved || deps.contains(input), "{config}: {o} moves with {input} but does not declare it");
                if moved {
                    seen.insert((o, input));
                }
            }
            s.set(input, &Value::Real(x));
        }
    }
    for (o, deps) in &declared {
        for input in deps {
            assert!(seen.contains(&(*o, *input)), "{o} declares {input} but never moves with it");
        }
    }
    assert!(seen.contains(&("table.a", "F_ext")) && seen.contains(&("ref.a", "a_in")), "{seen:?}");
}

/// In Initialization Mode, an output that a Real parameter changes is declared to depend on it
/// (`<InitialUnknowns>`), in both hydraulics models. The chamber pressures start at
/// `(Ps + Pr)/2` and were declared to depend on nothing.
#[test]
fn initial_unknowns_declare_the_parameters_that_move_them() {
    let declared = declared_initial();
    let parameters: Vec<(&str, f64)> = fmu()
        .model_description()
        .get_model_variables()
        .filter_map(|v| match (&v.causality, &v.elem) {
            (Causality::Parameter, ScalarVariableElement::Real(r)) => Some((v.name.as_str(), r.start?)),
            _ => None,
        })
        .collect();
    let mut seen = 0;
    for (config, base) in [("linear", vec![]), ("nonlinear", vec![("hydraulics", Value::Int(2))])] {
        // The outputs in Initialization Mode with `change` made, if the FMU takes it.
        let initial = |change: Option<(&str, f64)>| -> Option<Vec<f64>> {
            let mut s = Sim::new("initial unknowns");
            s.set_all(&base);
            if let Some((name, x)) = change {
                s.inst.set_real(&[vr(name)], &[x]).ok()?;
            }
            Common::setup_experiment(&mut s.inst, None, 0.0, None).ok()?;
            Common::enter_initialization_mode(&mut s.inst).ok()?;
            let mut out = Vec::with_capacity(declared.len());
            for (o, _) in &declared {
                let mut v = [0.0];
                s.inst.get_real(&[vr(o)], &mut v).ok()?;
                out.push(v[0]);
            }
            Some(out)
        };
        let at_start = initial(None).expect("the defaults initialise");
        for &(p, x) in &parameters {
            let Some(moved) = initial(Some((p, if x == 0.0 { 1.0 } else { 1.1 * x }))) else { continue };
            for (((o, deps), a), b) in declared.iter().zip(&at_start).zip(&moved) {
                if a != b {
                    seen += 1;
                    assert!(deps.contains(p), "{config}: the initial {o} moves with {p} but does not declare it");
                }
            }
        }
    }
    assert!(seen > 0, "no initial output moved with any parameter: the test cannot fail");
}

/// `fmi2GetDirectionalDerivative` of every output with respect to each input is the finite
/// difference at the same instant (exact for the linear loop, up to round-off), and the
/// derivative of the table's acceleration is the inverse of the mass `F_ext` acts on.
#[test]
fn directional_derivatives_are_the_finite_differences() {
    assert!(fmu()
        .model_description()
        .co_simulation
        .as_ref()
        .is_some_and(|cs| cs.provides_directional_derivative == Some(true)));
    let outputs = output_names();
    let unknowns: Vec<u32> = outputs.iter().map(|o| vr(o)).collect();
    for (config, params) in configurations() {
        let mut s = running(config, &params);
        let mass = if s.int("layout") == 1 { s.real("m1") + s.real("m2") } else { s.real("m2") };
        for input in INPUTS {
            // One unknown per call: the `fmi` crate (0.8) asserts as many knowns as unknowns.
            let derivative: Vec<f64> = unknowns
                .iter()
                .map(|&u| {
                    let mut d = [f64::NAN];
                    s.inst.get_directional_derivative(&[u], &[vr(input)], &[1.0], &mut d).expect("derivative");
                    d[0]
                })
                .collect();
            let delta = 1.0e3;
            let before: Vec<f64> = outputs.iter().map(|o| s.real(o)).collect();
            let x = s.real(input);
            s.set(input, &Value::Real(x + delta));
            for ((o, d), b) in outputs.iter().zip(&derivative).zip(&before) {
                let fd = (s.real(o) - b) / delta;
                let scale = d.abs().max(b.abs() / delta).max(1e-300);
                assert!((fd - d).abs() <= 1e-9 * scale, "{config}: ∂{o}/∂{input} = {d:e}, finite difference {fd:e}");
            }
            s.set(input, &Value::Real(x));
        }
        let mut d = [f64::NAN];
        s.inst.get_directional_derivative(&[vr("table.a")], &[vr("F_ext")], &[1.0], &mut d).expect("derivative");
        assert!((d[0] * mass - 1.0).abs() < 1e-12, "{config}: ∂table.a/∂F_ext = {} vs 1/{mass}", d[0]);
    }
}

/// The model description, as the `fmi` crate reads it, declares input interpolation and first
/// output derivatives (the crate 0.8 has no FMI 2 calls for them: tests/python/test_derivatives.py
/// makes them through fmpy).
#[test]
fn input_and_output_derivatives_are_declared() {
    let md = fmu().model_description();
    let cs = md.co_simulation.as_ref().expect("Co-Simulation");
    assert_eq!((cs.can_interpolate_inputs, cs.max_output_derivative_order), (Some(true), Some(1)));
}

/// Only outputs with respect to inputs: anything else is refused with fmi2Error.
#[test]
fn directional_derivatives_of_other_variables_are_refused() {
    let s = running("refused", &[]);
    let mut d = [0.0];
    assert!(s.inst.get_directional_derivative(&[vr("m1")], &[vr("F_ext")], &[1.0], &mut d).is_err());
    assert!(s.inst.get_directional_derivative(&[vr("table.a")], &[vr("m2")], &[1.0], &mut d).is_err());
}

/// Inputs take their start values from Instantiated on (as fmuCheck `-i` and fmusim set them):
/// an `F_ext` set before initialisation acts from the first instant.
#[test]
fn inputs_can_be_set_before_initialisation() {
    let mut s = Sim::new("early input");
    s.set("F_ext", &Value::Real(2.0e3));
    s.init();
    assert_eq!(s.real("F_ext"), 2.0e3);
    assert!((s.real("table.a") - 2.0e3 / s.real("m2")).abs() < 1e-12, "{}", s.real("table.a"));
}
