//! FMI 2.0 Co-Simulation export: one generic wrapper, one model.
//!
//! The layering follows the Modelica Reference-FMUs: everything the standard says about the
//! C API (which call is allowed in which state, which variable may be set when, NULL
//! pointers, logging, FMU states, status codes) lives here, once, in code that knows nothing
//! about shaking tables; the model implements [`Model`] in safe Rust and never sees a call
//! the standard forbids. That keeps the two reviewable separately: the wrapper against the
//! standard, the model against `docs/MODEL.md`.
//!
//! - [`types`]: the C types, by hand (no bindgen in the FMU build).
//! - [`state`]: the state machine as one table, transcribed from FMI 2.0.5 §4.2.4.
//! - [`uri`]: `fmuResourceLocation` → resources directory.
//! - [`instance`]: one FMU instance: state, logging, the calls in Rust types.
//! - [`snapshot`]: FMU states, in memory and serialised (read through `bytes`, one bounds-checked
//!   byte reader).
//! - [`export`]: the C entry points, generated for the concrete model by
//!   [`export_fmi2!`](crate::export_fmi2).
//!
//! There is no global mutable state: each instance is reached only through its own
//! pointer, so instances are independent and may live on different threads.

mod bytes;
pub mod dlst;
pub mod export;
pub mod instance;
#[cfg(test)]
mod mock;
pub mod snapshot;
pub mod state;
pub mod types;
pub mod uri;
pub mod variables;

pub use instance::{Instance, LOG_CATEGORIES};
pub use state::{Func, State};

use std::path::{Path, PathBuf};

/// The FMI base type of a value reference: each type has its own value-reference space.
/// Enumeration variables go through the Integer API.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

/// What the wrapper needs to know about a variable to decide whether a call may touch it.
///
/// `initial` is the *effective* value: the attribute from `modelDescription.xml`, or where
/// it is absent, the default the standard's §2.2.7 table gives for the causality and
/// variability (e.g. `Exact` for parameters). `None` only where the standard allows no
/// `initial` at all (inputs, the independent variable).
#[derive(Clone, Copy, Debug)]
pub struct VarInfo {
    /// The variable's name, for messages.
    pub name: &'static str,
    pub causality: model_description::Causality,
    pub variability: model_description::Variability,
    pub initial: Option<model_description::Initial>,
}

/// Why [`Model::do_step`] did not reach `t + h`.
#[derive(Debug)]
pub enum StepError {
    /// Only part of the step could be computed (`fmi2Discard`); the importer may restore an
    /// earlier FMU state and retry with a shorter step.
    Discard(String),
    /// The step cannot be computed and the run cannot go on from here (`fmi2Discard` with
    /// `fmi2Terminated` true, so the importer ends the run and keeps its results up to
    /// `fmi2LastSuccessfulTime`).
    Terminate(String),
    /// The step could not be computed at all (`fmi2Error`).
    Error(String),
}

/// What `fmi2SetupExperiment` fixes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    pub start: f64,
    pub stop: Option<f64>,
    pub tolerance: Option<f64>,
}

/// The optional Co-Simulation capabilities of a model: the wrapper refuses the calls of those
/// it lacks, and the model description declares them from the same value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    /// `providesDirectionalDerivative`: `fmi2GetDirectionalDerivative`.
    pub directional_derivative: bool,
    /// `canInterpolateInputs`: `fmi2SetRealInputDerivatives` of order 1 (inputs as ramps).
    pub interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`: `fmi2GetRealOutputDerivatives` up to this order.
    pub max_output_derivative_order: u32,
}

/// A log message from the model, passed to the importer's logger by the wrapper.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Message {
    /// Information (category `logModel`, shown only when that category is enabled).
    Info(String),
    /// Something is not quite right, but the computation goes on: the call returns
    /// `fmi2Warning` (category `logStatusWarning`, always shown).
    Warning(String),
}

/// A model the wrapper can export. All methods are plain safe Rust; the wrapper has checked
/// the state, the value reference and the permission to set before calling any of them.
///
/// An `Err` becomes `fmi2Error` with the text in the log. From the getters, setters and
/// `setup_experiment` it means "refused" and the instance stays in its state, so such a
/// method should change nothing when it fails; from `enter_initialization`,
/// `exit_initialization` and `do_step` (and any panic) it means the computation failed
/// and the instance goes to `Error`.
pub trait Model: Clone + Send + 'static {
    /// The GUID of the binary's built-in interface (also the one in serialised FMU states).
    fn guid() -> &'static str;
    /// Must equal the `guid` attribute of the `modelDescription.xml` of the FMU whose resources are
    /// `resources` (files there can change the description, e.g. baked start values); an error
    /// refuses `fmi2Instantiate` with that message.
    fn declared_guid(_resources: Option<&Path>) -> Result<std::borrow::Cow<'static, str>, String> {
        Ok(Self::guid().into())
    }
    /// The optional capabilities the model provides.
    const CAPABILITIES: Capabilities;
    /// The model with its default values, not yet initialised (also used by `fmi2Reset`).
    fn new(resources: Option<PathBuf>) -> Self;
    /// Causality/variability/initial of a variable, `None` if `vr` is no variable of type `ty`.
    fn var_info(vr: u32, ty: VarType) -> Option<VarInfo>;
    fn get_real(&mut self, vr: u32) -> Result<f64, String>;
    /// Never called with a non-finite value: the wrapper rejects those.
    fn set_real(&mut self, vr: u32, v: f64) -> Result<(), String>;
    fn get_integer(&mut self, vr: u32) -> Result<i32, String>;
    fn set_integer(&mut self, vr: u32, v: i32) -> Result<(), String>;
    fn get_boolean(&mut self, vr: u32) -> Result<bool, String>;
    fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), String>;
    fn get_string(&mut self, vr: u32) -> Result<String, String>;
    fn set_string(&mut self, vr: u32, v: &str) -> Result<(), String>;
    /// Called with times the wrapper has checked (finite, `stop ≥ start`, `tolerance > 0`).
    fn setup_experiment(&mut self, experiment: &Experiment) -> Result<(), String>;
    fn enter_initialization(&mut self) -> Result<(), String>;
    /// The heavy work (control design, loading the record) happens here.
    fn exit_initialization(&mut self) -> Result<Vec<Message>, String>;
    /// Advance from `t` (the importer's current communication point) to `t + h`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<Vec<Message>, StepError>;
    /// `fmi2GetDirectionalDerivative`: `out = J·seed`, `J[i][j] = ∂unknowns[i]/∂knowns[j]` at the
    /// current instant (before the next step). The wrapper calls it only when
    /// [`Capabilities::directional_derivative`] is set, with outputs as unknowns, inputs as knowns,
    /// finite seeds and `out.len() == unknowns.len()`, `seed.len() == knowns.len()`.
    fn directional_derivative(
        &mut self,
        _unknowns: &[u32],
        _knowns: &[u32],
        _seed: &[f64],
        _out: &mut [f64],
    ) -> Result<(), String> {
        Err("this model provides no directional derivatives".into())
    }
    /// `fmi2SetRealInputDerivatives` of order 1: the rate (per second) of input `vr` from the
    /// current communication point on. The wrapper calls it only when
    /// [`Capabilities::interpolate_inputs`] is set, with a Real input the state allows to set
    /// and a finite rate.
    fn set_input_derivative(&mut self, _vr: u32, _rate: f64) -> Result<(), String> {
        Err("this model does not interpolate inputs".into())
    }
    /// `fmi2GetRealOutputDerivatives` of order 1: the time derivative of output `vr` now. The
    /// wrapper calls it only when [`Capabilities::max_output_derivative_order`] ≥ 1, with a Real
    /// output.
    fn output_derivative(&mut self, _vr: u32) -> Result<f64, String> {
        Err("this model provides no output derivatives".into())
    }
    /// Called by `fmi2SetFMUstate` with the model about to be replaced by `restored`: what must
    /// outlive a rollback (e.g. which warnings were already given) is carried over here.
    fn keep_on_restore(&self, _restored: &mut Self) {}
    /// The model's own time: after an `fmi2Discard`, where the step stopped.
    fn time(&self) -> f64;
    /// Append the model's state to `out`, in any format `deserialize` reads back.
    fn serialize(&self, out: &mut Vec<u8>);
    /// Rebuild a model from exactly the bytes `serialize` wrote; an error for anything else.
    fn deserialize(bytes: &[u8], resources: Option<PathBuf>) -> Result<Self, String>;
}
