//! The closed loop's rate: simulated seconds per wall-clock second of the paper's no-gravity
//! tracking scenario (controller and independent plant, no CSV written).

use std::hint::black_box;
use std::time::Instant;

use crate::app::paper::SCENARIOS;
use crate::app::resolve::resolve;
use crate::app::scenario::Scenario;
use crate::error::Result;
use crate::maps::Impl;
use crate::sim::simulate::{track, Method, TrackConfig};

/// Simulated seconds per wall-clock second of the paper's no-gravity tracking scenario
/// (controller + independent plant, default adaptive integration with its rows at every 1 ms
/// from the dense output, no CSV written).
pub fn tracking_rate(which: Impl) -> Result<f64> {
    tracking_rate_with(which, Method::default())
}

/// [`tracking_rate`] with a given integrator (`xynr bench` times RK4 at 1 ms next to the default).
pub fn tracking_rate_with(which: Impl, method: Method) -> Result<f64> {
    let (file, text) = SCENARIOS[1];
    let r = resolve(&Scenario::parse(file, text)?)?;
    let sc = &r.scenario;
    let cfg = TrackConfig {
        implementation: which,
        method,
        ..TrackConfig::new(sc.dt, r.tracking.poles.clone())
    };
    let t = Instant::now();
    let mut last = 0.0;
    track(&sc.robot, &r.plan, &sc.track_start, &cfg, |s| {
        last = black_box(s.t);
        Ok(())
    })?;
    Ok(last / t.elapsed().as_secs_f64())
}
