//! The flat map and its inverses f and g, behind one trait: the data types they share, Taylor
//! jets ([`jet`]), the generic implementation for any n, the wrapper around the generated
//! modules, and the run-time choice between them.

mod choice;
mod data;
mod flat_maps;
mod generated;
pub(crate) mod generic;
pub mod jet;

pub use choice::{select, shipped, Impl};
pub use data::{flat_jet_len, state_jet_len, state_len, ControlOutput, FlatOutput, TrackStep, FLAT_FIELDS};
pub use flat_maps::FlatMaps;
#[cfg(feature = "cli")] // the bench (cli only) maps the generated code's guard errors itself
pub(crate) use generated::guard_error;
pub use generated::Generated;
pub use generic::{Generic, COS_EPS, ZETA_EPS};
