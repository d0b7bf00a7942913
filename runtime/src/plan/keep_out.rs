//! Keep-out zones (`[[plan.keep_out]]`): circles and axis-aligned boxes in the plane that no link
//! of the arm may enter along the whole plan, the passive links (joint to joint, the last one to
//! CP_n) and the actuated ones (from the shoulder or slide carriage to the first passive joint).
//!
//! The check works like the limits' (plan/limits.rs): the plan is sampled on its scan grid; every
//! sampled dip of a link's clearance that the motion between samples could take below zero is
//! refined by golden-section search between its neighbouring samples, so a zone crossed between
//! two samples is not missed; an entry is bisected to its first time (1e-10 s).

use crate::error::{InputError, PlanError, Result};
use crate::maps::generic::Generic;
use crate::maps::FlatOutput;
use crate::model::base::{Base, BaseKind};
use crate::model::robot::Robot;
use crate::plan::planner::Plan;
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
    /// Signed distance from point `p` to the zone (negative inside).
    fn distance(&self, p: [f64; 2]) -> f64 {
        match *self {
            Zone::Circle { center, radius } => (p[0] - center[0]).hypot(p[1] - center[1]) - radius,
            Zone::Box { min, max } => {
                let q = [0, 1].map(|a| (p[a] - 0.5 * (min[a] + max[a])).abs() - 0.5 * (max[a] - min[a]));
                let outside = q[0].max(0.0).hypot(q[1].max(0.0));
                outside + q[0].max(q[1]).min(0.0)
            }
        }
    }

    /// Smallest signed distance from the segment a–b to the zone. The signed distance to a convex
    /// set is convex, so along the segment it has one minimum: closed form for a circle, a
    /// golden-section search for a box.
    pub fn clearance(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        let d = [b[0] - a[0], b[1] - a[1]];
        let at = |u: f64| [a[0] + u * d[0], a[1] + u * d[1]];
        match *self {
            Zone::Circle { center, .. } => {
                let len2 = d[0] * d[0] + d[1] * d[1];
                let u = if len2 > 0.0 {
                    (((center[0] - a[0]) * d[0] + (center[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                self.distance(at(u))
            }
            Zone::Box { .. } => {
                let (mut lo, mut hi) = (0.0f64, 1.0f64);
                let r = 0.5 * (5f64.sqrt() - 1.0);
                let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
                let (mut f1, mut f2) = (self.distance(at(x1)), self.distance(at(x2)));
                for _ in 0..80 {
                    if f1 <= f2 {
                        hi = x2;
                        (x2, f2) = (x1, f1);
                        x1 = hi - r * (hi - lo);
                        f1 = self.distance(at(x1));
                    } else {
                        lo = x1;
                        (x1, f1) = (x2, f2);
                        x2 = lo + r * (hi - lo);
                        f2 = self.distance(at(x2));
                    }
                }
                f1.min(f2).min(self.distance(a)).min(self.distance(b))
            }
        }
    }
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

/// The zones with what the check needs of the arm: the passive joint spacings and the base.
#[derive(Debug, Clone)]
pub struct KeepOut {
    zones: Vec<Zone>,
    spacing: Vec<f64>,
    base: Base,
}

/// The segments of the arm at one flat-map output, with the link each one is.
pub(crate) fn segments(
    spacing: &[f64],
    base: &Base,
    out: &FlatOutput,
    segs: &mut Vec<(Link, [f64; 2], [f64; 2])>,
) -> Result<()> {
    segs.clear();
    let p0 = [out.q[0], out.q[1]];
    let mut p = p0;
    for (i, l) in spacing.iter().enumerate() {
        let th = out.q[2 + i];
        let next = [p[0] + l * th.cos(), p[1] + l * th.sin()];
        segs.push((Link::Passive(i + 1), p, next));
        p = next;
    }
    let o = base.origin();
    match base.kind() {
        BaseKind::RR { a1, .. } => {
            let q = base.inverse(p0)?;
            let elbow = [o[0] + a1 * q[0].cos(), o[1] + a1 * q[0].sin()];
            segs.push((Link::Actuated(1), o, elbow));
            segs.push((Link::Actuated(2), elbow, p0));
        }
        BaseKind::RP => segs.push((Link::Actuated(2), o, p0)),
        BaseKind::PR { .. } | BaseKind::PP => {
            let q = base.inverse(p0)?;
            segs.push((Link::Actuated(2), [o[0] + q[0], o[1]], p0));
        }
    }
    Ok(())
}

impl KeepOut {
    /// The zones `zones` for `robot` on `base`; the last passive link reaches CP_n.
    pub fn new(robot: &Robot, base: &Base, zones: &[Zone]) -> KeepOut {
        KeepOut {
            zones: zones.to_vec(),
            spacing: robot.l().to_vec(),
            base: *base,
        }
    }

    /// True without zones.
    pub fn is_empty(&self) -> bool {
        self.zones.is_empty()
    }

    /// Every (link, zone) clearance at time t, zone-major.
    fn clearances(&self, plan: &Plan, maps: &mut Generic, t: f64, out: &mut Vec<f64>) -> Result<Vec<Link>> {
        let mut flat = FlatOutput::new(plan.n());
        plan.reference_at(maps, t, &mut flat)?;
        let mut segs = Vec::new();
        segments(&self.spacing, &self.base, &flat, &mut segs)?;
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
        if self.zones.is_empty() {
            return Ok(Vec::new());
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
        if let Some((first, k, time, value)) = entry {
            let m = pairs / self.zones.len();
            return Err(PlanError::KeepOut {
                field: format!("plan.keep_out[{}]", k / m),
                zone: self.zones[k / m].to_string(),
                link: links[k % m].to_string(),
                first,
                time,
                depth: -value,
            }
            .into());
        }
        Ok(best.into_iter().flatten().collect())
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
