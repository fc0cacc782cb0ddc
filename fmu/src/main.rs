//! `cargo run --release -p dlst-fmu -- [--motion FILE] [--out DLST.fmu] [--library libdlst.so]`
//!
//! Builds the FMU binary (unless `--library` names one) and writes the `.fmu`.

use dlst_fmu::{build_cdylib, package, workspace_root, Package};
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: dlst-fmu [--motion FILE] [--out PATH] [--library PATH]
  --motion FILE   bake a record (.AT2 or CSV) into resources/ as the default signal.file
  --out PATH      where to write the FMU (default: target/fmu/DLST.fmu)
  --library PATH  package this libdlst.so instead of building it";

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
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{arg} needs a value\n{USAGE}"));
        match arg.as_str() {
            "--motion" => motion = Some(PathBuf::from(value()?)),
            "--out" => out = PathBuf::from(value()?),
            "--library" => library = Some(PathBuf::from(value()?)),
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            _ => return Err(format!("unknown option {arg}\n{USAGE}")),
        }
    }
    let library = match library {
        Some(l) => l,
        None => build_cdylib()?,
    };
    package(&Package { library: &library, motion: motion.as_deref(), out: &out })?;
    Ok(out)
}
