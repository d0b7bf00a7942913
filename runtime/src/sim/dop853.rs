//! Adaptive Dormand–Prince 8(5,3) (DOP853) with its 7th-order dense output: the closed loop's
//! default integrator.
//!
//! Why this pair: the closed loop is smooth between events but needs tight tolerances (the
//! error-dynamics self-check compares the CP error with its model to 1e-6 of the initial error),
//! and at tight tolerances an 8th-order method takes far fewer steps than 5th-order Dormand–Prince
//! (BENCHMARKS.md, work–precision). The dense output lets the CSV keep one row per multiple of
//! `sim.dt` without clipping steps to the grid, and lets events (singularity watch, ζ reset) be
//! located inside a step by bisection. Written here rather than taken from a crate because the
//! right-hand side is fallible (a singular state is an error, not a NaN), a step must not
//! allocate (the stages live in buffers made once, and a rejected trial keeps why as data,
//! formatted only if the step gives up; tests/tests/no_alloc.rs counts accepted and rejected
//! steps and the dense output), and a failed stage must shrink the step instead of aborting it.
//!
//! Coefficients (`dop853/tableau.rs`): Hairer, Nørsett & Wanner, "Solving ODEs I", II.10 and the DOP853 code (the same
//! tables as SciPy's `dop853_coefficients.py`). Error norm and step control as in DOP853:
//! err = |h|·‖e5‖² / sqrt(N·(‖e5‖² + 0.01‖e3‖²)), exponent 1/8.

use crate::error::Result;
use crate::error::{InputError, SimError, XynrError};
use crate::sim::dop_shared::{initial_step, ErrorScale, Start, Stats};
use crate::validate::{check_finite, check_len};

// The Butcher tableau (C, A), the error estimators (E5, E3_SUB) and the dense-output
// coefficients (D), in their own file as numbers only.
mod tableau;
use tableau::{A, C, D, E3_SUB, E5};

/// y += a·x.
#[inline]
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y += a * x);
}

/// out = base + Σ_j c_j x_j, each element summed in the terms' order (base plus c_0 x_0,
/// then plus c_1 x_1, and so on): what a copy of `base` followed by one [`axpy`] per term
/// computes, with the copy folded into the first term's pass (one pass and one call fewer per
/// stage). `None` is a zeroed start, 0.0 + c_0 x_0, which keeps a product of −0.0 at +0.0 as
/// a zeroed buffer did. The later terms go two to a pass (the same sums in the same order; a
/// generic pass over up to four terms through arrays of slices was not vectorised and executed
/// more instructions).
#[inline]
fn combine<'a>(out: &mut [f64], base: Option<&[f64]>, mut terms: impl Iterator<Item = (f64, &'a [f64])>) {
    match (terms.next(), base) {
        (Some((c, x)), Some(b)) => out.iter_mut().zip(b).zip(x).for_each(|((o, b), x)| *o = b + c * x),
        (Some((c, x)), None) => out.iter_mut().zip(x).for_each(|(o, x)| *o = 0.0 + c * x),
        (None, Some(b)) => out.copy_from_slice(b),
        (None, None) => out.iter_mut().for_each(|o| *o = 0.0),
    }
    // the rest two terms a pass: out_i = (out_i + c x_i) + d z_i, the two axpys' sums in order
    // (four a pass, written the same way, executed as many instructions)
    while let Some((c, x)) = terms.next() {
        match terms.next() {
            Some((d, z)) => out
                .iter_mut()
                .zip(x)
                .zip(z)
                .for_each(|((o, x), z)| *o = (*o + c * x) + d * z),
            None => axpy(out, c, x),
        }
    }
}

/// The nonzero coefficients of one tableau row with their stages, each coefficient times
/// `scale` (h for the stages, 1 for the weights), in the row's order.
#[inline]
fn terms<'a>(k: &'a [Vec<f64>], row: &'a [f64], scale: Option<f64>) -> impl Iterator<Item = (f64, &'a [f64])> {
    k.iter()
        .zip(row)
        .filter(|(_, &c)| c != 0.0)
        .map(move |(kj, &c)| (scale.map_or(c, |h| h * c), kj.as_slice()))
}

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// Stages of one step (the FSAL stage f(t + h, y_new) is stage 12).
const STAGES: usize = 12;
/// Noise floor of the error estimate: after a rejection, a retry at r times the step whose
/// estimate fell by less than r^NOISE_ORDER (an 8th-order truncation error falls like r^8, the
/// right-hand side's rounding noise like r) is taken to measure noise, not truncation error.
const NOISE_ORDER: i32 = 4;
/// Largest estimate (in tolerances) accepted as noise: beyond it the step is rejected as usual,
/// so a step far outside the asymptotic range (a first trial much too large) is never taken.
const NOISE_ACCEPT_MAX: f64 = 1e4;

/// Why the last rejected trial failed, kept as data so that a rejection formats nothing: the
/// text is written only into the error of a step that gives up.
#[derive(Debug)]
enum Failure {
    /// A stage of the trial became non-finite.
    NonFiniteStage,
    /// The derivative at the accepted trial's end (the FSAL stage) is non-finite.
    NonFiniteEnd,
    /// The error estimate, in tolerances.
    Estimate(f64),
    /// The right-hand side failed (its own error, as it made it).
    Rhs(XynrError),
    /// A failure carried over by [`Clone`] (an error is not `Clone`; its text is).
    Text(String),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::NonFiniteStage => f.write_str("a stage became non-finite"),
            Failure::NonFiniteEnd => f.write_str("the derivative at the step end is non-finite"),
            Failure::Estimate(err) => write!(f, "the error estimate is {err:.3e} times the tolerance"),
            Failure::Rhs(e) => write!(f, "{e}"),
            Failure::Text(s) => f.write_str(s),
        }
    }
}

impl Clone for Failure {
    fn clone(&self) -> Self {
        match self {
            Failure::NonFiniteStage => Failure::NonFiniteStage,
            Failure::NonFiniteEnd => Failure::NonFiniteEnd,
            Failure::Estimate(err) => Failure::Estimate(*err),
            other => Failure::Text(other.to_string()),
        }
    }
}

/// Tolerances and limits of [`Dop853`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dop853Options {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance per component.
    pub atol: f64,
    /// Smallest step (absolute) before giving up; a floor of 16 ulp of |t| also applies.
    pub min_step: f64,
    /// Largest step.
    pub max_step: f64,
}

impl Default for Dop853Options {
    fn default() -> Self {
        Dop853Options {
            rtol: 1e-10,
            atol: 1e-12,
            min_step: 1e-12,
            max_step: f64::INFINITY,
        }
    }
}

/// The weights of the error norm: the tolerances, under the floor of [`Dop853::set_floor`].
fn error_scale<'a>(opts: &Dop853Options, floor: &'a Option<Vec<f64>>) -> ErrorScale<'a> {
    ErrorScale {
        rtol: opts.rtol,
        atol: opts.atol,
        floor: floor.as_deref(),
    }
}

/// One-step-at-a-time DOP853: [`Dop853::start`] at (t0, y0), then [`Dop853::step`] advances by
/// one accepted step, after which [`Dop853::dense`] interpolates anywhere in [t_old, t].
#[derive(Debug, Clone)]
pub struct Dop853 {
    dim: usize,
    opts: Dop853Options,
    /// Stages 0..11, FSAL stage 12, dense stages 13..15.
    k: Vec<Vec<f64>>,
    y: Vec<f64>,
    y_old: Vec<f64>,
    y_new: Vec<f64>,
    ys: Vec<f64>,
    /// Σ b_j k_j and Σ e5_j k_j of the current trial.
    bv: Vec<f64>,
    e5v: Vec<f64>,
    /// The interpolant's 7 coefficient vectors of the last accepted step.
    cont: Vec<Vec<f64>>,
    t: f64,
    t_old: f64,
    h_next: f64,
    h_last: f64,
    /// True once a step was accepted: k[12] is f(t, y) and must become k[0] of the next step.
    fsal_pending: bool,
    dense_ready: bool,
    started: bool,
    last_rejected: bool,
    /// Why the last rejected trial failed (for the step-floor error).
    last_failure: Option<Failure>,
    stats: Stats,
    /// Per-component floor under the error scale ([`Dop853::set_floor`]).
    floor: Option<Vec<f64>>,
}

impl Dop853 {
    /// An integrator for states of length `dim`.
    pub fn new(dim: usize, opts: Dop853Options) -> Result<Self> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !(ok(opts.rtol) && ok(opts.atol) && opts.rtol + opts.atol > 0.0) {
            return Err(InputError::InvalidParameter {
                field: "sim.rtol/sim.atol".into(),
                message: format!(
                    "tolerances must be finite, non-negative and not both zero, got rtol = {}, atol = {}",
                    opts.rtol, opts.atol
                ),
            }
            .into());
        }
        if !(opts.min_step >= 0.0 && opts.max_step > 0.0) {
            return Err(InputError::InvalidParameter {
                field: "DOP853 step limits".into(),
                message: "min_step must be >= 0 and max_step > 0".into(),
            }
            .into());
        }
        let v = || vec![0.0; dim];
        Ok(Dop853 {
            dim,
            opts,
            k: (0..16).map(|_| v()).collect(),
            y: v(),
            y_old: v(),
            y_new: v(),
            ys: v(),
            bv: v(),
            e5v: v(),
            cont: (0..7).map(|_| v()).collect(),
            t: 0.0,
            t_old: 0.0,
            h_next: 0.0,
            h_last: 0.0,
            fsal_pending: false,
            dense_ready: false,
            started: false,
            last_rejected: false,
            last_failure: None,
            stats: Stats::default(),
            floor: None,
        })
    }

    /// Current time (end of the last accepted step).
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Start of the last accepted step.
    pub fn t_old(&self) -> f64 {
        self.t_old
    }
    /// Current state.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    /// f(t, y) at the current point (the FSAL stage).
    pub fn f_current(&self) -> &[f64] {
        if self.fsal_pending {
            &self.k[12]
        } else {
            &self.k[0]
        }
    }
    /// Size of the last accepted step.
    pub fn last_step(&self) -> f64 {
        self.h_last
    }
    /// Counters since the last start.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    fn wscale(&self, i: usize, a: f64, b: f64) -> f64 {
        error_scale(&self.opts, &self.floor).at(i, a, b)
    }

    /// A per-component floor under the error scale atol + rtol·|y_i|.
    pub fn set_floor(&mut self, floor: Option<Vec<f64>>) -> Result<()> {
        if let Some(f) = &floor {
            crate::validate::check_len("DOP853 error-scale floor", self.dim, f.len())?;
        }
        self.floor = floor;
        Ok(())
    }

    /// (Re)starts at (t0, y0): evaluates f there and picks a first step (Hairer's heuristic, order 8).
    /// Call again after a discontinuity (a state reset) so no stage straddles it.
    pub fn start<F>(&mut self, f: &mut F, t0: f64, y0: &[f64], span: f64) -> Result<()>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        check_len("DOP853 state", self.dim, y0.len())?;
        check_finite("DOP853 initial state", y0)?;
        if !t0.is_finite() {
            return Err(InputError::NonFinite {
                what: "DOP853 start time",
                index: 0,
                value: t0,
            }
            .into());
        }
        self.y.copy_from_slice(y0);
        self.t = t0;
        self.t_old = t0;
        self.stats = Stats::default();
        self.fsal_pending = false;
        self.dense_ready = false;
        self.last_rejected = false;
        self.last_failure = None;
        f(t0, y0, &mut self.k[0])?;
        self.stats.evaluations += 1;
        check_finite("DOP853 derivative at the start", &self.k[0])?;
        let scale = error_scale(&self.opts, &self.floor);
        let (k0, rest) = self.k.split_at_mut(1);
        let at = Start {
            t0,
            y0,
            f0: &k0[0],
            span: span.abs(),
        };
        let steps = (self.opts.min_step, self.opts.max_step);
        let scratch = (&mut self.ys[..], &mut rest[0][..]);
        self.h_next = initial_step(f, at, &scale, 8, steps, scratch, &mut self.stats);
        self.started = true;
        Ok(())
    }

    /// Stages 1..11 and the 8th-order solution into y_new; returns the error norm (infinite when
    /// a stage is non-finite). A failing right-hand side is returned as Err.
    fn attempt<F>(&mut self, f: &mut F, h: f64) -> Result<f64>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        let n = self.dim;
        let t = self.t;
        for s in 1..STAGES {
            let (done, rest) = self.k.split_at_mut(s);
            // axpy per nonzero coefficient: contiguous, vectorisable, no zero work
            combine(&mut self.ys, Some(&self.y), terms(done, &A[s], Some(h)));
            f(t + C[s] * h, &self.ys, &mut rest[0])?;
        }
        // b-weighted sum (the 8th-order increment) and the two error estimators' sums
        combine(&mut self.bv, None, terms(&self.k[..STAGES], &A[12], None));
        combine(&mut self.e5v, None, terms(&self.k[..STAGES], &E5, None));
        let (mut e5, mut e3) = (0.0, 0.0);
        let mut finite = true;
        for i in 0..n {
            let b = self.bv[i];
            let er5 = self.e5v[i];
            let mut er3 = b;
            for (j, c) in E3_SUB {
                er3 -= c * self.k[j][i];
            }
            let yn = self.y[i] + h * b;
            self.y_new[i] = yn;
            let sc = self.wscale(i, self.y[i], yn);
            e5 += (er5 / sc).powi(2);
            e3 += (er3 / sc).powi(2);
            finite &= yn.is_finite();
        }
        if !(finite && e5.is_finite() && e3.is_finite()) {
            return Ok(f64::INFINITY);
        }
        if e5 == 0.0 && e3 == 0.0 {
            return Ok(0.0);
        }
        Ok(h.abs() * e5 / (n as f64 * (e5 + 0.01 * e3)).sqrt())
    }

    /// Advances by one accepted step, never past `t_max` (it lands on `t_max` exactly when the
    /// remaining span is within one step). Rejected trials (error too large, a non-finite stage,
    /// or a right-hand side error) shrink the step; below the floor it fails with
    /// [`SimError::StepSizeUnderflow`](crate::SimError::StepSizeUnderflow) and the state stays at the last accepted point.
    pub fn step<F>(&mut self, f: &mut F, t_max: f64) -> Result<()>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        if !self.started {
            return Err(InputError::InvalidParameter {
                field: "DOP853".into(),
                message: "call start before step".into(),
            }
            .into());
        }
        if self.fsal_pending {
            self.k.swap(0, 12);
            self.fsal_pending = false;
        }
        self.dense_ready = false;
        let mut h = self.h_next;
        // (step, estimate) of the last rejected trial of this call, for the noise-floor test.
        let mut rejected: Option<(f64, f64)> = None;
        loop {
            let remaining = t_max - self.t;
            let (h_try, last) = if h >= remaining * (1.0 - 1e-12) {
                (remaining, true)
            } else {
                (h, false)
            };
            let floor = self.opts.min_step.max(16.0 * f64::EPSILON * self.t.abs());
            if !(h_try > 0.0) || (!last && h_try < floor) {
                let reason = self.last_failure.as_ref().map_or_else(
                    || "the error estimate stays above the tolerance".into(),
                    |f| f.to_string(),
                );
                return Err(SimError::StepSizeUnderflow {
                    t: self.t,
                    h: h_try,
                    h_min: floor,
                    reason,
                }
                .into());
            }
            let trial = self.attempt(f, h_try);
            self.stats.evaluations += STAGES - 1;
            let err = match trial {
                Ok(e) if e.is_finite() => e,
                Ok(_) => {
                    self.last_failure = Some(Failure::NonFiniteStage);
                    f64::INFINITY
                }
                Err(e) => {
                    self.last_failure = Some(Failure::Rhs(e));
                    f64::INFINITY
                }
            };
            // The noise floor: for a large n the maps' rounding noise (terms of size (2n)! that
            // cancel) makes the estimate of the noisiest components fall only like h, so shrinking
            // the step to meet rtol would take millions of steps and meet it only by luck. When a
            // retry shows that behaviour, the step is accepted at its current size; whether the
            // run is still accurate is for the self-check (the error-dynamics residual) to say.
            let noise = match rejected {
                Some((h_prev, e_prev)) => err <= NOISE_ACCEPT_MAX && err > e_prev * (h_try / h_prev).powi(NOISE_ORDER),
                None => false,
            };
            if err <= 1.0 || noise {
                // FSAL stage f(t + h, y_new): needed by the next step and by the dense output.
                let t_new = if last { t_max } else { self.t + h_try };
                let (head, tail) = self.k.split_at_mut(12);
                let _ = head;
                let r = f(t_new, &self.y_new, &mut tail[0]);
                self.stats.evaluations += 1;
                if let Err(e) = r {
                    self.last_failure = Some(Failure::Rhs(e));
                    self.stats.rejected += 1;
                    self.last_rejected = true;
                    h = h_try * 0.25;
                    continue;
                }
                if !self.k[12].iter().all(|v| v.is_finite()) {
                    self.last_failure = Some(Failure::NonFiniteEnd);
                    self.stats.rejected += 1;
                    self.last_rejected = true;
                    h = h_try * 0.25;
                    continue;
                }
                self.stats.accepted += 1;
                let fac = if err == 0.0 {
                    FAC_MAX
                } else {
                    (SAFETY * err.powf(-1.0 / 8.0)).clamp(FAC_MIN, FAC_MAX)
                };
                let fac = if self.last_rejected { fac.min(1.0) } else { fac };
                // At the noise floor keep the step: shrinking buys nothing, growing re-rejects.
                let fac = if noise && err > 1.0 {
                    self.stats.noise_limited += 1;
                    1.0
                } else {
                    fac
                };
                std::mem::swap(&mut self.y_old, &mut self.y);
                self.y.copy_from_slice(&self.y_new);
                self.t_old = self.t;
                self.t = t_new;
                self.h_last = h_try;
                // A step shortened to land on t_max says little about the natural size.
                self.h_next = if last && h_try < h {
                    h
                } else {
                    (h_try * fac).min(self.opts.max_step)
                };
                self.fsal_pending = true;
                self.last_rejected = false;
                self.last_failure = None;
                return Ok(());
            }
            self.stats.rejected += 1;
            self.last_rejected = true;
            if self.last_failure.is_none() || err.is_finite() {
                self.last_failure = if err.is_finite() {
                    Some(Failure::Estimate(err))
                } else {
                    self.last_failure.take()
                };
            }
            let fac = if err.is_finite() {
                (SAFETY * err.powf(-1.0 / 8.0)).clamp(FAC_MIN, 1.0)
            } else {
                0.25
            };
            rejected = if err.is_finite() { Some((h_try, err)) } else { None };
            h = h_try * fac;
        }
    }

    /// The three extra stages and the interpolant's coefficients of the last accepted step.
    fn prepare_dense<F>(&mut self, f: &mut F) -> Result<()>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        let n = self.dim;
        let h = self.t - self.t_old;
        for s in 13..16 {
            let (done, rest) = self.k.split_at_mut(s);
            combine(&mut self.ys, Some(&self.y_old), terms(done, &A[s], Some(h)));
            f(self.t_old + C[s] * h, &self.ys, &mut rest[0])?;
            self.stats.evaluations += 1;
        }
        for i in 0..n {
            let dy = self.y[i] - self.y_old[i];
            let (f0, f1) = (self.k[0][i], self.k[12][i]);
            self.cont[0][i] = dy;
            self.cont[1][i] = h * f0 - dy;
            self.cont[2][i] = 2.0 * dy - h * (f1 + f0);
        }
        for r in 0..4 {
            let (low, high) = self.cont.split_at_mut(3 + r);
            let _ = low;
            combine(&mut high[0], None, terms(&self.k, &D[r], Some(h)));
        }
        self.dense_ready = true;
        Ok(())
    }

    /// The 7th-order interpolant of the last accepted step at `t` in [t_old, t] (three extra
    /// right-hand sides the first time per step). Exact at both ends up to rounding.
    pub fn dense<F>(&mut self, f: &mut F, t: f64, out: &mut [f64]) -> Result<()>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        check_len("DOP853 dense output", self.dim, out.len())?;
        if t == self.t {
            out.copy_from_slice(&self.y);
            return Ok(());
        }
        if t == self.t_old {
            out.copy_from_slice(&self.y_old);
            return Ok(());
        }
        if !self.fsal_pending {
            return Err(InputError::InvalidParameter {
                field: "DOP853".into(),
                message: "no accepted step to interpolate".into(),
            }
            .into());
        }
        if !self.dense_ready {
            self.prepare_dense(f)?;
        }
        let x = (t - self.t_old) / (self.t - self.t_old);
        let x1 = 1.0 - x;
        // Horner-like nesting of the 7 terms, alternately times x and (1 − x), one pass per
        // element (the same operations in the same order as seven passes over the vector)
        let n = out.len();
        let cont = &self.cont;
        let (c0, c1, c2, c3) = (&cont[0][..n], &cont[1][..n], &cont[2][..n], &cont[3][..n]);
        let (c4, c5, c6) = (&cont[4][..n], &cont[5][..n], &cont[6][..n]);
        let y0 = &self.y_old[..n];
        for i in 0..n {
            let v = c6[i] * x;
            let v = (v + c5[i]) * x1;
            let v = (v + c4[i]) * x;
            let v = (v + c3[i]) * x1;
            let v = (v + c2[i]) * x;
            let v = (v + c1[i]) * x1;
            let v = (v + c0[i]) * x;
            out[i] = v + y0[i];
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::{MapError, XynrError};
    use approx::assert_relative_eq;

    /// `combine` is a copy (or zeroing) followed by one axpy per nonzero coefficient, bit for
    /// bit: every row of the tableau, random stages with zeros and signed zeros among them.
    #[test]
    fn combine_is_the_copy_and_axpys_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let value = |rng: &mut rand_chacha::ChaCha8Rng| match rng.gen_range(0..8) {
            0 => 0.0,
            1 => -0.0,
            _ => rng.gen_range(-1.0..1.0) * 10f64.powi(rng.gen_range(-8..8)),
        };
        let rows: Vec<&[f64]> = A
            .iter()
            .map(|r| &r[..])
            .chain(D.iter().map(|r| &r[..]))
            .chain([&E5[..]])
            .collect();
        for dim in [1usize, 2, 7, 12, 20] {
            for row in &rows {
                for scale in [None, Some(0.37), Some(-0.0)] {
                    let k: Vec<Vec<f64>> = (0..16).map(|_| (0..dim).map(|_| value(&mut rng)).collect()).collect();
                    let base: Vec<f64> = (0..dim).map(|_| value(&mut rng)).collect();
                    for start in [Some(&base[..]), None] {
                        let mut want = start.map_or(vec![0.0; dim], |b| b.to_vec());
                        for (kj, &c) in k.iter().zip(row.iter()) {
                            if c != 0.0 {
                                axpy(&mut want, scale.map_or(c, |h| h * c), kj);
                            }
                        }
                        let mut got = vec![f64::NAN; dim];
                        combine(&mut got, start, terms(&k, row, scale));
                        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        assert_eq!(bits(&got), bits(&want), "dim {dim}, row {row:?}");
                    }
                }
            }
        }
    }

    /// The dense output's one pass per element is the seven passes over the vector it replaced
    /// (c_6 x, then (· + c_r)·(x or 1 − x) for r = 5..0, then + y_old), bit for bit.
    #[test]
    fn the_dense_output_is_the_seven_passes_bit_for_bit() {
        let mut dp = Dop853::new(2, Dop853Options::default()).unwrap();
        let mut f = osc;
        dp.start(&mut f, 0.0, &[1.0, 0.0], 10.0).unwrap();
        for _ in 0..5 {
            dp.step(&mut f, 10.0).unwrap();
            for j in 1..40 {
                let t = dp.t_old() + (dp.t() - dp.t_old()) * j as f64 / 40.0;
                let mut got = [0.0; 2];
                dp.dense(&mut f, t, &mut got).unwrap();
                let x = (t - dp.t_old) / (dp.t - dp.t_old);
                let mut want: Vec<f64> = dp.cont[6].iter().map(|c| c * x).collect();
                for r in (0..6).rev() {
                    let fac = if r % 2 == 0 { x } else { 1.0 - x };
                    want.iter_mut().zip(&dp.cont[r]).for_each(|(o, c)| *o = (*o + c) * fac);
                }
                want.iter_mut().zip(&dp.y_old).for_each(|(o, y0)| *o += y0);
                assert_eq!(
                    got.map(f64::to_bits).to_vec(),
                    want.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                );
            }
        }
    }

    fn osc(_t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        dy[0] = y[1];
        dy[1] = -y[0];
        Ok(())
    }

    /// Integrates the oscillator over [0, 10] and returns (max dense-output error on a fine
    /// grid, steps).
    fn run(tol: f64) -> (f64, usize) {
        let mut dp = Dop853::new(
            2,
            Dop853Options {
                rtol: tol,
                atol: tol,
                ..Default::default()
            },
        )
        .unwrap();
        let mut f = osc;
        dp.start(&mut f, 0.0, &[1.0, 0.0], 10.0).unwrap();
        let mut worst: f64 = 0.0;
        let mut out = [0.0; 2];
        let mut next = 0.0;
        while dp.t() < 10.0 {
            dp.step(&mut f, 10.0).unwrap();
            while next <= dp.t() {
                dp.dense(&mut f, next, &mut out).unwrap();
                worst = worst.max((out[0] - next.cos()).abs()).max((out[1] + next.sin()).abs());
                next += 0.01;
            }
        }
        assert_eq!(dp.t(), 10.0, "lands on the end exactly");
        // A smooth problem is resolved to its tolerance: the noise floor never applies.
        assert_eq!(dp.stats().noise_limited, 0, "tol {tol:e}");
        (worst, dp.stats().accepted)
    }

    /// y' = −y plus a deterministic rounding-like noise of relative size `eps` (a hash of the
    /// bits of t and y): a right-hand side that is exact only to `eps`, like the n ≥ 5 maps.
    fn noisy(eps: f64) -> impl FnMut(f64, &[f64], &mut [f64]) -> Result<()> {
        move |t: f64, y: &[f64], dy: &mut [f64]| {
            let bits = t.to_bits() ^ y[0].to_bits().rotate_left(17);
            let u = (bits.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            dy[0] = -y[0] * (1.0 + eps * u);
            Ok(())
        }
    }

    /// Steps to integrate the noisy decay over [0, 1] at rtol = atol = 1e-10, and the final error.
    fn run_noisy(eps: f64) -> (usize, usize, f64) {
        let mut dp = Dop853::new(
            1,
            Dop853Options {
                rtol: 1e-10,
                atol: 1e-10,
                ..Default::default()
            },
        )
        .unwrap();
        let mut f = noisy(eps);
        dp.start(&mut f, 0.0, &[1.0], 1.0).unwrap();
        while dp.t() < 1.0 {
            dp.step(&mut f, 1.0).unwrap();
        }
        (
            dp.stats().accepted,
            dp.stats().noise_limited,
            (dp.y()[0] - (-1.0f64).exp()).abs(),
        )
    }

    /// A second, noisy component beside the smooth oscillator: with a floor under its error
    /// scale (what `sim.cp_tol` sets for a component the CP does not feel) it stops driving the
    /// step, and the smooth components keep their accuracy; without it every step is sized to
    /// the noise. Returns (accepted steps, max error of the oscillator at the end).
    fn run_with_noisy_passenger(floor: Option<Vec<f64>>) -> (usize, f64) {
        let mut dp = Dop853::new(
            3,
            Dop853Options {
                rtol: 1e-10,
                atol: 1e-12,
                ..Default::default()
            },
        )
        .unwrap();
        dp.set_floor(floor).unwrap();
        let mut noise = noisy(1e-6);
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| -> Result<()> {
            osc(t, &y[..2], &mut dy[..2])?;
            noise(t, &y[2..], &mut dy[2..])
        };
        dp.start(&mut f, 0.0, &[1.0, 0.0, 1.0], 10.0).unwrap();
        while dp.t() < 10.0 {
            dp.step(&mut f, 10.0).unwrap();
        }
        let y = dp.y();
        (
            dp.stats().accepted,
            (y[0] - 10f64.cos()).abs().max((y[1] + 10f64.sin()).abs()),
        )
    }

    #[test]
    fn a_floor_under_one_components_error_scale_frees_the_step_from_its_noise() {
        let (free, err_free) = run_with_noisy_passenger(Some(vec![0.0, 0.0, 1e-3]));
        let (bound, _) = run_with_noisy_passenger(None);
        assert!(err_free < 1e-8, "the oscillator keeps its tolerance: {err_free:e}");
        assert!(
            bound > 100 * free,
            "the noisy component sized the steps: {bound} steps without the floor, {free} with it"
        );
        let mut dp = Dop853::new(3, Dop853Options::default()).unwrap();
        assert!(
            dp.set_floor(Some(vec![0.0; 2])).is_err(),
            "a floor of the wrong length is refused"
        );
    }

    #[test]
    fn a_noisy_right_hand_side_is_stepped_at_its_noise_floor_not_shrunk_without_end() {
        // Noise below the tolerance: ordinary control, nothing noise-limited.
        let (steps, limited, err) = run_noisy(1e-14);
        assert_eq!(limited, 0);
        assert!(err < 1e-9, "error {err:e} over {steps} steps");
        // Noise 1e3 times the tolerance: without the floor the step would shrink until h·1e-7
        // met 1e-10, about 1e3 steps per unit time at best, and rejections without end at worst.
        let (steps, limited, err) = run_noisy(1e-7);
        assert!(limited > 0, "the noise floor was never detected ({steps} steps)");
        assert!(steps < 200, "{steps} steps for a unit decay");
        // The result is as accurate as the noise allows (its mean is zero), not garbage.
        assert!(err < 1e-7, "error {err:e}");
    }

    #[test]
    fn meets_tolerance_between_steps_and_lands_on_the_end() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let (err, steps) = run(tol);
            // global error grows with the steps taken; 100·tol is a loose but honest bound
            assert!(err < 100.0 * tol, "tol {tol:e}: dense error {err:e} over {steps} steps");
        }
    }

    /// An 8th-order method: 1000× tighter tolerance costs about 1000^(1/8) ≈ 2.4× the steps,
    /// far fewer than a 5th-order method's 4×.
    #[test]
    fn step_count_scales_like_order_eight() {
        let (_, s6) = run(1e-6);
        let (_, s9) = run(1e-9);
        let ratio = s9 as f64 / s6 as f64;
        assert!((1.8..3.2).contains(&ratio), "steps {s6} -> {s9}, ratio {ratio}");
    }

    #[test]
    fn dense_output_is_exact_at_the_ends_and_smooth_inside() {
        let mut dp = Dop853::new(2, Dop853Options::default()).unwrap();
        let mut f = osc;
        dp.start(&mut f, 0.0, &[1.0, 0.0], 5.0).unwrap();
        dp.step(&mut f, 5.0).unwrap();
        let (t0, t1) = (dp.t_old(), dp.t());
        let mut out = [0.0; 2];
        dp.dense(&mut f, t1, &mut out).unwrap();
        assert_eq!(out, [dp.y()[0], dp.y()[1]]);
        dp.dense(&mut f, t0, &mut out).unwrap();
        assert_eq!(out, [1.0, 0.0]);
        let tm = 0.5 * (t0 + t1);
        dp.dense(&mut f, tm, &mut out).unwrap();
        assert_relative_eq!(out[0], tm.cos(), epsilon = 1e-9);
        assert_relative_eq!(out[1], -tm.sin(), epsilon = 1e-9);
    }

    #[test]
    fn a_failing_region_shrinks_the_step_then_reports_the_floor_with_the_cause() {
        // The right-hand side refuses t > 1 (as the closed loop refuses a singular state).
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| -> Result<()> {
            if t > 1.0 {
                return Err(MapError::LrapSingular { link: 3, value: 0.0 }.into());
            }
            osc(t, y, dy)
        };
        let mut dp = Dop853::new(2, Dop853Options::default()).unwrap();
        dp.start(&mut f, 0.0, &[1.0, 0.0], 2.0).unwrap();
        let mut last = Ok(());
        for _ in 0..10_000 {
            last = dp.step(&mut f, 2.0);
            if last.is_err() {
                break;
            }
        }
        match last {
            Err(XynrError::Sim(SimError::StepSizeUnderflow { t, reason, .. })) => {
                assert!(t <= 1.0 && t > 1.0 - 1e-9, "stopped at {t}");
                assert!(reason.contains("zeta_3"), "{reason}");
            }
            other => panic!("expected a step-floor error, got {other:?}"),
        }
        assert!(dp.y().iter().all(|v| v.is_finite()));
    }

    #[test]
    fn rejects_bad_tolerances_and_unstarted_use() {
        assert!(Dop853::new(
            1,
            Dop853Options {
                rtol: -1.0,
                ..Default::default()
            }
        )
        .is_err());
        assert!(Dop853::new(
            1,
            Dop853Options {
                rtol: 0.0,
                atol: 0.0,
                ..Default::default()
            }
        )
        .is_err());
        assert!(Dop853::new(
            1,
            Dop853Options {
                rtol: f64::NAN,
                ..Default::default()
            }
        )
        .is_err());
        let mut dp = Dop853::new(2, Dop853Options::default()).unwrap();
        let mut f = osc;
        assert!(dp.step(&mut f, 1.0).is_err());
        assert!(dp.start(&mut f, 0.0, &[f64::NAN, 0.0], 1.0).is_err());
    }
}
