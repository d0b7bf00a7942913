//! The application layer: the scenario file and its resolution into a plan (part of the lean
//! library, since reading a scenario needs only serde/toml) and, behind the `cli` feature, the
//! `xynr` commands ([`command`]) with their plotting and progress crates.

#[cfg(feature = "cli")]
pub mod bench;
#[cfg(feature = "cli")]
pub mod casadi;
#[cfg(feature = "cli")]
pub mod command;
#[cfg(feature = "cli")]
pub mod emitted_c;
#[cfg(feature = "cli")]
pub mod native;
#[cfg(feature = "cli")]
pub mod paper;
#[cfg(feature = "cli")]
pub mod publish;
#[cfg(feature = "cli")]
pub mod report;
pub mod resolve;
#[cfg(feature = "cli")]
pub mod robust;
#[cfg(feature = "cli")]
pub mod run;
pub mod scenario;
pub mod scenario_optimize;
#[cfg(feature = "cli")]
pub mod solve_line;
#[cfg(feature = "cli")]
pub mod staged;
