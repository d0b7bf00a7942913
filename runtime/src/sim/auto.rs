//! The defaults that fit the robot: `track.poles = "auto"` and `sim.cp_tol = "auto"`, chosen
//! from the resolved plan with the closed loop's rounding analysis (`amplification.rs`).
//!
//! Poles: the nominal −2 stays where its rounding floor (the CP deviation one ulp of one state
//! component causes in the exact closed loop) is below [`FLOOR_BOUND`]; otherwise the slowest
//! uniform pole whose floor is below it, found on a ladder and refined by bisection in log |p|.
//! The integrator must resolve that pole: RK4 at `sim.dt` is held to |p|·dt ≤ [`RK4_POLE_DT`],
//! the adaptive method to the poles its step budget can follow (|p|·dt ≤ [`ADAPTIVE_POLE_DT`]).
//!
//! cp_tol: error control on the CP is needed where u's rounding noise, integrated over one
//! output row, reaches the tolerance of ζ_n^(2n−1) (the controller state whose rate is u). There
//! the adaptive method can meet that component's tolerance only with ever smaller steps, and a
//! run stops at its step budget. The predicted noise is the one-ulp figure times the 100 a run
//! collects (the same factor as the floor's warning); when on, cp_tol is the self-check's bound
//! over 100, and each component's floor cp_tol / D_i follows from its CP sensitivity D_i.

use crate::error::Result;
use crate::model::robot::Robot;
use crate::plan::planner::Plan;
use crate::sim::amplification::{Sensitivity, SharedSensitivity};
use crate::sim::simulate::STEP_BUDGET_PER_ROW;

/// The rounding floor `track.poles = "auto"` keeps below (m): four orders under the self-check's
/// 1e-6 m, for the 10–100 times the one-ulp figure that a run collects.
const FLOOR_BOUND: f64 = 1e-10;
/// The nominal uniform pole (the paper's −2), kept where its floor allows.
pub(crate) const NOMINAL_POLE: f64 = -2.0;
/// RK4 at step dt follows a pole p to the self-check's accuracy while |p|·dt ≤ this (the n = 8
/// and 12 runs at −20: dt = 5 ms, |p|·dt = 0.1, end "ok"; dt = 10 ms, 0.2, does not).
const RK4_POLE_DT: f64 = 0.1;
/// The adaptive method resolves a pole p with steps of about 1/|p| (DOP853 is stable to about
/// |h p| = 6 on the negative real axis; its error control asks for less), so its budget of
/// [`STEP_BUDGET_PER_ROW`] steps per row holds poles up to |p|·dt of about this.
const ADAPTIVE_POLE_DT: f64 = STEP_BUDGET_PER_ROW / 10.0;
/// The run collects about this many times the one-ulp figures (BENCHMARKS.md, "Large n").
const RUN_COLLECTS: f64 = 100.0;
/// cp_tol when `"auto"` turns it on (m): the self-check's 1e-6 m over [`RUN_COLLECTS`].
const AUTO_CP_TOL: f64 = 1e-8;

/// Scale factors of the nominal pole tried first; bisection refines between neighbours.
const LADDER: [f64; 9] = [1.5, 2.5, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0];
/// Bisection steps in log |p| between two ladder rungs (a ratio of at most 2.5 → within 6%).
const BISECTIONS: usize = 4;

/// The poles `"auto"` chose, and why.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PoleChoice {
    /// The uniform pole (s⁻¹, negative).
    pub pole: f64,
    /// Its rounding floor (m).
    pub floor: f64,
    /// The floor at the nominal −2 (m).
    pub nominal_floor: f64,
    /// One line for `xynr check` and the run summary.
    pub reason: String,
}

/// The rounding floor with all poles at `p`, infinite where the error dynamics overflow. The
/// sensitivities `sens` are the plan's, computed once for every pole tried.
fn floor_at(sens: std::result::Result<&Sensitivity, &str>, robot: &Robot, plan: &Plan, p: f64) -> f64 {
    sens.ok()
        .and_then(|s| s.ulp_amplification(robot, plan, &[p]).ok())
        .map_or(f64::INFINITY, |a| a.deviation)
}

/// The fastest uniform pole the integrator follows at output step `dt` (`rk4`: fixed steps).
fn fastest_pole(dt: f64, rk4: bool) -> f64 {
    -(if rk4 { RK4_POLE_DT } else { ADAPTIVE_POLE_DT }) / dt
}

/// `track.poles = "auto"` for `plan` (see the module text), from the plan's sensitivities
/// `shared`. `dt` is `sim.dt`, `rk4` whether the run uses fixed RK4 steps.
pub(crate) fn auto_poles(
    shared: &SharedSensitivity,
    robot: &Robot,
    plan: &Plan,
    dt: f64,
    rk4: bool,
) -> Result<PoleChoice> {
    let sens = shared.get(robot, plan, &[NOMINAL_POLE]);
    let nominal_floor = floor_at(sens, robot, plan, NOMINAL_POLE);
    if nominal_floor < FLOOR_BOUND {
        return Ok(PoleChoice {
            pole: NOMINAL_POLE,
            floor: nominal_floor,
            nominal_floor,
            reason: format!(
                "track.poles = auto: {NOMINAL_POLE} (its rounding floor {nominal_floor:.1e} m is below {FLOOR_BOUND:.0e} m)"
            ),
        });
    }
    let limit = fastest_pole(dt, rk4);
    let integrator = if rk4 {
        format!("RK4 at sim.dt = {dt} s follows poles to {limit:.3} (|p| dt <= {RK4_POLE_DT})")
    } else {
        format!("the adaptive method's step budget at sim.dt = {dt} s follows poles to {limit:.3e}")
    };
    // the first rung below the bound, within what the integrator follows
    let mut slow = (NOMINAL_POLE, nominal_floor);
    let mut fast = None;
    let mut best = slow;
    for f in LADDER {
        let p = NOMINAL_POLE * f;
        if p < limit {
            break;
        }
        let fl = floor_at(sens, robot, plan, p);
        if fl < best.1 {
            best = (p, fl);
        }
        if fl < FLOOR_BOUND {
            fast = Some((p, fl));
            break;
        }
        slow = (p, fl);
    }
    let Some(mut fast) = fast else {
        return Ok(PoleChoice {
            pole: best.0,
            floor: best.1,
            nominal_floor,
            reason: format!(
                "track.poles = auto: {:.3} (floor {:.1e} m at {NOMINAL_POLE}; warning: no uniform pole the integrator follows brings it below {FLOOR_BOUND:.0e} m: {integrator}; the lowest floor, {:.1e} m, is at {:.3}; use a smaller sim.dt or give track.poles)",
                best.0, nominal_floor, best.1, best.0
            ),
        });
    };
    // bisection in log |p|: keep a failing slow end and a passing fast end
    for _ in 0..BISECTIONS {
        let p = -(slow.0 * fast.0).sqrt();
        let fl = floor_at(sens, robot, plan, p);
        if fl < FLOOR_BOUND {
            fast = (p, fl);
        } else {
            slow = (p, fl);
        }
    }
    // two significant digits, rounded towards the faster (passing) side
    let mag = 10f64.powf(fast.0.abs().log10().floor() - 1.0);
    let rounded = -(fast.0.abs() / mag).ceil() * mag;
    let fl = floor_at(sens, robot, plan, rounded);
    if fl < FLOOR_BOUND && rounded >= limit {
        fast = (rounded, fl);
    }
    Ok(PoleChoice {
        pole: fast.0,
        floor: fast.1,
        nominal_floor,
        reason: format!(
            "track.poles = auto: {} (the rounding floor at {NOMINAL_POLE} is {nominal_floor:.1e} m, above {FLOOR_BOUND:.0e} m; {} is the slowest uniform pole below it, {:.1e} m; {integrator})",
            fast.0, fast.0, fast.1
        ),
    })
}

/// `sim.cp_tol = "auto"`, and why.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CpTolChoice {
    /// 0 (off) or [`AUTO_CP_TOL`].
    pub cp_tol: f64,
    /// The predicted noise of u over one row, [`RUN_COLLECTS`] × one ulp's δu × dt.
    pub noise: f64,
    /// The tolerance of ζ_n^(2n−1): atol + rtol · max |ζ_n^(2n−1)|.
    pub tolerance: f64,
    /// One line for `xynr check` and the run summary.
    pub reason: String,
}

/// `sim.cp_tol = "auto"` for the adaptive method with `rtol`, `atol` and rows every `dt`
/// (see the module text), from the plan's sensitivities `shared`. A noise that cannot be
/// predicted is its error's message, all resolve shows of it.
pub(crate) fn auto_cp_tol(
    shared: &SharedSensitivity,
    robot: &Robot,
    plan: &Plan,
    poles: &[f64],
    dt: f64,
    rtol: f64,
    atol: f64,
) -> std::result::Result<CpTolChoice, String> {
    let sens = shared.get(robot, plan, poles)?;
    let u = sens.u_noise(robot, plan, poles).map_err(|e| e.to_string())?;
    let noise = RUN_COLLECTS * u.noise * dt;
    let tolerance = atol + rtol * u.rate_scale;
    let on = noise >= tolerance || noise.is_nan();
    let (cp_tol, verdict) = if on {
        (AUTO_CP_TOL, format!("{AUTO_CP_TOL:e} m"))
    } else {
        (0.0, "off".to_string())
    };
    Ok(CpTolChoice {
        cp_tol,
        noise,
        tolerance,
        reason: format!(
            "sim.cp_tol = auto: {verdict} (u's predicted rounding noise over one row, {noise:.1e}, is {} the tolerance of zeta_n^({}), {tolerance:.1e})",
            if on { "at or above" } else { "below" },
            2 * robot.n() - 1
        ),
    })
}
