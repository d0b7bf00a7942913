//! Tests of the keep-out zones as constraints of the optimiser: a link's clearance in dual
//! numbers against central differences where its active feature does not change, the sampled
//! constraints' Jacobian through the family and through the timing laws along a path likewise, and on the paper's gravity move a zone that
//! the plan optimised without zones enters: with the zones as constraints `[plan.optimize]` and
//! the time-optimal search return plans that pass the continuous keep-out check with the zone
//! active, T* with the zone at least T* without, and 0.98 T* infeasible.

use crate::maps::generic::Generic;
use crate::model::base::Base;
use crate::model::robot::Robot;
use crate::plan::family::Family;
use crate::plan::keep_out::{KeepOut, Zone};
use crate::plan::limits::{shortest_duration, LimitCheck, Limits};
use crate::plan::optimize::{constraints_and_jacobian_with, CostWeights, OptimizeSpec, Optimized, Optimizer};
use crate::plan::path::{plan_along, PathShape};
use crate::plan::planner::Plan;
use crate::FlatOutput;
use num_dual::Dual64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fixtures::{rr, upright as rest};

/// How close the optimised plan comes to a zone it is pushed against (m): the constraint
/// points keep 1e-6 of the zone's size free, and the refinement rounds what the plan dipped
/// between them.
const ACTIVE: f64 = 1e-3;

/// The paper's gravity move: the base 1 m sideways in 10 s, the links upright.
fn setup() -> (Robot, Generic, Vec<f64>, Vec<f64>) {
    let robot = Robot::paper(9.81);
    let maps = Generic::new(&robot).unwrap();
    (robot, maps, rest([1.0, 1.0]), rest([2.0, 1.0]))
}

fn accel(extra: usize) -> OptimizeSpec {
    OptimizeSpec::new(CostWeights::named("accel").unwrap(), extra)
}

/// `plan`'s CP_n at time t.
fn cp(robot: &Robot, plan: &Plan, maps: &mut Generic, t: f64) -> [f64; 2] {
    let mut out = FlatOutput::new(robot.n());
    plan.reference_at(maps, t, &mut out).unwrap();
    let (mut x, mut y) = (out.q[0], out.q[1]);
    for (i, l) in robot.l().iter().enumerate() {
        x += l * out.q[2 + i].cos();
        y += l * out.q[2 + i].sin();
    }
    [x, y]
}

/// One-sided differences of f at x along coordinate k, step h: (left, right).
fn one_sided(f: &dyn Fn(&[f64; 4]) -> f64, x: [f64; 4], k: usize, h: f64) -> (f64, f64) {
    let (mut up, mut dn) = (x, x);
    up[k] += h;
    dn[k] -= h;
    let f0 = f(&x);
    ((f0 - f(&dn)) / h, (f(&up) - f0) / h)
}

#[test]
fn clearance_gradient_matches_central_differences_where_smooth() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let (mut tested, mut kinks) = (0usize, 0usize);
    for _ in 0..400 {
        let mut p = || [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0)];
        let (a, b, c, d) = (p(), p(), p(), p());
        let zones = [
            Zone::Circle {
                center: c,
                radius: d[0].abs() * 0.5 + 0.1,
            },
            Zone::Box {
                min: [c[0].min(d[0]), c[1].min(d[1])],
                max: [c[0].max(d[0]), c[1].max(d[1])],
            },
        ];
        let x = [a[0], a[1], b[0], b[1]];
        for z in zones {
            let f = |x: &[f64; 4]| z.clearance([x[0], x[1]], [x[2], x[3]]);
            for k in 0..4 {
                let seed = |i: usize| Dual64::new(x[i], f64::from(u8::from(i == k)));
                let exact = z.clearance_of([seed(0), seed(1)], [seed(2), seed(3)]);
                approx::assert_relative_eq!(exact.re, f(&x), max_relative = 1e-14);
                // a kink within the step (the active feature changes): the two sides disagree
                let h = 1e-6;
                let (left, right) = one_sided(&f, x, k, h);
                if (left - right).abs() > 1e-4 {
                    kinks += 1;
                    continue;
                }
                let central = 0.5 * (left + right);
                assert!(
                    (exact.eps - central).abs() <= 1e-6 * exact.eps.abs().max(1.0),
                    "{z}, segment {a:?}–{b:?}, d{k}: exact {} vs central {central}",
                    exact.eps
                );
                tested += 1;
            }
        }
    }
    // the kinks are a thin set: nearly every case is smooth
    assert!(tested > 30 * kinks.max(1), "{tested} tested, {kinks} kinks");
}

/// The sampled constraints of `zones` (after those of no limit) and their Jacobian, held to
/// one-sided differences of step 1e-6 in every free coefficient of `family` at `c`, wherever the
/// two sides agree (a kink between them is skipped, and counted).
fn jacobian_matches(robot: &Robot, family: &Family, zones: &KeepOut, c: &[f64]) {
    let (base, limits) = (rr(), Limits::default());
    let g_at = |c: &[f64]| {
        constraints_and_jacobian_with(robot, &base, family, (&limits, Some(zones)), c)
            .unwrap()
            .0
    };
    let (g, jac) = constraints_and_jacobian_with(robot, &base, family, (&limits, Some(zones)), c).unwrap();
    assert_eq!(g.len(), jac.len());
    let (mut tested, mut kinks) = (0usize, 0usize);
    for d in 0..family.dim() {
        let side = |h: f64| -> Vec<f64> {
            let mut up = c.to_vec();
            up[d] += h;
            g_at(&up)
        };
        let h = 1e-6;
        let (gu, gd) = (side(h), side(-h));
        for (k, row) in jac.iter().enumerate() {
            let (left, right) = ((g[k] - gd[k]) / h, (gu[k] - g[k]) / h);
            if (left - right).abs() > 1e-3 * left.abs().max(1.0) {
                kinks += 1;
                continue;
            }
            let central = 0.5 * (left + right);
            assert!(
                (row[d] - central).abs() <= 1e-5 * row[d].abs().max(1.0),
                "constraint {k}, d{d}: exact {} vs central {central} (g = {})",
                row[d],
                g[k]
            );
            tested += 1;
        }
    }
    assert!(tested > 30 * kinks.max(1), "{tested} tested, {kinks} kinks");
}

/// A circle above the links' path at mid-plan and a box beside the arm's elbow, both clear at
/// the ends.
fn two_zones(robot: &Robot, plan: &Plan, maps: &mut Generic) -> KeepOut {
    let mid = cp(robot, plan, maps, 0.5 * plan.duration());
    let zones = [
        Zone::Circle {
            center: [mid[0], mid[1] + 0.4],
            radius: 0.2,
        },
        Zone::Box {
            min: [0.3, 2.5],
            max: [0.8, 3.0],
        },
    ];
    KeepOut::new(robot, &rr(), &zones)
}

#[test]
fn zone_constraint_jacobian_matches_central_differences() {
    let (robot, mut maps, start, goal) = setup();
    let minimal = Plan::new(&mut maps, &start, &goal, 10.0).unwrap();
    let family = Family::new(&minimal, 3).unwrap();
    let zones = two_zones(&robot, &minimal, &mut maps);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let c: Vec<f64> = (0..family.dim()).map(|_| rng.gen_range(-0.02..0.02)).collect();
    jacobian_matches(&robot, &family, &zones, &c);
}

/// The same along a path: the free coefficients move the timing law, and the links' ends
/// come through the path composed with it.
#[test]
fn zone_constraint_jacobian_along_a_path_matches_central_differences() {
    let (robot, mut maps, start, goal) = setup();
    let top = 1.0 + 4.0 / 3.0;
    let shape = PathShape::Through(vec![[1.0, top], [1.5, 2.0], [2.0, top]]);
    let pp = plan_along(&mut maps, &start, &goal, 6.0, &shape).unwrap();
    let family = Family::along_path(&pp, 3).unwrap();
    let zones = two_zones(&robot, &pp.plan, &mut maps);
    let c = [0.01, -0.02, 0.015];
    jacobian_matches(&robot, &family, &zones, &c);
}

/// The optimised plan of `spec` over `minimal`'s duration, with `zones` as constraints or not.
fn optimize(
    (robot, base): (&Robot, &Base),
    maps: &mut Generic,
    minimal: &Plan,
    limits: &Limits,
    zones: Option<&KeepOut>,
) -> crate::Result<Optimized> {
    let spec = accel(4);
    let mut progress = |_: &crate::plan::optimize::Progress| {};
    let mut optimizer = Optimizer::new(robot, base, limits, &spec, &mut progress);
    match zones {
        Some(z) => optimizer.with_keep_out(z).optimize(maps, minimal),
        None => optimizer.optimize(maps, minimal),
    }
}

/// A box over the path of CP_n at mid-plan of `plan`, its lower side `depth` below it and its
/// upper side out of the links' reach (a link inside is pushed towards the nearest side): a plan
/// stays out by lowering CP_n there, dipping the base or leaning the links.
fn zone_over(robot: &Robot, plan: &Plan, maps: &mut Generic, depth: f64) -> Zone {
    let mid = cp(robot, plan, maps, 0.5 * plan.duration());
    Zone::Box {
        min: [mid[0] - 0.2, mid[1] - depth],
        max: [mid[0] + 0.2, mid[1] + 1.0],
    }
}

#[test]
fn the_optimiser_goes_around_a_zone_its_plan_entered() {
    let (robot, mut maps, start, goal) = setup();
    let base = rr();
    let minimal = Plan::new(&mut maps, &start, &goal, 10.0).unwrap();
    let limits = Limits {
        accel: Some(30.0),
        ..Limits::default()
    };
    let free = optimize((&robot, &base), &mut maps, &minimal, &limits, None).unwrap();
    let zone = zone_over(&robot, &free.plan, &mut maps, 0.03);
    let zones = KeepOut::new(&robot, &base, &[zone]);
    // without the zones as constraints the optimised plan enters the zone
    let e = zones.check(&free.plan, &mut maps).unwrap_err().to_string();
    assert!(e.contains("plan.keep_out[0]"), "{e}");
    let o = optimize((&robot, &base), &mut maps, &minimal, &limits, Some(&zones)).unwrap();
    // the continuous check, independently of the optimiser's: clear, with the zone active
    let a = zones.check(&o.plan, &mut maps).unwrap();
    assert!(a[0].clearance > 0.0 && a[0].clearance < ACTIVE, "{a:?}");
    o.plan.check_feasible(&mut maps).unwrap();
    LimitCheck::new(&robot, &base, &limits)
        .unwrap()
        .check(&o.plan, &mut maps)
        .unwrap();
    // going around costs more than the free optimum
    assert!(
        o.stats.cost > free.stats.cost,
        "{} vs {}",
        o.stats.cost,
        free.stats.cost
    );
}

#[test]
fn the_time_optimal_search_keeps_out_of_a_zone() {
    let (robot, mut maps, start, goal) = setup();
    let base = rr();
    let limits = Limits {
        accel: Some(12.0),
        base_speed: Some(1.0),
        force: Some(40.0),
        zeta_margin: Some(5.0),
        ..Limits::default()
    };
    let mut check = LimitCheck::new(&robot, &base, &limits).unwrap();
    let minimal = shortest_duration(&mut maps, &mut check, &start, &goal, &[], 30.0).unwrap();
    let spec = accel(4);
    let (free, s_free) = Optimizer::new(&robot, &base, &limits, &spec, &mut |_| {})
        .shortest(&mut maps, &start, &goal, &[], minimal.duration)
        .unwrap();
    let zone = zone_over(&robot, &free.plan, &mut maps, 0.03);
    let zones = KeepOut::new(&robot, &base, &[zone]);
    assert!(zones.check(&free.plan, &mut maps).is_err());
    let (o, s) = Optimizer::new(&robot, &base, &limits, &spec, &mut |_| {})
        .with_keep_out(&zones)
        .shortest(&mut maps, &start, &goal, &[], minimal.duration)
        .unwrap();
    eprintln!(
        "T* free {:.5} s ({} tried), with the zone {:.5} s ({} tried, {:?})",
        s_free.duration, s_free.tried, s.duration, s.tried, s.time
    );
    assert!(
        s.duration >= s_free.duration * (1.0 - 1e-3),
        "{} vs {}",
        s.duration,
        s_free.duration
    );
    let a = zones.check(&o.plan, &mut maps).unwrap();
    assert!(a[0].clearance > 0.0 && a[0].clearance < ACTIVE, "{a:?}");
    check.check(&o.plan, &mut maps).unwrap();
    let below = Plan::new(&mut maps, &start, &goal, 0.98 * s.duration).unwrap();
    assert!(optimize((&robot, &base), &mut maps, &below, &limits, Some(&zones)).is_err());
}
