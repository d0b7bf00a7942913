//! The plan-comparison figure of an optimised scenario: the minimal and the optimised plan side
//! by side (CP_n path, |a|(t), link angles), drawn from the two resolved plans, never re-planned.

use super::geometry::fit_bounds;
use super::plot::{downsample, draw_panel, save_png, Line, Panel, COLORS, PANEL_HEIGHT, SUPERSAMPLE, TITLE_HEIGHT};
use super::plot::{err, house_legend, house_mesh};
use crate::maps::generic::Generic;
use crate::maps::FlatOutput;
use crate::model::robot::Robot;
use crate::plan::planner::Plan;
use anyhow::{bail, Context, Result};
use plotters::prelude::*;
use std::path::Path;

/// File name and caption of the comparison figure.
pub const COMPARE_FIGURE: (&str, &str) = (
    "plan_compare.png",
    "minimal plan (dashed) and optimised plan (solid): CP_n path, |a|(t), link angles",
);

/// Samples per plan: enough to show every peak of the polynomials (degree 4n+3 plus the extra terms).
const POINTS: usize = 600;

/// Width of the CP-path panel and of the time panels beside it (pixels).
pub const PATH_WIDTH: u32 = 560;
const TIME_WIDTH: u32 = 840;
/// Size of the figure: the path on the left, |a|(t) above the link angles on the right.
pub const SIZE: (u32, u32) = (PATH_WIDTH + TIME_WIDTH, TITLE_HEIGHT + 2 * PANEL_HEIGHT);

const S: u32 = SUPERSAMPLE;

/// One plan sampled along its duration: times, CP_n, |a| and continuous link angles.
struct Sampled {
    t: Vec<f64>,
    cp: Vec<[f64; 2]>,
    accel: Vec<f64>,
    /// θ_i(t), per link, unwrapped along time.
    theta: Vec<Vec<f64>>,
}

fn sample(plan: &Plan, maps: &mut Generic) -> Result<Sampled> {
    let n = plan.n();
    let k = 2 * n + 3;
    let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
    let mut out = FlatOutput::new(n);
    let mut s = Sampled {
        t: Vec::with_capacity(POINTS + 1),
        cp: Vec::with_capacity(POINTS + 1),
        accel: Vec::with_capacity(POINTS + 1),
        theta: vec![Vec::with_capacity(POINTS + 1); n],
    };
    for i in 0..=POINTS {
        let t = plan.duration() * i as f64 / POINTS as f64;
        plan.jet_at(t, &mut cx, &mut cy);
        plan.reference_at(maps, t, &mut out)
            .with_context(|| format!("the plan's flat map at t = {t}"))?;
        s.t.push(t);
        s.cp.push([cx[0], cy[0]]);
        s.accel.push(out.a[0].hypot(out.a[1]));
        for (link, th) in s.theta.iter_mut().enumerate() {
            let v = out.q[2 + link];
            // the flat map gives angles in (-π, π]; keep each link's angle continuous in time
            let v = match th.last() {
                Some(&prev) => v + std::f64::consts::TAU * ((prev - v) / std::f64::consts::TAU).round(),
                None => v,
            };
            th.push(v);
        }
    }
    Ok(s)
}

/// Draws `DIR/plan_compare.png` for scenario `name`: `minimal` (dashed) and `optimised` (solid)
/// plans of `robot`, with the `[plan.limits]` accel bound when there is one.
pub fn draw_plan_compare(
    name: &str,
    robot: &Robot,
    minimal: &Plan,
    optimised: &Plan,
    accel_bound: Option<f64>,
    dir: &Path,
) -> Result<()> {
    if minimal.n() != robot.n() || optimised.n() != robot.n() {
        bail!(
            "plan comparison: the plans have {} and {} links, the robot {}",
            minimal.n(),
            optimised.n(),
            robot.n()
        );
    }
    let mut maps = Generic::new(robot)?;
    let plans = [
        sample(minimal, &mut maps).context("the minimal plan")?,
        sample(optimised, &mut maps).context("the optimised plan")?,
    ];
    let size = SIZE;
    let big = (size.0 * S, size.1 * S);
    let mut rgb = vec![255u8; (big.0 * big.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, big).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(TITLE_HEIGHT * S);
        top.draw(&Text::new(
            format!("{name}: {}", COMPARE_FIGURE.1),
            (16 * S as i32, 10 * S as i32),
            ("sans-serif", 22 * S).into_font().color(&BLACK),
        ))
        .map_err(err)?;
        let (left, right) = body.split_horizontally(PATH_WIDTH * S);
        draw_path(&left, &plans)?;
        let x_range = (0.0, minimal.duration().max(optimised.duration()));
        let rows = right.split_evenly((2, 1));
        draw_panel(&rows[0], x_range, &accel_panel(&plans, accel_bound, x_range))?;
        draw_panel(&rows[1], x_range, &angle_panel(&plans))?;
        root.present().map_err(err)?;
    }
    save_png(&dir.join(COMPARE_FIGURE.0), size, &downsample(&rgb, big, S))
}

/// Minimal dashed, optimised solid, in colour `color`; only the optimised line carries `label`
/// and the minimal one "label (minimal)".
fn pair(plans: &[Sampled; 2], label: &str, color: usize, y: impl Fn(&Sampled) -> Vec<f64>) -> [Line; 2] {
    let line = |s: &Sampled, label: String, dashed| Line {
        label,
        t: s.t.clone(),
        y: y(s),
        color: COLORS[color % COLORS.len()],
        dashed,
    };
    [
        line(&plans[0], format!("{label} minimal"), true),
        line(&plans[1], format!("{label} optimised"), false),
    ]
}

fn accel_panel(plans: &[Sampled; 2], bound: Option<f64>, x_range: (f64, f64)) -> Panel {
    let mut lines: Vec<Line> = pair(plans, "|a|", 0, |s| s.accel.clone()).into();
    if let Some(b) = bound {
        lines.push(Line {
            label: "accel bound".into(),
            t: vec![x_range.0, x_range.1],
            y: vec![b, b],
            color: RGBColor(0, 0, 0),
            dashed: true,
        });
    }
    Panel::linear("|a| (m/s²)", lines)
}

fn angle_panel(plans: &[Sampled; 2]) -> Panel {
    let n = plans[0].theta.len();
    // one legend entry per link and one, drawn in black with no data, for the dashed style
    let mut lines = vec![Line {
        label: "minimal (dashed)".into(),
        t: Vec::new(),
        y: Vec::new(),
        color: RGBColor(0, 0, 0),
        dashed: true,
    }];
    for i in 0..n {
        let [min, opt] = pair(plans, &format!("θ{}", i + 1), i + 2, |s| s.theta[i].clone());
        lines.push(Line {
            label: String::new(),
            ..min
        });
        lines.push(Line {
            label: format!("θ{}", i + 1),
            ..opt
        });
    }
    Panel::linear("link angle (rad)", lines)
}

/// The CP_n path of both plans in the plane, equal scale, start and goal marked.
fn draw_path(area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>, plans: &[Sampled; 2]) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    // the plot area inside the label margins, for the aspect ratio
    let (pw, ph) = (
        (w as f64 - 90.0 * S as f64).max(1.0),
        (h as f64 - 60.0 * S as f64).max(1.0),
    );
    let ((x0, x1), (y0, y1)) = fit_bounds(plans.iter().flat_map(|p| p.cp.iter().copied()), pw, ph);
    let mut chart = ChartBuilder::on(area)
        .margin_left(10 * S)
        .margin_right(16 * S)
        .margin_top(8 * S)
        .margin_bottom(6 * S)
        .x_label_area_size(46 * S)
        .y_label_area_size(70 * S)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    house_mesh(&mut chart.configure_mesh())
        .x_desc("CP x (m)")
        .y_desc("CP y (m)")
        .set_all_tick_mark_size(5 * S)
        .x_label_formatter(&|v| super::plot::tick(*v, x0, x1))
        .y_label_formatter(&|v| super::plot::tick(*v, y0, y1))
        .draw()
        .map_err(err)?;
    let style = |c: RGBColor| ShapeStyle {
        color: c.to_rgba(),
        filled: false,
        stroke_width: 2 * S,
    };
    let pts = |s: &Sampled| s.cp.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>();
    let (min_color, opt_color) = (COLORS[1], COLORS[0]);
    chart
        .draw_series(DashedLineSeries::new(
            pts(&plans[0]),
            9 * S as i32,
            6 * S as i32,
            style(min_color),
        ))
        .map_err(err)?
        .label("minimal")
        .legend(move |(x, y)| {
            plotters::element::DashedPathElement::new(
                vec![(x, y), (x + 28 * S as i32, y)],
                9 * S as i32,
                6 * S as i32,
                style(min_color),
            )
        });
    chart
        .draw_series(LineSeries::new(pts(&plans[1]), style(opt_color)))
        .map_err(err)?
        .label("optimised")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 28 * S as i32, y)], style(opt_color)));
    let ends = [plans[0].cp[0], plans[0].cp[plans[0].cp.len() - 1]];
    chart
        .draw_series(ends.iter().map(|p| Circle::new((p[0], p[1]), 5 * S, BLACK.filled())))
        .map_err(err)?;
    house_legend(&mut chart.configure_series_labels())
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(())
}
