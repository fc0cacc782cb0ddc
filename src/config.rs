//! The parameter set of one run ([`Config`]: every FMU parameter, the CLI's `--set`) and what is
//! derived from it before the first step ([`Prepared`]: the control design, the record and its
//! split, the simulation, its stability). The FMU and the CLI both read a record and prepare a
//! run through here, so they refuse the same values with the same messages.
//!
//! ```
//! use dlst::config::{prepare, Config};
//!
//! let mut c = Config::default(); // the built-in synthetic record, DLST, strategy 1
//! c.signal.compression = 2.5;
//! c.validate().unwrap();
//! let p = prepare(&c, None).unwrap();
//! assert!(p.max_real_part < 0.0, "the default table is stable");
//! assert!(p.duration > 0.0 && p.sample_step > 0.0);
//! ```

use crate::design::{design, Design};
use crate::params::Params;
use crate::records::{read_record_in, Fingerprint, Record, Units, MAX_DT, MIN_DT};
use crate::signal::{Parts, SignalParams};
use crate::sim::{Excitation, Simulation};
use std::path::{Path, PathBuf};
use std::sync::Arc;

crate::choice! {
    /// Where the reference comes from (docs/MODEL.md §4).
    pub enum Source: "SignalSource", "Where the reference comes from" {
        /// A whole record (`signal.file` or the built-in one), split by FFT beforehand.
        Record = 1, "record", "whole record from signal.file (or built-in), FFT split";
        /// Streamed step by step through the input `a_in`, split causally.
        Input = 2, "input", "streamed through the input a_in, causal split";
    }
}

/// Which record a run plays (record source).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordSpec {
    /// `signal.file`: path of a record; "" = the built-in synthetic record.
    pub file: String,
    /// `signal.dt`: sample step (s) of a one-column file; 0 = from the file.
    pub dt: f64,
    /// `signal.seed`: realisation of the built-in record (0 = the default record).
    pub seed: i32,
    /// `signal.units`: unit of a column file's accelerations (an AT2 file is in g).
    pub units: Units,
}

impl Default for RecordSpec {
    fn default() -> Self {
        RecordSpec { file: String::new(), dt: 0.0, seed: 0, units: Units::Si }
    }
}

impl RecordSpec {
    /// Reads the record: the built-in one, or `file` resolved by [`resolve`] against `search`.
    pub fn read(&self, search: Option<&Path>) -> Result<Record, String> {
        if self.file.is_empty() {
            return Ok(self.builtin());
        }
        let dt = (self.dt > 0.0).then_some(self.dt);
        let path = resolve(&self.file, search);
        if !path.exists() && Path::new(&self.file).is_relative() {
            return Err(not_found(&self.file, search));
        }
        read_record_in(&path, dt, self.units).map_err(|e| format!("signal.file: {e}"))
    }
}

impl RecordSpec {
    /// The built-in synthetic record of this seed.
    pub fn builtin(&self) -> Record {
        crate::synthetic::realisation(self.seed)
    }
}

/// Everything a run's parameters set: the FMU's parameters, the CLI's `--set`.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    pub params: Params,
    pub signal: SignalParams,
    /// `signal.source`.
    pub source: Source,
    pub record: RecordSpec,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            params: Params::default(),
            signal: SignalParams::default(),
            source: Source::Record,
            record: RecordSpec::default(),
        }
    }
}

impl Config {
    /// The checks that do not need the record: physical parameters and signal ranges. The
    /// messages give SI numbers; [`crate::settings::validate`] gives them in engineering units.
    pub fn validate(&self) -> Result<(), String> {
        self.check(&|_| "")
    }

    /// [`Config::validate`], a refused parameter's values in the unit `unit_of(its name)`.
    pub fn check(&self, unit_of: &dyn Fn(&str) -> &'static str) -> Result<(), String> {
        self.params.validate().map_err(|e| e.message(unit_of(&e.name)))?;
        self.signal.validate().map_err(|e| e.to_string())?;
        let dt = self.record.dt;
        if dt != 0.0 && !(MIN_DT..=MAX_DT).contains(&dt) {
            return Err(format!(
                "signal.dt = {dt:?} s is outside the accepted range, {MIN_DT:?} s to {MAX_DT:?} s (0 = from the file)"
            ));
        }
        Ok(())
    }

    /// Duration (s, table time) of the built-in record under this compression: the FMU's
    /// default experiment stops there.
    pub fn builtin_duration(&self) -> f64 {
        crate::synthetic::default_record().duration() / self.signal.compression
    }
}

/// Resolves `signal.file`: absolute paths as they are; relative ones in `search` (the FMU's
/// resources) first, then from the working directory.
pub fn resolve(file: &str, search: Option<&Path>) -> PathBuf {
    let path = Path::new(file);
    if path.is_absolute() {
        return path.to_path_buf();
    }
    match search.map(|r| r.join(path)) {
        Some(p) if p.exists() => p,
        _ => path.to_path_buf(),
    }
}

/// Where a relative `signal.file` was looked for, for the message when it is in neither place.
fn not_found(file: &str, search: Option<&Path>) -> String {
    let cwd = std::env::current_dir().map_or_else(|_| Path::new(file).to_path_buf(), |d| d.join(file));
    let places = match search {
        Some(r) => {
            format!("{} (the FMU's resources/) nor {} (the working directory)", r.join(file).display(), cwd.display())
        }
        None => format!("{} (the working directory)", cwd.display()),
    };
    format!(
        "signal.file = \"{file}\" was not found: a relative path is looked for in {places}; give an absolute path \
         or put the file there"
    )
}

/// What a run derives from its parameters before the first step.
#[derive(Clone, Debug)]
pub struct Prepared {
    pub params: Params,
    pub design: Design,
    /// Reference duration in table time (0 when streaming).
    pub duration: f64,
    /// Reference sample step in table time (0 when streaming).
    pub sample_step: f64,
    /// The record's own peak acceleration, m/s², before scaling (0 when streaming).
    pub record_pga: f64,
    /// The record's own duration, s, before compression (0 when streaming).
    pub record_duration: f64,
    /// Largest real part of the coupled closed-loop eigenvalues (1/s).
    pub max_real_part: f64,
    pub sim: Simulation,
    /// The record played, as read (before scaling and split); `None` when streaming.
    pub record: Option<Fingerprint>,
}

/// Validates `c`, designs the controllers, reads and splits the record (relative paths looked up
/// in `search` first) and sets up the simulation at rest.
pub fn prepare(c: &Config, search: Option<&Path>) -> Result<Prepared, String> {
    c.validate()?;
    let design = design(&c.params).map_err(|e| e.to_string())?;
    let (excitation, duration, sample_step, record_pga, record_duration, record) = match c.source {
        Source::Input => (Excitation::Stream { f_split: c.signal.f_split }, 0.0, 0.0, 0.0, 0.0, None),
        Source::Record => {
            let record = c.record.read(search)?;
            let (record_pga, record_duration, fingerprint) = (record.pga(), record.duration(), record.fingerprint());
            // The record is split in its own buffer and only the parts are kept (docs/MODEL.md §4).
            let parts = Parts::from_record(record, &c.signal).map_err(|e| e.to_string())?;
            let (duration, dt) = (parts.duration(), parts.dt());
            (Excitation::Parts(Arc::new(parts)), duration, dt, record_pga, record_duration, Some(fingerprint))
        }
    };
    let sim = Simulation::new(&c.params, &design, excitation);
    let max_real_part =
        sim.eigenvalues().map_err(|e| e.to_string())?.iter().fold(f64::NEG_INFINITY, |m, e| m.max(e.re));
    Ok(Prepared {
        params: c.params.clone(),
        design,
        duration,
        sample_step,
        record_pga,
        record_duration,
        max_real_part,
        sim,
        record,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `signal.dt` is refused when it is set, not first when the record is read: 0 (from the
    /// file) and the accepted range pass, a meaningless step names the range.
    #[test]
    fn signal_dt_outside_the_accepted_range_is_refused_at_set() {
        let with_dt = |dt| Config { record: RecordSpec { dt, ..RecordSpec::default() }, ..Config::default() };
        for dt in [0.0, MIN_DT, 0.005, MAX_DT] {
            with_dt(dt).validate().unwrap();
        }
        for dt in [1e-300, 1e300, -0.01, f64::NAN] {
            let e = with_dt(dt).validate().unwrap_err();
            assert!(e.contains("signal.dt") && e.contains("accepted range"), "{e}");
        }
    }
}
