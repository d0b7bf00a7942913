//! The optimiser's family along a given path: the path P(s) stays fixed and the free
//! coefficients move only the timing law, s(λ) = s₀(λ) + Σ c_i ψ_i(λ), with s₀ the lowest-degree
//! law of the split (`plan::path`) and ψ_i = λ^K (1−λ)^K B_i^(extra−1)(λ), K = 2n + 2, which
//! vanish to order K at both ends, so every member keeps the boundary states. The members are
//! the plans P(s(t)): CP_n's jet is the composition of a fixed polynomial with the jet of s,
//! nonlinear in c, and the measure forms it in whatever scalar it runs in (dual numbers give
//! the exact gradients through the composition).

use crate::error::{InputError, Result};
use crate::maps::jet::Scalar;
use crate::plan::path::{compose_checked, PathPlan, MAX_PATH_PLAN_DEGREE};
use crate::plan::planner::{bernstein_elevate, bernstein_mul, binom, Dd, Plan};
use std::sync::Arc;

/// The timing laws of one path plan with `extra` free coefficients.
#[derive(Debug, Clone)]
pub(crate) struct TimingLaws {
    /// The path plan of the lowest-degree law (c = 0): duration, origin and branch signs.
    like: Plan,
    /// P's Bézier control points relative to the start's CP_n.
    path: Vec<[f64; 2]>,
    /// P's monomial coefficients in s, absolute (the constant term carries the origin).
    mono: Arc<Vec<[f64; 2]>>,
    /// s₀ raised to the members' degree, unrounded.
    base: Vec<Dd>,
    /// The free directions ψ_i (Bernstein, the members' degree), each scaled to peak 1.
    dirs: Vec<Vec<f64>>,
}

impl TimingLaws {
    /// The laws of `pp` with `extra` free coefficients, the base law and the directions as
    /// x-axis plans (the measure reads their jets in t), refused naming `plan.optimize.extra`
    /// when the composed members would exceed [`MAX_PATH_PLAN_DEGREE`].
    pub(crate) fn new(pp: &PathPlan, extra: usize) -> Result<(TimingLaws, Plan, Vec<Plan>)> {
        let like = &pp.plan;
        let (deg_p, deg_s) = (pp.relative.len() - 1, pp.timing_exact.len() - 1 + extra);
        if deg_p * deg_s > MAX_PATH_PLAN_DEGREE {
            return Err(InputError::InvalidParameter {
                field: "plan.optimize.extra".into(),
                message: format!(
                    "along this path (degree {deg_p}) a timing law of degree {deg_s} gives plans of degree {} > {MAX_PATH_PLAN_DEGREE}, more than the planner accepts; lower extra to at most {}",
                    deg_p * deg_s,
                    (MAX_PATH_PLAN_DEGREE / deg_p.max(1)).saturating_sub(pp.timing_exact.len() - 1)
                ),
            }
            .into());
        }
        let k_len = 2 * like.n() + 2;
        let base = bernstein_elevate(&pp.timing_exact, extra);
        let mut w = vec![Dd::ZERO; 2 * k_len + 1];
        w[k_len] = Dd::from(1.0 / binom(2 * k_len, k_len));
        let dirs: Vec<Vec<f64>> = (0..extra)
            .map(|i| {
                let mut q = vec![Dd::ZERO; extra];
                q[i] = Dd::from(1.0);
                let p: Vec<f64> = bernstein_mul(&w, &q).iter().map(|v| v.to_f64()).collect();
                let peak = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                p.iter().map(|v| v / peak).collect()
            })
            .collect();
        let zeros = vec![0.0; base.len()];
        let base_f: Vec<f64> = base.iter().map(|v| v.to_f64()).collect();
        let base_plan = like.with_control_points([base_f, zeros.clone()])?;
        let dir_plans = dirs
            .iter()
            .map(|d| like.with_control_points([d.clone(), zeros.clone()]))
            .collect::<Result<Vec<_>>>()?;
        let origin = like.origin();
        let mut mono = monomial(&pp.relative);
        mono[0] = [mono[0][0] + origin[0], mono[0][1] + origin[1]];
        Ok((
            TimingLaws {
                like: like.clone(),
                path: pp.relative.clone(),
                mono: Arc::new(mono),
                base,
                dirs,
            },
            base_plan,
            dir_plans,
        ))
    }

    /// P's monomial coefficients (absolute), which each node of the family carries.
    pub(crate) fn mono(&self) -> &Arc<Vec<[f64; 2]>> {
        &self.mono
    }

    /// s(λ) of the member `c`, unrounded.
    pub(crate) fn timing(&self, c: &[f64]) -> Vec<Dd> {
        let mut s = self.base.clone();
        for (ci, d) in c.iter().zip(&self.dirs) {
            for (sk, dk) in s.iter_mut().zip(d) {
                *sk = sk.add(Dd::from(ci * dk));
            }
        }
        s
    }

    /// The member `c` as a plan: P(s(t)) composed exactly, refused naming `plan.optimize` when
    /// its law runs backwards along the path.
    pub(crate) fn plan(&self, c: &[f64]) -> Result<Plan> {
        compose_checked(&self.like, &self.path, &self.timing(c), "plan.optimize")
    }
}

/// Monomial coefficients a_m of the Bézier curve with control points `b`:
/// a_m = C(D, m) Σ_{i ≤ m} (−1)^(m−i) C(m, i) b_i.
fn monomial(b: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let d = b.len() - 1;
    (0..=d)
        .map(|m| {
            let mut a = [0.0; 2];
            for (i, bi) in b.iter().enumerate().take(m + 1) {
                let w = binom(d, m) * binom(m, i) * if (m - i) % 2 == 0 { 1.0 } else { -1.0 };
                a[0] += w * bi[0];
                a[1] += w * bi[1];
            }
            a
        })
        .collect()
}

/// CP_n's derivatives `cx`, `cy` (orders 0..len) of P(s(t)) from s's derivatives `s` (same
/// orders), P given by its monomial coefficients `mono`: Horner in truncated Taylor series,
/// R ← R·σ + a_m with σ s's Taylor series, so it runs in any scalar (dual numbers carry the
/// derivative through the composition). `sig` and `tmp` are scratch of the same length.
pub(crate) fn compose_jet<T: Scalar>(
    mono: &[[f64; 2]],
    s: &[T],
    cx: &mut [T],
    cy: &mut [T],
    sig: &mut [T],
    tmp: &mut [T],
) {
    let len = cx.len();
    let mut fact = 1.0;
    for k in 0..len {
        if k > 0 {
            fact *= k as f64;
        }
        sig[k] = s[k] * (1.0 / fact);
    }
    let d = mono.len() - 1;
    for (axis, out) in [cx, cy].into_iter().enumerate() {
        out.iter_mut().for_each(|v| *v = T::zero());
        out[0] = <T as From<f64>>::from(mono[d][axis]);
        for m in (0..d).rev() {
            for k in 0..len {
                let mut acc = T::zero();
                for j in 0..=k {
                    acc += out[j] * sig[k - j];
                }
                tmp[k] = acc;
            }
            tmp[0] += mono[m][axis];
            out.copy_from_slice(&tmp[..len]);
        }
        let mut fact = 1.0;
        for (k, v) in out.iter_mut().enumerate() {
            if k > 0 {
                fact *= k as f64;
            }
            *v *= fact;
        }
    }
}

/// The path plan of the member `c` of `pp`'s timing laws with `extra` free coefficients, whose
/// composed plan `plan` the optimiser returned: the same path, the member's timing law.
pub(crate) fn member_path_plan(pp: &PathPlan, extra: usize, c: &[f64], plan: Plan) -> Result<PathPlan> {
    let (laws, ..) = TimingLaws::new(pp, extra)?;
    let timing = laws.timing(c);
    Ok(PathPlan {
        plan,
        path: pp.path.clone(),
        timing: timing.iter().map(|v| v.to_f64()).collect(),
        first_order: pp.first_order,
        relative: pp.relative.clone(),
        timing_exact: timing,
    })
}
