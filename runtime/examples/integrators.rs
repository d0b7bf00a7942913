//! The project's DOP853 (`runtime::sim::dop853`) against the `ode_solvers` crate's Dop853 and
//! Dopri5 on the same problems, at matched tolerances (the measurements behind the choice between a crate
//! and the project's own integrator):
//! `cargo run --release -p runtime --example integrators`.
//!
//! Problems: (i) the closed-loop right-hand side (`ClosedLoopRhs`: tracking law, controller and
//! plant, no events) of the paper's no-gravity tracking scenario and of `scenarios/n3-low-zeta.toml`
//! over their 10 s, compared on a 10 ms grid (each solver's own dense output) with a reference
//! run of the project's DOP853 at rtol = 1e-13 (1e-12 on the n = 3 plan, as in `xynr bench`);
//! (ii) the Arenstorf orbit (Hairer, Nørsett & Wanner I, II.0), a smooth classic with a known
//! periodic solution, over one period, error = largest component of |y(T) − y(0)|; and
//! y' = (cos t, −sin t) over 10 s, smooth and time-dependent, error at the end against the exact
//! solution.
//! Printed per solver and tolerance: the error, the right-hand-side evaluations, the steps, and
//! the best wall time of 5 runs (of one, for runs over a second).
use nalgebra::DVector;
use ode_solvers::dop_shared::OutputType;
use ode_solvers::{Dop853 as OdeDop853, Dopri5 as OdeDopri5, System};
use runtime::app::Scenario;
use runtime::maps::Impl;
use runtime::sim::ClosedLoopRhs;
use runtime::sim::{Dop853, Dop853Options};
use std::cell::{Cell, RefCell};
use std::time::Instant;

/// A right-hand side as both solvers see it: ours takes a fallible `FnMut`, the crate an
/// infallible `&self` method (so the closed loop's buffers sit in a RefCell, and a failing
/// evaluation can only be reported to the crate as NaN).
trait Rhs {
    fn eval(&self, t: f64, y: &[f64], dy: &mut [f64]) -> runtime::Result<()>;
}

struct Loop<'a>(RefCell<ClosedLoopRhs<'a>>);
impl Rhs for Loop<'_> {
    fn eval(&self, t: f64, y: &[f64], dy: &mut [f64]) -> runtime::Result<()> {
        self.0.borrow_mut().eval(t, y, dy)
    }
}

/// The restricted three-body problem with the Arenstorf orbit's initial values.
struct Arenstorf;
const MU: f64 = 0.012_277_471;
// The published digits (Hairer, Nørsett & Wanner), kept as printed rather than rounded to f64.
#[allow(clippy::excessive_precision)]
const ARENSTORF_Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.001_585_106_379_082_522_405_378_622_24];
#[allow(clippy::excessive_precision)]
const ARENSTORF_T: f64 = 17.065_216_560_157_962_558_891_720_624_9;
impl Rhs for Arenstorf {
    fn eval(&self, _t: f64, y: &[f64], dy: &mut [f64]) -> runtime::Result<()> {
        let mu2 = 1.0 - MU;
        let d1 = ((y[0] + MU).powi(2) + y[1].powi(2)).powf(1.5);
        let d2 = ((y[0] - mu2).powi(2) + y[1].powi(2)).powf(1.5);
        dy[0] = y[2];
        dy[1] = y[3];
        dy[2] = y[0] + 2.0 * y[3] - mu2 * (y[0] + MU) / d1 - MU * (y[0] - mu2) / d2;
        dy[3] = y[1] - 2.0 * y[2] - mu2 * y[1] / d1 - MU * y[1] / d2;
        Ok(())
    }
}

/// y' = (cos t, −sin t), y(0) = (0, 1): smooth like the orbit but time-dependent like the
/// closed loop (whose right-hand side follows the plan in time); exact y = (sin t, cos t).
struct Forced;
impl Rhs for Forced {
    fn eval(&self, t: f64, _y: &[f64], dy: &mut [f64]) -> runtime::Result<()> {
        dy[0] = t.cos();
        dy[1] = -t.sin();
        Ok(())
    }
}

/// The crate's view of a right-hand side, counting evaluations.
struct Counted<'r, R: Rhs> {
    rhs: &'r R,
    calls: Cell<usize>,
    failed: Cell<bool>,
}
impl<R: Rhs> System<f64, DVector<f64>> for Counted<'_, R> {
    fn system(&self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        self.calls.set(self.calls.get() + 1);
        if self.rhs.eval(t, y.as_slice(), dy.as_mut_slice()).is_err() {
            self.failed.set(true);
            dy.fill(f64::NAN);
        }
    }
}

/// One run's outcome: the solution on the grid (None when the solver failed), evaluations, steps.
struct Run {
    grid: Option<Vec<Vec<f64>>>,
    evals: usize,
    steps: usize,
    why: String,
}

fn ours<R: Rhs>(rhs: &R, y0: &[f64], t_end: f64, dx: f64, rtol: f64, atol: f64) -> Run {
    let calls = Cell::new(0usize);
    let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
        calls.set(calls.get() + 1);
        rhs.eval(t, y, dy)
    };
    let mut dp = Dop853::new(
        y0.len(),
        Dop853Options {
            rtol,
            atol,
            min_step: 1e-12 * t_end,
            max_step: f64::INFINITY,
        },
    )
    .unwrap();
    let rows = (t_end / dx).round() as usize;
    let mut grid = vec![y0.to_vec()];
    let mut out = vec![0.0; y0.len()];
    let mut next = 1;
    let mut run = || -> runtime::Result<()> {
        dp.start(&mut f, 0.0, y0, t_end)?;
        while next <= rows {
            dp.step(&mut f, t_end)?;
            while next <= rows && (next as f64 * dx).min(t_end) <= dp.t() {
                dp.dense(&mut f, (next as f64 * dx).min(t_end), &mut out)?;
                grid.push(out.clone());
                next += 1;
            }
        }
        Ok(())
    };
    let r = run();
    let steps = dp.stats().accepted + dp.stats().rejected;
    Run {
        grid: r.is_ok().then_some(grid),
        evals: calls.get(),
        steps,
        why: r.err().map(|e| e.to_string()).unwrap_or_default(),
    }
}

/// The crate's Dop853 (`dopri5 = false`) or Dopri5 with its documented default controller
/// settings, two changes: no cap on the number of steps, and its stiffness test off (with it on,
/// Dop853 aborts "the problem seems to become stiff" on both closed-loop problems at every rtol
/// here, printed by `stiff_check`). `dense`: output every dx from its dense output, else the
/// step ends only (`OutputType::Sparse`), whose last point is y(t_end) itself.
#[allow(clippy::too_many_arguments)] // one argument per column of the comparison table
fn crate_run<R: Rhs>(rhs: &R, y0: &[f64], t_end: f64, dx: f64, rtol: f64, atol: f64, dopri5: bool, dense: bool) -> Run {
    let sys = Counted {
        rhs,
        calls: Cell::new(0),
        failed: Cell::new(false),
    };
    let y = DVector::from_column_slice(y0);
    let out = if dense { OutputType::Dense } else { OutputType::Sparse };
    let (res, ys) = if dopri5 {
        let mut s = OdeDopri5::from_param(
            sys,
            0.0,
            t_end,
            dx,
            y,
            rtol,
            atol,
            0.9,
            0.04,
            0.2,
            10.0,
            t_end,
            0.0,
            u32::MAX,
            u32::MAX,
            out,
        );
        let r = s.integrate();
        (r, s.y_out().clone())
    } else {
        let mut s = OdeDop853::from_param(
            sys,
            0.0,
            t_end,
            dx,
            y,
            rtol,
            atol,
            0.9,
            0.0,
            0.333,
            6.0,
            t_end,
            0.0,
            u32::MAX,
            u32::MAX,
            out,
        );
        let r = s.integrate();
        (r, s.y_out().clone())
    };
    match res {
        Ok(st) => Run {
            grid: Some(ys.iter().map(|v| v.as_slice().to_vec()).collect()),
            evals: st.num_eval as usize,
            steps: (st.accepted_steps + st.rejected_steps) as usize,
            why: String::new(),
        },
        Err(e) => Run {
            grid: None,
            evals: 0,
            steps: 0,
            why: e.to_string(),
        },
    }
}

/// What the crate's Dop853 does with its defaults (`Dop853::new`) on a problem.
fn stiff_check<R: Rhs>(name: &str, rhs: &R, y0: &[f64], t_end: f64, rtol: f64) -> String {
    let sys = Counted {
        rhs,
        calls: Cell::new(0),
        failed: Cell::new(false),
    };
    let mut s = OdeDop853::new(sys, 0.0, t_end, 0.01, DVector::from_column_slice(y0), rtol, 1e-2 * rtol);
    match s.integrate() {
        Ok(st) => format!(
            "{name}: ode_solvers Dop853 with its defaults, rtol {rtol:.0e}: completes ({} evaluations)",
            st.num_eval
        ),
        Err(e) => format!("{name}: ode_solvers Dop853 with its defaults, rtol {rtol:.0e}: {e}"),
    }
}

/// Largest component difference over the grid (infinite when the grids differ in length).
fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

type Solver<'s, R> = (&'s str, fn(&R, &[f64], f64, f64, f64, f64, bool) -> Run);

/// One row per solver and rtol; `dense`: compare on the dx grid, else at t_end only.
#[allow(clippy::too_many_arguments)]
fn table<R: Rhs>(
    name: &str,
    rhs: &R,
    y0: &[f64],
    t_end: f64,
    dx: f64,
    rtols: &[f64],
    atol_ratio: f64,
    dense: bool,
    error: &dyn Fn(&[Vec<f64>]) -> f64,
) {
    let solvers: [Solver<R>; 3] = [
        ("runtime DOP853", |r, y, t, dx, rt, at, _| ours(r, y, t, dx, rt, at)),
        ("ode_solvers Dop853", |r, y, t, dx, rt, at, d| {
            crate_run(r, y, t, dx, rt, at, false, d)
        }),
        ("ode_solvers Dopri5", |r, y, t, dx, rt, at, d| {
            crate_run(r, y, t, dx, rt, at, true, d)
        }),
    ];
    for &rtol in rtols {
        for (label, solve) in &solvers {
            let mut best = f64::INFINITY;
            let mut run = None;
            // best of 5, or of fewer when one run takes over a second (the crate's Dop853 at
            // tight tolerances on the closed loop: the table says why)
            for _ in 0..5 {
                let t0 = Instant::now();
                let r = solve(
                    rhs,
                    y0,
                    t_end,
                    if dense { dx } else { t_end },
                    rtol,
                    rtol * atol_ratio,
                    dense,
                );
                best = best.min(t0.elapsed().as_secs_f64() * 1e3);
                run = Some(r);
                if best > 1e3 {
                    break;
                }
            }
            let r = run.unwrap();
            let err = r
                .grid
                .as_deref()
                .map(error)
                .map(|e| format!("{e:.2e}"))
                .unwrap_or_else(|| format!("failed: {}", r.why));
            println!(
                "| {name} | {label} | {rtol:.0e} | {err} | {} | {} | {best:.2} |",
                r.evals, r.steps
            );
        }
    }
}

fn main() -> runtime::Result<()> {
    println!("| problem | solver | rtol | max error | f evaluations | steps | best wall ms |");
    println!("|---|---|---|---|---|---|---|");
    let y0 = ARENSTORF_Y0.to_vec();
    let end_error = |g: &[Vec<f64>]| {
        g.last()
            .unwrap()
            .iter()
            .zip(&ARENSTORF_Y0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    table(
        "Arenstorf orbit",
        &Arenstorf,
        &y0,
        ARENSTORF_T,
        ARENSTORF_T,
        &[1e-6, 1e-8, 1e-10, 1e-12],
        1.0,
        false,
        &end_error,
    );
    let forced_error = |g: &[Vec<f64>]| {
        (g.last().unwrap()[0] - 10f64.sin())
            .abs()
            .max((g.last().unwrap()[1] - 10f64.cos()).abs())
    };
    table(
        "y' = (cos t, -sin t)",
        &Forced,
        &[0.0, 1.0],
        10.0,
        10.0,
        &[1e-6, 1e-10],
        1.0,
        false,
        &forced_error,
    );
    let paper = runtime::app::paper::SCENARIOS[1];
    let mut notes = Vec::new();
    for ((file, text), ref_rtol) in [(paper, 1e-13), (runtime::app::bench::N3_LOW_ZETA, 1e-12)] {
        let resolved = runtime::app::resolve(&Scenario::parse(file, text)?)?;
        let (sc, plan, duration) = (&resolved.scenario, &resolved.plan, resolved.duration());
        let rhs = Loop(RefCell::new(ClosedLoopRhs::new(
            &sc.robot,
            plan,
            &resolved.tracking.poles,
            Impl::Auto,
        )?));
        let reference = ours(&rhs, &sc.track_start, duration, 0.01, ref_rtol, 1e-2 * ref_rtol)
            .grid
            .expect("the reference run completes");
        // the plant states (m, rad, m/s, rad/s), as in `xynr bench`'s work–precision lines, on
        // the 10 ms grid before t = T (the crate's dense output misplaces its point at t_end
        // when the last step is clipped: below)
        let np = 2 * sc.n() + 4;
        let plant = |g: &[Vec<f64>]| -> Vec<Vec<f64>> {
            g[..g.len().saturating_sub(1)]
                .iter()
                .map(|v| v[..np].to_vec())
                .collect()
        };
        let reference = plant(&reference);
        let error = |g: &[Vec<f64>]| max_diff(&plant(g), &reference);
        table(
            &sc.name,
            &rhs,
            &sc.track_start,
            duration,
            0.01,
            &[1e-6, 1e-8, 1e-10],
            1e-2,
            true,
            &error,
        );
        for rtol in [1e-6, 1e-10] {
            notes.push(stiff_check(&sc.name, &rhs, &sc.track_start, duration, rtol));
        }
    }
    println!();
    notes.iter().for_each(|n| println!("{n}"));
    // the crate's dense output at t_end on the Arenstorf orbit (last step clipped to t_end)
    for dopri5 in [false, true] {
        let r = crate_run(
            &Arenstorf,
            &y0,
            ARENSTORF_T,
            ARENSTORF_T / 1000.0,
            1e-10,
            1e-10,
            dopri5,
            true,
        );
        let s = crate_run(&Arenstorf, &y0, ARENSTORF_T, ARENSTORF_T, 1e-10, 1e-10, dopri5, false);
        println!(
            "Arenstorf orbit, ode_solvers {}, rtol 1e-10: error at T from the dense output (every T/1000) {:.2e}, from the last step {:.2e}",
            if dopri5 { "Dopri5" } else { "Dop853" },
            end_error(&r.grid.unwrap()),
            end_error(&s.grid.unwrap())
        );
    }
    Ok(())
}
