//! Simulation: the tracking law's gains, the integrators (DOP853 for the closed loop, fixed-step
//! RK4) and the closed loop that runs a plan through the controller and the plant, with its
//! perturbed variant for `xynr robust` (and its torque-held sampled run, `torque_hold`) and the
//! rounding-floor analysis behind `sim.cp_tol`.

pub(crate) mod amplification;
pub(crate) mod auto;
pub(crate) mod dop853;
/// What DOP853 shares with the test crate's Dormand–Prince 5(4), public for that crate.
pub mod dop_shared;
pub(crate) mod error_model;
pub(crate) mod gains;
pub(crate) mod rk4;
pub(crate) mod simulate;
pub mod torque_hold;

/// The perturbed closed loop of `xynr robust` (a child of `simulate`).
pub(crate) use simulate::perturb;

pub use amplification::{component_name, start_response, ulp_amplification, Amplification};
pub use dop853::{Dop853, Dop853Options};
pub use dop_shared::Stats;
pub use gains::gains_from_poles;
pub use perturb::{Perturbation, Pulse};
pub use rk4::Rk4;
pub use simulate::{
    track, track_with, ClosedLoopRhs, Method, Sample, StopLimits, TrackConfig, DEFAULT_ATOL, DEFAULT_RTOL, MAX_STEPS,
};
pub use torque_hold::{forward_dynamics, TorqueHold};
