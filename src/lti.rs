//! Linear time-invariant systems: exact discretisation, eigenvalues, frequency response.
//!
//! **Integration scheme (MODEL.md §9).** The closed loop is linear and stiff (poles up to
//! ≈ 1.3·10³ rad/s), and the record reference is piecewise linear between samples (MODEL.md §4
//! step 5). Over an interval of length `h` on which every input is affine in time, the exact
//! solution is
//!
//! `x(t+h) = Φ·x(t) + Γ₀·w(t) + Γ₁·(w(t+h) − w(t))`,
//! with `Φ = e^{Ah}`, `Γ₀ = ∫₀ʰ e^{Aτ}dτ·B`, `Γ₁ = (1/h)∫₀ʰ e^{A(h−τ)}·τ dτ·B`,
//!
//! read off one matrix exponential of the augmented matrix `[[A, B, 0], [0, 0, I], [0, 0, 0]]·h`
//! (first-order hold). The simulation cuts every step at the record's sample times, so the scheme
//! has no truncation error at all: what is left is the round-off of the matrix exponential
//! (scaling-and-squaring Padé, relative error ≈ 10⁻¹⁵ per step), independent of the step length
//! and of how a run is cut into steps, and stable for any step (`‖Φ‖` decays like the system).

use nalgebra::{Complex, DMatrix, DVector};

/// `x' = A·x + B·w`, `y = C·x + D·w`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearSystem {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
}

/// The exact discretisation of a [`LinearSystem`] over one step length.
#[derive(Clone, Debug, PartialEq)]
pub struct Discrete {
    pub h: f64,
    pub phi: DMatrix<f64>,
    /// Response to the input value at the start of the step.
    pub gamma0: DMatrix<f64>,
    /// Response to the input change over the step (zero columns for held inputs).
    pub gamma1: DMatrix<f64>,
}

/// Eigenvalue computation did not converge (only for non-finite or pathological matrices).
#[derive(Clone, Debug, PartialEq)]
pub struct EigenError;

impl std::fmt::Display for EigenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the eigenvalue iteration did not converge (non-finite or pathological closed-loop matrix)")
    }
}

impl std::error::Error for EigenError {}

impl LinearSystem {
    /// A system of `n` states, `m` inputs and `p` outputs with all matrices zero.
    pub fn zeros(n: usize, m: usize, p: usize) -> Self {
        LinearSystem { a: DMatrix::zeros(n, n), b: DMatrix::zeros(n, m), c: DMatrix::zeros(p, n), d: DMatrix::zeros(p, m) }
    }

    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Exact discretisation over `h > 0`; inputs with `first_order_hold[j]` are interpolated
    /// linearly over the step, the others held (their `Γ₁` column is zero).
    pub fn discretize(&self, h: f64, first_order_hold: &[bool]) -> Discrete {
        let (n, m) = (self.n_states(), self.b.ncols());
        let mut aug = DMatrix::zeros(n + 2 * m, n + 2 * m);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&self.a * h));
        aug.view_mut((0, n), (n, m)).copy_from(&(&self.b * h));
        for j in 0..m {
            if first_order_hold[j] {
                aug[(n + j, n + m + j)] = 1.0;
            }
        }
        // Balancing first (exp(D⁻¹MD) = D⁻¹·exp(M)·D) keeps the Padé approximant accurate for a
        // matrix whose entries span fifteen orders of magnitude (Pa per unit spool opening …).
        let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut aug);
        let mut e = aug.exp();
        nalgebra::linalg::balancing::unbalance(&mut e, &d);
        Discrete {
            h,
            phi: e.view((0, 0), (n, n)).into_owned(),
            gamma0: e.view((0, n), (n, m)).into_owned(),
            gamma1: e.view((0, n + m), (n, m)).into_owned(),
        }
    }

    /// Eigenvalues of `A`, computed on a balanced copy (the states span ten orders of magnitude:
    /// pressures in Pa, spool openings near 1, displacements in m).
    pub fn eigenvalues(&self) -> Result<Vec<Complex<f64>>, EigenError> {
        if self.a.iter().any(|v| !v.is_finite()) {
            return Err(EigenError);
        }
        let mut a = self.a.clone();
        nalgebra::linalg::balancing::balance_parlett_reinsch(&mut a);
        let schur = nalgebra::linalg::Schur::try_new(a, f64::EPSILON, 10_000).ok_or(EigenError)?;
        Ok(schur.complex_eigenvalues().iter().copied().collect())
    }

    /// Frequency response `C·(jω·I − A)⁻¹·B + D` from input `input` to output `output`.
    pub fn frequency_response(&self, omega: f64, input: usize, output: usize) -> Complex<f64> {
        let n = self.n_states();
        let s = Complex::new(0.0, omega);
        let m = DMatrix::from_fn(n, n, |i, j| if i == j { s } else { Complex::new(0.0, 0.0) } - self.a[(i, j)]);
        let b = DVector::from_fn(n, |i, _| Complex::new(self.b[(i, input)], 0.0));
        let x = m.lu().solve(&b).unwrap_or_else(|| DVector::from_element(n, Complex::new(f64::NAN, f64::NAN)));
        let cx: Complex<f64> = (0..n).map(|i| x[i] * self.c[(output, i)]).sum();
        cx + self.d[(output, input)]
    }
}

impl Discrete {
    /// Advances `x` by one step with inputs `w0` at the start and `w1` at the end; `scratch`
    /// is a buffer of the state's length (no allocation on this hot path).
    pub fn step(&self, x: &mut DVector<f64>, w0: &DVector<f64>, w1: &DVector<f64>, scratch: &mut DVector<f64>, dw: &mut DVector<f64>) {
        dw.copy_from(w1);
        *dw -= w0;
        scratch.gemv(1.0, &self.phi, x, 0.0);
        scratch.gemv(1.0, &self.gamma0, w0, 1.0);
        scratch.gemv(1.0, &self.gamma1, dw, 1.0);
        std::mem::swap(x, scratch);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mass–spring–damper with force input: the exact discretisation reproduces the analytic
    /// ramp response.
    #[test]
    fn first_order_hold_is_exact_for_a_ramp() {
        // x' = −x + w, w(t) = t: x(t) = t − 1 + e^{−t} from x(0) = 0.
        let mut sys = LinearSystem::zeros(1, 1, 1);
        sys.a[(0, 0)] = -1.0;
        sys.b[(0, 0)] = 1.0;
        let h = 0.37;
        let d = sys.discretize(h, &[true]);
        let mut x = DVector::from_element(1, 0.0);
        let (mut s, mut dw) = (DVector::zeros(1), DVector::zeros(1));
        for k in 0..10 {
            let w0 = DVector::from_element(1, k as f64 * h);
            let w1 = DVector::from_element(1, (k + 1) as f64 * h);
            d.step(&mut x, &w0, &w1, &mut s, &mut dw);
        }
        let t = 10.0 * h;
        assert!((x[0] - (t - 1.0 + (-t).exp())).abs() < 1e-14);
    }

    #[test]
    fn eigenvalues_and_frequency_response_of_an_oscillator() {
        // x'' + 2ζω x' + ω² x = ω² w
        let (w, z) = (30.0, 0.2);
        let mut sys = LinearSystem::zeros(2, 1, 1);
        sys.a[(0, 1)] = 1.0;
        sys.a[(1, 0)] = -w * w;
        sys.a[(1, 1)] = -2.0 * z * w;
        sys.b[(1, 0)] = w * w;
        sys.c[(0, 0)] = 1.0;
        let ev = sys.eigenvalues().unwrap();
        for e in ev {
            assert!((e.norm() - w).abs() < 1e-10 && (e.re + z * w).abs() < 1e-10);
        }
        let g = sys.frequency_response(w, 0, 0);
        assert!((g - Complex::new(0.0, -1.0 / (2.0 * z))).norm() < 1e-12);
    }
}
