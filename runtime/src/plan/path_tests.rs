//! Tests of planning along a path: the boundary states come back from the composed path and
//! timing law (through the flat map, and the plant's Eq. (10) agrees with the accelerations it
//! gives), a line plan stays on its line, the composition equals P(s(t)) evaluated directly, and
//! the states no path reaches, the lines a state leaves, the laws that run backwards and bad
//! `through` points are refused with errors that name the field.

use crate::maps::generic::Generic;
use crate::model::plant::ChainPlant;
use crate::model::robot::{PassiveLink, Robot};
use crate::model::state::Layout;
use crate::plan::path::{bell_partial, plan_along, PathPlan, PathShape, MAX_PATH_PLAN_DEGREE};
use crate::plan::planner::Plan;
use crate::FlatOutput;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const UP: f64 = std::f64::consts::FRAC_PI_2;

/// Extended state: base, link angles, base velocity, ζ_n^(0..2n−1).
fn state(n: usize, base: [f64; 2], theta: &[f64], base_vel: [f64; 2], zeta: &[f64]) -> Vec<f64> {
    let l = Layout::new(n);
    let mut s = vec![0.0; l.extended_len()];
    (s[0], s[1]) = (base[0], base[1]);
    s[2..2 + n].copy_from_slice(theta);
    (s[l.base_velocity()], s[l.base_velocity() + 1]) = (base_vel[0], base_vel[1]);
    s[l.zeta_at(0)..l.zeta_at(0) + zeta.len()].copy_from_slice(zeta);
    s
}

fn cp_of(maps: &mut Generic, s: &[f64]) -> [f64; 2] {
    let (x, y) = maps.state_to_flat(s).unwrap();
    [x[0], y[0]]
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * (a / t).round()
}

/// The extended state the plan's flat map gives at `t`, its largest difference from `want`
/// (angles modulo 2π), and the plant's disagreement with the flat map's θ̈ there.
fn recovered(robot: &Robot, maps: &mut Generic, plan: &Plan, t: f64, want: &[f64]) -> (f64, f64) {
    let n = robot.n();
    let l = Layout::new(n);
    let mut out = FlatOutput::new(n);
    plan.reference_at(maps, t, &mut out).unwrap();
    let mut got = out.q.clone();
    got.extend(&out.qd);
    got.extend(&out.zeta[..2 * n]);
    let mut worst = 0.0f64;
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let d = if l.theta().contains(&i) { wrap(g - w) } else { g - w };
        worst = worst.max(d.abs());
    }
    // the plant, from m, d and I alone, with the plan's base acceleration at the recovered state
    let mut plant = ChainPlant::from_robot(robot);
    let mut thdd = vec![0.0; n];
    plant
        .theta_ddot(&out.q[2..], &out.qd[2..], out.base_acc, &mut thdd)
        .unwrap();
    let plant_gap = thdd
        .iter()
        .zip(&out.thdd)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    (worst, plant_gap)
}

fn check_recovery(
    name: &str,
    robot: &Robot,
    start: &[f64],
    goal: &[f64],
    shape: impl Fn([f64; 2], [f64; 2]) -> PathShape,
) {
    let mut maps = Generic::new(robot).unwrap();
    let (a, b) = (cp_of(&mut maps, start), cp_of(&mut maps, goal));
    let p = plan_along(&mut maps, start, goal, 10.0, &shape(a, b)).unwrap_or_else(|e| panic!("{name}: {e}"));
    for (t, want) in [(0.0, start), (10.0, goal)] {
        let (gap, plant_gap) = recovered(robot, &mut maps, &p.plan, t, want);
        assert!(gap < 1e-10, "{name}: state at t = {t} recovered to {gap:e}");
        assert!(
            plant_gap < 1e-9,
            "{name}: plant's thdd differs by {plant_gap:e} at t = {t}"
        );
    }
}

fn mid_above(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]) + 0.3]
}

/// Rest to rest with gravity (equilibria: every CP_n derivative zero), on a curve through a
/// third point, for the paper's robot and random robots n = 1..4.
#[test]
fn rest_to_rest_with_gravity_is_recovered() {
    let through = |a: [f64; 2], b: [f64; 2]| PathShape::Through(vec![a, mid_above(a, b), b]);
    let robot = Robot::paper(9.81);
    let s = state(2, [1.0, 1.0], &[UP, UP], [0.0; 2], &[9.81, 0.0, 0.0, 0.0]);
    let g = state(2, [2.0, 1.0], &[UP, UP], [0.0; 2], &[9.81, 0.0, 0.0, 0.0]);
    check_recovery("paper gravity", &robot, &s, &g, through);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for n in 1..=4 {
        let links = (0..n)
            .map(|_| {
                let len: f64 = rng.gen_range(0.3..1.2);
                let mass: f64 = rng.gen_range(0.5..2.0);
                PassiveLink {
                    mass,
                    com: len * rng.gen_range(0.3..0.6),
                    inertia: mass * len * len * rng.gen_range(0.03..0.1),
                    spacing: None,
                }
            })
            .collect();
        let robot = Robot::new(links, 9.81).unwrap();
        let mut zeta = vec![0.0; 2 * n];
        zeta[0] = 9.81;
        let s = state(n, [1.0, 1.0], &vec![UP; n], [0.0; 2], &zeta);
        let g = state(n, [1.8, 1.2], &vec![UP; n], [0.0; 2], &zeta);
        check_recovery(&format!("random n = {n}"), &robot, &s, &g, through);
    }
}

/// Rest to rest without gravity, the paper's move (ζ_2^(0) = 0.1 at both ends): CP_n starts
/// accelerating along e_2, so the path leaves along e_2 with the curvature the state's fourth
/// derivative sets.
#[test]
fn rest_to_rest_without_gravity_is_recovered() {
    let q8 = std::f64::consts::FRAC_PI_8;
    let robot = Robot::paper(0.0);
    let s = state(2, [1.0, 1.0], &[0.0, q8], [0.0; 2], &[0.1, 0.0, 0.0, 0.0]);
    let g = state(2, [1.0, 2.0], &[0.0, 2.0 * q8], [0.0; 2], &[0.1, 0.0, 0.0, 0.0]);
    check_recovery("paper no gravity", &robot, &s, &g, |a, b| {
        PathShape::Through(vec![a, b])
    });
}

/// A start that is not at rest: the links hang while the base moves sideways at 0.1 m/s (CP_n
/// moves, every higher derivative zero), to a goal at rest, on the line and on a curve.
#[test]
fn a_moving_start_is_recovered() {
    let robot = Robot::paper(9.81);
    let s = state(2, [1.0, 1.0], &[UP, UP], [0.1, 0.0], &[9.81, 0.0, 0.0, 0.0]);
    let g = state(2, [2.0, 1.0], &[UP, UP], [0.0; 2], &[9.81, 0.0, 0.0, 0.0]);
    check_recovery("moving start, line", &robot, &s, &g, |_, _| PathShape::Line);
    check_recovery("moving start, curve", &robot, &s, &g, |a, b| {
        PathShape::Through(vec![a, [0.5 * (a[0] + b[0]), a[1] - 0.1], b])
    });
}

fn gravity_moving_line() -> (Robot, Vec<f64>, Vec<f64>) {
    let robot = Robot::paper(9.81);
    let s = state(2, [1.0, 1.0], &[UP, UP], [0.1, 0.0], &[9.81, 0.0, 0.0, 0.0]);
    let g = state(2, [2.0, 1.0], &[UP, UP], [0.0; 2], &[9.81, 0.0, 0.0, 0.0]);
    (robot, s, g)
}

/// A plan on a line stays on it: at 10,000 times its distance from the line is below 1e-12 m
/// (here the line is horizontal and the start moves along it), and its rest-to-rest line plan
/// with gravity is the minimal plan (the minimal plan of an equilibrium move is a line).
#[test]
fn a_line_plan_stays_on_the_line() {
    let (robot, s, g) = gravity_moving_line();
    let mut maps = Generic::new(&robot).unwrap();
    let (a, b) = (cp_of(&mut maps, &s), cp_of(&mut maps, &g));
    let p = plan_along(&mut maps, &s, &g, 10.0, &PathShape::Line).unwrap();
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = d[0].hypot(d[1]);
    let (mut cx, mut cy) = (vec![0.0; 7], vec![0.0; 7]);
    let mut worst = 0.0f64;
    for i in 0..=10_000 {
        let t = 10.0 * i as f64 / 10_000.0;
        p.plan.jet_at(t, &mut cx, &mut cy);
        let dist = ((cx[0] - a[0]) * d[1] - (cy[0] - a[1]) * d[0]).abs() / len;
        worst = worst.max(dist);
    }
    assert!(worst < 1e-12, "the line plan leaves its line by {worst:e} m");
    // the rest-to-rest line plan is the minimal plan
    let mut rest = s.clone();
    rest[Layout::new(2).base_velocity()] = 0.0;
    let line = plan_along(&mut maps, &rest, &g, 10.0, &PathShape::Line).unwrap();
    let minimal = Plan::new(&mut maps, &rest, &g, 10.0).unwrap();
    let (mut mx, mut my) = (vec![0.0; 7], vec![0.0; 7]);
    for i in 0..=100 {
        let t = 0.1 * i as f64;
        line.plan.jet_at(t, &mut cx, &mut cy);
        minimal.jet_at(t, &mut mx, &mut my);
        for k in 0..7 {
            approx::assert_abs_diff_eq!(cx[k], mx[k], epsilon = 1e-12);
            approx::assert_abs_diff_eq!(cy[k], my[k], epsilon = 1e-12);
        }
    }
}

/// The Bernstein polynomial `b` at λ, by its direct sum.
fn bernstein_value(b: &[f64], lam: f64) -> f64 {
    let d = b.len() - 1;
    b.iter()
        .enumerate()
        .map(|(i, v)| v * crate::plan::planner::binom(d, i) * lam.powi(i as i32) * (1.0 - lam).powi((d - i) as i32))
        .sum()
}

/// Derivatives of order 0..k of the Bernstein polynomial `b` at λ, in λ.
fn bernstein_derivatives(b: &[f64], lam: f64, orders: usize) -> Vec<f64> {
    let mut diff = b.to_vec();
    let mut out = Vec::new();
    let mut fac = 1.0;
    for k in 0..orders {
        if k > 0 {
            if diff.len() == 1 {
                out.push(0.0);
                continue;
            }
            fac *= diff.len() as f64 - 1.0;
            diff = diff.windows(2).map(|w| w[1] - w[0]).collect();
        }
        out.push(fac * bernstein_value(&diff, lam));
    }
    out
}

/// The composed plan's jet against P(s(t)) evaluated directly (Faà di Bruno from P's and s's
/// own derivatives): the largest gap of each order relative to that order's largest value.
fn composition_gap(p: &PathPlan, duration: f64, orders: usize) -> Vec<f64> {
    let (mut cx, mut cy) = (vec![0.0; orders], vec![0.0; orders]);
    let mut gap = vec![0.0f64; orders];
    let mut peak = vec![0.0f64; orders];
    let px: Vec<f64> = p.path.iter().map(|v| v[0]).collect();
    let py: Vec<f64> = p.path.iter().map(|v| v[1]).collect();
    for i in 0..=400 {
        let t = duration * i as f64 / 400.0;
        let lam = t / duration;
        p.plan.jet_at(t, &mut cx, &mut cy);
        let mut sd = bernstein_derivatives(&p.timing, lam, orders);
        for (k, v) in sd.iter_mut().enumerate() {
            *v /= duration.powi(k as i32);
        }
        let (dx, dy) = (
            bernstein_derivatives(&px, sd[0], orders),
            bernstein_derivatives(&py, sd[0], orders),
        );
        let b = bell_partial(&sd, orders - 1);
        for k in 0..orders {
            let (want_x, want_y) = if k == 0 {
                (dx[0], dy[0])
            } else {
                (1..=k).fold((0.0, 0.0), |(x, y), j| (x + dx[j] * b[k][j], y + dy[j] * b[k][j]))
            };
            gap[k] = gap[k].max((cx[k] - want_x).abs()).max((cy[k] - want_y).abs());
            peak[k] = peak[k].max(want_x.abs()).max(want_y.abs());
        }
    }
    gap.iter().zip(&peak).map(|(g, p)| g / p.max(1e-300)).collect()
}

/// The composition is P(s(t)): for the degree-55 no-gravity curve and moving curves of degree
/// 66 to 110, every order the flat map reads agrees with the direct evaluation to 1e-12 of its
/// scale, and degree 121 (past [`MAX_PATH_PLAN_DEGREE`]) is refused.
#[test]
fn the_composed_plan_is_the_path_at_the_timing_law() {
    let q8 = std::f64::consts::FRAC_PI_8;
    let robot = Robot::paper(0.0);
    let s = state(2, [1.0, 1.0], &[0.0, q8], [0.0; 2], &[0.1, 0.0, 0.0, 0.0]);
    let g = state(2, [1.0, 2.0], &[0.0, 2.0 * q8], [0.0; 2], &[0.1, 0.0, 0.0, 0.0]);
    let mut maps = Generic::new(&robot).unwrap();
    let (a, b) = (cp_of(&mut maps, &s), cp_of(&mut maps, &g));
    let p = plan_along(&mut maps, &s, &g, 10.0, &PathShape::Through(vec![a, b])).unwrap();
    assert_eq!(p.plan.degree(), 55);
    let gaps = composition_gap(&p, 10.0, 7);
    eprintln!("degree 55: relative gap per order {gaps:?}");
    assert!(gaps.iter().all(|g| *g < 1e-12), "{gaps:?}");

    // a moving start fixes six derivatives of the path there: degree 6 + one per inner point
    let (robot, s, g) = gravity_moving_line();
    let mut maps = Generic::new(&robot).unwrap();
    let (a, b) = (cp_of(&mut maps, &s), cp_of(&mut maps, &g));
    let mut points = vec![a, b];
    for inner in 0..=5 {
        let shape = PathShape::Through(points.clone());
        if inner == 5 {
            let e = plan_along(&mut maps, &s, &g, 10.0, &shape).unwrap_err().to_string();
            assert!(
                e.contains("plan.path.through") && e.contains(&format!("degree 121 > {MAX_PATH_PLAN_DEGREE}")),
                "{e}"
            );
            break;
        }
        let p = plan_along(&mut maps, &s, &g, 10.0, &shape).unwrap();
        assert_eq!(p.plan.degree(), 11 * (6 + inner));
        let gaps = composition_gap(&p, 10.0, 7);
        eprintln!("degree {}: relative gap per order {gaps:?}", p.plan.degree());
        assert!(gaps.iter().all(|g| *g < 1e-12), "{gaps:?}");
        let k = inner + 1;
        points.insert(k, [a[0] + (b[0] - a[0]) * k as f64 / 6.0, a[1] - 0.1 * (k % 2) as f64]);
    }
}

fn err_of(robot: &Robot, s: &[f64], g: &[f64], shape: &PathShape) -> String {
    let mut maps = Generic::new(robot).unwrap();
    plan_along(&mut maps, s, g, 10.0, shape).unwrap_err().to_string()
}

/// A rest state whose CP_n starts to accelerate in one direction and to jerk in another is
/// reached by no path and timing law: its third derivative would have to be P'·s''' alone.
#[test]
fn a_state_no_path_reaches_is_refused() {
    let robot = Robot::paper(9.81);
    let tilt = UP + 0.2;
    let s = state(2, [1.0, 1.0], &[tilt, tilt], [0.0; 2], &[9.81, 1.0, 0.0, 0.0]);
    let g = state(2, [2.0, 1.0], &[UP, UP], [0.0; 2], &[9.81, 0.0, 0.0, 0.0]);
    let mut maps = Generic::new(&robot).unwrap();
    let (a, b) = (cp_of(&mut maps, &s), cp_of(&mut maps, &g));
    let e = err_of(&robot, &s, &g, &PathShape::Through(vec![a, b]));
    assert!(
        e.contains("plan.path") && e.contains("no path and timing law reach the start state") && e.contains("order 3"),
        "{e}"
    );
}

/// Without gravity the paper's start accelerates CP_n along e_2, off the line to the goal: a
/// line is refused, naming plan.path.kind and pointing to `through`.
#[test]
fn a_line_the_state_leaves_is_refused() {
    let q8 = std::f64::consts::FRAC_PI_8;
    let robot = Robot::paper(0.0);
    let s = state(2, [1.0, 1.0], &[0.0, q8], [0.0; 2], &[0.1, 0.0, 0.0, 0.0]);
    let g = state(2, [1.0, 2.0], &[0.0, 2.0 * q8], [0.0; 2], &[0.1, 0.0, 0.0, 0.0]);
    let e = err_of(&robot, &s, &g, &PathShape::Line);
    assert!(
        e.contains("plan.path.kind") && e.contains("order 2") && e.contains("through"),
        "{e}"
    );
}

/// A start moving away from the goal along the line needs a timing law that runs backwards:
/// refused (not constrained), naming plan.path and the time.
#[test]
fn a_timing_law_that_runs_backwards_is_refused() {
    let robot = Robot::paper(9.81);
    let s = state(2, [1.0, 1.0], &[UP, UP], [-0.1, 0.0], &[9.81, 0.0, 0.0, 0.0]);
    let g = state(2, [2.0, 1.0], &[UP, UP], [0.0; 2], &[9.81, 0.0, 0.0, 0.0]);
    let e = err_of(&robot, &s, &g, &PathShape::Line);
    assert!(
        e.contains("plan.path") && e.contains("runs backwards") && e.contains("t = 0.000000 s"),
        "{e}"
    );
    // forwards at the same speed is accepted, and its law never runs backwards
    let mut fwd = s.clone();
    fwd[Layout::new(2).base_velocity()] = 0.1;
    let mut maps = Generic::new(&robot).unwrap();
    let p = plan_along(&mut maps, &fwd, &g, 10.0, &PathShape::Line).unwrap();
    for i in 0..1000 {
        let (a, b) = (p.timing_at(i as f64 / 1000.0), p.timing_at((i + 1) as f64 / 1000.0));
        assert!(b >= a - 1e-15, "s decreases near lambda = {}", i as f64 / 1000.0);
    }
}

/// Bad `through` lists: each error names the entry and says what is valid.
#[test]
fn bad_through_points_are_refused() {
    let robot = Robot::paper(9.81);
    let s = state(2, [1.0, 1.0], &[UP, UP], [0.0; 2], &[9.81, 0.0, 0.0, 0.0]);
    let g = state(2, [2.0, 1.0], &[UP, UP], [0.0; 2], &[9.81, 0.0, 0.0, 0.0]);
    let mut maps = Generic::new(&robot).unwrap();
    let (a, b) = (cp_of(&mut maps, &s), cp_of(&mut maps, &g));
    let cases: Vec<(Vec<[f64; 2]>, &str, &str)> = vec![
        (vec![a], "plan.path.through", "at least two points"),
        (vec![a, a, b], "plan.path.through[1]", "repeats the point before it"),
        (vec![a, [f64::NAN, 1.0], b], "plan.path.through[1]", "finite"),
        (
            vec![a, [b[0], b[1] + 0.01]],
            "plan.path.through[1]",
            "is not the goal's CP_n",
        ),
        (
            vec![[a[0] + 1e-3, a[1]], b],
            "plan.path.through[0]",
            "is not the start's CP_n",
        ),
    ];
    for (points, field, says) in cases {
        let e = err_of(&robot, &s, &g, &PathShape::Through(points));
        assert!(e.contains(field) && e.contains(says), "{field}: {e}");
    }
}
