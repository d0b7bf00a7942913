//! Where the arm is at one CSV row: passive joints up to CP_n, and the actuated links from the
//! base origin (every link of a serial base, from its q1..qm columns).

use super::trace::Trace;
use crate::model::any_base::AnyBase;
use crate::model::base::BaseKind;
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::plan::keep_out::Zone;
use anyhow::{anyhow, Result};

/// The arm at one instant.
#[derive(Debug, Clone)]
pub struct Pose {
    /// P0 (first passive joint), the passive joints P1..P_{n-1}, then CP_n: n + 1 points.
    pub passive: Vec<[f64; 2]>,
    /// Actuated links as a polyline from the shoulder / slide carriage to P0.
    pub actuated: Vec<[f64; 2]>,
}

/// Computes poses from a trace's x0, y0, q1..qm, θ_i columns.
pub struct Geometry<'a> {
    tr: &'a Trace,
    plant: ChainPlant,
    tip: f64,
    base: AnyBase,
    /// x0, y0, q1..qm, θ1..θn.
    cols: Vec<&'a [f64]>,
    /// The scenario's keep-out zones, drawn by the views.
    zones: Vec<Zone>,
}

impl<'a> Geometry<'a> {
    pub fn new(tr: &'a Trace, robot: &Robot, base: &AnyBase) -> Result<Self> {
        let n = robot.n();
        if tr.n() != n {
            return Err(anyhow!("the CSV has {} links, the scenario {n}", tr.n()));
        }
        let mut cols = vec![tr.col("x0")?, tr.col("y0")?];
        for k in 1..=base.m() {
            cols.push(tr.col(&format!("q{k}"))?);
        }
        for i in 1..=n {
            cols.push(tr.col(&format!("th{i}"))?);
        }
        Ok(Geometry {
            tr,
            plant: ChainPlant::from_robot(robot),
            tip: robot.l()[n - 1],
            base: base.clone(),
            cols,
            zones: Vec::new(),
        })
    }

    /// The same, with the keep-out zones the views draw.
    pub fn with_zones(self, zones: &[Zone]) -> Self {
        Geometry {
            zones: zones.to_vec(),
            ..self
        }
    }

    /// The keep-out zones.
    pub fn zones(&self) -> &[Zone] {
        &self.zones
    }

    /// The pose at row `i`.
    pub fn pose(&self, i: usize) -> Result<Pose> {
        let m = self.base.m();
        let n = self.cols.len() - 2 - m;
        let p0 = [self.cols[0][i], self.cols[1][i]];
        let q: Vec<f64> = (0..m).map(|k| self.cols[2 + k][i]).collect();
        let theta: Vec<f64> = (0..n).map(|k| self.cols[2 + m + k][i]).collect();
        let mut passive = vec![[0.0; 2]; n + 1];
        self.plant.joint_positions(p0, &theta, self.tip, &mut passive)?;
        let o = self.base.origin();
        let actuated = match &self.base {
            AnyBase::Two(base) => match base.kind() {
                BaseKind::RR { a1, .. } => vec![o, [o[0] + a1 * q[0].cos(), o[1] + a1 * q[0].sin()], p0],
                BaseKind::RP => vec![o, p0],
                BaseKind::PR { .. } | BaseKind::PP => vec![[o[0] + q[0], o[1]], p0],
            },
            // every joint's point from the origin; the last is the CSV's base point
            AnyBase::Serial(arm) => arm.base.points(&q)?,
        };
        Ok(Pose { passive, actuated })
    }

    /// The slide rail (for PR and PP bases): the horizontal segment the carriage runs on over the run.
    pub fn rail(&self) -> Option<([f64; 2], [f64; 2])> {
        let AnyBase::Two(base) = &self.base else {
            // a serial base's slides are drawn as its links
            return None;
        };
        match base.kind() {
            BaseKind::PR { .. } | BaseKind::PP => {
                let o = self.base.origin();
                let q1 = self.cols[2];
                let lo = q1.iter().cloned().fold(f64::INFINITY, f64::min).min(0.0);
                let hi = q1.iter().cloned().fold(f64::NEG_INFINITY, f64::max).max(0.0);
                Some(([o[0] + lo, o[1]], [o[0] + hi, o[1]]))
            }
            _ => None,
        }
    }

    /// The base origin (shoulder or slide origin).
    pub fn origin(&self) -> [f64; 2] {
        self.base.origin()
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.tr.len()
    }

    /// True when the trace has no rows (never, for a parsed trace).
    pub fn is_empty(&self) -> bool {
        self.tr.is_empty()
    }
}

/// Axis-aligned bounds of points, grown to the aspect ratio `w / h` of the plot area and padded.
pub(crate) fn fit_bounds(points: impl IntoIterator<Item = [f64; 2]>, w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        if p[0].is_finite() && p[1].is_finite() {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
    }
    if !x0.is_finite() {
        return ((-1.0, 1.0), (-1.0, 1.0));
    }
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let mut sx = (x1 - x0).max(1e-6) * 1.12;
    let mut sy = (y1 - y0).max(1e-6) * 1.12;
    let aspect = w / h;
    if sx / sy < aspect {
        sx = sy * aspect;
    } else {
        sy = sx / aspect;
    }
    ((cx - sx / 2.0, cx + sx / 2.0), (cy - sy / 2.0, cy + sy / 2.0))
}
