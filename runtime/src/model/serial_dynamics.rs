//! The whole robot's joint torques and equations of motion on a serial base
//! ([`crate::model::serial`]): the arm's links by recursive Newton–Euler, plus the passive
//! chain's reaction at the base point.
//!
//! Body k is what joint k moves, and gravity g0 acts along −y, as in [`crate::model::arm`]:
//! an R joint's link has a mass, a centre of mass c along the link from its joint and an inertia
//! about the centre of mass; a P joint's moving mass is a point at the slide's end (the next
//! joint, or the base point for the last joint). Those are the rules of the four two-joint kinds,
//! which this module reproduces (tests) without sharing their closed forms.
//!
//! Newton–Euler in the plane: the forward pass ([`SerialBase::frames`]) gives every body's
//! centre-of-mass acceleration a_b and angular acceleration α_b; the backward pass sums, over
//! the bodies beyond joint k and the tip load F (the force the arm's end exerts on the chain), the
//! force F_k = Σ m_b (a_b + g0 ŷ) + F and the moment about joint k's pivot P_k,
//! M_k = Σ [(r_b − P_k) × m_b (a_b + g0 ŷ) + I_b α_b] + (p − P_k) × F. An R joint's torque is
//! M_k, a P joint's force F_k · u_k (u_k its axis). With the chain's reaction F from Eq. (3)
//! (massless actuated links, [`CartesianForce`]) this is τ = M_a q̈ + C q̇ + G + Jᵀ F, the
//! computed-torque law of the arm module for any chain.

use crate::error::{num, InputError, MapError, Result};
use crate::model::arm::ArmLink;
use crate::model::eq10::Eq10;
use crate::model::force::CartesianForce;
use crate::model::plant::ChainPlant;
use crate::model::serial::{JointType, SerialBase};
use crate::validate::{check_finite, check_len, check_output};
use nalgebra::{DMatrix, DVector, Vector2};
use num_dual::DualNum;

/// The inertia of a serial base's links, one per joint, checked against the joint types.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialInertia {
    links: Vec<ArmLink>,
}

fn bad(field: String, message: String) -> InputError {
    InputError::InvalidParameter { field, message }
}

impl SerialInertia {
    /// Checks `links` against `base`'s joints: one per joint, an R joint's link with its mass,
    /// centre of mass on the link (0..=length; a zero-length link's at or beyond the joint) and
    /// a non-negative inertia, a P joint's a mass only; every mass positive and finite.
    pub fn new(base: &SerialBase, links: Vec<ArmLink>) -> std::result::Result<Self, InputError> {
        let field = |j: usize, what: &str| format!("robot.base.joint{}.{what}", j + 1);
        if links.len() != base.m() {
            return Err(bad(
                "robot.base".into(),
                format!(
                    "the {} base has {} joints but {} joint tables: give one [robot.base.jointK] per joint, or none for a massless arm",
                    base.name(),
                    base.m(),
                    links.len()
                ),
            ));
        }
        for (j, (link, joint)) in links.iter().zip(base.joints()).enumerate() {
            let mass = match (*link, joint.kind) {
                (ArmLink::Revolute { mass, com, inertia }, JointType::Revolute) => {
                    let len = joint.link;
                    let on = com.is_finite() && com >= 0.0 && (len == 0.0 || com <= len);
                    if !on {
                        return Err(bad(
                            field(j, "com"),
                            format!("the centre of mass {} m is off the link: it must lie between the joint (0) and the link's end ({} m)", num(com), num(len)),
                        ));
                    }
                    if !(inertia.is_finite() && inertia >= 0.0) {
                        return Err(bad(
                            field(j, "inertia"),
                            format!("must be a finite, non-negative inertia about the centre of mass (kg m^2), got {}", num(inertia)),
                        ));
                    }
                    mass
                }
                (ArmLink::Prismatic { mass }, JointType::Prismatic) => mass,
                (ArmLink::Revolute { .. }, JointType::Prismatic) => {
                    return Err(bad(
                        field(j, "inertia"),
                        format!(
                            "joint {} of the {} base is prismatic: its carriage does not turn, so give it a mass only",
                            j + 1,
                            base.name()
                        ),
                    ))
                }
                (ArmLink::Prismatic { .. }, JointType::Revolute) => {
                    return Err(bad(
                        field(j, "com"),
                        format!(
                            "joint {} of the {} base is revolute: give its link's centre of mass and inertia as well as its mass",
                            j + 1,
                            base.name()
                        ),
                    ))
                }
            };
            if !(mass.is_finite() && mass > 0.0) {
                return Err(bad(
                    field(j, "mass"),
                    format!(
                        "must be a positive, finite mass (kg), got {}; leave the arm's masses out for a massless arm",
                        num(mass)
                    ),
                ));
            }
        }
        Ok(SerialInertia { links })
    }

    /// The links, one per joint.
    pub fn links(&self) -> &[ArmLink] {
        &self.links
    }
}

/// The whole robot on a serial base, with preallocated work space for the chain's terms.
#[derive(Debug, Clone)]
pub struct SerialDynamics {
    base: SerialBase,
    inertia: Option<SerialInertia>,
    force: CartesianForce,
    eq: Eq10,
}

impl SerialDynamics {
    /// `base` with its links' `inertia` (None: a massless arm) carrying the chain `plant`.
    pub fn new(base: SerialBase, inertia: Option<SerialInertia>, plant: ChainPlant) -> Result<Self> {
        let n = plant.n();
        Ok(SerialDynamics {
            base,
            inertia,
            force: CartesianForce::new(plant, None)?,
            eq: Eq10::new(n),
        })
    }

    /// The base.
    pub fn base(&self) -> &SerialBase {
        &self.base
    }

    /// The chain.
    pub fn plant(&self) -> &ChainPlant {
        self.force.plant()
    }

    /// The arm's link inertia (None: a massless arm).
    pub fn inertia(&self) -> Option<&SerialInertia> {
        self.inertia.as_ref()
    }

    /// Newton–Euler (module docs): the joint torques that move the arm along (q, q̇, q̈) under
    /// gravity `g0` while its end exerts `tip` on the chain.
    pub fn arm_torques(&self, q: &[f64], qd: &[f64], qdd: &[f64], g0: f64, tip: [f64; 2]) -> Vec<f64> {
        self.arm_torques_of(q, qd, qdd, g0, tip)
    }

    /// [`SerialDynamics::arm_torques`] in any dual-number scalar: the joint torques' derivatives
    /// along whatever directions (q, q̇, q̈) and the tip load carry, e.g. with respect to a plan's
    /// coefficients. In f64 it is `arm_torques` to the bit (the same operations in the same order).
    /// The slices must have the base's m entries (unchecked: the callers check them once).
    pub fn arm_torques_of<T: DualNum<f64> + Copy>(&self, q: &[T], qd: &[T], qdd: &[T], g0: f64, tip: [T; 2]) -> Vec<T> {
        let m = self.base.m();
        let frames = self.base.frames(q, qd, qdd);
        let cross = |r: [T; 2], f: [T; 2]| r[0] * f[1] - r[1] * f[0];
        let last = frames[m - 1].end;
        let p = [last[0][0], last[1][0]];
        // the subtree's force and its moment about the world origin, from the tip inward
        let mut force = tip;
        let mut moment = cross(p, tip);
        let mut tau = vec![T::from(0.0); m];
        for k in (0..m).rev() {
            let f = &frames[k];
            if let Some(arm) = &self.inertia {
                let (mass, r, acc, spin) = match arm.links[k] {
                    ArmLink::Revolute { mass, com, inertia } => {
                        let (u, [w, al]) = (f.axis, [f.angle[1], f.angle[2]]);
                        let r = [f.pivot[0][0] + u[0] * com, f.pivot[1][0] + u[1] * com];
                        let acc = [
                            f.pivot[0][2] - al * com * u[1] - w * w * com * u[0],
                            f.pivot[1][2] + al * com * u[0] - w * w * com * u[1],
                        ];
                        (mass, r, acc, al * inertia)
                    }
                    ArmLink::Prismatic { mass } => (
                        mass,
                        [f.end[0][0], f.end[1][0]],
                        [f.end[0][2], f.end[1][2]],
                        T::from(0.0),
                    ),
                };
                let load = [acc[0] * mass, (acc[1] + g0) * mass];
                force = [force[0] + load[0], force[1] + load[1]];
                moment += cross(r, load) + spin;
            }
            let pivot = [f.pivot[0][0], f.pivot[1][0]];
            tau[k] = match self.base.joints()[k].kind {
                JointType::Revolute => moment - cross(pivot, force),
                JointType::Prismatic => force[0] * f.axis[0] + force[1] * f.axis[1],
            };
        }
        tau
    }

    fn check_state(&self, q: &[f64], qd: &[f64], theta: &[f64], theta_dot: &[f64]) -> Result<()> {
        let (m, n) = (self.base.m(), self.plant().n());
        check_len("base joints q", m, q.len())?;
        check_len("base joint rates qd", m, qd.len())?;
        check_len("theta", n, theta.len())?;
        check_len("theta_dot", n, theta_dot.len())?;
        for (what, v) in [
            ("base joints q", q),
            ("base joint rates qd", qd),
            ("theta", theta),
            ("theta_dot", theta_dot),
        ] {
            check_finite(what, v)?;
        }
        Ok(())
    }

    /// The joint torques moving the whole robot along the joint motion (q, q̇, q̈) with the chain
    /// at (θ, θ̇): the base acceleration follows from the joints, the chain's reaction from Eq. (3).
    pub fn torques_with_qdd(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        theta: &[f64],
        theta_dot: &[f64],
    ) -> Result<Vec<f64>> {
        self.check_state(q, qd, theta, theta_dot)?;
        let pdd = self.base.forward_acceleration(q, qd, qdd)?;
        let g0 = self.plant().g0();
        let f = self.force.force(theta, theta_dot, [pdd[0], pdd[1] + g0])?;
        let tau = self.arm_torques(q, qd, qdd, g0, f);
        check_output("joint torques", &tau)?;
        Ok(tau)
    }

    /// The joint accelerations and torques that give the base acceleration a = (ẍ0, ÿ0 + g0) at
    /// joints (q, q̇) with the chain at (θ, θ̇): q̈ by the base's redundancy rule (`end` its
    /// end-link target, [`SerialBase::accelerations`]), τ by Newton–Euler with the chain's reaction.
    pub fn torques(
        &mut self,
        q: &[f64],
        qd: &[f64],
        theta: &[f64],
        theta_dot: &[f64],
        a: [f64; 2],
        end: Option<[f64; 3]>,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        self.check_state(q, qd, theta, theta_dot)?;
        check_finite("a", &a)?;
        let g0 = self.plant().g0();
        let qdd = self.base.accelerations(q, qd, [a[0], a[1] - g0], end)?;
        let f = self.force.force(theta, theta_dot, a)?;
        let tau = self.arm_torques(q, qd, &qdd, g0, f);
        check_output("joint torques", &tau)?;
        Ok((qdd, tau))
    }

    /// The whole robot's mass matrix in (q1..qm, θ1..θn): the arm's (Newton–Euler columns at
    /// q̇ = 0, no gravity) plus the chain's blocks, as in [`crate::model::ArmDynamics::mass_matrix`].
    pub fn mass_matrix(&mut self, q: &[f64], theta: &[f64]) -> Result<DMatrix<f64>> {
        let (m, n) = (self.base.m(), self.plant().n());
        let zq = vec![0.0; m];
        let zt = vec![0.0; n];
        self.check_state(q, &zq, theta, &zt)?;
        let plant = self.force.plant();
        let m_tot = plant.total_mass();
        self.eq.fill(plant.coefficients(), plant.g0(), theta, &zt);
        let j = self.base.jacobian(q)?;
        let mut out = DMatrix::zeros(m + n, m + n);
        for c in 0..m {
            let mut e = zq.clone();
            e[c] = 1.0;
            let col = self.arm_torques(q, &zq, &e, 0.0, [0.0; 2]);
            for r in 0..m {
                out[(r, c)] = col[r];
            }
        }
        let jtj = j.transpose() * &j * m_tot;
        let mut top = out.view_mut((0, 0), (m, m));
        top += jtj;
        let coupling = &self.eq.dau_t * &j;
        out.view_mut((m, 0), (n, m)).copy_from(&coupling);
        out.view_mut((0, m), (m, n)).copy_from(&coupling.transpose());
        out.view_mut((m, m), (n, n)).copy_from(&self.eq.du);
        check_output("whole-robot mass matrix", out.as_slice())?;
        Ok(out)
    }

    /// The whole robot's bias forces C ẋ + G in (q1..qm, θ1..θn) (what remains at zero
    /// acceleration), as in [`crate::model::ArmDynamics::bias`].
    pub fn bias(&mut self, q: &[f64], qd: &[f64], theta: &[f64], theta_dot: &[f64]) -> Result<DVector<f64>> {
        self.check_state(q, qd, theta, theta_dot)?;
        let (m, n) = (self.base.m(), self.plant().n());
        let plant = self.force.plant();
        let (g0, m_tot) = (plant.g0(), plant.total_mass());
        self.eq.fill(plant.coefficients(), g0, theta, theta_dot);
        let coef = plant.coefficients();
        let j = self.base.jacobian(q)?;
        let jd_qd = Vector2::from(self.base.jacobian_dot_times(q, qd)?);
        // N_a + g_a of Eq. (3)
        let mut na = Vector2::new(0.0, g0 * m_tot);
        for (k, thd) in theta_dot.iter().enumerate() {
            let w = coef.s[k] * thd * thd;
            na -= Vector2::new(w * self.eq.cos[k], w * self.eq.sin[k]);
        }
        let arm = DVector::from_vec(self.arm_torques(q, qd, &vec![0.0; m], g0, [0.0; 2]));
        let chain = j.transpose() * (jd_qd * m_tot + na);
        let rest = &self.eq.dau_t * jd_qd + &self.eq.nu + &self.eq.gu;
        let mut b = DVector::zeros(m + n);
        b.rows_mut(0, m).copy_from(&(arm + chain));
        b.rows_mut(m, n).copy_from(&rest);
        check_output("whole-robot bias forces", b.as_slice()).map_err(|_| MapError::Overflow {
            what: "whole-robot bias forces",
        })?;
        Ok(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::arm::{ArmDynamics, ArmInertia};
    use crate::model::base::{Base, BaseKind, Elbow};
    use crate::model::robot::Robot;
    use crate::model::serial::{Redundancy, SerialJoint};
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    /// On the four two-joint kinds, Newton–Euler gives the arm module's closed-form torques,
    /// mass matrix and bias forces (two routes that share no formula).
    #[test]
    fn two_joint_chains_have_the_arm_modules_dynamics() {
        let plant = ChainPlant::from_robot(&Robot::paper(9.81));
        let (a1, a2) = (1.4, 0.9);
        let r = |mass, com, inertia| ArmLink::Revolute { mass, com, inertia };
        let p = |mass| ArmLink::Prismatic { mass };
        let cases = [
            (
                BaseKind::RR {
                    a1,
                    a2,
                    elbow: Elbow::Right,
                },
                vec![SerialJoint::revolute(a1), SerialJoint::revolute(a2)],
                [r(2.0, 0.6, 0.3), r(1.1, 0.4, 0.1)],
            ),
            (
                BaseKind::RP,
                vec![SerialJoint::revolute(0.0), SerialJoint::prismatic(0.0, 0.0)],
                [r(2.0, 0.6, 0.3), p(0.7)],
            ),
            (
                BaseKind::PR {
                    a: a2,
                    elbow: Elbow::Left,
                },
                vec![SerialJoint::prismatic(0.0, 0.0), SerialJoint::revolute(a2)],
                [p(3.0), r(1.1, 0.4, 0.1)],
            ),
            (
                BaseKind::PP,
                vec![SerialJoint::prismatic(0.0, 0.0), SerialJoint::prismatic(0.0, FRAC_PI_2)],
                [p(3.0), p(1.5)],
            ),
        ];
        for (kind, joints, links) in cases {
            let old_base = Base::with_origin(kind, [0.2, 0.1]).unwrap();
            let new_base = SerialBase::new(joints, [0.2, 0.1], None, Redundancy::MinSpeed).unwrap();
            let inertia = SerialInertia::new(&new_base, links.to_vec()).unwrap();
            let mut old =
                ArmDynamics::new(old_base, Some(ArmInertia::new(kind, links).unwrap()), plant.clone()).unwrap();
            let mut new = SerialDynamics::new(new_base, Some(inertia), plant.clone()).unwrap();
            let (q, qd, th, thd, a) = ([0.4, 1.3], [0.5, -0.7], [-1.2, -1.9], [0.3, 0.8], [0.6, 8.0]);
            let want = old.torques(q, qd, &th, &thd, a).unwrap();
            let (_, got) = new.torques(&q, &qd, &th, &thd, a, None).unwrap();
            assert_relative_eq!(&want[..], &got[..], epsilon = 1e-11, max_relative = 1e-11);
            let (m0, m1) = (old.mass_matrix(q, &th).unwrap(), new.mass_matrix(&q, &th).unwrap());
            assert_relative_eq!(m0.as_slice(), m1.as_slice(), epsilon = 1e-12, max_relative = 1e-12);
            let (b0, b1) = (
                old.bias(q, qd, &th, &thd).unwrap(),
                new.bias(&q, &qd, &th, &thd).unwrap(),
            );
            assert_relative_eq!(b0.as_slice(), b1.as_slice(), epsilon = 1e-11, max_relative = 1e-11);
        }
    }

    #[test]
    fn bad_link_tables_name_the_field() {
        let base = SerialBase::new(
            vec![
                SerialJoint::revolute(0.5),
                SerialJoint::prismatic(0.0, 0.0),
                SerialJoint::revolute(0.3),
            ],
            [0.0; 2],
            None,
            Redundancy::MinSpeed,
        )
        .unwrap();
        let r = |mass, com| ArmLink::Revolute {
            mass,
            com,
            inertia: 0.1,
        };
        let p = |mass| ArmLink::Prismatic { mass };
        let msg = |links: Vec<ArmLink>| SerialInertia::new(&base, links).unwrap_err().to_string();
        assert!(msg(vec![r(1.0, 0.2), p(1.0)]).contains("3 joints but 2 joint tables"));
        assert!(msg(vec![r(1.0, 0.2), r(1.0, 0.1), r(1.0, 0.1)]).contains("robot.base.joint2.inertia"));
        assert!(msg(vec![r(1.0, 0.2), p(1.0), r(1.0, 0.4)]).contains("robot.base.joint3.com"));
        assert!(msg(vec![r(1.0, 0.2), p(-1.0), r(1.0, 0.1)]).contains("robot.base.joint2.mass"));
        assert!(msg(vec![p(1.0), p(1.0), r(1.0, 0.1)]).contains("robot.base.joint1.com"));
    }
}
