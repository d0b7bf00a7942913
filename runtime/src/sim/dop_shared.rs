//! What the Dormand–Prince integrators share: the error weights, the step counters and Hairer's
//! starting-step heuristic. DOP853 (the closed loop's integrator) uses them here; the 5(4) pair
//! that checks the plant in the test crate uses the same ones, so the two cannot drift apart.

use crate::error::Result;

/// A slice handed to an integrator has the length of its state (the library's check, for the
/// test crate's integrator).
pub fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    Ok(crate::validate::check_len(what, expected, got)?)
}

/// Every value handed to an integrator is finite (the library's check, for the test crate's
/// integrator).
pub fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    Ok(crate::validate::check_finite(what, values)?)
}

/// Counters of an integration since its start.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected trials (error too large, a non-finite stage or a failing right-hand side).
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
    /// Accepted steps whose error estimate was above the tolerance but at the noise floor (DOP853's
    /// step accepts them; the closed loop's error-dynamics residual still judges the result).
    /// Always 0 for an integrator without that test.
    pub noise_limited: usize,
}

/// The error weight of one component, atol + rtol·max(|a|, |b|) for its old and new value,
/// raised to a per-component floor where one is set.
#[derive(Debug, Clone, Copy)]
pub struct ErrorScale<'a> {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Per-component floor under the weight (DOP853's `set_floor`), if any.
    pub floor: Option<&'a [f64]>,
}

impl ErrorScale<'_> {
    /// The weight of component `i` whose values over the step are `a` and `b`.
    #[inline]
    pub fn at(&self, i: usize, a: f64, b: f64) -> f64 {
        let s = self.atol + self.rtol * a.abs().max(b.abs());
        match self.floor {
            Some(f) => s.max(f[i]),
            None => s,
        }
    }
}

/// Where an integration starts: the point, f there, and the signed length of the interval
/// (its sign is the direction).
#[derive(Debug, Clone, Copy)]
pub struct Start<'a> {
    /// Start time.
    pub t0: f64,
    /// State at `t0`.
    pub y0: &'a [f64],
    /// f(t0, y0).
    pub f0: &'a [f64],
    /// t_end − t0.
    pub span: f64,
}

/// Hairer's starting step ("Solving ODEs I", II.4) for a method of order `order`: an explicit
/// Euler probe of size h0 from the sizes of y0 and f0 gives a difference estimate of f', and the
/// step is where that term meets the tolerance, at most 100·h0 and within `steps` = (min, max).
/// `y_probe` and `f_probe` are the caller's scratch of the state's length; f is evaluated once
/// (counted in `stats`). A probe the right-hand side refuses only makes the step small: the
/// integrator's own step control meets the failure again and handles it.
pub fn initial_step<F>(
    f: &mut F,
    at: Start<'_>,
    scale: &ErrorScale<'_>,
    order: i32,
    steps: (f64, f64),
    (y_probe, f_probe): (&mut [f64], &mut [f64]),
    stats: &mut Stats,
) -> f64
where
    F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
{
    let Start { t0, y0, f0, span } = at;
    let (min_step, max_step) = steps;
    let dim = y0.len();
    let n = dim.max(1) as f64;
    let (mut d0, mut d1) = (0.0, 0.0);
    for i in 0..dim {
        let sc = scale.at(i, y0[i], y0[i]);
        d0 += (y0[i] / sc).powi(2);
        d1 += (f0[i] / sc).powi(2);
    }
    let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    h0 = h0.min(span.abs()).min(max_step).max(1e-14);
    let dir = if span < 0.0 { -1.0 } else { 1.0 };
    for i in 0..dim {
        y_probe[i] = y0[i] + dir * h0 * f0[i];
    }
    let r = f(t0 + dir * h0, y_probe, f_probe);
    stats.evaluations += 1;
    let mut d2 = 0.0;
    for i in 0..dim {
        let sc = scale.at(i, y0[i], y0[i]);
        d2 += ((f_probe[i] - f0[i]) / (sc * h0)).powi(2);
    }
    let d2 = if r.is_ok() { (d2 / n).sqrt() } else { f64::INFINITY };
    let dm = d1.max(d2);
    let h1 = if !dm.is_finite() {
        h0 * 1e-3
    } else if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(1.0 / order as f64)
    };
    (100.0 * h0).min(h1).min(span.abs()).min(max_step).max(min_step)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On y' = y from y0 = 1 with unit weights the probe sees d0 = d1 = d2 = 1: h0 = 0.01 and the
    /// step is (0.01)^(1/order), capped by 100·h0 = 1 and by the span.
    #[test]
    fn the_step_follows_the_order_and_the_caps() {
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[0];
            Ok(())
        };
        let scale = ErrorScale {
            rtol: 0.0,
            atol: 1.0,
            floor: None,
        };
        let (mut yp, mut fp) = ([0.0], [0.0]);
        let mut stats = Stats::default();
        let mut step = |order, span, steps| {
            let at = Start {
                t0: 0.0,
                y0: &[1.0],
                f0: &[1.0],
                span,
            };
            initial_step(&mut f, at, &scale, order, steps, (&mut yp, &mut fp), &mut stats)
        };
        let h8 = step(8, 10.0, (0.0, f64::INFINITY));
        approx::assert_relative_eq!(h8, 0.01f64.powf(1.0 / 8.0), max_relative = 1e-6);
        let h5 = step(5, -10.0, (0.0, f64::INFINITY));
        approx::assert_relative_eq!(h5, 0.01f64.powf(0.2), max_relative = 1e-6);
        assert_eq!(step(8, 0.1, (0.0, f64::INFINITY)), 0.1, "never past the span");
        assert_eq!(step(8, 10.0, (0.0, 0.05)), 0.05, "never above the largest step");
        assert_eq!(stats.evaluations, 4, "one probe each");
    }

    /// A right-hand side that refuses the probe gives a small step, not an error.
    #[test]
    fn a_refused_probe_gives_a_small_step() {
        let mut f = |t: f64, _y: &[f64], dy: &mut [f64]| {
            dy[0] = 1.0;
            if t > 0.0 {
                Err(crate::error::MapError::Overflow { what: "probe" }.into())
            } else {
                Ok(())
            }
        };
        let scale = ErrorScale {
            rtol: 1e-6,
            atol: 1e-6,
            floor: Some(&[1e-3]),
        };
        let at = Start {
            t0: 0.0,
            y0: &[1.0],
            f0: &[1.0],
            span: 1.0,
        };
        let (mut yp, mut fp) = ([0.0], [0.0]);
        let mut stats = Stats::default();
        let h = initial_step(&mut f, at, &scale, 8, (0.0, 1.0), (&mut yp, &mut fp), &mut stats);
        assert!(h > 0.0 && h <= 1e-3 * 0.01, "{h}");
    }
}
