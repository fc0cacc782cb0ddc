//! `dlst`: the command-line tool of the DLST / EHST model (docs/MODEL.md).
//!
//! - `dlst run`: one case → CSV of every output over time + the metrics of docs/MODEL.md §6;
//! - `dlst cases`: cases 1–11 of docs/MODEL.md §8 × records × variants, in parallel → one tidy CSV;
//! - `dlst metrics`: the metrics row of a run made elsewhere (a CSV of outputs, e.g. DLST.fmu in fmpy);
//! - `dlst design`: the TVC design of each loop and the coupled closed-loop stability;
//! - `dlst params`: the parameters `--set` accepts (the FMU's, from its variable table);
//! - `dlst identify`: the table's frequency response from a noise run (Welch H1, coherence);
//! - `dlst iterate`: offline drive iteration of a record, the drive written as a record;
//! - `dlst drive-update`: one iteration step from files, for tables that run elsewhere.
//!
//! Exit codes: 0 success; 2 the command line cannot be understood (unknown option or parameter,
//! a value that is not a number / not an item, a name given twice); 1 the model refuses the
//! values (non-physical parameter, infeasible design, unstable loop, unreadable record, I/O).

mod cases;
mod design;
mod drive_update;
mod figures;
mod identify;
mod iterate;
mod lab;
mod metrics;
mod motions;
mod plot;
mod report;
mod run;
mod settings;

use clap::{Args, Parser, Subcommand};
use dlst::choice::Choice;
use dlst::params::{Layout, Strategy};
use settings::Setting;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Why the command failed; the variant decides the exit code.
#[derive(Debug)]
pub enum Fail {
    /// The command line cannot be understood (exit code 2).
    Usage(String),
    /// The model refuses the values or the run cannot be done (exit code 1).
    Model(String),
}

const ABOUT: &str = "Double-layer shaking table (DLST) and conventional table (EHST) model of Pan et al. 2022 \
                     (docs/MODEL.md): runs, parameter studies and TVC design";

const LONG_ABOUT: &str = "\
Double-layer shaking table (DLST) and conventional electrohydraulic shaking table (EHST) model of
Pan, Guo, Kang, Wang & Han (2022), as specified in docs/MODEL.md; the same physics as DLST.fmu.

Parameters are the FMU's: any of them is set by name with --set NAME=VALUE (see `dlst params`);
the defaults are the reconstruction of docs/MODEL.md §7. Records: a PEER .AT2 file, a two-column CSV
(time s, acceleration m/s2), a one-column file with --set signal.dt=..., one of the records of
docs/MODEL.md §8 by name (taft, loma-prieta, el-centro, kobe; looked up in --motions, $DLST_MOTIONS or
the working directory), or `builtin` (the synthetic Kanai-Tajimi record, the default).

Exit codes: 0 success; 2 the command line cannot be understood (unknown option or parameter, a
value that is not a number or not an item, a name given twice); 1 the model refuses the values
(non-physical parameter, infeasible design, unstable closed loop, unreadable record, I/O error).";

#[derive(Parser, Debug)]
#[command(name = "dlst", version, about = ABOUT, long_about = LONG_ABOUT, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one case: CSV of every output over time, metrics of docs/MODEL.md §6 on stdout
    #[command(long_about = "\
Run one case: write a CSV of every output over time (columns `time` and every output of
docs/INTERFACE.md but the running peaks *_peak, SI units, one row per reference sample t_k = k*dt, dt = record dt / compression)
and print the metrics of docs/MODEL.md §6: E of the specimen table (DLST upper or EHST) against ref.a
and of the DLST lower table against ref.a_low, the time-domain NRMSE, the peak error, and the
stroke, force, flow and spool demands of each actuator against its capacities. It echoes the
record as recorded (signal.record_pga, signal.record_duration) and as played (signal.duration,
table time), and says whether a demand exceeds its capacity: such a run is still made and flagged
`OVER CAPACITY` with what it exceeded (status `over-capacity` in the row): the linear model
(hydraulics=linear, the default) goes on past a limit as if the actuator had no limit, the nonlinear
one (--set hydraulics=nonlinear) saturates there as a real actuator does.

An unstable parameter set is refused with its eigenvalue (exit code 1), never run.

Examples:
  dlst run --record taft --out taft.csv
  dlst run --record taft --layout ehst
  dlst run --record /path/RSN15_KERN_TAF021.AT2 --strategy 2 --set m2=20000 --set tvc.omega_a=40
  dlst run --record taft --case 4 --metrics-csv row.csv")]
    Run(RunArgs),
    /// Cases 1-11 of docs/MODEL.md §8 × records × variants, in parallel, into one tidy CSV of metrics
    #[command(long_about = cases_help())]
    Cases(CasesArgs),
    /// The metrics row of a run made elsewhere: a CSV of the outputs over time (dlst run --out, fmpy)
    #[command(long_about = "\
Compute the metrics of a run made elsewhere, exactly as `dlst run --metrics-csv` computes them for
its own runs: read a CSV of the outputs over time (the columns `dlst run --out` writes: `time` and
every output name; a result of DLST.fmu recorded by an importer such as fmpy with those names, quoted
or not, works too; other columns are ignored), or the same as a NumPy .npy file of a structured array
(fmpy's result saved with numpy.save; recognised by its content), and write the metrics CSV row (the columns of `dlst
cases`) to --out, and the metrics to the terminal.

The rows are the samples t_k = t_0 + k*dt of the run on the reference's grid (the FMU's
signal.sample_step); the reference is the run's own ref.a and ref.a_low. The parameters (--set,
--layout, --strategy, --case ...) are those of the run, as for `dlst run`: they give the layout, the
capacities and the stability check. A parameter set whose design is infeasible or whose closed loop is
unstable, or a CSV without samples, still writes its row (status and message) and exits with code 1.

Examples:
  dlst run --record taft --out taft.csv && dlst metrics --input taft.csv --label taft
  dlst metrics --input fmpy-result.csv --layout ehst --set m2=20000 --out row.csv
  dlst metrics --input - --out - < run.csv")]
    Metrics(MetricsArgs),
    /// TVC design of each loop (ωh, ζh, ωb, ωc, gains, poles, bandwidth) and coupled stability
    #[command(long_about = "\
Print the TVC design of docs/MODEL.md §3 for each loop of the layout (EHST: one loop of mass m1 + m2;
DLST: lower loop of mass m1, upper loop of mass m2): the hydraulic natural frequency and damping,
the valve frequency, the open-loop gain, ωb and ωc, the six gains, the closed-loop poles and the
-3 dB bandwidth of the tracking response (computed numerically), then the coupled closed loop's
largest eigenvalue real part (stable when negative) and all its eigenvalues.

Names are the FMU's calculated parameters (lower.omega_h, upper.Kafb, closedLoop.maxRealPart...)
and the values are read from the FMU model. An infeasible design (no positive ωb, ωc) is an error
(exit code 1).

Examples:
  dlst design
  dlst design --layout ehst
  dlst design --set m2=40000 --strategy 2")]
    Design(DesignArgs),
    /// Identify the table's frequency response (drive → table.a) from a noise run, as a lab does
    #[command(long_about = "\
Identify the frequency response H from the drive (the signal fed to the controller) to the
acceleration of the specimen-carrying table (table.a), the way a lab measures it: the table (any
layout, strategy and --set, as in `dlst run`) plays seeded band-limited Gaussian noise, and H1 =
Sxy/Sxx and the coherence are estimated with Welch's method (Hann windows, half overlap). The
noise takes the table-time sample step of --record and, by default, 10 % of its RMS. A noise level
or band the table cannot run is an error that says what it can.

The CSV has the columns f_Hz, magnitude, phase_deg, coherence (what `dlst iterate --frf` and `dlst
drive-update --frf` read). --from-run estimates H from a drive and its achieved record made
elsewhere (an FMU with a specimen, a real table) instead of running the model.

Examples:
  dlst identify --record taft --out frf.csv --png frf.png
  dlst identify --record taft --layout ehst --rms 0.3 --noise-band 0.5,200
  dlst identify --from-run noise.csv,achieved.csv --out frf.csv")]
    Identify(identify::IdentifyArgs),
    /// Iterate a drive so that the specimen table reproduces a record (offline drive iteration)
    #[command(long_about = "\
Offline drive iteration (MTS-style, transfer-function iteration): identify H with noise (see
`dlst identify`), then start from the target (the record scaled and compressed as in `dlst run`)
and update the drive with a regularised inverse of H,

    D_{k+1} = D_k + g * IFFT( conj(H)/(|H|^2 + eps*max|H|^2) * FFT(target - achieved_k) ),

until --iterations or --tolerance. Each run's E, NRMSE, delay-aligned NRMSE, delay, peak error and
most-used capacity go to stderr and to --table. Frequencies the table cannot follow (below tvc.f0,
above the loop's reach, poor coherence) are not corrected but measured: their share of the target
and the error floor they leave are reported. If an iteration makes the error grow, its step is
halved (a line search on g, --halvings times at most); if the error still grows the iteration stops
and keeps the best drive, saying why. A drive that exceeds a capacity (stroke, force, flow, spool) is
not written: the iteration stops, names the limit and keeps the best drive within the capacities; if
the target itself exceeds one, no drive is written.

The drive is a record in table time (time s, acceleration m/s2). Any master plays it with
signal.file = drive.csv, signal.pga = 0, signal.compression = 1 (the drive is already scaled and
compressed); `dlst run --record drive.csv --set signal.pga=0 --set signal.compression=1` too.

Examples:
  dlst iterate --record taft --out drive.csv --png iterate.png
  dlst iterate --record kobe --layout ehst --iterations 8 --gain 0.6 --tolerance 0.001")]
    Iterate(iterate::IterateArgs),
    /// One drive update from files (target, achieved, drive, H), and the metrics of the achieved
    #[command(
        name = "drive-update",
        long_about = "\
One step of the drive iteration for a table that runs elsewhere: reads the target, the achieved
acceleration and the drive that was played (records on one time grid: time s, acceleration m/s2),
prints the laboratory metrics of the achieved motion against the target (E, NRMSE, delay-aligned
NRMSE, delay, peak error, correlation, PGA error, response-spectrum share within +-10 %) and, with
--out and --frf, writes the next drive D + g * IFFT(Hreg^-1 * FFT(target - achieved)).

Examples:
  dlst drive-update --target target.csv --achieved achieved.csv --report metrics.csv
  dlst drive-update --target target.csv --achieved a1.csv --drive d1.csv --frf frf.csv --out d2.csv"
    )]
    DriveUpdate(drive_update::DriveUpdateArgs),
    /// List the parameters --set accepts, with defaults, units and meaning
    Params,
}

/// A `--layout`/`--strategy` value: an item name in any case or a code, exactly as `--set` and
/// the FMU read them ([`Choice::parse`]).
fn parse_choice<T: Choice>(text: &str) -> Result<T, String> {
    T::parse(text).ok_or_else(|| format!("\"{text}\" is not one of {}", T::choices()))
}

/// `dlst cases --help`: the text, then the CSV's columns from the table that writes them.
fn cases_help() -> String {
    let columns: String =
        report::COLUMNS.iter().map(|(name, meaning, _)| format!("\n  {name:<22} {meaning}")).collect();
    format!(
        "{}\n\nColumns of the CSV:{columns}",
        r#"Run cases 1-11 of docs/MODEL.md §8 (1-5: m2/m1 = 0.25, 0.5, 1, 2, 4 with m1 fixed; 6-9: k_iso/k0 =
0.25, 0.5, 2, 4 at ratio 1; 10, 11: case 3 with c = 1 and 2.5; case 3 is c = 5) on each record, for
each variant: s1 (strategy 1, base compensation on), s1-nobc (strategy 1 without base
compensation), s2 (strategy 2) and ehst (the conventional table of mass m1 + m2).

The runs go in parallel (rayon) with a progress bar on stderr (hidden when stderr is not a
terminal). The CSV has one row per case × record × variant, in that order; a run that cannot be
done is a row too: status `unstable` with the offending eigenvalue (max_real_part,
eigenvalue_im), or `infeasible` / `error` with the message; a run that exceeds a capacity has
status `over-capacity`, its metrics, and what it exceeded in `message`. Metrics are in SI units and
fractions (E = 0.0121 is 1.21 %); the columns are listed at the end.

--set changes the base parameters of every case; the cases then set m2 = ratio × m1,
isolation.k = ratio × (base isolation.k) and, in cases 10 and 11, signal.compression.

Examples:
  dlst cases --out cases.csv
  dlst cases --records taft --cases 1-5 --variants s1,s2
  dlst cases --records builtin --cases 3 --set tvc.omega_a=40
  dlst cases --records taft --cases 3,10 --hydraulics linear,nonlinear"#
            .trim_end()
    )
}

fn set_help() -> String {
    format!(
        "Set an FMU parameter by name (repeatable), e.g. --set m2=20000 --set lower.Kq=0.02 --set \
         layout=EHST. Reals take a number, enumerations their number or item name, Booleans true/false. \
         --set is applied after the defaults of docs/MODEL.md §7 and together with the shortcut options (a \
         name given twice is an error); `dlst params` lists defaults, units and meaning. Names:\n{}",
        settings::names_for_help()
    )
}

/// Options that define the model (shared by run and design).
#[derive(Args, Debug)]
pub struct ModelArgs {
    /// Table layout: EHST (conventional single table of mass m1 + m2) or DLST, any case, or 1, 2
    /// (shortcut for --set layout=...)
    #[arg(long, value_name = "EHST|DLST", value_parser = parse_choice::<Layout>)]
    pub layout: Option<Layout>,
    /// DLST control strategy: 1 (upper table tracks the whole record, absolute feedback) or 2
    /// (upper table tracks the high-frequency part, relative feedback) (shortcut for --set
    /// strategy=...)
    #[arg(long, value_name = "1|2", value_parser = parse_choice::<Strategy>)]
    pub strategy: Option<Strategy>,
    /// Strategy 1 without base-motion compensation (shortcut for --set baseCompensation=false)
    #[arg(long)]
    pub no_base_compensation: bool,
    /// Set an FMU parameter by name (repeatable); `dlst params` lists them
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = settings::parse_set, long_help = set_help())]
    pub set: Vec<Setting>,
}

impl ModelArgs {
    /// The shortcut options as settings, followed by `--set` in the order given.
    pub fn settings(&self) -> Vec<Setting> {
        let mut s = Vec::new();
        if let Some(l) = self.layout {
            s.push(Setting::new("layout", &l.code().to_string(), format!("--layout {}", l.item_name())));
        }
        if let Some(st) = self.strategy {
            s.push(Setting::new("strategy", &st.code().to_string(), format!("--strategy {}", st.code())));
        }
        if self.no_base_compensation {
            s.push(Setting::new("baseCompensation", "false", "--no-base-compensation"));
        }
        s.extend(self.set.iter().cloned());
        s
    }
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Record: a file (.AT2, time/acceleration CSV), taft, loma-prieta, el-centro, kobe, or builtin
    #[arg(short, long, value_name = "RECORD")]
    pub record: Option<String>,
    /// Apply case N of docs/MODEL.md §8 (1-11) on top of the parameters
    #[arg(long, value_name = "N")]
    pub case: Option<u32>,
    /// Where to write the time-series CSV ("-" = stdout; the metrics then go to stderr)
    #[arg(short, long, value_name = "FILE", default_value = "dlst-run.csv")]
    pub out: PathBuf,
    /// Also write the metrics as one CSV row with the columns of `dlst cases`
    #[arg(long, value_name = "FILE")]
    pub metrics_csv: Option<PathBuf>,
    /// Also draw the response spectra of table.a and ref.a (with the ±10 % band) and the
    /// acceleration around the peak into this PNG
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Folder of the named records [default: $DLST_MOTIONS, else the working directory]
    #[arg(long, value_name = "DIR")]
    pub motions: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
}

#[derive(Args, Debug)]
pub struct CasesArgs {
    /// Comma-separated records: taft, loma-prieta, el-centro, kobe, builtin, or file paths
    #[arg(long, value_name = "LIST", default_value = "taft,loma-prieta,el-centro,kobe")]
    pub records: String,
    /// Cases to run: numbers and ranges, e.g. 1-5,10
    #[arg(long, value_name = "LIST", default_value = "1-11")]
    pub cases: String,
    /// Variants to run: s1, s1-nobc, s2, ehst
    #[arg(long, value_name = "LIST", default_value = "s1,s1-nobc,s2,ehst")]
    pub variants: String,
    /// Servo-hydraulics models to run each case with: linear, nonlinear (or both, e.g.
    /// linear,nonlinear) [default: the base parameters' `hydraulics`]
    #[arg(long, value_name = "LIST")]
    pub hydraulics: Option<String>,
    /// Where to write the metrics CSV ("-" = stdout)
    #[arg(short, long, value_name = "FILE", default_value = "dlst-cases.csv")]
    pub out: PathBuf,
    /// Worker threads [default: one per CPU]
    #[arg(short, long, value_name = "N", value_parser = clap::value_parser!(usize))]
    pub jobs: Option<usize>,
    /// Do not draw the progress bar
    #[arg(long)]
    pub no_progress: bool,
    /// Folder of the named records [default: $DLST_MOTIONS, else the working directory]
    #[arg(long, value_name = "DIR")]
    pub motions: Option<PathBuf>,
    /// Set a base parameter of every case by FMU name (repeatable); `dlst params` lists them
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = settings::parse_set, long_help = set_help())]
    pub set: Vec<Setting>,
}

#[derive(Args, Debug)]
pub struct MetricsArgs {
    /// CSV or .npy of the outputs over time: `time` and every output ("-" = stdin)
    #[arg(short, long, value_name = "FILE")]
    pub input: PathBuf,
    /// Where to write the metrics row, with its header ("-" = stdout; the metrics then go to stderr)
    #[arg(short, long, value_name = "FILE", default_value = "-")]
    pub out: PathBuf,
    /// The row's record column [default: the input path]
    #[arg(long, value_name = "TEXT")]
    pub label: Option<String>,
    /// The run was case N (1-11) of `dlst cases`, applied on top of the parameters
    #[arg(long, value_name = "N")]
    pub case: Option<u32>,
    /// Also draw the response spectra of table.a and ref.a (with the ±10 % band) and the
    /// acceleration around the peak into this PNG, as `dlst run --plot` does
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
}

#[derive(Args, Debug)]
pub struct DesignArgs {
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Writes `bytes` to `path` (`-` = stdout), with the path in the error.
pub fn write_output(path: &Path, bytes: &[u8]) -> Result<(), Fail> {
    if path.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        return out
            .write_all(bytes)
            .and_then(|_| out.flush())
            .map_err(|e| Fail::Model(format!("cannot write to stdout: {e}")));
    }
    std::fs::write(path, bytes).map_err(|e| Fail::Model(format!("cannot write {}: {e}", path.display())))
}

fn design_main(args: &DesignArgs) -> Result<(), Fail> {
    let sets = args.model.settings();
    let config = cases::base_config(&sets)?;
    settings::validate(&config)?;
    print!("{}", design::text(&config)?);
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(a) => run::main(a),
        Command::Cases(a) => cases::main(a),
        Command::Metrics(a) => metrics::main(a),
        Command::Design(a) => design_main(a),
        Command::Identify(a) => identify::main(a),
        Command::Iterate(a) => iterate::main(a),
        Command::DriveUpdate(a) => drive_update::main(a),
        Command::Params => {
            print!("{}", settings::list());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Fail::Usage(m)) => {
            eprintln!("error: {m}\n\nFor more information, try '--help'.");
            ExitCode::from(2)
        }
        Err(Fail::Model(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(1)
        }
    }
}
