//! The physical model: the robot's links, the base's kinematics, Eq. (10)'s mass matrix, the
//! plant built from it and the Eq. (3) force. Nothing here knows about flatness.

pub mod base;
pub mod eq10;
pub mod force;
pub mod plant;
pub mod robot;
pub mod state;
