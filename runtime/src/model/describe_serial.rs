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

use crate::model::arm::ArmLink;
use crate::model::describe::{chain_nodes, write_mjcf, write_urdf, Node, POINT_INERTIA};
use crate::model::robot::Robot;
use crate::model::serial::{JointType, SerialBase};
use crate::model::serial_dynamics::SerialInertia;

/// What a serial robot's description is made of.
#[derive(Debug, Clone, Copy)]
pub struct SerialDescription<'a> {
    pub name: &'a str,
    pub robot: &'a Robot,
    pub base: &'a SerialBase,
    /// The arm's links, one per joint (the simulators have no massless bodies).
    pub arm: &'a SerialInertia,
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
        for (k, (joint, link)) in self.base.joints().iter().zip(self.arm.links()).enumerate() {
            let (slide, next) = match joint.kind {
                JointType::Revolute => (None, [joint.link, 0.0]),
                JointType::Prismatic => {
                    let (s, c) = joint.axis.sin_cos();
                    (Some([c, s]), [joint.link * c, joint.link * s])
                }
            };
            let (mass, com, inertia) = match *link {
                ArmLink::Revolute { mass, com, inertia } => (mass, [com, 0.0], inertia),
                ArmLink::Prismatic { mass } => (mass, next, POINT_INERTIA),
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
        write_mjcf(self.name, self.robot.g0(), &self.nodes(), self.base.m())
    }

    /// The same tree as URDF.
    pub fn urdf(&self) -> String {
        write_urdf(self.name, self.robot.g0(), &self.nodes())
    }
}
