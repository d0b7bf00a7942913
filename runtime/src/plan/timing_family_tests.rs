//! Tests of the timing-law family along a path: every member stays on the path and keeps the
//! boundary jets, the measure's composed quantities equal the member plan's flat map, the exact
//! gradients through the composition equal central differences, a law that runs backwards is
//! refused, and the time-optimal motion along a path meets every limit while 0.98 of its
//! duration meets them with no timing law of the family (nor of a larger one).

use crate::maps::generic::Generic;
use crate::model::robot::Robot;
use crate::plan::family::{Family, Measure};
use crate::plan::limits::{shortest_duration_of, LimitCheck, Limits};
use crate::plan::optimize::{constraints_and_jacobian, cost_and_gradient, CostWeights, OptimizeSpec, Optimizer};
use crate::plan::path::{plan_along, PathPlan, PathShape};
use crate::plan::planner::Plan;
use crate::plan::timing_family::member_path_plan;
use crate::FlatOutput;
use approx::assert_relative_eq;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fixtures::{rr, upright as rest};

/// The paper's gravity robot carried from (1, 1) to (2, 1) along a curve through a point below
/// the line, and the limits of scenarios/path-curve.toml.
fn case() -> (Robot, Vec<f64>, Vec<f64>, PathShape, Limits) {
    let cp = 1.0 + 4.0 / 3.0;
    let shape = PathShape::Through(vec![[1.0, cp], [1.5, 2.0], [2.0, cp]]);
    let limits = Limits {
        accel: Some(12.0),
        base_speed: Some(1.0),
        joint_speed: Some([1.0, 1.5]),
        force: Some(40.0),
        zeta_margin: Some(5.0),
        ..Limits::default()
    };
    (Robot::paper(9.81), rest([1.0, 1.0]), rest([2.0, 1.0]), shape, limits)
}

fn jet(plan: &Plan, t: f64) -> (Vec<f64>, Vec<f64>) {
    let k = 2 * plan.n() + 3;
    let (mut x, mut y) = (vec![0.0; k], vec![0.0; k]);
    plan.jet_at(t, &mut x, &mut y);
    (x, y)
}

fn lowest(maps: &mut Generic, duration: f64) -> PathPlan {
    let (_, start, goal, shape, _) = case();
    plan_along(maps, &start, &goal, duration, &shape).unwrap()
}

/// Random members: CP_n(t) = P(s(t)) at 200 times to 1e-12 m (the path is kept), and the
/// boundary jets (orders 0..=2n+1) are the lowest-degree law's to 1e-9 of their scale.
#[test]
fn every_member_stays_on_the_path_and_keeps_the_boundary_jets() {
    let (robot, ..) = case();
    let mut maps = Generic::new(&robot).unwrap();
    let pp = lowest(&mut maps, 6.0);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for extra in [1, 3, 5] {
        let family = Family::along_path(&pp, extra).unwrap();
        assert_eq!(family.dim(), extra);
        let c: Vec<f64> = (0..extra).map(|_| rng.gen_range(-0.05..0.05)).collect();
        let plan = family.plan(&c).unwrap();
        let member = member_path_plan(&pp, extra, &c, plan.clone()).unwrap();
        for i in 0..=200 {
            let t = 6.0 * i as f64 / 200.0;
            let want = pp.point(member.timing_at(t / 6.0));
            let (x, y) = jet(&plan, t);
            assert!((x[0] - want[0]).hypot(y[0] - want[1]) < 1e-12, "extra {extra}, t = {t}");
        }
        for t in [0.0, 6.0] {
            let ((x, y), (x0, y0)) = (jet(&plan, t), jet(&pp.plan, t));
            for k in 0..2 * robot.n() + 2 {
                assert!((x[k] - x0[k]).abs() < 1e-9 * x0[k].abs().max(1.0), "x^({k}) at {t}");
                assert!((y[k] - y0[k]).abs() < 1e-9 * y0[k].abs().max(1.0), "y^({k}) at {t}");
            }
        }
    }
}

/// The measure composes the path with s's jet: its quantities equal the member plan's flat map.
#[test]
fn composed_quantities_match_the_member_plans_flat_map() {
    let (robot, ..) = case();
    let mut maps = Generic::new(&robot).unwrap();
    let pp = lowest(&mut maps, 6.0);
    let family = Family::along_path(&pp, 4).unwrap();
    let c = [0.04, -0.03, 0.02, 0.05];
    let plan = family.plan(&c).unwrap();
    let mut measure = Measure::new(&robot, pp.plan.sigma());
    let mut out = FlatOutput::new(2);
    let mut zeta = vec![0.0; 2];
    for i in 1..20 {
        let t = 6.0 * i as f64 / 20.0;
        let q = measure.real(&family.jets_at(t), &c, &mut zeta).unwrap();
        plan.reference_at(&mut maps, t, &mut out).unwrap();
        let swing: f64 = out.qd[2..4].iter().map(|w| w * w).sum();
        for (a, b) in [
            (q.base_pos[0], out.q[0]),
            (q.base_pos[1], out.q[1]),
            (q.base_vel[0], out.qd[0]),
            (q.base_vel[1], out.qd[1]),
            (q.base_acc[0], out.base_acc[0]),
            (q.base_acc[1], out.base_acc[1]),
            (q.swing, swing),
            (zeta[0], out.lrap[0]),
            (zeta[1], out.lrap[1]),
        ] {
            assert_relative_eq!(a, b, epsilon = 1e-9, max_relative = 1e-9);
        }
    }
}

/// The dual-number gradients of every cost and of every constraint equal central differences.
#[test]
fn exact_gradients_through_the_composition_equal_central_differences() {
    let (robot, _, _, _, limits) = case();
    let mut maps = Generic::new(&robot).unwrap();
    let pp = lowest(&mut maps, 6.0);
    let family = Family::along_path(&pp, 3).unwrap();
    let c = [0.1, -0.05, 0.08];
    let h = 1e-6;
    let shifted = |d: usize, by: f64| {
        let mut v = c.to_vec();
        v[d] += by;
        v
    };
    for cost in ["accel", "force", "swing"] {
        let w = CostWeights::named(cost).unwrap();
        let (_, grad) = cost_and_gradient(&robot, &family, w, &c).unwrap();
        let scale = grad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
        for d in 0..3 {
            let up = cost_and_gradient(&robot, &family, w, &shifted(d, h)).unwrap().0;
            let dn = cost_and_gradient(&robot, &family, w, &shifted(d, -h)).unwrap().0;
            let fd = (up - dn) / (2.0 * h);
            assert!((grad[d] - fd).abs() <= 1e-6 * scale, "{cost} d{d}: {} vs {fd}", grad[d]);
        }
    }
    let base = rr();
    let (g, jac) = constraints_and_jacobian(&robot, &base, &family, &limits, &c).unwrap();
    for d in 0..3 {
        let up = constraints_and_jacobian(&robot, &base, &family, &limits, &shifted(d, h))
            .unwrap()
            .0;
        let dn = constraints_and_jacobian(&robot, &base, &family, &limits, &shifted(d, -h))
            .unwrap()
            .0;
        for k in 0..g.len() {
            let fd = (up[k] - dn[k]) / (2.0 * h);
            assert!(
                (jac[k][d] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                "constraint {k} d{d}: {} vs {fd}",
                jac[k][d]
            );
        }
    }
}

/// A member whose law runs backwards along the path somewhere is refused, naming the field.
#[test]
fn a_member_running_backwards_along_the_path_is_refused() {
    let (robot, ..) = case();
    let mut maps = Generic::new(&robot).unwrap();
    let pp = lowest(&mut maps, 6.0);
    let family = Family::along_path(&pp, 1).unwrap();
    // ψ_1 peaks at 1 in the middle; s₀ rises by 1 over the plan, so −5 ψ_1 sends s back
    let e = family.plan(&[-5.0]).unwrap_err().to_string();
    assert!(e.contains("plan.optimize") && e.contains("runs backwards"), "{e}");
    family.plan(&[0.2]).unwrap();
}

/// The time-optimal timing law along the path (the family's shortest duration T*) meets every
/// limit and is faster than the lowest-degree law's; at 0.98 T* the optimiser finds no member
/// that meets them, and its error names the binding limit. (T* is the family's: with more free
/// coefficients it falls further, docs/planning.md.)
#[test]
fn the_time_optimal_law_along_a_path_is_feasible_and_98_percent_of_it_is_not() {
    let (robot, start, goal, shape, limits) = case();
    let base = rr();
    let mut maps = Generic::new(&robot).unwrap();
    let mut check = LimitCheck::new(&robot, &base, &limits).unwrap();
    let law = shortest_duration_of(&mut maps, &mut check, 0.0, 30.0, &mut |m, t| {
        Ok(plan_along(m, &start, &goal, t, &shape)?.plan)
    })
    .unwrap();
    let spec = OptimizeSpec::new(CostWeights::named("accel").unwrap(), 4);
    let mut quiet = |_: &_| {};
    let mut optimizer = Optimizer::new(&robot, &base, &limits, &spec, &mut quiet).along_path(&shape, &start, &goal);
    let (best, search) = optimizer.shortest(&mut maps, &start, &goal, &[], law.duration).unwrap();
    let t_star = search.duration;
    assert!(
        t_star < 0.9 * law.duration,
        "T* {t_star} vs the lowest law's {}",
        law.duration
    );
    assert_relative_eq!(best.plan.duration(), t_star);
    best.plan.check_feasible(&mut maps).unwrap();
    let usage = check.check(&best.plan, &mut maps).unwrap();
    assert!(usage.iter().any(|u| u.usage > 0.99), "no limit binds at T*: {usage:?}");
    let short = plan_along(&mut maps, &start, &goal, 0.98 * t_star, &shape).unwrap();
    let e = optimizer.optimize(&mut maps, &short.plan).unwrap_err().to_string();
    assert!(e.starts_with("plan.limits.") && e.contains("cannot be met"), "{e}");
}
