//! Resolving a parsed scenario into what its runs use: the duration (given, or the shortest one
//! that meets `[plan.limits]`), the plan with its feasibility and limit use, and the tracking
//! settings. Every command plans here, once; the run, the report and the sweeps take the result.
//!
//! [`resolve`] runs its stages in order, each reading the scenario and what the stages before it
//! chose: the duration, the plan, the optimisation (`[plan.optimize]`, which replaces the plan
//! by the optimised one and keeps the minimal plan beside it), the tracking settings. A setting
//! chosen from the plan (such as poles picked for it) goes in [`tracking`].

use crate::app::resolve_serial::SerialJoints;
use crate::app::scenario::{check_grid, CpTol, Integrator, PlanDuration, Poles, Scenario};
use crate::error::{InputError, Result, XynrError};
use crate::maps::generic::Generic;
use crate::maps::Impl;
use crate::plan::keep_out::{Approach, KeepOut};
use crate::plan::limits::{
    plan_and_check, shortest_duration, shortest_duration_of, LimitCheck, Quantity, Shortest, Usage,
};
use crate::plan::optimize::{OptimizeSpec, OptimizedShortest, Optimizer, Progress, SerialOpt, SolveStats};
use crate::plan::path::{plan_along, PathPlan};
use crate::plan::planner::{Feasibility, Plan};
use crate::plan::rounding::{check_plan_floor, check_plan_floor_of};
use crate::plan::timing_family::member_path_plan;
use crate::sim::amplification::SharedSensitivity;
use crate::sim::simulate::{Method, TrackConfig};

/// A scenario with its plan: everything a run, a report or a sweep needs.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The scenario as parsed.
    pub scenario: Scenario,
    /// The plan through the via points, over the resolved duration ([`Plan::duration`]): the
    /// optimised plan when `[plan.optimize]` asks for one, else the minimal plan.
    pub plan: Plan,
    /// Its feasibility: the smallest |ζ_i^(0)| and |cos(θ_i − θ_{i+1})| along it.
    pub feasibility: Feasibility,
    /// Peak use of each `[plan.limits]` bound along it (empty without limits).
    pub usage: Vec<Usage>,
    /// When `plan.duration = "shortest"`: the search over minimal plans (with `[plan.optimize]`
    /// its T* is the minimal plan's, and [`Optimization::shortest`] has the optimised one).
    pub shortest: Option<Shortest>,
    /// What the optimisation stage did; `None` without `[plan.optimize]` (or with extra = 0).
    pub optimization: Option<Optimization>,
    /// With `[plan.path]`: the path and timing law [`Resolved::plan`] is composed of.
    pub path: Option<PathPlan>,
    /// With `[[plan.keep_out]]`: each zone's closest approach along the plan (which stays clear).
    pub keep_out: Vec<Approach>,
    /// A serial base's joints along the plan, with their bounds' use; `None` for two joints.
    pub joints: Option<SerialJoints>,
    /// How the closed loop tracks the plan.
    pub tracking: Tracking,
}

/// The optimisation stage's result: the plan it started from and how the solve went.
#[derive(Debug, Clone)]
pub struct Optimization {
    /// `[plan.optimize]` as parsed.
    pub spec: OptimizeSpec,
    /// The minimal plan over the same duration as [`Resolved::plan`].
    pub minimal: Plan,
    /// The free coefficients (x's then y's) of the optimised plan.
    pub coefficients: Vec<f64>,
    /// Costs, evaluations, time, status and active limits of the solve at the final duration.
    pub stats: SolveStats,
    /// When `plan.duration = "shortest"`: the search over optimised plans.
    pub shortest: Option<OptimizedShortest>,
}

/// The tracking settings of the closed loop, as resolved for the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// Poles of the error dynamics (one for all, or 2n + 2).
    pub poles: Vec<f64>,
    /// Integrator of the closed loop.
    pub method: Method,
    /// What `track.poles = "auto"` and `sim.cp_tol = "auto"` chose and why, one line each
    /// (empty when the file sets both); `xynr check` and `xynr run` print them.
    pub auto: Vec<String>,
    /// The plan's rounding sensitivities, built once for the choices above and the floor
    /// `xynr run` checks and `xynr check` reports.
    pub(crate) sensitivity: SharedSensitivity,
}

impl Resolved {
    /// The plan's duration (s).
    pub fn duration(&self) -> f64 {
        self.plan.duration()
    }

    /// Number of passive links.
    pub fn n(&self) -> usize {
        self.scenario.n()
    }

    /// The closed loop's configuration with `implementation` of the maps.
    pub fn track_config(&self, implementation: Impl) -> TrackConfig {
        let sc = &self.scenario;
        TrackConfig {
            zeta_reset: sc.zeta_reset,
            implementation,
            limits: sc.limits,
            method: self.tracking.method,
            ..TrackConfig::new(sc.dt, self.tracking.poles.clone())
        }
    }
}

/// Resolves `sc`: the duration, the plan (checked for feasibility and against every limit along
/// its whole length), the optimisation, the tracking settings.
pub fn resolve(sc: &Scenario) -> Result<Resolved> {
    resolve_with(sc, &mut |_| {})
}

/// [`resolve`], reporting the optimiser's progress to `progress` (the commands' progress line).
pub fn resolve_with(sc: &Scenario, progress: &mut dyn FnMut(&Progress)) -> Result<Resolved> {
    let mut maps = Generic::new(&sc.robot)?;
    if let Some(arm) = sc.base.serial() {
        crate::app::resolve_serial::refuse_unsupported(sc, arm)?;
    }
    // a serial base's base-point limits are checked on a stand-in (resolve_serial::limit_base)
    let two = crate::app::resolve_serial::limit_base(sc)?;
    let base = &two;
    let mut check = LimitCheck::new(&sc.robot, base, &sc.plan_limits)?;
    let optimizing = sc.optimize.is_some_and(|o| o.extra > 0);
    let mut minimal_failure = None;
    let (duration, shortest) = match duration(sc, &mut maps, &mut check) {
        Ok(found) => found,
        // no minimal plan meets the limits: the optimiser's family may, so its search starts at
        // max_duration; the minimal plan's failure goes into the error if the family fails too
        Err(e) => match (&sc.duration, &e) {
            (PlanDuration::Shortest { max }, XynrError::Input(InputError::InvalidParameter { field, .. }))
                if optimizing && field == "plan.max_duration" =>
            {
                let max = *max;
                minimal_failure = Some(e);
                (max, None)
            }
            _ => return Err(e),
        },
    };
    check_grid(duration, sc.dt)?;
    let mut path = None;
    let (plan, feasibility, usage, optimization) = match (sc.optimize.filter(|o| o.extra > 0), &sc.path) {
        (None, Some(shape)) => {
            let p = plan_along(&mut maps, &sc.start, &sc.goal, duration, shape)?;
            let feasibility = p.plan.check_feasible(&mut maps)?;
            let usage = check.check(&p.plan, &mut maps)?;
            let plan = p.plan.clone();
            path = Some(p);
            (plan, feasibility, usage, None)
        }
        (None, None) => {
            let (plan, feasibility, usage) =
                plan_and_check(&mut maps, &mut check, &sc.start, &sc.goal, duration, &sc.vias)?;
            (plan, feasibility, usage, None)
        }
        (Some(spec), _) => {
            let search_from = match (&shortest, &minimal_failure) {
                (Some(s), _) => Some(s.duration),
                (None, Some(_)) => Some(duration),
                (None, None) => None,
            };
            let (plan, o) =
                optimized(sc, &mut maps, &spec, duration, search_from, progress).map_err(
                    |e| match minimal_failure {
                        Some(m) => past_the_minimal(duration, m, e),
                        None => e,
                    },
                )?;
            check_grid(plan.duration(), sc.dt)?;
            let feasibility = plan.check_feasible(&mut maps)?;
            if let Some(shape) = &sc.path {
                // the optimised timing law along the path, reported beside its plan
                let lowest = plan_along(&mut maps, &sc.start, &sc.goal, plan.duration(), shape)?;
                path = Some(member_path_plan(&lowest, spec.extra, &o.coefficients, plan.clone())?);
            }
            (plan, feasibility, base_point_usage(sc, &o), Some(o))
        }
    };
    // a plan made of rounding (too short a duration) is refused here, naming plan.duration;
    // an optimised plan is judged by its minimal plan, the one the boundary data define, and a
    // path plan (optimised or not) by the path plan of the lowest-degree timing law, made again
    // along the same path from the perturbed states
    match &sc.path {
        Some(shape) => {
            let lowest = plan_along(&mut maps, &sc.start, &sc.goal, plan.duration(), shape)?.plan;
            check_plan_floor_of(&mut maps, &lowest, &sc.start, &sc.goal, &mut |m, s, g, t| {
                Ok(plan_along(m, s, g, t, shape)?.plan)
            })?;
        }
        None => {
            let minimal = match &optimization {
                Some(o) => o.minimal.clone(),
                None => plan.clone(),
            };
            check_plan_floor(&mut maps, &minimal, &sc.start, &sc.goal, &sc.vias)?;
        }
    }
    // every plan, however chosen, is checked against the zones along its whole length (an
    // optimised one met them as constraints and passed this check already: the closest
    // approaches are reported); a serial base's actuated links follow its joint trajectory
    let (keep_out, joints) = match sc.base.serial() {
        Some(arm) => {
            let j = crate::app::resolve_serial::joints(sc, arm, &plan, &mut maps)?;
            let zones = crate::app::resolve_serial::zones(sc, arm, &j.samples)?;
            (zones.check(&plan, &mut maps)?, Some(j))
        }
        None => (
            KeepOut::new(&sc.robot, base, &sc.keep_out).check(&plan, &mut maps)?,
            None,
        ),
    };
    let tracking = tracking(sc, &plan);
    Ok(Resolved {
        scenario: sc.clone(),
        plan,
        feasibility,
        usage,
        shortest,
        optimization,
        path,
        keep_out,
        joints,
        tracking,
    })
}

/// The optimised plan's limit use as the plan's: for a serial base without its joints' bounds,
/// which are reported with its joints (`resolve_serial::joints`) as for a plan not optimised (the
/// solve's active limits keep them).
fn base_point_usage(sc: &Scenario, o: &Optimization) -> Vec<Usage> {
    let joint = |q: Quantity| {
        matches!(
            q,
            Quantity::JointSpeed(_) | Quantity::JointAccel(_) | Quantity::Torque(_) | Quantity::Range(_)
        )
    };
    match sc.base.serial() {
        Some(_) => o
            .stats
            .usage
            .iter()
            .filter(|u| !joint(u.channel.quantity))
            .cloned()
            .collect(),
        None => o.stats.usage.clone(),
    }
}

/// The error when neither the minimal plans up to `max` s nor the optimiser's family at `max` s
/// meet the limits: what was tried, both ways.
fn past_the_minimal(max: f64, minimal: XynrError, optimised: XynrError) -> XynrError {
    InputError::InvalidParameter {
        field: "plan.max_duration".into(),
        message: format!(
            "no duration up to {max} s meets every limit: the minimal plans fail at every duration the search tried ({minimal}), and the optimiser's family fails at {max} s ({optimised}); raise max_duration, relax [plan.limits] or raise plan.optimize.extra"
        ),
    }
    .into()
}

/// The optimisation stage: the plan of `spec` over `duration`, or with `duration = "shortest"`
/// the time-optimal one, searched down from `search_from`: the minimal plan's T*, or
/// max_duration when no minimal plan meets the limits. The optimiser returns only plans that
/// pass the continuous limit check.
fn optimized(
    sc: &Scenario,
    maps: &mut Generic,
    spec: &OptimizeSpec,
    duration: f64,
    search_from: Option<f64>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Plan, Optimization)> {
    // a serial base's base-point limits are checked on the stand-in, its joints, their bounds
    // and its zones (with the chain's links) by the optimiser's serial part
    let two = crate::app::resolve_serial::limit_base(sc)?;
    let base = &two;
    // the zones are constraints of the optimiser's programs, and its plans pass their check
    let zones = match sc.base.serial() {
        Some(_) => KeepOut::new(&sc.robot, base, &[]),
        None => KeepOut::new(&sc.robot, base, &sc.keep_out),
    };
    let mut optimizer = Optimizer::new(&sc.robot, base, &sc.plan_limits, spec, progress)
        .with_arm(sc.arm)
        .with_keep_out(&zones);
    if let Some(arm) = sc.base.serial() {
        optimizer = optimizer.with_serial(SerialOpt {
            arm,
            bounds: &sc.joint_bounds,
            zones: &sc.keep_out,
            dt: sc.dt,
        });
    }
    if let Some(shape) = &sc.path {
        // along a path the free coefficients are the timing law's
        optimizer = optimizer.along_path(shape, &sc.start, &sc.goal);
    }
    let (o, shortest) = match search_from {
        None => {
            let minimal = match &sc.path {
                Some(shape) => plan_along(maps, &sc.start, &sc.goal, duration, shape)?.plan,
                None => Plan::with_vias(maps, &sc.start, &sc.goal, duration, &sc.vias)?,
            };
            (optimizer.optimize(maps, &minimal)?, None)
        }
        Some(s) => {
            let (o, search) = optimizer.shortest(maps, &sc.start, &sc.goal, &sc.vias, s)?;
            (o, Some(search))
        }
    };
    let optimization = Optimization {
        spec: *spec,
        minimal: o.minimal,
        coefficients: o.coefficients,
        stats: o.stats,
        shortest,
    };
    Ok((o.plan, optimization))
}

/// The plan's duration: the given one, or the result of the shortest-duration search.
fn duration(sc: &Scenario, maps: &mut Generic, check: &mut LimitCheck) -> Result<(f64, Option<Shortest>)> {
    match sc.duration {
        PlanDuration::Seconds(t) => Ok((t, None)),
        PlanDuration::Shortest { max } => {
            if let Some(arm) = sc.base.serial() {
                let s = crate::app::resolve_serial::shortest(sc, arm, maps, check, max)?;
                return Ok((s.duration, Some(s)));
            }
            // along a path the search is over its timing laws: the time-optimal motion on it
            // and the keep-out zones are constraints of the search: a plan entering one fails
            let zones = KeepOut::new(&sc.robot, sc.base.two("plan.duration = \"shortest\"")?, &sc.keep_out);
            let s = match &sc.path {
                Some(shape) => shortest_duration_of(maps, check, 0.0, max, &mut |maps, t| {
                    let plan = plan_along(maps, &sc.start, &sc.goal, t, shape)?.plan;
                    zones.check(&plan, maps)?;
                    Ok(plan)
                })?,
                None if !zones.is_empty() => {
                    let last_via = sc.vias.iter().map(|v| v.t).fold(0.0, f64::max);
                    shortest_duration_of(maps, check, last_via, max, &mut |maps, t| {
                        let plan = Plan::with_vias(maps, &sc.start, &sc.goal, t, &sc.vias)?;
                        zones.check(&plan, maps)?;
                        Ok(plan)
                    })?
                }
                None => shortest_duration(maps, check, &sc.start, &sc.goal, &sc.vias, max)?,
            };
            Ok((s.duration, Some(s)))
        }
    }
}

/// The tracking settings: the scenario's poles and integrator as written, with `"auto"`
/// (the default for both) chosen for `plan` ([`crate::sim::auto`]). Where the analysis fails
/// the nominal −2 and cp_tol off stand in, with a line that says why.
fn tracking(sc: &Scenario, plan: &Plan) -> Tracking {
    use crate::sim::auto::{auto_cp_tol, auto_poles, NOMINAL_POLE};
    let mut auto = Vec::new();
    let sensitivity = SharedSensitivity::default();
    let poles = match &sc.poles {
        Poles::Given(p) => p.clone(),
        Poles::Auto => match auto_poles(&sensitivity, &sc.robot, plan, sc.dt, sc.method == Integrator::Rk4) {
            Ok(c) => {
                auto.push(c.reason);
                vec![c.pole]
            }
            Err(e) => {
                auto.push(format!("track.poles = auto: {NOMINAL_POLE} (not computed: {e})"));
                vec![NOMINAL_POLE]
            }
        },
    };
    let method = match sc.method {
        Integrator::Rk4 => Method::Rk4,
        Integrator::Adaptive { rtol, atol, cp_tol } => {
            let cp_tol = match cp_tol {
                CpTol::Given(v) => v,
                CpTol::Off => 0.0,
                CpTol::Auto => match auto_cp_tol(&sensitivity, &sc.robot, plan, &poles, sc.dt, rtol, atol) {
                    Ok(c) => {
                        auto.push(c.reason);
                        c.cp_tol
                    }
                    Err(e) => {
                        auto.push(format!("sim.cp_tol = auto: off (not computed: {e})"));
                        0.0
                    }
                },
            };
            Method::Adaptive { rtol, atol, cp_tol }
        }
    };
    Tracking {
        poles,
        method,
        auto,
        sensitivity,
    }
}
