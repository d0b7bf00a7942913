//! Shared test fixtures for the cross-crate tests: random robots, states and jets from a seeded
//! generator, angle differences, the well-conditioned filter, the plant tests' integrator
//! ([`dopri5`]) and the C compiler of the tests that build the committed C ([`c`]). Comparisons use `approx` (re-exported here) with explicit `epsilon` (absolute)
//! and `max_relative` tolerances.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use runtime::{PassiveLink, Robot};

pub mod c;
pub mod dopri5;

pub use approx::{assert_abs_diff_eq, assert_relative_eq, relative_eq};
pub use rand::SeedableRng;
pub type TestRng = ChaCha8Rng;

pub fn rng(seed: u64) -> TestRng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Random links of physical size: mass 0.3..3, centre of mass 0.2..0.8 from the hinge, inertia
/// about the centre of mass 0.1..1.5 times m·d²; the hinge of the next link left unset.
pub fn random_links(rng: &mut TestRng, n: usize) -> Vec<PassiveLink> {
    (0..n)
        .map(|_| {
            let mass = rng.gen_range(0.3..3.0);
            let com = rng.gen_range(0.2..0.8);
            let inertia = mass * com * com * rng.gen_range(0.1..1.5);
            PassiveLink {
                mass,
                com,
                inertia,
                spacing: None,
            }
        })
        .collect()
}

/// A random chain of n links hinged at centres of percussion (spacing derived from the hinge).
pub fn random_robot(rng: &mut TestRng, n: usize, g0: f64) -> Robot {
    Robot::new(random_links(rng, n), g0).expect("random links are valid")
}

/// A random extended state with no adjacent link pair near orthogonal and ζ_n^(0) away from 0.
pub fn random_state(rng: &mut TestRng, n: usize) -> Vec<f64> {
    let mut s = vec![0.0; 4 * n + 4];
    s[0] = rng.gen_range(-2.0..2.0);
    s[1] = rng.gen_range(-2.0..2.0);
    let mut th = rng.gen_range(-3.0..3.0);
    for i in 0..n {
        s[2 + i] = th;
        th += rng.gen_range(-1.0..1.0);
    }
    s[n + 2] = rng.gen_range(-1.0..1.0);
    s[n + 3] = rng.gen_range(-1.0..1.0);
    for i in 0..n {
        s[n + 4 + i] = rng.gen_range(-1.0..1.0);
    }
    let sign = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
    s[2 * n + 4] = sign * rng.gen_range(1.0..4.0);
    for k in 1..2 * n {
        s[2 * n + 4 + k] = rng.gen_range(-1.0..1.0);
    }
    s
}

/// A random extended state that is often close to a singularity: with probability 1/4 pushed
/// near (not onto) a dynamic singularity (ζ_n^(0) of 0.02..0.2), and with probability 1/4 near a
/// configuration singularity (two adjacent links within 0.05..0.3 rad of orthogonal, a small
/// pivot). The comparisons of implementations draw from it so that conditioning is exercised.
pub fn near_singular_state(rng: &mut TestRng, n: usize) -> Vec<f64> {
    let mut s = random_state(rng, n);
    if rng.gen_bool(0.25) {
        let z = rng.gen_range(0.02..0.2);
        s[2 * n + 4] = s[2 * n + 4].signum() * z;
    }
    if n >= 2 && rng.gen_bool(0.25) {
        let i = rng.gen_range(0..n - 1);
        let d = rng.gen_range(0.05..0.3);
        let side = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
        s[3 + i] = s[2 + i] + side * (std::f64::consts::FRAC_PI_2 - d);
    }
    s
}

/// A random CP_n jet of orders 0..=2n+2 whose acceleration is away from -g.
pub fn random_jet(rng: &mut TestRng, n: usize, g0: f64) -> (Vec<f64>, Vec<f64>) {
    let len = 2 * n + 3;
    let mut cx: Vec<f64> = (0..len).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let mut cy: Vec<f64> = (0..len).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let ang: f64 = rng.gen_range(-3.0..3.0);
    let mag = rng.gen_range(1.5..4.0);
    cx[2] = mag * ang.cos();
    cy[2] = mag * ang.sin() - g0;
    (cx, cy)
}

/// Angle difference wrapped to (-π, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// True when every LRAP acceleration exceeds 0.2 m/s² and no adjacent links are within ~80° of
/// orthogonal. Random states outside this set are valid but ill-conditioned (the maps divide by
/// these quantities to high powers), so tight-tolerance comparisons skip them; the singular-input
/// tests cover the rest.
pub fn well_conditioned(gm: &mut runtime::Generic, state: &[f64]) -> bool {
    let n = gm.n();
    let Ok(lrap) = gm.lrap_of_state(state) else {
        return false;
    };
    let cos_ok = (0..n.saturating_sub(1)).all(|i| (state[2 + i] - state[3 + i]).cos().abs() > 0.2);
    cos_ok && lrap.iter().all(|z| z.abs() > 0.2)
}
