//! The generated straight-line modules equal the generic implementation on random robots and
//! states: for every module `generated::for_each_module!` lists, 1000 proptest cases, each a
//! fresh random robot with a random CP jet, branch signs, extended state and input u, through
//! all six functions, raw (the module's own functions) and through `Generated<M>` (which must
//! return exactly what the raw function wrote). Where the generic implementation reports a
//! singularity, the generated code reports the same one (variant and link) from its in-line guards.
//!
//! Tolerance: 1e-10 relative (|a − b| ≤ 1e-10·max(1, |a|, |b|), `approx::relative_eq!` with
//! epsilon = max_relative = 1e-10; angles compared modulo 2π) on well-conditioned inputs, widened
//! to 1e-10·κ² near singularities, with κ = 1 / (min_i |ζ_i^(0)| · min_i |pivot_i|) when that
//! exceeds 1 (the flat map: κ = 1 / min_i |ζ_i^(0)|). Why: both sides run the same Taylor
//! recurrences (ALGORITHM.md) in a different operation order: the generator folds coefficients
//! such as j/k and 1/k! into constants, collects like terms, keeps shared reciprocals, and solves
//! for θ̈_1 through ∂ξ_n^(2n)/∂θ_{1,2} instead of an explicit product of slopes. Each reordering
//! costs ~1e-16 relative; the maps chain O(n·K) of them and divide by the LRAP accelerations and
//! the pivots to high powers, so rounding grows like a power of κ (measured: up to ~1e-9 for
//! n = 4 at κ ≈ 160). Any algebraic difference shows up at 1e-3 or worse, far above either
//! tolerance. Cases at (or numerically at) a singularity, κ > 1e3, are not compared value by
//! value: there only the errors are compared.

mod common;
use approx::relative_eq;
use common::*;
use generated::{Arr, ControllerBuf, FlatMapBuf, Guard, Module, TrackBuf};
use proptest::prelude::*;
use rand::Rng;
use runtime::maps::TrackStep;
use runtime::maps::{FlatMaps, Generated};
use runtime::MapError;
use runtime::{ControlOutput, FlatOutput, Generic, Robot, XynrError};

const TOL: f64 = 1e-10;

fn near(a: f64, b: f64, tol: f64, what: &str) {
    assert!(
        relative_eq!(a, b, epsilon = tol, max_relative = tol),
        "{what}: generated {a} vs generic {b} (diff {:e})",
        (a - b).abs()
    );
}

/// The generic controller's own rounding noise at `state`: the largest change of any output
/// (a, frame_acc, ζ̇, f, g) when every state component moves by a few ulps (four perturbations).
/// Where the recurrences cancel terms of size (2n)! (n ≥ 5), a result can be rounded to 2^-10
/// or coarser (seen: frame_acc = 0.4072265625 against the generated 0.40510); the two
/// implementations can then only agree to that noise, which this measures instead of guessing.
/// For well-conditioned states it is ~1e-15 and leaves the 1e-10 tolerance as it is.
fn controller_noise(gm: &mut Generic, state: &[f64], u: [f64; 2], want: &ControlOutput) -> f64 {
    let (f0, g0) = (gm.f(state), gm.g(state, u));
    let mut spread = 0.0f64;
    for k in 1..=4 {
        let eps = 4.0 * k as f64 * f64::EPSILON * if k % 2 == 0 { 1.0 } else { -1.0 };
        let moved: Vec<f64> = state
            .iter()
            .enumerate()
            .map(|(i, v)| v * (1.0 + if i % 2 == 0 { eps } else { -eps }))
            .collect();
        let mut out = ControlOutput::new(want.zeta_dot.len() / 2);
        if gm.controller_into(&moved, u, &mut out).is_err() {
            return f64::INFINITY;
        }
        let pairs = out
            .a
            .iter()
            .zip(&want.a)
            .chain(out.frame_acc.iter().zip(&want.frame_acc))
            .chain(out.zeta_dot.iter().zip(&want.zeta_dot));
        spread = pairs.fold(spread, |m, (x, y)| m.max((x - y).abs()));
        if let (Ok(f), Ok(f1)) = (&f0, gm.f(&moved)) {
            spread = spread.max((f - f1).abs());
        }
        if let (Ok(g), Ok(g1)) = (&g0, gm.g(&moved, u)) {
            spread = spread.max((g - g1).abs());
        }
    }
    spread
}

/// |a − b| within `tol` relative (as [`near`]) plus `noise` absolute.
fn near_noisy(a: f64, b: f64, tol: f64, noise: f64, what: &str) {
    assert!(
        (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs()) + noise,
        "{what}: generated {a} vs generic {b} (diff {:e}, measured noise {noise:e})",
        (a - b).abs()
    );
}

fn near_all_noisy(a: &[f64], b: &[f64], tol: f64, noise: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        near_noisy(*x, *y, tol, noise, &format!("{what}[{k}]"));
    }
}

fn near_all(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        near(*x, *y, tol, &format!("{what}[{k}]"));
    }
}

fn near_angle(a: f64, b: f64, tol: f64, what: &str) {
    assert!(
        angle_diff(a, b).abs() <= tol * (1.0 + a.abs()),
        "{what}: generated {a} vs generic {b}"
    );
}

/// The generated error is the generic one: same variant and link, the value to 1e-6 relative
/// (both are tiny near a singularity and computed in a different order).
fn same_error(got: &XynrError, want: &XynrError, what: &str) {
    let ok = match (got, want) {
        (
            XynrError::Map(MapError::LrapSingular { link: a, value: x }),
            XynrError::Map(MapError::LrapSingular { link: b, value: y }),
        )
        | (
            XynrError::Map(MapError::OrthogonalLinks { link: a, cos: x }),
            XynrError::Map(MapError::OrthogonalLinks { link: b, cos: y }),
        ) => a == b && relative_eq!(*x, *y, epsilon = 1e-12, max_relative = 1e-6),
        (a, b) => a == b,
    };
    assert!(ok, "{what}: generated {got:?} vs generic {want:?}");
}

fn guard_error(g: Guard) -> XynrError {
    match g {
        Guard::Lrap { link, value } => MapError::LrapSingular { link, value }.into(),
        Guard::Orthogonal { link, cos } => MapError::OrthogonalLinks { link, cos }.into(),
        Guard::Overflow => MapError::Overflow { what: "flat map" }.into(),
    }
}

fn params<M: Module>(robot: &Robot) -> M::Params {
    *Generated::<M>::new(robot).expect("valid robot").params()
}

fn arr<A: Arr>(v: &[f64]) -> A {
    *A::from_ref(v).expect("length")
}

/// Compares one random case for module M; returns whether the flat map and the controller were
/// compared value by value.
/// (2n)!/8! for n ≥ 5, else 1 (see the module docs).
fn factorial_growth(n: usize) -> f64 {
    (9..=2 * n).map(|k| k as f64).product::<f64>().max(1.0)
}

fn check<M: Module>(seed: u64) -> (bool, bool) {
    let n = M::N;
    let mut r = rng(seed);
    let g0 = if r.gen_bool(0.5) { 0.0 } else { 9.81 };
    let robot: Robot = random_robot(&mut r, n, g0);
    let mut gm = Generic::new(&robot).unwrap();
    let mut wrapped = Generated::<M>::new(&robot).unwrap();
    let p = params::<M>(&robot);

    // Flat map.
    let (cx, cy) = random_jet(&mut r, n, g0);
    let sigma: Vec<f64> = (0..n).map(|_| if r.gen_bool(0.3) { -1.0 } else { 1.0 }).collect();
    let mut want = FlatOutput::new(n);
    let generic = gm.flat_map_into(&sigma, &cx, &cy, &mut want);
    let mut raw = FlatMapBuf::<M>::default();
    let raw_res = M::flat_map(&p, &arr(&sigma), &arr(&cx), &arr(&cy), raw.out());
    let mut through = FlatOutput::new(n);
    let wrapped_res = wrapped.flat_map_into(&sigma, &cx, &cy, &mut through);
    let flat_ok = generic.is_ok();
    match (&generic, raw_res) {
        (Ok(()), Ok(())) => {
            // The wrapper returns exactly what the raw function wrote.
            assert_eq!(wrapped_res, Ok(()));
            assert_eq!(through.q, raw.q.as_ref());
            assert_eq!(through.zeta, raw.zeta.as_ref());
            assert_eq!(through.lrap, raw.lrap.as_ref());
            // The flat map divides by every |A_i|; scale the tolerance by its conditioning.
            let kappa = want.lrap.iter().fold(1.0f64, |c, z| c.max(1.0 / z.abs()));
            let tol = TOL * kappa * kappa;
            for k in 0..n + 2 {
                if k >= 2 {
                    near_angle(raw.q.as_ref()[k], want.q[k], tol, "flat_map q");
                } else {
                    near(raw.q.as_ref()[k], want.q[k], tol, "flat_map q");
                }
            }
            near_all(raw.qd.as_ref(), &want.qd, tol, "flat_map qd");
            near_all(&raw.base_acc, &want.base_acc, tol, "flat_map base_acc");
            near_all(&raw.a, &want.a, tol, "flat_map a");
            near_all(&raw.frame_acc, &want.frame_acc, tol, "flat_map frame_acc");
            near_all(raw.thdd.as_ref(), &want.thdd, tol, "flat_map thdd");
            near_all(raw.lrap.as_ref(), &want.lrap, tol, "flat_map lrap");
            near_all(raw.zeta.as_ref(), &want.zeta, tol, "flat_map zeta");
            near_all(raw.xi.as_ref(), &want.xi, tol, "flat_map xi");
        }
        (Err(e), Err(g)) => {
            same_error(&guard_error(g), e, "flat_map");
            same_error(&wrapped_res.unwrap_err(), e, "flat_map (wrapper)");
        }
        (g, r) => panic!("flat_map: generic {g:?} vs generated {r:?}"),
    }

    // State-based functions.
    let state = near_singular_state(&mut r, n);
    let st: M::State = arr(&state);
    let u = [r.gen_range(-2.0..2.0), r.gen_range(-2.0..2.0)];
    let k0 = 2 * n + 2;
    let reference: [Vec<f64>; 2] = std::array::from_fn(|_| (0..k0 + 1).map(|_| r.gen_range(-1.0..1.0)).collect());
    let gains: Vec<f64> = (0..k0).map(|_| r.gen_range(0.0..3.0)).collect();
    let refs = [&reference[0][..], &reference[1][..]];

    let generic = gm.lrap_of_state(&state);
    let min_pivot = (0..n - 1)
        .map(|i| ((robot.lambda(i, i + 1) - robot.l()[i + 1]) * (state[2 + i] - state[3 + i]).cos()).abs())
        .fold(1.0f64, f64::min);
    let kappa = match &generic {
        Ok(lrap) => 1.0 / (lrap.iter().fold(f64::INFINITY, |m, v| m.min(v.abs())) * min_pivot),
        Err(_) => f64::INFINITY,
    };
    let compare = kappa.is_finite() && kappa <= 1e3;
    let tol = TOL * kappa.max(1.0).powi(2) * factorial_growth(n);

    let want = gm.state_to_flat(&state);
    let (mut gx, mut gy) = (M::StateJet::zeroed(), M::StateJet::zeroed());
    match (want, M::state_to_flat(&p, &st, &mut gx, &mut gy)) {
        (Ok((bx, by)), Ok(())) => {
            if compare {
                near_all(gx.as_ref(), &bx, tol, "state_to_flat cx");
                near_all(gy.as_ref(), &by, tol, "state_to_flat cy");
            }
        }
        (Err(e), Err(g)) => same_error(&guard_error(g), &e, "state_to_flat"),
        (w, g) => panic!("state_to_flat: generic {w:?} vs generated {g:?}"),
    }

    let mut want = ControlOutput::new(n);
    let generic = gm.controller_into(&state, u, &mut want);
    let mut raw = ControllerBuf::<M>::default();
    let raw_res = M::controller(&p, &st, &u, raw.out());
    let mut through = ControlOutput::new(n);
    let wrapped_res = wrapped.controller_into(&state, u, &mut through);
    let ctl_ok = generic.is_ok() && compare;
    match (&generic, raw_res) {
        (Ok(()), Ok(())) => {
            assert_eq!(wrapped_res, Ok(()));
            assert_eq!(
                (through.a, through.frame_acc, &through.zeta_dot[..]),
                (raw.a, raw.frame_acc, raw.zeta_dot.as_ref())
            );
            if compare {
                // 10× the measured spread: four perturbations see most, not all, of the noise.
                let noise = 10.0 * controller_noise(&mut gm, &state, u, &want);
                near_all_noisy(&raw.a, &want.a, tol, noise, "controller a");
                near_all_noisy(&raw.frame_acc, &want.frame_acc, tol, noise, "controller frame_acc");
                near_all_noisy(raw.zeta_dot.as_ref(), &want.zeta_dot, tol, noise, "controller zeta_dot");
                near_noisy(M::f(&p, &st).unwrap(), gm.f(&state).unwrap(), tol, noise, "f");
                near_noisy(M::g(&p, &st, &u).unwrap(), gm.g(&state, u).unwrap(), tol, noise, "g");
                assert_eq!(wrapped.f(&state), M::f(&p, &st).map_err(guard_error));
                assert_eq!(wrapped.g(&state, u), M::g(&p, &st, &u).map_err(guard_error));
            }
        }
        (Err(e), Err(g)) => {
            same_error(&guard_error(g), e, "controller");
            same_error(&wrapped_res.unwrap_err(), e, "controller (wrapper)");
            same_error(
                &guard_error(M::f(&p, &st).unwrap_err()),
                &gm.f(&state).unwrap_err(),
                "f",
            );
            same_error(
                &guard_error(M::g(&p, &st, &u).unwrap_err()),
                &gm.g(&state, u).unwrap_err(),
                "g",
            );
        }
        (w, g) => panic!("controller: generic {w:?} vs generated {g:?}"),
    }

    // The fused closed-loop step against the generic sequential route.
    let mut want = TrackStep::new(n);
    let generic = gm.track_step_into(&state, refs, &gains, &mut want);
    let mut raw = TrackBuf::<M>::default();
    let raw_res = M::track_step(
        &p,
        &st,
        [&arr(&reference[0]), &arr(&reference[1])],
        &arr(&gains),
        raw.out(),
    );
    let mut through = TrackStep::new(n);
    let wrapped_res = wrapped.track_step_into(&state, refs, &gains, &mut through);
    match (&generic, raw_res) {
        (Ok(()), Ok(())) => {
            assert_eq!(wrapped_res, Ok(()));
            assert_eq!(
                (&through.cp[0][..], &through.cp[1][..], through.u, &through.zeta_dot[..]),
                (raw.cp[0].as_ref(), raw.cp[1].as_ref(), raw.u, raw.zeta_dot.as_ref())
            );
            if compare {
                near_all(raw.cp[0].as_ref(), &want.cp[0], tol, "track_step cx");
                near_all(raw.cp[1].as_ref(), &want.cp[1], tol, "track_step cy");
            }
        }
        (Err(e), Err(g)) => {
            same_error(&guard_error(g), e, "track_step");
            same_error(&wrapped_res.unwrap_err(), e, "track_step (wrapper)");
        }
        (w, g) => panic!("track_step: generic {w:?} vs generated {g:?}"),
    }
    (flat_ok, ctl_ok)
}

/// Exact singularities: the emitted guards report the generic implementation's error, in its
/// order (orthogonal links before ζ_n^(0)), for every state-based function and the flat map.
fn singular_inputs_give_the_generic_errors<M: Module>() {
    let n = M::N;
    let mut r = rng(11);
    let robot = random_robot(&mut r, n, 9.81);
    let mut gm = Generic::new(&robot).unwrap();
    let mut gen = Generated::<M>::new(&robot).unwrap();
    let base = random_state(&mut r, n);
    let mut cases = Vec::new();
    let mut s = base.clone();
    s[2 * n + 4] = 0.0;
    cases.push(s.clone());
    if n >= 2 {
        let mut o = base.clone();
        o[3] = o[2] + std::f64::consts::FRAC_PI_2;
        cases.push(o.clone());
        o[2 * n + 4] = 0.0;
        cases.push(o);
    }
    let u = [0.3, -0.1];
    for s in &cases {
        let want = gm.controller(s, u).unwrap_err();
        let mut out = ControlOutput::new(n);
        same_error(&gen.controller_into(s, u, &mut out).unwrap_err(), &want, "controller");
        same_error(&gen.f(s).unwrap_err(), &gm.f(s).unwrap_err(), "f");
        same_error(&gen.g(s, u).unwrap_err(), &gm.g(s, u).unwrap_err(), "g");
        let (mut a, mut b) = (vec![0.0; 2 * n + 2], vec![0.0; 2 * n + 2]);
        same_error(
            &gen.state_to_flat_into(s, &mut a, &mut b).unwrap_err(),
            &gm.state_to_flat(s).unwrap_err(),
            "state_to_flat",
        );
        let refs = vec![0.0; 2 * n + 3];
        let gains = vec![1.0; 2 * n + 2];
        let mut t = TrackStep::new(n);
        let mut t2 = TrackStep::new(n);
        same_error(
            &gen.track_step_into(s, [&refs, &refs], &gains, &mut t).unwrap_err(),
            &gm.track_step_into(s, [&refs, &refs], &gains, &mut t2).unwrap_err(),
            "track_step",
        );
        if n >= 2 && (s[3] - s[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-15 {
            assert!(
                matches!(want, XynrError::Map(MapError::OrthogonalLinks { link: 1, .. })),
                "{want:?}"
            );
        } else {
            assert!(
                matches!(want, XynrError::Map(MapError::LrapSingular { link, .. }) if link == n),
                "{want:?}"
            );
        }
    }
    // A_n = CP'' + g = 0 with every higher derivative zero: the outermost LRAP vanishes.
    let mut cx = vec![0.0; 2 * n + 3];
    let mut cy = vec![0.0; 2 * n + 3];
    cx[0] = 1.0;
    cy[0] = 2.0;
    cy[2] = -robot.g0();
    let sigma = vec![1.0; n];
    let (mut a, mut b) = (FlatOutput::new(n), FlatOutput::new(n));
    let want = gm.flat_map_into(&sigma, &cx, &cy, &mut a).unwrap_err();
    assert!(
        matches!(want, XynrError::Map(MapError::LrapSingular { link, .. }) if link == n),
        "{want:?}"
    );
    same_error(
        &gen.flat_map_into(&sigma, &cx, &cy, &mut b).unwrap_err(),
        &want,
        "flat_map",
    );
}

/// One test module per emitted module, expanded from the registry: a new n is compared as
/// soon as `codegen` emits it.
macro_rules! compare_module {
    ($n:literal, $m:ident, $t:ty) => {
        mod $m {
            use super::*;

            /// Most random cases are compared, not skipped as singular.
            #[test]
            fn most_cases_are_compared() {
                let (mut flat, mut ctl) = (0, 0);
                for seed in 0..200 {
                    let (a, b) = check::<$t>(seed);
                    flat += a as usize;
                    ctl += b as usize;
                }
                assert!(
                    flat > 150 && ctl > 100,
                    "n = {}: only {flat} flat maps and {ctl} controllers of 200 compared",
                    $n
                );
            }

            #[test]
            fn singular_inputs_give_the_generic_errors() {
                super::singular_inputs_give_the_generic_errors::<$t>();
            }

            proptest! {
                #![proptest_config(ProptestConfig::with_cases(1000))]
                #[test]
                fn generated_equals_generic(seed in any::<u64>()) { check::<$t>(seed); }
            }
        }
    };
}
generated::for_each_module!(compare_module);

/// The registry lists exactly the shipped modules, so the tests above cover all of them.
#[test]
fn the_registry_lists_every_shipped_module() {
    let mut ns: Vec<usize> = Vec::new();
    macro_rules! push {
        ($n:literal, $m:ident, $t:ty) => {
            assert_eq!(<$t as Module>::N, $n);
            ns.push($n);
        };
    }
    generated::for_each_module!(push);
    assert_eq!(ns, generated::SHIPPED);
}
