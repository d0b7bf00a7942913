//! Planning: rest-to-rest flat-output plans, their feasibility, their actuator limits and their
//! rounding floor, and their export for firmware.

pub mod export;
pub mod family;
pub mod limits;
pub mod optimize;
#[cfg(test)]
mod optimize_tests;
pub mod planner;
pub mod quadrature;
pub mod rounding;
