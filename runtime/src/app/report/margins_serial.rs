//! A serial base's own bounds along the plan's joint trajectory, for the margin figure and the
//! interactive view: the use of each per-joint bound of `[plan.limits]` (`joint_speed`,
//! `joint_accel`, `torque`, |value| / bound) and of each joint range (`robot.base.q_min`,
//! `q_max`: (2q − lo − hi)/(hi − lo), −1 at q_min and +1 at q_max), at the samples the check
//! integrates (`Resolved::joints`), so that the figure shows every bound the check checks.

use crate::app::resolve::Resolved;
use crate::plan::limits::Quantity;
use anyhow::{Context, Result};

/// The name a joint range's curves are grouped under (`plan.limits` has no field for it: the
/// range is `robot.base.q_min`, `q_max`).
pub const RANGE: &str = "range";

/// One joint's use of one bound along the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct JointCurve {
    /// `joint_speed`, `joint_accel`, `torque` or [`RANGE`].
    pub limit: &'static str,
    /// The joint (0-based).
    pub joint: usize,
    /// The legend's label: `|dq1|`, ..., or `q1 in [lo, hi]` for a range.
    pub label: String,
    /// The samples' times (s) and the use there: |value| / bound, or the signed range use.
    pub t: Vec<f64>,
    pub y: Vec<f64>,
}

/// The per-joint curves of a serial base's run, bound kind by bound kind (speed, acceleration,
/// torque, range) and joint by joint; empty for a two-joint base, whose joints are channels of
/// the base-point check.
pub fn joint_curves(resolved: &Resolved) -> Result<Vec<JointCurve>> {
    let (Some(arm), Some(j)) = (resolved.scenario.base.serial(), resolved.joints.as_ref()) else {
        return Ok(Vec::new());
    };
    let b = &resolved.scenario.joint_bounds;
    let t: Vec<f64> = j.samples.iter().map(|s| s.t).collect();
    let mut out = Vec::new();
    let mut push = |limit, joint, label: String, y: Vec<f64>| {
        out.push(JointCurve {
            limit,
            joint,
            label,
            t: t.clone(),
            y,
        })
    };
    for (k, &bound) in b.speed.iter().flatten().enumerate() {
        let q = Quantity::JointSpeed(k);
        push(
            q.limit(),
            k,
            q.to_string(),
            j.samples.iter().map(|s| s.qd[k].abs() / bound).collect(),
        );
    }
    for (k, &bound) in b.accel.iter().flatten().enumerate() {
        let q = Quantity::JointAccel(k);
        push(
            q.limit(),
            k,
            q.to_string(),
            j.samples.iter().map(|s| s.qdd[k].abs() / bound).collect(),
        );
    }
    if let Some(bounds) = &b.torque {
        let tau = j
            .torques
            .as_ref()
            .context("internal: a torque bound is given but the joint torques were not computed")?;
        for (k, &bound) in bounds.iter().enumerate() {
            let q = Quantity::Torque(k);
            push(
                q.limit(),
                k,
                q.to_string(),
                tau.iter().map(|t| t[k].abs() / bound).collect(),
            );
        }
    }
    for (k, &[lo, hi]) in arm.base.limits().unwrap_or(&[]).iter().enumerate() {
        let y = j.samples.iter().map(|s| (2.0 * s.q[k] - lo - hi) / (hi - lo)).collect();
        push(RANGE, k, format!("q{} in [{lo}, {hi}]", k + 1), y);
    }
    Ok(out)
}
