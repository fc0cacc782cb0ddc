//! The DLST FMU through its C API (the `extern "C"` functions of the rlib, called directly) and
//! long records for it, shared by `benches/dlst.rs` and `tests/memory.rs`.

use dlst::fmi::types::*;
use dlst::records::Record;
use std::ffi::{c_void, CString};
use std::hint::black_box;
use std::path::PathBuf;

/// Communication step of the FMU runs (s).
pub const H: f64 = 1e-3;

/// The no-op logger. Stable Rust cannot define a variadic function: this one has the fixed
/// arguments only and is transmuted to the variadic `fmi2CallbackLogger` (ABI-compatible on
/// x86-64 System V and AArch64 Linux; see `src/fmi/export_tests.rs`).
unsafe extern "C" fn noop_logger(
    _env: fmi2ComponentEnvironment,
    _name: fmi2String,
    _status: fmi2Status,
    _category: fmi2String,
    _message: fmi2String,
) {
}

type FixedLogger = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);

pub fn callbacks() -> fmi2CallbackFunctions {
    // SAFETY: see `noop_logger`.
    let logger = unsafe { std::mem::transmute::<FixedLogger, unsafe extern "C" fn(_, _, _, _, _, ...)>(noop_logger) };
    fmi2CallbackFunctions {
        logger: Some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut::<c_void>(),
    }
}

/// Value reference of FMU variable `name` (positions in the variable table, 1-based).
pub fn vr(name: &str) -> fmi2ValueReference {
    let i = dlst::fmi::variables::variables().iter().position(|v| v.name == name);
    i.unwrap_or_else(|| panic!("no FMU variable {name}")) as fmi2ValueReference + 1
}

/// The outputs a master reads after each step.
pub const READ: [&str; 4] = ["table.a", "table.u", "lower.a", "relative.u"];

/// An initialised FMU instance (freed on drop).
pub struct Fmu {
    c: fmi2Component,
    t: f64,
    out_vrs: [fmi2ValueReference; READ.len()],
}

impl Fmu {
    /// Instantiate → `signal.file` (empty: built-in record) → setup → initialisation → ready.
    pub fn new(file: &str) -> Fmu {
        Self::with(file, &[])
    }

    /// [`Fmu::new`] with Integer (and Enumeration) parameters set before the setup.
    pub fn with(file: &str, integers: &[(&str, fmi2Integer)]) -> Fmu {
        let cb = callbacks();
        let guid = CString::new(dlst::fmi::variables::guid()).unwrap();
        unsafe {
            let c =
                dlst::fmi2Instantiate(c"bench".as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
            assert!(!c.is_null(), "fmi2Instantiate failed");
            let file = CString::new(file).unwrap();
            let file_vr = vr("signal.file");
            assert_eq!(dlst::fmi2SetString(c, &file_vr, 1, &file.as_ptr()), fmi2OK);
            for &(name, value) in integers {
                assert_eq!(dlst::fmi2SetInteger(c, &vr(name), 1, &value), fmi2OK, "{name} = {value}");
            }
            assert_eq!(dlst::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(dlst::fmi2EnterInitializationMode(c), fmi2OK);
            assert_eq!(dlst::fmi2ExitInitializationMode(c), fmi2OK);
            Fmu { c, t: 0.0, out_vrs: READ.map(vr) }
        }
    }

    #[inline(always)]
    pub fn step(&mut self) {
        let status = unsafe { dlst::fmi2DoStep(self.c, self.t, H, fmi2True) };
        debug_assert_eq!(status, fmi2OK);
        black_box(status);
        self.t += H;
    }

    #[inline(always)]
    pub fn read(&self) -> [f64; READ.len()] {
        let mut y = [0.0; READ.len()];
        let status = unsafe { dlst::fmi2GetReal(self.c, self.out_vrs.as_ptr(), READ.len(), y.as_mut_ptr()) };
        debug_assert_eq!(status, fmi2OK);
        y
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe {
            dlst::fmi2Terminate(self.c);
            dlst::fmi2FreeInstance(self.c);
        }
    }
}

/// `record` repeated (and cut) to `n` samples.
pub fn tiled(record: &Record, n: usize) -> Record {
    let accel = record.accel.iter().copied().cycle().take(n).collect();
    Record { dt: record.dt, accel, name: format!("{} tiled to {n} samples", record.name) }
}

/// Writes `record` as a PEER .AT2 file (values in g) to the temporary directory.
pub fn write_at2(record: &Record, name: &str) -> PathBuf {
    use std::io::Write;
    let path = std::env::temp_dir().join(name);
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    writeln!(f, "TILED RECORD IN PEER AT2 LAYOUT\n{}\nACCELERATION TIME SERIES IN UNITS OF G", record.name).unwrap();
    writeln!(f, "NPTS= {:>7}, DT= {:.4} SEC", record.accel.len(), record.dt).unwrap();
    for chunk in record.accel.chunks(5) {
        for a in chunk {
            write!(f, " {:15.7E}", a / dlst::records::G).unwrap();
        }
        writeln!(f).unwrap();
    }
    drop(f);
    path
}
