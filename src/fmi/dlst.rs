//! The DLST model behind the FMI wrapper: FMU variables → [`Config`]; at the end of
//! initialisation the run is prepared ([`crate::config::prepare`]); each `fmi2DoStep` advances
//! the simulation with the inputs held (or ramped) over the step and runs the [`Monitor`]'s checks.
//!
//! Inputs are **held** (zero-order hold) over a communication step, from the values set before
//! `fmi2DoStep`, unless the master gives their derivatives (`fmi2SetRealInputDerivatives`): then
//! each is a [`Ramp`] from the communication point it was set at. The record reference is
//! interpolated linearly between its samples (docs/MODEL.md §4) independently of the
//! communication step.
//!
//! An input's derivative holds until it is set again, or until the input's value is set at a
//! later communication point without a new derivative: a master that sets only values gets the
//! zero-order hold, whichever order it calls the two setters in at one communication point. Value
//! and derivative are part of the FMU state (saved, restored and serialised with it);
//! `fmi2Reset` clears them.

use super::bytes::Reader;
use super::variables::{by_vr, choice_param, guid, guid_of, mirror_name, variables, Access, InputSlot};
use super::{Capabilities, Experiment, Message, Model, StepError, VarInfo, VarType};
use crate::capacity::{Monitor, Peaks};
use crate::case::UNSTABLE_REMEDIES;
use crate::config::{prepare, Config, Prepared};
use crate::eng::eng;
use crate::files::read_short_text;
use crate::plant::{Rate, NX, OUTPUTS};
use crate::records::{Fingerprint, G};
use crate::settings::{apply, Setting};
use crate::sim::Ramp;
use model_description::default_initial;
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Name of the file in `resources/` that names a record baked into the FMU by the packager;
/// when present, its content is the default of `signal.file`.
pub const BAKED_MOTION_FILE: &str = "default_signal_file.txt";

/// Largest [`BAKED_MOTION_FILE`] read, bytes: a file name (the packager writes one line).
const MAX_BAKED_NAME_BYTES: u64 = 4096;

/// The record name baked into `resources` ([`BAKED_MOTION_FILE`]), if there is one: read only if
/// it is a short regular file (it is read by `fmi2Instantiate`, which a FIFO there would hang).
fn baked_motion(resources: &Path) -> Result<Option<String>, String> {
    let path = resources.join(BAKED_MOTION_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let name = read_short_text(&path, MAX_BAKED_NAME_BYTES)
        .map_err(|e| format!("{} (the FMU's default signal.file): {e}", path.display()))?;
    Ok(Some(name.trim().to_string()))
}

/// Name of the file in `resources/` with the start values baked into the FMU by the packager
/// (`dlst-fmu --set NAME=VALUE`): one `NAME=VALUE` line per parameter, parsed by
/// [`crate::settings`] and written by [`crate::settings::value_text`]. The packager writes the
/// model description's `start` values and its GUID ([`guid_of`]) from the same set, so the XML
/// and the FMU's own defaults are one fact.
pub const BAKED_PARAMETERS_FILE: &str = "default_parameters.txt";

/// Largest [`BAKED_PARAMETERS_FILE`] read, bytes: far more than one line per parameter.
const MAX_BAKED_PARAMETERS_BYTES: u64 = 64 * 1024;

/// The settings of a [`BAKED_PARAMETERS_FILE`]'s text: `NAME=VALUE` lines; blank lines are
/// skipped.
pub fn parse_baked_parameters(text: &str) -> Result<Vec<Setting>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| {
            let origin = format!("line {} \"{}\"", i + 1, line.trim());
            match line.split_once('=') {
                Some((name, value)) if !name.trim().is_empty() => Ok(Setting::new(name.trim(), value.trim(), origin)),
                _ => Err(format!("{origin} is not NAME=VALUE")),
            }
        })
        .collect()
}

/// The defaults of an FMU with these resources: the built-in ones with the start values baked
/// into `resources` ([`BAKED_PARAMETERS_FILE`]) applied, and checked as `fmi2Set*` checks
/// them. Read only if the file is a short regular file (`fmi2Instantiate` reads it).
pub fn baked_defaults(resources: Option<&Path>) -> Result<Config, String> {
    let mut config = Config::default();
    let Some(path) = resources.map(|r| r.join(BAKED_PARAMETERS_FILE)).filter(|p| p.exists()) else {
        return Ok(config);
    };
    let context = |e: String| format!("{} (the FMU's baked start values): {e}", path.display());
    let text = read_short_text(&path, MAX_BAKED_PARAMETERS_BYTES).map_err(|e| context(e.to_string()))?;
    let settings = parse_baked_parameters(&text).map_err(context)?;
    apply(&mut config, &settings, "").map_err(context)?;
    crate::settings::validate(&config).map_err(context)?;
    Ok(config)
}

/// The record a configuration plays, for the log.
fn record_name(c: &Config) -> String {
    match c.record.file.as_str() {
        "" => format!("built-in synthetic record (signal.seed = {})", c.record.seed),
        file => format!("signal.file = \"{file}\""),
    }
}

/// The record as recorded (`signal.record_pga`, `signal.record_duration`) and as played.
fn record_text(record: &str, p: &Prepared) -> String {
    format!(
        "{record}: as recorded PGA {} ({:.4} g), {} (signal.record_pga, signal.record_duration); played in table time \
         for signal.duration = {}",
        eng(p.record_pga, "m/s2"),
        p.record_pga / G,
        eng(p.record_duration, "s"),
        eng(p.duration, "s"),
    )
}

/// The warning when the experiment's stop time (`fmi2SetupExperiment`) and the end of the
/// record differ by more than half a sample step: either the run is truncated or the table is at
/// rest after the record, and neither is what a run of the record is usually meant to be. An
/// experiment that stops where it starts is not warned about (it reads the parameters only).
fn stop_time_warning(p: &Prepared, start: f64, stop: Option<f64>) -> Option<String> {
    let (stop, end) = (stop?, start + p.duration);
    // A zero-length experiment runs nothing: it reads the calculated parameters (signal.duration).
    if stop <= start || (stop - end).abs() <= 0.5 * p.sample_step {
        return None;
    }
    Some(if stop < end {
        format!(
            "the experiment stops at t = {stop} s, before the record ends at t = {end:.4} s: the run is truncated to \
             {:.1} % of the record; stop at start time + signal.duration ({})",
            100.0 * (stop - start).max(0.0) / p.duration,
            eng(p.duration, "s")
        )
    } else {
        format!(
            "the record ends at t = {end:.4} s, before the experiment's stop time t = {stop} s: after it the reference \
             is 0 and the table comes to rest; stop at start time + signal.duration ({})",
            eng(p.duration, "s")
        )
    })
}

/// The FMU model.
#[derive(Clone, Debug)]
pub struct DlstFmu {
    config: Config,
    resources: Option<PathBuf>,
    /// The prepared run and its checks, made on first use after a parameter change.
    prepared: Option<(Prepared, Monitor)>,
    /// Start time of the experiment; simulation time 0 is this time.
    start_time: f64,
    /// Stop time of the experiment, if `fmi2SetupExperiment` defined one (compared with the
    /// record's duration at initialisation).
    stop_time: Option<f64>,
    f_ext: Ramp,
    a_in: Ramp,
    /// Per [`InputSlot`], whether its derivative was set at the current communication point
    /// (then setting its value keeps the derivative; else the value is held).
    rate_set: [bool; 2],
    /// Running peaks of the actuator capacity checks.
    peaks: Peaks,
    /// Why the baked default of `signal.file` could not be read ([`baked_motion`]), reported by
    /// the initialisation that would use it (making the instance cannot fail).
    baked_error: Option<String>,
    /// Why the baked start values could not be read ([`baked_defaults`]; `fmi2Instantiate`
    /// refuses such an FMU, so only a file changed before `fmi2Reset`), reported by the
    /// initialisation.
    baked_parameters_error: Option<String>,
    /// The last code set through each Enumeration parameter (`[0]`) and through its Integer
    /// mirror (`[1]`), by the Enumeration's value reference, since instantiation or reset. Both hold
    /// one value (the one set last), but two different codes mean that the importer meant two
    /// things: [`Model::exit_initialization`] refuses that rather than ignore one of them.
    choices_set: Vec<(u32, [Option<i32>; 2])>,
}

impl DlstFmu {
    /// A model whose defaults are `defaults` (the packager documents baked start values with it).
    pub fn with_defaults(defaults: Config) -> Self {
        DlstFmu { config: defaults, ..Self::new(None) }
    }

    /// The prepared state, computed on first use after a parameter change.
    #[inline]
    fn prepared(&mut self) -> Result<&mut Prepared, String> {
        if self.prepared.is_none() {
            self.prepare_now()?;
        }
        Ok(&mut self.prepared.as_mut().expect("just prepared").0)
    }

    #[cold]
    fn prepare_now(&mut self) -> Result<(), String> {
        if let Some(e) = &self.baked_parameters_error {
            return Err(e.clone());
        }
        if let Some(e) = self.baked_error.as_ref().filter(|_| self.config.record.file.is_empty()) {
            return Err(e.clone());
        }
        let mut p = prepare(&self.config, self.resources.as_deref())?;
        p.sim.set_ramps(self.f_ext, self.a_in);
        let monitor = Monitor::new(&p);
        self.prepared = Some((p, monitor));
        Ok(())
    }

    /// Changes the configuration if the result is still physical; the design is redone later.
    fn configure(&mut self, change: impl FnOnce(&mut Config) -> Result<(), String>) -> Result<(), String> {
        let mut trial = self.config.clone();
        change(&mut trial)?;
        crate::settings::validate(&trial)?;
        if trial != self.config {
            self.config = trial;
            self.prepared = None;
        }
        Ok(())
    }

    /// Every real variable but the outputs ([`Model::get_real`] reads those inline).
    #[inline(never)]
    fn get_real_other(&mut self, vr: u32) -> Result<f64, String> {
        match &by_vr(vr).ok_or_else(|| unexpected(vr))?.access {
            Access::RealParam { get, .. } => Ok(get(&self.config)),
            Access::Calculated(get) => Ok(get(self.prepared()?)),
            Access::Input(slot) => {
                let now = self.now();
                Ok(self.input_mut(*slot).at(now))
            }
            Access::Peak(i) => Ok(self.peaks.values[*i]),
            _ => Err(unexpected(vr)),
        }
    }

    /// Sets Enumeration parameter `of` to code `x`, through itself (`via` 0, named `name`) or its
    /// Integer mirror (`via` 1), and notes which one was set.
    fn set_choice(&mut self, name: &str, of: u32, via: usize, x: i32) -> Result<(), String> {
        let (_, ty, _, set) = choice_param(of);
        if !ty.items.iter().any(|i| i.1 == x) {
            return Err(super::variables::not_an_item(name, ty.items, x));
        }
        self.configure(|c| set(c, x))?;
        match self.choices_set.iter_mut().find(|(vr, _)| *vr == of) {
            Some((_, set)) => set[via] = Some(x),
            None => {
                let mut set = [None; 2];
                set[via] = Some(x);
                self.choices_set.push((of, set));
            }
        }
        Ok(())
    }

    /// The error when an Enumeration parameter and its Integer mirror were set to different codes.
    fn choice_conflict(&self) -> Option<String> {
        self.choices_set.iter().find_map(|&(of, set)| match set {
            [Some(a), Some(b)] if a != b => {
                let (name, ty, _, _) = choice_param(of);
                let item = |x: i32| ty.items.iter().find(|i| i.1 == x).map_or("", |i| i.0);
                Some(format!(
                    "{name} = {a} ({}) and {} = {b} ({}) were both set: they are one parameter ({} is {name} as an \
                     Integer, for importers without Enumeration variables); set only one of them",
                    item(a),
                    mirror_name(name),
                    item(b),
                    mirror_name(name)
                ))
            }
            _ => None,
        })
    }

    fn input_mut(&mut self, slot: InputSlot) -> &mut Ramp {
        match slot {
            InputSlot::FExt => &mut self.f_ext,
            InputSlot::AIn => &mut self.a_in,
        }
    }

    /// The simulation's time (0 before it is prepared): where an input set now starts.
    fn now(&self) -> f64 {
        self.prepared.as_ref().map_or(0.0, |(p, _)| p.sim.time())
    }

    /// Changes input `slot` and passes the inputs on to a prepared simulation.
    fn set_input(&mut self, slot: InputSlot, change: impl FnOnce(&mut Ramp, f64, bool)) {
        let (now, rate_set) = (self.now(), self.rate_set[slot as usize]);
        change(self.input_mut(slot), now, rate_set);
        let (f, a) = (self.f_ext, self.a_in);
        if let Some((p, _)) = &mut self.prepared {
            p.sim.set_ramps(f, a);
        }
    }
}

/// FMI base type and what the wrapper checks of every variable, computed once (the wrapper asks
/// for each value of each `fmi2Get*`/`fmi2Set*` call).
fn infos() -> &'static [(VarType, VarInfo)] {
    static INFOS: OnceLock<Vec<(VarType, VarInfo)>> = OnceLock::new();
    INFOS.get_or_init(|| {
        variables()
            .iter()
            .map(|v| {
                let ty = match v.access {
                    Access::RealParam { .. }
                    | Access::Calculated(_)
                    | Access::Input(_)
                    | Access::Output(_)
                    | Access::Peak(_) => VarType::Real,
                    Access::EnumParam { .. } | Access::IntParam { .. } | Access::Mirror { .. } => VarType::Integer,
                    Access::BoolParam { .. } | Access::CalculatedBool(_) => VarType::Boolean,
                    Access::StringParam { .. } => VarType::String,
                };
                // The description writes no `initial`, so each variable has the standard's default.
                let initial = default_initial(v.causality(), v.variability());
                let info =
                    VarInfo { name: v.name.as_str(), causality: v.causality(), variability: v.variability(), initial };
                (ty, info)
            })
            .collect()
    })
}

fn unexpected(vr: u32) -> String {
    format!("value reference {vr} is not a variable of this type")
}

impl Model for DlstFmu {
    fn guid() -> &'static str {
        guid()
    }

    const CAPABILITIES: Capabilities = super::variables::CAPABILITIES;

    /// The GUID of the built-in interface, or, with baked start values, that of the model
    /// description the packager wrote for them ([`guid_of`]).
    fn declared_guid(resources: Option<&Path>) -> Result<Cow<'static, str>, String> {
        match resources.map(|r| r.join(BAKED_PARAMETERS_FILE)).filter(|p| p.exists()) {
            None => Ok(Cow::Borrowed(guid())),
            Some(_) => Ok(Cow::Owned(guid_of(&baked_defaults(resources)?))),
        }
    }

    fn new(resources: Option<PathBuf>) -> Self {
        let (mut config, baked_parameters_error) = match baked_defaults(resources.as_deref()) {
            Ok(c) => (c, None),
            Err(e) => (Config::default(), Some(e)),
        };
        let mut baked_error = None;
        match resources.as_deref().map(baked_motion) {
            Some(Ok(Some(name))) => config.record.file = name,
            Some(Err(e)) => baked_error = Some(e),
            _ => {}
        }
        let (f_ext, a_in, peaks) = (Ramp::default(), Ramp::default(), Peaks::default());
        DlstFmu {
            config,
            resources,
            prepared: None,
            start_time: 0.0,
            stop_time: None,
            f_ext,
            a_in,
            rate_set: [false; 2],
            peaks,
            baked_error,
            baked_parameters_error,
            choices_set: Vec::new(),
        }
    }

    fn var_info(vr: u32, ty: VarType) -> Option<VarInfo> {
        let i = (vr as usize).checked_sub(1)?;
        infos().get(i).filter(|(t, _)| *t == ty).map(|&(_, info)| info)
    }

    /// Outputs, what a master reads after every step, inline; the rest through
    /// [`Self::get_real_other`].
    #[inline]
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        match by_vr(vr).map(|v| &v.access) {
            Some(&Access::Output(o)) => Ok(self.prepared()?.sim.output(o)),
            _ => self.get_real_other(vr),
        }
    }

    fn set_real(&mut self, vr: u32, v: f64) -> Result<(), String> {
        match &by_vr(vr).ok_or_else(|| unexpected(vr))?.access {
            Access::RealParam { set, .. } => self.configure(|c| {
                set(c, v);
                Ok(())
            }),
            Access::Input(slot) => {
                self.set_input(*slot, |r, now, rate_set| {
                    *r = Ramp { value: v, rate: if rate_set { r.rate } else { 0.0 }, since: now }
                });
                Ok(())
            }
            _ => Err(unexpected(vr)),
        }
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        match &by_vr(vr).ok_or_else(|| unexpected(vr))?.access {
            Access::EnumParam { get, .. } => Ok(get(&self.config)),
            Access::IntParam { get, .. } => Ok(get(&self.config)),
            Access::Mirror { of } => Ok(choice_param(*of).2(&self.config)),
            _ => Err(unexpected(vr)),
        }
    }

    fn set_integer(&mut self, vr: u32, v: i32) -> Result<(), String> {
        let var = by_vr(vr).ok_or_else(|| unexpected(vr))?;
        match &var.access {
            Access::EnumParam { .. } => self.set_choice(&var.name, vr, 0, v),
            Access::Mirror { of } => self.set_choice(&var.name, *of, 1, v),
            Access::IntParam { set, .. } => self.configure(|c| {
                set(c, v);
                Ok(())
            }),
            _ => Err(unexpected(vr)),
        }
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        match &by_vr(vr).ok_or_else(|| unexpected(vr))?.access {
            Access::BoolParam { get, .. } => Ok(get(&self.config)),
            Access::CalculatedBool(get) => Ok(get(self.prepared()?)),
            _ => Err(unexpected(vr)),
        }
    }

    fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), String> {
        match &by_vr(vr).ok_or_else(|| unexpected(vr))?.access {
            Access::BoolParam { set, .. } => self.configure(|c| {
                set(c, v);
                Ok(())
            }),
            _ => Err(unexpected(vr)),
        }
    }

    fn get_string(&mut self, vr: u32) -> Result<String, String> {
        match &by_vr(vr).ok_or_else(|| unexpected(vr))?.access {
            Access::StringParam { get, .. } => Ok(get(&self.config)),
            _ => Err(unexpected(vr)),
        }
    }

    fn set_string(&mut self, vr: u32, v: &str) -> Result<(), String> {
        match &by_vr(vr).ok_or_else(|| unexpected(vr))?.access {
            Access::StringParam { set, .. } => self.configure(|c| {
                set(c, v);
                Ok(())
            }),
            _ => Err(unexpected(vr)),
        }
    }

    fn setup_experiment(&mut self, e: &Experiment) -> Result<(), String> {
        self.start_time = e.start;
        self.stop_time = e.stop;
        Ok(())
    }

    fn enter_initialization(&mut self) -> Result<(), String> {
        Ok(())
    }

    fn exit_initialization(&mut self) -> Result<Vec<Message>, String> {
        if let Some(e) = self.choice_conflict() {
            return Err(e);
        }
        let (start, stop) = (self.start_time, self.stop_time);
        let record = record_name(&self.config);
        let p = self.prepared()?;
        let d = &p.design.lower;
        let mut messages = vec![Message::Info(format!(
            "lower loop: ωh = {:.4} rad/s, ωb = {:.4} rad/s, ωc = {:.4} rad/s",
            d.omega_h, d.omega_b, d.omega_c
        ))];
        if p.duration > 0.0 {
            messages.push(Message::Info(record_text(&record, p)));
            messages.extend(stop_time_warning(p, start, stop).map(Message::Warning));
        }
        if p.max_real_part >= 0.0 {
            messages.push(Message::Warning(format!(
                "the coupled closed loop is unstable: largest eigenvalue real part {:.4} 1/s (docs/MODEL.md §3); the \
                 run will stop when the response leaves physical bounds; {UNSTABLE_REMEDIES}",
                p.max_real_part
            )));
        }
        Ok(messages)
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<Vec<Message>, StepError> {
        self.prepared().map_err(StepError::Error)?;
        let (f_ext, a_in, start_time) = (self.f_ext, self.a_in, self.start_time);
        // A derivative set before this step holds for the next ones, a value set later does not.
        self.rate_set = [false; 2];
        let (p, monitor) = self.prepared.as_mut().expect("prepared above");
        let (t0, n) = (p.sim.time(), p.sim.state().len());
        let mut x0 = [0.0; NX + 1];
        x0[..n].copy_from_slice(p.sim.state());
        let peaks0 = self.peaks.clone();
        p.sim.set_ramps(f_ext, a_in);
        // Peaks and warnings at every record sample the step passes (issue #16 item 7), so they
        // are the same for any communication step; the watchdog also at the step's end.
        let mut warnings = Vec::new();
        let peaks = &mut self.peaks;
        let checked = p
            .sim
            .advance_observed(h, |sim| monitor.check(sim, peaks, start_time).map(|w| warnings.extend(w)))
            .and_then(|()| monitor.watchdog(&p.sim, start_time));
        match checked {
            Ok(()) => Ok(warnings.into_iter().map(Message::Warning).collect()),
            Err(e) => {
                // Back to the step's start, the last point with physical values: the outputs are
                // never garbage. The FMU asks to end the run (fmi2Terminated), so the importer
                // keeps its results (fmpy's simulate_fmu otherwise retries and loses them all),
                // unless it sets an earlier FMU state or resets: a master that iterates (another
                // F_ext) restores its saved state anyway. A shorter step alone would not pass: the
                // internal grid is the record's. So for a chamber fault of the nonlinear model too.
                p.sim.restore(t0, &x0[..n], f_ext, a_in);
                self.peaks = peaks0;
                let message =
                    format!("{e}; step discarded, the FMU stays at t = {} s (fmi2LastSuccessfulTime)", start_time + t0);
                Err(StepError::Terminate(message))
            }
        }
    }

    /// From the simulation's own feedthrough ([`crate::sim::Simulation::feedthrough`]): the
    /// running peaks move only in `fmi2DoStep`, so their derivatives are 0.
    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        let sim = &self.prepared()?.sim;
        let columns = knowns
            .iter()
            .map(|&vr| match by_vr(vr).map(|v| &v.access) {
                Some(Access::Input(slot)) => Ok(sim.feedthrough(slot.plant_input())),
                _ => Err(unexpected(vr)),
            })
            .collect::<Result<Vec<_>, _>>()?;
        for (o, &vr) in out.iter_mut().zip(unknowns) {
            *o = match by_vr(vr).map(|v| &v.access) {
                Some(&Access::Output(y)) => columns.iter().zip(seed).map(|(c, s)| c[y as usize] * s).sum(),
                Some(Access::Peak(_)) => 0.0,
                _ => return Err(unexpected(vr)),
            };
        }
        Ok(())
    }

    fn set_input_derivative(&mut self, vr: u32, rate: f64) -> Result<(), String> {
        let Some(&Access::Input(slot)) = by_vr(vr).map(|v| &v.access) else { return Err(unexpected(vr)) };
        self.rate_set[slot as usize] = true;
        self.set_input(slot, |r, now, _| *r = Ramp { value: r.at(now), rate, since: now });
        Ok(())
    }

    /// From the physics ([`crate::sim::Simulation::output_rate`]); the running peaks have none.
    fn output_derivative(&mut self, vr: u32) -> Result<f64, String> {
        match by_vr(vr).map(|v| &v.access) {
            Some(&Access::Output(o)) => self.prepared()?.sim.output_rate(o).ok_or_else(|| {
                let affine: Vec<&str> = OUTPUTS.iter().filter(|o| o.rate() == Rate::Affine).map(|o| o.name()).collect();
                format!(
                    "the nonlinear servo model (hydraulics = 2) gives no exact derivative of this output; it gives \
                     those of {} (with hydraulics = 1 every output has one)",
                    affine.join(", ")
                )
            }),
            Some(Access::Peak(_)) => {
                Err("a running peak has no derivative (it changes only at the samples that raise it)".into())
            }
            _ => Err(unexpected(vr)),
        }
    }

    /// Capacity warnings are given once per instance, also across rollbacks of an iterative
    /// master (the restored peaks are those of the restored time, the warnings already given stay
    /// given).
    fn keep_on_restore(&self, restored: &mut Self) {
        restored.peaks.warned |= self.peaks.warned;
    }

    fn time(&self) -> f64 {
        self.start_time + self.prepared.as_ref().map_or(0.0, |(p, _)| p.sim.time())
    }

    fn serialize(&self, out: &mut Vec<u8>) {
        for v in variables() {
            match &v.access {
                Access::RealParam { get, .. } => out.extend(get(&self.config).to_le_bytes()),
                Access::EnumParam { get, .. } => out.extend(get(&self.config).to_le_bytes()),
                Access::IntParam { get, .. } => out.extend(get(&self.config).to_le_bytes()),
                Access::BoolParam { get, .. } => out.push(get(&self.config) as u8),
                Access::StringParam { get, .. } => {
                    let s = get(&self.config);
                    out.extend((s.len() as u32).to_le_bytes());
                    out.extend(s.as_bytes());
                }
                _ => {}
            }
        }
        out.extend(self.start_time.to_le_bytes());
        for r in [self.f_ext, self.a_in] {
            for v in [r.value, r.rate, r.since] {
                out.extend(v.to_le_bytes());
            }
        }
        out.extend(self.rate_set.map(u8::from));
        for v in self.peaks.values {
            out.extend(v.to_le_bytes());
        }
        out.push(self.peaks.warned);
        match &self.prepared {
            None => out.push(0),
            Some((p, _)) => {
                out.push(1);
                out.extend(p.sim.time().to_le_bytes());
                out.extend((p.sim.state().len() as u32).to_le_bytes());
                for x in p.sim.state() {
                    out.extend(x.to_le_bytes());
                }
                match p.record {
                    None => out.push(0),
                    Some(f) => {
                        out.push(1);
                        out.extend(f.samples.to_le_bytes());
                        out.extend(f.dt.to_le_bytes());
                        out.extend(f.hash.to_le_bytes());
                    }
                }
            }
        }
    }

    /// Rebuilds the model and re-prepares it if it was prepared, which reads the record again:
    /// the record's [`Fingerprint`] saved with the state must match what is read now, or the
    /// state would be restored with another record (a changed file) and silently wrong results.
    fn deserialize(bytes: &[u8], resources: Option<PathBuf>) -> Result<Self, String> {
        let mut r = Reader::new(bytes, "serialised DLST state");
        let mut config = Config::default();
        for v in variables() {
            let name = v.name.as_str();
            match &v.access {
                Access::RealParam { set, .. } => set(&mut config, r.f64(name)?),
                Access::EnumParam { set, .. } => set(&mut config, r.i32(name)?)?,
                Access::IntParam { set, .. } => set(&mut config, r.i32(name)?),
                Access::BoolParam { set, .. } => set(&mut config, r.flag(name)?),
                Access::StringParam { set, .. } => set(&mut config, r.str(name)?),
                _ => {}
            }
        }
        crate::settings::validate(&config)?;
        let start_time = r.finite("start time")?;
        let mut ramp = |name| -> Result<Ramp, String> {
            Ok(Ramp { value: r.finite(name)?, rate: r.finite(name)?, since: r.finite(name)? })
        };
        let (f_ext, a_in) = (ramp("F_ext")?, ramp("a_in")?);
        let rate_set = [r.flag("F_ext derivative set")?, r.flag("a_in derivative set")?];
        let mut peaks = Peaks::default();
        for v in &mut peaks.values {
            *v = r.finite("peak")?;
        }
        peaks.warned = r.u8("warned")?;
        let mut m = DlstFmu {
            config,
            resources,
            prepared: None,
            start_time,
            stop_time: None,
            f_ext,
            a_in,
            rate_set,
            peaks,
            baked_error: None,
            baked_parameters_error: None,
            // Not serialised: each parameter has one value, which the state carries.
            choices_set: Vec::new(),
        };
        if r.flag("prepared")? {
            let t = r.f64("time")?;
            let n = r.u32("state length")? as usize;
            let state = (0..n).map(|_| r.f64("state")).collect::<Result<Vec<_>, _>>()?;
            let saved = match r.flag("record fingerprint")? {
                false => None,
                true => Some(Fingerprint {
                    samples: r.u64("record samples")?,
                    dt: r.f64("record step")?,
                    hash: r.u128("record hash")?,
                }),
            };
            let (f, a) = (m.f_ext, m.a_in);
            let file = m.config.record.file.clone();
            let p = m.prepared()?;
            if p.record != saved {
                return Err(record_changed(&file, saved, p.record));
            }
            if !(t.is_finite() && t >= 0.0 && p.sim.restore(t, &state, f, a)) {
                return Err(format!("serialised DLST state does not fit these parameters ({n} states at t = {t})"));
            }
        }
        r.finish()?;
        Ok(m)
    }
}

/// Why a state is not restored with the record read now: `saved` is the record it was saved
/// with, `now` what `signal.file` (`file`; empty: the built-in record) holds today.
fn record_changed(file: &str, saved: Option<Fingerprint>, now: Option<Fingerprint>) -> String {
    let which = if file.is_empty() { "the built-in record".to_string() } else { format!("signal.file {file}") };
    let describe = |f: Option<Fingerprint>| match f {
        None => "no record (streamed)".to_string(),
        Some(f) => format!("{} samples at {:?} s, content hash {:032x}", f.samples, f.dt, f.hash),
    };
    format!(
        "{which} is not the record this FMU state was saved with (saved: {}; now: {})",
        describe(saved),
        describe(now)
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::variables::by_name;
    use crate::fmi::Experiment;
    use crate::plant::OUTPUTS;

    fn vr(name: &str) -> u32 {
        by_name(name).unwrap_or_else(|| panic!("no variable {name}")).0
    }

    #[test]
    fn capacity_is_warned_once_and_peaks_are_running_maxima() {
        let mut m = DlstFmu::new(None);
        // Without compression the built-in record asks for far more than the 0.25 m stroke.
        m.set_real(vr("signal.compression"), 1.0).unwrap();
        m.exit_initialization().unwrap();
        let (mut warnings, mut max_u, mut t) = (Vec::new(), 0.0f64, 0.0);
        let duration = m.get_real(vr("signal.duration")).unwrap();
        while t < duration {
            warnings.extend(m.do_step(t, 0.01).unwrap());
            t += 0.01;
            max_u = max_u.max(m.get_real(vr("lower.u")).unwrap().abs());
            assert_eq!(m.get_real(vr("lower.stroke_peak")).unwrap(), max_u);
        }
        let stroke: Vec<_> = warnings
            .iter()
            .filter(|w| matches!(w, Message::Warning(t) if t.contains("lower (EHST) actuator stroke")))
            .collect();
        assert!(max_u > 0.25, "{max_u}");
        assert_eq!(stroke.len(), 1, "{warnings:?}");
        // In engineering units: the 0.25 m stroke as 250.0 mm, no exponent.
        let Message::Warning(text) = stroke[0] else { unreachable!() };
        assert!(text.contains("capacity lower.stroke = 250.0 mm") && !text.contains("e-"), "{text}");
        assert!(m.get_real(vr("upper.xv_peak")).unwrap() > 0.0);
    }

    /// docs/MODEL.md §3's unstable set (strategy 2 with a heavy upper table) diverges; the step that
    /// leaves physical bounds is discarded and the model stays where it was, with its outputs.
    #[test]
    fn a_diverging_step_is_discarded_and_the_model_stays_at_its_start() {
        let mut m = DlstFmu::new(None);
        m.set_integer(vr("strategy"), 2).unwrap();
        m.set_real(vr("m2"), 40_000.0).unwrap();
        let log = m.exit_initialization().unwrap();
        let unstable = warning(&log, "unstable").unwrap_or_else(|| panic!("{log:?}"));
        for remedy in ["lower tvc.omega_a", "upper.designMass", "lower.designMass"] {
            assert!(unstable.contains(remedy), "{unstable}");
        }
        let (h, mut t) = (1e-3, 0.0);
        let e = loop {
            let before = (m.get_real(vr("lower.u")).unwrap(), m.peaks.values);
            let t_before = m.time();
            match m.do_step(t, h) {
                Ok(_) => t += h,
                Err(StepError::Terminate(e)) => {
                    assert_eq!(m.time(), t_before, "{e}");
                    assert_eq!((m.get_real(vr("lower.u")).unwrap(), m.peaks.values), before);
                    break e;
                }
                Err(e) => panic!("{e:?}"),
            }
            assert!(t < 100.0, "no divergence");
        };
        assert!(e.contains("exceeds") && e.contains("fmi2LastSuccessfulTime"), "{e}");
        assert!(e.contains("the closed loop is diverging"), "{e}");
        let (p, monitor) = m.prepared.as_ref().unwrap();
        assert!(monitor.check(&p.sim, &mut m.peaks.clone(), 0.0).is_ok());
    }

    /// The first warning of `log` containing `what`.
    fn warning<'a>(log: &'a [Message], what: &str) -> Option<&'a str> {
        log.iter().find_map(|m| match m {
            Message::Warning(w) if w.contains(what) => Some(w.as_str()),
            _ => None,
        })
    }

    /// A model initialised for an experiment from `start` to `stop`, and its log.
    fn initialised(start: f64, stop: Option<f64>, set: impl FnOnce(&mut DlstFmu)) -> (DlstFmu, Vec<Message>) {
        let mut m = DlstFmu::new(None);
        set(&mut m);
        m.setup_experiment(&Experiment { start, stop, tolerance: None }).unwrap();
        let log = m.exit_initialization().unwrap();
        (m, log)
    }

    /// The log names the record as recorded and as played; a stop time before the record's end
    /// (in the importer's time, from the start time) is a truncation, one after it a run at rest,
    /// one within half a sample step of it, none at all or one at the start time (a probe of the
    /// calculated parameters) no warning; a streamed reference has no record to compare.
    #[test]
    fn initialisation_logs_the_record_against_the_stop_time() {
        let (mut m, log) = initialised(2.0, None, |_| {});
        let duration = m.get_real(vr("signal.duration")).unwrap();
        let info = log.iter().find_map(|l| match l {
            Message::Info(i) if i.contains("as recorded") => Some(i.clone()),
            _ => None,
        });
        let info = info.unwrap_or_else(|| panic!("{log:?}"));
        let pga = m.get_real(vr("signal.record_pga")).unwrap();
        assert!(info.contains(&crate::eng::eng(pga, "m/s2")) && info.contains("signal.duration = 8.000 s"), "{info}");
        assert!(!log.iter().any(|l| matches!(l, Message::Warning(_))), "no stop time: {log:?}");
        let step = m.get_real(vr("signal.sample_step")).unwrap();
        for stop in [2.0 + duration, 2.0 + duration + 0.4 * step, 2.0] {
            let (_, log) = initialised(2.0, Some(stop), |_| {});
            assert!(!log.iter().any(|l| matches!(l, Message::Warning(_))), "stop {stop}: {log:?}");
        }
        let (_, log) = initialised(2.0, Some(6.0), |_| {});
        let w = warning(&log, "truncated").unwrap_or_else(|| panic!("{log:?}"));
        assert!(w.contains("50.0 % of the record") && w.contains("signal.duration (8.000 s)"), "{w}");
        let (_, log) = initialised(2.0, Some(20.0), |_| {});
        let w = warning(&log, "comes to rest").unwrap_or_else(|| panic!("{log:?}"));
        assert!(w.contains("record ends at t = 10.0") && w.contains("stop time t = 20 s"), "{w}");
        let (_, log) = initialised(0.0, Some(1.0), |m| m.set_integer(vr("signal.source"), 2).unwrap());
        assert!(!log.iter().any(|l| matches!(l, Message::Warning(_))), "streaming: {log:?}");
    }

    /// `signal.units = g` multiplies a CSV's accelerations by standard gravity: the record's own
    /// PGA (`signal.record_pga`) is the file's peak × G and its duration the file's, whatever the
    /// compression; unscaled (`signal.pga = 0`) the reference peaks at the same value.
    #[test]
    fn record_units_and_the_record_as_recorded() {
        let dir = std::env::temp_dir().join(format!("dlst-units-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("in_g.csv");
        let rows: String =
            (0..200).map(|k| format!("{},{}\n", k as f64 * 0.01, 0.3 * (0.1 * k as f64).sin())).collect();
        std::fs::write(&file, rows).unwrap();
        let peak = (0..200).map(|k| (0.3 * (0.1 * k as f64).sin()).abs()).fold(0.0, f64::max);
        let run = |units: i32| {
            let mut m = DlstFmu::new(None);
            m.set_string(vr("signal.file"), file.to_str().unwrap()).unwrap();
            m.set_integer(vr("signal.units"), units).unwrap();
            m.set_real(vr("signal.pga"), 0.0).unwrap();
            m.exit_initialization().unwrap();
            let get = |m: &mut DlstFmu, n| m.get_real(vr(n)).unwrap();
            (get(&mut m, "signal.record_pga"), get(&mut m, "signal.record_duration"), get(&mut m, "signal.duration"))
        };
        assert_eq!(run(1), (peak, 2.0, 0.4));
        let (pga, duration, _) = run(2);
        assert_eq!((pga, duration), (peak * G, 2.0));
        let e = DlstFmu::new(None).set_integer(vr("signal.units"), 3).unwrap_err();
        assert!(e.contains("1 (m/s2), 2 (g)"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A relative `signal.file` that is nowhere says where it was looked for.
    #[test]
    fn a_missing_relative_record_says_where_it_was_looked_for() {
        let resources = std::env::temp_dir().join("dlst-no-such-resources");
        let mut m = DlstFmu::new(Some(resources.clone()));
        m.set_string(vr("signal.file"), "motions/none.csv").unwrap();
        let e = m.exit_initialization().unwrap_err();
        let cwd = std::env::current_dir().unwrap().join("motions/none.csv");
        for part in [
            format!("{} (the FMU's resources/)", resources.join("motions/none.csv").display()),
            format!("{} (the working directory)", cwd.display()),
        ] {
            assert!(e.contains(&part), "{e}\nmissing: {part}");
        }
    }

    /// A 12 t rigid specimen on the 10 t upper table, coupled explicitly at 1 ms (`F_ext` from
    /// the last step's `table.a`), diverges although the table alone is stable: the watchdog
    /// names the coupling, not the loop, and ends the run.
    #[test]
    fn a_diverging_explicit_coupling_is_named_as_such() {
        let mut m = DlstFmu::new(None);
        m.exit_initialization().unwrap();
        assert!(m.get_boolean(vr("closedLoop.stable")).unwrap());
        let (h, mass, mut t) = (1e-3, 12_000.0, 0.0);
        let e = loop {
            let a = m.get_real(vr("table.a")).unwrap();
            m.set_real(vr("F_ext"), -mass * a).unwrap();
            match m.do_step(t, h) {
                Ok(_) => t += h,
                Err(StepError::Terminate(e)) => break e,
                Err(e) => panic!("{e:?}"),
            }
            assert!(t < 30.0, "the explicit coupling did not diverge");
        };
        assert!(e.contains("the coupling with the specimen is unstable at this step"), "{e}");
        assert!(e.contains("smaller step or an iterative/Jacobian scheme") && e.contains("kN"), "{e}");
    }

    /// An iterative master rolls back (fmi2SetFMUstate, here [`Model::keep_on_restore`] as the
    /// wrapper calls it) and repeats the step that exceeded a capacity: the warning is not given
    /// again, while the restored peaks are those of the restored time.
    #[test]
    fn capacity_warnings_survive_rollbacks() {
        let mut m = DlstFmu::new(None);
        m.set_real(vr("signal.compression"), 1.0).unwrap();
        m.exit_initialization().unwrap();
        let (h, mut t) = (0.01, 0.0);
        let (saved, warned_at) = loop {
            let saved = m.clone();
            let warnings = m.do_step(t, h).unwrap();
            if !warnings.is_empty() {
                break (saved, t);
            }
            t += h;
            assert!(t < 60.0, "no capacity exceeded");
        };
        let mut restored = saved.clone();
        m.keep_on_restore(&mut restored);
        assert_eq!(restored.peaks.values, saved.peaks.values);
        let mut m = restored;
        assert_eq!(m.do_step(warned_at, h).unwrap(), Vec::new(), "warned again after the rollback");
        // The saved state alone has not warned yet: without the carry-over it would warn again.
        let mut plain = saved;
        assert!(!plain.do_step(warned_at, h).unwrap().is_empty());
    }

    /// `fmi2GetDirectionalDerivative` is the feedthrough: ∂table.a/∂F_ext = 1/m2 (DLST) or
    /// 1/(m1 + m2) (EHST), nothing for outputs behind a state, 0 for the running peaks.
    #[test]
    fn directional_derivatives_are_the_feedthrough() {
        for (layout, inverse_mass) in [(2, 1.0 / 10_000.0), (1, 1.0 / 20_000.0)] {
            let mut m = DlstFmu::new(None);
            m.set_integer(vr("layout"), layout).unwrap();
            assert_eq!(m.get_real(vr("m1")).unwrap() + m.get_real(vr("m2")).unwrap(), 20_000.0);
            m.exit_initialization().unwrap();
            m.do_step(0.0, 0.1).unwrap();
            let unknowns = [vr("table.a"), vr("table.u"), vr("lower.F_peak")];
            let mut out = [f64::NAN; 3];
            m.directional_derivative(&unknowns, &[vr("F_ext"), vr("a_in")], &[2.0, 1.0], &mut out).unwrap();
            assert!((out[0] - 2.0 * inverse_mass).abs() < 1e-12 * inverse_mass, "{layout}: {out:?}");
            assert_eq!(out[1..], [0.0, 0.0]);
        }
    }

    /// Runs the built-in record in steps of `h` (the last one shortened to end at the record's
    /// end) and returns every capacity peak.
    fn peaks_after(hydraulics: i32, pga: f64, h: Option<f64>) -> Vec<f64> {
        let mut m = DlstFmu::new(None);
        m.set_integer(vr("hydraulics"), hydraulics).unwrap();
        m.set_real(vr("signal.pga"), pga).unwrap();
        m.exit_initialization().unwrap();
        let duration = m.get_real(vr("signal.duration")).unwrap();
        let h = h.unwrap_or(duration);
        let mut t = 0.0;
        while t < duration - 1e-9 {
            let step = h.min(duration - t);
            m.do_step(t, step).unwrap();
            t += step;
        }
        crate::capacity::CHECKS.iter().map(|c| m.get_real(vr(c.peak_name)).unwrap()).collect()
    }

    /// Peaks (and so the warnings) see every record sample, whatever the communication step,
    /// one step over the whole record included (issue #16 item 7: `upper.F_peak` was 87.6 kN
    /// at 1 ms, 77.5 kN at 10 ms, 70.2 kN at 12.3 ms).
    #[test]
    fn peaks_do_not_depend_on_the_communication_step() {
        for hydraulics in [1, 2] {
            let fine = peaks_after(hydraulics, 8.0, Some(1e-3));
            for h in [Some(1e-2), Some(0.0123), Some(0.05), None] {
                let peaks = peaks_after(hydraulics, 8.0, h);
                for ((a, b), c) in peaks.iter().zip(&fine).zip(&crate::capacity::CHECKS) {
                    let d = (a - b).abs() / b.abs().max(1e-300);
                    assert!(d < 1e-6, "hydraulics {hydraulics}, h = {h:?}: {} = {a} vs {b} at 1 ms", c.peak_name);
                }
            }
        }
    }

    /// A piston driven out of its cylinder (a force far beyond the actuator's, almost no
    /// cushion) is a chamber fault: the step is discarded, named, and the model stays where it
    /// was, asking to end the run (fmi2Terminated, as every watchdog stop: an importer keeps its
    /// results); the model restored there runs on with another force.
    #[test]
    fn an_emptied_chamber_discards_the_step() {
        let mut m = DlstFmu::new(None);
        m.set_integer(vr("hydraulics"), 2).unwrap();
        m.set_real(vr("upper.stop.k"), 1.0).unwrap();
        m.exit_initialization().unwrap();
        m.do_step(0.0, 0.01).unwrap();
        m.set_real(vr("F_ext"), 1e7).unwrap();
        let before = (m.get_real(vr("upper.Pa")).unwrap(), m.peaks.values, m.time());
        match m.do_step(0.01, 1.0) {
            Err(StepError::Terminate(e)) => assert!(e.contains("upper chamber") && e.contains("cylinder"), "{e}"),
            other => panic!("{other:?}"),
        }
        assert_eq!((m.get_real(vr("upper.Pa")).unwrap(), m.peaks.values, m.time()), before);
        m.set_real(vr("F_ext"), 0.0).unwrap();
        m.do_step(0.01, 0.01).unwrap();
    }

    /// A nonlinear run saved between internal grid points (and after an input change) and
    /// restored in a fresh instance continues bit for bit as the original.
    #[test]
    fn a_nonlinear_state_restores_bit_for_bit() {
        let mut m = DlstFmu::new(None);
        m.set_integer(vr("hydraulics"), 2).unwrap();
        m.exit_initialization().unwrap();
        let (h, mut t) = (0.0137, 0.0);
        for k in 0..30 {
            if k == 17 {
                m.set_real(vr("F_ext"), 2.5e3).unwrap();
            }
            m.do_step(t, h).unwrap();
            t += h;
        }
        let mut bytes = Vec::new();
        m.serialize(&mut bytes);
        let mut copy = DlstFmu::deserialize(&bytes, None).unwrap();
        let outputs =
            |m: &mut DlstFmu| crate::plant::OUTPUTS.map(|o| m.get_real(vr(o.name())).unwrap().to_bits()).to_vec();
        assert_eq!(outputs(&mut m), outputs(&mut copy));
        for _ in 0..20 {
            m.do_step(t, h).unwrap();
            copy.do_step(t, h).unwrap();
            t += h;
            assert_eq!(outputs(&mut m), outputs(&mut copy), "t = {t}");
        }
        assert!(m.get_real(vr("upper.Pa")).unwrap() > 0.0);
    }

    /// Every output, in the order of [`OUTPUTS`].
    fn all_outputs(m: &mut DlstFmu) -> Vec<f64> {
        OUTPUTS.iter().map(|o| m.get_real(vr(o.name())).unwrap()).collect()
    }

    /// Largest difference of two output vectors, relative to each output's size in `a`.
    fn worst(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs() / x.abs().max(1e-300)).filter(|d| d.is_finite()).fold(0.0, f64::max)
    }

    /// A model initialised with `hydraulics`, 40 ms into the built-in record.
    fn running(hydraulics: i32) -> DlstFmu {
        let mut m = DlstFmu::new(None);
        m.set_integer(vr("hydraulics"), hydraulics).unwrap();
        m.exit_initialization().unwrap();
        m.do_step(0.0, 0.04).unwrap();
        m
    }

    /// `F_ext` from `f0` at rate `rate` (N/s) from t0 = 40 ms: one step of `h`, or `n` steps
    /// with value and derivative set again at each on the ramp (as a master that knows the
    /// input's derivative at every communication point).
    fn ramped(hydraulics: i32, f0: f64, rate: f64, h: f64, n: usize) -> Vec<f64> {
        let mut m = running(hydraulics);
        let t0 = 0.04;
        for k in 0..n {
            let t = t0 + k as f64 * h / n as f64;
            m.set_real(vr("F_ext"), f0 + rate * (t - t0)).unwrap();
            m.set_input_derivative(vr("F_ext"), rate).unwrap();
            m.do_step(t, h / n as f64).unwrap();
        }
        all_outputs(&mut m)
    }

    /// An input ramp set by its derivative is integrated exactly by the linear model: one step
    /// of 50 ms (across several record samples) equals 50 steps re-set on the ramp to round-off,
    /// and differs from the same steps with the input held.
    #[test]
    fn an_input_ramp_is_integrated_exactly() {
        let (f0, rate, h) = (2.0e3, 4.0e5, 0.05);
        let one = ramped(1, f0, rate, h, 1);
        let many = ramped(1, f0, rate, h, 50);
        assert!(worst(&one, &many) < 1e-10, "{}", worst(&one, &many));
        let mut held = running(1);
        held.set_real(vr("F_ext"), f0).unwrap();
        held.do_step(0.04, h).unwrap();
        assert!(worst(&one, &all_outputs(&mut held)) > 1e-3);
        // The nonlinear model evaluates the ramp at its RK4 stages: the same to the grid's error.
        let one = ramped(2, f0, rate, h, 1);
        let many = ramped(2, f0, rate, h, 50);
        assert!(worst(&one, &many) < 1e-6, "{}", worst(&one, &many));
    }

    /// A derivative of 0 is the zero-order hold of every run before input derivatives, to the bit;
    /// a value set at a later communication point without a derivative is held again, whichever
    /// order value and derivative come in at one point.
    #[test]
    fn a_zero_derivative_and_a_value_set_alone_are_held() {
        for hydraulics in [1, 2] {
            let mut plain = running(hydraulics);
            let mut zero = running(hydraulics);
            let mut expired = running(hydraulics);
            expired.set_input_derivative(vr("F_ext"), 1e6).unwrap();
            expired.set_real(vr("F_ext"), 500.0).unwrap();
            expired.do_step(0.04, 0.01).unwrap();
            let mut t = 0.05;
            for m in [&mut plain, &mut zero] {
                m.set_real(vr("F_ext"), 500.0).unwrap();
                m.do_step(0.04, 0.01).unwrap();
            }
            for k in 0..20 {
                let f = 1e3 * (k as f64).sin();
                plain.set_real(vr("F_ext"), f).unwrap();
                zero.set_input_derivative(vr("F_ext"), 0.0).unwrap();
                zero.set_real(vr("F_ext"), f).unwrap();
                expired.set_real(vr("F_ext"), f).unwrap();
                // The derivative set before the first step held over it, then expired with this value.
                for m in [&mut plain, &mut zero, &mut expired] {
                    m.do_step(t, 0.0037).unwrap();
                }
                t += 0.0037;
                let bits = |m: &mut DlstFmu| all_outputs(m).iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&mut plain), bits(&mut zero), "hydraulics {hydraulics}, step {k}");
                if k == 0 {
                    assert_ne!(bits(&mut plain), bits(&mut expired), "the ramp over the first step");
                }
            }
        }
    }

    /// The ramp's result converges to that of a finely sampled input, each sample held at its
    /// midpoint value: the error falls with the square of the sampling step towards 0.
    #[test]
    fn a_finely_sampled_input_converges_to_the_ramp() {
        let (f0, rate, h) = (2.0e3, 4.0e5, 0.05);
        for hydraulics in [1, 2] {
            let exact = ramped(hydraulics, f0, rate, h, 1);
            let sampled = |n: usize| {
                let mut m = running(hydraulics);
                for k in 0..n {
                    let t = 0.04 + k as f64 * h / n as f64;
                    // The mean over the sample (its midpoint), so the error is the hold's alone.
                    m.set_real(vr("F_ext"), f0 + rate * (t - 0.04 + 0.5 * h / n as f64)).unwrap();
                    m.do_step(t, h / n as f64).unwrap();
                }
                // The states (the feedthrough to table.a sees the last held value, not the ramp's end).
                let y = all_outputs(&mut m);
                worst(&exact[..2], &y[..2])
            };
            let errors: Vec<f64> = [10, 100, 1000].map(sampled).to_vec();
            assert!(errors[1] < 0.02 * errors[0] && errors[2] < 0.02 * errors[1], "{hydraulics}: {errors:?}");
            assert!(errors[2] < 1e-4, "{hydraulics}: {errors:?}");
        }
    }

    /// The output derivatives are the outputs' rates: central differences over ±δ around a time
    /// between record samples, with `F_ext` ramping (so `table.a`'s includes ∂table.a/∂F_ext ·
    /// dF_ext/dt). Every output's in the linear model; in the nonlinear one those affine in the
    /// state and inputs, the others refused with a reason.
    #[test]
    fn output_derivatives_are_the_rates_of_the_outputs() {
        for hydraulics in [1, 2] {
            let mut m = running(hydraulics);
            let rate = 3.0e5;
            m.set_real(vr("F_ext"), 1.0e3).unwrap();
            m.set_input_derivative(vr("F_ext"), rate).unwrap();
            let dt = m.get_real(vr("signal.sample_step")).unwrap();
            let (t0, delta) = (0.04, 1e-6);
            // To a time a third of a sample past one, minus δ.
            let t = ((t0 / dt).floor() + 2.0 + 1.0 / 3.0) * dt;
            m.do_step(t0, t - delta - t0).unwrap();
            let before = all_outputs(&mut m);
            m.do_step(t - delta, delta).unwrap();
            let now = all_outputs(&mut m);
            let rates: Vec<Result<f64, String>> = OUTPUTS.iter().map(|o| m.output_derivative(vr(o.name()))).collect();
            m.do_step(t, delta).unwrap();
            let after = all_outputs(&mut m);
            for (i, o) in OUTPUTS.iter().enumerate() {
                let fd = (after[i] - before[i]) / (2.0 * delta);
                // Round-off of the differences plus the central difference's error.
                let tol = 1e-9 * now[i].abs() / delta + 1e-5 * fd.abs();
                match (&rates[i], hydraulics, o.rate()) {
                    (Ok(d), _, _) if hydraulics == 1 || o.rate() == Rate::Affine => {
                        assert!((d - fd).abs() <= tol, "hydraulics {hydraulics}: {} rate {d} vs {fd}", o.name())
                    }
                    (Err(e), 2, Rate::Linear) => assert!(e.contains("hydraulics = 1") && e.contains("table.v"), "{e}"),
                    other => panic!("hydraulics {hydraulics}, {}: {other:?}", o.name()),
                }
            }
            if hydraulics == 1 {
                // The feedthrough term matters: without it table.a's rate is off.
                let i = crate::plant::Output::TableA as usize;
                let fd = (after[i] - before[i]) / (2.0 * delta);
                let without = rates[i].as_ref().unwrap() - rate / m.get_real(vr("m2")).unwrap();
                assert!((without - fd).abs() > 100.0 * (1e-9 * now[i].abs() / delta + 1e-5 * fd.abs()));
            }
            let e = m.output_derivative(vr("lower.F_peak")).unwrap_err();
            assert!(e.contains("running peak"), "{e}");
        }
    }

    /// The derivative is part of the FMU state: a ramp saved (serialised) mid-way continues in a
    /// fresh instance bit for bit, and a reset model is held again.
    #[test]
    fn an_input_ramp_survives_serialisation() {
        for hydraulics in [1, 2] {
            let mut m = running(hydraulics);
            m.set_real(vr("F_ext"), 1.0e3).unwrap();
            m.set_input_derivative(vr("F_ext"), 2.0e5).unwrap();
            m.do_step(0.04, 0.0123).unwrap();
            let mut bytes = Vec::new();
            m.serialize(&mut bytes);
            let mut copy = DlstFmu::deserialize(&bytes, None).unwrap();
            assert_eq!(copy.get_real(vr("F_ext")).unwrap(), m.get_real(vr("F_ext")).unwrap());
            let mut t = 0.0523;
            for _ in 0..5 {
                m.do_step(t, 0.011).unwrap();
                copy.do_step(t, 0.011).unwrap();
                t += 0.011;
                assert_eq!(all_outputs(&mut m), all_outputs(&mut copy), "hydraulics {hydraulics}");
            }
            let f = 1.0e3 + 2.0e5 * (t - 0.04);
            assert!((m.get_real(vr("F_ext")).unwrap() - f).abs() < 1e-9 * f, "the input's value now");
        }
    }

    #[test]
    fn non_physical_values_are_refused_at_set_and_leave_the_configuration() {
        let mut m = DlstFmu::new(None);
        let e = m.set_real(vr("m1"), -1.0).unwrap_err();
        assert!(e.contains("m1") && e.contains("positive"), "{e}");
        assert_eq!(m.get_real(vr("m1")).unwrap(), 10_000.0);
        assert!(m.set_integer(vr("layout"), 3).unwrap_err().contains("layout"));
        assert!(m.set_real(vr("signal.compression"), 0.5).unwrap_err().contains("compression"));
        assert!(m.set_integer(vr("hydraulics"), 3).unwrap_err().contains("1 (linear), 2 (nonlinear)"));
        let e = m.set_real(vr("upper.Pr"), 30e6).unwrap_err();
        assert!(e.contains("upper.Pr = 30.00 MPa") && e.contains("0 ≤ Pr < Ps"), "{e}");
        let e = m.set_real(vr("lower.stroke"), -0.1).unwrap_err();
        assert!(e.contains("lower.stroke = -100.0 mm must be positive"), "in engineering units: {e}");
        assert!(m.set_real(vr("hydraulics.h_max"), 0.0).unwrap_err().contains("accepted range"));
    }

    /// Every Enumeration parameter has one Integer mirror, `<name>.code`, made from its table
    /// entry: the same start, the same valid codes, one value.
    #[test]
    fn every_enumeration_has_one_integer_mirror_of_the_same_parameter() {
        let enums: Vec<(u32, &str)> = variables()
            .iter()
            .enumerate()
            .filter(|(_, v)| matches!(v.access, Access::EnumParam { .. }))
            .map(|(i, v)| (i as u32 + 1, v.name.as_str()))
            .collect();
        let names: Vec<&str> = enums.iter().map(|e| e.1).collect();
        assert_eq!(names, ["layout", "strategy", "signal.source", "signal.units", "hydraulics"]);
        for &(of, name) in &enums {
            let mirrors: Vec<u32> = (1..=variables().len() as u32)
                .filter(|&m| matches!(by_vr(m).unwrap().access, Access::Mirror { of: o } if o == of))
                .collect();
            assert_eq!(mirrors, [vr(&format!("{name}.code"))], "{name}");
            let mirror = mirrors[0];
            assert!(DlstFmu::var_info(mirror, VarType::Integer).is_some(), "{name}: an Integer");
            let (_, ty, _, _) = choice_param(of);
            let mut m = DlstFmu::new(None);
            assert_eq!(m.get_integer(mirror), m.get_integer(of), "{name}: start");
            for &(_, code, _) in ty.items {
                m.set_integer(mirror, code).unwrap();
                assert_eq!(m.get_integer(of).unwrap(), code, "{name} set through the mirror");
                m.set_integer(of, code).unwrap();
                assert_eq!(m.get_integer(mirror).unwrap(), code, "{name}.code read back");
            }
            let before = m.get_integer(of).unwrap();
            let bad = ty.items.iter().map(|i| i.1).max().unwrap() + 1;
            let e = m.set_integer(mirror, bad).unwrap_err();
            assert_eq!(e, format!("{name}.code = {bad} is not one of {}", crate::choice::choices(ty.items)));
            assert_eq!(m.get_integer(of).unwrap(), before, "{name}: a refused code sets nothing");
        }
    }

    /// The Enumeration and its mirror cannot disagree silently: both set to different codes is
    /// an error at the end of initialisation naming both; both set to the same code, or either
    /// one alone, or one set again (the last value counts), is a configuration.
    #[test]
    fn an_enumeration_and_its_mirror_set_to_different_codes_is_an_error() {
        let (layout, code) = (vr("layout"), vr("layout.code"));
        let mut m = DlstFmu::new(None);
        m.set_integer(layout, 1).unwrap();
        m.set_integer(code, 2).unwrap();
        let e = m.exit_initialization().unwrap_err();
        assert!(e.contains("layout = 1 (EHST) and layout.code = 2 (DLST) were both set"), "{e}");
        assert!(e.contains("set only one of them"), "{e}");

        for sets in [&[(code, 1)][..], &[(layout, 1), (code, 1)], &[(code, 2), (layout, 1), (code, 1)]] {
            let mut m = DlstFmu::new(None);
            for &(vr, x) in sets {
                m.set_integer(vr, x).unwrap();
            }
            m.exit_initialization().unwrap_or_else(|e| panic!("{sets:?}: {e}"));
            assert_eq!(m.config.params.layout, crate::params::Layout::Ehst, "{sets:?}");
            assert_eq!(m.get_real(vr("upper.omega_h")).unwrap(), 0.0, "{sets:?}: the EHST has no upper loop");
        }
        // Setting the mirror changes the run exactly as setting the Enumeration does.
        let table_a = |set: &[&str]| {
            let mut m = DlstFmu::new(None);
            set.iter().for_each(|name| m.set_integer(vr(name), 2).unwrap());
            m.exit_initialization().unwrap();
            let mut a = Vec::new();
            for k in 0..200 {
                m.do_step(k as f64 * 1e-3, 1e-3).unwrap();
                a.push(m.get_real(vr("table.a")).unwrap());
            }
            a
        };
        let nonlinear = table_a(&["hydraulics"]);
        assert_eq!(table_a(&["hydraulics.code"]), nonlinear);
        assert_eq!(table_a(&["hydraulics.code", "hydraulics"]), nonlinear);
        assert_ne!(table_a(&[]), nonlinear, "the nonlinear model was not chosen");
    }
}
