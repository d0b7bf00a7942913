//! Simulation: the integrators (DOP853 for the closed loop, RK4, the plant tests' Dopri5) and
//! the closed loop that runs a plan through the controller and the plant, with its perturbed
//! variant for `xynr robust` and the rounding-floor analysis behind `sim.cp_tol`.

pub(crate) mod amplification;
pub(crate) mod auto;
pub(crate) mod dop853;
pub(crate) mod error_model;
pub(crate) mod integrate;
pub(crate) mod simulate;

/// The perturbed closed loop of `xynr robust` (a child of `simulate`).
pub(crate) use simulate::perturb;

pub use amplification::{component_name, start_response, ulp_amplification, Amplification};
pub use dop853::{Dop853, Dop853Options, Dop853Stats};
pub use integrate::{Dopri5, Dopri5Options, Rk4, Stats};
pub use perturb::{Perturbation, Pulse};
pub use simulate::{
    track, track_with, ClosedLoopRhs, Method, Sample, StopLimits, TrackConfig, DEFAULT_ATOL, DEFAULT_RTOL, MAX_STEPS,
};
