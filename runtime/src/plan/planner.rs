//! Rest-to-rest and general planning: the degree 4(n+1)−1 polynomial for CP_n (Eq. 40) and its
//! feasibility along the whole trajectory (every LRAP acceleration, every adjacent link pair).

use crate::error::{InputError, MapError, PlanError};
use crate::error::{Result, XynrError};
use crate::maps::generic::Generic;
use crate::maps::FlatMaps;
use crate::maps::{state_jet_len, state_len, FlatOutput};
use crate::model::state::Layout;
use crate::validate::check_input;

/// A via point: CP_n passes through `cp` at time `t` (s), with velocity `velocity` when given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Via {
    pub t: f64,
    pub cp: [f64; 2],
    pub velocity: Option<[f64; 2]>,
}

/// A planned flat-output trajectory: one polynomial per axis in normalised time λ = t/T, held
/// as Bernstein (Bézier) control points of CP_n − origin.
///
/// Why Bernstein: the monomial coefficients of the degree 4n+3 Hermite polynomial cancel
/// catastrophically (start/goal missed by 8e-9 at n = 5, and the plan useless at n = 12). The
/// Bernstein control points follow from the boundary jets by closed formulas with no linear
/// solve, the derivative control points are forward differences (done in double-double so the
/// 2^k growth of rounding does not appear), and evaluation in the Bernstein basis is optimally
/// conditioned among non-negative bases.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    n: usize,
    duration: f64,
    /// CP_n at t = 0: control points are relative to it, so differences cancel no offset.
    origin: [f64; 2],
    /// Bernstein control points in λ of CP_n − origin, per axis (degree = len − 1).
    ctrl: [Vec<f64>; 2],
    /// Branch signs of ζ_i^(0) taken from the start state.
    sigma: Vec<f64>,
    /// Per axis and derivative order k = 0..=2n+2: Bernstein coefficients (degree d − k) of
    /// d^k/dt^k, pre-multiplied by the binomials C(d − k, i) for the O(d) evaluation in
    /// `bernstein_eval`. Flat, row k at k·(d+1), zero-padded.
    dctrl: [Vec<f64>; 2],
    vias: Vec<Via>,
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

/// Double-double number hi + lo (|lo| ≤ ulp(hi)/2): enough to form forward differences of
/// order 2n+2 without the 2^k growth of double rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Dd {
    hi: f64,
    lo: f64,
}

impl Dd {
    pub(crate) const ZERO: Dd = Dd { hi: 0.0, lo: 0.0 };
    pub(crate) fn from(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }
    pub(crate) fn two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        let bb = s - a;
        Dd {
            hi: s,
            lo: (a - (s - bb)) + (b - bb),
        }
    }
    pub(crate) fn add(self, o: Dd) -> Dd {
        let s = Dd::two_sum(self.hi, o.hi);
        let t = Dd::two_sum(self.lo, o.lo);
        let v = Dd::two_sum(s.hi, s.lo + t.hi);
        Dd::two_sum(v.hi, v.lo + t.lo)
    }
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
    pub(crate) fn sub(self, o: Dd) -> Dd {
        self.add(o.neg())
    }
    pub(crate) fn mul_f(self, b: f64) -> Dd {
        let p = self.hi * b;
        let e = self.hi.mul_add(b, -p);
        Dd::two_sum(p, e + self.lo * b)
    }
    fn div_f(self, b: f64) -> Dd {
        let q1 = self.hi / b;
        // remainder self − q1·b, exact product through fma
        let p = q1 * b;
        let e = q1.mul_add(b, -p);
        let r = (self.hi - p - e + self.lo) / b;
        Dd::two_sum(q1, r)
    }
    pub(crate) fn to_f64(self) -> f64 {
        self.hi + self.lo
    }
}

pub(crate) fn binom(j: usize, k: usize) -> f64 {
    let mut c = 1.0;
    for i in 0..k {
        c = c * (j - i) as f64 / (i + 1) as f64;
    }
    c.round()
}

/// p(λ) = Σ c_i λ^i (1−λ)^(d−i), where `c` already holds C(d, i)·b_i (the Volk–Schumaker form
/// of a Bernstein polynomial): Horner in λ/(1−λ) for λ ≤ 1/2 and in (1−λ)/λ above, so the ratio
/// never exceeds 1. Its rounding error is bounded like de Casteljau's, at O(d) instead of O(d²).
/// At λ = 0 and λ = 1 it returns the end control point exactly. The reference form of
/// `jet_kernel`, which inlines it; the tests check it against the direct sum.
#[cfg(test)]
fn bernstein_eval(c: &[f64], lam: f64) -> f64 {
    let d = match c.len() {
        0 => return 0.0,
        1 => return c[0],
        len => len - 1,
    };
    if lam <= 0.5 {
        let mu = 1.0 - lam;
        let s = lam / mu;
        let acc = c[..d].iter().rev().fold(c[d], |acc, &ci| acc * s + ci);
        acc * mu.powi(d as i32)
    } else {
        let s = (1.0 - lam) / lam;
        let acc = c[1..].iter().fold(c[0], |acc, &ci| acc * s + ci);
        acc * lam.powi(d as i32)
    }
}

/// The jet of [`Plan::jet_at`] for degree `d` and `orders` derivative orders: the Volk–Schumaker
/// form of `bernstein_eval`, inlined, with the ratio and the powers of the larger weight shared
/// by every order and both axes. Always inlined, so that constant `d` and `orders` unroll it.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn jet_kernel(
    dctrl: &[Vec<f64>; 2],
    origin: [f64; 2],
    duration: f64,
    d: usize,
    orders: usize,
    t: f64,
    cx: &mut [f64],
    cy: &mut [f64],
) {
    let lam = (t / duration).clamp(0.0, 1.0);
    let lam = if lam.is_nan() { 0.0 } else { lam };
    let stride = d + 1;
    let upper = lam > 0.5;
    let (w, ratio) = if upper {
        (lam, (1.0 - lam) / lam)
    } else {
        (1.0 - lam, lam / (1.0 - lam))
    };
    let live = orders.min(d + 1);
    // w^(d − k) for the highest live order, then one multiplication per lower order
    let top = w.powi((d + 1 - live) as i32);
    for (axis, out) in [cx, cy].into_iter().enumerate() {
        let out = &mut out[..orders];
        let rows = &dctrl[axis][..orders.min(d + 1) * stride];
        let mut pw = top;
        for k in (0..orders).rev() {
            if k > d {
                out[k] = 0.0;
                continue;
            }
            let row = &rows[k * stride..k * stride + d - k + 1];
            let acc = if upper {
                row[1..].iter().fold(row[0], |acc, &c| acc * ratio + c)
            } else {
                row[..d - k].iter().rev().fold(row[d - k], |acc, &c| acc * ratio + c)
            };
            out[k] = acc * pw;
            pw *= w;
        }
        if orders > 0 {
            out[0] += origin[axis];
        }
    }
}

/// Two-point Hermite interpolation in λ ∈ [0, 1]: Bernstein control points (degree 2K−1) of the
/// polynomial with Taylor coefficients `t0` at λ = 0 and `t1` at λ = 1 (K each). With
/// d = 2K−1, p^(k)(0) = d!/(d−k)! Δ^k b_0, so b_i = Σ_{j≤i} C(i,j)/C(d,j) t0_j for i < K, and the
/// mirror image from λ = 1: closed formulas, no linear system.
pub(crate) fn hermite_bernstein(t0: &[Dd], t1: &[Dd]) -> Vec<Dd> {
    let k_len = t0.len();
    let d = 2 * k_len - 1;
    let mut b = vec![Dd::ZERO; d + 1];
    for i in 0..k_len {
        let (mut lo, mut hi) = (Dd::ZERO, Dd::ZERO);
        for j in 0..=i {
            // C(i,j)/C(d,j): both integers, exact in f64 while d ≤ 56
            let (ci, cd) = (binom(i, j), binom(d, j));
            lo = lo.add(t0[j].mul_f(ci).div_f(cd));
            let term = t1[j].mul_f(ci).div_f(cd);
            hi = if j % 2 == 0 { hi.add(term) } else { hi.sub(term) };
        }
        b[i] = lo;
        b[d - i] = hi;
    }
    b
}

/// Bernstein coefficients of f·g from those of f (degree a) and g (degree b).
pub(crate) fn bernstein_mul(f: &[Dd], g: &[Dd]) -> Vec<Dd> {
    let (a, b) = (f.len() - 1, g.len() - 1);
    let mut out = vec![Dd::ZERO; a + b + 1];
    for (i, fi) in f.iter().enumerate() {
        for (j, gj) in g.iter().enumerate() {
            let w = binom(a, i) * binom(b, j);
            // g's coefficients are plain doubles here (the linear factors λ − z)
            out[i + j] = out[i + j].add(fi.mul_f(gj.to_f64()).mul_f(w).div_f(binom(a + b, i + j)));
        }
    }
    out
}

/// Degree elevation of a Bernstein polynomial by `by` degrees (convex combinations: stable).
pub(crate) fn bernstein_elevate(c: &[Dd], by: usize) -> Vec<Dd> {
    let mut c = c.to_vec();
    for _ in 0..by {
        let d = c.len() - 1;
        let mut e = vec![Dd::ZERO; d + 2];
        e[0] = c[0];
        e[d + 1] = c[d];
        for i in 1..=d {
            let w = i as f64 / (d + 1) as f64;
            e[i] = c[i - 1].mul_f(w).add(c[i].mul_f(1.0 - w));
        }
        c = e;
    }
    c
}

/// Value and λ-derivative of a Bernstein polynomial at λ (plain de Casteljau, used only while
/// building via-point corrections).
fn bernstein_value_slope(c: &[Dd], lam: f64) -> (f64, f64) {
    let mut b: Vec<f64> = c.iter().map(|v| v.to_f64()).collect();
    let d = b.len() - 1;
    if d == 0 {
        return (b[0], 0.0);
    }
    for r in 1..d {
        for i in 0..=d - r {
            b[i] = b[i] * (1.0 - lam) + b[i + 1] * lam;
        }
    }
    let slope = d as f64 * (b[1] - b[0]);
    (b[0] * (1.0 - lam) + b[1] * lam, slope)
}

/// Adds to `p` (Bernstein, degree 2K−1) the correction w(λ)·q(λ), w = λ^K (1−λ)^K, that makes
/// the polynomial pass through every via point (and match its velocity when given) without
/// touching the K boundary conditions at either end. q is the (confluent) Hermite interpolant of
/// the residuals divided by w, built in Newton form and converted to Bernstein form.
fn add_vias(p: Vec<Dd>, k_len: usize, nodes: &[(f64, f64, Option<f64>)]) -> Vec<Dd> {
    // nodes: (λ_j, value target relative to origin, λ-slope target)
    let mut z: Vec<f64> = Vec::new();
    let mut vals: Vec<(f64, Option<f64>)> = Vec::new();
    let kf = k_len as f64;
    for &(lam, target, slope) in nodes {
        let (v, dv) = bernstein_value_slope(&p, lam);
        let w = (lam * (1.0 - lam)).powi(k_len as i32);
        let r = (target - v) / w;
        // (w q)' = w' q + w q' with w'/w = K (1 − 2λ)/(λ(1 − λ))
        let rs = slope.map(|s| (s - dv) / w - r * kf * (1.0 - 2.0 * lam) / (lam * (1.0 - lam)));
        vals.push((r, rs));
        z.push(lam);
        if rs.is_some() {
            z.push(lam);
        }
    }
    let m = z.len();
    if m == 0 {
        return p;
    }
    // confluent divided differences: table[i] starts as the value at z_i
    let mut nodes_vals: Vec<f64> = Vec::new();
    let mut slopes: Vec<Option<f64>> = Vec::new();
    for &(r, rs) in &vals {
        nodes_vals.push(r);
        slopes.push(None);
        if let Some(s) = rs {
            nodes_vals.push(r);
            slopes.push(Some(s));
        }
    }
    let mut dd = nodes_vals.clone();
    let mut coef = vec![dd[0]];
    for level in 1..m {
        for i in (level..m).rev() {
            let h = z[i] - z[i - level];
            dd[i] = if h == 0.0 {
                slopes[i].unwrap_or(0.0)
            } else {
                (dd[i] - dd[i - 1]) / h
            };
        }
        coef.push(dd[level]);
    }
    // Newton form → Bernstein: accumulate basis products Π (λ − z_j), each degree-elevated to m − 1
    let mut q = vec![Dd::ZERO; m];
    let mut basis = vec![Dd::from(1.0)];
    for (k, &a) in coef.iter().enumerate() {
        let up = bernstein_elevate(&basis, m - 1 - (basis.len() - 1));
        for (qi, bi) in q.iter_mut().zip(&up) {
            *qi = qi.add(bi.mul_f(a));
        }
        if k + 1 < m {
            basis = bernstein_mul(&basis, &[Dd::from(-z[k]), Dd::from(1.0 - z[k])]);
        }
    }
    // w·q in degree m − 1 + 2K: w = B^{2K}_K / C(2K, K)
    let deg = m - 1 + 2 * k_len;
    let mut out = bernstein_elevate(&p, m);
    for (i, qi) in q.iter().enumerate() {
        let c = binom(m - 1, i) / binom(deg, i + k_len);
        out[i + k_len] = out[i + k_len].add(qi.mul_f(c));
    }
    let _ = deg;
    out
}

/// The rows of [`Plan::dctrl`]: for k = 0..orders, the Bernstein coefficients of d^k/dt^k of the
/// polynomial with control points `b` over `duration`, times C(d − k, i), zero-padded to d + 1.
fn derivative_rows(b: &[Dd], orders: usize, duration: f64) -> Vec<f64> {
    let d = b.len() - 1;
    let mut rows = vec![0.0; orders * (d + 1)];
    let mut diff = b.to_vec();
    let mut fac = 1.0;
    for k in 0..orders.min(d + 1) {
        if k > 0 {
            // Δ^k b, and the factor d!/(d−k)!/T^k
            for i in 0..=d - k {
                diff[i] = diff[i + 1].sub(diff[i]);
            }
            fac *= (d - k + 1) as f64 / duration;
        }
        for i in 0..=d - k {
            rows[k * (d + 1) + i] = diff[i].mul_f(fac).to_f64() * binom(d - k, i);
        }
    }
    rows
}

impl Plan {
    /// The same boundary conditions, vias, origin and branch signs with other control points
    /// (any degree): how the optimiser turns a member of its plan family into a plan.
    pub(crate) fn with_control_points(&self, ctrl: [Vec<f64>; 2]) -> Result<Plan> {
        let orders = 2 * self.n + 3;
        let dctrl = [0, 1].map(|a| {
            let b: Vec<Dd> = ctrl[a].iter().map(|&v| Dd::from(v)).collect();
            derivative_rows(&b, orders, self.duration)
        });
        if !ctrl.iter().chain(&dctrl).flatten().all(|v| v.is_finite()) {
            return Err(MapError::Overflow {
                what: "optimised plan coefficients",
            }
            .into());
        }
        Ok(Plan {
            ctrl,
            dctrl,
            ..self.clone()
        })
    }

    /// Like [`Plan::with_control_points`], from control points held in double-double (the
    /// composition P(s(t)) of a path and its timing law): the derivative rows are formed from
    /// them before they are rounded, as [`Plan::with_vias`] does.
    pub(crate) fn with_exact_control_points(&self, ctrl: [Vec<Dd>; 2]) -> Result<Plan> {
        let orders = 2 * self.n + 3;
        let dctrl = [0, 1].map(|a| derivative_rows(&ctrl[a], orders, self.duration));
        let ctrl = [0, 1].map(|a| ctrl[a].iter().map(|v| v.to_f64()).collect::<Vec<f64>>());
        if !ctrl.iter().chain(&dctrl).flatten().all(|v| v.is_finite()) {
            return Err(MapError::Overflow {
                what: "path plan coefficients",
            }
            .into());
        }
        Ok(Plan {
            ctrl,
            dctrl,
            ..self.clone()
        })
    }

    /// This plan's control points per axis raised by `by` degrees (the same polynomial), and the
    /// `by` free directions of its family: Bernstein control points (degree d + by) of
    /// λ^K (1−λ)^K · v(λ) · B_i^{by−1}(λ), K = 2n + 2, v vanishing at every via time (doubly
    /// where a velocity is given), each scaled so that its largest control point is 1. Every
    /// direction vanishes to order K at both ends and at the vias, so adding any combination
    /// keeps every boundary condition and via point.
    pub(crate) fn free_directions(&self, by: usize) -> ([Vec<f64>; 2], Vec<Vec<f64>>) {
        let k_len = 2 * self.n + 2;
        let elevated = [0, 1].map(|a| {
            let b: Vec<Dd> = self.ctrl[a].iter().map(|&v| Dd::from(v)).collect();
            bernstein_elevate(&b, by)
                .iter()
                .map(|v| v.to_f64())
                .collect::<Vec<f64>>()
        });
        // w = λ^K (1−λ)^K = B^{2K}_K / C(2K, K)
        let mut wv = vec![Dd::ZERO; 2 * k_len + 1];
        wv[k_len] = Dd::from(1.0 / binom(2 * k_len, k_len));
        for v in &self.vias {
            let z = v.t / self.duration;
            for _ in 0..if v.velocity.is_some() { 2 } else { 1 } {
                wv = bernstein_mul(&wv, &[Dd::from(-z), Dd::from(1.0 - z)]);
            }
        }
        let dirs = (0..by)
            .map(|i| {
                let mut q = vec![Dd::ZERO; by];
                q[i] = Dd::from(1.0);
                let p: Vec<f64> = bernstein_mul(&wv, &q).iter().map(|v| v.to_f64()).collect();
                let peak = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                p.iter().map(|v| v / peak).collect()
            })
            .collect();
        (elevated, dirs)
    }

    /// Plans CP_n from `start` to `goal` (extended states) in `duration` seconds. The boundary
    /// CP_n derivatives up to 2n+1 come from the reverse map (Eqs. 22, 26, 28).
    pub fn new(maps: &mut Generic, start: &[f64], goal: &[f64], duration: f64) -> Result<Plan> {
        Plan::with_vias(maps, start, goal, duration, &[])
    }

    /// Like [`Plan::new`], through via points (time, CP_n position, optional velocity). The plan
    /// stays one polynomial, of degree 4n+3 plus one per via condition, so its jet is continuous
    /// to every order at the via points.
    pub fn with_vias(maps: &mut Generic, start: &[f64], goal: &[f64], duration: f64, vias: &[Via]) -> Result<Plan> {
        let n = maps.n();
        check_input("plan.start", n, start, state_len(n))?;
        check_input("plan.goal", n, goal, state_len(n))?;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(InputError::InvalidParameter {
                field: "plan.duration".into(),
                message: format!("must be a positive number of seconds, got {duration}"),
            }
            .into());
        }
        let mut prev_t = 0.0;
        for (j, v) in vias.iter().enumerate() {
            if !(v.t.is_finite() && v.t > prev_t && v.t < duration) {
                return Err(InputError::InvalidParameter {
                    field: format!("plan.via[{j}].t"),
                    message: format!(
                        "must lie strictly between the previous via time (or 0) = {prev_t} and plan.duration = {duration}, in increasing order; got {}",
                        v.t
                    ),
                }.into());
            }
            prev_t = v.t;
            let mut vals = vec![v.cp[0], v.cp[1]];
            vals.extend(v.velocity.into_iter().flatten());
            if !vals.iter().all(|x| x.is_finite()) {
                return Err(InputError::InvalidParameter {
                    field: format!("plan.via[{j}]"),
                    message: "cp and cp_velocity must be finite numbers".into(),
                }
                .into());
            }
        }
        let sigma: Vec<f64> = maps
            .lrap_of_state(start)?
            .iter()
            .map(|z| if *z < 0.0 { -1.0 } else { 1.0 })
            .collect();
        let goal_sigma: Vec<f64> = maps
            .lrap_of_state(goal)?
            .iter()
            .map(|z| if *z < 0.0 { -1.0 } else { 1.0 })
            .collect();
        for i in 0..n {
            if sigma[i] != goal_sigma[i] {
                return Err(PlanError::PlanSingular {
                    quantity: "LRAP acceleration zeta^(0)",
                    link: i + 1,
                    time: duration,
                    value: 0.0,
                    hint: "it has opposite signs at start and goal, so it must cross zero; choose boundary zeta of the same sign".into(),
                }.into());
            }
        }
        let (sx, sy) = maps.state_to_flat(start)?;
        let (gx, gy) = maps.state_to_flat(goal)?;
        let len = state_jet_len(n);
        let origin = [sx[0], sy[0]];
        let overflow = || {
            InputError::InvalidParameter {
            field: "plan.duration".into(),
            message: format!(
                "the boundary conditions over {duration} s give a polynomial that overflows f64; use a longer duration or boundary states of physical size"
            ),
        }.into()
        };
        let mut ctrl: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        let mut dctrl: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for (axis, (s, g)) in [(&sx, &gx), (&sy, &gy)].into_iter().enumerate() {
            // d^k/dt^k = T^-k d^k/dλ^k: Taylor coefficients in λ are T^k x^[k] / k!
            let mut scale = 1.0;
            let mut t0 = vec![Dd::ZERO; len];
            let mut t1 = vec![Dd::ZERO; len];
            for k in 0..len {
                if k > 0 {
                    scale *= duration / k as f64;
                    t0[k] = Dd::from(s[k]).mul_f(scale);
                    t1[k] = Dd::from(g[k]).mul_f(scale);
                } else {
                    // the goal relative to the origin, exactly
                    t1[0] = Dd::two_sum(g[0], -s[0]);
                }
            }
            let mut b = hermite_bernstein(&t0, &t1);
            let nodes: Vec<(f64, f64, Option<f64>)> = vias
                .iter()
                .map(|v| {
                    (
                        v.t / duration,
                        v.cp[axis] - origin[axis],
                        v.velocity.map(|vel| vel[axis] * duration),
                    )
                })
                .collect();
            b = add_vias(b, len, &nodes);
            ctrl[axis] = b.iter().map(|v| v.to_f64()).collect();
            dctrl[axis] = derivative_rows(&b, 2 * n + 3, duration);
        }
        if !ctrl.iter().chain(&dctrl).flatten().all(|v| v.is_finite()) {
            return Err(overflow());
        }
        Ok(Plan {
            n,
            duration,
            origin,
            ctrl,
            sigma,
            dctrl,
            vias: vias.to_vec(),
        })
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
    /// CP_n at t = 0; the control points are relative to it.
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }
    /// Bernstein control points in λ = t/T of CP_n − origin, for axis 0 (x) or 1 (y).
    pub fn control_points(&self, axis: usize) -> &[f64] {
        &self.ctrl[axis]
    }
    /// Polynomial degree in λ (4n+3 plus one per via condition).
    pub fn degree(&self) -> usize {
        self.ctrl[0].len() - 1
    }

    /// How many equal steps the feasibility and limit scans sample the plan at: 400 per second
    /// from 2000 up to 10 s, and for longer plans no more than 25 per degree of the polynomial
    /// (at least 4000). The plan is a polynomial in λ = t/T, so what it does between two samples
    /// depends on the spacing in λ, not in seconds: a 1000 s plan is a 10 s plan slowed down.
    /// Sampling it 400 times a second spent 200 000 flat maps of n = 40 (minutes) on detail
    /// that is not there. A polynomial of degree d changes sign at most d times, so 25 samples
    /// per degree leave 25 per possible sign change, and a sampled dip is refined by bisection.
    pub fn scan_samples(&self) -> usize {
        let per_second = (self.duration * 400.0) as usize;
        per_second.clamp(2000, (25 * self.degree()).max(4000))
    }
    /// The via points the plan passes through.
    pub fn vias(&self) -> &[Via] {
        &self.vias
    }

    /// The plan as the on-board tracker holds it (what `xynr export` writes): the coefficient
    /// rows of every derivative order 0..=2n+2 that [`Plan::jet_at`] evaluates, borrowed.
    pub fn plan_jet(&self) -> generated::PlanJet<'_> {
        generated::PlanJet {
            duration: self.duration,
            origin: self.origin,
            degree: self.degree(),
            orders: 2 * self.n + 3,
            rows: [&self.dctrl[0], &self.dctrl[1]],
        }
    }

    /// CP_n derivatives of orders 0..=2n+2 at time t (clamped to [0, T]).
    pub fn jet_at(&self, t: f64, cx: &mut [f64], cy: &mut [f64]) {
        let d = self.ctrl[0].len() - 1;
        let orders = cx.len().min(cy.len()).min(2 * self.n + 3);
        // The closed loop asks for the full jet of a plan without via points (degree 4n + 3,
        // 2n + 3 orders) at every integrator stage and row. With both sizes known at compile
        // time the folds below unroll completely (about half the instructions of the loops over
        // run-time lengths, the same operations in the same order, so bit for bit the same
        // result); any other size takes the general path.
        macro_rules! fixed {
            ($(($n:literal, $d:literal, $o:literal)),*) => {
                match (d, orders) {
                    $(($d, $o) => jet_kernel(&self.dctrl, self.origin, self.duration, $d, $o, t, cx, cy),)*
                    _ => jet_kernel(&self.dctrl, self.origin, self.duration, d, orders, t, cx, cy),
                }
            };
        }
        fixed!((1, 7, 5), (2, 11, 7), (3, 15, 9), (4, 19, 11), (5, 23, 13), (6, 27, 15))
    }

    /// The open-loop input u(t) of Eq. (40): CP_n^\[2n+2\](t).
    pub fn u_at(&self, t: f64) -> [f64; 2] {
        let k = 2 * self.n + 3;
        let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
        self.jet_at(t, &mut cx, &mut cy);
        [cx[k - 1], cy[k - 1]]
    }

    /// Nominal state, controller states and LRAP accelerations at time t (flat map of the plan).
    pub fn reference_at(&self, maps: &mut dyn FlatMaps, t: f64, out: &mut FlatOutput) -> Result<()> {
        let k = 2 * self.n + 3;
        let mut cx = vec![0.0; k];
        let mut cy = vec![0.0; k];
        self.jet_at(t, &mut cx, &mut cy);
        maps.flat_map_into(&self.sigma, &cx[..k], &cy[..k], out)
    }

    /// Checks the whole trajectory: no ζ_i^(0) reaches zero (any i: for n ≥ 3 Eq. (39) does not
    /// cover the inner links, docs/math.md) and no two adjacent links become orthogonal. Sign
    /// changes and near-zero dips found by sampling are bracketed and refined by bisection to
    /// 1e-10 s, so the reported time is the first zero.
    pub fn check_feasible(&self, maps: &mut Generic) -> Result<Feasibility> {
        let n = self.n;
        let samples = self.scan_samples();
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
                    let k = Layout::new(n).theta_at(i + 1);
                    let dot = (out.q[k] - prev.q[k]).cos();
                    if dot < 0.0 {
                        let time = self.bisect_lrap(maps, i, t - dt, t)?;
                        return Err(self.lrap_error(i, time));
                    }
                }
                for i in 0..n.saturating_sub(1) {
                    let k = Layout::new(n).theta_at(i + 1);
                    let c0 = (prev.q[k] - prev.q[k + 1]).cos();
                    let c1 = (out.q[k] - out.q[k + 1]).cos();
                    if c0 * c1 <= 0.0 {
                        let sign = c0.signum();
                        let time = self.bisect(maps, t - dt, t, |o, _| sign * (o.q[k] - o.q[k + 1]).cos(), 0.0);
                        return Err(PlanError::PlanSingular {
                            quantity: "cos(theta_i - theta_{i+1}) (adjacent links orthogonal)",
                            link: i + 1,
                            time,
                            value: 0.0,
                            hint: "a longer duration or different boundary zeta changes how fast the links fold".into(),
                        }
                        .into());
                    }
                }
            }
            for i in 0..n {
                if out.lrap[i].abs() < min_lrap[i].0 {
                    min_lrap[i] = (out.lrap[i].abs(), t);
                }
            }
            for (i, mc) in min_cos.iter_mut().enumerate() {
                let k = Layout::new(n).theta_at(i + 1);
                let c = (out.q[k] - out.q[k + 1]).cos().abs();
                if c < mc.0 {
                    *mc = (c, t);
                }
            }
            std::mem::swap(&mut out, &mut prev);
        }
        Ok(Feasibility {
            min_lrap,
            min_cos,
            samples,
        })
    }

    /// Bisects [lo, hi] for the first time the scalar `f(reference, arg)` turns non-positive.
    /// A flat-map error inside the bracket (exactly at the singularity) counts as non-positive.
    fn bisect(
        &self,
        maps: &mut Generic,
        mut lo: f64,
        mut hi: f64,
        f: impl Fn(&FlatOutput, f64) -> f64,
        arg: f64,
    ) -> f64 {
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
        let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
        let mut a_at = |t: f64, maps: &mut Generic| -> Option<[f64; 2]> {
            self.jet_at(t, &mut cx[..k], &mut cy[..k]);
            maps.lrap_vector(&self.sigma, &cx[..k], &cy[..k], i).ok()
        };
        let a0 = a_at(lo, maps).ok_or(MapError::Overflow { what: "LRAP bracket" })?;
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
        PlanError::PlanSingular {
            quantity: "LRAP acceleration zeta^(0)",
            link: i + 1,
            time,
            value: 0.0,
            hint: "use a larger |zeta_n^(0)| at the ends (same sign at both), or a longer duration".into(),
        }
        .into()
    }

    fn singular_from(&self, e: XynrError, time: f64) -> XynrError {
        singular_at(e, time)
    }
}

/// A singular LRAP acceleration met on the plan at `time`, as the plan error that names it and
/// says what to change; other errors pass through.
pub(crate) fn singular_at(e: XynrError, time: f64) -> XynrError {
    match e {
        XynrError::Map(MapError::LrapSingular { link, value }) => PlanError::PlanSingular {
            quantity: "LRAP acceleration zeta^(0)",
            link,
            time,
            value,
            hint: "use a larger |zeta_n^(0)| at the ends (same sign at both), or a longer duration".into(),
        }
        .into(),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot::{PassiveLink, Robot};

    /// The general path of the kernel, out of line so its sizes are never constants.
    #[inline(never)]
    fn general(plan: &Plan, t: f64, cx: &mut [f64], cy: &mut [f64]) {
        let d = std::hint::black_box(plan.ctrl[0].len() - 1);
        let orders = std::hint::black_box(cx.len().min(cy.len()).min(2 * plan.n + 3));
        jet_kernel(&plan.dctrl, plan.origin, plan.duration, d, orders, t, cx, cy)
    }

    /// The Horner form equals the direct sum Σ c_i λ^i (1−λ)^(d−i) on both halves, and returns
    /// the end control points exactly.
    #[test]
    fn bernstein_eval_is_the_direct_sum() {
        let c = [0.3, -1.2, 2.5, 0.7, -0.4, 1.9];
        let d = c.len() - 1;
        for lam in [0.0, 0.1, 0.37, 0.5, 0.63, 0.9, 1.0] {
            let direct: f64 = c
                .iter()
                .enumerate()
                .map(|(i, ci)| ci * f64::powi(lam, i as i32) * f64::powi(1.0 - lam, (d - i) as i32))
                .sum();
            approx::assert_relative_eq!(bernstein_eval(&c, lam), direct, epsilon = 1e-14, max_relative = 1e-13);
        }
        assert_eq!(bernstein_eval(&c, 0.0), c[0]);
        assert_eq!(bernstein_eval(&c, 1.0), c[d]);
    }

    fn rest(n: usize, x0: f64, theta: f64, zeta0: f64) -> Vec<f64> {
        let mut s = vec![0.0; 4 * n + 4];
        (s[0], s[1]) = (x0, 1.0);
        s[2..2 + n].iter_mut().for_each(|v| *v = theta);
        s[2 * n + 4] = zeta0;
        s
    }

    /// The unrolled sizes (n = 1..6 without via points) give bit for bit the general path's jet,
    /// on both sides of λ = 1/2, at the ends and for fewer orders than the full jet.
    #[test]
    fn the_unrolled_jet_is_the_general_one_bit_for_bit() {
        for n in 1..=7usize {
            let links = (0..n)
                .map(|i| PassiveLink {
                    mass: 1.0 + 0.1 * i as f64,
                    com: 0.15,
                    inertia: 0.0075,
                    spacing: None,
                })
                .collect();
            let robot = Robot::new(links, 9.81).unwrap();
            let mut maps = Generic::new(&robot).unwrap();
            let up = std::f64::consts::FRAC_PI_2;
            let plan = Plan::new(&mut maps, &rest(n, 1.0, up, 9.81), &rest(n, 1.3, up, 9.81), 10.0).unwrap();
            assert_eq!(plan.degree(), 4 * n + 3);
            let k = 2 * n + 3;
            for i in 0..=200 {
                let t = -0.5 + 11.0 * i as f64 / 200.0;
                for orders in [k, 3] {
                    let (mut cx, mut cy) = (vec![f64::NAN; orders], vec![f64::NAN; orders]);
                    let (mut gx, mut gy) = (vec![f64::NAN; orders], vec![f64::NAN; orders]);
                    plan.jet_at(t, &mut cx, &mut cy);
                    general(&plan, t, &mut gx, &mut gy);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        (bits(&cx), bits(&cy)),
                        (bits(&gx), bits(&gy)),
                        "n = {n}, t = {t}, orders {orders}"
                    );
                    assert!(cx.iter().chain(&cy).all(|v| v.is_finite()));
                }
            }
        }
    }
}
