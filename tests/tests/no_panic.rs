//! The library API's promise: no public function of `runtime` or of the generated wrappers
//! panics on finite input of the right shape, and every `Ok` carries only finite numbers.
//!
//! Property tests over random finite inputs: ordinary magnitudes, extremes (±1e300, ±1e-300,
//! ±f64::MAX, subnormals, ±0) and values next to the singularities the maps guard (ζ_n^(0) ≈ 0,
//! adjacent links at right angles, A_n = CP'' + g ≈ 0, stretched or folded arms). A panic fails
//! the case (proptest catches it and shrinks the input); so does a NaN or infinity in an `Ok`.
//!
//! No input class is skipped for a defect: the assertion is simply "Ok ⇒ every number finite" (an
//! `Err` is always acceptable, and its message must render). There are no known open defects; a new
//! one would be skipped as narrowly as the public API allows under an `// OPEN:` comment naming the
//! function. (Only the closed-loop tests limit their inputs, to runs that are cheap to simulate.)
//!
//! The `regression_*` tests at the end pin the 14 defects these properties found, by their original
//! inputs (fixed in commit 80969e7): non-finite numbers that used to come back inside an `Ok` from
//! Robot::new (geometry, also via Scenario::parse), ChainPlant::new and mass_matrix (constants and
//! angle differences), joint_positions, Generic::lrap_of_state / lrap_vector, the frame
//! acceleration of flat_map_into and controller_into / f / g (generic and generated),
//! gains_from_poles, Plan::new (huge boundary values, duration 1e-300) and the Base kinematics
//! (jacobian, jacobian_dot, forward_velocity / forward_acceleration, inverse / inverse_near); the
//! panics of jet::div_into on empty jets and of Generic::flat_map_into on a too-small FlatOutput
//! (now WrongLength); Summary::initial_error = NaN from app::run when no sample ran; and the
//! practical hang of a huge duration/dt ratio (now a sim.dt error past 1e8 steps, from both
//! Scenario::parse and simulate::track).
//!
//! Runs use a fixed seed; PROPTEST_RNG_SEED=random and NO_PANIC_SCALE explore further.

// `!(x < bound)` is meant: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use generated::{Arr, ControllerBuf, FlatMapBuf, Module, TrackBuf};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestCaseError};
use runtime::app;
use runtime::app::resolve;
use runtime::app::{PlanDuration, Scenario};
use runtime::maps::jet;
use runtime::maps::{flat_jet_len, state_jet_len, state_len, ControlOutput, FlatOutput, TrackStep};
use runtime::maps::{select, shipped, Impl};
use runtime::model::ChainPlant;
use runtime::model::{cartesian_force, joint_torques, CartesianForce};
use runtime::model::{ArmDynamics, ArmInertia, ArmLink};
use runtime::model::{Base, BaseKind, Elbow};
use runtime::plan::Plan;
use runtime::sim::gains_from_poles;
use runtime::sim::Rk4;
use runtime::sim::{track, Sample, StopLimits, TrackConfig, MAX_STEPS};
use runtime::InputError;
use runtime::{Generic, PassiveLink, Robot, XynrError};
use std::f64::consts::{FRAC_PI_2, PI};
use xynr_tests::dopri5::{Dopri5, Dopri5Options};

/// The shipped scenario whose mutations feed `Scenario::parse` and `app::run`.
const SCENARIO: &str = include_str!("../../scenarios/paper-tracking-no-gravity.toml");

type TestResult = Result<(), TestCaseError>;
/// (n, links, g0, plan start, plan goal).
type PlanCase = (usize, Vec<PassiveLink>, f64, Vec<f64>, Vec<f64>);
/// (kind, origin, q, q̇, q̈, p, ṗ, p̈, previous q).
type BaseCase = (
    BaseKind,
    [f64; 2],
    [f64; 2],
    [f64; 2],
    [f64; 2],
    [f64; 2],
    [f64; 2],
    [f64; 2],
    Option<[f64; 2]>,
);

/// Every case count below is multiplied by this: the whole file then runs in about 30 s of CPU
/// (15 s on two cores) at the test profile's opt-level 2. NO_PANIC_SCALE overrides it, e.g. 100
/// with PROPTEST_RNG_SEED=random for a long exploratory run.
const SCALE: u32 = 20;

fn scale() -> u32 {
    std::env::var("NO_PANIC_SCALE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(SCALE)
}

fn cfg(cases: u32) -> ProptestConfig {
    let cases = cases * scale();
    // No regression files (the suite must not write into the source tree) and a fixed seed, so
    // CI runs the same cases every time; PROPTEST_RNG_SEED=random explores new ones.
    let seed = match std::env::var("PROPTEST_RNG_SEED").as_deref() {
        Ok("random") => RngSeed::Random,
        Ok(v) => RngSeed::Fixed(v.parse().unwrap_or(7)),
        Err(_) => RngSeed::Fixed(7),
    };
    ProptestConfig {
        cases,
        failure_persistence: None,
        rng_seed: seed,
        ..ProptestConfig::default()
    }
}

// ------------------------------------------------------------------ value strategies

/// Extreme and edge values every numeric input should survive.
const SPECIAL: [f64; 24] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    1e-300,
    -1e-300,
    1e300,
    -1e300,
    1e154,
    -1e154,
    1e-154,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    -f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    1e-9,
    -1e-9,
    FRAC_PI_2,
    -FRAC_PI_2,
    PI,
    -PI,
    1e-12,
];

/// Offsets put next to a singularity (the guards use thresholds of 1e-9).
const EPS: [f64; 14] = [
    0.0,
    -0.0,
    5e-324,
    1e-300,
    -1e-300,
    1e-12,
    -1e-12,
    1e-9,
    -1e-9,
    1.0000001e-9,
    1e-6,
    -1e-6,
    1e-3,
    -1e-3,
];

fn special() -> BoxedStrategy<f64> {
    prop::sample::select(SPECIAL.to_vec()).boxed()
}

fn eps() -> BoxedStrategy<f64> {
    prop::sample::select(EPS.to_vec()).boxed()
}

/// ±m·10^e, e in -300..=300: log-uniform over the whole normal range.
fn log_any() -> BoxedStrategy<f64> {
    (any::<bool>(), -300i32..=300, 1.0f64..10.0)
        .prop_map(|(neg, e, m)| {
            let v = m * 10f64.powi(e);
            if neg {
                -v
            } else {
                v
            }
        })
        .boxed()
}

/// Any finite number, weighted towards extremes.
fn finite() -> BoxedStrategy<f64> {
    prop_oneof![2 => special(), 3 => log_any(), 3 => -10.0f64..10.0].boxed()
}

/// Mostly positive numbers of any magnitude.
fn positive() -> BoxedStrategy<f64> {
    prop_oneof![1 => special().prop_map(f64::abs), 3 => log_any().prop_map(f64::abs), 3 => 1e-3f64..10.0].boxed()
}

fn pair(s: BoxedStrategy<f64>) -> BoxedStrategy<[f64; 2]> {
    (s.clone(), s).prop_map(|(a, b)| [a, b]).boxed()
}

/// Values of ordinary size with a few entries replaced by arbitrary finite ones.
fn mostly_sane(len: usize, lo: f64, hi: f64) -> BoxedStrategy<Vec<f64>> {
    (
        prop::collection::vec(lo..hi, len),
        prop::collection::vec((0..len.max(1), finite()), 0..3),
    )
        .prop_map(move |(mut v, ov)| {
            for (k, x) in ov {
                if k < v.len() {
                    v[k] = x;
                }
            }
            v
        })
        .boxed()
}

fn gravity() -> BoxedStrategy<f64> {
    prop_oneof![2 => Just(0.0), 2 => Just(9.81), 2 => -20.0f64..20.0, 1 => finite()].boxed()
}

// ------------------------------------------------------------------ robots

/// Any link data, valid or not (Robot::new must reject the invalid ones with an error).
fn any_link() -> BoxedStrategy<PassiveLink> {
    let val = || prop_oneof![4 => positive(), 1 => finite()].boxed();
    (val(), val(), val(), 0u8..4, val())
        .prop_map(|(mass, com, inertia, mode, s)| {
            let mut link = PassiveLink {
                mass,
                com,
                inertia,
                spacing: None,
            };
            link.spacing = match mode {
                0 => None,
                // on the hinge (the percussion distance), so the hinge check passes
                1 => Some(link.percussion_distance()),
                _ => Some(s),
            };
            link
        })
        .boxed()
}

/// Physically plausible links (hinged at the centre of percussion), sometimes extreme.
fn link() -> BoxedStrategy<PassiveLink> {
    let plain = (0.1f64..5.0, 0.05f64..2.0, 0.05f64..2.0, any::<bool>())
        .prop_map(|(mass, com, k, given)| {
            let mut link = PassiveLink {
                mass,
                com,
                inertia: mass * com * com * k,
                spacing: None,
            };
            if given {
                link.spacing = Some(link.percussion_distance());
            }
            link
        })
        .boxed();
    let extreme = (positive(), positive(), positive()).prop_map(|(mass, com, inertia)| PassiveLink {
        mass,
        com,
        inertia,
        spacing: None,
    });
    prop_oneof![8 => plain, 1 => extreme].boxed()
}

fn links(n: usize) -> BoxedStrategy<Vec<PassiveLink>> {
    prop::collection::vec(link(), n).boxed()
}

/// Every derived number of a robot is finite.
fn robot_finite(r: &Robot) -> bool {
    let n = r.n();
    r.g0().is_finite()
        && r.l().iter().all(|v| v.is_finite())
        && (0..n).all(|i| (0..n).all(|j| r.lambda(i, j).is_finite()))
}

/// A robot for the downstream tests, or None when the data is invalid (an `Ok` robot must have
/// finite geometry; `robot_new` checks that property on its own).
fn build_robot(links: Vec<PassiveLink>, g0: f64) -> Option<Robot> {
    let r = Robot::new(links, g0).ok()?;
    assert!(
        robot_finite(&r),
        "Robot::new: non-finite geometry in an Ok: l = {:?}",
        r.l()
    );
    Some(r)
}

// ------------------------------------------------------------------ states and jets

/// An extended state (length 4n+4), often next to a singularity, sometimes wholly random.
fn state(n: usize) -> BoxedStrategy<Vec<f64>> {
    let len = state_len(n);
    let near = (mostly_sane(len, -3.0, 3.0), 0u8..5, 0..n.max(1), eps())
        .prop_map(move |(mut s, mode, i, e)| {
            match mode {
                // adjacent links i, i+1 at (nearly) right angles
                0 if n >= 2 => {
                    let i = i.min(n - 2);
                    s[3 + i] = s[2 + i] + FRAC_PI_2 + e;
                }
                // ζ_n^(0) (nearly) zero
                1 => s[2 * n + 4] = e,
                // both at once
                2 if n >= 2 => {
                    s[3] = s[2] - FRAC_PI_2 + e;
                    s[2 * n + 4] = -e;
                }
                _ => {}
            }
            s
        })
        .boxed();
    prop_oneof![4 => near, 1 => prop::collection::vec(finite(), len)].boxed()
}

/// A CP_n jet (orders 0..=2n+2), often with A_n = CP'' + (0, g0) next to zero.
fn jet_near(n: usize, g0: f64) -> BoxedStrategy<(Vec<f64>, Vec<f64>)> {
    let len = flat_jet_len(n);
    let near = (
        mostly_sane(len, -2.0, 2.0),
        mostly_sane(len, -2.0, 2.0),
        any::<bool>(),
        eps(),
        eps(),
    )
        .prop_map(move |(mut cx, mut cy, singular, ex, ey)| {
            if singular {
                cx[2] = ex;
                cy[2] = ey - g0;
            }
            (cx, cy)
        })
        .boxed();
    prop_oneof![4 => near, 1 => (prop::collection::vec(finite(), len), prop::collection::vec(finite(), len))].boxed()
}

fn sigma(n: usize) -> BoxedStrategy<Vec<f64>> {
    prop::collection::vec(prop_oneof![3 => Just(1.0), 3 => Just(-1.0), 1 => finite()], n).boxed()
}

fn which_impl() -> BoxedStrategy<Impl> {
    prop::sample::select(vec![Impl::Generated, Impl::Generic, Impl::Auto]).boxed()
}

/// Everything the map tests need, for n = 1..=6 (every shipped module).
#[derive(Debug, Clone)]
struct MapCase {
    n: usize,
    links: Vec<PassiveLink>,
    g0: f64,
    state: Vec<f64>,
    cx: Vec<f64>,
    cy: Vec<f64>,
    sigma: Vec<f64>,
    u: [f64; 2],
    link: usize,
}

fn map_case() -> BoxedStrategy<MapCase> {
    (1usize..=6, gravity())
        .prop_flat_map(|(n, g0)| {
            (links(n), state(n), jet_near(n, g0), sigma(n), pair(finite()), 0..n + 1).prop_map(
                move |(links, state, (cx, cy), sigma, u, link)| MapCase {
                    n,
                    links,
                    g0,
                    state,
                    cx,
                    cy,
                    sigma,
                    u,
                    link,
                },
            )
        })
        .boxed()
}

// ------------------------------------------------------------------ checks

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn check(what: &str, v: &[f64]) -> TestResult {
    prop_assert!(all_finite(v), "{what}: non-finite number in an Ok: {v:?}");
    Ok(())
}

/// The error's message (of any layer) must render (Display must not panic either) and say something.
fn check_err(e: &dyn std::error::Error) -> TestResult {
    prop_assert!(!e.to_string().is_empty());
    Ok(())
}

fn check_flat(what: &str, o: &FlatOutput) -> TestResult {
    check(&format!("{what}.q"), &o.q)?;
    check(&format!("{what}.qd"), &o.qd)?;
    check(&format!("{what}.base_acc"), &o.base_acc)?;
    check(&format!("{what}.a"), &o.a)?;
    check(&format!("{what}.frame_acc"), &o.frame_acc)?;
    check(&format!("{what}.thdd"), &o.thdd)?;
    check(&format!("{what}.zeta"), &o.zeta)?;
    check(&format!("{what}.xi"), &o.xi)?;
    check(&format!("{what}.lrap"), &o.lrap)
}

fn check_control(what: &str, o: &ControlOutput) -> TestResult {
    check(&format!("{what}.a"), &o.a)?;
    check(&format!("{what}.frame_acc"), &o.frame_acc)?;
    check(&format!("{what}.zeta_dot"), &o.zeta_dot)
}

/// Checks an `Ok` with `f`, or that the error displays.
fn ok_or_err<T>(r: runtime::Result<T>, f: impl FnOnce(T) -> TestResult) -> TestResult {
    match r {
        Ok(v) => f(v),
        Err(e) => check_err(&e),
    }
}

// ================================================================== Robot

proptest! {
    #![proptest_config(cfg(3000))]

    #[test]
    fn robot_new(links in prop::collection::vec(any_link(), 0..6), g0 in finite(), g1 in finite()) {
        match Robot::new(links.clone(), g0) {
            Ok(r) => {
                prop_assert_eq!(r.n(), links.len());
                prop_assert!(robot_finite(&r), "Robot::new: non-finite geometry in an Ok: l = {:?}", r.l());
                ok_or_err(r.with_gravity(g1).map_err(Into::into), |r2| {
                    prop_assert!(robot_finite(&r2));
                    Ok(())
                })?;
            }
            Err(e) => check_err(&e)?,
        }
    }
}

// ================================================================== Generic maps

/// One property per function, so a defect in one does not hide the others.
macro_rules! map_test {
    ($name:ident, $cases:expr, |$c:ident, $robot:ident| $body:block) => {
        proptest! {
            #![proptest_config(cfg($cases))]
            #[test]
            fn $name($c in map_case()) {
                let Some($robot) = build_robot($c.links.clone(), $c.g0) else { return Ok(()) };
                $body
            }
        }
    };
}

map_test!(generic_flat_map_into, 2000, |c, robot| {
    let Ok(mut gm) = Generic::new(&robot) else {
        return Ok(());
    };
    let mut out = FlatOutput::new(c.n);
    ok_or_err(gm.flat_map_into(&c.sigma, &c.cx, &c.cy, &mut out), |()| {
        check_flat("Generic::flat_map_into", &out)
    })?;
});

map_test!(generic_flat_map, 1000, |c, robot| {
    let Ok(mut gm) = Generic::new(&robot) else {
        return Ok(());
    };
    ok_or_err(gm.flat_map(&c.cx, &c.cy), |o| check_flat("Generic::flat_map", &o))?;
});

map_test!(generic_state_to_flat_into, 2000, |c, robot| {
    let Ok(mut gm) = Generic::new(&robot) else {
        return Ok(());
    };
    let len = state_jet_len(c.n);
    let (mut cx, mut cy) = (vec![0.0; len], vec![0.0; len]);
    ok_or_err(gm.state_to_flat_into(&c.state, &mut cx, &mut cy), |()| {
        check("Generic::state_to_flat_into cx", &cx)?;
        check("Generic::state_to_flat_into cy", &cy)
    })?;
    ok_or_err(gm.state_to_flat(&c.state), |(x, y)| {
        check("Generic::state_to_flat cx", &x)?;
        check("Generic::state_to_flat cy", &y)
    })?;
});

map_test!(generic_controller_into, 2000, |c, robot| {
    let Ok(mut gm) = Generic::new(&robot) else {
        return Ok(());
    };
    let mut out = ControlOutput::new(c.n);
    ok_or_err(gm.controller_into(&c.state, c.u, &mut out), |()| {
        check_control("Generic::controller_into", &out)
    })?;
    ok_or_err(gm.controller(&c.state, c.u), |o| {
        check_control("Generic::controller", &o)
    })?;
});

map_test!(generic_f, 2000, |c, robot| {
    let Ok(mut gm) = Generic::new(&robot) else {
        return Ok(());
    };
    ok_or_err(gm.f(&c.state), |v| check("Generic::f", &[v]))?;
});

map_test!(generic_g, 2000, |c, robot| {
    let Ok(mut gm) = Generic::new(&robot) else {
        return Ok(());
    };
    ok_or_err(gm.g(&c.state, c.u), |v| check("Generic::g", &[v]))?;
});

map_test!(generic_lrap_of_state, 2000, |c, robot| {
    let Ok(mut gm) = Generic::new(&robot) else {
        return Ok(());
    };
    ok_or_err(gm.lrap_of_state(&c.state), |v| check("Generic::lrap_of_state", &v))?;
});

map_test!(generic_lrap_vector, 2000, |c, robot| {
    let Ok(mut gm) = Generic::new(&robot) else {
        return Ok(());
    };
    ok_or_err(gm.lrap_vector(&c.sigma, &c.cx, &c.cy, c.link), |v| {
        check("Generic::lrap_vector", &v)
    })?;
});

// ================================================================== FlatMaps (generated wrappers)

/// Runs `$body` with the maps for every implementation choice (Generated is the point: n = 1..6
/// all have a generated module).
macro_rules! flatmaps_test {
    ($name:ident, $cases:expr, |$c:ident, $m:ident| $body:block) => {
        proptest! {
            #![proptest_config(cfg($cases))]
            #[test]
            fn $name($c in map_case(), which in which_impl()) {
                let Some(robot) = build_robot($c.links.clone(), $c.g0) else { return Ok(()) };
                let Ok(mut $m) = select(&robot, which) else { return Ok(()) };
                prop_assert_eq!($m.n(), $c.n);
                $body
            }
        }
    };
}

flatmaps_test!(flatmaps_flat_map_into, 2500, |c, m| {
    let mut out = FlatOutput::new(c.n);
    ok_or_err(m.flat_map_into(&c.sigma, &c.cx, &c.cy, &mut out), |()| {
        check_flat(m.kind(), &out)
    })?;
});

flatmaps_test!(flatmaps_state_to_flat_into, 2500, |c, m| {
    let len = state_jet_len(c.n);
    let (mut cx, mut cy) = (vec![0.0; len], vec![0.0; len]);
    ok_or_err(m.state_to_flat_into(&c.state, &mut cx, &mut cy), |()| {
        check("FlatMaps::state_to_flat_into cx", &cx)?;
        check("FlatMaps::state_to_flat_into cy", &cy)
    })?;
});

flatmaps_test!(flatmaps_controller_into, 2500, |c, m| {
    let mut out = ControlOutput::new(c.n);
    ok_or_err(m.controller_into(&c.state, c.u, &mut out), |()| {
        check_control("FlatMaps::controller_into", &out)
    })?;
});

flatmaps_test!(flatmaps_f, 2500, |c, m| {
    ok_or_err(m.f(&c.state), |v| check("FlatMaps::f", &[v]))?;
});

flatmaps_test!(flatmaps_g, 2500, |c, m| {
    ok_or_err(m.g(&c.state, c.u), |v| check("FlatMaps::g", &[v]))?;
});

flatmaps_test!(flatmaps_track_step_into, 2500, |c, m| {
    // the flat-map jets double as the reference (orders 0..=2n+2) and the gains (0..=2n+1)
    let mut out = TrackStep::new(c.n);
    let gains = &c.cx[..state_jet_len(c.n)];
    ok_or_err(m.track_step_into(&c.state, [&c.cx, &c.cy], gains, &mut out), |()| {
        check("FlatMaps::track_step_into cp x", &out.cp[0])?;
        check("FlatMaps::track_step_into cp y", &out.cp[1])?;
        check("FlatMaps::track_step_into u", &out.u)?;
        check("FlatMaps::track_step_into a", &out.a)?;
        check("FlatMaps::track_step_into frame_acc", &out.frame_acc)?;
        check("FlatMaps::track_step_into zeta_dot", &out.zeta_dot)
    })?;
});

proptest! {
    #![proptest_config(cfg(500))]

    /// Wrong lengths are errors, never panics or out-of-bounds reads (generated code has fixed-size arrays).
    #[test]
    fn flatmaps_wrong_shapes(n in 1usize..=7, which in which_impl(), len in 0usize..32, v in finite(), field in 0usize..6, delta in prop::sample::select(vec![-1isize, 1])) {
        let robot = Robot::new(vec![PassiveLink::rod(1.0, 1.0); n], 9.81).unwrap();
        let mut m = match select(&robot, which) {
            Ok(m) => m,
            Err(e) => {
                // only an n without an emitted module fails, and only when generated is forced
                prop_assert!(!shipped().contains(&n) && which == Impl::Generated, "{e}");
                return check_err(&e);
            }
        };
        let x = vec![v; len];
        let mut out = FlatOutput::new(n);
        let _ = m.flat_map_into(&x, &x, &x, &mut out);
        let (mut a, mut b) = (vec![0.0; len], vec![0.0; len]);
        let _ = m.state_to_flat_into(&x, &mut a, &mut b);
        let mut ctl = ControlOutput { zeta_dot: vec![0.0; len], ..ControlOutput::new(n) };
        let _ = m.controller_into(&x, [v, v], &mut ctl);
        let _ = m.f(&x);
        let _ = m.g(&x, [v, v]);
        let mut ts = TrackStep { zeta_dot: vec![0.0; len], cp: [vec![0.0; len], vec![0.0; len]], ..TrackStep::new(n) };
        let _ = m.track_step_into(&x, [&x, &x], &x, &mut ts);
        // Every output buffer one entry too long or too short is WrongLength, for every
        // implementation, on otherwise regular inputs.
        let resize = |v: &mut Vec<f64>| v.resize((v.len() as isize + delta).max(0) as usize, 0.0);
        let regular = |s: &mut Vec<f64>| s[2 * n + 4] = 1.0;
        let wrong = |r: runtime::Result<()>, what: &str| -> TestResult {
            prop_assert!(matches!(r, Err(XynrError::Input(InputError::WrongLength { .. }))), "{}: {what} of the wrong length gave {r:?}", m_kind(which));
            Ok(())
        };
        let mut jet = vec![0.0; flat_jet_len(n)];
        jet[2] = 1.0;
        let mut out = FlatOutput::new(n);
        match field {
            0 => resize(&mut out.q),
            1 => resize(&mut out.qd),
            2 => resize(&mut out.thdd),
            3 => resize(&mut out.zeta),
            4 => resize(&mut out.xi),
            _ => resize(&mut out.lrap),
        }
        wrong(m.flat_map_into(&vec![1.0; n], &jet, &jet, &mut out), "a FlatOutput field")?;
        let mut s = vec![0.0; state_len(n)];
        regular(&mut s);
        let k = state_jet_len(n);
        let (mut a, mut b) = (vec![0.0; k], vec![0.0; k]);
        if field % 2 == 0 { resize(&mut a) } else { resize(&mut b) }
        wrong(m.state_to_flat_into(&s, &mut a, &mut b), "cx/cy")?;
        let mut ctl = ControlOutput::new(n);
        resize(&mut ctl.zeta_dot);
        wrong(m.controller_into(&s, [0.1, 0.2], &mut ctl), "zeta_dot")?;
        let mut ts = TrackStep::new(n);
        match field % 3 {
            0 => resize(&mut ts.cp[0]),
            1 => resize(&mut ts.cp[1]),
            _ => resize(&mut ts.zeta_dot),
        }
        let gains = vec![1.0; k];
        wrong(m.track_step_into(&s, [&jet, &jet], &gains, &mut ts), "a TrackStep field")?;
    }
}

fn m_kind(which: Impl) -> &'static str {
    match which {
        Impl::Generic => "generic",
        Impl::Generated => "generated",
        Impl::Auto => "auto",
    }
}

// ================================================================== raw generated functions

/// The emitted functions themselves, for module M: no panic on any finite input (parameters
/// included). The flat map tests its own outputs, so its `Ok` carries finite values only, for
/// any finite input; the other functions' `Ok` may still carry overflowed values for huge
/// inputs, which the wrappers report as `Overflow` (tested above).
#[allow(clippy::too_many_arguments)]
fn raw_generated<M: Module>(
    l: &[f64],
    lam: &[f64],
    g0: f64,
    s: &[f64],
    jx: &[f64],
    jy: &[f64],
    sg: &[f64],
    u: [f64; 2],
) {
    let n = M::N;
    let p = M::params(M::Links::from_ref(l).unwrap(), &|i, j| lam[i * n + j], g0);
    let s = M::State::from_ref(s).unwrap();
    let (jx, jy) = (M::FlatJet::from_ref(jx).unwrap(), M::FlatJet::from_ref(jy).unwrap());
    let sg = M::Links::from_ref(sg).unwrap();
    let mut fo = FlatMapBuf::<M>::default();
    if M::flat_map(&p, sg, jx, jy, fo.out()).is_ok() {
        let v = fo.fields().concat();
        assert!(all_finite(&v), "n = {n}: the flat map returned Ok with {v:?}");
    }
    let (mut cx, mut cy) = (M::StateJet::zeroed(), M::StateJet::zeroed());
    let _ = M::state_to_flat(&p, s, &mut cx, &mut cy);
    let _ = M::f(&p, s);
    let _ = M::g(&p, s, &u);
    let mut co = ControllerBuf::<M>::default();
    let _ = M::controller(&p, s, &u, co.out());
    let gains = M::StateJet::from_ref(&jx.as_ref()[..2 * n + 2]).unwrap();
    let mut tr = TrackBuf::<M>::default();
    let _ = M::track_step(&p, s, [jx, jy], gains, tr.out());
}

/// One proptest per emitted module, expanded from the registry.
macro_rules! raw_generated {
    ($n:literal, $m:ident, $t:ty) => {
        proptest! {
            #![proptest_config(cfg(500))]
            #[test]
            fn $m(
                l in prop::collection::vec(finite(), $n),
                lam in prop::collection::vec(finite(), $n * $n),
                g0 in finite(),
                s in prop::collection::vec(finite(), 4 * $n + 4),
                jx in prop::collection::vec(finite(), 2 * $n + 3),
                jy in prop::collection::vec(finite(), 2 * $n + 3),
                sg in prop::collection::vec(finite(), $n),
                u in pair(finite()),
            ) {
                raw_generated::<$t>(&l, &lam, g0, &s, &jx, &jy, &sg, u);
            }
        }
    };
}

/// The raw generated functions, one test per module (`raw::n1`, `raw::n2`, ...).
mod raw {
    use super::*;
    generated::for_each_module!(raw_generated);
}

// ================================================================== jets (low-level, no Result)

proptest! {
    #![proptest_config(cfg(1000))]

    #[test]
    fn jet_arithmetic_never_panics(a in prop::collection::vec(finite(), 0..12), b in prop::collection::vec(finite(), 12), k in 0usize..30) {
        let len = a.len();
        let b = &b[..len];
        let mut out = vec![0.0; len];
        let mut out2 = vec![0.0; len];
        jet::mul_into(&a, b, &mut out);
        jet::div_into(&a, b, &mut out);
        jet::sqrt_into(&a, &mut out);
        jet::sin_cos_into(&a, &mut out, &mut out2);
        jet::atan2_into(&a, b, &mut out, &mut out2);
        jet::derivs_to_taylor(&a, &mut out);
        jet::taylor_to_derivs(&a, &mut out);
        if len > 0 {
            let _ = jet::mul_coeff(&a, b, len - 1);
        }
        let _ = jet::factorial(k);
    }
}

// ================================================================== planner

/// A start/goal pair of moderate states with the same ζ_n^(0) sign (so Plan::new often succeeds),
/// sometimes with extreme entries.
fn plan_case() -> BoxedStrategy<PlanCase> {
    (1usize..=4, gravity())
        .prop_flat_map(|(n, g0)| {
            let st = move || {
                prop_oneof![
                    4 => (mostly_sane(state_len(n), -1.0, 1.0), 0.5f64..3.0).prop_map(move |(mut s, z)| {
                        s[2 * n + 4] = z;
                        s
                    }),
                    1 => state(n),
                ]
            };
            (Just(n), links(n), Just(g0), st(), st())
        })
        .boxed()
}

fn duration() -> BoxedStrategy<f64> {
    prop_oneof![3 => 0.05f64..20.0, 1 => finite()].boxed()
}

proptest! {
    #![proptest_config(cfg(400))]

    #[test]
    fn plan_new((n, links, g0, start, goal) in plan_case(), t_end in duration()) {
        let Some(robot) = build_robot(links, g0) else { return Ok(()) };
        let Ok(mut gm) = Generic::new(&robot) else { return Ok(()) };
        ok_or_err(Plan::new(&mut gm, &start, &goal, t_end), |plan| {
            prop_assert_eq!(plan.n(), n);
            check("Plan::duration", &[plan.duration()])?;
            check("Plan::sigma", plan.sigma())?;
            check("Plan::control_points(x)", plan.control_points(0))?;
            check("Plan::control_points(y)", plan.control_points(1))
        })?;
    }

    #[test]
    fn plan_evaluate((n, links, g0, start, goal) in plan_case(), t_end in duration(), ts in prop::collection::vec(finite(), 4), which in which_impl(), what in 0u8..3) {
        let Some(robot) = build_robot(links, g0) else { return Ok(()) };
        let Ok(mut gm) = Generic::new(&robot) else { return Ok(()) };
        let Ok(plan) = Plan::new(&mut gm, &start, &goal, t_end) else { return Ok(()) };
        let k = flat_jet_len(n);
        let mut maps = select(&robot, which).unwrap();
        let mut out = FlatOutput::new(n);
        for t in ts.iter().copied().chain([0.0, 0.5 * t_end, t_end]) {
            match what {
                0 => {
                    let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
                    plan.jet_at(t, &mut cx, &mut cy);
                    check("Plan::jet_at cx", &cx)?;
                    check("Plan::jet_at cy", &cy)?;
                }
                1 => check("Plan::u_at", &plan.u_at(t))?,
                _ => ok_or_err(plan.reference_at(maps.as_mut(), t, &mut out), |()| check_flat("Plan::reference_at", &out))?,
            }
        }
    }
}

/// A regular start state and a goal close to it (same branch signs), so Plan::new succeeds
/// and the deeper code runs: plain robots, g0 in {0, 9.81}.
fn feasible_plan_case() -> BoxedStrategy<PlanCase> {
    let plain = (0.3f64..3.0, 0.2f64..0.8, 0.1f64..1.5).prop_map(|(mass, com, k)| PassiveLink {
        mass,
        com,
        inertia: mass * com * com * k,
        spacing: None,
    });
    (1usize..=4, prop::sample::select(vec![0.0, 9.81]))
        .prop_flat_map(move |(n, g0)| {
            let len = state_len(n);
            (
                Just(n),
                prop::collection::vec(plain.clone(), n),
                Just(g0),
                prop::collection::vec(-0.3f64..0.3, len),
                prop::collection::vec(-0.02f64..0.02, len),
                any::<bool>(),
                1.0f64..4.0,
            )
                .prop_map(move |(n, links, g0, mut s, d, neg, z)| {
                    // links nearly aligned, ζ_n^(0) well away from zero, gentle rates
                    for i in 0..n {
                        s[2 + i] = s[2] + 0.2 * s[2 + i];
                    }
                    s[2 * n + 4] = if neg { -z } else { z };
                    let goal: Vec<f64> = s.iter().zip(&d).map(|(a, b)| a + b).collect();
                    (n, links, g0, s, goal)
                })
        })
        .boxed()
}

/// Runs a property by hand and also asserts it was not vacuous: at least `min_reached` cases
/// must get past the set-up (the closure returns Ok(true) for those).
fn run_counted<S: Strategy>(
    cases: u32,
    strategy: S,
    min_reached: u32,
    test: impl Fn(S::Value) -> Result<bool, TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let (cases, min_reached) = (cases * scale(), min_reached * scale());
    let reached = std::cell::Cell::new(0u32);
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig { cases, ..cfg(1) });
    if let Err(e) = runner.run(&strategy, |v| {
        if test(v)? {
            reached.set(reached.get() + 1);
        }
        Ok(())
    }) {
        panic!("{e}");
    }
    eprintln!("{} of {cases} cases got past the set-up", reached.get());
    assert!(
        reached.get() >= min_reached,
        "only {} of {cases} cases got past the set-up (want {min_reached})",
        reached.get()
    );
}

/// check_feasible samples at least 2000 points per plan: few cases.
#[test]
fn plan_check_feasible() {
    let t_end = prop_oneof![6 => 0.05f64..5.0, 1 => prop::sample::select(vec![1e-300, 1e-9, 1e-3, 1e300, f64::MAX])];
    let case = prop_oneof![3 => feasible_plan_case(), 1 => plan_case()];
    run_counted(40, (case, t_end), 20, |((_n, links, g0, start, goal), t_end)| {
        let Some(robot) = build_robot(links, g0) else {
            return Ok(false);
        };
        let Ok(mut gm) = Generic::new(&robot) else {
            return Ok(false);
        };
        let Ok(plan) = Plan::new(&mut gm, &start, &goal, t_end) else {
            return Ok(false);
        };
        ok_or_err(plan.check_feasible(&mut gm), |f| {
            prop_assert!(f.samples >= 2000);
            for (v, t) in f.min_lrap.iter().chain(&f.min_cos) {
                check("Feasibility", &[*v, *t])?;
            }
            Ok(())
        })?;
        Ok(true)
    });
}

proptest! {
    #![proptest_config(cfg(3000))]

    #[test]
    fn gains_from_poles_any(poles in prop::collection::vec(prop_oneof![3 => positive().prop_map(|p| -p), 1 => finite()], 0..12), k in 0usize..12) {
        ok_or_err(gains_from_poles(&poles, k), |w| {
            prop_assert_eq!(w.len(), k);
            check("gains_from_poles", &w)
        })?;
    }
}

// ================================================================== plant

proptest! {
    #![proptest_config(cfg(2000))]

    #[test]
    fn plant_any(
        n in 1usize..=5,
        raw in prop::collection::vec((positive(), positive(), positive()), 5),
        spacings in prop::collection::vec(positive(), 0..6),
        g0 in gravity(),
        state in prop::collection::vec(finite(), 14),
        sane in prop::collection::vec(-3.0f64..3.0, 14),
        use_sane in any::<bool>(),
        acc in pair(finite()),
        tip in finite(),
        which in 0u8..6,
    ) {
        let links: Vec<PassiveLink> = raw[..n].iter().map(|&(mass, com, inertia)| PassiveLink { mass, com, inertia, spacing: None }).collect();
        let mut plant = match ChainPlant::new(&links, &spacings, g0) {
            Ok(p) => p,
            Err(e) => return check_err(&e),
        };
        prop_assert_eq!(plant.state_dim(), 2 * n + 4);
        check("ChainPlant::total_mass", &[plant.total_mass(), plant.g0()])?;
        let s: Vec<f64> = (if use_sane { &sane } else { &state })[..2 * n + 4].to_vec();
        let (th, thd) = (&s[2..n + 2], &s[n + 4..]);
        match which {
            0 => {
                let mut m = vec![0.0; n * n];
                ok_or_err(plant.mass_matrix(th, &mut m), |()| check("ChainPlant::mass_matrix", &m))?;
            }
            1 => {
                let mut thdd = vec![0.0; n];
                ok_or_err(plant.theta_ddot(th, thd, acc, &mut thdd), |()| check("ChainPlant::theta_ddot", &thdd))?;
            }
            2 => {
                let mut ds = vec![0.0; 2 * n + 4];
                ok_or_err(plant.derivative(&s, acc, &mut ds), |()| check("ChainPlant::derivative", &ds))?;
            }
            3 => ok_or_err(plant.kinetic_potential(&s), |(t, u)| check("ChainPlant::kinetic_potential", &[t, u]))?,
            4 => ok_or_err(plant.energy(&s), |e| check("ChainPlant::energy", &[e]))?,
            _ => {
                let mut pts = vec![[0.0; 2]; n + 1];
                ok_or_err(plant.joint_positions([s[0], s[1]], th, tip, &mut pts), |()| check("ChainPlant::joint_positions", pts.as_flattened()))?;
                for j in 0..n + 1 {
                    check("ChainPlant::m_const/first_moment", &[plant.m_const(j, 0), plant.first_moment(j)])?;
                }
            }
        }
    }

    #[test]
    fn plant_from_robot(links in (1usize..=4).prop_flat_map(links), g0 in gravity(), s in (1usize..=4).prop_flat_map(|n| prop::collection::vec(finite(), 2 * n + 4)), acc in pair(finite())) {
        let Some(robot) = build_robot(links, g0) else { return Ok(()) };
        let n = robot.n();
        let mut plant = ChainPlant::from_robot(&robot);
        // wrong-length states (when the two n differ) must be errors too
        let mut ds = vec![0.0; s.len()];
        ok_or_err(plant.derivative(&s, acc, &mut ds), |()| check("ChainPlant::derivative (from_robot)", &ds))?;
        ok_or_err(plant.energy(&s), |e| check("ChainPlant::energy (from_robot)", &[e]))?;
        if s.len() == 2 * n + 4 {
            let mut m = vec![0.0; n * n];
            ok_or_err(plant.mass_matrix(&s[2..n + 2], &mut m), |()| check("ChainPlant::mass_matrix (from_robot)", &m))?;
        }
    }
}

// ================================================================== integrators

/// y' = c y componentwise plus a rotation of the first two components (a damped oscillator).
fn linear_rhs(c: f64, w: f64) -> impl FnMut(f64, &[f64], &mut [f64]) -> runtime::Result<()> {
    move |_t, y, dy| {
        for i in 0..y.len() {
            dy[i] = c * y[i];
        }
        if y.len() >= 2 {
            dy[0] += w * y[1];
            dy[1] -= w * y[0];
        }
        Ok(())
    }
}

fn dopri_opts() -> BoxedStrategy<Dopri5Options> {
    (
        prop_oneof![Just(1e-9), positive(), finite()],
        prop_oneof![Just(1e-12), positive(), finite()],
        prop_oneof![Just(1e-12), positive(), finite()],
        prop_oneof![Just(f64::INFINITY), positive(), finite()],
        prop::option::of(prop_oneof![positive(), finite()]),
        1usize..3000,
    )
        .prop_map(
            |(rtol, atol, min_step, max_step, initial_step, max_steps)| Dopri5Options {
                rtol,
                atol,
                min_step,
                max_step,
                initial_step,
                max_steps,
            },
        )
        .boxed()
}

proptest! {
    #![proptest_config(cfg(1500))]

    #[test]
    fn rk4_linear_ode(y0 in prop::collection::vec(finite(), 0..5), c in prop_oneof![-2.0f64..2.0, finite()], w in prop_oneof![-5.0f64..5.0, finite()], t in finite(), h in prop_oneof![1e-3f64..0.5, finite()], t1 in finite(), steps in 0usize..40) {
        let mut rk = Rk4::new(y0.len());
        let mut y = y0.clone();
        ok_or_err(rk.step(linear_rhs(c, w), t, &mut y, h), |()| check("Rk4::step", &y))?;
        check("Rk4 state after step (kept on error)", &y)?;
        let mut y = y0.clone();
        ok_or_err(rk.integrate(linear_rhs(c, w), t, &mut y, t1, steps), |()| check("Rk4::integrate", &y))?;
        check("Rk4 state after integrate (kept on error)", &y)?;
        // wrong dimension is an error
        let mut z = vec![1.0; y0.len() + 1];
        prop_assert!(rk.step(linear_rhs(c, w), 0.0, &mut z, 0.1).is_err());
    }

    #[test]
    fn dopri5_linear_ode(y0 in prop::collection::vec(finite(), 0..5), c in prop_oneof![-2.0f64..2.0, finite()], w in prop_oneof![-5.0f64..5.0, finite()], opts in dopri_opts(), t0 in prop_oneof![Just(0.0), finite()], t1 in prop_oneof![0.01f64..3.0, finite()], h in prop_oneof![1e-3f64..0.5, finite()]) {
        let mut dp = match Dopri5::new(y0.len(), opts) {
            Ok(d) => d,
            Err(e) => return check_err(&e),
        };
        let mut y = y0.clone();
        ok_or_err(dp.step(linear_rhs(c, w), t0, &mut y, h), |err| check("Dopri5::step", &[err]).and_then(|()| check("Dopri5::step state", &y)))?;
        check("Dopri5 state after step (kept on error)", &y)?;
        let mut y = y0.clone();
        ok_or_err(dp.integrate(linear_rhs(c, w), t0, &mut y, t1), |_| check("Dopri5::integrate", &y))?;
        check("Dopri5 state after integrate (kept on error)", &y)?;
        ok_or_err(dp.set_options(opts), |()| Ok(()))?;
    }
}

// ================================================================== base kinematics

fn elbow() -> BoxedStrategy<Elbow> {
    prop::sample::select(vec![Elbow::Left, Elbow::Right]).boxed()
}

fn base_kind() -> BoxedStrategy<BaseKind> {
    let len = || prop_oneof![3 => 0.2f64..5.0, 1 => positive(), 1 => finite()].boxed();
    prop_oneof![
        3 => (len(), len(), elbow()).prop_map(|(a1, a2, elbow)| BaseKind::RR { a1, a2, elbow }),
        1 => (len(), elbow()).prop_map(|(a1, elbow)| BaseKind::RR { a1, a2: a1, elbow }),
        2 => Just(BaseKind::RP),
        2 => (len(), elbow()).prop_map(|(a, elbow)| BaseKind::PR { a, elbow }),
        2 => Just(BaseKind::PP),
    ]
    .boxed()
}

fn origin() -> BoxedStrategy<[f64; 2]> {
    prop_oneof![3 => Just([0.0, 0.0]), 2 => pair((-3.0f64..3.0).boxed()), 1 => pair(finite())].boxed()
}

/// Joint values, often at or next to the singular set of one of the kinds.
fn joints() -> BoxedStrategy<[f64; 2]> {
    prop_oneof![
        3 => pair((-4.0f64..4.0).boxed()),
        2 => ((-4.0f64..4.0), prop::sample::select(vec![0.0, PI, -PI, FRAC_PI_2, -FRAC_PI_2]), eps()).prop_map(|(q1, s, e)| [q1, s + e]),
        2 => pair(finite()),
    ]
    .boxed()
}

/// Base points: anything, the origin, or the boundary of an RR annulus / PR strip.
fn point(kind: BaseKind, origin: [f64; 2]) -> BoxedStrategy<[f64; 2]> {
    let (r_max, r_min) = match kind {
        BaseKind::RR { a1, a2, .. } => (a1 + a2, (a1 - a2).abs()),
        BaseKind::PR { a, .. } => (a, a),
        _ => (1.0, 0.0),
    };
    prop_oneof![
        2 => pair(finite()),
        2 => pair((-6.0f64..6.0).boxed()),
        1 => Just(origin),
        2 => ((-PI..PI), prop::sample::select(vec![r_max, r_min, 0.5 * (r_max + r_min)]), eps())
            .prop_map(move |(phi, r, e)| [origin[0] + (r + e) * phi.cos(), origin[1] + (r + e) * phi.sin()]),
    ]
    .boxed()
}

fn base_case() -> BoxedStrategy<BaseCase> {
    (base_kind(), origin())
        .prop_flat_map(|(k, o)| {
            (
                Just(k),
                Just(o),
                joints(),
                pair(finite()),
                pair(finite()),
                point(k, o),
                pair(finite()),
                pair(finite()),
                prop::option::of(joints()),
            )
        })
        .boxed()
}

macro_rules! base_test {
    ($name:ident, |$b:ident, $q:ident, $qd:ident, $qdd:ident, $p:ident, $pd:ident, $pdd:ident, $prev:ident| $body:block) => {
        proptest! {
            #![proptest_config(cfg(3000))]
            #[test]
            #[allow(unused_variables)]
            fn $name((kind, origin, $q, $qd, $qdd, $p, $pd, $pdd, $prev) in base_case()) {
                let $b = match Base::with_origin(kind, origin) {
                    Ok(b) => b,
                    Err(e) => return check_err(&e),
                };
                let _ = ($b.kind(), $b.origin(), $b.kind_name());
                $body
            }
        }
    };
}

base_test!(base_forward, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.forward(q), |v| check("Base::forward", &v))?;
});
base_test!(base_jacobian, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.jacobian(q), |j| check("Base::jacobian", j.as_slice()))?;
});
base_test!(base_jacobian_dot, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.jacobian_dot(q, qd), |j| check("Base::jacobian_dot", j.as_slice()))?;
});
base_test!(base_forward_velocity, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.forward_velocity(q, qd), |v| check("Base::forward_velocity", &v))?;
});
base_test!(base_forward_acceleration, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.forward_acceleration(q, qd, qdd), |v| {
        check("Base::forward_acceleration", &v)
    })?;
});
base_test!(base_inverse, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.inverse(p), |v| check("Base::inverse", &v))?;
});
base_test!(base_inverse_near, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.inverse_near(p, prev.unwrap_or(q)), |v| {
        check("Base::inverse_near", &v)
    })?;
});
base_test!(base_inverse_velocity, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.inverse_velocity(q, pd), |v| check("Base::inverse_velocity", &v))?;
});
base_test!(base_inverse_acceleration, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.inverse_acceleration(q, qd, pdd), |a| {
        check("Base::inverse_acceleration", &a)
    })?;
});
base_test!(base_inverse_jet, |b, q, qd, qdd, p, pd, pdd, prev| {
    ok_or_err(b.inverse_jet(p, pd, pdd, prev), |j| {
        check("Base::inverse_jet", j.as_flattened())
    })?;
});

// ================================================================== Cartesian force

proptest! {
    #![proptest_config(cfg(2000))]

    #[test]
    fn cartesian_force_any(
        (links, th, thd) in (1usize..=4).prop_flat_map(|n| (links(n), mostly_sane(n, -3.0, 3.0), mostly_sane(n, -2.0, 2.0))),
        g0 in gravity(),
        a in pair(finite()),
        bm in prop::option::of((positive(), positive(), finite(), any::<bool>())),
        (kind, origin, q, _qd, _qdd, _p, _pd, _pdd, _prev) in base_case(),
        f in pair(finite()),
    ) {
        let Some(robot) = build_robot(links, g0) else { return Ok(()) };
        let plant = ChainPlant::from_robot(&robot);
        // symmetric (PSD or not) or arbitrary constant base mass
        let bm = bm.map(|(a, d, b, sym)| [[a, b], [if sym { b } else { -b }, d]]);
        match CartesianForce::new(plant.clone(), bm) {
            Ok(mut cf) => {
                prop_assert_eq!(cf.plant().n(), robot.n());
                ok_or_err(cf.force(&th, &thd, a), |f| check("CartesianForce::force", &f))?;
            }
            Err(e) => check_err(&e)?,
        }
        ok_or_err(cartesian_force(&plant, bm, &th, &thd, a), |f| check("cartesian_force", &f))?;
        if let Ok(base) = Base::with_origin(kind, origin) {
            ok_or_err(joint_torques(&base, q, f), |t| check("joint_torques", &t))?;
        }
    }
}

// ================================================================== arm dynamics

/// An arm link's centre of mass: on a short link often, anything finite otherwise.
fn arm_com() -> BoxedStrategy<f64> {
    prop_oneof![finite(), 0.0f64..1.0].boxed()
}

proptest! {
    #![proptest_config(cfg(2000))]

    #[test]
    fn arm_dynamics_any(
        (links, th, thd) in (1usize..=4).prop_flat_map(|n| (links(n), mostly_sane(n, -3.0, 3.0), mostly_sane(n, -2.0, 2.0))),
        g0 in gravity(),
        a in pair(finite()),
        arm in ((positive(), arm_com(), positive()), (positive(), arm_com(), positive())),
        (kind, origin, q, qd, _qdd, p, pd, _pdd, prev) in base_case(),
    ) {
        let Some(robot) = build_robot(links, g0) else { return Ok(()) };
        let Ok(base) = Base::with_origin(kind, origin) else { return Ok(()) };
        let revolute = match kind {
            BaseKind::RR { .. } => [true, true],
            BaseKind::RP => [true, false],
            BaseKind::PR { .. } => [false, true],
            BaseKind::PP => [false, false],
        };
        let arm = [arm.0, arm.1];
        let arm_links = [0, 1].map(|j| {
            let (mass, com, inertia) = arm[j];
            if revolute[j] { ArmLink::Revolute { mass, com, inertia } } else { ArmLink::Prismatic { mass } }
        });
        let inertia = match ArmInertia::new(kind, arm_links) {
            Ok(i) => Some(i),
            Err(e) => {
                check_err(&e)?;
                None
            }
        };
        let n = robot.n();
        let state_q: Vec<f64> = p.iter().chain(&th).copied().collect();
        let state_qd: Vec<f64> = pd.iter().chain(&thd).copied().collect();
        for arm in [None, inertia] {
            let mut d = ArmDynamics::new(base, arm, ChainPlant::from_robot(&robot)).unwrap();
            prop_assert_eq!(d.plant().n(), n);
            ok_or_err(d.torques(q, qd, &th, &thd, a), |t| check("ArmDynamics::torques", &t))?;
            ok_or_err(d.static_torques(q, &th), |t| check("ArmDynamics::static_torques", &t))?;
            ok_or_err(d.mass_matrix(q, &th), |m| check("ArmDynamics::mass_matrix", m.as_slice()))?;
            ok_or_err(d.bias(q, qd, &th, &thd), |b| check("ArmDynamics::bias", b.as_slice()))?;
            ok_or_err(d.torques_at(&state_q, &state_qd, a, prev), |(q, t)| {
                check("ArmDynamics::torques_at joints", &q)?;
                check("ArmDynamics::torques_at", &t)
            })?;
            // wrong lengths are errors, not panics
            prop_assert!(d.torques(q, qd, &th[1..], &thd, a).is_err());
            prop_assert!(d.torques_at(&state_q[1..], &state_qd, a, prev).is_err());
        }
    }
}

// ================================================================== scenarios

/// Byte ranges of the numeric literals in a TOML text (also inside comments and strings).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let prev_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.');
        let starts = b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        if prev_ok && starts {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'+' | b'-' | b'_')) {
                i += 1;
            }
            spans.push((s, i));
        } else {
            i += 1;
        }
    }
    spans
}

/// How a number is written back: Rust's shortest round-trip form (valid TOML for finite
/// values), an integer, or TOML's own non-finite literals.
fn literal() -> BoxedStrategy<String> {
    prop_oneof![
        8 => finite().prop_map(|v| format!("{v:?}")),
        2 => (-5i64..5).prop_map(|v| v.to_string()),
        1 => prop::sample::select(vec!["nan", "inf", "-inf", "+inf", "1e999", "0x10", "1_000.5", "\"1.0\"", "[]", "true"]).prop_map(String::from),
    ]
    .boxed()
}

#[derive(Debug, Clone)]
enum Edit {
    /// Replace the k-th number (mod count) by a literal.
    Number(usize, String),
    /// Drop the k-th line (mod count).
    Drop(usize),
    /// Duplicate the k-th line (duplicate keys and tables).
    Duplicate(usize),
    /// Insert a random string at byte offset k (mod len, moved to a char boundary).
    Insert(usize, String),
}

fn edit() -> BoxedStrategy<Edit> {
    prop_oneof![
        8 => (any::<usize>(), literal()).prop_map(|(k, s)| Edit::Number(k, s)),
        2 => any::<usize>().prop_map(Edit::Drop),
        2 => any::<usize>().prop_map(Edit::Duplicate),
        1 => (any::<usize>(), "\\PC{0,6}|[\"'=\\[\\]{},.\\n#é€😀]{1,3}").prop_map(|(k, s)| Edit::Insert(k, s)),
    ]
    .boxed()
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut t = text.to_string();
    for e in edits {
        match e {
            Edit::Number(k, lit) => {
                let spans = number_spans(&t);
                if let Some(&(s, end)) = spans.get(k % spans.len().max(1)) {
                    t.replace_range(s..end, lit);
                }
            }
            Edit::Drop(k) | Edit::Duplicate(k) => {
                let mut lines: Vec<String> = t.lines().map(String::from).collect();
                if lines.is_empty() {
                    continue;
                }
                let i = k % lines.len();
                if matches!(e, Edit::Drop(_)) {
                    lines.remove(i);
                } else {
                    let l = lines[i].clone();
                    lines.insert(i, l);
                }
                t = lines.join("\n");
            }
            Edit::Insert(k, s) => {
                let mut i = k % (t.len() + 1);
                while !t.is_char_boundary(i) {
                    i -= 1;
                }
                t.insert_str(i, s);
            }
        }
    }
    t
}

fn check_robot(what: &str, r: &Robot) -> TestResult {
    prop_assert!(
        robot_finite(r),
        "{what}: non-finite robot geometry in an Ok: l = {:?}",
        r.l()
    );
    Ok(())
}

/// `plan.duration` in seconds, or the shortest search's upper end (the longest it may choose).
fn seconds(sc: &Scenario) -> f64 {
    match sc.duration {
        PlanDuration::Seconds(t) => t,
        PlanDuration::Shortest { max } => max,
    }
}

fn check_scenario(sc: &Scenario) -> TestResult {
    check_robot("Scenario::parse", &sc.robot)?;
    check("Scenario::parse base origin", &sc.base.origin())?;
    check(
        "Scenario::parse numbers",
        &[
            seconds(sc),
            sc.dt,
            sc.limits.zeta_min,
            sc.limits.cos_min,
            sc.limits.accel_max,
            sc.zeta_reset.unwrap_or(1.0),
        ],
    )?;
    check("Scenario::parse start", &sc.start)?;
    check("Scenario::parse goal", &sc.goal)?;
    check("Scenario::parse track_start", &sc.track_start)?;
    if let Some(p) = sc.poles.given() {
        check("Scenario::parse poles", p)?;
    }
    let n = sc.n();
    prop_assert_eq!(sc.start.len(), state_len(n));
    prop_assert_eq!(sc.goal.len(), state_len(n));
    prop_assert_eq!(sc.track_start.len(), state_len(n));
    prop_assert!(sc.csv_every >= 1);
    // a longer run is rejected at parse time (sim.dt), so no accepted scenario can hang the loop
    prop_assert!(
        seconds(sc) / sc.dt <= MAX_STEPS,
        "Scenario::parse accepted {} steps",
        seconds(sc) / sc.dt
    );
    Ok(())
}

proptest! {
    #![proptest_config(cfg(3000))]

    #[test]
    fn scenario_parse_mutations(edits in prop::collection::vec(edit(), 1..6)) {
        let text = apply(SCENARIO, &edits);
        ok_or_err(Scenario::parse("mutated.toml", &text), |sc| check_scenario(&sc))?;
    }

    #[test]
    fn scenario_parse_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        ok_or_err(Scenario::parse("random.toml", &text), |sc| check_scenario(&sc))?;
    }

    #[test]
    fn scenario_parse_random_text(text in "\\PC{0,200}", cut in any::<usize>()) {
        ok_or_err(Scenario::parse("random.toml", &text), |sc| check_scenario(&sc))?;
        // a prefix of the real scenario followed by noise
        let mut i = cut % (SCENARIO.len() + 1);
        while !SCENARIO.is_char_boundary(i) {
            i -= 1;
        }
        let spliced = format!("{}{}", &SCENARIO[..i], text);
        ok_or_err(Scenario::parse("spliced.toml", &spliced), |sc| check_scenario(&sc))?;
    }
}

// ================================================================== closed loop

fn check_sample(s: &Sample) -> TestResult {
    check("Sample.t", &[s.t])?;
    check("Sample.plant", &s.plant)?;
    check("Sample.zeta", &s.zeta)?;
    check("Sample.a", &s.a)?;
    check("Sample.u", &s.u)?;
    check("Sample.cp", &s.cp)?;
    check("Sample.cp_ref", &s.cp_ref)?;
    check("Sample.q_ref", &s.q_ref)?;
    check("Sample.zeta_ref", &s.zeta_ref)?;
    check("Sample.lrap_ref", &s.lrap_ref)?;
    check("Sample.a_ref", &s.a_ref)
}

/// The closed loop over a 0.05 s plan (dt 0.01 mostly) from random start states: the plan's own
/// start, small offsets from it, or arbitrary states (near-singular, extreme, of another n).
#[test]
fn track_tiny_duration() {
    let strategy = (
        feasible_plan_case(),
        (1usize..=4).prop_flat_map(state),
        prop::collection::vec(-0.05f64..0.05, 20),
        0u8..3,
        prop_oneof![4 => Just(0.01), 1 => prop::sample::select(vec![0.025, 0.05, 1.0, 1e300, 0.0, -0.01])],
        prop::collection::vec(prop_oneof![3 => -5.0f64..-0.5, 1 => finite()], 1..4),
        prop::option::of(prop_oneof![0.01f64..1.0, finite()]),
        prop_oneof![3 => Just((1e-3, 1e-3, 1e5)), 1 => (positive(), positive(), positive())],
        which_impl(),
    );
    run_counted(
        300,
        strategy,
        100,
        |((n, links, g0, start, goal), actual, offset, mode, dt, poles, zeta_reset, limits, which)| {
            let Some(robot) = build_robot(links, g0) else {
                return Ok(false);
            };
            let Ok(mut gm) = Generic::new(&robot) else {
                return Ok(false);
            };
            let Ok(plan) = Plan::new(&mut gm, &start, &goal, 0.05) else {
                return Ok(false);
            };
            let start_state = match mode {
                0 => start.clone(),
                1 => start.iter().zip(&offset).map(|(a, b)| a + b).collect(),
                _ => actual,
            };
            let poles = if poles.len() == 1 {
                poles
            } else {
                vec![poles[0]; 2 * n + 2]
            };
            let cfg = TrackConfig {
                zeta_reset,
                implementation: which,
                limits: StopLimits {
                    zeta_min: limits.0,
                    cos_min: limits.1,
                    accel_max: limits.2,
                },
                ..TrackConfig::new(dt, poles)
            };
            let mut bad: Option<TestCaseError> = None;
            let r = track(&robot, &plan, &start_state, &cfg, |s| {
                if bad.is_none() {
                    bad = check_sample(s).err();
                }
                Ok(())
            });
            if let Some(e) = bad {
                return Err(e);
            }
            ok_or_err(r, |steps| {
                prop_assert!(steps >= 2);
                Ok(())
            })?;
            Ok(true)
        },
    );
}

/// The shipped tracking scenario made short (a 0.05-0.3 s rest-to-rest plan near the start, dt
/// 0.01), with up to three numbers replaced, run end to end into a Vec<u8>.
#[test]
fn run_mutated_scenario() {
    let text = SCENARIO
        .replace("duration = 10.0", "duration = DUR")
        .replace(
            "goal  = { x0 = 1.0, y0 = 2.0, theta = [0.0, 0.7853981633974483] }",
            "goal  = { x0 = 1.0, y0 = 1.001, theta = [0.0, 0.39269908169872414] }",
        )
        .replace("dt = 0.001", "dt = 0.01");
    assert!(
        text.contains("DUR") && text.contains("y0 = 1.001") && text.contains("dt = 0.01"),
        "the shipped scenario changed"
    );
    let strategy = (
        prop::collection::vec((any::<usize>(), literal()).prop_map(|(k, s)| Edit::Number(k, s)), 0..3),
        0.05f64..0.3,
        which_impl(),
    );
    run_counted(80, strategy, 12, |(edits, dur, which)| {
        let text = apply(&text, &edits).replace("DUR", &format!("{dur:?}"));
        let Ok(sc) = Scenario::parse("mutated.toml", &text) else {
            return Ok(false);
        };
        check_scenario(&sc)?;
        // A number edit may hit duration/dt too. Ratios above MAX_STEPS = 1e8 are rejected by
        // Scenario::parse (check_scenario asserts it; see regression_scenario_huge_duration), but
        // up to 1e8 RK4 steps is still hours of CPU: only the cheap runs are simulated here.
        if !(seconds(&sc) / sc.dt <= 400.0 && seconds(&sc) <= 1.0) {
            return Ok(false);
        }
        let mut csv = Vec::new();
        match resolve(&sc).and_then(|r| app::run(&r, which, &mut csv)) {
            Ok(s) => {
                check("Summary", &[s.max_error, s.final_error, s.initial_error, s.peak_a])?;
                check("Summary.min_lrap", &s.min_lrap)?;
                if let Some((t, why)) = &s.stopped {
                    check("Summary.stopped", &[*t])?;
                    prop_assert!(!why.is_empty());
                }
                let text = String::from_utf8(csv).unwrap();
                let mut lines = text.lines();
                let header = lines.next().unwrap();
                prop_assert_eq!(header, app::csv_header(sc.n()));
                let width = header.split(',').count();
                let mut rows = 0;
                for l in lines.filter(|l| !l.starts_with('#')) {
                    let v: Vec<f64> = l.split(',').map(|x| x.parse::<f64>().unwrap()).collect();
                    prop_assert_eq!(v.len(), width);
                    check("CSV row", &v)?;
                    rows += 1;
                }
                prop_assert_eq!(rows, s.rows);
                let simulated = s.rows > 0;
                let _ = app::summary_table(&[s]);
                return Ok(simulated);
            }
            Err(e) => check_err(&e)?,
        }
        Ok(false)
    });
}

// ================================================================== bench inputs

proptest! {
    #![proptest_config(cfg(40))]

    #[test]
    fn bench_inputs(n in 0usize..=5, count in 0usize..4, seed in any::<u64>()) {
        ok_or_err(runtime::app::bench::inputs(n, count, seed), |inp| {
            prop_assert_eq!(inp.states.len(), count);
            for s in &inp.states {
                check("bench::inputs state", s)?;
            }
            for (x, y) in &inp.jets {
                check("bench::inputs jet", x)?;
                check("bench::inputs jet", y)?;
            }
            check_robot("bench::inputs robot", &inp.robot)
        })?;
    }
}

// ================================================================== regressions
//
// The defects the properties above found (fixed in 80969e7), pinned by their original inputs:
// each used to panic or to return a NaN/∞ inside an Ok. The fix may reject the input instead,
// so every test accepts an error; what it must never see again is a panic or a non-finite Ok.

/// Fails unless `r` is an error or an Ok whose numbers are all finite.
fn assert_finite_or_err<T: std::fmt::Debug>(r: runtime::Result<T>, numbers: impl Fn(&T) -> Vec<f64>) {
    if let Ok(v) = &r {
        assert!(all_finite(&numbers(v)), "non-finite number in an Ok: {v:?}");
    }
}

fn small_rod() -> PassiveLink {
    PassiveLink {
        mass: 0.1,
        com: 0.05,
        inertia: 1.2500000000000004e-5,
        spacing: None,
    }
}

/// Robot::new used to return Ok with l() == [NaN] when m d² overflows (mass = com = 1e300).
#[test]
fn regression_robot_new_overflow() {
    let r = Robot::new(
        vec![PassiveLink {
            mass: 1e300,
            com: 1e300,
            inertia: 1.0,
            spacing: None,
        }],
        0.0,
    );
    assert_finite_or_err(r.map_err(Into::into), |r| r.l().to_vec());
}

/// ChainPlant::new used to accept link data whose M_jk = m d² overflows (com 9.4e154), and
/// mass_matrix then returned ∞ in an Ok. Now either step may refuse.
#[test]
fn regression_plant_mass_matrix_overflow() {
    if let Ok(plant) = ChainPlant::new(
        &[PassiveLink {
            mass: 1.0,
            com: 9.4e154,
            inertia: 1.0,
            spacing: None,
        }],
        &[],
        0.0,
    ) {
        assert!(
            all_finite(&[plant.m_const(0, 0), plant.first_moment(0), plant.total_mass()]),
            "{plant:?}"
        );
        let mut m = [0.0];
        assert_finite_or_err(plant.mass_matrix(&[0.0], &mut m).map(|()| m), |m| m.to_vec());
    }
}

/// ChainPlant::mass_matrix used to return NaN in an Ok when θ_i − θ_k overflows
/// (θ = (-1e300, f64::MAX): cos(−∞) = NaN).
#[test]
fn regression_plant_mass_matrix_angle_overflow() {
    let plant = ChainPlant::from_robot(&Robot::new(vec![small_rod(); 2], 0.0).unwrap());
    let mut m = [0.0; 4];
    assert_finite_or_err(plant.mass_matrix(&[-1e300, f64::MAX], &mut m).map(|()| m), |m| {
        m.to_vec()
    });
}

/// ChainPlant::joint_positions used to return ∞ in an Ok for a spacing of f64::MAX with tip
/// 1e308 (ChainPlant::new now rejects that spacing), and for a base or tip near f64::MAX.
#[test]
fn regression_plant_joint_positions_overflow() {
    let link = PassiveLink {
        mass: 1.0,
        com: 0.5,
        inertia: 0.1,
        spacing: None,
    };
    let mut pts = [[0.0; 2]; 3];
    if let Ok(plant) = ChainPlant::new(&[link, link], &[f64::MAX], 0.0) {
        assert_finite_or_err(
            plant
                .joint_positions([0.0, 0.0], &[0.0, 0.0], 1e308, &mut pts)
                .map(|()| pts),
            |p| p.as_flattened().to_vec(),
        );
    }
    // an ordinary plant reaches the sum itself: base x0 = f64::MAX plus a tip of 1e308
    let plant = ChainPlant::new(&[link, link], &[1.0], 0.0).unwrap();
    assert_finite_or_err(
        plant
            .joint_positions([f64::MAX, 0.0], &[0.0, 0.0], 1e308, &mut pts)
            .map(|()| pts),
        |p| p.as_flattened().to_vec(),
    );
}

/// Generic::lrap_of_state used to return NaN in an Ok (no output check) for θ̇_2 = 6.9e154.
#[test]
fn regression_lrap_of_state_overflow() {
    let mut gm = Generic::new(&Robot::new(vec![small_rod(); 2], 0.0).unwrap()).unwrap();
    let state = [
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        6.860832058168935e154,
        1.0,
        0.0,
        0.0,
        0.0,
    ];
    assert_finite_or_err(gm.lrap_of_state(&state), |v| v.clone());
}

/// Generic::lrap_vector used to return NaN in an Ok (no output check) when the outer link's jet
/// overflows (x_n^[3] = 6.2e154 with A_n ≈ 1e-9).
#[test]
fn regression_lrap_vector_overflow() {
    let mut gm = Generic::new(&Robot::new(vec![small_rod(); 2], 0.0).unwrap()).unwrap();
    let cx = [0.0, 0.0, 1e-9, 6.221051153944586e154, 0.0, 0.0, 0.0];
    let cy = [0.0, 0.0, 1e-12, 0.0, 0.0, 0.0, 0.0];
    assert_finite_or_err(gm.lrap_vector(&[1.0, 1.0], &cx, &cy, 0), |v| v.to_vec());
}

/// Generic::controller_into / f / g used to return an infinite frame_acc = R(θ_1)ᵀ a in an Ok
/// when a is finite but near f64::MAX (u = (0, f64::MAX)).
#[test]
fn regression_generic_frame_acc_overflow() {
    let robot = Robot::new(
        vec![PassiveLink {
            mass: 0.1,
            com: 1.015713994401282,
            inertia: 0.0051583745921130394,
            spacing: None,
        }],
        0.0,
    )
    .unwrap();
    let mut gm = Generic::new(&robot).unwrap();
    let state = [0.0, 0.0, -0.9199386575578072, 0.0, 0.0, 0.0, 0.6027257837716641, 0.0];
    let u = [0.0, f64::MAX];
    assert_finite_or_err(gm.g(&state, u), |v| vec![*v]);
    assert_finite_or_err(gm.f(&state), |v| vec![*v]);
    assert_finite_or_err(gm.controller(&state, u), |o| o.frame_acc.to_vec());
}

/// Generic::flat_map_into used to panic (index out of bounds in lrap_chain) on a FlatOutput sized
/// for fewer links; it now returns WrongLength, like the generated wrappers.
#[test]
fn regression_generic_flat_map_into_small_output() {
    let mut gm = Generic::new(&Robot::new(vec![small_rod(); 2], 0.0).unwrap()).unwrap();
    let mut small = FlatOutput::new(1);
    let jet = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
    assert!(matches!(
        gm.flat_map_into(&[1.0, 1.0], &jet, &jet, &mut small),
        Err(XynrError::Input(InputError::WrongLength { .. }))
    ));
}

/// jet::div_into used to read b[0] before looking at the length, so empty jets panicked.
#[test]
fn regression_jet_div_into_empty() {
    jet::div_into::<f64>(&[], &[], &mut []);
}

/// gains_from_poles used to return ∞ in an Ok when the coefficients overflow ([-1e62], k = 5).
#[test]
fn regression_gains_from_poles_overflow() {
    assert_finite_or_err(gains_from_poles(&[-1e62], 5), |w| w.clone());
}

/// Plan::new used to return NaN coefficients for start x0 = f64::MAX (T = 0.05), and for
/// T = 1e-300 a plan whose derivatives divide by T^k = 0 (u_at was NaN).
#[test]
fn regression_plan_new_overflow() {
    let mut gm = Generic::new(&Robot::new(vec![small_rod()], 0.0).unwrap()).unwrap();
    let goal = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0];
    let mut start = goal;
    start[0] = f64::MAX;
    assert_finite_or_err(Plan::new(&mut gm, &start, &goal, 0.05), |p| {
        p.control_points(0).to_vec()
    });
    assert_finite_or_err(Plan::new(&mut gm, &goal, &goal, 1e-300), |p| {
        let mut v = p.u_at(0.0).to_vec();
        v.extend(p.control_points(0));
        v.extend(p.control_points(1));
        v
    });
}

/// Base::jacobian / jacobian_dot / forward_velocity / forward_acceleration used to return ∞ or
/// NaN in an Ok when products of huge joint values or rates overflow.
#[test]
fn regression_base_rates_overflow() {
    let rp = Base::new(BaseKind::RP).unwrap();
    assert_finite_or_err(rp.forward_acceleration([0.0, 0.0], [1e300, 1e8], [0.0, 0.0]), |v| {
        v.to_vec()
    });
    assert_finite_or_err(rp.jacobian_dot([0.0, 1e300], [1e300, 0.0]), |j| j.as_slice().to_vec());
    let rr = Base::new(BaseKind::RR {
        a1: 0.2,
        a2: 8.5,
        elbow: Elbow::Left,
    })
    .unwrap();
    assert_finite_or_err(rr.forward_velocity([-1.44, 1.99], [f64::MAX, 0.0]), |v| v.to_vec());
    assert_finite_or_err(rr.jacobian([-f64::MAX, -1e292]), |j| j.as_slice().to_vec());
}

/// Base::inverse used to return NaN for huge RR arms (the law of cosines squares them) and ∞
/// for RP/PP offsets p − origin beyond f64::MAX.
#[test]
fn regression_base_inverse_overflow() {
    let rr = Base::new(BaseKind::RR {
        a1: 2.07e155,
        a2: 2.07e155,
        elbow: Elbow::Right,
    })
    .unwrap();
    assert_finite_or_err(rr.inverse([0.0, 0.0]), |q| q.to_vec());
    assert_finite_or_err(rr.inverse_near([0.0, 0.0], [0.0, 0.0]), |q| q.to_vec());
    let rp = Base::new(BaseKind::RP).unwrap();
    assert_finite_or_err(rp.inverse([f64::MAX, f64::MAX]), |q| q.to_vec());
    let pp = Base::with_origin(BaseKind::PP, [-f64::MAX, 0.0]).unwrap();
    assert_finite_or_err(pp.inverse([f64::MAX, 0.0]), |q| q.to_vec());
    assert_finite_or_err(pp.inverse_near([f64::MAX, 0.0], [0.0, 0.0]), |q| q.to_vec());
}

/// flat_map_into (generic and generated) used to return an infinite frame_acc in an Ok when the
/// base acceleration a is finite but near f64::MAX (y_n^[4] = f64::MAX).
#[test]
fn regression_flat_map_frame_acc_overflow() {
    let robot = Robot::new(
        vec![PassiveLink {
            mass: 0.1,
            com: 1.0240304569887315,
            inertia: 0.04267334231586847,
            spacing: None,
        }],
        0.0,
    )
    .unwrap();
    let cx = [0.0, 0.0, -0.44731938645889663, 0.0, 0.0];
    let cy = [0.0, 0.0, 0.6651909227385717, 0.0, f64::MAX];
    for which in [Impl::Generated, Impl::Generic] {
        let mut m = select(&robot, which).unwrap();
        let mut out = FlatOutput::new(1);
        let r = m.flat_map_into(&[1.0], &cx, &cy, &mut out);
        assert_finite_or_err(r.map(|()| out.clone()), |o| o.frame_acc.to_vec());
    }
}

/// Scenario::parse used to accept link data whose derived spacing is ∞ (link 1 with mass 5e-324
/// and no `length`: m·d underflows to 0, so l_1 = (I + m d²)/(m d) = ∞).
#[test]
fn regression_scenario_parse_robot_overflow() {
    let text = SCENARIO
        .replacen("mass = 1.0", "mass = 5e-324", 1)
        .replacen("length = 0.6666666666666666\n", "", 1);
    assert_ne!(text, SCENARIO, "the shipped scenario changed");
    assert_finite_or_err(Scenario::parse("tiny-mass.toml", &text), |sc| sc.robot.l().to_vec());
}

/// app::run used to return Ok with Summary::initial_error = NaN when the loop stopped before its
/// first sample (track start with orthogonal links: the first reverse map fails at t = 0).
/// Scenario::parse now refuses that start up front, naming track.start.theta.
#[test]
fn regression_run_initial_error_nan() {
    let text = SCENARIO
        .replace(
            "start = { x0 = 0.9, y0 = 1.1, theta = [0.0, 0.39269908169872414] }",
            "start = { x0 = 0.9, y0 = 1.1, theta = [0.0, 1.5707963267948966] }",
        )
        .replace("dt = 0.001", "dt = 0.05");
    let sc = match Scenario::parse("stop-at-zero.toml", &text) {
        Err(e) => {
            assert!(e.to_string().contains("track.start.theta"), "{e}");
            return;
        }
        Ok(sc) => sc,
    };
    let mut csv = Vec::new();
    let s = app::run(&resolve(&sc).unwrap(), Impl::Auto, &mut csv).unwrap();
    assert!(s.stopped.is_some(), "{s:?}");
    assert_eq!(s.rows, 0, "{s:?}");
    assert!(
        s.initial_error.is_finite(),
        "initial_error = {} with {} rows",
        s.initial_error,
        s.rows
    );
}

/// A duration/dt ratio past 1e8 steps used to be accepted and run (a practical hang, e.g.
/// duration = 1e300 with dt = 0.001): Scenario::parse now rejects it, naming sim.dt.
#[test]
fn regression_scenario_huge_duration() {
    let text = SCENARIO.replace("duration = 10.0", "duration = 1e300");
    assert_ne!(text, SCENARIO, "the shipped scenario changed");
    match Scenario::parse("huge-duration.toml", &text) {
        Ok(sc) => panic!("accepted duration {:?} with dt {}", sc.duration, sc.dt),
        Err(e) => assert!(e.to_string().contains("sim.dt"), "error does not name sim.dt: {e}"),
    }
}

/// simulate::track applies the same cap to a plan built directly (1e10 steps of 1e-9 s).
#[test]
fn regression_track_step_cap() {
    let robot = Robot::new(vec![small_rod()], 0.0).unwrap();
    let mut gm = Generic::new(&robot).unwrap();
    let goal = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0];
    let plan = Plan::new(&mut gm, &goal, &goal, 10.0).unwrap();
    let r = track(&robot, &plan, &goal, &TrackConfig::new(1e-9, vec![-2.0]), |_| Ok(()));
    match r {
        Ok(steps) => panic!("ran {steps} steps"),
        Err(e) => assert!(e.to_string().contains("sim.dt"), "error does not name sim.dt: {e}"),
    }
}
