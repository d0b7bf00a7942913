//! Planning: rest-to-rest flat-output plans, their feasibility, their actuator limits and their
//! rounding floor, the optimised plans, and their export for firmware.

pub(crate) mod export;
pub(crate) mod family;
#[cfg(test)]
mod family_tests;
#[cfg(test)]
mod fixtures;
pub(crate) mod keep_out;
#[cfg(test)]
mod keep_out_optimize_tests;
#[cfg(test)]
mod keep_out_tests;
pub(crate) mod limits;
pub(crate) mod optimize;
#[cfg(test)]
mod optimize_tests;
pub(crate) mod path;
#[cfg(test)]
mod path_tests;
pub(crate) mod planner;
pub(crate) mod quadrature;
pub(crate) mod rounding;
pub(crate) mod serial_check;
pub(crate) mod serial_nodes;
pub(crate) mod serial_opt;
#[cfg(test)]
mod serial_opt_tests;
pub(crate) mod time_optimal;
pub(crate) mod timing_family;
#[cfg(test)]
mod timing_family_tests;
#[cfg(test)]
mod torque_tests;

pub use export::{exported_from, ident, Export};
pub use keep_out::{Approach, KeepOut, Link, Zone};
pub use limits::{
    check_static_torque, plan_and_check, shortest_duration, shortest_duration_bounded, shortest_duration_of, Channel,
    LimitCheck, Limits, Quantity, Shortest, TorqueLimit, Usage, RANGE_LIMIT,
};
pub use optimize::{
    CostWeights, OptimizeSpec, Optimized, OptimizedShortest, Optimizer, Progress, SerialOpt, SolveStats, MAX_EXTRA,
};
pub use path::{plan_along, PathPlan, PathShape, MAX_PATH_PLAN_DEGREE};
pub use planner::{Feasibility, Plan, Via};
pub use rounding::{check_plan_floor, plan_floor, PlanFloor};
pub use serial_check::{check_joint_bounds, serial_joints, serial_torques, JointBounds, SAMPLES_PER_DT};
pub use serial_nodes::{JointGrid, JOINT_TOL};

/// The optimiser's inner parts (the plan family, the quadrature, the gradient routes), public
/// only so that `examples/optimize_bench.rs` can time the routes against one another; a program
/// plans through [`Optimizer`].
pub mod internals {
    pub use super::family::{Family, Measure, NodeJets};
    pub use super::optimize::{choose_quadrature, cost_and_gradient, cost_and_gradient_by_jet, cost_and_gradient_with};
    pub use super::quadrature::Quadrature;
}
