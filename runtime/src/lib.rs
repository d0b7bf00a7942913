//! xynr runtime: the numerics for planar XYnR robots (model, flat maps, controller, plant).

pub mod error;
pub mod robot;
pub mod jet;
pub mod maps;
pub mod generic;
pub mod specialised;
pub mod planner;
pub mod limits;
pub mod simulate;
pub mod scenario;
#[cfg(feature = "cli")]
pub mod run;
#[cfg(feature = "cli")]
pub mod bench;
#[cfg(feature = "cli")]
pub mod paper;
pub mod plant;
pub mod eq10;
pub mod integrate;
pub mod dop853;
pub mod base;
pub mod force;

pub use error::{Result, XynrError};
pub use robot::{PassiveLink, Robot};
pub use generic::Generic;
pub use maps::{ControlOutput, FlatOutput};
#[cfg(feature = "cli")]
pub mod report;
