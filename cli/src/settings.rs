//! `--set NAME=VALUE`: any FMU parameter by its FMU name, through the FMU's own variable table
//! (`dlst::fmi::variables`), so that the CLI accepts exactly the names, types and enumeration
//! items of `DLST.fmu` and validates the result with the same checks.

use crate::Fail;
use dlst::choice::{choices, Item};
use dlst::config::{Config, Source};
use dlst::fmi::variables::{by_name, choice_param, variables, Access, Variable};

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

/// Parses `NAME=VALUE` (the clap value parser of `--set`).
pub fn parse_set(text: &str) -> Result<Setting, String> {
    match text.split_once('=') {
        Some((name, value)) if !name.trim().is_empty() => {
            Ok(Setting::new(name.trim(), value.trim(), format!("--set {text}")))
        }
        _ => Err(format!("\"{text}\" is not NAME=VALUE (for example m2=20000 or layout=EHST)")),
    }
}

/// True for the variables `--set` can change: the FMU's parameters (not calculated parameters,
/// inputs or outputs).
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
/// Every error is a usage error: the name or the value cannot be understood. Whether the values
/// are physical is decided afterwards by [`validate`].
pub fn apply(config: &mut Config, settings: &[Setting]) -> Result<(), Fail> {
    for (i, s) in settings.iter().enumerate() {
        if let Some(first) = settings[..i].iter().find(|f| f.name == s.name) {
            return Err(Fail::Usage(format!(
                "parameter {} is given twice ({} and {}); give it once",
                s.name, first.origin, s.origin
            )));
        }
        set_one(config, s)?;
    }
    Ok(())
}

fn set_one(config: &mut Config, s: &Setting) -> Result<(), Fail> {
    let Some((_, var)) = by_name(&s.name) else {
        return Err(Fail::Usage(unknown_name(&s.name, &s.origin)));
    };
    let value = s.value.as_str();
    match &var.access {
        Access::RealParam { set, .. } => {
            let x = parse_real(value).ok_or_else(|| {
                Fail::Usage(format!(
                    "{}: \"{value}\" is not a number ({} is a Real parameter{})",
                    s.origin,
                    s.name,
                    if var.unit.is_empty() || var.unit == "1" { String::new() } else { format!(" in {}", var.unit) }
                ))
            })?;
            set(config, x);
        }
        Access::EnumParam { ty, set, .. } => {
            let x = parse_enum(ty.items, value)
                .ok_or_else(|| Fail::Usage(format!("{}: \"{value}\" is not one of {}", s.origin, choices(ty.items))))?;
            set(config, x).map_err(|e| Fail::Usage(format!("{}: {e}", s.origin)))?;
        }
        Access::BoolParam { set, .. } => {
            let x = parse_bool(value).ok_or_else(|| {
                Fail::Usage(format!("{}: \"{value}\" is not a Boolean (use true or false)", s.origin))
            })?;
            set(config, x);
        }
        Access::IntParam { set, .. } => {
            let x = value.parse::<i32>().map_err(|_| {
                Fail::Usage(format!("{}: \"{value}\" is not an integer ({} is an Integer parameter)", s.origin, s.name))
            })?;
            set(config, x);
        }
        Access::StringParam { set, .. } => set(config, value),
        Access::Mirror { of } => {
            let (name, ..) = choice_param(*of);
            return Err(Fail::Usage(format!(
                "{}: {} is {name} as an Integer, for FMU importers without Enumeration variables; give --set \
                 {name}={value}",
                s.origin, s.name
            )));
        }
        _ => {
            let what = match var.causality() {
                model_description::Causality::CalculatedParameter => {
                    "a calculated parameter (computed from the others; `dlst design` prints it)"
                }
                model_description::Causality::Input => "an FMU input (the CLI runs whole records without inputs)",
                _ => "an output (it is a column of the CSV that `dlst run` writes)",
            };
            return Err(Fail::Usage(format!("{}: {} is {what}, not a settable parameter", s.origin, s.name)));
        }
    }
    Ok(())
}

/// A finite real number, e.g. `2e4`, `-0.5`, `1_000` is refused (plain Rust float syntax).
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

/// "unknown parameter …" with the closest settable names.
fn unknown_name(name: &str, origin: &str) -> String {
    let close = close_names(name);
    let hint = if close.is_empty() {
        "run `dlst params` for the list of parameters".to_string()
    } else {
        format!("did you mean {}? (`dlst params` lists them all)", close.join(", "))
    };
    format!("{origin}: unknown parameter \"{name}\"; {hint}")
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

/// The checks the FMU makes when a parameter is set ([`Config::validate`]; a failure is a model
/// error), and that the reference is a whole record.
pub fn validate(config: &Config) -> Result<(), Fail> {
    config.validate().map_err(Fail::Model)?;
    if config.source == Source::Input {
        return Err(Fail::Usage(
            "signal.source = 2 (input) streams the reference through the FMU input a_in; the CLI runs whole \
             records: leave signal.source = 1 (record) and give the record with --record"
                .into(),
        ));
    }
    Ok(())
}

/// The text of `dlst params`: every settable parameter with its type, default, unit and meaning.
pub fn list() -> String {
    let defaults = Config::default();
    let mut out =
        String::from("Parameters of DLST.fmu, settable with --set NAME=VALUE (defaults: docs/MODEL.md §7):\n\n");
    let rows: Vec<(String, String, String, String)> = variables()
        .iter()
        .filter(|v| is_settable(v))
        .map(|v| {
            let (ty, default) = match &v.access {
                Access::RealParam { get, .. } => ("Real".to_string(), format!("{}", get(&defaults))),
                Access::EnumParam { ty, get, .. } => {
                    (format!("Enum: {}", choices(ty.items)), get(&defaults).to_string())
                }
                Access::BoolParam { get, .. } => ("Boolean".to_string(), get(&defaults).to_string()),
                Access::IntParam { get, .. } => ("Integer".to_string(), get(&defaults).to_string()),
                Access::StringParam { get, .. } => ("String".to_string(), format!("\"{}\"", get(&defaults))),
                _ => (String::new(), String::new()),
            };
            (v.name.clone(), default, v.unit.to_string(), format!("{} [{ty}]", v.description))
        })
        .collect();
    let w0 = rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
    let w1 = rows.iter().map(|r| r.1.chars().count()).max().unwrap_or(0);
    let w2 = rows.iter().map(|r| r.2.chars().count()).max().unwrap_or(0);
    for (name, default, unit, description) in rows {
        out.push_str(&format!("  {name:<w0$}  {default:>w1$}  {unit:<w2$}  {description}\n"));
    }
    out
}

/// Short list of the settable names for `--set`'s long help.
pub fn names_for_help() -> String {
    let names: Vec<&str> = variables().iter().filter(|v| is_settable(v)).map(|v| v.name.as_str()).collect();
    let mut lines = Vec::new();
    let mut line = String::new();
    for n in names {
        if !line.is_empty() && line.len() + n.len() + 2 > 92 {
            line.push(',');
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push_str(", ");
        }
        line.push_str(n);
    }
    lines.push(line);
    lines.join("\n")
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
    }

    #[test]
    fn values_by_type() {
        let mut c = Config::default();
        apply(&mut c, &[Setting::new("layout", "EHST", "t"), Setting::new("m2", "2e4", "t")]).unwrap();
        assert_eq!(c.params.layout, dlst::params::Layout::Ehst);
        assert_eq!(c.params.m2, 2e4);
        assert!(matches!(apply(&mut c, &[Setting::new("m2", "abc", "t")]), Err(Fail::Usage(_))));
        assert!(matches!(apply(&mut c, &[Setting::new("strategy", "3", "t")]), Err(Fail::Usage(_))));
        assert!(matches!(apply(&mut c, &[Setting::new("table.a", "3", "t")]), Err(Fail::Usage(_))));
        apply(&mut c, &[Setting::new("signal.seed", "-3", "t")]).unwrap();
        assert_eq!(c.record.seed, -3);
        assert!(matches!(apply(&mut c, &[Setting::new("signal.seed", "1.5", "t")]), Err(Fail::Usage(_))));
        apply(&mut c, &[Setting::new("m2", "-1", "t")]).unwrap();
        assert!(matches!(validate(&c), Err(Fail::Model(_))));
    }

    /// The FMU's Integer mirrors are for importers without Enumerations; the CLI names the
    /// Enumeration to set instead (one name per parameter, so "given twice" stays meaningful).
    #[test]
    fn a_mirror_points_at_its_enumeration() {
        let mut c = Config::default();
        let Err(Fail::Usage(e)) = apply(&mut c, &[Setting::new("hydraulics.code", "2", "--set hydraulics.code=2")])
        else {
            panic!("hydraulics.code was accepted")
        };
        assert!(e.contains("give --set hydraulics=2"), "{e}");
        assert_eq!(c, Config::default());
        assert!(!list().contains("hydraulics.code") && !names_for_help().contains(".code"));
    }
}
