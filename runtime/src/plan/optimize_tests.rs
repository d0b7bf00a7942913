//! Tests of the plan optimiser: the family keeps every boundary condition and via point, the
//! exact gradients equal central differences, Eq. (3)'s force is the one the limits use, the
//! optimised plans cost less than the minimal ones and meet every limit continuously, the solve
//! has converged, and the time-optimal search beats the minimal plan's T*.

use crate::maps::generic::Generic;
use crate::model::base::{Base, BaseKind, Elbow};
use crate::model::force::CartesianForce;
use crate::model::plant::ChainPlant;
use crate::model::robot::{PassiveLink, Robot};
use crate::model::state::Layout;
use crate::plan::family::{Family, Measure};
use crate::plan::limits::{shortest_duration, LimitCheck, Limits};
use crate::plan::optimize::{constraints_and_jacobian, CostWeights, OptimizeSpec, Optimized, Optimizer};
use crate::plan::planner::{Plan, Via};
use crate::FlatOutput;
use approx::assert_relative_eq;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fixtures::{rest_state as rest, rr, UP};

/// The optimiser's plan of `spec` over `minimal`'s duration, without a progress line.
fn optimize(
    robot: &Robot,
    base: &Base,
    maps: &mut Generic,
    minimal: &Plan,
    limits: &Limits,
    spec: &OptimizeSpec,
) -> crate::Result<Optimized> {
    Optimizer::new(robot, base, limits, spec, &mut |_| {}).optimize(maps, minimal)
}

/// A planning case: robot, start, goal, duration.
struct Case {
    name: &'static str,
    robot: Robot,
    start: Vec<f64>,
    goal: Vec<f64>,
    duration: f64,
}

/// The paper's gravity and no-gravity planning scenarios, and three rods with gravity.
fn cases() -> Vec<Case> {
    let q8 = std::f64::consts::FRAC_PI_8;
    vec![
        Case {
            name: "paper-planning-gravity",
            robot: Robot::paper(9.81),
            start: rest(2, [1.0, 1.0], &[UP, UP], 9.81),
            goal: rest(2, [2.0, 1.0], &[UP, UP], 9.81),
            duration: 10.0,
        },
        Case {
            name: "paper-planning-no-gravity",
            robot: Robot::paper(0.0),
            start: rest(2, [1.0, 1.0], &[0.0, q8], 0.1),
            goal: rest(2, [1.0, 2.0], &[0.0, 2.0 * q8], 0.1),
            duration: 10.0,
        },
        Case {
            name: "three-rods-gravity",
            robot: Robot::new(vec![PassiveLink::rod(1.0, 1.0); 3], 9.81).unwrap(),
            start: rest(3, [1.0, 1.0], &[UP; 3], 9.81),
            goal: rest(3, [2.0, 1.0], &[UP; 3], 9.81),
            duration: 10.0,
        },
    ]
}

fn accel(extra: usize) -> OptimizeSpec {
    OptimizeSpec::new(CostWeights::named("accel").unwrap(), extra)
}

fn jet(plan: &Plan, t: f64) -> (Vec<f64>, Vec<f64>) {
    let k = 2 * plan.n() + 3;
    let (mut x, mut y) = (vec![0.0; k], vec![0.0; k]);
    plan.jet_at(t, &mut x, &mut y);
    (x, y)
}

/// Random coefficients keep the boundary jets (orders 0..=2n+1) and the via points to 1e-10.
#[test]
fn every_member_meets_the_boundary_conditions_and_vias() {
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    for case in cases() {
        let n = case.robot.n();
        let mut maps = Generic::new(&case.robot).unwrap();
        let vias = [Via {
            t: 0.37 * case.duration,
            cp: [1.4, 1.9],
            velocity: Some([0.1, -0.05]),
        }];
        for vias in [&[][..], &vias[..]] {
            let minimal = Plan::with_vias(&mut maps, &case.start, &case.goal, case.duration, vias).unwrap();
            for extra in [1, 4, 8] {
                let family = Family::new(&minimal, extra).unwrap();
                let c: Vec<f64> = (0..family.dim()).map(|_| rng.gen_range(-2.0..2.0)).collect();
                let plan = family.plan(&c).unwrap();
                assert_eq!(plan.degree(), minimal.degree() + extra);
                for t in [0.0, case.duration] {
                    let (a, b) = (jet(&minimal, t), jet(&plan, t));
                    for k in 0..2 * n + 2 {
                        let scale = a.0[k].abs().max(a.1[k].abs()).max(1.0);
                        assert!(
                            (a.0[k] - b.0[k]).abs() <= 1e-10 * scale && (a.1[k] - b.1[k]).abs() <= 1e-10 * scale,
                            "{}: order {k} at t = {t}: {:?} vs {:?}",
                            case.name,
                            (a.0[k], a.1[k]),
                            (b.0[k], b.1[k])
                        );
                    }
                }
                for v in vias {
                    let (x, y) = jet(&plan, v.t);
                    assert!((x[0] - v.cp[0]).abs() < 1e-10 && (y[0] - v.cp[1]).abs() < 1e-10);
                    let vel = v.velocity.unwrap();
                    assert!((x[1] - vel[0]).abs() < 1e-10 && (y[1] - vel[1]).abs() < 1e-10);
                }
                // and the member really differs from the minimal plan in between
                let (a, b) = (jet(&minimal, 0.5 * case.duration), jet(&plan, 0.5 * case.duration));
                assert!((a.0[0] - b.0[0]).abs() + (a.1[0] - b.1[0]).abs() > 1e-6);
            }
        }
    }
}

/// The measured quantities are the flat map's and Eq. (3)'s: base velocity and acceleration,
/// Σ θ̇², |F| from the independent evaluator, and ζ_i^(0), on a random member.
#[test]
fn measured_quantities_match_the_flat_map_and_eq3() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for case in cases() {
        let n = case.robot.n();
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = Plan::new(&mut maps, &case.start, &case.goal, case.duration).unwrap();
        let family = Family::new(&minimal, 4).unwrap();
        let c: Vec<f64> = (0..family.dim()).map(|_| rng.gen_range(-0.05..0.05)).collect();
        let plan = family.plan(&c).unwrap();
        let mut measure = Measure::new(&case.robot, minimal.sigma());
        let mut force = CartesianForce::new(ChainPlant::from_robot(&case.robot), None).unwrap();
        let mut out = FlatOutput::new(n);
        let mut zeta = vec![0.0; n];
        let th = Layout::new(n).theta();
        for i in 1..20 {
            let t = case.duration * i as f64 / 20.0;
            let q = measure.real(&family.jets_at(t), &c, &mut zeta).unwrap();
            plan.reference_at(&mut maps, t, &mut out).unwrap();
            let f = force.force(&out.q[th.clone()], &out.qd[th.clone()], out.a).unwrap();
            let swing: f64 = out.qd[th.clone()].iter().map(|w| w * w).sum();
            for (a, b) in [
                (q.base_pos[0], out.q[0]),
                (q.base_pos[1], out.q[1]),
                (q.base_acc[0], out.base_acc[0]),
                (q.base_acc[1], out.base_acc[1]),
                (q.base_vel[0], out.qd[0]),
                (q.base_vel[1], out.qd[1]),
                (q.force[0], f[0]),
                (q.force[1], f[1]),
                (q.swing, swing),
            ] {
                assert_relative_eq!(a, b, epsilon = 1e-9, max_relative = 1e-9);
            }
            for i in 0..n {
                assert_relative_eq!(zeta[i], out.lrap[i], epsilon = 1e-9, max_relative = 1e-9);
            }
        }
    }
}

/// The dual-number gradient of the cost equals central differences to 1e-6 relative.
#[test]
fn exact_gradient_equals_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in cases() {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = Plan::new(&mut maps, &case.start, &case.goal, case.duration).unwrap();
        for cost in ["accel", "force", "swing"] {
            let family = Family::new(&minimal, 3).unwrap();
            let c: Vec<f64> = (0..family.dim()).map(|_| rng.gen_range(-0.05..0.05)).collect();
            let weights = CostWeights::named(cost).unwrap();
            let (j, grad) = crate::plan::optimize::cost_and_gradient(&case.robot, &family, weights, &c).unwrap();
            for d in 0..family.dim() {
                let h = 1e-5;
                let (mut up, mut dn) = (c.clone(), c.clone());
                up[d] += h;
                dn[d] -= h;
                let fu = crate::plan::optimize::cost_and_gradient(&case.robot, &family, weights, &up)
                    .unwrap()
                    .0;
                let fd = crate::plan::optimize::cost_and_gradient(&case.robot, &family, weights, &dn)
                    .unwrap()
                    .0;
                let fdiff = (fu - fd) / (2.0 * h);
                let scale = grad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
                if d == 0 {
                    // the other forward-mode route gives the same gradient
                    let (j2, g2) =
                        crate::plan::optimize::cost_and_gradient_by_jet(&case.robot, &family, weights, &c).unwrap();
                    assert_relative_eq!(j, j2, max_relative = 1e-12);
                    for (a, b) in grad.iter().zip(&g2) {
                        assert!((a - b).abs() <= 1e-10 * scale, "{}: {a} vs {b}", case.name);
                    }
                }
                assert!(
                    (grad[d] - fdiff).abs() <= 1e-6 * scale,
                    "{} {cost}: d{d}: exact {} vs central {fdiff} (J = {j})",
                    case.name,
                    grad[d]
                );
            }
        }
    }
}

/// On the three scenarios the optimised plan costs less than the minimal one, meets the
/// boundary conditions, passes the continuous check, and a tighter tolerance moves its cost by
/// less than 0.1 %.
#[test]
fn optimised_plans_cost_less_meet_every_limit_and_have_converged() {
    for case in cases() {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = Plan::new(&mut maps, &case.start, &case.goal, case.duration).unwrap();
        let limits = Limits {
            accel: Some(30.0),
            ..Limits::default()
        };
        let base = rr();
        let o = optimize(&case.robot, &base, &mut maps, &minimal, &limits, &accel(4)).unwrap();
        assert!(o.stats.ratio < 0.95, "{}: ratio {}", case.name, o.stats.ratio);
        assert!(o.stats.warning.is_none(), "{}: {:?}", case.name, o.stats.warning);
        // the continuous check, again, independently of the optimiser's own
        o.plan.check_feasible(&mut maps).unwrap();
        LimitCheck::new(&case.robot, &base, &limits)
            .unwrap()
            .check(&o.plan, &mut maps)
            .unwrap();
        let mut tight = accel(4);
        tight.ftol = 1e-13;
        let t = optimize(&case.robot, &base, &mut maps, &minimal, &limits, &tight).unwrap();
        assert!(
            (t.stats.cost - o.stats.cost).abs() < 1e-3 * o.stats.cost,
            "{}: {} vs {}",
            case.name,
            t.stats.cost,
            o.stats.cost
        );
    }
}

/// A limit-bound shortest-duration scenario: the optimiser's T* is below the minimal plan's,
/// and at 0.98 T* it finds no plan.
#[test]
fn time_optimal_beats_the_minimal_shortest_duration() {
    let case = &cases()[0];
    let mut maps = Generic::new(&case.robot).unwrap();
    let base = rr();
    let limits = Limits {
        accel: Some(12.0),
        base_speed: Some(1.0),
        force: Some(40.0),
        zeta_margin: Some(5.0),
        ..Limits::default()
    };
    let mut check = LimitCheck::new(&case.robot, &base, &limits).unwrap();
    let minimal = shortest_duration(&mut maps, &mut check, &case.start, &case.goal, &[], 30.0).unwrap();
    let spec = accel(4);
    let (optimized, s) = Optimizer::new(&case.robot, &base, &limits, &spec, &mut |_| {})
        .shortest(&mut maps, &case.start, &case.goal, &[], minimal.duration)
        .unwrap();
    assert!(
        s.duration < 0.98 * minimal.duration,
        "{} vs {}",
        s.duration,
        minimal.duration
    );
    check.check(&optimized.plan, &mut maps).unwrap();
    let below = Plan::new(&mut maps, &case.start, &case.goal, 0.98 * s.duration).unwrap();
    assert!(optimize(&case.robot, &base, &mut maps, &below, &limits, &spec).is_err());
}

/// The cost quadrature's stated error bounds its actual one: against a rule with 4× the
/// subintervals of the chosen one, within 1e-8 relative for every cost on the three scenarios
/// (a random member of the family, whose sharp LRAP dips need more than the default rule in the
/// no-gravity scenario).
#[test]
fn chosen_quadrature_meets_its_stated_error() {
    use crate::plan::optimize::{choose_quadrature, cost_and_gradient_with, QUAD_TOL};
    use crate::plan::quadrature::Quadrature;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in cases() {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = Plan::new(&mut maps, &case.start, &case.goal, case.duration).unwrap();
        let family = Family::new(&minimal, 4).unwrap();
        let c: Vec<f64> = (0..family.dim()).map(|_| rng.gen_range(-0.05..0.05)).collect();
        for cost in ["accel", "force", "swing"] {
            let w = CostWeights::named(cost).unwrap();
            let (q, err) = choose_quadrature(&case.robot, &family, w, &c).unwrap();
            assert!(err <= QUAD_TOL, "{} {cost}: {err}", case.name);
            let s = q.nodes.len() / crate::plan::quadrature::POINTS;
            let fine = Quadrature::new(case.duration, 4 * s, crate::plan::quadrature::POINTS);
            let a = cost_and_gradient_with(&case.robot, &family, w, &c, &q).unwrap().0;
            let b = cost_and_gradient_with(&case.robot, &family, w, &c, &fine).unwrap().0;
            assert_relative_eq!(a, b, max_relative = 10.0 * QUAD_TOL);
        }
    }
}

/// The bases the joint-limit tests use: the paper's RR arm, a PR slide (prismatic q1, rotational
/// q2), an RP arm (rotational q1, prismatic q2) and the PP gantry; each reaches the paper's moves.
fn bases() -> Vec<Base> {
    vec![
        rr(),
        Base::new(BaseKind::PR {
            a: 4.0,
            elbow: Elbow::Right,
        })
        .unwrap(),
        Base::new(BaseKind::RP).unwrap(),
        Base::new(BaseKind::PP).unwrap(),
    ]
}

/// Every limit at once, loose enough that the random members below are regular.
fn all_limits() -> Limits {
    Limits {
        accel: Some(30.0),
        base_speed: Some(2.0),
        joint_speed: Some([1.5, 2.5]),
        joint_accel: Some([4.0, 6.0]),
        force: Some(80.0),
        torque: None,
        zeta_margin: Some(0.05),
        joint_range: None,
    }
}

/// The exact Jacobian of every sampled constraint (joint limits through each base kind's inverse
/// kinematics included) equals central differences to 1e-6 of its row's largest entry.
#[test]
fn constraint_gradients_equal_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let limits = all_limits();
    for case in cases() {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = Plan::new(&mut maps, &case.start, &case.goal, case.duration).unwrap();
        let family = Family::new(&minimal, 3).unwrap();
        for base in bases() {
            let c: Vec<f64> = (0..family.dim()).map(|_| rng.gen_range(-0.05..0.05)).collect();
            let (g, jac) = constraints_and_jacobian(&case.robot, &base, &family, &limits, &c)
                .unwrap_or_else(|e| panic!("{} {}: {e}", case.name, base.kind_name()));
            assert_eq!(g.len(), jac.len());
            // central differences at h and h/2, Richardson-extrapolated (error O(h⁴)): the joint
            // accelerations of the no-gravity run vary fast enough that O(h²) alone is ~1e-6
            let h = 1e-4;
            let g_at = |c: &[f64]| {
                constraints_and_jacobian(&case.robot, &base, &family, &limits, c)
                    .unwrap()
                    .0
            };
            for d in 0..family.dim() {
                let central = |h: f64| -> Vec<f64> {
                    let (mut up, mut dn) = (c.clone(), c.clone());
                    up[d] += h;
                    dn[d] -= h;
                    let (gu, gd) = (g_at(&up), g_at(&dn));
                    gu.iter().zip(&gd).map(|(u, d)| (u - d) / (2.0 * h)).collect()
                };
                let (d1, d2) = (central(h), central(0.5 * h));
                for (k, row) in jac.iter().enumerate() {
                    // each g is its squared quantity over its squared bound; rows at the rest
                    // ends barely move, so they are held to 1e-6 of 1e-3 max(1, |g|) (rounding in
                    // the differences is ~1e-11 |g|)
                    let scale = row.iter().fold(1e-3 * g[k].abs().max(1.0), |m, v| m.max(v.abs()));
                    let fd = (4.0 * d2[k] - d1[k]) / 3.0;
                    assert!(
                        (row[d] - fd).abs() <= 1e-6 * scale,
                        "{} {}: constraint {k}, d{d}: exact {} vs central {fd} (g = {})",
                        case.name,
                        base.kind_name(),
                        row[d],
                        g[k]
                    );
                }
            }
        }
    }
}

/// joint_speed and joint_accel are constraints of the optimisation: bound at 80 % of what the
/// unconstrained optimum uses on a rotational (RR) and a prismatic-and-rotational (PR) base,
/// the returned plan passes the continuous check, the joint limit is active, and the cost rises
/// above the unconstrained optimum's (still below the minimal plan's).
#[test]
fn binding_joint_limits_are_active_and_hold_continuously() {
    let case = &cases()[0];
    let mut maps = Generic::new(&case.robot).unwrap();
    let minimal = Plan::new(&mut maps, &case.start, &case.goal, case.duration).unwrap();
    for base in &bases()[..2] {
        let free = optimize(&case.robot, base, &mut maps, &minimal, &Limits::default(), &accel(4)).unwrap();
        // what the free optimum asks of each joint (bounds of 1 make usage the value itself)
        let probe = Limits {
            joint_speed: Some([1.0, 1.0]),
            joint_accel: Some([1.0, 1.0]),
            ..Limits::default()
        };
        let mut u = [0.0f64; 4];
        let mut probe_check = LimitCheck::new(&case.robot, base, &probe).unwrap();
        for i in 0..=2000 {
            let t = case.duration * i as f64 / 2000.0;
            let (_, vals) = probe_check.usage_at_time(&free.plan, &mut maps, t).unwrap();
            for (m, v) in u.iter_mut().zip(&vals) {
                *m = m.max(*v);
            }
        }
        for (name, limits) in [
            (
                "joint_speed",
                Limits {
                    joint_speed: Some([0.8 * u[0], 0.8 * u[1]]),
                    ..Limits::default()
                },
            ),
            (
                "joint_accel",
                Limits {
                    joint_accel: Some([0.8 * u[2], 0.8 * u[3]]),
                    ..Limits::default()
                },
            ),
        ] {
            // the budget covers every refinement round together: six rounds here need more
            // than the default 1000 evaluations
            let spec = OptimizeSpec {
                max_evals: 10_000,
                ..accel(4)
            };
            let o = optimize(&case.robot, base, &mut maps, &minimal, &limits, &spec)
                .unwrap_or_else(|e| panic!("{} {name}: {e}", base.kind_name()));
            o.plan.check_feasible(&mut maps).unwrap();
            let usage = LimitCheck::new(&case.robot, base, &limits)
                .unwrap()
                .check(&o.plan, &mut maps)
                .unwrap();
            assert!(usage.iter().all(|u| u.usage <= 1.0), "{usage:?}");
            assert!(
                o.stats.active.iter().any(|a| a.channel.limit() == name),
                "{} {name}: not active: {:?}",
                base.kind_name(),
                o.stats.usage
            );
            assert!(
                o.stats.ratio > free.stats.ratio && o.stats.ratio < 1.0,
                "{} {name}: ratio {} (free {})",
                base.kind_name(),
                o.stats.ratio,
                free.stats.ratio
            );
        }
    }
}

/// The time-optimal program's scaled jets: a rest-to-rest member with free coefficients c over
/// T = s T0, evaluated from the jets at T0, gives the quantities of the same member built over T
/// (its own minimal plan and family), and the derivative along s equals central differences.
/// The cases with gravity start and end at rest with ζ_n^(0) = g0 (CP_n at rest); the no-gravity
/// case keeps ζ_n^(0) = 0.1 at its ends, a CP_n acceleration, so its plans change shape with T
/// and the program leaves it to the bisection.
#[test]
fn scaled_jets_are_the_members_own_and_their_duration_gradient_is_exact() {
    let mut rng = ChaCha8Rng::seed_from_u64(36);
    for case in cases().into_iter().filter(|c| c.robot.g0() != 0.0) {
        let n = case.robot.n();
        let mut maps = Generic::new(&case.robot).unwrap();
        let t0 = 4.0;
        let minimal0 = Plan::new(&mut maps, &case.start, &case.goal, t0).unwrap();
        let family0 = Family::new(&minimal0, 3).unwrap();
        let c: Vec<f64> = (0..family0.dim()).map(|_| rng.gen_range(-0.05..0.05)).collect();
        let mut measure = Measure::new(&case.robot, minimal0.sigma());
        let mut zeta = vec![num_dual::Dual64::from(0.0); n];
        let mut zr = vec![0.0; n];
        for s in [0.7, 1.3] {
            let minimal = Plan::new(&mut maps, &case.start, &case.goal, s * t0).unwrap();
            let family = Family::new(&minimal, 3).unwrap();
            for lambda in [0.05, 0.31, 0.5, 0.77] {
                let node0 = family0.jets_at(lambda * t0);
                let q = measure.along_scaled(&node0, &c, s, family0.dim(), &mut zeta).unwrap();
                let own = measure.real(&family.jets_at(lambda * s * t0), &c, &mut zr).unwrap();
                for (a, b) in q
                    .base_acc
                    .iter()
                    .zip(&own.base_acc)
                    .chain(q.force.iter().zip(&own.force))
                {
                    assert_relative_eq!(a.re, *b, max_relative = 1e-9, epsilon = 1e-9);
                }
                for (a, b) in zeta.iter().zip(&zr) {
                    assert_relative_eq!(a.re, *b, max_relative = 1e-9, epsilon = 1e-9);
                }
                // d/ds by central differences of the scaled evaluation
                let h = 1e-6;
                let at = |m: &mut Measure, s: f64| {
                    let mut z = vec![num_dual::Dual64::from(0.0); n];
                    let q = m.along_scaled(&node0, &c, s, 0, &mut z).unwrap();
                    [q.base_acc[0].re, q.base_acc[1].re, q.force[0].re, z[0].re]
                };
                let (up, dn) = (at(&mut measure, s + h), at(&mut measure, s - h));
                let dual = [q.base_acc[0].eps, q.base_acc[1].eps, q.force[0].eps, zeta[0].eps];
                for k in 0..4 {
                    let fd = (up[k] - dn[k]) / (2.0 * h);
                    assert_relative_eq!(dual[k], fd, max_relative = 1e-5, epsilon = 1e-6);
                }
            }
        }
        eprintln!("{}: scaled jets checked", case.name);
    }
}
