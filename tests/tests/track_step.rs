//! The fused closed-loop step `FlatMaps::track_step_into` (one generated `track_step` per n)
//! computes what `state_to_flat_into`, the tracking law and `controller_into` compute one after
//! the other, for every shipped n, on random robots, states, reference jets and gains; it fails
//! with the same errors; and the generic default implementation is exactly the sequential one.
//!
//! Tolerance: 1e-12 relative (|a − b| / max(1, |a|, |b|)) on well-conditioned states; both sides
//! run the same generated expressions, and only the order of the tracking law's sum and the
//! lowering of the shared subexpressions differ. The outputs computed from u also carry u's
//! absolute rounding, K·eps·(|u| + Σ|w_j|·max(|ref_j|, |cp_j|)): the gains reach ~1e5 and a
//! ζ̇ entry can be O(10) while |u| is O(1e6). Ill-conditioned states (small LRAP accelerations
//! or pivots) widen both by κ² as in generated_vs_generic.rs.

mod common;
use common::*;
use runtime::InputError;

use proptest::prelude::*;
use rand::Rng;
use runtime::maps::{select, FlatMaps, Impl};
use runtime::maps::{state_jet_len, TrackStep};
use runtime::sim::gains_from_poles;
use runtime::{ControlOutput, Generic, XynrError};

/// The sequential route: reverse map, tracking law, controller.
fn sequential(
    m: &mut dyn FlatMaps,
    state: &[f64],
    reference: [&[f64]; 2],
    gains: &[f64],
) -> Result<TrackStep, XynrError> {
    let n = m.n();
    let mut out = TrackStep::new(n);
    {
        let [cx, cy] = &mut out.cp;
        m.state_to_flat_into(state, cx, cy)?;
    }
    let k = state_jet_len(n);
    for axis in 0..2 {
        let mut v = reference[axis][k];
        for j in 0..k {
            v += gains[j] * (reference[axis][j] - out.cp[axis][j]);
        }
        out.u[axis] = v;
    }
    let mut ctl = ControlOutput::new(n);
    m.controller_into(state, out.u, &mut ctl)?;
    out.a = ctl.a;
    out.frame_acc = ctl.frame_acc;
    out.zeta_dot = ctl.zeta_dot;
    Ok(out)
}

fn fused(m: &mut dyn FlatMaps, state: &[f64], reference: [&[f64]; 2], gains: &[f64]) -> Result<TrackStep, XynrError> {
    let mut out = TrackStep::new(m.n());
    m.track_step_into(state, reference, gains, &mut out)?;
    Ok(out)
}

fn values(t: &TrackStep) -> Vec<f64> {
    [&t.cp[0][..], &t.cp[1], &t.u, &t.a, &t.frame_acc, &t.zeta_dot].concat()
}

/// Relative `tol` on every output, plus the absolute `u_slack` on those computed from u (all
/// after the 2·(2n+2) CP derivatives that come first in `values`).
fn assert_close(got: &TrackStep, want: &TrackStep, tol: f64, u_slack: f64, what: &str) {
    let (g, w) = (values(got), values(want));
    assert_eq!(g.len(), w.len());
    let first_u = got.cp[0].len() * 2;
    for (k, (a, b)) in g.iter().zip(&w).enumerate() {
        let slack = if k >= first_u { u_slack } else { 0.0 };
        let ok = (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs()) + slack;
        assert!(
            ok,
            "{what}: output {k}: fused {a} vs sequential {b} (diff {:e}, slack {slack:e})",
            (a - b).abs()
        );
    }
}

/// A random case for n: robot, state (sometimes ill-conditioned), reference jets and gains.
struct Case {
    robot: runtime::Robot,
    state: Vec<f64>,
    reference: [Vec<f64>; 2],
    gains: Vec<f64>,
}

fn case(seed: u64, n: usize) -> Case {
    let mut r = rng(seed);
    let g0 = if r.gen_bool(0.5) { 0.0 } else { 9.81 };
    let robot = random_robot(&mut r, n, g0);
    let mut state = random_state(&mut r, n);
    if r.gen_bool(0.2) {
        state[2 * n + 4] = state[2 * n + 4].signum() * r.gen_range(0.02..0.3);
    }
    let len = 2 * n + 3;
    let reference = [0, 1].map(|_| (0..len).map(|_| r.gen_range(-2.0..2.0)).collect::<Vec<f64>>());
    let poles: Vec<f64> = (0..2 * n + 2).map(|_| -r.gen_range(0.5..6.0)).collect();
    let gains = gains_from_poles(&poles, 2 * n + 2).unwrap();
    Case {
        robot,
        state,
        reference,
        gains,
    }
}

/// Compares one case; returns whether the outputs (not only the errors) were compared.
fn check(seed: u64, n: usize) -> bool {
    let c = case(seed, n);
    let reference = [&c.reference[0][..], &c.reference[1][..]];
    let mut generated = select(&c.robot, Impl::Generated).unwrap();
    let mut generic = select(&c.robot, Impl::Generic).unwrap();
    assert_eq!(generated.kind(), "generated");
    // The generic default implementation is the sequential route, bit for bit.
    let (gf, gs) = (
        fused(generic.as_mut(), &c.state, reference, &c.gains),
        sequential(generic.as_mut(), &c.state, reference, &c.gains),
    );
    assert_eq!(gf, gs, "n = {n}: generic default differs from the sequential route");
    // The generated override: same errors, same numbers.
    let want = sequential(generated.as_mut(), &c.state, reference, &c.gains);
    let mut fresh = select(&c.robot, Impl::Generated).unwrap();
    let got = fused(fresh.as_mut(), &c.state, reference, &c.gains);
    match (&got, &want) {
        (Ok(got), Ok(want)) => {
            let mut gm = Generic::new(&c.robot).unwrap();
            let Ok(lrap) = gm.lrap_of_state(&c.state) else {
                return false;
            };
            let min_lrap = lrap.iter().fold(f64::INFINITY, |m, v| m.min(v.abs()));
            let min_cos = (0..n - 1).fold(1.0f64, |m, i| m.min((c.state[2 + i] - c.state[3 + i]).cos().abs()));
            let kappa = (1.0 / (min_lrap * min_cos)).max(1.0);
            let tol = 1e-12 * kappa * kappa;
            // The outputs that depend on u (u, a, (f, g), ζ̇) inherit its rounding, which is
            // absolute: the tracking law sums w_j (ref_j − cp_j) in a different order on the two
            // sides with gains up to ~1e5, and ζ̇^(2n−1) = e_n·u + θ̇_n ξ can be O(10) while
            // |u| is O(1e6). Allow K·eps·(|u| + Σ|w_j|·max(|ref_j|, |cp_j|))·κ² on those.
            let k = state_jet_len(n);
            let law: f64 = (0..k)
                .map(|j| {
                    c.gains[j].abs()
                        * (0..2)
                            .map(|a| c.reference[a][j].abs().max(want.cp[a][j].abs()))
                            .fold(0.0, f64::max)
                })
                .sum();
            let u_scale = want.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let u_slack = k as f64 * f64::EPSILON * (u_scale + law) * kappa * kappa;
            assert_close(got, want, tol, u_slack, &format!("n = {n}, seed {seed}"));
            if well_conditioned(&mut gm, &c.state) {
                let g = gs.as_ref().expect("generic agrees on well-conditioned states");
                assert_close(
                    got,
                    g,
                    1e-9,
                    u_slack,
                    &format!("n = {n}, seed {seed}, generated vs generic"),
                );
            }
            true
        }
        (Err(a), Err(b)) => {
            assert_eq!(
                format!("{a:?}"),
                format!("{b:?}"),
                "n = {n}, seed {seed}: different errors"
            );
            false
        }
        _ => panic!("n = {n}, seed {seed}: fused {got:?} vs sequential {want:?}"),
    }
}

#[test]
fn most_cases_are_compared() {
    for &n in generated::SHIPPED {
        let compared = (0..200).filter(|&s| check(s, n)).count();
        assert!(compared > 150, "n = {n}: only {compared} of 200 cases compared");
    }
}

#[test]
fn errors_match_the_sequential_route() {
    for &n in generated::SHIPPED {
        let c = case(7, n);
        for which in [Impl::Generated, Impl::Generic] {
            let mut m = select(&c.robot, which).unwrap();
            let reference = [&c.reference[0][..], &c.reference[1][..]];
            // A non-finite reference makes u non-finite: the controller's "u" error.
            let mut bad = c.reference[0].clone();
            bad[1] = f64::NAN;
            let got = fused(m.as_mut(), &c.state, [&bad, reference[1]], &c.gains);
            let want = sequential(m.as_mut(), &c.state, [&bad, reference[1]], &c.gains);
            assert!(
                matches!(got, Err(XynrError::Input(InputError::NonFinite { what: "u", .. }))),
                "n = {n}: {got:?}"
            );
            // (Debug text: the error carries the NaN, and NaN != NaN.)
            assert_eq!(format!("{:?}", got.unwrap_err()), format!("{:?}", want.unwrap_err()));
            // A non-finite state and a singular state: the reverse map's errors.
            let mut st = c.state.clone();
            st[0] = f64::INFINITY;
            assert_eq!(
                fused(m.as_mut(), &st, reference, &c.gains).unwrap_err(),
                sequential(m.as_mut(), &st, reference, &c.gains).unwrap_err()
            );
            let mut st = c.state.clone();
            st[2 * n + 4] = 0.0;
            assert_eq!(
                fused(m.as_mut(), &st, reference, &c.gains).unwrap_err(),
                sequential(m.as_mut(), &st, reference, &c.gains).unwrap_err()
            );
            // Wrong lengths.
            assert!(matches!(
                fused(m.as_mut(), &c.state, [&c.reference[0][1..], reference[1]], &c.gains),
                Err(XynrError::Input(InputError::WrongLength { what: "reference", .. }))
            ));
            assert!(matches!(
                fused(m.as_mut(), &c.state, reference, &c.gains[1..]),
                Err(XynrError::Input(InputError::WrongLength { what: "gains", .. }))
            ));
            let mut out = TrackStep::new(n + 1);
            assert!(m.track_step_into(&c.state, reference, &c.gains, &mut out).is_err());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]
    #[test]
    fn fused_equals_sequential(seed in any::<u64>(), n in prop::sample::select(generated::SHIPPED)) { check(seed, n); }
}
