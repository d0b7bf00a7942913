//! The actuated arm's own dynamics and the whole robot's joint torques (computed torque).
//!
//! The base's two actuated links (RR, RP, PR, PP; [`crate::model::base`]) carry mass. Body k is
//! what joint k moves (joint 2's body rides on joint 1's), and gravity g0 acts along −y in the
//! plane of motion, as on the passive chain:
//! - an R link: mass m, centre of mass c along the link from its joint, inertia I about the
//!   centre of mass;
//! - a P joint: the moving mass m, a point mass at the joint's moving end (a slide carriage
//!   does not turn: PR's carriage and PP's two carriages; RP's slider is taken as a point mass
//!   at the first passive joint).
//!
//! With q the base joints, the arm's kinetic energy is ½ q̇ᵀ M_a(q) q̇ and its potential G's
//! integral; for the four kinds, with s_k = sin q_k, c_k = cos q_k, s_12 = sin(q1 + q2):
//! - RR: M11 = I1 + m1 c1² + I2 + m2 (a1² + c2² + 2 a1 c2 c_2), M12 = I2 + m2 (c2² + a1 c2 c_2),
//!   M22 = I2 + m2 c2²; with h = m2 a1 c2 s_2, C q̇ = (−h (2 q̇1 q̇2 + q̇2²), h q̇1²);
//!   G = g0 ((m1 c1 + m2 a1) c_1 + m2 c2 c_12, m2 c2 c_12).
//! - RP: M = diag(I1 + m1 c1² + m2 q2², m2); C q̇ = (2 m2 q2 q̇1 q̇2, −m2 q2 q̇1²);
//!   G = g0 ((m1 c1 + m2 q2) c_1, m2 s_1).
//! - PR: M11 = m1 + m2, M12 = −m2 c2 s_2, M22 = I2 + m2 c2²; C q̇ = (−m2 c2 c_2 q̇2², 0);
//!   G = (0, g0 m2 c2 c_2).
//! - PP: M = diag(m1 + m2, m2), C = 0, G = (0, g0 m2).
//!
//! The passive chain hangs from the base point p(q). Its Lagrangian, written in (p, θ), has
//! the blocks of Eq. (3) ([`crate::model::force`]): with D_a = (Σ m_k) I₂, the whole robot's
//! equations in (q, θ) are
//!   [M_a + Jᵀ D_a J, Jᵀ D_au; D_auᵀ J, D_u] (q̈, θ̈) + bias = (τ, 0),
//!   bias = (C_a q̇ + G_a + Jᵀ (D_a J̇ q̇ + N_a + g_a), D_auᵀ J̇ q̇ + N_u + g_u),
//! and eliminating θ̈ through the passive rows gives the computed-torque law
//!   τ = M_a(q) q̈ + C(q, q̇) q̇ + G(q) + J(q)ᵀ F_chain,
//! with F_chain the chain's reaction at the base point, Eq. (3) with massless actuated links,
//! and q̈ from the base's inverse kinematics of p̈ = (a_x, a_y − g0). Without arm masses the law
//! is τ = Jᵀ F_chain, computed exactly as [`crate::model::force::joint_torques`] does.

use crate::error::{InputError, MapError, Result};
use crate::model::base::{Base, BaseKind};
use crate::model::eq10::Eq10;
use crate::model::force::{joint_torques, CartesianForce};
use crate::model::plant::ChainPlant;
use crate::validate::{check_finite, check_len, check_output};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use num_dual::DualNum;

/// The inertia of one actuated link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArmLink {
    /// A revolute joint's link: mass (kg), centre-of-mass distance from its joint along the link
    /// (m) and inertia about the centre of mass (kg m²).
    Revolute { mass: f64, com: f64, inertia: f64 },
    /// A prismatic joint's moving mass (kg).
    Prismatic { mass: f64 },
}

/// The two actuated links' inertia, checked against the base kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmInertia {
    links: [ArmLink; 2],
}

/// Field name of actuated joint `j` (0-based) in the scenario file: `[robot.base.joint1]` or
/// `[robot.base.joint2]`.
fn field(j: usize, what: &str) -> String {
    format!("robot.base.joint{}.{what}", j + 1)
}

fn bad(field: String, message: String) -> InputError {
    InputError::InvalidParameter { field, message }
}

impl ArmInertia {
    /// Checks `links` against the joints of `kind` (R or P, in order) and the link lengths: every
    /// value finite, masses positive, inertias non-negative, and an R link's centre of mass on
    /// the link (between its joint and the next one; RP's rotating link has no fixed length, so
    /// its centre of mass need only be at or beyond the shoulder).
    pub fn new(kind: BaseKind, links: [ArmLink; 2]) -> std::result::Result<Self, InputError> {
        let (joints, lengths): ([char; 2], [Option<f64>; 2]) = match kind {
            BaseKind::RR { a1, a2, .. } => (['R', 'R'], [Some(a1), Some(a2)]),
            BaseKind::RP => (['R', 'P'], [None, None]),
            BaseKind::PR { a, .. } => (['P', 'R'], [None, Some(a)]),
            BaseKind::PP => (['P', 'P'], [None, None]),
        };
        for (j, link) in links.iter().enumerate() {
            let mass = match *link {
                ArmLink::Revolute { mass, com, inertia } => {
                    if joints[j] == 'P' {
                        return Err(bad(
                            field(j, "inertia"),
                            format!(
                                "joint {} of the {} base is prismatic: its carriage does not turn, so give it a mass only (remove its inertia and centre of mass)",
                                j + 1,
                                kind_name(kind)
                            ),
                        ));
                    }
                    if !com.is_finite() {
                        return Err(bad(field(j, "com"), format!("must be a finite number, got {com}")));
                    }
                    match lengths[j] {
                        Some(len) if !(0.0..=len).contains(&com) => {
                            return Err(bad(
                                field(j, "com"),
                                format!("the centre of mass {com} m is off the link: it must lie between the joint (0) and the link's end ({len} m)"),
                            ))
                        }
                        None if com < 0.0 => {
                            return Err(bad(
                                field(j, "com"),
                                format!("the centre of mass {com} m is behind the shoulder: it must be at or beyond the joint (>= 0)"),
                            ))
                        }
                        _ => {}
                    }
                    if !(inertia.is_finite() && inertia >= 0.0) {
                        return Err(bad(
                            field(j, "inertia"),
                            format!("must be a finite, non-negative inertia about the centre of mass (kg m^2), got {inertia}"),
                        ));
                    }
                    mass
                }
                ArmLink::Prismatic { mass } => {
                    if joints[j] == 'R' {
                        return Err(bad(
                            field(j, "com"),
                            format!(
                                "joint {} of the {} base is revolute: give its link's centre of mass and inertia as well as its mass",
                                j + 1,
                                kind_name(kind)
                            ),
                        ));
                    }
                    mass
                }
            };
            if !(mass.is_finite() && mass > 0.0) {
                return Err(bad(
                    field(j, "mass"),
                    format!("must be a positive, finite mass (kg), got {mass}; leave the arm's masses out for a massless arm"),
                ));
            }
        }
        Ok(ArmInertia { links })
    }

    /// The two links.
    pub fn links(&self) -> [ArmLink; 2] {
        self.links
    }

    /// The arm as the on-board tracker takes it (`generated::Arm`, its torque output), on `base`:
    /// kind, origin and lengths from the base, the bodies from these links (a prismatic joint's
    /// body a point mass: com and inertia 0).
    pub fn on_board(&self, base: &Base) -> generated::Arm {
        let (kind, length) = match base.kind() {
            BaseKind::RR { a1, a2, .. } => (generated::ArmKind::RR, [a1, a2]),
            BaseKind::RP => (generated::ArmKind::RP, [0.0, 0.0]),
            BaseKind::PR { a, .. } => (generated::ArmKind::PR, [0.0, a]),
            BaseKind::PP => (generated::ArmKind::PP, [0.0, 0.0]),
        };
        let ((m1, c1, i1), (m2, c2, i2)) = (self.mci(0), self.mci(1));
        generated::Arm {
            kind,
            origin: base.origin(),
            length,
            mass: [m1, m2],
            com: [c1, c2],
            inertia: [i1, i2],
        }
    }

    /// (mass, com, inertia) of link j; a prismatic link is a point mass (com 0, inertia 0).
    fn mci(&self, j: usize) -> (f64, f64, f64) {
        match self.links[j] {
            ArmLink::Revolute { mass, com, inertia } => (mass, com, inertia),
            ArmLink::Prismatic { mass } => (mass, 0.0, 0.0),
        }
    }

    /// The arm's mass matrix M_a(q) (module docs), without the chain.
    pub fn mass_matrix(&self, kind: BaseKind, q: [f64; 2]) -> Matrix2<f64> {
        let ((m1, c1, i1), (m2, c2, i2)) = (self.mci(0), self.mci(1));
        match kind {
            BaseKind::RR { a1, .. } => {
                let k = m2 * a1 * c2 * q[1].cos();
                let m22 = i2 + m2 * c2 * c2;
                let m12 = m22 + k;
                let m11 = i1 + m1 * c1 * c1 + m22 + m2 * a1 * a1 + 2.0 * k;
                Matrix2::new(m11, m12, m12, m22)
            }
            BaseKind::RP => Matrix2::new(i1 + m1 * c1 * c1 + m2 * q[1] * q[1], 0.0, 0.0, m2),
            BaseKind::PR { .. } => {
                let m12 = -m2 * c2 * q[1].sin();
                Matrix2::new(m1 + m2, m12, m12, i2 + m2 * c2 * c2)
            }
            BaseKind::PP => Matrix2::new(m1 + m2, 0.0, 0.0, m2),
        }
    }

    /// The arm's Coriolis and centrifugal torques C(q, q̇) q̇ plus its gravity load G(q).
    pub fn bias(&self, kind: BaseKind, g0: f64, q: [f64; 2], qd: [f64; 2]) -> Vector2<f64> {
        let ((_, _, _), (m2, c2, _)) = (self.mci(0), self.mci(1));
        let coriolis = match kind {
            BaseKind::RR { a1, .. } => {
                let h = m2 * a1 * c2 * q[1].sin();
                Vector2::new(-h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0])
            }
            BaseKind::RP => Vector2::new(2.0 * m2 * q[1] * qd[0] * qd[1], -m2 * q[1] * qd[0] * qd[0]),
            BaseKind::PR { .. } => Vector2::new(-m2 * c2 * q[1].cos() * qd[1] * qd[1], 0.0),
            BaseKind::PP => Vector2::zeros(),
        };
        coriolis + self.gravity(kind, g0, q)
    }

    /// The arm's static gravity load G(q) (its own links only).
    pub fn gravity(&self, kind: BaseKind, g0: f64, q: [f64; 2]) -> Vector2<f64> {
        let ((m1, c1, _), (m2, c2, _)) = (self.mci(0), self.mci(1));
        match kind {
            BaseKind::RR { a1, .. } => {
                let c12 = (q[0] + q[1]).cos();
                let outer = g0 * m2 * c2 * c12;
                Vector2::new(g0 * (m1 * c1 + m2 * a1) * q[0].cos() + outer, outer)
            }
            BaseKind::RP => Vector2::new(g0 * (m1 * c1 + m2 * q[1]) * q[0].cos(), g0 * m2 * q[0].sin()),
            BaseKind::PR { .. } => Vector2::new(0.0, g0 * m2 * c2 * q[1].cos()),
            BaseKind::PP => Vector2::new(0.0, g0 * m2),
        }
    }
}

impl ArmInertia {
    /// M_a(q) q̈ + C(q, q̇) q̇ + G(q) in any dual-number scalar, with the formulas of
    /// [`ArmInertia::mass_matrix`] and [`ArmInertia::bias`] (the tests hold the two to each
    /// other): the arm's share of the joint torques for the optimiser's torque constraints and
    /// cost, whose gradients the dual parts carry.
    pub fn torques_of<T: DualNum<f64> + Copy>(
        &self,
        kind: BaseKind,
        g0: f64,
        q: [T; 2],
        qd: [T; 2],
        qdd: [T; 2],
    ) -> [T; 2] {
        let ((m1, c1, i1), (m2, c2, i2)) = (self.mci(0), self.mci(1));
        let zero = T::from(0.0);
        let (m, bias): ([[T; 2]; 2], [T; 2]) = match kind {
            BaseKind::RR { a1, .. } => {
                let (s2, c2q) = q[1].sin_cos();
                let k = c2q * (m2 * a1 * c2);
                let m22 = T::from(i2 + m2 * c2 * c2);
                let m12 = k + m22;
                let m11 = k * 2.0 + (i1 + m1 * c1 * c1 + i2 + m2 * c2 * c2 + m2 * a1 * a1);
                let h = s2 * (m2 * a1 * c2);
                let (c1q, c12) = (q[0].cos(), (q[0] + q[1]).cos());
                let outer = c12 * (g0 * m2 * c2);
                (
                    [[m11, m12], [m12, m22]],
                    [
                        -h * (qd[0] * qd[1] * 2.0 + qd[1] * qd[1]) + c1q * (g0 * (m1 * c1 + m2 * a1)) + outer,
                        h * qd[0] * qd[0] + outer,
                    ],
                )
            }
            BaseKind::RP => {
                let (s1, c1q) = q[0].sin_cos();
                (
                    [[q[1] * q[1] * m2 + (i1 + m1 * c1 * c1), zero], [zero, T::from(m2)]],
                    [
                        q[1] * qd[0] * qd[1] * (2.0 * m2) + c1q * (q[1] * m2 + m1 * c1) * g0,
                        -q[1] * qd[0] * qd[0] * m2 + s1 * (g0 * m2),
                    ],
                )
            }
            BaseKind::PR { .. } => {
                let (s2, c2q) = q[1].sin_cos();
                let m12 = -s2 * (m2 * c2);
                (
                    [[T::from(m1 + m2), m12], [m12, T::from(i2 + m2 * c2 * c2)]],
                    [-c2q * qd[1] * qd[1] * (m2 * c2), c2q * (g0 * m2 * c2)],
                )
            }
            BaseKind::PP => (
                [[T::from(m1 + m2), zero], [zero, T::from(m2)]],
                [zero, T::from(g0 * m2)],
            ),
        };
        [0, 1].map(|r| m[r][0] * qdd[0] + m[r][1] * qdd[1] + bias[r])
    }
}

/// The whole robot's joint torques M_a q̈ + C q̇ + G + Jᵀ F in any dual-number scalar, from the
/// joints [q, q̇, q̈] (the base's inverse kinematics, [`Base::joints_of`]) and the chain's
/// reaction `force` at the base point; without the arm's inertia, Jᵀ F. What
/// [`ArmDynamics::torques_with_force`] computes in `f64`, with derivatives exact.
pub fn whole_robot_torques_of<T: DualNum<f64> + Copy>(
    base: &Base,
    arm: Option<&ArmInertia>,
    g0: f64,
    joints: &[[T; 2]; 3],
    force: [T; 2],
) -> [T; 2] {
    let [q, qd, qdd] = *joints;
    let chain = base.transpose_jacobian_times(q, force);
    match arm {
        Some(arm) => {
            let own = arm.torques_of(base.kind(), g0, q, qd, qdd);
            [own[0] + chain[0], own[1] + chain[1]]
        }
        None => chain,
    }
}

fn kind_name(kind: BaseKind) -> &'static str {
    match kind {
        BaseKind::RR { .. } => "RR",
        BaseKind::RP => "RP",
        BaseKind::PR { .. } => "PR",
        BaseKind::PP => "PP",
    }
}

/// The whole robot (arm and passive chain) for its joint torques and its full equations of
/// motion, with preallocated work space.
#[derive(Debug, Clone)]
pub struct ArmDynamics {
    base: Base,
    inertia: Option<ArmInertia>,
    /// Eq. (3) with massless actuated links: the chain's reaction at the base point.
    force: CartesianForce,
    eq: Eq10,
}

impl ArmDynamics {
    /// The whole robot: `base` with the arm's `inertia` (None: a massless arm) carrying the
    /// passive chain `plant`.
    pub fn new(base: Base, inertia: Option<ArmInertia>, plant: ChainPlant) -> Result<Self> {
        let n = plant.n();
        Ok(ArmDynamics {
            base,
            inertia,
            force: CartesianForce::new(plant, None)?,
            eq: Eq10::new(n),
        })
    }

    /// The base.
    pub fn base(&self) -> &Base {
        &self.base
    }

    /// The arm's inertia, if given.
    pub fn inertia(&self) -> Option<&ArmInertia> {
        self.inertia.as_ref()
    }

    /// The chain.
    pub fn plant(&self) -> &ChainPlant {
        self.force.plant()
    }

    /// The chain's reaction F_chain at the base point (Eq. 3, massless actuated links) for the
    /// passive state (θ, θ̇) and base acceleration a = (ẍ0, ÿ0 + g0).
    pub fn chain_force(&mut self, theta: &[f64], theta_dot: &[f64], a: [f64; 2]) -> Result<[f64; 2]> {
        self.force.force(theta, theta_dot, a)
    }

    /// Joint torques (N m for R joints, N for P joints) that give the base acceleration
    /// a = (ẍ0, ÿ0 + g0) at joints (q, q̇) with the chain at (θ, θ̇): M_a q̈ + C q̇ + G + Jᵀ F_chain,
    /// q̈ from the inverse kinematics. Without arm masses this is `joint_torques(base, q, F)`
    /// to the last bit, and q̇ is not read.
    pub fn torques(
        &mut self,
        q: [f64; 2],
        qd: [f64; 2],
        theta: &[f64],
        theta_dot: &[f64],
        a: [f64; 2],
    ) -> Result<[f64; 2]> {
        let f = self.force.force(theta, theta_dot, a)?;
        self.torques_with_force(q, qd, a, f)
    }

    /// [`ArmDynamics::torques`] with the chain's reaction `f` already known.
    pub fn torques_with_force(&self, q: [f64; 2], qd: [f64; 2], a: [f64; 2], f: [f64; 2]) -> Result<[f64; 2]> {
        let chain = joint_torques(&self.base, q, f)?;
        let Some(arm) = &self.inertia else {
            return Ok(chain);
        };
        let g0 = self.plant().g0();
        let qdd = self.base.inverse_acceleration(q, qd, [a[0], a[1] - g0])?;
        let kind = self.base.kind();
        let tau = arm.mass_matrix(kind, q) * Vector2::from(qdd) + arm.bias(kind, g0, q, qd) + Vector2::from(chain);
        check_output("joint torques", tau.as_slice())?;
        Ok(tau.into())
    }

    /// Joints and torques at a robot state given in the chain's coordinates: `state_q` =
    /// (x0, y0, θ1..θn), `state_qd` its rates, `a` = (ẍ0, ÿ0 + g0). The joints come from the
    /// base's inverse kinematics, continuous with `joints_prev` when given (as the CSV's q1, q2).
    pub fn torques_at(
        &mut self,
        state_q: &[f64],
        state_qd: &[f64],
        a: [f64; 2],
        joints_prev: Option<[f64; 2]>,
    ) -> Result<([f64; 2], [f64; 2])> {
        let n = self.plant().n();
        check_len("state q", n + 2, state_q.len())?;
        check_len("state qd", n + 2, state_qd.len())?;
        let p = [state_q[0], state_q[1]];
        let q = match joints_prev {
            Some(prev) => self.base.inverse_near(p, prev)?,
            None => self.base.inverse(p)?,
        };
        let qd = match self.inertia {
            Some(_) => self.base.inverse_velocity(q, [state_qd[0], state_qd[1]])?,
            // a massless arm's torques do not read q̇ (and need no regular Jacobian for it)
            None => [0.0; 2],
        };
        let tau = self.torques(q, qd, &state_q[2..], &state_qd[2..], a)?;
        Ok((q, tau))
    }

    /// The static load of the whole robot at rest with the chain hanging still at θ (a = (0, g0)
    /// and no motion): the arm's gravity plus Jᵀ F_chain.
    pub fn static_torques(&mut self, q: [f64; 2], theta: &[f64]) -> Result<[f64; 2]> {
        let zero = vec![0.0; theta.len()];
        let g0 = self.plant().g0();
        self.torques(q, [0.0; 2], theta, &zero, [0.0, g0])
    }

    /// The whole robot's mass matrix in the coordinates (q1, q2, θ1..θn), (n+2) × (n+2).
    pub fn mass_matrix(&mut self, q: [f64; 2], theta: &[f64]) -> Result<DMatrix<f64>> {
        let n = self.plant().n();
        check_len("theta", n, theta.len())?;
        check_finite("base joints q", &q)?;
        check_finite("theta", theta)?;
        let zero = vec![0.0; n];
        let plant = self.force.plant();
        self.eq.fill(plant.coefficients(), plant.g0(), theta, &zero);
        let m_tot = plant.total_mass();
        let j = self.base.jacobian(q)?;
        let ma = self
            .inertia
            .map_or(Matrix2::zeros(), |a| a.mass_matrix(self.base.kind(), q));
        let mut m = DMatrix::zeros(n + 2, n + 2);
        m.fixed_view_mut::<2, 2>(0, 0)
            .copy_from(&(ma + j.transpose() * j * m_tot));
        // rows θ, columns q: D_auᵀ J
        let coupling = &self.eq.dau_t * j;
        m.view_mut((2, 0), (n, 2)).copy_from(&coupling);
        m.view_mut((0, 2), (2, n)).copy_from(&coupling.transpose());
        m.view_mut((2, 2), (n, n)).copy_from(&self.eq.du);
        check_output("whole-robot mass matrix", m.as_slice())?;
        Ok(m)
    }

    /// The whole robot's bias forces C(x, ẋ) ẋ + G(x) in the coordinates x = (q1, q2, θ1..θn)
    /// (what remains of the equations of motion at zero acceleration; MuJoCo's `qfrc_bias`).
    pub fn bias(&mut self, q: [f64; 2], qd: [f64; 2], theta: &[f64], theta_dot: &[f64]) -> Result<DVector<f64>> {
        let n = self.plant().n();
        check_len("theta", n, theta.len())?;
        check_len("theta_dot", n, theta_dot.len())?;
        check_finite("base joints q", &q)?;
        check_finite("base joint rates qd", &qd)?;
        check_finite("theta", theta)?;
        check_finite("theta_dot", theta_dot)?;
        let plant = self.force.plant();
        let (g0, m_tot) = (plant.g0(), plant.total_mass());
        self.eq.fill(plant.coefficients(), g0, theta, theta_dot);
        let coef = plant.coefficients();
        let j = self.base.jacobian(q)?;
        let jd_qd = self.base.jacobian_dot(q, qd)? * Vector2::from(qd);
        // N_a + g_a of Eq. (3)
        let mut na = Vector2::new(0.0, g0 * m_tot);
        for (k, thd) in theta_dot.iter().enumerate() {
            let w = coef.s[k] * thd * thd;
            na -= Vector2::new(w * self.eq.cos[k], w * self.eq.sin[k]);
        }
        let arm = self
            .inertia
            .map_or(Vector2::zeros(), |a| a.bias(self.base.kind(), g0, q, qd));
        let top = arm + j.transpose() * (jd_qd * m_tot + na);
        let rest = &self.eq.dau_t * jd_qd + &self.eq.nu + &self.eq.gu;
        let mut b = DVector::zeros(n + 2);
        b[0] = top[0];
        b[1] = top[1];
        b.rows_mut(2, n).copy_from(&rest);
        check_output("whole-robot bias forces", b.as_slice()).map_err(|_| MapError::Overflow {
            what: "whole-robot bias forces",
        })?;
        Ok(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::base::Elbow;
    use crate::model::robot::Robot;
    use approx::assert_relative_eq;

    fn rr() -> BaseKind {
        BaseKind::RR {
            a1: 3.5,
            a2: 2.5,
            elbow: Elbow::Right,
        }
    }

    /// The arm's mass matrix is the Hessian of its kinetic energy: ½ q̇ᵀ M q̇ is the energy of
    /// the links' motion written out from their centres of mass (RR, two links).
    #[test]
    fn rr_kinetic_energy_matches_the_links() {
        let arm = ArmInertia::new(
            rr(),
            [
                ArmLink::Revolute {
                    mass: 2.0,
                    com: 1.5,
                    inertia: 0.7,
                },
                ArmLink::Revolute {
                    mass: 1.2,
                    com: 1.0,
                    inertia: 0.4,
                },
            ],
        )
        .unwrap();
        let (q, qd) = ([0.3, 1.1], [0.7, -0.4]);
        let m = arm.mass_matrix(rr(), q);
        let t = 0.5 * (Vector2::from(qd).transpose() * m * Vector2::from(qd))[0];
        // link 1: CoM speed c1 q̇1; link 2: elbow velocity plus c2 (q̇1 + q̇2) turned
        let v2 = Vector2::new(
            -3.5 * q[0].sin() * qd[0] - 1.0 * (q[0] + q[1]).sin() * (qd[0] + qd[1]),
            3.5 * q[0].cos() * qd[0] + 1.0 * (q[0] + q[1]).cos() * (qd[0] + qd[1]),
        );
        let expect = 0.5 * (0.7 + 2.0 * 1.5 * 1.5) * qd[0] * qd[0]
            + 0.5 * 1.2 * v2.norm_squared()
            + 0.5 * 0.4 * (qd[0] + qd[1]).powi(2);
        assert_relative_eq!(t, expect, max_relative = 1e-14);
    }

    /// Without arm masses the torques are `joint_torques` of the Eq. (3) force, bit for bit.
    #[test]
    fn massless_arm_is_joint_torques_bit_for_bit() {
        let robot = Robot::paper(9.81);
        let plant = ChainPlant::from_robot(&robot);
        let base = Base::new(rr()).unwrap();
        let mut dynamics = ArmDynamics::new(base, None, plant.clone()).unwrap();
        let (th, thd, a) = ([1.4, 1.7], [0.3, -0.2], [0.4, 9.0]);
        let q = base.inverse([1.0, 1.2]).unwrap();
        let f = CartesianForce::new(plant, None).unwrap().force(&th, &thd, a).unwrap();
        let want = joint_torques(&base, q, f).unwrap();
        let got = dynamics.torques(q, [0.5, 0.5], &th, &thd, a).unwrap();
        assert_eq!(want.map(f64::to_bits), got.map(f64::to_bits));
    }

    /// The dual-number torques are the `f64` ones at the real part (all four kinds, random
    /// arms and states), and their derivative parts are the torques' directional derivatives
    /// (against central differences along a random direction of (q, q̇, q̈, F)).
    #[test]
    fn torques_of_match_the_f64_torques_and_their_derivatives() {
        use num_dual::Dual64;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(30);
        let robot = Robot::paper(9.81);
        let plant = ChainPlant::from_robot(&robot);
        for trial in 0..200 {
            let mut u = |lo: f64, hi: f64| rng.gen_range(lo..hi);
            let (a1, a2) = (u(1.0, 3.0), u(0.5, 2.0));
            let kind = match trial % 4 {
                0 => BaseKind::RR {
                    a1,
                    a2,
                    elbow: Elbow::Right,
                },
                1 => BaseKind::RP,
                2 => BaseKind::PR {
                    a: a2,
                    elbow: Elbow::Left,
                },
                _ => BaseKind::PP,
            };
            let r = |m: f64, len: f64, u: &mut dyn FnMut(f64, f64) -> f64| ArmLink::Revolute {
                mass: m,
                com: u(0.0, len),
                inertia: u(0.0, 1.0),
            };
            let (m1, m2) = (u(0.5, 5.0), u(0.5, 5.0));
            let links = match kind {
                BaseKind::RR { .. } => [r(m1, a1, &mut u), r(m2, a2, &mut u)],
                BaseKind::RP => [r(m1, 2.0, &mut u), ArmLink::Prismatic { mass: m2 }],
                BaseKind::PR { .. } => [ArmLink::Prismatic { mass: m1 }, r(m2, a2, &mut u)],
                BaseKind::PP => [ArmLink::Prismatic { mass: m1 }, ArmLink::Prismatic { mass: m2 }],
            };
            let arm = ArmInertia::new(kind, links).unwrap();
            let base = Base::new(kind).unwrap();
            let x: Vec<f64> = (0..8).map(|_| u(-1.0, 1.0)).collect();
            let dx: Vec<f64> = (0..8).map(|_| u(-1.0, 1.0)).collect();
            // q2 of RP away from the axis
            let at = |h: f64, k: usize| x[k] + h * dx[k] + if k == 1 { 1.5 } else { 0.0 };
            let g0 = 9.81;
            let dynamics = ArmDynamics::new(base, Some(arm), plant.clone()).unwrap();
            for with_arm in [true, false] {
                let arm_ref = with_arm.then_some(&arm);
                let real = |h: f64| -> [f64; 2] {
                    let j = [[at(h, 0), at(h, 1)], [at(h, 2), at(h, 3)], [at(h, 4), at(h, 5)]];
                    whole_robot_torques_of(&base, arm_ref, g0, &j, [at(h, 6), at(h, 7)])
                };
                let (q, qd, qdd, f) = (
                    [at(0.0, 0), at(0.0, 1)],
                    [at(0.0, 2), at(0.0, 3)],
                    [at(0.0, 4), at(0.0, 5)],
                    [at(0.0, 6), at(0.0, 7)],
                );
                // the f64 route takes the base acceleration a = (J q̈ + J̇ q̇) + (0, g0)
                let p_dd = base.forward_acceleration(q, qd, qdd).unwrap();
                let want = match with_arm {
                    true => dynamics.torques_with_force(q, qd, [p_dd[0], p_dd[1] + g0], f).unwrap(),
                    false => joint_torques(&base, q, f).unwrap(),
                };
                let got = real(0.0);
                for k in 0..2 {
                    assert_relative_eq!(got[k], want[k], max_relative = 1e-12, epsilon = 1e-12);
                }
                let d = |k: usize| Dual64::new(at(0.0, k), dx[k]);
                let j = [[d(0), d(1)], [d(2), d(3)], [d(4), d(5)]];
                let dual = whole_robot_torques_of(&base, arm_ref, g0, &j, [d(6), d(7)]);
                let h = 1e-6;
                let (up, down) = (real(h), real(-h));
                for k in 0..2 {
                    assert_eq!(dual[k].re, got[k]);
                    let fd = (up[k] - down[k]) / (2.0 * h);
                    assert_relative_eq!(dual[k].eps, fd, max_relative = 1e-7, epsilon = 1e-7);
                }
            }
        }
    }

    #[test]
    fn bad_arm_data_names_the_field() {
        let msg = |kind, links| ArmInertia::new(kind, links).unwrap_err().to_string();
        let r = |mass, com, inertia| ArmLink::Revolute { mass, com, inertia };
        let p = |mass| ArmLink::Prismatic { mass };
        let ok = r(1.0, 1.0, 0.1);
        assert!(msg(rr(), [r(-1.0, 1.0, 0.1), ok]).contains("robot.base.joint1.mass"));
        assert!(msg(rr(), [r(0.0, 1.0, 0.1), ok]).contains("robot.base.joint1.mass"));
        assert!(msg(rr(), [ok, r(f64::NAN, 1.0, 0.1)]).contains("robot.base.joint2.mass"));
        assert!(msg(rr(), [ok, r(1.0, 2.6, 0.1)])
            .contains("robot.base.joint2.com: the centre of mass 2.6 m is off the link"));
        assert!(msg(rr(), [ok, r(1.0, 1.0, -0.1)]).contains("robot.base.joint2.inertia"));
        assert!(msg(BaseKind::RP, [ok, ok]).contains("robot.base.joint2.inertia: joint 2 of the RP base is prismatic"));
        assert!(msg(BaseKind::PP, [p(1.0), p(f64::INFINITY)]).contains("robot.base.joint2.mass"));
        assert!(msg(rr(), [p(1.0), ok]).contains("robot.base.joint1.com"));
        assert!(ArmInertia::new(BaseKind::RP, [r(1.0, 4.0, 0.0), p(0.5)]).is_ok());
    }
}
