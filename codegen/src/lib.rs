//! xynr code generator: a small hand-written computer algebra system (hash-consed DAG, memoised
//! derivatives, substitution, evaluator), the XYnR model built on it, and the emitter of
//! straight-line Rust for `generated/` and of the same programs as C (`emit_c`).

pub mod deriv;
pub mod emit;
pub mod emit_c;
pub mod emit_serial;
pub mod emit_serial_torque;
pub mod emit_tracker;
pub mod eval;
pub mod expr;
pub mod files;
mod jet;
pub mod lower;
pub mod model;
mod overflow;
mod pair;
pub mod sexpr;

pub use files::{generate, Mode};
pub mod bake;
