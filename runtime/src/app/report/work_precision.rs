//! The integrators' work–precision diagram of `xynr bench --plot` (the measurements are
//! `crate::app::bench::work_precision`'s).

use crate::app::bench::work_precision::IntegrateResult;

/// Draws the work–precision diagram (error against wall time, log–log, one panel per scenario,
/// one line per method) in the style of DifferentialEquations.jl's work–precision plots.
pub(crate) fn draw(results: &[IntegrateResult], path: &std::path::Path) -> anyhow::Result<()> {
    use plotters::prelude::*;
    crate::app::report::register_font();
    let mut scenarios: Vec<&str> = results.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.dedup();
    let (w, h) = (1200u32, 520u32);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((1, scenarios.len().max(1)));
        for (panel, name) in panels.iter().zip(&scenarios) {
            let pts: Vec<&IntegrateResult> = results
                .iter()
                .filter(|r| r.scenario == *name && r.max_error.is_finite() && r.max_error > 0.0)
                .collect();
            let (emin, emax) = pts.iter().fold((f64::INFINITY, 0f64), |(a, b), r| {
                (a.min(r.max_error), b.max(r.max_error))
            });
            let (tmin, tmax) = pts
                .iter()
                .fold((f64::INFINITY, 0f64), |(a, b), r| (a.min(r.wall_ms), b.max(r.wall_ms)));
            if pts.is_empty() {
                continue;
            }
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("work–precision: {name}"), ("sans-serif", 20))
                .margin(14)
                .x_label_area_size(48)
                .y_label_area_size(64)
                .build_cartesian_2d(
                    (emin / 3.0..emax * 3.0).log_scale(),
                    (tmin / 1.5..tmax * 1.5).log_scale(),
                )?;
            chart
                .configure_mesh()
                .x_desc("max state error against the reference")
                .y_desc("wall time (ms)")
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| {
                    if *v >= 10.0 {
                        format!("{v:.0}")
                    } else {
                        format!("{v:.1}")
                    }
                })
                .light_line_style(RGBColor(238, 238, 238))
                .label_style(("sans-serif", 14))
                .draw()?;
            for (k, method) in ["rk4", "adaptive"].iter().enumerate() {
                let color = crate::app::report::plot::COLORS[k];
                let mut line: Vec<(f64, f64, f64)> = pts
                    .iter()
                    .filter(|r| r.method == *method)
                    .map(|r| (r.max_error, r.wall_ms, r.tol))
                    .collect();
                line.sort_by(|a, b| a.2.total_cmp(&b.2));
                let label = if *method == "rk4" {
                    "RK4 (dt 2e-3 … 1e-4 s)"
                } else {
                    "adaptive DOP853 (rtol 1e-5 … 1e-11)"
                };
                chart
                    .draw_series(LineSeries::new(line.iter().map(|p| (p.0, p.1)), color.stroke_width(2)))?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                chart.draw_series(line.iter().map(|p| Circle::new((p.0, p.1), 4, color.filled())))?;
                chart.draw_series(line.iter().map(|p| {
                    Text::new(
                        format!("{:.0e}", p.2),
                        (p.0, p.1 * 1.08),
                        ("sans-serif", 12).into_font().color(&color),
                    )
                }))?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()?;
        }
        root.present()?;
    }
    crate::app::report::plot::save_png(path, (w, h), &rgb)
}
