//! Fixtures shared by plan/'s unit tests: the paper's RR base and extended rest states.

use crate::model::base::{Base, BaseKind, Elbow};
use crate::model::state::Layout;

/// Links upright.
pub(super) const UP: f64 = std::f64::consts::FRAC_PI_2;

/// Extended rest state: base (x0, y0), link angles, ζ_n^(0) = zeta0.
pub(super) fn rest_state(n: usize, base: [f64; 2], theta: &[f64], zeta0: f64) -> Vec<f64> {
    let mut s = vec![0.0; 4 * n + 4];
    (s[0], s[1]) = (base[0], base[1]);
    s[2..2 + n].copy_from_slice(theta);
    s[Layout::new(n).zeta_at(0)] = zeta0;
    s
}

/// The paper's two-link robot at rest upright at `base` with gravity (ζ_2^(0) = g0 = 9.81).
pub(super) fn upright(base: [f64; 2]) -> Vec<f64> {
    rest_state(2, base, &[UP, UP], 9.81)
}

/// The paper's RR arm (a1 = 3.5 m, a2 = 2.5 m, right elbow).
pub(super) fn rr() -> Base {
    Base::new(BaseKind::RR {
        a1: 3.5,
        a2: 2.5,
        elbow: Elbow::Right,
    })
    .unwrap()
}
