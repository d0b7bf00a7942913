//! `DIR/NAME/view.html`, the interactive page of one run, and `DIR/compare.html`, which overlays
//! any two runs of the directory: self-contained HTML (the run's data inline as JSON, the page's
//! script and style inline from `view.js` and `view.css`), no network and no server, so it opens
//! from `file://`. The data are read back from the run's CSV and thinned by [`super::thin`].

use super::json::{array, exact, short, string, Json};
use super::thin;
use super::trace::Trace;
use crate::app::command::staged::write_bytes;
use crate::app::resolve::Resolved;
use crate::app::run::Summary;
use crate::maps::generic::Generic;
use crate::model::any_base::AnyBase;
use crate::model::base::BaseKind;
use crate::plan::limits::{LimitCheck, Quantity};
use anyhow::{Context, Result};
use std::path::Path;

/// File name of a run's page inside `DIR/NAME/`.
pub const VIEW_FILE: &str = "view.html";
/// File name of the comparison page inside `DIR/`.
pub const COMPARE_FILE: &str = "compare.html";
/// The page's script and style (plain JavaScript on canvases; docs/figures.md says why).
const JS: &str = include_str!("view.js");
const CSS: &str = include_str!("view.css");
/// What opens a run's inline data; [`compare_page`] finds each run's data by it.
const RUN_OPEN: &str = "<script type=\"application/json\" class=\"xynr-run\">";
const CLOSE: &str = "</script>";
/// Samples of the nominal plan for the limit-use curves (as margins.png: every peak of the
/// polynomial plan shows).
const PLAN_POINTS: usize = 600;

/// One plotted series: name (pairs an actual with its nominal), label, role, colour index,
/// and its (t, y) points.
struct Series {
    name: String,
    label: String,
    /// "actual", "nominal" or "bound".
    role: &'static str,
    color: usize,
    t: Vec<f64>,
    y: Vec<f64>,
}

impl Series {
    fn json(&self) -> String {
        Json::object()
            .field("name", string(&self.name))
            .field("label", string(&self.label))
            .field("role", string(self.role))
            .field("color", self.color.to_string())
            .field("t", array(self.t.iter().map(|&v| short(v))))
            .field("y", array(self.y.iter().map(|&v| short(v))))
            .done()
    }
}

/// One plot: its id, title, y unit, whether a log scale is offered and on by default.
struct Plot {
    id: &'static str,
    title: String,
    can_log: bool,
    log: bool,
    series: Vec<Series>,
}

impl Plot {
    fn new(id: &'static str, title: impl Into<String>) -> Plot {
        Plot {
            id,
            title: title.into(),
            can_log: false,
            log: false,
            series: Vec::new(),
        }
    }

    fn json(&self) -> String {
        Json::object()
            .field("id", string(self.id))
            .field("title", string(&self.title))
            .field("canLog", self.can_log.to_string())
            .field("log", self.log.to_string())
            .field("series", array(self.series.iter().map(Series::json)))
            .done()
    }
}

/// Builds series from CSV columns, each thinned on its own.
struct Columns<'a> {
    tr: &'a Trace,
}

impl Columns<'_> {
    /// The series of `y` (one value per CSV row).
    fn series(&self, name: &str, label: &str, role: &'static str, color: usize, y: &[f64]) -> Series {
        let t = self.tr.t();
        let rows = thin::series_rows(y);
        Series {
            name: name.into(),
            label: label.into(),
            role,
            color,
            t: rows.iter().map(|&i| t[i]).collect(),
            y: rows.iter().map(|&i| y[i]).collect(),
        }
    }

    /// The series of CSV column `col`.
    fn col(&self, col: &str, name: &str, label: &str, role: &'static str, color: usize) -> Result<Series> {
        Ok(self.series(name, label, role, color, self.tr.col(col)?))
    }

    /// Actual `col` and nominal `col_ref`, one name and colour.
    fn pair(&self, col: &str, label: &str, color: usize, plot: &mut Plot) -> Result<()> {
        plot.series.push(self.col(col, label, label, "actual", color)?);
        let nominal = format!("{label} nominal");
        plot.series
            .push(self.col(&format!("{col}_ref"), label, &nominal, "nominal", color)?);
        Ok(())
    }

    /// Element-wise `f` of two columns.
    fn map2(&self, a: &str, b: &str, f: impl Fn(f64, f64) -> f64) -> Result<Vec<f64>> {
        Ok(self
            .tr
            .col(a)?
            .iter()
            .zip(self.tr.col(b)?)
            .map(|(x, y)| f(*x, *y))
            .collect())
    }
}

/// A constant line over [0, duration].
fn bound(name: &str, label: &str, y: f64, duration: f64) -> Series {
    Series {
        name: name.into(),
        label: label.into(),
        role: "bound",
        color: 9,
        t: vec![0.0, duration],
        y: vec![y, y],
    }
}

/// The time plots of a run: states, rates, inputs, force, CP error, ζ margins and limit use.
fn plots(resolved: &Resolved, tr: &Trace) -> Result<Vec<Plot>> {
    let sc = &resolved.scenario;
    let n = tr.n();
    let c = Columns { tr };
    let duration = resolved.duration();
    let mut out = Vec::new();

    let mut p = Plot::new("base", "base point x0, y0 (m)");
    c.pair("x0", "x0", 0, &mut p)?;
    c.pair("y0", "y0", 1, &mut p)?;
    out.push(p);

    let mut p = Plot::new("angles", "link angles θ_i (rad)");
    for i in 1..=n {
        c.pair(&format!("th{i}"), &format!("θ{i}"), i + 1, &mut p)?;
    }
    out.push(p);

    let mut p = Plot::new("rates", "velocities dx0/dt, dy0/dt (m/s), dθ_i/dt (rad/s)");
    p.series.push(c.col("dx0", "dx0/dt", "dx0/dt", "actual", 0)?);
    p.series.push(c.col("dy0", "dy0/dt", "dy0/dt", "actual", 1)?);
    for i in 1..=n {
        let l = format!("dθ{i}/dt");
        p.series.push(c.col(&format!("dth{i}"), &l, &l, "actual", i + 1)?);
    }
    out.push(p);

    let mut p = Plot::new("accel", "acceleration input a = (ẍ0, ÿ0 + g0) (m/s²)");
    c.pair("ax", "a_x", 0, &mut p)?;
    c.pair("ay", "a_y", 1, &mut p)?;
    out.push(p);

    let mut p = Plot::new("u", format!("new input u = CP_{n}^[{}] (m/s^{})", 2 * n + 2, 2 * n + 2));
    p.series.push(c.col("ux", "u_x", "u_x", "actual", 0)?);
    p.series.push(c.col("uy", "u_y", "u_y", "actual", 1)?);
    out.push(p);

    let mut p = Plot::new("force", "Cartesian force F of the base (N)");
    p.series.push(c.col("fx", "F_x", "F_x", "actual", 0)?);
    p.series.push(c.col("fy", "F_y", "F_y", "actual", 1)?);
    out.push(p);

    let mut p = Plot::new("error", "CP error e = CP_ref − CP (m)");
    p.can_log = true;
    p.log = true;
    let norm = c.map2("ex", "ey", f64::hypot)?;
    p.series.push(c.series("|e|", "|e|", "actual", 2, &norm));
    p.series.push(c.col("ex", "e_x", "e_x", "actual", 0)?);
    p.series.push(c.col("ey", "e_y", "e_y", "actual", 1)?);
    out.push(p);

    // |ζ_i^(0)|: the plan's for every link; the controller's actual ζ_n^(0) for the last one
    let mut p = Plot::new("margins", "LRAP accelerations |ζ_i^(0)| and their margin (m/s²)");
    p.can_log = true;
    for i in 1..=n {
        let name = format!("|ζ{i}^(0)|");
        let y: Vec<f64> = tr.col(&format!("lrap{i}"))?.iter().map(|v| v.abs()).collect();
        if i == n {
            let a: Vec<f64> = tr.col("zeta0")?.iter().map(|v| v.abs()).collect();
            p.series.push(c.series(&name, &name, "actual", i - 1, &a));
        }
        p.series
            .push(c.series(&name, &format!("{name} nominal"), "nominal", i - 1, &y));
    }
    if let Some(m) = sc.plan_limits.zeta_margin {
        p.series.push(bound("zeta_margin", "zeta_margin", m, duration));
    }
    out.push(p);

    if let Some(p) = limit_plot(resolved, tr)? {
        out.push(p);
    }
    out.extend(joint_plots(resolved, tr)?);
    Ok(out)
}

/// A serial base's per-joint bounds (`joint_speed`, `joint_accel`, `torque`) and joint ranges
/// along the plan's joint trajectory, as margins.png draws them ([`super::margins_serial`]): one
/// plot of the bounds' use, one of the ranges' ((2q − lo − hi)/(hi − lo), ±1 at the ends), each
/// with the run's own torques and joints from the CSV beside the plan's. None for two joints.
fn joint_plots(resolved: &Resolved, tr: &Trace) -> Result<Vec<Plot>> {
    let curves = super::margins_serial::joint_curves(resolved)?;
    let duration = resolved.duration();
    let c = Columns { tr };
    let mut bounds = Plot::new(
        "joint-limits",
        "use of each per-joint [plan.limits] bound (1 = at the bound)",
    );
    let mut ranges = Plot::new("joint-ranges", "joint range use (2q − q_min − q_max)/(q_max − q_min)");
    let sc = &resolved.scenario;
    for (k, curve) in curves.iter().enumerate() {
        let range = curve.limit == super::margins_serial::RANGE;
        let name = match range {
            true => curve.label.clone(),
            false => format!("{} {}", curve.limit, curve.label),
        };
        let col = format!("{}{}", if range { "q" } else { "tau" }, curve.joint + 1);
        let actual = match (range, curve.limit) {
            (true, _) => sc
                .base
                .serial()
                .and_then(|a| a.base.limits())
                .map(|l| l[curve.joint])
                .map(|[lo, hi]| c.map2(&col, &col, |q, _| (2.0 * q - lo - hi) / (hi - lo))),
            (false, "torque") => sc.joint_bounds.torque.as_ref().map(|b| {
                let b = b[curve.joint];
                c.map2(&col, &col, |x, _| x.abs() / b)
            }),
            _ => None,
        };
        let p = if range { &mut ranges } else { &mut bounds };
        if let Some(a) = actual {
            p.series.push(c.series(&name, &name, "actual", k, &a?));
        }
        let rows = thin::series_rows(&curve.y);
        p.series.push(Series {
            name: name.clone(),
            label: format!("{name} nominal"),
            role: "nominal",
            color: k,
            t: rows.iter().map(|&i| curve.t[i]).collect(),
            y: rows.iter().map(|&i| curve.y[i]).collect(),
        });
    }
    let mut out = Vec::new();
    if !bounds.series.is_empty() {
        bounds.series.push(bound("bound", "bound", 1.0, duration));
        out.push(bounds);
    }
    if !ranges.series.is_empty() {
        ranges.series.push(bound("q_max", "q_max", 1.0, duration));
        ranges.series.push(bound("q_min", "q_min", -1.0, duration));
        out.push(ranges);
    }
    Ok(out)
}

/// Each `[plan.limits]` bound's use (1 = at the bound): along the nominal plan, and along the
/// run where the CSV holds the quantity (|a|, the base speed and the joint torques). `None` without limits.
fn limit_plot(resolved: &Resolved, tr: &Trace) -> Result<Option<Plot>> {
    let sc = &resolved.scenario;
    let limit_base = crate::app::resolve_serial::limit_base(sc)?;
    let mut check = LimitCheck::new(&sc.robot, &limit_base, &sc.plan_limits)?;
    let channels = check.channels().to_vec();
    if channels.is_empty() {
        return Ok(None);
    }
    let duration = resolved.duration();
    let mut maps = Generic::new(&sc.robot)?;
    let t: Vec<f64> = (0..=PLAN_POINTS)
        .map(|i| duration * i as f64 / PLAN_POINTS as f64)
        .collect();
    let mut usage = vec![Vec::with_capacity(t.len()); channels.len()];
    for &ti in &t {
        let (u, _) = check
            .usage_at_time(&resolved.plan, &mut maps, ti)
            .with_context(|| format!("plan limits at t = {ti}"))?;
        for (k, v) in u.into_iter().enumerate() {
            usage[k].push(v);
        }
    }
    let c = Columns { tr };
    let mut p = Plot::new("limits", "use of each [plan.limits] bound (1 = at the bound)");
    for (k, (ch, y)) in channels.iter().zip(usage).enumerate() {
        let name = format!("{} {}", ch.limit(), ch.quantity);
        let actual = match ch.quantity {
            Quantity::Accel => Some(c.map2("ax", "ay", |x, y| x.hypot(y) / ch.bound)?),
            Quantity::BaseSpeed => Some(c.map2("dx0", "dy0", |x, y| x.hypot(y) / ch.bound)?),
            Quantity::Torque(j) => {
                let col = format!("tau{}", j + 1);
                Some(c.map2(&col, &col, |x, _| x.abs() / ch.bound)?)
            }
            _ => None,
        };
        if let Some(a) = actual {
            p.series.push(c.series(&name, &name, "actual", k, &a));
        }
        let rows = thin::series_rows(&y);
        p.series.push(Series {
            name: name.clone(),
            label: format!("{name} nominal"),
            role: "nominal",
            color: k,
            t: rows.iter().map(|&i| t[i]).collect(),
            y: rows.iter().map(|&i| y[i]).collect(),
        });
    }
    p.series.push(bound("bound", "bound", 1.0, duration));
    Ok(Some(p))
}

/// The arm's geometry: base kind and origin, the first actuated link's length (RR, PR), and
/// the passive spacings l_1..l_{n−1} with CP_n's distance l_n.
fn arm(resolved: &Resolved) -> Result<String> {
    let sc = &resolved.scenario;
    let o = sc.base.origin();
    let (first, second) = match &sc.base {
        AnyBase::Two(b) => match b.kind() {
            BaseKind::RR { a1, a2, .. } => (a1, a2),
            BaseKind::PR { a, .. } => (a, 0.0),
            BaseKind::RP | BaseKind::PP => (0.0, 0.0),
        },
        // a serial base's links are drawn from the frames' actuated points
        AnyBase::Serial(_) => (0.0, 0.0),
    };
    Ok(Json::object()
        .field("base", string(&sc.base.name()))
        .field("origin", array(o.iter().map(|&v| exact(v))))
        .field("a1", exact(first))
        .field("a2", exact(second))
        .field("l", array(sc.robot.l().iter().map(|&v| exact(v))))
        .done())
}

/// The frames: CSV rows (full precision) of the configuration and CP_n, actual and planned; for
/// a serial base also every actuated joint's point (`actuated`, as the strobe figures draw them).
fn frames(resolved: &Resolved, tr: &Trace) -> Result<String> {
    let rows = thin::frame_rows(tr.len());
    let mut o = Json::object().field("row", array(rows.iter().map(|r| r.to_string())));
    let mut cols = vec!["t".to_string(), "x0".into(), "y0".into(), "q1".into(), "q2".into()];
    cols.extend((1..=tr.n()).map(|i| format!("th{i}")));
    cols.extend(["cpx", "cpy", "cpx_ref", "cpy_ref", "ex", "ey"].map(String::from));
    for name in &cols {
        let c = tr.col(name)?;
        o = o.field(name, array(rows.iter().map(|&i| exact(c[i]))));
    }
    let sc = &resolved.scenario;
    if sc.base.serial().is_some() {
        let geo = super::geometry::Geometry::new(tr, &sc.robot, &sc.base)?;
        let mut points = Vec::with_capacity(rows.len());
        for &i in &rows {
            let pose = geo.pose(i)?;
            points.push(array(pose.actuated.iter().map(|p| array(p.iter().map(|&v| exact(v))))));
        }
        o = o.field("actuated", array(points));
    }
    Ok(o.done())
}

/// The run's data as one JSON object.
pub(crate) fn run_data(resolved: &Resolved, tr: &Trace, summary: &Summary) -> Result<String> {
    let sc = &resolved.scenario;
    let status = match &summary.stopped {
        Some((t, why)) => format!("stopped at t = {t:.4} s: {why}"),
        None => summary.status().to_string(),
    };
    let s = Json::object()
        .field("maxError", exact(summary.max_error))
        .field("finalError", exact(summary.final_error))
        .field("peakA", exact(summary.peak_a))
        .field("residual", exact(summary.residual))
        .field("minZeta", array(summary.min_lrap.iter().map(|&v| exact(v))))
        .field("status", string(&status))
        .done();
    Ok(Json::object()
        .field("name", string(&sc.name))
        .field("description", string(sc.description.as_deref().unwrap_or("")))
        .field("n", tr.n().to_string())
        .field("duration", exact(resolved.duration()))
        .field("rows", tr.len().to_string())
        .field("summary", s)
        .field("arm", arm(resolved)?)
        .field("frames", frames(resolved, tr)?)
        .field("plots", array(plots(resolved, tr)?.iter().map(Plot::json)))
        .done())
}

/// A page of `mode` ("run", "compare" or "robust") around the inline data blocks `data`.
pub(crate) fn page(title: &str, mode: &str, data: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width\">\n<title>{}</title>\n<style>\n{CSS}</style>\n</head>\n<body data-mode=\"{mode}\">\n<noscript>This page needs JavaScript; the PNG figures in index.html do not.</noscript>\n<div id=\"app\"></div>\n{data}\n<script>\n{JS}</script>\n</body>\n</html>\n",
        super::text::escape(title)
    )
}

/// Writes `dir/view.html` (`dir` the run's staged folder) from the run's CSV `tr`; returns its size in bytes.
pub(crate) fn write_view(resolved: &Resolved, tr: &Trace, summary: &Summary, dir: &Path) -> Result<usize> {
    let data = run_data(resolved, tr, summary)?;
    let html = page(
        &format!("{}: interactive view", resolved.scenario.name),
        "run",
        &format!("{RUN_OPEN}{data}{CLOSE}"),
    );
    write_bytes(&dir.join(VIEW_FILE), html.as_bytes())?;
    Ok(html.len())
}

/// The inline data of a page written by [`write_view`], if `html` is one.
fn data_of(html: &str) -> Option<&str> {
    let start = html.find(RUN_OPEN)? + RUN_OPEN.len();
    let len = html[start..].find(CLOSE)?;
    Some(&html[start..start + len])
}

/// The comparison page of the runs whose `view.html` is in `dirs` (in the index's order):
/// every run's data inline, two of them overlaid at a time. `None` with fewer than two runs.
pub(crate) fn compare_page(dirs: &[&Path]) -> Option<String> {
    let blocks: Vec<String> = dirs
        .iter()
        .filter_map(|d| std::fs::read_to_string(d.join(VIEW_FILE)).ok())
        .filter_map(|h| data_of(&h).map(|d| format!("{RUN_OPEN}{d}{CLOSE}")))
        .collect();
    (blocks.len() >= 2).then(|| page("xynr: compare two runs", "compare", &blocks.join("\n")))
}

#[cfg(test)]
#[path = "view_joint_tests.rs"]
mod joint_tests;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_data_block_is_found_again() {
        let html = page("t", "run", &format!("{RUN_OPEN}{{\"name\":\"a\"}}{CLOSE}"));
        assert_eq!(data_of(&html), Some("{\"name\":\"a\"}"));
        assert_eq!(data_of("<html></html>"), None);
        // the script's own text never ends the data block or its own element early
        assert!(!JS.contains(RUN_OPEN) && !JS.contains("</script") && !CSS.contains("</style"));
    }
}
