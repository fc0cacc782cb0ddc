//! `cargo run --release -p dlst-fmu -- [--motion FILE] [--set NAME=VALUE]... [--out DLST.fmu] [--library libdlst.so]`
//!
//! Builds the FMU binary (unless `--library` names one) and writes the `.fmu`.

use dlst::settings::parse_set;
use dlst_fmu::{build_cdylib, package, workspace_root, Baked, Package};
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: dlst-fmu [--motion FILE] [--set NAME=VALUE]... [--out PATH] [--library PATH]
  --motion FILE     bake a record (.AT2 or CSV) into resources/ as the default signal.file
  --set NAME=VALUE  bake a parameter's start value (repeatable; e.g. layout=EHST, m2=20000): the
                    modelDescription.xml start and the FMU's default when the master sets nothing
  --out PATH        where to write the FMU (default: target/fmu/DLST.fmu)
  --library PATH    package this libdlst.so instead of building it";

fn main() -> ExitCode {
    match run() {
        Ok(out) => {
            println!("wrote {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("dlst-fmu: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<PathBuf, String> {
    let mut motion = None;
    let mut out = workspace_root().join("target/fmu/DLST.fmu");
    let mut library = None;
    let mut settings = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{arg} needs a value\n{USAGE}"));
        match arg.as_str() {
            "--motion" => motion = Some(PathBuf::from(value()?)),
            "--out" => out = PathBuf::from(value()?),
            "--library" => library = Some(PathBuf::from(value()?)),
            "--set" => settings.push(parse_set(&value()?)?),
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            _ => return Err(format!("unknown option {arg}\n{USAGE}")),
        }
    }
    // Checked before the (long) build of the binary.
    let baked = Baked::new(&settings)?;
    let library = match library {
        Some(l) => l,
        None => build_cdylib()?,
    };
    package(&Package { library: &library, motion: motion.as_deref(), baked: &baked, out: &out })?;
    Ok(out)
}
