//! `--set NAME=VALUE`: any FMU parameter by its FMU name, parsed by [`dlst::settings`] (the
//! packager's `--set` and the FMU's baked start values use the same parser), so that the CLI
//! accepts exactly the names, types and enumeration items of `DLST.fmu` and validates the result
//! with the same checks.

use crate::Fail;
use dlst::choice::choices;
use dlst::config::{Config, Source};
use dlst::fmi::variables::{variables, Access};
use dlst::settings::is_settable;
pub use dlst::settings::{parse_set, Setting};

/// Applies `settings` ([`dlst::settings::apply`]); every error is a usage error: the name or
/// the value cannot be understood. Whether the values are physical is decided afterwards by
/// [`validate`].
pub fn apply(config: &mut Config, settings: &[Setting]) -> Result<(), Fail> {
    dlst::settings::apply(config, settings, "`dlst params` lists them all").map_err(Fail::Usage)
}

/// The checks the FMU makes when a parameter is set ([`Config::validate`]; a failure is a model
/// error), and that the reference is a whole record.
pub fn validate(config: &Config) -> Result<(), Fail> {
    dlst::settings::validate(config).map_err(Fail::Model)?;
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
    fn usage_and_model_errors() {
        let mut c = Config::default();
        let Err(Fail::Usage(e)) = apply(&mut c, &[Setting::new("m3", "1", "--set m3=1")]) else {
            panic!("m3 was accepted")
        };
        assert!(e.contains("did you mean") && e.contains("`dlst params` lists them all"), "{e}");
        apply(&mut c, &[Setting::new("m2", "-1", "t")]).unwrap();
        assert!(matches!(validate(&c), Err(Fail::Model(_))));
    }

    #[test]
    fn mirrors_are_not_listed() {
        assert!(!list().contains("hydraulics.code") && !names_for_help().contains(".code"));
    }
}
