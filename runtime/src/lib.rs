//! xynr runtime: the numerics for planar XYnR robots (model, flat maps, controller, plant).
//!
//! The modules are layered; each uses only those listed before it:
//! - [`error`] and the input checks every layer shares;
//! - [`model`]: the robot, its base kinematics, Eq. (10) and the independent plant;
//! - [`maps`]: the flat map and its inverses (jets, the generic code, the generated wrapper);
//! - [`plan`]: rest-to-rest plans, their feasibility, their limits and their optimisation;
//! - [`sim`]: the integrators and the closed loop;
//! - [`app`]: the scenario file and, behind the `cli` feature, the `xynr` commands.
//!
//! Each layer is a namespace (`runtime::plan::Plan`, `runtime::sim::track`); the files inside
//! it are private. What most programs need is re-exported here: a [`Robot`] of
//! [`PassiveLink`]s, the [`Generic`] maps for any n or the [`Generated`] ones behind the
//! [`FlatMaps`] trait ([`select`] picks), a [`Plan`] and the closed loop [`track`] with its
//! [`TrackConfig`], and a [`Scenario`] file [`resolve`]d into what its runs use. Plan a
//! rest-to-rest move of the paper's no-gravity robot and track it from 14 cm off the path:
//!
//! ```
//! use runtime::{track, Generic, PassiveLink, Plan, Robot, TrackConfig};
//! use std::f64::consts::PI;
//!
//! let robot = Robot::new(vec![PassiveLink::rod(1.0, 1.0), PassiveLink::rod(1.0, 1.0)], 0.0)?;
//! // extended states (x0, y0, θ1, θ2, ẋ0, ẏ0, θ̇1, θ̇2, ζ^(0..3)), at rest with ζ_2^(0) = 0.1
//! let start = [1.0, 1.0, 0.0, PI / 8.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0];
//! let goal = [1.0, 2.0, 0.0, PI / 4.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0];
//! let mut maps = Generic::new(&robot)?;
//! let plan = Plan::new(&mut maps, &start, &goal, 10.0)?;
//! assert!(plan.check_feasible(&mut maps)?.min_lrap.iter().all(|(z, _)| *z > 0.05));
//!
//! let mut actual = start;
//! (actual[0], actual[1]) = (0.9, 1.1);
//! let mut error = f64::INFINITY;
//! track(&robot, &plan, &actual, &TrackConfig::new(1e-2, vec![-2.0]), |s| {
//!     error = (s.cp_ref[0] - s.cp[0]).hypot(s.cp_ref[1] - s.cp[1]);
//!     Ok(())
//! })?;
//! // the designed error dynamics have brought 14 cm down to well under a millimetre
//! assert!(error < 1e-3, "{error}");
//! # Ok::<(), runtime::XynrError>(())
//! ```
//!
//! A scenario file goes the same way: [`Scenario::parse`] reads and validates it, [`resolve`]
//! plans it once (the duration, the plan, the tracking settings), and with the `cli` feature
//! [`app::run`] writes the CSV and checks the run against its designed error dynamics:
//!
//! ```
//! # #[cfg(feature = "cli")] {
//! use runtime::{app, resolve, Impl, Scenario};
//!
//! let (file, text) = app::paper::SCENARIOS[3]; // paper-tracking-gravity, 10 cm off the path
//! let resolved = resolve(&Scenario::parse(file, text)?)?;
//! let summary = app::run(&resolved, Impl::Auto, &mut std::io::sink())?;
//! assert!(summary.stopped.is_none());
//! assert!(summary.residual < app::RESIDUAL_TOLERANCE, "{}", summary.residual);
//! assert!(summary.final_error < 1e-4, "{}", summary.final_error);
//! # }
//! # Ok::<(), runtime::XynrError>(())
//! ```

// The facade's rule: an item is `pub` only if a user can name it through a public path; what
// the crate alone uses is `pub(crate)` (or private), so the dead-code lint sees it.
#![warn(unreachable_pub)]

pub mod app;
pub mod error;
pub mod maps;
pub mod model;
pub mod plan;
pub mod sim;
pub(crate) mod validate;

pub use app::{resolve, Scenario};
pub use error::{chain_message, FileError, InputError, MapError, PlanError, Result, SimError, XynrError};
pub use maps::{select, ControlOutput, FlatMaps, FlatOutput, Generated, Generic, Impl};
pub use model::{PassiveLink, Robot};
pub use plan::Plan;
pub use sim::{track, TrackConfig};
