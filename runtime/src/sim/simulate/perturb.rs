//! The perturbed closed loop of `xynr robust`: the controller keeps the nominal model while the
//! simulated plant and the signal path between them are perturbed (model mismatch, measurement
//! noise, actuator lag, delay, sampled-data control with zero-order hold, torque pushes).
//!
//! [`Perturbation`] says what is perturbed; [`track_with`](super::track_with) runs the closed
//! loop of [`super`] with it. The hooks in the loop are an `Option` that is `None` on the
//! unperturbed path (one branch per right-hand side), and each hook at its zero perturbation is
//! the identity operation by construction (no noise is no addition, no lag is no filter state,
//! no delay reads the current state, no pushes call the unforced plant, a plant from factors of
//! one is the same plant), so a zero perturbation reproduces the nominal run bit for bit.
//!
//! How the non-smooth loops are integrated, and so how their error is controlled:
//! - **sampled data** (period h): the controller runs at t_k = k h on the measured state, and
//!   its command is held until t_{k+1}. Command and ζ are the on-board tracker's
//!   (`generated::Tracker`, whose doc gives the reasons): each sample holds the period's mean of
//!   the law's command by Simpson's rule over t_k, t_k + h/2 and t_{k+1} (the last two from the
//!   flat map of the CP_n jet advanced along the chain CP_n^[2n+2] = u, with the law's u there),
//!   predicts the jet one period ahead by the exact discretisation of the chain under the mean
//!   u, and the next sample sets ζ_n^(k) = c_n x^[k+2] + s_n y^[k+2] (+ s_n g0 at k = 0) from
//!   that prediction and the θ_n it measures (Eqs. 26, 28);
//!   between samples ζ is constant. So the firmware's tracker, driving the same plant, follows
//!   this run (`tests/tests/tracker.rs`). The integrator stops exactly at every t_k and restarts
//!   there, so DOP853's error control holds on each smooth segment and no stage straddles a jump.
//! - **noise**: one Gaussian draw per interval (the sampling period, else `sim.dt`), held over
//!   it (band-limited measurement noise); the integrator restarts at each interval as above.
//!   The draws are a counter-based hash of (seed, interval, component): no generator state, so
//!   restarts, rejected steps and bisection never change them.
//! - **delay** d: the controller sees the plant state at t − d, read from a history of the
//!   accepted steps (cubic Hermite from each step's end state and derivative, 4th order; before
//!   t = 0 the initial state). The step is capped at d so every stage's t − d lies in the stored
//!   history, and the integrator restarts at t = d, where the delayed signal has its kink.
//! - **lag** τ: the applied base acceleration a_app is two more states, ȧ_app = (a_cmd − a_app)/τ,
//!   starting at the first command; smooth, so no restarts.
//! - **pushes**: Gaussian torque pulses enter Eq. (10) as a generalized force (smooth); the
//!   step is capped at a quarter of the narrowest pulse so no pulse is stepped over.
//! - **model mismatch**: the plant is built from other link data; nothing else changes.
//! - **torque hold** (with a sampling period): the samples hold the tracker's joint torques
//!   instead of its base acceleration, and the plant is the whole robot, arm and chain, under
//!   them ([`crate::sim::torque_hold`]); smooth between samples, so the restarts at the samples
//!   are the only ones.

use super::Loop;
use crate::error::InputError;
use crate::error::Result;
use crate::maps::FlatOutput;
use crate::model::plant::ChainPlant;
use crate::model::robot::{PassiveLink, Robot};
use crate::model::state::Layout;
use crate::sim::torque_hold::{check_fits, Held, TorqueHold};

/// One Gaussian torque pulse on a passive joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    /// Joint index j (0-based): the joint between link j−1 (the actuated arm for j = 0) and link j.
    pub joint: usize,
    /// Centre (s).
    pub centre: f64,
    /// Full width at half maximum (s).
    pub width: f64,
    /// Peak torque (N m), signed.
    pub amplitude: f64,
}

impl Pulse {
    /// The torque at t: amplitude · exp(−4 ln 2 ((t − centre)/width)²).
    pub fn torque(&self, t: f64) -> f64 {
        let x = (t - self.centre) / self.width;
        self.amplitude * (-4.0 * std::f64::consts::LN_2 * x * x).exp()
    }
}

/// What is perturbed in one closed-loop run. `Perturbation::default()` perturbs nothing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Perturbation {
    /// The simulated plant's links and joint spacings (l_1..l_{n−1}, an n-th entry ignored), when
    /// they differ from the controller's robot. The hinge need not be at the centre of
    /// percussion: Eq. (10) holds for any spacing.
    pub plant: Option<(Vec<PassiveLink>, Vec<f64>)>,
    /// Standard deviation of the measurement noise added to every plant state component
    /// (x0, y0 in m, θ in rad, ẋ0, ẏ0 in m/s, θ̇ in rad/s); 0 is none.
    pub noise_sigma: f64,
    /// Seed of the noise draws.
    pub noise_seed: u64,
    /// Interval over which one draw is held (s): the sampling period when set, else `sim.dt`.
    /// 0 lets [`track_with`](super::track_with) choose.
    pub noise_interval: f64,
    /// Time constant of the actuator's first-order lag (s); 0 is none.
    pub lag: f64,
    /// The controller sees the plant state this late (s); 0 is none.
    pub delay: f64,
    /// Sampling period of the controller with zero-order hold (s); 0 is continuous.
    pub period: f64,
    /// Torque pulses on the passive joints.
    pub pushes: Vec<Pulse>,
    /// Hold the joint torques over each period (the whole robot as the plant) instead of the
    /// base acceleration; needs `period` > 0.
    pub torque_hold: Option<TorqueHold>,
}

impl Perturbation {
    /// Checks the values (finite, non-negative, pulses on existing joints, plant of n links).
    pub fn validate(&self, n: usize) -> Result<()> {
        let bad = |field: &str, message: String| {
            InputError::InvalidParameter {
                field: format!("perturbation.{field}"),
                message,
            }
            .into()
        };
        for (field, v) in [
            ("noise_sigma", self.noise_sigma),
            ("noise_interval", self.noise_interval),
            ("lag", self.lag),
            ("delay", self.delay),
            ("period", self.period),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(
                    field,
                    format!("must be a finite number >= 0 (0 = no perturbation), got {v}"),
                ));
            }
        }
        for (k, p) in self.pushes.iter().enumerate() {
            if p.joint >= n {
                return Err(bad(
                    &format!("pushes[{k}].joint"),
                    format!("there are {n} passive joints (0..{}), got {}", n - 1, p.joint),
                ));
            }
            if !(p.width.is_finite() && p.width > 0.0 && p.centre.is_finite() && p.amplitude.is_finite()) {
                return Err(bad(
                    &format!("pushes[{k}]"),
                    format!("needs a finite centre and amplitude and a positive width, got {p:?}"),
                ));
            }
        }
        if self.torque_hold.is_some() {
            check_fits(self.period, self.lag, self.pushes.len())?;
        }
        if let Some((links, _)) = &self.plant {
            if links.len() != n {
                return Err(bad(
                    "plant",
                    format!(
                        "the simulated plant needs the controller's n = {n} links, got {}",
                        links.len()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The simulated plant: the perturbed one, or the robot's own.
    pub fn plant(&self, robot: &Robot) -> Result<ChainPlant> {
        match &self.plant {
            Some((links, spacings)) => ChainPlant::new(links, spacings, robot.g0()),
            None => Ok(ChainPlant::from_robot(robot)),
        }
    }
}

/// splitmix64: a fast, well-mixed 64-bit hash (Steele, Lea and Flood 2014); the sweep derives
/// every seed and draw from it, so results depend on the seed and the indices only.
pub(crate) fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in (0, 1) from a hash value (53 bits, never 0 or 1).
pub(crate) fn unit(h: u64) -> f64 {
    ((h >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// A standard Gaussian draw for (seed, index, component), by Box–Muller on two hashed uniforms.
fn gauss(seed: u64, index: u64, component: u64) -> f64 {
    let h = splitmix64(seed ^ splitmix64(index ^ splitmix64(component.wrapping_add(0x5EED))));
    let (u1, u2) = (unit(h), unit(splitmix64(h)));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The signal path's run-time state: held samples, noise, history, lag and pulse buffers.
#[derive(Debug)]
pub(super) struct Signal {
    p: Perturbation,
    /// Plant state length 2n + 4 and plant + controller length 4n + 4.
    np: usize,
    nz: usize,
    /// The measured state handed to the controller (plant part perturbed, ζ exact).
    meas: Vec<f64>,
    /// Noise: interval, index of the current one and its draws (length 2n + 4).
    noise_h: f64,
    noise_k: u64,
    noise: Vec<f64>,
    /// Sampled data: index of the current sample and the held (a, ζ̇).
    sample_k: u64,
    held_a: [f64; 2],
    /// The u of the held sample, logged with it.
    held_u: [f64; 2],
    /// The CP_n jet (orders 0..2n+1, x then y) predicted for the next sample, once there is one,
    /// and the Taylor step's factors h/(i + 1) and (h/2)/(i + 1).
    predicted: Option<[Vec<f64>; 2]>,
    taylor: Vec<f64>,
    half: Vec<f64>,
    /// Work space of the predicted commands: the plan's jet, the predicted jet with the law's u
    /// on top (x then y, 2n + 3 orders each) and its flat map.
    mid_reference: [Vec<f64>; 2],
    mid: [Vec<f64>; 2],
    flat: FlatOutput,
    /// Delay history: times, plant states and their derivatives (2n + 4 each) of accepted points.
    hist_t: Vec<f64>,
    hist_y: Vec<f64>,
    hist_f: Vec<f64>,
    /// Generalized force buffer for the pushes.
    force: Vec<f64>,
    /// The torque hold's models and held torque, when the samples hold torques.
    pub(super) hold: Option<Box<Held>>,
}

/// h/(i + 1), i = 0..2n+1: the Horner factors of `generated::advance_chain` over a step h.
fn factors(h: f64, n: usize) -> Vec<f64> {
    let mut f = vec![0.0; 2 * n + 2];
    generated::taylor_factors(h, &mut f);
    f
}

impl Signal {
    /// The signal path of `p` for n links on an output grid of step `dt`.
    pub(super) fn new(p: &Perturbation, n: usize, dt: f64) -> Self {
        let (np, nz) = (Layout::new(n).plant_len(), Layout::new(n).extended_len());
        let mut p = p.clone();
        // a pulse of zero amplitude is no pulse (and so caps no step)
        p.pushes.retain(|q| q.amplitude != 0.0);
        let noise_h = if p.noise_interval > 0.0 {
            p.noise_interval
        } else if p.period > 0.0 {
            p.period
        } else {
            dt
        };
        Signal {
            np,
            nz,
            meas: vec![0.0; nz],
            noise_h,
            noise_k: 0,
            noise: vec![0.0; np],
            sample_k: 0,
            held_a: [0.0; 2],
            held_u: [0.0; 2],
            predicted: None,
            taylor: factors(p.period, n),
            half: factors(0.5 * p.period, n),
            mid_reference: [vec![0.0; 2 * n + 3], vec![0.0; 2 * n + 3]],
            mid: [vec![0.0; 2 * n + 3], vec![0.0; 2 * n + 3]],
            flat: FlatOutput::new(n),
            hist_t: Vec::new(),
            hist_y: Vec::new(),
            hist_f: Vec::new(),
            force: vec![0.0; n],
            hold: None,
            p,
        }
    }

    /// [`Signal::new`] with the torque hold of `p`, if any, on the controller's chain `model`
    /// and the simulated chain `plant`.
    pub(super) fn with_hold(p: &Perturbation, n: usize, dt: f64, model: ChainPlant, plant: ChainPlant) -> Result<Self> {
        let mut sig = Signal::new(p, n, dt);
        if let Some(hold) = &p.torque_hold {
            sig.hold = Some(Box::new(Held::new(hold, model, plant)?));
        }
        Ok(sig)
    }

    /// The largest step the integrator may take (see the module doc).
    pub(super) fn max_step(&self) -> f64 {
        let mut h = f64::INFINITY;
        if self.p.delay > 0.0 {
            h = h.min(self.p.delay);
        }
        for q in &self.p.pushes {
            h = h.min(0.25 * q.width);
        }
        h
    }

    /// The next time after the current segment's start at which the loop's right-hand side
    /// jumps: the next sample, the next noise draw, or t = d for a delay; infinite when none.
    pub(super) fn next_break(&self, t: f64) -> f64 {
        let mut b = f64::INFINITY;
        if self.p.period > 0.0 {
            b = b.min((self.sample_k + 1) as f64 * self.p.period);
        }
        if self.p.noise_sigma > 0.0 {
            b = b.min((self.noise_k + 1) as f64 * self.noise_h);
        }
        if self.p.delay > 0.0 && t < self.p.delay {
            b = b.min(self.p.delay);
        }
        b
    }

    fn draw_noise(&mut self) {
        let (seed, k) = (self.p.noise_seed, self.noise_k);
        self.noise
            .iter_mut()
            .enumerate()
            .for_each(|(i, z)| *z = gauss(seed, k, i as u64));
    }

    /// Records an accepted point (t, y, f) of the delay history (plant part only).
    pub(super) fn record(&mut self, t: f64, y: &[f64], f: &[f64]) {
        if self.p.delay > 0.0 {
            let np = self.np;
            // old points nobody will read again go (the reader looks back d from t ≥ this t)
            let keep_from = self
                .hist_t
                .partition_point(|&s| s < t - 2.0 * self.p.delay)
                .saturating_sub(2);
            if keep_from > 4096 {
                self.hist_t.drain(..keep_from);
                self.hist_y.drain(..keep_from * np);
                self.hist_f.drain(..keep_from * np);
            }
            if self.hist_t.len() == 1 && self.hist_t[0] == t {
                // the start point, recorded before the integrator had its derivative: set it now
                self.hist_f.copy_from_slice(&f[..np]);
                return;
            }
            self.hist_t.push(t);
            self.hist_y.extend_from_slice(&y[..np]);
            self.hist_f.extend_from_slice(&f[..np]);
        }
    }

    /// The plant state at time s from the history into `out` (cubic Hermite on the step that
    /// holds s; the first point before it, the last point after it).
    fn delayed(&self, s: f64, out: &mut [f64]) {
        let np = self.np;
        let m = self.hist_t.len();
        let i = self.hist_t.partition_point(|&ti| ti <= s);
        if i == 0 || i == m {
            let j = if i == 0 { 0 } else { m - 1 };
            out.copy_from_slice(&self.hist_y[j * np..(j + 1) * np]);
            return;
        }
        let (t0, t1) = (self.hist_t[i - 1], self.hist_t[i]);
        let h = t1 - t0;
        let x = (s - t0) / h;
        let (h00, h10, h01, h11) = (
            (1.0 + 2.0 * x) * (1.0 - x) * (1.0 - x),
            x * (1.0 - x) * (1.0 - x),
            x * x * (3.0 - 2.0 * x),
            x * x * (x - 1.0),
        );
        let (y0, y1) = (&self.hist_y[(i - 1) * np..i * np], &self.hist_y[i * np..(i + 1) * np]);
        let (f0, f1) = (&self.hist_f[(i - 1) * np..i * np], &self.hist_f[i * np..(i + 1) * np]);
        for c in 0..np {
            out[c] = h00 * y0[c] + h10 * h * f0[c] + h01 * y1[c] + h11 * h * f1[c];
        }
    }

    /// Fills `self.meas` with what the controller sees at t: the plant state (d late), plus the
    /// held noise draw, and the controller's own ζ exactly.
    fn measure(&mut self, t: f64, y: &[f64]) {
        let (np, nz) = (self.np, self.nz);
        let mut meas = std::mem::take(&mut self.meas);
        if self.p.delay > 0.0 {
            self.delayed(t - self.p.delay, &mut meas[..np]);
        } else {
            meas[..np].copy_from_slice(&y[..np]);
        }
        meas[np..nz].copy_from_slice(&y[np..nz]);
        if self.p.noise_sigma > 0.0 {
            let s = self.p.noise_sigma;
            meas[..np].iter_mut().zip(&self.noise).for_each(|(m, z)| *m += s * z);
        }
        self.meas = meas;
    }

    /// The pushes' generalized force at t into `self.force`: a joint torque τ_j acts on link j
    /// (+τ) and on link j − 1 (−τ); at joint 0 the reaction goes to the actuated arm, whose
    /// motion the base acceleration prescribes.
    fn push_force(&mut self, t: f64) {
        self.force.iter_mut().for_each(|f| *f = 0.0);
        for q in &self.p.pushes {
            let tau = q.torque(t);
            self.force[q.joint] += tau;
            if q.joint > 0 {
                self.force[q.joint - 1] -= tau;
            }
        }
    }
}

impl Loop<'_> {
    /// The controller's output on the measured state at t: (u, a_cmd), ζ̇ in `self.step`.
    fn control_measured(&mut self, sig: &mut Signal, t: f64, y: &[f64]) -> Result<([f64; 2], [f64; 2])> {
        self.reference_at(t);
        sig.measure(t, y);
        self.maps
            .track_step_into(&sig.meas, [&self.refj[0], &self.refj[1]], &self.gains, &mut self.step)?;
        Ok((self.step.u, self.step.a))
    }

    /// One sample of the sampled controller at t: ζ in `y` from the last prediction and the
    /// measured θ_n (none before the first sample: `y` keeps its ζ), the period's mean command,
    /// held from now on, and the prediction for the next sample (see the
    /// module doc).
    fn sample(&mut self, sig: &mut Signal, t: f64, y: &mut [f64]) -> Result<()> {
        let n = self.n;
        if let Some([px, py]) = sig.predicted.take() {
            sig.measure(t, y);
            let th = sig.meas[Layout::new(n).theta_at(n)];
            let (c, s) = (th.cos(), th.sin());
            // ζ_n^(0) = c_n ẍ_n + s_n (ÿ_n + g0) (Eq. 26); the higher orders carry no g0
            y[Layout::new(n).zeta_at(0)] = c * px[2] + s * (py[2] + self.g0);
            for k in 1..2 * n {
                y[Layout::new(n).zeta_at(k)] = c * px[k + 2] + s * py[k + 2];
            }
        }
        let (u_k, a_k) = self.control_measured(sig, t, y)?;
        // the period's mean of the law's command, by Simpson's rule over t, t + h/2 and t + h,
        // the last two predicted along the chain
        let h = sig.p.period;
        let u_mid = self.predicted_command(sig, t + 0.5 * h, u_k, false)?;
        // the predicted link angles must point the measured way (half a period apart), else the
        // state is on another branch than the plan's σ and the flat map's command is not its own
        for i in 0..n {
            let th = Layout::new(n).theta_at(i + 1);
            let c = (sig.flat.q[th] - sig.meas[th]).cos();
            if c.is_nan() || c <= 0.0 {
                return Err(InputError::InvalidParameter {
                    field: "perturbation.period".into(),
                    message: format!(
                        "link {} is now on the other branch than the plan (its LRAP acceleration has the opposite sign), so the sampled controller cannot follow the plan; use a shorter period",
                        i + 1
                    ),
                }.into());
            }
        }
        let a_mid = sig.flat.a;
        // the torque hold's predicted chain at t + h/2 (the flat map's, before the end's)
        let mid_state = sig.hold.is_some().then(|| (sig.flat.q.clone(), sig.flat.qd.clone()));
        let u_end = self.predicted_command(sig, t + h, u_mid, true)?;
        let a_end = sig.flat.a;
        let a = [0, 1].map(|i| (a_k[i] + 4.0 * a_mid[i] + a_end[i]) / 6.0);
        let u = [0, 1].map(|i| (u_k[i] + 4.0 * u_mid[i] + u_end[i]) / 6.0);
        (sig.held_u, sig.held_a) = (u, a);
        if let (Some(hold), Some((q_mid, qd_mid))) = (sig.hold.as_mut(), mid_state) {
            let np = sig.np;
            hold.set_mean_torque(&sig.meas[..np], a, (&q_mid, &qd_mid), (&sig.flat.q, &sig.flat.qd), h)?;
        }
        let mut next = self.step.cp.clone();
        for (jet, u) in next.iter_mut().zip(u) {
            generated::advance_chain(jet, u, &sig.taylor);
        }
        sig.predicted = Some(next);
        Ok(())
    }

    /// The law's command at `t1` (= t + h/2, or t + h when `at_end`) predicted along the chain:
    /// the last sample's CP_n jet advanced to `t1` under `u`, the law against the plan there, and
    /// the flat map of that jet with the law's u on top (into `sig.flat`). Returns that u.
    fn predicted_command(&mut self, sig: &mut Signal, t1: f64, u: [f64; 2], at_end: bool) -> Result<[f64; 2]> {
        let k = 2 * self.n + 2;
        let factors = if at_end { &sig.taylor } else { &sig.half };
        {
            let [rx, ry] = &mut sig.mid_reference;
            self.plan.jet_at(t1, rx, ry);
        }
        let mut law_u = [0.0; 2];
        for (axis, lu) in law_u.iter_mut().enumerate() {
            let jet = &mut sig.mid[axis];
            jet[..k].copy_from_slice(&self.step.cp[axis]);
            generated::advance_chain(&mut jet[..k], u[axis], factors);
            jet[k] = generated::tracking_law(&sig.mid_reference[axis], &jet[..k], &self.gains);
            *lu = jet[k];
        }
        self.maps
            .flat_map_into(self.plan.sigma(), &sig.mid[0], &sig.mid[1], &mut sig.flat)?;
        Ok(law_u)
    }

    /// Starts the signal path at t = 0 from `y` (plant and controller, extended by the lag's
    /// states, which it sets to the first command): the first noise draw, the first sample, the
    /// history's first point.
    pub(super) fn start_signal(&mut self, y: &mut Vec<f64>) -> Result<()> {
        let Some(mut sig) = self.signal.take() else {
            return Ok(());
        };
        let r = (|| {
            let nz = sig.nz;
            if sig.p.noise_sigma > 0.0 {
                sig.draw_noise();
            }
            if sig.p.delay > 0.0 {
                // the initial function: the start state, held before t = 0; the derivative at
                // t = 0 comes with the integrator's first evaluation (see Signal::record)
                let f = vec![0.0; sig.np];
                sig.record(0.0, y, &f);
            }
            let a = if sig.p.period > 0.0 {
                self.sample(&mut sig, 0.0, y)?;
                sig.held_a
            } else {
                self.control_measured(&mut sig, 0.0, y)?.1
            };
            y.truncate(nz);
            if sig.p.lag > 0.0 {
                y.extend_from_slice(&a);
            }
            Ok(())
        })();
        self.signal = Some(sig);
        r
    }

    /// At a break time t (see [`Signal::next_break`]) with state y: the next noise draw and the
    /// next sample of the controller, whichever is due.
    /// A sample sets the controller's ζ in `y`.
    pub(super) fn signal_break(&mut self, t: f64, y: &mut [f64]) -> Result<()> {
        let Some(mut sig) = self.signal.take() else {
            return Ok(());
        };
        let r = (|| {
            if sig.p.noise_sigma > 0.0 && t >= (sig.noise_k + 1) as f64 * sig.noise_h {
                sig.noise_k += 1;
                sig.draw_noise();
            }
            if sig.p.period > 0.0 && t >= (sig.sample_k + 1) as f64 * sig.p.period {
                sig.sample_k += 1;
                self.sample(&mut sig, t, y)?;
            }
            Ok(())
        })();
        self.signal = Some(sig);
        r
    }

    /// The perturbed right-hand side: controller on the measured (or held) signal, actuator lag,
    /// and the simulated plant with the pushes' generalized force.
    pub(super) fn rhs_perturbed(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<([f64; 2], [f64; 2])> {
        let Some(mut sig) = self.signal.take() else {
            return Err(InputError::InvalidParameter {
                field: "perturbation".into(),
                message: "no signal path".into(),
            }
            .into());
        };
        let r = self.rhs_signal(&mut sig, t, y, dy);
        self.signal = Some(sig);
        r
    }

    fn rhs_signal(&mut self, sig: &mut Signal, t: f64, y: &[f64], dy: &mut [f64]) -> Result<([f64; 2], [f64; 2])> {
        let (np, nz) = (sig.np, sig.nz);
        let (u, a_cmd) = if sig.p.period > 0.0 {
            // the sampled controller's ζ changes only at its samples
            dy[np..nz].iter_mut().for_each(|d| *d = 0.0);
            (sig.held_u, sig.held_a)
        } else {
            let r = self.control_measured(sig, t, y)?;
            dy[np..nz].copy_from_slice(&self.step.zeta_dot);
            r
        };
        let a = if sig.p.lag > 0.0 {
            let a_app = [y[nz], y[nz + 1]];
            for i in 0..2 {
                dy[nz + i] = (a_cmd[i] - a_app[i]) / sig.p.lag;
            }
            a_app
        } else {
            a_cmd
        };
        if let Some(hold) = sig.hold.as_mut() {
            // the whole robot under the held torque: the base acceleration is its outcome
            let a = hold.derivative(&y[..np], &mut dy[..np])?;
            return Ok((u, a));
        }
        let base_acc = [a[0], a[1] - self.g0];
        if sig.p.pushes.is_empty() {
            self.plant.derivative(&y[..np], base_acc, &mut dy[..np])?;
        } else {
            sig.push_force(t);
            self.plant
                .derivative_forced(&y[..np], base_acc, &sig.force, &mut dy[..np])?;
        }
        Ok((u, a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::XynrError;
    use crate::maps::generic::Generic;
    use crate::plan::planner::Plan;
    use crate::sim::simulate::{track, track_with, Sample, TrackConfig};
    use std::f64::consts::FRAC_PI_2;

    /// The paper's tracking run with gravity (scenarios/paper-tracking-gravity.toml: its robot,
    /// its 1 m move in 10 s, its start 10 cm off the path, poles at −2) on a 10 ms grid.
    fn paper_tracking() -> (Robot, Plan, Vec<f64>, TrackConfig) {
        let robot = Robot::paper(9.81);
        let at_rest = |x0: f64| {
            let mut s = vec![0.0; Layout::new(2).extended_len()];
            s[..4].copy_from_slice(&[x0, 1.0, FRAC_PI_2, FRAC_PI_2]);
            s[Layout::new(2).zeta_at(0)] = 9.81;
            s
        };
        let plan = Plan::new(&mut Generic::new(&robot).unwrap(), &at_rest(1.0), &at_rest(2.0), 10.0).unwrap();
        (robot, plan, at_rest(0.9), TrackConfig::new(0.01, vec![-2.0]))
    }

    fn samples(
        (robot, plan, start, cfg): &(Robot, Plan, Vec<f64>, TrackConfig),
        p: Option<&Perturbation>,
    ) -> std::result::Result<Vec<Sample>, XynrError> {
        let mut v = Vec::new();
        track_with(robot, plan, start, cfg, p, |s| {
            v.push(s.clone());
            Ok(())
        })?;
        Ok(v)
    }

    /// Every hook at its zero perturbation, on the perturbed path, gives the nominal run bit for bit.
    #[test]
    fn zero_perturbations_reproduce_the_nominal_loop_exactly() {
        let run = paper_tracking();
        let (robot, plan, start, cfg) = &run;
        let mut nominal = Vec::new();
        track(robot, plan, start, cfg, |s| {
            nominal.push(s.clone());
            Ok(())
        })
        .unwrap();
        let links = robot.links().to_vec();
        let zero_pulse = Pulse {
            joint: 1,
            centre: 3.0,
            width: 0.7,
            amplitude: 0.0,
        };
        let cases = [
            Perturbation::default(),
            Perturbation {
                plant: Some((links.clone(), robot.l().to_vec())),
                ..Perturbation::default()
            },
            Perturbation {
                noise_sigma: 0.0,
                noise_seed: 99,
                ..Perturbation::default()
            },
            Perturbation {
                pushes: vec![zero_pulse],
                ..Perturbation::default()
            },
        ];
        for p in &cases {
            let got = samples(&run, Some(p)).unwrap();
            assert_eq!(got.len(), nominal.len());
            assert!(got == nominal, "{p:?} changed the run");
        }
        // and a real perturbation does change it
        let p = Perturbation {
            lag: 0.01,
            ..Perturbation::default()
        };
        let got = samples(&run, Some(&p)).unwrap();
        assert!(got != nominal);
    }

    /// The logged command is the applied one. A sampled controller (period 50 ms, rows every
    /// 10 ms) holds a between samples, so rows inside one period carry the same a and u, and
    /// the first row after a sample instant a new one (the adaptive rows used to log the
    /// controller's output on the true state instead, which changes at every row).
    #[test]
    fn rows_log_the_command_the_plant_gets() {
        // (a perturbed loop is always adaptive: it restarts at every sample)
        let held = samples(
            &paper_tracking(),
            Some(&Perturbation {
                period: 0.05,
                ..Perturbation::default()
            }),
        )
        .unwrap();
        for (i, w) in held.windows(2).enumerate().take(400) {
            // rows i and i + 1 share a sample unless row i sits on a sample instant: a row at a
            // break logs the command held up to it (the left limit), the next row the new one
            let same = i == 0 || i % 5 != 0;
            assert_eq!(
                w[0].a == w[1].a && w[0].u == w[1].u,
                same,
                "rows at t = {} and {}: a {:?} then {:?}",
                w[0].t,
                w[1].t,
                w[0].a,
                w[1].a
            );
        }
    }

    #[test]
    fn draws_are_standard_gaussian_and_depend_on_their_indices_only() {
        let n = 20000;
        let z: Vec<f64> = (0..n).map(|k| gauss(7, k, 3)).collect();
        let mean = z.iter().sum::<f64>() / n as f64;
        let var = z.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
        // 4 standard errors of the mean and of the variance
        assert!(mean.abs() < 4.0 / (n as f64).sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt(), "variance {var}");
        assert_eq!(gauss(7, 5, 3), gauss(7, 5, 3));
        assert_ne!(gauss(7, 5, 3), gauss(8, 5, 3));
        assert_ne!(gauss(7, 5, 3), gauss(7, 5, 2));
    }

    #[test]
    fn pulse_has_its_width_at_half_maximum() {
        let p = Pulse {
            joint: 0,
            centre: 2.0,
            width: 0.8,
            amplitude: 3.0,
        };
        approx::assert_relative_eq!(p.torque(2.0), 3.0);
        approx::assert_relative_eq!(p.torque(2.4), 1.5, max_relative = 1e-12);
        approx::assert_relative_eq!(p.torque(1.6), 1.5, max_relative = 1e-12);
    }

    #[test]
    fn bad_perturbations_name_their_field() {
        let mut p = Perturbation {
            delay: -1.0,
            ..Perturbation::default()
        };
        assert!(p.validate(2).unwrap_err().to_string().contains("perturbation.delay"));
        p.delay = 0.0;
        p.pushes.push(Pulse {
            joint: 2,
            centre: 1.0,
            width: 1.0,
            amplitude: 1.0,
        });
        assert!(p.validate(2).unwrap_err().to_string().contains("pushes[0].joint"));
    }
}
