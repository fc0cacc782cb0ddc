//! One tidy row of metrics per run (the CSV of `dlst cases` and `dlst run --metrics-csv`), the
//! outcome of a run, and number formatting.

use dlst::case::{run_case, ActuatorDemand, CaseError, CaseResult, Metrics, Spectra};
use dlst::config::Config;
use dlst::design::DesignError;
use dlst::metrics::peak;
use dlst::params::{HydraulicsModel, Layout, Params, Strategy};
use dlst::plant::Output;
use dlst::records::Record;
use nalgebra::Complex;
use std::fmt::Write as _;

/// The four control variants of `dlst cases` (docs/MODEL.md §1, §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    Ehst,
    S1,
    S1NoBc,
    S2,
}

pub const VARIANTS: [Variant; 4] = [Variant::S1, Variant::S1NoBc, Variant::S2, Variant::Ehst];

impl Variant {
    pub fn name(self) -> &'static str {
        match self {
            Variant::Ehst => "ehst",
            Variant::S1 => "s1",
            Variant::S1NoBc => "s1-nobc",
            Variant::S2 => "s2",
        }
    }

    pub fn parse(text: &str) -> Option<Variant> {
        VARIANTS.into_iter().find(|v| v.name().eq_ignore_ascii_case(text.trim()))
    }

    /// The variant a parameter set is.
    pub fn of(p: &Params) -> Variant {
        match (p.layout, p.strategy, p.base_compensation) {
            (Layout::Ehst, _, _) => Variant::Ehst,
            (Layout::Dlst, Strategy::One, true) => Variant::S1,
            (Layout::Dlst, Strategy::One, false) => Variant::S1NoBc,
            (Layout::Dlst, Strategy::Two, _) => Variant::S2,
        }
    }

    pub fn apply(self, p: &mut Params) {
        match self {
            Variant::Ehst => p.layout = Layout::Ehst,
            Variant::S1 => {
                p.layout = Layout::Dlst;
                p.strategy = Strategy::One;
                p.base_compensation = true;
            }
            Variant::S1NoBc => {
                p.layout = Layout::Dlst;
                p.strategy = Strategy::One;
                p.base_compensation = false;
            }
            Variant::S2 => {
                p.layout = Layout::Dlst;
                p.strategy = Strategy::Two;
            }
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            Variant::Ehst => "EHST (conventional single table)",
            Variant::S1 => "DLST, strategy 1, base compensation on",
            Variant::S1NoBc => "DLST, strategy 1, base compensation off",
            Variant::S2 => "DLST, strategy 2",
        }
    }
}

/// How a run ended.
#[derive(Clone, Debug)]
pub enum Outcome {
    Ok {
        metrics: Box<Metrics>,
        /// The response spectra of table.a and ref.a.
        spectra: Box<Spectra>,
        max_u2: Option<f64>,
        max_real_part: f64,
        dominant: Complex<f64>,
    },
    /// The coupled closed loop has an eigenvalue with a non-negative real part.
    Unstable { eigenvalue: Complex<f64> },
    /// The TVC design has no feasible ωb, ωc.
    Infeasible { message: String },
    /// Any other model error (non-physical parameter, signal, eigenvalue solver).
    Error { message: String },
}

impl Outcome {
    pub fn status(&self) -> &'static str {
        match self {
            Outcome::Ok { metrics, .. } if !metrics.over_capacity().is_empty() => "over-capacity",
            Outcome::Ok { .. } => "ok",
            Outcome::Unstable { .. } => "unstable",
            Outcome::Infeasible { .. } => "infeasible",
            Outcome::Error { .. } => "error",
        }
    }

    /// Why a run has no metrics, or what it exceeded (`model` says what the table does there).
    pub fn message(&self, model: HydraulicsModel) -> String {
        match self {
            Outcome::Ok { metrics, .. } => over_capacity_text(metrics, model).unwrap_or_default(),
            Outcome::Unstable { eigenvalue } => CaseError::Unstable { eigenvalue: *eigenvalue }.to_string(),
            Outcome::Infeasible { message } | Outcome::Error { message } => message.clone(),
        }
    }
}

/// What a run exceeded, if anything: "exceeds lower.stroke 312.0 mm of 250.0 mm (124.8 %), …",
/// and what the `model` did there.
pub fn over_capacity_text(m: &Metrics, model: HydraulicsModel) -> Option<String> {
    let over = m.over_capacity();
    let list: Vec<String> = over.iter().map(ToString::to_string).collect();
    let beyond = match model {
        HydraulicsModel::Linear => "the linear model runs on, a real actuator would not",
        HydraulicsModel::Nonlinear => "the nonlinear table saturates there",
    };
    (!over.is_empty())
        .then(|| format!("exceeds {}: {beyond}; lower signal.pga or raise signal.compression", list.join(", ")))
}

/// The eigenvalue with the largest real part.
pub fn dominant(eigenvalues: &[Complex<f64>]) -> Complex<f64> {
    eigenvalues
        .iter()
        .copied()
        .max_by(|a, b| a.re.total_cmp(&b.re).then(a.im.abs().total_cmp(&b.im.abs())))
        .unwrap_or(Complex::new(f64::NAN, 0.0))
}

/// Runs one case and classifies the result.
pub fn run(config: &Config, record: &Record) -> (Outcome, Option<CaseResult>) {
    classify(config, run_case(&config.params, &config.signal, record))
}

/// How a run of `config` ended, and its full result if it has one.
pub fn classify(config: &Config, result: Result<CaseResult, CaseError>) -> (Outcome, Option<CaseResult>) {
    match result {
        Ok(r) => {
            let d = dominant(&r.eigenvalues);
            let max_u2 = (config.params.layout == Layout::Dlst).then(|| peak(&r.series(Output::UpperU)));
            let (metrics, spectra) = (Box::new(r.metrics.clone()), Box::new(r.spectra()));
            (Outcome::Ok { metrics, spectra, max_u2, max_real_part: d.re, dominant: d }, Some(r))
        }
        Err(CaseError::Unstable { eigenvalue }) => (Outcome::Unstable { eigenvalue }, None),
        Err(CaseError::Design(e @ DesignError::Infeasible { .. })) => {
            (Outcome::Infeasible { message: e.to_string() }, None)
        }
        Err(e) => (Outcome::Error { message: e.to_string() }, None),
    }
}

/// One row of the metrics CSV.
#[derive(Clone, Debug)]
pub struct Row {
    /// Case number of docs/MODEL.md §8, if the run is one.
    pub case: Option<u32>,
    pub record: String,
    pub config: Config,
    /// `m2/m1` and `k_iso/k0` as the case defines them.
    pub mass_ratio: f64,
    pub k_ratio: f64,
    /// Reference samples, table-time step (s) and duration (s).
    pub samples: usize,
    pub dt: f64,
    pub outcome: Outcome,
}

type Column = (&'static str, &'static str, fn(&Row) -> Option<String>);

/// A number as CSV text: shortest round-trip digits, plain for moderate magnitudes and in
/// exponent form otherwise (Rust's `{}` never uses an exponent: 1e-300 would be 300 digits).
pub fn csv_num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn num(x: f64) -> Option<String> {
    Some(csv_num(x))
}

fn metric(r: &Row, f: impl Fn(&Metrics) -> Option<f64>) -> Option<String> {
    match &r.outcome {
        Outcome::Ok { metrics, .. } => f(metrics).map(csv_num),
        _ => None,
    }
}

fn lower(r: &Row, f: fn(&ActuatorDemand) -> f64) -> Option<String> {
    metric(r, |m| Some(f(&m.lower)))
}

fn upper(r: &Row, f: fn(&ActuatorDemand) -> f64) -> Option<String> {
    metric(r, |m| m.upper.as_ref().map(f))
}

/// The CSV columns: name, unit / meaning, value. Metrics are empty unless `status` is `ok` or
/// `over-capacity`.
pub const COLUMNS: &[Column] = &[
    ("case", "case number of docs/MODEL.md §8 (empty for a custom run)", |r| r.case.map(|c| c.to_string())),
    ("record", "record short name or path", |r| Some(r.record.clone())),
    ("variant", "ehst, s1, s1-nobc or s2", |r| Some(Variant::of(&r.config.params).name().to_string())),
    ("layout", "1 EHST, 2 DLST", |r| Some((r.config.params.layout as i32).to_string())),
    ("strategy", "1 or 2", |r| Some((r.config.params.strategy as i32).to_string())),
    ("base_compensation", "true/false", |r| Some(r.config.params.base_compensation.to_string())),
    ("hydraulics", "linear (docs/MODEL.md §2) or nonlinear (§10)", |r| {
        Some(dlst::choice::Choice::item_name(r.config.params.hydraulics).to_string())
    }),
    ("m1", "kg", |r| num(r.config.params.m1)),
    ("m2", "kg", |r| num(r.config.params.m2)),
    ("mass_ratio", "m2/m1", |r| num(r.mass_ratio)),
    ("isolation_k", "N/m", |r| num(r.config.params.isolation.k)),
    ("k_ratio", "isolation.k/k0", |r| num(r.k_ratio)),
    ("compression", "time compression ratio c", |r| num(r.config.signal.compression)),
    ("pga", "m/s2", |r| num(r.config.signal.pga)),
    ("f_split", "Hz", |r| num(r.config.signal.f_split)),
    ("samples", "reference samples N", |r| Some(r.samples.to_string())),
    ("dt", "s, table-time sample step", |r| num(r.dt)),
    ("duration", "s, table time", |r| num(r.samples as f64 * r.dt)),
    ("status", "ok; over-capacity (metrics given, a capacity exceeded: see message); unstable, infeasible or error", |r| {
        Some(r.outcome.status().to_string())
    }),
    ("E_table", "frequency-domain error of the specimen table vs ref.a (fraction)", |r| metric(r, |m| Some(m.e_table))),
    ("E_lower", "frequency-domain error of the DLST lower table vs ref.a_low (fraction)", |r| metric(r, |m| m.e_lower)),
    ("NRMSE_table", "time-domain normalised RMS error vs ref.a (fraction)", |r| metric(r, |m| Some(m.nrmse_table))),
    ("NRMSE_lower", "lower table vs ref.a_low (fraction)", |r| metric(r, |m| m.nrmse_lower)),
    ("peak_error_table", "m/s2, max|table.a - ref.a|", |r| metric(r, |m| Some(m.peak_error_table))),
    ("max_u1", "m, max|lower.u| (the EHST table)", |r| metric(r, |m| Some(m.max_u_lower))),
    ("max_u2", "m, max|upper.u| (DLST)", |r| match &r.outcome {
        Outcome::Ok { max_u2, .. } => max_u2.map(csv_num),
        _ => None,
    }),
    ("max_rel", "m, max|upper.u - lower.u| (DLST)", |r| metric(r, |m| m.max_relative)),
    ("lower_stroke", "m, peak lower piston displacement", |r| lower(r, |d| d.stroke)),
    ("lower_stroke_cap", "m, lower.stroke", |r| lower(r, |d| d.stroke_capacity)),
    ("lower_force", "N, peak |lower.F|", |r| lower(r, |d| d.force)),
    ("lower_force_cap", "N, lower.A*(lower.Ps - lower.Pr)", |r| lower(r, |d| d.force_capacity)),
    ("lower_flow", "m3/s, peak |lower.Q|", |r| lower(r, |d| d.flow)),
    ("lower_flow_cap", "m3/s, lower.Kq", |r| lower(r, |d| d.flow_capacity)),
    ("lower_spool", "peak |lower.xv| (1 = fully open)", |r| lower(r, |d| d.spool)),
    ("lower_pressure", "Pa, peak chamber pressure max(lower.Pa, lower.Pb)", |r| lower(r, |d| d.pressure)),
    ("lower_pressure_cap", "Pa, lower.Ps", |r| lower(r, |d| d.pressure_capacity)),
    ("upper_stroke", "m, peak |relative.u|", |r| upper(r, |d| d.stroke)),
    ("upper_stroke_cap", "m, upper.stroke", |r| upper(r, |d| d.stroke_capacity)),
    ("upper_force", "N, peak |upper.F|", |r| upper(r, |d| d.force)),
    ("upper_force_cap", "N, upper.A*(upper.Ps - upper.Pr)", |r| upper(r, |d| d.force_capacity)),
    ("upper_flow", "m3/s, peak |upper.Q|", |r| upper(r, |d| d.flow)),
    ("upper_flow_cap", "m3/s, upper.Kq", |r| upper(r, |d| d.flow_capacity)),
    ("upper_spool", "peak |upper.xv|", |r| upper(r, |d| d.spool)),
    ("upper_pressure", "Pa, peak chamber pressure max(upper.Pa, upper.Pb)", |r| upper(r, |d| d.pressure)),
    ("upper_pressure_cap", "Pa, upper.Ps", |r| upper(r, |d| d.pressure_capacity)),
    ("delay_table", "s, delay of the specimen table: lag of the cross-correlation peak of table.a vs ref.a", |r| {
        metric(r, |m| Some(m.lab.delay))
    }),
    ("NRMSE_aligned_table", "NRMSE of table.a moved back by delay_table vs ref.a (fraction)", |r| {
        metric(r, |m| Some(m.lab.aligned_nrmse))
    }),
    ("correlation_table", "correlation coefficient of table.a and ref.a", |r| metric(r, |m| Some(m.lab.correlation))),
    ("pga_error_table", "(max|table.a| - max|ref.a|)/max|ref.a| (fraction)", |r| metric(r, |m| Some(m.lab.pga_error))),
    (
        "spectrum_share_table",
        "share of the periods 0.01-5 s (table time) where the 5 %-damped response spectrum of table.a is within +-10 % of ref.a's",
        |r| match &r.outcome {
            Outcome::Ok { spectra, .. } => num(spectra.share()),
            _ => None,
        },
    ),
    ("max_real_part", "1/s, largest real part of the coupled closed-loop eigenvalues", |r| match &r.outcome {
        Outcome::Ok { max_real_part, .. } => num(*max_real_part),
        Outcome::Unstable { eigenvalue } => num(eigenvalue.re),
        _ => None,
    }),
    ("eigenvalue_im", "rad/s, imaginary part of that eigenvalue", |r| match &r.outcome {
        Outcome::Ok { dominant, .. } => num(dominant.im.abs()),
        Outcome::Unstable { eigenvalue } => num(eigenvalue.im.abs()),
        _ => None,
    }),
    ("message", "why a run has no metrics, or what an over-capacity run exceeded", |r| Some(r.outcome.message(r.config.params.hydraulics))),
];

/// CSV header line.
pub fn header() -> String {
    COLUMNS.iter().map(|c| c.0).collect::<Vec<_>>().join(",")
}

/// One CSV line for `row` (no newline).
pub fn line(row: &Row) -> String {
    COLUMNS.iter().map(|c| csv_field(&(c.2)(row).unwrap_or_default())).collect::<Vec<_>>().join(",")
}

/// RFC 4180 quoting when needed.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `x` with `sig` significant digits, fixed notation for moderate magnitudes.
pub fn sig(x: f64, sig: usize) -> String {
    dlst::eng::significant(x, sig, -4..7)
}

/// The human-readable metrics block of `dlst run` (docs/MODEL.md §6). Each line is
/// `name value unit [capacity unit use %] meaning`, so `name` and `value` parse by whitespace.
pub fn metrics_text(m: &Metrics, spectra: &Spectra, max_u2: Option<f64>) -> String {
    let mut out = String::new();
    let dlst = m.e_lower.is_some();
    let table = if dlst { "upper table" } else { "EHST table" };
    let mut line = |name: &str, value: String, unit: &str, meaning: &str| {
        let _ = writeln!(out, "  {name:<18} {value:>12} {unit:<5} {meaning}");
    };
    line("E_table", sig(100.0 * m.e_table, 5), "%", &format!("frequency-domain error, {table} vs ref.a"));
    if let Some(e) = m.e_lower {
        line("E_lower", sig(100.0 * e, 5), "%", "frequency-domain error, lower table vs ref.a_low");
    }
    line("NRMSE_table", sig(100.0 * m.nrmse_table, 5), "%", &format!("time-domain RMS error, {table} vs ref.a"));
    if let Some(e) = m.nrmse_lower {
        line("NRMSE_lower", sig(100.0 * e, 5), "%", "time-domain RMS error, lower table vs ref.a_low");
    }
    line("peak_error_table", sig(m.peak_error_table, 5), "m/s2", "max|table.a - ref.a|");
    let lab = &m.lab;
    line(
        "delay_table",
        sig(1e3 * lab.delay, 5),
        "ms",
        &format!("delay of the {table}: cross-correlation peak vs ref.a"),
    );
    line("NRMSE_aligned", sig(100.0 * lab.aligned_nrmse, 5), "%", "time-domain RMS error after removing the delay");
    line("correlation", sig(lab.correlation, 6), "-", "correlation coefficient with ref.a (dimensionless)");
    line("pga_error", sig(100.0 * lab.pga_error, 5), "%", "(max|table.a| - max|ref.a|) / max|ref.a|");
    line(
        "spectrum_share",
        sig(100.0 * spectra.share(), 4),
        "%",
        "periods 0.01-5 s with the 5 %-damped response spectrum within +-10 % of ref.a's",
    );
    line("max_u1", sig(1e3 * m.max_u_lower, 5), "mm", if dlst { "max|lower.u|" } else { "max|table.u| (EHST)" });
    if let Some(u2) = max_u2 {
        line("max_u2", sig(1e3 * u2, 5), "mm", "max|upper.u|");
    }
    if let Some(r) = m.max_relative {
        line("max_rel", sig(1e3 * r, 5), "mm", "max|upper.u - lower.u|");
    }
    let _ = writeln!(out, "\n  demands vs capacities (docs/MODEL.md §6)");
    let _ =
        writeln!(out, "  {:<18} {:>12} {:<5} {:>12} {:<5} {:>7}", "name", "demand", "unit", "capacity", "unit", "use");
    let mut sides = vec![("lower", &m.lower)];
    if let Some(u) = &m.upper {
        sides.push(("upper", u));
    }
    for (side, d) in sides {
        for (what, value, cap, scale, unit) in [
            ("stroke", d.stroke, d.stroke_capacity, 1e3, "mm"),
            ("force", d.force, d.force_capacity, 1e-3, "kN"),
            ("flow", d.flow, d.flow_capacity, 1e3, "L/s"),
            ("spool", d.spool, 1.0, 100.0, "%"),
            ("pressure", d.pressure, d.pressure_capacity, 1e-6, "MPa"),
        ] {
            let _ = writeln!(
                out,
                "  {:<18} {:>12} {:<5} {:>12} {:<5} {:>6.1} %",
                format!("{side}.{what}"),
                sig(value * scale, 5),
                unit,
                sig(cap * scale, 5),
                unit,
                100.0 * value / cap
            );
        }
    }
    out
}
