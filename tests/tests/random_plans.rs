//! Random robots with n = 3 and 4, with and without gravity, plan and track on the plant; and a
//! plan through a singularity is reported at the right time.

use runtime::plan::Plan;
use runtime::sim::{track, Method, TrackConfig};
use runtime::PlanError;
use runtime::{Generic, Robot, XynrError};
use xynr_tests::*;

fn rest(n: usize, x0: f64, y0: f64, theta: &[f64], zeta0: f64) -> Vec<f64> {
    let mut s = vec![0.0; 4 * n + 4];
    s[0] = x0;
    s[1] = y0;
    s[2..2 + n].copy_from_slice(theta);
    s[2 * n + 4] = zeta0;
    s
}

/// Plans, checks and tracks from an off-path start; returns (max on-path error, final/initial).
fn plan_and_track(robot: &Robot, start: &[f64], goal: &[f64], duration: f64, dt: f64) -> (f64, f64) {
    let n = robot.n();
    let mut gm = Generic::new(robot).unwrap();
    let plan = Plan::new(&mut gm, start, goal, duration).unwrap();
    plan.check_feasible(&mut gm).unwrap();
    // The adaptive default with rows every dt (it once exhausted its step budget on the n = 4
    // robots; since the noise floor of dop853.rs it completes them in a few hundred steps).
    let cfg = TrackConfig::new(dt, vec![-3.0]);
    assert_eq!(cfg.method, Method::default());
    let mut on_path = 0.0f64;
    track(robot, &plan, start, &cfg, |s| {
        on_path = on_path.max((s.cp[0] - s.cp_ref[0]).hypot(s.cp[1] - s.cp_ref[1]));
        Ok(())
    })
    .unwrap();
    let mut off = start.to_vec();
    off[0] -= 0.05;
    off[1] += 0.05;
    let (mut e0, mut e1) = (None, 0.0);
    track(robot, &plan, &off, &cfg, |s| {
        let e = (s.cp[0] - s.cp_ref[0]).hypot(s.cp[1] - s.cp_ref[1]);
        e0.get_or_insert(e);
        e1 = e;
        Ok(())
    })
    .unwrap();
    let _ = n;
    (on_path, e1 / e0.unwrap())
}

#[test]
fn random_n3_n4_with_gravity() {
    let mut r = rng(40);
    for n in [3usize, 4] {
        let robot = random_robot(&mut r, n, 9.81);
        let up = vec![std::f64::consts::FRAC_PI_2; n];
        let start = rest(n, 1.0, 1.0, &up, 9.81);
        let goal = rest(n, 1.4, 1.1, &up, 9.81);
        let (on, ratio) = plan_and_track(&robot, &start, &goal, 8.0, 2e-3);
        assert!(on < 1e-6, "n={n}: on-path error {on:.3e}");
        assert!(ratio < 1e-3, "n={n}: off-path error ratio {ratio:.3e}");
    }
}

#[test]
fn random_n3_n4_without_gravity() {
    let mut r = rng(41);
    for n in [3usize, 4] {
        let robot = random_robot(&mut r, n, 0.0);
        let th: Vec<f64> = (0..n).map(|i| 0.15 * i as f64).collect();
        let start = rest(n, 1.0, 1.0, &th, 1.0);
        let goal = rest(n, 1.0, 1.3, &th, 1.0);
        let (on, ratio) = plan_and_track(&robot, &start, &goal, 10.0, 5e-4);
        assert!(on < 1e-6, "n={n}: on-path error {on:.3e}");
        assert!(ratio < 1e-3, "n={n}: off-path error ratio {ratio:.3e}");
    }
}

#[test]
fn singular_plan_is_reported_at_the_first_zero() {
    // Rest to rest along the x axis with every link along x: CP_n'' stays on the x axis, so
    // ζ^(0) = x_n'' must change sign (∫ x_n'' dt = 0). Its first zero, found here directly on
    // the plan's polynomial, is where the planner must report the singularity.
    let mut r = rng(42);
    for n in 1..=4 {
        let robot = random_robot(&mut r, n, 0.0);
        let mut gm = Generic::new(&robot).unwrap();
        let th = vec![0.0; n];
        let start = rest(n, 1.0, 1.0, &th, 0.2);
        let goal = rest(n, 2.0, 1.0, &th, 0.2);
        let plan = Plan::new(&mut gm, &start, &goal, 5.0).unwrap();
        let xdd = |t: f64| {
            let (mut cx, mut cy) = ([0.0; 11], [0.0; 11]);
            plan.jet_at(t, &mut cx, &mut cy);
            cx[2]
        };
        // first sign change of x_n'' on a fine grid, then bisection
        let mut t0 = 0.0;
        while xdd(t0 + 1e-3) > 0.0 {
            t0 += 1e-3;
        }
        let (mut lo, mut hi) = (t0, t0 + 1e-3);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if xdd(mid) > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let err = plan.check_feasible(&mut gm).unwrap_err();
        let msg = err.to_string();
        match err {
            XynrError::Plan(PlanError::PlanSingular { time, quantity, .. }) => {
                assert_relative_eq!(time, lo, epsilon = 1e-6, max_relative = 0.0);
                assert!(quantity.contains("zeta"), "{msg}");
                assert!(msg.contains("longer duration"), "the message suggests a fix: {msg}");
            }
            other => panic!("n={n}: wrong error {other}"),
        }
    }
}
