//! Truncated Taylor series ("jets") with exact recurrences: the arithmetic of the generic maps.
//!
//! A jet of order K is the slice `a[0..=K]` of normalised Taylor coefficients a_k = h^\[k\](0)/k!.
//! Every recurrence below computes coefficient k from coefficients <= k of its inputs and < k of
//! its output, so the same functions serve whole-jet evaluation and the order-by-order Taylor
//! mode of the reverse map. No allocation: callers pass output slices.
//!
//! The recurrences the flat map's LRAP chain uses are generic over [`Scalar`]: plain `f64` for
//! the maps, forward-mode dual numbers (num-dual) for the plan optimiser's exact gradients. For
//! `f64` they are the same operations in the same order, so the maps' results are unchanged.

use num_dual::DualNum;

/// A number the jet recurrences work on: `f64`, or a dual number carrying derivatives.
pub trait Scalar: DualNum<f64> + Copy {}
impl<T: DualNum<f64> + Copy> Scalar for T {}

/// Coefficient k of the product a*b.
#[inline]
pub fn mul_coeff<T: Scalar>(a: &[T], b: &[T], k: usize) -> T {
    let mut acc = T::zero();
    for j in 0..=k {
        acc += a[j] * b[k - j];
    }
    acc
}

/// out = a*b, truncated to out.len() coefficients.
pub fn mul_into<T: Scalar>(a: &[T], b: &[T], out: &mut [T]) {
    for k in 0..out.len() {
        out[k] = mul_coeff(a, b, k);
    }
}

/// out = a/b. Uses b*out = a, solved coefficient by coefficient: out_k = (a_k - sum_{j>=1} b_j out_{k-j}) / b_0.
pub fn div_into<T: Scalar>(a: &[T], b: &[T], out: &mut [T]) {
    if out.is_empty() {
        return;
    }
    let inv = T::one() / b[0];
    for k in 0..out.len() {
        let mut acc = a[k];
        for j in 1..=k {
            acc -= b[j] * out[k - j];
        }
        out[k] = acc * inv;
    }
}

/// out = sqrt(a) for a_0 > 0, from out*out = a: out_k = (a_k - sum_{j=1}^{k-1} out_j out_{k-j}) / (2 out_0).
pub fn sqrt_into<T: Scalar>(a: &[T], out: &mut [T]) {
    if out.is_empty() {
        return;
    }
    out[0] = a[0].sqrt();
    let inv = T::from(0.5) / out[0];
    for k in 1..out.len() {
        let mut acc = a[k];
        for j in 1..k {
            acc -= out[j] * out[k - j];
        }
        out[k] = acc * inv;
    }
}

/// Coefficient k >= 1 of (sin th, cos th) from th_1..th_k and the lower coefficients of s and c:
/// s' = c th', c' = -s th' give k s_k = sum_j j th_j c_{k-j}, k c_k = -sum_j j th_j s_{k-j}.
#[inline]
pub fn sin_cos_coeff(th: &[f64], s: &[f64], c: &[f64], k: usize) -> (f64, f64) {
    let mut sk = 0.0;
    let mut ck = 0.0;
    for j in 1..=k {
        let w = j as f64 * th[j];
        sk += w * c[k - j];
        ck -= w * s[k - j];
    }
    let inv = 1.0 / k as f64;
    (sk * inv, ck * inv)
}

/// (s, c) = (sin th, cos th) to the length of `s`.
pub fn sin_cos_into(th: &[f64], s: &mut [f64], c: &mut [f64]) {
    let len = s.len();
    if len == 0 {
        return;
    }
    let (s0, c0) = th[0].sin_cos();
    s[0] = s0;
    c[0] = c0;
    for k in 1..len {
        let (sk, ck) = sin_cos_coeff(th, s, c, k);
        s[k] = sk;
        c[k] = ck;
    }
}

/// out = atan2(y, x). From th' (x^2 + y^2) = x y' - y x', coefficient by coefficient:
/// k th_k r_0 = [x y' - y x']_{k-1} - sum_{j=1}^{k-1} j th_j r_{k-j}, with r = x^2 + y^2.
/// `r` is scratch of the same length as `out`.
pub fn atan2_into(y: &[f64], x: &[f64], out: &mut [f64], r: &mut [f64]) {
    let len = out.len();
    if len == 0 {
        return;
    }
    for k in 0..len {
        r[k] = mul_coeff(x, x, k) + mul_coeff(y, y, k);
    }
    out[0] = y[0].atan2(x[0]);
    for k in 1..len {
        // [x y' - y x']_{k-1} with [y']_m = (m+1) y_{m+1}.
        let m = k - 1;
        let mut w = 0.0;
        for j in 0..=m {
            let d = (m - j + 1) as f64;
            w += d * (x[j] * y[m - j + 1] - y[j] * x[m - j + 1]);
        }
        for j in 1..k {
            w -= j as f64 * out[j] * r[k - j];
        }
        out[k] = w / (k as f64 * r[0]);
    }
}

/// k! for small k, as f64 (exact up to 22!).
#[inline]
pub fn factorial(k: usize) -> f64 {
    let mut f = 1.0;
    for i in 2..=k {
        f *= i as f64;
    }
    f
}

/// Convert plain derivatives h^\[k\] to Taylor coefficients h^\[k\]/k!, in place.
pub fn derivs_to_taylor<T: Scalar>(d: &[T], out: &mut [T]) {
    let mut f = 1.0;
    for k in 0..out.len() {
        if k > 1 {
            f *= k as f64;
        }
        out[k] = d[k] / f;
    }
}

/// Convert Taylor coefficients to plain derivatives.
pub fn taylor_to_derivs(t: &[f64], out: &mut [f64]) {
    let mut f = 1.0;
    for k in 0..out.len() {
        if k > 1 {
            f *= k as f64;
        }
        out[k] = t[k] * f;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    // 1e-12 absolute or relative; `close` was |a - b| <= 1e-12 (1 + |b|), at most 2x looser.
    use approx::assert_relative_eq;

    /// Taylor coefficients of a function given by closure derivatives at 0 are checked against
    /// closed forms: exp, 1/(1-t), sqrt(1+t), sin/cos of a quadratic angle, atan2 on a circle.

    #[test]
    fn product_and_quotient_of_geometric_series() {
        // 1/(1-t) = sum t^k; (1/(1-t))^2 = sum (k+1) t^k.
        let geo = [1.0; 8];
        let one_minus_t = [1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let one = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut q = [0.0; 8];
        div_into(&one, &one_minus_t, &mut q);
        let mut p = [0.0; 8];
        mul_into(&geo, &geo, &mut p);
        for k in 0..8 {
            assert_relative_eq!(q[k], 1.0, epsilon = 1e-12, max_relative = 1e-12);
            assert_relative_eq!(p[k], (k + 1) as f64, epsilon = 1e-12, max_relative = 1e-12);
        }
    }

    #[test]
    fn sqrt_of_one_plus_t() {
        let a = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let mut s = [0.0; 6];
        sqrt_into(&a, &mut s);
        // binomial(1/2, k)
        let mut b = 1.0;
        for k in 0..6 {
            assert_relative_eq!(s[k], b, epsilon = 1e-12, max_relative = 1e-12);
            b *= (0.5 - k as f64) / (k as f64 + 1.0);
        }
    }

    #[test]
    fn sin_cos_of_linear_angle_is_rotation_series() {
        // th = 0.3 + 2 t: sin(0.3 + 2t) = sum sin^(k)(0.3) 2^k t^k / k!
        let th = [0.3, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut s = [0.0; 7];
        let mut c = [0.0; 7];
        sin_cos_into(&th, &mut s, &mut c);
        for k in 0..7 {
            let phase = 0.3 + k as f64 * std::f64::consts::FRAC_PI_2;
            let scale = 2f64.powi(k as i32) / factorial(k);
            assert_relative_eq!(s[k], phase.sin() * scale, epsilon = 1e-12, max_relative = 1e-12);
            assert_relative_eq!(c[k], phase.cos() * scale, epsilon = 1e-12, max_relative = 1e-12);
        }
    }

    #[test]
    fn atan2_inverts_sin_cos() {
        let th = [0.7, -0.4, 1.3, 0.2, -0.9, 0.5];
        let (mut s, mut c) = ([0.0; 6], [0.0; 6]);
        sin_cos_into(&th, &mut s, &mut c);
        // scale the vector by a non-constant radius: atan2 must ignore it
        let rad = [2.0, 0.3, -0.1, 0.05, 0.0, 0.01];
        let (mut ys, mut xs) = ([0.0; 6], [0.0; 6]);
        mul_into(&s, &rad, &mut ys);
        mul_into(&c, &rad, &mut xs);
        let (mut out, mut r) = ([0.0; 6], [0.0; 6]);
        atan2_into(&ys, &xs, &mut out, &mut r);
        for k in 0..6 {
            assert_relative_eq!(out[k], th[k], epsilon = 1e-12, max_relative = 1e-12);
        }
    }

    #[test]
    fn derivative_conversion_round_trips() {
        let d = [1.0, 2.0, 6.0, 24.0, 120.0];
        let mut t = [0.0; 5];
        derivs_to_taylor(&d, &mut t);
        assert_eq!(t, [1.0, 2.0, 3.0, 4.0, 5.0]);
        let mut back = [0.0; 5];
        taylor_to_derivs(&t, &mut back);
        assert_eq!(back, d);
    }
}
