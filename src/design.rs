//! Three-variable-control gain design by pole placement (docs/MODEL.md §2 derived values, §3).
//!
//! The plant from the valve command `I` to the table displacement `y` with a pure-mass load `m` is
//! `G(s) = Kg / (s·(s² + 2ζvωv·s + ωv²)·(s² + 2ζhωh·s + ωh²))`, `Kg = Kv·ωv²·Kh·ωh²`.
//! Feedback `Kafb·s² + Kvfb·s + Kdfb` makes the closed-loop denominator
//! `D(s) = s·(…)(…) + Kg·(Kafb·s² + Kvfb·s + Kdfb)`, matched to
//! `T(s) = (s² + 2ζaωa·s + ωa²)·(s² + 2ζbωb·s + ωb²)·(s + ωc)`.
//!
//! ```
//! use dlst::design::design;
//! use dlst::params::Params;
//!
//! let d = design(&Params::default()).unwrap();
//! let lower = &d.lower; // designed for m1 = 10 t
//! assert!((lower.omega_h - 96.6).abs() < 0.1);
//! // Every closed-loop pole of the design model is in the left half plane.
//! assert!(lower.target_poles().iter().all(|s| s.re < 0.0));
//! let upper = d.upper.as_ref().unwrap();
//! assert!(upper.gains.Kvfb < 0.0, "positive velocity feedback for the stiff upper system");
//! ```

use crate::params::{Layout, ParamError, Params, Rule, Servo, Tvc};
use nalgebra::Complex;
use std::fmt;

/// Feedforward and feedback gains of one TVC loop (docs/MODEL.md §3).
#[derive(Clone, Debug, PartialEq)]
#[allow(non_snake_case)]
pub struct Gains {
    pub Kafb: f64,
    pub Kvfb: f64,
    pub Kdfb: f64,
    pub Kaff: f64,
    pub Kvff: f64,
    pub Kdff: f64,
}

/// The result of designing one loop: hydraulic derived values, placed poles and gains.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopDesign {
    /// Design (pure-mass) load `m` (kg).
    pub mass: f64,
    /// Hydraulic natural frequency `ωh = sqrt(4·βe·A²/(Vt·m))` (rad/s).
    pub omega_h: f64,
    /// Hydraulic damping `ζh = (Kce/A)·sqrt(βe·m/Vt)`.
    pub zeta_h: f64,
    /// Valve natural frequency `ωv` (rad/s).
    pub omega_v: f64,
    /// Valve damping `ζv`.
    pub zeta_v: f64,
    /// Open-loop gain `Kg = Kv·ωv²·(Kq/A)·ωh²`.
    pub k_g: f64,
    /// Dominant pair (targets).
    pub omega_a: f64,
    pub zeta_a: f64,
    /// Second pair, frequency fixed by the plant's s⁴ and s³ coefficients.
    pub omega_b: f64,
    pub zeta_b: f64,
    /// Real pole (rad/s).
    pub omega_c: f64,
    pub gains: Gains,
}

impl LoopDesign {
    /// Coefficients of the target polynomial `T(s)`, lowest power first (`T₀ … T₅ = 1`).
    pub fn target_polynomial(&self) -> [f64; 6] {
        let pa = [self.omega_a * self.omega_a, 2.0 * self.zeta_a * self.omega_a, 1.0];
        let pb = [self.omega_b * self.omega_b, 2.0 * self.zeta_b * self.omega_b, 1.0];
        let pc = [self.omega_c, 1.0];
        let ab = poly_mul(&pa, &pb);
        let t = poly_mul(&ab, &pc);
        [t[0], t[1], t[2], t[3], t[4], t[5]]
    }

    /// The five designed closed-loop poles: `ωa, ζa`; `ωb, ζb`; `−ωc`.
    pub fn target_poles(&self) -> Vec<Complex<f64>> {
        let mut poles = pair(self.omega_a, self.zeta_a);
        poles.extend(pair(self.omega_b, self.zeta_b));
        poles.push(Complex::new(-self.omega_c, 0.0));
        poles
    }

    /// Closed-loop response from the reference displacement `d_r` to the table displacement with
    /// the pure-mass load: `Kg·(Kaff·s² + Kvff·s + Kdff) / T(s)` (equal to 1 at s = 0).
    pub fn tracking_response(&self, s: Complex<f64>) -> Complex<f64> {
        let t = self.target_polynomial();
        let num = poly_eval(&t[..3], s);
        num / poly_eval(&t, s)
    }
}

fn pair(omega: f64, zeta: f64) -> Vec<Complex<f64>> {
    let re = -zeta * omega;
    if zeta < 1.0 {
        let im = omega * (1.0 - zeta * zeta).sqrt();
        vec![Complex::new(re, im), Complex::new(re, -im)]
    } else {
        let d = omega * (zeta * zeta - 1.0).sqrt();
        vec![Complex::new(re + d, 0.0), Complex::new(re - d, 0.0)]
    }
}

/// Product of two polynomials given lowest power first.
pub(crate) fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// Evaluates a polynomial given lowest power first (Horner).
pub(crate) fn poly_eval(c: &[f64], s: Complex<f64>) -> Complex<f64> {
    c.iter().rev().fold(Complex::new(0.0, 0.0), |acc, &ci| acc * s + ci)
}

/// Why a loop cannot be designed.
#[derive(Clone, Debug, PartialEq)]
pub enum DesignError {
    /// A parameter is not physical (non-positive mass, area, …; NaN/inf).
    NonPhysical(ParamError),
    /// No positive `ωb, ωc` match the plant's s⁴ and s³ coefficients: the targets cannot be placed.
    Infeasible { table: &'static str, reason: String },
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignError::NonPhysical(e) => write!(f, "{e}"),
            DesignError::Infeasible { table, reason } => {
                write!(f, "TVC design of the {table} table is infeasible: {reason}")
            }
        }
    }
}

impl std::error::Error for DesignError {}

impl From<ParamError> for DesignError {
    fn from(e: ParamError) -> Self {
        DesignError::NonPhysical(e)
    }
}

/// Designs one loop for servo `servo` driving the pure mass `mass` (docs/MODEL.md §3).
///
/// `table` names the loop in error messages. The parameters are assumed validated
/// ([`Params::validate`]); `mass` is checked here because design masses are sums.
pub fn design_loop(
    table: &'static str,
    servo: &Servo,
    beta_e: f64,
    mass: f64,
    tvc: &Tvc,
) -> Result<LoopDesign, DesignError> {
    if !(mass.is_finite() && mass > 0.0) {
        return Err(DesignError::NonPhysical(ParamError {
            name: format!("{table} design mass"),
            value: mass,
            rule: Rule::Positive,
        }));
    }
    // docs/MODEL.md §2 derived values.
    let omega_h = (4.0 * beta_e * servo.A * servo.A / (servo.Vt * mass)).sqrt();
    let zeta_h = servo.Kce / servo.A * (beta_e * mass / servo.Vt).sqrt();
    let omega_v = servo.omega_v();
    let k_g = servo.Kv * omega_v * omega_v * (servo.Kq / servo.A) * omega_h * omega_h;

    // Open-loop denominator s·(s² + a1·s + a0)·(s² + b1·s + b0), lowest power first.
    let (a1, a0) = (2.0 * servo.zeta_v * omega_v, omega_v * omega_v);
    let (b1, b0) = (2.0 * zeta_h * omega_h, omega_h * omega_h);
    let plant = poly_mul(&poly_mul(&[0.0, 1.0], &[a0, a1, 1.0]), &[b0, b1, 1.0]);

    let (omega_a, zeta_a, zeta_b) = (tvc.omega_a, tvc.zeta_a, tvc.zeta_b);
    let (pa1, pa0) = (2.0 * zeta_a * omega_a, omega_a * omega_a);
    // s⁴: pa1 + 2ζb·ωb + ωc = a1 + b1  ⇒  ωc = S − 2ζb·ωb with S = a1 + b1 − pa1.
    // s³: pa0 + ωb² + 2ζb·pa1·ωb + ωc·(pa1 + 2ζb·ωb) = R with R = a0 + b0 + a1·b1, which after
    //     substituting ωc is (1 − 4ζb²)·ωb² + 2ζb·S·ωb + (pa0 + S·pa1 − R) = 0.
    let s_coef = plant[4] - pa1;
    let r_coef = plant[3];
    let (qa, qb, qc) = (1.0 - 4.0 * zeta_b * zeta_b, 2.0 * zeta_b * s_coef, pa0 + s_coef * pa1 - r_coef);
    let omega_b =
        feasible_omega_b(qa, qb, qc, |wb| s_coef - 2.0 * zeta_b * wb).ok_or_else(|| DesignError::Infeasible {
            table,
            reason: format!(
                "no root with ωb > 0 and ωc > 0 (ωa = {omega_a} rad/s, ζa = {zeta_a}, ζb = {zeta_b}; \
                 plant s⁴ coefficient {:.6e}, s³ coefficient {:.6e}); lower ωa or change ζb",
                plant[4], plant[3]
            ),
        })?;
    let omega_c = s_coef - 2.0 * zeta_b * omega_b;

    let mut design = LoopDesign {
        mass,
        omega_h,
        zeta_h,
        omega_v,
        zeta_v: servo.zeta_v,
        k_g,
        omega_a,
        zeta_a,
        omega_b,
        zeta_b,
        omega_c,
        gains: Gains { Kafb: 0.0, Kvfb: 0.0, Kdfb: 0.0, Kaff: 0.0, Kvff: 0.0, Kdff: 0.0 },
    };
    // s², s¹, s⁰ give the feedback gains; feedforward makes the numerator T₂s² + T₁s + T₀.
    let t = design.target_polynomial();
    design.gains = Gains {
        Kafb: (t[2] - plant[2]) / k_g,
        Kvfb: (t[1] - plant[1]) / k_g,
        Kdfb: (t[0] - plant[0]) / k_g,
        Kaff: t[2] / k_g,
        Kvff: t[1] / k_g,
        Kdff: t[0] / k_g,
    };
    Ok(design)
}

/// Root `ωb` of `qa·ωb² + qb·ωb + qc = 0` with `ωb > 0` and `ωc(ωb) > 0`; when two qualify, the
/// smaller one, which continues the unique root of the `ζb = 0.5` (linear) case.
fn feasible_omega_b(qa: f64, qb: f64, qc: f64, omega_c: impl Fn(f64) -> f64) -> Option<f64> {
    let roots: Vec<f64> = if qa.abs() <= 1e-12 * qb.abs().max(1.0) {
        vec![-qc / qb]
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return None;
        }
        // Numerically stable pair of roots.
        let q = -0.5 * (qb + qb.signum() * disc.sqrt());
        vec![q / qa, qc / q]
    };
    roots.into_iter().filter(|&wb| wb.is_finite() && wb > 0.0 && omega_c(wb) > 0.0).min_by(|a, b| a.total_cmp(b))
}

/// The loops of one table configuration (docs/MODEL.md §3 design masses).
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// EHST loop (mass `m1 + m2`) or DLST lower loop (mass `m1`).
    pub lower: LoopDesign,
    /// DLST upper loop (mass `m2`); `None` for the EHST.
    pub upper: Option<LoopDesign>,
}

/// Designs every loop of `p` with the design masses of docs/MODEL.md §3 (EHST `m1 + m2`, DLST lower
/// `m1`, DLST upper `m2`) or the ones `p` sets ([`Params::design_masses`]).
pub fn design(p: &Params) -> Result<Design, DesignError> {
    p.validate()?;
    let (lower_mass, upper_mass) = p.design_masses();
    match p.layout {
        Layout::Ehst => Ok(Design { lower: design_loop("EHST", &p.lower, p.beta_e, lower_mass, &p.tvc)?, upper: None }),
        Layout::Dlst => Ok(Design {
            lower: design_loop("lower", &p.lower, p.beta_e, lower_mass, &p.tvc)?,
            upper: Some(design_loop("upper", &p.upper, p.beta_e, upper_mass, &p.tvc)?),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn defaults_match_model_md_section_7() {
        let p = Params::default();
        let d = design(&p).unwrap();
        let lo = &d.lower;
        assert!(rel(lo.omega_h, 96.6) < 1e-3, "{}", lo.omega_h);
        assert!(rel(lo.omega_b, 438.5) < 1e-3, "{}", lo.omega_b);
        assert!(rel(lo.omega_c, 400.5) < 1e-3, "{}", lo.omega_c);
        assert!(rel(lo.gains.Kafb, 0.02553) < 1e-3);
        assert!(rel(lo.gains.Kvfb, 0.3236) < 1e-3);
        assert!(rel(lo.gains.Kdfb, 57.41) < 1e-3);
        let up = d.upper.unwrap();
        assert!(rel(up.omega_h, 167.3) < 1e-3);
        assert!(rel(up.omega_b, 902.0) < 1e-3);
        assert!(rel(up.omega_c, 835.3) < 1e-3);
        assert!(rel(up.gains.Kafb, 0.08311) < 1e-3);
        assert!(rel(up.gains.Kvfb, -0.7852) < 1e-3);
        assert!(rel(up.gains.Kdfb, 211.1) < 1e-3);
        let ehst = design(&Params { layout: Layout::Ehst, ..p }).unwrap().lower;
        assert!(rel(ehst.omega_h, 68.3) < 1e-3);
        assert!(rel(ehst.omega_b, 432.9) < 1e-3);
        assert!(rel(ehst.omega_c, 406.1) < 1e-3);
    }

    #[test]
    fn design_masses_can_be_pinned() {
        let p = Params::default();
        let heavy = Params { m2: 15_000.0, design_mass_upper: p.m2, ..p.clone() };
        assert_eq!(design(&heavy).unwrap(), design(&p).unwrap());
        let ehst = Params { layout: Layout::Ehst, ..p.clone() };
        let pinned = Params { m2: 30_000.0, design_mass_lower: 20_000.0, ..ehst.clone() };
        assert_eq!(design(&pinned).unwrap(), design(&ehst).unwrap());
    }

    #[test]
    fn feedforward_makes_unit_static_gain() {
        let d = design(&Params::default()).unwrap().lower;
        let g = d.tracking_response(Complex::new(0.0, 0.0));
        assert!((g.re - 1.0).abs() < 1e-14 && g.im.abs() < 1e-14);
        assert_eq!(d.gains.Kdff, d.gains.Kdfb);
    }

    #[test]
    fn infeasible_targets_are_errors() {
        let mut p = Params::default();
        p.tvc.omega_a = 2000.0; // faster than the valve: no positive ωb, ωc.
        match design(&p) {
            Err(DesignError::Infeasible { table, reason }) => {
                assert_eq!(table, "lower");
                assert!(reason.contains("ωb"));
            }
            other => panic!("expected infeasible, got {other:?}"),
        }
        p.tvc.omega_a = f64::NAN;
        assert!(matches!(design(&p), Err(DesignError::NonPhysical(_))));
    }

    #[test]
    fn zeta_b_away_from_one_half_uses_the_quadratic() {
        for zeta_b in [0.3, 0.45, 0.55, 0.6] {
            let mut p = Params::default();
            p.tvc.zeta_b = zeta_b;
            let d = design(&p).unwrap().lower;
            assert!(d.omega_b > 0.0 && d.omega_c > 0.0);
            // The s⁴ and s³ coefficients of T equal the plant's.
            let t = d.target_polynomial();
            let (a1, b1) = (2.0 * d.zeta_v * d.omega_v, 2.0 * d.zeta_h * d.omega_h);
            assert!(rel(t[4], a1 + b1) < 1e-12);
            let r = d.omega_v.powi(2) + d.omega_h.powi(2) + a1 * b1;
            assert!(rel(t[3], r) < 1e-12);
        }
        // Above ζb ≈ 0.62 the s³ equation has no real root for the default lower table.
        let mut p = Params::default();
        p.tvc.zeta_b = 0.7;
        assert!(matches!(design(&p), Err(DesignError::Infeasible { .. })));
    }
}
