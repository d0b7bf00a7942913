//! `xynr check`: validate a scenario, print its derived geometry, its plan's optimisation,
//! feasibility and limit use, and the rounding floor of its closed loop; no simulation.

use super::{load, resolve_line};
use crate::app::resolve::{Optimization, Resolved};
use crate::plan::limits::Usage;
use crate::plan::optimize::DEFAULT_ZETA_FRACTION;
use anyhow::Result;
use std::path::PathBuf;

/// `xynr check FILE`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario TOML file.
    pub file: PathBuf,
}

/// Validates the scenario, resolves it and prints what was found.
pub fn main(args: Args) -> Result<()> {
    let sc = load(&args.file)?;
    geometry(&sc);
    let resolved = resolve_line(&sc)?;
    plan(&resolved);
    super::floor::print(&resolved);
    Ok(())
}

/// The largest n whose λ_ij `check` lists one by one.
const LAMBDA_LIST_MAX_N: usize = 12;

/// The robot's derived geometry: spacings l_i and the λ_ij.
fn geometry(sc: &crate::app::scenario::Scenario) {
    let r = &sc.robot;
    println!("scenario {}: n = {}, g0 = {} m/s^2", sc.name, r.n(), r.g0());
    for (i, l) in r.l().iter().enumerate() {
        println!("  l{} = {l}", i + 1);
    }
    // n(n − 1)/2 of them: 780 at n = 40, more than anyone reads
    if r.n() > LAMBDA_LIST_MAX_N {
        println!(
            "  lambda_ij: {} values, listed for n <= {LAMBDA_LIST_MAX_N}",
            r.n() * (r.n() - 1) / 2
        );
        return;
    }
    for i in 0..r.n() {
        for j in i + 1..r.n() {
            println!("  lambda{}{} = {}", i + 1, j + 1, r.lambda(i, j));
        }
    }
}

/// A serial base's joints along the plan: how they were integrated and checked, and each
/// per-joint bound's use.
fn serial_joints(resolved: &Resolved, j: &crate::app::SerialJoints) {
    let Some(arm) = resolved.scenario.base.serial() else {
        return;
    };
    println!(
        "{} base: joints integrated along the plan ({} samples, 16 RK4 steps each, redundancy \"{}\"); they place the base point within {:.3e} m of the plan's",
        arm.base.name(),
        j.samples.len(),
        arm.base.redundancy().name(),
        j.base_error
    );
    println!(
        "  regular throughout: min sigma_min/sigma_max of J = {:.6} at t = {:.4} s",
        j.min_sigma.0, j.min_sigma.1
    );
    match arm.base.limits() {
        Some(_) => {
            println!("  joint ranges robot.base.q_min..q_max met (each step's cubic interpolant, crossings bisected)")
        }
        None => println!("  no joint ranges given (robot.base.q_min, q_max)"),
    }
    if !j.usage.is_empty() {
        println!("  per-joint bounds met (joint_speed: sampled with its cubic interpolant between samples, crossings bisected; joint_accel, torque: peaks above 90 % of a bound refined between samples, crossings bisected); peak use:");
        for u in &j.usage {
            println!("    {}", usage_text(u));
        }
    }
}

/// The shortest-duration search, the plan, its via points, its limit use and its feasibility.
fn plan(resolved: &Resolved) {
    let Resolved {
        plan,
        feasibility: feas,
        usage,
        shortest,
        ..
    } = resolved;
    if let Some(s) = shortest {
        let whose = match (&resolved.optimization, &resolved.path) {
            (Some(_), Some(_)) => " of the lowest-degree timing law",
            (Some(_), None) => " of the minimal plan",
            (None, _) => "",
        };
        println!(
            "shortest duration{whose} T* = {:.6} s ({} plans checked; T = {:.6} s fails: {})",
            s.duration, s.plans_checked, s.infeasible_below, s.reason_below
        );
        if let Some(a) = s.usage.first() {
            println!(
                "  active limit: {} ({} = {:.6} of the bound {}) at t = {:.4} s",
                a.channel.field(),
                a.channel.quantity,
                a.value,
                a.channel.bound,
                a.time
            );
        }
    }
    match (&resolved.optimization, resolved.scenario.optimize) {
        (Some(o), _) => optimization(o, shortest.as_ref().map(|s| s.duration), resolved.path.is_some()),
        (None, Some(_)) => println!("plan.optimize.extra = 0: the minimal plan, not optimised"),
        (None, None) => {}
    }
    println!(
        "plan: degree {} in t/T, {} via point(s)",
        plan.degree(),
        plan.vias().len()
    );
    if let Some(p) = &resolved.path {
        path_line(p);
    }
    for v in plan.vias() {
        let (mut cx, mut cy) = (vec![0.0; 2], vec![0.0; 2]);
        plan.jet_at(v.t, &mut cx, &mut cy);
        println!(
            "  via t = {} s: cp = ({:.9}, {:.9}), velocity ({:.6}, {:.6})",
            v.t,
            cx[0],
            cy[0],
            cx[1] + 0.0,
            cy[1] + 0.0
        );
    }
    for a in &resolved.keep_out {
        println!(
            "keep-out plan.keep_out[{}] ({}) clear (sampled, dips refined): closest approach {} at t = {:.4} s, {:.6} m away",
            a.zone, resolved.scenario.keep_out[a.zone], a.link, a.time, a.clearance
        );
    }
    if !usage.is_empty() {
        println!("limits met (sampled, peaks refined, crossings bisected); peak use of each bound:");
        for u in usage {
            println!("  {}", usage_text(u));
        }
    }
    if let Some(j) = &resolved.joints {
        serial_joints(resolved, j);
    }
    println!(
        "CSV: {} rows of {} columns, about {:.1} MB (a run refuses more than {:.0} GB unless --max-csv-gb raises it; sim.csv_every thins it)",
        crate::app::run::csv_rows(resolved),
        crate::app::run::csv_header_for(resolved.n(), resolved.scenario.base.m()).split(',').count(),
        crate::app::run::projected_csv_bytes(resolved) / 1e6,
        crate::app::run::CSV_LIMIT_BYTES / 1e9
    );
    println!("  {}", crate::app::run::rows_text(resolved));
    println!(
        "plan feasible over {} s ({} samples, zero crossings bracketed and refined):",
        resolved.duration(),
        feas.samples
    );
    for (i, (v, t)) in feas.min_lrap.iter().enumerate() {
        println!("  min |zeta_{}^(0)| = {v:.6} at t = {t:.4} s", i + 1);
    }
    for (i, (v, t)) in feas.min_cos.iter().enumerate() {
        println!("  min |cos(theta{} - theta{})| = {v:.6} at t = {t:.4} s", i + 1, i + 2);
    }
}

/// `[plan.path]`: the path's degree, the timing law's, and what each end asked of them.
fn path_line(p: &crate::plan::PathPlan) {
    let shape = if p.path_degree() == 1 {
        "a line".to_string()
    } else {
        format!("a Bezier curve of degree {} in s", p.path_degree())
    };
    let end = |o: Option<usize>| match o {
        None => "at rest to every order".to_string(),
        Some(r) => format!("first moves CP_n in its derivative of order {r}"),
    };
    println!(
        "  along plan.path: {shape}, timing law s(t/T) of degree {} (ds/dt >= 0 checked); start {}, goal {}",
        p.timing_degree(),
        end(p.first_order[0]),
        end(p.first_order[1])
    );
}

/// The optimisation: the time-optimal search, the costs and their ratio, the solve's effort and
/// status (a warning when it stopped short of its tolerance), the limits it ended against.
fn optimization(o: &Optimization, minimal_shortest: Option<f64>, along_path: bool) {
    let st = &o.stats;
    if let (Some(s), None) = (&o.shortest, minimal_shortest) {
        println!(
            "shortest duration of the optimised plans T* = {:.6} s (no minimal plan up to plan.max_duration meets every limit, so the search started there; {} durations optimised in {:.2} s; T = {:.6} s fails: {})",
            s.duration,
            s.tried,
            s.time.as_secs_f64(),
            s.infeasible_below,
            s.reason_below
        );
    }
    if let (Some(s), Some(t_min)) = (&o.shortest, minimal_shortest) {
        println!(
            "shortest duration of the optimised plans T* = {:.6} s beside the {}'s {t_min:.6} s ({:.4} of it; {} durations optimised in {:.2} s; T = {:.6} s fails: {})",
            s.duration,
            if along_path { "lowest-degree timing law" } else { "minimal plan" },
            s.duration / t_min,
            s.tried,
            s.time.as_secs_f64(),
            s.infeasible_below,
            s.reason_below
        );
    }
    // along a path the free coefficients are the timing law's, and the minimal plan is the
    // path plan of the lowest-degree law
    let (per, minimal) = if along_path {
        ("of the timing law along plan.path", "lowest-degree timing law")
    } else {
        ("per axis", "minimal plan")
    };
    println!(
        "plan optimised (plan.optimize: cost = {}, extra = {} free coefficients {per}, over {} s):",
        o.spec.cost.describe(),
        o.spec.extra,
        o.minimal.duration()
    );
    println!(
        "  cost: {minimal} {:.6e}, optimised {:.6e}, ratio {:.4} ({} Gauss-Legendre nodes, estimated relative error {:.1e})",
        st.minimal_cost, st.cost, st.ratio, st.quadrature_points, st.quadrature_error
    );
    let tail = if o.shortest.is_some() { " (at T*)" } else { "" };
    // the time-optimal program's solves minimise T: their tolerance is on T, not on the cost
    let program = o.shortest.as_ref().is_some_and(|s| s.program);
    let (objective, tolerance) = if program {
        ("objective T", "the time-optimal program: relative tolerance on T")
    } else {
        ("cost", "relative cost tolerance")
    };
    println!(
        "  solve{tail}: {} evaluations ({objective} and exact gradient) in {} round(s), {:.3} s; SLSQP {} ({tolerance} {:e}, at most {} evaluations over all rounds); {} constraint points",
        st.evaluations,
        st.rounds,
        st.time.as_secs_f64(),
        st.status,
        o.spec.ftol,
        o.spec.max_evals,
        st.constraint_points
    );
    if let Some(g) = &st.joint_grid {
        println!("  {}", joint_grid_text(g));
    }
    let capped = quadrature_capped(o);
    match (&st.warning, &capped) {
        (Some(w), _) => println!("  warning: not converged: {w}"),
        (None, None) if program => {
            println!("  converged: the relative tolerance on T was met (the cost at T* is reported, not minimised)")
        }
        (None, None) => println!("  converged: the relative cost tolerance was met"),
        (None, Some(_)) => println!(
            "  converged: SLSQP met the relative cost tolerance on the capped rule's cost (not the integral's, see below)"
        ),
    }
    if let Some(c) = capped {
        println!("  warning: {c}");
    }
    if st.usage.is_empty() {
        println!(
            "  active limits: none ([plan.limits] bounds nothing; at its constraint points the optimiser kept every |zeta_i^(0)| above {DEFAULT_ZETA_FRACTION} of the minimal plan's smallest, and the feasibility check below gives the minimum along the whole plan)"
        );
    } else if st.active.is_empty() {
        println!("  active limits: none (no bound is used to 99.9 % along the optimised plan)");
    } else {
        println!("  active limits (used to 99.9 % or more, by the continuous check):");
        for u in &st.active {
            println!("    {}", usage_text(u));
        }
    }
}

/// How a serial base's joints were integrated to the constraint points, and how the step was
/// chosen.
fn joint_grid_text(g: &crate::plan::JointGrid) -> String {
    use crate::plan::JOINT_TOL;
    let how = if g.error <= JOINT_TOL {
        format!("doubled until the minimal plan's joints at every constraint point move by at most {JOINT_TOL:e} (rad or m) when every step is halved again: {:.1e}", g.error)
    } else {
        format!("stopped at its cap before the minimal plan's joints at the constraint points agreed with the halved steps to {JOINT_TOL:e}: they move by {:.1e}, so the joint constraints are good to about that", g.error)
    };
    format!(
        "joints at the constraint points: the redundancy rule integrated by RK4 in dual numbers (exact gradients of the discretised joints), {} steps of at most {:.4e} s landing on every constraint time (each gap between them in steps of at most T/16, each of those split in {}, {how})",
        g.steps, g.step, g.split
    )
}

/// When the cost quadrature stopped at its cap before its tolerance: what it reached, what that
/// means for the figures above and how to avoid it. Shared by `xynr run`'s line.
pub(crate) fn quadrature_capped(o: &Optimization) -> Option<String> {
    use crate::plan::optimize::QUAD_TOL;
    use crate::plan::quadrature::{MAX_SUBINTERVALS, POINTS};
    let e = o.stats.quadrature_error;
    (e > QUAD_TOL).then(|| {
        format!(
            "the cost quadrature stopped at its cap of {} nodes ({MAX_SUBINTERVALS} subintervals of {POINTS} Gauss-Legendre points) with an estimated relative error of {e:.1e}, above the {QUAD_TOL:e} it doubles for, so the costs and their ratio are good to about {e:.0e}; the integrand peaks sharply (a short plan, or |zeta_i^(0)| dipping low): a longer plan.duration or a larger plan.limits.zeta_margin avoids it",
            MAX_SUBINTERVALS * POINTS
        )
    })
}

/// One limit's peak use: the limit, the quantity and its value against the bound, where.
fn usage_text(u: &Usage) -> String {
    if let Some([lo, hi]) = u.channel.range {
        return format!(
            "{:<20} {:<18} = {:>11.6} (in [{lo}, {hi}]): {:>5.1} % of the half-range used, at t = {:.4} s",
            u.channel.field(),
            u.channel.quantity,
            u.value,
            100.0 * u.usage,
            u.time
        );
    }
    let rel = if u.channel.lower() { "min" } else { "max" };
    let cmp = if u.channel.lower() { ">=" } else { "<=" };
    format!(
        "plan.limits.{:<11} {rel} {:<14} = {:>11.6} ({cmp} {}): {:>5.1} % of the bound used, at t = {:.4} s",
        u.channel.limit(),
        u.channel.quantity,
        u.value,
        u.channel.bound,
        100.0 * u.usage,
        u.time
    )
}
