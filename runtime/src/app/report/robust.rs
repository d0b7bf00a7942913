//! The figures and the HTML section of a robustness sweep (`xynr robust`): per criterion, the
//! final CP error of every trial against the perturbed value on a log scale, with the success
//! threshold as a dashed line, successes as filled circles and failures as crosses.

use super::plot::{downsample, err, house_mesh, save_png, COLORS, SUPERSAMPLE, WIDTH};
use crate::app::robust::{overall, Criterion, Outcome, Parameter, Score, Spec};
use anyhow::{Context, Result};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

const S: u32 = SUPERSAMPLE;
/// Height of one panel (px).
const PANEL: u32 = 340;
const TITLE: u32 = 44;

/// One trial of a series: (value, final error, success).
type Point = (f64, f64, bool);

/// One panel: its series share the x axis (the perturbed value).
struct Panel {
    x_label: String,
    /// (label, points (value, final error, success)).
    series: Vec<(String, Vec<Point>)>,
}

/// The panels of one criterion: the model criterion has one for the factors on m, d, I and one
/// for the hinge offsets (different x scales); every other criterion one.
fn panels(c: Criterion, outcomes: &[&Outcome]) -> Vec<Panel> {
    let mut factor = Panel {
        x_label: "factor on the plant's value (1 = nominal)".into(),
        series: Vec::new(),
    };
    let mut hinge = Panel {
        x_label: "hinge offset from the centre of percussion / joint spacing".into(),
        series: Vec::new(),
    };
    let mut single = Panel {
        x_label: c.value_label().into(),
        series: Vec::new(),
    };
    for o in outcomes {
        let t = &o.trial;
        let panel = match c {
            Criterion::Model if matches!(t.parameter, Parameter::Hinge(_)) => &mut hinge,
            Criterion::Model => &mut factor,
            _ => &mut single,
        };
        let label = if c == Criterion::Model {
            t.parameter.to_string()
        } else {
            format!("repetition {}", t.repetition + 1)
        };
        let p = (t.value, o.final_error, o.success);
        match panel.series.iter_mut().find(|s| s.0 == label) {
            Some(s) => s.1.push(p),
            None => panel.series.push((label, vec![p])),
        }
    }
    [factor, hinge, single]
        .into_iter()
        .filter(|p| !p.series.is_empty())
        .collect()
}

/// Decade range covering the finite positive errors and the threshold.
fn y_range(ps: &[Panel], threshold: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (threshold, threshold);
    for p in ps {
        for (_, pts) in &p.series {
            for &(_, e, _) in pts {
                if e.is_finite() && e > 0.0 {
                    lo = lo.min(e);
                    hi = hi.max(e);
                }
            }
        }
    }
    let lo = 10f64.powf(lo.max(1e-16).log10().floor());
    let hi = 10f64.powf(hi.log10().ceil() + if hi == threshold { 1.0 } else { 0.0 });
    (lo, if hi > lo { hi } else { lo * 10.0 })
}

/// An x tick: as many decimals as the plotted span needs for ticks a twentieth of it apart
/// (plotters puts them at 1, 2 or 5 times a power of ten), trailing zeros dropped.
fn value_tick(v: f64, span: f64) -> String {
    let d = (-(span / 20.0).log10()).ceil().clamp(0.0, 12.0) as usize;
    let s = format!("{v:.d$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Draws the figure of criterion `c` into `path`.
fn draw_criterion(path: &Path, title: &str, c: Criterion, outcomes: &[&Outcome], threshold: f64) -> Result<()> {
    super::register_font();
    let ps = panels(c, outcomes);
    let size = (WIDTH, TITLE + PANEL * ps.len().max(1) as u32);
    let big = (size.0 * S, size.1 * S);
    let mut rgb = vec![255u8; (big.0 * big.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, big).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(TITLE * S);
        top.draw(&Text::new(
            title.to_string(),
            (16 * S as i32, 10 * S as i32),
            ("sans-serif", 22 * S).into_font().color(&BLACK),
        ))
        .map_err(err)?;
        let (ylo, yhi) = y_range(&ps, threshold);
        for (area, p) in body.split_evenly((ps.len().max(1), 1)).iter().zip(&ps) {
            let xs = p.series.iter().flat_map(|s| s.1.iter().map(|q| q.0));
            let (xmin, xmax) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
            let pad = if xmax > xmin {
                0.04 * (xmax - xmin)
            } else {
                0.1 * xmin.abs().max(1e-3)
            };
            let (x0, x1) = (xmin - pad, xmax + pad);
            let mut chart = ChartBuilder::on(area)
                .margin_left(10 * S)
                .margin_right(24 * S)
                .margin_top(8 * S)
                .margin_bottom(6 * S)
                .x_label_area_size(46 * S)
                .y_label_area_size(96 * S)
                .build_cartesian_2d(x0..x1, (ylo..yhi).log_scale())
                .map_err(err)?;
            house_mesh(&mut chart.configure_mesh())
                .x_desc(p.x_label.as_str())
                .y_desc("final CP error (m)")
                .x_label_formatter(&|v| value_tick(*v, x1 - x0))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()
                .map_err(err)?;
            let dash = ShapeStyle {
                color: BLACK.to_rgba(),
                filled: false,
                stroke_width: 2 * S,
            };
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(x0, threshold), (x1, threshold)],
                    9 * S as i32,
                    6 * S as i32,
                    dash,
                ))
                .map_err(err)?
                .label(format!("threshold {threshold} m"))
                .legend(move |(x, y)| {
                    plotters::element::DashedPathElement::new(
                        vec![(x, y), (x + 28 * S as i32, y)],
                        9 * S as i32,
                        6 * S as i32,
                        dash,
                    )
                });
            for (k, (label, pts)) in p.series.iter().enumerate() {
                let color = COLORS[k % COLORS.len()];
                // a failed run without a finite error sits at the top edge
                let place = |e: f64| {
                    if e.is_finite() && e > 0.0 {
                        e.clamp(ylo, yhi)
                    } else {
                        yhi
                    }
                };
                let mut line: Vec<(f64, f64)> = pts.iter().map(|&(x, e, _)| (x, place(e))).collect();
                line.sort_by(|a, b| a.0.total_cmp(&b.0));
                let thin = ShapeStyle {
                    color: color.mix(0.6),
                    filled: false,
                    stroke_width: S,
                };
                chart
                    .draw_series(LineSeries::new(line, thin))
                    .map_err(err)?
                    .label(label.clone())
                    .legend(move |(x, y)| Circle::new((x + 14 * S as i32, y), 4 * S, color.filled()));
                chart
                    .draw_series(
                        pts.iter()
                            .filter(|q| q.2)
                            .map(|&(x, e, _)| Circle::new((x, place(e)), 4 * S, color.filled())),
                    )
                    .map_err(err)?;
                chart
                    .draw_series(pts.iter().filter(|q| !q.2).map(|&(x, e, _)| {
                        Cross::new(
                            (x, place(e)),
                            5 * S,
                            ShapeStyle {
                                color: color.to_rgba(),
                                filled: false,
                                stroke_width: 2 * S,
                            },
                        )
                    }))
                    .map_err(err)?;
            }
            // the legend goes where it hides the fewest points (the threshold line counts too)
            let (llo, lhi) = (ylo.log10(), yhi.log10());
            let mut fracs: Vec<(f64, f64)> = (0..=20)
                .map(|i| (f64::from(i) / 20.0, (threshold.log10() - llo) / (lhi - llo)))
                .collect();
            for (_, pts) in &p.series {
                fracs.extend(pts.iter().map(|&(x, e, _)| {
                    let e = if e.is_finite() && e > 0.0 {
                        e.clamp(ylo, yhi)
                    } else {
                        yhi
                    };
                    ((x - x0) / (x1 - x0), (e.log10() - llo) / (lhi - llo))
                }));
            }
            let corner = super::plot::least_covered_corner(p.series.len() + 1, f64::from(PANEL - 60), &fracs);
            chart
                .configure_series_labels()
                .position(corner)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.5))
                .label_font(("sans-serif", 14 * S))
                .legend_area_size(34 * S)
                .margin(8 * S)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    save_png(path, size, &downsample(&rgb, big, S))
}

/// The figure file of criterion `c` relative to the output directory.
fn figure_path(entry: &str, c: Criterion) -> String {
    format!("{entry}/{}.png", c.name())
}

/// Draws every criterion's figure into `dir` (the staged folder published as `DIR/entry/`);
/// returns the (relative path, criterion) list in order, calling `progress` after each.
pub(crate) fn draw_all(
    dir: &Path,
    entry: &str,
    name: &str,
    outcomes: &[Outcome],
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<(String, Criterion)>> {
    let mut v = Vec::new();
    for c in Criterion::ALL {
        let mine: Vec<&Outcome> = outcomes.iter().filter(|o| o.trial.criterion == c).collect();
        if mine.is_empty() {
            continue;
        }
        let rel = figure_path(entry, c);
        let title = format!("{name}: robustness to {} (circles succeed, crosses fail)", c.name());
        // into the staged folder: a failed drawing leaves the earlier figures as they were
        let file = dir.join(format!("{}.png", c.name()));
        draw_criterion(&file, &title, c, &mine, spec.threshold).with_context(|| rel.clone())?;
        progress(&rel);
        v.push((rel, c));
    }
    Ok(v)
}

/// The sweep's section of index.html: scores, settings, data and interactive-view links (`view`
/// relative to the output directory) and figures.
pub(crate) fn section(
    name: &str,
    command: &str,
    csv: &str,
    scores: &[Score],
    spec: &Spec,
    figures: &[(String, Criterion)],
    view: &str,
) -> String {
    use super::text::{escape, href};
    let mut s = String::new();
    let _ = writeln!(s, "<h3 id=\"robust-{0}\">{0}</h3>", escape(name));
    let _ = writeln!(
        s,
        "<p>Command: <code>{}</code>. A trial succeeds when the run completes without a stop and its final CP error is below {} m; a value succeeds when more than half its repetitions do. The controller keeps the nominal model throughout.</p>",
        escape(command),
        spec.threshold
    );
    s.push_str("<table>\n<tr><th>criterion</th><th>swept</th><th>score</th><th>values</th><th>trials</th></tr>\n");
    for sc in scores {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td><td>{}</td></tr>",
            sc.criterion.name(),
            escape(sc.criterion.value_label()),
            sc.score,
            sc.values,
            sc.trials
        );
    }
    let _ = writeln!(
        s,
        "<tr><th>overall</th><td>mean of the six</td><th>{:.3}</th><td></td><td>{}</td></tr>\n</table>",
        overall(scores),
        scores.iter().map(|x| x.trials).sum::<usize>()
    );
    let _ = writeln!(
        s,
        "<p>Data: <a href=\"{}\">{}</a> (one row per trial). Interactive: <a href=\"{}\">{}</a> (hover a trial for its parameters).</p>",
        href(csv),
        escape(csv),
        href(view),
        escape(view)
    );
    for (path, c) in figures {
        let cap = format!("{}: final CP error against {}", c.name(), c.value_label());
        let _ = writeln!(
            s,
            "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
            href(path),
            escape(&cap),
            escape(&cap)
        );
    }
    s
}
