//! A serial actuated base of up to [`SERIAL_MAX`] R and P joints on board: its forward
//! kinematics and the joint-rate resolution of a redundant base (more than two joints), q̇ =
//! J⁺ v + (I − J⁺ J) z and q̈ from the same rule differentiated, for firmware that turns the
//! tracker's base acceleration into joint accelerations. No allocation, no panic, fixed sizes;
//! `codegen`'s C twin `xynr_serial.{h,c}` (from `codegen/src/emit_serial.rs`) runs the same
//! operations in the same order and gives the same bits (`tests/tests/serial_on_board.rs`).
//!
//! The geometry and the rule are the runtime's `model::serial` (docs/math.md, "Serial bases"):
//! a running point and link direction start at the origin and at angle 0; an R joint turns the
//! direction by q_k and adds a link of length a_k, a P joint adds (q_k + a_k) along its axis at
//! β_k from the current direction. J⁺ = Jᵀ (J Jᵀ)⁻¹ and the null-space motion z is
//! - [`SERIAL_MIN_SPEED`]: z = 0;
//! - [`SERIAL_JOINT_CENTRE`]: z = −k (q − c), c the middle of [q_min, q_max];
//! - [`SERIAL_ORIENTATION`]: the end-link angle φ = Σ_R q_k follows φ̇_d + k (φ_d − φ) in the null
//!   space of the base point's task.
//!
//! q̈ = ḟ + J⁺ (p̈ − J̇ q̇ − J ḟ), with ḟ the time derivative of the rate rule f(q, v, φ_d, φ̇_d)
//! along (q̇, p̈, φ̇_d, φ̈_d) and v = J q̇. The derivative is exact: the rule runs once on
//! first-order dual numbers (value, derivative), whose value parts are the rule itself, and the
//! Jacobian's derivative parts are J̇, so J̇ q̇ needs no second recursion.

use crate::contract::math;

/// Largest number of joints the on-board resolution takes (the arrays' size).
pub const SERIAL_MAX: usize = 8;

/// [`Serial::kind`]: a revolute joint.
pub const SERIAL_R: i32 = 1;
/// [`Serial::kind`]: a prismatic joint.
pub const SERIAL_P: i32 = 2;

/// [`Serial::redundancy`]: the minimum-norm joint rates (z = 0).
pub const SERIAL_MIN_SPEED: i32 = 0;
/// [`Serial::redundancy`]: drift toward the middle of the joint ranges.
pub const SERIAL_JOINT_CENTRE: i32 = 1;
/// [`Serial::redundancy`]: hold the end-link angle at a target.
pub const SERIAL_ORIENTATION: i32 = 2;

/// Smallest accepted σ_min(J) / σ_max(J), the runtime's `SERIAL_SINGULAR_TOL`: below it the
/// joint rates would exceed a million times the Cartesian ones. On board the ratio comes from
/// the eigenvalues of J Jᵀ (2 × 2, closed form) instead of an SVD, so a pose within rounding of
/// the threshold may be judged differently.
pub const SERIAL_SINGULAR_TOL: f64 = 1e-6;

/// Smallest accepted J_φ N J_φᵀ per revolute joint for the orientation rule (the runtime's).
pub const SERIAL_ORIENTATION_TOL: f64 = 1e-8;

/// Why a resolution returned no joint rates; the C twin's `XYNR_SERIAL_*` codes are the same
/// numbers.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SerialFault {
    /// An input or a result is not finite (the flat map's overflow code).
    NonFinite = 200,
    /// The base data are unusable ([`Serial::is_valid`] is false).
    Invalid = 211,
    /// σ_min(J) / σ_max(J) < [`SERIAL_SINGULAR_TOL`]: the joints cannot move the base point in
    /// every direction.
    Singular = 212,
    /// The orientation rule cannot turn the end link while the base point is held.
    Orientation = 213,
    /// The bodies' masses do not fit the base ([`crate::SerialMasses::is_valid`] is false).
    Masses = 214,
}

impl core::fmt::Display for SerialFault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            SerialFault::NonFinite => "an input or a result is not finite",
            SerialFault::Invalid => "the serial base's data are invalid",
            SerialFault::Singular => "the base Jacobian is singular: the base point cannot move in every direction",
            SerialFault::Orientation => "the end-link angle cannot turn while the base point is held",
            SerialFault::Masses => "the serial base's masses are invalid or do not fit its joints",
        })
    }
}

#[cfg(feature = "std")]
impl std::error::Error for SerialFault {}

/// A serial base as firmware holds it, laid out as the C twin's `xynr_serial`. Entries past `m`
/// are not read.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Serial {
    /// The number of joints, 2..=[`SERIAL_MAX`].
    pub m: i32,
    /// Each joint's type, [`SERIAL_R`] or [`SERIAL_P`], joint 1 first.
    pub kind: [i32; SERIAL_MAX],
    /// [`SERIAL_MIN_SPEED`], [`SERIAL_JOINT_CENTRE`] or [`SERIAL_ORIENTATION`] (the last two
    /// need m > 2).
    pub redundancy: i32,
    /// Where the first joint sits (m).
    pub origin: [f64; 2],
    /// R: the link length a_k ≥ 0; P: the fixed offset along the slide (m).
    pub link: [f64; SERIAL_MAX],
    /// P: the slide's axis angle β_k from the carrying link's direction (rad); R: not read.
    pub axis: [f64; SERIAL_MAX],
    /// The joint ranges (read by the joint-centre rule only, which needs q_min < q_max).
    pub q_min: [f64; SERIAL_MAX],
    /// See [`Serial::q_min`].
    pub q_max: [f64; SERIAL_MAX],
    /// The redundancy rule's gain k ≥ 0 (1/s; not read by the minimum-speed rule).
    pub gain: f64,
}

/// A first-order dual number: a value and its time derivative.
#[derive(Clone, Copy)]
struct D {
    v: f64,
    d: f64,
}

const ZERO: D = D { v: 0.0, d: 0.0 };

fn dual(v: f64, d: f64) -> D {
    D { v, d }
}
fn add(a: D, b: D) -> D {
    D {
        v: a.v + b.v,
        d: a.d + b.d,
    }
}
fn sub(a: D, b: D) -> D {
    D {
        v: a.v - b.v,
        d: a.d - b.d,
    }
}
fn mul(a: D, b: D) -> D {
    D {
        v: a.v * b.v,
        d: a.d * b.v + a.v * b.d,
    }
}
fn scale(a: D, k: f64) -> D {
    D { v: a.v * k, d: a.d * k }
}
fn div(a: D, b: D) -> D {
    let q = a.v / b.v;
    D {
        v: q,
        d: (a.d - q * b.d) / b.v,
    }
}

/// The Jacobian's columns ∂p/∂q_k and J Jᵀ's inverse (row-major, symmetric) along the motion.
struct Pinv {
    cols: [[D; 2]; SERIAL_MAX],
    inv: [[D; 2]; 2],
}

impl Pinv {
    /// J⁺ w = Jᵀ (J Jᵀ)⁻¹ w.
    fn apply(&self, m: usize, w: [D; 2], out: &mut [D; SERIAL_MAX]) {
        let y0 = add(mul(self.inv[0][0], w[0]), mul(self.inv[0][1], w[1]));
        let y1 = add(mul(self.inv[1][0], w[0]), mul(self.inv[1][1], w[1]));
        for k in 0..m {
            out[k] = add(mul(self.cols[k][0], y0), mul(self.cols[k][1], y1));
        }
    }
    /// N z = z − J⁺ (J z).
    fn project(&self, m: usize, z: &[D; SERIAL_MAX], out: &mut [D; SERIAL_MAX]) {
        let mut jz = [ZERO; 2];
        for k in 0..m {
            jz[0] = add(jz[0], mul(self.cols[k][0], z[k]));
            jz[1] = add(jz[1], mul(self.cols[k][1], z[k]));
        }
        let mut back = [ZERO; SERIAL_MAX];
        self.apply(m, jz, &mut back);
        for k in 0..m {
            out[k] = sub(z[k], back[k]);
        }
    }
}

fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

impl Serial {
    fn joints(&self) -> usize {
        // is_valid has bounded m
        self.m as usize
    }

    /// Whether the data are usable: 2 ≤ m ≤ [`SERIAL_MAX`], known joint types, finite values,
    /// R links ≥ 0, a known rule; a redundancy rule only for m > 2 with a finite gain ≥ 0; the
    /// joint-centre rule with q_min < q_max for every joint; the orientation rule with an R joint.
    pub fn is_valid(&self) -> bool {
        if self.m < 2 || self.m > SERIAL_MAX as i32 {
            return false;
        }
        let m = self.m as usize;
        let mut revolute = false;
        for k in 0..m {
            let ok = match self.kind[k] {
                SERIAL_R => self.link[k].is_finite() && self.link[k] >= 0.0,
                SERIAL_P => self.link[k].is_finite() && self.axis[k].is_finite(),
                _ => false,
            };
            if !ok {
                return false;
            }
            revolute = revolute || self.kind[k] == SERIAL_R;
        }
        if !all_finite(&self.origin) {
            return false;
        }
        let rule = match self.redundancy {
            SERIAL_MIN_SPEED => return true,
            SERIAL_JOINT_CENTRE => {
                (0..m).all(|k| self.q_min[k].is_finite() && self.q_max[k].is_finite() && self.q_min[k] < self.q_max[k])
            }
            SERIAL_ORIENTATION => revolute,
            _ => false,
        };
        rule && m > 2 && self.gain.is_finite() && self.gain >= 0.0
    }

    /// The base point, the Jacobian's columns and the end-link angle along q(t), each with its
    /// time derivative (q given as value and rate).
    fn chain(&self, q: &[D; SERIAL_MAX]) -> ([D; 2], [[D; 2]; SERIAL_MAX], D) {
        let m = self.joints();
        let mut x = [dual(self.origin[0], 0.0), dual(self.origin[1], 0.0)];
        let mut phi = ZERO;
        let mut pivots = [[ZERO; 2]; SERIAL_MAX];
        let mut cols = [[ZERO; 2]; SERIAL_MAX];
        for k in 0..m {
            pivots[k] = x;
            let (dir, d) = if self.kind[k] == SERIAL_R {
                phi = add(phi, q[k]);
                (phi, dual(self.link[k], 0.0))
            } else {
                (add(phi, dual(self.axis[k], 0.0)), add(q[k], dual(self.link[k], 0.0)))
            };
            let (s, c) = (math::sin(dir.v), math::cos(dir.v));
            let e = [dual(c, -(s * dir.d)), dual(s, c * dir.d)];
            x = [add(x[0], mul(e[0], d)), add(x[1], mul(e[1], d))];
            if self.kind[k] == SERIAL_P {
                cols[k] = e;
            }
        }
        for k in 0..m {
            if self.kind[k] == SERIAL_R {
                cols[k] = [sub(pivots[k][1], x[1]), sub(x[0], pivots[k][0])];
            }
        }
        (x, cols, phi)
    }

    /// The base point p(q), its velocity J q̇ and the end-link angle φ (the sum of the R joints).
    pub fn forward(
        &self,
        q: &[f64; SERIAL_MAX],
        qd: &[f64; SERIAL_MAX],
    ) -> Result<([f64; 2], [f64; 2], f64), SerialFault> {
        if !self.is_valid() {
            return Err(SerialFault::Invalid);
        }
        let m = self.joints();
        if !(all_finite(&q[..m]) && all_finite(&qd[..m])) {
            return Err(SerialFault::NonFinite);
        }
        let mut qx = [ZERO; SERIAL_MAX];
        for k in 0..m {
            qx[k] = dual(q[k], qd[k]);
        }
        let (x, _, phi) = self.chain(&qx);
        let out = ([x[0].v, x[1].v], [x[0].d, x[1].d], phi.v);
        if !all_finite(&[out.0[0], out.0[1], out.1[0], out.1[1], out.2]) {
            return Err(SerialFault::NonFinite);
        }
        Ok(out)
    }

    /// J⁺ of the columns, after the regularity check on J Jᵀ's eigenvalues.
    fn pinv(&self, cols: [[D; 2]; SERIAL_MAX]) -> Result<Pinv, SerialFault> {
        let (mut a00, mut a01, mut a11) = (ZERO, ZERO, ZERO);
        for c in cols.iter().take(self.joints()) {
            a00 = add(a00, mul(c[0], c[0]));
            a01 = add(a01, mul(c[0], c[1]));
            a11 = add(a11, mul(c[1], c[1]));
        }
        let det = sub(mul(a00, a11), mul(a01, a01));
        // the eigenvalues of J Jᵀ are σ²: λ_max by the stable form, λ_min = det / λ_max
        let gap = a00.v - a11.v;
        let lmax = 0.5 * (a00.v + a11.v + math::sqrt(gap * gap + 4.0 * (a01.v * a01.v)));
        let lmin = det.v / lmax;
        if !(lmax > 0.0 && lmin >= (SERIAL_SINGULAR_TOL * SERIAL_SINGULAR_TOL) * lmax) {
            return Err(SerialFault::Singular);
        }
        let inv = [
            [div(a11, det), div(scale(a01, -1.0), det)],
            [div(scale(a01, -1.0), det), div(a00, det)],
        ];
        Ok(Pinv { cols, inv })
    }

    /// The rate rule f(q, v, φ_d, φ̇_d) on dual numbers; `end` = (φ_d, φ̇_d).
    fn rule(&self, p: &Pinv, q: &[D; SERIAL_MAX], v: [D; 2], end: [D; 2]) -> Result<[D; SERIAL_MAX], SerialFault> {
        let m = self.joints();
        let mut qd = [ZERO; SERIAL_MAX];
        p.apply(m, v, &mut qd);
        let mut nz = [ZERO; SERIAL_MAX];
        if self.redundancy == SERIAL_JOINT_CENTRE {
            let mut z = [ZERO; SERIAL_MAX];
            for k in 0..m {
                let centre = 0.5 * (self.q_min[k] + self.q_max[k]);
                z[k] = scale(sub(dual(centre, 0.0), q[k]), self.gain);
            }
            p.project(m, &z, &mut nz);
            for k in 0..m {
                qd[k] = add(qd[k], nz[k]);
            }
        } else if self.redundancy == SERIAL_ORIENTATION {
            let mut jphi = [ZERO; SERIAL_MAX];
            let mut n_r = 0.0;
            for k in 0..m {
                if self.kind[k] == SERIAL_R {
                    jphi[k] = dual(1.0, 0.0);
                    n_r += 1.0;
                }
            }
            // w = N J_φᵀ, s = J_φ N J_φᵀ
            p.project(m, &jphi, &mut nz);
            let (mut s, mut phi, mut now) = (ZERO, ZERO, ZERO);
            for k in 0..m {
                if self.kind[k] == SERIAL_R {
                    s = add(s, nz[k]);
                    phi = add(phi, q[k]);
                    now = add(now, qd[k]);
                }
            }
            if !(s.v >= SERIAL_ORIENTATION_TOL * n_r) {
                return Err(SerialFault::Orientation);
            }
            let want = add(end[1], scale(sub(end[0], phi), self.gain));
            let step = div(sub(want, now), s);
            for k in 0..m {
                qd[k] = add(qd[k], mul(nz[k], step));
            }
        }
        Ok(qd)
    }

    fn check(&self, q: &[f64; SERIAL_MAX], qd: &[f64; SERIAL_MAX], rest: &[f64]) -> Result<usize, SerialFault> {
        if !self.is_valid() {
            return Err(SerialFault::Invalid);
        }
        let m = self.joints();
        if !(all_finite(&q[..m]) && all_finite(&qd[..m]) && all_finite(rest)) {
            return Err(SerialFault::NonFinite);
        }
        Ok(m)
    }

    /// The joint rates q̇ = J⁺ v + N z for the base velocity `v` at joints `q`; `end` = (φ_d,
    /// φ̇_d), read by the orientation rule only. Entries past m are zero.
    pub fn rates(&self, q: &[f64; SERIAL_MAX], v: [f64; 2], end: [f64; 2]) -> Result<[f64; SERIAL_MAX], SerialFault> {
        let m = self.check(q, q, &[v[0], v[1], end[0], end[1]])?;
        let mut qx = [ZERO; SERIAL_MAX];
        for k in 0..m {
            qx[k] = dual(q[k], 0.0);
        }
        let (_, cols, _) = self.chain(&qx);
        let p = self.pinv(cols)?;
        let f = self.rule(
            &p,
            &qx,
            [dual(v[0], 0.0), dual(v[1], 0.0)],
            [dual(end[0], 0.0), dual(end[1], 0.0)],
        )?;
        let mut out = [0.0; SERIAL_MAX];
        for k in 0..m {
            out[k] = f[k].v;
        }
        if !all_finite(&out) {
            return Err(SerialFault::NonFinite);
        }
        Ok(out)
    }

    /// The joint accelerations q̈ = ḟ + J⁺ (p̈ − J̇ q̇ − J ḟ) for the base acceleration `pdd` at
    /// joints (q, q̇): J q̈ + J̇ q̇ = p̈, and on the rule's own motion q̈ is the rule's time
    /// derivative. `end` = (φ_d, φ̇_d, φ̈_d), read by the orientation rule only. Entries past m
    /// are zero.
    pub fn joint_acceleration(
        &self,
        q: &[f64; SERIAL_MAX],
        qd: &[f64; SERIAL_MAX],
        pdd: [f64; 2],
        end: [f64; 3],
    ) -> Result<[f64; SERIAL_MAX], SerialFault> {
        let m = self.check(q, qd, &[pdd[0], pdd[1], end[0], end[1], end[2]])?;
        let mut qx = [ZERO; SERIAL_MAX];
        for k in 0..m {
            qx[k] = dual(q[k], qd[k]);
        }
        let (_, cols, _) = self.chain(&qx);
        let p = self.pinv(cols)?;
        // v = J q̇ and J̇ q̇ (J̇: the columns' derivative parts)
        let (mut v, mut jd_qd) = ([0.0; 2], [0.0; 2]);
        for k in 0..m {
            for i in 0..2 {
                v[i] += cols[k][i].v * qd[k];
                jd_qd[i] += cols[k][i].d * qd[k];
            }
        }
        let vx = [dual(v[0], pdd[0]), dual(v[1], pdd[1])];
        let f = self.rule(&p, &qx, vx, [dual(end[0], end[1]), dual(end[1], end[2])])?;
        let mut b = [pdd[0] - jd_qd[0], pdd[1] - jd_qd[1]];
        for k in 0..m {
            for (i, bi) in b.iter_mut().enumerate() {
                *bi -= cols[k][i].v * f[k].d;
            }
        }
        // J⁺ b on the value parts alone
        let mut corr = [ZERO; SERIAL_MAX];
        p.apply(m, [dual(b[0], 0.0), dual(b[1], 0.0)], &mut corr);
        let mut out = [0.0; SERIAL_MAX];
        for k in 0..m {
            out[k] = f[k].d + corr[k].v;
        }
        if !all_finite(&out) {
            return Err(SerialFault::NonFinite);
        }
        Ok(out)
    }
}
