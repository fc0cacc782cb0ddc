//! criterion benchmarks of the physics core and the FMU (issue "Performance"); the figures and
//! how to read them are in `docs/PERFORMANCE.md`.
//!
//! ```sh
//! cargo bench --bench dlst            # everything (~10 min)
//! cargo bench --bench dlst -- taft/   # one group
//! ```
//!
//! After the benchmarks the binary prints a summary of the criterion medians of this run, the
//! scaling table (time per sample against the record length) and the memory report (a counting
//! global allocator: bytes an FMU instance keeps, and its transient peak, with a 2^20-sample
//! record). `DLST_BENCH_PROFILE=<workload>` runs one workload once, without criterion, for
//! `valgrind --tool=callgrind --toggle-collect='*profile_*'` (workloads: see [`profile`]);
//! `DLST_BENCH_TIME=<runs>` times the whole Taft run through both APIs for `scripts/bench.py`
//! ([`time_runs`]).
//!
//! Records: Taft (`RSN15_KERN_TAF021.AT2`) from the ground-motion folder of the tests
//! (`tests/support/motions.rs`); without it the built-in synthetic record is used and a note says so.

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput};
use dlst::case::{run_case, LabMetrics, ModelTable};
use dlst::design::design;
use dlst::identify::{identify, segment_for, Noise, RESOLUTION};
use dlst::iterate::{iterate, Settings as IterationSettings};
use dlst::params::{HydraulicsModel, Params};
use dlst::plant::Output;
use dlst::records::{read_record, Record};
use dlst::signal::{fft_split, Parts, Reference, SignalParams};
use dlst::sim::{Excitation, Simulation};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

#[path = "../tests/support/counting.rs"]
mod counting;
#[path = "../tests/support/fmu.rs"]
mod fmu;
use counting::{live, mark, peak};
use fmu::{tiled, write_at2, Fmu, H, READ};

// ---------------------------------------------------------------------------------------------
// Inputs.

const TAFT: &str = "RSN15_KERN_TAF021.AT2";
#[path = "../tests/support/motions.rs"]
#[allow(dead_code)]
mod motions;

/// The Taft record and its path, or the built-in synthetic record (path `None`) with a note.
fn taft() -> (Record, Option<PathBuf>) {
    let path = motions::motions_folder().join(TAFT);
    match read_record(&path, None) {
        Ok(r) => (r, Some(path)),
        Err(e) => {
            eprintln!("note: {e}; benchmarking the built-in dlst::synthetic::default_record() instead of Taft");
            (dlst::synthetic::default_record(), None)
        }
    }
}

/// A deterministic broadband signal (xorshift noise) of `n` samples, for the FFT split.
fn noise(n: usize) -> Vec<f64> {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

fn reference(record: &Record) -> Arc<Reference> {
    Arc::new(Reference::from_record(record, &SignalParams::default()).unwrap())
}

fn simulation(p: &Params, r: &Arc<Reference>) -> Simulation {
    Simulation::new(p, &design(p).unwrap(), Excitation::Record(r.clone()))
}

/// Number of `H` steps that cover `duration`.
fn steps(duration: f64) -> usize {
    (duration / H).round() as usize
}

// ---------------------------------------------------------------------------------------------
// The FMU through its C API: the `extern "C"` functions of the rlib, called directly.

fn file_of(path: &Option<PathBuf>) -> String {
    path.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
}

/// A whole run through the C API: instantiate, initialise, `n` steps of `H` reading [`READ`]
/// after each, free. Returns the last outputs.
fn fmu_run(file: &str, n: usize) -> [f64; READ.len()] {
    fmu_run_with(file, n, &[])
}

/// [`fmu_run`] with Integer parameters set before the initialisation (`hydraulics = 2`).
fn fmu_run_with(file: &str, n: usize, integers: &[(&str, i32)]) -> [f64; READ.len()] {
    let mut fmu = Fmu::with(file, integers);
    let mut y = [0.0; READ.len()];
    for _ in 0..n {
        fmu.step();
        y = fmu.read();
    }
    y
}

/// The FMU parameters of the nonlinear model's runs.
const NONLINEAR: &[(&str, i32)] = &[("hydraulics", 2)];

/// The same run through the Rust API: a prepared simulation stepped by `H`, reading the same
/// outputs.
fn sim_run(p: &Params, r: &Arc<Reference>, n: usize) -> [f64; READ.len()] {
    let mut sim = simulation(p, r);
    let mut y = [0.0; READ.len()];
    for _ in 0..n {
        sim.advance(H);
        y = [Output::TableA, Output::TableU, Output::LowerA, Output::RelativeU].map(|o| sim.output(o));
    }
    y
}

/// Bare simulation sample by sample (what `run_case` does without the reference, design and
/// metrics): advance one record step and take every output.
fn sim_samples(p: &Params, r: &Arc<Reference>) -> f64 {
    let mut sim = simulation(p, r);
    let mut acc = 0.0;
    for k in 0..r.low.len() {
        if k > 0 {
            sim.advance(r.dt);
        }
        acc += sim.outputs()[Output::TableA as usize];
    }
    acc
}

// ---------------------------------------------------------------------------------------------
// Benchmarks.

fn tvc_design(c: &mut Criterion) {
    let p = Params::default();
    c.bench_function("tvc_design", |b| b.iter(|| design(black_box(&p)).unwrap()));
}

fn fft(c: &mut Criterion) {
    let mut g = c.benchmark_group("fft_split");
    for bits in [14, 20] {
        let n = 1usize << bits;
        let a = noise(n);
        g.throughput(Throughput::Elements(n as u64));
        if bits == 20 {
            g.sample_size(20);
        }
        g.bench_with_input(BenchmarkId::from_parameter(n), &a, |b, a| b.iter(|| fft_split(black_box(a), 0.002, 15.0)));
    }
    g.finish();
}

fn taft_case(c: &mut Criterion) {
    let (record, path) = taft();
    let p = Params::default();
    let r = reference(&record);
    let file = file_of(&path);
    let n = steps(r.duration());
    let mut g = c.benchmark_group("taft");
    // Record → reference → design → stability → simulation at the record's samples → metrics.
    g.bench_function("run_case", |b| b.iter(|| run_case(&p, &SignalParams::default(), black_box(&record)).unwrap()));
    // Prepared reference: Simulation::new + every record sample, all outputs.
    g.bench_function("simulation", |b| b.iter(|| sim_samples(&p, black_box(&r))));
    // Prepared reference: Simulation::new + 1 ms steps reading 4 outputs (the C API run's work).
    g.bench_function("simulation_1ms", |b| b.iter(|| sim_run(&p, black_box(&r), n)));
    // C API: instantiate, read the record file, design, initialise, 1 ms DoSteps + GetReal(4), free.
    g.bench_function("fmu_c_api_1ms", |b| b.iter(|| fmu_run(black_box(&file), n)));
    // The nonlinear servo-hydraulics (docs/MODEL.md §10, exponential RK4 on the record's grid):
    // the same runs.
    let nonlinear = Params { hydraulics: HydraulicsModel::Nonlinear, ..Params::default() };
    g.bench_function("run_case_nonlinear", |b| {
        b.iter(|| run_case(&nonlinear, &SignalParams::default(), black_box(&record)).unwrap())
    });
    g.bench_function("simulation_1ms_nonlinear", |b| b.iter(|| sim_run(&nonlinear, black_box(&r), n)));
    g.bench_function("fmu_c_api_1ms_nonlinear", |b| b.iter(|| fmu_run_with(black_box(&file), n, NONLINEAR)));
    g.finish();
}

/// `dlst iterate` on Taft without its file I/O: the linear DLST at the defaults, identified with
/// the default noise (40 s), 5 iterations at g = 0.8, and the final laboratory metrics.
/// What `dlst iterate` does for Taft at the defaults: identify with the default noise, iterate
/// 5 times, the best drive's laboratory metrics.
fn iterate_taft(p: &Params, r: &Reference) -> LabMetrics {
    let mut table = ModelTable::new(p, SignalParams::default().f_split, r.dt).unwrap();
    let noise = Noise::for_target(&r.a, r.dt);
    let id = identify(&mut table, &noise, segment_for(RESOLUTION, r.dt)).unwrap();
    let out = iterate(&mut table, black_box(&r.a), r.dt, &id.response, &IterationSettings::default()).unwrap();
    LabMetrics::of(&out.played.achieved, &r.a, r.dt)
}

fn drive_iteration(c: &mut Criterion) {
    let (record, _) = taft();
    let r = reference(&record);
    let p = Params::default();
    let mut g = c.benchmark_group("iterate");
    g.bench_function("taft_5", |b| b.iter(|| iterate_taft(&p, &r)));
    g.finish();
}

/// `iter_custom` over a run of `n` steps that is restarted (untimed) when it reaches the end:
/// every timed step is a step of the Taft run, as in a real run.
fn restarted<S>(n: usize, mut fresh: impl FnMut() -> S, mut step: impl FnMut(&mut S)) -> impl FnMut(u64) -> Duration {
    let mut state = fresh();
    let mut k = 0;
    move |iters| {
        let mut total = Duration::ZERO;
        let mut left = iters as usize;
        while left > 0 {
            if k == n {
                state = fresh();
                k = 0;
            }
            let chunk = left.min(n - k);
            let start = Instant::now();
            for _ in 0..chunk {
                step(&mut state);
            }
            total += start.elapsed();
            k += chunk;
            left -= chunk;
        }
        total
    }
}

fn one_step(c: &mut Criterion) {
    let (record, path) = taft();
    let p = Params::default();
    let r = reference(&record);
    let file = file_of(&path);
    let n = steps(r.duration());
    let mut g = c.benchmark_group("step");
    g.bench_function("advance_1ms", |b| {
        b.iter_custom(restarted(n, || simulation(&p, &r), |s| s.advance(black_box(H))))
    });
    g.bench_function("fmi2DoStep_1ms", |b| b.iter_custom(restarted(n, || Fmu::new(&file), |f| f.step())));
    g.bench_function("fmi2DoStep_1ms+GetReal4", |b| {
        b.iter_custom(restarted(
            n,
            || Fmu::new(&file),
            |f| {
                f.step();
                black_box(f.read());
            },
        ))
    });
    g.finish();
}

/// Record lengths of the scaling group.
const SCALING_BITS: std::ops::RangeInclusive<u32> = 12..=20;

fn scaling(c: &mut Criterion) {
    let (record, _) = taft();
    let p = Params::default();
    let mut g = c.benchmark_group("scaling");
    g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    for bits in SCALING_BITS {
        let n = 1usize << bits;
        let rec = tiled(&record, n);
        g.throughput(Throughput::Elements(n as u64));
        // Reference only (PGA scaling, compression, FFT split: n log n).
        g.bench_with_input(BenchmarkId::new("reference", n), &rec, |b, rec| {
            b.iter(|| Reference::from_record(black_box(rec), &SignalParams::default()).unwrap())
        });
        // The simulation alone (Simulation::new, every sample, all outputs; nothing stored).
        let r = reference(&rec);
        g.bench_with_input(BenchmarkId::new("simulation", n), &r, |b, r| b.iter(|| sim_samples(&p, black_box(r))));
        drop(r);
        // The whole case (dropping the result, 184 bytes per sample, outside the timing).
        g.bench_with_input(BenchmarkId::new("run_case", n), &rec, |b, rec| {
            b.iter_batched(
                || (),
                |_| run_case(&p, &SignalParams::default(), black_box(rec)).unwrap(),
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

// ---------------------------------------------------------------------------------------------
// Summary of this run's criterion medians (read back from criterion's estimates.json).

fn criterion_dir() -> PathBuf {
    if let Some(h) = std::env::var_os("CRITERION_HOME") {
        return PathBuf::from(h);
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    target.join("criterion")
}

/// Median (ns) of benchmark `id` ("group/function/param") if it was measured by this process.
fn median_ns(id: &str, since: SystemTime) -> Option<f64> {
    let path = criterion_dir().join(id).join("new/estimates.json");
    let fresh = std::fs::metadata(&path).ok()?.modified().ok()? >= since;
    let text = std::fs::read_to_string(&path).ok()?;
    let median = &text[text.find("\"median\"")?..];
    let value = &median[median.find("\"point_estimate\":")? + "\"point_estimate\":".len()..];
    let end = value.find([',', '}'])?;
    fresh.then(|| value[..end].trim().parse().ok()).flatten()
}

fn fmt_time(ns: f64) -> String {
    if ns >= 1e6 {
        format!("{:.3} ms", ns / 1e6)
    } else if ns >= 1e3 {
        format!("{:.3} µs", ns / 1e3)
    } else {
        format!("{ns:.1} ns")
    }
}

fn summary(since: SystemTime, taft_duration: f64) {
    let ids = [
        "tvc_design",
        "fft_split/16384",
        "fft_split/1048576",
        "taft/run_case",
        "taft/simulation",
        "taft/simulation_1ms",
        "taft/fmu_c_api_1ms",
        "iterate/taft_5",
        "step/advance_1ms",
        "step/fmi2DoStep_1ms",
        "step/fmi2DoStep_1ms+GetReal4",
    ];
    let found: Vec<_> = ids.iter().filter_map(|id| median_ns(id, since).map(|m| (*id, m))).collect();
    if found.is_empty() {
        return;
    }
    println!("\n== criterion medians of this run ==");
    for (id, m) in &found {
        let rt = if id.starts_with("taft/") {
            format!("  ({:.0}× real time)", taft_duration * 1e9 / m)
        } else {
            String::new()
        };
        println!("{id:<32} {:>12}{rt}", fmt_time(*m));
    }
    let get = |id| found.iter().find(|(i, _)| *i == id).map(|(_, m)| *m);
    if let (Some(d), Some(a)) = (get("step/fmi2DoStep_1ms"), get("step/advance_1ms")) {
        println!("DoStep overhead beyond Simulation::advance: {}", fmt_time(d - a));
    }
    if let (Some(f), Some(s)) = (get("taft/fmu_c_api_1ms"), get("taft/simulation_1ms")) {
        println!("C API run − Rust API run (same steps and reads): {}", fmt_time(f - s));
    }
}

fn scaling_table(since: SystemTime) {
    let rows: Vec<_> = SCALING_BITS
        .map(|b| {
            let n = 1usize << b;
            let m = |f: &str| median_ns(&format!("scaling/{f}/{n}"), since);
            (b, n, m("reference"), m("simulation"), m("run_case"))
        })
        .filter(|r| r.2.is_some() || r.3.is_some() || r.4.is_some())
        .collect();
    if rows.is_empty() {
        return;
    }
    let per = |t: Option<f64>, n: usize| t.map_or("–".to_string(), |t| format!("{:.1} ns", t / n as f64));
    let tot = |t: Option<f64>| t.map_or("–".to_string(), fmt_time);
    println!("\n== scaling (repeated Taft, dt = 2 ms table time; criterion medians) ==");
    println!("| samples | reference (split) | per sample | per sample / log2 n | simulation | per sample | run_case | per sample |");
    println!("|---|---|---|---|---|---|---|---|");
    for (b, n, r, s, c) in rows {
        let per_log = r.map_or("–".to_string(), |t| format!("{:.2} ns", t / n as f64 / b as f64));
        println!(
            "| 2^{b} = {n} | {} | {} | {per_log} | {} | {} | {} | {} |",
            tot(r),
            per(r, n),
            tot(s),
            per(s, n),
            tot(c),
            per(c, n)
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Memory (counting allocator).

fn mib(b: usize) -> String {
    format!("{:.3} MiB ({:.3} MB)", b as f64 / (1 << 20) as f64, b as f64 / 1e6)
}

/// `VmRSS` or `VmHWM` (peak RSS) of this process, KiB.
fn vm_kib(field: &str) -> Option<usize> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// `DLST_BENCH_PROFILE=rss`: holds `$DLST_BENCH_RSS_N` instances of `$DLST_BENCH_RSS_FILE` and
/// prints `rss <before KiB> <holding KiB> <peak KiB>`.
fn rss_child() {
    let file = std::env::var("DLST_BENCH_RSS_FILE").expect("DLST_BENCH_RSS_FILE");
    let k: usize = std::env::var("DLST_BENCH_RSS_N").ok().and_then(|v| v.parse().ok()).unwrap_or(1);
    let before = vm_kib("VmRSS:").unwrap_or(0);
    let mut fmus: Vec<_> = (0..k).map(|_| Fmu::new(&file)).collect();
    for f in &mut fmus {
        f.step();
    }
    let held = vm_kib("VmRSS:").unwrap_or(0);
    println!("rss {before} {held} {}", vm_kib("VmHWM:").unwrap_or(0));
    black_box(&fmus);
}

fn memory_report() {
    let (record, _) = taft();
    let n = 1usize << 20;
    let big = tiled(&record, n);
    let file = write_at2(&big, "dlst-bench-2p20.AT2");
    drop(big);
    let file_s = file.display().to_string();
    println!("\n== memory, {n}-sample record (counting allocator; MiB = 2^20 bytes) ==");

    // One FMU instance: instantiate → signal.file → initialise (reads and splits the record).
    // The first one also makes the FFT plans of this length, which `src/fft.rs` keeps in a
    // per-thread planner (shared by every later instance on the thread, never freed).
    for which in ["first (cold: makes the FFT plans)", "second (warm)"] {
        let before = mark();
        let mut fmu = Fmu::new(&file_s);
        let (init_live, init_peak) = (live() - before, peak() - before);
        for _ in 0..1000 {
            fmu.step();
            black_box(fmu.read());
        }
        let run_live = live() - before;
        drop(fmu);
        let cached = live() as isize - before as isize;
        println!("FMU instance, {which}:");
        println!("  kept after initialisation  {}", mib(init_live));
        println!("  kept after 1000 steps      {}", mib(run_live));
        println!("  of which kept by the process after fmi2FreeInstance (FFT plans) {}", mib(cached.max(0) as usize));
        println!("  => the instance itself     {}", mib(run_live - cached.max(0) as usize));
        println!("  transient peak during initialisation {}", mib(init_peak));
    }
    // The two stages of the initialisation's peak, as the FMU's `prepare` runs them.
    let before = mark();
    let rec = read_record(&file, None).unwrap();
    let (read_live, read_peak) = (live() - before, peak() - before);
    mark();
    let parts = Parts::from_record(rec, &SignalParams::default()).unwrap();
    println!("  of which read_record: peak {}, keeps {} (the samples)", mib(read_peak), mib(read_live));
    println!("  and Parts::from_record: peak {}, keeps {} (the parts)", mib(peak() - before), mib(live() - before));
    drop(parts);

    // Several instances at once (a coupled run or a sweep in one process): heap here, and the
    // resident set of fresh processes holding 1 and 5 instances (this process's RSS is blurred
    // by what the allocator kept from the runs before).
    let before = mark();
    let k = 4;
    let fmus: Vec<_> = (0..k).map(|_| Fmu::new(&file_s)).collect();
    println!("{k} instances at once: heap {} per instance", mib((live() - before) / k));
    drop(fmus);
    let rss = |k: usize| -> Option<(usize, usize, usize)> {
        let out = std::process::Command::new(std::env::current_exe().ok()?)
            .env("DLST_BENCH_PROFILE", "rss")
            .env("DLST_BENCH_RSS_FILE", &file)
            .env("DLST_BENCH_RSS_N", k.to_string())
            .output()
            .ok()?;
        let text = String::from_utf8_lossy(&out.stdout);
        let line = text.lines().find(|l| l.starts_with("rss "))?;
        let v: Vec<usize> = line.split_whitespace().skip(1).filter_map(|x| x.parse().ok()).collect();
        Some((v[0], v[1], v[2]))
    };
    if let (Some((base1, held1, hwm1)), Some((base5, held5, _))) = (rss(1), rss(5)) {
        let per = (held5 - base5).saturating_sub(held1 - base1) * 1024 / 4;
        println!(
            "fresh process: RSS {} before, {} holding 1 instance (peak {}), {} holding 5: {} per added instance",
            mib(base1 * 1024),
            mib(held1 * 1024),
            mib(hwm1 * 1024),
            mib(held5 * 1024),
            mib(per)
        );
    }

    // Rust API: the simulation of a prepared reference, and one whole case.
    let big = tiled(&record, n);
    let before = mark();
    let r = reference(&big);
    let ref_live = live() - before;
    let ref_peak = peak() - before;
    let sim = simulation(&Params::default(), &r);
    let sim_live = live() - before - ref_live;
    println!(
        "Reference (Rust API): {} kept, {} transient peak; Simulation without it: {}",
        mib(ref_live),
        mib(ref_peak),
        mib(sim_live)
    );
    drop((sim, r));
    let before = mark();
    let result = run_case(&Params::default(), &SignalParams::default(), &big).unwrap();
    println!(
        "run_case: result {} (samples: {} B/sample), peak {}",
        mib(live() - before),
        std::mem::size_of::<[f64; dlst::plant::NY]>(),
        mib(peak() - before)
    );
    drop(result);
    let _ = std::fs::remove_file(&file);
}

// ---------------------------------------------------------------------------------------------
// Single workloads for callgrind (instruction counts do not depend on the machine's load).

#[inline(never)]
fn profile_run_case(record: &Record) {
    black_box(run_case(&Params::default(), &SignalParams::default(), record).unwrap());
}

#[inline(never)]
fn profile_run_case_nonlinear(record: &Record) {
    let p = Params { hydraulics: HydraulicsModel::Nonlinear, ..Params::default() };
    black_box(run_case(&p, &SignalParams::default(), record).unwrap());
}

#[inline(never)]
fn profile_simulation(r: &Arc<Reference>) {
    black_box(sim_samples(&Params::default(), r));
}

#[inline(never)]
fn profile_fmu(file: &str, n: usize) {
    black_box(fmu_run(file, n));
}

#[inline(never)]
fn profile_sim_1ms(r: &Arc<Reference>, n: usize) {
    black_box(sim_run(&Params::default(), r, n));
}

#[inline(never)]
fn profile_advance(sim: &mut Simulation, n: usize) {
    for _ in 0..n {
        sim.advance(black_box(H));
    }
}

#[inline(never)]
fn profile_dostep(fmu: &mut Fmu, n: usize) {
    for _ in 0..n {
        fmu.step();
    }
}

#[inline(never)]
fn profile_fft(a: &[f64]) {
    black_box(fft_split(a, 0.002, 15.0));
}

#[inline(never)]
fn profile_iterate(r: &Reference) {
    black_box(iterate_taft(&Params::default(), r));
}

#[inline(never)]
fn profile_design() {
    black_box(design(&Params::default()).unwrap());
}

/// `DLST_BENCH_PROFILE=case|case_nonlinear|simulation|fmu|sim_1ms|advance|dostep|fft14|fft20|design|iterate`: one
/// workload once, inside a `profile_*` function (callgrind `--toggle-collect='*profile_*'`).
/// `advance` and `dostep` are the 1 ms steps of a whole Taft run on a prepared instance.
fn profile(what: &str) {
    let (record, path) = taft();
    let p = Params::default();
    let r = reference(&record);
    let file = file_of(&path);
    let n = steps(r.duration());
    match what {
        "case" => profile_run_case(&record),
        "case_nonlinear" => profile_run_case_nonlinear(&record),
        "simulation" => profile_simulation(&r),
        "fmu" => profile_fmu(&file, n),
        "sim_1ms" => profile_sim_1ms(&r, n),
        "advance" => profile_advance(&mut simulation(&p, &r), n),
        "dostep" => profile_dostep(&mut Fmu::new(&file), n),
        "fft14" => profile_fft(&noise(1 << 14)),
        "fft20" => profile_fft(&noise(1 << 20)),
        "design" => profile_design(),
        "iterate" => profile_iterate(&r),
        other => panic!("unknown DLST_BENCH_PROFILE workload {other}"),
    }
    println!("{what}: {n} steps of {H} s (Taft duration {} s)", r.duration());
}

/// `DLST_BENCH_TIME=<runs>`: the whole Taft run through the C API (`taft/fmu_c_api_1ms`) and
/// through the Rust API (`taft/simulation_1ms`), `runs` times each, alternating, after one
/// warm-up run, and an instance's set-up alone (instantiate … initialise, free); prints
/// `time <id> <median ns>`. For `scripts/bench.py`, which alternates this
/// with scipy's run so that both are timed within a second of each other: this 2-core VM's
/// speed drifts by up to 2× over minutes, more than the ratios it measures.
///
/// `DLST_BENCH_TIME=nonlinear:<runs>`: the same for the nonlinear model, `taft/run_case_nonlinear`
/// (the whole case through the Rust API) and `taft/fmu_c_api_1ms_nonlinear`.
fn time_runs(runs: usize) {
    let (record, path) = taft();
    let r = reference(&record);
    let file = file_of(&path);
    let (p, n) = (Params::default(), steps(r.duration()));
    alternate(
        runs,
        &mut [
            ("taft/fmu_c_api_1ms", &mut || {
                black_box(fmu_run(&file, n));
            }),
            ("taft/simulation_1ms", &mut || {
                black_box(sim_run(&p, &r, n));
            }),
            ("fmu_instantiate_initialise_free", &mut || {
                black_box(Fmu::new(&file));
            }),
        ],
    );
}

/// `DLST_BENCH_TIME=nonlinear:<runs>` (see [`time_runs`]).
fn time_runs_nonlinear(runs: usize) {
    let (record, path) = taft();
    let file = file_of(&path);
    let n = steps(reference(&record).duration());
    let p = Params { hydraulics: HydraulicsModel::Nonlinear, ..Params::default() };
    alternate(
        runs,
        &mut [
            ("taft/fmu_c_api_1ms_nonlinear", &mut || {
                black_box(fmu_run_with(&file, n, NONLINEAR));
            }),
            ("taft/run_case_nonlinear", &mut || {
                drop(black_box(run_case(&p, &SignalParams::default(), &record).unwrap()))
            }),
        ],
    );
}

/// Runs each job once to warm up, then `runs` times, the jobs alternating; prints
/// `time <id> <median ns>` per job.
fn alternate(runs: usize, jobs: &mut [(&str, &mut dyn FnMut())]) {
    let mut ns = vec![Vec::with_capacity(runs); jobs.len()];
    for i in 0..=runs {
        for (job, v) in jobs.iter_mut().zip(&mut ns) {
            let t = Instant::now();
            (job.1)();
            if i > 0 {
                v.push(t.elapsed().as_nanos() as f64);
            }
        }
    }
    for ((id, _), mut v) in jobs.iter().zip(ns) {
        v.sort_by(f64::total_cmp);
        println!("time {id} {}", v[v.len() / 2]);
    }
}

// ---------------------------------------------------------------------------------------------

/// The benchmark-name filter given on the command line, if any (criterion's own parsing).
fn filter() -> Option<String> {
    const WITH_VALUE: &[&str] = &[
        "--save-baseline",
        "-s",
        "--baseline",
        "-b",
        "--baseline-lenient",
        "--load-baseline",
        "--measurement-time",
        "--sample-size",
        "--warm-up-time",
        "--profile-time",
        "--nresamples",
        "--noise-threshold",
        "--confidence-level",
        "--significance-level",
        "--plotting-backend",
        "--output-format",
        "--color",
        "-c",
        "--format",
        "--logfile",
    ];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if WITH_VALUE.contains(&a.as_str()) {
            args.next();
        } else if !a.starts_with('-') {
            return Some(a);
        }
    }
    None
}

fn main() {
    if let Ok(what) = std::env::var("DLST_BENCH_TIME") {
        match what.strip_prefix("nonlinear:") {
            Some(runs) => time_runs_nonlinear(runs.parse().expect("DLST_BENCH_TIME=nonlinear:<runs>")),
            None => time_runs(what.parse().expect("DLST_BENCH_TIME=<runs>")),
        }
        return;
    }
    if let Ok(what) = std::env::var("DLST_BENCH_PROFILE") {
        if what == "rss" {
            rss_child();
        } else {
            profile(&what);
        }
        return;
    }
    let since = SystemTime::now();
    let mut c = Criterion::default().configure_from_args();
    tvc_design(&mut c);
    fft(&mut c);
    taft_case(&mut c);
    drive_iteration(&mut c);
    one_step(&mut c);
    scaling(&mut c);
    c.final_summary();
    // Reports only under `cargo bench` (criterion's test mode runs each benchmark once).
    if std::env::args().any(|a| a == "--bench") {
        let (record, _) = taft();
        summary(since, Reference::from_record(&record, &SignalParams::default()).unwrap().duration());
        scaling_table(since);
        if filter().is_none_or(|f| "memory".contains(f.as_str()) || f.contains("memory")) {
            memory_report();
        }
    }
}
