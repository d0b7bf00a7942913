//! The generated straight-line modules equal the generic implementation on random robots and
//! states: for every shipped n, 1000 proptest cases, each a fresh random robot with a random CP
//! jet, branch signs, extended state and input u, through all four functions and the guards.
//!
//! Tolerance: 1e-10 relative (|a − b| / max(1, |a|, |b|), angles compared modulo 2π) on
//! well-conditioned inputs, widened to 1e-10·κ² near singularities, with κ = 1 / (min_i |ζ_i^(0)|
//! · min_i |pivot_i|) when that exceeds 1 (the flat map: κ = 1 / min_i |ζ_i^(0)|). Why: both sides
//! run the same Taylor recurrences (ALGORITHM.md) in a different operation order: the generator
//! folds coefficients such as j/k and 1/k! into constants, collects like terms, keeps shared
//! reciprocals, and solves for θ̈_1 through ∂ξ_n^(2n)/∂θ_{1,2} instead of an explicit product of
//! slopes. Each reordering costs ~1e-16 relative; the maps chain O(n·K) of them and divide by the
//! LRAP accelerations and the pivots to high powers, so rounding grows like a power of κ (measured:
//! up to ~1e-9 for n = 4 at κ ≈ 160). Any algebraic difference shows up at 1e-3 or worse, far above
//! either tolerance. Cases at (or numerically at) a singularity, κ > 1e3, are skipped: the generic
//! implementation returns an error there.

mod common;
use common::*;

/// Relative difference |a - b| / max(1, |a|, |b|). Kept local until this file moves to approx
/// (after issue 11 merges); the shared fixtures no longer carry it.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / 1f64.max(a.abs()).max(b.abs())
}
use proptest::prelude::*;
use rand::Rng;
use runtime::{ControlOutput, FlatOutput, Generic, Robot};

const TOL: f64 = 1e-10;

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!(rel(a, b) <= tol, "{what}: generated {a} vs generic {b} (rel {:e})", rel(a, b));
}

fn close_angle(a: f64, b: f64, tol: f64, what: &str) {
    assert!(angle_diff(a, b).abs() <= tol * (1.0 + a.abs()), "{what}: generated {a} vs generic {b}");
}

/// A random state; with probability 1/4 pushed near (not onto) a dynamic singularity (small
/// ζ_n^(0)), and with probability 1/4 near a configuration singularity (two adjacent links
/// within 0.05..0.3 rad of orthogonal, a small pivot).
fn state_for(r: &mut TestRng, n: usize) -> Vec<f64> {
    let mut s = random_state(r, n);
    if r.gen_bool(0.25) {
        let z = r.gen_range(0.02..0.2);
        s[2 * n + 4] = s[2 * n + 4].signum() * z;
    }
    if n >= 2 && r.gen_bool(0.25) {
        let i = r.gen_range(0..n - 1);
        let d = r.gen_range(0.05..0.3);
        let side = if r.gen_bool(0.5) { 1.0 } else { -1.0 };
        s[3 + i] = s[2 + i] + side * (std::f64::consts::FRAC_PI_2 - d);
    }
    s
}

macro_rules! compare_module {
    ($name:ident, $m:ident, $n:expr) => {
        /// Compares one random case; returns whether the flat map and the controller were compared.
        fn $name(seed: u64) -> (bool, bool) {
            use generated::$m as m;
            const N: usize = $n;
            let mut r = rng(seed);
            let g0 = if r.gen_bool(0.5) { 0.0 } else { 9.81 };
            let robot: Robot = random_robot(&mut r, N, g0);
            let mut gm = Generic::new(&robot).unwrap();
            let mut p = m::Params::default();
            p.g0 = robot.g0();
            for i in 0..N {
                p.l[i] = robot.l()[i];
                for j in 0..N {
                    p.lambda[i][j] = robot.lambda(i, j);
                }
            }
            // Flat map.
            let (cx, cy) = random_jet(&mut r, N, g0);
            let mut sigma = [1.0; N];
            for s in sigma.iter_mut() {
                if r.gen_bool(0.3) {
                    *s = -1.0;
                }
            }
            let mut want = FlatOutput::new(N);
            let flat_ok = gm.flat_map_into(&sigma, &cx, &cy, &mut want).is_ok();
            if flat_ok {
                let mut got = m::FlatMapOut::default();
                m::flat_map(&p, &sigma, cx.as_slice().try_into().unwrap(), cy.as_slice().try_into().unwrap(), &mut got);
                // The flat map divides by every |A_i|; scale the tolerance by its conditioning.
                let kappa = want.lrap.iter().fold(1.0f64, |c, z| c.max(1.0 / z.abs()));
                let tol = TOL * kappa * kappa;
                for k in 0..N + 2 {
                    if k >= 2 {
                        close_angle(got.q[k], want.q[k], tol, "flat_map q");
                    } else {
                        close(got.q[k], want.q[k], tol, "flat_map q");
                    }
                    close(got.qd[k], want.qd[k], tol, "flat_map qd");
                }
                for k in 0..2 {
                    close(got.base_acc[k], want.base_acc[k], tol, "flat_map base_acc");
                    close(got.a[k], want.a[k], tol, "flat_map a");
                    close(got.frame_acc[k], want.frame_acc[k], tol, "flat_map frame_acc");
                }
                for k in 0..N {
                    close(got.thdd[k], want.thdd[k], tol, "flat_map thdd");
                    close(got.lrap[k], want.lrap[k], tol, "flat_map lrap");
                }
                for k in 0..2 * N + 1 {
                    close(got.zeta[k], want.zeta[k], tol, "flat_map zeta");
                    close(got.xi[k], want.xi[k], tol, "flat_map xi");
                }
            }
            // State-based functions.
            let state = state_for(&mut r, N);
            let st: [f64; 4 * N + 4] = state.as_slice().try_into().unwrap();
            let u = [r.gen_range(-2.0..2.0), r.gen_range(-2.0..2.0)];
            let mut guards = m::Guards::default();
            m::singular_guards(&p, &st, &mut guards);
            let Ok(lrap) = gm.lrap_of_state(&state) else { return (flat_ok, false) };
            let min_lrap = lrap.iter().fold(f64::INFINITY, |m, v| m.min(v.abs()));
            let min_pivot = guards.pivot.iter().fold(1.0f64, |m, v| m.min(v.abs()));
            let kappa = 1.0 / (min_lrap * min_pivot);
            if !kappa.is_finite() || kappa > 1e3 {
                return (flat_ok, false); // at (or numerically at) a singularity: the generic returns an error there
            }
            let tol = TOL * kappa.max(1.0).powi(2);
            for i in 0..N {
                close(guards.lrap[i], lrap[i], tol, "singular_guards lrap");
            }
            if let Ok((bx, by)) = gm.state_to_flat(&state) {
                let (mut gx, mut gy) = ([0.0; 2 * N + 2], [0.0; 2 * N + 2]);
                m::state_to_flat(&p, &st, &mut gx, &mut gy);
                for k in 0..2 * N + 2 {
                    close(gx[k], bx[k], tol, "state_to_flat cx");
                    close(gy[k], by[k], tol, "state_to_flat cy");
                }
            }
            let mut want = ControlOutput::new(N);
            let ctl_ok = gm.controller_into(&state, u, &mut want).is_ok();
            if ctl_ok {
                let mut got = m::ControllerOut::default();
                m::controller(&p, &st, &u, &mut got);
                for k in 0..2 {
                    close(got.a[k], want.a[k], tol, "controller a");
                    close(got.frame_acc[k], want.frame_acc[k], tol, "controller frame_acc");
                }
                for k in 0..2 * N {
                    close(got.zeta_dot[k], want.zeta_dot[k], tol, "controller zeta_dot");
                }
                close(m::f(&p, &st), gm.f(&state).unwrap(), tol, "f");
                close(m::g(&p, &st, &u), gm.g(&state, u).unwrap(), tol, "g");
            }
            (flat_ok, ctl_ok)
        }
    };
}

compare_module!(check_n1, n1, 1);
compare_module!(check_n2, n2, 2);
compare_module!(check_n3, n3, 3);
compare_module!(check_n4, n4, 4);

/// Most random cases are compared, not skipped as singular.
#[test]
fn most_cases_are_compared() {
    let checks: [fn(u64) -> (bool, bool); 4] = [check_n1, check_n2, check_n3, check_n4];
    for (i, check) in checks.iter().enumerate() {
        let (mut flat, mut ctl) = (0, 0);
        for seed in 0..200 {
            let (a, b) = check(seed);
            flat += a as usize;
            ctl += b as usize;
        }
        assert!(flat > 150 && ctl > 100, "n = {}: only {flat} flat maps and {ctl} controllers of 200 compared", i + 1);
    }
}

#[test]
fn every_shipped_module_is_compared() {
    assert_eq!(generated::SHIPPED, &[1, 2, 3, 4], "add a compare_module! line for each shipped n");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]
    #[test]
    fn generated_equals_generic_n1(seed in any::<u64>()) { check_n1(seed); }
    #[test]
    fn generated_equals_generic_n2(seed in any::<u64>()) { check_n2(seed); }
    #[test]
    fn generated_equals_generic_n3(seed in any::<u64>()) { check_n3(seed); }
    #[test]
    fn generated_equals_generic_n4(seed in any::<u64>()) { check_n4(seed); }
}
