//! Stacked time-series panels (linear or log y) drawn with plotters into a PNG, shared by every time plot.

use anyhow::{anyhow, Result};
use plotters::chart::{MeshStyle, SeriesLabelStyle};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// Figure width in pixels (every time plot).
pub const WIDTH: u32 = 960;
/// Height of one panel in pixels.
pub const PANEL_HEIGHT: u32 = 300;
/// Height of the title strip above the panels.
pub const TITLE_HEIGHT: u32 = 44;

/// Figures are drawn at this many times their size and box-filtered down: anti-aliased lines and text.
pub const SUPERSAMPLE: u32 = 2;

/// Line colours, in order (colour-blind friendly, distinct in print).
pub const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// One curve: y against t.
pub struct Line {
    pub label: String,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
    pub color: RGBColor,
    pub dashed: bool,
}

/// One panel: its curves share a y axis.
pub struct Panel {
    pub y_label: String,
    pub lines: Vec<Line>,
    /// Plot |y| on a logarithmic axis.
    pub log: bool,
    /// Draw and label the line y = 0.
    pub zero_line: bool,
}

impl Panel {
    pub fn linear(y_label: impl Into<String>, lines: Vec<Line>) -> Panel {
        Panel {
            y_label: y_label.into(),
            lines,
            log: false,
            zero_line: false,
        }
    }
}

/// Height of a figure with `panels` stacked panels.
pub fn figure_height(panels: usize) -> u32 {
    TITLE_HEIGHT + PANEL_HEIGHT * panels as u32
}

/// A drawing backend's error (plotters, gif) as an anyhow error.
pub(crate) fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e:?}")
}

/// Tick label on an axis spanning [lo, hi]: one format for the whole axis, fixed decimals for
/// ordinary magnitudes, scientific for tiny or huge ones, with as many digits as the tick step needs.
pub fn tick(v: f64, lo: f64, hi: f64) -> String {
    let span = (hi - lo).abs();
    if v == 0.0 || v.abs() < 1e-9 * span {
        return "0".into();
    }
    let mag = lo.abs().max(hi.abs());
    let step = (span / 5.0).max(f64::MIN_POSITIVE);
    if !(1e-2..1e5).contains(&mag) {
        let p = (mag.log10().floor() - step.log10().floor() + 1.0).clamp(0.0, 8.0) as usize;
        return format!("{v:.p$e}");
    }
    let d = (-step.log10()).ceil().clamp(0.0, 10.0) as usize;
    format!("{v:.d$}")
}

/// Finite (min, max) of all lines, padded; never empty.
fn linear_range(lines: &[Line], zero: bool) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for l in lines {
        for &v in &l.y {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let scale = hi.abs().max(lo.abs());
    if span <= 1e-9 * scale.max(1e-300) || span == 0.0 {
        let pad = if scale > 0.0 { 0.05 * scale } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    (lo - 0.06 * span, hi + 0.06 * span)
}

/// Positive (min, max) of |y| over all lines, as whole decades.
fn log_range(lines: &[Line]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi: f64 = 0.0;
    for l in lines {
        for &v in &l.y {
            let a = v.abs();
            if a.is_finite() && a > 0.0 {
                lo = lo.min(a);
                hi = hi.max(a);
            }
        }
    }
    if hi <= 0.0 {
        return (1e-16, 1.0);
    }
    let lo = 10f64.powf(lo.log10().floor());
    let mut hi = 10f64.powf(hi.log10().ceil());
    if hi <= lo {
        hi = lo * 10.0;
    }
    (lo, hi)
}

/// The plot-area corner whose legend-sized box covers the fewest data points.
/// `to_frac` maps a data point to (x, y) fractions of the plot area, y measured upwards.
fn legend_corner(lines: &[Line], to_frac: impl Fn(f64, f64) -> (f64, f64)) -> SeriesLabelPosition {
    let entries = lines.iter().filter(|l| !l.label.is_empty()).count();
    let fracs: Vec<(f64, f64)> = lines
        .iter()
        .flat_map(|l| l.t.iter().zip(&l.y).map(|(&t, &y)| to_frac(t, y)))
        .collect();
    least_covered_corner(entries, 240.0, &fracs)
}

/// The corner for a legend of `entries` lines on a plot area about `height_px` tall (820 px
/// wide) that covers the fewest of the points `fracs` (fractions of the area, y upwards).
pub(super) fn least_covered_corner(entries: usize, height_px: f64, fracs: &[(f64, f64)]) -> SeriesLabelPosition {
    // the legend box: about 210 px wide and 22 px an entry
    let (bw, bh) = (0.2, ((entries as f64 * 22.0 + 14.0) / height_px).min(1.0));
    let corners = [
        (SeriesLabelPosition::UpperRight, 1.0 - bw, 1.0 - bh),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0 - bh),
        (SeriesLabelPosition::LowerRight, 1.0 - bw, 0.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
    ];
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, x0, y0) in corners {
        let hits = fracs
            .iter()
            .filter(|&&(fx, fy)| fx >= x0 - 0.02 && fx <= x0 + bw + 0.02 && fy >= y0 - 0.04 && fy <= y0 + bh + 0.04)
            .count();
        if hits < best.0 {
            best = (hits, pos);
        }
    }
    best.1
}

fn draw_lines<'a, Y>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, Y>>,
    lines: &[Line],
    log_floor: Option<f64>,
    legend: SeriesLabelPosition,
) -> Result<()>
where
    Y: Ranged<ValueType = f64>,
{
    for l in lines {
        let style = ShapeStyle {
            color: l.color.to_rgba(),
            filled: false,
            stroke_width: 2 * S,
        };
        let pts: Vec<(f64, f64)> =
            l.t.iter()
                .zip(&l.y)
                .filter(|(t, y)| t.is_finite() && y.is_finite())
                .map(|(&t, &y)| match log_floor {
                    Some(f) => (t, y.abs().max(f)),
                    None => (t, y),
                })
                .collect();
        let legend_style = style;
        // lines with an empty label get no legend entry
        if l.dashed {
            let ann = chart
                .draw_series(DashedLineSeries::new(pts, 9 * S as i32, 6 * S as i32, style))
                .map_err(err)?;
            if !l.label.is_empty() {
                ann.label(l.label.clone()).legend(move |(x, y)| {
                    plotters::element::DashedPathElement::new(
                        vec![(x, y), (x + 28 * S as i32, y)],
                        9 * S as i32,
                        6 * S as i32,
                        legend_style,
                    )
                });
            }
        } else {
            let ann = chart.draw_series(LineSeries::new(pts, style)).map_err(err)?;
            if !l.label.is_empty() {
                ann.label(l.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 28 * S as i32, y)], legend_style));
            }
        }
    }
    house_legend(&mut chart.configure_series_labels())
        .position(legend)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Writes RGB8 pixels as a PNG (the png crate; no image library), under a temporary name renamed
/// into place once complete, so that an index never links a 0-byte or half-written figure.
pub fn save_png(path: &Path, (w, h): (u32, u32), rgb: &[u8]) -> Result<()> {
    crate::app::command::staged::write_file(path, |file| {
        let mut enc = png::Encoder::new(file, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Default);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
        Ok(())
    })
}

/// Draws stacked panels sharing the time axis `x_range` (s) into a PNG at `path`.
pub fn draw_panels(path: &Path, title: &str, x_range: (f64, f64), panels: &[Panel]) -> Result<()> {
    draw_panels_against(path, title, "t (s)", x_range, panels)
}

/// [`draw_panels`] against another x axis than time, labelled `x_label` (a sweep's field).
pub fn draw_panels_against(
    path: &Path,
    title: &str,
    x_label: &str,
    x_range: (f64, f64),
    panels: &[Panel],
) -> Result<()> {
    let size = (WIDTH, figure_height(panels.len()));
    let big = (size.0 * S, size.1 * S);
    let mut rgb = vec![255u8; (big.0 * big.1 * 3) as usize];
    draw_panels_into(&mut rgb, big, title, x_label, x_range, panels)?;
    save_png(path, size, &downsample(&rgb, big, S))
}

/// Box-filters an RGB8 image of size `big` by `k` in each direction.
pub fn downsample(rgb: &[u8], big: (u32, u32), k: u32) -> Vec<u8> {
    if k == 1 {
        return rgb.to_vec();
    }
    let (w, h) = ((big.0 / k) as usize, (big.1 / k) as usize);
    let (bw, k) = (big.0 as usize, k as usize);
    let mut out = vec![0u8; w * h * 3];
    let n = (k * k) as u32;
    for y in 0..h {
        for x in 0..w {
            let mut acc = [0u32; 3];
            for dy in 0..k {
                let row = ((y * k + dy) * bw + x * k) * 3;
                for px in rgb[row..row + 3 * k].chunks_exact(3) {
                    acc[0] += px[0] as u32;
                    acc[1] += px[1] as u32;
                    acc[2] += px[2] as u32;
                }
            }
            let o = (y * w + x) * 3;
            for c in 0..3 {
                out[o + c] = ((acc[c] + n / 2) / n) as u8;
            }
        }
    }
    out
}

const S: u32 = SUPERSAMPLE;

/// The house style of a chart's mesh (the run's panels, the robustness and the comparison
/// figures): label sizes, a black axis, faint bold grid lines and no light ones.
pub(super) fn house_mesh<'m, 'a, 'b, X: Ranged, Y: Ranged, DB: DrawingBackend>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB> {
    mesh.axis_desc_style(("sans-serif", 18 * S))
        .label_style(("sans-serif", 15 * S))
        .axis_style(ShapeStyle {
            color: BLACK.to_rgba(),
            filled: false,
            stroke_width: S,
        })
        .bold_line_style(ShapeStyle {
            color: BLACK.mix(0.15),
            filled: false,
            stroke_width: S / 2 + S % 2,
        })
        .light_line_style(WHITE.mix(0.0))
}

/// The house style of a chart's legend box (the run's panels and the comparison figure): a
/// translucent white box with a grey border, the label font and the swatch width.
pub(super) fn house_legend<'m, 'a, 'b, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    labels: &'m mut SeriesLabelStyle<'a, 'b, DB, CT>,
) -> &'m mut SeriesLabelStyle<'a, 'b, DB, CT> {
    labels
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .label_font(("sans-serif", 16 * S))
        .legend_area_size(34 * S)
        .margin(10 * S)
}

fn draw_panels_into(
    rgb: &mut [u8],
    size: (u32, u32),
    title: &str,
    x_label: &str,
    x_range: (f64, f64),
    panels: &[Panel],
) -> Result<()> {
    let root = BitMapBackend::with_buffer(rgb, size).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, body) = root.split_vertically(TITLE_HEIGHT * S);
    top.draw(&Text::new(
        title.to_string(),
        (16 * S as i32, 10 * S as i32),
        ("sans-serif", 22 * S).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    let areas = body.split_evenly((panels.len().max(1), 1));
    for (area, p) in areas.iter().zip(panels) {
        draw_panel_against(area, x_label, x_range, p)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Draws one panel against the time axis `x_range` (s) into `area` (supersampled pixels).
pub fn draw_panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, x_range: (f64, f64), p: &Panel) -> Result<()> {
    draw_panel_against(area, "t (s)", x_range, p)
}

/// [`draw_panel`] against the x axis `x_label`.
fn draw_panel_against(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    x_label: &str,
    x_range: (f64, f64),
    p: &Panel,
) -> Result<()> {
    let (x0, x1) = x_range;
    let xspan = x1 - x0;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_left(10 * S)
        .margin_right(24 * S)
        .margin_top(8 * S)
        .margin_bottom(6 * S)
        .x_label_area_size(46 * S)
        .y_label_area_size(96 * S);
    if p.log {
        let (lo, hi) = log_range(&p.lines);
        let mut chart = builder.build_cartesian_2d(x0..x1, (lo..hi).log_scale()).map_err(err)?;
        house_mesh(&mut chart.configure_mesh())
            .x_desc(x_label)
            .y_desc(p.y_label.as_str())
            .set_all_tick_mark_size(5 * S)
            .x_label_formatter(&|v| tick(*v, x0, x1))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(err)?;
        let (llo, lhi) = (lo.log10(), hi.log10());
        let legend = legend_corner(&p.lines, |t, y| {
            ((t - x0) / xspan, (y.abs().max(lo).log10() - llo) / (lhi - llo))
        });
        draw_lines(&mut chart, &p.lines, Some(lo), legend)?;
    } else {
        let (lo, hi) = linear_range(&p.lines, p.zero_line);
        let yspan = hi - lo;
        let mut chart = builder.build_cartesian_2d(x0..x1, lo..hi).map_err(err)?;
        house_mesh(&mut chart.configure_mesh())
            .x_desc(x_label)
            .y_desc(p.y_label.as_str())
            .set_all_tick_mark_size(5 * S)
            .x_label_formatter(&|v| tick(*v, x0, x1))
            .y_label_formatter(&|v| tick(*v, lo, hi))
            .draw()
            .map_err(err)?;
        if p.zero_line {
            chart
                .draw_series(LineSeries::new(
                    vec![(x0, 0.0), (x1, 0.0)],
                    ShapeStyle {
                        color: BLACK.to_rgba(),
                        filled: false,
                        stroke_width: 2 * S,
                    },
                ))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    "zero line",
                    (x0 + 0.01 * xspan, 0.0),
                    ("sans-serif", 15 * S)
                        .into_font()
                        .color(&BLACK)
                        .pos(Pos::new(HPos::Left, VPos::Bottom)),
                )))
                .map_err(err)?;
        }
        let legend = legend_corner(&p.lines, |t, y| ((t - x0) / xspan, (y - lo) / yspan));
        draw_lines(&mut chart, &p.lines, None, legend)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.0, -1.0, 1.0), "0");
        assert_eq!(tick(4.0, 0.0, 10.0), "4");
        assert_eq!(tick(1.52, 1.51, 1.63), "1.52");
        assert_eq!(tick(9.81002, 9.80999, 9.81011), "9.81002");
        assert_eq!(tick(-6.0e-4, -7e-4, 7e-4), "-6.0e-4");
        assert_eq!(tick(-1.0e-3, -1.1e-3, 2e-4), "-1.00e-3");
        assert_eq!(tick(-1.0e-17, -0.5, 0.5), "0");
    }
}
