//! Closed-loop tracking (Eqs. 41, 42): linear law on the flat output, the dynamic linearizing
//! controller, and the independent plant of Eq. (10), integrated with error-controlled DOP853
//! (default) or fixed-step RK4, with the designed error dynamics integrated alongside as a
//! self-check.
//!
//! By design u = CP_ref^(K) + Σ_j w_j (CP_ref^(j) − CP^(j)) with K = 2n + 2 and CP^(K) = u, so
//! the CP error e = CP_ref − CP obeys e^(K) + Σ_j w_j e^(j) = 0 per axis. That companion system
//! is solved in closed form, e(t) = exp(A (t − t0)) e(t0), from the actual error jet (reverse
//! map) at t = 0 and after every ζ reset, and propagated along the output grid with one
//! precomputed exp(A·dt). It is exact up to rounding, so the gap between the actual and the
//! modelled error is what the integration got wrong ([`Sample::model_error`]). (Integrating it
//! alongside would double the integrated state for no gain in the check.)

use crate::error::{InputError, MapError, SimError};
use crate::error::{Result, XynrError};
use crate::maps::{select, FlatMaps, Impl};
use crate::maps::{state_jet_len, FlatOutput, TrackStep};
use crate::model::base::unwrap_near;
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::model::state::Layout;
use crate::plan::planner::Plan;
use crate::sim::dop853::{Dop853, Dop853Options};
use crate::sim::error_model::ErrorModel;
use crate::sim::gains::gains_from_poles;
use crate::sim::rk4::Rk4;

// A child module (simulate/perturb.rs), so the perturbed loop can reach `Loop` without widening
// its visibility.
pub(crate) mod perturb;
use perturb::{Perturbation, Signal};

/// When the closed loop counts as "near a singularity" and stops, rather than feed a motor
/// command that grows without bound. Checked on the actual state at every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopLimits {
    /// Stop when any actual |ζ_i^(0)| falls below this (m/s²).
    pub zeta_min: f64,
    /// Stop when any |cos(θ_i − θ_{i+1})| falls below this.
    pub cos_min: f64,
    /// Stop when the commanded |a| exceeds this (m/s²).
    pub accel_max: f64,
}

impl Default for StopLimits {
    fn default() -> Self {
        StopLimits {
            zeta_min: 1e-3,
            cos_min: 1e-3,
            accel_max: 1e5,
        }
    }
}

/// The most fixed steps one closed-loop run may take (a run of 1e8 RK4 steps is already hours).
pub const MAX_STEPS: f64 = 1e8;

/// The adaptive method's step budget per output row (`sim.dt`); see [`SimError::StepBudget`](crate::SimError::StepBudget).
pub(crate) const STEP_BUDGET_PER_ROW: f64 = 100.0;

/// Default relative tolerance of the adaptive integrator (`sim.rtol`): see docs/simulation.md
/// and BENCHMARKS.md for the measurements that set it.
pub const DEFAULT_RTOL: f64 = 1e-10;
/// Default absolute tolerance (`sim.atol`), in the state's units (m, rad, m/s, rad/s, m/s^k).
pub const DEFAULT_ATOL: f64 = 1e-12;

/// How the closed loop is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Fixed-step classical RK4 with step `dt` (`sim.method = "rk4"`).
    Rk4,
    /// DOP853 with step-size control; rows at multiples of `dt` from its dense output
    /// (`sim.method = "adaptive"`, the default). `cp_tol` (m, 0 = off) is error control on the
    /// CP: component i's local error is also accepted up to cp_tol / D_i, where D_i (m per
    /// unit) is how far a unit perturbation of it moves CP_n in the designed closed loop
    /// (`crate::sim::amplification::sensitivities`). Components whose errors the loop does not
    /// carry to the CP (the high controller states at n ≥ 7, whose rate u an f64 state fixes
    /// only to 1e-3 of its scale) then stop shrinking the step to their rounding.
    Adaptive { rtol: f64, atol: f64, cp_tol: f64 },
}

impl Default for Method {
    fn default() -> Self {
        Method::Adaptive {
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
            cp_tol: 0.0,
        }
    }
}

impl Method {
    /// The scenario-file name of the method.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Adaptive { .. } => "adaptive",
        }
    }
}

/// How to run the closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackConfig {
    /// Output grid (s): one sample per multiple of `dt`; also the fixed step of [`Method::Rk4`].
    pub dt: f64,
    /// One pole for all 2n+2, or the full list (all strictly negative).
    pub poles: Vec<f64>,
    /// Section 6 remedy: when |ζ_n^(0)| falls below this, reset it to the nominal value.
    pub zeta_reset: Option<f64>,
    /// Which implementation of the maps and controller runs the loop.
    pub implementation: Impl,
    /// Where the loop stops near a singularity.
    pub limits: StopLimits,
    /// Integrator.
    pub method: Method,
}

impl TrackConfig {
    /// Grid `dt`, poles, no ζ reset, generated code where shipped, default stop limits, adaptive
    /// integration at the default tolerances.
    pub fn new(dt: f64, poles: Vec<f64>) -> Self {
        TrackConfig {
            dt,
            poles,
            zeta_reset: None,
            implementation: Impl::Auto,
            limits: StopLimits::default(),
            method: Method::default(),
        }
    }
}

/// One logged instant of the closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub t: f64,
    /// Plant state (x0, y0, θ, ẋ0, ẏ0, θ̇), angles continuous.
    pub plant: Vec<f64>,
    /// Controller states ζ_n^(0..2n−1).
    pub zeta: Vec<f64>,
    /// Applied (a_x, a_y) and new input (u_x, u_y).
    pub a: [f64; 2],
    pub u: [f64; 2],
    /// Actual and planned CP_n.
    pub cp: [f64; 2],
    pub cp_ref: [f64; 2],
    /// Nominal q = (x0, y0, θ) (angles unwrapped along the run) and nominal ζ^(0..2n−1).
    pub q_ref: Vec<f64>,
    pub zeta_ref: Vec<f64>,
    /// Nominal LRAP accelerations ζ_i^(0).
    pub lrap_ref: Vec<f64>,
    /// Nominal (a_x, a_y).
    pub a_ref: [f64; 2],
    /// The nominal flat map at t as the maps return it (angles in (-π, π], the rates, the
    /// base acceleration): what `q_ref`, `zeta_ref`, `lrap_ref` and `a_ref` are read from, kept
    /// whole so that a row's nominal torques need no second flat map.
    pub nominal: FlatOutput,
    /// The designed error dynamics' CP error (x, y) at t: what `cp_ref − cp` would be if the
    /// integration were exact.
    pub model_error: [f64; 2],
}

/// The tracking law and its workspace.
struct Loop<'a> {
    plan: &'a Plan,
    maps: Box<dyn FlatMaps>,
    /// The actual CP_n jet, u and the controller's output of the last right-hand side.
    step: TrackStep,
    plant: ChainPlant,
    gains: Vec<f64>,
    g0: f64,
    n: usize,
    refj: [Vec<f64>; 2],
    /// Time `refj` was evaluated at: RK4 asks for t + h/2 twice and the logging for t again.
    refj_t: f64,
    /// The perturbed signal path of `xynr robust` ([`perturb`]); `None` on the nominal loop.
    signal: Option<Box<Signal>>,
    /// The command a = (ẍ0, ÿ0 + g0) the last right-hand side applied to the plant: the
    /// controller's output on the nominal loop, the held or lagged one on a perturbed loop.
    applied: [f64; 2],
    /// A derivative buffer for the rows of a perturbed loop, which go through its right-hand side.
    row_dy: Vec<f64>,
    /// (u, a) of the last [`Loop::outputs`]: what a row logs.
    row: ([f64; 2], [f64; 2]),
}

impl<'a> Loop<'a> {
    /// The loop of `robot`'s controller on `plant` (the robot's own, or a perturbed one).
    fn new(robot: &Robot, plant: ChainPlant, plan: &'a Plan, gains: Vec<f64>, implementation: Impl) -> Result<Self> {
        let n = robot.n();
        let k = state_jet_len(n);
        Ok(Loop {
            plan,
            maps: select(robot, implementation)?,
            step: TrackStep::new(n),
            plant,
            gains,
            g0: robot.g0(),
            n,
            refj: [vec![0.0; k + 1], vec![0.0; k + 1]],
            refj_t: f64::NAN,
            signal: None,
            applied: [0.0; 2],
            row_dy: Vec::new(),
            row: ([0.0; 2], [0.0; 2]),
        })
    }

    /// u = CP_d^[2n+2] + Σ w_j (CP_d^[j] − CP^[j]) per axis, and the controller's output, in
    /// one fused call of the maps (reverse map, tracking law, controller).
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<([f64; 2], [f64; 2])> {
        if self.signal.is_some() {
            let (u, a) = self.rhs_perturbed(t, y, dy)?;
            self.applied = a;
            return Ok((u, a));
        }
        let n = self.n;
        self.reference_at(t);
        self.maps
            .track_step_into(y, [&self.refj[0], &self.refj[1]], &self.gains, &mut self.step)?;
        let np = Layout::new(n).plant_len();
        let (u, a) = (self.step.u, self.step.a);
        self.plant.derivative(&y[..np], [a[0], a[1] - self.g0], &mut dy[..np])?;
        dy[np..].copy_from_slice(&self.step.zeta_dot);
        self.applied = a;
        Ok((u, a))
    }

    /// What a logged row needs from (t, y): the reverse map, u and the command, without the
    /// plant's derivative on the nominal loop (the row does not step). A perturbed loop's row
    /// goes through its right-hand side, so that the logged and checked command is the one the
    /// plant gets (held, delayed, noisy or lagged), not the controller's on the true state.
    fn outputs(&mut self, t: f64, y: &[f64]) -> Result<([f64; 2], [f64; 2])> {
        let applied = if self.signal.is_some() {
            let mut dy = std::mem::take(&mut self.row_dy);
            dy.resize(y.len(), 0.0);
            let r = self.rhs(t, y, &mut dy);
            self.row_dy = dy;
            Some(r?)
        } else {
            None
        };
        self.reference_at(t);
        // the true state (a lagging actuator's two states follow it): the row's CP jet
        self.maps.track_step_into(
            &y[..Layout::new(self.n).extended_len()],
            [&self.refj[0], &self.refj[1]],
            &self.gains,
            &mut self.step,
        )?;
        self.row = applied.unwrap_or((self.step.u, self.step.a));
        Ok(self.row)
    }

    /// The plan's jet at t into `refj`, unless it already holds the jet at t. Same time up to
    /// rounding counts: RK4's last stage lands on t + h, which the next step calls (s + 1)·h; the
    /// two differ by an ulp at most, far below any step.
    fn reference_at(&mut self, t: f64) {
        if (t - self.refj_t).abs() > 8.0 * f64::EPSILON * t.abs() || self.refj_t.is_nan() {
            self.load_reference(t);
        }
    }

    /// The plan's jet at t into `refj`, unconditionally.
    fn load_reference(&mut self, t: f64) {
        let [rx, ry] = &mut self.refj;
        self.plan.jet_at(t, rx, ry);
        self.refj_t = t;
    }

    /// The actual error jet CP_ref^(j) − CP^(j), j < K, of the last right-hand side.
    fn error_jet(&self) -> [Vec<f64>; 2] {
        let k = self.gains.len();
        [0, 1].map(|axis| (0..k).map(|j| self.refj[axis][j] - self.step.cp[axis][j]).collect())
    }
}

/// The closed loop's right-hand side on its own (tracking law, controller and plant, as
/// [`track`] integrates it; no perturbation) without the rows, the watch or the self-check: for running other
/// integrators on the same problem (`cargo run --release -p runtime --example integrators`).
pub struct ClosedLoopRhs<'a> {
    control: Loop<'a>,
}

impl<'a> ClosedLoopRhs<'a> {
    /// The right-hand side of `track` for this robot, plan, poles and implementation.
    pub fn new(robot: &Robot, plan: &'a Plan, poles: &[f64], implementation: Impl) -> Result<Self> {
        let gains = gains_from_poles(poles, state_jet_len(robot.n()))?;
        Ok(ClosedLoopRhs {
            control: Loop::new(robot, ChainPlant::from_robot(robot), plan, gains, implementation)?,
        })
    }

    /// dy = f(t, y) for the extended state (plant 2n + 4, controller 2n); `Err` where the maps
    /// are singular.
    pub fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        let len = Layout::new(self.control.n).extended_len();
        crate::validate::check_len("closed-loop state", len, y.len())?;
        crate::validate::check_len("closed-loop derivative", len, dy.len())?;
        self.control.rhs(t, y, dy).map(|_| ())
    }
}

/// Stops the loop near a singularity: small LRAP accelerations, near-orthogonal links, or a
/// runaway command.
fn check_limits(
    watch: &mut crate::maps::generic::Generic,
    lrap: &mut [f64],
    y: &[f64],
    a: [f64; 2],
    lim: &StopLimits,
) -> Result<()> {
    let n = watch.n();
    for i in 0..n.saturating_sub(1) {
        let k = Layout::new(n).theta_at(i + 1);
        let cos = (y[k] - y[k + 1]).cos();
        if cos.abs() < lim.cos_min {
            return Err(MapError::OrthogonalLinks { link: i + 1, cos }.into());
        }
    }
    watch.lrap_of_state_into(&y[..Layout::new(n).extended_len()], lrap)?;
    for (i, &z) in lrap.iter().enumerate().rev() {
        if z.abs() < lim.zeta_min {
            return Err(MapError::LrapSingular { link: i + 1, value: z }.into());
        }
    }
    let mag = a[0].hypot(a[1]);
    if !(mag <= lim.accel_max) {
        return Err(SimError::AccelerationLimit {
            value: mag,
            limit: lim.accel_max,
        }
        .into());
    }
    Ok(())
}

/// What the state looks like when the step size collapses: the smallest LRAP acceleration and
/// the smallest pivot |cos(θ_i − θ_{i+1})|, the two denominators that blow the dynamics up.
fn collapse_cause(watch: &mut crate::maps::generic::Generic, lrap: &mut [f64], y: &[f64]) -> String {
    let n = watch.n();
    let mut parts = Vec::new();
    if watch
        .lrap_of_state_into(&y[..Layout::new(n).extended_len()], lrap)
        .is_ok()
    {
        if let Some((i, z)) = lrap.iter().enumerate().min_by(|a, b| a.1.abs().total_cmp(&b.1.abs())) {
            parts.push(format!("smallest LRAP acceleration zeta_{}^(0) = {z:.3e} m/s^2", i + 1));
        }
    } else {
        parts.push("the LRAP accelerations cannot be evaluated (some zeta_i^(0) is zero)".into());
    }
    if let Some((i, c)) = (0..n.saturating_sub(1))
        .map(|i| {
            (
                i,
                (y[Layout::new(n).theta_at(i + 1)] - y[Layout::new(n).theta_at(i + 2)]).cos(),
            )
        })
        .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    {
        parts.push(format!(
            "smallest pivot cos(theta_{} - theta_{}) = {c:.3e}",
            i + 1,
            i + 2
        ));
    }
    parts.join(", ")
}

/// The likely cause of an exhausted step budget. Up to n = 6 a motion far faster than the plan.
/// From n = 7 on, the tracking law itself: its gains w_j (up to 9e6 for 16 poles at −2) make u
/// depend so strongly on the state that one unit in the last place of θ_1 moves u by 8e-4 of its
/// scale at n = 7 and 1e-2 at n = 8 (`examples/tracking_noise.rs`, BENCHMARKS.md "Large n"): the
/// stages of one step see commands that differ by that much, and no step size resolves it.
fn budget_hint(n: usize) -> &'static str {
    if n >= 7 {
        "Likely cause: with 7 or more passive links an f64 state does not determine the command u to this tolerance (with poles at -2 one unit in the last place of an angle moves u by about 1e-3 of its scale at n = 7, 1e-2 at n = 8), so the step control chases rounding, not the motion; use method = \"rk4\" with a sim.dt that resolves the poles, and poles fast enough that `xynr check`'s rounding floor is below 1e-8 m (-20 for a chain of 0.3 m rods at n = 8 to 12, with dt = 0.002)"
    } else {
        "Likely cause: a motion far faster than the plan (degenerate link lengths, or a zeta_i^(0) near zero), or poles faster than the default -2, whose gains make the command u noisy at the tolerance; check the robot, raise sim.stop_zeta, loosen sim.rtol, or with fast track.poles set sim.cp_tol = 1e-8 (error control on the CP; \"auto\", the default, turns it on where it predicts u's noise needs it)"
    }
}

/// Logging: the nominal state at a grid time and the sample handed to the sink.
struct Logger {
    refmaps: Box<dyn FlatMaps>,
    model: ErrorModel,
    sample: Sample,
    first: bool,
}

impl Logger {
    /// Fills the sample from the last right-hand side of `control` (evaluated at (t, y)) and hands it on.
    fn emit(
        &mut self,
        control: &Loop,
        t: f64,
        y: &[f64],
        u: [f64; 2],
        a: [f64; 2],
        sink: &mut dyn FnMut(&Sample) -> Result<()>,
    ) -> Result<()> {
        let n = control.n;
        // the loop just evaluated the plan's jet at t: the nominal state is its flat map
        let s = &mut self.sample;
        self.refmaps
            .flat_map_into(control.plan.sigma(), &control.refj[0], &control.refj[1], &mut s.nominal)?;
        for i in 0..n + 2 {
            // angles continue the previous sample's turn (the first one the actual angles')
            let prev = if self.first { y[i] } else { s.q_ref[i] };
            s.q_ref[i] = if i >= 2 {
                unwrap_near(s.nominal.q[i], prev)
            } else {
                s.nominal.q[i]
            };
        }
        self.first = false;
        s.t = t;
        s.plant.copy_from_slice(&y[Layout::new(n).plant()]);
        s.zeta.copy_from_slice(&y[Layout::new(n).zeta()]);
        s.a = a;
        s.u = u;
        s.cp = [control.step.cp[0][0], control.step.cp[1][0]];
        s.cp_ref = [control.refj[0][0], control.refj[1][0]];
        s.zeta_ref.copy_from_slice(&s.nominal.zeta[..2 * n]);
        s.lrap_ref.copy_from_slice(&s.nominal.lrap);
        s.a_ref = s.nominal.a;
        self.model.advance_to(t);
        s.model_error = self.model.position();
        crate::validate::check_output("error-dynamics model", &s.model_error)?;
        sink(s)
    }
}

/// Section 6: ζ_n^(0) reset away from zero, keeping the nominal sign.
fn reset_value(nominal_zeta0: f64, threshold: f64) -> f64 {
    nominal_zeta0.signum() * threshold.max(nominal_zeta0.abs())
}

/// Runs the closed loop from `start` (plant state 2n+4 and controller state 2n) over the plan,
/// calling `sink` at every multiple of `cfg.dt` from t = 0 to t = T. On a singularity it stops
/// with [`SimError::SimulationStopped`](crate::SimError::SimulationStopped) at that time (located inside the step for the adaptive
/// method); every sample before it has reached `sink`. Returns the number of samples.
pub fn track(
    robot: &Robot,
    plan: &Plan,
    start: &[f64],
    cfg: &TrackConfig,
    sink: impl FnMut(&Sample) -> Result<()>,
) -> Result<usize> {
    track_with(robot, plan, start, cfg, None, sink)
}

/// [`track`] with the simulated plant and the signal path perturbed as `perturbation` says
/// (see `perturb`); the controller keeps `robot`. The samples report the true state and the
/// controller's output on it. Needs the adaptive method (the perturbed loop restarts the
/// integrator at the signal's jumps).
pub fn track_with(
    robot: &Robot,
    plan: &Plan,
    start: &[f64],
    cfg: &TrackConfig,
    perturbation: Option<&Perturbation>,
    mut sink: impl FnMut(&Sample) -> Result<()>,
) -> Result<usize> {
    let n = robot.n();
    if let Some(p) = perturbation {
        p.validate(n)?;
        if cfg.method == Method::Rk4 {
            return Err(InputError::InvalidParameter { field: "sim.method".into(), message: "a perturbed closed loop needs method = \"adaptive\" (it restarts the integrator at each sample and noise draw); remove method = \"rk4\"".into() }.into());
        }
    }
    if !(cfg.dt.is_finite() && cfg.dt > 0.0) {
        return Err(InputError::InvalidParameter {
            field: "sim.dt".into(),
            message: format!("must be a positive step in seconds, got {}", cfg.dt),
        }
        .into());
    }
    crate::validate::check_input("closed-loop start state", n, start, crate::maps::state_len(n))?;
    let k = state_jet_len(n);
    let gains = gains_from_poles(&cfg.poles, k)?;
    let plant = match perturbation {
        Some(p) => p.plant(robot)?,
        None => ChainPlant::from_robot(robot),
    };
    let signal = match perturbation {
        Some(p) => Some(Box::new(Signal::with_hold(
            p,
            n,
            cfg.dt,
            ChainPlant::from_robot(robot),
            plant.clone(),
        )?)),
        None => None,
    };
    let mut control = Loop::new(robot, plant, plan, gains, cfg.implementation)?;
    control.signal = signal;
    let h_grid = plan.duration() / ((plan.duration() / cfg.dt).round().max(1.0));
    let mut log = Logger {
        model: ErrorModel::new(&control.gains, h_grid)?,
        refmaps: select(robot, cfg.implementation)?,
        sample: Sample {
            t: 0.0,
            plant: vec![0.0; Layout::new(n).plant_len()],
            zeta: vec![0.0; 2 * n],
            a: [0.0; 2],
            u: [0.0; 2],
            cp: [0.0; 2],
            cp_ref: [0.0; 2],
            q_ref: vec![0.0; Layout::new(n).q_len()],
            zeta_ref: vec![0.0; 2 * n],
            lrap_ref: vec![0.0; n],
            a_ref: [0.0; 2],
            nominal: FlatOutput::new(n),
            model_error: [0.0; 2],
        },
        first: true,
    };
    // The singularity watch uses the generic maps: they report every LRAP acceleration.
    let mut watch = crate::maps::generic::Generic::new(robot)?;
    let steps_f = (plan.duration() / cfg.dt).round().max(1.0);
    if !(steps_f <= MAX_STEPS) {
        return Err(InputError::InvalidParameter {
            field: "sim.dt".into(),
            message: format!(
                "{steps_f:e} steps of {} s over {} s is more than {MAX_STEPS:e}; use a larger dt or a shorter duration",
                cfg.dt,
                plan.duration()
            ),
        }
        .into());
    }
    let steps = steps_f as usize;
    let grid = |s: usize| {
        if s == steps {
            plan.duration()
        } else {
            s as f64 * (plan.duration() / steps as f64)
        }
    };
    // integrated state: plant and controller ζ
    let mut y = start.to_vec();
    control.start_signal(&mut y).map_err(stopped(0.0))?;
    let mut dy = vec![0.0; y.len()];
    let (u, a) = control.rhs(0.0, &y, &mut dy).map_err(stopped(0.0))?;
    // dy is RK4's first stage; the row and the model start from the true state's CP jet
    let (u, a) = if control.signal.is_some() {
        control.outputs(0.0, &y).map_err(stopped(0.0))?
    } else {
        (u, a)
    };
    log.model.reset(0.0, control.error_jet());
    let mut lrap_buf = vec![0.0; n];
    log.emit(&control, 0.0, &y, u, a, &mut sink).map_err(stopped(0.0))?;
    check_limits(&mut watch, &mut lrap_buf, &y, a, &cfg.limits).map_err(stopped(0.0))?;
    let mut runner = Runner {
        control,
        log,
        watch,
        lrap: lrap_buf,
        cfg,
        dy,
        robot,
    };
    match cfg.method {
        Method::Rk4 => runner.run_rk4(y, steps, &grid, &mut sink)?,
        Method::Adaptive { rtol, atol, cp_tol } => {
            runner.run_adaptive(y, steps, &grid, [rtol, atol, cp_tol], &mut sink)?
        }
    }
    Ok(steps + 1)
}

/// What a check point found.
enum Event {
    /// |ζ_n^(0)| fell below `track.zeta_reset`.
    Reset,
    /// A stop condition (or a right-hand side that fails there).
    Stop(XynrError),
}

/// The error of a run stopped at `time` by `source`: every stop of the loop is reported so.
fn stopped(time: f64) -> impl FnOnce(XynrError) -> XynrError {
    move |source| {
        SimError::SimulationStopped {
            time,
            source: Box::new(source),
        }
        .into()
    }
}

/// The closed loop with its watch and logger, driven by one of the two integrators.
struct Runner<'a, 'p> {
    control: Loop<'p>,
    log: Logger,
    /// The singularity watch (the generic maps: they report every LRAP acceleration).
    watch: crate::maps::generic::Generic,
    lrap: Vec<f64>,
    cfg: &'a TrackConfig,
    dy: Vec<f64>,
    robot: &'a Robot,
}

/// Where an adaptive run is: the integrator, the state at the last check point or row, and
/// the output grid.
struct AdaptiveRun<'g> {
    integrator: Dop853,
    /// The dense output at the point being checked or logged.
    point: Vec<f64>,
    /// The next grid row to log.
    next: usize,
    /// Steps taken before the last restart (a restart resets the integrator's counters).
    prior: usize,
    /// Grid rows 0..=steps at `grid(s)`, ending at `t_end`.
    steps: usize,
    grid: &'g dyn Fn(usize) -> f64,
    t_end: f64,
}

impl Runner<'_, '_> {
    /// Right-hand side at (t, y) for logging and checks; `Err` when the state is singular.
    fn eval(&mut self, t: f64, y: &[f64]) -> Result<([f64; 2], [f64; 2])> {
        self.control.rhs(t, y, &mut self.dy)
    }

    /// The checks of one point: ζ reset first (it acts before the stop threshold), then the stops.
    /// `full = false` checks only the command limit (and that the right-hand side exists): for
    /// rows inside a step whose end passed the full watch.
    fn event_at(&mut self, t: f64, y: &[f64], full: bool) -> Option<Event> {
        // the row outputs only (see [`Loop::outputs`])
        let (_, a) = match self.control.outputs(t, y) {
            Ok(v) => v,
            Err(e) => return Some(Event::Stop(e)),
        };
        if let Some(th) = self.cfg.zeta_reset {
            if y[Layout::new(self.control.n).zeta_at(0)].abs() < th {
                return Some(Event::Reset);
            }
        }
        if !full {
            let lim = &self.cfg.limits;
            let mag = a[0].hypot(a[1]);
            return if mag <= lim.accel_max {
                None
            } else {
                Some(Event::Stop(
                    SimError::AccelerationLimit {
                        value: mag,
                        limit: lim.accel_max,
                    }
                    .into(),
                ))
            };
        }
        check_limits(&mut self.watch, &mut self.lrap, y, a, &self.cfg.limits)
            .err()
            .map(Event::Stop)
    }

    /// Applies the ζ reset to `y` at t and restarts the error model from the new actual error jet.
    fn apply_reset(&mut self, t: f64, y: &mut [f64]) -> Result<()> {
        let th = self.cfg.zeta_reset.unwrap_or(0.0);
        let control = &mut self.control;
        control.load_reference(t);
        self.log.refmaps.flat_map_into(
            control.plan.sigma(),
            &control.refj[0],
            &control.refj[1],
            &mut self.log.sample.nominal,
        )?;
        y[Layout::new(control.n).zeta_at(0)] = reset_value(self.log.sample.nominal.zeta[0], th);
        control.rhs(t, y, &mut self.dy)?;
        // the model continues to t, then restarts from the new actual error jet
        self.log.model.advance_to(t);
        self.log.model.reset(t, control.error_jet());
        Ok(())
    }

    fn run_rk4(
        &mut self,
        mut y: Vec<f64>,
        steps: usize,
        grid: &dyn Fn(usize) -> f64,
        sink: &mut dyn FnMut(&Sample) -> Result<()>,
    ) -> Result<()> {
        let mut rk = Rk4::new(y.len());
        let mut first_stage = self.dy.clone();
        for s in 0..steps {
            let (t, t1) = (grid(s), grid(s + 1));
            // the last evaluation (the check or the log at t) left f(t, y) in dy: RK4's first stage
            first_stage.copy_from_slice(&self.dy);
            let control = &mut self.control;
            rk.step_with_first(
                |tt, yy, dd| control.rhs(tt, yy, dd).map(|_| ()),
                t,
                &mut y,
                &first_stage,
                t1 - t,
            )
            .map_err(stopped(t))?;
            if let Some(th) = self.cfg.zeta_reset {
                if y[Layout::new(self.control.n).zeta_at(0)].abs() < th {
                    self.apply_reset(t1, &mut y).map_err(stopped(t1))?;
                }
            }
            let (u, a) = self.eval(t1, &y).map_err(stopped(t1))?;
            self.log.emit(&self.control, t1, &y, u, a, sink).map_err(stopped(t1))?;
            check_limits(&mut self.watch, &mut self.lrap, &y, a, &self.cfg.limits).map_err(stopped(t1))?;
        }
        Ok(())
    }

    /// The adaptive method: steps of DOP853 (landing on the perturbed signal's breaks), the grid
    /// rows inside each from its dense output, the first event located by bisection, then the
    /// event's consequence (a stop, or a ζ reset and a restart).
    fn run_adaptive(
        &mut self,
        y: Vec<f64>,
        steps: usize,
        grid: &dyn Fn(usize) -> f64,
        tolerances: [f64; 3],
        sink: &mut dyn FnMut(&Sample) -> Result<()>,
    ) -> Result<()> {
        let mut run = self.start_adaptive(y, steps, grid, tolerances)?;
        // A smooth closed loop needs about one step per output row or fewer (1.6 per row on the
        // near-singular n = 3 plan); far more means a motion the plan does not have.
        let budget = STEP_BUDGET_PER_ROW * (steps as f64 + 10.0);
        while run.next <= steps {
            self.check_budget(&run, budget)?;
            let t_start = run.integrator.t();
            // a perturbed signal jumps at its breaks: the step lands on the next one
            let t_stop = self
                .control
                .signal
                .as_ref()
                .map_or(run.t_end, |s| s.next_break(t_start).min(run.t_end));
            self.step(&mut run.integrator, t_stop)?;
            self.record(&run.integrator);
            let event = self.rows_of_step(&mut run, t_start, sink)?;
            self.after_step(&mut run, t_stop, event, sink)?;
        }
        Ok(())
    }

    /// The integrator for `[rtol, atol, cp_tol]` (with the CP error control's per-component
    /// floors when cp_tol > 0), started at (0, y).
    fn start_adaptive<'g>(
        &mut self,
        y: Vec<f64>,
        steps: usize,
        grid: &'g dyn Fn(usize) -> f64,
        [rtol, atol, cp_tol]: [f64; 3],
    ) -> Result<AdaptiveRun<'g>> {
        let t_end = grid(steps);
        let max_step = self.control.signal.as_ref().map_or(f64::INFINITY, |s| s.max_step());
        let opts = Dop853Options {
            rtol,
            atol,
            min_step: 1e-12 * t_end.max(1.0),
            max_step,
        };
        let mut integrator = Dop853::new(y.len(), opts)?;
        if cp_tol > 0.0 {
            let sens = crate::sim::amplification::sensitivities(self.robot, self.control.plan, &self.cfg.poles)?;
            // a component the CP does not feel at all gets no floor beyond f64's range
            let mut floor: Vec<f64> = sens.iter().map(|d| (cp_tol / d).min(f64::MAX)).collect();
            // a perturbed loop appends its own states (an actuator lag's filter) after the
            // extended state; the sensitivities do not cover them, so they keep the plain scale
            floor.resize(y.len(), 0.0);
            integrator.set_floor(Some(floor))?;
        }
        let mut run = AdaptiveRun {
            integrator,
            point: y,
            next: 1,
            prior: 0,
            steps,
            grid,
            t_end,
        };
        self.restart(&mut run, 0.0)?;
        self.record(&run.integrator);
        Ok(run)
    }

    /// (Re)starts the integrator at (t, `run.point`) towards the end: at the start, after a
    /// break of the perturbed signal and after a ζ reset, so that no stage straddles a jump.
    fn restart(&mut self, run: &mut AdaptiveRun, t: f64) -> Result<()> {
        let stats = run.integrator.stats();
        run.prior += stats.accepted + stats.rejected;
        let control = &mut self.control;
        run.integrator
            .start(
                &mut |t, y, dy| control.rhs(t, y, dy).map(|_| ()),
                t,
                &run.point,
                run.t_end - t,
            )
            .map_err(stopped(t))
    }

    /// Refuses to go on past the step budget, naming the state's likely cause.
    fn check_budget(&mut self, run: &AdaptiveRun, budget: f64) -> Result<()> {
        let stats = run.integrator.stats();
        let taken = run.prior + stats.accepted + stats.rejected;
        if taken as f64 <= budget {
            return Ok(());
        }
        let cause = format!(
            "{}. {}",
            collapse_cause(&mut self.watch, &mut self.lrap, run.integrator.y()),
            budget_hint(self.control.n)
        );
        let budget = SimError::StepBudget {
            steps: taken,
            per_row: STEP_BUDGET_PER_ROW,
            cause,
        };
        Err(stopped(run.integrator.t())(budget.into()))
    }

    /// One step towards `t_stop`; a collapsed step size is reported with the state's likely cause.
    fn step(&mut self, integrator: &mut Dop853, t_stop: f64) -> Result<()> {
        let t_start = integrator.t();
        let control = &mut self.control;
        let Err(e) = integrator.step(&mut |t, y, dy| control.rhs(t, y, dy).map(|_| ()), t_stop) else {
            return Ok(());
        };
        let cause = collapse_cause(&mut self.watch, &mut self.lrap, integrator.y());
        let source = match e {
            XynrError::Sim(SimError::StepSizeUnderflow { h, h_min, reason, .. }) => SimError::StepSizeCollapsed {
                h,
                h_min,
                cause,
                last_failure: reason,
            }
            .into(),
            other => other,
        };
        Err(stopped(t_start)(source))
    }

    /// The dense output at `t` into `out`; a right-hand side that fails stops the run at `at`.
    fn dense(&mut self, integrator: &mut Dop853, t: f64, out: &mut [f64], at: f64) -> Result<()> {
        let control = &mut self.control;
        integrator
            .dense(&mut |t, y, dy| control.rhs(t, y, dy).map(|_| ()), t, out)
            .map_err(stopped(at))
    }

    /// The full watch at the step's end, with the integrator's own last right-hand side (FSAL:
    /// it was at (t, y) and left the command in the loop).
    fn end_event(&mut self, integrator: &Dop853) -> Option<Event> {
        let y = integrator.y();
        match self.cfg.zeta_reset {
            Some(th) if y[Layout::new(self.control.n).zeta_at(0)].abs() < th => Some(Event::Reset),
            _ => check_limits(
                &mut self.watch,
                &mut self.lrap,
                y,
                self.control.applied,
                &self.cfg.limits,
            )
            .err()
            .map(Event::Stop),
        }
    }

    /// The rows of the step just taken: its end's watch first, then the grid times inside the
    /// step in order, each from the dense output, logged while no event is found. The first
    /// failing point is bisected against the last good one; returns that event and its time.
    fn rows_of_step(
        &mut self,
        run: &mut AdaptiveRun,
        t_start: f64,
        sink: &mut dyn FnMut(&Sample) -> Result<()>,
    ) -> Result<Option<(f64, Event)>> {
        let t_new = run.integrator.t();
        let mut end_event = self.end_event(&run.integrator);
        let mut t_ok = t_start;
        loop {
            let s = run.next;
            let (tc, is_grid) = if s <= run.steps && (run.grid)(s) <= t_new {
                ((run.grid)(s), true)
            } else {
                (t_new, false)
            };
            self.dense(&mut run.integrator, tc, &mut run.point, t_start)?;
            let found = if is_grid {
                let full = end_event.is_some();
                self.event_at(tc, &run.point, full)
            } else {
                end_event.take()
            };
            match found {
                None if is_grid => {
                    let (u, a) = self.control.row;
                    self.log
                        .emit(&self.control, tc, &run.point, u, a, sink)
                        .map_err(stopped(tc))?;
                    run.next += 1;
                    t_ok = tc;
                    if tc == t_new {
                        return Ok(None);
                    }
                }
                None => return Ok(None),
                Some(ev) => return self.locate(&mut run.integrator, t_ok, tc, ev, &mut run.point).map(Some),
            }
        }
    }

    /// What follows a step's rows: at a break of the perturbed signal its next sample or draw and
    /// a restart; at a stop the run's error; at a ζ reset the reset, the row at its time if one
    /// falls there, and a restart after the discontinuity.
    fn after_step(
        &mut self,
        run: &mut AdaptiveRun,
        t_stop: f64,
        event: Option<(f64, Event)>,
        sink: &mut dyn FnMut(&Sample) -> Result<()>,
    ) -> Result<()> {
        match event {
            None if t_stop < run.t_end && run.integrator.t() == t_stop => {
                run.point.copy_from_slice(run.integrator.y());
                self.control
                    .signal_break(t_stop, &mut run.point)
                    .map_err(stopped(t_stop))?;
                self.restart(run, t_stop)?;
                self.record(&run.integrator);
            }
            None => {}
            Some((t, Event::Stop(e))) => return Err(stopped(t)(e)),
            Some((t, Event::Reset)) => {
                self.apply_reset(t, &mut run.point).map_err(stopped(t))?;
                if run.next <= run.steps && (run.grid)(run.next) <= t {
                    let (u, a) = self.eval(t, &run.point).map_err(stopped(t))?;
                    let row = (run.grid)(run.next);
                    self.log
                        .emit(&self.control, row, &run.point, u, a, sink)
                        .map_err(stopped(t))?;
                    run.next += 1;
                }
                self.restart(run, t)?;
            }
        }
        Ok(())
    }

    /// Hands the integrator's current point to the perturbed signal's delay history.
    fn record(&mut self, integrator: &Dop853) {
        if let Some(s) = self.control.signal.as_deref_mut() {
            s.record(integrator.t(), integrator.y(), integrator.f_current());
        }
    }

    /// Bisects the dense output between `lo` (no event) and `hi` (event `ev`) to the first time of
    /// the event, to 1e-12 s relative; leaves the state at that time in `point`.
    fn locate(
        &mut self,
        integrator: &mut Dop853,
        mut lo: f64,
        mut hi: f64,
        mut ev: Event,
        point: &mut [f64],
    ) -> Result<(f64, Event)> {
        let mut mid_point = point.to_vec();
        let mut hi_point = point.to_vec();
        for _ in 0..80 {
            if hi - lo <= 1e-12 * hi.abs().max(1.0) {
                break;
            }
            let mid = 0.5 * (lo + hi);
            self.dense(integrator, mid, &mut mid_point, lo)?;
            match self.event_at(mid, &mid_point, true) {
                None => lo = mid,
                Some(e) => {
                    hi = mid;
                    ev = e;
                    hi_point.copy_from_slice(&mid_point);
                }
            }
        }
        point.copy_from_slice(&hi_point);
        Ok((hi, ev))
    }
}
