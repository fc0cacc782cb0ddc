//! FMU-state deserialisation on arbitrary bytes, through the exported C functions of the FMU on
//! a real instance, as an importer calls them. Input layout: a step size `h` (8 bytes, f64
//! little-endian), then the bytes handed to `fmi2DeSerializeFMUstate`: as they are, and again
//! with their last 16 bytes replaced by the checksum of the rest (`snapshot::reseal`), so that
//! the fuzzer reaches the fields behind the checksum, which it could not forge by mutation.
//!
//! Every call must return a status no worse than `fmi2Error`. A panic aborts, even one the
//! wrapper would catch and turn into `fmi2Error`: libFuzzer's panic hook runs first, and a
//! panic is a bug either way. A state that decodes must serialise to bytes that decode again
//! and then serialise identically; it is then set (`fmi2SetFMUstate`, which must succeed), one
//! `fmi2DoStep` of `h` from its time is tried and every Real variable is read.
//!
//! Shared by the fuzz target `fmu_state` and the corpus replay test (tests/fuzz_corpus.rs).

use dlst::fmi::dlst::DlstFmu;
use dlst::fmi::snapshot::reseal;
use dlst::fmi::types::*;
use dlst::fmi::variables::{by_name, guid, variables};
use dlst::fmi::{Model, VarType};
use dlst::{
    fmi2DeSerializeFMUstate, fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2FreeFMUstate,
    fmi2FreeInstance, fmi2GetFMUstate, fmi2GetReal, fmi2Instantiate, fmi2SerializeFMUstate, fmi2SerializedFMUstateSize,
    fmi2SetFMUstate, fmi2SetInteger, fmi2SetReal, fmi2SetupExperiment,
};
use std::ffi::CString;
use std::path::Path;
use std::ptr;

/// One instance, freed on drop.
pub struct Fmu(fmi2Component);

impl Fmu {
    pub fn new() -> Fmu {
        // No logger: messages are not needed, and stable Rust cannot define a variadic one.
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: ptr::null_mut(),
        };
        let guid = CString::new(guid()).expect("GUID without NUL");
        let c = unsafe {
            fmi2Instantiate(
                c"fuzz".as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                &callbacks,
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed");
        Fmu(c)
    }

    /// `fmi2DeSerializeFMUstate`: the new state, or `None` if refused.
    pub fn deserialize(&self, bytes: &[u8]) -> Option<fmi2FMUstate> {
        let mut state = ptr::null_mut();
        let s = unsafe { fmi2DeSerializeFMUstate(self.0, bytes.as_ptr().cast(), bytes.len(), &mut state) };
        assert!(s == fmi2OK || s == fmi2Error, "fmi2DeSerializeFMUstate returned {s}");
        assert_eq!(s == fmi2OK, !state.is_null(), "status {s} and state {state:?} disagree");
        (s == fmi2OK).then_some(state)
    }

    /// `fmi2SerializedFMUstateSize` and `fmi2SerializeFMUstate`, both of which must succeed.
    fn serialize(&self, state: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0;
        assert_eq!(unsafe { fmi2SerializedFMUstateSize(self.0, state, &mut size) }, fmi2OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(unsafe { fmi2SerializeFMUstate(self.0, state, bytes.as_mut_ptr().cast(), size) }, fmi2OK);
        bytes
    }

    pub fn free_state(&self, mut state: fmi2FMUstate) {
        assert_eq!(unsafe { fmi2FreeFMUstate(self.0, &mut state) }, fmi2OK);
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.0) }
    }
}

/// The `time` field (next communication point) of a state that decoded; the layout is in the
/// docs of `dlst::fmi::snapshot`: magic 8, version 4, GUID length 4 + GUID, state 1, time 8.
fn time_of(state: &[u8]) -> f64 {
    let guid_len = u32::from_le_bytes(state[12..16].try_into().unwrap()) as usize;
    let at = 16 + guid_len + 1;
    f64::from_le_bytes(state[at..at + 8].try_into().unwrap())
}

fn status_ok(s: fmi2Status, func: &str) {
    assert!(s <= fmi2Error, "{func} returned {s}");
}

/// Panics if an FMU-state call on `data` breaks a promise.
pub fn check(data: &[u8]) {
    let Some((h, bytes)) = data.split_first_chunk::<8>() else {
        return;
    };
    let h = f64::from_le_bytes(*h);
    let fmu = Fmu::new();
    restore_and_step(&fmu, bytes, h);
    let mut sealed = bytes.to_vec();
    reseal(&mut sealed);
    if sealed != bytes {
        restore_and_step(&fmu, &sealed, h);
    }
}

/// Deserialises `bytes` on `fmu`; if that succeeds, round-trips the state, sets it, steps `h`
/// from its time and reads every Real variable.
fn restore_and_step(fmu: &Fmu, bytes: &[u8], h: f64) {
    let Some(state) = fmu.deserialize(bytes) else {
        return;
    };

    let written = fmu.serialize(state);
    let again = fmu.deserialize(&written).expect("a state the FMU wrote does not decode");
    assert!(fmu.serialize(again) == written, "a decoded state serialises differently");
    fmu.free_state(again);

    assert_eq!(unsafe { fmi2SetFMUstate(fmu.0, state) }, fmi2OK);
    fmu.free_state(state);
    status_ok(unsafe { fmi2DoStep(fmu.0, time_of(bytes), h, fmi2False) }, "fmi2DoStep");
    let reals: Vec<u32> =
        (1..=variables().len() as u32).filter(|&vr| DlstFmu::var_info(vr, VarType::Real).is_some()).collect();
    let mut values = vec![0.0; reals.len()];
    status_ok(unsafe { fmi2GetReal(fmu.0, reals.as_ptr(), reals.len(), values.as_mut_ptr()) }, "fmi2GetReal");
}

/// Writes the seeds: `h` then the state, from a fresh instance, a DLST run, a streamed EHST
/// run with an external force and a nonlinear DLST run (`hydraulics = 2`) with one. `params` are set after instantiation, `inputs` during
/// initialisation (FMI 2.0 allows inputs no earlier), then `steps` steps of `h` are made.
pub fn write_seeds(dir: &Path) {
    let vr = |name: &str| by_name(name).unwrap_or_else(|| panic!("no variable {name}")).0;
    let run = |params: &[(&str, i32)], inputs: &[(&str, f64)], steps: usize, h: f64| unsafe {
        let fmu = Fmu::new();
        let c = fmu.0;
        for &(name, v) in params {
            assert_eq!(fmi2SetInteger(c, &vr(name), 1, &v), fmi2OK, "{name}");
        }
        if steps > 0 {
            assert_eq!(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
            for &(name, v) in inputs {
                assert_eq!(fmi2SetReal(c, &vr(name), 1, &v), fmi2OK, "{name}");
            }
            assert!(fmi2ExitInitializationMode(c) <= fmi2Warning);
            for k in 0..steps {
                assert!(fmi2DoStep(c, k as f64 * h, h, fmi2False) <= fmi2Warning);
            }
        }
        let mut state = ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), fmi2OK);
        let mut seed = h.to_le_bytes().to_vec();
        seed.extend(fmu.serialize(state));
        fmu.free_state(state);
        seed
    };
    let stream = [("layout", 1), ("signal.source", 2)];
    let stream_inputs = [("F_ext", 1.0e3), ("a_in", 0.5)];
    std::fs::create_dir_all(dir).expect("seed directory");
    for (name, seed) in [
        ("fresh", run(&[], &[], 0, 0.01)),
        ("dlst-running", run(&[], &[], 5, 0.01)),
        ("ehst-stream", run(&stream, &stream_inputs, 3, 1e-3)),
        // The nonlinear engine's state (chamber pressures, the last grid point and its time),
        // saved between internal grid points.
        ("dlst-nonlinear-running", run(&[("hydraulics", 2)], &stream_inputs[..1], 7, 0.0137)),
    ] {
        std::fs::write(dir.join(name), seed).expect("seed file");
    }
}
