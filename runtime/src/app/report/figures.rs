//! The time plots of one run (states, velocities, ζ, inputs, CP_n, error, LRAP), as in the paper's Figures 5-9, 11-15.

use super::plot::{draw_panels, Line, Panel, COLORS};
use super::trace::Trace;
use anyhow::Result;
use std::path::Path;

/// Most points drawn per curve (the CSV has one row per step; 10001 for the paper's runs).
const MAX_POINTS: usize = 1200;

/// File name and caption of each time plot, in drawing order.
pub const TIME_FIGURES: [(&str, &str); 8] = [
    (
        "states.png",
        "Robot states x0, y0, θ_i: actual (solid), nominal (dashed)",
    ),
    ("velocities.png", "Velocities of the robot states"),
    (
        "zeta.png",
        "Controller states ζ_n^(0..2n−1): actual (solid), nominal (dashed)",
    ),
    (
        "inputs.png",
        "Controller input u and acceleration input a (nominal dashed)",
    ),
    ("flat_output.png", "Flat output CP_n: actual (solid), planned (dashed)"),
    ("error.png", "Tracking error e = CP_n,ref − CP_n"),
    ("error_log.png", "Tracking error |e_x|, |e_y|, |e|, log scale"),
    ("lrap.png", "LRAP accelerations ζ_i^(0) along the plan"),
];

struct Cols<'a> {
    tr: &'a Trace,
    idx: Vec<usize>,
    t: Vec<f64>,
}

impl Cols<'_> {
    fn pick(&self, name: &str) -> Result<Vec<f64>> {
        let c = self.tr.col(name)?;
        Ok(self.idx.iter().map(|&i| c[i]).collect())
    }
    fn line(&self, name: &str, label: impl Into<String>, color: usize, dashed: bool) -> Result<Line> {
        Ok(Line {
            label: label.into(),
            t: self.t.clone(),
            y: self.pick(name)?,
            color: COLORS[color % COLORS.len()],
            dashed,
        })
    }
    /// Actual solid and nominal dashed, same colour; only the actual one has a legend entry
    /// (every title says which lines are dashed).
    fn pair(&self, name: &str, nominal: &str, label: &str, color: usize, out: &mut Vec<Line>) -> Result<()> {
        out.push(self.line(name, label.to_string(), color, false)?);
        out.push(self.line(nominal, String::new(), color, true)?);
        Ok(())
    }
}

/// Superscript digits for ζ labels.
fn sup(k: usize) -> String {
    const D: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    k.to_string()
        .chars()
        .map(|c| D[c.to_digit(10).unwrap_or(0) as usize])
        .collect()
}

/// Unit of the k-th time derivative of an acceleration (m/s², m/s³, ...).
fn acc_unit(k: usize) -> String {
    format!("m/s{}", sup(k + 2))
}

/// Number of stacked panels of time figure `which` for n links.
pub fn panel_count(which: usize, n: usize) -> usize {
    match which {
        0 | 1 | 3 => 2,
        2 => 2 * n,
        _ => 1,
    }
}

/// Draws time figure `which` (an index into [`TIME_FIGURES`]) of run `name` into `dir`.
pub fn draw_time_figure(which: usize, tr: &Trace, name: &str, x_range: (f64, f64), dir: &Path) -> Result<()> {
    let n = tr.n();
    let idx = tr.decimate(MAX_POINTS);
    let t: Vec<f64> = idx.iter().map(|&i| tr.t()[i]).collect();
    let c = Cols { tr, idx, t };
    let (file, caption) = TIME_FIGURES[which];
    let title = format!("{name}: {caption}");
    let panels: Vec<Panel> = match which {
        0 => {
            let mut pos = Vec::new();
            c.pair("x0", "x0_ref", "x0", 0, &mut pos)?;
            c.pair("y0", "y0_ref", "y0", 1, &mut pos)?;
            let mut ang = Vec::new();
            for i in 1..=n {
                c.pair(
                    &format!("th{i}"),
                    &format!("th{i}_ref"),
                    &format!("θ{i}"),
                    i + 1,
                    &mut ang,
                )?;
            }
            vec![
                Panel::linear("base point (m)", pos),
                Panel::linear("link angle (rad)", ang),
            ]
        }
        1 => {
            let pos = vec![c.line("dx0", "dx0/dt", 0, false)?, c.line("dy0", "dy0/dt", 1, false)?];
            let ang = (1..=n)
                .map(|i| c.line(&format!("dth{i}"), format!("dθ{i}/dt"), i + 1, false))
                .collect::<Result<Vec<_>>>()?;
            vec![
                Panel::linear("base velocity (m/s)", pos),
                Panel::linear("angular rate (rad/s)", ang),
            ]
        }
        2 => (0..2 * n)
            .map(|k| {
                let mut l = Vec::new();
                c.pair(
                    &format!("zeta{k}"),
                    &format!("zeta{k}_ref"),
                    &format!("ζ_{n}^({k})"),
                    k,
                    &mut l,
                )?;
                Ok(Panel::linear(format!("ζ_{n}^({k}) ({})", acc_unit(k)), l))
            })
            .collect::<Result<Vec<_>>>()?,
        3 => vec![
            Panel::linear(
                format!("u ({})", acc_unit(2 * n)),
                vec![c.line("ux", "u_x", 0, false)?, c.line("uy", "u_y", 1, false)?],
            ),
            Panel::linear("a (m/s²)", {
                let mut l = Vec::new();
                c.pair("ax", "ax_ref", "a_x", 0, &mut l)?;
                c.pair("ay", "ay_ref", "a_y", 1, &mut l)?;
                l
            }),
        ],
        4 => {
            let mut l = Vec::new();
            c.pair("cpx", "cpx_ref", &format!("x{n}"), 0, &mut l)?;
            c.pair("cpy", "cpy_ref", &format!("y{n}"), 1, &mut l)?;
            vec![Panel::linear(format!("CP_{n} (m)"), l)]
        }
        5 => {
            let mut p = Panel::linear(
                "e (m)",
                vec![c.line("ex", "e_x", 0, false)?, c.line("ey", "e_y", 1, true)?],
            );
            p.zero_line = true;
            vec![p]
        }
        6 => {
            let ex = c.pick("ex")?;
            let ey = c.pick("ey")?;
            let norm: Vec<f64> = ex.iter().zip(&ey).map(|(a, b)| a.hypot(*b)).collect();
            let mut p = Panel::linear(
                "|e| (m)",
                vec![
                    Line {
                        label: "|e|".into(),
                        t: c.t.clone(),
                        y: norm,
                        color: COLORS[2],
                        dashed: false,
                    },
                    Line {
                        label: "|e_x|".into(),
                        t: c.t.clone(),
                        y: ex,
                        color: COLORS[0],
                        dashed: false,
                    },
                    Line {
                        label: "|e_y|".into(),
                        t: c.t.clone(),
                        y: ey,
                        color: COLORS[1],
                        dashed: true,
                    },
                ],
            );
            p.log = true;
            vec![p]
        }
        _ => {
            let l = (1..=n)
                .map(|i| c.line(&format!("lrap{i}"), format!("ζ_{i}^(0)"), i - 1, false))
                .collect::<Result<Vec<_>>>()?;
            let mut p = Panel::linear("ζ_i^(0) (m/s²)", l);
            p.zero_line = true;
            vec![p]
        }
    };
    debug_assert_eq!(panels.len(), panel_count(which, n));
    draw_panels(&dir.join(file), &title, x_range, &panels)
}
