//! A serial base's joints along a plan: the joint trajectory integrated along the plan's base
//! point (`model::serial_path`, which reports singular poses bracketed with their times and
//! checks the joint ranges continuously), and the per-joint bounds of `[plan.limits]`
//! (`joint_speed`, `joint_accel`, `torque`, one entry per joint) along it.
//!
//! Every bound is checked continuously. Joint speeds: between two samples q̇ is the cubic
//! Hermite interpolant of (q̇, q̈) at the samples, whose extremes are found in closed form and
//! whose first crossing is bisected. Joint accelerations and torques (which have no sampled
//! derivative to interpolate with) as the base point's limits are (`plan::limits`): each sampled
//! peak above 90 % of its bound is refined by golden-section search over its two neighbouring
//! intervals, with the joint state there re-integrated from the sample before
//! ([`joint_state_at`]), and a peak over the bound is bisected to its first crossing (1e-10 s).

use crate::error::{PlanError, Result};
use crate::maps::generic::Generic;
use crate::maps::FlatOutput;
use crate::model::any_base::SerialArm;
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::model::serial_dynamics::SerialDynamics;
use crate::model::serial_path::{joint_state_at, joint_trajectory, JointSample};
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

/// q̈ and (when a torque bound is given) the joint torques at one time.
pub(crate) type Between = (Vec<f64>, Option<Vec<f64>>);

/// [`Between`] at any time of the plan.
pub(crate) type JointsAt<'a> = dyn FnMut(f64) -> Result<Between> + 'a;

/// [`JointsAt`] along `plan` between the `samples` of [`serial_joints`]: the joint state at t
/// re-integrated from the sample at or before t ([`joint_state_at`], as accurate as the samples),
/// the torques by [`SerialDynamics`] as [`serial_torques`] computes them at the samples.
pub(crate) fn joints_between<'a>(
    robot: &Robot,
    arm: &'a SerialArm,
    plan: &'a Plan,
    maps: &'a mut Generic,
    samples: &'a [JointSample],
    torque: bool,
) -> Result<impl FnMut(f64) -> Result<Between> + 'a> {
    let n = robot.n();
    let mut dynamics = match torque {
        true => Some(SerialDynamics::new(
            arm.base.clone(),
            arm.inertia.clone(),
            ChainPlant::from_robot(robot),
        )?),
        false => None,
    };
    let mut out = FlatOutput::new(n);
    let layout = Layout::new(n);
    let h = samples.get(1).map_or(plan.duration(), |s| s.t - samples[0].t);
    let end = arm.phi.map(|phi| [phi, 0.0, 0.0]);
    Ok(move |t: f64| {
        let from = &samples[samples.partition_point(|s| s.t <= t).saturating_sub(1)];
        let mut motion = |t: f64| -> Result<MotionAt> {
            plan.reference_at(maps, t, &mut out)?;
            Ok(([[out.q[0], out.q[1]], [out.qd[0], out.qd[1]], out.base_acc], end))
        };
        let s = joint_state_at(&arm.base, from, h, t, &mut motion)?;
        let tau = match dynamics.as_mut() {
            Some(d) => {
                plan.reference_at(maps, t, &mut out)?;
                Some(d.torques_with_qdd(&s.q, &s.qd, &s.qdd, &out.q[layout.theta()], &out.qd[layout.theta()])?)
            }
            None => None,
        };
        Ok((s.qdd, tau))
    })
}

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

/// Peak of |v| along samples `(t, v, v̇)`: the interpolant's extremes between samples are
/// included and the first crossing of `bound` is bisected.
fn peak(series: &[(f64, f64, f64)], bound: f64) -> Peak {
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
    }
    p.first = first;
    p
}

/// Peak of |v| along samples `(t, v)` with `f` = v at any time: each sampled peak above 90 % of
/// `bound` refined by golden-section search over its two neighbouring intervals, and the first
/// crossing of a peak over the bound bisected from the last sample at or under it.
fn refined_peak(series: &[(f64, f64)], bound: f64, f: &mut dyn FnMut(f64) -> Result<f64>) -> Result<Peak> {
    let a = |s: usize| series[s].1.abs();
    let mut p = Peak {
        value: 0.0,
        time: 0.0,
        first: None,
    };
    let last = series.len() - 1;
    for s in 0..=last {
        let (left, right) = (
            if s > 0 { a(s - 1) } else { f64::NEG_INFINITY },
            if s < last { a(s + 1) } else { f64::NEG_INFINITY },
        );
        let (mut tp, mut vp) = (series[s].0, a(s));
        if !(vp >= right && (vp > left || s == 0)) {
            continue;
        }
        if vp > 0.9 * bound {
            let (lo, hi) = (series[s.saturating_sub(1)].0, series[(s + 1).min(last)].0);
            let (t, v) = golden_max(f, lo, hi)?;
            if v > vp {
                (tp, vp) = (t, v);
            }
        }
        if vp > p.value {
            (p.value, p.time) = (vp, tp);
        }
        if vp > bound && p.first.map_or(true, |first| first > tp) {
            // from the last sample at or under the bound before the peak
            let mut j = series.partition_point(|x| x.0 <= tp).saturating_sub(1);
            while j > 0 && a(j) > bound {
                j -= 1;
            }
            let first = match a(j) > bound {
                true => series[j].0,
                false => bisect(f, bound, series[j].0, tp)?,
            };
            p.first = Some(p.first.map_or(first, |f0: f64| f0.min(first)));
        }
    }
    Ok(p)
}

/// Maximum of |f| on [lo, hi] by golden-section search (to 1e-12 of the interval's end).
fn golden_max(f: &mut dyn FnMut(f64) -> Result<f64>, mut lo: f64, mut hi: f64) -> Result<(f64, f64)> {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut f1, mut f2) = (f(x1)?.abs(), f(x2)?.abs());
    for _ in 0..80 {
        if hi - lo < 1e-12 * hi.abs().max(1.0) {
            break;
        }
        if f1 >= f2 {
            (hi, x2, f2) = (x2, x1, f1);
            x1 = hi - r * (hi - lo);
            f1 = f(x1)?.abs();
        } else {
            (lo, x1, f1) = (x1, x2, f2);
            x2 = lo + r * (hi - lo);
            f2 = f(x2)?.abs();
        }
    }
    Ok(if f1 >= f2 { (x1, f1) } else { (x2, f2) })
}

/// First time in [lo, hi] where |f| exceeds `bound` (|f(lo)| ≤ bound < |f(hi)|), to 1e-10 s.
fn bisect(f: &mut dyn FnMut(f64) -> Result<f64>, bound: f64, mut lo: f64, mut hi: f64) -> Result<f64> {
    while hi - lo > 1e-10 {
        let mid = 0.5 * (lo + hi);
        if f(mid)?.abs() > bound {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Checks `bounds` along the joint trajectory `samples` (with `torques` at each sample when a
/// torque bound is given), with `at` giving q̈ and the torques between samples (`joints_between`).
/// Returns each bound's peak use, or the earliest violation.
pub fn check_joint_bounds(
    bounds: &JointBounds,
    samples: &[JointSample],
    torques: Option<&[Vec<f64>]>,
    at: &mut JointsAt,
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
            let p = match limit {
                "joint_speed" => {
                    let series: Vec<_> = samples.iter().map(|s| (s.t, s.qd[k], s.qdd[k])).collect();
                    peak(&series, bound)
                }
                "joint_accel" => {
                    let series: Vec<_> = samples.iter().map(|s| (s.t, s.qdd[k])).collect();
                    refined_peak(&series, bound, &mut |t| Ok(at(t)?.0[k]))?
                }
                _ => {
                    let Some(tau) = torques else { continue };
                    let series: Vec<_> = samples.iter().zip(tau).map(|(s, t)| (s.t, t[k])).collect();
                    let mut f = |t| match at(t)?.1 {
                        Some(tau) => Ok(tau[k]),
                        None => Err(crate::validate::invalid(
                            "plan.limits.torque",
                            "internal: the torques between samples were not computed",
                        )),
                    };
                    refined_peak(&series, bound, &mut f)?
                }
            };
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
        // q̈ between samples is never asked for: no sampled acceleration comes near its bound
        let mut at = |_: f64| -> Result<Between> { panic!("not refined") };
        let e = check_joint_bounds(&bounds, &samples, None, &mut at)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("plan violates plan.limits.joint_speed: |dq1| exceeds the bound 1"),
            "{e}"
        );
        // the interpolant 0.9 + s(1 − s) crosses 1 at s = (1 − sqrt(0.6)) / 2 and peaks at 1.15
        let first = (1.0 - 0.6f64.sqrt()) / 2.0;
        assert!(e.contains(&format!("from t = {first:.6} s")), "{e}");
        assert!(e.contains("reaching 1.150000e0 at t = 0.500000 s"), "{e}");
        // an acceleration bound the samples' q̈ stay under by more than 10 % is not refined
        let sampled = JointBounds {
            accel: Some(vec![1.5]),
            ..JointBounds::default()
        };
        let u = check_joint_bounds(&sampled, &samples, None, &mut at).unwrap();
        assert_eq!(u[0].value, 1.0);
        // a looser bound is met, its peak the interpolant's
        let loose = JointBounds {
            speed: Some(vec![1.2]),
            ..JointBounds::default()
        };
        let u = check_joint_bounds(&loose, &samples, None, &mut at).unwrap();
        assert!(
            (u[0].value - 1.15).abs() < 1e-12 && (u[0].time - 0.5).abs() < 1e-12,
            "{u:?}"
        );
    }

    /// q̈ = sin t, sampled every 0.7 s (the samples' peak sin 1.4 = 0.9854 under 0.99), crosses
    /// 0.99 between the samples at 1.4 and 2.1: found at asin 0.99, peaking at 1 at π/2; the
    /// torque as 2 q̈ likewise; a bound of 1.001 passes with the true peak.
    #[test]
    fn an_acceleration_and_a_torque_crossed_between_samples_are_found() {
        let samples: Vec<JointSample> = (0..=4)
            .map(|i| 0.7 * i as f64)
            .map(|t| sample(t, 0.0, t.sin()))
            .collect();
        let torques: Vec<Vec<f64>> = samples.iter().map(|s| vec![2.0 * s.qdd[0]]).collect();
        let mut at = |t: f64| -> Result<Between> { Ok((vec![t.sin()], Some(vec![2.0 * t.sin()]))) };
        let (first, peak) = (0.99f64.asin(), std::f64::consts::FRAC_PI_2);
        for (bounds, field, scale) in [
            (
                JointBounds {
                    accel: Some(vec![0.99]),
                    ..JointBounds::default()
                },
                "joint_accel",
                1.0,
            ),
            (
                JointBounds {
                    torque: Some(vec![1.98]),
                    ..JointBounds::default()
                },
                "torque",
                2.0,
            ),
        ] {
            let e = check_joint_bounds(&bounds, &samples, Some(&torques), &mut at)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("plan violates plan.limits.{field}")), "{e}");
            assert!(e.contains(&format!("from t = {first:.6} s")), "{e}");
            assert!(e.contains(&format!("reaching {scale:.6e} at t = {peak:.6} s")), "{e}");
        }
        let loose = JointBounds {
            accel: Some(vec![1.001]),
            torque: Some(vec![2.002]),
            ..JointBounds::default()
        };
        let u = check_joint_bounds(&loose, &samples, Some(&torques), &mut at).unwrap();
        assert_eq!(u.len(), 2);
        for (u, scale) in u.iter().zip([1.0, 2.0]) {
            assert!((u.value - scale).abs() < 1e-12 && (u.time - peak).abs() < 1e-5, "{u:?}");
        }
    }
}
