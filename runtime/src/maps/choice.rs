//! The run-time choice of implementation: the generated module where `codegen` emitted one for
//! the robot's n, the generic jets otherwise, or either on request.

use crate::error::{InputError, Result};
use crate::maps::flat_maps::FlatMaps;
use crate::maps::generated::Generated;
use crate::maps::generic::Generic;
use crate::model::robot::Robot;

/// Which implementation to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Impl {
    /// The generic jet implementation (any n).
    Generic,
    /// The generated module for this n; an error names the codegen command when none is shipped.
    Generated,
    /// Generated where shipped, generic otherwise.
    Auto,
}

/// The numbers of passive links with a generated module.
pub fn shipped() -> &'static [usize] {
    generated::SHIPPED
}

/// Builds the maps for `robot` with the chosen implementation.
pub fn select(robot: &Robot, which: Impl) -> Result<Box<dyn FlatMaps>> {
    let n = robot.n();
    let generic = || -> Result<Box<dyn FlatMaps>> { Ok(Box::new(Generic::new(robot)?)) };
    match which {
        Impl::Generic => generic(),
        Impl::Generated | Impl::Auto => match build_generated(robot)? {
            Some(g) => Ok(g),
            None if which == Impl::Auto => generic(),
            None => Err(InputError::InvalidParameter {
                field: "impl".into(),
                message: format!(
                    "no generated module for n = {n} (shipped: {:?}); run `cargo run -p codegen -- --n {n}` and rebuild, or use --impl generic",
                    shipped()
                ),
            }.into()),
        },
    }
}

/// The wrapper for `robot.n()` if `codegen` emitted that module: expands from
/// `generated::for_each_module!`, so every module in `generated/src/lib.rs` is dispatched.
fn build_generated(robot: &Robot) -> Result<Option<Box<dyn FlatMaps>>> {
    macro_rules! arm {
        ($n:literal, $m:ident, $t:ty) => {
            if robot.n() == $n {
                return Ok(Some(Box::new(Generated::<$t>::new(robot)?)));
            }
        };
    }
    generated::for_each_module!(arm);
    Ok(None)
}
