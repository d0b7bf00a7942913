//! The physical model: the robot's links, the base's kinematics, Eq. (10)'s mass matrix, the
//! plant built from it, the Eq. (3) force and the actuated arm's dynamics with the joint torques. Nothing here knows about flatness.
//!
//! The independent plant [`ChainPlant`] and the force are public on purpose: they are what the
//! physics tests check the flat maps and the closed loop against.

pub(crate) mod any_base;
pub(crate) mod arm;
pub(crate) mod base;
pub mod describe;
pub mod describe_serial;
pub(crate) mod eq10;
pub(crate) mod force;
pub(crate) mod plant;
pub(crate) mod robot;
pub(crate) mod serial;
pub(crate) mod serial_dynamics;
pub(crate) mod serial_on_board;
pub(crate) mod serial_path;
#[cfg(test)]
mod serial_torque_tests;
pub(crate) mod state;

pub use any_base::{AnyBase, SerialArm};
pub use arm::{whole_robot_torques_of, ArmDynamics, ArmInertia, ArmLink};
pub use base::{Base, BaseKind, Elbow};
pub use force::{cartesian_force, joint_torques, CartesianForce};
pub use plant::ChainPlant;
pub use robot::{gravity_from_tilt, LinkSpec, PassiveLink, Robot, MIN_LINK_LENGTH};
pub use serial::{default_axes, JointType, Redundancy, SerialBase, SerialJoint, SERIAL_SINGULAR_TOL};
pub use serial_dynamics::{SerialDynamics, SerialInertia};
pub use serial_path::{joint_trajectory, BaseMotion, JointSample};
pub use state::{Layout, StateView, StateViewMut};
