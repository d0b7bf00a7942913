//! The feasibility-margin figure of a run: each `[plan.limits]` bound's use along the nominal
//! plan (1 = at the bound), and the LRAP accelerations |ζ_i^(0)| with the margin they must keep.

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
    let flat = |label: String, y: f64, color| Line {
        label,
        t: vec![0.0, duration],
        y: vec![y, y],
        color,
        dashed: true,
    };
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
        lines.push(flat("bound".into(), 1.0, plotters::style::RGBColor(0, 0, 0)));
        panels.push(Panel::linear("use of bound (1 = at the limit)", lines));
    }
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
        zl.push(flat("zeta_margin".into(), m, plotters::style::RGBColor(0, 0, 0)));
    }
    panels.push(Panel::linear("LRAP acceleration (m/s²)", zl));
    let title = format!("{}: {}", sc.name, MARGIN_FIGURE.1);
    draw_panels(&dir.join(MARGIN_FIGURE.0), &title, (0.0, duration), &panels)
}
