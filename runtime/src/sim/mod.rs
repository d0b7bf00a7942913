//! Simulation: the tracking law's gains, the integrators (DOP853 for the closed loop, fixed-step
//! RK4) and the closed loop that runs a plan through the controller and the plant.

pub mod amplification;
pub mod auto;
pub mod dop853;
pub mod dop_shared;
pub mod error_model;
pub mod gains;
pub mod rk4;
pub mod simulate;

/// The perturbed closed loop of `xynr robust` (a child of [`simulate`], re-exported here).
pub use simulate::perturb;
