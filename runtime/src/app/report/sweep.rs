//! The figure and the index section of a parameter sweep (`xynr sweep`, `xynr merge`): each
//! output of the table against one varied field, drawn from the table itself, so the merged
//! shards draw the same figure as the unsharded sweep.

use super::plot::{draw_panels_against, Line, Panel, COLORS};
use crate::app::sweep::{Table2, OUTPUTS};
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The figure's file name inside the sweep's folder.
pub(crate) const FIGURE: &str = "outputs.png";

/// What each output is, for the panels' axes.
fn label(output: &str) -> &'static str {
    match output {
        "max_error" => "max |CP error| (m)",
        "final_error" => "final |CP error| (m)",
        "residual" => "error-dynamics residual (m)",
        "peak_a" => "peak |a| (m/s²)",
        "min_zeta" => "min |ζ_i^(0)| (m/s²)",
        "t_star" => "T* (s)",
        "cost" => "optimised cost",
        _ => "robust score",
    }
}

/// The x axis: the first varied field whose every value is a number, else the point index.
fn x_axis(t: &Table2, fields: &[String]) -> (String, Vec<f64>, usize) {
    for (j, f) in fields.iter().enumerate() {
        let xs: Option<Vec<f64>> = t.rows.iter().map(|(c, _)| c[1 + j].parse().ok()).collect();
        if let Some(xs) = xs {
            return (f.clone(), xs, j);
        }
    }
    (
        "point".into(),
        t.rows.iter().map(|(c, _)| c[0].parse().unwrap_or(0.0)).collect(),
        usize::MAX,
    )
}

/// Draws the figure into `dir` (the staged folder): one panel per output with a finite value,
/// one line per combination of the other varied fields. Returns the x axis's name, or `None`
/// when no output has a value (every point failed).
pub(crate) fn draw(dir: &Path, name: &str, t: &Table2, fields: &[String]) -> Result<Option<String>> {
    let (x_name, xs, xj) = x_axis(t, fields);
    // the line each row belongs to: the other fields' values
    let key = |c: &[String]| -> String {
        fields
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != xj)
            .map(|(j, f)| format!("{f} = {}", c[1 + j]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut groups: Vec<String> = Vec::new();
    for (c, _) in &t.rows {
        let k = key(c);
        if !groups.contains(&k) {
            groups.push(k);
        }
    }
    let mut panels = Vec::new();
    for out in OUTPUTS {
        let Some(col) = t.header.iter().position(|h| h == out) else {
            continue;
        };
        let mut lines = Vec::new();
        for (g, k) in groups.iter().enumerate() {
            let mut pts: Vec<(f64, f64)> = t
                .rows
                .iter()
                .zip(&xs)
                .filter(|((c, _), _)| key(c) == *k)
                .filter_map(|((c, _), &x)| c[col].parse::<f64>().ok().map(|y| (x, y)))
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            lines.push(Line {
                label: if k.is_empty() { out.to_string() } else { k.clone() },
                t: pts.iter().map(|p| p.0).collect(),
                y: pts.iter().map(|p| p.1).collect(),
                color: COLORS[g % COLORS.len()],
                dashed: g >= COLORS.len(),
            });
        }
        if lines.is_empty() {
            continue;
        }
        // errors span decades: a log axis when every value is positive
        let log = matches!(out, "max_error" | "final_error" | "residual")
            && lines.iter().all(|l| l.y.iter().all(|&y| y > 0.0));
        let mut p = Panel::linear(label(out), lines);
        p.log = log;
        panels.push(p);
    }
    if panels.is_empty() {
        return Ok(None);
    }
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let range = if hi > lo { (lo, hi) } else { (lo - 0.5, hi + 0.5) };
    super::register_font();
    let title = format!("{name}: each output against {x_name}");
    draw_panels_against(&dir.join(FIGURE), &title, &x_name, range, &panels).with_context(|| FIGURE.to_string())?;
    Ok(Some(x_name))
}

/// The sweep's section of index.html: the command, the status counts, the data link and the figure.
pub(crate) fn section(name: &str, command: &str, csv: &str, t: &Table2, figure: Option<(&str, &str)>) -> String {
    use super::text::{escape, href};
    let mut s = String::new();
    let _ = writeln!(s, "<h3 id=\"sweep-{0}\">{0}</h3>", escape(name));
    let _ = writeln!(s, "<p>Command: <code>{}</code>.</p>", escape(command));
    let status = t.header.iter().position(|h| h == "status").unwrap_or(0);
    let mut counts: Vec<(String, usize)> = Vec::new();
    for (c, _) in &t.rows {
        match counts.iter_mut().find(|(k, _)| *k == c[status]) {
            Some(e) => e.1 += 1,
            None => counts.push((c[status].clone(), 1)),
        }
    }
    let counts: Vec<String> = counts.iter().map(|(k, n)| format!("{n} {}", escape(k))).collect();
    let _ = writeln!(
        s,
        "<p>{} points: {}. Data: <a href=\"{}\">{}</a> (one row per point; a point that failed has its error in the last column).</p>",
        t.rows.len(),
        counts.join(", "),
        href(csv),
        escape(csv)
    );
    if let Some((path, x)) = figure {
        let cap = format!("each output of the sweep against {x} (one line per value of the other varied fields)");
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
