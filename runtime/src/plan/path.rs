//! Planning along a given path: a curve P(s) for CP_n (s from 0 to 1) and a scalar timing law
//! s(t), split from the boundary states and composed into the one polynomial per axis that every
//! plan is (docs/math.md, "Paths and timing laws").
//!
//! The split: at each end the extended state fixes CP_n's derivatives c_1..c_{2n+1}. By Faà di
//! Bruno, c_k = Σ_j P^(j) B_{k,j}(ṡ, s̈, …) with the partial Bell polynomials B_{k,j}. If the
//! first nonzero c_k has order r, then s's derivatives below r vanish, P' points along c_r, and
//! for every k the only unknowns that are new at order k are s^(k) (along P') and, when k is a
//! multiple j·r of r, the normal part of P^(j): the derivatives in between must point along
//! P' or no path and timing law can reach the state. The path's tangential parts are set to zero
//! (the timing law carries them), so each end fixes P^(1..m) with m = ⌊(2n+1)/r⌋ (none at all at
//! a strict rest, where every c_k is zero).
//!
//! The composition: P is a Bézier curve of degree D and s(λ), λ = t/T, a Bernstein polynomial of
//! degree M = 4n+3 (the two-point Hermite interpolant of the timing jets), so P(s(λ)) is exactly a
//! polynomial of degree D·M in λ. It is formed in Bernstein form by de Casteljau's algorithm with
//! polynomial arguments (products of Bernstein polynomials with positive weights), in
//! double-double, and handed to the planner as a [`Plan`]: check, run, the report, robust and the
//! export read it unchanged.

use crate::error::{InputError, Result};
use crate::maps::generic::Generic;
use crate::plan::planner::{bernstein_mul, binom, hermite_bernstein, Dd, Plan};
use nalgebra::{DMatrix, DVector};

/// Highest degree in t/T of a composed plan. Measured (docs/planning.md, "Paths"): to degree 132
/// the composed plan's jet matches the direct evaluation of P(s(t)) to 2e-14 of its scale in
/// every order the flat map reads; the bound keeps the scans (25 samples per degree) and one
/// polynomial through many points (which swings between them) in reason.
pub const MAX_PATH_PLAN_DEGREE: usize = 120;

/// How close (m) the first and last `through` points must be to the start's and goal's CP_n.
/// The plan uses the states' own CP_n at the ends; the points only have to name them.
pub(crate) const END_MATCH: f64 = 1e-6;

/// Order-k terms with |c_k| T^k / k! (what they move CP_n over the plan) below this fraction of
/// the path's length count as zero when the first nonzero derivative is sought.
const ZERO_REL: f64 = 1e-12;
/// Normal residuals below this fraction of the path's length count as met (rounding of the
/// reverse map's jets); larger ones make the split impossible.
const NORMAL_REL: f64 = 1e-9;

/// The path's shape, as `[plan.path]` gives it.
#[derive(Debug, Clone, PartialEq)]
pub enum PathShape {
    /// `kind = "line"`: the segment from the start's CP_n to the goal's.
    Line,
    /// `through = [[x, y], ...]`: a polynomial curve through these CP_n points, the first the
    /// start's and the last the goal's.
    Through(Vec<[f64; 2]>),
}

/// A path plan: the composed plan and its two parts.
#[derive(Debug, Clone)]
pub struct PathPlan {
    /// The plan CP_n(t) = P(s(t/T)), one polynomial per axis.
    pub plan: Plan,
    /// Bézier control points of P(s), absolute (m).
    pub path: Vec<[f64; 2]>,
    /// Bernstein control points of s(λ).
    pub timing: Vec<f64>,
    /// The order of the first nonzero CP_n derivative at the start and at the goal (`None`: at
    /// rest to every order the state fixes).
    pub first_order: [Option<usize>; 2],
    /// P's control points relative to the start's CP_n, and s(λ) unrounded: what the timing-law
    /// family of `[plan.optimize]` composes its members from.
    pub(crate) relative: Vec<[f64; 2]>,
    pub(crate) timing_exact: Vec<Dd>,
}

impl PathPlan {
    /// Degree of P in s.
    pub fn path_degree(&self) -> usize {
        self.path.len() - 1
    }
    /// Degree of s in t/T.
    pub fn timing_degree(&self) -> usize {
        self.timing.len() - 1
    }
    /// s at λ = t/T, λ clamped to [0, 1].
    pub fn timing_at(&self, lam: f64) -> f64 {
        bernstein_at(&self.timing, lam.clamp(0.0, 1.0))
    }
    /// P(s), s clamped to [0, 1] (de Casteljau).
    pub fn point(&self, s: f64) -> [f64; 2] {
        let s = s.clamp(0.0, 1.0);
        let mut b = self.path.clone();
        for r in 1..b.len() {
            for i in 0..b.len() - r {
                for a in 0..2 {
                    b[i][a] = b[i][a] * (1.0 - s) + b[i + 1][a] * s;
                }
            }
        }
        b[0]
    }
}

/// One end of the split, written for the start (the goal's is mirrored by the caller).
#[derive(Debug, Clone, PartialEq)]
struct End {
    /// P^(j) at the end for j = 1..=m (index j − 1); empty when P is free there.
    path: Vec<[f64; 2]>,
    /// s^(k) at the end in 1/s^k for k = 0..K (index k; entry 0 unused).
    timing: Vec<f64>,
    /// Order of the first nonzero derivative.
    first: Option<usize>,
}

/// Partial Bell polynomials B_{k,j}(x_1, …) for 0 ≤ j ≤ k ≤ kmax (x indexed from 1): the
/// coefficients of Faà di Bruno's formula (P∘s)^(k) = Σ_j P^(j)(s) B_{k,j}(s', s'', …).
pub(crate) fn bell_partial(x: &[f64], kmax: usize) -> Vec<Vec<f64>> {
    let mut b = vec![vec![0.0; kmax + 1]; kmax + 1];
    b[0][0] = 1.0;
    for k in 1..=kmax {
        for j in 1..=k {
            b[k][j] = (1..=k - j + 1)
                .map(|i| binom(k - 1, i - 1) * x[i] * b[k - i][j - 1])
                .sum();
        }
    }
    b
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// What the split needs to judge sizes: T^k/k! per order, and the path's length.
struct Scale {
    weight: Vec<f64>,
    length: f64,
}

impl Scale {
    fn zero(&self, v: f64, k: usize) -> bool {
        v.abs() * self.weight[k] <= ZERO_REL * self.length
    }
    fn normal_met(&self, v: f64, k: usize) -> bool {
        v.abs() * self.weight[k] <= NORMAL_REL * self.length
    }
}

/// The split at one end for a line with direction `chord` (from this end towards the other,
/// P' = chord): every derivative must lie along it.
fn split_line(c: &[[f64; 2]], chord: [f64; 2], scale: &Scale, end: &str) -> Result<End> {
    let len = dot(chord, chord).sqrt();
    let (u, nrm) = ([chord[0] / len, chord[1] / len], [-chord[1] / len, chord[0] / len]);
    let mut timing = vec![0.0; c.len()];
    let mut first = None;
    for k in 1..c.len() {
        let off = dot(c[k], nrm);
        if !scale.normal_met(off, k) {
            return Err(InputError::InvalidParameter {
                field: "plan.path.kind".into(),
                message: format!(
                    "a line cannot reach the {end} state: CP_n's derivative of order {k} there is ({:.6e}, {:.6e}), {off:.3e} off the line's direction; a state that is not at rest must move CP_n along the line, so use through = [[x, y], ...] for a curve whose end directions the state sets",
                    c[k][0], c[k][1]
                ),
            }
            .into());
        }
        timing[k] = dot(c[k], u) / len;
        if first.is_none() && !scale.zero(dot(c[k], u), k) {
            first = Some(k);
        }
    }
    Ok(End {
        path: Vec::new(),
        timing,
        first,
    })
}

/// The split at one end for a curve whose first derivative there has length `alpha`.
fn split_curve(c: &[[f64; 2]], alpha: f64, scale: &Scale, end: &str) -> Result<End> {
    let kk = c.len();
    let Some(r) = (1..kk).find(|&k| !scale.zero(dot(c[k], c[k]).sqrt(), k)) else {
        return Ok(End {
            path: Vec::new(),
            timing: vec![0.0; kk],
            first: None,
        });
    };
    let norm = dot(c[r], c[r]).sqrt();
    let u = [c[r][0] / norm, c[r][1] / norm];
    let nrm = [-u[1], u[0]];
    let mut s = vec![0.0; kk];
    let mut p = vec![[0.0; 2]; kk];
    p[1] = [alpha * u[0], alpha * u[1]];
    s[r] = norm / alpha;
    let mut m = 1;
    for k in r + 1..kk {
        // every term but P' s^(k) and (when k = J r) P^(J) s_r^J k!/(J! r!^J) is known
        let b = bell_partial(&s, k);
        let mut res = c[k];
        for j in 1..=k {
            for a in 0..2 {
                res[a] -= p[j][a] * b[k][j];
            }
        }
        let off = dot(res, nrm);
        if k % r == 0 {
            let j = k / r;
            p[j] = [nrm[0] * off / b[k][j], nrm[1] * off / b[k][j]];
            m = j;
        } else if !scale.normal_met(off, k) {
            return Err(InputError::InvalidParameter {
                field: "plan.path".into(),
                message: format!(
                    "no path and timing law reach the {end} state: its first nonzero CP_n derivative has order {r}, so up to order {} every derivative must point along it (it is P'·s^(k) alone), but the derivative of order {k} has a component {off:.3e} across it; start from rest (q' = 0 and the odd zeta^(k) zero), from a motion, or plan without [plan.path]",
                    2 * r - 1
                ),
            }
            .into());
        }
        s[k] = dot(res, u) / alpha;
    }
    Ok(End {
        path: p[1..=m].to_vec(),
        timing: s,
        first: Some(r),
    })
}

/// The goal's end seen from the goal with time reversed: d^k/dτ^k of CP_n(T − τ) = (−1)^k c_k.
fn reversed(c: &[[f64; 2]]) -> Vec<[f64; 2]> {
    c.iter()
        .enumerate()
        .map(|(k, v)| if k % 2 == 1 { [-v[0], -v[1]] } else { *v })
        .collect()
}

/// Bernstein value at λ of `b` (de Casteljau, f64).
fn bernstein_at(b: &[f64], lam: f64) -> f64 {
    let mut v = b.to_vec();
    for r in 1..v.len() {
        for i in 0..v.len() - r {
            v[i] = v[i] * (1.0 - lam) + v[i + 1] * lam;
        }
    }
    v[0]
}

/// The first λ (to 1e-9) where the Bernstein polynomial `b` on [lo, hi] is negative beyond
/// `tol`, or `None` when it is not: its control points bound it, so an interval whose points
/// are all ≥ −tol is certified, and others are halved (de Casteljau) down to 1e-9.
fn first_negative(b: &[f64], lo: f64, hi: f64, tol: f64) -> Option<f64> {
    if b.iter().all(|&v| v >= -tol) {
        return None;
    }
    if b[0] < -tol {
        return Some(lo);
    }
    if hi - lo < 1e-9 {
        return if b.last().is_some_and(|&v| v < -tol) {
            Some(hi)
        } else {
            None
        };
    }
    // split at the middle: the left and right control polygons
    let d = b.len() - 1;
    let mut work = b.to_vec();
    let (mut left, mut right) = (vec![0.0; d + 1], vec![0.0; d + 1]);
    left[0] = work[0];
    right[d] = work[d];
    for r in 1..=d {
        for i in 0..=d - r {
            work[i] = 0.5 * (work[i] + work[i + 1]);
        }
        left[r] = work[0];
        right[d - r] = work[d - r];
    }
    let mid = 0.5 * (lo + hi);
    first_negative(&left, lo, mid, tol).or_else(|| first_negative(&right, mid, hi, tol))
}

/// Bézier control points (relative to the start) of the curve through `points` (relative; the
/// first at the origin) with the end derivatives `d0` (at s = 0) and `d1` (at s = 1), interior
/// points at chord-length parameters.
fn curve(points: &[[f64; 2]], d0: &[[f64; 2]], d1: &[[f64; 2]]) -> Result<Vec<[f64; 2]>> {
    let (m0, m1, inner) = (d0.len(), d1.len(), points.len() - 2);
    let deg = m0 + m1 + 1 + inner;
    let mut b = vec![[0.0; 2]; deg + 1];
    let goal = points[points.len() - 1];
    // Taylor coefficients P^(j)/j!, then the closed two-point Hermite formulas of the planner
    for a in 0..2 {
        let taylor = |d: &[[f64; 2]], j: usize| -> f64 {
            let mut f = 1.0;
            for q in 1..=j {
                f *= q as f64;
            }
            d[j - 1][a] / f
        };
        for i in 0..=m0 {
            let mut v = 0.0;
            for j in 1..=i {
                v += binom(i, j) / binom(deg, j) * taylor(d0, j);
            }
            b[i][a] = v;
        }
        for i in 0..=m1 {
            let mut v = goal[a];
            for j in 1..=i {
                let term = binom(i, j) / binom(deg, j) * taylor(d1, j);
                v += if j % 2 == 0 { term } else { -term };
            }
            b[deg - i][a] = v;
        }
    }
    if inner == 0 {
        return Ok(b);
    }
    // chord-length parameters of the interior points
    let seg: Vec<f64> = points
        .windows(2)
        .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
        .collect();
    let total: f64 = seg.iter().sum();
    let basis = |i: usize, s: f64| binom(deg, i) * s.powi(i as i32) * (1.0 - s).powi((deg - i) as i32);
    let unknown: Vec<usize> = (m0 + 1..deg - m1).collect();
    let mut mat = DMatrix::zeros(inner, inner);
    let mut rhs = [DVector::zeros(inner), DVector::zeros(inner)];
    let mut acc = 0.0;
    for j in 0..inner {
        acc += seg[j];
        let s = acc / total;
        for (col, &i) in unknown.iter().enumerate() {
            mat[(j, col)] = basis(i, s);
        }
        for a in 0..2 {
            let known: f64 = (0..=deg)
                .filter(|i| !unknown.contains(i))
                .map(|i| basis(i, s) * b[i][a])
                .sum();
            rhs[a][j] = points[j + 1][a] - known;
        }
    }
    let lu = mat.lu();
    for a in 0..2 {
        let x = lu.solve(&rhs[a]).filter(|x| x.iter().all(|v| v.is_finite())).ok_or_else(|| {
            InputError::InvalidParameter {
                field: "plan.path.through".into(),
                message: "the curve through these points is singular (points too close together along the path); space them out".into(),
            }
        })?;
        for (col, &i) in unknown.iter().enumerate() {
            b[i][a] = x[col];
        }
    }
    Ok(b)
}

/// Composition P(s(λ)) in Bernstein form (double-double): de Casteljau on P's control points
/// with the polynomials 1 − s(λ) and s(λ) as weights.
fn compose(path: &[[f64; 2]], timing: &[Dd]) -> [Vec<Dd>; 2] {
    let one_minus: Vec<Dd> = timing.iter().map(|v| Dd::from(1.0).sub(*v)).collect();
    [0, 1].map(|a| {
        let mut level: Vec<Vec<Dd>> = path.iter().map(|p| vec![Dd::from(p[a])]).collect();
        while level.len() > 1 {
            level = level
                .windows(2)
                .map(|w| {
                    let l = bernstein_mul(&w[0], &one_minus);
                    let r = bernstein_mul(&w[1], timing);
                    l.iter().zip(&r).map(|(x, y)| x.add(*y)).collect()
                })
                .collect();
        }
        level.remove(0)
    })
}

/// Plans CP_n from `start` to `goal` (extended states) in `duration` s along `shape`: the path
/// and timing law of the split, composed. Errors name `plan.path` and say what to change: a
/// state no path reaches, a line a state leaves, ends that do not match, a timing law that
/// runs backwards along the path (refused, not constrained: the law has no free coefficients
/// to trade), or a composed degree above [`MAX_PATH_PLAN_DEGREE`].
pub fn plan_along(
    maps: &mut Generic,
    start: &[f64],
    goal: &[f64],
    duration: f64,
    shape: &PathShape,
) -> Result<PathPlan> {
    // the minimal plan checks the states, the duration and the branch signs, and carries the
    // origin and signs the composed plan shares
    let minimal = Plan::new(maps, start, goal, duration)?;
    let (sx, sy) = maps.state_to_flat(start)?;
    let (gx, gy) = maps.state_to_flat(goal)?;
    let kk = sx.len();
    let origin = [sx[0], sy[0]];
    let jet = |x: &[f64], y: &[f64]| -> Vec<[f64; 2]> { (0..kk).map(|k| [x[k], y[k]]).collect() };
    let (c0, c1) = (jet(&sx, &sy), jet(&gx, &gy));
    let goal_rel = [Dd::two_sum(gx[0], -sx[0]).to_f64(), Dd::two_sum(gy[0], -sy[0]).to_f64()];
    let points: Vec<[f64; 2]> = match shape {
        PathShape::Line => vec![[0.0; 2], goal_rel],
        PathShape::Through(p) => through_points(p, origin, [gx[0], gy[0]], goal_rel)?,
    };
    let length: f64 = points
        .windows(2)
        .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
        .sum();
    if length <= 0.0 {
        return Err(InputError::InvalidParameter {
            field: "plan.path.kind".into(),
            message: "a line needs the goal's CP_n away from the start's; they coincide, so give through = [[x, y], ...] with points between".into(),
        }
        .into());
    }
    let mut weight = vec![1.0; kk];
    for k in 1..kk {
        weight[k] = weight[k - 1] * duration / k as f64;
    }
    let scale = Scale { weight, length };
    let (e0, e1) = match shape {
        PathShape::Line => (
            split_line(&c0, goal_rel, &scale, "start")?,
            split_line(&reversed(&c1), [-goal_rel[0], -goal_rel[1]], &scale, "goal")?,
        ),
        PathShape::Through(_) => (
            split_curve(&c0, length, &scale, "start")?,
            split_curve(&reversed(&c1), length, &scale, "goal")?,
        ),
    };
    // back to P^(j)(1) = (−1)^j Q^(j)(0) and s^(k)(T) = (−1)^(k+1) σ^(k)(0)
    let d1: Vec<[f64; 2]> = e1
        .path
        .iter()
        .enumerate()
        .map(|(i, v)| if i % 2 == 0 { [-v[0], -v[1]] } else { *v })
        .collect();
    let path = match shape {
        PathShape::Line => points.clone(),
        PathShape::Through(_) => curve(&points, &e0.path, &d1)?,
    };
    let m = 2 * kk - 1;
    if (path.len() - 1) * m > MAX_PATH_PLAN_DEGREE {
        return Err(InputError::InvalidParameter {
            field: "plan.path.through".into(),
            message: format!(
                "the curve has degree {} ({} points, {} and {} derivative conditions at the ends), and with the timing law's degree {m} the plan would have degree {} > {MAX_PATH_PLAN_DEGREE}, more than the planner accepts; use fewer points (a start or goal at rest adds none)",
                path.len() - 1,
                points.len(),
                e0.path.len(),
                e1.path.len(),
                (path.len() - 1) * m
            ),
        }
        .into());
    }
    let timing = timing_law(&e0, &e1, duration);
    let plan = compose_checked(&minimal, &path, &timing, "plan.path")?;
    Ok(PathPlan {
        plan,
        path: path.iter().map(|p| [p[0] + origin[0], p[1] + origin[1]]).collect(),
        timing: timing.iter().map(|v| v.to_f64()).collect(),
        first_order: [e0.first, e1.first],
        relative: path,
        timing_exact: timing,
    })
}

/// The plan P(s(λ)) of the path `path` (control points relative to `like`'s origin) and the
/// timing law `timing` (Bernstein in λ), carrying `like`'s duration, origin and branch signs.
/// A law that runs backwards along the path (ds/dt < 0 somewhere, found by a certified Bernstein
/// sign check) is refused naming `field`: xynr never follows a path backwards.
pub(crate) fn compose_checked(like: &Plan, path: &[[f64; 2]], timing: &[Dd], field: &str) -> Result<Plan> {
    let duration = like.duration();
    let timing_f: Vec<f64> = timing.iter().map(|v| v.to_f64()).collect();
    let rate: Vec<f64> = timing_f.windows(2).map(|w| w[1] - w[0]).collect();
    let peak = rate.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if let Some(lam) = first_negative(&rate, 0.0, 1.0, 1e-13 * peak) {
        return Err(InputError::InvalidParameter {
            field: field.into(),
            message: format!(
                "the timing law runs backwards along the path (ds/dt < 0 from about t = {:.6} s): the boundary states' speeds along the path do not fit this duration; xynr refuses such a law rather than follow the path backwards, so change plan.duration, the path, or the boundary velocities",
                lam * duration
            ),
        }
        .into());
    }
    like.with_exact_control_points(compose(path, timing))
}

/// The timing law s(λ): Hermite in λ with s(0) = 0, s(1) = 1 and the ends' derivatives.
fn timing_law(e0: &End, e1: &End, duration: f64) -> Vec<Dd> {
    let kk = e0.timing.len();
    let (mut t0, mut t1) = (vec![Dd::ZERO; kk], vec![Dd::from(1.0); kk]);
    let mut w = 1.0;
    for k in 1..kk {
        w *= duration / k as f64;
        t0[k] = Dd::from(e0.timing[k] * w);
        let sign = if k % 2 == 1 { 1.0 } else { -1.0 };
        t1[k] = Dd::from(sign * e1.timing[k] * w);
    }
    hermite_bernstein(&t0, &t1)
}

/// The `through` points relative to the start's CP_n, checked: at least two, finite, no two
/// consecutive ones equal, the first at the start's CP_n and the last at the goal's (to
/// [`END_MATCH`]; the exact CP_n replace them).
fn through_points(p: &[[f64; 2]], origin: [f64; 2], goal: [f64; 2], goal_rel: [f64; 2]) -> Result<Vec<[f64; 2]>> {
    let bad = |field: String, message: String| -> crate::error::XynrError {
        InputError::InvalidParameter { field, message }.into()
    };
    if p.len() < 2 {
        return Err(bad(
            "plan.path.through".into(),
            format!(
                "needs at least two points (the start's CP_n and the goal's), got {}; or use kind = \"line\"",
                p.len()
            ),
        ));
    }
    for (i, q) in p.iter().enumerate() {
        if !q.iter().all(|v| v.is_finite()) {
            return Err(bad(
                format!("plan.path.through[{i}]"),
                format!("must be two finite numbers [x, y] (m), got [{}, {}]", q[0], q[1]),
            ));
        }
        if i > 0 && (q[0] - p[i - 1][0]).hypot(q[1] - p[i - 1][1]) <= END_MATCH {
            return Err(bad(
                format!("plan.path.through[{i}]"),
                format!(
                    "repeats the point before it ([{}, {}]); consecutive points must differ (by more than {END_MATCH:e} m)",
                    q[0], q[1]
                ),
            ));
        }
    }
    let last = p.len() - 1;
    for (i, want, what) in [(0, origin, "start"), (last, goal, "goal")] {
        let gap = (p[i][0] - want[0]).hypot(p[i][1] - want[1]);
        if gap > END_MATCH {
            return Err(bad(
                format!("plan.path.through[{i}]"),
                format!(
                    "[{}, {}] is not the {what}'s CP_n ({:.12}, {:.12}): {gap:.3e} m away; the path must {} there (to {END_MATCH:e} m)",
                    p[i][0],
                    p[i][1],
                    want[0],
                    want[1],
                    if i == 0 { "begin" } else { "end" }
                ),
            ));
        }
    }
    let mut rel: Vec<[f64; 2]> = p.iter().map(|q| [q[0] - origin[0], q[1] - origin[1]]).collect();
    rel[0] = [0.0; 2];
    rel[last] = goal_rel;
    Ok(rel)
}
