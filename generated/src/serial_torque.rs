//! The joint torques of a serial base ([`Serial`]) on board: Newton–Euler along the chain, for
//! firmware that turns the tracker's base acceleration and the chain's reaction into motor
//! commands. No allocation, no panic, fixed sizes; `codegen`'s C twin (`xynr_serial_torques` in
//! `xynr_serial.{h,c}`, from `codegen/src/emit_serial_torque.rs`) runs the same operations in the
//! same order and gives the same bits (`tests/tests/serial_torque_on_board.rs`).
//!
//! The rules are the runtime's `SerialDynamics::arm_torques` (docs/firmware.md): body k is what
//! joint k moves; an R joint's link has a mass m_k, a centre of mass c_k along the link from its
//! joint and an inertia I_k about it, a P joint's carriage is a point mass at the slide's end.
//! The forward pass carries every pivot's position, velocity and acceleration out from the
//! origin; the backward pass sums, from the tip inward, the force F_k = Σ_{b ≥ k} m_b (a_b +
//! g0 ŷ) + f and the moment about the origin, with f the force the arm's end exerts on the chain
//! (the tracker's force output, Eq. (3)). An R joint's torque is the moment about its pivot, a P
//! joint's force F_k · u_k along its axis. Without masses (`None`) τ = Jᵀ f.

use crate::contract::math;
use crate::serial::{Serial, SerialFault, SERIAL_MAX, SERIAL_P};

/// The inertia of a serial base's bodies, one entry per joint, laid out as the C twin's
/// `xynr_serial_masses`. Entries past the base's m are not read.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SerialMasses {
    /// Each body's mass (kg), positive.
    pub mass: [f64; SERIAL_MAX],
    /// R: the centre of mass along the link from its joint, between 0 and the link length (m);
    /// P: not read (the carriage's mass sits at the slide's end).
    pub com: [f64; SERIAL_MAX],
    /// R: the inertia about the centre of mass (kg m²), non-negative; P: not read.
    pub inertia: [f64; SERIAL_MAX],
}

impl SerialMasses {
    /// Whether the masses fit `base` (itself valid): every mass positive and finite; an R
    /// body's centre of mass finite, on its link (0..=length, a zero-length link's at or beyond
    /// the joint) and its inertia finite and non-negative.
    pub fn is_valid(&self, base: &Serial) -> bool {
        if !base.is_valid() {
            return false;
        }
        // is_valid has bounded m
        (0..base.m as usize).all(|k| {
            let mass = self.mass[k].is_finite() && self.mass[k] > 0.0;
            if base.kind[k] == SERIAL_P {
                return mass;
            }
            let (c, len, i) = (self.com[k], base.link[k], self.inertia[k]);
            mass && c.is_finite() && c >= 0.0 && (len == 0.0 || c <= len) && i.is_finite() && i >= 0.0
        })
    }
}

/// One joint after the forward pass: its pivot and the point after it as [[x, ẋ, ẍ], [y, ẏ, ÿ]],
/// the link direction's angle, rate and acceleration, and the unit axis (P: the slide's; R: the
/// link's).
#[derive(Clone, Copy)]
struct Frame {
    pivot: [[f64; 3]; 2],
    end: [[f64; 3]; 2],
    angle: [f64; 3],
    axis: [f64; 2],
}

const FRAME0: Frame = Frame {
    pivot: [[0.0; 3]; 2],
    end: [[0.0; 3]; 2],
    angle: [0.0; 3],
    axis: [0.0; 2],
};

fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

impl Serial {
    /// The forward pass along (q, q̇, q̈): for a frame turning at ω, α carrying a point at r from
    /// the pivot that slides at ṡ, s̈ along u, v = v_pivot + ṡ u + ω ẑ × r and
    /// a = a_pivot + s̈ u + 2 ω ṡ ẑ × u + α ẑ × r − ω² r.
    fn frames(
        &self,
        m: usize,
        q: &[f64; SERIAL_MAX],
        qd: &[f64; SERIAL_MAX],
        qdd: &[f64; SERIAL_MAX],
    ) -> [Frame; SERIAL_MAX] {
        let mut out = [FRAME0; SERIAL_MAX];
        let mut point = [[self.origin[0], 0.0, 0.0], [self.origin[1], 0.0, 0.0]];
        let mut angle = [0.0; 3];
        for k in 0..m {
            let pivot = point;
            let (s, c, r, slide) = if self.kind[k] == SERIAL_P {
                let (s, c) = (math::sin(angle[0] + self.axis[k]), math::cos(angle[0] + self.axis[k]));
                let d = q[k] + self.link[k];
                (s, c, [c * d, s * d], [qd[k], qdd[k]])
            } else {
                angle = [angle[0] + q[k], angle[1] + qd[k], angle[2] + qdd[k]];
                let (s, c) = (math::sin(angle[0]), math::cos(angle[0]));
                (s, c, [c * self.link[k], s * self.link[k]], [0.0, 0.0])
            };
            let u = [c, s];
            let [w, al] = [angle[1], angle[2]];
            let (pu, pr) = ([-u[1], u[0]], [-r[1], r[0]]);
            for i in 0..2 {
                point[i][0] = pivot[i][0] + r[i];
                point[i][1] = pivot[i][1] + slide[0] * u[i] + w * pr[i];
                point[i][2] = pivot[i][2] + slide[1] * u[i] + 2.0 * w * slide[0] * pu[i] + al * pr[i] - w * w * r[i];
            }
            out[k] = Frame {
                pivot,
                end: point,
                angle,
                axis: u,
            };
        }
        out
    }

    /// The joint torques (N m for R joints, N for P joints) that move the arm along (q, q̇, q̈)
    /// under gravity `g0` along −y while its end exerts `f` on the chain (the tracker's force
    /// output); `masses` the bodies' inertia, `None` for a massless arm (τ = Jᵀ f). q̈ is what
    /// [`Serial::joint_acceleration`] gives for the tracker's base acceleration. Entries past m
    /// are zero.
    pub fn torques(
        &self,
        masses: Option<&SerialMasses>,
        g0: f64,
        q: &[f64; SERIAL_MAX],
        qd: &[f64; SERIAL_MAX],
        qdd: &[f64; SERIAL_MAX],
        f: [f64; 2],
    ) -> Result<[f64; SERIAL_MAX], SerialFault> {
        if !self.is_valid() {
            return Err(SerialFault::Invalid);
        }
        if masses.is_some_and(|w| !w.is_valid(self)) {
            return Err(SerialFault::Masses);
        }
        // is_valid has bounded m
        let m = self.m as usize;
        if !(all_finite(&q[..m]) && all_finite(&qd[..m]) && all_finite(&qdd[..m]) && all_finite(&[g0, f[0], f[1]])) {
            return Err(SerialFault::NonFinite);
        }
        let frames = self.frames(m, q, qd, qdd);
        let cross = |r: [f64; 2], f: [f64; 2]| r[0] * f[1] - r[1] * f[0];
        let last = frames[m - 1].end;
        // the subtree's force and its moment about the world origin, from the tip inward
        let mut force = f;
        let mut moment = cross([last[0][0], last[1][0]], f);
        let mut out = [0.0; SERIAL_MAX];
        for k in (0..m).rev() {
            let fr = &frames[k];
            if let Some(w) = masses {
                let (r, acc, spin) = if self.kind[k] == SERIAL_P {
                    ([fr.end[0][0], fr.end[1][0]], [fr.end[0][2], fr.end[1][2]], 0.0)
                } else {
                    let (u, com, [wr, al]) = (fr.axis, w.com[k], [fr.angle[1], fr.angle[2]]);
                    let r = [fr.pivot[0][0] + com * u[0], fr.pivot[1][0] + com * u[1]];
                    let acc = [
                        fr.pivot[0][2] - al * com * u[1] - wr * wr * com * u[0],
                        fr.pivot[1][2] + al * com * u[0] - wr * wr * com * u[1],
                    ];
                    (r, acc, w.inertia[k] * al)
                };
                let load = [w.mass[k] * acc[0], w.mass[k] * (acc[1] + g0)];
                force = [force[0] + load[0], force[1] + load[1]];
                moment += cross(r, load) + spin;
            }
            out[k] = if self.kind[k] == SERIAL_P {
                force[0] * fr.axis[0] + force[1] * fr.axis[1]
            } else {
                moment - cross([fr.pivot[0][0], fr.pivot[1][0]], force)
            };
        }
        if !all_finite(&out) {
            return Err(SerialFault::NonFinite);
        }
        Ok(out)
    }
}
