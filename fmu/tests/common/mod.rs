//! Shared helpers of the importer tests: `DLST.fmu` is built and packaged once per test binary,
//! then loaded through the `fmi` crate (rust-fmi) exactly as a third-party importer would.
//!
//! - [`fmu`]: the import (unzipped FMU, parsed `modelDescription.xml`), built on first use.
//! - [`vr`]: value references by name, from the parsed model description (never hard-coded).
//! - [`Sim`]: one Co-Simulation instance with by-name setters/getters and a step counter.
//! - [`motion`]: a ground-motion record (the rule of `tests/support/motions.rs`);
//!   a missing record prints a "skipped: …" line and the test returns, unless `CI=true`.
#![allow(dead_code)] // each test file uses only some of the helpers

use dlst_fmu::{build_cdylib, package, workspace_root, Baked, Package};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, FmuState, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariable, ScalarVariableElement};
use fmi::traits::{FmiImport, FmiInstance, FmiStatus};
use std::ffi::CString;
use std::path::PathBuf;
use std::sync::OnceLock;

include!("../../../tests/common/model_md.rs");

/// Communication step of the tests (the FMU's default experiment step).
pub const H: f64 = 1e-3;

/// Where this test binary's FMU goes: `<target>/fmu-test/<test binary>/DLST.fmu`. Each test
/// binary writes its own file, so binaries run concurrently never read a half-written zip.
fn fmu_path() -> PathBuf {
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| workspace_root().join("target"));
    let exe = std::env::current_exe().expect("test binary path");
    let binary = exe.file_stem().and_then(|s| s.to_str()).unwrap_or("fmu-test").to_string();
    target.join("fmu-test").join(binary).join("DLST.fmu")
}

/// The FMU, built (`dlst_fmu::build_cdylib`: against glibc 2.17), packaged and imported once per test
/// binary. The packaged FMU has no baked record: `signal.file = ""` is the built-in one.
pub fn fmu() -> &'static Fmi2Import {
    static IMPORT: OnceLock<Fmi2Import> = OnceLock::new();
    IMPORT.get_or_init(|| {
        let library = build_cdylib().expect("build the FMU binary");
        let out = fmu_path();
        package(&Package { library: &library, motion: None, baked: &Baked::default(), out: &out })
            .expect("package DLST.fmu");
        fmi::import::from_path(&out).unwrap_or_else(|e| panic!("import {}: {e}", out.display()))
    })
}

/// The parsed `<ScalarVariable>` called `name`.
pub fn var(name: &str) -> &'static ScalarVariable {
    fmu().model_description().model_variable_by_name(name).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The value reference of `name`, from the parsed model description.
pub fn vr(name: &str) -> u32 {
    var(name).value_reference
}

/// The names of all outputs, in model-description order.
pub fn output_names() -> Vec<&'static str> {
    fmu()
        .model_description()
        .get_model_variables()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.name.as_str())
        .collect()
}

/// A parameter value for [`Sim::set`], dispatched on the variable's type in the XML.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    /// Integer or Enumeration.
    Int(i32),
    Bool(bool),
    Str(String),
}

/// One Co-Simulation instance and the index of its next communication step (`t = k·H`, so
/// every run computes exactly the same communication points).
pub struct Sim {
    pub inst: InstanceCS,
    pub k: u64,
}

impl Sim {
    /// A fresh instance (not yet initialised), logging off.
    pub fn new(name: &str) -> Sim {
        let inst = fmu().instantiate_cs(name, false, false).unwrap_or_else(|e| panic!("instantiate {name}: {e}"));
        Sim { inst, k: 0 }
    }

    /// A fresh instance with `params` set and initialised (start 0, no stop time).
    pub fn with(name: &str, params: &[(&str, Value)]) -> Sim {
        let mut s = Sim::new(name);
        s.set_all(params);
        s.init();
        s
    }

    pub fn set(&mut self, name: &str, value: &Value) {
        let v = var(name);
        let r = [v.value_reference];
        let res = match (&v.elem, value) {
            (ScalarVariableElement::Real(_), Value::Real(x)) => self.inst.set_real(&r, &[*x]).map(drop),
            (ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration, Value::Int(x)) => {
                self.inst.set_integer(&r, &[*x]).map(drop)
            }
            (ScalarVariableElement::Boolean(_), Value::Bool(x)) => {
                self.inst.set_boolean(&r, &[i32::from(*x)]).map(drop)
            }
            (ScalarVariableElement::String, Value::Str(x)) => {
                self.inst.set_string(&r, &[CString::new(x.as_str()).expect("no NUL")])
            }
            (elem, value) => panic!("{name}: cannot set {value:?} on {elem:?}"),
        };
        res.unwrap_or_else(|e| panic!("set {name} = {value:?}: {e:?}"));
    }

    pub fn set_all(&mut self, params: &[(&str, Value)]) {
        for (name, value) in params {
            self.set(name, value);
        }
    }

    /// `fmi2SetupExperiment(start 0, no stop)`, enter and exit initialisation mode.
    /// (The `fmi` crate has these in both `FmiInstance` and `Common`, hence the explicit paths.)
    pub fn init(&mut self) {
        self.enter_init();
        Common::exit_initialization_mode(&mut self.inst).expect("exit initialization");
    }

    /// `fmi2SetupExperiment(start 0, no stop)` and `fmi2EnterInitializationMode`: from here
    /// on variables may be read (FMI 2.0 allows no `fmi2Get*` in the Instantiated state).
    pub fn enter_init(&mut self) {
        Common::setup_experiment(&mut self.inst, None, 0.0, None).expect("setup experiment");
        Common::enter_initialization_mode(&mut self.inst).expect("enter initialization");
        self.k = 0;
    }

    pub fn real(&mut self, name: &str) -> f64 {
        let mut v = [0.0];
        self.inst.get_real(&[vr(name)], &mut v).unwrap_or_else(|e| panic!("get {name}: {e:?}"));
        v[0]
    }

    pub fn int(&mut self, name: &str) -> i32 {
        let mut v = [0];
        self.inst.get_integer(&[vr(name)], &mut v).unwrap_or_else(|e| panic!("get {name}: {e:?}"));
        v[0]
    }

    pub fn boolean(&mut self, name: &str) -> bool {
        let mut v = [0];
        self.inst.get_boolean(&[vr(name)], &mut v).unwrap_or_else(|e| panic!("get {name}: {e:?}"));
        v[0] != 0
    }

    pub fn string(&mut self, name: &str) -> String {
        let mut v = [CString::default()];
        self.inst.get_string(&[vr(name)], &mut v).unwrap_or_else(|e| panic!("get {name}: {e:?}"));
        v[0].to_str().expect("UTF-8").to_string()
    }

    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.k as f64 * H
    }

    /// One `fmi2DoStep(t, H)`.
    pub fn step(&mut self) {
        let t = self.time();
        self.inst.do_step(t, H, true).unwrap_or_else(|e| panic!("{}: do_step({t}, {H}): {e:?}", self.inst.name()));
        self.k += 1;
    }

    /// `n` steps without reading anything.
    pub fn advance(&mut self, n: usize) {
        for _ in 0..n {
            self.step();
        }
    }

    /// `n` steps; after each, the values of `names` (one row per step).
    pub fn run(&mut self, n: usize, names: &[&str]) -> Vec<Vec<f64>> {
        let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
        (0..n)
            .map(|_| {
                self.step();
                let mut row = vec![0.0; vrs.len()];
                self.inst.get_real(&vrs, &mut row).expect("get outputs");
                row
            })
            .collect()
    }

    /// `n` steps recording every output.
    pub fn run_outputs(&mut self, n: usize) -> Vec<Vec<f64>> {
        self.run(n, &output_names())
    }

    /// `fmi2SetFMUstate(state)`; the state was taken at step index `k`.
    pub fn restore(&mut self, state: &FmuState, k: u64) {
        self.inst.set_fmu_state(state).ok().expect("set FMU state");
        self.k = k;
    }
}

/// Runs a fresh instance with `params` for `n` steps and returns all outputs.
pub fn run_fresh(name: &str, params: &[(&str, Value)], n: usize) -> Vec<Vec<f64>> {
    Sim::with(name, params).run_outputs(n)
}

/// Asserts `a` and `b` are bit-identical (same number of rows, every value's bits equal), naming
/// the first step and output that differ.
pub fn assert_identical(a: &[Vec<f64>], b: &[Vec<f64>], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: number of steps");
    let names = output_names();
    for (k, (ra, rb)) in a.iter().zip(b).enumerate() {
        assert_eq!(ra.len(), rb.len(), "{what}: row length at step {k}");
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            if x.to_bits() != y.to_bits() {
                let name = if ra.len() == names.len() { names[j] } else { "?" };
                panic!("{what}: step {k}, column {j} ({name}): {x:e} vs {y:e}");
            }
        }
    }
}

include!("../../../tests/support/motions.rs");
