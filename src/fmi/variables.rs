//! The one table of the FMU's variables (docs/INTERFACE.md). The get/set dispatch of
//! [`super::dlst`], the generated `modelDescription.xml` ([`model_description`]) and the
//! generated documentation all read it; nothing about a variable is written down twice.
//!
//! Value references are positions in [`variables`] (1-based). New variables are appended, so
//! existing value references never move.

use super::Capabilities;
use crate::capacity::CHECKS;
use crate::choice::{choices, Choice};
use crate::config::{Config, Prepared, Source};
use crate::design::LoopDesign;
use crate::params::{HydraulicsModel, Layout, Servo, Strategy, MAX_H_MAX, MIN_H_MAX};
use crate::plant::{feedthrough_pattern, offset_pattern, Input, Output, OUTPUTS};
use crate::records::Units;
use model_description::{
    BaseUnit, Category, Causality, CoSimulation, DefaultExperiment, DependencyKind, Item, ModelDescription,
    ModelStructure, ScalarVariable, SimpleType, SimpleTypeKind, Unit, Variability, VariableKind,
};
use std::sync::OnceLock;

/// The `modelIdentifier`: the binary inside the FMU is `binaries/<platform>/DLST.so`.
pub const MODEL_IDENTIFIER: &str = "DLST";

/// The optional capabilities of the DLST model (the wrapper and the model description read them).
pub const CAPABILITIES: Capabilities =
    Capabilities { directional_derivative: true, interpolate_inputs: true, max_output_derivative_order: 1 };

/// Where the FMU's streamed inputs go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputSlot {
    FExt,
    AIn,
}

impl InputSlot {
    /// The closed loop's input this FMU input drives.
    pub fn plant_input(self) -> Input {
        match self {
            InputSlot::FExt => Input::FExt,
            InputSlot::AIn => Input::AIn,
        }
    }
}

type GetReal = Box<dyn Fn(&Config) -> f64 + Send + Sync>;
type SetReal = Box<dyn Fn(&mut Config, f64) + Send + Sync>;
type CalcReal = Box<dyn Fn(&Prepared) -> f64 + Send + Sync>;
type GetEnum = Box<dyn Fn(&Config) -> i32 + Send + Sync>;
type SetEnum = Box<dyn Fn(&mut Config, i32) -> Result<(), String> + Send + Sync>;

/// An FMU Enumeration type: a [`Choice`] with its items.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    pub items: &'static [crate::choice::Item],
}

impl EnumType {
    fn of<T: Choice>() -> Self {
        EnumType { name: T::TYPE_NAME, description: T::DESCRIPTION, items: T::ITEMS }
    }
}

/// How a variable is read and written.
pub enum Access {
    /// A Real parameter stored in the configuration.
    RealParam {
        get: GetReal,
        set: SetReal,
    },
    /// An Integer-coded Enumeration parameter; `set` refuses values that are no item.
    EnumParam {
        ty: EnumType,
        get: GetEnum,
        set: SetEnum,
    },
    BoolParam {
        get: fn(&Config) -> bool,
        set: fn(&mut Config, bool),
    },
    /// An Integer parameter (every `i32` is valid).
    IntParam {
        get: fn(&Config) -> i32,
        set: fn(&mut Config, i32),
    },
    StringParam {
        get: fn(&Config) -> String,
        set: fn(&mut Config, &str),
    },
    /// A Real computed from the parameters (design, record) once they are known.
    Calculated(CalcReal),
    /// A Boolean computed from the parameters.
    CalculatedBool(fn(&Prepared) -> bool),
    /// Running peak of capacity check `i` of [`CHECKS`] (an output).
    Peak(usize),
    /// The Integer mirror of the Enumeration parameter with value reference `of`: the same
    /// parameter for importers that skip Enumeration variables (libcosim drops them from its model
    /// description, its system-structure files included). Reads and writes go to that parameter.
    Mirror {
        of: u32,
    },
    Input(InputSlot),
    Output(Output),
}

/// One FMU variable.
pub struct Variable {
    pub name: String,
    pub description: String,
    /// Unit name from [`UNITS`] for Real variables ("" for Booleans, Strings, Enumerations).
    pub unit: &'static str,
    pub access: Access,
}

impl Variable {
    /// FMI causality implied by the access.
    pub fn causality(&self) -> Causality {
        match self.access {
            Access::Calculated(_) | Access::CalculatedBool(_) => Causality::CalculatedParameter,
            Access::Input(_) => Causality::Input,
            Access::Output(_) | Access::Peak(_) => Causality::Output,
            _ => Causality::Parameter,
        }
    }

    /// FMI variability implied by the access: parameters are fixed, signals continuous.
    pub fn variability(&self) -> Variability {
        match self.access {
            Access::Input(_) | Access::Output(_) | Access::Peak(_) => Variability::Continuous,
            _ => Variability::Fixed,
        }
    }
}

/// Units of the FMU (SI), as `(name, kg, m, s, rad)` exponents.
pub const UNITS: &[(&str, i32, i32, i32, i32)] = &[
    ("1", 0, 0, 0, 0),
    ("kg", 1, 0, 0, 0),
    ("m", 0, 1, 0, 0),
    ("m/s", 0, 1, -1, 0),
    ("m/s2", 0, 1, -2, 0),
    ("N", 1, 1, -2, 0),
    ("Pa", 1, -1, -2, 0),
    ("m2", 0, 2, 0, 0),
    ("m3", 0, 3, 0, 0),
    ("m3/s", 0, 3, -1, 0),
    ("m3/(s.Pa)", -1, 4, 1, 0),
    ("Hz", 0, 0, -1, 0),
    ("rad/s", 0, 0, -1, 1),
    ("s", 0, 0, 1, 0),
    ("1/s", 0, 0, -1, 0),
    ("N/m", 1, 0, -2, 0),
    ("N.s/m", 1, 0, -1, 0),
    ("1/m", 0, -1, 0, 0),
    ("s/m", 0, -1, 1, 0),
    ("s2/m", 0, -1, 2, 0),
];

/// The Enumeration types of the FMU, in the order of their first variable.
pub fn enumerations() -> Vec<EnumType> {
    let mut types: Vec<EnumType> = Vec::new();
    for v in variables() {
        if let Access::EnumParam { ty, .. } = &v.access {
            if !types.iter().any(|t| t.name == ty.name) {
                types.push(*ty);
            }
        }
    }
    types
}

/// An Enumeration parameter of choice `T`; setting a code that is no item is refused with the
/// items in the message.
fn enum_param<T: Choice>(
    name: &'static str,
    description: &str,
    get: fn(&Config) -> T,
    set: fn(&mut Config, T),
) -> Variable {
    Variable {
        name: name.into(),
        description: description.into(),
        unit: "",
        access: Access::EnumParam {
            ty: EnumType::of::<T>(),
            get: Box::new(move |c| get(c).code()),
            set: Box::new(move |c, x| {
                set(c, T::from_code(x).ok_or_else(|| not_an_item(name, T::ITEMS, x))?);
                Ok(())
            }),
        },
    }
}

/// The refusal of code `x` for the choice parameter (or mirror) `name`.
pub fn not_an_item(name: &str, items: &[crate::choice::Item], x: i32) -> String {
    format!("{name} = {x} is not one of {}", choices(items))
}

/// The name of the Integer mirror of Enumeration parameter `name`.
pub fn mirror_name(name: &str) -> String {
    format!("{name}.code")
}

/// Appends an Integer mirror ([`Access::Mirror`]) of every Enumeration parameter of `table` that
/// has none yet. Mirrors are appended like any new variable (value references never move): a
/// later Enumeration is followed by another call.
fn append_mirrors(table: &mut Vec<Variable>) {
    let mirrored: Vec<u32> =
        table.iter().filter_map(|v| if let Access::Mirror { of } = v.access { Some(of) } else { None }).collect();
    let new: Vec<Variable> = table
        .iter()
        .enumerate()
        .filter_map(|(i, v)| match &v.access {
            Access::EnumParam { ty, .. } if !mirrored.contains(&(i as u32 + 1)) => Some(Variable {
                name: mirror_name(&v.name),
                description: format!(
                    "{} as an Integer code, {}, for importers that do not handle Enumeration variables (libcosim): \
                     the same parameter, set either one (both set to different codes is an error at the end of \
                     initialisation)",
                    v.name,
                    choices(ty.items)
                ),
                unit: "",
                access: Access::Mirror { of: i as u32 + 1 },
            }),
            _ => None,
        })
        .collect();
    table.extend(new);
}

/// The Enumeration parameter with value reference `vr` (as a mirror's `of`): its name, type,
/// read and write.
pub fn choice_param(vr: u32) -> (&'static str, EnumType, &'static GetEnum, &'static SetEnum) {
    match by_vr(vr) {
        Some(Variable { name, access: Access::EnumParam { ty, get, set }, .. }) => (name, *ty, get, set),
        _ => unreachable!("value reference {vr} is no Enumeration parameter (append_mirrors mirrors only those)"),
    }
}

fn real_param(name: &str, unit: &'static str, description: &str, get: GetReal, set: SetReal) -> Variable {
    Variable { name: name.into(), description: description.into(), unit, access: Access::RealParam { get, set } }
}

fn calculated(name: &str, unit: &'static str, description: &str, get: CalcReal) -> Variable {
    Variable { name: name.into(), description: description.into(), unit, access: Access::Calculated(get) }
}

/// A servo-system field: name, unit, description, read, write.
type ServoField = (&'static str, &'static str, &'static str, fn(&Servo) -> f64, fn(&mut Servo, f64));

const SERVO_FIELDS: &[ServoField] = &[
    ("A", "m2", "piston area", |s| s.A, |s, v| s.A = v),
    ("Vt", "m3", "total chamber volume", |s| s.Vt, |s, v| s.Vt = v),
    ("Kce", "m3/(s.Pa)", "total flow-pressure coefficient", |s| s.Kce, |s, v| s.Kce = v),
    ("Kq", "m3/s", "valve flow gain at full opening", |s| s.Kq, |s, v| s.Kq = v),
    ("Kv", "1", "valve gain (command to spool opening)", |s| s.Kv, |s, v| s.Kv = v),
    ("fv", "Hz", "valve natural frequency", |s| s.fv, |s, v| s.fv = v),
    ("zeta_v", "1", "valve damping ratio", |s| s.zeta_v, |s, v| s.zeta_v = v),
    ("stroke", "m", "actuator stroke (±)", |s| s.stroke, |s, v| s.stroke = v),
    ("Ps", "Pa", "supply pressure", |s| s.Ps, |s, v| s.Ps = v),
];

/// The servo-system fields of the nonlinear model (docs/MODEL.md §10), appended after the first
/// round's variables (value references are append-only).
const NONLINEAR_SERVO_FIELDS: &[ServoField] = &[
    ("Pr", "Pa", "return pressure (0 ≤ Pr < Ps)", |s| s.Pr, |s, v| s.Pr = v),
    ("stop.k", "N/m", "end-cushion stiffness beyond ±stroke (0 = 100·4·βe·A²/Vt)", |s| s.stop_k, |s, v| s.stop_k = v),
    ("stop.zeta", "1", "end-cushion damping ratio on the loop's design mass", |s| s.stop_zeta, |s, v| s.stop_zeta = v),
    ("friction.Fc", "N", "Coulomb seal friction (nonlinear model)", |s| s.friction_Fc, |s, v| s.friction_Fc = v),
    ("friction.b", "N.s/m", "viscous seal friction (nonlinear model)", |s| s.friction_b, |s, v| s.friction_b = v),
];

/// A designed-loop value: name, unit, description, read.
type LoopField = (&'static str, &'static str, &'static str, fn(&LoopDesign) -> f64);

const LOOP_FIELDS: &[LoopField] = &[
    ("omega_h", "rad/s", "hydraulic natural frequency sqrt(4·βe·A²/(Vt·m))", |d| d.omega_h),
    ("zeta_h", "1", "hydraulic damping ratio (Kce/A)·sqrt(βe·m/Vt)", |d| d.zeta_h),
    ("omega_b", "rad/s", "second closed-loop pole pair, fixed by the plant", |d| d.omega_b),
    ("omega_c", "rad/s", "real closed-loop pole", |d| d.omega_c),
    ("Kafb", "s2/m", "acceleration feedback gain", |d| d.gains.Kafb),
    ("Kvfb", "s/m", "velocity feedback gain", |d| d.gains.Kvfb),
    ("Kdfb", "1/m", "displacement feedback gain", |d| d.gains.Kdfb),
    ("Kaff", "s2/m", "acceleration feedforward gain", |d| d.gains.Kaff),
    ("Kvff", "s/m", "velocity feedforward gain", |d| d.gains.Kvff),
    ("Kdff", "1/m", "displacement feedforward gain", |d| d.gains.Kdff),
];

/// Which servo/loop a prefix selects.
type Side = (&'static str, fn(&Config) -> &Servo, fn(&mut Config) -> &mut Servo, fn(&Prepared) -> Option<&LoopDesign>);

const SIDES: [Side; 2] = [
    ("lower", |c| &c.params.lower, |c| &mut c.params.lower, |p| Some(&p.design.lower)),
    ("upper", |c| &c.params.upper, |c| &mut c.params.upper, |p| p.design.upper.as_ref()),
];

/// `fields` of both servo systems, as parameters `lower.<field>` then `upper.<field>`.
fn servo_params(fields: &'static [ServoField]) -> impl Iterator<Item = Variable> {
    SIDES.into_iter().flat_map(move |(side, get_servo, set_servo, _)| {
        fields.iter().map(move |&(field, unit, description, read, write)| {
            real_param(
                &format!("{side}.{field}"),
                unit,
                &format!("{side} servo system: {description}"),
                Box::new(move |c| read(get_servo(c))),
                Box::new(move |c, x| write(set_servo(c), x)),
            )
        })
    })
}

fn build() -> Vec<Variable> {
    let mut v = vec![
        enum_param::<Layout>(
            "layout",
            "conventional single table (EHST) or double-layer table (DLST)",
            |c| c.params.layout,
            |c, x| c.params.layout = x,
        ),
        enum_param::<Strategy>(
            "strategy",
            "DLST control strategy: how the two loops share the reference",
            |c| c.params.strategy,
            |c, x| c.params.strategy = x,
        ),
        Variable {
            name: "baseCompensation".into(),
            description: "strategy 1: upper feedforward on the reference relative to the lower table".into(),
            unit: "",
            access: Access::BoolParam {
                get: |c| c.params.base_compensation,
                set: |c, x| c.params.base_compensation = x,
            },
        },
        real_param("m1", "kg", "lower table mass", Box::new(|c| c.params.m1), Box::new(|c, x| c.params.m1 = x)),
        real_param(
            "m2",
            "kg",
            "upper table plus rigid specimen mass",
            Box::new(|c| c.params.m2),
            Box::new(|c, x| c.params.m2 = x),
        ),
        real_param(
            "isolation.k",
            "N/m",
            "isolation layer stiffness",
            Box::new(|c| c.params.isolation.k),
            Box::new(|c, x| c.params.isolation.k = x),
        ),
        real_param(
            "isolation.zeta",
            "1",
            "isolation layer damping ratio",
            Box::new(|c| c.params.isolation.zeta),
            Box::new(|c, x| c.params.isolation.zeta = x),
        ),
        real_param(
            "beta_e",
            "Pa",
            "oil bulk modulus",
            Box::new(|c| c.params.beta_e),
            Box::new(|c, x| c.params.beta_e = x),
        ),
    ];
    v.extend(servo_params(SERVO_FIELDS));
    v.extend([
        real_param(
            "tvc.omega_a",
            "rad/s",
            "TVC dominant closed-loop pole frequency",
            Box::new(|c| c.params.tvc.omega_a),
            Box::new(|c, x| c.params.tvc.omega_a = x),
        ),
        real_param(
            "tvc.zeta_a",
            "1",
            "TVC dominant pole damping",
            Box::new(|c| c.params.tvc.zeta_a),
            Box::new(|c, x| c.params.tvc.zeta_a = x),
        ),
        real_param(
            "tvc.zeta_b",
            "1",
            "TVC second pole pair damping",
            Box::new(|c| c.params.tvc.zeta_b),
            Box::new(|c, x| c.params.tvc.zeta_b = x),
        ),
        real_param(
            "tvc.f0",
            "Hz",
            "signal generator corner frequency",
            Box::new(|c| c.params.tvc.f0),
            Box::new(|c, x| c.params.tvc.f0 = x),
        ),
        real_param(
            "tvc.zeta0",
            "1",
            "signal generator damping",
            Box::new(|c| c.params.tvc.zeta0),
            Box::new(|c, x| c.params.tvc.zeta0 = x),
        ),
        enum_param::<Source>(
            "signal.source",
            "whole record (FFT split) or streamed a_in (causal split)",
            |c| c.source,
            |c, x| c.source = x,
        ),
        Variable {
            name: "signal.file".into(),
            description: "record file (.AT2, time/acceleration CSV, or one column with signal.dt); relative paths are \
                          looked up in the FMU's resources first; \"\" = built-in synthetic record"
                .into(),
            unit: "",
            access: Access::StringParam { get: |c| c.record.file.clone(), set: |c, x| c.record.file = x.to_string() },
        },
        real_param(
            "signal.dt",
            "s",
            "sample step of one-column files (0 = from the file)",
            Box::new(|c| c.record.dt),
            Box::new(|c, x| c.record.dt = x),
        ),
        real_param(
            "signal.pga",
            "m/s2",
            "target peak acceleration (0 = unscaled)",
            Box::new(|c| c.signal.pga),
            Box::new(|c, x| c.signal.pga = x),
        ),
        real_param(
            "signal.compression",
            "1",
            &format!("time compression ratio (1 to {})", crate::signal::MAX_COMPRESSION),
            Box::new(|c| c.signal.compression),
            Box::new(|c, x| c.signal.compression = x),
        ),
        real_param(
            "signal.f_split",
            "Hz",
            "split frequency between the tables",
            Box::new(|c| c.signal.f_split),
            Box::new(|c, x| c.signal.f_split = x),
        ),
    ]);
    for (side, _, _, pick) in SIDES {
        for &(field, unit, description, read) in LOOP_FIELDS {
            v.push(calculated(
                &format!("{side}.{field}"),
                unit,
                &format!("{side} loop design: {description} (0 if the layout has no {side} loop)"),
                Box::new(move |p| pick(p).map_or(0.0, read)),
            ));
        }
    }
    v.extend([
        calculated("isolation.T", "s", "isolation period 2π·sqrt(m2/k)", Box::new(|p| p.params.isolation_period())),
        calculated(
            "signal.duration",
            "s",
            "reference duration in table time (0 when streaming)",
            Box::new(|p| p.duration),
        ),
        Variable {
            name: "F_ext".into(),
            description: "force of an external specimen model on the specimen-carrying table (+x); table.a responds \
                          within the same instant (1/m2, EHST 1/(m1 + m2))"
                .into(),
            unit: "N",
            access: Access::Input(InputSlot::FExt),
        },
        Variable {
            name: "a_in".into(),
            description: "reference acceleration when signal.source = input".into(),
            unit: "m/s2",
            access: Access::Input(InputSlot::AIn),
        },
    ]);
    for o in OUTPUTS.into_iter().take_while(|&o| o != Output::LowerPa) {
        v.push(Variable {
            name: o.name().into(),
            description: o.description().into(),
            unit: o.unit(),
            access: Access::Output(o),
        });
    }
    v.extend([
        calculated(
            "closedLoop.maxRealPart",
            "1/s",
            "largest real part of the coupled closed-loop eigenvalues",
            Box::new(|p| p.max_real_part),
        ),
        Variable {
            name: "closedLoop.stable".into(),
            description: "all coupled closed-loop eigenvalues in the open left half plane".into(),
            unit: "",
            access: Access::CalculatedBool(|p| p.max_real_part < 0.0),
        },
        calculated(
            "signal.sample_step",
            "s",
            "sample step of the reference in table time, dt/compression (0 when streaming): sample outputs on this \
             grid to compare them with the record",
            Box::new(|p| p.sample_step),
        ),
    ]);
    for (i, c) in CHECKS.iter().enumerate() {
        v.push(Variable {
            name: c.peak_name.into(),
            description: format!(
                "running peak of the {} (capacity {}; warned once per instance when exceeded)",
                c.what, c.capacity_name
            ),
            unit: c.unit,
            access: Access::Peak(i),
        });
    }
    v.extend([
        real_param(
            "lower.designMass",
            "kg",
            "design mass of the lower (EHST) loop; 0 = m1 (EHST m1 + m2), docs/MODEL.md §3",
            Box::new(|c| c.params.design_mass_lower),
            Box::new(|c, x| c.params.design_mass_lower = x),
        ),
        real_param(
            "upper.designMass",
            "kg",
            "design mass of the upper loop; 0 = m2. Pin it to keep the controller of one specimen while m2 changes",
            Box::new(|c| c.params.design_mass_upper),
            Box::new(|c, x| c.params.design_mass_upper = x),
        ),
        Variable {
            name: "signal.seed".into(),
            description: "realisation of the built-in synthetic record (signal.file = \"\"): 0 = the default record, \
                          any other value another record of the same spectrum, envelope and PGA"
                .into(),
            unit: "",
            access: Access::IntParam { get: |c| c.record.seed, set: |c, x| c.record.seed = x },
        },
        enum_param::<Units>(
            "signal.units",
            "unit of the accelerations of a CSV or one-column signal.file; ignored for an AT2 file, which is in g \
             by its format",
            |c| c.record.units,
            |c, x| c.record.units = x,
        ),
        calculated(
            "signal.record_pga",
            "m/s2",
            "the record's own peak acceleration, before scaling to signal.pga (0 when streaming)",
            Box::new(|p| p.record_pga),
        ),
        calculated(
            "signal.record_duration",
            "s",
            "the record's own duration, before time compression (0 when streaming)",
            Box::new(|p| p.record_duration),
        ),
        enum_param::<HydraulicsModel>(
            "hydraulics",
            "servo-hydraulics model: linearised (docs/MODEL.md §2) or nonlinear chambers, orifice flow, saturation, end \
             cushions and friction (§10)",
            |c| c.params.hydraulics,
            |c, x| c.params.hydraulics = x,
        ),
        real_param(
            "hydraulics.h_max",
            "s",
            &format!(
                "largest internal step of the nonlinear model ({MIN_H_MAX:e} s to {MAX_H_MAX} s); its grid is the \
                 record's sample step divided evenly, never the communication step"
            ),
            Box::new(|c| c.params.h_max),
            Box::new(|c, x| c.params.h_max = x),
        ),
    ]);
    v.extend(servo_params(NONLINEAR_SERVO_FIELDS));
    for o in OUTPUTS.into_iter().skip_while(|&o| o != Output::LowerPa) {
        v.push(Variable {
            name: o.name().into(),
            description: o.description().into(),
            unit: o.unit(),
            access: Access::Output(o),
        });
    }
    append_mirrors(&mut v);
    v
}

/// The variable table (value reference `vr` is at index `vr − 1`).
pub fn variables() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(build)
}

/// The variable with value reference `vr`.
pub fn by_vr(vr: u32) -> Option<&'static Variable> {
    (vr as usize).checked_sub(1).and_then(|i| variables().get(i))
}

/// The variable named `name` and its value reference.
pub fn by_name(name: &str) -> Option<(u32, &'static Variable)> {
    variables().iter().enumerate().find(|(_, v)| v.name == name).map(|(i, v)| (i as u32 + 1, v))
}

/// The `<ScalarVariable>` of `var` (value reference `vr`), with its start value from `defaults`.
fn scalar_variable(vr: u32, var: &Variable, defaults: &Config) -> ScalarVariable {
    let unit = (!var.unit.is_empty()).then(|| var.unit.to_string());
    let real = |start: Option<f64>| VariableKind::Real { unit: unit.clone(), start };
    let kind = match &var.access {
        Access::RealParam { get, .. } => real(Some(get(defaults))),
        Access::EnumParam { ty, get, .. } => {
            VariableKind::Enumeration { declared_type: ty.name.to_string(), start: Some(get(defaults)) }
        }
        Access::BoolParam { get, .. } => VariableKind::Boolean { start: Some(get(defaults)) },
        Access::IntParam { get, .. } => VariableKind::Integer { start: Some(get(defaults)) },
        Access::Mirror { of } => VariableKind::Integer { start: Some(choice_param(*of).2(defaults)) },
        Access::StringParam { get, .. } => VariableKind::String { start: Some(get(defaults)) },
        Access::Calculated(_) | Access::Output(_) | Access::Peak(_) => real(None),
        Access::CalculatedBool(_) => VariableKind::Boolean { start: None },
        Access::Input(_) => real(Some(0.0)),
    };
    ScalarVariable {
        name: var.name.clone(),
        value_reference: vr,
        description: Some(var.description.clone()),
        causality: var.causality(),
        variability: var.variability(),
        initial: None,
        kind,
    }
}

/// The model description for the start values of `defaults` and a default experiment of
/// `stop_time` seconds. The GUID is not set here (see [`guid`]).
pub fn description(defaults: &Config, stop_time: f64) -> ModelDescription {
    let model_variables: Vec<ScalarVariable> =
        variables().iter().enumerate().map(|(i, v)| scalar_variable(i as u32 + 1, v, defaults)).collect();
    ModelDescription {
        model_name: MODEL_IDENTIFIER.into(),
        guid: String::new(),
        description: Some(
            "Double-layer shaking table (DLST) and electrohydraulic shaking table (EHST) with three-variable control \
             (Pan et al. 2022)"
                .into(),
        ),
        author: Some("dlst developers".into()),
        version: Some(env!("CARGO_PKG_VERSION").into()),
        license: Some("MIT OR Apache-2.0".into()),
        generation_tool: Some(format!("dlst {}", env!("CARGO_PKG_VERSION"))),
        co_simulation: CoSimulation {
            model_identifier: MODEL_IDENTIFIER.into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: CAPABILITIES.interpolate_inputs,
            max_output_derivative_order: CAPABILITIES.max_output_derivative_order,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: CAPABILITIES.directional_derivative,
        },
        unit_definitions: UNITS
            .iter()
            .map(|&(name, kg, m, s, rad)| Unit { name: name.into(), base_unit: BaseUnit { kg, m, s, rad } })
            .collect(),
        type_definitions: enumerations()
            .iter()
            .map(|&EnumType { name, description, items }| SimpleType {
                name: name.into(),
                description: Some(description.into()),
                kind: SimpleTypeKind::Enumeration {
                    items: items
                        .iter()
                        .map(|&(n, value, d)| Item { name: n.into(), value, description: Some(d.into()) })
                        .collect(),
                },
            })
            .collect(),
        log_categories: super::LOG_CATEGORIES
            .iter()
            .map(|&(name, d)| Category { name: name.into(), description: Some(d.into()) })
            .collect(),
        default_experiment: Some(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(stop_time),
            step_size: Some(1e-3),
        }),
        model_structure: model_structure(&model_variables),
        model_variables,
    }
}

/// `<ModelStructure>` with the dependencies of the closed loop itself ([`feedthrough_pattern`],
/// the nonzero entries of its `D`), so a coupling master knows which outputs it must read again
/// after setting an input at the same communication point:
/// - `Outputs`: an output depends on the inputs it feeds through from, each with a factor fixed
///   by the parameters (`fixed`); the running peaks, updated by `fmi2DoStep` only, on none
///   (`dependencies=""`).
/// - `InitialUnknowns`: the loop starts at rest, so an output without feedthrough is its value
///   at rest, 0 (`""`) unless [`offset_pattern`] says otherwise (the chamber pressures,
///   `(Ps + Pr)/2`: on the parameters); one with feedthrough depends on its inputs and on the
///   parameters (the masses, the designed gains and the record set the factors), and a
///   calculated parameter on the parameters alone, never on an input.
fn model_structure(model_variables: &[ScalarVariable]) -> ModelStructure {
    let pattern = feedthrough_pattern();
    let at_rest = offset_pattern();
    let table = variables();
    let index_of = |keep: &dyn Fn(&Variable) -> bool| -> Vec<usize> {
        table.iter().enumerate().filter(|(_, v)| keep(v)).map(|(i, _)| i + 1).collect()
    };
    let parameters = index_of(&|v| v.causality() == Causality::Parameter);
    let fed_from = |o: Output| {
        index_of(&|v| matches!(v.access, Access::Input(slot) if pattern[o as usize][slot.plant_input() as usize]))
    };
    // `dependenciesKind` absent = all `dependent` (FMI 2.0 §2.2.8), so it is written for `fixed` only.
    let with = |deps: Vec<usize>, kind: DependencyKind| {
        let kinds = (kind != DependencyKind::Dependent && !deps.is_empty()).then(|| vec![kind; deps.len()]);
        (Some(deps), kinds)
    };
    let mut structure = ModelStructure::from_variables(model_variables);
    for u in &mut structure.outputs {
        let deps = match table[u.index - 1].access {
            Access::Output(o) => fed_from(o),
            _ => Vec::new(),
        };
        (u.dependencies, u.dependencies_kind) = with(deps, DependencyKind::Fixed);
    }
    for u in &mut structure.initial_unknowns {
        let deps = match table[u.index - 1].access {
            Access::Output(o) if pattern[o as usize].iter().any(|&d| d) || at_rest[o as usize] => {
                let mut deps = fed_from(o);
                deps.extend(&parameters);
                deps.sort_unstable();
                deps
            }
            Access::Output(_) | Access::Peak(_) => Vec::new(),
            _ => parameters.clone(),
        };
        (u.dependencies, u.dependencies_kind) = with(deps, DependencyKind::Dependent);
    }
    structure
}

/// The GUID the binary checks at instantiation of an FMU without baked start values: that of
/// the built-in interface ([`guid_of`] the built-in defaults).
pub fn guid() -> &'static str {
    static GUID: OnceLock<String> = OnceLock::new();
    GUID.get_or_init(|| guid_of(&Config::default()))
}

/// The GUID of the model description with the start values of `defaults`: its content hash, with
/// the built-in record's duration as the stop time. Start values baked by the packager's `--set`
/// change it (an importer that caches an FMU by its GUID must not mix two differently configured
/// FMUs); a record baked by `--motion` changes only `signal.file` and the default experiment, and
/// it is hashed without them (`defaults` here never holds the baked record's name).
pub fn guid_of(defaults: &Config) -> String {
    let mut md = description(defaults, defaults.builtin_duration());
    md.set_guid_from_content().expect("a model description of valid parameters is valid").to_string()
}
