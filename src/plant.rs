//! The closed loop: servo-hydraulics, tables, isolation layer, signal generators and TVC control
//! laws (docs/MODEL.md §1, §2, §3, §5), written once as readable equations in [`ClosedLoop::eval`].
//!
//! The whole loop is linear, so the state-space matrices are obtained from `eval` itself by
//! probing it with unit vectors ([`ClosedLoop::linear_system`]); nothing is assembled by hand
//! twice, and what is simulated is exactly what the eigenvalues describe.

use crate::choice::Choice;
use crate::design::{design, Design, Gains};
use crate::hydraulics::Chambers;
use crate::lti::LinearSystem;
use crate::params::{Layout, Params, Servo, Strategy};
use crate::signal::BUTTERWORTH4_ZETA;

/// States of the closed loop. The EHST uses the lower ones only; the streaming split filter
/// states exist only when the reference is streamed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(usize)]
pub enum State {
    /// Lower (or EHST) spool opening and its rate.
    Xv1,
    Xvd1,
    /// Lower load pressure `PL` (linear model) or chamber a pressure `Pa` (nonlinear) (Pa).
    Pl1,
    /// Lower (or EHST) table displacement and velocity.
    U1,
    V1,
    /// Lower signal generator: reference displacement and velocity.
    Dr1,
    Vr1,
    Xv2,
    Xvd2,
    Pl2,
    U2,
    V2,
    Dr2,
    Vr2,
    /// 4th-order Butterworth low-pass of the streaming split (two sections).
    Lp1,
    Lpd1,
    Lp2,
    Lpd2,
    /// Chamber b pressures `Pb` of the nonlinear model (the a pressures are in `Pl1`, `Pl2`).
    Pb1,
    Pb2,
}

/// Number of possible states.
pub const NX: usize = 20;

/// The chamber-pressure states of the nonlinear model: `Pa`, `Pb` lower, `Pa`, `Pb` upper.
pub const CHAMBER_PRESSURES: [State; 4] = [State::Pl1, State::Pb1, State::Pl2, State::Pb2];

/// Inputs of the closed loop; the reference parts are interpolated over a step, the others held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(usize)]
pub enum Input {
    /// Record mode: low part of the reference (m/s²).
    ALow,
    /// Record mode: high part of the reference (m/s²).
    AHigh,
    /// External specimen force on the specimen-carrying table (N).
    FExt,
    /// Streaming mode: reference acceleration (m/s²).
    AIn,
}

/// Number of inputs.
pub const NW: usize = 4;

/// Every input in order.
pub const INPUTS: [Input; NW] = [Input::ALow, Input::AHigh, Input::FExt, Input::AIn];

/// Which inputs are first-order-hold (linearly interpolated) over a step.
pub const FIRST_ORDER_HOLD: [bool; NW] = [true, true, false, false];

/// How the time derivative of an output is known (an FMU's `fmi2GetRealOutputDerivatives`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rate {
    /// Affine in the state and the inputs in both servo models (a displacement, velocity, spool
    /// opening or pressure state, the reference): `ẏ = ∂y/∂x·f(x, w) + ∂y/∂w·ẇ` from the state
    /// equations, exact in both.
    Affine,
    /// Depends on the inputs or is nonlinear in the state in the nonlinear model (accelerations,
    /// forces, flows, valve commands, the reference): exact in the linear model, where every
    /// output is affine in the state and the inputs, and not given by the nonlinear one.
    Linear,
}

/// Declares [`Output`], [`NY`] and [`OUTPUTS`] from one list of `Variant = "public name", "unit",
/// "description", Rate;` (the FMU's output variables are generated from it).
macro_rules! outputs {
    ($( $variant:ident = $name:literal, $unit:literal, $description:literal, $rate:ident; )+) => {
        /// Outputs of the closed loop, in the order of the FMU's output variables.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(usize)]
        pub enum Output {
            $( $variant, )+
        }

        /// Number of outputs.
        pub const NY: usize = [$( $name, )+].len();

        /// Every output in order.
        pub const OUTPUTS: [Output; NY] = [$( Output::$variant, )+];

        /// `(public name, unit, description, rate)`, indexed by [`Output`].
        const OUTPUT_INFO: [(&str, &str, &str, Rate); NY] = [$( ($name, $unit, $description, Rate::$rate), )+];
    };
}

outputs! {
    TableU = "table.u", "m", "displacement of the table carrying the specimen (DLST upper, or the EHST)", Affine;
    TableV = "table.v", "m/s", "velocity of the table carrying the specimen", Affine;
    TableA = "table.a", "m/s2", "acceleration of the table carrying the specimen", Linear;
    RefA = "ref.a", "m/s2", "target acceleration (scaled, compressed) at the current time", Affine;
    RefALow = "ref.a_low", "m/s2", "low-frequency part of the target (lower table)", Affine;
    RefAHigh = "ref.a_high", "m/s2", "high-frequency part of the target", Affine;
    LowerU = "lower.u", "m", "lower table (or EHST) displacement", Affine;
    LowerV = "lower.v", "m/s", "lower table (or EHST) velocity", Affine;
    LowerA = "lower.a", "m/s2", "lower table (or EHST) acceleration", Linear;
    UpperU = "upper.u", "m", "upper table displacement (0 for the EHST)", Affine;
    UpperV = "upper.v", "m/s", "upper table velocity (0 for the EHST)", Affine;
    UpperA = "upper.a", "m/s2", "upper table acceleration (0 for the EHST)", Linear;
    RelativeU = "relative.u", "m", "upper.u − lower.u: upper actuator stroke demand", Affine;
    LowerF = "lower.F", "N", "lower actuator force A·PL (nonlinear: A·(Pa − Pb) + end cushion − friction)", Linear;
    UpperF = "upper.F", "N", "upper actuator force A·PL (nonlinear: A·(Pa − Pb) + end cushion − friction)", Linear;
    LowerXv = "lower.xv", "1", "lower spool opening (±1 = fully open)", Affine;
    UpperXv = "upper.xv", "1", "upper spool opening (±1 = fully open)", Affine;
    LowerPl = "lower.PL", "Pa", "lower load pressure (nonlinear: Pa − Pb)", Affine;
    UpperPl = "upper.PL", "Pa", "upper load pressure (nonlinear: Pa − Pb)", Affine;
    LowerI = "lower.I", "1", "lower valve command", Linear;
    UpperI = "upper.I", "1", "upper valve command", Linear;
    LowerQ = "lower.Q", "m3/s", "lower load flow Kq·xv − Kce·PL (nonlinear: (Qa + Qb)/2, orifice law)", Linear;
    UpperQ = "upper.Q", "m3/s", "upper load flow Kq·xv − Kce·PL (nonlinear: (Qa + Qb)/2, orifice law)", Linear;
    // Appended in the second round (FMU value references are append-only).
    LowerPa = "lower.Pa", "Pa", "lower chamber a pressure (linear model: (Ps + Pr)/2 + PL/2)", Affine;
    LowerPb = "lower.Pb", "Pa", "lower chamber b pressure (linear model: (Ps + Pr)/2 − PL/2)", Affine;
    UpperPa = "upper.Pa", "Pa", "upper chamber a pressure (linear model: (Ps + Pr)/2 + PL/2)", Affine;
    UpperPb = "upper.Pb", "Pa", "upper chamber b pressure (linear model: (Ps + Pr)/2 − PL/2)", Affine;
}

impl Output {
    /// Public name (the FMU output variable's).
    pub fn name(self) -> &'static str {
        OUTPUT_INFO[self as usize].0
    }

    /// Unit (SI, as the FMU declares it).
    pub fn unit(self) -> &'static str {
        OUTPUT_INFO[self as usize].1
    }

    /// What the output is.
    pub fn description(self) -> &'static str {
        OUTPUT_INFO[self as usize].2
    }

    /// How its time derivative is known.
    pub fn rate(self) -> Rate {
        OUTPUT_INFO[self as usize].3
    }
}

/// The pressure part of one servo system as the loop sees it: the linearised load pressure of
/// docs/MODEL.md §2 ([`LinearServo`]) or the two chambers of §10 ([`Chambers`]). The valve, tables,
/// isolation, signal generators and TVC laws around it are the same code for both.
pub trait ServoModel: Clone + std::fmt::Debug + PartialEq {
    /// Whether the second pressure state (chamber b) is used.
    const CHAMBERS: bool;

    /// The servo system of `s` with oil bulk modulus `beta_e` and the loop's design mass `mass`.
    fn new(s: &Servo, beta_e: f64, mass: f64) -> Self;

    /// Pressure states at rest (Pa).
    fn rest(&self) -> [f64; 2];

    /// Force on the load (N) given the pressure states `p`, the piston position `y` and its
    /// velocity `y_rate` relative to the cylinder.
    fn force(&self, p: [f64; 2], y: f64, y_rate: f64) -> f64;

    /// Pressure-state rates at spool opening `xv`, and what is read of them.
    fn rates(&self, xv: f64, p: [f64; 2], y: f64, y_rate: f64) -> ([f64; 2], Pressures);
}

/// Pressures and flow of one servo system (outputs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pressures {
    /// Load pressure `PL = Pa − Pb` (Pa).
    pub pl: f64,
    /// Chamber pressures (Pa).
    pub pa: f64,
    pub pb: f64,
    /// Load flow (m³/s).
    pub q: f64,
}

/// docs/MODEL.md §2: `(Vt/(4·βe))·PL' = Kq·xv − Kce·PL − A·y'`, `F = A·PL`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearServo {
    area: f64,
    kq: f64,
    kce: f64,
    /// `4·βe/Vt` (Pa/m³).
    stiffness: f64,
    /// `(Ps + Pr)/2` (Pa): the chamber pressures at rest.
    p_mid: f64,
}

impl ServoModel for LinearServo {
    const CHAMBERS: bool = false;

    fn new(s: &Servo, beta_e: f64, _mass: f64) -> Self {
        LinearServo { area: s.A, kq: s.Kq, kce: s.Kce, stiffness: 4.0 * beta_e / s.Vt, p_mid: 0.5 * (s.Ps + s.Pr) }
    }

    fn rest(&self) -> [f64; 2] {
        [0.0; 2]
    }

    #[inline]
    fn force(&self, p: [f64; 2], _y: f64, _y_rate: f64) -> f64 {
        self.area * p[0]
    }

    #[inline]
    fn rates(&self, xv: f64, p: [f64; 2], _y: f64, y_rate: f64) -> ([f64; 2], Pressures) {
        let pl = p[0];
        let q = self.kq * xv - self.kce * pl;
        let out = Pressures { pl, pa: self.p_mid + 0.5 * pl, pb: self.p_mid - 0.5 * pl, q };
        ([self.stiffness * (q - self.area * y_rate), 0.0], out)
    }
}

impl ServoModel for Chambers {
    const CHAMBERS: bool = true;

    fn new(s: &Servo, beta_e: f64, mass: f64) -> Self {
        Chambers::new(s, beta_e, mass)
    }

    fn rest(&self) -> [f64; 2] {
        [self.rest_pressure(); 2]
    }

    #[inline]
    fn force(&self, p: [f64; 2], y: f64, y_rate: f64) -> f64 {
        Chambers::force(self, p[0], p[1], y, y_rate)
    }

    #[inline(always)]
    fn rates(&self, xv: f64, p: [f64; 2], y: f64, y_rate: f64) -> ([f64; 2], Pressures) {
        let (dpa, dpb, qa, qb) = self.pressure_rates(xv, p[0], p[1], y, y_rate);
        ([dpa, dpb], Pressures { pl: p[0] - p[1], pa: p[0], pb: p[1], q: 0.5 * (qa + qb) })
    }
}

/// One servo system: the valve (docs/MODEL.md §2, second order) and its pressure model.
#[derive(Clone, Debug, PartialEq)]
struct Actuator<S> {
    kv: f64,
    omega_v: f64,
    zeta_v: f64,
    model: S,
}

impl<S: ServoModel> Actuator<S> {
    fn new(servo: &Servo, beta_e: f64, mass: f64) -> Self {
        Actuator { kv: servo.Kv, omega_v: servo.omega_v(), zeta_v: servo.zeta_v, model: S::new(servo, beta_e, mass) }
    }

    /// Valve and pressure rates for command `i`: `(xv'', pressure rates, pressures)`.
    #[inline]
    fn rates(&self, xv: f64, xvd: f64, p: [f64; 2], i: f64, y: f64, y_rate: f64) -> (f64, [f64; 2], Pressures) {
        let wv = self.omega_v;
        let xvdd = wv * wv * (self.kv * i - xv) - 2.0 * self.zeta_v * wv * xvd;
        let (dp, out) = self.model.rates(xv, p, y, y_rate);
        (xvdd, dp, out)
    }
}

/// Signal generator `d_r = a / (s² + vsg·s + dsg)` (docs/MODEL.md §3): returns `(d_r', v_r', a_r)`.
fn signal_generator(vsg: f64, dsg: f64, d: f64, v: f64, a: f64) -> (f64, f64, f64) {
    let a_r = a - vsg * v - dsg * d;
    (v, a_r, a_r)
}

/// TVC law `I = Kff·(d_r, v_r, a_r) − Kfb·(y, y', y'')` (docs/MODEL.md §3).
fn tvc(g: &Gains, reference: [f64; 3], measured: [f64; 3]) -> f64 {
    g.Kdff * reference[0] + g.Kvff * reference[1] + g.Kaff * reference[2]
        - (g.Kdfb * measured[0] + g.Kvfb * measured[1] + g.Kafb * measured[2])
}

/// The closed loop of one parameter set: a plant (masses, hydraulics, isolation) with controllers
/// whose gains may come from a different design (so a designed controller can be tried on another
/// plant, e.g. with an added specimen mass). `S` is the servo-hydraulics model: linear (the
/// default, docs/MODEL.md §2) or [`Chambers`] (§10).
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedLoop<S = LinearServo> {
    layout: Layout,
    strategy: Strategy,
    base_compensation: bool,
    m1: f64,
    m2: f64,
    /// `1/m1`, `1/m2`, `1/(m1 + m2)`: the nonlinear model multiplies by them (a division sat on
    /// the rates' critical path); the linear one divides, so that its matrices stay as they are.
    inv_m: [f64; 3],
    k_iso: f64,
    c_iso: f64,
    lower: Actuator<S>,
    upper: Actuator<S>,
    g_lower: Gains,
    g_upper: Gains,
    vsg: f64,
    dsg: f64,
    /// Streaming split: corner `2π·f_split` (rad/s) of the causal low-pass, `None` in record mode.
    stream_omega: Option<f64>,
}

impl ClosedLoop {
    /// The linear loop (docs/MODEL.md §2) of plant `p` controlled with `design`'s gains.
    /// `stream_split` is `Some(f_split)` (Hz) when the reference is streamed through `a_in` and
    /// split causally (docs/MODEL.md §4).
    pub fn new(p: &Params, design: &Design, stream_split: Option<f64>) -> Self {
        Self::with_model(p, design, stream_split)
    }
}

impl ClosedLoop<Chambers> {
    /// The loop of [`ClosedLoop::new`] with the nonlinear servo-hydraulics of docs/MODEL.md §10.
    pub fn nonlinear(p: &Params, design: &Design, stream_split: Option<f64>) -> Self {
        Self::with_model(p, design, stream_split)
    }

    /// The chamber whose volume is not positive in state `x`, with the actuator's name and its
    /// piston position (m): a fault (docs/MODEL.md §10).
    pub fn empty_chamber(&self, x: &[f64; NX]) -> Option<(&'static str, crate::hydraulics::Chamber, f64)> {
        let (y1, y2) = self.pistons(x);
        let lower = self.lower.model.empty_chamber(y1.0).map(|c| ("lower", c, y1.0));
        let upper =
            (self.layout == Layout::Dlst).then(|| self.upper.model.empty_chamber(y2.0).map(|c| ("upper", c, y2.0)));
        lower.or(upper.flatten())
    }

    /// The two actuators' models (lower, upper).
    pub fn actuators(&self) -> (&Chambers, &Chambers) {
        (&self.lower.model, &self.upper.model)
    }

    /// The chamber pressures' own rates `∂P'/∂P` (1/s, [`Chambers::pressure_decay`]) in state
    /// `x`, in the order of [`CHAMBER_PRESSURES`] (0 for an actuator not in use).
    #[inline(always)]
    pub fn pressure_decay(&self, x: &[f64; NX]) -> [f64; 4] {
        use State::*;
        let (y1, y2) = self.pistons(x);
        let (a1, b1) = self.lower.model.pressure_decay(x[Xv1 as usize], x[Pl1 as usize], x[Pb1 as usize], y1.0);
        let (a2, b2) = match self.layout {
            Layout::Dlst => self.upper.model.pressure_decay(x[Xv2 as usize], x[Pl2 as usize], x[Pb2 as usize], y2.0),
            Layout::Ehst => (0.0, 0.0),
        };
        [a1, b1, a2, b2]
    }

    /// Largest eigenvalue magnitude (1/s) the explicit part of the integrator must resolve
    /// ([`Chambers::stiffness`]) over the actuators in use.
    pub fn stiffness(&self) -> f64 {
        let lower = self.lower.model.stiffness(self.m1);
        let upper = if self.layout == Layout::Dlst { self.upper.model.stiffness(self.m2) } else { 0.0 };
        lower.max(upper)
    }
}

impl<S: ServoModel> ClosedLoop<S> {
    fn with_model(p: &Params, design: &Design, stream_split: Option<f64>) -> Self {
        let g_upper = design.upper.as_ref().unwrap_or(&design.lower).gains.clone();
        let (vsg, dsg) = p.tvc.signal_generator();
        let (mass_lower, mass_upper) = p.design_masses();
        ClosedLoop {
            layout: p.layout,
            strategy: p.strategy,
            base_compensation: p.base_compensation,
            m1: p.m1,
            m2: p.m2,
            inv_m: [1.0 / p.m1, 1.0 / p.m2, 1.0 / (p.m1 + p.m2)],
            k_iso: p.isolation.k,
            c_iso: p.c_iso(),
            lower: Actuator::new(&p.lower, p.beta_e, mass_lower),
            upper: Actuator::new(&p.upper, p.beta_e, mass_upper),
            g_lower: design.lower.gains.clone(),
            g_upper,
            vsg,
            dsg,
            stream_omega: stream_split.map(|f| 2.0 * std::f64::consts::PI * f),
        }
    }

    /// Acceleration `f/m` of force `f` on mass `m` (`1/m` is `inv_m[k]`): by the reciprocal in the
    /// nonlinear model, by a division in the linear one (its matrices unchanged to the bit).
    #[inline(always)]
    fn per_mass(&self, f: f64, m: f64, k: usize) -> f64 {
        if S::CHAMBERS {
            f * self.inv_m[k]
        } else {
            f / m
        }
    }

    /// Piston positions and velocities relative to the cylinders, `((y, y') lower, (y, y') upper)`.
    #[inline]
    fn pistons(&self, x: &[f64; NX]) -> ((f64, f64), (f64, f64)) {
        use State::*;
        let lower = (x[U1 as usize], x[V1 as usize]);
        (lower, (x[U2 as usize] - lower.0, x[V2 as usize] - lower.1))
    }

    /// The states this configuration uses, in the order of the state vector.
    pub fn states(&self) -> Vec<State> {
        use State::*;
        let mut s = vec![Xv1, Xvd1, Pl1];
        s.extend(S::CHAMBERS.then_some(Pb1));
        s.extend([U1, V1, Dr1, Vr1]);
        if self.layout == Layout::Dlst {
            s.extend([Xv2, Xvd2, Pl2]);
            s.extend(S::CHAMBERS.then_some(Pb2));
            s.extend([U2, V2, Dr2, Vr2]);
        }
        if self.stream_omega.is_some() {
            s.extend([Lp1, Lpd1, Lp2, Lpd2]);
        }
        s
    }

    /// The loop at rest: every state 0 but the chamber pressures of the nonlinear model.
    pub fn rest(&self) -> [f64; NX] {
        let mut x = [0.0; NX];
        let [a1, b1] = self.lower.model.rest();
        x[State::Pl1 as usize] = a1;
        x[State::Pb1 as usize] = b1;
        if self.layout == Layout::Dlst {
            let [a2, b2] = self.upper.model.rest();
            x[State::Pl2 as usize] = a2;
            x[State::Pb2 as usize] = b2;
        }
        x
    }

    /// State derivatives and outputs for state `x` and inputs `w` (linear for [`LinearServo`]
    /// up to the constant chamber-pressure outputs).
    #[inline(always)]
    pub fn eval(&self, x: &[f64; NX], w: &[f64; NW]) -> ([f64; NX], [f64; NY]) {
        use State::*;
        let mut dx = [0.0; NX];
        let mut y = [0.0; NY];
        let f_ext = w[Input::FExt as usize];

        // Reference and its split (docs/MODEL.md §4): the record's parts, or the causal split of a_in.
        let (a_ref, a_low) = match self.stream_omega {
            None => (w[Input::ALow as usize] + w[Input::AHigh as usize], w[Input::ALow as usize]),
            Some(wc) => {
                let a_in = w[Input::AIn as usize];
                let [z1, z2] = BUTTERWORTH4_ZETA;
                dx[Lp1 as usize] = x[Lpd1 as usize];
                dx[Lpd1 as usize] = wc * wc * (a_in - x[Lp1 as usize]) - 2.0 * z1 * wc * x[Lpd1 as usize];
                dx[Lp2 as usize] = x[Lpd2 as usize];
                dx[Lpd2 as usize] = wc * wc * (x[Lp1 as usize] - x[Lp2 as usize]) - 2.0 * z2 * wc * x[Lpd2 as usize];
                (a_in, x[Lp2 as usize])
            }
        };
        let a_high = match self.stream_omega {
            None => w[Input::AHigh as usize],
            Some(_) => a_ref - a_low,
        };

        // Lower signal generator: the EHST tracks the whole reference, the DLST lower table a_low.
        let lower_target = if self.layout == Layout::Ehst { a_ref } else { a_low };
        let (dd1, dv1, ar1) = signal_generator(self.vsg, self.dsg, x[Dr1 as usize], x[Vr1 as usize], lower_target);
        dx[Dr1 as usize] = dd1;
        dx[Vr1 as usize] = dv1;
        let r1 = [x[Dr1 as usize], x[Vr1 as usize], ar1];

        let (u1, v1) = (x[U1 as usize], x[V1 as usize]);
        let p1 = [x[Pl1 as usize], x[Pb1 as usize]];
        let f1 = self.lower.model.force(p1, u1, v1);
        let (i1, pr1);
        let mut up = [0.0; 3]; // upper u, v, a
        let (mut f2, mut i2) = (0.0, 0.0);
        let mut pr2 = Pressures { pl: 0.0, pa: 0.0, pb: 0.0, q: 0.0 };
        let a1 = match self.layout {
            Layout::Ehst => {
                // (m1 + m2)·a = F1 + F_ext (docs/MODEL.md §1).
                let a1 = self.per_mass(f1 + f_ext, self.m1 + self.m2, 2);
                i1 = tvc(&self.g_lower, r1, [u1, v1, a1]);
                let (xvdd, dp, pr) = self.lower.rates(x[Xv1 as usize], x[Xvd1 as usize], p1, i1, u1, v1);
                dx[Xvd1 as usize] = xvdd;
                [dx[Pl1 as usize], dx[Pb1 as usize]] = dp;
                pr1 = pr;
                a1
            }
            Layout::Dlst => {
                let (u2, v2) = (x[U2 as usize], x[V2 as usize]);
                let p2 = [x[Pl2 as usize], x[Pb2 as usize]];
                f2 = self.upper.model.force(p2, u2 - u1, v2 - v1);
                let f_iso = self.k_iso * (u2 - u1) + self.c_iso * (v2 - v1);
                // m1·a1 = F1 − F2 + F_iso ; m2·a2 = F2 − F_iso + F_ext (docs/MODEL.md §1).
                let a1 = self.per_mass(f1 - f2 + f_iso, self.m1, 0);
                let a2 = self.per_mass(f2 - f_iso + f_ext, self.m2, 1);
                i1 = tvc(&self.g_lower, r1, [u1, v1, a1]);

                let upper_target = match self.strategy {
                    Strategy::One => a_ref,
                    Strategy::Two => a_high,
                };
                let (dd2, dv2, ar2) =
                    signal_generator(self.vsg, self.dsg, x[Dr2 as usize], x[Vr2 as usize], upper_target);
                dx[Dr2 as usize] = dd2;
                dx[Vr2 as usize] = dv2;
                let r2 = [x[Dr2 as usize], x[Vr2 as usize], ar2];
                let g = &self.g_upper;
                i2 = match (self.strategy, self.base_compensation) {
                    // docs/MODEL.md §5: feedback on absolute motion, feedforward excess on the reference
                    // relative to the moving lower table.
                    (Strategy::One, true) => {
                        g.Kdfb * (r2[0] - u2)
                            + g.Kvfb * (r2[1] - v2)
                            + g.Kafb * (r2[2] - a2)
                            + (g.Kdff - g.Kdfb) * r2[0]
                            + (g.Kvff - g.Kvfb) * (r2[1] - v1)
                            + (g.Kaff - g.Kafb) * (r2[2] - a1)
                    }
                    (Strategy::One, false) => tvc(g, r2, [u2, v2, a2]),
                    (Strategy::Two, _) => tvc(g, r2, [u2 - u1, v2 - v1, a2 - a1]),
                };
                let (xvdd1, dp1, pra) = self.lower.rates(x[Xv1 as usize], x[Xvd1 as usize], p1, i1, u1, v1);
                dx[Xvd1 as usize] = xvdd1;
                [dx[Pl1 as usize], dx[Pb1 as usize]] = dp1;
                pr1 = pra;
                let (xvdd2, dp2, prb) = self.upper.rates(x[Xv2 as usize], x[Xvd2 as usize], p2, i2, u2 - u1, v2 - v1);
                dx[Xv2 as usize] = x[Xvd2 as usize];
                dx[Xvd2 as usize] = xvdd2;
                [dx[Pl2 as usize], dx[Pb2 as usize]] = dp2;
                dx[U2 as usize] = v2;
                dx[V2 as usize] = a2;
                pr2 = prb;
                up = [u2, v2, a2];
                a1
            }
        };
        dx[Xv1 as usize] = x[Xvd1 as usize];
        dx[U1 as usize] = v1;
        dx[V1 as usize] = a1;

        let table = if self.layout == Layout::Dlst { up } else { [u1, v1, a1] };
        let outputs = [
            (Output::TableU, table[0]),
            (Output::TableV, table[1]),
            (Output::TableA, table[2]),
            (Output::RefA, a_ref),
            (Output::RefALow, a_low),
            (Output::RefAHigh, a_high),
            (Output::LowerU, u1),
            (Output::LowerV, v1),
            (Output::LowerA, a1),
            (Output::UpperU, up[0]),
            (Output::UpperV, up[1]),
            (Output::UpperA, up[2]),
            (Output::RelativeU, if self.layout == Layout::Dlst { up[0] - u1 } else { 0.0 }),
            (Output::LowerF, f1),
            (Output::UpperF, f2),
            (Output::LowerXv, x[Xv1 as usize]),
            (Output::UpperXv, x[Xv2 as usize]),
            (Output::LowerPl, pr1.pl),
            (Output::UpperPl, pr2.pl),
            (Output::LowerI, i1),
            (Output::UpperI, i2),
            (Output::LowerQ, pr1.q),
            (Output::UpperQ, pr2.q),
            (Output::LowerPa, pr1.pa),
            (Output::LowerPb, pr1.pb),
            (Output::UpperPa, pr2.pa),
            (Output::UpperPb, pr2.pb),
        ];
        for (o, v) in outputs {
            y[o as usize] = v;
        }
        (dx, y)
    }

    /// The linearisation `x' ≈ A·δx + B·δw`, `y ≈ y(x0, w0) + C·δx + D·δw` at state `x0` and
    /// inputs `w0`, by central differences (steps of 10⁻⁷ of each value's size, at least
    /// 10⁻⁷), over the states of the linear model: with two chambers, `Pl1`/`Pl2` stand for the
    /// load pressure `PL = Pa − Pb` (perturbed as `Pa + PL/2`, `Pb − PL/2`). The common-mode
    /// pressure `Pa + Pb` is left out: at rest no flow passes the centred valve, so it is neutral
    /// (a zero eigenvalue that says nothing of stability) and does not act on the load. For the
    /// linear loop this is [`Self::linear_system`] to round-off.
    pub fn linearise(&self, x0: &[f64; NX], w0: &[f64; NW]) -> LinearSystem {
        let states: Vec<State> = self.states().into_iter().filter(|s| !matches!(s, State::Pb1 | State::Pb2)).collect();
        let n = states.len();
        // The chamber-b partner of a load-pressure state.
        let partner = |s: State| match s {
            State::Pl1 if S::CHAMBERS => Some(State::Pb1),
            State::Pl2 if S::CHAMBERS => Some(State::Pb2),
            _ => None,
        };
        let rate = |dx: &[f64; NX], s: State| dx[s as usize] - partner(s).map_or(0.0, |b| dx[b as usize]);
        let mut sys = LinearSystem::zeros(n, NW, NY);
        let delta = |v: f64| 1e-7 * v.abs().max(1.0);
        for (c, &s) in states.iter().enumerate() {
            let d = delta(x0[s as usize]);
            let (mut plus, mut minus) = (*x0, *x0);
            let share = if partner(s).is_some() { 0.5 } else { 1.0 };
            plus[s as usize] += share * d;
            minus[s as usize] -= share * d;
            if let Some(b) = partner(s) {
                plus[b as usize] -= share * d;
                minus[b as usize] += share * d;
            }
            let ((dxp, yp), (dxm, ym)) = (self.eval(&plus, w0), self.eval(&minus, w0));
            for (r, &si) in states.iter().enumerate() {
                sys.a[(r, c)] = (rate(&dxp, si) - rate(&dxm, si)) / (2.0 * d);
            }
            for r in 0..NY {
                sys.c[(r, c)] = (yp[r] - ym[r]) / (2.0 * d);
            }
        }
        for c in 0..NW {
            let d = delta(w0[c]);
            let (mut plus, mut minus) = (*w0, *w0);
            plus[c] += d;
            minus[c] -= d;
            let ((dxp, yp), (dxm, ym)) = (self.eval(x0, &plus), self.eval(x0, &minus));
            for (r, &si) in states.iter().enumerate() {
                sys.b[(r, c)] = (rate(&dxp, si) - rate(&dxm, si)) / (2.0 * d);
            }
            for r in 0..NY {
                sys.d[(r, c)] = (yp[r] - ym[r]) / (2.0 * d);
            }
        }
        sys
    }
}

impl ClosedLoop {
    /// The state-space form `x' = A·x + B·w`, `y = C·x + D·w + y₀` over [`Self::states`],
    /// obtained by evaluating [`Self::eval`] on unit states and unit inputs (exact because `eval`
    /// is affine: `y₀`, [`Self::output_offset`], is the chamber pressures at rest).
    pub fn linear_system(&self) -> LinearSystem {
        let states = self.states();
        let n = states.len();
        let y0 = self.output_offset();
        let mut sys = LinearSystem::zeros(n, NW, NY);
        for (j, &s) in states.iter().enumerate() {
            let mut x = [0.0; NX];
            x[s as usize] = 1.0;
            let (dx, y) = self.eval(&x, &[0.0; NW]);
            for (i, &si) in states.iter().enumerate() {
                sys.a[(i, j)] = dx[si as usize];
            }
            sys.c.column_mut(j).copy_from_slice(&std::array::from_fn::<f64, NY, _>(|i| y[i] - y0[i]));
        }
        for j in 0..NW {
            let mut w = [0.0; NW];
            w[j] = 1.0;
            let (dx, y) = self.eval(&[0.0; NX], &w);
            for (i, &si) in states.iter().enumerate() {
                sys.b[(i, j)] = dx[si as usize];
            }
            sys.d.column_mut(j).copy_from_slice(&std::array::from_fn::<f64, NY, _>(|i| y[i] - y0[i]));
        }
        sys
    }

    /// The outputs at rest with zero inputs: `(Ps + Pr)/2` for the chamber pressures of the
    /// actuators in use, 0 for the rest.
    pub fn output_offset(&self) -> [f64; NY] {
        self.eval(&[0.0; NX], &[0.0; NW]).1
    }
}

/// Calls `visit` with the closed loop of the default plant in every configuration: each layout,
/// strategy, base compensation and reference source. Patterns taken over them hold for every
/// parameter set (a structural zero is zero whatever the masses and gains; the default values
/// are generic), so a model description written once holds for all.
fn every_configuration(mut visit: impl FnMut(&ClosedLoop)) {
    let base = Params::default();
    for &(_, layout, _) in Layout::ITEMS {
        for &(_, strategy, _) in Strategy::ITEMS {
            for base_compensation in [false, true] {
                let p = Params {
                    layout: Layout::from_code(layout).expect("an item"),
                    strategy: Strategy::from_code(strategy).expect("an item"),
                    base_compensation,
                    ..base.clone()
                };
                let d = design(&p).expect("the default plant is designable in every configuration");
                for stream in [None, Some(crate::signal::SignalParams::default().f_split)] {
                    visit(&ClosedLoop::new(&p, &d, stream));
                }
            }
        }
    }
}

/// Which outputs can respond to which input within the same instant (nonzero `D`), in any
/// configuration ([`every_configuration`]).
pub fn feedthrough_pattern() -> [[bool; NW]; NY] {
    let mut pattern = [[false; NW]; NY];
    every_configuration(|cl| {
        let sys = cl.linear_system();
        for (i, row) in pattern.iter_mut().enumerate() {
            for (j, dep) in row.iter_mut().enumerate() {
                *dep |= sys.d[(i, j)] != 0.0;
            }
        }
    });
    pattern
}

/// Which outputs are not 0 at rest with zero inputs in any configuration (the chamber
/// pressures, `(Ps + Pr)/2`): their initial values depend on the parameters even without
/// feedthrough.
pub fn offset_pattern() -> [bool; NY] {
    let mut pattern = [false; NY];
    every_configuration(|cl| {
        for (p, y0) in pattern.iter_mut().zip(cl.output_offset()) {
            *p |= y0 != 0.0;
        }
    });
    pattern
}
