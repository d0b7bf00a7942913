//! The fixtures moved to the `xynr_tests` library (tests/src/lib.rs); this module re-exports
//! them for the test files that still say `mod common;`.
#![allow(unused_imports)]
pub use xynr_tests::*;
