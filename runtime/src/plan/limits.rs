//! Actuator and safety limits of a plan (`[plan.limits]`, and the joints' ranges
//! `robot.base.limits`), checked continuously by sampling, refining every near-binding peak and
//! bisecting to the first crossing; and the search for the shortest duration that meets them all
//! (`plan.duration = "shortest"`).

use crate::error::{num, InputError, MapError, PlanError};
use crate::error::{Result, XynrError};
use crate::maps::generic::Generic;
use crate::maps::FlatOutput;
use crate::model::arm::{ArmDynamics, ArmInertia};
use crate::model::base::{Base, BaseKind};
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::model::state::Layout;
use crate::plan::planner::{Plan, Via};

/// Bounds on the nominal plan; each is optional.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// max |a|, a = (ẍ0, ÿ0 + g0) (m/s²).
    pub accel: Option<f64>,
    /// max |(ẋ0, ẏ0)| (m/s).
    pub base_speed: Option<f64>,
    /// max |q̇1|, |q̇2| of the actuated joints (rad/s or m/s).
    pub joint_speed: Option<[f64; 2]>,
    /// max |q̈1|, |q̈2| of the actuated joints.
    pub joint_accel: Option<[f64; 2]>,
    /// max |F| of Eq. (3) (N).
    pub force: Option<f64>,
    /// max |τ1|, |τ2|, the whole robot's joint torques (N·m for an R joint, N for a P joint).
    pub torque: Option<TorqueLimit>,
    /// min |ζ_i^(0)| for every link (m/s²).
    pub zeta_margin: Option<f64>,
    /// [min, max] of q1 and q2, the actuated joints (`robot.base.limits`): the joints' ranges,
    /// held along the plan like the bounds above.
    pub joint_range: Option<[[f64; 2]; 2]>,
}

/// `[plan.limits] torque`: the bounds on the joint torques, and the arm whose torques they are
/// (its links' inertia, from `robot.base.joint1` and `joint2`). Without the arm's masses the
/// torques are those of a massless arm, τ = Jᵀ F_chain, as in the CSV's `tau1, tau2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueLimit {
    /// max |τ1|, |τ2|.
    pub max: [f64; 2],
    /// The actuated links' inertia; `None`: a massless arm.
    pub arm: Option<ArmInertia>,
}

/// The quantity one scalar limit bounds. `Display` gives the text that errors, `xynr check`,
/// Python and the figures show (`|a|`, `|dq1|`, `|zeta_2^(0)|`, `q1`, ...); joints and links
/// are counted from 0 here and from 1 in that text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// |a|, a = (ẍ0, ÿ0 + g0).
    Accel,
    /// |(ẋ0, ẏ0)|.
    BaseSpeed,
    /// |q̇_k| of actuated joint k.
    JointSpeed(usize),
    /// |q̈_k| of actuated joint k.
    JointAccel(usize),
    /// |F| of Eq. (3).
    Force,
    /// |τ_k| of actuated joint k.
    Torque(usize),
    /// |ζ_i^(0)| of link i (a lower bound).
    Zeta(usize),
    /// q_k, held in its range `robot.base.limits[k]`.
    Range(usize),
}

impl Quantity {
    /// The name of the limit in `[plan.limits]` (`accel`, `joint_speed`, ...), or
    /// [`RANGE_LIMIT`] for a joint's range.
    pub fn limit(&self) -> &'static str {
        match self {
            Quantity::Accel => "accel",
            Quantity::BaseSpeed => "base_speed",
            Quantity::JointSpeed(_) => "joint_speed",
            Quantity::JointAccel(_) => "joint_accel",
            Quantity::Force => "force",
            Quantity::Torque(_) => "torque",
            Quantity::Zeta(_) => "zeta_margin",
            Quantity::Range(_) => RANGE_LIMIT,
        }
    }

    /// The actuated joint (0 or 1) of a per-joint quantity.
    pub fn joint(&self) -> Option<usize> {
        match *self {
            Quantity::JointSpeed(k) | Quantity::JointAccel(k) | Quantity::Torque(k) | Quantity::Range(k) => Some(k),
            _ => None,
        }
    }
}

impl std::fmt::Display for Quantity {
    /// Pads to the formatter's width like a `str` (`xynr check` aligns its columns on it).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let text = match self {
            Quantity::Accel => "|a|".to_string(),
            Quantity::BaseSpeed => "|(dx0, dy0)|".to_string(),
            Quantity::JointSpeed(k) => format!("|dq{}|", k + 1),
            Quantity::JointAccel(k) => format!("|ddq{}|", k + 1),
            Quantity::Force => "|F|".to_string(),
            Quantity::Torque(k) => format!("|tau{}|", k + 1),
            Quantity::Zeta(i) => format!("|zeta_{}^(0)|", i + 1),
            Quantity::Range(k) => format!("q{}", k + 1),
        };
        f.pad(&text)
    }
}

/// One scalar limit: the quantity it bounds and the bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub quantity: Quantity,
    pub bound: f64,
    /// A joint's range [min, max] (`robot.base.limits[j]`, quantity `q1` or `q2`): the usage is
    /// the distance from the range's middle over its half-width, 1 at either end; `bound` is
    /// the end nearer the peak.
    pub range: Option<[f64; 2]>,
}

impl Channel {
    /// The name of its limit in `[plan.limits]`, or [`RANGE_LIMIT`] ([`Quantity::limit`]).
    pub fn limit(&self) -> &'static str {
        self.quantity.limit()
    }

    /// A lower bound (zeta_margin) rather than an upper one.
    pub fn lower(&self) -> bool {
        matches!(self.quantity, Quantity::Zeta(_))
    }

    /// The scenario field that sets this bound: `plan.limits.accel`, `robot.base.limits[0]`, ...
    pub fn field(&self) -> String {
        match self.quantity {
            Quantity::Range(k) => format!("{RANGE_LIMIT}[{k}]"),
            q => format!("plan.limits.{}", q.limit()),
        }
    }

    /// Usage of the quantity at value `v`: v / bound, bound / v for a margin, and for a range
    /// |2v − min − max| / (max − min).
    fn usage(&self, v: f64) -> f64 {
        match self.range {
            Some([lo, hi]) => (2.0 * v - lo - hi).abs() / (hi - lo),
            None if self.lower() => self.bound / v,
            None => v / self.bound,
        }
    }
}

/// The `limit` of the joint-range channels: the field `robot.base.limits` they come from.
pub const RANGE_LIMIT: &str = "robot.base.limits";

/// The peak usage of one limit along a feasible plan: value / bound (bound / value for the
/// margin), 1 meaning the limit is just met.
#[derive(Debug, Clone, PartialEq)]
pub struct Usage {
    pub channel: Channel,
    /// Peak usage and the time it occurs.
    pub usage: f64,
    pub time: f64,
    /// The quantity's value there.
    pub value: f64,
}

/// A plan that fails [`LimitCheck::check_channels`]: the error, and when a limit is exceeded,
/// its quantity and the value at the peak.
#[derive(Debug)]
pub struct Violation {
    pub error: XynrError,
    pub exceeded: Option<(Quantity, f64)>,
}

/// What the shortest-duration search found.
#[derive(Debug, Clone, PartialEq)]
pub struct Shortest {
    /// T*, the smallest feasible duration found (s).
    pub duration: f64,
    /// The largest infeasible duration below it that the bisection kept (s).
    pub infeasible_below: f64,
    /// Why that duration fails (the error's message).
    pub reason_below: String,
    /// Number of plans the scan and the bisection checked.
    pub plans_checked: usize,
    /// Every limit's peak usage at T*, the active one first.
    pub usage: Vec<Usage>,
}

impl Limits {
    /// True when no bound is given.
    pub fn is_empty(&self) -> bool {
        *self == Limits::default()
    }

    /// The scalar channels, in a fixed order.
    pub fn channels(&self, n: usize) -> Vec<Channel> {
        let mut c = Vec::new();
        let mut up = |quantity, bound| {
            c.push(Channel {
                quantity,
                bound,
                range: None,
            })
        };
        if let Some(b) = self.accel {
            up(Quantity::Accel, b);
        }
        if let Some(b) = self.base_speed {
            up(Quantity::BaseSpeed, b);
        }
        for (bounds, quantity) in [
            (self.joint_speed, Quantity::JointSpeed as fn(usize) -> Quantity),
            (self.joint_accel, Quantity::JointAccel),
        ] {
            for (k, b) in bounds.into_iter().flatten().enumerate() {
                up(quantity(k), b);
            }
        }
        if let Some(b) = self.force {
            up(Quantity::Force, b);
        }
        for (k, b) in self.torque.map(|t| t.max).into_iter().flatten().enumerate() {
            up(Quantity::Torque(k), b);
        }
        if let Some(b) = self.zeta_margin {
            for i in 0..n {
                up(Quantity::Zeta(i), b);
            }
        }
        for (k, r) in self.joint_range.into_iter().flatten().enumerate() {
            c.push(Channel {
                quantity: Quantity::Range(k),
                bound: r[1],
                range: Some(r),
            });
        }
        c
    }
}

/// Everything needed to evaluate the limited quantities along a plan.
pub struct LimitCheck<'a> {
    base: &'a Base,
    /// The whole robot: the chain's reaction F of Eq. (3) and the joint torques.
    dynamics: ArmDynamics,
    channels: Vec<Channel>,
    out: FlatOutput,
    n: usize,
}

impl<'a> LimitCheck<'a> {
    /// Prepares the check of `limits` for `robot` on `base`.
    pub fn new(robot: &Robot, base: &'a Base, limits: &Limits) -> Result<Self> {
        let n = robot.n();
        let arm = limits.torque.and_then(|t| t.arm);
        Ok(LimitCheck {
            base,
            dynamics: ArmDynamics::new(*base, arm, ChainPlant::from_robot(robot))?,
            channels: limits.channels(n),
            out: FlatOutput::new(n),
            n,
        })
    }

    /// The channels this check evaluates.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// Usage (value / bound, or bound / value for a margin) and value of every channel at t.
    fn usage_at(
        &mut self,
        plan: &Plan,
        maps: &mut Generic,
        t: f64,
        usage: &mut [f64],
        values: &mut [f64],
    ) -> Result<()> {
        let n = self.n;
        plan.reference_at(maps, t, &mut self.out)?;
        let o = &self.out;
        let p = [o.q[0], o.q[1]];
        let pd = [o.qd[0], o.qd[1]];
        let needs = |f: fn(&Quantity) -> bool| self.channels.iter().any(|c| f(&c.quantity));
        let needs_torque = needs(|q| matches!(q, Quantity::Torque(_)));
        let needs_force = needs_torque || needs(|q| *q == Quantity::Force);
        let needs_rates = needs(|q| matches!(q, Quantity::JointSpeed(_) | Quantity::JointAccel(_)))
            || (needs_torque && self.dynamics.inertia().is_some());
        let needs_q = needs_rates || needs_torque || needs(|q| matches!(q, Quantity::Range(_)));
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        if needs_q {
            q = self.base.inverse(p)?;
        }
        if needs_rates {
            qd = self.base.inverse_velocity(q, pd)?;
            qdd = self.base.inverse_acceleration(q, qd, o.base_acc)?;
        }
        let mut f = [0.0; 2];
        if needs_force {
            let theta = Layout::new(n).theta();
            f = self.dynamics.chain_force(&o.q[theta.clone()], &o.qd[theta], o.a)?;
        }
        let mut tau = [0.0; 2];
        if needs_torque {
            tau = self.dynamics.torques_with_force(q, qd, o.a, f)?;
        }
        for (k, c) in self.channels.iter().enumerate() {
            let v = match c.quantity {
                Quantity::Accel => o.a[0].hypot(o.a[1]),
                Quantity::BaseSpeed => pd[0].hypot(pd[1]),
                Quantity::JointSpeed(j) => qd[j].abs(),
                Quantity::JointAccel(j) => qdd[j].abs(),
                Quantity::Force => f[0].hypot(f[1]),
                Quantity::Torque(j) => tau[j].abs(),
                Quantity::Zeta(i) => o.lrap[i].abs(),
                Quantity::Range(j) => q[j],
            };
            values[k] = v;
            usage[k] = c.usage(v);
            if usage[k].is_nan() {
                return Err(MapError::Overflow {
                    what: "plan limit usage",
                }
                .into());
            }
        }
        Ok(())
    }

    /// Usage and value of every channel at time t (for figures; `check` is what decides).
    pub fn usage_at_time(&mut self, plan: &Plan, maps: &mut Generic, t: f64) -> Result<(Vec<f64>, Vec<f64>)> {
        let m = self.channels.len();
        let (mut u, mut v) = (vec![0.0; m], vec![0.0; m]);
        self.usage_at(plan, maps, t, &mut u, &mut v)?;
        Ok((u, v))
    }

    fn one(&mut self, plan: &Plan, maps: &mut Generic, t: f64, k: usize) -> (f64, f64) {
        let m = self.channels.len();
        let (mut u, mut v) = (vec![0.0; m], vec![0.0; m]);
        match self.usage_at(plan, maps, t, &mut u, &mut v) {
            Ok(()) => (u[k], v[k]),
            // a singular point inside a bracket counts as a violation there
            Err(_) => (f64::INFINITY, f64::NAN),
        }
    }

    /// Checks every limit along the whole plan. Samples (as the ζ check does), refines each
    /// sampled peak above 90 % of its bound by golden-section search over its two neighbouring
    /// intervals, and when a peak exceeds the bound bisects to the first crossing (to 1e-10 s).
    /// Returns each limit's peak usage, or [`PlanError::LimitViolated`](crate::PlanError::LimitViolated) at the earliest violation.
    pub fn check(&mut self, plan: &Plan, maps: &mut Generic) -> Result<Vec<Usage>> {
        self.check_channels(plan, maps).map_err(|v| v.error)
    }

    /// [`LimitCheck::check`], saying on a violation which channel it was and its value at the
    /// peak (the optimiser tightens that bound).
    pub fn check_channels(&mut self, plan: &Plan, maps: &mut Generic) -> std::result::Result<Vec<Usage>, Violation> {
        let m = self.channels.len();
        if m == 0 {
            return Ok(Vec::new());
        }
        let big_t = plan.duration();
        let samples = plan.scan_samples();
        let dt = big_t / samples as f64;
        let mut u = vec![vec![0.0; m]; samples + 1];
        let mut vals = vec![0.0; m];
        for (s, row) in u.iter_mut().enumerate() {
            let t = if s == samples { big_t } else { s as f64 * dt };
            self.usage_at(plan, maps, t, row, &mut vals).map_err(|e| Violation {
                error: at_time(e, t),
                exceeded: None,
            })?;
        }
        let time = |s: usize| if s >= samples { big_t } else { s as f64 * dt };
        let mut peaks: Vec<Usage> = Vec::with_capacity(m);
        let mut first_violation: Option<Violation> = None;
        let mut first_time = f64::INFINITY;
        for k in 0..m {
            let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
            for s in 0..=samples {
                let here = u[s][k];
                let left = if s > 0 { u[s - 1][k] } else { f64::NEG_INFINITY };
                let right = if s < samples { u[s + 1][k] } else { f64::NEG_INFINITY };
                // a peak, or the first sample of a plateau (refining every plateau sample would
                // cost a golden-section search each while ζ sits at rest)
                if !(here >= right && (here > left || s == 0)) {
                    continue;
                }
                let (mut tp, mut up) = (time(s), here);
                if here > 0.9 {
                    let (lo, hi) = (time(s.saturating_sub(1)), time(s + 1));
                    let (t_ref, u_ref) = self.golden_max(plan, maps, k, lo, hi);
                    if u_ref > up {
                        (tp, up) = (t_ref, u_ref);
                    }
                }
                if up > best.0 {
                    best = (up, tp, self.one(plan, maps, tp, k).1);
                }
                if up > 1.0 {
                    // first crossing of the bound before this peak: from the last sample at or below it
                    let mut j = ((tp / dt).floor() as usize).min(samples);
                    while j > 0 && u[j][k] > 1.0 {
                        j -= 1;
                    }
                    let first = if u[j][k] > 1.0 {
                        time(j)
                    } else {
                        self.bisect(plan, maps, k, time(j), tp)
                    };
                    if first < first_time {
                        first_time = first;
                        let value = self.one(plan, maps, tp, k).1;
                        let c = &self.channels[k];
                        let error: XynrError = match c.range {
                            Some([min, max]) => PlanError::RangeViolated {
                                field: c.field(),
                                joint: c.quantity.to_string(),
                                min,
                                max,
                                first,
                                time: tp,
                                value,
                            }
                            .into(),
                            None => PlanError::LimitViolated {
                                limit: c.limit(),
                                quantity: c.quantity.to_string(),
                                first,
                                time: tp,
                                value,
                                bound: c.bound,
                                relation: if c.lower() { "falls below" } else { "exceeds" },
                            }
                            .into(),
                        };
                        first_violation = Some(Violation {
                            error,
                            exceeded: Some((c.quantity, value)),
                        });
                    }
                    break;
                }
            }
            let mut channel = self.channels[k].clone();
            if let Some([lo, _]) = channel.range.filter(|[lo, hi]| best.2 < 0.5 * (lo + hi)) {
                channel.bound = lo;
            }
            peaks.push(Usage {
                channel,
                usage: best.0,
                time: best.1,
                value: best.2,
            });
        }
        if let Some(e) = first_violation {
            return Err(e);
        }
        peaks.sort_by(|a, b| b.usage.total_cmp(&a.usage));
        Ok(peaks)
    }

    /// Maximum of channel k's usage on [lo, hi] by golden-section search (60 steps).
    fn golden_max(&mut self, plan: &Plan, maps: &mut Generic, k: usize, mut lo: f64, mut hi: f64) -> (f64, f64) {
        let r = 0.5 * (5f64.sqrt() - 1.0);
        let mut x1 = hi - r * (hi - lo);
        let mut x2 = lo + r * (hi - lo);
        let mut f1 = self.one(plan, maps, x1, k).0;
        let mut f2 = self.one(plan, maps, x2, k).0;
        for _ in 0..60 {
            if hi - lo < 1e-12 * plan.duration().max(1.0) {
                break;
            }
            if f1 >= f2 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - r * (hi - lo);
                f1 = self.one(plan, maps, x1, k).0;
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + r * (hi - lo);
                f2 = self.one(plan, maps, x2, k).0;
            }
        }
        if f1 >= f2 {
            (x1, f1)
        } else {
            (x2, f2)
        }
    }

    /// First time in [lo, hi] where channel k's usage exceeds 1 (usage(lo) ≤ 1 < usage(hi)).
    fn bisect(&mut self, plan: &Plan, maps: &mut Generic, k: usize, mut lo: f64, mut hi: f64) -> f64 {
        while hi - lo > 1e-10 {
            let mid = 0.5 * (lo + hi);
            if self.one(plan, maps, mid, k).0 > 1.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

fn at_time(e: XynrError, time: f64) -> XynrError {
    match e {
        e @ XynrError::Map(MapError::LrapSingular { .. }) => crate::plan::planner::singular_at(e, time),
        XynrError::Map(MapError::Unreachable { x, y, reason }) => MapError::Unreachable {
            x,
            y,
            reason: format!("{reason} (on the plan at t = {time:.6} s)"),
        }
        .into(),
        other => other,
    }
}

/// Refuses torque bounds the arm cannot meet even at rest: at a boundary state at rest (every
/// rate and every derivative ζ_n^(1..2n−1) zero) the arm holds the robot still before the plan
/// starts and after it ends, against the arm's own weight and the chain's
/// ([`ArmDynamics::static_torques`]), so a bound below that load fails at every duration and no
/// search is worth starting. `boundaries` are the extended states with the field that sets each
/// (`plan.start`, `plan.goal`); a moving boundary is left to the continuous check.
pub fn check_static_torque(robot: &Robot, base: &Base, limits: &Limits, boundaries: &[(&str, &[f64])]) -> Result<()> {
    let Some(torque) = limits.torque else {
        return Ok(());
    };
    let layout = Layout::new(robot.n());
    let mut dynamics = ArmDynamics::new(*base, torque.arm, ChainPlant::from_robot(robot))?;
    for &(field, state) in boundaries {
        let v = layout.view(state)?;
        let at_rest = v.qd().iter().chain(v.zeta().iter().skip(1)).all(|&x| x == 0.0);
        if !at_rest {
            continue;
        }
        let q = base.inverse(v.base())?;
        let load = dynamics.static_torques(q, v.theta())?;
        for (k, (&tau, &max)) in load.iter().zip(&torque.max).enumerate() {
            if tau.abs() > max {
                let unit = joint_unit(base, k);
                let arm = if torque.arm.is_some() {
                    "the arm's links and the passive chain"
                } else {
                    "the passive chain (the arm is massless: robot.base.joint1 and joint2 give no masses)"
                };
                return Err(InputError::InvalidParameter {
                    field: format!("plan.limits.torque[{k}]"),
                    message: format!(
                        "joint {} needs {:.6} {unit} to hold {field} at rest against gravity (the static load of {arm}), above the bound {} {unit}; no plan can meet it, so raise plan.limits.torque[{k}] to at least that, or move {field}",
                        k + 1,
                        tau.abs(),
                        num(max)
                    ),
                }
                .into());
            }
        }
    }
    Ok(())
}

/// The unit of joint k's torque: N·m at a revolute joint, N at a prismatic one.
fn joint_unit(base: &Base, k: usize) -> &'static str {
    let prismatic = match base.kind() {
        BaseKind::RR { .. } => [false, false],
        BaseKind::RP => [false, true],
        BaseKind::PR { .. } => [true, false],
        BaseKind::PP => [true, true],
    };
    if prismatic[k] {
        "N"
    } else {
        "N m"
    }
}

/// Plans, checks feasibility (ζ, orthogonal links) and every limit for duration T.
pub fn plan_and_check(
    maps: &mut Generic,
    check: &mut LimitCheck,
    start: &[f64],
    goal: &[f64],
    duration: f64,
    vias: &[Via],
) -> Result<(Plan, crate::plan::planner::Feasibility, Vec<Usage>)> {
    let plan = Plan::with_vias(maps, start, goal, duration, vias)?;
    let feas = plan.check_feasible(maps)?;
    let usage = check.check(&plan, maps)?;
    Ok((plan, feas, usage))
}

/// The smallest duration T ≤ `max_duration` whose plan is feasible and meets every limit.
///
/// Feasibility need not be monotone in T (a slower plan can swing the links further), so the
/// search does not bisect blindly from one guess: it scans a geometric grid upwards (ratio 1.1)
/// from `max_duration`/1000 (or just past the last via point) and stops at the first feasible
/// grid point, then bisects between it and the infeasible grid point below to 1e-6 relative,
/// keeping an infeasible–feasible bracket throughout. When the lowest grid point is already
/// feasible the scan continues downwards until a duration fails.
pub fn shortest_duration(
    maps: &mut Generic,
    check: &mut LimitCheck,
    start: &[f64],
    goal: &[f64],
    vias: &[Via],
    max_duration: f64,
) -> Result<Shortest> {
    let last_via = vias.iter().map(|v| v.t).fold(0.0, f64::max);
    shortest_duration_of(maps, check, last_via, max_duration, &mut |maps, t| {
        Plan::with_vias(maps, start, goal, t, vias)
    })
}

/// [`shortest_duration`] over the plans `make(maps, T)` builds (the minimal plans through the
/// via points, or the plans along a path of `[plan.path]`), searching above `after` s.
pub fn shortest_duration_of(
    maps: &mut Generic,
    check: &mut LimitCheck,
    after: f64,
    max_duration: f64,
    make: &mut dyn FnMut(&mut Generic, f64) -> Result<Plan>,
) -> Result<Shortest> {
    shortest_duration_bounded(maps, check, after, max_duration, false, make)
}

/// [`shortest_duration_of`], where `bounded` says that `make` itself checks bounds that set a
/// shortest time (a serial base's per-joint bounds, checked along its joint trajectory), so
/// `check` may hold none.
pub fn shortest_duration_bounded(
    maps: &mut Generic,
    check: &mut LimitCheck,
    after: f64,
    max_duration: f64,
    bounded: bool,
    make: &mut dyn FnMut(&mut Generic, f64) -> Result<Plan>,
) -> Result<Shortest> {
    // the joints' ranges bound where the base goes, not how fast: they cannot set a shortest time
    if !bounded && check.channels().iter().all(|c| c.range.is_some()) {
        return Err(InputError::InvalidParameter {
            field: "plan.duration".into(),
            message: "\"shortest\" needs at least one bound in [plan.limits] (accel, base_speed, joint_speed, joint_accel, force, torque or zeta_margin); without one a plan can be arbitrarily fast".into(),
        }.into());
    }
    let floor = (max_duration * 1e-3).max(after * (1.0 + 1e-6)).max(1e-3);
    let mut checked = 0usize;
    let mut try_t = |t: f64, checked: &mut usize| -> std::result::Result<Vec<Usage>, XynrError> {
        *checked += 1;
        let plan = make(maps, t)?;
        plan.check_feasible(maps)?;
        check.check(&plan, maps)
    };
    let ratio = 1.1f64;
    // upward scan
    let mut below: Option<(f64, String)> = None;
    let mut t = floor;
    let mut found: Option<(f64, Vec<Usage>)> = None;
    let mut last_err = String::new();
    loop {
        let t_now = t.min(max_duration);
        match try_t(t_now, &mut checked) {
            Ok(u) => {
                found = Some((t_now, u));
                break;
            }
            Err(e) => {
                last_err = e.to_string();
                below = Some((t_now, last_err.clone()));
            }
        }
        if t_now >= max_duration {
            break;
        }
        t *= ratio;
    }
    let (mut hi, mut hi_usage) = match found {
        Some(f) => f,
        None => {
            return Err(InputError::InvalidParameter {
                field: "plan.max_duration".into(),
                message: format!("no duration up to {max_duration} s meets every limit; at {max_duration} s: {last_err}; raise max_duration or relax [plan.limits]"),
            }.into())
        }
    };
    let (mut lo, mut lo_reason) = match below {
        Some(b) => b,
        None => {
            // the lowest grid point is feasible: go down until a duration fails
            let mut t = hi;
            loop {
                let next = t / ratio;
                if next < 1e-4 {
                    return Err(InputError::InvalidParameter {
                        field: "plan.limits".into(),
                        message: format!("the plan meets every limit down to T = {t:.3e} s; the bounds do not bind, so tighten them or give a fixed duration"),
                    }.into());
                }
                match try_t(next, &mut checked) {
                    Ok(u) => {
                        hi = next;
                        hi_usage = u;
                        t = next;
                    }
                    Err(e) => break (next, e.to_string()),
                }
            }
        }
    };
    while hi - lo > 1e-6 * hi {
        let mid = 0.5 * (lo + hi);
        match try_t(mid, &mut checked) {
            Ok(u) => {
                hi = mid;
                hi_usage = u;
            }
            Err(e) => {
                lo = mid;
                lo_reason = e.to_string();
            }
        }
    }
    Ok(Shortest {
        duration: hi,
        infeasible_below: lo,
        reason_below: lo_reason,
        plans_checked: checked,
        usage: hi_usage,
    })
}
