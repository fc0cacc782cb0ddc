//! One FFT planner per thread, so that the plans of a record's length (often awkward primes,
//! Bluestein's algorithm, where planning costs more than the transform) are made once and reused
//! by the split and the metrics. Plans are pure functions of the length: sharing them is invisible.
//! Only forward plans are made: an inverse transform is a conjugated forward one.

use rustfft::{num_complex::Complex, Fft, FftPlanner};
use std::cell::RefCell;
use std::sync::Arc;

thread_local! {
    static PLANNER: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
    /// The transforms' scratch, kept between calls: `Fft::process` allocates and zeroes one per
    /// call, an eighth of the work of a drive iteration's transforms.
    static SCRATCH: RefCell<Vec<Complex<f64>>> = const { RefCell::new(Vec::new()) };
}

/// Scratch up to this many points is kept for the next transform (1 MiB); a larger one, for a
/// long record's split, is freed after use so that the thread does not hold it.
const SCRATCH_KEPT: usize = 1 << 16;

/// The forward DFT (unnormalised) of `len` points, planned once per thread.
pub fn plan(len: usize) -> Arc<dyn Fft<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_forward(len))
}

/// In-place forward DFT (unnormalised).
pub fn forward(buf: &mut [Complex<f64>]) {
    process(&*plan(buf.len()), buf);
}

/// `fft` applied in place to `buf` with the thread's scratch.
pub fn process(fft: &dyn Fft<f64>, buf: &mut [Complex<f64>]) {
    let len = fft.get_inplace_scratch_len();
    SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        if s.len() < len {
            s.resize(len, Complex::new(0.0, 0.0));
        }
        fft.process_with_scratch(buf, &mut s[..len]);
        if s.len() > SCRATCH_KEPT {
            *s = Vec::new();
        }
    });
}
