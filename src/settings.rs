//! `NAME=VALUE` assignments of FMU parameters by their FMU names, through the FMU's own variable
//! table ([`crate::fmi::variables`]): the CLI's `--set`, the packager's `--set` and the start
//! values baked into an FMU ([`crate::fmi::dlst::BAKED_PARAMETERS_FILE`]) all parse here, so they
//! accept exactly the names, types and enumeration items of `DLST.fmu`.
//!
//! ```
//! use dlst::choice::Choice;
//! use dlst::config::Config;
//! use dlst::settings::{apply, parse_set};
//!
//! let mut c = Config::default();
//! apply(&mut c, &[parse_set("layout=EHST").unwrap(), parse_set("m2=2e4").unwrap()], "").unwrap();
//! assert_eq!((c.params.layout.code(), c.params.m2), (1, 2e4));
//! ```

use crate::choice::{choices, Item};
use crate::config::Config;
use crate::fmi::variables::{by_name, choice_param, variables, Access, Variable};
use model_description::Causality;

/// One parameter assignment and where it came from (for error messages).
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    pub name: String,
    pub value: String,
    /// How the user wrote it, e.g. `--set m1=abc` or `--layout ehst`.
    pub origin: String,
}

impl Setting {
    pub fn new(name: &str, value: &str, origin: impl Into<String>) -> Self {
        Setting { name: name.to_string(), value: value.to_string(), origin: origin.into() }
    }
}

/// Parses `NAME=VALUE` (the value parser of `--set`).
pub fn parse_set(text: &str) -> Result<Setting, String> {
    match text.split_once('=') {
        Some((name, value)) if !name.trim().is_empty() => {
            Ok(Setting::new(name.trim(), value.trim(), format!("--set {text}")))
        }
        _ => Err(format!("\"{text}\" is not NAME=VALUE (for example m2=20000 or layout=EHST)")),
    }
}

/// True for the variables `--set` can change: the FMU's parameters (not calculated parameters,
/// inputs, outputs or the Integer mirrors of Enumerations).
pub fn is_settable(v: &Variable) -> bool {
    matches!(
        v.access,
        Access::RealParam { .. }
            | Access::EnumParam { .. }
            | Access::BoolParam { .. }
            | Access::IntParam { .. }
            | Access::StringParam { .. }
    )
}

/// Applies `settings` in order. A name given twice is an error (the order would silently decide).
/// An error means that the name or the value cannot be understood; whether the values are
/// physical is [`validate`]'s to decide. `list_hint` ends the message of an unknown
/// name (where the user finds the list of names).
pub fn apply(config: &mut Config, settings: &[Setting], list_hint: &str) -> Result<(), String> {
    for (i, s) in settings.iter().enumerate() {
        if let Some(first) = settings[..i].iter().find(|f| f.name == s.name) {
            return Err(format!(
                "parameter {} is given twice ({} and {}); give it once",
                s.name, first.origin, s.origin
            ));
        }
        set_one(config, s, list_hint)?;
    }
    Ok(())
}

/// [`Config::validate`] with a refused parameter's values in engineering units (its unit from
/// the variable table): `parameter lower.Ps = -21.00 MPa must be positive`.
pub fn validate(config: &Config) -> Result<(), String> {
    config.check(&|name| by_name(name).map_or("", |(_, v)| v.unit))
}

fn set_one(config: &mut Config, s: &Setting, list_hint: &str) -> Result<(), String> {
    let Some((_, var)) = by_name(&s.name) else {
        return Err(unknown_name(&s.name, &s.origin, list_hint));
    };
    let value = s.value.as_str();
    match &var.access {
        Access::RealParam { set, .. } => {
            let x = parse_real(value).ok_or_else(|| {
                format!(
                    "{}: \"{value}\" is not a number ({} is a Real parameter{})",
                    s.origin,
                    s.name,
                    if var.unit.is_empty() || var.unit == "1" { String::new() } else { format!(" in {}", var.unit) }
                )
            })?;
            set(config, x);
        }
        Access::EnumParam { ty, set, .. } => {
            let x = parse_enum(ty.items, value)
                .ok_or_else(|| format!("{}: \"{value}\" is not one of {}", s.origin, choices(ty.items)))?;
            set(config, x).map_err(|e| format!("{}: {e}", s.origin))?;
        }
        Access::BoolParam { set, .. } => {
            let x = parse_bool(value)
                .ok_or_else(|| format!("{}: \"{value}\" is not a Boolean (use true or false)", s.origin))?;
            set(config, x);
        }
        Access::IntParam { set, .. } => {
            let x = value.parse::<i32>().map_err(|_| {
                format!("{}: \"{value}\" is not an integer ({} is an Integer parameter)", s.origin, s.name)
            })?;
            set(config, x);
        }
        Access::StringParam { set, .. } => set(config, value),
        Access::Mirror { of } => {
            let (name, ..) = choice_param(*of);
            return Err(format!(
                "{}: {} is {name} as an Integer, for FMU importers without Enumeration variables; set {name}={value}",
                s.origin, s.name
            ));
        }
        _ => {
            let what = match var.causality() {
                Causality::CalculatedParameter => "a calculated parameter (computed from the others)",
                Causality::Input => "an FMU input (its value is set while the FMU runs)",
                _ => "an output",
            };
            return Err(format!("{}: {} is {what}, not a settable parameter", s.origin, s.name));
        }
    }
    Ok(())
}

/// The value of parameter `var` in `config`, written so that [`apply`] reads it back exactly
/// (a Real in the shortest form that round-trips, an Enumeration as its code).
pub fn value_text(var: &Variable, config: &Config) -> Option<String> {
    Some(match &var.access {
        Access::RealParam { get, .. } => format!("{:?}", get(config)),
        Access::EnumParam { get, .. } => get(config).to_string(),
        Access::BoolParam { get, .. } => get(config).to_string(),
        Access::IntParam { get, .. } => get(config).to_string(),
        Access::StringParam { get, .. } => get(config),
        _ => return None,
    })
}

/// A finite real number, e.g. `2e4`, `-0.5`; `1_000` is refused (plain Rust float syntax).
fn parse_real(text: &str) -> Option<f64> {
    text.parse::<f64>().ok().filter(|x| x.is_finite())
}

fn parse_bool(text: &str) -> Option<bool> {
    match text.to_ascii_lowercase().as_str() {
        "true" | "1" | "yes" | "on" => Some(true),
        "false" | "0" | "no" | "off" => Some(false),
        _ => None,
    }
}

/// An item value, given as its number or its name (any case).
fn parse_enum(items: &[Item], text: &str) -> Option<i32> {
    if let Ok(x) = text.parse::<i32>() {
        return items.iter().any(|(_, v, _)| *v == x).then_some(x);
    }
    items.iter().find(|(name, _, _)| name.eq_ignore_ascii_case(text)).map(|(_, v, _)| *v)
}

/// "unknown parameter …" with the closest settable names and `list_hint`.
fn unknown_name(name: &str, origin: &str, list_hint: &str) -> String {
    let close = close_names(name);
    let hint = match (close.is_empty(), list_hint.is_empty()) {
        (true, _) => list_hint.to_string(),
        (false, true) => format!("did you mean {}?", close.join(", ")),
        (false, false) => format!("did you mean {}? ({list_hint})", close.join(", ")),
    };
    let sep = if hint.is_empty() { "" } else { "; " };
    format!("{origin}: unknown parameter \"{name}\"{sep}{hint}")
}

/// Settable names close to `name`: same name in another case, same last segment (`Kq` →
/// `lower.Kq`, `upper.Kq`), containing it, or within a small edit distance.
pub fn close_names(name: &str) -> Vec<String> {
    let lower = name.to_ascii_lowercase();
    let last = lower.rsplit('.').next().unwrap_or(&lower).to_string();
    let budget = (lower.chars().count() / 4).clamp(1, 3);
    let mut scored: Vec<(usize, &str)> = variables()
        .iter()
        .filter(|v| is_settable(v))
        .filter_map(|v| {
            let cand = v.name.to_ascii_lowercase();
            let cand_last = cand.rsplit('.').next().unwrap_or(&cand);
            let d = edit_distance(&lower, &cand);
            let score = if cand == lower {
                0
            } else if cand_last == last {
                1
            } else if d <= budget {
                1 + d
            } else if lower.len() >= 3 && cand.contains(&lower) {
                5
            } else {
                return None;
            };
            Some((score, v.name.as_str()))
        })
        .collect();
    scored.sort();
    scored.into_iter().take(6).map(|(_, n)| n.to_string()).collect()
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == cb { prev } else { 1 + prev.min(cur).min(row[j]) };
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_names_of_typos() {
        assert!(close_names("m3").contains(&"m1".to_string()));
        let kq = close_names("Kq");
        assert!(kq.contains(&"lower.Kq".to_string()) && kq.contains(&"upper.Kq".to_string()));
        assert_eq!(close_names("lower.strok")[0], "lower.stroke");
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        let e = apply(&mut Config::default(), &[Setting::new("lower.strok", "1", "t")], "see the list").unwrap_err();
        assert!(e.contains("did you mean lower.stroke") && e.ends_with("(see the list)"), "{e}");
    }

    #[test]
    fn values_by_type() {
        let mut c = Config::default();
        apply(&mut c, &[Setting::new("layout", "EHST", "t"), Setting::new("m2", "2e4", "t")], "").unwrap();
        assert_eq!(c.params.layout, crate::params::Layout::Ehst);
        assert_eq!(c.params.m2, 2e4);
        assert!(apply(&mut c, &[Setting::new("m2", "abc", "t")], "").is_err());
        assert!(apply(&mut c, &[Setting::new("strategy", "3", "t")], "").is_err());
        assert!(apply(&mut c, &[Setting::new("table.a", "3", "t")], "").is_err());
        apply(&mut c, &[Setting::new("signal.seed", "-3", "t")], "").unwrap();
        assert_eq!(c.record.seed, -3);
        assert!(apply(&mut c, &[Setting::new("signal.seed", "1.5", "t")], "").is_err());
        apply(&mut c, &[Setting::new("m2", "-1", "t")], "").unwrap();
        assert!(c.validate().is_err());
    }

    /// The Integer mirrors are for importers without Enumerations; the message names the
    /// Enumeration to set instead (one name per parameter, so "given twice" stays meaningful).
    #[test]
    fn a_mirror_points_at_its_enumeration() {
        let mut c = Config::default();
        let e = apply(&mut c, &[Setting::new("hydraulics.code", "2", "--set hydraulics.code=2")], "").unwrap_err();
        assert!(e.contains("set hydraulics=2"), "{e}");
        assert_eq!(c, Config::default());
    }

    /// What [`value_text`] writes, [`apply`] reads back to the same bits.
    #[test]
    fn value_text_round_trips() {
        let mut c = Config::default();
        let sets = [("m2", "12345.678901234567"), ("isolation.zeta", "0.1"), ("layout", "ehst"), ("signal.seed", "7")];
        apply(&mut c, &sets.map(|(n, v)| Setting::new(n, v, "t")), "").unwrap();
        let again: Vec<Setting> =
            sets.iter().map(|(n, _)| Setting::new(n, &value_text(by_name(n).unwrap().1, &c).unwrap(), "t")).collect();
        let mut d = Config::default();
        apply(&mut d, &again, "").unwrap();
        assert_eq!(c, d);
    }
}
