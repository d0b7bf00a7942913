//! A general serial actuated base, any chain of revolute (R) and prismatic (P) joints: its
//! forward kinematics, Jacobian J (2×m) and J̇ q̇, and for more than two joints the resolution of
//! the redundant joint rates q̇ = J⁺ v + (I − J⁺ J) z and of q̈ from the same rule differentiated.
//!
//! Geometry (docs/math.md, "Serial bases"): a running point x and a running link direction φ
//! start at the origin and at φ = 0 (the +x axis); joint k, in order, then does
//! - R, link length a_k ≥ 0: φ ← φ + q_k, then x ← x + a_k e(φ);
//! - P, offset a_k, axis angle β_k: x ← x + (q_k + a_k) e(φ + β_k). The slide is mounted on the
//!   link that carries it and turns with it: its axis is fixed in that link's frame, β_k from
//!   the link's direction (before any R joint, the +x axis). By default β = 0 (along the link),
//!   except a P joint directly after another P, which is perpendicular to it (β = previous + π/2),
//!   as a gantry's second slide.
//!
//! with e(α) = (cos α, sin α). The base point (the first passive joint) is x after the last joint
//! and the end-link angle is φ there. The four two-joint kinds of [`crate::model::base`] are
//! RR = R(a1) R(a2), RP = R(0) P(0), PR = P(0) R(a) and PP = P(0) P(0) (the second along +y);
//! they keep their own closed-form code, this module serves every other chain.
//!
//! Past two joints the chain is redundant and the null-space motion z is chosen by
//! [`Redundancy`]. The rule is written once, generically in the dual-number scalar, so that q̈ is
//! its exact time derivative (the derivative part of the same function evaluated along q̇).

use crate::error::{InputError, MapError, Result};
use crate::validate::{check_finite, check_len, check_output};
use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, DualNum};
use std::f64::consts::FRAC_PI_2;

/// One joint's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Revolute: turns the chain by q (rad) about the joint, then a link of fixed length.
    Revolute,
    /// Prismatic: slides by q (m) along its axis.
    Prismatic,
}

impl JointType {
    /// "R" or "P".
    pub fn letter(self) -> char {
        match self {
            JointType::Revolute => 'R',
            JointType::Prismatic => 'P',
        }
    }

    /// The joint of letter `c` ('R' or 'P'), the inverse of [`JointType::letter`]; `None` for any
    /// other character.
    pub fn from_letter(c: char) -> Option<JointType> {
        match c {
            'R' => Some(JointType::Revolute),
            'P' => Some(JointType::Prismatic),
            _ => None,
        }
    }
}

/// One joint of a serial base with the link it carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SerialJoint {
    /// R or P.
    pub kind: JointType,
    /// R: the link length a_k ≥ 0 to the next joint (m); P: a fixed offset a_k along the slide
    /// (m), so that the slide's end is at q_k + a_k.
    pub link: f64,
    /// P: the axis angle β_k from the carrying link's direction (rad); R: unused (0).
    pub axis: f64,
}

impl SerialJoint {
    /// A revolute joint with a link of length `link`.
    pub fn revolute(link: f64) -> Self {
        SerialJoint {
            kind: JointType::Revolute,
            link,
            axis: 0.0,
        }
    }
    /// A prismatic joint with offset `link` and axis angle `axis`.
    pub fn prismatic(link: f64, axis: f64) -> Self {
        SerialJoint {
            kind: JointType::Prismatic,
            link,
            axis,
        }
    }
}

/// The default axis angles of the module docs for a joint sequence: 0, except a P directly
/// after a P, which is the previous slide's axis + π/2.
pub fn default_axes(kinds: &[JointType]) -> Vec<f64> {
    let mut axes = Vec::with_capacity(kinds.len());
    for (k, kind) in kinds.iter().enumerate() {
        let axis = match (kind, k.checked_sub(1).map(|j| kinds[j])) {
            (JointType::Prismatic, Some(JointType::Prismatic)) => axes[k - 1] + FRAC_PI_2,
            _ => 0.0,
        };
        axes.push(axis);
    }
    axes
}

/// How a redundant base (more than two joints) chooses its null-space motion z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Redundancy {
    /// z = 0: the least-squares (minimum-norm) joint rates.
    MinSpeed,
    /// z = −k (q − c), c the middle of the joint ranges: drifts toward the centre in the null
    /// space (needs the joint limits), k in 1/s.
    JointCentre { gain: f64 },
    /// Holds the end-link angle φ at a target φ_d(t): the rates of the base point first, then,
    /// in their null space, the angle's rate φ̇_d + k (φ_d − φ) (task priority), k in 1/s.
    Orientation { gain: f64 },
}

impl Redundancy {
    /// The name used in the scenario file.
    pub fn name(&self) -> &'static str {
        match self {
            Redundancy::MinSpeed => "min_speed",
            Redundancy::JointCentre { .. } => "joint_centre",
            Redundancy::Orientation { .. } => "orientation",
        }
    }
}

/// Smallest accepted σ_min(J) / σ_max(J): below it the base counts as singular (joint rates would
/// exceed a million times the Cartesian ones, and the rule's (J Jᵀ)⁻¹ would lose half the digits).
pub const SERIAL_SINGULAR_TOL: f64 = 1e-6;

/// Smallest accepted s = J_φ N J_φᵀ / (number of R joints) for the orientation task: below it the
/// end-link angle cannot be turned without moving the base point.
const ORIENTATION_SINGULAR_TOL: f64 = 1e-8;

/// A serial base: the joints in order, the origin, optional joint ranges and the redundancy rule.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialBase {
    joints: Vec<SerialJoint>,
    origin: [f64; 2],
    limits: Option<Vec<[f64; 2]>>,
    redundancy: Redundancy,
}

/// The state of the kinematic recursion after one joint, with rates and accelerations.
/// In f64, or in a dual number carrying derivatives ([`SerialBase::frames`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame<T = f64> {
    /// The joint's pivot (the running point before the joint), its velocity and acceleration.
    pub(crate) pivot: [[T; 3]; 2],
    /// The running point after the joint (the next pivot), its velocity and acceleration,
    /// as [[x, ẋ, ẍ], [y, ẏ, ÿ]].
    pub(crate) end: [[T; 3]; 2],
    /// The link direction after the joint: angle, rate and acceleration.
    pub(crate) angle: [T; 3],
    /// P: the slide's unit axis; R: the link's unit direction.
    pub(crate) axis: [T; 2],
}

fn bad(field: &str, message: String) -> InputError {
    InputError::InvalidParameter {
        field: field.into(),
        message,
    }
}

impl SerialBase {
    /// Checks and builds a serial base. `field` is the scenario's name of the base (for the
    /// errors), `limits` one [min, max] per joint when given.
    pub fn new(
        joints: Vec<SerialJoint>,
        origin: [f64; 2],
        limits: Option<Vec<[f64; 2]>>,
        redundancy: Redundancy,
    ) -> std::result::Result<Self, InputError> {
        let m = joints.len();
        if m < 2 {
            return Err(bad(
                "robot.base.joints",
                format!("a base needs at least two actuated joints to place the base point in the plane, got {m}; give e.g. [\"R\", \"R\"] or [\"R\", \"R\", \"R\"]"),
            ));
        }
        for (k, j) in joints.iter().enumerate() {
            let ok = match j.kind {
                JointType::Revolute => j.link.is_finite() && j.link >= 0.0,
                JointType::Prismatic => j.link.is_finite(),
            };
            if !ok {
                let what = match j.kind {
                    JointType::Revolute => "a revolute joint's link length must be finite and >= 0 (m)",
                    JointType::Prismatic => "a prismatic joint's offset along its slide must be finite (m)",
                };
                return Err(bad(
                    &format!("robot.base.links[{k}]"),
                    format!("{what}, got {}", j.link),
                ));
            }
            if !j.axis.is_finite() {
                return Err(bad(
                    &format!("robot.base.axes[{k}]"),
                    format!("must be a finite angle (rad), got {}", j.axis),
                ));
            }
        }
        check_finite("base origin", &origin)?;
        if let Some(l) = &limits {
            if l.len() != m {
                return Err(bad(
                    "robot.base.q_min",
                    format!("needs one value per joint ({m}), got {}", l.len()),
                ));
            }
            for (k, [lo, hi]) in l.iter().enumerate() {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(bad(
                        &format!("robot.base.q_min[{k}]"),
                        format!(
                            "joint {} needs finite limits with q_min < q_max, got [{lo}, {hi}]",
                            k + 1
                        ),
                    ));
                }
            }
        }
        match redundancy {
            Redundancy::MinSpeed => {}
            Redundancy::JointCentre { gain } | Redundancy::Orientation { gain } => {
                if m == 2 {
                    return Err(bad(
                        "robot.base.redundancy",
                        format!("a two-joint base is not redundant: its joint rates follow from the base point alone, so remove redundancy = \"{}\"", redundancy.name()),
                    ));
                }
                if !(gain.is_finite() && gain >= 0.0) {
                    return Err(bad(
                        "robot.base.redundancy_gain",
                        format!("must be a finite, non-negative rate (1/s), got {gain}"),
                    ));
                }
            }
        }
        if matches!(redundancy, Redundancy::JointCentre { .. }) && limits.is_none() {
            return Err(bad(
                "robot.base.redundancy",
                "\"joint_centre\" pulls toward the middle of the joint ranges: give robot.base.q_min and robot.base.q_max".into(),
            ));
        }
        if matches!(redundancy, Redundancy::Orientation { .. }) && !joints.iter().any(|j| j.kind == JointType::Revolute)
        {
            return Err(bad(
                "robot.base.redundancy",
                "\"orientation\" holds the end-link angle, which only revolute joints turn: this base has none".into(),
            ));
        }
        Ok(SerialBase {
            joints,
            origin,
            limits,
            redundancy,
        })
    }

    /// The number of joints m.
    pub fn m(&self) -> usize {
        self.joints.len()
    }
    /// The joints in order.
    pub fn joints(&self) -> &[SerialJoint] {
        &self.joints
    }
    /// The origin.
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }
    /// The joint ranges, when given.
    pub fn limits(&self) -> Option<&[[f64; 2]]> {
        self.limits.as_deref()
    }
    /// The redundancy rule.
    pub fn redundancy(&self) -> Redundancy {
        self.redundancy
    }
    /// The joint letters, e.g. "RRR".
    pub fn name(&self) -> String {
        self.joints.iter().map(|j| j.kind.letter()).collect()
    }

    fn check_q(&self, what: &'static str, q: &[f64]) -> Result<()> {
        check_len(what, self.m(), q.len())?;
        check_finite(what, q)?;
        Ok(())
    }

    /// Base point and end-link angle of joints q, in any dual-number scalar.
    pub(crate) fn forward_of<T: DualNum<f64> + Copy>(&self, q: &[T]) -> ([T; 2], T) {
        self.walk_of(q, |_| {})
    }

    /// The joint points from the origin to the base point (m + 1 points, as [`SerialBase::points`])
    /// in any dual-number scalar: the actuated links the optimiser's keep-out constraints read.
    pub(crate) fn points_of<T: DualNum<f64> + Copy>(&self, q: &[T], out: &mut Vec<[T; 2]>) {
        out.clear();
        self.walk_of(q, |x| out.push(x));
    }

    /// Walks the chain from the origin: hands every joint point (the origin first, the base point
    /// last) to `at`, and returns the base point and the end-link angle.
    fn walk_of<T: DualNum<f64> + Copy>(&self, q: &[T], mut at: impl FnMut([T; 2])) -> ([T; 2], T) {
        let mut x = self.origin.map(T::from);
        let mut phi = T::from(0.0);
        at(x);
        for (j, &qk) in self.joints.iter().zip(q) {
            match j.kind {
                JointType::Revolute => {
                    phi += qk;
                    let (s, c) = phi.sin_cos();
                    x = [x[0] + c * j.link, x[1] + s * j.link];
                }
                JointType::Prismatic => {
                    let (s, c) = (phi + j.axis).sin_cos();
                    let d = qk + j.link;
                    x = [x[0] + c * d, x[1] + s * d];
                }
            }
            at(x);
        }
        (x, phi)
    }

    /// The base point of joints q.
    pub fn forward(&self, q: &[f64]) -> Result<[f64; 2]> {
        self.check_q("base joints q", q)?;
        let (p, _) = self.forward_of(q);
        check_output("base forward kinematics", &p)?;
        Ok(p)
    }

    /// The end-link angle φ of joints q: the sum of the revolute joints' angles.
    pub fn end_angle(&self, q: &[f64]) -> Result<f64> {
        self.check_q("base joints q", q)?;
        Ok(self.forward_of(q).1)
    }

    /// The joint points from the origin to the base point (m + 1 points; a P joint's slide end
    /// and an R joint's link end): what the figures draw.
    pub fn points(&self, q: &[f64]) -> Result<Vec<[f64; 2]>> {
        self.check_q("base joints q", q)?;
        let frames = self.frames(q, &vec![0.0; self.m()], &vec![0.0; self.m()]);
        let mut out = vec![self.origin];
        out.extend(frames.iter().map(|f| [f.end[0][0], f.end[1][0]]));
        check_output("base joint points", out.as_flattened())?;
        Ok(out)
    }

    /// The Jacobian's columns ∂p/∂q_k in any dual-number scalar: an R joint's is ẑ × (p − pivot),
    /// a P joint's its slide's unit axis.
    fn jacobian_of<T: DualNum<f64> + Copy>(&self, q: &[T]) -> Vec<[T; 2]> {
        let mut x = self.origin.map(T::from);
        let mut phi = T::from(0.0);
        let mut cols = Vec::with_capacity(self.m());
        // R columns need the final point: store the pivots first
        let mut pivots = Vec::with_capacity(self.m());
        for (j, &qk) in self.joints.iter().zip(q) {
            pivots.push(x);
            match j.kind {
                JointType::Revolute => {
                    phi += qk;
                    let (s, c) = phi.sin_cos();
                    x = [x[0] + c * j.link, x[1] + s * j.link];
                    cols.push(None);
                }
                JointType::Prismatic => {
                    let (s, c) = (phi + j.axis).sin_cos();
                    let d = qk + j.link;
                    x = [x[0] + c * d, x[1] + s * d];
                    cols.push(Some([c, s]));
                }
            }
        }
        cols.into_iter()
            .zip(pivots)
            .map(|(col, pv)| col.unwrap_or([-(x[1] - pv[1]), x[0] - pv[0]]))
            .collect()
    }

    /// The Jacobian J = ∂p/∂q, 2 × m.
    pub fn jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        self.check_q("base joints q", q)?;
        let cols = self.jacobian_of(q);
        let j = DMatrix::from_fn(2, self.m(), |r, c| cols[c][r]);
        check_output("base Jacobian", j.as_slice())?;
        Ok(j)
    }

    /// The kinematic recursion along (q, q̇, q̈): each joint's pivot and end with rates and
    /// accelerations, from a fixed origin. For a rotating frame with rate ω and acceleration α
    /// carrying a point at r from the pivot that slides at ṡ, s̈ along a unit axis u:
    /// v = v_pivot + ṡ u + ω ẑ × r, a = a_pivot + s̈ u + 2 ω ṡ ẑ × u + α ẑ × r − ω² r.
    /// Generic over the dual-number scalar (the optimiser's exact gradients); in f64 every
    /// operation is the one of a plain f64 recursion, in the same order (products with a constant
    /// are written constant-last, which IEEE multiplication does not distinguish).
    pub(crate) fn frames<T: DualNum<f64> + Copy>(&self, q: &[T], qd: &[T], qdd: &[T]) -> Vec<Frame<T>> {
        let perp = |v: [T; 2]| [-v[1], v[0]];
        let zero = T::from(0.0);
        let mut point = [
            [T::from(self.origin[0]), zero, zero],
            [T::from(self.origin[1]), zero, zero],
        ];
        let mut angle = [zero; 3];
        let mut out = Vec::with_capacity(self.m());
        for (k, j) in self.joints.iter().enumerate() {
            let pivot = point;
            let (u, r, slide) = match j.kind {
                JointType::Revolute => {
                    angle = [angle[0] + q[k], angle[1] + qd[k], angle[2] + qdd[k]];
                    let (s, c) = angle[0].sin_cos();
                    ([c, s], [c * j.link, s * j.link], [zero, zero])
                }
                JointType::Prismatic => {
                    let (s, c) = (angle[0] + j.axis).sin_cos();
                    let d = q[k] + j.link;
                    ([c, s], [c * d, s * d], [qd[k], qdd[k]])
                }
            };
            let [w, al] = [angle[1], angle[2]];
            let (pu, pr) = (perp(u), perp(r));
            for i in 0..2 {
                point[i][0] = pivot[i][0] + r[i];
                point[i][1] = pivot[i][1] + slide[0] * u[i] + w * pr[i];
                point[i][2] = pivot[i][2] + slide[1] * u[i] + w * 2.0 * slide[0] * pu[i] + al * pr[i] - w * w * r[i];
            }
            out.push(Frame {
                pivot,
                end: point,
                angle,
                axis: u,
            });
        }
        out
    }

    /// The base velocity J q̇.
    pub fn forward_velocity(&self, q: &[f64], qd: &[f64]) -> Result<[f64; 2]> {
        self.check_q("base joints q", q)?;
        self.check_q("base joint rates qd", qd)?;
        let f = self.frames(q, qd, &vec![0.0; self.m()]);
        let e = f[self.m() - 1].end;
        let v = [e[0][1], e[1][1]];
        check_output("base forward velocity", &v)?;
        Ok(v)
    }

    /// J̇ q̇: the base acceleration at q̈ = 0.
    pub fn jacobian_dot_times(&self, q: &[f64], qd: &[f64]) -> Result<[f64; 2]> {
        self.forward_acceleration(q, qd, &vec![0.0; self.m()])
    }

    /// The base acceleration J q̈ + J̇ q̇.
    pub fn forward_acceleration(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<[f64; 2]> {
        self.check_q("base joints q", q)?;
        self.check_q("base joint rates qd", qd)?;
        self.check_q("base joint accelerations qdd", qdd)?;
        let f = self.frames(q, qd, qdd);
        let e = f[self.m() - 1].end;
        let a = [e[0][2], e[1][2]];
        check_output("base forward acceleration", &a)?;
        Ok(a)
    }

    /// σ_min(J) / σ_max(J) (nalgebra's SVD), or the singularity error below
    /// [`SERIAL_SINGULAR_TOL`].
    pub fn check_regular(&self, q: &[f64]) -> Result<f64> {
        let j = self.jacobian(q)?;
        let sv = j.singular_values();
        let (lo, hi) = (sv.min(), sv.max());
        let ratio = if hi > 0.0 { lo / hi } else { 0.0 };
        if !(ratio >= SERIAL_SINGULAR_TOL) {
            return Err(MapError::SerialSingularity {
                joints: self.name(),
                sigma: ratio,
                hint: format!(
                    "at q = {q:.6?} the joints cannot move the base point in every direction (the arm is stretched, folded or its slides are aligned); keep the plan away from such poses"
                ),
            }
            .into());
        }
        Ok(ratio)
    }

    /// The rate rule q̇ = J⁺ v + N z in any dual-number scalar, with J⁺ = Jᵀ (J Jᵀ)⁻¹ and
    /// N = I − J⁺ J; `end` = (φ_d, φ̇_d) is read by the orientation rule only. The caller has
    /// checked the Jacobian's regularity; the orientation task's own singularity is an error.
    pub(crate) fn rule_of<T: DualNum<f64> + Copy>(&self, q: &[T], v: [T; 2], end: [T; 2]) -> Result<Vec<T>> {
        let m = self.m();
        let cols = self.jacobian_of(q);
        // A = J Jᵀ and its inverse (2 × 2, symmetric positive definite at a regular J)
        let (mut a00, mut a01, mut a11) = (T::from(0.0), T::from(0.0), T::from(0.0));
        for c in &cols {
            a00 += c[0] * c[0];
            a01 += c[0] * c[1];
            a11 += c[1] * c[1];
        }
        let det = a00 * a11 - a01 * a01;
        let inv = [[a11 / det, -a01 / det], [-a01 / det, a00 / det]];
        let apply = |w: [T; 2]| [inv[0][0] * w[0] + inv[0][1] * w[1], inv[1][0] * w[0] + inv[1][1] * w[1]];
        // J⁺ w = Jᵀ A⁻¹ w
        let pinv = |w: [T; 2]| -> Vec<T> {
            let y = apply(w);
            cols.iter().map(|c| c[0] * y[0] + c[1] * y[1]).collect()
        };
        let mut qd = pinv(v);
        // N z = z − J⁺ (J z)
        let project = |z: &[T]| -> Vec<T> {
            let mut jz = [T::from(0.0); 2];
            for (c, &zk) in cols.iter().zip(z) {
                jz[0] += c[0] * zk;
                jz[1] += c[1] * zk;
            }
            let back = pinv(jz);
            z.iter().zip(back).map(|(&zk, b)| zk - b).collect()
        };
        match self.redundancy {
            Redundancy::MinSpeed => {}
            Redundancy::JointCentre { gain } => {
                let limits = self.limits.as_deref().unwrap_or_default();
                let z: Vec<T> = q
                    .iter()
                    .zip(limits)
                    .map(|(&qk, [lo, hi])| -(qk - 0.5 * (lo + hi)) * gain)
                    .collect();
                for (o, nz) in qd.iter_mut().zip(project(&z)) {
                    *o += nz;
                }
            }
            Redundancy::Orientation { gain } => {
                let jphi: Vec<T> = self
                    .joints
                    .iter()
                    .map(|j| T::from(if j.kind == JointType::Revolute { 1.0 } else { 0.0 }))
                    .collect();
                // w = N J_φᵀ (N is symmetric), s = J_φ N J_φᵀ
                let w = project(&jphi);
                let s = w.iter().zip(&jphi).fold(T::from(0.0), |acc, (&a, &b)| acc + a * b);
                let n_r = jphi.iter().filter(|v| v.re() > 0.0).count() as f64;
                if !(s.re() >= ORIENTATION_SINGULAR_TOL * n_r) {
                    let qr: Vec<f64> = q.iter().map(|v| v.re()).collect();
                    return Err(MapError::SerialSingularity {
                        joints: self.name(),
                        sigma: s.re() / n_r,
                        hint: format!(
                            "at q = {qr:.6?} the end-link angle cannot turn while the base point is held (robot.base.redundancy = \"orientation\"); keep the plan away from this pose or use another redundancy"
                        ),
                    }
                    .into());
                }
                let phi = q.iter().zip(&jphi).fold(T::from(0.0), |acc, (&a, &b)| acc + a * b);
                let now = qd.iter().zip(&jphi).fold(T::from(0.0), |acc, (&a, &b)| acc + a * b);
                let want = end[1] + (end[0] - phi) * gain;
                let scale = (want - now) / s;
                for (o, &wk) in qd.iter_mut().zip(&w) {
                    *o += wk * scale;
                }
            }
        }
        debug_assert_eq!(qd.len(), m);
        Ok(qd)
    }

    /// The end-link target (φ_d, φ̇_d, φ̈_d) the orientation rule needs, or its error.
    fn end_target(&self, end: Option<[f64; 3]>) -> Result<[f64; 3]> {
        match (self.redundancy, end) {
            (Redundancy::Orientation { .. }, None) => Err(bad(
                "robot.base.phi",
                "redundancy = \"orientation\" needs the end-link angle to hold: give robot.base.phi (rad)".into(),
            )
            .into()),
            (_, Some(e)) => {
                check_finite("end-link angle target", &e)?;
                Ok(e)
            }
            (_, None) => Ok([0.0; 3]),
        }
    }

    /// Joint rates for the base velocity v at joints q by the redundancy rule (for two joints,
    /// J⁻¹ v). `end` = (φ_d, φ̇_d, φ̈_d), needed by the orientation rule only.
    pub fn rates(&self, q: &[f64], v: [f64; 2], end: Option<[f64; 3]>) -> Result<Vec<f64>> {
        self.check_q("base joints q", q)?;
        check_finite("base velocity", &v)?;
        let e = self.end_target(end)?;
        self.check_regular(q)?;
        let qd = self.rule_of(q, v, [e[0], e[1]])?;
        check_output("base joint rates", &qd)?;
        Ok(qd)
    }

    /// Joint accelerations for the base acceleration p̈ at (q, q̇): q̈ = J⁺ (p̈ − J̇ q̇) + N ḟ, with
    /// ḟ the time derivative of the rate rule f(q, v, φ_d, φ̇_d) along q̇, v = J q̇, v̇ = p̈ and the
    /// target's rates (exact: dual numbers). On the rule's own motion (q̇ = f) this is ḟ itself;
    /// off it, J q̈ + J̇ q̇ = p̈ still holds.
    pub fn accelerations(&self, q: &[f64], qd: &[f64], pdd: [f64; 2], end: Option<[f64; 3]>) -> Result<Vec<f64>> {
        self.check_q("base joints q", q)?;
        self.check_q("base joint rates qd", qd)?;
        check_finite("base acceleration", &pdd)?;
        let e = self.end_target(end)?;
        self.check_regular(q)?;
        let v = self.forward_velocity(q, qd)?;
        let jd_qd = self.jacobian_dot_times(q, qd)?;
        let qx: Vec<Dual64> = q.iter().zip(qd).map(|(&a, &b)| Dual64::new(a, b)).collect();
        let vx = [Dual64::new(v[0], pdd[0]), Dual64::new(v[1], pdd[1])];
        let ex = [Dual64::new(e[0], e[1]), Dual64::new(e[1], e[2])];
        let fdot: Vec<f64> = self.rule_of(&qx, vx, ex)?.iter().map(|d| d.eps).collect();
        // q̈ = J⁺ b + (ḟ − J⁺ J ḟ) = ḟ + J⁺ (b − J ḟ), b = p̈ − J̇ q̇
        let j = self.jacobian(q)?;
        let jf = &j * DVector::from_column_slice(&fdot);
        let b = [pdd[0] - jd_qd[0] - jf[0], pdd[1] - jd_qd[1] - jf[1]];
        let corr = self.rule_of_min(q, b);
        let qdd: Vec<f64> = fdot.iter().zip(corr).map(|(f, c)| f + c).collect();
        check_output("base joint accelerations", &qdd)?;
        Ok(qdd)
    }

    /// J⁺ w (the minimum-norm part of the rule alone).
    fn rule_of_min(&self, q: &[f64], w: [f64; 2]) -> Vec<f64> {
        let plain = SerialBase {
            redundancy: Redundancy::MinSpeed,
            ..self.clone()
        };
        // MinSpeed never fails once the Jacobian is regular
        plain.rule_of(q, w, [0.0; 2]).unwrap_or_else(|_| vec![0.0; self.m()])
    }

    /// Joints placing the base point at p (and, under the orientation rule, the end-link angle at
    /// `phi`), the solution nearest to `guess` (Gauss–Newton on the task, with the step toward
    /// the guess in the task's null space). Fails when no solution is found near the guess.
    pub fn inverse_near(&self, p: [f64; 2], phi: Option<f64>, guess: &[f64]) -> Result<Vec<f64>> {
        check_finite("base point", &p)?;
        self.check_q("joint guess", guess)?;
        let with_phi = matches!(self.redundancy, Redundancy::Orientation { .. });
        let phi_d = match (with_phi, phi) {
            (true, None) => self.end_target(None).map(|_| 0.0)?,
            (_, Some(v)) => v,
            (false, None) => 0.0,
        };
        let reach: f64 = self.joints.iter().map(|j| j.link.abs()).sum::<f64>() + p[0].abs() + p[1].abs() + 1.0;
        let mut q = DVector::from_column_slice(guess);
        let g = q.clone();
        // first with the pull toward the guess; where that stalls (near the workspace's edge the
        // pull's second-order drift off the point balances the correction), the task alone
        // finishes from there
        if !self.newton(&mut q, &g, p, with_phi.then_some(phi_d), reach, true)? {
            self.newton(&mut q, &g, p, with_phi.then_some(phi_d), reach, false)?;
        }
        let qs: Vec<f64> = q.iter().copied().collect();
        check_output("base inverse kinematics", &qs)?;
        let (x, angle) = self.forward_of(&qs);
        let miss = (x[0] - p[0]).hypot(x[1] - p[1]);
        if !(miss <= 1e-9 * reach) || (with_phi && !((angle - phi_d).abs() <= 1e-9)) {
            let guess: Vec<String> = guess.iter().map(|&v| num(v)).collect();
            return Err(MapError::Unreachable {
                x: p[0],
                y: p[1],
                reason: format!(
                    "the {} base finds no joints placing its end there{} (nearest miss {miss:.3e} m from the guess [{}]); keep the base point inside the workspace, or give robot.base.q_start nearer a solution (the search starts there)",
                    self.name(),
                    if with_phi { format!(" with the end-link angle {}", num(phi_d)) } else { String::new() },
                    guess.join(", ")
                ),
            }
            .into());
        }
        Ok(qs)
    }

    /// Gauss–Newton steps of [`SerialBase::inverse_near`] on the base point (and the end-link
    /// angle `phi` when held) from `q`, with the step toward `g` in the task's null space when
    /// `pull`; true when the steps converged.
    fn newton(
        &self,
        q: &mut DVector<f64>,
        g: &DVector<f64>,
        p: [f64; 2],
        phi: Option<f64>,
        reach: f64,
        pull: bool,
    ) -> Result<bool> {
        for _ in 0..200 {
            let qs = q.as_slice();
            let (x, angle) = self.forward_of(qs);
            let mut err = DVector::from_vec(vec![p[0] - x[0], p[1] - x[1]]);
            let mut jt = self.jacobian(qs)?;
            if let Some(phi_d) = phi {
                err = err.push(phi_d - angle);
                let row: Vec<f64> = self
                    .joints
                    .iter()
                    .map(|j| if j.kind == JointType::Revolute { 1.0 } else { 0.0 })
                    .collect();
                jt = jt.insert_row(2, 0.0);
                jt.row_mut(2).copy_from_slice(&row);
            }
            let pinv = jt.clone().pseudo_inverse(1e-12).map_err(|_| MapError::Overflow {
                what: "base inverse kinematics",
            })?;
            let mut step = &pinv * &err;
            if pull {
                let null = DMatrix::identity(self.m(), self.m()) - &pinv * &jt;
                step += &null * (g - &*q);
            }
            // at most a quarter turn (or a quarter of the reach) per step
            let cap = step.amax() / (0.25 * reach).min(FRAC_PI_2);
            if cap > 1.0 {
                step /= cap;
            }
            *q += &step;
            if err.amax() <= 1e-13 * reach && step.amax() <= 1e-12 * reach {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Joint k (0-based) outside its range, if any: (k, value, [min, max]).
    pub fn outside_limits(&self, q: &[f64]) -> Option<(usize, f64, [f64; 2])> {
        let limits = self.limits.as_deref()?;
        q.iter()
            .zip(limits)
            .enumerate()
            .find(|(_, (v, [lo, hi]))| !(lo <= *v && *v <= hi))
            .map(|(k, (v, l))| (k, *v, *l))
    }
}

/// `v` for a message, in exponent form beyond the usual range (the errors' own helper).
pub(crate) use crate::error::num;

/// The unit tests' three-link RRR arm (links 0.5, 0.4, 0.3 m from the origin), with `limits`
/// and `rule`.
#[cfg(test)]
pub(crate) fn test_rrr(limits: Option<Vec<[f64; 2]>>, rule: Redundancy) -> SerialBase {
    SerialBase::new(
        vec![
            SerialJoint::revolute(0.5),
            SerialJoint::revolute(0.4),
            SerialJoint::revolute(0.3),
        ],
        [0.0, 0.0],
        limits,
        rule,
    )
    .unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::XynrError;
    use crate::model::base::{Base, BaseKind, Elbow};
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn chain(letters: &str, rng: &mut ChaCha8Rng, redundancy: Redundancy) -> SerialBase {
        let kinds: Vec<JointType> = letters
            .chars()
            .map(|c| JointType::from_letter(c).expect("R or P"))
            .collect();
        let axes = default_axes(&kinds);
        let joints = kinds
            .iter()
            .zip(axes)
            .map(|(k, ax)| match k {
                JointType::Revolute => SerialJoint::revolute(rng.gen_range(0.3..1.5)),
                JointType::Prismatic => SerialJoint::prismatic(rng.gen_range(-0.5..0.5), ax + rng.gen_range(-0.3..0.3)),
            })
            .collect();
        let limits = (0..letters.len()).map(|_| [-2.5, 2.0]).collect();
        SerialBase::new(
            joints,
            [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)],
            Some(limits),
            redundancy,
        )
        .unwrap()
    }

    const CHAINS: [&str; 7] = ["RRR", "RPR", "PRR", "RRRR", "PPR", "RRRRRR", "PRPRRP"];

    fn regular_q(base: &SerialBase, rng: &mut ChaCha8Rng) -> Vec<f64> {
        loop {
            let q: Vec<f64> = (0..base.m()).map(|_| rng.gen_range(-2.0..2.0)).collect();
            if base.check_regular(&q).is_ok_and(|r| r > 0.05) {
                return q;
            }
        }
    }

    /// Richardson-extrapolated central differences of `f` along s: the first and second
    /// derivatives at s = 0, truncation O(h⁴).
    fn derivatives(f: impl Fn(f64) -> [f64; 2], h: f64) -> [[f64; 2]; 2] {
        let d1 = |h: f64| {
            let (a, b) = (f(h), f(-h));
            [0, 1].map(|i| (a[i] - b[i]) / (2.0 * h))
        };
        let d2 = |h: f64| {
            let (a, b, c) = (f(h), f(0.0), f(-h));
            [0, 1].map(|i| (a[i] - 2.0 * b[i] + c[i]) / (h * h))
        };
        let (p, q) = (d1(h), d1(h / 2.0));
        let (r, s) = (d2(h), d2(h / 2.0));
        [
            [0, 1].map(|i| (4.0 * q[i] - p[i]) / 3.0),
            [0, 1].map(|i| (4.0 * s[i] - r[i]) / 3.0),
        ]
    }

    /// `from_letter` inverts `letter` and refuses every other character.
    #[test]
    fn a_joint_letter_reads_back() {
        for kind in [JointType::Revolute, JointType::Prismatic] {
            assert_eq!(JointType::from_letter(kind.letter()), Some(kind));
        }
        assert_eq!(JointType::from_letter('r'), None);
        assert_eq!(JointType::from_letter('X'), None);
    }

    /// J q̇ and J̇ q̇ equal the first and second derivatives of the forward kinematics along
    /// q + s q̇ (J̇ q̇ is the acceleration at q̈ = 0), to 1e-8; every column of J separately too.
    #[test]
    fn jacobian_and_jdot_qd_match_central_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(32);
        let mut worst = 0.0f64;
        for letters in CHAINS {
            for _ in 0..30 {
                let base = chain(letters, &mut rng, Redundancy::MinSpeed);
                let q = regular_q(&base, &mut rng);
                let qd: Vec<f64> = (0..base.m()).map(|_| rng.gen_range(-1.5..1.5)).collect();
                let along = |s: f64| {
                    let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
                    base.forward(&qs).unwrap()
                };
                // the step in units of the fastest joint's motion keeps the truncation small
                let h = 1e-2 / (1.0 + qd.iter().map(|v| v.abs()).sum::<f64>());
                let [v_fd, a_fd] = derivatives(along, h);
                let v = base.forward_velocity(&q, &qd).unwrap();
                let jdqd = base.jacobian_dot_times(&q, &qd).unwrap();
                let jac = base.jacobian(&q).unwrap();
                let jqd = &jac * DVector::from_column_slice(&qd);
                for i in 0..2 {
                    worst = worst.max((v[i] - v_fd[i]).abs()).max((jdqd[i] - a_fd[i]).abs());
                    assert_relative_eq!(v[i], v_fd[i], epsilon = 1e-8, max_relative = 1e-8);
                    assert_relative_eq!(jqd[i], v[i], epsilon = 1e-12, max_relative = 1e-12);
                    assert_relative_eq!(jdqd[i], a_fd[i], epsilon = 1e-8, max_relative = 1e-8);
                }
                for k in 0..base.m() {
                    let col = |s: f64| {
                        let mut qs = q.clone();
                        qs[k] += s;
                        base.forward(&qs).unwrap()
                    };
                    let [d, _] = derivatives(col, 1e-2);
                    assert_relative_eq!(jac[(0, k)], d[0], epsilon = 1e-8, max_relative = 1e-8);
                    assert_relative_eq!(jac[(1, k)], d[1], epsilon = 1e-8, max_relative = 1e-8);
                }
            }
        }
        println!("largest |J q̇ − FD|, |J̇ q̇ − FD|: {worst:.2e}");
    }

    /// The two-joint chains of the four old kinds agree with `Base` (its own closed-form code):
    /// forward kinematics, J and J̇ q̇ to rounding.
    #[test]
    fn two_joint_chains_are_the_old_kinds() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let (a1, a2) = (1.3, 0.8);
        let cases = [
            (
                BaseKind::RR {
                    a1,
                    a2,
                    elbow: Elbow::Right,
                },
                vec![SerialJoint::revolute(a1), SerialJoint::revolute(a2)],
            ),
            (
                BaseKind::RP,
                vec![SerialJoint::revolute(0.0), SerialJoint::prismatic(0.0, 0.0)],
            ),
            (
                BaseKind::PR {
                    a: a2,
                    elbow: Elbow::Left,
                },
                vec![SerialJoint::prismatic(0.0, 0.0), SerialJoint::revolute(a2)],
            ),
            (
                BaseKind::PP,
                vec![SerialJoint::prismatic(0.0, 0.0), SerialJoint::prismatic(0.0, FRAC_PI_2)],
            ),
        ];
        for (kind, joints) in cases {
            let o = [0.3, -0.4];
            let old = Base::with_origin(kind, o).unwrap();
            let new = SerialBase::new(joints, o, None, Redundancy::MinSpeed).unwrap();
            for _ in 0..50 {
                let q = [rng.gen_range(-2.0..2.0), rng.gen_range(0.3..2.0)];
                let qd = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                let tol = 1e-14;
                let (p0, p1) = (old.forward(q).unwrap(), new.forward(&q).unwrap());
                assert_relative_eq!(&p0[..], &p1[..], epsilon = tol, max_relative = tol);
                let (j0, j1) = (old.jacobian(q).unwrap(), new.jacobian(&q).unwrap());
                assert_relative_eq!(j0.as_slice(), j1.as_slice(), epsilon = tol, max_relative = tol);
                let b0 = old.jacobian_dot(q, qd).unwrap() * nalgebra::Vector2::from(qd);
                let b1 = new.jacobian_dot_times(&q, &qd).unwrap();
                assert_relative_eq!(b0.as_slice(), &b1[..], epsilon = tol, max_relative = tol);
                // and the two-joint rule is J⁻¹
                let v = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                let r0 = old.inverse_velocity(q, v).unwrap();
                let r1 = new.rates(&q, v, None).unwrap();
                assert_relative_eq!(&r0[..], &r1[..], epsilon = 1e-10, max_relative = 1e-10);
            }
        }
    }

    /// For every rule, J q̇ = v and J q̈ + J̇ q̇ = p̈ to 1e-10; q̈ is the time derivative of the
    /// rate rule along the motion (central differences of q̇(t) along q(t) = q + q̇ t + q̈ t²/2,
    /// v(t) = v + p̈ t); the orientation rule holds φ̇ = φ̇_d and φ̈ = φ̈_d on target; the
    /// joint-centre rule's null-space motion points toward the centre.
    #[test]
    fn resolved_rates_reproduce_the_base_motion() {
        let mut rng = ChaCha8Rng::seed_from_u64(33);
        let mut worst = 0.0f64;
        let rules = [
            Redundancy::MinSpeed,
            Redundancy::JointCentre { gain: 0.7 },
            Redundancy::Orientation { gain: 2.0 },
        ];
        for letters in CHAINS {
            for rule in rules {
                for _ in 0..20 {
                    let base = chain(letters, &mut rng, rule);
                    let q = regular_q(&base, &mut rng);
                    let v = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                    let pdd = [rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0)];
                    let phi = base.end_angle(&q).unwrap();
                    let end = [phi, rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                    let end_at = |t: f64| [end[0] + end[1] * t + 0.5 * end[2] * t * t, end[1] + end[2] * t, end[2]];
                    if let Redundancy::Orientation { .. } = rule {
                        // the orientation task's singular poses: the augmented Jacobian [J; J_φ]
                        // well conditioned, as for J alone
                        let mut aug = base.jacobian(&q).unwrap().insert_row(2, 0.0);
                        for (k, j) in base.joints().iter().enumerate() {
                            aug[(2, k)] = if j.kind == JointType::Revolute { 1.0 } else { 0.0 };
                        }
                        let sv = aug.singular_values();
                        if sv.min() < 0.05 * sv.max() {
                            continue;
                        }
                    }
                    let qd = match base.rates(&q, v, Some(end)) {
                        Ok(qd) => qd,
                        // the orientation task's own singular poses
                        Err(XynrError::Map(MapError::SerialSingularity { .. })) => continue,
                        Err(e) => panic!("{e}"),
                    };
                    let qdd = base.accelerations(&q, &qd, pdd, Some(end)).unwrap();
                    let v2 = base.forward_velocity(&q, &qd).unwrap();
                    let a2 = base.forward_acceleration(&q, &qd, &qdd).unwrap();
                    for i in 0..2 {
                        worst = worst.max((a2[i] - pdd[i]).abs());
                        assert_relative_eq!(v2[i], v[i], epsilon = 1e-10, max_relative = 1e-10);
                        assert_relative_eq!(a2[i], pdd[i], epsilon = 1e-10, max_relative = 1e-10);
                    }
                    let h = 1e-4;
                    let rate_at = |t: f64| {
                        let qt: Vec<f64> = (0..base.m()).map(|k| q[k] + qd[k] * t + 0.5 * qdd[k] * t * t).collect();
                        base.rates(&qt, [v[0] + pdd[0] * t, v[1] + pdd[1] * t], Some(end_at(t)))
                            .unwrap()
                    };
                    // Richardson: central differences at h and h/2
                    let (up, dn) = (rate_at(h), rate_at(-h));
                    let (up2, dn2) = (rate_at(h / 2.0), rate_at(-h / 2.0));
                    for k in 0..base.m() {
                        let fd = (4.0 * (up2[k] - dn2[k]) / h - (up[k] - dn[k]) / (2.0 * h)) / 3.0;
                        assert_relative_eq!(qdd[k], fd, epsilon = 1e-6, max_relative = 1e-6);
                    }
                    let revolute = |x: &[f64]| -> f64 {
                        x.iter()
                            .zip(base.joints())
                            .filter(|(_, j)| j.kind == JointType::Revolute)
                            .map(|(v, _)| v)
                            .sum()
                    };
                    match rule {
                        Redundancy::Orientation { .. } => {
                            assert_relative_eq!(revolute(&qd), end[1], epsilon = 1e-10, max_relative = 1e-10);
                            assert_relative_eq!(revolute(&qdd), end[2], epsilon = 1e-9, max_relative = 1e-9);
                        }
                        Redundancy::JointCentre { .. } => {
                            let min = base.rule_of_min(&q, v);
                            let off: f64 = (0..base.m())
                                .map(|k| (qd[k] - min[k]) * (q[k] - 0.5 * (2.0 - 2.5)))
                                .sum();
                            assert!(off <= 1e-12, "null-space motion away from the centre: {off}");
                        }
                        Redundancy::MinSpeed => {
                            // the minimum norm: no component in the null space of J
                            let jac = base.jacobian(&q).unwrap();
                            let svd = jac.clone().svd(false, true);
                            let vt = svd.v_t.unwrap();
                            let row_space = vt.transpose() * vt.clone() * DVector::from_column_slice(&qd);
                            assert_relative_eq!(row_space.as_slice(), &qd[..], epsilon = 1e-10, max_relative = 1e-10);
                        }
                    }
                }
            }
        }
        println!("largest |J q̈ + J̇ q̇ − p̈|: {worst:.2e}");
    }

    #[test]
    fn singular_poses_and_bad_bases_are_errors() {
        let rrr = test_rrr(None, Redundancy::MinSpeed);
        // stretched: every column perpendicular to the arm
        let e = rrr.rates(&[0.3, 0.0, 0.0], [1.0, 0.0], None).unwrap_err();
        assert!(matches!(e, XynrError::Map(MapError::SerialSingularity { .. })), "{e}");
        assert!(e.to_string().contains("RRR base"), "{e}");
        let msg = |r: std::result::Result<SerialBase, InputError>| r.unwrap_err().to_string();
        let r = SerialJoint::revolute(0.5);
        assert!(msg(SerialBase::new(vec![r], [0.0; 2], None, Redundancy::MinSpeed)).contains("robot.base.joints"));
        assert!(msg(SerialBase::new(vec![], [0.0; 2], None, Redundancy::MinSpeed)).contains("at least two"));
        assert!(msg(SerialBase::new(
            vec![r, r],
            [0.0; 2],
            None,
            Redundancy::Orientation { gain: 1.0 }
        ))
        .contains("robot.base.redundancy: a two-joint base is not redundant"));
        assert!(msg(SerialBase::new(
            vec![r, r, r],
            [0.0; 2],
            None,
            Redundancy::JointCentre { gain: 1.0 }
        ))
        .contains("q_min"));
        assert!(msg(SerialBase::new(
            vec![r, SerialJoint::revolute(-1.0), r],
            [0.0; 2],
            None,
            Redundancy::MinSpeed
        ))
        .contains("robot.base.links[1]"));
        let orient = SerialBase::new(vec![r, r, r], [0.0; 2], None, Redundancy::Orientation { gain: 1.0 }).unwrap();
        assert!(orient
            .rates(&[0.1, 0.5, 0.5], [0.0, 0.0], None)
            .unwrap_err()
            .to_string()
            .contains("robot.base.phi"));
        assert!(rrr.rates(&[0.1, f64::NAN, 0.5], [0.0, 0.0], None).is_err());
        assert!(rrr.rates(&[0.1, 0.5], [0.0, 0.0], None).is_err());
    }

    /// Inverse kinematics lands on the point (and the angle, under the orientation rule), and
    /// a point beyond the reach is an error naming the base.
    #[test]
    fn inverse_near_finds_the_point() {
        let mut rng = ChaCha8Rng::seed_from_u64(34);
        for letters in CHAINS {
            for rule in [Redundancy::MinSpeed, Redundancy::Orientation { gain: 1.0 }] {
                let base = chain(letters, &mut rng, rule);
                for _ in 0..10 {
                    let q0 = regular_q(&base, &mut rng);
                    let p = base.forward(&q0).unwrap();
                    let phi = base.end_angle(&q0).unwrap();
                    let guess: Vec<f64> = q0.iter().map(|v| v + rng.gen_range(-0.1..0.1)).collect();
                    let q = base.inverse_near(p, Some(phi), &guess).unwrap();
                    assert_relative_eq!(&base.forward(&q).unwrap()[..], &p[..], epsilon = 1e-10);
                    if let Redundancy::Orientation { .. } = rule {
                        assert_relative_eq!(base.end_angle(&q).unwrap(), phi, epsilon = 1e-10);
                    }
                }
            }
        }
        let rrr = test_rrr(None, Redundancy::MinSpeed);
        let e = rrr.inverse_near([2.0, 0.0], None, &[0.1, 0.4, 0.4]).unwrap_err();
        assert!(matches!(e, XynrError::Map(MapError::Unreachable { .. })), "{e}");
    }
}
