//! The feasibility-margin figure of a run: each `[plan.limits]` bound's use along the nominal
//! plan (1 = at the bound), and the LRAP accelerations |ζ_i^(0)| with the margin they must keep;
//! for a serial base also its per-joint bounds and joint ranges along the plan's joint
//! trajectory ([`super::margins_serial`]), one panel per kind of bound.

use super::margins_serial::{joint_curves, JointCurve, RANGE};
use super::plot::{draw_panels, Line, Panel, COLORS};
use crate::app::resolve::Resolved;
use crate::maps::generic::Generic;
use crate::plan::limits::LimitCheck;
use anyhow::{Context, Result};
use std::path::Path;

/// File name and caption of the margin figure.
pub const MARGIN_FIGURE: (&str, &str) = (
    "margins.png",
    "use of each plan limit (fraction of its bound) and the ζ margins along the plan",
);

/// Points per curve: enough to show every peak of a degree 4n+3 polynomial.
const POINTS: usize = 600;

/// Draws `DIR/margins.png` for the resolved scenario: the figure shows its nominal plan.
pub fn draw_margins(resolved: &Resolved, dir: &Path) -> Result<()> {
    let panels = margin_panels(resolved)?;
    let title = format!("{}: {}", resolved.scenario.name, MARGIN_FIGURE.1);
    draw_panels(&dir.join(MARGIN_FIGURE.0), &title, (0.0, resolved.duration()), &panels)
}

/// A dashed horizontal line over [0, duration].
fn flat(label: String, y: f64, duration: f64) -> Line {
    Line {
        label,
        t: vec![0.0, duration],
        y: vec![y, y],
        color: plotters::style::RGBColor(0, 0, 0),
        dashed: true,
    }
}

/// The panels of `margins.png`, top to bottom: the base-point bounds' use (when any is given),
/// for a serial base one panel per kind of per-joint bound (`joint_speed`, `joint_accel`,
/// `torque`, the joint ranges), and the ζ margins.
pub fn margin_panels(resolved: &Resolved) -> Result<Vec<Panel>> {
    let (sc, plan, duration) = (&resolved.scenario, &resolved.plan, resolved.duration());
    let mut maps = Generic::new(&sc.robot)?;
    let limit_base = crate::app::resolve_serial::limit_base(sc)?;
    let mut check = LimitCheck::new(&sc.robot, &limit_base, &sc.plan_limits)?;
    let t: Vec<f64> = (0..=POINTS).map(|i| duration * i as f64 / POINTS as f64).collect();
    let channels = check.channels().to_vec();
    let mut usage = vec![Vec::with_capacity(t.len()); channels.len()];
    let mut lrap = vec![Vec::with_capacity(t.len()); sc.n()];
    let mut out = crate::maps::FlatOutput::new(sc.n());
    for &ti in &t {
        let (u, _) = check
            .usage_at_time(plan, &mut maps, ti)
            .with_context(|| format!("plan limits at t = {ti}"))?;
        for (k, v) in u.into_iter().enumerate() {
            usage[k].push(v);
        }
        plan.reference_at(&mut maps, ti, &mut out)?;
        for (i, z) in out.lrap.iter().enumerate() {
            lrap[i].push(z.abs());
        }
    }
    let mut panels = Vec::new();
    if !channels.is_empty() {
        let mut lines: Vec<Line> = channels
            .iter()
            .zip(usage)
            .enumerate()
            .map(|(k, (c, y))| Line {
                label: format!("{} {}", c.field(), c.quantity),
                t: t.clone(),
                y,
                color: COLORS[k % COLORS.len()],
                dashed: false,
            })
            .collect();
        lines.push(flat("bound".into(), 1.0, duration));
        panels.push(Panel::linear("use of bound (1 = at the limit)", lines));
    }
    panels.extend(joint_panels(joint_curves(resolved)?, duration));
    let mut zl: Vec<Line> = lrap
        .into_iter()
        .enumerate()
        .map(|(i, y)| Line {
            label: format!("|ζ_{}^(0)|", i + 1),
            t: t.clone(),
            y,
            color: COLORS[i % COLORS.len()],
            dashed: false,
        })
        .collect();
    if let Some(m) = sc.plan_limits.zeta_margin {
        zl.push(flat("zeta_margin".into(), m, duration));
    }
    panels.push(Panel::linear("LRAP acceleration (m/s²)", zl));
    Ok(panels)
}

/// One panel per kind of a serial base's per-joint curves, in their order, a colour per joint:
/// a bound's use with the line at 1, a range's use with the lines at −1 (q_min) and 1 (q_max).
fn joint_panels(curves: Vec<JointCurve>, duration: f64) -> Vec<Panel> {
    let mut panels: Vec<(&'static str, Vec<Line>)> = Vec::new();
    for c in curves {
        let line = Line {
            label: c.label,
            t: c.t,
            y: c.y,
            color: COLORS[c.joint % COLORS.len()],
            dashed: false,
        };
        match panels.last_mut() {
            Some((limit, lines)) if *limit == c.limit => lines.push(line),
            _ => panels.push((c.limit, vec![line])),
        }
    }
    panels
        .into_iter()
        .map(|(limit, mut lines)| match limit {
            RANGE => {
                lines.push(flat("q_max".into(), 1.0, duration));
                lines.push(flat("q_min".into(), -1.0, duration));
                Panel::linear("joint range (±1 at its ends)", lines)
            }
            _ => {
                lines.push(flat("bound".into(), 1.0, duration));
                Panel::linear(format!("{limit} / bound"), lines)
            }
        })
        .collect()
}
