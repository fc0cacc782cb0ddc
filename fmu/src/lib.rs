//! Packager of `DLST.fmu`: builds the cdylib, writes the generated `modelDescription.xml` and
//! `documentation/` (index.html and the schematic), and zips them per the FMI 2.0 rules (deflate, forward slashes,
//! `modelDescription.xml` at the root, the binary as `binaries/linux64/<modelIdentifier>.so`).

pub mod documentation;

use dlst::case::UNSTABLE_REMEDIES;
use dlst::config::{prepare, Config};
use dlst::fmi::dlst::{parse_baked_parameters, BAKED_MOTION_FILE, BAKED_PARAMETERS_FILE};
use dlst::fmi::variables::{by_name, description, guid_of, MODEL_IDENTIFIER};
use dlst::records::read_record;
use dlst::settings::{apply, validate, value_text, Setting};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// The workspace root (where `cargo build` is run).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("fmu/ has a parent").to_path_buf()
}

/// The target of the FMU binary, and the oldest glibc it must load with: 2.17 (RHEL 7, and so
/// RHEL 8, Ubuntu 20.04 and most HPC clusters). Linked against the build machine's glibc it
/// needed 2.34 (for the `pthread_key_*` symbols std uses), so `cargo-zigbuild` links it
/// against 2.17's symbol versions (`--target x86_64-unknown-linux-gnu.2.17`).
pub const TARGET: &str = "x86_64-unknown-linux-gnu";
pub const GLIBC: &str = "2.17";

/// Linker flags of the FMU binary. `-z nodelete`: the library keeps one-time allocations in
/// statics (the variable table, the GUID, every `OnceLock`, std's own) that nothing frees; if
/// `dlclose` unmapped it, each load → unload cycle of an importer would leak them (found by
/// `scripts/leakcheck.sh`, docs/RELIABILITY.md). With it the next `dlopen` reuses the mapping.
const LINK_ARGS: [&str; 2] = ["-C", "link-arg=-Wl,-z,nodelete"];

/// Builds the FMU binary and returns its path: with `cargo-zigbuild` for [`TARGET`] and
/// [`GLIBC`] (`cargo-zigbuild rustc --release -p dlst --lib --crate-type cdylib --target
/// x86_64-unknown-linux-gnu.2.17`; the manifest declares the library as an rlib only, see Cargo.toml).
/// `cargo-zigbuild` and zig come from the project's venv (`scripts/requirements.txt`; its
/// `bin` is put first on the `PATH`, where `cargo-zigbuild` finds `python3 -m ziglang`) or the
/// `PATH`. Without them, a plain `cargo build` with a warning (that binary needs the build
/// machine's glibc), except under `CI=true`, where the shipped binary must be the portable one.
pub fn build_cdylib() -> Result<PathBuf, String> {
    let root = workspace_root();
    let path = std::env::join_paths(
        std::iter::once(root.join(".venv/bin"))
            .chain(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())),
    )
    .map_err(|e| format!("cannot make the PATH for cargo-zigbuild: {e}"))?;
    let zigbuild = std::env::split_paths(&path).map(|d| d.join("cargo-zigbuild")).find(|p| p.is_file());
    let ci = std::env::var("CI").is_ok_and(|v| v.eq_ignore_ascii_case("true"));
    let (mut command, out_dir) = match zigbuild {
        Some(exe) => {
            let mut c = Command::new(exe);
            c.args(["rustc", "--release", "-p", "dlst", "--lib", "--crate-type", "cdylib"]);
            c.args(["--target", &format!("{TARGET}.{GLIBC}")]);
            c.env("PATH", &path);
            (c, Path::new(TARGET).join("release"))
        }
        None if ci => {
            return Err("cargo-zigbuild not found (in .venv/bin or on the PATH): under CI=true the FMU binary must \
                        be built against glibc 2.17; run `bash scripts/venv.sh`, which installs it and zig"
                .into())
        }
        None => {
            eprintln!(
                "dlst-fmu: warning: cargo-zigbuild not found (run `bash scripts/venv.sh`); building with plain cargo: \
                 this DLST.so needs the glibc of this machine, not {GLIBC}"
            );
            let mut c = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
            c.args(["rustc", "--release", "-p", "dlst", "--lib", "--crate-type", "cdylib"]);
            (c, PathBuf::from("release"))
        }
    };
    command.arg("--").args(LINK_ARGS);
    let status = command.current_dir(&root).status().map_err(|e| format!("cannot run {command:?}: {e}"))?;
    if !status.success() {
        return Err(format!("the build of the FMU binary failed ({status}): {command:?}"));
    }
    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
    let lib = target.join(out_dir).join("libdlst.so");
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(format!("the build did not produce {}", lib.display()))
    }
}

/// What goes into the FMU.
pub struct Package<'a> {
    /// The built `libdlst.so`.
    pub library: &'a Path,
    /// A record to bake into `resources/` as the default of `signal.file`.
    pub motion: Option<&'a Path>,
    /// Start values to bake in (`--set NAME=VALUE`, [`Baked::new`]).
    pub baked: &'a Baked,
    /// The `.fmu` to write.
    pub out: &'a Path,
}

/// Start values baked into the FMU: the model description's `start` values, its GUID and the
/// FMU's own defaults ([`BAKED_PARAMETERS_FILE`]) are all written from [`Baked::defaults`].
#[derive(Clone, Debug, Default)]
pub struct Baked {
    /// The built-in defaults with the baked values applied.
    pub defaults: Config,
    /// The baked parameters, in the order given.
    pub names: Vec<String>,
}

impl Baked {
    /// Parses and checks `settings` as the FMU's `fmi2Set*` would: unknown names (with the
    /// closest ones), variables that are no parameter, values that are no number or item, and
    /// out-of-range values are refused, and so are values the controllers cannot be designed for
    /// (the FMU could never initialise by default); an unstable loop is warned about.
    pub fn new(settings: &[Setting]) -> Result<Baked, String> {
        let mut defaults = Config::default();
        apply(&mut defaults, settings, "the FMU's documentation/index.html lists them all")?;
        if let Some(s) = settings.iter().find(|s| s.value.contains(['\n', '\r'])) {
            return Err(format!("{}: a baked value is one line", s.origin));
        }
        validate(&defaults)?;
        if !settings.is_empty() {
            // The design from the baked values, as fmi2ExitInitializationMode makes it (the record,
            // built-in here, only sets the reference, not the design).
            let mut probe = defaults.clone();
            probe.record.file.clear();
            let p = prepare(&probe, None)
                .map_err(|e| format!("with the baked start values the FMU could not initialise: {e}"))?;
            if p.max_real_part >= 0.0 {
                eprintln!(
                    "dlst-fmu: warning: with the baked start values the coupled closed loop is unstable (largest \
                     eigenvalue real part {:.4} 1/s); the FMU warns at initialisation and its runs stop when the \
                     response leaves physical bounds; {UNSTABLE_REMEDIES}",
                    p.max_real_part
                );
            }
        }
        Ok(Baked { defaults, names: settings.iter().map(|s| s.name.clone()).collect() })
    }

    /// The content of [`BAKED_PARAMETERS_FILE`]: one `NAME=VALUE` line per baked parameter,
    /// `None` without any.
    pub fn file_text(&self) -> Option<String> {
        (!self.names.is_empty()).then(|| {
            self.names
                .iter()
                .filter_map(|n| by_name(n).and_then(|(_, v)| value_text(v, &self.defaults)))
                .zip(&self.names)
                .map(|(value, name)| format!("{name}={value}\n"))
                .collect()
        })
    }
}

/// The model description (XML) for the FMU's defaults: the built-in record, or `motion` baked
/// in, and the `baked` start values. Its GUID is that of the baked start values ([`guid_of`]).
pub fn model_description_xml(motion: Option<&Path>, baked: &Baked) -> Result<String, String> {
    let mut defaults = baked.defaults.clone();
    let guid = guid_of(&defaults);
    let stop = match motion {
        None => defaults.builtin_duration(),
        Some(path) => {
            if !defaults.record.file.is_empty() {
                return Err(
                    "signal.file is given twice: bake the record with --motion or set signal.file, not both".into()
                );
            }
            let record = read_record(path, None).map_err(|e| e.to_string())?;
            defaults.record.file = baked_name(path)?;
            record.duration() / defaults.signal.compression
        }
    };
    let mut md = description(&defaults, stop);
    md.guid = guid;
    md.to_xml().map_err(|e| e.to_string())
}

fn baked_name(path: &Path) -> Result<String, String> {
    path.file_name()
        .and_then(|n| n.to_str())
        .map(str::to_string)
        .ok_or_else(|| format!("{} has no usable file name", path.display()))
}

/// Writes the `.fmu`.
pub fn package(p: &Package) -> Result<(), String> {
    let xml = model_description_xml(p.motion, p.baked)?;
    let binary = std::fs::read(p.library).map_err(|e| format!("{}: {e}", p.library.display()))?;
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), xml.into_bytes()),
        (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), binary),
    ];
    let baked = p.motion.map(baked_name).transpose()?;
    entries.extend(
        documentation::files(baked.as_deref(), p.baked)
            .into_iter()
            .map(|(path, bytes)| (format!("documentation/{path}"), bytes)),
    );
    if let Some(motion) = p.motion {
        let name = baked_name(motion)?;
        let bytes = std::fs::read(motion).map_err(|e| format!("{}: {e}", motion.display()))?;
        entries.push((format!("resources/{name}"), bytes));
        entries.push((format!("resources/{BAKED_MOTION_FILE}"), format!("{name}\n").into_bytes()));
    }
    if let Some(text) = p.baked.file_text() {
        // Read back as the FMU reads it, so a value that would not survive the trip is caught here.
        let mut check = Config::default();
        apply(&mut check, &parse_baked_parameters(&text)?, "")?;
        if check != p.baked.defaults {
            return Err(format!("the baked start values do not read back as written:\n{text}"));
        }
        entries.push((format!("resources/{BAKED_PARAMETERS_FILE}"), text.into_bytes()));
    }
    if let Some(dir) = p.out.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let file = std::fs::File::create(p.out).map_err(|e| format!("{}: {e}", p.out.display()))?;
    let mut zip = ZipWriter::new(file);
    // A fixed timestamp keeps the archive reproducible.
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(&bytes).map_err(|e| format!("{name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("{}: {e}", p.out.display()))?;
    Ok(())
}
