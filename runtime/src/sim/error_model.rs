//! The closed loop's designed error dynamics as a linear model: the run's self-check compares the
//! simulated CP error with it, and the rounding-amplification estimate propagates jets through it.

use crate::error::InputError;
use crate::error::Result;
use nalgebra::{DMatrix, DVector};

/// The designed error dynamics e^(K) + Σ_j w_j e^(j) = 0 per axis, solved in closed form along
/// the output grid.
///
/// The state is the error jet in scaled derivatives ẽ_j = e^(j)/ω^j, with ω = |w_0|^(1/K) the
/// geometric mean of the poles' magnitudes, so that ẽ' = ω Ã ẽ with Ã the companion matrix of
/// the monic polynomial whose roots are the poles divided by ω. In plain derivatives the companion
/// matrix holds the gains themselves, 4.1e11 for 26 poles at −2 and 1e33 at −20, and its
/// exponential is rounding noise in f64 (the residual came out as 1e95 m); scaled, its entries
/// are binomial-sized (C(26, 13) = 1e7 at most for a repeated pole) whatever the poles' speed.
pub(crate) struct ErrorModel {
    k: usize,
    /// ω: e^(j) = ω^j ẽ_j.
    omega: f64,
    /// ω Ã: ẽ' = (ω Ã) ẽ.
    a: DMatrix<f64>,
    /// exp(ω Ã h) for the grid step h.
    phi: DMatrix<f64>,
    h: f64,
    t: f64,
    /// Scaled error jets ẽ, one per axis.
    e: [DVector<f64>; 2],
    scratch: DVector<f64>,
}

impl ErrorModel {
    pub(crate) fn new(gains: &[f64], h: f64) -> Result<Self> {
        let k = gains.len();
        let omega = gains[0].abs().powf(1.0 / k as f64);
        let mut a = DMatrix::zeros(k, k);
        for i in 0..k - 1 {
            a[(i, i + 1)] = omega;
        }
        for (j, w) in gains.iter().enumerate() {
            // ω · w_j / ω^(K−j), as a product of powers that stay in range
            a[(k - 1, j)] = -omega * w / omega.powi((k - j) as i32);
        }
        let phi = (&a * h).exp();
        if !crate::validate::all_finite(phi.as_slice()) || !omega.is_finite() || omega <= 0.0 {
            return Err(InputError::InvalidParameter {
                field: "track.poles".into(),
                message: format!("the error dynamics' exp(A·dt) overflows at dt = {h} s: the poles are too fast to be followed on this output grid; use slower poles or a smaller sim.dt"),
            }.into());
        }
        Ok(ErrorModel {
            k,
            omega,
            a,
            phi,
            h,
            t: 0.0,
            e: [DVector::zeros(k), DVector::zeros(k)],
            scratch: DVector::zeros(k),
        })
    }

    /// Restarts the model from the actual error jet e^(j), j < K, at t.
    pub(crate) fn reset(&mut self, t: f64, e: [Vec<f64>; 2]) {
        self.t = t;
        for (scaled, plain) in self.e.iter_mut().zip(&e) {
            let mut w = 1.0;
            for j in 0..self.k {
                scaled[j] = plain[j] / w;
                w *= self.omega;
            }
        }
    }

    /// Advances to t (≥ the model's time): one grid step with the stored exp(A·h), any other
    /// span with its own exponential.
    pub(crate) fn advance_to(&mut self, t: f64) {
        let tau = t - self.t;
        if tau == 0.0 {
            return;
        }
        let own;
        let phi = if (tau - self.h).abs() <= 1e-9 * self.h {
            &self.phi
        } else {
            own = (&self.a * tau).exp();
            &own
        };
        for e in &mut self.e {
            phi.mul_to(e, &mut self.scratch);
            e.copy_from(&self.scratch);
        }
        self.t = t;
    }

    /// The CP error at the grid times 0, h, …, points·h as linear maps of the initial error jet:
    /// row g holds r_g with e(g·h) = r_g · (e^(0), …, e^(K−1)), for either axis. The model is
    /// linear, so the rows are computed once (r_{g+1} = r_g exp(ω Ã h), one vector-matrix
    /// product a step) and each response to a new jet costs one matrix-vector product instead
    /// of a K×K product per step: 80 times less at n = 40. A row that overflows is an error,
    /// as a response that overflows is.
    pub(crate) fn position_rows(&self, points: usize) -> Result<DMatrix<f64>> {
        let k = self.k;
        let mut rows = DMatrix::zeros(points + 1, k);
        let mut r = DVector::zeros(k);
        r[0] = 1.0;
        let phi_t = self.phi.transpose();
        let mut next = DVector::zeros(k);
        for g in 0..=points {
            // plain derivatives: e^(j) = ω^j ẽ_j, so ẽ_j = e^(j)/ω^j folds into the row
            let mut w = 1.0;
            for j in 0..k {
                rows[(g, j)] = r[j] / w;
                w *= self.omega;
            }
            phi_t.mul_to(&r, &mut next);
            std::mem::swap(&mut r, &mut next);
        }
        if !crate::validate::all_finite(rows.as_slice()) {
            return Err(InputError::InvalidParameter {
                field: "track.poles".into(),
                message: "the error dynamics overflow over the probe's horizon: the poles are too slow or too fast for this chain".into(),
            }.into());
        }
        Ok(rows)
    }

    /// Modelled CP error (x, y): ẽ_0 = e.
    pub(crate) fn position(&self) -> [f64; 2] {
        [self.e[0][0], self.e[1][0]]
    }
}
