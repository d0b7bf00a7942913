//! The [`FlatMaps`] trait: one interface over the flat map, its inverses and the Eq. (33)
//! controller, whichever implementation provides them (the generic jets for any n, or a
//! generated straight-line module through [`Generated`](super::Generated)), with the closed-loop
//! step every implementation shares.

use crate::error::{InputError, Result};
use crate::maps::data::{flat_jet_len, state_jet_len, ControlOutput, FlatOutput, TrackStep};
use crate::maps::generic::Generic;
use crate::validate::{check_axis_pair, check_len_for};

/// The flat maps and controller, whichever implementation provides them.
pub trait FlatMaps: Send {
    /// Number of passive links.
    fn n(&self) -> usize;
    /// "generic" or "generated".
    fn kind(&self) -> &'static str;
    /// CP_n jet (orders 0..=2n+2) → state, controller states, LRAP accelerations.
    fn flat_map_into(&mut self, sigma: &[f64], cx: &[f64], cy: &[f64], out: &mut FlatOutput) -> Result<()>;
    /// Extended state → CP_n derivatives 0..=2n+1.
    fn state_to_flat_into(&mut self, state: &[f64], cx: &mut [f64], cy: &mut [f64]) -> Result<()>;
    /// One controller step (Eq. 33).
    fn controller_into(&mut self, state: &[f64], u: [f64; 2], out: &mut ControlOutput) -> Result<()>;
    /// f = ¹ẍ0.
    fn f(&mut self, state: &[f64]) -> Result<f64>;
    /// g = ¹ÿ0 for input u.
    fn g(&mut self, state: &[f64], u: [f64; 2]) -> Result<f64>;
    /// One closed-loop right-hand side: `out.cp` = the reverse map of `state`, the tracking law
    /// `out.u[axis]` = `reference[axis][2n+2]` + Σ_j `gains[j]`·(`reference[axis][j]` − `out.cp[axis][j]`),
    /// then the controller step for that u. `reference[axis]` holds the planned CP_n
    /// derivatives 0..=2n+2, `gains` the 2n+2 gains. The errors are those of
    /// [`FlatMaps::state_to_flat_into`] followed by [`FlatMaps::controller_into`].
    fn track_step_into(
        &mut self,
        state: &[f64],
        reference: [&[f64]; 2],
        gains: &[f64],
        out: &mut TrackStep,
    ) -> Result<()> {
        let n = self.n();
        check_track_shapes(n, reference, gains, out)?;
        {
            let [cx, cy] = &mut out.cp;
            self.state_to_flat_into(state, cx, cy)?;
        }
        out.u = tracking_law(reference, gains, &out.cp);
        let mut ctl = ControlOutput {
            a: [0.0; 2],
            frame_acc: [0.0; 2],
            zeta_dot: std::mem::take(&mut out.zeta_dot),
        };
        let r = self.controller_into(state, out.u, &mut ctl);
        out.zeta_dot = ctl.zeta_dot;
        r?;
        out.a = ctl.a;
        out.frame_acc = ctl.frame_acc;
        Ok(())
    }
}

/// u[axis] = reference[axis][K] + Σ_j gains[j]·(reference[axis][j] − cp[axis][j]), K = gains.len().
fn tracking_law(reference: [&[f64]; 2], gains: &[f64], cp: &[Vec<f64>; 2]) -> [f64; 2] {
    let k = gains.len();
    let mut u = [0.0; 2];
    for axis in 0..2 {
        let mut v = reference[axis][k];
        for j in 0..k {
            v += gains[j] * (reference[axis][j] - cp[axis][j]);
        }
        u[axis] = v;
    }
    u
}

/// Lengths of the closed-loop step's reference jets, gains and output vectors.
pub(super) fn check_track_shapes(n: usize, reference: [&[f64]; 2], gains: &[f64], out: &TrackStep) -> Result<()> {
    for r in reference {
        if r.len() != flat_jet_len(n) {
            return Err(InputError::WrongLength {
                what: "reference",
                n: Some(n),
                expected: flat_jet_len(n),
                got: r.len(),
            }
            .into());
        }
    }
    if gains.len() != state_jet_len(n) {
        return Err(InputError::WrongLength {
            what: "gains",
            n: Some(n),
            expected: state_jet_len(n),
            got: gains.len(),
        }
        .into());
    }
    let len = state_jet_len(n);
    check_axis_pair("cx/cy", n, &out.cp[0], &out.cp[1], len)?;
    check_len_for("zeta_dot", n, &out.zeta_dot, 2 * n)?;
    Ok(())
}

impl FlatMaps for Generic {
    fn n(&self) -> usize {
        Generic::n(self)
    }
    fn kind(&self) -> &'static str {
        "generic"
    }
    fn flat_map_into(&mut self, sigma: &[f64], cx: &[f64], cy: &[f64], out: &mut FlatOutput) -> Result<()> {
        Generic::flat_map_into(self, sigma, cx, cy, out)
    }
    fn state_to_flat_into(&mut self, state: &[f64], cx: &mut [f64], cy: &mut [f64]) -> Result<()> {
        Generic::state_to_flat_into(self, state, cx, cy)
    }
    fn controller_into(&mut self, state: &[f64], u: [f64; 2], out: &mut ControlOutput) -> Result<()> {
        Generic::controller_into(self, state, u, out)
    }
    fn f(&mut self, state: &[f64]) -> Result<f64> {
        Generic::f(self, state)
    }
    fn g(&mut self, state: &[f64], u: [f64; 2]) -> Result<f64> {
        Generic::g(self, state, u)
    }
}
