//! Keep-out zones (`[[plan.keep_out]]`): circles and axis-aligned boxes in the plane that no link
//! of the arm may enter along the whole plan, the passive links (joint to joint, the last one to
//! CP_n) and the actuated ones (from the shoulder or slide carriage to the first passive joint).
//!
//! The check works like the limits' (plan/limits.rs): the plan is sampled on its scan grid; every
//! sampled dip of a link's clearance that the motion between samples could take below zero is
//! refined by golden-section search between its neighbouring samples, so a zone crossed between
//! two samples is not missed; an entry is bisected to its first time (1e-10 s).
//!
//! A serial base of three or more joints ([`KeepOut::serial`]) has one actuated link per joint,
//! the polyline of `SerialBase::points` from the origin to the base point. Its joints come from
//! the integrated joint trajectory; between its samples they are that trajectory's cubic Hermite
//! interpolant of (q, q̇) (the one the joint-range check uses, model/serial_path.rs), so the
//! refinement and bisection see the joints at any time. The samples are a quarter of `sim.dt`
//! apart and q̇ is exact at each, so the interpolant is off by at most h⁴/384 · max|q⁗| (h the
//! sample spacing): below 1e-12 rad for a smooth plan at dt = 0.01 s, far under any clearance
//! a check reports (tests/serial_keep_out.rs measures the base point of the interpolated
//! joints against the plan's between the samples).
//!
//! The clearance of a segment is written once, in any scalar ([`Zone::clearance_of`]), so the
//! optimiser's constraints (plan/optimize.rs, the zone bounds) are this check's clearance, in dual
//! numbers with exact gradients.

use crate::error::{InputError, PlanError, Result, XynrError};
use crate::maps::generic::Generic;
use crate::maps::FlatOutput;
use crate::model::base::{Base, BaseKind};
use crate::model::robot::Robot;
use crate::model::serial::SerialBase;
use crate::model::serial_path::{hermite, JointSample};
use crate::plan::planner::Plan;
use num_dual::DualNum;
use std::fmt;

/// A zone's shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Zone {
    /// `center = [x, y]`, `radius = r` (m).
    Circle { center: [f64; 2], radius: f64 },
    /// `min = [x, y]`, `max = [x, y]`: the box between these corners (m).
    Box { min: [f64; 2], max: [f64; 2] },
}

impl fmt::Display for Zone {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Zone::Circle { center, radius } => write!(f, "circle at ({}, {}), radius {radius}", center[0], center[1]),
            Zone::Box { min, max } => write!(f, "box [{}, {}] x [{}, {}]", min[0], max[0], min[1], max[1]),
        }
    }
}

impl Zone {
    /// The zone's length scale (m): the radius, or half the box's diagonal. The optimiser's
    /// constraint is the clearance over it, so that zones of any size weigh alike.
    pub(crate) fn size(&self) -> f64 {
        match *self {
            Zone::Circle { radius, .. } => radius,
            Zone::Box { min, max } => 0.5 * (max[0] - min[0]).hypot(max[1] - min[1]),
        }
    }

    /// Smallest signed distance from the segment a–b to the zone (negative inside: minus the
    /// depth of the segment's deepest point).
    pub fn clearance(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        self.clearance_of(a, b)
    }

    /// [`Zone::clearance`] in any scalar of dual numbers, in closed form through the feature
    /// that is active at the point, so the derivative is exact wherever that feature does not
    /// change. The signed distance to a convex zone is convex along the segment, so it has one
    /// minimum: for a circle at the clamped projection of the centre; for a box outside, the
    /// nearest of the vertex–edge pairs (an end of the segment to the box, a corner to the
    /// segment); for a segment that meets the box, the deepest point of min_i f_i (f_i the
    /// distances to the four sides, linear along the segment), at an end or where two f_i are
    /// equal. Where the active feature changes (two pairs equally near, the centre's projection
    /// at an end) the clearance has a kink and the value is that of either side.
    pub(crate) fn clearance_of<T: DualNum<f64> + Copy>(&self, a: [T; 2], b: [T; 2]) -> T {
        match *self {
            Zone::Circle { center, radius } => point_segment([T::from(center[0]), T::from(center[1])], a, b) - radius,
            Zone::Box { min, max } => {
                if meets_box(a.map(|v| v.re()), b.map(|v| v.re()), min, max) {
                    -box_depth(a, b, min, max)
                } else {
                    let corners = [[min[0], min[1]], [max[0], min[1]], [max[0], max[1]], [min[0], max[1]]];
                    let mut best = point_box(a, min, max);
                    let candidates = [point_box(b, min, max)]
                        .into_iter()
                        .chain(corners.map(|c| point_segment([T::from(c[0]), T::from(c[1])], a, b)));
                    for c in candidates {
                        if c.re() < best.re() {
                            best = c;
                        }
                    }
                    best
                }
            }
        }
    }
}

/// |p − nearest point of the segment a–b|; zero, without a derivative, where p is on it.
fn point_segment<T: DualNum<f64> + Copy>(p: [T; 2], a: [T; 2], b: [T; 2]) -> T {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let u = if len2.re() > 0.0 {
        let u = ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2;
        if u.re() < 0.0 {
            T::zero()
        } else if u.re() > 1.0 {
            T::one()
        } else {
            u
        }
    } else {
        T::zero()
    };
    let e = [a[0] + u * d[0] - p[0], a[1] + u * d[1] - p[1]];
    let r2 = e[0] * e[0] + e[1] * e[1];
    if r2.re() > 0.0 {
        r2.sqrt()
    } else {
        T::zero()
    }
}

/// Distance from a point outside the box to it.
fn point_box<T: DualNum<f64> + Copy>(p: [T; 2], min: [f64; 2], max: [f64; 2]) -> T {
    let gap = |k: usize| {
        if p[k].re() < min[k] {
            -p[k] + min[k]
        } else if p[k].re() > max[k] {
            p[k] - max[k]
        } else {
            T::zero()
        }
    };
    let (gx, gy) = (gap(0), gap(1));
    let r2 = gx * gx + gy * gy;
    if r2.re() > 0.0 {
        r2.sqrt()
    } else {
        T::zero()
    }
}

/// Whether the segment a–b meets the closed box (Liang–Barsky clipping).
fn meets_box(a: [f64; 2], b: [f64; 2], min: [f64; 2], max: [f64; 2]) -> bool {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for k in 0..2 {
        let d = b[k] - a[k];
        if d == 0.0 {
            if a[k] < min[k] || a[k] > max[k] {
                return false;
            }
        } else {
            let (u1, u2) = ((min[k] - a[k]) / d, (max[k] - a[k]) / d);
            lo = lo.max(u1.min(u2));
            hi = hi.min(u1.max(u2));
        }
    }
    lo <= hi
}

/// The depth of the deepest point of a segment that meets the box: max over u in [0, 1] of
/// min_i f_i(a + u (b − a)), f_i the distances to the four sides (positive inside). Concave and
/// piecewise linear in u, so its maximum is at an end or where two f_i are equal; the candidate
/// is chosen on the values and its u and depth follow in T.
fn box_depth<T: DualNum<f64> + Copy>(a: [T; 2], b: [T; 2], min: [f64; 2], max: [f64; 2]) -> T {
    let d = [b[0] - a[0], b[1] - a[1]];
    // f_i(u) = f_i(a) + u s_i
    let fa = [a[0] - min[0], -a[0] + max[0], a[1] - min[1], -a[1] + max[1]];
    let s = [d[0], -d[0], d[1], -d[1]];
    let at = |u: T| -> (T, usize) {
        let mut best = (fa[0] + u * s[0], 0);
        for i in 1..4 {
            let v = fa[i] + u * s[i];
            if v.re() < best.0.re() {
                best = (v, i);
            }
        }
        best
    };
    let mut best = at(T::zero()).0;
    let mut consider = |u: T| {
        if (0.0..=1.0).contains(&u.re()) {
            let v = at(u).0;
            if v.re() > best.re() {
                best = v;
            }
        }
    };
    consider(T::one());
    for i in 0..4 {
        for j in i + 1..4 {
            let ds = s[i] - s[j];
            if ds.re() != 0.0 {
                consider((fa[j] - fa[i]) / ds);
            }
        }
    }
    best
}

/// A link of the arm: passive link i (1-based) or actuated link j (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Link {
    Passive(usize),
    Actuated(usize),
}

impl fmt::Display for Link {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Link::Passive(i) => write!(f, "passive link {i}"),
            Link::Actuated(j) => write!(f, "actuated link {j}"),
        }
    }
}

/// The closest approach of the arm to one zone along a plan that stays clear of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Index of the zone in `[[plan.keep_out]]`.
    pub zone: usize,
    pub link: Link,
    /// When and how close (m, positive).
    pub time: f64,
    pub clearance: f64,
}

/// The first entry into a zone the continuous check found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Entry {
    /// Index of the zone in `[[plan.keep_out]]`.
    pub(crate) zone: usize,
    pub(crate) link: Link,
    /// When the link first touches the zone (bisected), and the deepest point of that dip.
    pub(crate) first: f64,
    pub(crate) time: f64,
    /// The clearance there (m, not positive).
    pub(crate) clearance: f64,
}

/// What [`KeepOut::scan`] found.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Scan {
    pub(crate) closest: Vec<Approach>,
    pub(crate) entry: Option<Entry>,
}

/// The zones with what the check needs of the arm: the passive joint spacings and the base.
#[derive(Debug, Clone)]
pub struct KeepOut {
    zones: Vec<Zone>,
    spacing: Vec<f64>,
    base: Base,
    /// A serial base's chain and joint trajectory; `None` for a two-joint base.
    serial: Option<SerialLinks>,
}

/// A serial base along a plan: the chain and its joint trajectory (samples in time order).
#[derive(Debug, Clone)]
pub(crate) struct SerialLinks {
    pub(crate) base: SerialBase,
    pub(crate) samples: Vec<JointSample>,
}

impl SerialLinks {
    /// The joints at time t: the cubic Hermite interpolant of the samples around t.
    pub(crate) fn joints_at(&self, t: f64) -> Vec<f64> {
        let s = &self.samples;
        let i = s.partition_point(|x| x.t <= t).clamp(1, s.len().max(2) - 1);
        let (a, b) = (&s[i - 1], &s[i]);
        let h = b.t - a.t;
        let u = if h > 0.0 { ((t - a.t) / h).clamp(0.0, 1.0) } else { 0.0 };
        (0..a.q.len())
            .map(|j| hermite((a.q[j], a.qd[j]), (b.q[j], b.qd[j]), h, u))
            .collect()
    }
}

/// The links of an arm of `n` passive links on `base`, in the order of [`arm_segments`].
pub(crate) fn links(n: usize, base: &Base) -> Vec<Link> {
    let mut v: Vec<Link> = (1..=n).map(Link::Passive).collect();
    match base.kind() {
        BaseKind::RR { .. } => v.extend([Link::Actuated(1), Link::Actuated(2)]),
        _ => v.push(Link::Actuated(2)),
    }
    v
}

/// The arm's segments, in any scalar: `points` are the base point (the first passive joint),
/// each passive joint after it and CP_n last; `q` the actuated joints that reach the base point.
/// Passive links joint to joint, then the actuated ones: the RR arm's two (shoulder to elbow,
/// elbow to base point), the RP arm's slide, the PR and PP carriage's link (from the carriage on
/// the x axis through the origin to the base point).
pub(crate) fn arm_segments<T: DualNum<f64> + Copy>(
    points: &[[T; 2]],
    base: &Base,
    q: [T; 2],
    segs: &mut Vec<[[T; 2]; 2]>,
) {
    segs.clear();
    segs.extend(points.windows(2).map(|w| [w[0], w[1]]));
    let p0 = points[0];
    let o = base.origin().map(T::from);
    match base.kind() {
        BaseKind::RR { a1, .. } => {
            let elbow = [o[0] + q[0].cos() * a1, o[1] + q[0].sin() * a1];
            segs.push([o, elbow]);
            segs.push([elbow, p0]);
        }
        BaseKind::RP => segs.push([o, p0]),
        BaseKind::PR { .. } | BaseKind::PP => segs.push([[o[0] + q[0], o[1]], p0]),
    }
}

/// The segments of the arm at one flat-map output, with the link each one is.
pub(crate) fn segments(
    spacing: &[f64],
    base: &Base,
    out: &FlatOutput,
    segs: &mut Vec<(Link, [f64; 2], [f64; 2])>,
) -> Result<()> {
    let p0 = [out.q[0], out.q[1]];
    let mut points = vec![p0];
    for (i, l) in spacing.iter().enumerate() {
        let (th, p) = (out.q[2 + i], points[i]);
        points.push([p[0] + l * th.cos(), p[1] + l * th.sin()]);
    }
    let q = match base.kind() {
        BaseKind::RP => [0.0; 2],
        _ => base.inverse(p0)?,
    };
    let mut raw = Vec::new();
    arm_segments(&points, base, q, &mut raw);
    segs.clear();
    segs.extend(
        links(spacing.len(), base)
            .into_iter()
            .zip(raw)
            .map(|(l, [a, b])| (l, a, b)),
    );
    Ok(())
}

impl KeepOut {
    /// The zones `zones` for `robot` on `base`; the last passive link reaches CP_n.
    pub fn new(robot: &Robot, base: &Base, zones: &[Zone]) -> KeepOut {
        KeepOut {
            zones: zones.to_vec(),
            spacing: robot.l().to_vec(),
            base: *base,
            serial: None,
        }
    }

    /// The zones `zones` for `robot` on the serial base `base` whose joints along the plan are
    /// `samples` (the integrated joint trajectory, in time order, at least two): its actuated
    /// links are the chain's, one per joint, from the origin to the base point.
    pub fn serial(robot: &Robot, base: &SerialBase, samples: &[JointSample], zones: &[Zone]) -> Result<KeepOut> {
        if samples.len() < 2 {
            return Err(InputError::InvalidParameter {
                field: "plan.keep_out".into(),
                message: "the serial base's joint trajectory has fewer than two samples (internal)".into(),
            }
            .into());
        }
        Ok(KeepOut {
            zones: zones.to_vec(),
            spacing: robot.l().to_vec(),
            // never asked for joints: the serial links stand for the actuated ones
            base: Base::with_origin(BaseKind::PP, base.origin())?,
            serial: Some(SerialLinks {
                base: base.clone(),
                samples: samples.to_vec(),
            }),
        })
    }

    /// True without zones.
    pub fn is_empty(&self) -> bool {
        self.zones.is_empty()
    }

    /// The zones, in the order of `[[plan.keep_out]]`.
    pub fn zones(&self) -> &[Zone] {
        &self.zones
    }

    /// The arm's links, in the order of [`arm_segments`].
    pub(crate) fn links(&self) -> Vec<Link> {
        match &self.serial {
            Some(arm) => (1..=self.spacing.len())
                .map(Link::Passive)
                .chain((1..=arm.base.m()).map(Link::Actuated))
                .collect(),
            None => links(self.spacing.len(), &self.base),
        }
    }

    /// The segments of the arm at time t of `plan`, with the link each one is.
    fn segments_at(&self, flat: &FlatOutput, t: f64, segs: &mut Vec<(Link, [f64; 2], [f64; 2])>) -> Result<()> {
        let Some(arm) = &self.serial else {
            return segments(&self.spacing, &self.base, flat, segs);
        };
        segs.clear();
        let mut p = [flat.q[0], flat.q[1]];
        for (i, l) in self.spacing.iter().enumerate() {
            let th = flat.q[2 + i];
            let next = [p[0] + l * th.cos(), p[1] + l * th.sin()];
            segs.push((Link::Passive(i + 1), p, next));
            p = next;
        }
        let points = arm.base.points(&arm.joints_at(t))?;
        segs.extend(
            points
                .windows(2)
                .enumerate()
                .map(|(j, w)| (Link::Actuated(j + 1), w[0], w[1])),
        );
        Ok(())
    }

    /// Every (link, zone) clearance at time t, zone-major.
    fn clearances(&self, plan: &Plan, maps: &mut Generic, t: f64, out: &mut Vec<f64>) -> Result<Vec<Link>> {
        let mut flat = FlatOutput::new(plan.n());
        plan.reference_at(maps, t, &mut flat)?;
        let mut segs = Vec::new();
        self.segments_at(&flat, t, &mut segs)?;
        out.clear();
        for z in &self.zones {
            out.extend(segs.iter().map(|(_, a, b)| z.clearance(*a, *b)));
        }
        Ok(segs.iter().map(|s| s.0).collect())
    }

    /// Refuses zones that already hold the start or the goal configuration (naming the zone).
    fn ends_clear(&self, plan: &Plan, maps: &mut Generic) -> Result<()> {
        let mut v = Vec::new();
        for (t, end) in [(0.0, "start"), (plan.duration(), "goal")] {
            let links = self.clearances(plan, maps, t, &mut v)?;
            let m = links.len();
            if let Some(k) = v.iter().position(|c| *c <= 0.0) {
                return Err(InputError::InvalidParameter {
                    field: format!("plan.keep_out[{}]", k / m),
                    message: format!(
                        "the zone ({}) already holds the {end} configuration: {} is {:.3e} m inside it; a zone must leave the start and the goal clear, so move or shrink it",
                        self.zones[k / m],
                        links[k % m],
                        -v[k]
                    ),
                }
                .into());
            }
        }
        Ok(())
    }

    /// Checks the whole plan: no link enters any zone. Returns each zone's closest approach, or
    /// the first entry as [`PlanError::KeepOut`].
    pub fn check(&self, plan: &Plan, maps: &mut Generic) -> Result<Vec<Approach>> {
        let scan = self.scan(plan, maps)?;
        match scan.entry {
            Some(e) => Err(self.entry_error(&e)),
            None => Ok(scan.closest),
        }
    }

    /// The error of the entry `e`: [`PlanError::KeepOut`], naming the zone, the link and when.
    pub(crate) fn entry_error(&self, e: &Entry) -> XynrError {
        PlanError::KeepOut {
            field: format!("plan.keep_out[{}]", e.zone),
            zone: self.zones[e.zone].to_string(),
            link: e.link.to_string(),
            first: e.first,
            time: e.time,
            depth: -e.clearance,
        }
        .into()
    }

    /// The continuous check's findings along the plan: each zone's closest approach, and the
    /// first entry into any zone if there is one. The zones must leave the start and the goal
    /// clear (an input error naming the zone otherwise).
    pub(crate) fn scan(&self, plan: &Plan, maps: &mut Generic) -> Result<Scan> {
        if self.zones.is_empty() {
            return Ok(Scan {
                closest: Vec::new(),
                entry: None,
            });
        }
        self.ends_clear(plan, maps)?;
        let samples = plan.scan_samples();
        let dt = plan.duration() / samples as f64;
        let mut rows: Vec<Vec<f64>> = Vec::with_capacity(samples + 1);
        let mut links = Vec::new();
        let mut v = Vec::new();
        for s in 0..=samples {
            links = self.clearances(plan, maps, s as f64 * dt, &mut v)?;
            rows.push(v.clone());
        }
        let pairs = rows[0].len();
        let mut best: Vec<Option<Approach>> = vec![None; self.zones.len()];
        let mut entry: Option<(f64, usize, f64, f64)> = None; // (first, pair, time, value)
        for k in 0..pairs {
            let col: Vec<f64> = rows.iter().map(|r| r[k]).collect();
            // how far the clearance can change over one interval, from the samples
            let step = col.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0f64, f64::max);
            let mut consider = |i: usize, entry: &mut Option<(f64, usize, f64, f64)>| -> Result<()> {
                let (lo, hi) = (i.saturating_sub(1) as f64 * dt, ((i + 1).min(samples)) as f64 * dt);
                let (t, c) = if col[i] < 4.0 * step {
                    self.golden_min(plan, maps, k, lo, hi, (i as f64 * dt, col[i]))?
                } else {
                    (i as f64 * dt, col[i])
                };
                let zone = k / (pairs / self.zones.len());
                let link = links[k % links.len()];
                if best[zone].map_or(true, |b| c < b.clearance) {
                    best[zone] = Some(Approach {
                        zone,
                        link,
                        time: t,
                        clearance: c,
                    });
                }
                if c <= 0.0 {
                    // the first entry: the start of the sampled run inside, or the dip's edge
                    let mut j = i;
                    while j > 0 && col[j - 1] <= 0.0 {
                        j -= 1;
                    }
                    let first = if col[i] <= 0.0 {
                        self.bisect(plan, maps, k, j.saturating_sub(1) as f64 * dt, j as f64 * dt)?
                    } else {
                        self.bisect(plan, maps, k, lo, t)?
                    };
                    if entry.map_or(true, |e| first < e.0) {
                        *entry = Some((first, k, t, c));
                    }
                }
                Ok(())
            };
            for i in 0..=samples {
                let left = i == 0 || col[i] < col[i - 1];
                let right = i == samples || col[i] <= col[i + 1];
                if left && right {
                    consider(i, &mut entry)?;
                }
            }
        }
        let m = pairs / self.zones.len();
        Ok(Scan {
            closest: best.into_iter().flatten().collect(),
            entry: entry.map(|(first, k, time, clearance)| Entry {
                zone: k / m,
                link: links[k % m],
                first,
                time,
                clearance,
            }),
        })
    }

    /// One pair's clearance at t.
    fn pair_at(&self, plan: &Plan, maps: &mut Generic, k: usize, t: f64) -> Result<f64> {
        let mut v = Vec::new();
        self.clearances(plan, maps, t, &mut v)?;
        Ok(v[k])
    }

    /// Golden-section minimum of pair k's clearance on [lo, hi], never worse than `seed`.
    fn golden_min(
        &self,
        plan: &Plan,
        maps: &mut Generic,
        k: usize,
        mut lo: f64,
        mut hi: f64,
        seed: (f64, f64),
    ) -> Result<(f64, f64)> {
        let r = 0.5 * (5f64.sqrt() - 1.0);
        let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
        let (mut f1, mut f2) = (self.pair_at(plan, maps, k, x1)?, self.pair_at(plan, maps, k, x2)?);
        while hi - lo > 1e-10 {
            if f1 <= f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - r * (hi - lo);
                f1 = self.pair_at(plan, maps, k, x1)?;
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + r * (hi - lo);
                f2 = self.pair_at(plan, maps, k, x2)?;
            }
        }
        let found = if f1 <= f2 { (x1, f1) } else { (x2, f2) };
        Ok(if found.1 < seed.1 { found } else { seed })
    }

    /// The first time in [lo, hi] where pair k's clearance is non-positive (it is at hi).
    fn bisect(&self, plan: &Plan, maps: &mut Generic, k: usize, mut lo: f64, mut hi: f64) -> Result<f64> {
        if self.pair_at(plan, maps, k, lo)? <= 0.0 {
            return Ok(lo);
        }
        while hi - lo > 1e-10 {
            let mid = 0.5 * (lo + hi);
            if self.pair_at(plan, maps, k, mid)? > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(hi)
    }
}
