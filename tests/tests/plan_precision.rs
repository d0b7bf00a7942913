//! The plan's Bernstein representation against an exact rational reference: boundary states met
//! to 1e-11 for n ≤ 6 and n = 12, every derivative up to order 2n+2 to 1e-9 of its scale, and
//! on-path gravity runs that stay on their plan.

mod common;
use approx::assert_relative_eq;
use common::*;
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, ToPrimitive, Zero};
use runtime::maps::Impl;
use runtime::plan::Plan;
use runtime::sim::{track, TrackConfig};
use runtime::{Generic, PassiveLink, Robot};
use std::f64::consts::FRAC_PI_2;

fn q(x: f64) -> BigRational {
    BigRational::from_float(x).expect("finite")
}

/// The exact two-point Hermite polynomial in λ = t/T for boundary derivatives `s` (t = 0) and
/// `g` (t = T), as monomial coefficients solved by exact Gaussian elimination: an independent
/// route from the planner's closed-form Bernstein points and double-double differences.
fn reference_coefficients(s: &[f64], g: &[f64], duration: f64) -> Vec<BigRational> {
    let k_len = s.len();
    let deg = 2 * k_len;
    let tt = q(duration);
    let mut c = vec![BigRational::zero(); deg];
    let mut fact = BigRational::one();
    let mut tpow = BigRational::one();
    let mut t1 = Vec::with_capacity(k_len);
    for k in 0..k_len {
        if k > 0 {
            fact *= BigRational::from_integer(BigInt::from(k));
            tpow *= &tt;
        }
        c[k] = q(s[k]) * &tpow / &fact;
        t1.push(q(g[k]) * &tpow / &fact);
    }
    let binom = |j: usize, k: usize| -> BigRational {
        let mut b = BigInt::one();
        for i in 0..k {
            b = b * BigInt::from(j - i) / BigInt::from(i + 1);
        }
        BigRational::from_integer(b)
    };
    // rows k: Σ_{j ≥ K} C(j,k) c_j = t1_k − Σ_{j<K} C(j,k) c_j
    let mut a: Vec<Vec<BigRational>> = (0..k_len)
        .map(|k| (k_len..deg).map(|j| binom(j, k)).collect())
        .collect();
    let mut r: Vec<BigRational> = (0..k_len)
        .map(|k| {
            let mut acc = t1[k].clone();
            for j in k..k_len {
                acc -= binom(j, k) * &c[j];
            }
            acc
        })
        .collect();
    for col in 0..k_len {
        let piv = (col..k_len)
            .find(|&i| !a[i][col].is_zero())
            .expect("the Hermite system is regular");
        a.swap(piv, col);
        r.swap(piv, col);
        for row in col + 1..k_len {
            if a[row][col].is_zero() {
                continue;
            }
            let f = &a[row][col] / &a[col][col];
            for k in col..k_len {
                let v = &f * &a[col][k];
                a[row][k] -= v;
            }
            let v = &f * &r[col];
            r[row] -= v;
        }
    }
    for col in (0..k_len).rev() {
        let mut acc = r[col].clone();
        for k in col + 1..k_len {
            acc -= &a[col][k] * &c[k_len + k];
        }
        c[k_len + col] = acc / &a[col][col];
    }
    c
}

/// d^m/dt^m of Σ c_j λ^j at λ = t/T, exactly, rounded once.
fn reference_derivative(c: &[BigRational], duration: f64, t: f64, m: usize) -> f64 {
    let lam = q(t) / q(duration);
    let mut acc = BigRational::zero();
    for j in (m..c.len()).rev() {
        let falling: BigInt = (0..m).map(|i| BigInt::from(j - i)).product();
        acc = acc * &lam + &c[j] * BigRational::from_integer(falling);
    }
    let tm = (0..m).fold(BigRational::one(), |p, _| p * q(duration));
    (acc / tm).to_f64().expect("finite")
}

fn rest(n: usize, x0: f64, y0: f64, theta: f64, zeta0: f64) -> Vec<f64> {
    let mut s = vec![0.0; 4 * n + 4];
    s[0] = x0;
    s[1] = y0;
    s[2..2 + n].fill(theta);
    s[2 * n + 4] = zeta0;
    s
}

/// A start and goal with every boundary derivative nonzero: random states, redrawn until the
/// branch signs agree so the plan exists.
fn moving_ends(r: &mut TestRng, gm: &mut Generic, n: usize) -> (Vec<f64>, Vec<f64>) {
    loop {
        let a = random_state(r, n);
        let b = random_state(r, n);
        let sa: Vec<bool> = gm.lrap_of_state(&a).unwrap().iter().map(|z| *z > 0.0).collect();
        let sb: Vec<bool> = gm.lrap_of_state(&b).unwrap().iter().map(|z| *z > 0.0).collect();
        if sa == sb {
            return (a, b);
        }
    }
}

/// Boundary error (worst order, relative to that order's boundary scale) and interior error
/// (worst order, relative to that order's scale along the plan) against the exact reference.
fn errors(gm: &mut Generic, start: &[f64], goal: &[f64], duration: f64) -> (f64, f64, f64) {
    let n = gm.n();
    let plan = Plan::new(gm, start, goal, duration).unwrap();
    let (sx, sy) = gm.state_to_flat(start).unwrap();
    let (gx, gy) = gm.state_to_flat(goal).unwrap();
    let k = 2 * n + 3;
    let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
    let (mut pos, mut bnd, mut inner) = (0.0f64, 0.0f64, 0.0f64);
    for (axis, (s, g)) in [(&sx, &gx), (&sy, &gy)].into_iter().enumerate() {
        let c = reference_coefficients(s, g, duration);
        let times: Vec<f64> = (0..=24).map(|i| duration * i as f64 / 24.0).collect();
        let exact: Vec<Vec<f64>> = (0..k)
            .map(|m| {
                times
                    .iter()
                    .map(|&t| reference_derivative(&c, duration, t, m))
                    .collect()
            })
            .collect();
        for (m, ex) in exact.iter().enumerate() {
            let scale = ex.iter().fold(1e-300f64, |a, v| a.max(v.abs()));
            for (i, &t) in times.iter().enumerate() {
                plan.jet_at(t, &mut cx, &mut cy);
                let got = if axis == 0 { cx[m] } else { cy[m] };
                inner = inner.max((got - ex[i]).abs() / scale);
                if m < k - 1 && (i == 0 || i == times.len() - 1) {
                    let want = if i == 0 { s[m] } else { g[m] };
                    if m == 0 {
                        pos = pos.max((got - want).abs());
                    } else {
                        bnd = bnd.max((got - want).abs() / scale.max(want.abs()));
                    }
                }
            }
        }
    }
    (pos, bnd, inner)
}

/// A hard case for the old monomial form (n = 5 with gravity, random links, aligned rest-to-rest, T = 8 s) and moving
/// ends for every n ≤ 6: start and goal to 1e-11, derivatives to 1e-9 of their scale.
#[test]
fn boundary_and_derivatives_match_exact_reference_n1_to_6() {
    let mut r = rng(14);
    for n in 1..=6 {
        let robot = random_robot(&mut r, n, 9.81);
        let mut gm = Generic::new(&robot).unwrap();
        let start = rest(n, 1.0, 1.0, FRAC_PI_2, 9.81);
        let goal = rest(n, 1.3, 1.1, FRAC_PI_2, 9.81);
        let (pos, bnd, inner) = errors(&mut gm, &start, &goal, 8.0);
        eprintln!(
            "n = {n} rest-to-rest: boundary position {pos:.1e} m, boundary derivatives {bnd:.1e}, interior {inner:.1e}"
        );
        assert!(pos <= 1e-11, "n = {n}: boundary position error {pos:.3e} m");
        assert!(bnd <= 1e-11, "n = {n}: boundary derivative error {bnd:.3e}");
        assert!(inner <= 1e-9, "n = {n}: derivative error {inner:.3e} of scale");
        let (a, b) = moving_ends(&mut r, &mut gm, n);
        let (pos, bnd, inner) = errors(&mut gm, &a, &b, 8.0);
        eprintln!(
            "n = {n} moving ends: boundary position {pos:.1e} m, boundary derivatives {bnd:.1e}, interior {inner:.1e}"
        );
        assert!(pos <= 1e-11, "n = {n}: boundary position error {pos:.3e} m");
        assert!(bnd <= 1e-11, "n = {n}: boundary derivative error {bnd:.3e}");
        assert!(inner <= 1e-9, "n = {n}: derivative error {inner:.3e} of scale");
    }
}

/// The plan reproduces the exact boundary state through the flat map at both ends (n = 5, 6).
#[test]
fn nominal_state_meets_start_and_goal_n5_n6() {
    let mut r = rng(5);
    for n in [5usize, 6] {
        let robot = random_robot(&mut r, n, 9.81);
        let mut gm = Generic::new(&robot).unwrap();
        let start = rest(n, 1.0, 1.0, FRAC_PI_2, 9.81);
        let goal = rest(n, 1.3, 1.1, FRAC_PI_2, 9.81);
        let plan = Plan::new(&mut gm, &start, &goal, 8.0).unwrap();
        let mut out = runtime::FlatOutput::new(n);
        for (t, want) in [(0.0, &start), (8.0, &goal)] {
            plan.reference_at(&mut gm, t, &mut out).unwrap();
            let got = out.ext_state();
            for i in 0..n + 2 {
                assert_relative_eq!(got[i], want[i], epsilon = 1e-11);
            }
        }
    }
}

/// The n = 12 case of the twelve-rods robot (rods of 0.3 m, gravity, links aligned, a 0.3 m move in 10 s): the
/// plan itself meets its ends to 1e-11 and its 26 derivatives match the exact reference to 1e-9.
#[test]
fn n12_plan_matches_exact_reference() {
    let n = 12;
    let robot = Robot::new((0..n).map(|_| PassiveLink::rod(0.3, 1.0)).collect(), 9.81).unwrap();
    let mut gm = Generic::new(&robot).unwrap();
    let start = rest(n, 1.0, 1.0, FRAC_PI_2, 9.81);
    let goal = rest(n, 1.3, 1.0, FRAC_PI_2, 9.81);
    let (pos, bnd, inner) = errors(&mut gm, &start, &goal, 10.0);
    eprintln!(
        "n = 12 rest-to-rest: boundary position {pos:.1e} m, boundary derivatives {bnd:.1e}, interior {inner:.1e}"
    );
    assert!(
        pos <= 1e-11 && bnd <= 1e-11,
        "n = 12 boundary errors {pos:.3e} m, {bnd:.3e}"
    );
    assert!(inner <= 1e-9, "n = 12 derivative error {inner:.3e} of scale");
}

/// On-path gravity runs with random links (aligned rest-to-rest, 0.3 m in 8 s) stay on the plan.
#[test]
fn on_path_gravity_runs_stay_on_plan() {
    let mut r = rng(12);
    for n in [3usize, 4, 5, 6] {
        let robot = random_robot(&mut r, n, 9.81);
        let mut gm = Generic::new(&robot).unwrap();
        let start = rest(n, 1.0, 1.0, FRAC_PI_2, 9.81);
        let goal = rest(n, 1.3, 1.0, FRAC_PI_2, 9.81);
        let plan = Plan::new(&mut gm, &start, &goal, 8.0).unwrap();
        let cfg = TrackConfig {
            implementation: Impl::Generic,
            ..TrackConfig::new(1e-3, vec![-2.0])
        };
        let mut worst = 0.0f64;
        track(&robot, &plan, &start, &cfg, |s| {
            worst = worst.max((s.cp[0] - s.cp_ref[0]).hypot(s.cp[1] - s.cp_ref[1]));
            Ok(())
        })
        .unwrap();
        eprintln!("n = {n} on-path: max drift {worst:.3e} m");
        assert!(worst < 1e-6, "n = {n}: on-path drift {worst:.3e} m");
    }
}
