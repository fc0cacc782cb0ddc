//! One FMU instance: the model, the state machine's state, logging, and every FMI call in
//! Rust types.
//!
//! [`export`](super::export) has already turned C pointers into slices and checked the call
//! against the state table before any method here runs; what is checked here is per
//! variable and per value. The rule for the resulting state: a call refused before it
//! changed anything (unknown value reference, forbidden variable, non-finite value, wrong
//! time) returns `fmi2Error` and leaves the state as it was, since the instance is still
//! consistent; a failure of the model's own computation (initialisation, a step, a panic)
//! moves to `Error`, from where only `fmi2Reset`, `fmi2SetFMUstate` and reading for
//! debugging are left.

use super::snapshot::{Phase, Snapshot};
use super::state::{may_set, set_rule, Func, State};
use super::types::*;
use super::{Experiment, Message, Model, StepError, VarType};
use model_description::Causality;
use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};

/// The log categories, name and description, for `<LogCategories>` in
/// `modelDescription.xml`.
///
/// Messages of calls that return `fmi2Warning`, `fmi2Discard`, `fmi2Error` or `fmi2Fatal`
/// are always passed to the logger: the standard (§2.1.3) says the FMU has called the
/// logger whenever it returns one of those. Their categories cannot be switched off, they
/// only label the messages. `fmi2Instantiate(loggingOn)` and `fmi2SetDebugLogging` switch
/// the information categories.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusWarning", "Calls that return fmi2Warning (always reported)"),
    ("logStatusDiscard", "Calls that return fmi2Discard (always reported)"),
    ("logStatusError", "Calls that return fmi2Error or fmi2Fatal (always reported)"),
    ("logCalls", "Every FMI function call, with the state it was called in"),
    ("logModel", "Information from the model: design summary, record, initial values"),
    ("logAll", "All of the above"),
];

/// The category a message is logged under; the discriminant indexes [`LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    StatusWarning = 0,
    StatusDiscard = 1,
    StatusError = 2,
    Calls = 3,
    Model = 4,
}

impl Category {
    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize].0
    }

    /// The category for a message that explains a non-OK status.
    fn of(status: fmi2Status) -> Category {
        if status == fmi2Warning {
            Category::StatusWarning
        } else if status == fmi2Discard {
            Category::StatusDiscard
        } else {
            Category::StatusError
        }
    }
}

/// Which information categories are on (the status categories always are).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Logging {
    calls: bool,
    model: bool,
}

impl Logging {
    fn all(on: bool) -> Logging {
        Logging { calls: on, model: on }
    }

    fn enabled(self, category: Category) -> bool {
        match category {
            Category::Calls => self.calls,
            Category::Model => self.model,
            _ => true,
        }
    }
}

/// Pass one message to the importer's logger, as `logger(env, name, status, category, "%s",
/// message)`: the message is an argument, never the format, because importers run it
/// through `vsnprintf`. `#` is doubled, as the standard reserves `#` for variable references.
pub fn log_to(callbacks: &fmi2CallbackFunctions, name: &CStr, status: fmi2Status, category: Category, text: &str) {
    let Some(logger) = callbacks.logger else {
        return;
    };
    let text = CString::new(text.replace('\0', "").replace('#', "##")).unwrap_or_default();
    let category = CString::new(category.name()).unwrap_or_default();
    // SAFETY: the importer promised a logger with this signature that stays valid for the
    // instance's lifetime; every string is NUL-terminated and outlives the call.
    unsafe {
        logger(callbacks.componentEnvironment, name.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), text.as_ptr())
    }
}

/// Relative tolerance for comparing communication points: `|a − b| ≤ 1e-9 · max(1, |a|, |b|)`.
/// Loose enough for an importer that computes `t` as `n · h` while we take `t + h`, tight
/// enough to catch a real mismatch (a skipped or repeated step).
pub fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

pub struct Instance<M: Model> {
    /// Copied: the importer's string is only valid during `fmi2Instantiate`.
    name: CString,
    /// Copied for the same reason; the function pointers themselves stay valid.
    callbacks: fmi2CallbackFunctions,
    logging: Logging,
    resources: Option<PathBuf>,
    model: M,
    phase: Phase,
    /// The strings of the last `fmi2GetString`, kept alive until the next one.
    strings: Vec<CString>,
    /// The last `fmi2DoStep` ended the run ([`StepError::Terminate`]): `fmi2Terminated`.
    terminated: bool,
}

impl<M: Model> Instance<M> {
    pub fn new(name: CString, callbacks: fmi2CallbackFunctions, resources: Option<PathBuf>, logging_on: bool) -> Self {
        let model = M::new(resources.clone());
        Instance {
            name,
            callbacks,
            logging: Logging::all(logging_on),
            resources,
            model,
            phase: Phase::default(),
            strings: Vec::new(),
            terminated: false,
        }
    }

    pub fn state(&self) -> State {
        self.phase.state
    }

    pub fn model(&self) -> &M {
        &self.model
    }

    pub fn name(&self) -> &CStr {
        &self.name
    }

    pub fn resources(&self) -> Option<&Path> {
        self.resources.as_deref()
    }

    pub fn log(&self, status: fmi2Status, category: Category, text: &str) {
        if status != fmi2OK || self.logging.enabled(category) {
            log_to(&self.callbacks, &self.name, status, category, text);
        }
    }

    /// Log `func: text` with `status` and return `status`.
    pub fn report(&self, status: fmi2Status, func: Func, text: &str) -> fmi2Status {
        self.log(status, Category::of(status), &format!("{func}: {text}"));
        status
    }

    /// Log `func: text` as an error and return `fmi2Error`.
    pub fn fail(&self, func: Func, text: &str) -> fmi2Status {
        self.report(fmi2Error, func, text)
    }

    /// The `logCalls` line for an accepted call.
    #[inline]
    pub fn trace(&self, func: Func) {
        if self.logging.calls {
            self.trace_call(func);
        }
    }

    #[cold]
    fn trace_call(&self, func: Func) {
        self.log(fmi2OK, Category::Calls, &format!("{func} in state {}", self.phase.state));
    }

    /// A caught panic: the model may be half-updated, so the instance goes to `Error`.
    pub fn panicked(&mut self, func: Func, what: &str) -> fmi2Status {
        self.phase.state = State::Error;
        self.fail(func, &format!("internal error (panic): {what}"))
    }

    /// A function this FMU does not provide (its capability flag in the XML says so).
    /// The refusal of a call whose capability the model does not provide (`M::CAPABILITIES`).
    pub fn unsupported(&self, func: Func) -> fmi2Status {
        let c = M::CAPABILITIES;
        let capability = match func {
            Func::GetDirectionalDerivative => format!("providesDirectionalDerivative=\"{}\"", c.directional_derivative),
            Func::SetRealInputDerivatives => format!("canInterpolateInputs=\"{}\"", c.interpolate_inputs),
            Func::GetRealOutputDerivatives => format!("maxOutputDerivativeOrder=\"{}\"", c.max_output_derivative_order),
            // The wrapper steps synchronously: fmi2CancelStep has nothing to cancel.
            _ => "canRunAsynchronuously=\"false\"".to_string(),
        };
        self.fail(func, &format!("not provided by this FMU ({capability})"))
    }

    /// Log the model's messages; `fmi2Warning` if one of them is a warning.
    #[inline]
    fn log_messages(&self, func: Func, messages: &[Message]) -> fmi2Status {
        if messages.is_empty() {
            return fmi2OK;
        }
        self.log_each(func, messages)
    }

    #[cold]
    fn log_each(&self, func: Func, messages: &[Message]) -> fmi2Status {
        let mut status = fmi2OK;
        for m in messages {
            match m {
                Message::Info(text) => self.log(fmi2OK, Category::Model, &format!("{func}: {text}")),
                Message::Warning(text) => status = self.report(fmi2Warning, func, text),
            }
        }
        status
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> fmi2Status {
        if categories.is_empty() {
            self.logging = Logging::all(on);
            return fmi2OK;
        }
        let mut logging = self.logging;
        for &name in categories {
            match name {
                "logAll" => logging = Logging::all(on),
                _ if name == Category::Calls.name() => logging.calls = on,
                _ if name == Category::Model.name() => logging.model = on,
                // The status categories, always on.
                _ if LOG_CATEGORIES.iter().any(|&(n, _)| n == name) => {}
                _ => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|&(n, _)| n).collect();
                    return self.fail(
                        Func::SetDebugLogging,
                        &format!("unknown log category '{name}' (known: {})", known.join(", ")),
                    );
                }
            }
        }
        self.logging = logging;
        fmi2OK
    }

    pub fn setup_experiment(&mut self, experiment: Experiment) -> fmi2Status {
        let func = Func::SetupExperiment;
        let Experiment { start, stop, tolerance } = experiment;
        if !start.is_finite() {
            return self.fail(func, &format!("startTime {start} is not finite"));
        }
        if let Some(stop) = stop.filter(|&s| !(s.is_finite() && s >= start)) {
            return self.fail(func, &format!("stopTime {stop} is not a finite time ≥ startTime {start}"));
        }
        if let Some(tol) = tolerance.filter(|&t| !(t.is_finite() && t > 0.0)) {
            return self.fail(func, &format!("tolerance {tol} is not a positive number"));
        }
        if let Err(e) = self.model.setup_experiment(&experiment) {
            return self.fail(func, &e);
        }
        self.phase =
            Phase { time: start, last_successful_time: start, stop_time: stop, experiment_set: true, ..self.phase };
        fmi2OK
    }

    pub fn enter_initialization(&mut self) -> fmi2Status {
        let func = Func::EnterInitializationMode;
        if !self.phase.experiment_set {
            return self.fail(func, "fmi2SetupExperiment must be called first (it defines startTime)");
        }
        match self.model.enter_initialization() {
            Ok(()) => {
                self.phase.state = State::InitializationMode;
                fmi2OK
            }
            Err(e) => self.model_failed(func, &e),
        }
    }

    pub fn exit_initialization(&mut self) -> fmi2Status {
        let func = Func::ExitInitializationMode;
        match self.model.exit_initialization() {
            Ok(messages) => {
                self.phase.state = State::StepComplete;
                self.log_messages(func, &messages)
            }
            Err(e) => self.model_failed(func, &e),
        }
    }

    fn model_failed(&mut self, func: Func, text: &str) -> fmi2Status {
        self.phase.state = State::Error;
        self.fail(func, text)
    }

    pub fn terminate(&mut self) -> fmi2Status {
        self.phase.state = State::Terminated;
        fmi2OK
    }

    /// Back to the state right after `fmi2Instantiate`; name, callbacks and logging stay.
    pub fn reset(&mut self) -> fmi2Status {
        self.model = M::new(self.resources.clone());
        self.phase = Phase::default();
        self.strings.clear();
        self.terminated = false;
        fmi2OK
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        let func = Func::DoStep;
        if !(h.is_finite() && h > 0.0) {
            return self.fail(func, &format!("communicationStepSize {h} must be a finite number > 0"));
        }
        if !(t.is_finite() && same_time(t, self.phase.time)) {
            let now = self.phase.time;
            return self.fail(func, &format!("currentCommunicationPoint {t} is not the FMU's time {now}"));
        }
        if let Some(stop) = self.phase.stop_time.filter(|&s| t + h > s && !same_time(t + h, s)) {
            return self.fail(func, &format!("step to {} would pass stopTime {stop}", t + h));
        }
        match self.model.do_step(t, h) {
            Ok(messages) => {
                self.phase.time = t + h;
                self.phase.last_successful_time = t + h;
                self.log_messages(func, &messages)
            }
            Err(StepError::Discard(e)) => {
                self.phase.state = State::StepFailed;
                self.phase.time = self.model.time();
                self.report(fmi2Discard, func, &format!("step from {t} with size {h}: {e}"))
            }
            Err(StepError::Terminate(e)) => {
                self.phase.state = State::StepFailed;
                self.phase.time = self.model.time();
                self.terminated = true;
                self.report(fmi2Discard, func, &format!("step from {t} with size {h}: {e}; fmi2Terminated is true"))
            }
            Err(StepError::Error(e)) => self.model_failed(func, &format!("step from {t} with size {h}: {e}")),
        }
    }

    /// The values of `vrs` (all of type `ty`) into `out`, checking that each one exists. Written
    /// in place, not collected first: `fmi2GetReal` is called after every step of a master's
    /// loop, and an allocation per call was a fifth of its cost. After an error the values
    /// before the refused one are written (FMI leaves `out` undefined then).
    fn read<T>(
        &mut self,
        func: Func,
        ty: VarType,
        vrs: &[u32],
        out: &mut [T],
        get: impl Fn(&mut M, u32) -> Result<T, String>,
    ) -> fmi2Status {
        for (&vr, o) in vrs.iter().zip(out) {
            let Some(info) = M::var_info(vr, ty) else {
                return self.fail(func, &format!("unknown value reference {vr} for {ty:?}"));
            };
            match get(&mut self.model, vr) {
                Ok(v) => *o = v,
                Err(e) => return self.fail(func, &format!("{} (value reference {vr}): {e}", info.name)),
            }
        }
        fmi2OK
    }

    /// Set `vrs` to `values` after checking all of them first, so a refused call sets nothing.
    /// (A model that refuses a value halfway leaves the ones before it set.)
    fn write<T: Copy>(
        &mut self,
        func: Func,
        ty: VarType,
        vrs: &[u32],
        values: &[T],
        set: fn(&mut M, u32, T) -> Result<(), String>,
    ) -> fmi2Status {
        let state = self.phase.state;
        for &vr in vrs {
            match M::var_info(vr, ty) {
                None => return self.fail(func, &format!("unknown value reference {vr} for {ty:?}")),
                Some(info) if !may_set(state, &info) => {
                    return self.fail(
                        func,
                        &format!(
                            "{} (value reference {vr}) may not be set in state {state}: {}",
                            info.name,
                            set_rule(state)
                        ),
                    )
                }
                Some(_) => {}
            }
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            if let Err(e) = set(&mut self.model, vr, v) {
                let name = M::var_info(vr, ty).map_or("?", |i| i.name);
                return self.fail(func, &format!("{name} (value reference {vr}): {e}"));
            }
        }
        fmi2OK
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        self.read(Func::GetReal, VarType::Real, vrs, out, M::get_real)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> fmi2Status {
        self.read(Func::GetInteger, VarType::Integer, vrs, out, M::get_integer)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [fmi2Boolean]) -> fmi2Status {
        let get = |m: &mut M, vr| m.get_boolean(vr).map(|b| if b { fmi2True } else { fmi2False });
        self.read(Func::GetBoolean, VarType::Boolean, vrs, out, get)
    }

    /// The returned pointers stay valid until the next `fmi2GetString` (or the instance's end).
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [fmi2String]) -> fmi2Status {
        let mut strings = vec![String::new(); vrs.len()];
        let status = self.read(Func::GetString, VarType::String, vrs, &mut strings, M::get_string);
        if status != fmi2OK {
            return status;
        }
        let Ok(strings) = strings.into_iter().map(CString::new).collect::<Result<Vec<_>, _>>() else {
            return self.fail(Func::GetString, "a value contains a NUL character");
        };
        self.strings = strings;
        for (o, s) in out.iter_mut().zip(&self.strings) {
            *o = s.as_ptr();
        }
        fmi2OK
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        if let Some((&vr, v)) = vrs.iter().zip(values).find(|(_, v)| !v.is_finite()) {
            let name = M::var_info(vr, VarType::Real).map_or("?", |i| i.name);
            return self.fail(Func::SetReal, &format!("{name} (value reference {vr}): {v} is not a finite number"));
        }
        self.write(Func::SetReal, VarType::Real, vrs, values, M::set_real)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        self.write(Func::SetInteger, VarType::Integer, vrs, values, M::set_integer)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[fmi2Boolean]) -> fmi2Status {
        self.write(Func::SetBoolean, VarType::Boolean, vrs, values, |m, vr, v| m.set_boolean(vr, v != fmi2False))
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> fmi2Status {
        self.write(Func::SetString, VarType::String, vrs, values, |m, vr, v| m.set_string(vr, v))
    }

    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot { phase: self.phase, model: self.model.clone() }
    }

    pub fn restore(&mut self, snapshot: &Snapshot<M>) -> fmi2Status {
        let mut model = snapshot.model.clone();
        self.model.keep_on_restore(&mut model);
        self.phase = snapshot.phase;
        self.model = model;
        self.terminated = false;
        fmi2OK
    }

    /// `fmi2GetDirectionalDerivative` of outputs `unknowns` with respect to inputs `knowns`.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> fmi2Status {
        let func = Func::GetDirectionalDerivative;
        if !M::CAPABILITIES.directional_derivative {
            return self.unsupported(func);
        }
        for (list, vrs, causality) in [("unknown", unknowns, Causality::Output), ("known", knowns, Causality::Input)] {
            for &vr in vrs {
                match M::var_info(vr, VarType::Real) {
                    Some(info) if info.causality == causality => {}
                    Some(info) => {
                        let text = format!("{list} {} (value reference {vr}) is not a Real {causality:?}", info.name);
                        return self.fail(func, &text.to_lowercase());
                    }
                    None => return self.fail(func, &format!("unknown Real value reference {vr} as {list}")),
                }
            }
        }
        if let Some(v) = seed.iter().find(|v| !v.is_finite()) {
            return self.fail(func, &format!("dvKnown {v} is not a finite number"));
        }
        match self.model.directional_derivative(unknowns, knowns, seed, out) {
            Ok(()) => fmi2OK,
            Err(e) => self.fail(func, &e),
        }
    }

    /// `fmi2SetRealInputDerivatives`: first derivatives of inputs, all checked before any is set
    /// (the same rules as `fmi2SetReal`'s, and order 1: the FMU interpolates inputs as ramps).
    pub fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> fmi2Status {
        let func = Func::SetRealInputDerivatives;
        if !M::CAPABILITIES.interpolate_inputs {
            return self.unsupported(func);
        }
        let state = self.phase.state;
        for ((&vr, &order), &v) in vrs.iter().zip(orders).zip(values) {
            let Some(info) = M::var_info(vr, VarType::Real) else {
                return self.fail(func, &format!("unknown Real value reference {vr}"));
            };
            let name = info.name;
            let refusal = if info.causality != Causality::Input {
                Some("is not a Real input: only inputs have derivatives to set".to_string())
            } else if !may_set(state, &info) {
                Some(format!("may not be set in state {state}: {}", set_rule(state)))
            } else if order < 1 {
                Some(format!("order {order}: orders start at 1 (order 0 is the value itself, set by fmi2SetReal)"))
            } else if order > 1 {
                Some(format!(
                    "order {order}: this FMU interpolates inputs to first order only (order 1: a ramp over the step)"
                ))
            } else if !v.is_finite() {
                Some(format!("derivative {v} is not a finite number"))
            } else {
                None
            };
            if let Some(why) = refusal {
                return self.fail(func, &format!("{name} (value reference {vr}) {why}"));
            }
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            if let Err(e) = self.model.set_input_derivative(vr, v) {
                let name = M::var_info(vr, VarType::Real).map_or("?", |i| i.name);
                return self.fail(func, &format!("{name} (value reference {vr}): {e}"));
            }
        }
        fmi2OK
    }

    /// `fmi2GetRealOutputDerivatives` of outputs up to `maxOutputDerivativeOrder`.
    pub fn get_real_output_derivatives(&mut self, vrs: &[u32], orders: &[i32], out: &mut [f64]) -> fmi2Status {
        let func = Func::GetRealOutputDerivatives;
        let max = M::CAPABILITIES.max_output_derivative_order;
        if max == 0 {
            return self.unsupported(func);
        }
        for ((&vr, &order), o) in vrs.iter().zip(orders).zip(out) {
            let Some(info) = M::var_info(vr, VarType::Real) else {
                return self.fail(func, &format!("unknown Real value reference {vr}"));
            };
            let name = info.name;
            if info.causality != Causality::Output {
                return self.fail(func, &format!("{name} (value reference {vr}) is not a Real output"));
            }
            if order < 1 || order as u32 > max {
                let text = format!(
                    "{name} (value reference {vr}): order {order} is not one of 1 … {max} (maxOutputDerivativeOrder;                      order 0 is the value itself, read by fmi2GetReal)"
                );
                return self.fail(func, &text);
            }
            match self.model.output_derivative(vr) {
                Ok(v) => *o = v,
                Err(e) => return self.fail(func, &format!("{name} (value reference {vr}): {e}")),
            }
        }
        fmi2OK
    }

    /// `fmi2Terminated`: the last step ended the run.
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, fmi2Status> {
        Snapshot::from_bytes(bytes, self.resources.clone()).map_err(|e| self.fail(Func::DeSerializeFMUstate, &e))
    }

    /// Checks the status `kind` asked of `func`: `fmi2OK` if `func` provides it,
    /// `fmi2Discard` for a status this FMU cannot give (standard §4.2.3), `fmi2Error` for a
    /// value that is no `fmi2StatusKind`.
    pub fn status_kind(&self, func: Func, kind: fmi2StatusKind, provided: Option<fmi2StatusKind>) -> fmi2Status {
        const NAMES: [&str; 4] = ["fmi2DoStepStatus", "fmi2PendingStatus", "fmi2LastSuccessfulTime", "fmi2Terminated"];
        let Some(name) = NAMES.get(kind as usize) else {
            return self.fail(func, &format!("{kind} is not an fmi2StatusKind"));
        };
        if provided == Some(kind) {
            return fmi2OK;
        }
        let why = if kind <= fmi2PendingStatus { " (fmi2DoStep never returns fmi2Pending)" } else { "" };
        self.report(fmi2Discard, func, &format!("{name} is not available from this function{why}"))
    }

    pub fn last_successful_time(&self) -> f64 {
        self.phase.last_successful_time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn categories_are_declared_once_each() {
        for c in
            [Category::StatusWarning, Category::StatusDiscard, Category::StatusError, Category::Calls, Category::Model]
        {
            assert_eq!(LOG_CATEGORIES.iter().filter(|(n, _)| *n == c.name()).count(), 1, "{c:?}");
        }
        assert_eq!(LOG_CATEGORIES.last().unwrap().0, "logAll");
        assert_eq!(Category::of(fmi2Warning), Category::StatusWarning);
        assert_eq!(Category::of(fmi2Discard), Category::StatusDiscard);
        assert_eq!(Category::of(fmi2Error), Category::StatusError);
        assert_eq!(Category::of(fmi2Fatal), Category::StatusError);
    }

    #[test]
    fn same_time_is_relative_above_one_and_absolute_below() {
        assert!(same_time(1000.0, 1000.0 + 5e-7));
        assert!(!same_time(1000.0, 1000.0 + 2e-6));
        assert!(same_time(0.0, 5e-10));
        assert!(!same_time(0.0, 2e-9));
    }
}
