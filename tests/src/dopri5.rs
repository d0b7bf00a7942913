//! Adaptive Dormand–Prince 5(4), the plant tests' integrator: an independent method (neither
//! the closed loop's DOP853 nor its RK4) for the energy and period checks of the plant. It shares
//! the error weights, the counters and the starting step with DOP853 (`runtime::sim::dop_shared`).
//!
//! It works on a right-hand side `f(t, y, dy) -> Result<()>` that writes dy/dt into `dy`; stage
//! buffers are allocated in the constructor. On any error `y` holds the last accepted value.

use runtime::sim::dop_shared::{check_finite, check_len};
use runtime::sim::dop_shared::{initial_step, ErrorScale, Start, Stats};
use runtime::{InputError, MapError, Result, SimError};

/// Tolerances and limits of [`Dopri5`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance per component.
    pub atol: f64,
    /// Smallest step allowed before giving up (absolute; a floor of 16 ulp of |t| also applies).
    pub min_step: f64,
    /// Largest step allowed (use it to make sure short input features are not stepped over).
    pub max_step: f64,
    /// First step size; `None` picks one from the equation (Hairer's starting-step heuristic).
    pub initial_step: Option<f64>,
    /// Budget of attempted steps per `integrate` call.
    pub max_steps: usize,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Dopri5Options {
            rtol: 1e-9,
            atol: 1e-12,
            min_step: 1e-12,
            max_step: f64::INFINITY,
            initial_step: None,
            max_steps: 1_000_000,
        }
    }
}

/// Adaptive Dormand–Prince 5(4) integrator (5th-order solution, embedded 4th-order error
/// estimate, first-same-as-last), as in Hairer, Nørsett & Wanner, "Solving ODEs I", II.5.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    dim: usize,
    opts: Dopri5Options,
    k: [Vec<f64>; 7],
    y_new: Vec<f64>,
    y_stage: Vec<f64>,
    /// Step size suggested by the last call, reused by the next one so a simulation that calls
    /// `integrate` once per control sample does not restart the step-size search each time.
    h_hint: Option<f64>,
}

// Dormand–Prince tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// 5th-order weights (also row 7 of A, which makes the method FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Differences b - b* between the 5th- and the embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;

fn check_options(o: &Dopri5Options) -> Result<()> {
    let bad = |field: &str, message: String| {
        Err(InputError::InvalidParameter {
            field: format!("dopri5.{field}"),
            message,
        }
        .into())
    };
    if !(o.rtol.is_finite() && o.rtol >= 0.0 && o.atol.is_finite() && o.atol >= 0.0) || o.rtol + o.atol <= 0.0 {
        return bad(
            "rtol/atol",
            format!(
                "need finite rtol, atol >= 0 with rtol + atol > 0, got {} and {}",
                o.rtol, o.atol
            ),
        );
    }
    if !(o.min_step.is_finite() && o.min_step >= 0.0) {
        return bad("min_step", format!("must be finite and >= 0, got {}", o.min_step));
    }
    if !(o.max_step > 0.0) || o.max_step < o.min_step {
        return bad(
            "max_step",
            format!("must be positive and >= min_step, got {}", o.max_step),
        );
    }
    if let Some(h) = o.initial_step {
        if !(h.is_finite() && h > 0.0) {
            return bad("initial_step", format!("must be positive and finite, got {h}"));
        }
    }
    if o.max_steps == 0 {
        return bad("max_steps", "must be at least 1".into());
    }
    Ok(())
}

impl Dopri5 {
    /// A DP5(4) integrator for states of length `dim`.
    pub fn new(dim: usize, opts: Dopri5Options) -> Result<Self> {
        check_options(&opts)?;
        Ok(Dopri5 {
            dim,
            opts,
            k: std::array::from_fn(|_| vec![0.0; dim]),
            y_new: vec![0.0; dim],
            y_stage: vec![0.0; dim],
            h_hint: None,
        })
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Current options.
    pub fn options(&self) -> &Dopri5Options {
        &self.opts
    }
    /// Replaces the options (validated).
    pub fn set_options(&mut self, opts: Dopri5Options) -> Result<()> {
        check_options(&opts)?;
        self.opts = opts;
        Ok(())
    }
    /// Forgets the step size carried over from the previous call (use after a jump in the state or input).
    pub fn reset(&mut self) {
        self.h_hint = None;
    }

    /// The weights of the error norm (no floor: the plant tests need none).
    fn scale(&self) -> ErrorScale<'static> {
        ErrorScale {
            rtol: self.opts.rtol,
            atol: self.opts.atol,
            floor: None,
        }
    }

    /// Weighted RMS norm used for error control: each component is scaled by atol + rtol·|y|.
    fn wrms(&self, v: &[f64], y: &[f64], y2: &[f64]) -> f64 {
        let scale = self.scale();
        let n = self.dim.max(1) as f64;
        let s: f64 = (0..self.dim).map(|i| (v[i] / scale.at(i, y[i], y2[i])).powi(2)).sum();
        (s / n).sqrt()
    }

    /// Computes stages 2..7 from k[0] = f(t, y) and writes the 5th-order solution into y_new.
    /// Returns the weighted error norm (infinite if any stage is non-finite).
    fn attempt<F>(&mut self, f: &mut F, t: f64, y: &[f64], h: f64) -> Result<f64>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        let n = self.dim;
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let ys = &mut self.y_stage;
        for i in 0..n {
            ys[i] = y[i] + h * A21 * k1[i];
        }
        f(t + C2 * h, ys, k2)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        f(t + C3 * h, ys, k3)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        f(t + C4 * h, ys, k4)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        f(t + C5 * h, ys, k5)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        f(t + h, ys, k6)?;
        let yn = &mut self.y_new;
        for i in 0..n {
            yn[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
        }
        f(t + h, yn, k7)?;
        // Error estimate into y_stage (free now).
        for i in 0..n {
            ys[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        }
        let finite = self
            .y_new
            .iter()
            .chain(self.y_stage.iter())
            .chain(self.k[6].iter())
            .all(|v| v.is_finite());
        if !finite {
            return Ok(f64::INFINITY);
        }
        Ok(self.wrms(&self.y_stage, y, &self.y_new))
    }

    /// One uncontrolled DP5 step of size `h` (for order tests and fixed-step use): advances `y`
    /// to t + h and returns the weighted norm of the embedded error estimate.
    pub fn step<F>(&mut self, mut f: F, t: f64, y: &mut [f64], h: f64) -> Result<f64>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        check_len("DP5 state", self.dim, y.len())?;
        check_finite("DP5 time", &[t])?;
        check_finite("DP5 step size", &[h])?;
        check_finite("DP5 state", y)?;
        let mut k1 = std::mem::take(&mut self.k[0]);
        let r = f(t, y, &mut k1);
        self.k[0] = k1;
        r?;
        check_finite("DP5 derivative", &self.k[0])?;
        let err = self.attempt(&mut f, t, y, h)?;
        if !err.is_finite() {
            return Err(MapError::Overflow { what: "DP5 step" }.into());
        }
        y.copy_from_slice(&self.y_new);
        Ok(err)
    }

    /// Integrates from (t0, y) to t1 with error control; on success `y` holds the state at
    /// exactly t1 (the last step is shortened to land on it). t1 < t0 integrates backwards.
    pub fn integrate<F>(&mut self, mut f: F, t0: f64, y: &mut [f64], t1: f64) -> Result<Stats>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        check_len("DP5 state", self.dim, y.len())?;
        check_finite("DP5 start time", &[t0])?;
        check_finite("DP5 end time", &[t1])?;
        check_finite("DP5 initial state", y)?;
        let mut stats = Stats::default();
        if t1 == t0 {
            return Ok(stats);
        }
        let dir = if t1 > t0 { 1.0 } else { -1.0 };
        let n = self.dim;

        // k1 = f(t0, y0); afterwards FSAL keeps k1 = f at the current accepted point.
        let mut k1 = std::mem::take(&mut self.k[0]);
        let r = f(t0, y, &mut k1);
        self.k[0] = k1;
        r?;
        stats.evaluations += 1;
        check_finite("DP5 derivative at the start", &self.k[0])?;

        let mut h = match (self.h_hint, self.opts.initial_step) {
            (Some(h), _) => h,
            (None, Some(h)) => h,
            (None, None) => {
                let scale = self.scale();
                let [k1, k2, ..] = &mut self.k;
                let at = Start {
                    t0,
                    y0: y,
                    f0: k1,
                    span: t1 - t0,
                };
                let steps = (self.opts.min_step, self.opts.max_step);
                let scratch = (&mut self.y_stage[..], &mut k2[..]);
                initial_step(&mut f, at, &scale, 5, steps, scratch, &mut stats)
            }
        };
        h = h.min(self.opts.max_step);
        let mut t = t0;
        let mut last_rejected = false;
        loop {
            if stats.accepted + stats.rejected >= self.opts.max_steps {
                return Err(SimError::TooManySteps {
                    t,
                    t1,
                    steps: stats.accepted + stats.rejected,
                }
                .into());
            }
            let remaining = (t1 - t).abs();
            // Land exactly on t1: take the remainder if it is within this step (or barely past
            // it, so we never leave a sliver step of a few ulps).
            let (h_try, last) = if h >= remaining * (1.0 - 1e-12) {
                (remaining, true)
            } else {
                (h, false)
            };
            let h_floor = self.opts.min_step.max(16.0 * f64::EPSILON * t.abs());
            if !last && h_try < h_floor {
                return Err(SimError::StepSizeUnderflow {
                    t,
                    h: h_try,
                    h_min: h_floor,
                    reason: if last_rejected {
                        "error estimate stays too large or non-finite".into()
                    } else {
                        "step size collapsed".into()
                    },
                }
                .into());
            }
            let err = self.attempt(&mut f, t, y, dir * h_try)?;
            stats.evaluations += 6;
            if err <= 1.0 {
                stats.accepted += 1;
                y.copy_from_slice(&self.y_new);
                // FSAL: the last stage is f at the new point.
                self.k.swap(0, 6);
                let fac = if err == 0.0 {
                    FAC_MAX
                } else {
                    (SAFETY * err.powf(-0.2)).clamp(FAC_MIN, FAC_MAX)
                };
                // No growth right after a rejection: avoids oscillating reject/accept cycles.
                let fac = if last_rejected { fac.min(1.0) } else { fac };
                let h_new = (h_try * fac).min(self.opts.max_step);
                last_rejected = false;
                if last {
                    // A shortened final step says little about the natural step size; keep the larger.
                    self.h_hint = Some(if h_try < h { h.max(h_new) } else { h_new });
                    break;
                }
                t += dir * h_try;
                h = h_new;
            } else {
                stats.rejected += 1;
                last_rejected = true;
                let fac = if err.is_finite() {
                    (SAFETY * err.powf(-0.2)).clamp(FAC_MIN, 1.0)
                } else {
                    0.25
                };
                h = h_try * fac;
            }
        }
        debug_assert_eq!(y.len(), n);
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use runtime::XynrError;

    fn exp_rhs(_t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        dy[0] = y[0];
        Ok(())
    }
    fn osc_rhs(_t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        dy[0] = y[1];
        dy[1] = -y[0];
        Ok(())
    }

    /// Global error of `steps` fixed steps of the given stepper on [0, 1].
    fn dp_fixed_error(rhs: fn(f64, &[f64], &mut [f64]) -> Result<()>, y0: &[f64], exact: &[f64], steps: usize) -> f64 {
        let mut dp = Dopri5::new(y0.len(), Dopri5Options::default()).unwrap();
        let mut y = y0.to_vec();
        let h = 1.0 / steps as f64;
        for s in 0..steps {
            dp.step(rhs, s as f64 * h, &mut y, h).unwrap();
        }
        y.iter().zip(exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    }
    fn observed_order(e_coarse: f64, e_fine: f64) -> f64 {
        (e_coarse / e_fine).log2()
    }

    #[test]
    fn dp5_has_order_five() {
        let e = std::f64::consts::E;
        let (c, s) = (1f64.cos(), 1f64.sin());
        type Case = (fn(f64, &[f64], &mut [f64]) -> Result<()>, Vec<f64>, Vec<f64>);
        let cases: [Case; 2] = [(exp_rhs, vec![1.0], vec![e]), (osc_rhs, vec![1.0, 0.0], vec![c, -s])];
        for (rhs, y0, exact) in cases.iter() {
            let e1 = dp_fixed_error(*rhs, y0, exact, 8);
            let e2 = dp_fixed_error(*rhs, y0, exact, 16);
            let e3 = dp_fixed_error(*rhs, y0, exact, 32);
            let (p1, p2) = (observed_order(e1, e2), observed_order(e2, e3));
            assert!(
                (4.6..5.6).contains(&p1) && (4.6..5.6).contains(&p2),
                "orders {p1} {p2} (errors {e1:e} {e2:e} {e3:e})"
            );
        }
    }

    /// The embedded estimate is a local error of the 4th-order solution: it shrinks like h^5.
    #[test]
    fn dp5_error_estimate_scales_like_h5() {
        let mut dp = Dopri5::new(
            2,
            Dopri5Options {
                rtol: 0.0,
                atol: 1.0,
                ..Default::default()
            },
        )
        .unwrap();
        let mut ests = vec![];
        for h in [0.2, 0.1, 0.05] {
            let mut y = [1.0, 0.0];
            ests.push(dp.step(osc_rhs, 0.0, &mut y, h).unwrap());
        }
        for w in ests.windows(2) {
            let p = observed_order(w[0], w[1]);
            assert!((4.6..5.4).contains(&p), "estimate order {p} ({ests:?})");
        }
    }

    #[test]
    fn adaptive_dp5_meets_tolerance_and_lands_on_t1() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let mut dp = Dopri5::new(
                2,
                Dopri5Options {
                    rtol: tol,
                    atol: tol,
                    ..Default::default()
                },
            )
            .unwrap();
            let mut y = [1.0, 0.0];
            let t1 = 10.0;
            let stats = dp.integrate(osc_rhs, 0.0, &mut y, t1).unwrap();
            let err = (y[0] - t1.cos()).abs().max((y[1] + t1.sin()).abs());
            // Global error grows with the number of steps; 100 x tol is a loose but honest bound.
            assert!(err < 100.0 * tol, "tol {tol:e}: error {err:e}, {stats:?}");
            assert!(stats.accepted > 0);
            let mut y = [1.0];
            let mut dp = Dopri5::new(
                1,
                Dopri5Options {
                    rtol: tol,
                    atol: tol,
                    ..Default::default()
                },
            )
            .unwrap();
            dp.integrate(exp_rhs, 0.0, &mut y, 1.0).unwrap();
            assert!((y[0] - std::f64::consts::E).abs() < 100.0 * tol * std::f64::consts::E);
        }
    }

    #[test]
    fn dp5_integrates_backwards_and_in_chunks() {
        let mut dp = Dopri5::new(
            1,
            Dopri5Options {
                rtol: 1e-11,
                atol: 1e-13,
                ..Default::default()
            },
        )
        .unwrap();
        let mut y = [std::f64::consts::E];
        dp.integrate(exp_rhs, 1.0, &mut y, 0.0).unwrap();
        assert!((y[0] - 1.0).abs() < 1e-9);
        // Many short calls (as a sampled closed loop does) give the same answer.
        let mut y = [1.0];
        let mut t = 0.0;
        for _ in 0..100 {
            dp.integrate(exp_rhs, t, &mut y, t + 0.01).unwrap();
            t += 0.01;
        }
        assert!((y[0] - t.exp()).abs() < 1e-9, "{} vs {}", y[0], t.exp());
    }

    #[test]
    fn dp5_reports_blow_up_and_nan_as_errors() {
        // y' = y^2, y(0) = 1 blows up at t = 1.
        let mut dp = Dopri5::new(1, Dopri5Options::default()).unwrap();
        let mut y = [1.0];
        let r = dp.integrate(
            |_t, y, dy| {
                dy[0] = y[0] * y[0];
                Ok(())
            },
            0.0,
            &mut y,
            2.0,
        );
        assert!(
            matches!(
                r,
                Err(XynrError::Sim(SimError::StepSizeUnderflow { .. }))
                    | Err(XynrError::Sim(SimError::TooManySteps { .. }))
            ),
            "{r:?}"
        );
        assert!(y[0].is_finite());
        // A right-hand side that turns NaN after t = 0.5.
        let mut y = [1.0];
        dp.reset();
        let r = dp.integrate(
            |t, y, dy| {
                dy[0] = if t > 0.5 { f64::NAN } else { y[0] };
                Ok(())
            },
            0.0,
            &mut y,
            1.0,
        );
        assert!(r.is_err(), "{r:?}");
        assert!(y[0].is_finite());
        // Errors from the right-hand side propagate unchanged.
        let mut y = [1.0];
        let r = dp.integrate(
            |_t, _y, _dy| Err(MapError::Overflow { what: "test" }.into()),
            0.0,
            &mut y,
            1.0,
        );
        assert_eq!(r, Err(MapError::Overflow { what: "test" }.into()));
        // Bad arguments.
        assert!(dp.integrate(exp_rhs, 0.0, &mut [1.0, 2.0], 1.0).is_err());
        assert!(dp.integrate(exp_rhs, 0.0, &mut [f64::NAN], 1.0).is_err());
        assert!(dp.integrate(exp_rhs, 0.0, &mut [1.0], f64::INFINITY).is_err());
        assert!(Dopri5::new(
            1,
            Dopri5Options {
                rtol: -1.0,
                ..Default::default()
            }
        )
        .is_err());
    }

    #[test]
    fn dp5_max_steps_is_enforced() {
        let mut dp = Dopri5::new(
            2,
            Dopri5Options {
                max_steps: 5,
                rtol: 1e-12,
                atol: 1e-12,
                ..Default::default()
            },
        )
        .unwrap();
        let mut y = [1.0, 0.0];
        let r = dp.integrate(osc_rhs, 0.0, &mut y, 100.0);
        assert!(matches!(r, Err(XynrError::Sim(SimError::TooManySteps { .. }))), "{r:?}");
    }
}
