//! Rest-to-rest and general planning: the degree 4(n+1)−1 polynomial for CP_n (Eq. 40) and its
//! feasibility along the whole trajectory (every LRAP acceleration, every adjacent link pair).

use crate::error::{Result, XynrError};
use crate::generic::Generic;
use crate::maps::{check_input, state_jet_len, state_len, FlatOutput};
use crate::specialised::FlatMaps;
use nalgebra::{DMatrix, DVector};

/// A planned flat-output trajectory: one polynomial per axis in normalised time λ = t/T.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    n: usize,
    duration: f64,
    /// Coefficients a_j of Σ a_j λ^j, j = 0..4n+3, for x_n and y_n.
    coef: [Vec<f64>; 2],
    /// Branch signs of ζ_i^(0) taken from the start state.
    sigma: Vec<f64>,
    /// Per axis and derivative order k = 0..=2n+2: the coefficients in λ of d^k/dt^k, with the
    /// falling factorials and T^-k folded in, so `jet_at` is one Horner pass per order.
    /// Flat, row k of length deg (the polynomial's coefficient count), zero-padded.
    dcoef: [Vec<f64>; 2],
}

/// What the feasibility check found along a feasible plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Feasibility {
    /// min over the plan of |ζ_i^(0)|, per link, with the time it occurs.
    pub min_lrap: Vec<(f64, f64)>,
    /// min over the plan of |cos(θ_i − θ_{i+1})|, per adjacent pair, with its time.
    pub min_cos: Vec<(f64, f64)>,
    /// Number of samples the check evaluated before refining.
    pub samples: usize,
}

fn binom(j: usize, k: usize) -> f64 {
    let mut c = 1.0;
    for i in 0..k {
        c = c * (j - i) as f64 / (i + 1) as f64;
    }
    c
}

/// Two-point Hermite interpolation in λ ∈ [0, 1]: the polynomial of degree 2K−1 with the given
/// Taylor coefficients (derivative/k!) at both ends. The coefficients at λ = 0 are read off; the
/// K upper ones solve B c = r with B_kj = C(j, k), a small integer matrix that stays well
/// conditioned, by nalgebra's LU with partial pivoting, followed by one step of iterative
/// refinement (the factorisation is reused).
fn hermite(t0: &[f64], t1: &[f64]) -> Option<Vec<f64>> {
    let k_len = t0.len();
    let deg = 2 * k_len;
    let mut c = vec![0.0; deg];
    c[..k_len].copy_from_slice(t0);
    let lu = DMatrix::from_fn(k_len, k_len, |k, col| binom(k_len + col, k)).lu();
    // r_k = t1_k − Σ_j C(j,k) c_j : the part of the end condition the upper coefficients still miss.
    let residual = |c: &[f64]| DVector::from_fn(k_len, |k, _| (k..deg).fold(t1[k], |acc, j| acc - binom(j, k) * c[j]));
    for _ in 0..2 {
        let r = lu.solve(&residual(&c))?;
        for (col, j) in (k_len..deg).enumerate() {
            c[j] += r[col];
        }
    }
    Some(c)
}

impl Plan {
    /// Plans CP_n from `start` to `goal` (extended states) in `duration` seconds. The boundary
    /// CP_n derivatives up to 2n+1 come from the reverse map (Eqs. 22, 26, 28).
    pub fn new(maps: &mut Generic, start: &[f64], goal: &[f64], duration: f64) -> Result<Plan> {
        let n = maps.n();
        check_input("plan.start", n, start, state_len(n))?;
        check_input("plan.goal", n, goal, state_len(n))?;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(XynrError::InvalidParameter {
                field: "plan.duration".into(),
                message: format!("must be a positive number of seconds, got {duration}"),
            });
        }
        let sigma: Vec<f64> = maps.lrap_of_state(start)?.iter().map(|z| if *z < 0.0 { -1.0 } else { 1.0 }).collect();
        let goal_sigma: Vec<f64> = maps.lrap_of_state(goal)?.iter().map(|z| if *z < 0.0 { -1.0 } else { 1.0 }).collect();
        for i in 0..n {
            if sigma[i] != goal_sigma[i] {
                return Err(XynrError::PlanSingular {
                    quantity: "LRAP acceleration zeta^(0)",
                    link: i + 1,
                    time: duration,
                    value: 0.0,
                    hint: "it has opposite signs at start and goal, so it must cross zero; choose boundary zeta of the same sign".into(),
                });
            }
        }
        let (sx, sy) = maps.state_to_flat(start)?;
        let (gx, gy) = maps.state_to_flat(goal)?;
        let len = state_jet_len(n);
        let mut coef: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for (axis, (s, g)) in [(&sx, &gx), (&sy, &gy)].into_iter().enumerate() {
            // derivative d^k/dt^k = T^-k d^k/dλ^k: Taylor coefficients in λ are T^k x^[k] / k!
            let mut scale = 1.0;
            let mut t0 = vec![0.0; len];
            let mut t1 = vec![0.0; len];
            for k in 0..len {
                if k > 0 {
                    scale *= duration / k as f64;
                }
                t0[k] = s[k] * scale;
                t1[k] = g[k] * scale;
            }
            coef[axis] = hermite(&t0, &t1).ok_or_else(|| XynrError::Overflow { what: "planner boundary system" })?;
        }
        // dcoef[axis][k * deg + j]: coefficient of λ^j in d^k/dt^k (zero-padded past the degree)
        let deg = coef[0].len();
        let dcoef = [0, 1].map(|axis| {
            let c = &coef[axis];
            let mut d = vec![0.0; (2 * n + 3) * deg];
            for k in 0..2 * n + 3 {
                let tk = duration.powi(k as i32);
                for j in k..deg {
                    let falling: f64 = (0..k).map(|i| (j - i) as f64).product();
                    d[k * deg + j - k] = c[j] * falling / tk;
                }
            }
            d
        });
        if !coef.iter().chain(&dcoef).flatten().all(|v| v.is_finite()) {
            return Err(XynrError::InvalidParameter {
                field: "plan.duration".into(),
                message: format!(
                    "the boundary conditions over {duration} s give a polynomial that overflows f64; use a longer duration or boundary states of physical size"
                ),
            });
        }
        Ok(Plan { n, duration, coef, sigma, dcoef })
    }

    /// Number of passive links.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Duration T (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }
    /// Branch signs σ_i of the LRAP accelerations along the plan.
    pub fn sigma(&self) -> &[f64] {
        &self.sigma
    }
    /// Polynomial coefficients in λ for axis 0 (x) or 1 (y).
    pub fn coefficients(&self, axis: usize) -> &[f64] {
        &self.coef[axis]
    }

    /// CP_n derivatives of orders 0..=2n+2 at time t (clamped to [0, T]); Horner per order.
    pub fn jet_at(&self, t: f64, cx: &mut [f64], cy: &mut [f64]) {
        let lam = (t / self.duration).clamp(0.0, 1.0);
        let deg = self.coef[0].len();
        let orders = cx.len().min(cy.len()).min(2 * self.n + 3);
        for (axis, out) in [cx, cy].into_iter().enumerate() {
            for (k, (o, row)) in out.iter_mut().zip(self.dcoef[axis].chunks_exact(deg)).enumerate().take(orders) {
                // row k holds deg − k live coefficients
                *o = row[..deg - k].iter().rev().fold(0.0, |acc, &c| acc * lam + c);
            }
        }
    }

    /// The open-loop input u(t) of Eq. (40): CP_n^[2n+2](t).
    pub fn u_at(&self, t: f64) -> [f64; 2] {
        let k = 2 * self.n + 3;
        let mut cx = [0.0; 32];
        let mut cy = [0.0; 32];
        self.jet_at(t, &mut cx[..k], &mut cy[..k]);
        [cx[k - 1], cy[k - 1]]
    }

    /// Nominal state, controller states and LRAP accelerations at time t (flat map of the plan).
    pub fn reference_at(&self, maps: &mut dyn FlatMaps, t: f64, out: &mut FlatOutput) -> Result<()> {
        let k = 2 * self.n + 3;
        let mut cx = [0.0; 32];
        let mut cy = [0.0; 32];
        self.jet_at(t, &mut cx[..k], &mut cy[..k]);
        maps.flat_map_into(&self.sigma, &cx[..k], &cy[..k], out)
    }

    /// Checks the whole trajectory: no ζ_i^(0) reaches zero (any i, MATH.md fact 3) and no two
    /// adjacent links become orthogonal. Sign changes and near-zero dips found by sampling are
    /// bracketed and refined by bisection to 1e-10 s, so the reported time is the first zero.
    pub fn check_feasible(&self, maps: &mut Generic) -> Result<Feasibility> {
        let n = self.n;
        let samples = ((self.duration * 400.0) as usize).clamp(2000, 200_000);
        let mut out = FlatOutput::new(n);
        let mut prev = FlatOutput::new(n);
        let mut min_lrap = vec![(f64::INFINITY, 0.0); n];
        let mut min_cos = vec![(f64::INFINITY, 0.0); n.saturating_sub(1)];
        let dt = self.duration / samples as f64;
        for s in 0..=samples {
            let t = s as f64 * dt;
            if let Err(e) = self.reference_at(maps, t, &mut out) {
                return Err(self.singular_from(e, t));
            }
            if s > 0 {
                // A_i = ζ_i e_i reverses direction across a zero of ζ_i; the flat map's fixed
                // branch hides the sign, so compare directions of consecutive samples.
                // Outermost link first: once ζ_n^(0) nears zero the inner links are undefined.
                for i in (0..n).rev() {
                    let dot = (out.q[2 + i] - prev.q[2 + i]).cos();
                    if dot < 0.0 {
                        let time = self.bisect_lrap(maps, i, t - dt, t)?;
                        return Err(self.lrap_error(i, time));
                    }
                }
                for i in 0..n.saturating_sub(1) {
                    let c0 = (prev.q[2 + i] - prev.q[3 + i]).cos();
                    let c1 = (out.q[2 + i] - out.q[3 + i]).cos();
                    if c0 * c1 <= 0.0 {
                        let sign = c0.signum();
                        let time = self.bisect(maps, t - dt, t, |o, _| sign * (o.q[2 + i] - o.q[3 + i]).cos(), 0.0);
                        return Err(XynrError::PlanSingular {
                            quantity: "cos(theta_i - theta_{i+1}) (adjacent links orthogonal)",
                            link: i + 1,
                            time,
                            value: 0.0,
                            hint: "a longer duration or different boundary zeta changes how fast the links fold".into(),
                        });
                    }
                }
            }
            for i in 0..n {
                if out.lrap[i].abs() < min_lrap[i].0 {
                    min_lrap[i] = (out.lrap[i].abs(), t);
                }
            }
            for (i, mc) in min_cos.iter_mut().enumerate() {
                let c = (out.q[2 + i] - out.q[3 + i]).cos().abs();
                if c < mc.0 {
                    *mc = (c, t);
                }
            }
            std::mem::swap(&mut out, &mut prev);
        }
        Ok(Feasibility { min_lrap, min_cos, samples })
    }

    /// Bisects [lo, hi] for the first time the scalar `f(reference, arg)` turns non-positive.
    /// A flat-map error inside the bracket (exactly at the singularity) counts as non-positive.
    fn bisect(&self, maps: &mut Generic, mut lo: f64, mut hi: f64, f: impl Fn(&FlatOutput, f64) -> f64, arg: f64) -> f64 {
        let mut out = FlatOutput::new(self.n);
        while hi - lo > 1e-10 {
            let mid = 0.5 * (lo + hi);
            let v = match self.reference_at(maps, mid, &mut out) {
                Ok(()) => f(&out, arg),
                Err(_) => 0.0,
            };
            if v > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// First zero of ζ_i^(0) in [lo, hi]: the physical vector A_i reverses there, so bisect on
    /// A_i(t) · A_i(lo), computed from the links outside i only.
    fn bisect_lrap(&self, maps: &mut Generic, i: usize, mut lo: f64, mut hi: f64) -> Result<f64> {
        let k = 2 * self.n + 3;
        let (mut cx, mut cy) = ([0.0; 32], [0.0; 32]);
        let mut a_at = |t: f64, maps: &mut Generic| -> Option<[f64; 2]> {
            self.jet_at(t, &mut cx[..k], &mut cy[..k]);
            maps.lrap_vector(&self.sigma, &cx[..k], &cy[..k], i).ok()
        };
        let a0 = a_at(lo, maps).ok_or(XynrError::Overflow { what: "LRAP bracket" })?;
        while hi - lo > 1e-10 {
            let mid = 0.5 * (lo + hi);
            let v = match a_at(mid, maps) {
                Some(a) => a[0] * a0[0] + a[1] * a0[1],
                None => 0.0,
            };
            if v > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    fn lrap_error(&self, i: usize, time: f64) -> XynrError {
        XynrError::PlanSingular {
            quantity: "LRAP acceleration zeta^(0)",
            link: i + 1,
            time,
            value: 0.0,
            hint: "use a larger |zeta_n^(0)| at the ends (same sign at both), or a longer duration".into(),
        }
    }

    fn singular_from(&self, e: XynrError, time: f64) -> XynrError {
        match e {
            XynrError::LrapSingular { link, value } => XynrError::PlanSingular {
                quantity: "LRAP acceleration zeta^(0)",
                link,
                time,
                value,
                hint: "use a larger |zeta_n^(0)| at the ends (same sign at both), or a longer duration".into(),
            },
            other => other,
        }
    }
}

/// Gains w_0..w_{K−1} of s^K + Σ w_j s^j = Π (s − p_i) for real poles (Eqs. 41, 42).
pub fn gains_from_poles(poles: &[f64], k: usize) -> Result<Vec<f64>> {
    let poles: Vec<f64> = match poles.len() {
        1 => vec![poles[0]; k],
        m if m == k => poles.to_vec(),
        m => {
            return Err(XynrError::InvalidParameter {
                field: "track.poles".into(),
                message: format!("give one pole for all {k} or exactly {k} poles, got {m}"),
            })
        }
    };
    for (i, &p) in poles.iter().enumerate() {
        if !(p.is_finite() && p < 0.0) {
            return Err(XynrError::InvalidParameter {
                field: format!("track.poles[{i}]"),
                message: format!("must be strictly negative (left half-plane) for a stable tracking law, got {p}"),
            });
        }
    }
    // Multiply out Π (s − p): coefficients low to high, leading 1.
    let mut c = vec![1.0];
    for &p in &poles {
        let mut next = vec![0.0; c.len() + 1];
        for (j, &cj) in c.iter().enumerate() {
            next[j + 1] += cj;
            next[j] -= p * cj;
        }
        c = next;
    }
    c.truncate(k);
    if !c.iter().all(|v| v.is_finite()) {
        return Err(XynrError::InvalidParameter {
            field: "track.poles".into(),
            message: "the gains overflow (the product of the poles exceeds f64); use poles of moderate magnitude".into(),
        });
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The interpolant takes the given Taylor coefficients at λ = 0 and λ = 1, for every K the
    /// planner uses (n = 1..6 gives K = 2n + 2 = 4..14).
    #[test]
    fn hermite_meets_both_end_conditions() {
        for k_len in 4..=14 {
            let t0: Vec<f64> = (0..k_len).map(|k| (0.7 * k as f64).sin()).collect();
            let t1: Vec<f64> = (0..k_len).map(|k| 1.0 + (1.3 * k as f64).cos()).collect();
            let c = hermite(&t0, &t1).unwrap();
            assert_eq!(c.len(), 2 * k_len);
            assert_eq!(&c[..k_len], &t0[..]);
            for (k, want) in t1.iter().enumerate() {
                // Taylor coefficient k at λ = 1: Σ_j C(j, k) c_j. The upper coefficients grow
                // large and cancel, so the check itself rounds at about ε Σ_j |C(j, k) c_j|:
                // that sum sets the tolerance.
                let got: f64 = (k..2 * k_len).map(|j| binom(j, k) * c[j]).sum();
                let scale: f64 = (k..2 * k_len).map(|j| (binom(j, k) * c[j]).abs()).sum();
                assert_relative_eq!(got, *want, epsilon = 64.0 * f64::EPSILON * scale, max_relative = 0.0);
            }
        }
    }
}
