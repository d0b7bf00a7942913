//! Planning: rest-to-rest flat-output plans, their feasibility and their actuator limits.

pub mod planner;
pub mod limits;
