//! One FFT planner per thread, so that the plans of a record's length (often awkward primes,
//! Bluestein's algorithm, where planning costs more than the transform) are made once and reused
//! by the split and the metrics. Plans are pure functions of the length: sharing them is invisible.

use rustfft::{num_complex::Complex, FftPlanner};
use std::cell::RefCell;

thread_local! {
    static PLANNER: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
}

/// In-place forward DFT (unnormalised).
pub fn forward(buf: &mut [Complex<f64>]) {
    let plan = PLANNER.with(|p| p.borrow_mut().plan_fft_forward(buf.len()));
    plan.process(buf);
}

/// In-place inverse DFT (unnormalised: divide by the length).
pub fn inverse(buf: &mut [Complex<f64>]) {
    let plan = PLANNER.with(|p| p.borrow_mut().plan_fft_inverse(buf.len()));
    plan.process(buf);
}
