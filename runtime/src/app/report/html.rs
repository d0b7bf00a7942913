//! `DIR/index.html`: one static page (no server, no script) with every run's summary, figures,
//! animation and scenario text, linking each run's interactive view and the comparison page.

use super::text::{escape, href};
use super::RunReport;
use crate::app::command::staged::write_bytes;
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const TABLE_HEAD: &str = "<table>\n<tr><th>scenario</th><th>n</th><th>max CP error (m)</th><th>final CP error (m)</th><th>min ζ<sub>i</sub><sup>(0)</sup> along plan (m/s²)</th><th>peak |a| (m/s²)</th><th>error-dynamics residual (m)</th><th>max deviation from nominal (base m, angle rad, accel m/s²)</th><th>status</th></tr>\n";

/// One run's row of the summary table.
fn summary_row(r: &RunReport) -> String {
    let m = &r.summary;
    let lrap = m
        .min_lrap
        .iter()
        .enumerate()
        .map(|(i, v)| format!("ζ<sub>{}</sub> = {v:.4}", i + 1))
        .collect::<Vec<_>>()
        .join(", ");
    let status = match (&m.stopped, m.hint()) {
        (Some((t, why)), _) => format!("stopped at t = {t:.4} s: {}", escape(why)),
        (None, Some(h)) => format!("inaccurate: {}", escape(&h)),
        (None, None) => m.status().to_string(),
    };
    format!(
        "<tr><td><a href=\"#{id}\">{name}</a></td><td>{}</td><td>{:.3e}</td><td>{:.3e}</td><td>{lrap}</td><td>{:.3}</td><td>{:.3e}</td><td>{}</td><td>{status}</td></tr>\n",
        m.n,
        m.max_error,
        m.final_error,
        m.peak_a,
        m.residual,
        escape(&crate::app::run::deviation_text(&m.deviation)),
        id = escape(&r.name),
        name = escape(&r.name)
    )
}

/// One run's section: its summary, data link, animation, figures and scenario text.
fn section(r: &RunReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<h2 id=\"{0}\">{0}</h2>", escape(&r.name));
    if let Some(d) = &r.description {
        let _ = writeln!(s, "<p>{}</p>", escape(d));
    }
    s.push_str(TABLE_HEAD);
    s.push_str(&summary_row(r));
    s.push_str("</table>\n");
    let _ = writeln!(
        s,
        "<p>Data: <a href=\"{}\">{}</a> (one row per multiple of sim.dt; columns in docs/csv.md).</p>",
        href(&r.csv),
        escape(&r.csv)
    );
    let _ = writeln!(
        s,
        "<p>Interactive: <a href=\"{}\">{}</a> (scrub the motion; every plot follows the cursor; {:.0} kB, opens from file://).</p>",
        href(&r.view),
        escape(&r.view),
        r.view_bytes as f64 / 1e3
    );
    let _ = writeln!(
        s,
        "<figure><img src=\"{}\" alt=\"animation of {}\"><figcaption>The whole arm over the run ({} frames): CP<sub>n</sub> planned (dashed) and actual (red).</figcaption></figure>",
        href(&r.animation),
        escape(&r.name),
        r.frames
    );
    for (path, caption) in &r.figures {
        let _ = writeln!(
            s,
            "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
            href(path),
            escape(caption),
            escape(caption)
        );
    }
    let _ = writeln!(s, "<h3>Scenario file</h3>\n<pre>{}</pre>", escape(&r.source));
    s
}

/// The page from each run's (summary row, section) HTML, in order, then the robustness sweeps'
/// sections under one "Robustness" heading and the parameter sweeps' under "Sweeps"; with
/// `compare`, a link to the comparison page.
fn assemble(parts: &[(String, String)], robust: &[String], sweeps: &[String], compare: bool) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>xynr report</title>\n<style>\n\
body{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222}\n\
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;text-align:left}\n\
figure{margin:1.5em 0}img{max-width:100%;border:1px solid #eee}figcaption{font-size:90%;color:#555}\n\
pre{background:#f6f6f6;padding:1em;overflow-x:auto}\n</style>\n</head>\n<body>\n<h1>xynr report</h1>\n",
    );
    if !parts.is_empty() || (robust.is_empty() && sweeps.is_empty()) {
        s.push_str("<h2>Summary</h2>\n");
        s.push_str(TABLE_HEAD);
        parts.iter().for_each(|(row, _)| s.push_str(row));
        s.push_str("</table>\n");
    }
    if compare {
        let _ = writeln!(
            s,
            "<p>Compare: <a href=\"{}\">{}</a> overlays any two of these runs on the same axes and timeline.</p>",
            super::view::COMPARE_FILE,
            super::view::COMPARE_FILE
        );
    }
    parts.iter().for_each(|(_, sec)| s.push_str(sec));
    if !robust.is_empty() {
        s.push_str("<h2 id=\"robustness\">Robustness</h2>\n");
        robust.iter().for_each(|sec| s.push_str(sec));
    }
    if !sweeps.is_empty() {
        s.push_str("<h2 id=\"sweeps\">Sweeps</h2>\n");
        sweeps.iter().for_each(|sec| s.push_str(sec));
    }
    s.push_str("</body>\n</html>\n");
    s
}

/// Each run keeps its row and section next to its figures, and `DIR/.xynr-runs` lists the runs
/// in the order they first appeared, so a later `xynr run` into the same directory adds its run
/// to the page instead of replacing it.
const ROW_FILE: &str = "index-row.html";
const SECTION_FILE: &str = "index-section.html";
const MANIFEST: &str = ".xynr-runs";
/// A robustness sweep keeps its section in `DIR/NAME-robust/` under this name, listed in the
/// same manifest, so runs and sweeps join one page in either order.
const ROBUST_FILE: &str = "index-robust.html";
/// A parameter sweep keeps its section in `DIR/NAME-sweep/` under this name, in the same manifest.
const SWEEP_FILE: &str = "index-sweep.html";

/// Writes run `r`'s index row and section into `dir`, the (staged) folder of its figures.
pub(crate) fn stage_run_entry(dir: &Path, r: &RunReport) -> Result<()> {
    write_bytes(&dir.join(ROW_FILE), summary_row(r).as_bytes())?;
    write_bytes(&dir.join(SECTION_FILE), section(r).as_bytes())
}

/// Writes a robustness sweep's `section` (HTML) into `dir`, the (staged) folder of its figures.
pub(crate) fn stage_robust_entry(dir: &Path, section: &str) -> Result<()> {
    write_bytes(&dir.join(ROBUST_FILE), section.as_bytes())
}

/// Writes a parameter sweep's `section` (HTML) into `dir`, the (staged) folder of its figure.
pub(crate) fn stage_sweep_entry(dir: &Path, section: &str) -> Result<()> {
    write_bytes(&dir.join(SWEEP_FILE), section.as_bytes())
}

/// Rebuilds `out_dir/index.html` and its manifest from what is on disk: every entry folder
/// that holds a row and section (a run) or a robustness section, the manifest's entries first
/// in their order, then any others by name, so that no entry whose files exist is ever left
/// out. Call it under [`crate::app::command::staged::Publish`], so that concurrent runs take turns.
pub(crate) fn rebuild(out_dir: &Path) -> Result<PathBuf> {
    let manifest = out_dir.join(MANIFEST);
    let mut names: Vec<String> = std::fs::read_to_string(&manifest)
        .unwrap_or_default()
        .lines()
        .map(str::to_string)
        .filter(|l| !l.is_empty())
        .collect();
    let mut found: Vec<String> = std::fs::read_dir(out_dir)
        .with_context(|| format!("cannot list {}", out_dir.display()))?
        .filter_map(|e| e.ok())
        // a link is never an entry: its files could be anywhere
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| !names.contains(n))
        .collect();
    found.sort();
    names.extend(found);
    let mut parts = Vec::new();
    let mut run_dirs = Vec::new();
    let mut robust = Vec::new();
    let mut sweeps = Vec::new();
    let mut kept = Vec::new();
    for name in names {
        // only names this program could have written (the manifest may have been edited)
        // (a run's, a stopped run's or a sweep's folder: a scenario name with xynr's suffix)
        if crate::app::scenario::check_output_name(&name).is_err() || kept.contains(&name) {
            continue;
        }
        let dir = out_dir.join(&name);
        if std::fs::symlink_metadata(&dir).map_or(true, |m| !m.is_dir()) {
            continue;
        }
        if let (Ok(row), Ok(sec)) = (
            std::fs::read_to_string(dir.join(ROW_FILE)),
            std::fs::read_to_string(dir.join(SECTION_FILE)),
        ) {
            parts.push((row, sec));
            run_dirs.push(dir);
            kept.push(name);
        } else if let Ok(sec) = std::fs::read_to_string(dir.join(ROBUST_FILE)) {
            robust.push(sec);
            kept.push(name);
        } else if let Ok(sec) = std::fs::read_to_string(dir.join(SWEEP_FILE)) {
            sweeps.push(sec);
            kept.push(name);
        }
    }
    write_bytes(&manifest, (kept.join("\n") + "\n").as_bytes())?;
    // the comparison page carries every run's data, read back from the runs' own pages
    let dirs: Vec<&Path> = run_dirs.iter().map(PathBuf::as_path).collect();
    let compare = super::view::compare_page(&dirs);
    if let Some(c) = &compare {
        write_bytes(&out_dir.join(super::view::COMPARE_FILE), c.as_bytes())?;
    }
    let path = out_dir.join("index.html");
    write_bytes(&path, assemble(&parts, &robust, &sweeps, compare.is_some()).as_bytes())?;
    Ok(path)
}
