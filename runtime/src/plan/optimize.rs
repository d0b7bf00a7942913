//! Cost-optimal and time-optimal plans (`[plan.optimize]`): the free coefficients of the plan
//! family chosen by SLSQP (the `slsqp` crate, NLopt's algorithm) to minimise an integrated cost
//! under every `[plan.limits]` bound, with exact gradients; the returned plan passes the same
//! continuous limit check as any other plan.

use crate::error::{InputError, MapError, PlanError};
use crate::error::{Result, XynrError};
use crate::maps::generic::Generic;
use crate::model::any_base::SerialArm;
use crate::model::arm::ArmInertia;
use crate::model::base::Base;
use crate::model::robot::Robot;
use crate::plan::family::{Directions, Family, Lanes, Measure, NodeJets, Quantities, LANES};
use crate::plan::keep_out::{arm_segments, KeepOut, Link, Scan, Zone};
use crate::plan::limits::{LimitCheck, Limits, Quantity, Usage, Violation, RANGE_LIMIT};
use crate::plan::path::{plan_along, PathShape};
use crate::plan::planner::{Plan, Via};
use crate::plan::quadrature::{Quadrature, MAX_SUBINTERVALS, POINTS, SUBINTERVALS};
use crate::plan::serial_check::JointBounds;
use crate::plan::serial_nodes::{JointGrid, NodeJoints, SerialNodes};
use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, DualNum};
use std::cell::RefCell;
use std::time::{Duration, Instant};

/// The largest `extra`. The free directions λ^K (1−λ)^K B_i^(extra−1)(λ) grow more alike as extra
/// rises: the condition number of their Gram matrix grows about 5.5× per step, to 2e10 at 12 and
/// 1.5e13 at 16 (the accel cost's Gauss–Newton matrix 1e8 at 12, 4e10 at 16; BENCHMARKS.md,
/// "Optimised plans"). Up to 12 the optimal coefficients keep about six significant digits and
/// the preconditioner's Cholesky factor stays accurate, while the gain flattens (the paper's
/// gravity move: accel ratio 0.4263 at 8, 0.4176 at 12); beyond, the digits go faster than the
/// cost falls.
pub const MAX_EXTRA: usize = 12;

/// Weights of the cost terms: J = accel·∫|(ẍ0, ÿ0)|² dt + force·∫|F|² dt + swing·∫Σθ̇_i² dt
/// + torque·∫|τ|² dt (τ the whole robot's joint torques, the paper's "torque minimization").
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CostWeights {
    pub accel: f64,
    pub force: f64,
    pub swing: f64,
    pub torque: f64,
}

impl CostWeights {
    /// The cost named `name` ("accel", "force", "swing" or "torque") with weight 1.
    pub fn named(name: &str) -> Option<CostWeights> {
        let mut w = CostWeights::default();
        match name {
            "accel" => w.accel = 1.0,
            "force" => w.force = 1.0,
            "swing" => w.swing = 1.0,
            "torque" => w.torque = 1.0,
            _ => return None,
        }
        Some(w)
    }

    /// "accel", "force", "swing", "torque", or the weighted sum written as a table.
    pub fn describe(&self) -> String {
        let terms: Vec<(&str, f64)> = [
            ("accel", self.accel),
            ("force", self.force),
            ("swing", self.swing),
            ("torque", self.torque),
        ]
        .into_iter()
        .filter(|t| t.1 != 0.0)
        .collect();
        match terms.as_slice() {
            [(name, w)] if *w == 1.0 => name.to_string(),
            _ => {
                // 1e300 as written, not as its 301 decimal digits
                let num = |w: f64| match w.abs() {
                    a if (1e-4..1e6).contains(&a) => format!("{w}"),
                    _ => format!("{w:e}"),
                };
                let inner: Vec<String> = terms.iter().map(|(n, w)| format!("{n} = {}", num(*w))).collect();
                format!("{{ {} }}", inner.join(", "))
            }
        }
    }

    /// These weights over the largest one, and the largest: the same optimum, every weight at
    /// most 1.
    pub(super) fn normalised(&self) -> (CostWeights, f64) {
        let top = self.accel.max(self.force).max(self.swing).max(self.torque);
        if !(top > 0.0) || !top.is_finite() {
            return (*self, 1.0);
        }
        (
            CostWeights {
                accel: self.accel / top,
                force: self.force / top,
                swing: self.swing / top,
                torque: self.torque / top,
            },
            top,
        )
    }

    fn integrand<T: DualNum<f64> + Copy>(&self, q: &Quantities<T>) -> T {
        let sq = |v: [T; 2]| v[0] * v[0] + v[1] * v[1];
        let j = sq(q.base_acc) * self.accel + sq(q.force) * self.force + q.swing * self.swing;
        // without a torque weight the sum is the three terms' alone, to the bit
        if self.torque == 0.0 {
            j
        } else {
            j + sq(q.torque) * self.torque
        }
    }

    /// Whether the cost reads the joint torques (the measure must carry them).
    pub(crate) fn needs_torques(&self) -> bool {
        self.torque != 0.0
    }
}

/// What the optimiser needs of a serial base: the arm (chain, start joints, end-link angle), its
/// per-joint bounds, the keep-out zones, and the output step `sim.dt` the continuous check
/// samples the joint trajectory at (as `xynr check` does). Its constraints and check are in
/// `plan::serial_opt`.
#[derive(Debug, Clone, Copy)]
pub struct SerialOpt<'a> {
    pub arm: &'a SerialArm,
    pub bounds: &'a JointBounds,
    pub zones: &'a [Zone],
    pub dt: f64,
}

/// What `[plan.optimize]` asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimizeSpec {
    pub cost: CostWeights,
    /// Free coefficients per axis beyond the minimal plan.
    pub extra: usize,
    /// SLSQP's relative tolerance on the cost.
    pub ftol: f64,
    /// Most cost evaluations per solve.
    pub max_evals: usize,
}

impl OptimizeSpec {
    /// Default tolerances for `cost` and `extra`.
    pub fn new(cost: CostWeights, extra: usize) -> OptimizeSpec {
        OptimizeSpec {
            cost,
            extra,
            ftol: 1e-10,
            max_evals: 1000,
        }
    }
}

/// Where a long solve is, for a progress line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Cost evaluations so far (this solve).
    pub evaluations: usize,
    /// Current cost / the minimal plan's.
    pub ratio: f64,
    /// Time since the solve started.
    pub elapsed: Duration,
    /// When searching the shortest duration: the duration being tried (s).
    pub duration: Option<f64>,
}

/// How a solve went.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveStats {
    /// The cost J of the minimal plan and of the returned one (same quadrature), and their ratio.
    pub minimal_cost: f64,
    pub cost: f64,
    pub ratio: f64,
    /// Cost (and gradient) evaluations, over every round.
    pub evaluations: usize,
    /// Solves: the first, plus one per refinement that added the time of a limit the
    /// continuous check found exceeded between constraint points.
    pub rounds: usize,
    /// Wall-clock time of the whole optimisation.
    pub time: Duration,
    /// Constraint points (times) in the last round.
    pub constraint_points: usize,
    /// Quadrature nodes of the cost, and the rule's estimated relative error at the optimum
    /// (against twice as many subintervals; [`choose_quadrature`]).
    pub quadrature_points: usize,
    pub quadrature_error: f64,
    /// SLSQP's status at the end, e.g. "FtolReached".
    pub status: String,
    /// Set when SLSQP stopped without meeting its tolerance (the plan is feasible but maybe not
    /// optimal): says what was reached.
    pub warning: Option<String>,
    /// Limits at ≥ 99.9 % of their bound along the returned plan, from the continuous check.
    pub active: Vec<Usage>,
    /// Every limit's peak usage (the continuous check).
    pub usage: Vec<Usage>,
    /// For a serial base: the integration grid of the joints at the constraint points.
    pub joint_grid: Option<JointGrid>,
}

/// The minimal and the optimised plan.
#[derive(Debug, Clone)]
pub struct Optimized {
    pub minimal: Plan,
    pub plan: Plan,
    /// The free coefficients (x's then y's) of `plan` in the family of `minimal`.
    pub coefficients: Vec<f64>,
    pub stats: SolveStats,
}

/// One scalar constraint g(c) ≤ 0 at one time: a squared quantity against its squared bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Kind {
    Accel,
    BaseSpeed,
    Force,
    /// |ζ_i^(0)| ≥ bound (link i, 0-based).
    Zeta(usize),
    /// |q̇_k| and |q̈_k| of actuated joint k (0-based), through the base's inverse kinematics.
    JointSpeed(usize),
    JointAccel(usize),
    /// q_k in [min, max] (`robot.base.limits[k]`), as ((2 q_k − min − max) / (max − min))² ≤ 1.
    Range(usize, [f64; 2]),
    /// |τ_k| of actuated joint k, the whole robot's joint torque.
    Torque(usize),
    /// Link `segment` (in the order of `keep_out::arm_segments`) stays out of zone `zone` of
    /// `[[plan.keep_out]]`: its clearance over the zone's size ≥ the margin.
    KeepOut {
        zone: usize,
        shape: Zone,
        link: Link,
        segment: usize,
    },
}

impl Kind {
    /// The scenario field of the limit this constraint imposes, for errors.
    fn field(&self, limits: &Limits) -> String {
        match self {
            Kind::Accel => "plan.limits.accel".into(),
            Kind::BaseSpeed => "plan.limits.base_speed".into(),
            Kind::Force => "plan.limits.force".into(),
            Kind::JointSpeed(k) => format!("plan.limits.joint_speed[{k}]"),
            Kind::JointAccel(k) => format!("plan.limits.joint_accel[{k}]"),
            // a two-joint base's ranges come from robot.base.limits; a serial base's (whose
            // two-joint channels are empty) from its q_min and q_max lists
            Kind::Range(k, _) if limits.joint_range.is_some() => format!("{RANGE_LIMIT}[{k}]"),
            Kind::Range(k, _) => format!("robot.base.q_min[{k}]..q_max[{k}]"),
            Kind::Torque(k) => format!("plan.limits.torque[{k}]"),
            Kind::KeepOut { zone, shape, link, .. } => format!("plan.keep_out[{zone}] ({shape}, {link})"),
            Kind::Zeta(_) if limits.zeta_margin.is_some() => "plan.limits.zeta_margin".into(),
            Kind::Zeta(i) => format!(
                "the default singularity margin (|zeta_{}^(0)| >= {DEFAULT_ZETA_FRACTION} of the minimal plan's smallest; set plan.limits.zeta_margin to choose it)",
                i + 1
            ),
        }
    }
}

/// What [`Bound::value`] reads of the actuated arm at a node: [q, q̇, q̈] of its joints, its
/// links as segments, and its joint torques.
pub(super) type ActuatedAt<'a, T> = (&'a [&'a [T]; 3], &'a [[[T; 2]; 2]], &'a [T]);

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Bound {
    pub(super) kind: Kind,
    pub(super) bound: f64,
    /// Fraction of the squared bound kept free at the constraint points: [`MARGIN`] at first,
    /// widened by a refinement round whose plan exceeded this bound between the points again.
    margin: f64,
    /// Refinement rounds that found this bound exceeded between the points.
    exceeded: usize,
}

/// Fraction of each squared bound the sampled constraints keep free at first, so that the
/// continuous check between constraint points is met without a further round in most cases.
const MARGIN: f64 = 1e-6;

/// How far above zero SLSQP is told a sampled constraint is met (its value, a fraction of the
/// squared bound, is then given to it as 0). SLSQP takes a new iterate's cost change against its
/// tolerance only when every constraint is at most 0 exactly (the slsqp crate fixes NLopt's
/// constraint tolerance at 0), and iterates that converge onto an active constraint sit a few
/// 1e-15 above it by rounding: without this a solve whose cost has settled to 12 digits went on
/// to the end of its budget or to "RoundoffLimited" (the swing cost along the default
/// singularity guard: 784 evaluations where 65 reach the optimum). 1e-12 of the squared bound
/// is far inside the [`MARGIN`] every sampled constraint keeps free.
const ROUNDING_FEASIBLE: f64 = 1e-12;

/// Without `zeta_margin` the optimiser still keeps every |ζ_i^(0)| above this fraction of the
/// minimal plan's smallest value: a cost alone (swing, for one) would otherwise drive a link's
/// LRAP acceleration towards the singularity.
pub(crate) const DEFAULT_ZETA_FRACTION: f64 = 0.1;

impl Bound {
    /// g ≤ 0 at one node; `joints` holds [q, q̇, q̈] of the actuated joints when a joint limit,
    /// range or zone is among the bounds, `segs` the arm's links when a zone is, and `torque` the
    /// joint torques (the measure's for two joints, the chain's for a serial base).
    pub(super) fn value<T: DualNum<f64> + Copy>(
        &self,
        q: &Quantities<T>,
        zeta: &[T],
        (joints, segs, torque): ActuatedAt<'_, T>,
        g0: f64,
    ) -> T {
        let sq = |v: [T; 2]| v[0] * v[0] + v[1] * v[1];
        let b2 = self.bound * self.bound;
        match self.kind {
            Kind::Accel => sq([q.base_acc[0], q.base_acc[1] + g0]) / b2 - (1.0 - self.margin),
            Kind::BaseSpeed => sq(q.base_vel) / b2 - (1.0 - self.margin),
            Kind::Force => sq(q.force) / b2 - (1.0 - self.margin),
            Kind::Zeta(i) => -(zeta[i] * zeta[i]) / b2 + (1.0 + self.margin),
            Kind::JointSpeed(k) => joints[1][k] * joints[1][k] / b2 - (1.0 - self.margin),
            Kind::JointAccel(k) => joints[2][k] * joints[2][k] / b2 - (1.0 - self.margin),
            Kind::Range(k, [lo, hi]) => {
                let u = (joints[0][k] * 2.0 - (lo + hi)) / (hi - lo);
                u * u - (1.0 - self.margin)
            }
            Kind::Torque(k) => torque[k] * torque[k] / b2 - (1.0 - self.margin),
            Kind::KeepOut { shape, segment, .. } => {
                let [a, b] = segs[segment];
                -shape.clearance_of(a, b) / self.bound + self.margin
            }
        }
    }

    pub(super) fn new(kind: Kind, bound: f64) -> Bound {
        Bound {
            kind,
            bound,
            margin: MARGIN,
            exceeded: 0,
        }
    }

    /// Whether the bound reads the actuated joints (a zone does: the actuated links' place).
    pub(super) fn is_joint(&self) -> bool {
        matches!(
            self.kind,
            Kind::JointSpeed(_) | Kind::JointAccel(_) | Kind::Range(..) | Kind::KeepOut { .. }
        )
    }

    /// The quantity of [`Limits::channels`] this bound holds (the default singularity guard's
    /// are the ζ channels too); none for a zone.
    pub(super) fn quantity(&self) -> Option<Quantity> {
        Some(match self.kind {
            Kind::Accel => Quantity::Accel,
            Kind::BaseSpeed => Quantity::BaseSpeed,
            Kind::Force => Quantity::Force,
            Kind::Zeta(i) => Quantity::Zeta(i),
            Kind::JointSpeed(k) => Quantity::JointSpeed(k),
            Kind::JointAccel(k) => Quantity::JointAccel(k),
            Kind::Range(k, _) => Quantity::Range(k),
            Kind::Torque(k) => Quantity::Torque(k),
            Kind::KeepOut { .. } => return None,
        })
    }

    /// Whether this bound keeps a link out of zone `zone`.
    pub(super) fn is_zone(&self, zone: usize) -> bool {
        matches!(self.kind, Kind::KeepOut { zone: z, .. } if z == zone)
    }

    /// After the continuous check found this bound's quantity at `value` between constraint
    /// points. The first time, the new constraint point at that time is the remedy; from the
    /// second on (the peak moved to another gap), the points also keep the squared excess seen
    /// free, so the next round's peaks between them stay inside. Widening at once would cost
    /// optimality where the bound is what limits the cost (a time-optimal T*).
    pub(super) fn widen(&mut self, value: f64) {
        self.exceeded += 1;
        let r = match self.kind {
            Kind::Range(_, [lo, hi]) => (2.0 * value - lo - hi) / (hi - lo),
            _ => value / self.bound,
        }
        .abs();
        let excess = match self.kind {
            Kind::Zeta(_) => 1.0 / (r * r) - 1.0,
            // `value` is the (negative) clearance found: its depth over the zone's size
            Kind::KeepOut { .. } => -value / self.bound,
            _ => r * r - 1.0,
        };
        if self.exceeded >= 2 && excess.is_finite() && excess > 0.0 {
            self.margin = (self.margin + excess).min(0.01);
        }
    }
}

/// The bounds of `limits` the optimiser imposes, in the order of [`Limits::channels`].
pub(super) fn bounds(limits: &Limits, n: usize) -> Vec<Bound> {
    let mut b = Vec::new();
    if let Some(v) = limits.accel {
        b.push(Bound::new(Kind::Accel, v));
    }
    if let Some(v) = limits.base_speed {
        b.push(Bound::new(Kind::BaseSpeed, v));
    }
    for (joint, kind) in [
        (limits.joint_speed, Kind::JointSpeed as fn(usize) -> Kind),
        (limits.joint_accel, Kind::JointAccel),
    ] {
        if let Some(v) = joint {
            b.extend((0..2).map(|k| Bound::new(kind(k), v[k])));
        }
    }
    if let Some(v) = limits.force {
        b.push(Bound::new(Kind::Force, v));
    }
    if let Some(t) = limits.torque {
        b.extend((0..2).map(|k| Bound::new(Kind::Torque(k), t.max[k])));
    }
    if let Some(v) = limits.zeta_margin {
        b.extend((0..n).map(|i| Bound::new(Kind::Zeta(i), v)));
    }
    if let Some(r) = limits.joint_range {
        b.extend((0..2).map(|k| Bound::new(Kind::Range(k, r[k]), 1.0)));
    }
    b
}

/// The bounds that keep every link of the arm out of every zone of `zones`, zone-major: the
/// clearance of each link (`keep_out::arm_segments`) over the zone's size, at least [`MARGIN`].
/// The clearance is that of the feature active at the point (`Zone::clearance_of`): exact
/// gradients where it does not change, a kink where it does, which SLSQP's sampled constraints
/// take as any other.
pub(super) fn zone_bounds(zones: Option<&KeepOut>) -> Vec<Bound> {
    match zones {
        Some(zones) => link_zone_bounds(zones.zones(), &zones.links()),
        None => Vec::new(),
    }
}

/// The bounds that keep each of `links` (in segment order) out of each of `zones`, zone-major:
/// [`zone_bounds`] for a two-joint arm's links, and a serial base's chain
/// (`plan::serial_opt`).
pub(super) fn link_zone_bounds(zones: &[Zone], links: &[Link]) -> Vec<Bound> {
    let mut b = Vec::new();
    for (zone, shape) in zones.iter().enumerate() {
        for (segment, link) in links.iter().enumerate() {
            let kind = Kind::KeepOut {
                zone,
                shape: *shape,
                link: *link,
                segment,
            };
            b.push(Bound::new(kind, shape.size()));
        }
    }
    b
}

/// After the continuous check found a link in zone `zone` at the (negative) clearance
/// `clearance` between constraint points: that zone's bounds widen as a limit's do.
pub(super) fn widen_zone(bounds: &mut [Bound], found: Option<(usize, f64)>) {
    if let Some((zone, clearance)) = found {
        for b in bounds.iter_mut().filter(|b| b.is_zone(zone)) {
            b.widen(clearance);
        }
    }
}

/// The discretised problem: nodes (quadrature nodes, which carry weights, then extra constraint
/// times), the bounds imposed at every node, and the evaluation cache SLSQP's callbacks share.
pub(super) struct Problem {
    pub(super) weights: CostWeights,
    pub(super) quad_weights: Vec<f64>,
    pub(super) nodes: Vec<NodeJets>,
    pub(super) bounds: Vec<Bound>,
    pub(super) measure: Measure,
    /// The actuated base, for the joint limits (none when only the cost is evaluated).
    pub(super) base: Option<Base>,
    pub(super) scale: f64,
    /// A serial base's joints along the plan, integrated to the nodes (`plan::serial_nodes`):
    /// the joint bounds and zones read them in place of `base`'s.
    pub(super) serial: Option<SerialNodes>,
}

/// What one SLSQP solve works on: m scalar constraints g ≤ 0 and an objective, evaluated
/// together with their exact gradients at a point of the solve's variables (before the change
/// of variables of [`preconditioner`]).
pub(super) trait Discretised {
    fn m(&self) -> usize;
    fn eval(&mut self, x: &[f64]) -> Eval;
    /// When set, the solve returns the best point it evaluated whose constraints are all at
    /// most this (SLSQP's own best point needs every constraint ≤ 0 exactly, which iterates
    /// converging onto active constraints from either side may never reach).
    fn feasibility_tolerance(&self) -> Option<f64> {
        None
    }
}

impl Discretised for Problem {
    fn m(&self) -> usize {
        Problem::m(self)
    }
    fn eval(&mut self, x: &[f64]) -> Eval {
        Problem::eval(self, x)
    }
}

/// Cost, constraints and their gradients at one point.
#[derive(Debug, Default)]
pub(super) struct Eval {
    pub(super) x: Vec<f64>,
    pub(super) cost: f64,
    pub(super) grad: Vec<f64>,
    pub(super) cons: Vec<f64>,
    pub(super) cons_grad: Vec<Vec<f64>>,
    pub(super) ok: bool,
    /// Why not ok.
    pub(super) error: Option<XynrError>,
}

impl Eval {
    /// Fills node `ni`'s constraint rows, value and derivative along direction `dir`, from the
    /// node's quantities (and the actuated joints of `joint_base` when a bound needs them); false,
    /// with the error kept, when the base cannot take the node's point.
    pub(super) fn bounds_at<T: Directions>(
        &mut self,
        bounds: &[Bound],
        node: (&Quantities<T>, &[T], &Measure),
        joint_base: Joints<'_, T>,
        g0: f64,
        (ni, dir): (usize, usize),
    ) -> bool {
        let nb = bounds.len();
        let rows = ni * nb..(ni + 1) * nb;
        let filled = each_bound(bounds, node, joint_base, g0, |bi, v| {
            self.cons[rows.start + bi] = v.re();
            v.spread(&mut self.cons_grad[rows.start + bi], dir);
        });
        match filled {
            Ok(()) => true,
            Err(err) => {
                self.ok = false;
                self.error = Some(err);
                false
            }
        }
    }
}

/// Every bound's value g at one node, in dual numbers, handed to `put` with its index: the
/// actuated joints from `joint_base` when a bound reads them, and the arm's links (the passive
/// joints of the measure's last dual evaluation, the actuated links through those joints) when a
/// zone is among the bounds. An error when the base cannot take the node's point.
pub(super) fn each_bound<T: Directions>(
    bounds: &[Bound],
    (q, zeta, measure): (&Quantities<T>, &[T], &Measure),
    joint_base: Joints<'_, T>,
    g0: f64,
    mut put: impl FnMut(usize, T),
) -> Result<()> {
    if let Joints::Serial(serial, joints) = joint_base {
        serial_bounds(bounds, (q, zeta, measure), (serial, joints), g0, put);
        return Ok(());
    }
    let mut joints = [[T::zero(); 2]; 3];
    if let Joints::Two(base) = joint_base {
        joints = base.joints_of(q.base_pos, q.base_vel, q.base_acc)?;
    }
    let mut segs = Vec::new();
    if let (Joints::Two(base), true) = (joint_base, bounds.iter().any(|b| b.quantity().is_none())) {
        let mut points = Vec::new();
        measure.joints_along(q.base_pos, &mut points);
        arm_segments(&points, base, joints[0], &mut segs);
    }
    let joints = [&joints[0][..], &joints[1][..], &joints[2][..]];
    for (bi, b) in bounds.iter().enumerate() {
        put(bi, b.value(q, zeta, (&joints, &segs, &q.torque), g0));
    }
    Ok(())
}

/// [`each_bound`] on a serial base: its joints come integrated along the plan
/// (`plan::serial_nodes`), its actuated links run from the origin through every joint to the base
/// point, and its torques are the chain's (kept out of line: the two-joint path stays as it was).
#[inline(never)]
fn serial_bounds<T: Directions>(
    bounds: &[Bound],
    (q, zeta, measure): (&Quantities<T>, &[T], &Measure),
    (serial, joints): (&SerialNodes, &NodeJoints<T>),
    g0: f64,
    mut put: impl FnMut(usize, T),
) {
    let mut segs = Vec::new();
    if bounds.iter().any(|b| b.quantity().is_none()) {
        let mut points = Vec::new();
        measure.joints_along(q.base_pos, &mut points);
        segs.extend(points.windows(2).map(|w| [w[0], w[1]]));
        serial.base().points_of(&joints[0], &mut points);
        segs.extend(points.windows(2).map(|w| [w[0], w[1]]));
    }
    // the chain's joint torques with the chain's reaction F at its tip (Newton–Euler in the
    // pass's dual numbers), when a torque bound reads them
    let torque = match serial.dynamics() {
        Some(d) if bounds.iter().any(|b| matches!(b.kind, Kind::Torque(_))) => {
            d.arm_torques_of(&joints[0], &joints[1], &joints[2], g0, q.force)
        }
        _ => Vec::new(),
    };
    let joints = [&joints[0][..], &joints[1][..], &joints[2][..]];
    for (bi, b) in bounds.iter().enumerate() {
        put(bi, b.value(q, zeta, (&joints, &segs, &torque), g0));
    }
}

/// Where [`each_bound`] takes the actuated joints from: none (no bound reads them), a two-joint
/// base's inverse kinematics at the node, or a serial base's joints integrated to the node.
#[derive(Clone, Copy)]
pub(super) enum Joints<'j, T> {
    None,
    Two(&'j Base),
    Serial(&'j SerialNodes, &'j NodeJoints<T>),
}

impl<'j, T> From<Option<&'j Base>> for Joints<'j, T> {
    fn from(base: Option<&'j Base>) -> Self {
        match base {
            Some(b) => Joints::Two(b),
            None => Joints::None,
        }
    }
}

impl Problem {
    fn m(&self) -> usize {
        self.nodes.len() * self.bounds.len()
    }

    /// Cost J(c) (unscaled) without gradient, at the quadrature nodes only.
    pub(super) fn cost(&mut self, c: &[f64]) -> Result<f64> {
        let mut zeta = vec![0.0; self.measure.n()];
        let mut j = 0.0;
        for (node, w) in self.nodes.iter().zip(&self.quad_weights) {
            let q = self.measure.real(node, c, &mut zeta)?;
            j += w * self.weights.integrand(&q);
        }
        Ok(j)
    }

    /// The Gauss–Newton matrix of the cost at c: every cost is a weighted integral of squared
    /// residuals r (the base acceleration, F, and each ė_j), and H = ∫ Σ w (∂r/∂c)ᵀ(∂r/∂c) dt.
    /// The optimiser solves in z with c = L⁻ᵀ z (H = L Lᵀ), where the cost's curvature is about
    /// the identity SLSQP's quasi-Newton matrix starts from.
    fn gauss_newton(&mut self, c: &[f64]) -> Result<DMatrix<f64>> {
        let dim = c.len();
        let n = self.measure.n();
        let w = self.weights;
        let mut h = DMatrix::<f64>::zeros(dim, dim);
        let mut zeta = vec![Dual64::from(0.0); n];
        let mut rates = vec![Dual64::from(0.0); 2 * n];
        // the torque cost's two residuals only when it is weighted, so that the other costs'
        // matrix is the same product, to the bit
        let torque_rows = if w.torque != 0.0 { 2 } else { 0 };
        let mut a = DMatrix::<f64>::zeros(4 + 2 * n + torque_rows, dim);
        for (node, &qw) in self.nodes.iter().zip(&self.quad_weights) {
            for dir in 0..dim {
                let q = self.measure.along(node, c, dir, &mut zeta)?;
                self.measure.link_rates_along(&mut rates);
                let (sa, sf, ss) = (w.accel.sqrt(), w.force.sqrt(), w.swing.sqrt());
                a[(0, dir)] = sa * q.base_acc[0].eps;
                a[(1, dir)] = sa * q.base_acc[1].eps;
                a[(2, dir)] = sf * q.force[0].eps;
                a[(3, dir)] = sf * q.force[1].eps;
                for (k, r) in rates.iter().enumerate() {
                    a[(4 + k, dir)] = ss * r.eps;
                }
                if torque_rows > 0 {
                    let st = w.torque.sqrt();
                    a[(4 + 2 * n, dir)] = st * q.torque[0].eps;
                    a[(5 + 2 * n, dir)] = st * q.torque[1].eps;
                }
            }
            h.gemm_tr(qw, &a, &a, 1.0);
        }
        Ok(h)
    }

    /// A serial base's joints at every node for c, one integration per pass (none without a
    /// serial base); out of line, so that the two-joint evaluation compiles as it did.
    #[inline(never)]
    fn serial_joints(&mut self, c: &[f64]) -> Result<Vec<Vec<NodeJoints<Lanes>>>> {
        match self.serial.as_mut() {
            Some(s) => s.lanes(&self.nodes, &mut self.measure, c),
            None => Ok(Vec::new()),
        }
    }

    /// Everything at c, with exact gradients: one vector-dual pass per [`LANES`] free
    /// coefficients.
    fn eval(&mut self, c: &[f64]) -> Eval {
        let dim = c.len();
        let m = self.m();
        let mut e = Eval {
            x: c.to_vec(),
            cost: 0.0,
            grad: vec![0.0; dim],
            cons: vec![0.0; m],
            cons_grad: vec![vec![0.0; dim]; m],
            ok: true,
            error: None,
        };
        let g0 = self.measure.g0();
        let mut zeta = vec![Lanes::from(0.0); self.measure.n()];
        let mut lanes = vec![0.0; dim];
        // a serial base's torques are the chain's, on its integrated joints
        let serial_torque = |b: &Bound| matches!(b.kind, Kind::Torque(_)) && self.serial.is_some();
        let reads_joints = self.bounds.iter().any(|b| b.is_joint() || serial_torque(b));
        let joint_base = self.base.filter(|_| self.bounds.iter().any(Bound::is_joint));
        // a serial base's joints at every node, one integration per pass, before the nodes'
        // own passes (the zones read the measure's last pass at the node)
        let serial = match self.serial.is_some() && reads_joints {
            true => match self.serial_joints(c) {
                Ok(j) => Some(j),
                Err(err) => {
                    e.ok = false;
                    e.error = Some(err);
                    return e;
                }
            },
            false => None,
        };
        for (ni, node) in self.nodes.iter().enumerate() {
            let w = self.quad_weights.get(ni).copied().unwrap_or(0.0);
            for first in (0..dim).step_by(LANES) {
                let q = match self.measure.along_lanes(node, c, first, &mut zeta) {
                    Ok(q) => q,
                    Err(err) => {
                        e.ok = false;
                        e.error = Some(err);
                        return e;
                    }
                };
                if w != 0.0 {
                    let f = self.weights.integrand(&q);
                    if first == 0 {
                        e.cost += w * f.re;
                    }
                    f.spread(&mut lanes, first);
                    for (g, l) in e.grad.iter_mut().zip(&lanes).skip(first).take(LANES) {
                        *g += w * l;
                    }
                }
                let joints = match (&serial, &self.serial) {
                    (Some(j), Some(s)) => Joints::Serial(s, &j[first / LANES][ni]),
                    _ => joint_base.as_ref().into(),
                };
                if !e.bounds_at(&self.bounds, (&q, &zeta, &self.measure), joints, g0, (ni, first)) {
                    return e;
                }
            }
        }
        e.cost *= self.scale;
        e.grad.iter_mut().for_each(|g| *g *= self.scale);
        e
    }
}

/// The cost J(c) of the family's member with free coefficients `c` under the default quadrature,
/// and its exact gradient (forward-mode dual numbers, one pass per coefficient).
pub fn cost_and_gradient(robot: &Robot, family: &Family, weights: CostWeights, c: &[f64]) -> Result<(f64, Vec<f64>)> {
    let quad = Quadrature::default_for(family.minimal().duration());
    cost_and_gradient_with(robot, family, weights, c, &quad)
}

/// [`cost_and_gradient`] under a given quadrature.
pub fn cost_and_gradient_with(
    robot: &Robot,
    family: &Family,
    weights: CostWeights,
    c: &[f64],
    quad: &Quadrature,
) -> Result<(f64, Vec<f64>)> {
    let mut problem = Problem {
        weights,
        quad_weights: quad.weights.clone(),
        nodes: quad.nodes.iter().map(|&t| family.jets_at(t)).collect(),
        bounds: Vec::new(),
        measure: Measure::new(robot, family.minimal().sigma()),
        base: None,
        scale: 1.0,
        serial: None,
    };
    let e = problem.eval(c);
    if !e.ok {
        return Err(MapError::Overflow {
            what: "optimiser cost (a singular member of the family)",
        }
        .into());
    }
    Ok((e.cost, e.grad))
}

/// The sampled constraints g(c) ≤ 0 of `limits` at the default quadrature's nodes (each bound
/// of [`Limits::channels`] at every node, node by node), and their exact Jacobian in the free
/// coefficients: what SLSQP sees, exposed to the tests so the gradients can be checked.
#[cfg(test)]
pub(crate) fn constraints_and_jacobian(
    robot: &Robot,
    base: &Base,
    family: &Family,
    limits: &Limits,
    c: &[f64],
) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    constraints_and_jacobian_with(robot, base, family, (limits, None), c)
}

/// [`constraints_and_jacobian`] with the keep-out zones' rows after the limits' at every node.
#[cfg(test)]
pub(crate) fn constraints_and_jacobian_with(
    robot: &Robot,
    base: &Base,
    family: &Family,
    (limits, zones): (&Limits, Option<&KeepOut>),
    c: &[f64],
) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let quad = Quadrature::default_for(family.minimal().duration());
    let mut problem = Problem {
        weights: CostWeights::default(),
        quad_weights: quad.weights.clone(),
        nodes: quad.nodes.iter().map(|&t| family.jets_at(t)).collect(),
        bounds: [bounds(limits, robot.n()), zone_bounds(zones)].concat(),
        measure: match limits.torque {
            Some(t) => Measure::new(robot, family.minimal().sigma()).with_torques(*base, t.arm),
            None => Measure::new(robot, family.minimal().sigma()),
        },
        base: Some(*base),
        scale: 1.0,
        serial: None,
    };
    let e = problem.eval(c);
    match e.error {
        Some(err) => Err(err),
        None => Ok((e.cons, e.cons_grad)),
    }
}

/// The cost and its exact gradient, as [`cost_and_gradient`], with the joint torques of `base`
/// and the arm's inertia `arm` in the measure (the torque cost), for the tests.
#[cfg(test)]
pub(crate) fn cost_and_gradient_with_torques(
    robot: &Robot,
    (base, arm): (Base, Option<ArmInertia>),
    family: &Family,
    weights: CostWeights,
    c: &[f64],
) -> Result<(f64, Vec<f64>)> {
    let quad = Quadrature::default_for(family.minimal().duration());
    let mut problem = Problem {
        weights,
        quad_weights: quad.weights.clone(),
        nodes: quad.nodes.iter().map(|&t| family.jets_at(t)).collect(),
        bounds: Vec::new(),
        measure: Measure::new(robot, family.minimal().sigma()).with_torques(base, arm),
        base: None,
        scale: 1.0,
        serial: None,
    };
    let e = problem.eval(c);
    match e.error {
        Some(err) => Err(err),
        None => Ok((e.cost, e.grad)),
    }
}

/// The same cost and gradient by the other forward-mode route: dual passes seeded on each of the
/// 2(2n + 3) entries of the CP_n jet at a node give the integrand's gradient in the jet, which is
/// then contracted with the free directions' jets. Kept to measure against the per-coefficient
/// route the optimiser uses (BENCHMARKS.md); the test checks that both agree.
pub fn cost_and_gradient_by_jet(
    robot: &Robot,
    family: &Family,
    weights: CostWeights,
    c: &[f64],
) -> Result<(f64, Vec<f64>)> {
    let quad = Quadrature::default_for(family.minimal().duration());
    let mut measure = Measure::new(robot, family.minimal().sigma());
    let e = family.extra();
    let k = 2 * robot.n() + 3;
    let unit: Vec<Vec<f64>> = (0..k)
        .map(|i| (0..k).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    let zero = vec![0.0; 2 * k];
    let mut zeta = vec![Dual64::from(0.0); robot.n()];
    let (mut cost, mut grad) = (0.0, vec![0.0; family.dim()]);
    for (&t, &w) in quad.nodes.iter().zip(&quad.weights) {
        let node = family.jets_at(t);
        let mut at = NodeJets {
            t,
            x: node.x.clone(),
            y: node.y.clone(),
            dirs: unit.clone(),
            path: None,
        };
        for (i, d) in node.dirs.iter().enumerate() {
            for ((x, y), dj) in at.x.iter_mut().zip(at.y.iter_mut()).zip(&d[..k]) {
                *x += c[i] * dj;
                *y += c[e + i] * dj;
            }
        }
        for dir in 0..2 * k {
            let f = weights.integrand(&measure.along(&at, &zero, dir, &mut zeta)?);
            if dir == 0 {
                cost += w * f.re;
            }
            let axis = dir / k;
            for (i, d) in node.dirs.iter().enumerate() {
                grad[axis * e + i] += w * f.eps * d[dir % k];
            }
        }
    }
    Ok((cost, grad))
}

/// Relative accuracy the cost quadrature is chosen for.
pub(crate) const QUAD_TOL: f64 = 1e-9;

/// The composite Gauss–Legendre rule (8 points) for the family's member `c`: subintervals
/// doubled from 16 until two successive rules agree on the cost to `QUAD_TOL` (at most
/// `MAX_SUBINTERVALS`, compared with twice as many).
/// Returns the rule and its estimated relative error |J_S − J_2S| / |J_2S| (the finer rule is
/// the estimate's reference; the coarser one is returned, so the figure bounds its error).
pub fn choose_quadrature(robot: &Robot, family: &Family, weights: CostWeights, c: &[f64]) -> Result<(Quadrature, f64)> {
    quadrature_for(&mut Measure::new(robot, family.minimal().sigma()), family, weights, c)
}

/// [`choose_quadrature`] with the cost's quantities from `measure` (one that carries the joint
/// torques, for the torque cost).
pub(super) fn quadrature_for(
    measure: &mut Measure,
    family: &Family,
    weights: CostWeights,
    c: &[f64],
) -> Result<(Quadrature, f64)> {
    let duration = family.minimal().duration();
    let mut zeta = vec![0.0; measure.n()];
    let mut cost = |q: &Quadrature| -> Result<f64> {
        let mut j = 0.0;
        for (&t, &w) in q.nodes.iter().zip(&q.weights) {
            j += w * weights.integrand(&measure.real(&family.jets_at(t), c, &mut zeta)?);
        }
        Ok(j)
    };
    let mut s = SUBINTERVALS;
    let mut q = Quadrature::new(duration, s, POINTS);
    let mut j = cost(&q)?;
    loop {
        let fine = Quadrature::new(duration, 2 * s, POINTS);
        let jf = cost(&fine)?;
        let err = if jf == 0.0 { 0.0 } else { ((j - jf) / jf).abs() };
        if err <= QUAD_TOL || s >= MAX_SUBINTERVALS {
            return Ok((q, err));
        }
        (q, j, s) = (fine, jf, 2 * s);
    }
}

/// Continuous check of a candidate: the plan's feasibility (ζ sign, orthogonal links) and every
/// limit. On a violation, the time to add as a constraint point, and the limit's quantity and
/// value there when a limit was exceeded.
pub(super) fn verify(
    plan: &Plan,
    maps: &mut Generic,
    check: &mut LimitCheck,
    zones: Option<&KeepOut>,
) -> std::result::Result<Vec<Usage>, Box<Rejected>> {
    let time_of = |e: &XynrError| match e {
        XynrError::Plan(PlanError::LimitViolated { time, .. }) => Some(*time),
        XynrError::Plan(PlanError::RangeViolated { time, .. }) => Some(*time),
        XynrError::Plan(PlanError::PlanSingular { time, .. }) => Some(*time),
        _ => None,
    };
    let violation = match plan.check_feasible(maps) {
        Ok(_) => match check.check_channels(plan, maps) {
            Ok(usage) => match zones.map(|z| (z, z.scan(plan, maps))) {
                None | Some((_, Ok(Scan { entry: None, .. }))) => return Ok(usage),
                Some((z, Ok(Scan { entry: Some(e), .. }))) => {
                    // a link dips into a zone between constraint points: constrain its deepest
                    // point too
                    return Err(Box::new(Rejected {
                        error: z.entry_error(&e),
                        time: e.time,
                        exceeded: None,
                        zone: Some((e.zone, e.clearance)),
                    }));
                }
                Some((_, Err(error))) => Violation { error, exceeded: None },
            },
            Err(v) => v,
        },
        Err(error) => Violation { error, exceeded: None },
    };
    Err(Box::new(Rejected {
        time: time_of(&violation.error).unwrap_or(f64::NAN),
        error: violation.error,
        exceeded: violation.exceeded,
        zone: None,
    }))
}

/// A candidate the continuous check refused ([`verify`]).
pub(super) struct Rejected {
    pub(super) error: XynrError,
    /// Where to add a constraint point (NaN when the error has no time).
    pub(super) time: f64,
    /// The exceeded limit's quantity and its value at the peak.
    pub(super) exceeded: Option<(Quantity, f64)>,
    /// The zone a link entered, and the (negative) clearance at the deepest point.
    pub(super) zone: Option<(usize, f64)>,
}

/// The optimiser: the robot and its base, the limits the plan must meet and what
/// `[plan.optimize]` asks for, with the progress line its solves report to. [`Optimizer::optimize`]
/// optimises a plan at its duration, [`Optimizer::shortest`] searches the shortest duration.
pub struct Optimizer<'a> {
    pub(super) robot: &'a Robot,
    pub(super) base: &'a Base,
    /// The arm's inertia for the joint torques the torque cost and bounds read (`None`: a
    /// massless arm).
    arm: Option<ArmInertia>,
    pub(super) limits: &'a Limits,
    pub(super) spec: &'a OptimizeSpec,
    progress: &'a mut dyn FnMut(&Progress),
    /// How each SLSQP solve so far ended (for the benchmarks' RoundoffLimited counts).
    statuses: Vec<String>,
    /// Along a given path (shape, start, goal): the free coefficients are the timing law's.
    path: Option<(&'a PathShape, &'a [f64], &'a [f64])>,
    /// The keep-out zones every plan must stay out of: constraints of every program.
    pub(super) zones: Option<&'a KeepOut>,
    /// A serial base (three or more joints): its joints, bounds and zones
    /// ([`Optimizer::with_serial`]); `base` is then the base-point check's stand-in.
    pub(super) serial: Option<SerialOpt<'a>>,
}

/// What the time-optimal search found (the optimised plan at T* comes beside it).
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizedShortest {
    /// T*: the smallest duration at which the optimiser met every limit (s).
    pub duration: f64,
    /// The largest duration below it where it met none, and why: the bisection's lower end, or
    /// with the time-optimal program (`plan::time_optimal`) 1e-4 below T*, since no member near
    /// the program's solution meets the sampled limits at a shorter duration.
    pub infeasible_below: f64,
    pub reason_below: String,
    /// Durations tried (the program's rounds: each builds and checks the plan over its T), and
    /// the whole search's time.
    pub tried: usize,
    pub time: Duration,
    /// True when the time-optimal program found T* (its solves minimise the duration, so their
    /// tolerance is on T and the cost at T* is only reported); false for the bisection, whose
    /// last solve minimised the cost at T*.
    pub program: bool,
}

/// How one SLSQP solve ended.
pub(super) struct SolveOutcome {
    /// SLSQP's status, e.g. "FtolReached".
    pub(super) status: String,
    /// The last point, in the free coefficients c.
    pub(super) x: Vec<f64>,
    /// Set when SLSQP stopped before its tolerance: what was reached.
    pub(super) warning: Option<String>,
    /// Cost evaluations of this solve.
    pub(super) evaluations: usize,
}

/// One optimisation at one duration: the family of the minimal plan, the cost rule, and what
/// its solves did so far.
pub(super) struct Attempt<'m> {
    pub(super) minimal: &'m Plan,
    pub(super) family: Family,
    /// The chosen cost rule ([`choose_quadrature`]).
    pub(super) quad: Quadrature,
    /// The cost's weights over the largest one, and the largest ([`CostWeights::normalised`]).
    pub(super) weights: CostWeights,
    pub(super) top: f64,
    /// The duration the shortest search is trying, for the progress line and the errors.
    pub(super) duration: Option<f64>,
    pub(super) start: Instant,
    pub(super) minimal_cost: f64,
    pub(super) evaluations: usize,
}

impl Attempt<'_> {
    /// The duration the errors name: the one tried, else the minimal plan's.
    fn duration(&self) -> f64 {
        self.duration.unwrap_or(self.minimal.duration())
    }
}

/// What SLSQP's callbacks share during one solve: the problem, the cached evaluation (SLSQP asks
/// for the cost and each constraint at the same point in turn), the counts and the progress line.
struct SolveState<'s> {
    problem: &'s mut dyn Discretised,
    progress: &'s mut dyn FnMut(&Progress),
    /// The change of variables c = T z.
    t: &'s DMatrix<f64>,
    cache: Eval,
    /// Evaluations of the attempt before this solve, and of this solve.
    done: usize,
    evaluations: usize,
    /// The last two costs evaluated, for the tolerance a stopped solve reached.
    last: [f64; 2],
    /// The best point (in z) within [`Discretised::feasibility_tolerance`], and its cost.
    best: Option<(Vec<f64>, f64)>,
    duration: Option<f64>,
    start: Instant,
}

impl SolveState<'_> {
    /// Evaluates everything at z (SLSQP's variables) unless the cache holds it, with the
    /// gradients in z (Tᵀ times those in c), and reports progress.
    fn at(&mut self, z: &[f64]) {
        if self.cache.x.as_slice() == z {
            return;
        }
        let t = self.t;
        let to_z = |g: &mut Vec<f64>| *g = (t.tr_mul(&DVector::from_column_slice(g))).as_slice().to_vec();
        self.cache = self.problem.eval(&to_c(t, z));
        self.cache.x = z.to_vec();
        to_z(&mut self.cache.grad);
        self.cache.cons_grad.iter_mut().for_each(to_z);
        self.evaluations += 1;
        if self.cache.ok {
            self.last = [self.last[1], self.cache.cost];
            if let Some(tol) = self.problem.feasibility_tolerance() {
                let worst = self.cache.cons.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
                if worst <= tol && self.best.as_ref().map_or(true, |b| self.cache.cost < b.1) {
                    self.best = Some((z.to_vec(), self.cache.cost));
                }
            }
        }
        (self.progress)(&Progress {
            evaluations: self.done + self.evaluations,
            ratio: self.cache.cost,
            elapsed: self.start.elapsed(),
            duration: self.duration,
        });
    }

    /// "; its last two evaluations changed the cost by … relative", when they are finite.
    fn reached(&self) -> String {
        let [a, b] = self.last;
        if ((a - b) / b).is_finite() {
            format!(
                "; its last two evaluations changed the cost by {:.1e} relative",
                ((a - b) / b).abs()
            )
        } else {
            String::new()
        }
    }
}

/// c = T z.
fn to_c(t: &DMatrix<f64>, z: &[f64]) -> Vec<f64> {
    (t * DVector::from_column_slice(z)).as_slice().to_vec()
}

impl<'a> Optimizer<'a> {
    /// The optimiser of `spec.cost` for `robot` on `base` under `limits`, reporting to `progress`.
    /// The joint torques are those of the arm `limits.torque` carries (massless without one);
    /// [`Optimizer::with_arm`] gives the arm for a torque cost without torque bounds.
    pub fn new(
        robot: &'a Robot,
        base: &'a Base,
        limits: &'a Limits,
        spec: &'a OptimizeSpec,
        progress: &'a mut dyn FnMut(&Progress),
    ) -> Self {
        Optimizer {
            robot,
            base,
            arm: limits.torque.and_then(|t| t.arm),
            limits,
            spec,
            progress,
            statuses: Vec::new(),
            path: None,
            zones: None,
            serial: None,
        }
    }

    /// The same optimiser for the serial base of `serial`: its per-joint bounds, its joint ranges
    /// and its zones (with the chain's links) are constraints at every constraint point, read
    /// from the joints integrated along each member (`plan::serial_nodes`), and every returned
    /// plan passes the serial continuous check. The base-point limits stay those of `limits`
    /// (whose per-joint channels are empty), checked on `base`.
    pub fn with_serial(mut self, serial: SerialOpt<'a>) -> Self {
        self.serial = Some(serial);
        self
    }

    /// The same optimiser with the keep-out zones `zones` as constraints of its programs: at
    /// every constraint point each link's clearance from each zone stays positive, and the
    /// returned plan passes the continuous keep-out check ([`KeepOut::check`]) beside the limits'.
    pub fn with_keep_out(mut self, zones: &'a KeepOut) -> Self {
        self.zones = Some(zones).filter(|z| !z.is_empty());
        self
    }

    /// The same optimiser along the path `shape` from `start` to `goal`: its family is the
    /// timing laws of that path (`plan::timing_family`), its minimal plans the path plans of
    /// the lowest-degree law, and [`Optimizer::shortest`] is the time-optimal motion along it.
    pub fn along_path(mut self, shape: &'a PathShape, start: &'a [f64], goal: &'a [f64]) -> Self {
        self.path = Some((shape, start, goal));
        self
    }

    /// The family of `minimal`: its free directions, or along a path its timing laws.
    fn family(&self, maps: &mut Generic, minimal: &Plan) -> Result<Family> {
        match self.path {
            Some((shape, start, goal)) => Family::along_path(
                &plan_along(maps, start, goal, minimal.duration(), shape)?,
                self.spec.extra,
            ),
            None => Family::new(minimal, self.spec.extra),
        }
    }

    /// How each SLSQP solve of this optimiser ended so far ("FtolReached", "RoundoffLimited", ...),
    /// in order: the warm starts', the refinement rounds' and, in a shortest search, every
    /// duration's.
    pub fn solve_statuses(&self) -> &[String] {
        &self.statuses
    }

    /// The same optimiser with the arm's inertia `arm` (`None`: a massless arm) for the joint
    /// torques. Give the arm the torque bounds carry, as a scenario's `[robot.base]` does for
    /// both.
    pub fn with_arm(mut self, arm: Option<ArmInertia>) -> Self {
        self.arm = arm;
        self
    }

    /// The measure of the family of a plan with branch signs `sigma`, carrying the joint torques
    /// when a torque bound or the torque cost reads them.
    pub(super) fn measure(&self, sigma: &[f64]) -> Measure {
        let measure = Measure::new(self.robot, sigma);
        if self.limits.torque.is_some() || self.spec.cost.needs_torques() {
            measure.with_torques(*self.base, self.arm)
        } else {
            measure
        }
    }

    /// Minimises `spec.cost` over the family of `minimal` (extra free coefficients per axis)
    /// under every bound of `limits`, and returns the optimised plan beside the minimal one. The
    /// result passes [`Plan::check_feasible`] and [`LimitCheck::check`]; when no member of the
    /// family meets the limits, or the solver cannot find one, it is an error.
    pub fn optimize(&mut self, maps: &mut Generic, minimal: &Plan) -> Result<Optimized> {
        self.optimize_at(maps, minimal, None)
    }

    /// The smallest duration at which some free coefficients meet every limit, and the optimised
    /// plan there. Without vias or a path, on a two-joint base, and when the plans keep their
    /// shape in t/T, the time-optimal program of `plan::time_optimal` finds it from
    /// `search_from`. Otherwise (or
    /// when that program reaches no certified plan) the search scans down from `search_from` (the
    /// minimal plan's T*, feasible with no free terms, or max_duration when no minimal plan meets
    /// the limits; the optimiser must meet them there) by factors 0.9 until the optimiser fails,
    /// then bisects to 1e-3 relative, keeping a feasible–infeasible bracket. The plans run from
    /// `start` to `goal` through `vias`.
    pub fn shortest(
        &mut self,
        maps: &mut Generic,
        start: &[f64],
        goal: &[f64],
        vias: &[Via],
        search_from: f64,
    ) -> Result<(Optimized, OptimizedShortest)> {
        // a rest-to-rest move in the free directions: the duration is a variable of one program
        // (plan::time_optimal); along a path, through vias, or where it fails, the bisection
        // (a serial base's joints are integrated in t along each member: the program's duration
        // scale would have to ride through that integration too, so it bisects)
        if vias.is_empty() && self.path.is_none() && self.serial.is_none() {
            if let Some(found) = self.time_optimal(maps, start, goal, search_from)? {
                return Ok(found);
            }
        }
        let t0 = Instant::now();
        let mut tried = 0usize;
        let mut attempt = |this: &mut Self, maps: &mut Generic, t: f64| -> Result<Optimized> {
            tried += 1;
            let minimal = match this.path {
                Some((shape, ..)) => plan_along(maps, start, goal, t, shape)?.plan,
                None => Plan::with_vias(maps, start, goal, t, vias)?,
            };
            this.optimize_at(maps, &minimal, Some(t))
        };
        let mut hi = search_from;
        let mut best = attempt(self, maps, hi)?;
        let last_via = vias.iter().map(|v| v.t).fold(0.0, f64::max);
        let (mut lo, mut reason) = loop {
            let t = hi * 0.9;
            if t <= last_via * (1.0 + 1e-6) || t < 1e-3 * search_from {
                return Err(InputError::InvalidParameter {
                    field: "plan.limits".into(),
                    message: format!(
                        "the optimiser meets every limit down to T = {hi:.4e} s; the bounds do not bind the optimised plans, so tighten them or give a fixed duration"
                    ),
                }.into());
            }
            match attempt(self, maps, t) {
                Ok(o) => {
                    hi = t;
                    best = o;
                }
                Err(e) => break (t, e.to_string()),
            }
        };
        while hi - lo > 1e-3 * hi {
            let mid = 0.5 * (lo + hi);
            match attempt(self, maps, mid) {
                Ok(o) => {
                    hi = mid;
                    best = o;
                }
                Err(e) => {
                    lo = mid;
                    reason = e.to_string();
                }
            }
        }
        let search = OptimizedShortest {
            duration: hi,
            infeasible_below: lo,
            reason_below: reason,
            tried,
            time: t0.elapsed(),
            program: false,
        };
        Ok((best, search))
    }

    /// [`Optimizer::optimize`]; `duration` is the one the shortest search tries (for the
    /// progress line and the errors). Refinement rounds add the times where the continuous check
    /// found a limit exceeded between constraint points, up to eight rounds.
    fn optimize_at(&mut self, maps: &mut Generic, minimal: &Plan, duration: Option<f64>) -> Result<Optimized> {
        let start = Instant::now();
        let spec = self.spec;
        if spec.extra == 0 || spec.extra > MAX_EXTRA {
            return Err(InputError::InvalidParameter {
                field: "plan.optimize.extra".into(),
                message: format!("must be an integer from 1 to {MAX_EXTRA}, got {}", spec.extra),
            }
            .into());
        }
        if self.limits.zeta_margin.is_none() {
            // the default singularity guard is a fraction of the minimal plan's smallest |ζ_i^(0)|:
            // where the minimal plan reaches a singularity there is no guard, and no solve can help
            minimal
                .check_feasible(maps)
                .map_err(|e| hopeless(minimal.duration(), e))?;
        }
        // the solve works with the weights over the largest one (the optimum depends only on their
        // ratios), so that no weight near the float limit overflows a cost, a gradient or SLSQP's
        // quasi-Newton update; the costs reported are scaled back and must be finite
        let (weights, top) = spec.cost.normalised();
        let family = self.family(maps, minimal)?;
        let (quad, _) = quadrature_for(
            &mut self.measure(minimal.sigma()),
            &family,
            weights,
            &vec![0.0; family.dim()],
        )?;
        let mut attempt = Attempt {
            minimal,
            family,
            quad,
            weights,
            top,
            duration,
            start,
            minimal_cost: 0.0,
            evaluations: 0,
        };
        let (problem, mut check) = self.problem(&mut attempt)?;
        let (mut problem, mut x) = self.warm_start(problem, &mut attempt)?;
        let mut last_violation: Option<XynrError> = None;
        for round in 1..=8 {
            let solved = self.round(&mut problem, &mut attempt, &x, round)?;
            x = solved.x;
            let plan = attempt.family.plan(&x)?;
            match self.verify_all(&plan, maps, &mut check) {
                Ok(usage) => {
                    let (status, warning) = (solved.status, solved.warning);
                    return self.finish(&mut problem, attempt, plan, x, round, (status, warning), usage);
                }
                Err(rejected) if rejected.time.is_finite() => {
                    let Rejected {
                        error,
                        time,
                        exceeded,
                        zone,
                    } = *rejected;
                    // the limit peaks between constraint points: constrain that time too, and keep
                    // more of its bound free at every point
                    if let Some((quantity, value)) = exceeded {
                        for b in problem.bounds.iter_mut().filter(|b| b.quantity() == Some(quantity)) {
                            b.widen(value);
                        }
                    }
                    widen_zone(&mut problem.bounds, zone);
                    problem.nodes.push(attempt.family.jets_at(time));
                    last_violation = Some(error);
                }
                Err(rejected) => return Err(rejected.error),
            }
        }
        Err(PlanError::Infeasible {
            field: "plan.optimize".into(),
            message: format!(
                "the optimised plan still violates a limit between constraint points after 8 rounds ({}); relax [plan.limits] or lower extra",
                last_violation.map(|e| e.to_string()).unwrap_or_default()
            ),
        }.into())
    }

    /// [`verify`], and for a serial base its joints' continuous check after it
    /// ([`SerialOpt::verify`]): every limit's peak use.
    fn verify_all(
        &self,
        plan: &Plan,
        maps: &mut Generic,
        check: &mut LimitCheck,
    ) -> std::result::Result<Vec<Usage>, Box<Rejected>> {
        let mut usage = verify(plan, maps, check, self.zones)?;
        if let Some(serial) = &self.serial {
            usage.extend(serial.verify(self.robot, plan, maps)?);
        }
        Ok(usage)
    }

    /// The discretised problem at the chosen rule's nodes, with the cost scaled by the minimal
    /// plan's (stored in `attempt`), and the continuous limit check a candidate must pass. The
    /// minimal plan's cost under the given weights must be finite.
    pub(super) fn problem(&self, attempt: &mut Attempt) -> Result<(Problem, LimitCheck<'a>)> {
        let (robot, base, limits) = (self.robot, self.base, self.limits);
        let family = &attempt.family;
        let nodes: Vec<NodeJets> = attempt.quad.nodes.iter().map(|&t| family.jets_at(t)).collect();
        let mut measure = self.measure(attempt.minimal.sigma());
        let mut bounds = bounds(limits, robot.n());
        if limits.zeta_margin.is_none() {
            bounds.extend(singularity_guard(&mut measure, &nodes, family.dim())?);
        }
        bounds.extend(zone_bounds(self.zones));
        // a serial base's joint bounds and zones, on its joints integrated along the member
        let serial = match &self.serial {
            Some(s) => {
                bounds.extend(s.joint_bounds());
                bounds.extend(s.zone_bounds(robot.n()));
                Some(s.nodes(robot, family, &nodes, &mut measure)?.0)
            }
            None => None,
        };
        let check = LimitCheck::new(robot, base, limits)?;
        let mut problem = Problem {
            weights: attempt.weights,
            quad_weights: attempt.quad.weights.clone(),
            nodes,
            bounds,
            measure,
            base: Some(*base),
            scale: 1.0,
            serial,
        };
        let unit_cost = problem.cost(&vec![0.0; family.dim()])?;
        let minimal_cost = unit_cost * attempt.top;
        if !minimal_cost.is_finite() {
            return Err(InputError::InvalidParameter {
                field: "plan.optimize.cost".into(),
                message: format!(
                    "the minimal plan's cost {} overflows a double ({unit_cost:.3e} times the largest weight {:e}); lower the weights: only their ratios matter to the optimum",
                    self.spec.cost.describe(),
                    attempt.top
                ),
            }
            .into());
        }
        problem.scale = if unit_cost > 0.0 { 1.0 / unit_cost } else { 1.0 };
        attempt.minimal_cost = minimal_cost;
        Ok((problem, check))
    }

    /// The starting point of the refinement rounds: when the chosen rule is finer than the
    /// default (a quarter of the nodes or fewer), most of the way on the default rule, kept
    /// when it meets the sampled constraints; else the minimal plan (c = 0). Returns the
    /// problem to go on with (the default rule's solve leaves its bounds and measure to it).
    fn warm_start(&mut self, mut problem: Problem, attempt: &mut Attempt) -> Result<(Problem, Vec<f64>)> {
        let zero = vec![0.0; attempt.family.dim()];
        let coarse = Quadrature::default_for(attempt.minimal.duration());
        if coarse.nodes.len() >= attempt.quad.nodes.len() {
            return Ok((problem, zero));
        }
        let mut first = Problem {
            quad_weights: coarse.weights.clone(),
            nodes: coarse.nodes.iter().map(|&t| attempt.family.jets_at(t)).collect(),
            bounds: problem.bounds.clone(),
            measure: problem.measure.clone(),
            ..problem
        };
        let t = preconditioner(&mut first, &zero)?;
        let solved = self.solve(&mut first, &t, &zero, attempt, (0, self.spec.max_evals), None);
        attempt.evaluations += solved.evaluations;
        let e = first.eval(&solved.x);
        let x = if e.ok && e.cons.iter().all(|&v| v <= 0.0) {
            solved.x
        } else {
            zero
        };
        let problem = Problem {
            nodes: std::mem::take(&mut problem.nodes),
            quad_weights: std::mem::take(&mut problem.quad_weights),
            ..first
        };
        Ok((problem, x))
    }

    /// Refinement round number `round`: precondition at `x` and solve with what is left of the
    /// evaluation budget (which covers every round), and refuse a result that breaks the sampled
    /// constraints: the family has no member meeting the limits there, or the budget ran out
    /// before the solve found one.
    fn round(&mut self, problem: &mut Problem, attempt: &mut Attempt, x: &[f64], round: usize) -> Result<SolveOutcome> {
        let spec = self.spec;
        let left = spec.max_evals.saturating_sub(attempt.evaluations);
        let solved = if left == 0 {
            // the budget is spent: the last point is kept if it meets every limit, else the
            // budget is what stopped the optimisation (below)
            SolveOutcome {
                status: "MaxEvalReached".to_string(),
                x: x.to_vec(),
                warning: Some(format!(
                    "SLSQP stopped at the evaluation budget (plan.optimize.max_evaluations = {}, over all rounds) before the relative cost tolerance {:e}; the plan meets every limit but may not be optimal (raise plan.optimize.max_evaluations)",
                    spec.max_evals, spec.ftol
                )),
                evaluations: 0,
            }
        } else {
            let precondition = preconditioner(problem, x)?;
            self.solve(problem, &precondition, x, attempt, (attempt.evaluations, left), None)
        };
        attempt.evaluations += solved.evaluations;
        let e = problem.eval(&solved.x);
        let (k, worst) = e
            .cons
            .iter()
            .copied()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |m, (k, v)| if v > m.1 { (k, v) } else { m });
        if !e.ok || worst > 1e-6 {
            let nb = problem.bounds.len().max(1);
            let failing = problem
                .bounds
                .get(k % nb)
                .map(|b| (b.kind.field(self.limits), problem.nodes[k / nb].t));
            if solved.status == "MaxEvalReached" {
                // the budget stopped the solve, not the limits: the family may still meet them
                let why = failing
                    .filter(|_| e.ok)
                    .map(|(f, t)| format!("{f} still exceeded at t = {t:.4} s"))
                    .unwrap_or_else(|| "on a singular member of the family".into());
                return Err(budget_spent(
                    spec,
                    round,
                    &format!("before it found a plan meeting every limit ({why})"),
                ));
            }
            return Err(infeasible(
                self.limits,
                &solved.status,
                worst,
                attempt.duration(),
                failing.filter(|_| e.ok),
            ));
        }
        Ok(solved)
    }

    /// The optimised plan that passed the continuous check, with the statistics of its solve.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn finish(
        &self,
        problem: &mut Problem,
        attempt: Attempt,
        plan: Plan,
        x: Vec<f64>,
        rounds: usize,
        (status, warning): (String, Option<String>),
        usage: Vec<Usage>,
    ) -> Result<Optimized> {
        let cost = problem.cost(&x)? * attempt.top;
        let (_, quadrature_error) = quadrature_for(
            &mut self.measure(attempt.minimal.sigma()),
            &attempt.family,
            attempt.weights,
            &x,
        )?;
        let active = usage.iter().filter(|u| u.usage >= 0.999).cloned().collect();
        let minimal_cost = attempt.minimal_cost;
        Ok(Optimized {
            minimal: attempt.minimal.clone(),
            plan,
            coefficients: x,
            stats: SolveStats {
                minimal_cost,
                cost,
                ratio: cost / minimal_cost,
                evaluations: attempt.evaluations,
                rounds,
                time: attempt.start.elapsed(),
                constraint_points: problem.nodes.len(),
                quadrature_points: attempt.quad.nodes.len(),
                quadrature_error,
                status,
                warning,
                active,
                usage,
                joint_grid: problem.serial.as_ref().and_then(SerialNodes::grid),
            },
        })
    }

    /// One SLSQP solve from `x0`, in the variables z of c = T z (`t`), of at most `budget`
    /// evaluations after the `done` ones of the attempt so far (for the progress line); the
    /// outcome's x is back in c. `last` bounds the last variable in place of ±1e4 (the
    /// time-optimal program's duration scale, which `t` leaves as it is).
    pub(super) fn solve(
        &mut self,
        problem: &mut dyn Discretised,
        t: &DMatrix<f64>,
        x0: &[f64],
        attempt: &Attempt,
        (done, budget): (usize, usize),
        last: Option<(f64, f64)>,
    ) -> SolveOutcome {
        let spec = self.spec;
        let (dim, m) = (x0.len(), problem.m());
        let state = RefCell::new(SolveState {
            problem,
            progress: &mut *self.progress,
            t,
            cache: Eval::default(),
            done,
            evaluations: 0,
            last: [f64::NAN; 2],
            best: None,
            duration: attempt.duration,
            start: attempt.start,
        });
        let objective = |z: &[f64], g: Option<&mut [f64]>, _: &mut ()| -> f64 {
            let s = &mut *state.borrow_mut();
            s.at(z);
            // a singular member: a large cost sends the line search back
            reply(s.cache.ok, s.cache.cost, &s.cache.grad, g, 1e30)
        };
        let cons: Vec<_> = (0..m)
            .map(|k| {
                let state = &state;
                move |z: &[f64], g: Option<&mut [f64]>, _: &mut ()| -> f64 {
                    let s = &mut *state.borrow_mut();
                    s.at(z);
                    // a singular member: a violated constraint; a constraint met to rounding
                    // counts as met (ROUNDING_FEASIBLE)
                    let v = s.cache.cons[k];
                    let v = if v > 0.0 && v <= ROUNDING_FEASIBLE { 0.0 } else { v };
                    reply(s.cache.ok, v, &s.cache.cons_grad[k], g, 1.0)
                }
            })
            .collect();
        let mut bounds = vec![(-1e4, 1e4); dim];
        if let (Some(b), Some(l)) = (last, bounds.last_mut()) {
            *l = b;
        }
        let tol = slsqp::StopTols {
            ftol_rel: spec.ftol,
            ..Default::default()
        };
        let z0 = match t.clone().try_inverse() {
            Some(inv) => (inv * DVector::from_column_slice(x0)).as_slice().to_vec(),
            None => x0.to_vec(),
        };
        let out = slsqp::minimize(objective, &z0, &bounds, &cons, (), budget.max(1), Some(tol));
        drop(cons);
        let state = state.into_inner();
        let reached = state.reached();
        let best = state.best.clone();
        let (status, x, warning) = match out {
            Ok((status, x, _)) => {
                let s = format!("{status:?}");
                let warn = matches!(status, slsqp::SuccessStatus::MaxEvalReached | slsqp::SuccessStatus::MaxTimeReached)
                    .then(|| {
                        format!(
                            "SLSQP stopped at the evaluation budget (plan.optimize.max_evaluations = {}, over all rounds) before the relative cost tolerance {:e}{reached}; the plan meets every limit but may not be optimal (raise plan.optimize.max_evaluations)",
                            spec.max_evals, spec.ftol
                        )
                    });
                (s, x, warn)
            }
            Err((status, x, _)) => {
                let s = format!("{status:?}");
                let warn = Some(format!(
                    "SLSQP ended with {s} before the relative cost tolerance {:e}{reached}; the plan meets every limit but may not be optimal",
                    spec.ftol
                ));
                (s, x, warn)
            }
        };
        self.statuses.push(status.clone());
        SolveOutcome {
            status,
            x: to_c(t, &best.map_or(x, |b| b.0)),
            warning,
            evaluations: state.evaluations,
        }
    }
}

/// Without `zeta_margin`, the bounds that keep every |ζ_i^(0)| above [`DEFAULT_ZETA_FRACTION`]
/// of the minimal plan's smallest at `nodes` (the minimal plan is c = 0 of `dim` coefficients).
pub(super) fn singularity_guard(measure: &mut Measure, nodes: &[NodeJets], dim: usize) -> Result<Vec<Bound>> {
    let n = measure.n();
    let mut zmin = vec![f64::INFINITY; n];
    let mut zeta = vec![0.0; n];
    let zero = vec![0.0; dim];
    for node in nodes {
        measure.real(node, &zero, &mut zeta)?;
        for (m, z) in zmin.iter_mut().zip(&zeta) {
            *m = m.min(z.abs());
        }
    }
    Ok(zmin
        .iter()
        .enumerate()
        .map(|(i, z)| Bound::new(Kind::Zeta(i), DEFAULT_ZETA_FRACTION * z))
        .collect())
}

/// The error of a duration at which the minimal plan is singular and no zeta_margin is set.
fn hopeless(duration: f64, e: XynrError) -> XynrError {
    InputError::InvalidParameter {
        field: "plan.duration".into(),
        message: format!(
            "the minimal plan over {duration} s is infeasible ({e}), so the optimiser has no singularity margin to keep (a fraction of the minimal plan's smallest |zeta_i^(0)|) and no solve is started; use a longer plan.duration, or set plan.limits.zeta_margin for the optimiser to keep"
        ),
    }
    .into()
}

/// The error of an optimisation whose evaluation budget ran out `when`, after `rounds` rounds.
fn budget_spent(spec: &OptimizeSpec, rounds: usize, when: &str) -> XynrError {
    InputError::InvalidParameter {
        field: "plan.optimize.max_evaluations".into(),
        message: format!(
            "SLSQP stopped at the evaluation budget of {} evaluations (over all rounds; {rounds} round(s) run) {when}; raise plan.optimize.max_evaluations",
            spec.max_evals
        ),
    }
    .into()
}

/// What the optimiser gets for one function at a point: its value (gradient into `g` if asked),
/// or, when the cached member was singular, `fallback` with a zero gradient.
fn reply(ok: bool, value: f64, grad: &[f64], g: Option<&mut [f64]>, fallback: f64) -> f64 {
    match (ok, g) {
        (true, Some(g)) => g.copy_from_slice(grad),
        (false, Some(g)) => g.fill(0.0),
        (_, None) => {}
    }
    if ok {
        value
    } else {
        fallback
    }
}

/// The error of a solve that ends outside the limits; `failing` is the limit of the worst
/// constraint and its time (none when the solver ended on a singular member of the family).
fn infeasible(limits: &Limits, status: &str, worst: f64, duration: f64, failing: Option<(String, f64)>) -> XynrError {
    let (field, which) = match failing {
        Some((f, t)) => (
            if f.starts_with("plan.limits.") || f.starts_with(RANGE_LIMIT) || f.starts_with("robot.base.q_min") {
                f.clone()
            } else if f.starts_with("plan.keep_out[") {
                // the zone's field, without the link named after it
                f.split(' ').next().unwrap_or(&f).to_string()
            } else {
                "plan.limits".to_string()
            },
            format!("{f} cannot be met (worst at t = {t:.4} s, {worst:.3e} of its squared bound above it)"),
        ),
        None => (
            "plan.limits".to_string(),
            "the solver ended on a singular member of the family".to_string(),
        ),
    };
    PlanError::Infeasible {
        field,
        message: format!(
            "no plan of the optimiser's family over {duration} s meets every limit ({limits_list}): {which}; SLSQP ended with {status}; relax the limits, give a longer duration, or raise plan.optimize.extra",
            limits_list = limit_names(limits)
        ),
    }.into()
}

fn limit_names(limits: &Limits) -> String {
    let mut v = Vec::new();
    for (name, on) in [
        ("accel", limits.accel.is_some()),
        ("base_speed", limits.base_speed.is_some()),
        ("joint_speed", limits.joint_speed.is_some()),
        ("joint_accel", limits.joint_accel.is_some()),
        ("force", limits.force.is_some()),
        ("torque", limits.torque.is_some()),
        ("zeta_margin", limits.zeta_margin.is_some()),
        ("robot.base.limits", limits.joint_range.is_some()),
    ] {
        if on {
            v.push(name);
        }
    }
    if limits.zeta_margin.is_none() {
        v.push("the default singularity margin");
    }
    v.join(", ")
}

/// The change of variables c = T z SLSQP works in: T = L⁻ᵀ for the scaled cost's Gauss–Newton
/// matrix H = L Lᵀ at c0 (with a ridge of 1e-10 of its largest diagonal entry, so directions the
/// cost does not see stay finite), or the identity when H is not positive definite.
pub(super) fn preconditioner(problem: &mut Problem, c0: &[f64]) -> Result<DMatrix<f64>> {
    let dim = c0.len();
    let mut h = problem.gauss_newton(c0)? * problem.scale;
    let ridge = 1e-10 * h.diagonal().max();
    for i in 0..dim {
        h[(i, i)] += ridge;
    }
    Ok(h.cholesky()
        .and_then(|ch| ch.l().transpose().try_inverse())
        .filter(|t| t.iter().all(|v| v.is_finite()))
        .unwrap_or_else(|| DMatrix::identity(dim, dim)))
}

#[cfg(test)]
mod field_tests {
    use super::*;

    /// A joint range's constraint names the field its range came from: robot.base.limits for a
    /// two-joint base, q_min..q_max for a serial base (whose two-joint channels are empty), and
    /// an infeasible solve's error carries that field.
    #[test]
    fn a_range_constraint_names_the_field_it_came_from() {
        let range = Kind::Range(1, [-1.0, 2.0]);
        let two = Limits {
            joint_range: Some([[-3.0, 3.0], [-1.0, 2.0]]),
            ..Limits::default()
        };
        assert_eq!(range.field(&two), "robot.base.limits[1]");
        let serial = Limits::default();
        let field = range.field(&serial);
        assert_eq!(field, "robot.base.q_min[1]..q_max[1]");
        let e = infeasible(&serial, "Failure", 0.5, 4.0, Some((field.clone(), 1.25)));
        match e {
            XynrError::Plan(PlanError::Infeasible { field: f, message }) => {
                assert_eq!(f, field);
                assert!(
                    message.contains("robot.base.q_min[1]..q_max[1] cannot be met"),
                    "{message}"
                );
            }
            other => panic!("expected Infeasible, got {other:?}"),
        }
    }
}
