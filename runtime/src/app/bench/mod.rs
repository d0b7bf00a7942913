//! `xynr bench`'s measurements, one module per idea: the inputs every timing shares
//! ([`mod@inputs`], a leaf), the functions timed ([`function`]), the one timing loop ([`timing`]),
//! the raw emitted functions ([`raw`]), the native contestants of the flat map and the handle
//! that only lets a checked one be timed ([`contestant`], `emitted_c`, `casadi`), the
//! per-function table ([`per_function`]), the closed loop's rate ([`closed_loop`]) and the
//! integrators' work–precision ([`work_precision`]; its figure is `report::work_precision`'s).
//! Nothing here prints: the command (`crate::app::command::bench`) shows what it is given.
//!
//! The modules import one another by their own paths, never through the re-exports below (which
//! are for the benchmarks and examples outside the crate), so that no two files import each other.

pub(crate) mod casadi;
pub mod closed_loop;
pub mod contestant;
pub(crate) mod emitted_c;
pub mod function;
pub mod inputs;
pub mod per_function;
pub mod raw;
pub mod timing;
pub mod work_precision;

pub use closed_loop::{tracking_rate, tracking_rate_with};
pub use function::Function;
pub use inputs::{inputs, Inputs};
pub use raw::Raw;
pub use work_precision::N3_LOW_ZETA;
