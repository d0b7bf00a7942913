//! Figures, animation and the static HTML report of runs, drawn in pure Rust (plotters, embedded DejaVu font).
//!
//! [`render_run`] reads a run's CSV back and draws the PNGs (with `plan_compare.png` when the
//! plan is optimised), `arm.gif`, the interactive `view.html` and the index entry of `DIR/NAME/`
//! into a staged folder; `html::rebuild` writes `DIR/index.html` linking every run's summary,
//! figures, interactive view and scenario text, and `DIR/compare.html` overlaying any two runs.

pub mod compare;
pub mod figures;
pub(crate) mod geometry;
pub mod gif;
pub(crate) mod html;
pub(crate) mod json;
pub mod margins;
pub mod margins_serial;
pub mod plot;
pub(crate) mod robust;
pub(crate) mod robust_view;
pub mod strobe;
pub(crate) mod sweep;
pub(crate) mod text;
pub mod thin;
pub(crate) mod trace;
pub mod view;
pub(crate) mod work_precision;

use crate::app::resolve::Resolved;
use crate::app::run::Summary;
use anyhow::{Context, Result};
use std::path::Path;
use std::sync::Once;

pub use geometry::Geometry;
pub use trace::Trace;

/// Drawing steps per run (each time figure, each stroboscopic view, the margins, the animation
/// and the interactive view), for progress bars.
const STEPS: usize = figures::TIME_FIGURES.len() + strobe::STROBE_FIGURES.len() + 3;

/// Drawing steps of a run of `sc`: `STEPS`, and the plan comparison when the plan is optimised.
pub fn steps(sc: &crate::app::scenario::Scenario) -> usize {
    STEPS + usize::from(sc.optimizes())
}

/// The font family name every figure uses; DejaVu Sans, embedded, registered once.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        use plotters::style::FontStyle;
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// What was drawn for one run (paths relative to the output directory).
#[derive(Debug, Clone)]
pub struct RunReport {
    pub name: String,
    pub description: Option<String>,
    pub source: String,
    pub summary: Summary,
    /// (relative path, caption) of each PNG.
    pub figures: Vec<(String, String)>,
    /// Relative path of the animation.
    pub animation: String,
    pub frames: usize,
    /// Relative path of the run's CSV.
    pub csv: String,
    /// Relative path of the interactive view and its size in bytes.
    pub view: String,
    pub view_bytes: usize,
}

/// Every file name drawn into `DIR/NAME/` (PNGs then the GIF).
pub fn file_names() -> Vec<&'static str> {
    figures::TIME_FIGURES
        .iter()
        .map(|f| f.0)
        .chain(strobe::STROBE_FIGURES.iter().map(|f| f.0))
        .chain([margins::MARGIN_FIGURE.0, gif::GIF_FILE])
        .collect()
}

/// Draws every figure and the animation of a run of `resolved` whose CSV is at `csv` into `dir` (the run's
/// staged folder, published as `DIR/NAME/`), with its index entry; `csv_name` is the CSV's name
/// in the output directory, for the page's link. `progress` is called with each file name once
/// it is written.
pub fn render_run(
    resolved: &Resolved,
    csv: &Path,
    csv_name: &str,
    dir: &Path,
    summary: &Summary,
    progress: &mut dyn FnMut(&str),
) -> Result<RunReport> {
    register_font();
    let sc = &resolved.scenario;
    // a stopped run is drawn under NAME.stopped
    crate::app::scenario::check_output_name(&sc.name)?;
    let tr = Trace::read(csv)?;
    let t = tr.t();
    let x_range = (t[0], t[t.len() - 1].max(t[0] + resolved.duration()));
    let mut figs = Vec::new();
    for (k, (file, caption)) in figures::TIME_FIGURES.iter().enumerate() {
        figures::draw_time_figure(k, &tr, &sc.name, x_range, dir).with_context(|| format!("{}/{file}", sc.name))?;
        figs.push((format!("{}/{file}", sc.name), caption.to_string()));
        progress(file);
    }
    let geo = geometry::Geometry::new(&tr, &sc.robot, &sc.base)?.with_zones(&sc.keep_out);
    for (k, (file, caption)) in strobe::STROBE_FIGURES.iter().enumerate() {
        strobe::draw_strobe(k, &tr, &geo, &sc.name, dir).with_context(|| format!("{}/{file}", sc.name))?;
        figs.push((format!("{}/{file}", sc.name), caption.to_string()));
        progress(file);
    }
    margins::draw_margins(resolved, dir).with_context(|| format!("{}/{}", sc.name, margins::MARGIN_FIGURE.0))?;
    figs.push((
        format!("{}/{}", sc.name, margins::MARGIN_FIGURE.0),
        margins::MARGIN_FIGURE.1.to_string(),
    ));
    progress(margins::MARGIN_FIGURE.0);
    if let Some(o) = &resolved.optimization {
        // the minimal plan (dashed) beside the optimised one the run tracked (solid)
        let file = compare::COMPARE_FIGURE.0;
        compare::draw_plan_compare(
            &sc.name,
            &sc.robot,
            &o.minimal,
            &resolved.plan,
            sc.plan_limits.accel,
            dir,
        )
        .with_context(|| format!("{}/{file}", sc.name))?;
        figs.push((format!("{}/{file}", sc.name), compare::COMPARE_FIGURE.1.to_string()));
        progress(file);
    }
    let frames = gif::draw_gif(&tr, &geo, &sc.name, dir).with_context(|| format!("{}/{}", sc.name, gif::GIF_FILE))?;
    progress(gif::GIF_FILE);
    let view_bytes =
        view::write_view(resolved, &tr, summary, dir).with_context(|| format!("{}/{}", sc.name, view::VIEW_FILE))?;
    progress(view::VIEW_FILE);
    let report = RunReport {
        name: sc.name.clone(),
        description: sc.description.clone(),
        source: sc.source.clone(),
        summary: summary.clone(),
        figures: figs,
        animation: format!("{}/{}", sc.name, gif::GIF_FILE),
        frames,
        csv: csv_name.to_string(),
        view: format!("{}/{}", sc.name, view::VIEW_FILE),
        view_bytes,
    };
    html::stage_run_entry(dir, &report)?;
    Ok(report)
}
