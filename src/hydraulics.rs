//! Nonlinear servo-hydraulics of one actuator (docs/MODEL.md §10): two chamber pressures with
//! position-dependent volumes, the orifice (square-root) flow law of a critically centred
//! four-way valve between supply `Ps` and return `Pr`, spool flow saturation, the cavitation
//! floor, end cushions beyond ±stroke and seal friction. Physics only: the loop
//! ([`crate::plant`]) supplies the spool opening and the piston motion.

use crate::params::Servo;

/// Velocity scale of the Coulomb friction's `tanh` (m/s, docs/MODEL.md §10).
pub const FRICTION_VELOCITY: f64 = 1e-3;

/// Laminar band of the orifice law as a fraction of `Ps − Pr` (docs/MODEL.md §10).
const LAMINAR_FRACTION: f64 = 1e-4;

/// Cushion stiffness `k_s = CUSHION_FACTOR · 4·βe·A²/Vt` when `stop.k = 0`.
const CUSHION_FACTOR: f64 = 100.0;

/// One actuator of docs/MODEL.md §10 with its parameters in the form the rates use.
#[derive(Clone, Debug, PartialEq)]
pub struct Chambers {
    /// Piston area `A` (m²).
    pub area: f64,
    /// Half the total volume, `V0 = Vt/2` (m³): each chamber's volume at `y = 0`.
    pub v0: f64,
    beta_e: f64,
    kce: f64,
    /// `K' = Kq / sqrt((Ps − Pr)/2)` (m³/(s·√Pa)).
    k_orifice: f64,
    ps: f64,
    pr: f64,
    p_lam: f64,
    sqrt_p_lam: f64,
    /// Stroke (m): the cushions act beyond `±stroke`.
    pub stroke: f64,
    /// Cushion stiffness (N/m) and damping (N·s/m).
    pub k_stop: f64,
    pub c_stop: f64,
    /// Coulomb (N) and viscous (N·s/m) friction.
    pub fc: f64,
    pub b: f64,
}

/// A chamber whose volume is not positive: the piston has passed the end of its cylinder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Chamber {
    A,
    B,
}

impl Chambers {
    /// The actuator of servo system `s` with oil bulk modulus `beta_e` (Pa) and the loop's
    /// design mass `mass` (kg, for the cushion damping).
    pub fn new(s: &Servo, beta_e: f64, mass: f64) -> Self {
        let dp = s.Ps - s.Pr;
        let p_lam = LAMINAR_FRACTION * dp;
        let k_stop = if s.stop_k > 0.0 { s.stop_k } else { CUSHION_FACTOR * 4.0 * beta_e * s.A * s.A / s.Vt };
        Chambers {
            area: s.A,
            v0: s.Vt / 2.0,
            beta_e,
            kce: s.Kce,
            k_orifice: s.Kq / (dp / 2.0).sqrt(),
            ps: s.Ps,
            pr: s.Pr,
            p_lam,
            sqrt_p_lam: p_lam.sqrt(),
            stroke: s.stroke,
            k_stop,
            c_stop: 2.0 * s.stop_zeta * (k_stop * mass).sqrt(),
            fc: s.friction_Fc,
            b: s.friction_b,
        }
    }

    /// Both chamber pressures at rest, `(Ps + Pr)/2` (Pa).
    pub fn rest_pressure(&self) -> f64 {
        0.5 * (self.ps + self.pr)
    }

    /// Signed square root with a linear laminar band: `g(Δp)` of docs/MODEL.md §10.
    #[inline(always)]
    fn g(&self, dp: f64) -> f64 {
        if dp >= self.p_lam {
            dp.sqrt()
        } else if dp <= -self.p_lam {
            -(-dp).sqrt()
        } else {
            dp / self.sqrt_p_lam
        }
    }

    /// Flows `(Qa into a, Qb out of b)` (m³/s) at spool opening `xv` (saturated at ±1).
    #[inline(always)]
    pub fn flows(&self, xv: f64, pa: f64, pb: f64) -> (f64, f64) {
        let x = xv.clamp(-1.0, 1.0);
        let k = self.k_orifice * x;
        if x >= 0.0 {
            (k * self.g(self.ps - pa), k * self.g(pb - self.pr))
        } else {
            (k * self.g(pa - self.pr), k * self.g(self.ps - pb))
        }
    }

    /// Chamber volumes `(V0 + A·y, V0 − A·y)` (m³) at piston position `y` (m).
    #[inline(always)]
    pub fn volumes(&self, y: f64) -> (f64, f64) {
        (self.v0 + self.area * y, self.v0 - self.area * y)
    }

    /// The chamber whose volume is not positive at `y`, if any (a fault, docs/MODEL.md §10).
    pub fn empty_chamber(&self, y: f64) -> Option<Chamber> {
        let (va, vb) = self.volumes(y);
        if !(va > 0.0) {
            Some(Chamber::A)
        } else if !(vb > 0.0) {
            Some(Chamber::B)
        } else {
            None
        }
    }

    /// `(Pa', Pb', Qa, Qb)` at spool opening `xv`, pressures `pa, pb`, piston position `y` and
    /// velocity `y_rate` relative to the cylinder, with the cavitation floor: a chamber at or
    /// below 0 Pa does not lose pressure.
    #[inline(always)]
    pub fn pressure_rates(&self, xv: f64, pa: f64, pb: f64, y: f64, y_rate: f64) -> (f64, f64, f64, f64) {
        let (qa, qb) = self.flows(xv, pa, pb);
        let (sa, sb) = self.oil_stiffness(y);
        let leak = self.kce * (pa - pb);
        let displaced = self.area * y_rate;
        let mut dpa = sa * (qa - displaced - leak);
        let mut dpb = sb * (-qb + displaced + leak);
        if pa <= 0.0 {
            dpa = dpa.max(0.0);
        }
        if pb <= 0.0 {
            dpb = dpb.max(0.0);
        }
        (dpa, dpb, qa, qb)
    }

    /// `(∂Pa'/∂Pa, ∂Pb'/∂Pb)` (1/s, ≤ 0) at spool opening `xv`, pressures `pa, pb` and piston
    /// position `y`: each chamber's pressure against its own orifice and the cross-port leakage.
    /// These are the stiff rates of the loop (up to ≈ 10⁵ 1/s in the laminar band of an open
    /// valve), which the integrator treats exponentially ([`crate::sim`]).
    #[inline(always)]
    pub fn pressure_decay(&self, xv: f64, pa: f64, pb: f64, y: f64) -> (f64, f64) {
        let x = xv.clamp(-1.0, 1.0);
        let k = self.k_orifice * x.abs();
        // The pressure drops across the orifices chamber a and b are connected through.
        let (da, db) = if x >= 0.0 { (self.ps - pa, pb - self.pr) } else { (pa - self.pr, self.ps - pb) };
        let (sa, sb) = self.oil_stiffness(y);
        (-sa * (k * self.slope(da) + self.kce), -sb * (k * self.slope(db) + self.kce))
    }

    /// `(βe/Va, βe/Vb)` (Pa/m³) at piston position `y`, with one division (the rates' slowest
    /// operation, on their critical path).
    #[inline(always)]
    fn oil_stiffness(&self, y: f64) -> (f64, f64) {
        let (va, vb) = self.volumes(y);
        let r = self.beta_e / (va * vb);
        (r * vb, r * va)
    }

    /// `g'(Δp)`: `1/(2·sqrt|Δp|)`, `1/sqrt(p_lam)` in the laminar band.
    #[inline(always)]
    fn slope(&self, dp: f64) -> f64 {
        let d = dp.abs();
        if d >= self.p_lam {
            0.5 / d.sqrt()
        } else {
            1.0 / self.sqrt_p_lam
        }
    }

    /// End-cushion force (N) beyond ±stroke, 0 inside.
    #[inline(always)]
    pub fn stop_force(&self, y: f64, y_rate: f64) -> f64 {
        if y.abs() > self.stroke {
            -self.k_stop * (y - y.signum() * self.stroke) - self.c_stop * y_rate
        } else {
            0.0
        }
    }

    /// Seal friction (N), opposing `y_rate`.
    #[inline(always)]
    pub fn friction(&self, y_rate: f64) -> f64 {
        // `tanh` is the dearest call of the rates: skipped without Coulomb friction (the default).
        let coulomb = if self.fc == 0.0 { 0.0 } else { self.fc * (y_rate / FRICTION_VELOCITY).tanh() };
        coulomb + self.b * y_rate
    }

    /// Actuator force on the load `A·(Pa − Pb) + F_stop − F_fric` (N).
    #[inline(always)]
    pub fn force(&self, pa: f64, pb: f64, y: f64, y_rate: f64) -> f64 {
        self.area * (pa - pb) + self.stop_force(y, y_rate) - self.friction(y_rate)
    }

    /// Largest eigenvalue magnitude (1/s) of the actuator's modes that the explicit part of the
    /// integrator must resolve, for a load of mass `mass` (kg): the end cushion (mass on
    /// `k_s`, damped by `c_s`) and the Coulomb friction's velocity band. The chamber pressures'
    /// own rates, the stiffest by far, are integrated exponentially and set no bound.
    pub fn stiffness(&self, mass: f64) -> f64 {
        let cushion = (self.k_stop / mass).sqrt() + self.c_stop / mass;
        let friction = (self.fc / FRICTION_VELOCITY + self.b) / mass;
        cushion.max(friction)
    }

    /// Supply and return pressure (Pa).
    pub fn supply(&self) -> (f64, f64) {
        (self.ps, self.pr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn upper() -> Chambers {
        Chambers::new(&Servo::upper_default(), 7e8, 10_000.0)
    }

    /// A piston held still against a fully open valve: the driven chamber fills to `Ps`, the
    /// other empties to `Pr`, so the force tends to `A·(Ps − Pr)`.
    #[test]
    fn blocked_piston_force_tends_to_area_times_pressure_difference() {
        // Without cross-port leakage (which would keep the chambers Kce·ΔP/K' short of it).
        let s = Servo { Pr: 0.5e6, Kce: 0.0, ..Servo::upper_default() };
        let c = Chambers::new(&s, 7e8, 1e4);
        let (mut pa, mut pb) = (c.rest_pressure(), c.rest_pressure());
        let h = 1e-6;
        for _ in 0..200_000 {
            let (dpa, dpb, _, _) = c.pressure_rates(1.0, pa, pb, 0.0, 0.0);
            pa = (pa + h * dpa).max(0.0);
            pb = (pb + h * dpb).max(0.0);
        }
        let f = c.force(pa, pb, 0.0, 0.0);
        let limit = s.A * (s.Ps - s.Pr);
        assert!((f - limit).abs() < 1e-6 * limit, "F = {f}, A·(Ps − Pr) = {limit}");
    }

    /// Unloaded (`Pa = Pb` balanced by the flow) and fully open: the piston velocity at which
    /// the chamber pressures stay put is `Kq/A`.
    #[test]
    fn unloaded_fully_open_velocity_is_kq_over_area() {
        let s = Servo { Kce: 0.0, ..Servo::upper_default() };
        let c = Chambers::new(&s, 7e8, 1e4);
        let p = c.rest_pressure();
        let v = s.Kq / s.A;
        let (dpa, dpb, qa, qb) = c.pressure_rates(1.0, p, p, 0.0, v);
        assert!((qa - s.Kq).abs() < 1e-12 * s.Kq && (qb - s.Kq).abs() < 1e-12 * s.Kq);
        assert!(dpa.abs() < 1e-6 && dpb.abs() < 1e-6, "{dpa} {dpb}");
        // Past full opening the flow is saturated.
        assert_eq!(c.flows(3.0, p, p), c.flows(1.0, p, p));
    }

    /// The cavitation floor: a chamber at 0 Pa being emptied does not lose more pressure.
    #[test]
    fn an_empty_chamber_loses_no_pressure() {
        let c = upper();
        let (dpa, dpb, _, _) = c.pressure_rates(-1.0, 0.0, 0.0, 0.0, 1.0);
        assert_eq!(dpa, 0.0);
        assert!(dpb > 0.0);
    }

    /// Coulomb friction holds a mass pushed by less than `Fc`: it creeps at most at the
    /// regularisation's velocity `v_c·atanh(F/Fc)`; pushed by more, it accelerates at
    /// `(F − Fc)/m`.
    #[test]
    fn coulomb_friction_holds_a_piston_below_its_force() {
        let s = Servo { friction_Fc: 2_000.0, ..Servo::upper_default() };
        let c = Chambers::new(&s, 7e8, 1e4);
        let m = 1_000.0;
        let run = |f: f64| {
            let (mut y, mut v) = (0.0, 0.0);
            let h = 1e-5;
            for _ in 0..100_000 {
                let a = (f - c.friction(v)) / m;
                v += h * a;
                y += h * v;
            }
            (y, v)
        };
        let (y, v) = run(0.5 * s.friction_Fc);
        let creep = FRICTION_VELOCITY * 0.5f64.atanh();
        assert!((v - creep).abs() < 1e-3 * creep, "v = {v}, creep {creep}");
        assert!(y < creep * 1.0 + 1e-9, "y = {y} after 1 s");
        let (_, v) = run(2.0 * s.friction_Fc);
        let free = (2.0 - 1.0) * s.friction_Fc / m * 1.0;
        assert!((v - free).abs() < 0.01 * free, "v = {v}, (F − Fc)/m·t = {free}");
    }

    /// The pressures' own rates are the derivatives of their rates (central differences), on
    /// both sides of the valve, in and out of the laminar band, at several piston positions.
    #[test]
    fn pressure_decay_is_the_diagonal_of_the_rates_jacobian() {
        let c = upper();
        let (ps, pr) = c.supply();
        for xv in [-1.5, -0.3, 0.2, 1.0] {
            for (pa, pb) in [(0.5 * ps, 0.4 * ps), (ps - 0.3 * c.p_lam, pr + 0.2 * c.p_lam), (0.9 * ps, 0.05 * ps)] {
                for y in [-0.8 * c.stroke, 0.0, 0.5 * c.stroke] {
                    let (la, lb) = c.pressure_decay(xv, pa, pb, y);
                    let d = 1e-3 * c.p_lam;
                    let ra = |p: f64| c.pressure_rates(xv, p, pb, y, 0.0).0;
                    let rb = |p: f64| c.pressure_rates(xv, pa, p, y, 0.0).1;
                    let (fa, fb) = ((ra(pa + d) - ra(pa - d)) / (2.0 * d), (rb(pb + d) - rb(pb - d)) / (2.0 * d));
                    assert!(la <= 0.0 && lb <= 0.0);
                    assert!((la - fa).abs() < 1e-6 * fa.abs(), "xv {xv} pa {pa} y {y}: {la} vs {fa}");
                    assert!((lb - fb).abs() < 1e-6 * fb.abs(), "xv {xv} pb {pb} y {y}: {lb} vs {fb}");
                }
            }
        }
    }

    /// Cushions push back beyond the stroke only; chamber volumes ≤ 0 are named.
    #[test]
    fn cushions_and_empty_chambers() {
        let c = upper();
        assert_eq!(c.stop_force(0.9 * c.stroke, 0.0), 0.0);
        let f = c.stop_force(c.stroke + 1e-3, 0.0);
        assert!((f + c.k_stop * 1e-3).abs() < 1e-6 * c.k_stop);
        assert!(c.stop_force(-c.stroke - 1e-3, 0.0) > 0.0);
        assert_eq!(c.empty_chamber(0.0), None);
        assert_eq!(c.empty_chamber(-c.v0 / c.area), Some(Chamber::A));
        assert_eq!(c.empty_chamber(1.01 * c.v0 / c.area), Some(Chamber::B));
    }
}
