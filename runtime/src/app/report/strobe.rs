//! Stroboscopic views (the paper's Figures 10 and 22): snapshots of the arm at even time steps with the CP_n path.

use super::geometry::{fit_bounds, Geometry, Pose};
use super::plot::err;
use super::trace::Trace;
use crate::plan::keep_out::Zone;
use anyhow::Result;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Stroboscopic figure size (pixels).
pub const STROBE_SIZE: (u32, u32) = (800, 840);
/// Number of snapshots (even time steps from start to end, both included).
const SNAPSHOTS: usize = 21;

/// File name and caption of the two views.
pub const STROBE_FIGURES: [(&str, &str); 2] = [
    (
        "strobe_passive.png",
        "Stroboscopic view of the passive links, CP_n path actual (red) and planned (dashed)",
    ),
    (
        "strobe_arm.png",
        "Stroboscopic view of the whole arm, actuated links (grey) from the base origin",
    ),
];

/// Colour ramp for snapshot `s` in [0, 1] (light at the start, dark at the end).
fn ramp(from: (u8, u8, u8), to: (u8, u8, u8), s: f64) -> RGBColor {
    let m = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * s.clamp(0.0, 1.0)).round() as u8;
    RGBColor(m(from.0, to.0), m(from.1, to.1), m(from.2, to.2))
}

pub(crate) fn passive_color(s: f64) -> RGBColor {
    ramp((160, 195, 235), (8, 40, 125), s)
}

pub(crate) fn actuated_color(s: f64) -> RGBColor {
    ramp((205, 205, 205), (80, 80, 80), s)
}

/// Which part of a scene to draw: the animation draws the static background once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    /// Everything.
    All,
    /// Axes, grid, slide rail and planned CP_n path.
    Background,
    /// Actual CP_n path, the arm poses and the base origin.
    Foreground,
}

/// What one scene shows.
pub struct Scene<'a> {
    pub bounds: ((f64, f64), (f64, f64)),
    pub cp_planned: &'a [(f64, f64)],
    pub cp_actual: &'a [(f64, f64)],
    /// Poses with their ramp value in [0, 1].
    pub poses: Vec<(Pose, f64)>,
    pub with_arm: bool,
    pub rail: Option<([f64; 2], [f64; 2])>,
    pub origin: [f64; 2],
    /// Base font size in pixels.
    pub font: u32,
    pub line_width: u32,
    pub layer: Layer,
    /// Pixel scale of margins (the supersampling factor).
    pub scale: u32,
    /// Keep-out zones, shaded in the background.
    pub zones: &'a [Zone],
}

/// Draws a scene (axes in metres, equal scale) into `area`.
pub fn draw_scene(area: &DrawingArea<BitMapBackend<'_>, Shift>, sc: &Scene<'_>) -> Result<()> {
    let ((x0, x1), (y0, y1)) = sc.bounds;
    let f = sc.font;
    let mut chart = ChartBuilder::on(area)
        .margin(8 * sc.scale)
        .margin_right(16 * sc.scale)
        .x_label_area_size(f * 3)
        .y_label_area_size(f * 4)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let w = sc.line_width;
    if sc.layer != Layer::Foreground {
        draw_background(&mut chart, sc)?;
    }
    if sc.layer == Layer::Background {
        return Ok(());
    }
    chart
        .draw_series(LineSeries::new(
            sc.cp_actual.iter().copied(),
            ShapeStyle {
                color: RGBColor(214, 39, 40).to_rgba(),
                filled: false,
                stroke_width: w,
            },
        ))
        .map_err(err)?;
    for (pose, s) in &sc.poses {
        if sc.with_arm {
            let pts: Vec<(f64, f64)> = pose.actuated.iter().map(|p| (p[0], p[1])).collect();
            draw_chain(&mut chart, &pts, pts.len(), actuated_color(*s), w)?;
        }
        let c = passive_color(*s);
        let pts: Vec<(f64, f64)> = pose.passive.iter().map(|p| (p[0], p[1])).collect();
        // the tip is drawn as a ring below, not as a filled joint
        draw_chain(&mut chart, &pts, pts.len() - 1, c, w)?;
        let tip = pts[pts.len() - 1];
        chart
            .draw_series(std::iter::once(Circle::new(
                tip,
                w + w / 2,
                ShapeStyle {
                    color: c.to_rgba(),
                    filled: false,
                    stroke_width: sc.scale,
                },
            )))
            .map_err(err)?;
    }
    if sc.with_arm {
        let o = (sc.origin[0], sc.origin[1]);
        let d = 0.012 * (x1 - x0);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(o.0 - d, o.1 - d), (o.0 + d, o.1 + d)],
                BLACK.filled(),
            )))
            .map_err(err)?;
    }
    Ok(())
}

/// One link chain of a pose: the polyline through `pts` and a filled dot on each of its first `joints` points.
fn draw_chain(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    pts: &[(f64, f64)],
    joints: usize,
    c: RGBColor,
    w: u32,
) -> Result<()> {
    chart
        .draw_series(LineSeries::new(
            pts.iter().copied(),
            ShapeStyle {
                color: c.to_rgba(),
                filled: false,
                stroke_width: w + w / 2,
            },
        ))
        .map_err(err)?;
    chart
        .draw_series(pts[..joints].iter().map(|&p| Circle::new(p, w + w / 2, c.filled())))
        .map_err(err)?;
    Ok(())
}

fn draw_background(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    sc: &Scene<'_>,
) -> Result<()> {
    let ((x0, x1), _) = sc.bounds;
    let f = sc.font;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .axis_desc_style(("sans-serif", f + 2))
        .label_style(("sans-serif", f))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(ShapeStyle {
            color: BLACK.mix(0.1),
            filled: false,
            stroke_width: sc.scale,
        })
        .axis_style(ShapeStyle {
            color: BLACK.to_rgba(),
            filled: false,
            stroke_width: sc.scale,
        })
        .set_all_tick_mark_size(5 * sc.scale)
        .draw()
        .map_err(err)?;
    let w = sc.line_width;
    if let Some((a, b)) = sc.rail {
        let pad = 0.02 * (x1 - x0);
        chart
            .draw_series(LineSeries::new(
                vec![(a[0] - pad, a[1]), (b[0] + pad, b[1])],
                ShapeStyle {
                    color: BLACK.mix(0.6),
                    filled: false,
                    stroke_width: 2 * w,
                },
            ))
            .map_err(err)?;
    }
    for z in sc.zones {
        let outline: Vec<(f64, f64)> = zone_outline(std::slice::from_ref(z)).map(|p| (p[0], p[1])).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline.clone(),
                RGBColor(214, 39, 40).mix(0.18),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                outline
                    .iter()
                    .copied()
                    .chain(outline.first().copied())
                    .collect::<Vec<_>>(),
                ShapeStyle {
                    color: RGBColor(214, 39, 40).mix(0.8),
                    filled: false,
                    stroke_width: w,
                },
            )))
            .map_err(err)?;
    }
    chart
        .draw_series(DashedLineSeries::new(
            sc.cp_planned.iter().copied(),
            8 * sc.scale as i32,
            6 * sc.scale as i32,
            ShapeStyle {
                color: BLACK.to_rgba(),
                filled: false,
                stroke_width: w,
            },
        ))
        .map_err(err)?;
    Ok(())
}

/// A polyline in metres.
pub type Path2 = Vec<(f64, f64)>;

/// The outline of each zone in metres (a box's four corners, a circle as 72 points).
pub fn zone_outline(zones: &[Zone]) -> impl Iterator<Item = [f64; 2]> + '_ {
    zones.iter().flat_map(|z| match *z {
        Zone::Box { min, max } => vec![min, [max[0], min[1]], max, [min[0], max[1]]],
        Zone::Circle { center, radius } => (0..72)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 72.0;
                [center[0] + radius * a.cos(), center[1] + radius * a.sin()]
            })
            .collect(),
    })
}

/// CP_n paths (actual, planned) from the trace, decimated.
pub fn cp_paths(tr: &Trace, max_points: usize) -> Result<(Path2, Path2)> {
    let idx = tr.decimate(max_points);
    let (cx, cy, rx, ry) = (tr.col("cpx")?, tr.col("cpy")?, tr.col("cpx_ref")?, tr.col("cpy_ref")?);
    Ok((
        idx.iter().map(|&i| (cx[i], cy[i])).collect(),
        idx.iter().map(|&i| (rx[i], ry[i])).collect(),
    ))
}

/// Every point a view shows, for its bounds.
pub fn scene_points<'a>(
    poses: impl Iterator<Item = &'a Pose>,
    with_arm: bool,
    cp: &[(f64, f64)],
    planned: &[(f64, f64)],
    rail: Option<([f64; 2], [f64; 2])>,
) -> Vec<[f64; 2]> {
    let mut pts: Vec<[f64; 2]> = Vec::new();
    for p in poses {
        pts.extend(&p.passive);
        if with_arm {
            pts.extend(&p.actuated);
        }
    }
    pts.extend(cp.iter().chain(planned).map(|&(x, y)| [x, y]));
    if with_arm {
        if let Some((a, b)) = rail {
            pts.push(a);
            pts.push(b);
        }
    }
    pts
}

/// Draws stroboscopic view `which` (0: passive links, 1: whole arm) of run `name` into `dir`.
pub fn draw_strobe(which: usize, tr: &Trace, geo: &Geometry<'_>, name: &str, dir: &Path) -> Result<()> {
    let (file, caption) = STROBE_FIGURES[which];
    let with_arm = which == 1;
    let rows = tr.at_even_times(SNAPSHOTS);
    let last = rows.len().saturating_sub(1).max(1) as f64;
    let poses: Vec<(Pose, f64)> = rows
        .iter()
        .enumerate()
        .map(|(k, &i)| Ok((geo.pose(i)?, k as f64 / last)))
        .collect::<Result<_>>()?;
    let (cp, planned) = cp_paths(tr, 1500)?;
    let rail = if with_arm { geo.rail() } else { None };
    let (w, h) = STROBE_SIZE;
    let title_h = 64;
    let font = 16;
    // plot area in pixels: image less margins and label areas (see draw_scene)
    let pw = w as f64 - 8.0 - 16.0 - (font * 4) as f64;
    let ph = (h - title_h) as f64 - 16.0 - (font * 3) as f64;
    let bounds = fit_bounds(
        scene_points(poses.iter().map(|p| &p.0), with_arm, &cp, &planned, rail)
            .into_iter()
            .chain(with_arm.then(|| geo.origin()))
            .chain(zone_outline(geo.zones())),
        pw,
        ph,
    );
    let k = super::plot::SUPERSAMPLE;
    let big = (w * k, h * k);
    let ki = k as i32;
    let mut rgb = vec![255u8; (big.0 * big.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, big).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(title_h * k);
        top.draw(&Text::new(
            format!("{name}: {}", if with_arm { "whole arm" } else { "passive links" }),
            (14 * ki, 8 * ki),
            ("sans-serif", 22 * k).into_font().color(&BLACK),
        ))
        .map_err(err)?;
        let t = tr.t();
        let dt = (t[t.len() - 1] - t[0]) / (SNAPSHOTS - 1) as f64;
        let zones = if geo.zones().is_empty() {
            ""
        } else {
            "; keep-out zones shaded"
        };
        let legend = format!(
            "{} snapshots every {dt:.2} s, light → dark with time; CP_n actual red, planned dashed{zones}",
            rows.len()
        );
        top.draw(&Text::new(
            legend,
            (14 * ki, 38 * ki),
            ("sans-serif", 16 * k).into_font().color(&BLACK.mix(0.8)),
        ))
        .map_err(err)?;
        let _ = caption;
        draw_scene(
            &body,
            &Scene {
                bounds,
                cp_planned: &planned,
                cp_actual: &cp,
                poses,
                with_arm,
                rail,
                origin: geo.origin(),
                font: font * k,
                line_width: 2 * k,
                layer: Layer::All,
                scale: k,
                zones: geo.zones(),
            },
        )?;
        root.present().map_err(err)?;
    }
    super::plot::save_png(&dir.join(file), (w, h), &super::plot::downsample(&rgb, big, k))
}
