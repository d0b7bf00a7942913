//! The application layer: the scenario file and its resolution into a plan (part of the lean
//! library, since reading a scenario needs only serde/toml) and, behind the `cli` feature, the
//! runs, the reports and the `xynr` commands ([`command`]) with their plotting and progress
//! crates.
//!
//! The namespaces whose name says what their items are stay public: [`paper`] (the embedded
//! scenarios), [`robust`] (the robustness sweep), [`mod@bench`] (the benchmarks' measurements),
//! [`report`] (one module per figure) and [`command`] (one module per subcommand).

#[cfg(feature = "cli")]
pub mod bench;
#[cfg(feature = "cli")]
pub mod command;
pub mod fields;
#[cfg(feature = "cli")]
pub(crate) mod float_text;
#[cfg(feature = "cli")]
pub mod native;
#[cfg(feature = "cli")]
pub mod paper;
#[cfg(feature = "cli")]
pub mod report;
pub(crate) mod resolve;
pub(crate) mod resolve_serial;
#[cfg(feature = "cli")]
pub mod robust;
#[cfg(feature = "cli")]
pub(crate) mod run;
pub(crate) mod run_joints;
pub(crate) mod scenario;
pub(crate) mod scenario_arm;
pub(crate) mod scenario_keep_out;
pub(crate) mod scenario_optimize;
pub(crate) mod scenario_path;
pub mod scenario_robust;
pub(crate) mod scenario_serial;
#[cfg(test)]
mod scenario_serial_tests;
#[cfg(feature = "cli")]
pub mod sweep;

pub use crate::plan::optimize::OptimizedShortest;
#[cfg(feature = "cli")]
pub use command::staged::remove_on_interrupt;
pub use resolve::{resolve, resolve_with, Optimization, Resolved, Tracking};
pub use resolve_serial::SerialJoints;
#[cfg(feature = "cli")]
pub use run::{
    column_names, column_names_for, csv_header, csv_header_for, output_name, run, run_with_columns, summary_table,
    Deviation, Summary, RESIDUAL_TOLERANCE,
};
pub use run_joints::JOINT_TOLERANCE;
pub use scenario::{CpTol, Integrator, PlanDuration, Poles, Scenario};
