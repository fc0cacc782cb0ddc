//! One FFT planner per thread, so that the plans of a record's length (often awkward primes,
//! Bluestein's algorithm, where planning costs more than the transform) are made once and reused
//! by the split and the metrics. Plans are pure functions of the length: sharing them is invisible.
//! Only forward plans are made: an inverse transform is a conjugated forward one.

use rustfft::{num_complex::Complex, Fft, FftPlanner};
use std::cell::RefCell;
use std::sync::Arc;

thread_local! {
    static PLANNER: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
}

/// The forward DFT (unnormalised) of `len` points, planned once per thread.
pub fn plan(len: usize) -> Arc<dyn Fft<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_forward(len))
}

/// In-place forward DFT (unnormalised).
pub fn forward(buf: &mut [Complex<f64>]) {
    plan(buf.len()).process(buf);
}
