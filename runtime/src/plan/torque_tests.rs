//! Tests of the joint torques in the plan optimiser: the family's measure carries the whole
//! robot's torques (the ones the CSV and the continuous check read), the torque constraints'
//! Jacobian and the torque cost's gradient equal central differences, and a torque-cost plan
//! under torque bounds passes the continuous check.

use crate::maps::generic::Generic;
use crate::model::arm::{ArmDynamics, ArmInertia, ArmLink};
use crate::model::base::{Base, BaseKind, Elbow};
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::plan::family::{Family, Measure};
use crate::plan::limits::{shortest_duration, LimitCheck, Limits, TorqueLimit};
use crate::plan::optimize::{
    constraints_and_jacobian, cost_and_gradient_with_torques, CostWeights, OptimizeSpec, Optimizer,
};
use crate::plan::planner::Plan;
use crate::plan::quadrature::Quadrature;
use crate::{FlatOutput, PlanError, XynrError};
use approx::assert_relative_eq;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fixtures::{rest_state, UP};

/// Extended rest state: base (x0, y0), link angles, ζ_n^(0) = g0.
fn rest(n: usize, base: [f64; 2], theta: &[f64]) -> Vec<f64> {
    rest_state(n, base, theta, 9.81)
}

/// A base with its arm's inertia (`None`: massless) and a move from `start` to `goal`.
struct ArmCase {
    base: Base,
    arm: Option<ArmInertia>,
    start: Vec<f64>,
    goal: Vec<f64>,
}

/// The paper's robot with gravity on an arm of each kind, with and without the arm's masses.
fn arms() -> Vec<ArmCase> {
    let r = |mass, com, inertia| ArmLink::Revolute { mass, com, inertia };
    let p = |mass| ArmLink::Prismatic { mass };
    let kinds = [
        (
            BaseKind::RR {
                a1: 3.5,
                a2: 2.5,
                elbow: Elbow::Right,
            },
            [r(20.0, 1.75, 20.4), r(10.0, 1.25, 5.2)],
            [1.0, 1.0],
        ),
        (BaseKind::RP, [r(8.0, 0.5, 1.0), p(3.0)], [1.0, 1.0]),
        (
            BaseKind::PR {
                a: 2.0,
                elbow: Elbow::Right,
            },
            [p(12.0), r(4.0, 1.0, 1.3)],
            [1.0, 1.0],
        ),
        (BaseKind::PP, [p(12.0), p(6.0)], [1.0, 1.0]),
    ];
    let mut out = Vec::new();
    for (kind, links, at) in kinds {
        let base = Base::new(kind).unwrap();
        let arm = ArmInertia::new(kind, links).unwrap();
        let start = rest(2, at, &[UP, UP]);
        let goal = rest(2, [at[0] + 1.0, at[1] + 0.2], &[UP, UP]);
        for arm in [Some(arm), None] {
            out.push(ArmCase {
                base,
                arm,
                start: start.clone(),
                goal: goal.clone(),
            });
        }
    }
    out
}

/// The measure's torques at members of the family are the whole robot's torques along the
/// member's plan, computed as the CSV's tau1_ref, tau2_ref are (f64, through the flat map).
#[test]
fn the_measures_torques_are_the_whole_robots() {
    let robot = Robot::paper(9.81);
    let mut rng = ChaCha8Rng::seed_from_u64(30);
    for ArmCase { base, arm, start, goal } in arms() {
        let mut maps = Generic::new(&robot).unwrap();
        let minimal = Plan::new(&mut maps, &start, &goal, 6.0).unwrap();
        let family = Family::new(&minimal, 3).unwrap();
        let mut measure = Measure::new(&robot, minimal.sigma()).with_torques(base, arm);
        let mut dynamics = ArmDynamics::new(base, arm, ChainPlant::from_robot(&robot)).unwrap();
        let mut out = FlatOutput::new(robot.n());
        let mut zeta = vec![0.0; robot.n()];
        for _ in 0..5 {
            let c: Vec<f64> = (0..family.dim()).map(|_| rng.gen_range(-0.02..0.02)).collect();
            let plan = family.plan(&c).unwrap();
            for i in 1..20 {
                let t = 6.0 * i as f64 / 20.0;
                let q = measure.real(&family.jets_at(t), &c, &mut zeta).unwrap();
                plan.reference_at(&mut maps, t, &mut out).unwrap();
                let (_, tau) = dynamics.torques_at(&out.q, &out.qd, out.a, None).unwrap();
                let scale = tau[0].abs().max(tau[1].abs());
                for k in 0..2 {
                    assert_relative_eq!(q.torque[k], tau[k], epsilon = 1e-9 * scale);
                }
            }
        }
    }
}

/// The torque bounds' sampled constraints and the torque cost have exact gradients: both equal
/// central differences, on every kind of arm with and without masses. The cost is the
/// quadrature of |τ|² of the member's own torques (the CSV's route).
#[test]
fn torque_constraints_and_cost_have_exact_gradients() {
    let robot = Robot::paper(9.81);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let weights = CostWeights::named("torque").unwrap();
    for ArmCase { base, arm, start, goal } in arms() {
        let mut maps = Generic::new(&robot).unwrap();
        let minimal = Plan::new(&mut maps, &start, &goal, 6.0).unwrap();
        let family = Family::new(&minimal, 3).unwrap();
        let limits = Limits {
            torque: Some(TorqueLimit {
                max: [100.0, 50.0],
                arm,
            }),
            ..Limits::default()
        };
        let c: Vec<f64> = (0..family.dim()).map(|_| rng.gen_range(-0.02..0.02)).collect();
        let cons = |c: &[f64]| constraints_and_jacobian(&robot, &base, &family, &limits, c).unwrap();
        let cost = |c: &[f64]| cost_and_gradient_with_torques(&robot, (base, arm), &family, weights, c).unwrap();
        let ((g, jac), (j, grad)) = (cons(&c), cost(&c));
        // J = Σ w |τ|² at the rule's nodes, the torques through the flat map
        let quad = Quadrature::default_for(6.0);
        let plan = family.plan(&c).unwrap();
        let mut dynamics = ArmDynamics::new(base, arm, ChainPlant::from_robot(&robot)).unwrap();
        let mut out = FlatOutput::new(robot.n());
        let mut want = 0.0;
        for (&t, &w) in quad.nodes.iter().zip(&quad.weights) {
            plan.reference_at(&mut maps, t, &mut out).unwrap();
            let (_, tau) = dynamics.torques_at(&out.q, &out.qd, out.a, None).unwrap();
            want += w * (tau[0] * tau[0] + tau[1] * tau[1]);
        }
        assert_relative_eq!(j, want, max_relative = 1e-9);
        let h = 1e-6;
        let grad_scale = grad.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let jac_scale = jac.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for d in 0..family.dim() {
            let (mut up, mut down) = (c.clone(), c.clone());
            up[d] += h;
            down[d] -= h;
            let fd = (cost(&up).0 - cost(&down).0) / (2.0 * h);
            assert!(
                (grad[d] - fd).abs() <= 1e-6 * grad_scale,
                "{} {:?}: dJ/dc{d} = {} against {fd}",
                base.kind_name(),
                arm.is_some(),
                grad[d]
            );
            let (gu, gd) = (cons(&up).0, cons(&down).0);
            for k in 0..g.len() {
                let fd = (gu[k] - gd[k]) / (2.0 * h);
                assert!(
                    (jac[k][d] - fd).abs() <= 1e-6 * jac_scale,
                    "{} {:?}: constraint {k}, dc{d}: {} against {fd}",
                    base.kind_name(),
                    arm.is_some(),
                    jac[k][d]
                );
            }
        }
    }
}

/// The RR arm of scenarios/arm-torque-shortest.toml (20 kg and 10 kg uniform links) moving 1 m
/// sideways, and its torque bounds.
fn rr_arm() -> (Robot, Base, Vec<f64>, Vec<f64>, Limits) {
    let kind = BaseKind::RR {
        a1: 3.5,
        a2: 2.5,
        elbow: Elbow::Right,
    };
    let arm = ArmInertia::new(
        kind,
        [
            ArmLink::Revolute {
                mass: 20.0,
                com: 1.75,
                inertia: 20.0 * 3.5 * 3.5 / 12.0,
            },
            ArmLink::Revolute {
                mass: 10.0,
                com: 1.25,
                inertia: 10.0 * 2.5 * 2.5 / 12.0,
            },
        ],
    )
    .unwrap();
    let limits = Limits {
        torque: Some(TorqueLimit {
            max: [1000.0, 300.0],
            arm: Some(arm),
        }),
        ..Limits::default()
    };
    let (start, goal) = (rest(2, [1.0, 1.0], &[UP, UP]), rest(2, [2.0, 1.0], &[UP, UP]));
    (Robot::paper(9.81), Base::new(kind).unwrap(), start, goal, limits)
}

/// The largest |τ1|, |τ2| along `plan` on a scan of its own (20 001 points).
fn peak_torques(robot: &Robot, base: Base, limits: &Limits, plan: &Plan, maps: &mut Generic) -> [f64; 2] {
    let arm = limits.torque.unwrap().arm;
    let mut dynamics = ArmDynamics::new(base, arm, ChainPlant::from_robot(robot)).unwrap();
    let mut out = FlatOutput::new(robot.n());
    let mut peak = [0.0f64; 2];
    for i in 0..=20_000 {
        plan.reference_at(maps, plan.duration() * i as f64 / 20_000.0, &mut out)
            .unwrap();
        let (_, tau) = dynamics.torques_at(&out.q, &out.qd, out.a, None).unwrap();
        for k in 0..2 {
            peak[k] = peak[k].max(tau[k].abs());
        }
    }
    peak
}

/// The torque-cost plan under the torque bounds costs less than the minimal plan, passes the
/// continuous check and stays within the bounds on a scan of its own; at a duration where the
/// minimal plan breaks joint 1's bound, the optimiser finds a plan that meets it.
#[test]
fn a_torque_cost_plan_under_torque_bounds_passes_the_continuous_check() {
    let (robot, base, start, goal, limits) = rr_arm();
    let mut maps = Generic::new(&robot).unwrap();
    let spec = OptimizeSpec::new(CostWeights::named("torque").unwrap(), 4);
    let mut check = LimitCheck::new(&robot, &base, &limits).unwrap();
    for duration in [3.0, 2.5] {
        let minimal = Plan::new(&mut maps, &start, &goal, duration).unwrap();
        let minimal_ok = check.check(&minimal, &mut maps).is_ok();
        let o = Optimizer::new(&robot, &base, &limits, &spec, &mut |_| {})
            .optimize(&mut maps, &minimal)
            .unwrap_or_else(|e| panic!("T = {duration} s: {e}"));
        check.check(&o.plan, &mut maps).unwrap();
        o.plan.check_feasible(&mut maps).unwrap();
        let peak = peak_torques(&robot, base, &limits, &o.plan, &mut maps);
        eprintln!(
            "T = {duration} s: minimal plan meets the bounds: {minimal_ok}; torque cost ratio {:.4}, peak |tau| {peak:?}",
            o.stats.ratio
        );
        assert!(peak[0] <= 1000.0 && peak[1] <= 300.0, "{peak:?}");
        assert_eq!(minimal_ok, duration == 3.0);
        if minimal_ok {
            assert!(o.stats.ratio < 1.0, "{}", o.stats.ratio);
        }
    }
}

/// The optimiser's shortest duration under the torque bounds is below the minimal plan's; its
/// plan meets the bounds on a scan of its own, and the optimiser finds none at 0.98 T*.
#[test]
fn the_optimisers_torque_limited_shortest_duration() {
    let (robot, base, start, goal, limits) = rr_arm();
    let mut maps = Generic::new(&robot).unwrap();
    let mut check = LimitCheck::new(&robot, &base, &limits).unwrap();
    let minimal = shortest_duration(&mut maps, &mut check, &start, &goal, &[], 20.0).unwrap();
    let spec = OptimizeSpec::new(CostWeights::named("accel").unwrap(), 4);
    let mut quiet = |_: &_| {};
    let mut optimizer = Optimizer::new(&robot, &base, &limits, &spec, &mut quiet);
    let (o, s) = optimizer
        .shortest(&mut maps, &start, &goal, &[], minimal.duration)
        .unwrap();
    eprintln!(
        "T* = {} s (minimal plans: {} s), {} durations tried",
        s.duration, minimal.duration, s.tried
    );
    assert!(s.duration < minimal.duration);
    check.check(&o.plan, &mut maps).unwrap();
    let peak = peak_torques(&robot, base, &limits, &o.plan, &mut maps);
    assert!(peak[0] <= 1000.0 && peak[1] <= 300.0, "{peak:?}");
    let faster = Plan::new(&mut maps, &start, &goal, 0.98 * s.duration).unwrap();
    let err = optimizer.optimize(&mut maps, &faster).unwrap_err();
    eprintln!("0.98 T*: {err}");
    assert!(
        matches!(&err, XynrError::Plan(PlanError::Infeasible { field, .. }) if field.starts_with("plan.limits.torque")),
        "{err:?}"
    );
}
