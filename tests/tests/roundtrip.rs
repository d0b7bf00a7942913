//! Flat map and reverse map invert each other on random robots, jets and states (n = 1..4).

use runtime::{FlatOutput, Generic};
use xynr_tests::*;

const TOL: f64 = 1e-9;

/// Runs `check` on 200 random robots for each n = 1..4 (even trials without gravity, odd ones
/// with), giving it the random source, n, the trial, g0 and the robot's generic maps; `check`
/// says whether the case was regular enough to count, and at least `at_least` of the 200 must.
fn on_random_robots(
    seed: u64,
    at_least: usize,
    what: &str,
    mut check: impl FnMut(&mut TestRng, usize, usize, f64, &mut Generic) -> bool,
) {
    let mut r = rng(seed);
    for n in 1..=4 {
        let mut checked = 0;
        for trial in 0..200 {
            let g0 = if trial % 2 == 0 { 0.0 } else { 9.81 };
            let robot = random_robot(&mut r, n, g0);
            let mut gm = Generic::new(&robot).unwrap();
            if check(&mut r, n, trial, g0, &mut gm) {
                checked += 1;
            }
        }
        assert!(checked >= at_least, "n={n}: only {checked} of 200 random {what}");
    }
}

#[test]
fn flat_then_reverse_recovers_the_jet() {
    on_random_robots(1, 151, "jets were regular", |r, n, _, g0, gm| {
        let (cx, cy) = random_jet(r, n, g0);
        let mut out = FlatOutput::new(n);
        let sigma = vec![1.0; n];
        if gm.flat_map_into(&sigma, &cx, &cy, &mut out).is_err() {
            return false; // a random jet may hit an inner LRAP singularity; others are checked below
        }
        let state = out.ext_state();
        let (bx, by) = gm.state_to_flat(&state).unwrap();
        for k in 0..2 * n + 2 {
            assert_relative_eq!(bx[k], cx[k], epsilon = TOL, max_relative = TOL);
            assert_relative_eq!(by[k], cy[k], epsilon = TOL, max_relative = TOL);
        }
        true
    });
}

#[test]
fn reverse_then_flat_recovers_the_state() {
    on_random_robots(2, 200, "states were checked", |r, n, _, _, gm| {
        let state = random_state(r, n);
        let (mut cx, mut cy) = gm.state_to_flat(&state).unwrap();
        cx.push(0.3);
        cy.push(-0.2);
        let sigma: Vec<f64> = gm.lrap_of_state(&state).unwrap().iter().map(|z| z.signum()).collect();
        let mut out = FlatOutput::new(n);
        gm.flat_map_into(&sigma, &cx, &cy, &mut out).unwrap();
        let back = out.ext_state();
        for k in 0..state.len() {
            // ζ^(j) = e_n · CP^[j+2]: its error scales with |CP^[j+2]|, not with ζ^(j) itself.
            let scale = if k >= 2 * n + 4 {
                let j = k - 2 * n - 4 + 2;
                cx[j].hypot(cy[j]).max(1.0)
            } else {
                1.0
            };
            let d = if (2..2 + n).contains(&k) {
                angle_diff(back[k], state[k]).abs()
            } else {
                (back[k] - state[k]).abs() / scale.max(state[k].abs())
            };
            assert_abs_diff_eq!(d, 0.0, epsilon = TOL);
        }
        true
    });
}

#[test]
fn controller_matches_flat_map_at_the_top_order() {
    // The controller's base acceleration for input u is the flat map's base acceleration of the
    // jet whose order 2n+2 is u: the two routes share no code beyond the jet primitives.
    on_random_robots(3, 51, "states were well conditioned", |r, n, trial, _, gm| {
        let state = random_state(r, n);
        if !well_conditioned(gm, &state) {
            return false;
        }
        let u = [trial as f64 * 0.01 - 1.0, 0.5];
        let ctl = gm.controller(&state, u).unwrap();
        let (mut cx, mut cy) = gm.state_to_flat(&state).unwrap();
        cx.push(u[0]);
        cy.push(u[1]);
        let sigma: Vec<f64> = gm.lrap_of_state(&state).unwrap().iter().map(|z| z.signum()).collect();
        let mut out = FlatOutput::new(n);
        gm.flat_map_into(&sigma, &cx, &cy, &mut out).unwrap();
        for a in 0..2 {
            assert_relative_eq!(ctl.a[a], out.a[a], epsilon = 1e-8, max_relative = 1e-8);
            assert_relative_eq!(ctl.frame_acc[a], out.frame_acc[a], epsilon = 1e-8, max_relative = 1e-8);
        }
        for k in 0..2 * n {
            let expect = out.zeta[k + 1] + state[n + 4 + n - 1] * out.xi[k];
            assert_relative_eq!(ctl.zeta_dot[k], expect, epsilon = 1e-8, max_relative = 1e-8);
        }
        true
    });
}
