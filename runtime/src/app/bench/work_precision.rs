//! The integrators' work–precision: the plant state's error against a tight reference run,
//! against wall time, for RK4 at several dt and the adaptive method at several rtol (the figure
//! is drawn by `crate::app::report::work_precision`).

use std::time::Instant;

use crate::app::paper::SCENARIOS;
use crate::app::resolve::{resolve, Resolved};
use crate::app::scenario::Scenario;
use crate::error::{InputError, Result};
use crate::sim::simulate::{track, Method, TrackConfig};

/// The near-singular n = 3 scenario of the integrator tests (`scenarios/n3-low-zeta.toml`).
pub const N3_LOW_ZETA: (&str, &str) = (
    "n3-low-zeta.toml",
    include_str!("../../../../scenarios/n3-low-zeta.toml"),
);

/// One work–precision point.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegrateResult {
    pub scenario: String,
    /// "rk4" or "adaptive".
    pub method: &'static str,
    /// dt for rk4, rtol for adaptive (atol = rtol / 100, the defaults' ratio).
    pub tol: f64,
    /// Max over a 10 ms grid of the plant state's largest component error against the
    /// reference (m, rad, m/s, rad/s); infinite when the run stopped.
    pub max_error: f64,
    /// Best wall time of the run (ms).
    pub wall_ms: f64,
}

impl IntegrateResult {
    /// `bench integrate scenario=NAME method=M tol=X max_error=E wall_ms=W`
    pub fn line(&self) -> String {
        format!(
            "bench integrate scenario={} method={} tol={:e} max_error={:.3e} wall_ms={:.2}",
            self.scenario, self.method, self.tol, self.max_error, self.wall_ms
        )
    }
}

/// Plant states on the 10 ms comparison grid (time index → state), and the wall time.
fn states_on_grid(r: &Resolved, dt: f64, method: Method) -> Result<(Vec<Vec<f64>>, bool, f64)> {
    let sc = &r.scenario;
    let cfg = TrackConfig {
        method,
        limits: sc.limits,
        zeta_reset: sc.zeta_reset,
        ..TrackConfig::new(dt, r.tracking.poles.clone())
    };
    let every = (0.01 / dt).round().max(1.0) as usize;
    let mut out = Vec::new();
    let mut i = 0usize;
    let t = Instant::now();
    let run = track(&sc.robot, &r.plan, &sc.track_start, &cfg, |s| {
        if i % every == 0 {
            out.push(s.plant.clone());
        }
        i += 1;
        Ok(())
    });
    let wall = t.elapsed().as_secs_f64() * 1e3;
    Ok((out, run.is_ok(), wall))
}

/// Work–precision of RK4 at several dt and of the adaptive method at several rtol on the paper's
/// no-gravity tracking scenario and the near-singular n = 3 scenario, each against a reference
/// run at rtol = 1e-13 (1e-12 for the n = 3 plan), atol = rtol / 100. Wall time is the best of
/// `reps` runs.
pub fn integrate(quick: bool, mut report: impl FnMut(&IntegrateResult)) -> Result<Vec<IntegrateResult>> {
    let reps = if quick { 1 } else { 3 };
    let mut results = Vec::new();
    // the reference's rtol: 1e-13 where it is reachable; on the near-singular n = 3 plan the
    // right-hand side's rounding noise makes 1e-13 cost over 100 steps per millisecond
    for ((file, text), ref_rtol) in [(SCENARIOS[1], 1e-13), (N3_LOW_ZETA, 1e-12)] {
        let resolved = resolve(&Scenario::parse(file, text)?)?;
        let (reference, ok, _) = states_on_grid(
            &resolved,
            1e-3,
            Method::Adaptive {
                rtol: ref_rtol,
                atol: 1e-2 * ref_rtol,
                cp_tol: 0.0,
            },
        )?;
        if !ok {
            return Err(InputError::InvalidParameter {
                field: "bench integrate".into(),
                message: format!("the reference run of {file} stopped"),
            }
            .into());
        }
        let dts: &[f64] = if quick {
            &[2e-3, 1e-3, 2.5e-4]
        } else {
            &[2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4]
        };
        let mut cases: Vec<(Method, f64, f64)> = dts.iter().map(|&dt| (Method::Rk4, dt, dt)).collect();
        let rtols: &[f64] = if quick {
            &[1e-6, 1e-10]
        } else {
            &[1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11]
        };
        cases.extend(rtols.iter().map(|&r| {
            (
                Method::Adaptive {
                    rtol: r,
                    atol: 1e-2 * r,
                    cp_tol: 0.0,
                },
                1e-3,
                r,
            )
        }));
        for (method, dt, tol) in cases {
            let mut best = f64::INFINITY;
            let mut err = f64::INFINITY;
            for _ in 0..reps {
                let (states, ok, wall) = states_on_grid(&resolved, dt, method)?;
                best = best.min(wall);
                err = if ok && states.len() == reference.len() {
                    states
                        .iter()
                        .zip(&reference)
                        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
                        .fold(0.0, f64::max)
                } else {
                    f64::INFINITY
                };
            }
            let r = IntegrateResult {
                scenario: resolved.scenario.name.clone(),
                method: method.name(),
                tol,
                max_error: err,
                wall_ms: best,
            };
            report(&r);
            results.push(r);
        }
    }
    Ok(results)
}
