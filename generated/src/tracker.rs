//! The fixed-rate on-board tracker: plan, tracking law (Eqs. 41–42) and dynamic compensator in
//! one step per sampling period, over any emitted [`Module`]. A plain struct, no allocation, no
//! panic; `codegen`'s C twin (`xynr_nN_tracker.c`, from `codegen/src/emit_tracker.rs`) runs the
//! same operations in the same order and gives the same bits.
//!
//! **The command: the period's mean.** The actuators hold the command for a whole period,
//! while the continuous law's command moves; a command computed at the sample time is late by
//! half a period on average, which leaves a tracking error of order h (7–33 times the
//! continuous controller's final error on the paper's gravity run at 1–5 ms, 1.3–13 cm left
//! without gravity). So each step holds the period's mean of the command the
//! continuous law would give, by Simpson's rule: (a(t) + 4 a(t + h/2) + a(t + h))/6. a(t) is the
//! emitted `track_step`'s; a(t + τ) is predicted: the reverse map's CP_n jet J at t advanced by τ
//! along the chain CP_n^[2n+2] = u (Eq. 32) (under the law's u at t to the midpoint, under the
//! midpoint's u to the end), the law (Eqs. 41–42) on that jet against the plan at t + τ, and the
//! flat map of the jet with that u on top, whose base acceleration is a(t + τ). The held value
//! matches the mean of the continuous command to high order, so what is left is the hold itself
//! (docs/firmware.md measures it against the exact mean).
//!
//! **The compensator update.** The controller states ζ_n^(0..2n−1) are not measured: the tracker
//! carries them from sample to sample. Through Eq. (28) they are the CP_n derivatives of orders
//! 2..2n+1 seen along link n, ζ_n^(k) = c_n x_n^[k+2] + s_n y_n^[k+2] (plus s_n g0 at k = 0,
//! Eq. 26), and the linearised loop is the chain CP_n^[2n+2] = u. So each step predicts the CP_n
//! jet one period ahead by the exact discretisation of that chain under the held (mean) u (its
//! Taylor polynomial, P_j = Σ_i J_{j+i} h^i/i! + u h^(K−j)/(K−j)!, K = 2n + 2), and the next step
//! turns the prediction into ζ with the θ_n it then measures. Integrating ζ̇ (Eq. 33) instead
//! would need θ̇_n and ξ_n^(k) between samples, which the tracker does not see.
//! `runtime`'s sampled-controller run (`xynr robust`'s sampling criterion) uses the same rule
//! (docs/firmware.md gives the measurements behind it).
//!
//! **The branch.** The flat map needs the signs σ_i of the LRAP accelerations ζ_i^(0), which a
//! plan keeps from its start (they cannot change without crossing a singularity). A measured
//! state on another branch cannot converge to the plan: the step reports it ([`Fault::Branch`])
//! when a predicted link angle points away from the measured one.
//!
//! **The torques.** A torque-controlled arm takes joint torques, not the base acceleration. With
//! the links' masses ([`Tracker::with_masses`], no lumped D_T0) and the actuated arm
//! ([`Tracker::with_arm`]), [`Tracker::step_joints`] takes the measured joints (q1, q2, θ) instead
//! of the base point, places the base point by the arm's kinematics, steps, and returns in
//! [`TrackerOut::tau`] the whole robot's computed torque for the held command at the measured
//! state, τ = M_a q̈ + C q̇ + G + Jᵀ F ([`Arm::torques`]).
//!
//! **Faults.** A guard of the emitted functions ([`Guard`]: the state is at a singularity of the
//! linearising controller, or the flat map's output overflowed), a state off the plan's branch
//! or a non-finite input or result makes
//! the step return
//! [`Fault`] and repeat the last good command (zero before the first), so the output stays
//! finite; the prediction advances one more period under the held u, so that a transient fault
//! (one bad measurement) is bridged. A fault that persists is the caller's to handle (switch to
//! a braking fallback).

use crate::arm::Arm;
use crate::contract::{math, Arr, FlatMapBuf, Guard, Module, TrackBuf};
use crate::plan_jet::{PlanJet, PlanJetError};

/// Why a [`Tracker::step`] did not produce a new command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// An emitted function's guard failed at the measured state.
    Guard(Guard),
    /// t, the measurement, or the command computed from them is not finite.
    NonFinite,
    /// Link `link` (1-based) of the measured state is on the other branch than the plan's σ:
    /// its LRAP acceleration points against the plan's sign, so the plan cannot be reached.
    Branch {
        /// 1-based link number.
        link: usize,
    },
    /// [`Tracker::step_joints`] on a tracker without the arm ([`Tracker::with_arm`]): it cannot
    /// place the base point from the joints.
    NoArm,
}

/// Why [`Tracker::new`] refused its arguments (the field that is wrong).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrackerInitError {
    /// The plan is malformed.
    Plan(PlanJetError),
    /// The plan holds `got` derivative orders; the tracker needs `want` (2n + 3).
    PlanOrders {
        /// 2n + 3.
        want: usize,
        /// The plan's `orders`.
        got: usize,
    },
    /// The period is not a positive finite number of seconds.
    Period,
    /// A gain is not finite.
    Gains,
    /// An initial ζ is not finite.
    Zeta,
    /// A branch sign σ_i is not +1 or −1.
    Sigma,
    /// A mass or spacing is not positive, an inertia is negative, or a value is not finite.
    Masses,
    /// The arm's data are not valid ([`Arm::is_valid`]), or the masses are missing or carry a
    /// lumped D_T0 (the arm's own inertia replaces it).
    Arm,
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Fault::Guard(g) => write!(f, "{g}"),
            Fault::NonFinite => f.write_str("t, the measurement or the command is not finite"),
            Fault::Branch { link } => write!(
                f,
                "link {link} is on the other branch than the plan (its LRAP acceleration has the opposite sign)"
            ),
            Fault::NoArm => {
                f.write_str("step_joints needs the arm (with_arm): the base point is not known from the joints")
            }
        }
    }
}

impl core::fmt::Display for TrackerInitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            TrackerInitError::Plan(e) => write!(f, "plan: {e:?}"),
            TrackerInitError::PlanOrders { want, got } => {
                write!(
                    f,
                    "plan.orders: the tracker needs {want} derivative orders (2n + 3), got {got}"
                )
            }
            TrackerInitError::Period => f.write_str("period: must be a positive finite number of seconds"),
            TrackerInitError::Gains => f.write_str("gains: must be finite"),
            TrackerInitError::Zeta => f.write_str("zeta0: must be finite"),
            TrackerInitError::Sigma => f.write_str("sigma: each branch sign must be +1 or -1 (the plan's)"),
            TrackerInitError::Masses => {
                f.write_str("masses: m and spacing must be positive, inertia non-negative, d and base_mass finite")
            }
            TrackerInitError::Arm => f.write_str(
                "arm: masses must be positive, inertias non-negative, the kind's lengths positive and every value finite; \
                 the links' masses must be given first (with_masses) with a zero base_mass",
            ),
        }
    }
}

/// What one step hands the actuators and the monitor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackerOut {
    /// The command a = (ẍ0, ÿ0 + g0) to hold until the next step (the base acceleration is
    /// (a_x, a_y − g0)).
    pub a: [f64; 2],
    /// The tracking law's input u = CP_n^[2n+2] (Eqs. 41–42) that the held command realises: its
    /// mean over the period, by the same Simpson rule as `a`.
    pub u: [f64; 2],
    /// CP_ref − CP at this sample (m), x then y.
    pub cp_error: [f64; 2],
    /// The Cartesian force (F_x, F_y) of Eq. (3) on the first passive joint that gives the
    /// held command at the measured state (N); zero unless [`Tracker::with_masses`] gave the
    /// link data. It is the force at the sample: under a held acceleration the force needed
    /// changes as the links move.
    pub force: [f64; 2],
    /// The joint torques (N m for R joints, N for P joints) to hold until the next step: the
    /// period's mean (Simpson's rule over t, t + h/2, t + h) of the whole robot's torques
    /// τ = M_a q̈ + C q̇ + G + Jᵀ F ([`Arm::torques`]) that give the held command along the
    /// predicted motion (the base joints by their Taylor polynomial from the measured ones, the
    /// chain as the flat map of the predicted CP jet). Zero unless [`Tracker::with_arm`] gave
    /// the arm and the step was [`Tracker::step_joints`]: the command of a torque-controlled arm.
    pub tau: [f64; 2],
    /// The same torques at the sample alone, for the measured state (the force above).
    pub tau_sample: [f64; 2],
}

/// The link data the force output needs, beside the controller's parameters (which hold only
/// the hinge geometry): per link the mass, the distance d from its joint to its centre of mass,
/// its moment of inertia about the centre of mass, the joint spacings, and the Cartesian mass
/// matrix D_T0 of the actuated links at the base point (Eq. 2; zero when they are massless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Masses<M: Module> {
    /// m_i (kg), positive.
    pub m: M::Links,
    /// d_i (m), finite.
    pub d: M::Links,
    /// I_i about the centre of mass (kg m²), non-negative.
    pub inertia: M::Links,
    /// Joint spacings l_1..l_{n−1} (m; the parameters' l, hinge at the centre of percussion);
    /// the n-th is not read.
    pub spacing: M::Links,
    /// D_T0 (kg), row-major, finite.
    pub base_mass: [[f64; 2]; 2],
}

/// The force of Eq. (3), F = D_T0 ẍ0 + f_1, where f_1 is the force the passive chain needs at
/// its first joint to move with base acceleration ẍ0 = `xdd` at (θ, θ̇): the recursion of the
/// chain from its tip inward, which carries the force at joint k as an affine function of that
/// joint's acceleration, f_k = A_k p_k'' + b_k. Link k's moment balance about its joint,
/// J_k θ̈_k + m_k d_k e_k^⊥·(p_k'' + g) + l_k e_k^⊥·f_{k+1} = 0 (J_k = I_k + m_k d_k²), with
/// p_{k+1}'' = p_k'' + l_k (θ̈_k e_k^⊥ − θ̇_k² e_k), gives θ̈_k, and its Newton equation
/// f_k = m_k (p_k'' + d_k (θ̈_k e_k^⊥ − θ̇_k² e_k) + g) + f_{k+1} then A_k, b_k. The same force as
/// D_au D_u^{-1} eliminating θ̈ from Eq. (10), in O(n) operations and storage (no n × n solve,
/// which the fixed-size `no_std` tracker has no room for).
fn eq3_force<M: Module>(masses: &Masses<M>, g0: f64, th: &[f64], thd: &[f64], xdd: [f64; 2]) -> [f64; 2] {
    let (m, d, inertia, l) = (
        masses.m.as_ref(),
        masses.d.as_ref(),
        masses.inertia.as_ref(),
        masses.spacing.as_ref(),
    );
    // A (symmetric 2 × 2) and b of the joint beyond the current link: none beyond link n
    let (mut a00, mut a01, mut a11) = (0.0, 0.0, 0.0);
    let (mut b0, mut b1) = (0.0, 0.0);
    for k in (0..th.len().min(m.len())).rev() {
        let (c, s) = (math::cos(th[k]), math::sin(th[k]));
        let w2 = thd[k] * thd[k];
        let (mk, dk, lk) = (m[k], d[k], l[k]);
        let j = inertia[k] + mk * dk * dk;
        // A e^⊥ and A e, e^⊥ = (−s, c)
        let (apx, apy) = (c * a01 - s * a00, c * a11 - s * a01);
        let (aex, aey) = (c * a00 + s * a01, c * a01 + s * a11);
        let den = j + lk * lk * (c * apy - s * apx);
        let (qx, qy) = (lk * apx - mk * dk * s, lk * apy + mk * dk * c);
        // θ̈_k = −(q·p_k'' + β0)/den
        let beta0 = mk * dk * c * g0 - lk * lk * w2 * (c * aey - s * aex) + lk * (c * b1 - s * b0);
        let beta = -beta0 / den;
        b0 += qx * beta - mk * dk * w2 * c - lk * w2 * aex;
        b1 += qy * beta + mk * (g0 - dk * w2 * s) - lk * w2 * aey;
        a00 = mk + a00 - qx * qx / den;
        a01 -= qx * qy / den;
        a11 = mk + a11 - qy * qy / den;
    }
    let bm = &masses.base_mass;
    [
        bm[0][0] * xdd[0] + bm[0][1] * xdd[1] + a00 * xdd[0] + a01 * xdd[1] + b0,
        bm[1][0] * xdd[0] + bm[1][1] * xdd[1] + a01 * xdd[0] + a11 * xdd[1] + b1,
    ]
}

/// The tracker for module `M`: robot parameters, plan, gains, period and the compensator's
/// state. `'a` is the plan's coefficient arrays (`'static` for an exported plan).
#[derive(Clone, Copy, Debug)]
pub struct Tracker<'a, M: Module> {
    params: M::Params,
    plan: PlanJet<'a>,
    gains: M::StateJet,
    /// The plan's branch signs σ_i.
    sigma: M::Links,
    /// The sampling period h (s).
    period: f64,
    /// h/(i + 1), i = 0..K−1: the Horner factors of the Taylor step over one period.
    taylor: M::StateJet,
    /// (h/2)/(i + 1): the same over half a period, to the midpoint.
    half: M::StateJet,
    /// ζ_n^(0..2n−1) for the current sample.
    zeta: M::ZetaDot,
    /// The CP_n jet (orders 0..K−1) predicted for the next sample, x then y.
    predicted: [M::StateJet; 2],
    /// Whether `predicted` holds a prediction (not before the first good step).
    have_prediction: bool,
    /// The last good output, repeated on a fault.
    held: TrackerOut,
    /// The link data of the force output, when given.
    masses: Option<Masses<M>>,
    /// The arm of the torque output, when given.
    arm: Option<Arm>,
    /// Work space: the extended state, the plan's jet and the emitted step's outputs.
    state: M::State,
    reference: [M::FlatJet; 2],
    buf: TrackBuf<M>,
    /// Work space of the predicted commands: the plan's jet at t + τ, the predicted jet with the
    /// law's u on top, and the flat map's outputs.
    mid_reference: [M::FlatJet; 2],
    mid: [M::FlatJet; 2],
    flat: FlatMapBuf<M>,
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// P_j ← Σ_i P_{j+i} h^i/i! + u h^(K−j)/(K−j)! in place, K = `jet.len()`: the chain
/// CP^\[K\] = u advanced by one period h under the held u, exactly (its Taylor polynomial, by
/// Horner with `taylor[i]` = h/(i + 1); ascending j reads only entries not yet overwritten).
/// Public so that `runtime`'s sampled-controller run takes the same step. Does nothing when
/// `taylor` is shorter than `jet`.
pub fn advance_chain(jet: &mut [f64], u: f64, taylor: &[f64]) {
    let k = jet.len();
    if taylor.len() < k {
        return;
    }
    for j in 0..k {
        let mut acc = u;
        for i in (0..k - j).rev() {
            acc = jet[j + i] + acc * taylor[i];
        }
        jet[j] = acc;
    }
}

/// The tracking law of Eqs. (41–42) on one axis: u = r^\[K\] + Σ_j w_j (r^\[j\] − J^\[j\]), K =
/// `gains.len()`, from the reference jet `r` (K + 1 orders) and the actual jet `jet` (K). The
/// same sum in the same order as the emitted `track_step`'s; public so that `runtime`'s
/// sampled-controller run forms its predicted u the same way. NaN when a slice is too short.
pub fn tracking_law(reference: &[f64], jet: &[f64], gains: &[f64]) -> f64 {
    let k = gains.len();
    if reference.len() <= k || jet.len() < k {
        return f64::NAN;
    }
    let mut v = reference[k];
    for j in 0..k {
        v += gains[j] * (reference[j] - jet[j]);
    }
    v
}

/// h/(i + 1) for i = 0..`out.len()`: the Horner factors of [`advance_chain`] over a step h.
pub fn taylor_factors(h: f64, out: &mut [f64]) {
    for (i, f) in out.iter_mut().enumerate() {
        *f = h / (i + 1) as f64;
    }
}

impl<'a, M: Module> Tracker<'a, M> {
    /// A tracker for robot `params` along `plan` (2n + 3 orders, branch signs `sigma`, see
    /// `runtime::plan::planner::Plan::sigma`) with the gains w_0..w_{2n+1} of Eqs. (41–42),
    /// stepped every `period` seconds, its compensator starting at ζ = `zeta0` (the plan's
    /// nominal ζ_n^(0..2n−1) at t = 0 when the arm starts on the plan).
    pub fn new(
        params: &M::Params,
        plan: PlanJet<'a>,
        sigma: &M::Links,
        gains: &M::StateJet,
        period: f64,
        zeta0: &M::ZetaDot,
    ) -> Result<Self, TrackerInitError> {
        plan.validate().map_err(TrackerInitError::Plan)?;
        let want = M::FlatJet::LEN;
        if plan.orders != want {
            return Err(TrackerInitError::PlanOrders { want, got: plan.orders });
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(TrackerInitError::Period);
        }
        if !all_finite(gains.as_ref()) {
            return Err(TrackerInitError::Gains);
        }
        if !all_finite(zeta0.as_ref()) {
            return Err(TrackerInitError::Zeta);
        }
        if !sigma.as_ref().iter().all(|s| *s == 1.0 || *s == -1.0) {
            return Err(TrackerInitError::Sigma);
        }
        let (mut taylor, mut half) = (M::StateJet::zeroed(), M::StateJet::zeroed());
        taylor_factors(period, taylor.as_mut());
        taylor_factors(0.5 * period, half.as_mut());
        Ok(Tracker {
            params: *params,
            plan,
            gains: *gains,
            sigma: *sigma,
            period,
            taylor,
            half,
            zeta: *zeta0,
            predicted: [M::StateJet::zeroed(); 2],
            have_prediction: false,
            held: TrackerOut::default(),
            state: M::State::zeroed(),
            reference: [M::FlatJet::zeroed(); 2],
            buf: TrackBuf::default(),
            mid_reference: [M::FlatJet::zeroed(); 2],
            mid: [M::FlatJet::zeroed(); 2],
            flat: FlatMapBuf::default(),
            masses: None,
            arm: None,
        })
    }

    /// The same tracker with the force output of Eq. (3) ([`TrackerOut::force`]) for the links
    /// `masses`. Refused ([`TrackerInitError::Masses`]) unless every mass is positive, every
    /// inertia non-negative, every spacing positive and all of them finite.
    pub fn with_masses(mut self, masses: &Masses<M>) -> Result<Self, TrackerInitError> {
        let positive = |v: &M::Links| v.as_ref().iter().all(|x| x.is_finite() && *x > 0.0);
        let ok = positive(&masses.m)
            && positive(&masses.spacing)
            && all_finite(masses.d.as_ref())
            && masses.inertia.as_ref().iter().all(|x| x.is_finite() && *x >= 0.0)
            && masses.base_mass.iter().all(|r| all_finite(r));
        // with the arm given, its own inertia replaces the lumped D_T0
        let lumped = self.arm.is_some() && masses.base_mass.iter().flatten().any(|x| *x != 0.0);
        if !ok || lumped {
            return Err(TrackerInitError::Masses);
        }
        self.masses = Some(*masses);
        Ok(self)
    }

    /// The same tracker with the torque output ([`TrackerOut::tau`]) for the actuated `arm`,
    /// after [`Tracker::with_masses`] with a zero `base_mass` (the arm's own inertia replaces the
    /// lumped D_T0). Refused ([`TrackerInitError::Arm`]) otherwise or unless [`Arm::is_valid`].
    pub fn with_arm(mut self, arm: &Arm) -> Result<Self, TrackerInitError> {
        let lumped = self
            .masses
            .map_or(true, |m| m.base_mass.iter().flatten().any(|x| *x != 0.0));
        if lumped || !arm.is_valid() {
            return Err(TrackerInitError::Arm);
        }
        self.arm = Some(*arm);
        Ok(self)
    }

    /// The compensator's ζ_n^(0..2n−1) at the last sample.
    pub fn zeta(&self) -> &M::ZetaDot {
        &self.zeta
    }

    /// One sample at time t (s) with the measured q = (x0, y0, θ_1..θ_n) and q̇: the plan's jet
    /// at t, the reverse map and the tracking law (the emitted `track_step`), the period's mean
    /// command (Simpson's rule over the commands predicted at t + h/2 and t + h), then the
    /// prediction for the next sample, one period later. `out` always receives a
    /// finite command: the new one, or on a [`Fault`] the last good one.
    pub fn step(&mut self, t: f64, q: &M::Q, qd: &M::Q, out: &mut TrackerOut) -> Result<(), Fault> {
        let r = self.try_step(t, q, qd, None, out);
        self.after(r, out)
    }

    /// [`Tracker::step`] from the measured joints x = (q1, q2, θ_1..θ_n) and their rates: the
    /// base point and its velocity from the arm's kinematics ([`Arm::forward`]), then the step,
    /// and the joint torques that give its command ([`TrackerOut::tau`]). Needs
    /// [`Tracker::with_arm`] ([`Fault::NoArm`] without).
    pub fn step_joints(&mut self, t: f64, x: &M::Q, xd: &M::Q, out: &mut TrackerOut) -> Result<(), Fault> {
        let r = match self.arm {
            None => Err(Fault::NoArm),
            Some(arm) => {
                let (mut q, mut qd) = (*x, *xd);
                let joints = [x.as_ref()[0], x.as_ref()[1]];
                let rates = [xd.as_ref()[0], xd.as_ref()[1]];
                let (p, pd) = arm.forward(joints, rates);
                q.as_mut()[..2].copy_from_slice(&p);
                qd.as_mut()[..2].copy_from_slice(&pd);
                self.try_step(t, &q, &qd, Some((joints, rates)), out)
            }
        };
        self.after(r, out)
    }

    /// On a fault: the last good output again, and the prediction one period on.
    fn after(&mut self, r: Result<(), Fault>, out: &mut TrackerOut) -> Result<(), Fault> {
        if r.is_err() {
            *out = self.held;
            if self.have_prediction {
                let [px, py] = &mut self.predicted;
                advance_chain(px.as_mut(), self.held.u[0], self.taylor.as_ref());
                advance_chain(py.as_mut(), self.held.u[1], self.taylor.as_ref());
            }
        }
        r
    }

    fn try_step(
        &mut self,
        t: f64,
        q: &M::Q,
        qd: &M::Q,
        joints: Option<([f64; 2], [f64; 2])>,
        out: &mut TrackerOut,
    ) -> Result<(), Fault> {
        let n = M::N;
        let (q, qd) = (q.as_ref(), qd.as_ref());
        if !(t.is_finite() && all_finite(q) && all_finite(qd)) {
            return Err(Fault::NonFinite);
        }
        // the extended state: the measurement and this sample's ζ (from the prediction)
        let state = self.state.as_mut();
        let m = n + 2;
        state[..m].copy_from_slice(q);
        state[m..2 * m].copy_from_slice(qd);
        let zeta = &mut state[2 * m..];
        if self.have_prediction {
            let th = q[n + 1];
            let (c, s) = (math::cos(th), math::sin(th));
            let (px, py) = (self.predicted[0].as_ref(), self.predicted[1].as_ref());
            // ζ_n^(0) = c_n ẍ_n + s_n (ÿ_n + g0) (Eq. 26); the higher orders carry no g0
            zeta[0] = c * px[2] + s * (py[2] + M::g0(&self.params));
            for (k, z) in zeta.iter_mut().enumerate().skip(1) {
                *z = c * px[k + 2] + s * py[k + 2];
            }
        } else {
            zeta.copy_from_slice(self.zeta.as_ref());
        }
        let [rx, ry] = &mut self.reference;
        self.plan.jet(t, rx.as_mut(), ry.as_mut());
        M::track_step(
            &self.params,
            &self.state,
            [&self.reference[0], &self.reference[1]],
            &self.gains,
            self.buf.out(),
        )
        .map_err(Fault::Guard)?;
        // the command: the period's mean of the law's, by Simpson's rule over t, t + h/2 and
        // t + h, the last two predicted along the chain
        let (a_k, u_k) = (self.buf.a, self.buf.u);
        let u_mid = self.predicted_command(t, u_k, false).map_err(Fault::Guard)?;
        let mid_state = (self.flat.q, self.flat.qd);
        // the predicted link angles must point the measured way (half a period apart)
        for (i, (thm, th)) in self.flat.q.as_ref()[2..].iter().zip(&q[2..]).enumerate() {
            let c = math::cos(thm - th);
            if c.is_nan() || c <= 0.0 {
                return Err(Fault::Branch { link: i + 1 });
            }
        }
        let a_mid = self.flat.a;
        let u_end = self.predicted_command(t, u_mid, true).map_err(Fault::Guard)?;
        let a_end = self.flat.a;
        let a = [0, 1].map(|i| (a_k[i] + 4.0 * a_mid[i] + a_end[i]) / 6.0);
        let u = [0, 1].map(|i| (u_k[i] + 4.0 * u_mid[i] + u_end[i]) / 6.0);
        let b = &self.buf;
        let mut next = b.cp;
        advance_chain(next[0].as_mut(), u[0], self.taylor.as_ref());
        advance_chain(next[1].as_mut(), u[1], self.taylor.as_ref());
        let zeta = &self.state.as_ref()[2 * m..];
        if !(all_finite(&a) && all_finite(&u) && all_finite(zeta) && next.iter().all(|j| all_finite(j.as_ref()))) {
            return Err(Fault::NonFinite);
        }
        let cp_error = [0, 1].map(|axis| self.reference[axis].as_ref()[0] - b.cp[axis].as_ref()[0]);
        let force = match &self.masses {
            Some(ms) => eq3_force(
                ms,
                M::g0(&self.params),
                &q[2..],
                &qd[2..],
                [a[0], a[1] - M::g0(&self.params)],
            ),
            None => [0.0; 2],
        };
        let (tau, tau_sample) = match (&self.arm, &self.masses, joints) {
            (Some(arm), Some(ms), Some((qj, qdj))) => {
                let g0 = M::g0(&self.params);
                let pdd = [a[0], a[1] - g0];
                let at_sample = arm.torques(g0, qj, qdj, pdd, force);
                // the torques at t + τ: joints by Taylor under the held command, chain predicted
                let qdd = arm.joint_acceleration(qj, qdj, pdd);
                let ahead = |tau: f64, q: &M::Q, qd: &M::Q| {
                    let jq = [0, 1].map(|i| qj[i] + qdj[i] * tau + 0.5 * qdd[i] * tau * tau);
                    let jqd = [0, 1].map(|i| qdj[i] + qdd[i] * tau);
                    let f = eq3_force(ms, g0, &q.as_ref()[2..], &qd.as_ref()[2..], pdd);
                    arm.torques(g0, jq, jqd, pdd, f)
                };
                let mid = ahead(0.5 * self.period, &mid_state.0, &mid_state.1);
                let end = ahead(self.period, &self.flat.q, &self.flat.qd);
                let mean = [0, 1].map(|i| (at_sample[i] + 4.0 * mid[i] + end[i]) / 6.0);
                (mean, at_sample)
            }
            _ => ([0.0; 2], [0.0; 2]),
        };
        if !(all_finite(&force) && all_finite(&tau) && all_finite(&tau_sample)) {
            return Err(Fault::NonFinite);
        }
        self.held = TrackerOut {
            a,
            u,
            cp_error,
            force,
            tau,
            tau_sample,
        };
        self.zeta.as_mut().copy_from_slice(zeta);
        self.predicted = next;
        self.have_prediction = true;
        *out = self.held;
        Ok(())
    }

    /// The law's command at t + τ (τ = h/2, or h when `at_end`) predicted along the chain: this
    /// sample's reverse-map jet advanced by τ under `u`, the law against the plan at t + τ, and
    /// the flat map of that jet with the law's u on top (into `self.flat`). Returns that u.
    fn predicted_command(&mut self, t: f64, u: [f64; 2], at_end: bool) -> Result<[f64; 2], Guard> {
        let k = M::StateJet::LEN;
        let (tau, factors) = if at_end {
            (self.period, &self.taylor)
        } else {
            (0.5 * self.period, &self.half)
        };
        let [rx, ry] = &mut self.mid_reference;
        self.plan.jet(t + tau, rx.as_mut(), ry.as_mut());
        let mut law_u = [0.0; 2];
        for (axis, lu) in law_u.iter_mut().enumerate() {
            let jet = self.mid[axis].as_mut();
            jet[..k].copy_from_slice(self.buf.cp[axis].as_ref());
            advance_chain(&mut jet[..k], u[axis], factors.as_ref());
            jet[k] = tracking_law(self.mid_reference[axis].as_ref(), &jet[..k], self.gains.as_ref());
            *lu = jet[k];
        }
        M::flat_map(&self.params, &self.sigma, &self.mid[0], &self.mid[1], self.flat.out())?;
        Ok(law_u)
    }
}
