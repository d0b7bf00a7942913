//! A serial base's joints at the optimiser's constraint points, with their exact derivatives in
//! the free coefficients: the redundancy rule's ODE q̇ = f(q, ṗ(t), φ_d) integrated by classical
//! Runge–Kutta in the dual numbers of one pass, on a grid that lands on every constraint time.
//!
//! For a two-joint base the joints at a node are a closed-form function of the base point there;
//! for a serial base q(t) depends on the whole plan before t, so the gradient of a joint bound is
//! that of the discretised trajectory (forward sensitivity: the same RK4 steps with every number
//! carrying its derivatives). The grid's stage times and their family jets do not depend on the
//! coefficients and are built once per set of constraint times; the steps are chosen once per
//! problem on the minimal plan ([`choose_step`]): every step halved until the joints at every
//! constraint time agree with those of the grid with every step halved again to [`JOINT_TOL`].

use crate::error::Result;
use crate::model::serial::SerialBase;
use crate::model::serial_dynamics::SerialDynamics;
use crate::plan::family::{Family, Lanes, Measure, NodeJets, LANES};
use num_dual::{Dual, DualNum};

/// How far the joints at the constraint times (rad for R, m for P) may move when the
/// integration step is halved, on the minimal plan: the grid's stated accuracy.
pub const JOINT_TOL: f64 = 1e-9;

/// No step is longer than the duration over this: the coarsest grid splits each gap between
/// consecutive constraint times into steps no longer than that, and finer grids split each of
/// those steps into 2, 4, ... equal ones.
const FIRST_DIVISIONS: usize = 16;

/// The finest grid tried splits every step of the coarsest in this many (its error is then
/// reported as found).
const MAX_SPLIT: usize = 256;

/// The integration grid the optimiser chose for a serial base's joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointGrid {
    /// Each step of the coarsest grid is split in this many.
    pub split: usize,
    /// Longest RK4 step (s) and the steps over the plan at the last constraint points.
    pub step: f64,
    pub steps: usize,
    /// Largest change of a joint at a constraint time on the minimal plan when every step is
    /// halved (rad for R joints, m for P).
    pub error: f64,
}

/// The stage times of RK4 steps that land on every time of `times` (in [0, duration]): each gap
/// between consecutive times split into ⌈gap / h⌉ · `split` equal steps; each step's start,
/// middle and end in order, the end shared with the next step's start; and for each time of
/// `times` the index of its grid point.
fn grid_times(times: &[f64], duration: f64, h: f64, split: usize) -> (Vec<f64>, Vec<usize>) {
    let mut breaks: Vec<f64> = times.iter().copied().filter(|t| *t > 0.0).collect();
    breaks.push(duration);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let mut pts = vec![0.0];
    let mut t0 = 0.0;
    for &b in &breaks {
        let n = ((b - t0) / h).ceil().max(1.0) as usize * split;
        let hs = (b - t0) / n as f64;
        for k in 0..n {
            let a = t0 + k as f64 * hs;
            pts.push(a + 0.5 * hs);
            pts.push(if k + 1 == n { b } else { a + hs });
        }
        t0 = b;
    }
    let at = times
        .iter()
        .map(|&t| {
            if t <= 0.0 {
                return 0;
            }
            // the step ends are the even points
            let k = pts.partition_point(|&p| p < t);
            if k % 2 == 0 {
                k
            } else {
                k + 1
            }
        })
        .collect();
    (pts, at)
}

/// The joint trajectory at the constraint points of a serial base: the grid for the current set
/// of constraint times, with its stage jets.
#[derive(Debug, Clone)]
pub(crate) struct SerialNodes {
    base: SerialBase,
    /// (φ_d, φ̇_d) of the orientation rule (zero otherwise).
    end: [f64; 2],
    q0: Vec<f64>,
    family: Family,
    /// The coarsest grid's longest step, and how many steps each of its steps is split in.
    step: f64,
    split: usize,
    /// The constraint times the grid was built for, in node order.
    times: Vec<f64>,
    stage: Vec<NodeJets>,
    /// Grid point of each constraint time.
    at: Vec<usize>,
    /// The step's choice on the minimal plan ([`choose_step`]).
    chosen: Option<JointGrid>,
    /// The whole robot on the chain, for the joint torques (when a torque bound reads them).
    dynamics: Option<SerialDynamics>,
}

/// [q, q̇, q̈] of every joint at one constraint point.
pub(crate) type NodeJoints<T> = [Vec<T>; 3];

impl SerialNodes {
    /// For `base` starting at `q0` (the plan's start joints), holding `phi` under the
    /// orientation rule, along members of `family`, with RK4 steps of at most `step`.
    pub(crate) fn new(base: &SerialBase, phi: Option<f64>, q0: &[f64], family: &Family, step: f64) -> SerialNodes {
        SerialNodes {
            base: base.clone(),
            end: [phi.unwrap_or(0.0), 0.0],
            q0: q0.to_vec(),
            family: family.clone(),
            step,
            split: 1,
            times: Vec::new(),
            stage: Vec::new(),
            at: Vec::new(),
            chosen: None,
            dynamics: None,
        }
    }

    /// The same, with the joint torques of `dynamics` for the torque bounds.
    pub(crate) fn with_dynamics(mut self, dynamics: SerialDynamics) -> SerialNodes {
        self.dynamics = Some(dynamics);
        self
    }

    /// The whole robot on the chain, when the torque bounds need it.
    pub(crate) fn dynamics(&self) -> Option<&SerialDynamics> {
        self.dynamics.as_ref()
    }

    /// How the step was chosen ([`choose_step`]), with the steps of the last grid built.
    pub(crate) fn grid(&self) -> Option<JointGrid> {
        self.chosen.map(|g| JointGrid {
            steps: self.steps(),
            step: self
                .stage
                .windows(3)
                .step_by(2)
                .map(|w| w[2].t - w[0].t)
                .fold(0.0, f64::max),
            ..g
        })
    }

    /// The chain.
    pub(crate) fn base(&self) -> &SerialBase {
        &self.base
    }

    /// Builds the grid for the constraint times `times` unless it was built for them.
    fn grid_for(&mut self, times: &[f64]) {
        if self.times == times {
            return;
        }
        let (pts, at) = grid_times(times, self.family.minimal().duration(), self.step, self.split);
        self.stage = pts.iter().map(|&t| self.family.jets_at(t)).collect();
        self.at = at;
        self.times = times.to_vec();
    }

    /// Steps of the grid for the last constraint times.
    pub(crate) fn steps(&self) -> usize {
        self.stage.len() / 2
    }

    /// The joints at every node of `nodes` for coefficients `c`, one vector-dual pass per
    /// [`LANES`] coefficients: for pass p, element p holds each node's [q, q̇, q̈] with the
    /// derivatives along coefficients p·LANES.. .
    #[inline(never)]
    pub(crate) fn lanes(
        &mut self,
        nodes: &[NodeJets],
        measure: &mut Measure,
        c: &[f64],
    ) -> Result<Vec<Vec<NodeJoints<Lanes>>>> {
        let times: Vec<f64> = nodes.iter().map(|n| n.t).collect();
        self.grid_for(&times);
        let mut zeta = vec![Lanes::from(0.0); measure.n()];
        let mut out = Vec::new();
        for first in (0..c.len().max(1)).step_by(LANES) {
            let mut motion = Vec::with_capacity(self.stage.len());
            for node in &self.stage {
                let q = measure.along_lanes(node, c, first, &mut zeta)?;
                motion.push([q.base_vel, q.base_acc]);
            }
            out.push(self.joints(&motion)?);
        }
        Ok(out)
    }

    /// The same in `f64` (c's member, no derivatives).
    pub(crate) fn real(
        &mut self,
        nodes: &[NodeJets],
        measure: &mut Measure,
        c: &[f64],
    ) -> Result<Vec<NodeJoints<f64>>> {
        let times: Vec<f64> = nodes.iter().map(|n| n.t).collect();
        self.grid_for(&times);
        let mut zeta = vec![0.0; measure.n()];
        let mut motion = Vec::with_capacity(self.stage.len());
        for node in &self.stage {
            let q = measure.real(node, c, &mut zeta)?;
            motion.push([q.base_vel, q.base_acc]);
        }
        self.joints(&motion)
    }

    /// RK4 along the grid with the base point's (ṗ, p̈) at every grid point; each node's q, q̇
    /// from the rule at q, and q̈ = d/dt f(q, ṗ, φ_d) along (q̇, p̈) (exact on the rule's motion:
    /// nested dual numbers).
    fn joints<T: DualNum<f64> + Copy>(&self, motion: &[[[T; 2]; 2]]) -> Result<Vec<NodeJoints<T>>> {
        let m = self.base.m();
        let end = self.end.map(T::from);
        let pts = self.stage.len();
        let mut q_at = Vec::with_capacity(pts / 2 + 1);
        let mut q: Vec<T> = self.q0.iter().map(|&v| T::from(v)).collect();
        let axpy = |q: &[T], k: &[T], s: f64| -> Vec<T> { q.iter().zip(k).map(|(&a, &b)| a + b * s).collect() };
        let regular = |q: &[T]| -> Result<()> {
            let re: Vec<f64> = q.iter().map(|v| v.re()).collect();
            self.base.check_regular(&re).map(|_| ())
        };
        regular(&q)?;
        q_at.push(q.clone());
        for k in 0..pts / 2 {
            let (i0, i1, i2) = (2 * k, 2 * k + 1, 2 * k + 2);
            let hs = self.stage[i2].t - self.stage[i0].t;
            let k1 = self.base.rule_of(&q, motion[i0][0], end)?;
            let k2 = self.base.rule_of(&axpy(&q, &k1, 0.5 * hs), motion[i1][0], end)?;
            let k3 = self.base.rule_of(&axpy(&q, &k2, 0.5 * hs), motion[i1][0], end)?;
            let k4 = self.base.rule_of(&axpy(&q, &k3, hs), motion[i2][0], end)?;
            q = (0..m)
                .map(|j| q[j] + (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * (hs / 6.0))
                .collect();
            regular(&q)?;
            q_at.push(q.clone());
        }
        self.at
            .iter()
            .map(|&i| {
                let q = &q_at[i / 2];
                let [v, a] = motion[i];
                let qd = self.base.rule_of(q, v, end)?;
                let qx: Vec<Dual<T, f64>> = q.iter().zip(&qd).map(|(&a, &b)| Dual::new(a, b)).collect();
                let vx = [Dual::new(v[0], a[0]), Dual::new(v[1], a[1])];
                let ex = [Dual::new(end[0], end[1]), Dual::new(end[1], T::zero())];
                let qdd = self.base.rule_of(&qx, vx, ex)?.iter().map(|d| d.eps).collect();
                Ok([q.clone(), qd, qdd])
            })
            .collect()
    }
}

/// The grid for `serial`'s joints along the members of its family at the constraint times of
/// `nodes`: steps no longer than the duration over 16 that land on every node, each split in 1,
/// 2, 4, ... until the minimal plan's joints at every node move by at most [`JOINT_TOL`] when
/// every step is halved once more (at most [`MAX_SPLIT`]).
pub(crate) fn choose_step(
    serial: &SerialNodes,
    nodes: &[NodeJets],
    measure: &mut Measure,
    dim: usize,
) -> Result<(SerialNodes, JointGrid)> {
    let duration = serial.family.minimal().duration();
    let zero = vec![0.0; dim];
    let at = |split: usize, measure: &mut Measure| -> Result<(SerialNodes, Vec<NodeJoints<f64>>)> {
        let mut s = SerialNodes {
            step: duration / FIRST_DIVISIONS as f64,
            split,
            ..serial.clone()
        };
        s.times.clear();
        let q = s.real(nodes, measure, &zero)?;
        Ok((s, q))
    };
    let mut split = 1;
    let (mut s, mut q) = at(split, measure)?;
    loop {
        let (fine, qf) = at(2 * split, measure)?;
        let error = q
            .iter()
            .zip(&qf)
            .flat_map(|(a, b)| a[0].iter().zip(&b[0]).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max);
        if error <= JOINT_TOL || 2 * split >= MAX_SPLIT {
            s.chosen = Some(JointGrid {
                split,
                step: 0.0,
                steps: 0,
                error,
            });
            let grid = s.grid().unwrap_or(JointGrid {
                split,
                step: 0.0,
                steps: 0,
                error,
            });
            return Ok((s, grid));
        }
        (s, q, split) = (fine, qf, 2 * split);
    }
}

#[cfg(test)]
mod tests {
    use super::grid_times;

    /// Every constraint time is a step end of the grid, and no step is longer than asked.
    #[test]
    fn the_grid_lands_on_every_constraint_time() {
        let times = [0.3, 0.0, 1.7, 0.3, 2.0, 0.31];
        let (pts, at) = grid_times(&times, 2.0, 0.25, 1);
        for (&t, &i) in times.iter().zip(&at) {
            assert_eq!(i % 2, 0);
            assert_eq!(pts[i], t, "{t}");
        }
        for w in pts.windows(3).step_by(2) {
            assert!(w[2] - w[0] <= 0.25 + 1e-15 && w[2] > w[0]);
            assert!((w[1] - 0.5 * (w[0] + w[2])).abs() < 1e-15);
        }
        assert_eq!(*pts.last().unwrap(), 2.0);
        // split in two: every step of the coarse grid halved
        let (fine, _) = grid_times(&times, 2.0, 0.25, 2);
        assert_eq!(fine.len() - 1, 2 * (pts.len() - 1));
        for (i, t) in pts.iter().enumerate().step_by(2) {
            assert!((fine[2 * i] - t).abs() < 1e-15);
        }
    }
}
