//! Physical and control parameters of the tables (docs/MODEL.md §1, §2, §3, §7).
//!
//! Every field is an FMU parameter; the defaults are the reconstruction of the paper's Table 1
//! given in docs/MODEL.md §7. Validation lives here so that the design, the plant and the FMI layer all
//! reject the same non-physical values with the same message.

use crate::eng::eng;
use std::fmt;

crate::choice! {
    /// Which table is modelled (docs/MODEL.md §1).
    pub enum Layout: "Layout", "Table layout" {
        /// Conventional single electrohydraulic shaking table of mass `m1 + m2`.
        Ehst = 1, "EHST", "conventional single electrohydraulic table";
        /// Double-layer table: lower table `m1`, upper table plus specimen `m2` on an isolation layer.
        Dlst = 2, "DLST", "double-layer shaking table";
    }
}

crate::choice! {
    /// How the two DLST loops share the reference (docs/MODEL.md §5).
    pub enum Strategy: "Strategy", "DLST control strategy" {
        /// Lower tracks `a_low`; upper tracks the whole `a` with feedback on absolute motion.
        One = 1, "strategy1", "upper table tracks the whole record with absolute feedback";
        /// Lower tracks `a_low`; upper tracks `a_high` with feedback on motion relative to the lower table.
        Two = 2, "strategy2", "upper table tracks the high-frequency part with relative feedback";
    }
}

crate::choice! {
    /// Which servo-hydraulics model the plant uses (docs/MODEL.md §2 or §10).
    pub enum HydraulicsModel: "Hydraulics", "Servo-hydraulics model" {
        /// Linearised valve flow and load-pressure continuity (docs/MODEL.md §2): exact discretisation.
        Linear = 1, "linear", "linearised servo-hydraulics (docs/MODEL.md §2)";
        /// Two chamber pressures, orifice flow law, flow saturation, cavitation, end cushions and
        /// seal friction (docs/MODEL.md §10).
        Nonlinear = 2, "nonlinear", "chamber pressures, orifice flow, saturation, end cushions, friction (docs/MODEL.md §10)";
    }
}

/// Smallest accepted `hydraulics.h_max` (s): below it a second of table time takes more than
/// 10⁷ internal steps.
pub const MIN_H_MAX: f64 = 1e-7;
/// Largest accepted `hydraulics.h_max` (s).
pub const MAX_H_MAX: f64 = 1.0;

/// One electrohydraulic servo system: servo valve and actuator (docs/MODEL.md §2; the last five
/// fields only matter to the nonlinear model of §10, and `Pr` to its chamber pressures).
#[derive(Clone, Debug, PartialEq)]
#[allow(non_snake_case)] // A, Vt, Kce, … are the symbols a hydraulics engineer reads.
pub struct Servo {
    /// Piston area `A` (m²).
    pub A: f64,
    /// Total chamber volume `Vt` (m³).
    pub Vt: f64,
    /// Total flow-pressure coefficient `Kce` (m³/(s·Pa)).
    pub Kce: f64,
    /// Flow gain at full opening `Kq` (m³/s).
    pub Kq: f64,
    /// Valve gain `Kv` (command → normalised spool opening).
    pub Kv: f64,
    /// Valve natural frequency `fv` (Hz).
    pub fv: f64,
    /// Valve damping ratio `ζv`.
    pub zeta_v: f64,
    /// Actuator stroke, ± (m).
    pub stroke: f64,
    /// Supply pressure `Ps` (Pa).
    pub Ps: f64,
    /// Return pressure `Pr` (Pa, gauge), `0 ≤ Pr < Ps`.
    pub Pr: f64,
    /// End-cushion stiffness beyond ±stroke (N/m); 0 = `100·4·βe·A²/Vt` (docs/MODEL.md §10).
    pub stop_k: f64,
    /// End-cushion damping ratio on the loop's design mass.
    pub stop_zeta: f64,
    /// Coulomb seal friction `Fc` (N).
    pub friction_Fc: f64,
    /// Viscous seal friction `b` (N·s/m).
    pub friction_b: f64,
}

impl Servo {
    /// The docs/MODEL.md §10 defaults of the nonlinear-only fields (the linear ones are placeholders
    /// overwritten by every constructor).
    const NONLINEAR_DEFAULTS: Servo = Servo {
        A: 0.0,
        Vt: 0.0,
        Kce: 0.0,
        Kq: 0.0,
        Kv: 0.0,
        fv: 0.0,
        zeta_v: 0.0,
        stroke: 0.0,
        Ps: 0.0,
        Pr: 0.0,
        stop_k: 0.0,
        stop_zeta: 0.5,
        friction_Fc: 0.0,
        friction_b: 0.0,
    };

    /// Lower (long-stroke) and EHST servo system of docs/MODEL.md §7.
    pub fn lower_default() -> Self {
        Servo {
            A: 0.02,
            Vt: 0.012,
            Kce: 4e-11,
            Kq: 0.0182,
            Kv: 1.0,
            fv: 100.0,
            zeta_v: 0.7,
            stroke: 0.25,
            Ps: 21e6,
            ..Self::NONLINEAR_DEFAULTS
        }
    }

    /// Upper (short-stroke) servo system of docs/MODEL.md §7.
    pub fn upper_default() -> Self {
        Servo {
            A: 0.01,
            Vt: 0.001,
            Kce: 1e-11,
            Kq: 0.00182,
            Kv: 1.0,
            fv: 200.0,
            zeta_v: 0.7,
            stroke: 0.025,
            Ps: 21e6,
            ..Self::NONLINEAR_DEFAULTS
        }
    }

    /// Valve natural frequency `ωv = 2π·fv` (rad/s).
    pub fn omega_v(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.fv
    }

    fn validate(&self, prefix: &'static str) -> Result<(), ParamError> {
        positive(prefix, "A", self.A)?;
        positive(prefix, "Vt", self.Vt)?;
        non_negative(prefix, "Kce", self.Kce)?;
        positive(prefix, "Kq", self.Kq)?;
        positive(prefix, "Kv", self.Kv)?;
        positive(prefix, "fv", self.fv)?;
        positive(prefix, "zeta_v", self.zeta_v)?;
        positive(prefix, "stroke", self.stroke)?;
        positive(prefix, "Ps", self.Ps)?;
        non_negative(prefix, "Pr", self.Pr)?;
        if self.Pr >= self.Ps {
            let ps = format!("{prefix}Ps");
            return Err(ParamError::new(prefix, "Pr", self.Pr, Rule::Below { name: ps, value: self.Ps }));
        }
        non_negative(prefix, "stop.k", self.stop_k)?;
        non_negative(prefix, "stop.zeta", self.stop_zeta)?;
        non_negative(prefix, "friction.Fc", self.friction_Fc)?;
        non_negative(prefix, "friction.b", self.friction_b)
    }
}

/// Isolation layer between the tables (docs/MODEL.md §1).
#[derive(Clone, Debug, PartialEq)]
pub struct Isolation {
    /// Stiffness `k_iso` (N/m).
    pub k: f64,
    /// Damping ratio `ζ_iso`, with `c_iso = 2·ζ_iso·sqrt(k_iso·m2)`.
    pub zeta: f64,
}

/// Three-variable-control design targets and signal generator (docs/MODEL.md §3).
#[derive(Clone, Debug, PartialEq)]
pub struct Tvc {
    /// Dominant closed-loop pole pair `ωa` (rad/s).
    pub omega_a: f64,
    /// Damping of the dominant pair `ζa`.
    pub zeta_a: f64,
    /// Damping of the second pair `ζb` (its frequency `ωb` follows from the plant).
    pub zeta_b: f64,
    /// Signal-generator corner frequency `f0` (Hz), `dsg = (2π·f0)²`.
    pub f0: f64,
    /// Signal-generator damping `ζ0`, `vsg = 2·ζ0·2π·f0`.
    pub zeta0: f64,
}

impl Tvc {
    /// Signal-generator coefficients `(vsg, dsg)` of `d_r = a_in / (s² + vsg·s + dsg)`.
    pub fn signal_generator(&self) -> (f64, f64) {
        let omega0 = 2.0 * std::f64::consts::PI * self.f0;
        (2.0 * self.zeta0 * omega0, omega0 * omega0)
    }
}

/// Everything that defines the plant and its controllers (docs/MODEL.md §7 defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    pub layout: Layout,
    pub strategy: Strategy,
    /// Strategy 1 upper feedforward on the relative reference (docs/MODEL.md §5).
    pub base_compensation: bool,
    /// Lower table mass (kg).
    pub m1: f64,
    /// Upper table plus rigid specimen mass (kg).
    pub m2: f64,
    pub isolation: Isolation,
    /// Oil bulk modulus `βe` (Pa).
    pub beta_e: f64,
    /// Lower (and EHST) servo system.
    pub lower: Servo,
    /// Upper servo system (DLST only).
    pub upper: Servo,
    pub tvc: Tvc,
    /// Design mass of the lower (or EHST) loop (kg); 0 = the docs/MODEL.md §3 rule (`m1`, EHST `m1 + m2`).
    /// Set it to keep a controller designed for one specimen while the plant carries another.
    pub design_mass_lower: f64,
    /// Design mass of the DLST upper loop (kg); 0 = `m2`.
    pub design_mass_upper: f64,
    /// `hydraulics`: the servo-hydraulics model (docs/MODEL.md §2 or §10).
    pub hydraulics: HydraulicsModel,
    /// `hydraulics.h_max`: largest internal step of the nonlinear model (s).
    pub h_max: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            layout: Layout::Dlst,
            strategy: Strategy::One,
            base_compensation: true,
            m1: 10_000.0,
            m2: 10_000.0,
            isolation: Isolation { k: 1.33e7, zeta: 0.05 },
            beta_e: 7e8,
            lower: Servo::lower_default(),
            upper: Servo::upper_default(),
            tvc: Tvc { omega_a: 50.0, zeta_a: 0.5, zeta_b: 0.5, f0: 0.1, zeta0: 0.707 },
            design_mass_lower: 0.0,
            design_mass_upper: 0.0,
            hydraulics: HydraulicsModel::Linear,
            h_max: 1e-4,
        }
    }
}

impl Params {
    /// Isolation damping coefficient `c_iso = 2·ζ_iso·sqrt(k_iso·m2)` (N·s/m).
    pub fn c_iso(&self) -> f64 {
        2.0 * self.isolation.zeta * (self.isolation.k * self.m2).sqrt()
    }

    /// Isolation period `T_iso = 2π·sqrt(m2/k_iso)` (s), a derived value.
    pub fn isolation_period(&self) -> f64 {
        2.0 * std::f64::consts::PI * (self.m2 / self.isolation.k).sqrt()
    }

    /// Design masses of docs/MODEL.md §3 `(lower or EHST, upper)`, unless overridden.
    pub fn design_masses(&self) -> (f64, f64) {
        let rule = match self.layout {
            Layout::Ehst => self.m1 + self.m2,
            Layout::Dlst => self.m1,
        };
        let pick = |set: f64, default: f64| if set > 0.0 { set } else { default };
        (pick(self.design_mass_lower, rule), pick(self.design_mass_upper, self.m2))
    }

    /// Rejects non-physical values: non-positive masses, areas, volumes, frequencies; damping
    /// ratios out of range; NaN or infinity anywhere.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("", "m1", self.m1)?;
        positive("", "m2", self.m2)?;
        positive("", "beta_e", self.beta_e)?;
        positive("isolation.", "k", self.isolation.k)?;
        non_negative("isolation.", "zeta", self.isolation.zeta)?;
        self.lower.validate("lower.")?;
        self.upper.validate("upper.")?;
        positive("tvc.", "omega_a", self.tvc.omega_a)?;
        positive("tvc.", "zeta_a", self.tvc.zeta_a)?;
        positive("tvc.", "zeta_b", self.tvc.zeta_b)?;
        positive("tvc.", "f0", self.tvc.f0)?;
        positive("tvc.", "zeta0", self.tvc.zeta0)?;
        non_negative("lower.", "designMass", self.design_mass_lower)?;
        non_negative("upper.", "designMass", self.design_mass_upper)?;
        if !(MIN_H_MAX..=MAX_H_MAX).contains(&self.h_max) {
            let range = Rule::Range { min: MIN_H_MAX, max: MAX_H_MAX };
            return Err(ParamError::new("hydraulics.", "h_max", self.h_max, range));
        }
        for (prefix, name, zeta) in [
            ("lower.", "zeta_v", self.lower.zeta_v),
            ("upper.", "zeta_v", self.upper.zeta_v),
            ("lower.", "stop.zeta", self.lower.stop_zeta),
            ("upper.", "stop.zeta", self.upper.stop_zeta),
            ("isolation.", "zeta", self.isolation.zeta),
            ("tvc.", "zeta_a", self.tvc.zeta_a),
            ("tvc.", "zeta_b", self.tvc.zeta_b),
            ("tvc.", "zeta0", self.tvc.zeta0),
        ] {
            if zeta > MAX_DAMPING {
                return Err(ParamError::new(prefix, name, zeta, Rule::MaxDamping(MAX_DAMPING)));
            }
        }
        Ok(())
    }
}

/// Damping ratios above this are treated as typing errors rather than physics.
const MAX_DAMPING: f64 = 10.0;

/// A parameter that cannot describe a physical table.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// FMU-style name of the parameter, e.g. `lower.A`.
    pub name: String,
    /// Its value (SI).
    pub value: f64,
    /// The rule it breaks.
    pub rule: Rule,
}

/// What a parameter must be.
#[derive(Clone, Debug, PartialEq)]
pub enum Rule {
    Finite,
    Positive,
    NonNegative,
    /// Below another parameter (`Pr < Ps`), given by its name and value.
    Below {
        name: String,
        value: f64,
    },
    /// Within `min ..= max` (SI).
    Range {
        min: f64,
        max: f64,
    },
    /// A damping ratio at most this (larger ones are typing errors rather than physics).
    MaxDamping(f64),
}

impl ParamError {
    fn new(prefix: &str, name: &str, value: f64, rule: Rule) -> Self {
        ParamError { name: format!("{prefix}{name}"), value, rule }
    }

    /// The message, the values in the engineering unit ([`eng`]) of `unit`, the parameter's SI
    /// unit: the physics knows its parameters by name, the FMU's variable table knows their units
    /// ([`crate::settings::validate`] passes them). `""`: SI numbers without a unit.
    ///
    /// ```
    /// use dlst::params::Params;
    ///
    /// let mut p = Params::default();
    /// p.upper.Pr = 30e6;
    /// let e = p.validate().unwrap_err();
    /// assert_eq!(e.message("Pa"), "parameter upper.Pr = 30.00 MPa must be below upper.Ps = 21.00 MPa (accepted: 0 ≤ Pr < Ps)");
    /// assert_eq!(e.to_string(), "parameter upper.Pr = 30000000 must be below upper.Ps = 21000000 (accepted: 0 ≤ Pr < Ps)");
    /// p.upper.Pr = 21.00001e6; // 21.00 MPa as its bound, so in full
    /// let e = p.validate().unwrap_err();
    /// assert!(e.message("Pa").contains("= 21000010 Pa must be below upper.Ps = 21000000 Pa"));
    /// p.upper.Pr = f64::NAN;
    /// assert_eq!(p.validate().unwrap_err().message("Pa"), "parameter upper.Pr = NaN is not a finite number");
    /// ```
    pub fn message(&self, unit: &str) -> String {
        // A dimensionless parameter (a gain, a damping ratio) reads as a number, not in %; so
        // does a value that is no number.
        let plain = unit.is_empty() || unit == "1";
        let v = |x: f64| if plain || !x.is_finite() { format!("{x}") } else { eng(x, unit) };
        let (value, rule) = match &self.rule {
            Rule::Below { name, value } => {
                let short = |n: &str| n.rsplit('.').next().unwrap_or(n).to_string();
                let (me, other) = (short(&self.name), short(name));
                // Four digits can print a value just above its bound as the bound: then SI in full.
                let (mine, bound) = match (v(self.value), v(*value)) {
                    (a, b) if a == b && !plain => (format!("{} {unit}", self.value), format!("{value} {unit}")),
                    pair => pair,
                };
                (mine, format!("must be below {name} = {bound} (accepted: 0 ≤ {me} < {other})"))
            }
            Rule::Finite => (v(self.value), "is not a finite number".to_string()),
            Rule::Positive => (v(self.value), "must be positive".to_string()),
            Rule::NonNegative => (v(self.value), "must not be negative".to_string()),
            Rule::Range { min, max } => {
                (v(self.value), format!("is outside the accepted range, {} to {}", v(*min), v(*max)))
            }
            Rule::MaxDamping(max) => (v(self.value), format!("is a damping ratio above {max}")),
        };
        format!("parameter {} = {value} {rule}", self.name)
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message(""))
    }
}

impl std::error::Error for ParamError {}

fn positive(prefix: &str, name: &str, value: f64) -> Result<(), ParamError> {
    if !value.is_finite() {
        Err(ParamError::new(prefix, name, value, Rule::Finite))
    } else if value <= 0.0 {
        Err(ParamError::new(prefix, name, value, Rule::Positive))
    } else {
        Ok(())
    }
}

fn non_negative(prefix: &str, name: &str, value: f64) -> Result<(), ParamError> {
    if !value.is_finite() {
        Err(ParamError::new(prefix, name, value, Rule::Finite))
    } else if value < 0.0 {
        Err(ParamError::new(prefix, name, value, Rule::NonNegative))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_derived_values_match_model_md() {
        let p = Params::default();
        p.validate().unwrap();
        // T_iso = 2π·sqrt(1e4 / 1.33e7) ≈ 0.1723 s.
        assert!((p.isolation_period() - 0.172_29).abs() < 1e-4);
        assert!((p.c_iso() - 2.0 * 0.05 * (1.33e7f64 * 1e4).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn non_physical_values_are_named() {
        let p = Params { m2: -5.0, ..Default::default() };
        assert_eq!(p.validate().unwrap_err().name, "m2");
        let mut p = Params::default();
        p.upper.Vt = f64::NAN;
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, "upper.Vt");
        assert!(e.to_string().contains("finite"));
        let mut p = Params::default();
        p.tvc.zeta_b = 50.0;
        assert_eq!(p.validate().unwrap_err().name, "tvc.zeta_b");
        let mut p = Params::default();
        p.lower.Kce = -1e-11;
        assert_eq!(p.validate().unwrap_err().name, "lower.Kce");
    }

    /// The nonlinear model's parameters are refused with their name and accepted range, never
    /// clamped (issue #13).
    #[test]
    fn nonlinear_hydraulics_parameters_are_checked() {
        let refused = |change: fn(&mut Params), name: &str, needle: &str| {
            let mut p = Params::default();
            change(&mut p);
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, name);
            assert!(e.to_string().contains(needle), "{e}");
        };
        refused(|p| p.upper.Pr = 21e6, "upper.Pr", "0 ≤ Pr < Ps");
        refused(|p| p.lower.Pr = -1.0, "lower.Pr", "negative");
        refused(|p| p.lower.stop_k = -1.0, "lower.stop.k", "negative");
        refused(|p| p.upper.stop_zeta = 20.0, "upper.stop.zeta", "above 10");
        refused(|p| p.upper.friction_Fc = -5.0, "upper.friction.Fc", "negative");
        refused(|p| p.lower.friction_b = f64::NAN, "lower.friction.b", "finite");
        refused(|p| p.h_max = 0.0, "hydraulics.h_max", "accepted range");
        refused(|p| p.h_max = 1e-300, "hydraulics.h_max", "accepted range");
        let mut p = Params { hydraulics: HydraulicsModel::Nonlinear, h_max: 5e-5, ..Params::default() };
        p.upper.Pr = 0.5e6;
        p.lower.friction_Fc = 1e3;
        p.validate().unwrap();
    }
}
