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

/// e ← φ e for both axes with the size K a constant, as nalgebra's `mul_to` computes it for a
/// column-major K×K φ (its gemv: y_i = φ_i0 e_0, then y_i = φ_ij e_j + y_i for j = 1..K in
/// order; `y += p` is `p + y`, the same sum), so the result is the same bit for bit. At the
/// closed loop's sizes (K = 2n + 2 = 4..14) nalgebra's dynamic gemv spent 675 instructions a
/// row at K = 6 on its loop and stride bookkeeping. Returns false (nothing done) when the
/// lengths are not K×K and K.
#[inline]
fn mul_fixed<const K: usize>(phi: &[f64], e: [&mut [f64]; 2]) -> bool {
    if phi.len() != K * K {
        return false;
    }
    let phi = &phi[..K * K];
    for v in e {
        let Ok(x) = <[f64; K]>::try_from(&*v) else {
            return false;
        };
        let mut y = [0.0; K];
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = phi[i] * x[0];
        }
        for (j, &xj) in x.iter().enumerate().skip(1) {
            for (i, yi) in y.iter_mut().enumerate() {
                *yi += phi[j * K + i] * xj;
            }
        }
        v.copy_from_slice(&y);
    }
    true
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
        let [ex, ey] = &mut self.e;
        let fixed = match self.k {
            4 => mul_fixed::<4>(phi.as_slice(), [ex.as_mut_slice(), ey.as_mut_slice()]),
            6 => mul_fixed::<6>(phi.as_slice(), [ex.as_mut_slice(), ey.as_mut_slice()]),
            8 => mul_fixed::<8>(phi.as_slice(), [ex.as_mut_slice(), ey.as_mut_slice()]),
            10 => mul_fixed::<10>(phi.as_slice(), [ex.as_mut_slice(), ey.as_mut_slice()]),
            12 => mul_fixed::<12>(phi.as_slice(), [ex.as_mut_slice(), ey.as_mut_slice()]),
            14 => mul_fixed::<14>(phi.as_slice(), [ex.as_mut_slice(), ey.as_mut_slice()]),
            _ => false,
        };
        if !fixed {
            for e in &mut self.e {
                phi.mul_to(e, &mut self.scratch);
                e.copy_from(&self.scratch);
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The unrolled product is nalgebra's `mul_to`, bit for bit, on random matrices and vectors
    /// of every size it takes (values of mixed signs and magnitudes, zeros and signed zeros).
    #[test]
    fn the_fixed_size_product_is_nalgebras_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let value = |rng: &mut rand_chacha::ChaCha8Rng| match rng.gen_range(0..10) {
            0 => 0.0,
            1 => -0.0,
            _ => rng.gen_range(-1.0..1.0) * 10f64.powi(rng.gen_range(-12..12)),
        };
        for k in [4usize, 6, 8, 10, 12, 14] {
            for _ in 0..200 {
                let phi = DMatrix::from_fn(k, k, |_, _| value(&mut rng));
                let ex = DVector::from_fn(k, |_, _| value(&mut rng));
                let ey = DVector::from_fn(k, |_, _| value(&mut rng));
                let (mut wx, mut wy) = (DVector::zeros(k), DVector::zeros(k));
                phi.mul_to(&ex, &mut wx);
                phi.mul_to(&ey, &mut wy);
                let (mut gx, mut gy) = (ex.clone(), ey.clone());
                let done = match k {
                    4 => mul_fixed::<4>(phi.as_slice(), [gx.as_mut_slice(), gy.as_mut_slice()]),
                    6 => mul_fixed::<6>(phi.as_slice(), [gx.as_mut_slice(), gy.as_mut_slice()]),
                    8 => mul_fixed::<8>(phi.as_slice(), [gx.as_mut_slice(), gy.as_mut_slice()]),
                    10 => mul_fixed::<10>(phi.as_slice(), [gx.as_mut_slice(), gy.as_mut_slice()]),
                    12 => mul_fixed::<12>(phi.as_slice(), [gx.as_mut_slice(), gy.as_mut_slice()]),
                    _ => mul_fixed::<14>(phi.as_slice(), [gx.as_mut_slice(), gy.as_mut_slice()]),
                };
                assert!(done, "K = {k}");
                for (g, w) in gx.iter().chain(gy.iter()).zip(wx.iter().chain(wy.iter())) {
                    assert_eq!(g.to_bits(), w.to_bits(), "K = {k}");
                }
            }
        }
        // a length that is not K×K is left to nalgebra
        let mut v = vec![1.0; 6];
        let mut w = vec![1.0; 6];
        assert!(!mul_fixed::<6>(&[0.0; 35], [&mut v, &mut w]));
        assert!(!mul_fixed::<4>(&[0.0; 16], [&mut v, &mut w]));
    }

    /// A model advanced with the fixed-size product matches one advanced through nalgebra.
    #[test]
    fn advancing_the_model_matches_the_dynamic_product() {
        let gains = gains_from_poles_for_test();
        let mut m = ErrorModel::new(&gains, 1e-3).unwrap();
        m.reset(
            0.0,
            [
                vec![0.3, -0.1, 0.2, 0.05, -0.4, 1.0],
                vec![-0.2, 0.4, 0.0, -0.3, 0.1, 0.7],
            ],
        );
        let mut e = m.e.clone();
        for g in 1..=50 {
            m.advance_to(g as f64 * 1e-3);
            for v in &mut e {
                let mut w = DVector::zeros(6);
                m.phi.mul_to(v, &mut w);
                *v = w;
            }
        }
        for (a, b) in m.e.iter().zip(&e) {
            for (x, y) in a.iter().zip(b.iter()) {
                assert_eq!(x.to_bits(), y.to_bits());
            }
        }
    }

    fn gains_from_poles_for_test() -> Vec<f64> {
        crate::sim::gains::gains_from_poles(&[-2.0], 6).unwrap()
    }
}
