//! The plan's own rounding floor: how far one ulp of the boundary states moves the nominal base
//! acceleration. The boundary data enter the plan's polynomial scaled by T^k and leave its k-th
//! derivative divided by T^k, so at a tiny duration the rounding of the start and goal states
//! (cos(π/2) is 6e-17, not 0) grows like T^-(2n+2) in the input and becomes the plan: a
//! stationary 1e-4 s plan of the paper's robot asks for |a| = 240 m/s² where 9.81 is exact.
//! At a huge duration the other end binds: the boundary derivatives enter the polynomial
//! multiplied by T^k, so one ulp of a zero derivative (in its own units) outweighs a plan whose
//! accelerations fall like T^-2. The same perturbation is harmless at any duration the double
//! precision can carry.

use crate::error::InputError;
use crate::error::Result;
use crate::maps::generic::Generic;
use crate::maps::FlatOutput;
use crate::plan::planner::{Plan, Via};

/// Times along the plan (both ends included) at which the two nominals are compared.
const SAMPLES: usize = 200;

/// The largest change of the nominal base acceleration one ulp may cause, relative to the
/// larger of the plan's peak |a| and 1 m/s², before the plan is refused as rounding. Any plan
/// the closed loop can track to its 1e-6 m self-check is many orders of magnitude below.
const PLAN_FLOOR_REL: f64 = 1e-6;

/// What one ulp of every boundary state component does to the nominal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanFloor {
    /// Largest change of the nominal |a| over the samples (m/s²).
    pub deviation: f64,
    /// Peak nominal |a| over the same samples (m/s²).
    pub peak: f64,
}

/// `x` moved by one ulp of the larger of |x| and 1, away from zero.
fn ulp_up(x: f64) -> f64 {
    x + x.abs().max(1.0) * f64::EPSILON
}

/// How a plan is made again from other boundary states over a duration: the minimal plan
/// through the via points, or a path plan along its path.
pub(crate) type Replan<'a> = dyn FnMut(&mut Generic, &[f64], &[f64], f64) -> Result<Plan> + 'a;

/// Plans again from `start` and `goal` with every component moved by one ulp, and compares the
/// two nominal base accelerations along `plan`. A perturbed plan that cannot be built or
/// evaluated (singular at a sample) gives `None`: the plan's own checks judge it.
pub fn plan_floor(maps: &mut Generic, plan: &Plan, start: &[f64], goal: &[f64], vias: &[Via]) -> Option<PlanFloor> {
    plan_floor_of(maps, plan, start, goal, &mut |m, s, g, t| {
        Plan::with_vias(m, s, g, t, vias)
    })
}

/// [`plan_floor`] for a plan that `replan` makes from its boundary states (a path plan, whose
/// perturbed twin is the path plan of the perturbed states, not the minimal plan).
pub(crate) fn plan_floor_of(
    maps: &mut Generic,
    plan: &Plan,
    start: &[f64],
    goal: &[f64],
    replan: &mut Replan,
) -> Option<PlanFloor> {
    let (s, g): (Vec<f64>, Vec<f64>) = (
        start.iter().map(|&x| ulp_up(x)).collect(),
        goal.iter().map(|&x| ulp_up(x)).collect(),
    );
    let other = replan(maps, &s, &g, plan.duration()).ok()?;
    let n = plan.n();
    let (mut a, mut b) = (FlatOutput::new(n), FlatOutput::new(n));
    let (mut deviation, mut peak) = (0.0f64, 0.0f64);
    for k in 0..=SAMPLES {
        let t = plan.duration() * k as f64 / SAMPLES as f64;
        plan.reference_at(maps, t, &mut a).ok()?;
        other.reference_at(maps, t, &mut b).ok()?;
        peak = peak.max(a.a[0].hypot(a.a[1]));
        deviation = deviation.max((a.a[0] - b.a[0]).hypot(a.a[1] - b.a[1]));
    }
    (deviation.is_finite() && peak.is_finite()).then_some(PlanFloor { deviation, peak })
}

/// Refuses a plan whose nominal is rounding (`PLAN_FLOOR_REL`), naming `plan.duration` as the
/// cause and how the rounding grows with it.
pub fn check_plan_floor(maps: &mut Generic, plan: &Plan, start: &[f64], goal: &[f64], vias: &[Via]) -> Result<()> {
    check_plan_floor_of(maps, plan, start, goal, &mut |m, s, g, t| {
        Plan::with_vias(m, s, g, t, vias)
    })
}

/// [`check_plan_floor`] for a plan that `replan` makes from its boundary states.
pub(crate) fn check_plan_floor_of(
    maps: &mut Generic,
    plan: &Plan,
    start: &[f64],
    goal: &[f64],
    replan: &mut Replan,
) -> Result<()> {
    let Some(f) = plan_floor_of(maps, plan, start, goal, replan) else {
        return Ok(());
    };
    let relative = |f: &PlanFloor| f.deviation / f.peak.max(1.0);
    if relative(&f) > PLAN_FLOOR_REL {
        let n = plan.n();
        // which way the duration must go: the floor at twice the duration says whether the
        // rounding falls with T (a short plan) or grows with it (a long one)
        let doubled = replan(maps, start, goal, 2.0 * plan.duration())
            .ok()
            .and_then(|p| plan_floor_of(maps, &p, start, goal, replan));
        let too_long = doubled.is_some_and(|d| relative(&d) > relative(&f));
        let message = if too_long {
            format!(
                "{} s is too long for double precision: one ulp of the start and goal states moves the plan's base acceleration by {:.2e} m/s^2 (its peak is {:.2e} m/s^2), because the rounding of their derivatives enters the plan multiplied by powers of T up to T^{} (at twice the duration it moves it by {:.2e}); use a shorter plan.duration",
                plan.duration(),
                f.deviation,
                f.peak,
                2 * n + 1,
                doubled.map_or(f64::NAN, |d| d.deviation)
            )
        } else {
            format!(
                "{} s is too short for double precision: one ulp of the start and goal states moves the plan's base acceleration by {:.2e} m/s^2 (its peak is {:.2e} m/s^2), because their rounding enters the input u = CP_n^({}) divided by T^{}; use a longer plan.duration",
                plan.duration(),
                f.deviation,
                f.peak,
                2 * n + 2,
                2 * n + 2
            )
        };
        return Err(InputError::InvalidParameter {
            field: "plan.duration".into(),
            message,
        }
        .into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot::{PassiveLink, Robot};
    use std::f64::consts::FRAC_PI_2;

    /// The paper's gravity robot at rest upright at (1, 1): ζ_1^(0) = g0, everything else 0.
    fn rest(n: usize) -> (Generic, Vec<f64>) {
        let robot = Robot::new(vec![PassiveLink::rod(1.0, 1.0); n], 9.81).unwrap();
        let maps = Generic::new(&robot).unwrap();
        let mut s = vec![1.0, 1.0];
        s.extend(vec![FRAC_PI_2; n]);
        s.extend(vec![0.0; n + 2]);
        s.push(9.81);
        s.extend(vec![0.0; 2 * n - 1]);
        (maps, s)
    }

    #[test]
    fn a_stationary_plan_is_refused_at_1e_4_s_and_kept_at_10_s() {
        let (mut maps, s) = rest(2);
        let short = Plan::new(&mut maps, &s, &s, 1e-4).unwrap();
        let f = plan_floor(&mut maps, &short, &s, &s, &[]).unwrap();
        assert!(f.deviation > 1.0, "{f:?}");
        let e = check_plan_floor(&mut maps, &short, &s, &s, &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("plan.duration") && e.contains("too short"), "{e}");
        let long = Plan::new(&mut maps, &s, &s, 10.0).unwrap();
        let f = plan_floor(&mut maps, &long, &s, &s, &[]).unwrap();
        assert!(f.deviation < 1e-12, "{f:?}");
        assert!((f.peak - 9.81).abs() < 1e-9, "{f:?}");
        check_plan_floor(&mut maps, &long, &s, &s, &[]).unwrap();
    }

    #[test]
    fn the_floor_grows_like_t_to_the_minus_2n_plus_2() {
        // from 1e-3 s to 1e-4 s the deviation grows by about 10^(2n+2) = 1e6 at n = 2 (within
        // a factor of 30 either way: the ulps land differently at each duration)
        let (mut maps, s) = rest(2);
        let dev = |t: f64, maps: &mut Generic| {
            let p = Plan::new(maps, &s, &s, t).unwrap();
            plan_floor(maps, &p, &s, &s, &[]).unwrap().deviation
        };
        let ratio = dev(1e-4, &mut maps) / dev(1e-3, &mut maps);
        assert!(ratio > 1e6 / 30.0 && ratio < 1e6 * 30.0, "{ratio:e}");
    }
}
