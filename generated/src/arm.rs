//! The actuated arm on board: its kinematics and the whole robot's computed torque, for the
//! tracker's torque output ([`crate::Tracker::with_arm`]). No allocation, no panic; `codegen`'s
//! C twin (the `xynr_nN_arm` functions of `xynr_nN_tracker.c`, from
//! `codegen/src/emit_tracker.rs`) runs the same operations in the same order and gives the same
//! bits.
//!
//! With q the two base joints, the first passive joint at p(q) (RR: a1 (c_1, s_1) + a2 (c_12,
//! s_12); RP: q2 (c_1, s_1); PR: (q1 + a c_2, a s_2); PP: q, each plus the origin) and F the
//! chain's reaction there (Eq. (3) with massless actuated links), the torques are
//!   τ = M_a(q) q̈ + C(q, q̇) q̇ + G(q) + J(q)ᵀ F,  q̈ = J⁻¹ (p̈ − J̇ q̇),
//! with the arm's own M_a, C and G written out per kind (the runtime's `model::arm` derives them
//! and holds them to an independent Lagrangian; here they are the same formulas in scalar form).

use crate::contract::math;

/// Which joints the base has, joint 1 first (R revolute, P prismatic). The C twin's
/// `XYNR_NN_ARM_RR` .. `_PP` are the same numbers.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmKind {
    /// Shoulder and elbow.
    RR = 1,
    /// Rotation, then an extension along the arm.
    RP = 2,
    /// An x slide carrying a revolute link.
    PR = 3,
    /// An x slide carrying a y slide.
    PP = 4,
}

/// The actuated arm: kind, geometry and the inertia of the two bodies the joints move. Body k is
/// what joint k moves; a prismatic joint's body is a point mass (its `com` and `inertia` are not
/// read). Laid out as the C twin's `xynr_nN_arm`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm {
    /// The joints.
    pub kind: ArmKind,
    /// Where the shoulder or slide frame sits (m).
    pub origin: [f64; 2],
    /// RR: the link lengths a1, a2; PR: `[0, a]`, the revolute link's length; not read otherwise (m).
    pub length: [f64; 2],
    /// The bodies' masses (kg), positive.
    pub mass: [f64; 2],
    /// An R body's centre of mass along its link from its joint (m).
    pub com: [f64; 2],
    /// An R body's inertia about its centre of mass (kg m²), non-negative.
    pub inertia: [f64; 2],
}

/// J (row-major), J̇ q̇, M_a (m11, m12, m22) and C q̇ + G at one state.
struct Terms {
    j: [[f64; 2]; 2],
    jd_qd: [f64; 2],
    m: [f64; 3],
    bias: [f64; 2],
}

impl Arm {
    /// Whether every value is finite, the masses positive, the inertias non-negative and the
    /// lengths the kind reads positive.
    pub fn is_valid(&self) -> bool {
        let v = [self.origin, self.length, self.mass, self.com, self.inertia];
        let lengths = match self.kind {
            ArmKind::RR => self.length[0] > 0.0 && self.length[1] > 0.0,
            ArmKind::PR => self.length[1] > 0.0,
            ArmKind::RP | ArmKind::PP => true,
        };
        v.iter().all(|p| p[0].is_finite() && p[1].is_finite())
            && self.mass[0] > 0.0
            && self.mass[1] > 0.0
            && self.inertia[0] >= 0.0
            && self.inertia[1] >= 0.0
            && lengths
    }

    /// The first passive joint p(q) and its velocity J(q) q̇.
    pub fn forward(&self, q: [f64; 2], qd: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        let [o0, o1] = self.origin;
        let [a1, a2] = self.length;
        let (p, j) = match self.kind {
            ArmKind::RR => {
                let (s1, c1) = (math::sin(q[0]), math::cos(q[0]));
                let (s12, c12) = (math::sin(q[0] + q[1]), math::cos(q[0] + q[1]));
                (
                    [a1 * c1 + a2 * c12 + o0, a1 * s1 + a2 * s12 + o1],
                    [[-a1 * s1 - a2 * s12, -a2 * s12], [a1 * c1 + a2 * c12, a2 * c12]],
                )
            }
            ArmKind::RP => {
                let (s1, c1) = (math::sin(q[0]), math::cos(q[0]));
                ([q[1] * c1 + o0, q[1] * s1 + o1], [[-q[1] * s1, c1], [q[1] * c1, s1]])
            }
            ArmKind::PR => {
                let (s2, c2) = (math::sin(q[1]), math::cos(q[1]));
                ([q[0] + a2 * c2 + o0, a2 * s2 + o1], [[1.0, -a2 * s2], [0.0, a2 * c2]])
            }
            ArmKind::PP => ([q[0] + o0, q[1] + o1], [[1.0, 0.0], [0.0, 1.0]]),
        };
        (
            p,
            [j[0][0] * qd[0] + j[0][1] * qd[1], j[1][0] * qd[0] + j[1][1] * qd[1]],
        )
    }

    /// The joint accelerations q̈ = J⁻¹ (p̈ − J̇ q̇) that give the first passive joint the
    /// acceleration `pdd` at joints (q, q̇).
    pub fn joint_acceleration(&self, q: [f64; 2], qd: [f64; 2], pdd: [f64; 2]) -> [f64; 2] {
        let Terms { j, jd_qd, .. } = self.terms(0.0, q, qd);
        joint_acceleration(&j, jd_qd, pdd)
    }

    fn terms(&self, g0: f64, q: [f64; 2], qd: [f64; 2]) -> Terms {
        let [m1, m2] = self.mass;
        let [r1, r2] = self.com;
        let [i1, i2] = self.inertia;
        let [a1, a2] = self.length;
        match self.kind {
            ArmKind::RR => {
                let (s1, c1) = (math::sin(q[0]), math::cos(q[0]));
                let (s12, c12) = (math::sin(q[0] + q[1]), math::cos(q[0] + q[1]));
                let (s2, c2) = (math::sin(q[1]), math::cos(q[1]));
                let w12 = qd[0] + qd[1];
                let k = m2 * a1 * r2 * c2;
                let m22 = i2 + m2 * r2 * r2;
                let h = m2 * a1 * r2 * s2;
                let outer = g0 * m2 * r2 * c12;
                Terms {
                    j: [[-a1 * s1 - a2 * s12, -a2 * s12], [a1 * c1 + a2 * c12, a2 * c12]],
                    jd_qd: [
                        -a1 * c1 * qd[0] * qd[0] - a2 * c12 * w12 * w12,
                        -a1 * s1 * qd[0] * qd[0] - a2 * s12 * w12 * w12,
                    ],
                    m: [i1 + m1 * r1 * r1 + m22 + m2 * a1 * a1 + 2.0 * k, m22 + k, m22],
                    bias: [
                        -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]) + g0 * (m1 * r1 + m2 * a1) * c1 + outer,
                        h * qd[0] * qd[0] + outer,
                    ],
                }
            }
            ArmKind::RP => {
                let (s1, c1) = (math::sin(q[0]), math::cos(q[0]));
                Terms {
                    j: [[-q[1] * s1, c1], [q[1] * c1, s1]],
                    jd_qd: [
                        -2.0 * s1 * qd[0] * qd[1] - q[1] * c1 * qd[0] * qd[0],
                        2.0 * c1 * qd[0] * qd[1] - q[1] * s1 * qd[0] * qd[0],
                    ],
                    m: [i1 + m1 * r1 * r1 + m2 * q[1] * q[1], 0.0, m2],
                    bias: [
                        2.0 * m2 * q[1] * qd[0] * qd[1] + g0 * (m1 * r1 + m2 * q[1]) * c1,
                        -m2 * q[1] * qd[0] * qd[0] + g0 * m2 * s1,
                    ],
                }
            }
            ArmKind::PR => {
                let (s2, c2) = (math::sin(q[1]), math::cos(q[1]));
                Terms {
                    j: [[1.0, -a2 * s2], [0.0, a2 * c2]],
                    jd_qd: [-a2 * c2 * qd[1] * qd[1], -a2 * s2 * qd[1] * qd[1]],
                    m: [m1 + m2, -m2 * r2 * s2, i2 + m2 * r2 * r2],
                    bias: [-m2 * r2 * c2 * qd[1] * qd[1], g0 * m2 * r2 * c2],
                }
            }
            ArmKind::PP => Terms {
                j: [[1.0, 0.0], [0.0, 1.0]],
                jd_qd: [0.0, 0.0],
                m: [m1 + m2, 0.0, m2],
                bias: [0.0, g0 * m2],
            },
        }
    }

    /// The joint torques (N m for R joints, N for P joints) that give the first passive joint
    /// the acceleration `pdd` at joints (q, q̇) while the chain pulls on it with `f` (the force
    /// the chain needs there, Eq. (3) with massless actuated links), under gravity g0 along −y.
    /// Not finite at a kinematic singularity (det J = 0).
    pub fn torques(&self, g0: f64, q: [f64; 2], qd: [f64; 2], pdd: [f64; 2], f: [f64; 2]) -> [f64; 2] {
        let Terms { j, jd_qd, m, bias } = self.terms(g0, q, qd);
        let qdd = joint_acceleration(&j, jd_qd, pdd);
        [
            m[0] * qdd[0] + m[1] * qdd[1] + bias[0] + (j[0][0] * f[0] + j[1][0] * f[1]),
            m[1] * qdd[0] + m[2] * qdd[1] + bias[1] + (j[0][1] * f[0] + j[1][1] * f[1]),
        ]
    }
}

/// q̈ = J⁻¹ (p̈ − J̇ q̇) by Cramer's rule.
fn joint_acceleration(j: &[[f64; 2]; 2], jd_qd: [f64; 2], pdd: [f64; 2]) -> [f64; 2] {
    let (b0, b1) = (pdd[0] - jd_qd[0], pdd[1] - jd_qd[1]);
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    [(j[1][1] * b0 - j[0][1] * b1) / det, (j[0][0] * b1 - j[1][0] * b0) / det]
}
