//! The C entry points, generic over the model; [`export_fmi2!`](crate::export_fmi2)
//! generates the `#[no_mangle]` symbols for one concrete model from these.
//!
//! Each function here has the safety contract of the FMI 2.0 function it implements
//! (`get_real` is `fmi2GetReal`): `c` is NULL or a pointer from our `fmi2Instantiate`,
//! arrays have the given length, strings are NUL-terminated. Within that
//! contract nothing the importer passes can make them misbehave: NULL and misaligned
//! pointers are refused with `fmi2Error`, the state table is consulted first, and every
//! call runs under `catch_unwind`, so a panic becomes `fmi2Error` (instance state `Error`)
//! and never unwinds into C.
#![allow(clippy::missing_safety_doc)] // the safety contract is the FMI standard's, see above

use super::instance::{log_to, Category, Instance};
use super::snapshot::Snapshot;
use super::state::{allowed, Func};
use super::types::*;
use super::{uri, Experiment, Model};
use std::any::Any;
use std::borrow::Cow;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

const NULL_ARRAY: &str = "an array argument is NULL or misaligned";

/// `p` as a reference, or `None` if NULL or misaligned.
unsafe fn as_mut<'a, T>(p: *mut T) -> Option<&'a mut T> {
    if p.is_aligned() {
        p.as_mut()
    } else {
        None
    }
}

/// `n` elements at `p`; any pointer (even NULL) for `n == 0`, as C callers pass NULL then.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    match n {
        0 => Some(&[]),
        _ if valid_array(p, n) => Some(std::slice::from_raw_parts(p, n)),
        _ => None,
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    match n {
        0 => Some(&mut []),
        _ if valid_array(p, n) => Some(std::slice::from_raw_parts_mut(p, n)),
        _ => None,
    }
}

/// What `from_raw_parts` requires and can be checked: non-NULL, aligned, ≤ `isize::MAX` bytes.
fn valid_array<T>(p: *const T, n: usize) -> bool {
    !p.is_null() && p.is_aligned() && n.checked_mul(size_of::<T>()).is_some_and(|b| b <= isize::MAX as usize)
}

unsafe fn cstr<'a>(p: *const c_char) -> Option<&'a CStr> {
    (!p.is_null()).then(|| CStr::from_ptr(p))
}

fn panic_text(payload: &(dyn Any + Send)) -> &str {
    let text = payload.downcast_ref::<&str>().copied();
    text.or_else(|| payload.downcast_ref::<String>().map(String::as_str)).unwrap_or("(no message)")
}

/// The common frame of every function with an instance: NULL check, the state table, the
/// `logCalls` trace, and `catch_unwind` around the body.
unsafe fn call<M: Model>(
    c: fmi2Component,
    func: Func,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    let Some(inst) = as_mut(c.cast::<Instance<M>>()) else {
        return fmi2Error;
    };
    let state = inst.state();
    if !allowed(func, state) {
        return inst.fail(func, &format!("illegal call sequence: not allowed in state {state}"));
    }
    inst.trace(func);
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(status) => status,
        Err(payload) => inst.panicked(func, panic_text(payload.as_ref())),
    }
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `visible` is accepted and has no effect: the FMU never interacts with a user.
pub unsafe fn instantiate<M: Model>(
    name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let attempt =
        catch_unwind(AssertUnwindSafe(|| try_instantiate::<M>(name, fmu_type, guid, location, functions, logging_on)));
    match attempt {
        Ok(Some(inst)) => Box::into_raw(Box::new(inst)).cast(),
        Ok(None) => ptr::null_mut(),
        Err(payload) => {
            if let Some(callbacks) = as_mut(functions.cast_mut()) {
                let text = format!("fmi2Instantiate: internal error (panic): {}", panic_text(payload.as_ref()));
                log_to(callbacks, c"", fmi2Error, Category::StatusError, &text);
            }
            ptr::null_mut()
        }
    }
}

/// The checks of `fmi2Instantiate`; `None` (after logging why, if there is a logger) refuses.
unsafe fn try_instantiate<M: Model>(
    name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> Option<Instance<M>> {
    let callbacks = *as_mut(functions.cast_mut())?;
    let name = cstr(name).map(CStr::to_owned).unwrap_or_default();
    let log =
        |status, category, text: &str| log_to(&callbacks, &name, status, category, &format!("fmi2Instantiate: {text}"));
    let refuse = |text: &str| log(fmi2Error, Category::StatusError, text);
    if name.to_bytes().iter().all(u8::is_ascii_whitespace) {
        refuse("instanceName must be a non-empty string");
        return None;
    }
    if fmu_type != fmi2CoSimulation {
        refuse(&format!("fmuType {fmu_type} is not fmi2CoSimulation: this FMU is Co-Simulation only"));
        return None;
    }
    let location = cstr(location).map(CStr::to_string_lossy);
    let resources = uri::resource_dir(location.as_deref()).unwrap_or_else(|e| {
        log(fmi2Warning, Category::StatusWarning, &format!("fmuResourceLocation: {e}; continuing without resources"));
        None
    });
    let ours = match M::declared_guid(resources.as_deref()) {
        Ok(g) => g,
        Err(e) => {
            refuse(&e);
            return None;
        }
    };
    let guid = cstr(guid).map(CStr::to_string_lossy);
    if guid.as_deref() != Some(&*ours) {
        let given = guid.as_deref().unwrap_or("NULL");
        refuse(&format!("fmuGUID '{given}' is not this binary's '{ours}' (XML and binary differ)"));
        return None;
    }
    Some(Instance::new(name, callbacks, resources, logging_on != fmi2False))
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    let Some(inst) = as_mut(c.cast::<Instance<M>>()) else {
        return;
    };
    let state = inst.state();
    if !allowed(Func::FreeInstance, state) {
        inst.fail(Func::FreeInstance, &format!("illegal call sequence: not allowed in state {state}"));
        return;
    }
    inst.trace(Func::FreeInstance);
    let boxed = Box::from_raw(c.cast::<Instance<M>>());
    // A panic in the model's Drop leaves nothing to report to: the instance is gone.
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let func = Func::SetDebugLogging;
    call::<M>(c, func, |inst| {
        let Some(ptrs) = slice(categories, n) else {
            return inst.fail(func, NULL_ARRAY);
        };
        let names: Option<Vec<Cow<str>>> = ptrs.iter().map(|&p| cstr(p).map(CStr::to_string_lossy)).collect();
        let Some(names) = names else {
            return inst.fail(func, "a category name is NULL");
        };
        let names: Vec<&str> = names.iter().map(|n| n.as_ref()).collect();
        inst.set_debug_logging(on != fmi2False, &names)
    })
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    let experiment = Experiment {
        start,
        stop: (stop_defined != fmi2False).then_some(stop),
        tolerance: (tolerance_defined != fmi2False).then_some(tolerance),
    };
    call::<M>(c, Func::SetupExperiment, |inst| inst.setup_experiment(experiment))
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, Func::EnterInitializationMode, Instance::enter_initialization)
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, Func::ExitInitializationMode, Instance::exit_initialization)
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, Func::Terminate, Instance::terminate)
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, Func::Reset, Instance::reset)
}

/// The frame of the four `fmi2GetXXX`: arrays to slices, then `get`.
unsafe fn get<M: Model, T>(
    c: fmi2Component,
    func: Func,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    read: fn(&mut Instance<M>, &[u32], &mut [T]) -> fmi2Status,
) -> fmi2Status {
    call::<M>(c, func, |inst| match (slice(vr, nvr), slice_mut(value, nvr)) {
        (Some(vrs), Some(out)) => read(inst, vrs, out),
        _ => inst.fail(func, NULL_ARRAY),
    })
}

/// The frame of `fmi2SetReal`, `fmi2SetInteger`, `fmi2SetBoolean`.
unsafe fn set<M: Model, T>(
    c: fmi2Component,
    func: Func,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    write: fn(&mut Instance<M>, &[u32], &[T]) -> fmi2Status,
) -> fmi2Status {
    call::<M>(c, func, |inst| match (slice(vr, nvr), slice(value, nvr)) {
        (Some(vrs), Some(values)) => write(inst, vrs, values),
        _ => inst.fail(func, NULL_ARRAY),
    })
}

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    get(c, Func::GetReal, vr, nvr, value, Instance::<M>::get_real)
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    get(c, Func::GetInteger, vr, nvr, value, Instance::<M>::get_integer)
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    get(c, Func::GetBoolean, vr, nvr, value, Instance::<M>::get_boolean)
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    get(c, Func::GetString, vr, nvr, value, Instance::<M>::get_string)
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    set(c, Func::SetReal, vr, nvr, value, Instance::<M>::set_real)
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    set(c, Func::SetInteger, vr, nvr, value, Instance::<M>::set_integer)
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    set(c, Func::SetBoolean, vr, nvr, value, Instance::<M>::set_boolean)
}

/// The strings are copied before returning, as the standard requires.
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let func = Func::SetString;
    call::<M>(c, func, |inst| {
        let (Some(vrs), Some(ptrs)) = (slice(vr, nvr), slice(value, nvr)) else {
            return inst.fail(func, NULL_ARRAY);
        };
        let values: Option<Vec<&str>> = ptrs.iter().map(|&p| cstr(p)?.to_str().ok()).collect();
        match values {
            Some(values) => inst.set_string(vrs, &values),
            None => inst.fail(func, "a value is NULL or not UTF-8"),
        }
    })
}

unsafe fn snapshot<'a, M>(state: fmi2FMUstate) -> Option<&'a mut Snapshot<M>> {
    as_mut(state.cast::<Snapshot<M>>())
}

/// A non-NULL `*state` is a state from an earlier call and is overwritten in place.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let func = Func::GetFMUstate;
    call::<M>(c, func, |inst| {
        let Some(slot) = as_mut(state) else {
            return inst.fail(func, "FMUstate is NULL");
        };
        let copy = inst.snapshot();
        match snapshot::<M>(*slot) {
            Some(old) => *old = copy,
            None => *slot = Box::into_raw(Box::new(copy)).cast(),
        }
        fmi2OK
    })
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let func = Func::SetFMUstate;
    call::<M>(c, func, |inst| match snapshot::<M>(state) {
        Some(s) => inst.restore(s),
        None => inst.fail(func, "FMUstate is NULL"),
    })
}

/// NULL (or a NULL `*state`) is ignored, as the standard says.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    call::<M>(c, Func::FreeFMUstate, |_| {
        if let Some(slot) = as_mut(state).filter(|s| !s.is_null()) {
            drop(Box::from_raw(slot.cast::<Snapshot<M>>()));
            *slot = ptr::null_mut();
        }
        fmi2OK
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let func = Func::SerializedFMUstateSize;
    call::<M>(c, func, |inst| match (snapshot::<M>(state), as_mut(size)) {
        (Some(s), Some(size)) => {
            *size = s.to_bytes().len();
            fmi2OK
        }
        _ => inst.fail(func, "FMUstate or size is NULL"),
    })
}

/// `size` must be exactly what `fmi2SerializedFMUstateSize` returned.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let func = Func::SerializeFMUstate;
    call::<M>(c, func, |inst| {
        let Some(s) = snapshot::<M>(state) else {
            return inst.fail(func, "FMUstate is NULL");
        };
        let bytes = s.to_bytes();
        if size != bytes.len() {
            let text = format!("size {size} is not the {} bytes fmi2SerializedFMUstateSize gives", bytes.len());
            return inst.fail(func, &text);
        }
        let Some(out) = slice_mut(out.cast::<u8>(), size) else {
            return inst.fail(func, NULL_ARRAY);
        };
        out.copy_from_slice(&bytes);
        fmi2OK
    })
}

/// Always allocates a new FMU state (the standard defines no reuse of `*state` here).
pub unsafe fn de_serialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let func = Func::DeSerializeFMUstate;
    call::<M>(c, func, |inst| {
        let (Some(bytes), Some(slot)) = (slice(bytes.cast::<u8>(), size), as_mut(state)) else {
            return inst.fail(func, "serializedState or FMUstate is NULL");
        };
        match inst.deserialize(bytes) {
            Ok(s) => {
                *slot = Box::into_raw(Box::new(s)).cast();
                fmi2OK
            }
            Err(status) => status,
        }
    })
}

/// `dv_unknown = J·dv_known` of outputs with respect to inputs at the current instant (refused
/// when the model does not provide it, [`Capabilities`](super::Capabilities)).
pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    unknown: *const fmi2ValueReference,
    n_unknown: usize,
    known: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let func = Func::GetDirectionalDerivative;
    call::<M>(c, func, |inst| {
        let (Some(unknowns), Some(knowns), Some(seed), Some(out)) = (
            slice(unknown, n_unknown),
            slice(known, n_known),
            slice(dv_known, n_known),
            slice_mut(dv_unknown, n_unknown),
        ) else {
            return inst.fail(func, NULL_ARRAY);
        };
        inst.directional_derivative(unknowns, knowns, seed, out)
    })
}

/// The derivatives of inputs at the current communication point (refused when the model does
/// not interpolate inputs, [`Capabilities`](super::Capabilities)).
pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let func = Func::SetRealInputDerivatives;
    call::<M>(c, func, |inst| match (slice(vr, nvr), slice(order, nvr), slice(value, nvr)) {
        (Some(vrs), Some(orders), Some(values)) => inst.set_real_input_derivatives(vrs, orders, values),
        _ => inst.fail(func, NULL_ARRAY),
    })
}

/// The derivatives of outputs at the current time (refused when the model provides none,
/// [`Capabilities`](super::Capabilities)).
pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let func = Func::GetRealOutputDerivatives;
    call::<M>(c, func, |inst| match (slice(vr, nvr), slice(order, nvr), slice_mut(value, nvr)) {
        (Some(vrs), Some(orders), Some(out)) => inst.get_real_output_derivatives(vrs, orders, out),
        _ => inst.fail(func, NULL_ARRAY),
    })
}

/// `noSetFMUStatePriorToCurrentPoint` is not needed: nothing is buffered per step.
pub unsafe fn do_step<M: Model>(c: fmi2Component, t: fmi2Real, h: fmi2Real, _no_set_prior: fmi2Boolean) -> fmi2Status {
    call::<M>(c, Func::DoStep, |inst| inst.do_step(t, h))
}

/// The table allows this only in stepInProgress, which is never entered, so the state
/// check refuses every call; the body states the reason should the table ever change.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    let func = Func::CancelStep;
    call::<M>(c, func, |inst| inst.unsupported(func))
}

/// The one status kind a status function provides, and how to read it.
type Provides<M, T> = Option<(fmi2StatusKind, fn(&Instance<M>) -> T)>;

/// The frame of the five status functions.
unsafe fn status<M: Model, T>(
    c: fmi2Component,
    func: Func,
    kind: fmi2StatusKind,
    value: *mut T,
    provides: Provides<M, T>,
) -> fmi2Status {
    call::<M>(c, func, |inst| {
        let Some(value) = as_mut(value) else {
            return inst.fail(func, "value is NULL");
        };
        let status = inst.status_kind(func, kind, provides.map(|(k, _)| k));
        if let Some((_, read)) = provides.filter(|_| status == fmi2OK) {
            *value = read(inst);
        }
        status
    })
}

pub unsafe fn get_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    status::<M, _>(c, Func::GetStatus, kind, value, None)
}

pub unsafe fn get_real_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    status::<M, _>(c, Func::GetRealStatus, kind, value, Some((fmi2LastSuccessfulTime, Instance::last_successful_time)))
}

pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    status::<M, _>(c, Func::GetIntegerStatus, kind, value, None)
}

/// `fmi2Terminated`: true after a step the model cannot go on from ([`StepError::Terminate`](super::StepError)).
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let terminated = |inst: &Instance<M>| if inst.terminated() { fmi2True } else { fmi2False };
    status::<M, _>(c, Func::GetBooleanStatus, kind, value, Some((fmi2Terminated, terminated)))
}

pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    status::<M, _>(c, Func::GetStringStatus, kind, value, None)
}

#[cfg(test)]
#[path = "export_tests.rs"]
mod tests;

/// One `#[no_mangle]` symbol per line `C name => generic function (argument: type, …) -> return;`
/// of [`export_fmi2!`](crate::export_fmi2), forwarding its arguments to `e::function::<M>`
/// (`e` and `M` are those in scope where [`export_fmi2!`](crate::export_fmi2) expands).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_forward {
    ($( $c_name:ident => $f:ident($( $arg:ident: $ty:ty ),*) $( -> $ret:ty )?; )+) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $c_name($( $arg: $ty ),*) $( -> $ret )? {
                e::$f::<M>($( $arg ),*)
            }
        )+
    };
}

/// Generate the `#[no_mangle]` FMI 2.0 Co-Simulation symbols for one model type.
///
/// Invoke once, at the crate root: `export_fmi2!(crate::fmi::dlst::DlstFmu);`. The functions live
/// in a hidden module `__fmi2_exports`, re-exported where the macro is invoked, so they are
/// `crate::fmi2DoStep` etc. Each symbol forwards its arguments to the generic function of
/// [`crate::fmi::export`] named in the list below, whose docs state the safety contract (the
/// standard's).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[doc(hidden)]
        type __Fmi2Model = $model;

        #[doc(hidden)]
        pub mod __fmi2_exports {
            #![allow(clippy::missing_safety_doc)] // the contract is the FMI standard's
            use super::__Fmi2Model as M;
            use $crate::fmi::export as e;
            use $crate::fmi::types::*;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const fmi2Char {
                e::get_types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const fmi2Char {
                e::get_version()
            }

            $crate::__fmi2_forward! {
                fmi2SetDebugLogging => set_debug_logging(c: fmi2Component, on: fmi2Boolean, n: usize, categories: *const fmi2String) -> fmi2Status;
                fmi2Instantiate => instantiate(name: fmi2String, kind: fmi2Type, guid: fmi2String, resources: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging_on: fmi2Boolean) -> fmi2Component;
                fmi2FreeInstance => free_instance(c: fmi2Component);
                fmi2SetupExperiment => setup_experiment(c: fmi2Component, tolerance_defined: fmi2Boolean, tolerance: fmi2Real, start: fmi2Real, stop_defined: fmi2Boolean, stop: fmi2Real) -> fmi2Status;
                fmi2EnterInitializationMode => enter_initialization_mode(c: fmi2Component) -> fmi2Status;
                fmi2ExitInitializationMode => exit_initialization_mode(c: fmi2Component) -> fmi2Status;
                fmi2Terminate => terminate(c: fmi2Component) -> fmi2Status;
                fmi2Reset => reset(c: fmi2Component) -> fmi2Status;
                fmi2GetReal => get_real(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status;
                fmi2GetInteger => get_integer(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status;
                fmi2GetBoolean => get_boolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status;
                fmi2GetString => get_string(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status;
                fmi2SetReal => set_real(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status;
                fmi2SetInteger => set_integer(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status;
                fmi2SetBoolean => set_boolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status;
                fmi2SetString => set_string(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status;
                fmi2GetFMUstate => get_fmu_state(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status;
                fmi2SetFMUstate => set_fmu_state(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status;
                fmi2FreeFMUstate => free_fmu_state(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status;
                fmi2SerializedFMUstateSize => serialized_fmu_state_size(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status;
                fmi2SerializeFMUstate => serialize_fmu_state(c: fmi2Component, s: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize) -> fmi2Status;
                fmi2DeSerializeFMUstate => de_serialize_fmu_state(c: fmi2Component, bytes: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) -> fmi2Status;
                fmi2GetDirectionalDerivative => get_directional_derivative(c: fmi2Component, unknown: *const fmi2ValueReference, n_unknown: usize, known: *const fmi2ValueReference, n_known: usize, dv_known: *const fmi2Real, dv_unknown: *mut fmi2Real) -> fmi2Status;
                fmi2SetRealInputDerivatives => set_real_input_derivatives(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *const fmi2Real) -> fmi2Status;
                fmi2GetRealOutputDerivatives => get_real_output_derivatives(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *mut fmi2Real) -> fmi2Status;
                fmi2DoStep => do_step(c: fmi2Component, t: fmi2Real, h: fmi2Real, no_set_prior: fmi2Boolean) -> fmi2Status;
                fmi2CancelStep => cancel_step(c: fmi2Component) -> fmi2Status;
                fmi2GetStatus => get_status(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status;
                fmi2GetRealStatus => get_real_status(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status;
                fmi2GetIntegerStatus => get_integer_status(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status;
                fmi2GetBooleanStatus => get_boolean_status(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status;
                fmi2GetStringStatus => get_string_status(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status;
            }
        }
        pub use __fmi2_exports::*;
    };
}
