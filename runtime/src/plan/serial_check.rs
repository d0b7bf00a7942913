//! A serial base's joints along a plan: the joint trajectory integrated along the plan's base
//! point (`model::serial_path`, which reports singular poses bracketed with their times and
//! checks the joint ranges continuously), and the per-joint bounds of `[plan.limits]`
//! (`joint_speed`, `joint_accel`, `torque`, one entry per joint) along it.
//!
//! Joint speeds are checked continuously: between two samples q̇ is the cubic Hermite
//! interpolant of (q̇, q̈) at the samples, whose extremes are found in closed form and whose
//! first crossing is bisected. Joint accelerations and torques are checked at every sample of
//! the joint trajectory (the plan's output grid refined [`SAMPLES_PER_DT`] times).

use crate::error::{PlanError, Result};
use crate::maps::generic::Generic;
use crate::maps::FlatOutput;
use crate::model::any_base::SerialArm;
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::model::serial_dynamics::SerialDynamics;
use crate::model::serial_path::{joint_trajectory, JointSample};
use crate::model::state::Layout;
use crate::plan::limits::{Channel, Quantity, Usage};
use crate::plan::planner::Plan;

/// Samples of the joint trajectory per output step `sim.dt` (each integrated in 16 RK4 steps).
pub const SAMPLES_PER_DT: usize = 4;

/// `[plan.limits]`'s per-joint bounds for a base of m joints, each m positive values.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointBounds {
    /// max |q̇_k| (rad/s for R, m/s for P).
    pub speed: Option<Vec<f64>>,
    /// max |q̈_k|.
    pub accel: Option<Vec<f64>>,
    /// max |τ_k| of the massless arm's joint torques Jᵀ F (N m for R, N for P).
    pub torque: Option<Vec<f64>>,
}

/// The base point's (p, ṗ, p̈) and the end-link target at one time.
type MotionAt = ([[f64; 2]; 3], Option<[f64; 3]>);

/// One kind of per-joint bound: its values, the quantity of joint k, its `[plan.limits]` name.
type BoundKind<'a> = (Option<&'a Vec<f64>>, fn(usize) -> Quantity, &'static str);

/// The joints along `plan`, from the arm's start joints, at `steps` equal intervals.
pub fn serial_joints(arm: &SerialArm, plan: &Plan, maps: &mut Generic, steps: usize) -> Result<Vec<JointSample>> {
    let mut out = FlatOutput::new(plan.n());
    let end = arm.phi.map(|phi| [phi, 0.0, 0.0]);
    let mut motion = |t: f64| -> Result<MotionAt> {
        plan.reference_at(maps, t, &mut out)?;
        Ok(([[out.q[0], out.q[1]], [out.qd[0], out.qd[1]], out.base_acc], end))
    };
    joint_trajectory(&arm.base, &arm.q_start, plan.duration(), steps.max(1), &mut motion)
}

/// The joint torques of the whole robot at every sample: the links' masses by Newton–Euler
/// (none for a massless arm) plus Jᵀ F with the chain's reaction along the plan.
pub fn serial_torques(
    robot: &Robot,
    arm: &SerialArm,
    plan: &Plan,
    maps: &mut Generic,
    samples: &[JointSample],
) -> Result<Vec<Vec<f64>>> {
    let n = robot.n();
    let mut dynamics = SerialDynamics::new(arm.base.clone(), arm.inertia.clone(), ChainPlant::from_robot(robot))?;
    let mut out = FlatOutput::new(n);
    let layout = Layout::new(n);
    samples
        .iter()
        .map(|s| {
            plan.reference_at(maps, s.t, &mut out)?;
            dynamics.torques_with_qdd(&s.q, &s.qd, &s.qdd, &out.q[layout.theta()], &out.qd[layout.theta()])
        })
        .collect()
}

/// The peak of one joint's |value| over the samples, with `between` the interpolated extremes
/// inside each interval (s in [0, 1], value), and the first time the bound is crossed.
struct Peak {
    value: f64,
    time: f64,
    first: Option<f64>,
}

/// Peak of |v| along samples `(t, v, v̇)`: with `hermite`, the interpolant's extremes between
/// samples are included and the first crossing of `bound` is bisected.
fn peak(series: &[(f64, f64, f64)], bound: f64, hermite: bool) -> Peak {
    let mut p = Peak {
        value: 0.0,
        time: 0.0,
        first: None,
    };
    let see = |t: f64, v: f64, first: &mut Option<f64>, p: &mut Peak| {
        if v.abs() > p.value {
            p.value = v.abs();
            p.time = t;
        }
        if v.abs() > bound && first.is_none() {
            *first = Some(t);
        }
    };
    let mut first = None;
    see(series[0].0, series[0].1, &mut first, &mut p);
    for w in series.windows(2) {
        let (a, b, h) = ((w[0].1, w[0].2), (w[1].1, w[1].2), w[1].0 - w[0].0);
        if hermite {
            for (s, v) in crate::model::serial_path::candidates(a, b, h) {
                if v.abs() > bound && first.is_none() {
                    // bisect the first crossing inside the interval
                    let over = |x: f64| crate::model::serial_path::hermite(a, b, h, x).abs() > bound;
                    let (mut l, mut r) = (0.0, s);
                    for _ in 0..60 {
                        let mid = 0.5 * (l + r);
                        if over(mid) {
                            r = mid;
                        } else {
                            l = mid;
                        }
                    }
                    first = Some(w[0].0 + r * h);
                }
                see(w[0].0 + s * h, v, &mut first, &mut p);
            }
        } else {
            see(w[1].0, w[1].1, &mut first, &mut p);
        }
    }
    p.first = first;
    p
}

/// Checks `bounds` along the joint trajectory `samples` (with `torques` at each sample when a
/// torque bound is given). Returns each bound's peak use, or the earliest violation.
pub fn check_joint_bounds(
    bounds: &JointBounds,
    samples: &[JointSample],
    torques: Option<&[Vec<f64>]>,
) -> Result<Vec<Usage>> {
    let mut usage = Vec::new();
    let mut worst: Option<(f64, PlanError)> = None;
    let kinds: [BoundKind; 3] = [
        (bounds.speed.as_ref(), Quantity::JointSpeed, "joint_speed"),
        (bounds.accel.as_ref(), Quantity::JointAccel, "joint_accel"),
        (bounds.torque.as_ref(), Quantity::Torque, "torque"),
    ];
    for (b, quantity, limit) in kinds {
        let Some(b) = b else { continue };
        for (k, &bound) in b.iter().enumerate() {
            let series: Vec<(f64, f64, f64)> = match limit {
                "joint_speed" => samples.iter().map(|s| (s.t, s.qd[k], s.qdd[k])).collect(),
                "joint_accel" => samples.iter().map(|s| (s.t, s.qdd[k], 0.0)).collect(),
                _ => match torques {
                    Some(tau) => samples.iter().zip(tau).map(|(s, t)| (s.t, t[k], 0.0)).collect(),
                    None => continue,
                },
            };
            let p = peak(&series, bound, limit == "joint_speed");
            let q = quantity(k);
            if let Some(first) = p.first {
                if worst.as_ref().map_or(true, |(t, _)| first < *t) {
                    worst = Some((
                        first,
                        PlanError::LimitViolated {
                            limit,
                            quantity: q.to_string(),
                            first,
                            time: p.time,
                            value: p.value,
                            bound,
                            relation: "exceeds",
                        },
                    ));
                }
            }
            usage.push(Usage {
                channel: Channel {
                    quantity: q,
                    bound,
                    range: None,
                },
                usage: p.value / bound,
                time: p.time,
                value: p.value,
            });
        }
    }
    match worst {
        Some((_, e)) => Err(e.into()),
        None => Ok(usage),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64, qd: f64, qdd: f64) -> JointSample {
        JointSample {
            t,
            q: vec![0.0],
            qd: vec![qd],
            qdd: vec![qdd],
        }
    }

    /// A joint speed inside its bound at every sample but over it between two (the rates'
    /// interpolant peaks at 0.9 + 0.25 = 1.15 mid-interval) is found, with its first crossing.
    #[test]
    fn a_joint_speed_crossed_between_samples_is_found() {
        let samples = [sample(0.0, 0.9, 1.0), sample(1.0, 0.9, -1.0), sample(2.0, 0.5, 0.0)];
        let bounds = JointBounds {
            speed: Some(vec![1.0]),
            ..JointBounds::default()
        };
        let e = check_joint_bounds(&bounds, &samples, None).unwrap_err().to_string();
        assert!(
            e.starts_with("plan violates plan.limits.joint_speed: |dq1| exceeds the bound 1"),
            "{e}"
        );
        // the interpolant 0.9 + s(1 − s) crosses 1 at s = (1 − sqrt(0.6)) / 2 and peaks at 1.15
        let first = (1.0 - 0.6f64.sqrt()) / 2.0;
        assert!(e.contains(&format!("from t = {first:.6} s")), "{e}");
        assert!(e.contains("reaching 1.150000e0 at t = 0.500000 s"), "{e}");
        // the samples alone (accelerations are checked there) do not see it
        let sampled = JointBounds {
            accel: Some(vec![1.5]),
            ..JointBounds::default()
        };
        let u = check_joint_bounds(&sampled, &samples, None).unwrap();
        assert_eq!(u[0].value, 1.0);
        // a looser bound is met, its peak the interpolant's
        let loose = JointBounds {
            speed: Some(vec![1.2]),
            ..JointBounds::default()
        };
        let u = check_joint_bounds(&loose, &samples, None).unwrap();
        assert!(
            (u[0].value - 1.15).abs() < 1e-12 && (u[0].time - 0.5).abs() < 1e-12,
            "{u:?}"
        );
    }
}
