//! The whole robot on a serial base ([`SerialBase`], any chain of R and P joints) as MuJoCo MJCF
//! and URDF, with the conventions of [`crate::model::describe`] (plane x–y as world x–z, hinges
//! about −y, the passive angles relative to the parent body).
//!
//! The tree follows the base's geometry (docs/math.md, "Serial bases"). Body k, moved by joint
//! k, has its frame at the joint's pivot:
//! - R: a hinge; the body turns, its x axis along its link; its centre of mass at (c_k, 0), the
//!   next pivot at (a_k, 0);
//! - P: a slide along (cos β_k, sin β_k) of the parent's frame, which it keeps (a carriage does
//!   not turn); its mass a point at the slide's end, the next pivot, at a_k (cos β_k, sin β_k).
//!
//! At q = 0 every body sits at the pivot the parent puts it, so the file's joint values are the
//! base's q. The chain hangs from the last body's next pivot, and with s = Σ_R q_k the last body's
//! orientation, the file's passive angles are φ_1 = θ_1 − s and φ_i = θ_i − θ_{i−1}.
//!
//! A massless arm (no link masses given: xynr's torques are then Jᵀ F alone) still needs bodies
//! that a simulator accepts: each is written with [`STANDIN_MASS`] at its joint's pivot (R) or
//! its slide's end (P) and the inertia [`POINT_INERTIA`], said in the file's first comment. That
//! adds m (J_b^T J_b) with m = 1e-12 kg to the mass matrix: below 1e-11 of a chain of rods of a
//! kilogram and a metre, so the file's mass matrix is xynr's massless one to that precision.

use crate::model::arm::ArmLink;
use crate::model::describe::{chain_nodes, write_mjcf, write_urdf, Node, POINT_INERTIA};
use crate::model::robot::Robot;
use crate::model::serial::{JointType, SerialBase};
use crate::model::serial_dynamics::SerialInertia;

/// The mass written for each body of a massless arm (kg): MuJoCo refuses a moving body
/// without mass.
pub const STANDIN_MASS: f64 = 1e-12;

/// What a serial robot's description is made of.
#[derive(Debug, Clone, Copy)]
pub struct SerialDescription<'a> {
    pub name: &'a str,
    pub robot: &'a Robot,
    pub base: &'a SerialBase,
    /// The arm's links, one per joint; `None` for a massless arm, written with stand-in bodies.
    pub arm: Option<&'a SerialInertia>,
    /// Motor limits per joint (N m for R, N for P), when given.
    pub torque_limits: Option<&'a [f64]>,
    /// Added to every passive joint spacing l_1..l_{n−1} (m), as in
    /// [`crate::model::describe::Description`].
    pub hinge_offset: f64,
}

impl SerialDescription<'_> {
    /// The tree from the first joint's body to the last passive link.
    fn nodes(&self) -> Vec<Node> {
        let mut out = Vec::new();
        let mut pos = self.base.origin();
        for (k, joint) in self.base.joints().iter().enumerate() {
            let (slide, next) = match joint.kind {
                JointType::Revolute => (None, [joint.link, 0.0]),
                JointType::Prismatic => {
                    let (s, c) = joint.axis.sin_cos();
                    (Some([c, s]), [joint.link * c, joint.link * s])
                }
            };
            let (mass, com, inertia) = match self.arm.map(|a| a.links()[k]) {
                Some(ArmLink::Revolute { mass, com, inertia }) => (mass, [com, 0.0], inertia),
                Some(ArmLink::Prismatic { mass }) => (mass, next, POINT_INERTIA),
                None if slide.is_none() => (STANDIN_MASS, [0.0, 0.0], POINT_INERTIA),
                None => (STANDIN_MASS, next, POINT_INERTIA),
            };
            out.push(Node {
                name: format!("arm{}", k + 1),
                joint: format!("q{}", k + 1),
                slide,
                pos,
                mass,
                com,
                inertia,
                length: if slide.is_none() { joint.link } else { 0.0 },
                limit: self.base.limits().map(|l| l[k]),
                torque: self.torque_limits.map(|t| t[k]),
            });
            pos = next;
        }
        out.extend(chain_nodes(self.robot, self.hinge_offset, pos));
        out
    }

    /// The MuJoCo model: bodies nested in tree order, a motor at every actuated joint, gravity,
    /// no contacts, a 1 ms RK4 step.
    pub fn mjcf(&self) -> String {
        self.note() + &write_mjcf(self.name, self.robot.g0(), &self.nodes(), self.base.m())
    }

    /// The same tree as URDF.
    pub fn urdf(&self) -> String {
        let text = write_urdf(self.name, self.robot.g0(), &self.nodes());
        // the XML declaration stays first
        match text.split_once('\n') {
            Some((decl, rest)) => format!("{decl}\n{}{rest}", self.note()),
            None => text,
        }
    }

    /// The comment on a massless arm's stand-in bodies (empty with the masses given).
    fn note(&self) -> String {
        if self.arm.is_some() {
            return String::new();
        }
        format!(
            "<!-- the {} arm is massless in xynr: its bodies carry {STANDIN_MASS:e} kg each (a simulator needs a mass), which changes the mass matrix by m J'J -->\n",
            self.base.name()
        )
    }
}
