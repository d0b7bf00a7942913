//! Tests of the joint torques in the plan optimiser: the family's measure carries the whole
//! robot's torques (the ones the CSV and the continuous check read), the torque constraints'
//! Jacobian and the torque cost's gradient equal central differences, and a torque-cost plan
//! under torque bounds passes the continuous check.

use crate::maps::generic::Generic;
use crate::model::arm::{ArmDynamics, ArmInertia, ArmLink};
use crate::model::base::{Base, BaseKind, Elbow};
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::model::state::Layout;
use crate::plan::family::{Family, Measure};
use crate::plan::planner::Plan;
use crate::FlatOutput;
use approx::assert_relative_eq;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const UP: f64 = std::f64::consts::FRAC_PI_2;

/// Extended rest state: base (x0, y0), link angles, ζ_n^(0) = g0.
fn rest(n: usize, base: [f64; 2], theta: &[f64]) -> Vec<f64> {
    let mut s = vec![0.0; 4 * n + 4];
    (s[0], s[1]) = (base[0], base[1]);
    s[2..2 + n].copy_from_slice(theta);
    s[Layout::new(n).zeta_at(0)] = 9.81;
    s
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
