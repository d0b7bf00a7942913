//! A serial base's joint trajectory along a base-point motion: the redundancy rule
//! q̇ = f(q, ṗ(t), φ_d(t)) integrated in time (classical Runge–Kutta), with q̈ at every sample, the
//! singular poses reported with the step they fall in, and the joint ranges checked continuously
//! (each step's cubic Hermite interpolant of q, q̇, so that a limit crossed between two samples
//! is found, with the time it is first crossed).

use crate::error::{MapError, PlanError, Result};
use crate::model::serial::SerialBase;
use crate::validate::check_output;

/// One sample of the joint trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSample {
    /// Time (s).
    pub t: f64,
    /// Joints, rates and accelerations.
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

/// The base point's motion (p, ṗ, p̈) and the end-link target (φ_d, φ̇_d, φ̈_d) at time t.
pub type BaseMotion<'a> = dyn FnMut(f64) -> Result<([[f64; 2]; 3], Option<[f64; 3]>)> + 'a;

/// RK4 steps per sample interval.
const SUBSTEPS: usize = 16;

/// Adds the step's times to a singularity met inside it.
fn in_step(e: crate::error::XynrError, t0: f64, t1: f64) -> crate::error::XynrError {
    match e {
        crate::error::XynrError::Map(MapError::SerialSingularity { joints, sigma, hint }) => {
            MapError::SerialSingularity {
                joints,
                sigma,
                hint: format!("met between t = {t0:.6} s and t = {t1:.6} s: {hint}"),
            }
            .into()
        }
        other => other,
    }
}

/// Integrates the joint trajectory from the joints `q0` (which must place the base point at
/// p(0)) over `[0, duration]` in `steps` equal sample intervals (each integrated in 16 steps of RK4) on q̇ = f(q, ṗ(t), φ_d(t)), with q̈
/// from [`SerialBase::accelerations`] at each sample; then checks the joint ranges
/// continuously. Returns the `steps + 1` samples.
pub fn joint_trajectory(
    base: &SerialBase,
    q0: &[f64],
    duration: f64,
    steps: usize,
    motion: &mut BaseMotion,
) -> Result<Vec<JointSample>> {
    let h = duration / steps.max(1) as f64;
    let sample = |t: f64, q: Vec<f64>, motion: &mut BaseMotion| -> Result<JointSample> {
        let ([_, v, a], end) = motion(t)?;
        let qd = base.rates(&q, v, end)?;
        let qdd = base.accelerations(&q, &qd, a, end)?;
        Ok(JointSample { t, q, qd, qdd })
    };
    let mut out = vec![sample(0.0, q0.to_vec(), motion)?];
    for k in 0..steps {
        let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
        // SUBSTEPS RK4 steps per sample interval: the samples are the output grid, the
        // integration's own steps are finer
        let q1 = rk4(base, &out[k].q, t0, t1, SUBSTEPS, motion).map_err(|e| in_step(e, t0, t1))?;
        check_output("base joint trajectory", &q1)?;
        // the joints must still place the base point where the motion is (they lose it past a
        // singular pose, or where the point leaves the workspace)
        let ([p, _, _], _) = motion(t1)?;
        let got = base.forward(&q1)?;
        let drift = (got[0] - p[0]).hypot(got[1] - p[1]);
        let scale = 1.0 + base.joints().iter().map(|j| j.link.abs()).sum::<f64>();
        if !(drift <= 1e-6 * scale) {
            return Err(MapError::Unreachable {
                x: p[0],
                y: p[1],
                reason: format!(
                    "the {} base's joints lose the base point between t = {t0:.6} s and t = {t1:.6} s (off by {drift:.3e} m): the motion passes a singular pose (the arm stretched out or folded up) or leaves the workspace; change the plan so that the base point keeps clear of such poses (plan.start, plan.goal or [[plan.via]] elsewhere, a [plan.path] around them, or another plan.duration, since the base point's path depends on the accelerations), or change robot.base.links so that the arm reaches the path unfolded",
                    base.name()
                ),
            }
            .into());
        }
        // the last step ends exactly at the duration
        let t1 = if k + 1 == steps { duration } else { t1 };
        out.push(sample(t1, q1, motion).map_err(|e| in_step(e, t0, t1))?);
    }
    check_ranges(base, &out)?;
    Ok(out)
}

/// The joints at `t1` from `q0` at `t0`: `n` classical Runge–Kutta steps on q̇ = f(q, ṗ(t), φ_d(t)).
fn rk4(base: &SerialBase, q0: &[f64], t0: f64, t1: f64, n: usize, motion: &mut BaseMotion) -> Result<Vec<f64>> {
    let m = base.m();
    let mut rate = |t: f64, q: &[f64]| -> Result<Vec<f64>> {
        let ([_, v, _], end) = motion(t)?;
        base.rates(q, v, end)
    };
    let at = |q: &[f64], d: &[f64], s: f64| -> Vec<f64> { (0..m).map(|i| q[i] + s * d[i]).collect() };
    let hs = (t1 - t0) / n.max(1) as f64;
    let mut q = q0.to_vec();
    for i in 0..n.max(1) {
        let ts = t0 + i as f64 * hs;
        let k1 = rate(ts, &q)?;
        let k2 = rate(ts + 0.5 * hs, &at(&q, &k1, 0.5 * hs))?;
        let k3 = rate(ts + 0.5 * hs, &at(&q, &k2, 0.5 * hs))?;
        let k4 = rate(ts + hs, &at(&q, &k3, hs))?;
        q = (0..m)
            .map(|j| q[j] + hs / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]))
            .collect();
    }
    Ok(q)
}

/// The joint state at a time `t` between the samples of a trajectory of [`joint_trajectory`]:
/// re-integrated from the sample `from` (at or before t) in RK4 steps no longer than the
/// trajectory's own (its sample interval `h` over 16), so q(t) carries the same integration
/// error as the samples themselves (RK4's O(hs⁵) per step, the samples' drift off the base point
/// below 1e-9 m in the tests), far below what an interpolant between samples would add
/// (a cubic's O(h⁴) over the whole interval); q̇ and q̈ then follow from the rule at that q
/// exactly as at a sample.
pub(crate) fn joint_state_at(
    base: &SerialBase,
    from: &JointSample,
    h: f64,
    t: f64,
    motion: &mut BaseMotion,
) -> Result<JointSample> {
    let n = ((t - from.t) / h * SUBSTEPS as f64).ceil().max(1.0) as usize;
    let q = rk4(base, &from.q, from.t, t, n, motion)?;
    let ([_, v, a], end) = motion(t)?;
    let qd = base.rates(&q, v, end)?;
    let qdd = base.accelerations(&q, &qd, a, end)?;
    Ok(JointSample { t, q, qd, qdd })
}

/// The cubic Hermite interpolant of (q, q̇) at the step's ends, at fraction s of the step.
pub(crate) fn hermite(a: (f64, f64), b: (f64, f64), h: f64, s: f64) -> f64 {
    let (h00, h10) = ((1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s), s * (1.0 - s) * (1.0 - s));
    let (h01, h11) = (s * s * (3.0 - 2.0 * s), s * s * (s - 1.0));
    h00 * a.0 + h10 * h * a.1 + h01 * b.0 + h11 * h * b.1
}

/// The interpolant's extreme values inside the step: at the ends and where its derivative
/// (a quadratic in s) vanishes, as (s, value) pairs.
pub(crate) fn candidates(a: (f64, f64), b: (f64, f64), h: f64) -> Vec<(f64, f64)> {
    // d/ds of the interpolant = c2 s² + c1 s + c0
    let c0 = h * a.1;
    let c1 = 6.0 * (b.0 - a.0) - 4.0 * h * a.1 - 2.0 * h * b.1;
    let c2 = -6.0 * (b.0 - a.0) + 3.0 * h * a.1 + 3.0 * h * b.1;
    let mut s = vec![0.0, 1.0];
    if c2.abs() > 1e-300 {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc >= 0.0 {
            let r = disc.sqrt();
            s.extend([(-c1 + r) / (2.0 * c2), (-c1 - r) / (2.0 * c2)]);
        }
    } else if c1.abs() > 1e-300 {
        s.push(-c0 / c1);
    }
    s.into_iter()
        .filter(|v| (0.0..=1.0).contains(v))
        .map(|v| (v, hermite(a, b, h, v)))
        .collect()
}

/// Every joint inside its range over every step's interpolant, or where it first leaves it.
fn check_ranges(base: &SerialBase, samples: &[JointSample]) -> Result<()> {
    let Some(limits) = base.limits() else { return Ok(()) };
    for (j, &[lo, hi]) in limits.iter().enumerate() {
        // the worst excursion and the first step that leaves the range
        let mut first: Option<f64> = None;
        let mut worst = (0.0f64, 0.0f64, f64::NAN);
        for w in samples.windows(2) {
            let (a, b, h) = ((w[0].q[j], w[0].qd[j]), (w[1].q[j], w[1].qd[j]), w[1].t - w[0].t);
            for (s, v) in candidates(a, b, h) {
                let over = (v - hi).max(lo - v);
                if over > 0.0 {
                    if first.is_none() {
                        // bisect the first crossing between the step's start and this excursion
                        let inside = |x: f64| (lo..=hi).contains(&hermite(a, b, h, x));
                        let (mut l, mut r) = (0.0, s);
                        if inside(l) {
                            for _ in 0..60 {
                                let mid = 0.5 * (l + r);
                                if inside(mid) {
                                    l = mid;
                                } else {
                                    r = mid;
                                }
                            }
                        } else {
                            r = 0.0;
                        }
                        first = Some(w[0].t + r * h);
                    }
                    if over > worst.0 {
                        worst = (over, w[0].t + s * h, v);
                    }
                }
            }
        }
        if let Some(first) = first {
            return Err(PlanError::RangeViolated {
                field: format!("robot.base.q_min[{j}]..q_max[{j}]"),
                joint: format!("q{}", j + 1),
                min: lo,
                max: hi,
                first,
                time: worst.1,
                value: worst.2,
            }
            .into());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::XynrError;
    use crate::model::serial::Redundancy;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    use crate::model::serial::test_rrr as rrr;

    /// Out and back: p(t) = p0 + d sin²(π t / T), farthest at T/2.
    fn out_and_back(t: f64, duration: f64) -> [[f64; 2]; 3] {
        let (p0, d) = ([0.6, 0.2], [0.15, 0.25]);
        let w = PI / duration;
        let (s, c) = (w * t).sin_cos();
        let (g, gd, gdd) = (s * s, 2.0 * w * s * c, 2.0 * w * w * (c * c - s * s));
        [
            [p0[0] + d[0] * g, p0[1] + d[1] * g],
            [d[0] * gd, d[1] * gd],
            [d[0] * gdd, d[1] * gdd],
        ]
    }

    /// The integrated joints stay on the base-point motion, their rates and accelerations are
    /// the rule's, and the orientation rule holds the wrist level.
    #[test]
    fn joints_follow_the_base_point() {
        let duration = 2.0;
        for rule in [Redundancy::MinSpeed, Redundancy::Orientation { gain: 2.0 }] {
            let base = rrr(None, rule);
            let end = matches!(rule, Redundancy::Orientation { .. }).then_some([0.0; 3]);
            let q0 = base.inverse_near([0.6, 0.2], Some(0.0), &[0.5, 0.5, -1.0]).unwrap();
            let mut motion = |t: f64| Ok((out_and_back(t, duration), end));
            let samples = joint_trajectory(&base, &q0, duration, 200, &mut motion).unwrap();
            let mut drift = 0.0f64;
            for s in &samples {
                let [p, v, a] = out_and_back(s.t, duration);
                let got = base.forward(&s.q).unwrap();
                drift = drift.max((got[0] - p[0]).abs()).max((got[1] - p[1]).abs());
                let vel = base.forward_velocity(&s.q, &s.qd).unwrap();
                let acc = base.forward_acceleration(&s.q, &s.qd, &s.qdd).unwrap();
                assert_relative_eq!(&vel[..], &v[..], epsilon = 1e-10);
                assert_relative_eq!(&acc[..], &a[..], epsilon = 1e-10);
                if end.is_some() {
                    assert!(base.end_angle(&s.q).unwrap().abs() < 1e-9);
                }
            }
            assert!(drift < 1e-9, "drift {drift:.2e}");
        }
    }

    /// A joint limit crossed between two samples (every sample inside the range) is found,
    /// with the time it is first crossed inside that step.
    #[test]
    fn a_limit_crossed_between_samples_is_found() {
        let duration = 2.0;
        let steps = 9; // T/2, where the base point is farthest, falls inside a step
        let free = rrr(None, Redundancy::MinSpeed);
        let q0 = free.inverse_near([0.6, 0.2], None, &[0.5, 0.5, -1.0]).unwrap();
        let mut motion = |t: f64| Ok((out_and_back(t, duration), None));
        let samples = joint_trajectory(&free, &q0, duration, steps, &mut motion).unwrap();
        // the joint whose interpolated peak rises most above its highest sample
        let (j, top, peak) = (0..3)
            .map(|j| {
                let top = samples.iter().map(|s| s.q[j]).fold(f64::MIN, f64::max);
                let peak = samples
                    .windows(2)
                    .flat_map(|w| candidates((w[0].q[j], w[0].qd[j]), (w[1].q[j], w[1].qd[j]), w[1].t - w[0].t))
                    .map(|(_, v)| v)
                    .fold(f64::MIN, f64::max);
                (j, top, peak)
            })
            .max_by(|a, b| (a.2 - a.1).total_cmp(&(b.2 - b.1)))
            .unwrap();
        assert!(
            peak > top + 1e-6,
            "joint {j}: no excursion between samples ({top} vs {peak})"
        );
        let mut limits = vec![[-10.0, 10.0]; 3];
        limits[j] = [-10.0, 0.5 * (top + peak)];
        let bounded = rrr(Some(limits), Redundancy::MinSpeed);
        let e = joint_trajectory(&bounded, &q0, duration, steps, &mut motion).unwrap_err();
        match &e {
            XynrError::Plan(PlanError::RangeViolated {
                joint,
                first,
                time,
                value,
                ..
            }) => {
                assert_eq!(joint, &format!("q{}", j + 1));
                assert!(*value > 0.5 * (top + peak) && (*value - peak).abs() < 1e-12, "{e}");
                // inside a step, not at a sample
                assert!(samples.iter().all(|s| (s.t - first).abs() > 1e-6), "{e}");
                assert!(first < time, "{e}");
            }
            other => panic!("expected RangeViolated, got {other:?}"),
        }
        assert!(e.to_string().contains("robot.base.q_min"), "{e}");
        // three joints: the advice speaks of every joint, not of "both"
        assert!(
            e.to_string()
                .ends_with("so that the base stays where every joint is in range"),
            "{e}"
        );
    }

    /// A motion that stretches the arm is stopped at the singularity with its step's times.
    #[test]
    fn a_stretched_arm_is_reported_with_its_time() {
        let base = rrr(None, Redundancy::MinSpeed);
        let q0 = base.inverse_near([0.6, 0.2], None, &[0.5, 0.5, -1.0]).unwrap();
        // straight out along the start's direction, past the reach of 1.2 m
        let dir = [0.6 / 0.4f64.sqrt(), 0.2 / 0.4f64.sqrt()];
        let mut motion = |t: f64| Ok(([[0.6 + dir[0] * t, 0.2 + dir[1] * t], dir, [0.0, 0.0]], None));
        let e = joint_trajectory(&base, &q0, 1.0, 100, &mut motion).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(
                e,
                XynrError::Map(MapError::SerialSingularity { .. } | MapError::Unreachable { .. })
            ),
            "{msg}"
        );
        assert!(msg.contains("between t = "), "{msg}");
    }

    /// The joint-speed peaks of the two rules on one RRR motion (printed, docs/math.md), and
    /// what joint_centre buys: its joints stay nearer the middle of their ranges.
    #[test]
    fn joint_centre_stays_nearer_the_middle_than_min_speed() {
        let duration = 4.0;
        let limits = vec![[-1.5, 2.5], [-0.5, 3.0], [-3.1, 0.6]];
        let centre: Vec<f64> = limits.iter().map(|[lo, hi]| 0.5 * (lo + hi)).collect();
        let mut report = Vec::new();
        for rule in [Redundancy::MinSpeed, Redundancy::JointCentre { gain: 2.0 }] {
            let base = rrr(Some(limits.clone()), rule);
            let q0 = base.inverse_near([0.6, 0.2], None, &centre).unwrap();
            let mut motion = |t: f64| Ok((out_and_back(t, duration), None));
            let samples = joint_trajectory(&base, &q0, duration, 400, &mut motion).unwrap();
            let peaks: Vec<f64> = (0..3)
                .map(|j| samples.iter().map(|s| s.qd[j].abs()).fold(0.0, f64::max))
                .collect();
            let off: f64 = samples
                .iter()
                .map(|s| (0..3).map(|j| (s.q[j] - centre[j]).powi(2)).sum::<f64>().sqrt())
                .sum::<f64>()
                / samples.len() as f64;
            println!(
                "{}: peak |q̇| = {peaks:.4?} rad/s, mean distance from the centre {off:.4} rad",
                rule.name()
            );
            report.push(off);
        }
        assert!(
            report[1] < report[0],
            "joint_centre {} vs min_speed {}",
            report[1],
            report[0]
        );
    }
}
