//! The actuated joints of each CSV row of a run: q, τ at the plant's state and τ_ref along the
//! plan. Two joints in closed form (the inverse kinematics on the configured branch, as the
//! run always had); a serial base by its redundancy rule: the joints follow the plant's base
//! point from the start joints (each row's joints sought from the previous row's, carried
//! forward by their rates), and the planned ones are the plan's joint trajectory.

use crate::app::resolve::Resolved;
use crate::error::{Result, XynrError};
use crate::model::any_base::{AnyBase, SerialArm};
use crate::model::arm::ArmDynamics;
use crate::model::base::Base;
use crate::model::plant::ChainPlant;
use crate::model::serial_dynamics::SerialDynamics;
use crate::model::serial_path::JointSample;
use crate::model::state::Layout;
use crate::plan::serial_check::SAMPLES_PER_DT;
use crate::sim::simulate::Sample;

/// How far a serial base's joints may place the base point from the plant's (m) for a run to
/// be "ok": the Gauss–Newton solve of each row converges far below it.
pub const JOINT_TOLERANCE: f64 = 1e-9;

/// One row's joint columns, filled in place.
#[derive(Debug, Clone, Default)]
pub(crate) struct JointRow {
    pub q: Vec<f64>,
    pub tau: Vec<f64>,
    pub tau_ref: Vec<f64>,
}

/// A serial base's previous row: time, joints, rates, accelerations.
type Carried = (f64, Vec<f64>, Vec<f64>, Vec<f64>);

/// The state carried from row to row.
pub(crate) enum RowJoints<'a> {
    Two {
        base: Base,
        dynamics: ArmDynamics,
        has_arm: bool,
        q_prev: Option<[f64; 2]>,
        q_ref_prev: Option<[f64; 2]>,
    },
    Serial {
        arm: &'a SerialArm,
        dynamics: SerialDynamics,
        planned: &'a [JointSample],
        /// The previous row's time, joints, rates and accelerations.
        prev: Option<Carried>,
        /// The largest |FK(q) − (x0, y0)| over the rows so far (m).
        residual: f64,
    },
}

impl<'a> RowJoints<'a> {
    /// The joints' state for the run of `resolved`.
    pub(crate) fn new(resolved: &'a Resolved) -> Result<Self> {
        let sc = &resolved.scenario;
        let plant = ChainPlant::from_robot(&sc.robot);
        Ok(match &sc.base {
            AnyBase::Two(base) => RowJoints::Two {
                base: *base,
                dynamics: ArmDynamics::new(*base, sc.arm, plant)?,
                has_arm: sc.arm.is_some(),
                q_prev: None,
                q_ref_prev: None,
            },
            AnyBase::Serial(arm) => RowJoints::Serial {
                arm,
                dynamics: SerialDynamics::new(arm.base.clone(), arm.inertia.clone(), plant)?,
                planned: resolved.joints.as_ref().map_or(&[][..], |j| &j.samples[..]),
                prev: None,
                residual: 0.0,
            },
        })
    }

    /// For a serial base: the largest |FK(q) − (x0, y0)| over the rows (m).
    pub(crate) fn residual(&self) -> Option<f64> {
        match self {
            RowJoints::Two { .. } => None,
            RowJoints::Serial { residual, .. } => Some(*residual),
        }
    }

    /// Fills `row` for the sample `s` (the `index`-th of the output grid) with the chain's
    /// reaction `f`.
    pub(crate) fn fill(&mut self, s: &Sample, index: usize, n: usize, f: [f64; 2], row: &mut JointRow) -> Result<()> {
        let layout = Layout::new(n);
        let p = [s.plant[0], s.plant[1]];
        let pd = [s.plant[layout.qd().start], s.plant[layout.qd().start + 1]];
        match self {
            RowJoints::Two {
                base,
                dynamics,
                has_arm,
                q_prev,
                q_ref_prev,
            } => {
                let q = match q_prev {
                    Some(prev) => base.inverse_near(p, *prev),
                    None => base.inverse(p),
                }
                .map_err(left_workspace("the base point leaves the workspace", s.t))?;
                *q_prev = Some(q);
                let qd = match has_arm {
                    true => base
                        .inverse_velocity(q, pd)
                        .map_err(left_workspace("the base passes a kinematic singularity", s.t))?,
                    // a massless arm's torques do not read the joint rates
                    false => [0.0; 2],
                };
                let tau = dynamics.torques_with_force(q, qd, s.a, f)?;
                // the logger's flat map of the plan at the row's time: computed once per row
                let nominal = &s.nominal;
                let (q_ref, tau_ref) = dynamics
                    .torques_at(&nominal.q, &nominal.qd, nominal.a, q_ref_prev.or(Some(q)))
                    .map_err(left_workspace("the planned base point leaves the workspace", s.t))?;
                *q_ref_prev = Some(q_ref);
                set(&mut row.q, &q);
                set(&mut row.tau, &tau);
                set(&mut row.tau_ref, &tau_ref);
            }
            RowJoints::Serial {
                arm,
                dynamics,
                planned,
                prev,
                residual,
            } => {
                let end = arm.phi.map(|phi| [phi, 0.0, 0.0]);
                // the previous row's joints carried forward by their rates: the guess the
                // joints placing the base point here are sought from
                let guess = match prev {
                    None => arm.q_track.clone(),
                    Some((t0, q, qd, qdd)) => {
                        let h = s.t - *t0;
                        (0..q.len()).map(|k| q[k] + h * qd[k] + 0.5 * h * h * qdd[k]).collect()
                    }
                };
                let q = arm
                    .base
                    .inverse_near(p, arm.phi, &guess)
                    .map_err(left_workspace("the base point leaves the workspace", s.t))?;
                let got = arm.base.forward(&q)?;
                *residual = residual.max((got[0] - p[0]).hypot(got[1] - p[1]));
                let theta = &s.plant[layout.theta()];
                let theta_dot = &s.plant[layout.theta_dot()];
                let qd = arm
                    .base
                    .rates(&q, pd, end)
                    .map_err(left_workspace("the base passes a kinematic singularity", s.t))?;
                let (qdd, tau) = dynamics
                    .torques(&q, &qd, theta, theta_dot, s.a, end)
                    .map_err(left_workspace("the base passes a kinematic singularity", s.t))?;
                let tau_ref = match planned.get(index * SAMPLES_PER_DT) {
                    Some(j) => dynamics.torques_with_qdd(
                        &j.q,
                        &j.qd,
                        &j.qdd,
                        &s.nominal.q[layout.theta()],
                        &s.nominal.qd[layout.theta()],
                    )?,
                    None => vec![f64::NAN; q.len()],
                };
                set(&mut row.q, &q);
                set(&mut row.tau, &tau);
                set(&mut row.tau_ref, &tau_ref);
                *prev = Some((s.t, q, qd, qdd));
            }
        }
        Ok(())
    }
}

fn set(dst: &mut Vec<f64>, src: &[f64]) {
    dst.clear();
    dst.extend_from_slice(src);
}

/// The error of a row whose base joints are undefined at `time` (`what` says why): the loop
/// stops there, with the base's own error as the cause.
pub(crate) fn left_workspace(what: &'static str, time: f64) -> impl FnOnce(XynrError) -> XynrError {
    move |source| {
        crate::error::SimError::BaseLeftWorkspace {
            what,
            time,
            source: Box::new(source),
        }
        .into()
    }
}
