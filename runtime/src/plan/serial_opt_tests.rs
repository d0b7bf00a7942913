//! Tests of `[plan.optimize]` on a serial base, on random RRR, PRR and RRRR chains: the joints
//! integrated to the constraint points are the serial check's joints, the constraints' exact
//! gradients (joint speeds, accelerations, torques, ranges, zones) equal central differences of the same discretised constraints, an optimised plan
//! makes a per-joint bound active and passes the continuous serial check, and a keep-out zone
//! an actuated link of the minimal plan crosses is met by the optimised plan, touching it.

use crate::maps::generic::Generic;
use crate::model::any_base::SerialArm;
use crate::model::arm::ArmLink;
use crate::model::base::{Base, BaseKind};
use crate::model::robot::Robot;
use crate::model::serial::{default_axes, JointType, Redundancy, SerialBase, SerialJoint};
use crate::model::serial_dynamics::SerialInertia;
use crate::plan::family::{Family, Measure, NodeJets};
use crate::plan::keep_out::{KeepOut, Link, Zone};
use crate::plan::limits::{Limits, Quantity};
use crate::plan::optimize::{CostWeights, Discretised, OptimizeSpec, Optimizer, Problem, SerialOpt};
use crate::plan::path::{plan_along, PathShape};
use crate::plan::planner::Plan;
use crate::plan::quadrature::Quadrature;
use crate::plan::serial_check::{serial_joints, JointBounds};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fixtures::{rest_state as rest, UP};

/// The paper's robot with gravity, and its minimal plan from (1, 1) to (1.4, 1.2) over 6 s.
fn setup() -> (Robot, Generic, Plan) {
    let robot = Robot::paper(9.81);
    let mut maps = Generic::new(&robot).unwrap();
    let start = rest(2, [1.0, 1.0], &[UP, UP], 9.81);
    let goal = rest(2, [1.4, 1.2], &[UP, UP], 9.81);
    let plan = Plan::with_vias(&mut maps, &start, &goal, 6.0, &[]).unwrap();
    (robot, maps, plan)
}

/// A random chain of `letters` whose start joints (regular, σ_min/σ_max > 0.2) place its end at
/// the plan's start, and along which the minimal plan's joints integrate; under the orientation
/// rule it holds its start's end-link angle. Joint ranges ±4 about the start.
fn random_arm(letters: &str, rule: Redundancy, rng: &mut ChaCha8Rng, maps: &mut Generic, plan: &Plan) -> SerialArm {
    let kinds: Vec<JointType> = letters.chars().map(|c| JointType::from_letter(c).unwrap()).collect();
    loop {
        let joints: Vec<SerialJoint> = kinds
            .iter()
            .zip(default_axes(&kinds))
            .map(|(k, ax)| match k {
                JointType::Revolute => SerialJoint::revolute(rng.gen_range(0.6..1.4)),
                JointType::Prismatic => SerialJoint::prismatic(rng.gen_range(-0.3..0.3), ax + rng.gen_range(-0.3..0.3)),
            })
            .collect();
        let q: Vec<f64> = (0..kinds.len()).map(|_| rng.gen_range(-2.0..2.0)).collect();
        let limits: Vec<[f64; 2]> = q.iter().map(|v| [v - 4.0, v + 4.0]).collect();
        let at_zero = SerialBase::new(joints.clone(), [0.0, 0.0], Some(limits.clone()), rule).unwrap();
        if !at_zero.check_regular(&q).is_ok_and(|r| r > 0.2) {
            continue;
        }
        let p = at_zero.forward(&q).unwrap();
        let base = SerialBase::new(joints, [1.0 - p[0], 1.0 - p[1]], Some(limits), rule).unwrap();
        let phi = matches!(rule, Redundancy::Orientation { .. }).then(|| base.end_angle(&q).unwrap());
        // random link masses (every other chain massless: its torques are Jᵀ F)
        let inertia = rng.gen_bool(0.5).then(|| {
            let links = kinds
                .iter()
                .zip(base.joints())
                .map(|(k, j)| match k {
                    JointType::Revolute => ArmLink::Revolute {
                        mass: rng.gen_range(0.5..3.0),
                        com: 0.5 * j.link,
                        inertia: rng.gen_range(0.05..0.5),
                    },
                    JointType::Prismatic => ArmLink::Prismatic {
                        mass: rng.gen_range(0.5..3.0),
                    },
                })
                .collect();
            SerialInertia::new(&base, links).unwrap()
        });
        let arm = SerialArm {
            base,
            phi,
            inertia,
            q_start: q.clone(),
            q_track: q,
        };
        if serial_joints(&arm, plan, maps, 600).is_ok() {
            return arm;
        }
    }
}

/// Bounds of every kind on every joint (loose: the gradients do not need them met).
fn loose(m: usize) -> JointBounds {
    JointBounds {
        speed: Some(vec![1.0; m]),
        accel: Some(vec![2.0; m]),
        torque: Some(vec![50.0; m]),
    }
}

/// The optimiser's discretised problem for `serial` on `family`'s members at the default rule's
/// nodes (the joint bounds, the ranges and the zones; no cost).
fn problem(robot: &Robot, family: &Family, serial: &SerialOpt) -> Problem {
    let quad = Quadrature::default_for(family.minimal().duration());
    let nodes: Vec<NodeJets> = quad.nodes.iter().map(|&t| family.jets_at(t)).collect();
    let mut measure = Measure::new(robot, family.minimal().sigma());
    let mut bounds = serial.joint_bounds();
    bounds.extend(serial.zone_bounds(robot.n()));
    let (nodes_joints, grid) = serial.nodes(robot, family, &nodes, &mut measure).unwrap();
    assert!(grid.error <= crate::plan::serial_nodes::JOINT_TOL, "{grid:?}");
    Problem {
        weights: CostWeights::default(),
        quad_weights: quad.weights,
        nodes,
        bounds,
        measure,
        base: None,
        scale: 1.0,
        serial: Some(nodes_joints),
    }
}

const CHAINS: [(&str, Redundancy); 4] = [
    ("RRR", Redundancy::MinSpeed),
    ("PRR", Redundancy::JointCentre { gain: 1.0 }),
    ("RRRR", Redundancy::Orientation { gain: 2.0 }),
    ("RRR", Redundancy::Orientation { gain: 2.0 }),
];

/// The joints the optimiser integrates to its nodes (at c = 0, on its chosen grid) are the
/// serial check's: q, q̇ and q̈ at the check's samples agree to 1e-8.
#[test]
fn the_integrated_joints_are_the_serial_checks() {
    let (robot, mut maps, plan) = setup();
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for (letters, rule) in CHAINS {
        let arm = random_arm(letters, rule, &mut rng, &mut maps, &plan);
        let samples = serial_joints(&arm, &plan, &mut maps, 12).unwrap();
        let family = Family::new(&plan, 2).unwrap();
        let nodes: Vec<NodeJets> = samples.iter().map(|s| family.jets_at(s.t)).collect();
        let bounds = loose(arm.base.m());
        let serial = SerialOpt {
            arm: &arm,
            bounds: &bounds,
            zones: &[],
            dt: 0.01,
        };
        let mut measure = Measure::new(&robot, plan.sigma());
        let (mut at, _) = serial.nodes(&robot, &family, &nodes, &mut measure).unwrap();
        let q = at.real(&nodes, &mut measure, &[0.0; 4]).unwrap();
        for (s, [q, qd, qdd]) in samples.iter().zip(&q) {
            for k in 0..arm.base.m() {
                let what = format!("{letters} {} t = {} joint {k}", rule.name(), s.t);
                assert!((q[k] - s.q[k]).abs() < 1e-8, "{what}: q {} vs {}", q[k], s.q[k]);
                assert!((qd[k] - s.qd[k]).abs() < 1e-8, "{what}: qd {} vs {}", qd[k], s.qd[k]);
                assert!(
                    (qdd[k] - s.qdd[k]).abs() < 1e-8,
                    "{what}: qdd {} vs {}",
                    qdd[k],
                    s.qdd[k]
                );
            }
        }
    }
}

/// Every constraint's exact gradient (joint speeds, accelerations, torques with and without
/// link masses, ranges, a zone with the passive and the actuated links) equals central differences of the same discretised
/// constraint, on random chains at a random member of the family.
#[test]
fn serial_constraint_gradients_equal_central_differences() {
    let (robot, mut maps, plan) = setup();
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    for (letters, rule) in CHAINS {
        let arm = random_arm(letters, rule, &mut rng, &mut maps, &plan);
        let bounds = loose(arm.base.m());
        // a zone below the start, away from every link
        let zones = [Zone::Circle {
            center: [1.3, 0.2],
            radius: 0.1,
        }];
        let serial = SerialOpt {
            arm: &arm,
            bounds: &bounds,
            zones: &zones,
            dt: 0.01,
        };
        // the free directions of the plan, and the timing laws along the straight path
        let start = rest(2, [1.0, 1.0], &[UP, UP], 9.81);
        let goal = rest(2, [1.4, 1.2], &[UP, UP], 9.81);
        let along = plan_along(&mut maps, &start, &goal, 6.0, &PathShape::Line).unwrap();
        for family in [Family::new(&plan, 2).unwrap(), Family::along_path(&along, 3).unwrap()] {
            gradients_match(
                &robot,
                &family,
                &serial,
                &mut rng,
                &format!("{letters} {}", rule.name()),
            );
        }
    }
}

/// [`serial_constraint_gradients_equal_central_differences`] on one family.
fn gradients_match(robot: &Robot, family: &Family, serial: &SerialOpt, rng: &mut ChaCha8Rng, name: &str) {
    let arm = serial.arm;
    let mut p = problem(robot, family, serial);
    let c: Vec<f64> = (0..family.dim()).map(|_| rng.gen_range(-0.02..0.02)).collect();
    let e = Discretised::eval(&mut p, &c);
    assert!(e.ok, "{name}: {:?}", e.error);
    let h = 1e-5;
    let mut worst = 0.0f64;
    for i in 0..c.len() {
        let mut cp = c.clone();
        cp[i] += h;
        let plus = Discretised::eval(&mut p, &cp).cons;
        cp[i] -= 2.0 * h;
        let minus = Discretised::eval(&mut p, &cp).cons;
        for (k, g) in e.cons_grad.iter().enumerate() {
            let fd = (plus[k] - minus[k]) / (2.0 * h);
            let err = (fd - g[i]).abs() / (1.0 + g[i].abs());
            assert!(
                err < 1e-6,
                "{name}: constraint {k} ({:?}) along c{i}: exact {} vs {fd}",
                p.bounds[k % p.bounds.len()].kind,
                g[i]
            );
            worst = worst.max(err);
        }
    }
    // the zone's rows for the actuated links move with c (the chain follows the base point)
    let nb = p.bounds.len();
    let actuated = (0..nb)
        .filter(|&b| {
            matches!(
                p.bounds[b].kind,
                super::optimize::Kind::KeepOut {
                    link: Link::Actuated(_),
                    ..
                }
            )
        })
        .collect::<Vec<_>>();
    assert_eq!(actuated.len(), arm.base.m());
    let moved = e
        .cons_grad
        .iter()
        .enumerate()
        .filter(|(k, _)| actuated.contains(&(k % nb)))
        .any(|(_, g)| g.iter().any(|v| v.abs() > 1e-6));
    assert!(moved, "{name}");
    println!(
        "{name}{}: worst relative gradient error {worst:.1e}",
        if family.is_timing() { " along a path" } else { "" }
    );
}

/// The optimiser on the serial base `arm` under `bounds` and `zones`, the accel cost, extra = 3.
fn optimise(
    robot: &Robot,
    maps: &mut Generic,
    plan: &Plan,
    serial: SerialOpt,
) -> crate::Result<crate::plan::optimize::Optimized> {
    let stand_in = Base::with_origin(BaseKind::PP, [0.0, 0.0]).unwrap();
    let limits = Limits::default();
    let spec = OptimizeSpec::new(CostWeights::named("accel").unwrap(), 3);
    Optimizer::new(robot, &stand_in, &limits, &spec, &mut |_| {})
        .with_serial(serial)
        .optimize(maps, plan)
}

/// A joint-speed bound at 90 % of the peak of the unbounded optimum's (accel cost) on a random
/// RRR chain: the minimal plan breaks it, the optimised plan meets it with the bound active, and
/// passes the same continuous serial check.
#[test]
fn an_optimised_serial_plan_makes_a_joint_bound_active_and_passes_the_check() {
    let (robot, mut maps, plan) = setup();
    let mut rng = ChaCha8Rng::seed_from_u64(33);
    let arm = random_arm("RRR", Redundancy::MinSpeed, &mut rng, &mut maps, &plan);
    let none = JointBounds {
        speed: Some(vec![1e3; 3]),
        ..JointBounds::default()
    };
    let serial = |bounds| SerialOpt {
        arm: &arm,
        bounds,
        zones: &[],
        dt: 0.01,
    };
    let free = optimise(&robot, &mut maps, &plan, serial(&none)).unwrap();
    let top = free
        .stats
        .usage
        .iter()
        .max_by(|a, b| a.value.total_cmp(&b.value))
        .unwrap()
        .clone();
    let Quantity::JointSpeed(k) = top.channel.quantity else {
        panic!("{top:?}")
    };
    let mut speed = vec![1e3; 3];
    speed[k] = 0.9 * top.value;
    let bounds = JointBounds {
        speed: Some(speed),
        ..JointBounds::default()
    };
    assert!(serial(&bounds).verify(&robot, &plan, &mut maps).is_err());
    let o = optimise(&robot, &mut maps, &plan, serial(&bounds)).unwrap();
    assert!(
        o.stats
            .active
            .iter()
            .any(|u| u.channel.quantity == Quantity::JointSpeed(k)),
        "{:?}",
        o.stats.usage
    );
    let usage = serial(&bounds)
        .verify(&robot, &o.plan, &mut maps)
        .map_err(|r| r.error)
        .unwrap();
    let u = usage
        .iter()
        .find(|u| u.channel.quantity == Quantity::JointSpeed(k))
        .unwrap();
    assert!(u.usage <= 1.0 && u.usage > 0.999, "{u:?}");
    let grid = o.stats.joint_grid.unwrap();
    assert!(
        grid.error <= crate::plan::serial_nodes::JOINT_TOL && grid.steps > 0,
        "{grid:?}"
    );
}

/// Distance from `x` to the segment [a, b].
fn to_segment(x: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let s = (((x[0] - a[0]) * d[0] + (x[1] - a[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1])).clamp(0.0, 1.0);
    (x[0] - a[0] - s * d[0]).hypot(x[1] - a[1] - s * d[1])
}

/// A circle an actuated link of the minimal plan dips into, in the middle of the plan only:
/// the optimised plan keeps every link out of it (the continuous check with the chain's links),
/// its closest approach an actuated link's, within 1 % of the radius of touching.
#[test]
fn a_zone_entered_by_an_actuated_link_is_met_touching() {
    let (robot, mut maps, plan) = setup();
    let mut rng = ChaCha8Rng::seed_from_u64(34);
    let (arm, samples, center, closest) = loop {
        let arm = random_arm("RRR", Redundancy::MinSpeed, &mut rng, &mut maps, &plan);
        let samples = serial_joints(&arm, &plan, &mut maps, 600).unwrap();
        if let Some((closest, center)) = zone_centre(&arm, &samples) {
            break (arm, samples, center, closest);
        }
    };
    // the link dips 10 % of its distance in
    let r = 1.1 * closest;
    let zones = [Zone::Circle { center, radius: r }];
    let minimal_zones = KeepOut::serial(&robot, &arm.base, &samples, &zones).unwrap();
    assert!(minimal_zones.check(&plan, &mut maps).is_err());
    let bounds = JointBounds::default();
    let serial = SerialOpt {
        arm: &arm,
        bounds: &bounds,
        zones: &zones,
        dt: 0.01,
    };
    let o = optimise(&robot, &mut maps, &plan, serial).unwrap();
    let after = serial_joints(&arm, &o.plan, &mut maps, 600).unwrap();
    let approach = KeepOut::serial(&robot, &arm.base, &after, &zones)
        .unwrap()
        .check(&o.plan, &mut maps)
        .unwrap();
    let closest = approach
        .iter()
        .min_by(|a, b| a.clearance.total_cmp(&b.clearance))
        .unwrap();
    assert!(matches!(closest.link, Link::Actuated(_)), "{closest:?}");
    assert!(closest.clearance >= 0.0 && closest.clearance < 0.01 * r, "{closest:?}");
}

/// A zone centre for [`a_zone_entered_by_an_actuated_link_is_met_touching`], on a 5 cm grid
/// about the base point's mid-plan place: the one the actuated links pass closest to (2 to 15 cm)
/// between 1.5 and 4.5 s, where the free directions move the base point most, while staying
/// at least 1.3 times as far from it before and after; with that closest approach.
fn zone_centre(arm: &SerialArm, samples: &[crate::model::serial_path::JointSample]) -> Option<(f64, [f64; 2])> {
    let points: Vec<Vec<[f64; 2]>> = samples.iter().map(|s| arm.base.points(&s.q).unwrap()).collect();
    let mid = points[points.len() / 2][arm.base.m()];
    let mut best: Option<(f64, [f64; 2])> = None;
    for i in -30..=30 {
        for j in -30..=30 {
            let center = [mid[0] + 0.05 * f64::from(i), mid[1] + 0.05 * f64::from(j)];
            let [inside, outside] = [true, false].map(|middle| {
                points
                    .iter()
                    .zip(samples)
                    .filter(|(_, s)| (1.5..4.5).contains(&s.t) == middle)
                    .flat_map(|(p, _)| p.windows(2).map(move |w| to_segment(center, w[0], w[1])))
                    .fold(f64::INFINITY, f64::min)
            });
            if (0.02..=0.15).contains(&inside) && outside > 1.3 * inside && best.map_or(true, |b| inside > b.0) {
                best = Some((inside, center));
            }
        }
    }
    best
}
