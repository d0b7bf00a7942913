//! The data that flows through the flat maps and the controller, shared by every implementation.
//!
//! Layouts (n passive links, K = 2n + 2):
//! - CP_n jet: `cx[k] = x_n^[k]`, `cy[k] = y_n^[k]`, plain derivatives (not Taylor coefficients).
//!   The flat map reads orders 0..=2n+2; the reverse map writes orders 0..=2n+1.
//! - Extended state (length 4n + 4): `[x0, y0, θ1..θn, ẋ0, ẏ0, θ̇1..θ̇n, ζ_n^(0)..ζ_n^(2n-1)]`.

use crate::error::Result;
use crate::model::state::Layout;
use crate::validate::check_len_for;

/// Length of the extended state for n passive links (see [`Layout`] for its parts).
pub const fn state_len(n: usize) -> usize {
    Layout::new(n).extended_len()
}

/// Number of CP_n derivatives the flat map reads (orders 0..=2n+2).
pub const fn flat_jet_len(n: usize) -> usize {
    2 * n + 3
}

/// Number of CP_n derivatives the reverse map writes (orders 0..=2n+1).
pub const fn state_jet_len(n: usize) -> usize {
    2 * n + 2
}

/// The names of [`FlatOutput`]'s vector fields in the order their lengths are checked.
pub const FLAT_FIELDS: [&str; 6] = [
    "FlatOutput.q",
    "FlatOutput.qd",
    "FlatOutput.thdd",
    "FlatOutput.zeta",
    "FlatOutput.xi",
    "FlatOutput.lrap",
];

/// Everything the flat map returns.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatOutput {
    /// q = (x0, y0, θ1..θn), angles in (-π, π].
    pub q: Vec<f64>,
    /// q̇.
    pub qd: Vec<f64>,
    /// (ẍ0, ÿ0).
    pub base_acc: [f64; 2],
    /// (a_x, a_y) = (ẍ0, ÿ0 + g0).
    pub a: [f64; 2],
    /// (¹ẍ0, ¹ÿ0): a in the frame of link 1.
    pub frame_acc: [f64; 2],
    /// θ̈1..θ̈n.
    pub thdd: Vec<f64>,
    /// ζ_n^(0..2n).
    pub zeta: Vec<f64>,
    /// ξ_n^(0..2n) (ξ^(0) = 0).
    pub xi: Vec<f64>,
    /// LRAP accelerations ζ_1^(0)..ζ_n^(0).
    pub lrap: Vec<f64>,
}

impl FlatOutput {
    /// Zeroed output sized for n links.
    pub fn new(n: usize) -> Self {
        FlatOutput {
            q: vec![0.0; Layout::new(n).q_len()],
            qd: vec![0.0; Layout::new(n).q_len()],
            base_acc: [0.0; 2],
            a: [0.0; 2],
            frame_acc: [0.0; 2],
            thdd: vec![0.0; n],
            zeta: vec![0.0; 2 * n + 1],
            xi: vec![0.0; 2 * n + 1],
            lrap: vec![0.0; n],
        }
    }

    /// `WrongLength` naming the first field (in [`FLAT_FIELDS`] order) not sized for n links.
    pub fn check_shape(&self, n: usize) -> Result<()> {
        let fields = [
            (&self.q, n + 2),
            (&self.qd, n + 2),
            (&self.thdd, n),
            (&self.zeta, 2 * n + 1),
            (&self.xi, 2 * n + 1),
            (&self.lrap, n),
        ];
        for (what, (v, expected)) in FLAT_FIELDS.iter().zip(fields) {
            check_len_for(what, n, v, expected)?;
        }
        Ok(())
    }

    /// The extended state (q, q̇, ζ^(0..2n-1)) this output describes.
    pub fn ext_state_into(&self, out: &mut [f64]) {
        let n = self.thdd.len();
        let l = Layout::new(n);
        out[l.q()].copy_from_slice(&self.q);
        out[l.qd()].copy_from_slice(&self.qd);
        out[l.zeta()].copy_from_slice(&self.zeta[..2 * n]);
    }

    /// Allocating twin of [`FlatOutput::ext_state_into`].
    pub fn ext_state(&self) -> Vec<f64> {
        let mut s = vec![0.0; state_len(self.thdd.len())];
        self.ext_state_into(&mut s);
        s
    }
}

/// What one controller step returns (Eq. 33).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ControlOutput {
    /// (a_x, a_y) = (ẍ0, ÿ0 + g0) to apply.
    pub a: [f64; 2],
    /// (f, g) = (¹ẍ0, ¹ÿ0).
    pub frame_acc: [f64; 2],
    /// d/dt ζ_n^(0..2n-1).
    pub zeta_dot: Vec<f64>,
}

impl ControlOutput {
    /// Zeroed output sized for n links.
    pub fn new(n: usize) -> Self {
        ControlOutput {
            a: [0.0; 2],
            frame_acc: [0.0; 2],
            zeta_dot: vec![0.0; 2 * n],
        }
    }
}

/// What one closed-loop right-hand side needs: the actual CP_n jet, the tracking law's new
/// input and the controller's output for it ([`crate::maps::FlatMaps::track_step_into`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrackStep {
    /// Actual CP_n derivatives 0..=2n+1 (the reverse map), x then y.
    pub cp: [Vec<f64>; 2],
    /// New input u = CP_d^[2n+2] + Σ_j w_j (CP_d^\[j\] − CP^\[j\]) per axis.
    pub u: [f64; 2],
    /// (a_x, a_y) = (ẍ0, ÿ0 + g0) to apply.
    pub a: [f64; 2],
    /// (f, g) = (¹ẍ0, ¹ÿ0).
    pub frame_acc: [f64; 2],
    /// d/dt ζ_n^(0..2n-1).
    pub zeta_dot: Vec<f64>,
}

impl TrackStep {
    /// Zeroed output sized for n links.
    pub fn new(n: usize) -> Self {
        let k = state_jet_len(n);
        TrackStep {
            cp: [vec![0.0; k], vec![0.0; k]],
            u: [0.0; 2],
            a: [0.0; 2],
            frame_acc: [0.0; 2],
            zeta_dot: vec![0.0; 2 * n],
        }
    }
}
