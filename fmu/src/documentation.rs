//! The FMU's documentation, generated from the variable table so it cannot drift from the model
//! description: `documentation/index.html` in the FMU and `docs/INTERFACE.md` in the repository
//! are the same tables ([`Table`]) written as HTML or as Markdown by one renderer ([`Markup`]).

use crate::Baked;
use dlst::capacity::{CHECKS, WATCHDOG_FACTOR};
use dlst::config::Config;
use dlst::fmi::dlst::DlstFmu;
use dlst::fmi::variables::{choice_param, enumerations, variables, Access, EnumType};
use dlst::fmi::Model;
use dlst::plant::{Rate, OUTPUTS};
use dlst::signal::{Parts, BUTTERWORTH_ORDER};
use model_description::format_f64;

/// The schematic of the two layouts (`scripts/schematic.py`), shipped in the FMU's documentation.
pub const SCHEMATIC: &[u8] = include_bytes!("../../docs/figures/schematic.png");

/// Where the schematic goes inside `documentation/` (the path docs/MODEL.md uses, too).
pub const SCHEMATIC_PATH: &str = "figures/schematic.png";

/// One cell of a table: prose, or a name/value set in code type.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    Text(String),
    Code(String),
}

/// A table: its header and its rows of cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub header: &'static [&'static str],
    pub rows: Vec<Vec<Cell>>,
}

/// The two syntaxes the tables are written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Markup {
    Html,
    Markdown,
}

impl Markup {
    fn escape(self, s: &str) -> String {
        match self {
            Markup::Html => s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;"),
            // A `|` would end the cell (also inside code), `*` start emphasis, `<` an HTML tag.
            Markup::Markdown => s.replace('\\', "\\\\").replace('|', "\\|").replace('*', "\\*").replace('<', "&lt;"),
        }
    }

    fn cell(self, c: &Cell) -> String {
        match (self, c) {
            (_, Cell::Text(t)) => self.escape(t),
            (Markup::Html, Cell::Code(t)) => format!("<code>{}</code>", self.escape(t)),
            (Markup::Markdown, Cell::Code(t)) => format!("`{}`", t.replace('|', "\\|")),
        }
    }

    /// `table` in this syntax.
    pub fn table(self, table: &Table) -> String {
        let rows = table.rows.iter().map(|r| r.iter().map(|c| self.cell(c)).collect::<Vec<_>>());
        match self {
            Markup::Html => {
                let mut out = String::from("<table><tr>");
                table.header.iter().for_each(|h| out.push_str(&format!("<th>{}</th>", self.escape(h))));
                out.push_str("</tr>\n");
                for r in rows {
                    out.push_str("<tr>");
                    r.iter().for_each(|c| out.push_str(&format!("<td>{c}</td>")));
                    out.push_str("</tr>\n");
                }
                out.push_str("</table>");
                out
            }
            Markup::Markdown => {
                let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
                let mut out = line(table.header.iter().map(|h| self.escape(h)).collect());
                out.push_str(&line(table.header.iter().map(|_| "---".to_string()).collect()));
                rows.for_each(|r| out.push_str(&line(r)));
                out
            }
        }
    }
}

/// Code `v` of Enumeration type `ty` as "2 (DLST)".
fn item_text(v: i32, ty: &EnumType) -> String {
    let item = ty.items.iter().find(|(_, value, _)| *value == v).map_or("", |(name, _, _)| name);
    format!("{v} ({item})")
}

/// The default of a parameter as text, read through the FMU model itself.
fn default_text(vr: u32, access: &Access, model: &mut DlstFmu) -> String {
    match access {
        Access::RealParam { .. } => model.get_real(vr).ok().and_then(format_f64).unwrap_or_default(),
        Access::EnumParam { ty, .. } => item_text(model.get_integer(vr).unwrap_or_default(), ty),
        Access::Mirror { of } => item_text(model.get_integer(vr).unwrap_or_default(), &choice_param(*of).1),
        Access::BoolParam { .. } => model.get_boolean(vr).map(|v| v.to_string()).unwrap_or_default(),
        Access::IntParam { .. } => model.get_integer(vr).map(|v| v.to_string()).unwrap_or_default(),
        Access::StringParam { .. } => format!("\"{}\"", model.get_string(vr).unwrap_or_default()),
        Access::Input(_) => "0".into(),
        _ => String::new(),
    }
}

/// Every variable: name, value reference, causality, unit, default, description. `baked` names
/// a record baked into the FMU's resources (the default of `signal.file`); `start` holds the
/// baked start values, marked as such.
pub fn variable_table(baked: Option<&str>, start: &Baked) -> Table {
    let mut model = DlstFmu::with_defaults(start.defaults.clone());
    let rows = variables()
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let vr = i as u32 + 1;
            let default = match (&v.access, baked) {
                (Access::StringParam { .. }, Some(b)) if v.name == "signal.file" => {
                    format!("\"{b}\" (baked into resources/)")
                }
                _ if start.names.contains(&v.name) => {
                    format!("{} (baked)", default_text(vr, &v.access, &mut model))
                }
                _ => default_text(vr, &v.access, &mut model),
            };
            vec![
                Cell::Code(v.name.clone()),
                Cell::Text(vr.to_string()),
                Cell::Text(format!("{:?}", v.causality())),
                Cell::Text(v.unit.to_string()),
                Cell::Text(default),
                Cell::Text(v.description.clone()),
            ]
        })
        .collect();
    Table { header: &["name", "value reference", "causality", "unit", "default", "description"], rows }
}

/// The items of every Enumeration type.
pub fn enumeration_table() -> Table {
    let rows = enumerations()
        .iter()
        .flat_map(|t| {
            t.items.iter().map(|&(item, code, description)| {
                vec![
                    Cell::Code(t.name.to_string()),
                    Cell::Text(code.to_string()),
                    Cell::Code(item.to_string()),
                    Cell::Text(description.to_string()),
                ]
            })
        })
        .collect();
    Table { header: &["type", "code", "item", "meaning"], rows }
}

/// The capacity checks: quantity, capacity, running-peak output.
pub fn check_table() -> Table {
    let rows = CHECKS
        .iter()
        .map(|c| {
            vec![
                Cell::Text(c.what.to_string()),
                Cell::Code(c.capacity_name.to_string()),
                Cell::Code(c.peak_name.to_string()),
            ]
        })
        .collect();
    Table { header: &["checked quantity", "capacity", "running-peak output"], rows }
}

/// Which outputs `fmi2GetRealOutputDerivatives` gives, per servo model (the outputs table's
/// [`Rate`]); the running peaks have none.
pub fn derivative_table() -> Table {
    let mut rows: Vec<Vec<Cell>> = OUTPUTS
        .iter()
        .map(|o| {
            let nonlinear = match o.rate() {
                Rate::Affine => "exact",
                Rate::Linear => "fmi2Error (nonlinear in the state)",
            };
            vec![Cell::Code(o.name().to_string()), Cell::Text("exact".into()), Cell::Text(nonlinear.into())]
        })
        .collect();
    let peaks: Vec<String> = CHECKS.iter().map(|c| c.peak_name.to_string()).collect();
    let none = || Cell::Text("fmi2Error (a running peak)".into());
    rows.push(vec![Cell::Code(peaks.join(", ")), none(), none()]);
    Table { header: &["output", "first derivative, hydraulics = 1 (linear)", "hydraulics = 2 (nonlinear)"], rows }
}

/// How a master uses the input and output derivatives (the same text in both documents).
const DERIVATIVES_TEXT: &str = "The FMU declares `canInterpolateInputs=\"true\"` and \
     `maxOutputDerivativeOrder=\"1\"`. `fmi2SetRealInputDerivatives` with order 1 gives the rate of `F_ext` or \
     `a_in` at the current communication point: the input is then the ramp `u + du/dt·(t − t_n)` from that \
     point, until it is set again. The linear model integrates the ramp exactly (one step equals many steps \
     re-set on the ramp, to round-off); the nonlinear one evaluates it at its RK4 stages. A value set at a later \
     communication point without a new derivative is held again (zero-order hold), in whichever order value \
     and derivative are set at one point; a derivative of 0 is the hold itself. Orders other than 1, \
     non-inputs and non-finite values are refused with `fmi2Error`. Value and derivative belong to the FMU \
     state (saved, restored, serialised); `fmi2Reset` clears them. `fmi2GetRealOutputDerivatives` with \
     order 1 gives the time derivative of an output at the current time, along the trajectory ahead (the \
     record's segment ahead, the inputs' ramps; e.g. `table.a`'s includes ∂table.a/∂F_ext · dF_ext/dt), \
     exactly from the state equations where the table below says so:";

/// `docs/INTERFACE.md`: the FMU's variables, enumerations and capacity checks (the built-in
/// defaults, no baked record).
pub fn interface_markdown() -> String {
    let md = Markup::Markdown;
    format!(
        "# DLST.fmu interface\n\n\
         <!-- Generated from src/fmi/variables.rs by the packager (fmu/src/documentation.rs); do not edit. \
         Regenerate with `DLST_UPDATE_GOLDEN=1 cargo test --release -p dlst-fmu --test documentation`. -->\n\n\
         Every variable of `DLST.fmu` (FMI 2.0 Co-Simulation, version {version}), as its `modelDescription.xml` \
         declares them and its `documentation/index.html` lists them. Units are SI; times and frequencies are \
         table time ([MODEL.md](MODEL.md) §4). Parameters are set before `fmi2ExitInitializationMode` (or after \
         `fmi2Reset`); calculated parameters are available from initialisation mode on; inputs are held over a \
         communication step unless their derivatives are set (below). Value references never move: new variables are appended. The model behind the \
         names is [MODEL.md](MODEL.md); the sections cited in the descriptions are its sections.\n\n\
         ## Enumerations\n\n{enums}\n\
         Each Enumeration parameter `NAME` also has an Integer mirror `NAME.code` (appended at the end of the \
         table), for importers that do not handle Enumeration variables: libcosim (libcosimpy) drops them from \
         its model description, its system-structure files included. The mirror is the same parameter under \
         an Integer type: the same default, the same valid codes (any other is refused with the list), and a \
         read of either gives the value set last. Set one of the two; both set to different codes is an \
         `fmi2Error` at `fmi2ExitInitializationMode` naming both, since one of them would be ignored.\n\n\
         ## Variables\n\n{vars}\n\
         ## Capacity checks\n\n\
         At every record sample a step passes (and, when streaming, at every communication point) the FMU \
         updates the running peak of each quantity and warns once when it first exceeds the capacity \
         ([MODEL.md](MODEL.md) §6), so the peaks are the same for any communication step. The linear model goes \
         on past a capacity; the nonlinear one (`hydraulics` = 2, [MODEL.md](MODEL.md) §10) saturates there \
         and the warning says which limit was reached.\n\n{checks}\n\
         ## Input and output derivatives\n\n{derivatives_text}\n\n{derivatives}",
        version = env!("CARGO_PKG_VERSION"),
        enums = md.table(&enumeration_table()),
        vars = md.table(&variable_table(None, &Baked::default())),
        checks = md.table(&check_table()),
        derivatives_text = DERIVATIVES_TEXT,
        derivatives = md.table(&derivative_table()),
    )
}

/// [`DERIVATIVES_TEXT`] in HTML: `code` spans for the backquotes.
fn derivatives_html() -> String {
    let escaped = Markup::Html.escape(DERIVATIVES_TEXT);
    escaped
        .split('`')
        .enumerate()
        .map(|(i, part)| if i % 2 == 1 { format!("<code>{part}</code>") } else { part.into() })
        .collect()
}

/// The files of the FMU's `documentation/` folder, as `(path inside documentation/, bytes)`;
/// `baked` names a record baked into the FMU's resources, `start` holds the baked start values.
pub fn files(baked: Option<&str>, start: &Baked) -> Vec<(String, Vec<u8>)> {
    vec![("index.html".into(), index(baked, start).into_bytes()), (SCHEMATIC_PATH.into(), SCHEMATIC.to_vec())]
}

/// The page; `baked` names a record baked into the FMU's resources, `start` holds the baked
/// start values.
pub fn index(baked: Option<&str>, start: &Baked) -> String {
    let html = Markup::Html;
    let defaults = Config::default();
    let excitation = match baked {
        Some(b) => format!("the record <code>{}</code> baked into <code>resources/</code>", html.escape(b)),
        None => "a built-in synthetic Kanai–Tajimi accelerogram generated by the model's own code".into(),
    };
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>DLST FMU {version}</title>
<style>body{{font-family:sans-serif;max-width:72em;margin:2em auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:0.2em 0.5em;text-align:left}}pre{{background:#f6f6f6;padding:0.5em}}img{{max-width:100%}}</style>
</head><body>
<h1>DLST — double-layer shaking table, FMI 2.0 Co-Simulation (version {version})</h1>
<p>A model of the double-layer shaking table (DLST) of Pan, Guo, Kang, Wang &amp; Han (2022) and of a
conventional electrohydraulic shaking table (EHST): a long-stroke lower table makes the large,
low-frequency motion; a short-stroke upper table on an isolation layer adds the high-frequency motion.
Each table has an electrohydraulic servo system (servo valve, actuator) and a three-variable
controller (signal generator, feedforward, feedback) whose gains are designed by pole placement when
initialisation ends. The full model document is <code>docs/MODEL.md</code> of the source repository;
the variable descriptions cite its sections ("docs/MODEL.md §n"). Below is its summary.</p>
<p><img src="{schematic}" alt="Schematic of the DLST and the EHST"></p>
<h2>Model summary</h2>
<p><b>Tables (§1).</b> <code>layout</code> = 2 (DLST): the lower table <code>m1</code> is driven from the
reaction wall by the lower actuator; the upper table with the rigid specimen, <code>m2</code>, rides on an
isolation layer (<code>isolation.k</code>, damping ratio <code>isolation.zeta</code>) and is driven by the upper
actuator, which sits on the lower table. <code>layout</code> = 1 (EHST): one table of mass
<code>m1 + m2</code> driven by the lower actuator. +x is the actuators' push direction; displacements are
absolute.</p>
<pre>DLST:  m1·a1 = F1 − F2 + F_iso,   m2·a2 = F2 − F_iso + F_ext,   F_iso = k_iso·(u2 − u1) + c_iso·(v2 − v1)
EHST:  (m1 + m2)·a1 = F1 + F_ext                                  c_iso = 2·ζ_iso·sqrt(k_iso·m2)</pre>
<p><b>Servo system (§2), per actuator</b>, linear (<code>hydraulics</code> = 1, the default): a
second-order valve, linearised flow, oil compressibility (<code>y'</code> is the piston velocity relative to its cylinder: <code>v1</code>, or
<code>v2 − v1</code> for the upper actuator).</p>
<pre>xv'' + 2·ζv·ωv·xv' + ωv²·xv = Kv·ωv²·I      QL = Kq·xv − Kce·PL      (Vt/(4·βe))·PL' = QL − A·y'      F = A·PL</pre>
<p><b>Nonlinear servo-hydraulics (§10)</b>, <code>hydraulics</code> = 2: per actuator the two chamber
pressures <code>*.Pa</code>, <code>*.Pb</code> with volumes that change with the piston's position, the
orifice (square-root) flow law of a critically centred four-way valve between the supply pressure
<code>*.Ps</code> and the return pressure <code>*.Pr</code>, the flow saturating at the fully open spool
(|xv| = 1), no pressure below 0 Pa (cavitation), end cushions beyond ±<code>*.stroke</code>
(<code>*.stop.k</code>, <code>*.stop.zeta</code>) and seal friction (<code>*.friction.Fc</code>,
<code>*.friction.b</code>). The controllers are designed from the linear parameters as in the linear
model. Linearised at rest it is the linear model; at a small amplitude the two agree, at the limits the
table saturates as a real one does: force at <code>A·(Ps − Pr)</code>, velocity at <code>Kq/A</code>, the
piston on its cushion at the stroke.</p>
<p><b>Three-variable control (§3).</b> A signal generator <code>d_r = a / (s² + 2ζ0ω0·s + ω0²)</code>
(<code>tvc.f0</code>, <code>tvc.zeta0</code>) gives consistent reference displacement, velocity and
acceleration; the command is <code>I = Kdff·d_r + Kvff·v_r + Kaff·a_r − (Kdfb·y + Kvfb·y' + Kafb·y'')</code>.
The feedback gains place the poles of each loop, designed for a pure mass (EHST <code>m1 + m2</code>, DLST
lower <code>m1</code>, upper <code>m2</code>, or <code>*.designMass</code>), at a dominant pair
(<code>tvc.omega_a</code>, <code>tvc.zeta_a</code>), a second pair (<code>tvc.zeta_b</code>; its frequency
<code>*.omega_b</code> follows from the plant) and a real pole <code>*.omega_c</code>; the feedforward gains
make the tracking exact at low frequency. An infeasible design is refused; the coupled loop's stability
is reported in <code>closedLoop.stable</code>.</p>
<p><b>Reference (§4).</b> The record is scaled to its peak acceleration <code>signal.pga</code>, compressed
in time <code>signal.compression</code> times (the samples are kept, their spacing divided) and split by FFT
at <code>signal.f_split</code> into <code>ref.a_low</code> and <code>ref.a_high</code> (record mode), or split by
a causal {BUTTERWORTH_ORDER}th-order Butterworth low-pass when it is streamed through <code>a_in</code>
(<code>signal.source = input</code>). Between samples it is linear; after the record it is zero.
In record mode the instance keeps the scaled record and its high part in single precision ({bytes} bytes
per sample, {bytes} MiB for 2<sup>20</sup> samples); the low part is the record minus the high part, so
the two add up to the record. The rounding is shaped (the last two errors fed back along the record) so
that it does not accumulate in the displacements, which integrate the reference twice: against the exact
model, outputs differ by &lt; 10<sup>−7</sup> of their size (relative L2, Taft; table displacements
&lt; 10<sup>−9</sup>).</p>
<p><b>Table time and prototype time.</b> The FMU's time is <em>table time</em>: a record compressed
<code>c</code> times lasts <code>c</code> times less, its frequencies are <code>c</code> times higher and, at the same
accelerations, its displacements about <code>c²</code> times smaller. This is the similitude of a 1:c² scale
model tested at equal acceleration (prototype time = c × table time). The defaults
(<code>signal.pga</code> = {pga} m/s², <code>signal.compression</code> = {c}) play the records at one test level
and compressed, as in the paper: uncompressed, Taft needs more than the lower actuator's stroke and has
little for the upper table above <code>signal.f_split</code>. <b>To run a record as recorded</b>, set
<code>signal.pga</code> = 0 and <code>signal.compression</code> = 1, and stop at <code>signal.duration</code>.</p>
<p><b>Strategies (§5).</b> The DLST lower table tracks <code>ref.a_low</code>. Strategy 1: the upper table
tracks the whole reference with feedback on its absolute motion (with <code>baseCompensation</code>, the
feedforward acts on the reference relative to the lower table). Strategy 2: the upper table tracks
<code>ref.a_high</code> with feedback on its motion relative to the lower table.</p>
<p><b>Numerics (§9).</b> The linear model's loop is integrated exactly between record samples (matrix
exponential, first-order hold); the nonlinear model with an exponential Runge–Kutta method (fourth
order) on a grid fixed by the record (each sample step cut into equal steps of at most
<code>hydraulics.h_max</code>). In both, results do not depend on the communication step.</p>
<p>Default excitation: {excitation}, scaled to <code>signal.pga</code> = {pga} m/s² and compressed
<code>signal.compression</code> = {c} times.</p>
<h2>Coupling</h2>
<p><code>F_ext</code> is the force an external specimen model exerts on the table that carries the specimen
(+x = actuator push direction); <code>table.u/v/a</code> is that table's absolute motion (the DLST's upper
table, the EHST's table). Inputs are held over a communication step (zero-order hold) from the value set
before <code>fmi2DoStep</code>, or ramps when their derivatives are set (below); the record reference is interpolated linearly between its samples and
integrated exactly, so results do not depend on the communication step.</p>
<p><code>table.a</code> responds to <code>F_ext</code> within the same communication point
(∂table.a/∂F_ext = 1/m2 for the DLST, 1/(m1 + m2) for the EHST): set <code>F_ext</code> before reading it.
<code>ModelStructure</code> lists, for every output, the inputs it so depends on, and
<code>fmi2GetDirectionalDerivative</code> gives these derivatives exactly. Inputs may be set from
instantiation on (their start values).</p>
<h2>Input and output derivatives</h2>
<p>{derivatives_text}</p>
{derivatives}
<h2>Iterated drives</h2>
<p>Labs play an iterated <em>drive</em> rather than the record: <code>dlst iterate</code> identifies the
table from a noise run and corrects the drive until the table reproduces the target, then writes it as a
two-column record (time s, acceleration m/s², table time, already scaled and compressed). Play it with
<code>signal.file</code> = the drive file, <code>signal.pga</code> = 0 and <code>signal.compression</code> = 1;
<code>ref.a</code> is then the drive, not the target, and <code>table.a</code> the motion the iteration
achieved.</p>
<h2>Capacity checks and watchdog</h2>
<p>At every record sample a step passes (when streaming, at every communication point) the FMU
updates the running peak of each quantity below, so the peaks are the same for any communication
step, and logs a warning (status <code>fmi2Warning</code>) the first time it exceeds the actuator's
capacity, once per instance (also across <code>fmi2SetFMUstate</code> rollbacks, which restore the
peaks of the restored time). The linear model goes on, so the run shows how far beyond its capacity
the table was asked to go; the nonlinear one (<code>hydraulics</code> = 2) saturates there, and the
warning names the limit reached.</p>
{checks}
<p>Watchdog: if a state becomes non-finite, or a displacement or pressure exceeds {WATCHDOG_FACTOR} × its stroke or supply
pressure (an unstable parameter set — see <code>closedLoop.stable</code> — or, with a stable table, an
unstable coupling with the specimen model through <code>F_ext</code>: use a smaller step or an
iterative/Jacobian scheme), <code>fmi2DoStep</code> returns <code>fmi2Discard</code> naming the quantity
and the cause, never garbage outputs: the step is undone, the instance stays at the step's start
(<code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code>), its outputs are those of that time, and
<code>fmi2GetBooleanStatus(fmi2Terminated)</code> is true, so the importer ends the run keeping its results
(or sets an earlier FMU state, or resets).</p>
<h2>Saved FMU states</h2>
<p>A serialised state (<code>fmi2SerializeFMUstate</code>) holds the parameters, the dynamic state and a
fingerprint of the record (sample count, step, content hash), not the record itself, so that it stays
under a kilobyte. <code>fmi2DeSerializeFMUstate</code> reads <code>signal.file</code> again and returns
<code>fmi2Error</code>, naming the file, if it no longer holds the record the state was saved with; keep
the record file where it was to restore a state. A streamed run (<code>signal.source</code> = input)
needs no file. A state that was changed, cut or damaged after it was written is refused by its
checksum.</p>
<h2>Enumerations</h2>
{enums}
<h2>Variables</h2>
{vars}
<p>Parameter defaults are the reconstruction of the paper's Table 1 (docs/MODEL.md §7). Calculated parameters
(the TVC design, <code>closedLoop.stable</code>) are available once the parameters are set, from
initialisation mode on. Licence: MIT OR Apache-2.0.</p>
</body></html>
"#,
        version = env!("CARGO_PKG_VERSION"),
        schematic = SCHEMATIC_PATH,
        bytes = Parts::BYTES_PER_SAMPLE,
        pga = defaults.signal.pga,
        c = defaults.signal.compression,
        checks = html.table(&check_table()),
        enums = html.table(&enumeration_table()),
        vars = html.table(&variable_table(baked, start)),
        derivatives_text = derivatives_html(),
        derivatives = html.table(&derivative_table()),
    )
}
