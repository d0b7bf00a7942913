//! The plan optimiser's family and what it measures along it: the minimal plan plus `extra` free
//! directions per axis that keep every boundary condition and via point, and at any time the
//! quantities the costs integrate and the limits bound, with exact gradients in the free
//! coefficients (forward-mode dual numbers pushed through the maps' own LRAP chain).

use crate::error::MapError;
use crate::error::Result;
use crate::maps::generic::{Chain, ChainScratch};
use crate::maps::jet::Scalar;
use crate::model::arm::{whole_robot_torques_of, ArmInertia};
use crate::model::base::Base;
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::plan::path::PathPlan;
use crate::plan::planner::Plan;
use crate::plan::timing_family::{compose_jet, TimingLaws};
use nalgebra::{Const, SVector, U1};
use num_dual::{Derivative, Dual64, DualSVec64};
use std::sync::Arc;

/// Free directions one vector-dual pass carries ([`Measure::along_lanes`]): extra = 4 (8 free
/// coefficients) is one pass, extra = 8 two; unused lanes of the last pass carry zeros.
pub(crate) const LANES: usize = 8;

/// A number carrying its derivatives along [`LANES`] free coefficients at once.
pub(crate) type Lanes = DualSVec64<LANES>;

/// A number of the measure's passes whose derivatives are written into rows of a Jacobian:
/// [`Dual64`] carries one free direction, [`Lanes`] up to [`LANES`] consecutive ones.
pub(crate) trait Directions: Scalar {
    /// Writes the derivatives into `row`, the first at index `first`, none past its end.
    fn spread(&self, row: &mut [f64], first: usize);
    /// The links' cos θ_j and sin θ_j jets of `measure`'s last pass in this number type
    /// ([`Measure::along`] or [`Measure::along_scaled`] for [`Dual64`], [`Measure::along_lanes`]
    /// for [`Lanes`]).
    fn last_pass(measure: &Measure) -> (&[Self], &[Self]);
}

impl Directions for Dual64 {
    fn spread(&self, row: &mut [f64], first: usize) {
        row[first] = self.eps;
    }
    fn last_pass(measure: &Measure) -> (&[Self], &[Self]) {
        (&measure.dual.c, &measure.dual.s)
    }
}

impl Directions for Lanes {
    fn spread(&self, row: &mut [f64], first: usize) {
        let eps = self.eps.unwrap_generic(Const::<LANES>, U1);
        let end = row.len().min(first + LANES);
        row[first..end].copy_from_slice(&eps.as_slice()[..end - first]);
    }
    fn last_pass(measure: &Measure) -> (&[Self], &[Self]) {
        (&measure.lanes.c, &measure.lanes.s)
    }
}

/// The minimal plan and its free directions: plan(c) has Bernstein control points
/// elevated(minimal) + Σ_i c_i φ_i on x (i < extra) and on y (i ≥ extra). Along a given path
/// (`Family::along_path`) the `extra` coefficients move the timing law instead
/// (`plan::timing_family`), and the jets are those of s(t), composed with the path by the measure.
#[derive(Debug, Clone)]
pub struct Family {
    minimal: Plan,
    extra: usize,
    base: [Vec<f64>; 2],
    dirs: Vec<Vec<f64>>,
    /// Each direction as a plan of its own (on x, y zero), to evaluate its jet.
    dir_plans: Vec<Plan>,
    /// Along a path: its timing laws, and the base law s₀ as an x-axis plan.
    timing: Option<(TimingLaws, Plan)>,
}

impl Family {
    /// The family of `minimal` with `extra` free coefficients per axis.
    pub fn new(minimal: &Plan, extra: usize) -> Result<Family> {
        let (base, dirs) = minimal.free_directions(extra);
        let zeros = vec![0.0; base[0].len()];
        let dir_plans = dirs
            .iter()
            .map(|d| minimal.with_control_points([d.clone(), zeros.clone()]))
            .collect::<Result<Vec<_>>>()?;
        Ok(Family {
            minimal: minimal.clone(),
            extra,
            base,
            dirs,
            dir_plans,
            timing: None,
        })
    }

    /// The timing-law family of the path plan `pp` with `extra` free coefficients (all on s(t):
    /// the path stays fixed); its minimal plan is `pp`'s.
    pub(crate) fn along_path(pp: &PathPlan, extra: usize) -> Result<Family> {
        let (laws, base_plan, dir_plans) = TimingLaws::new(pp, extra)?;
        Ok(Family {
            minimal: pp.plan.clone(),
            extra,
            base: [Vec::new(), Vec::new()],
            dirs: Vec::new(),
            dir_plans,
            timing: Some((laws, base_plan)),
        })
    }

    /// Whether the free coefficients move the timing law along a fixed path.
    pub fn is_timing(&self) -> bool {
        self.timing.is_some()
    }

    /// The plan without free terms.
    pub fn minimal(&self) -> &Plan {
        &self.minimal
    }
    /// Free coefficients per axis.
    pub fn extra(&self) -> usize {
        self.extra
    }
    /// Number of free coefficients (both axes; along a path, the timing law's `extra`).
    pub fn dim(&self) -> usize {
        if self.timing.is_some() {
            self.extra
        } else {
            2 * self.extra
        }
    }

    /// The member with free coefficients `c` (x's first, then y's; along a path, s's). A
    /// timing law that runs backwards along the path is refused (`plan.optimize`).
    pub fn plan(&self, c: &[f64]) -> Result<Plan> {
        if let Some((laws, _)) = &self.timing {
            return laws.plan(c);
        }
        let e = self.extra;
        let ctrl = [0, 1].map(|a| {
            let mut p = self.base[a].clone();
            for (i, d) in self.dirs.iter().enumerate() {
                let ci = c[a * e + i];
                for (pk, dk) in p.iter_mut().zip(d) {
                    *pk += ci * dk;
                }
            }
            p
        });
        self.minimal.with_control_points(ctrl)
    }

    /// The jets at time t that [`Measure`] combines: the minimal plan's (x, y) and each
    /// direction's (orders 0..=2n+2); along a path, s₀'s on x (y zero) and each direction's,
    /// with the path the measure composes them with.
    pub fn jets_at(&self, t: f64) -> NodeJets {
        let k = 2 * self.minimal.n() + 3;
        let (mut x, mut y) = (vec![0.0; k], vec![0.0; k]);
        let mut path = None;
        match &self.timing {
            Some((laws, base_plan)) => {
                base_plan.jet_at(t, &mut x, &mut y);
                x[0] -= self.minimal.origin()[0];
                y.fill(0.0);
                path = Some(laws.mono().clone());
            }
            None => self.minimal.jet_at(t, &mut x, &mut y),
        }
        let mut dirs = Vec::with_capacity(self.extra);
        let (mut dx, mut dy) = (vec![0.0; k], vec![0.0; k]);
        let o = self.minimal.origin();
        for p in &self.dir_plans {
            p.jet_at(t, &mut dx, &mut dy);
            // the direction's plan carries the minimal plan's origin; its jet is relative
            dx[0] -= o[0];
            dirs.push(dx.clone());
        }
        NodeJets { t, x, y, dirs, path }
    }
}

/// The jets of the family at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeJets {
    pub t: f64,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub dirs: Vec<Vec<f64>>,
    /// Along a path: P(s)'s monomial coefficients (absolute). Then `x` and `dirs` are jets of
    /// the timing law s(t), and CP_n's jet is P composed with s = x + Σ c_i dirs_i.
    pub path: Option<Arc<Vec<[f64; 2]>>>,
}

/// What the costs and the limits read at one time of the nominal plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantities<T> {
    /// (x0, y0), the base point (the joint limits read it through the base's inverse kinematics).
    pub base_pos: [T; 2],
    /// (ẍ0, ÿ0), the base acceleration.
    pub base_acc: [T; 2],
    /// (ẋ0, ẏ0).
    pub base_vel: [T; 2],
    /// Σ θ̇_i² = Σ |ė_i|² (e_i the unit vector of link i).
    pub swing: T,
    /// F of Eq. (3) on the nominal.
    pub force: [T; 2],
    /// The whole robot's joint torques (τ1, τ2), when the measure has the arm
    /// ([`Measure::with_torques`]); zero otherwise.
    pub torque: [T; 2],
}

/// Work jets of one scalar type.
#[derive(Debug, Clone)]
struct Work<T> {
    cx: Vec<T>,
    cy: Vec<T>,
    buf: [Vec<T>; 8],
    c: Vec<T>,
    s: Vec<T>,
    lrap: Vec<T>,
}

impl<T: Scalar> Work<T> {
    fn new(n: usize) -> Self {
        let w = 2 * n + 3;
        Work {
            cx: vec![T::zero(); w],
            cy: vec![T::zero(); w],
            buf: std::array::from_fn(|_| vec![T::zero(); w]),
            c: vec![T::zero(); n * w],
            s: vec![T::zero(); n * w],
            lrap: vec![T::zero(); n],
        }
    }
}

/// Evaluates `Quantities` and the LRAP accelerations ζ_i^(0) from a CP_n jet, in `f64` or
/// along one direction of the free coefficients (dual numbers).
#[derive(Debug, Clone)]
pub struct Measure {
    n: usize,
    l: Vec<f64>,
    dl: Vec<f64>,
    g0: f64,
    /// Total passive mass and the first moments S_j of Eq. (5).
    mass: f64,
    moments: Vec<f64>,
    sigma: Vec<f64>,
    /// The base and the arm's inertia whose joint torques the quantities carry, if asked for.
    torques: Option<(Base, Option<ArmInertia>)>,
    real: Work<f64>,
    dual: Work<Dual64>,
    lanes: Work<Lanes>,
}

impl Measure {
    /// For `robot` along plans with branch signs `sigma`.
    pub fn new(robot: &Robot, sigma: &[f64]) -> Measure {
        let n = robot.n();
        let mut dl = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                dl[i * n + j] = robot.lambda(i, j) - robot.l()[j];
            }
        }
        let plant = ChainPlant::from_robot(robot);
        Measure {
            n,
            l: robot.l().to_vec(),
            dl,
            g0: robot.g0(),
            mass: plant.total_mass(),
            moments: (0..n).map(|j| plant.first_moment(j)).collect(),
            sigma: sigma.to_vec(),
            torques: None,
            real: Work::new(n),
            dual: Work::new(n),
            lanes: Work::new(n),
        }
    }

    /// The same measure, with the joint torques of the whole robot on `base` with the arm's
    /// inertia `arm` (`None`: a massless arm) in every `Quantities`: through the base's inverse
    /// kinematics of the base point's jet, so a member of the family that crosses a kinematic
    /// singularity is an error, as for the joint limits.
    pub fn with_torques(mut self, base: Base, arm: Option<ArmInertia>) -> Measure {
        self.torques = Some((base, arm));
        self
    }

    /// Number of passive links.
    pub fn n(&self) -> usize {
        self.n
    }
    /// g0 (m/s²).
    pub fn g0(&self) -> f64 {
        self.g0
    }

    /// The quantities at a node for coefficients `c`; `zeta` gets ζ_1^(0)..ζ_n^(0).
    pub fn real(&mut self, node: &NodeJets, c: &[f64], zeta: &mut [f64]) -> Result<Quantities<f64>> {
        let mut work = std::mem::replace(&mut self.real, Work::new(0));
        fill(&mut work, node, c, |v, _| v);
        let r = self.eval(&mut work, zeta);
        self.real = work;
        r
    }

    /// The same, each number carrying its derivative along free coefficient `dir`.
    pub fn along(&mut self, node: &NodeJets, c: &[f64], dir: usize, zeta: &mut [Dual64]) -> Result<Quantities<Dual64>> {
        let e = node.dirs.len();
        let mut work = std::mem::replace(&mut self.dual, Work::new(0));
        fill(&mut work, node, c, |v, (axis, k)| {
            let eps = if dir / e == axis { node.dirs[dir % e][k] } else { 0.0 };
            Dual64::new(v, eps)
        });
        let r = self.eval(&mut work, zeta);
        self.dual = work;
        r
    }

    /// The same, in one pass, each number carrying its derivatives along the free coefficients
    /// `first..first + LANES` (zeros past the last coefficient): the cost of a pass is then
    /// shared by [`LANES`] directions, and each lane's arithmetic is that of [`Measure::along`]
    /// for its direction.
    pub(crate) fn along_lanes(
        &mut self,
        node: &NodeJets,
        c: &[f64],
        first: usize,
        zeta: &mut [Lanes],
    ) -> Result<Quantities<Lanes>> {
        let e = node.dirs.len();
        let mut work = std::mem::replace(&mut self.lanes, Work::new(0));
        fill(&mut work, node, c, |v, (axis, k)| {
            let eps = SVector::<f64, LANES>::from_fn(|j, _| {
                let dir = first + j;
                if dir < 2 * e && dir / e == axis {
                    node.dirs[dir % e][k]
                } else {
                    0.0
                }
            });
            Lanes::new(v, Derivative::some(eps))
        });
        let r = self.eval(&mut work, zeta);
        self.lanes = work;
        r
    }

    /// The same quantities with the duration scaled by `s` (T = s T0, `node`'s jets taken at
    /// T0): a rest-to-rest member keeps its shape in λ = t/T, so the jet of order k scales by
    /// s^-k. Each number carries its derivative along free coefficient `dir` (`dir` < the number
    /// of free coefficients) or, for `dir` equal to it, along s: −k s^-k-1 times the order-k
    /// entry, exact.
    pub fn along_scaled(
        &mut self,
        node: &NodeJets,
        c: &[f64],
        s: f64,
        dir: usize,
        zeta: &mut [Dual64],
    ) -> Result<Quantities<Dual64>> {
        let e = node.dirs.len();
        let mut work = std::mem::replace(&mut self.dual, Work::new(0));
        fill(&mut work, node, c, |v, (axis, k)| {
            let scale = s.powi(-(k as i32));
            let eps = if dir == 2 * e {
                -(k as f64) * v * scale / s
            } else if dir / e == axis {
                node.dirs[dir % e][k] * scale
            } else {
                0.0
            };
            Dual64::new(v * scale, eps)
        });
        let r = self.eval(&mut work, zeta);
        self.dual = work;
        r
    }

    /// ė_j = (d/dt cos θ_j, d/dt sin θ_j) of every link, x then y per link, from the last
    /// [`Measure::along`]: the swing cost's residuals (its integrand is their squared sum).
    pub fn link_rates_along(&self, out: &mut [Dual64]) {
        let jw = 2 * self.n + 3;
        for j in 0..self.n {
            out[2 * j] = self.dual.c[j * jw + 1];
            out[2 * j + 1] = self.dual.s[j * jw + 1];
        }
    }

    /// The passive joints from the last pass in `T` ([`Measure::along`] or
    /// [`Measure::along_scaled`] for [`Dual64`], [`Measure::along_lanes`] for [`Lanes`]): the
    /// base point `base`, then each link's far end, CP_n last (the keep-out constraints' links).
    pub(crate) fn joints_along<T: Directions>(&self, base: [T; 2], out: &mut Vec<[T; 2]>) {
        let jw = 2 * self.n + 3;
        let (c, s) = T::last_pass(self);
        out.clear();
        out.push(base);
        for j in 0..self.n {
            let p = out[j];
            out.push([p[0] + c[j * jw] * self.l[j], p[1] + s[j * jw] * self.l[j]]);
        }
    }

    fn eval<T: Scalar>(&self, w: &mut Work<T>, zeta: &mut [T]) -> Result<Quantities<T>> {
        let (n, jw) = (self.n, 2 * self.n + 3);
        let chain = Chain {
            n,
            w: jw,
            dl: &self.dl,
            g0: self.g0,
        };
        let [xt, yt, anx, any, ax, ay, sq, zj] = &mut w.buf;
        chain.run(
            &self.sigma,
            &w.cx,
            &w.cy,
            0,
            &mut w.lrap,
            ChainScratch {
                xt,
                yt,
                anx,
                any,
                ax,
                ay,
                sq,
                zj,
                c: &mut w.c,
                s: &mut w.s,
            },
        )?;
        zeta.copy_from_slice(&w.lrap);
        let (xt, yt) = (&w.buf[0], &w.buf[1]);
        // x0 = CP − Σ l_j e_j: Taylor coefficients 0, 1 and 2 give position, velocity and half the
        // acceleration
        let (mut pos, mut vel, mut acc) = ([xt[0], yt[0]], [xt[1], yt[1]], [xt[2], yt[2]]);
        let (mut swing, mut moment) = (T::zero(), [T::zero(); 2]);
        for j in 0..n {
            let (c1, s1, c2, s2) = (w.c[j * jw + 1], w.s[j * jw + 1], w.c[j * jw + 2], w.s[j * jw + 2]);
            pos[0] -= w.c[j * jw] * self.l[j];
            pos[1] -= w.s[j * jw] * self.l[j];
            vel[0] -= c1 * self.l[j];
            vel[1] -= s1 * self.l[j];
            acc[0] -= c2 * self.l[j];
            acc[1] -= s2 * self.l[j];
            swing += c1 * c1 + s1 * s1;
            moment[0] += c2 * (2.0 * self.moments[j]);
            moment[1] += s2 * (2.0 * self.moments[j]);
        }
        let base_acc = [acc[0] * 2.0, acc[1] * 2.0];
        // Eq. (3) on the nominal is the rate of the chain's momentum plus its weight:
        // F = M ẍ0 + Σ_j S_j ë_j + (0, g0 M), with the passive dynamics holding along the plan
        // (the test compares it with the Eq. (3) evaluator).
        let force = [
            base_acc[0] * self.mass + moment[0],
            base_acc[1] * self.mass + moment[1] + self.g0 * self.mass,
        ];
        let torque = match &self.torques {
            Some((base, arm)) => {
                let joints = base.joints_of(pos, vel, base_acc)?;
                whole_robot_torques_of(base, arm.as_ref(), self.g0, &joints, force)
            }
            None => [T::zero(); 2],
        };
        let q = Quantities {
            base_pos: pos,
            base_acc,
            base_vel: vel,
            swing,
            force,
            torque,
        };
        if !(finite(&q) && zeta.iter().all(|z| z.re().is_finite())) {
            return Err(MapError::Overflow {
                what: "optimiser quantities",
            }
            .into());
        }
        Ok(q)
    }
}

fn finite<T: Scalar>(q: &Quantities<T>) -> bool {
    q.base_acc
        .iter()
        .chain(&q.base_pos)
        .chain(&q.base_vel)
        .chain(&q.force)
        .chain(&q.torque)
        .chain(std::iter::once(&q.swing))
        .all(|v| v.re().is_finite())
}

/// Jets = minimal + Σ c_i direction_i, each entry made a scalar by `make(value, (axis, order))`.
/// Along a path the sum is s's jet (all on "axis" 0), and CP_n's is P composed with it.
fn fill<T: Scalar>(w: &mut Work<T>, node: &NodeJets, c: &[f64], make: impl Fn(f64, (usize, usize)) -> T) {
    let e = node.dirs.len();
    if let Some(mono) = &node.path {
        let [s, sig, tmp, ..] = &mut w.buf;
        for k in 0..w.cx.len() {
            let mut v = node.x[k];
            for (i, d) in node.dirs.iter().enumerate() {
                v += c[i] * d[k];
            }
            s[k] = make(v, (0, k));
        }
        compose_jet(mono, s, &mut w.cx, &mut w.cy, sig, tmp);
        return;
    }
    for (axis, (out, base)) in [(&mut w.cx, &node.x), (&mut w.cy, &node.y)].into_iter().enumerate() {
        for k in 0..out.len() {
            let mut v = base[k];
            for (i, d) in node.dirs.iter().enumerate() {
                v += c[axis * e + i] * d[k];
            }
            out[k] = make(v, (axis, k));
        }
    }
}
