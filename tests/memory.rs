//! Peak heap of one FMU instance with a 2²⁰-sample record, through the C API: the target of
//! docs/PERFORMANCE.md ("≤ 16 MB per instance"), checked with a counting global allocator (the
//! same as the memory report of `benches/dlst.rs`). Allocation counts do not depend on the
//! machine's speed, so this is a test, not a benchmark. Its only test runs alone in this binary,
//! so the process's heap is the instance's.

#[path = "support/counting.rs"]
mod counting;
#[allow(dead_code)] // `Fmu::read` and `READ` are the benchmark's
#[path = "support/fmu.rs"]
mod fmu;

use counting::{live, mark, peak};
use dlst::synthetic::default_record;

#[test]
fn an_instance_with_a_2p20_sample_record_peaks_below_16_mb() {
    let n = 1usize << 20;
    let record = fmu::tiled(&default_record(), n);
    let file = fmu::write_at2(&record, &format!("dlst-memory-test-{}.AT2", std::process::id()));
    drop(record);
    let before = mark();
    let mut instance = fmu::Fmu::new(&file.display().to_string());
    let (peak_init, kept_init) = (peak() - before, live() - before);
    for _ in 0..1000 {
        instance.step();
    }
    let (peak_run, kept_run) = (peak() - before, live() - before);
    drop(instance);
    let left = live().saturating_sub(before);
    let _ = std::fs::remove_file(&file);
    println!("initialisation: peak {peak_init} B, kept {kept_init} B; 1000 steps: peak {peak_run} B, kept {kept_run} B; freed: {left} B left");
    assert!(peak_run <= 16_000_000, "peak {peak_run} B > 16·10⁶ B");
    // What stays after freeing is the FFT plan the thread's planner keeps for the next instance
    // (`signal::CACHED_PLAN_MAX`: at most 16 bytes per point of 2¹⁶ points).
    assert!(left <= 16 << 16, "{left} B left after fmi2FreeInstance");
    // The instance: the record in f64 and its high part in f32, 12 bytes per sample, little else.
    let instance = kept_run - left;
    assert!(instance >= 12 * n && instance <= 12 * n + (256 << 10), "the instance keeps {instance} B");
}
