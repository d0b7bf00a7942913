//! Codegen scaling: for n = 1..max-n, the emission time of the pure pipeline (model,
//! lowering, formatting), the DAG sizes, the emitted operations per function, the file size and
//! the time `rustc -C opt-level=3` takes to compile the emitted module on its own.
//!
//! `cargo run --release -p codegen --example scaling -- --max-n 8 --out docs`
//!
//! Prints markdown and writes `OUT/codegen-scaling.md` and `OUT/codegen-scaling.svg` (a log-scale
//! plot drawn as plain SVG text). Options: `--max-n N` (1..=8, default 8), `--out DIR` (default
//! `docs`), `--reps R` (best of R emissions and compilations while one takes under 5 s, default
//! 3), `--no-compile` (skip rustc), `--rustc PATH` (default `$RUSTC` or `rustc`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use codegen::files::{emit, Emitted, MAX_N};
use codegen::lower::Counts;
use codegen::model::FnKind;

/// Flat-map operation counts of mature symbolic tools after their CSE, n = 2..6.
const MATURE: [(usize, f64); 5] = [(2, 311.0), (3, 1380.0), (4, 5439.0), (5, 20780.0), (6, 79951.0)];
/// Stop at the first n whose emission takes longer than this (the generator's budget: under a minute each).
const EMIT_LIMIT_S: f64 = 60.0;
/// Repeat emission and compilation (best of `reps`) only while one run is this fast.
const REPEAT_BELOW_S: f64 = 5.0;

struct Args {
    max_n: usize,
    out: PathBuf,
    reps: usize,
    compile: bool,
    rustc: String,
}

fn parse_args() -> Result<Args> {
    let mut a = Args {
        max_n: MAX_N,
        out: PathBuf::from("docs"),
        reps: 3,
        compile: true,
        rustc: std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()),
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().with_context(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--max-n" => a.max_n = value("--max-n")?.parse().context("--max-n")?,
            "--out" => a.out = PathBuf::from(value("--out")?),
            "--reps" => a.reps = value("--reps")?.parse().context("--reps")?,
            "--rustc" => a.rustc = value("--rustc")?,
            "--no-compile" => a.compile = false,
            "-h" | "--help" => {
                println!("usage: scaling [--max-n N] [--out DIR] [--reps R] [--no-compile] [--rustc PATH]");
                std::process::exit(0);
            }
            other => bail!("unknown argument {other:?} (try --help)"),
        }
    }
    if a.max_n == 0 || a.max_n > MAX_N {
        bail!("--max-n {}: must be in 1..={MAX_N}", a.max_n);
    }
    a.reps = a.reps.max(1);
    Ok(a)
}

/// One row of the table.
struct Row {
    n: usize,
    emit_s: f64,
    emit_runs: usize,
    tree_nodes: f64,
    arena_nodes: usize,
    dag_nodes: usize,
    lets: usize,
    per_fn: Vec<(FnKind, Counts)>,
    bytes: usize,
    compile_s: Option<f64>,
    compile_runs: usize,
}

impl Row {
    fn ops(&self, kind: FnKind) -> usize {
        self.per_fn
            .iter()
            .find(|(k, _)| *k == kind)
            .map_or(0, |(_, c)| c.total())
    }
    fn total_ops(&self) -> usize {
        self.per_fn.iter().map(|(_, c)| c.total()).sum()
    }
}

/// Best of `reps` in-process emissions (fewer when one takes over `REPEAT_BELOW_S`).
fn measure_emission(n: usize, reps: usize) -> Result<(Emitted, f64, usize)> {
    let mut best = f64::INFINITY;
    let mut kept = None;
    let mut runs = 0;
    for _ in 0..reps {
        let t = Instant::now();
        let e = emit(n)?;
        let s = t.elapsed().as_secs_f64();
        runs += 1;
        best = best.min(s);
        if let Some(prev) = &kept {
            let prev: &Emitted = prev;
            if prev.source != e.source {
                bail!("n = {n}: emission is not deterministic");
            }
        }
        kept = Some(e);
        if s > REPEAT_BELOW_S {
            break;
        }
    }
    Ok((kept.expect("at least one run"), best, runs))
}

/// Best of `reps` wall times of `rustc --edition 2021 --crate-type lib -C opt-level=3`.
fn measure_compile(rustc: &str, dir: &Path, n: usize, source: &str, reps: usize) -> Result<(f64, usize)> {
    // A crate of the module and the contract it implements (lib.rs as codegen emits it, one module).
    let src = dir.join(format!("crate{n}"));
    std::fs::create_dir_all(&src).with_context(|| format!("cannot create {}", src.display()))?;
    std::fs::write(src.join("contract.rs"), codegen::files::CONTRACT)?;
    std::fs::write(src.join(format!("n{n}.rs")), source)?;
    let file = src.join("lib.rs");
    std::fs::write(&file, format!("mod contract;\npub use contract::*;\npub mod n{n};\n"))
        .with_context(|| format!("cannot write {}", file.display()))?;
    let out = dir.join(format!("libn{n}.rlib"));
    let mut best = f64::INFINITY;
    let mut runs = 0;
    for _ in 0..reps {
        let _ = std::fs::remove_file(&out);
        let t = Instant::now();
        let o = Command::new(rustc)
            .args([
                "--edition",
                "2021",
                "--crate-type",
                "lib",
                "-C",
                "opt-level=3",
                // contract.rs's `math` shim: std's functions, as `generated`'s default feature.
                "--cfg",
                "feature=\"std\"",
            ])
            .arg(&file)
            .arg("-o")
            .arg(&out)
            .output()
            .with_context(|| format!("cannot run {rustc}"))?;
        let s = t.elapsed().as_secs_f64();
        runs += 1;
        if !o.status.success() || !out.exists() {
            bail!(
                "n = {n}: rustc failed ({}):\n{}",
                o.status,
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let stderr = String::from_utf8_lossy(&o.stderr);
        if runs == 1 && stderr.contains("warning") {
            eprintln!("scaling: n = {n}: rustc warnings:\n{stderr}");
        }
        best = best.min(s);
        if s > REPEAT_BELOW_S {
            break;
        }
    }
    Ok((best, runs))
}

/// Least-squares slope of ln y against ln x.
fn loglog_slope(pts: &[(f64, f64)]) -> f64 {
    let m = pts.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let mx = lx.iter().sum::<f64>() / m;
    let my = ly.iter().sum::<f64>() / m;
    let cov: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let var: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    cov / var
}

/// UTC date of now as YYYY-MM-DD HH:MM (civil-from-days, no dependencies).
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let mo = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(mo <= 2);
    format!("{y:04}-{mo:02}-{d:02} {:02}:{:02} UTC", rem / 3600, rem % 3600 / 60)
}

fn fmt_s(s: f64) -> String {
    if s < 1.0 {
        format!("{:.1} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}

fn mature(n: usize) -> Option<f64> {
    MATURE.iter().find(|(k, _)| *k == n).map(|&(_, v)| v)
}

fn ratios(vals: &[(usize, f64)]) -> String {
    let parts: Vec<String> = vals
        .windows(2)
        .filter(|w| w[1].0 == w[0].0 + 1 && w[0].1 > 0.0)
        .map(|w| format!("{}→{}: ×{:.2}", w[0].0, w[1].0, w[1].1 / w[0].1))
        .collect();
    parts.join(", ")
}

fn tables(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| n | emission | tree nodes (no sharing) | arena nodes (built) | DAG nodes (simplified) | lets (after CSE) \
         | flat_map | (mature tools) | state_to_flat | f | g | controller | track_step | total ops | file size | rustc -O3 |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let m = mature(r.n).map_or("–".to_string(), |v| format!("{v:.0}"));
        let c = r.compile_s.map_or("–".to_string(), fmt_s);
        let _ = writeln!(
            s,
            "| {} | {} | {:.2e} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} B | {} |",
            r.n,
            fmt_s(r.emit_s),
            r.tree_nodes,
            r.arena_nodes,
            r.dag_nodes,
            r.lets,
            r.ops(FnKind::FlatMap),
            m,
            r.ops(FnKind::StateToFlat),
            r.ops(FnKind::F),
            r.ops(FnKind::G),
            r.ops(FnKind::Controller),
            r.ops(FnKind::TrackStep),
            r.total_ops(),
            r.bytes,
            c
        );
    }
    s
}

fn breakdown(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| n | function | {} |", Counts::COLUMNS.join(" | "));
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for r in rows {
        for (k, c) in &r.per_fn {
            let cells: Vec<String> = c.columns().iter().map(|v| v.to_string()).collect();
            let _ = writeln!(s, "| {} | {} | {} |", r.n, k.name(), cells.join(" | "));
        }
    }
    s
}

fn growth(rows: &[Row]) -> (String, Vec<(String, f64)>) {
    let series = |f: &dyn Fn(&Row) -> f64| rows.iter().map(|r| (r.n, f(r))).collect::<Vec<_>>();
    let total = series(&|r| r.total_ops() as f64);
    let fm = series(&|r| r.ops(FnKind::FlatMap) as f64);
    let ctl = series(&|r| r.ops(FnKind::Controller) as f64);
    let et = series(&|r| r.emit_s);
    let bytes = series(&|r| r.bytes as f64);
    let ct: Vec<(usize, f64)> = rows.iter().filter_map(|r| r.compile_s.map(|c| (r.n, c))).collect();
    let mat: Vec<(usize, f64)> = MATURE.to_vec();
    let mut s = String::new();
    let _ = writeln!(s, "Growth per added link (ratio of consecutive values):\n");
    let _ = writeln!(s, "- total emitted ops (all seven functions): {}", ratios(&total));
    let local: Vec<String> = total
        .windows(2)
        .filter(|w| w[0].0 >= 2 && w[0].1 > 0.0)
        .map(|w| {
            let (a, b) = (w[0].0 as f64, w[1].0 as f64);
            format!("{}→{}: {:.2}", w[0].0, w[1].0, (w[1].1 / w[0].1).ln() / (b / a).ln())
        })
        .collect();
    let _ = writeln!(
        s,
        "- total emitted ops, local degree ln(ratio)/ln((n+1)/n): {}",
        local.join(", ")
    );
    let _ = writeln!(s, "- flat_map ops, generated: {}", ratios(&fm));
    let _ = writeln!(s, "- flat_map ops, mature tools (math.md): {}", ratios(&mat));
    let _ = writeln!(s, "- controller ops: {}", ratios(&ctl));
    let _ = writeln!(s, "- emission time: {}", ratios(&et));
    let _ = writeln!(s, "- file size: {}", ratios(&bytes));
    if !ct.is_empty() {
        let _ = writeln!(s, "- rustc -O3 time: {}", ratios(&ct));
    }
    let fit = |v: &[(usize, f64)]| {
        let p: Vec<(f64, f64)> = v
            .iter()
            .filter(|(n, y)| *n >= 3 && *y > 0.0)
            .map(|&(n, y)| (n as f64, y))
            .collect();
        if p.len() >= 2 {
            Some(loglog_slope(&p))
        } else {
            None
        }
    };
    let mut degrees = Vec::new();
    for (name, v) in [
        ("total emitted ops", &total),
        ("flat_map ops, generated", &fm),
        ("flat_map ops, mature tools", &mat),
        ("emission time", &et),
        ("file size", &bytes),
        ("rustc -O3 time", &ct),
    ] {
        if let Some(d) = fit(v) {
            degrees.push((name.to_string(), d));
        }
    }
    let _ = writeln!(
        s,
        "\nFitted polynomial degree (least-squares slope of ln y against ln n, n ≥ 3):\n"
    );
    for (name, d) in &degrees {
        let _ = writeln!(s, "- {name}: {d:.2}");
    }
    let _ = writeln!(
        s,
        "\nA constant ratio per link (the mature tools' ×{:.1}) is exponential growth, for which a log-log \
         slope only means \"steep over this range\"; a ratio that falls towards 1 as n grows is polynomial.",
        (MATURE[4].1 / MATURE[0].1).powf(0.25)
    );
    (s, degrees)
}

// ---------------------------------------------------------------------------------------------
// The plot: plain SVG text.

struct Series<'a> {
    label: &'a str,
    color: &'a str,
    dash: &'a str,
    right_axis: bool,
    pts: Vec<(f64, f64)>,
}

fn decades(vals: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| *v > 0.0) {
        lo = lo.min(v.log10());
        hi = hi.max(v.log10());
    }
    if !lo.is_finite() {
        return (0, 1);
    }
    let (a, b) = (lo.floor() as i32, hi.ceil() as i32);
    (a, if b > a { b } else { a + 1 })
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn svg(rows: &[Row]) -> String {
    let (w, h) = (820.0, 540.0);
    let (x0, x1, y0, y1) = (90.0, 720.0, 60.0, 470.0); // plot area: left, right, top, bottom
    let nmax = rows.last().map_or(1, |r| r.n).max(6) as f64;
    let mut series = vec![
        Series {
            label: "total emitted ops (6 functions)",
            color: "#1f77b4",
            dash: "",
            right_axis: false,
            pts: rows.iter().map(|r| (r.n as f64, r.total_ops() as f64)).collect(),
        },
        Series {
            label: "flat_map ops, generated",
            color: "#2ca02c",
            dash: "",
            right_axis: false,
            pts: rows
                .iter()
                .map(|r| (r.n as f64, r.ops(FnKind::FlatMap) as f64))
                .collect(),
        },
        Series {
            label: "flat_map ops, mature tools (math.md)",
            color: "#d62728",
            dash: "6 4",
            right_axis: false,
            pts: MATURE.iter().map(|&(n, v)| (n as f64, v)).collect(),
        },
        Series {
            label: "emission time, ms (right axis)",
            color: "#ff7f0e",
            dash: "2 3",
            right_axis: true,
            pts: rows.iter().map(|r| (r.n as f64, r.emit_s * 1e3)).collect(),
        },
    ];
    if rows.iter().any(|r| r.compile_s.is_some()) {
        series.push(Series {
            label: "rustc -O3 time, ms (right axis)",
            color: "#9467bd",
            dash: "8 3 2 3",
            right_axis: true,
            pts: rows
                .iter()
                .filter_map(|r| r.compile_s.map(|c| (r.n as f64, c * 1e3)))
                .collect(),
        });
    }
    let (la, lb) = decades(
        series
            .iter()
            .filter(|s| !s.right_axis)
            .flat_map(|s| s.pts.iter().map(|p| p.1)),
    );
    let (ra, rb) = decades(
        series
            .iter()
            .filter(|s| s.right_axis)
            .flat_map(|s| s.pts.iter().map(|p| p.1)),
    );
    let px = |n: f64| x0 + (n - 1.0) / (nmax - 1.0).max(1.0) * (x1 - x0);
    let py = |v: f64, a: i32, b: i32| y1 - (v.log10() - f64::from(a)) / f64::from(b - a) * (y1 - y0);

    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="13">"#
    );
    let _ = writeln!(s, r#"<rect x="0" y="0" width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="28" text-anchor="middle" font-size="16">xynr codegen scaling: emitted operations and emission time vs n (log scale)</text>"#,
        w / 2.0
    );
    // Grid and left axis ticks (ops).
    for k in la..=lb {
        for m in 1..10 {
            let v = f64::from(m) * 10f64.powi(k);
            if k == lb && m > 1 {
                break;
            }
            let y = py(v, la, lb);
            if m == 1 {
                let _ = writeln!(
                    s,
                    r##"<line x1="{x0}" y1="{y:.1}" x2="{x1}" y2="{y:.1}" stroke="#ddd"/>"##
                );
                let _ = writeln!(
                    s,
                    r##"<line x1="{}" y1="{y:.1}" x2="{x0}" y2="{y:.1}" stroke="black"/>"##,
                    x0 - 7.0
                );
                let _ = writeln!(
                    s,
                    r#"<text x="{}" y="{:.1}" text-anchor="end">10<tspan dy="-6" font-size="10">{k}</tspan></text>"#,
                    x0 - 10.0,
                    y + 4.0
                );
            } else {
                let _ = writeln!(
                    s,
                    r##"<line x1="{}" y1="{y:.1}" x2="{x0}" y2="{y:.1}" stroke="black"/>"##,
                    x0 - 4.0
                );
            }
        }
    }
    // Right axis ticks (ms).
    for k in ra..=rb {
        for m in 1..10 {
            let v = f64::from(m) * 10f64.powi(k);
            if k == rb && m > 1 {
                break;
            }
            let y = py(v, ra, rb);
            let len = if m == 1 { 7.0 } else { 4.0 };
            let _ = writeln!(
                s,
                r##"<line x1="{x1}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="black"/>"##,
                x1 + len
            );
            if m == 1 {
                let _ = writeln!(
                    s,
                    r#"<text x="{}" y="{:.1}" text-anchor="start">10<tspan dy="-6" font-size="10">{k}</tspan></text>"#,
                    x1 + 10.0,
                    y + 4.0
                );
            }
        }
    }
    // x ticks.
    for n in 1..=(nmax as usize) {
        let x = px(n as f64);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{y0}" x2="{x:.1}" y2="{y1}" stroke="#eee"/>"##
        );
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{y1}" x2="{x:.1}" y2="{}" stroke="black"/>"##,
            y1 + 6.0
        );
        let _ = writeln!(
            s,
            r#"<text x="{x:.1}" y="{}" text-anchor="middle">{n}</text>"#,
            y1 + 21.0
        );
    }
    // Frame and axis labels.
    let _ = writeln!(
        s,
        r##"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="black"/>"##,
        x1 - x0,
        y1 - y0
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">n (number of passive links)</text>"#,
        (x0 + x1) / 2.0,
        y1 + 45.0
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate(28 {}) rotate(-90)" text-anchor="middle">operations (add + mul + div + sqrt + trig)</text>"#,
        (y0 + y1) / 2.0
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate({} {}) rotate(90)" text-anchor="middle">time (ms)</text>"#,
        w - 30.0,
        (y0 + y1) / 2.0
    );
    // Series.
    for se in &series {
        let (a, b) = if se.right_axis { (ra, rb) } else { (la, lb) };
        let pts: Vec<String> = se
            .pts
            .iter()
            .filter(|p| p.1 > 0.0)
            .map(|&(n, v)| format!("{:.1},{:.1}", px(n), py(v, a, b)))
            .collect();
        let dash = if se.dash.is_empty() {
            String::new()
        } else {
            format!(r#" stroke-dasharray="{}""#, se.dash)
        };
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2"{dash}/>"#,
            pts.join(" "),
            se.color
        );
        for p in &pts {
            let (x, y) = p.split_once(',').unwrap_or(("0", "0"));
            if se.right_axis {
                let _ = writeln!(
                    s,
                    r#"<rect x="{:.1}" y="{:.1}" width="7" height="7" fill="{}"/>"#,
                    x.parse::<f64>().unwrap_or(0.0) - 3.5,
                    y.parse::<f64>().unwrap_or(0.0) - 3.5,
                    se.color
                );
            } else {
                let _ = writeln!(s, r#"<circle cx="{x}" cy="{y}" r="3.5" fill="{}"/>"#, se.color);
            }
        }
    }
    // Legend (bottom right inside the plot area, where the curves leave room).
    let lh = 20.0;
    let (lx, ly) = (x1 - 302.0, y1 - 12.0 - (lh * series.len() as f64 + 8.0));
    let _ = writeln!(
        s,
        r##"<rect x="{lx}" y="{ly}" width="290" height="{}" fill="white" fill-opacity="0.9" stroke="#999"/>"##,
        lh * series.len() as f64 + 8.0
    );
    for (i, se) in series.iter().enumerate() {
        let y = ly + 14.0 + lh * i as f64;
        let dash = if se.dash.is_empty() {
            String::new()
        } else {
            format!(r#" stroke-dasharray="{}""#, se.dash)
        };
        let _ = writeln!(
            s,
            r#"<line x1="{}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="{}" stroke-width="2"{dash}/>"#,
            lx + 8.0,
            lx + 40.0,
            se.color
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{:.1}">{}</text>"#,
            lx + 48.0,
            y + 4.0,
            esc(se.label)
        );
    }
    let _ = writeln!(s, "</svg>");
    s
}

fn main() -> Result<()> {
    let args = parse_args()?;
    let tmp = std::env::temp_dir().join(format!("xynr-scaling-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    let rustc_version = Command::new(&args.rustc)
        .arg("--version")
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "rustc (unknown version)".into());
    let cores = std::thread::available_parallelism().map_or(0, |c| c.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".into());
    let mut rows = Vec::new();
    let mut stopped = None;
    for n in 1..=args.max_n {
        eprintln!("scaling: n = {n}: emitting ...");
        let (e, emit_s, emit_runs) = measure_emission(n, args.reps)?;
        let mut tree_nodes = 0.0;
        let (mut dag_nodes, mut lets) = (0, 0);
        let mut per_fn = Vec::new();
        for st in &e.stats {
            tree_nodes += st.tree_nodes;
            dag_nodes += st.dag_nodes;
            lets += st.lets;
            per_fn.push((st.kind, st.counts));
        }
        let (compile_s, compile_runs) = if args.compile {
            eprintln!(
                "scaling: n = {n}: {} bytes in {emit_s:.3} s; rustc -C opt-level=3 ...",
                e.source.len()
            );
            let (c, r) = measure_compile(&args.rustc, &tmp, n, &e.source, args.reps)?;
            (Some(c), r)
        } else {
            (None, 0)
        };
        let row = Row {
            n,
            emit_s,
            emit_runs,
            tree_nodes,
            arena_nodes: e.arena_nodes,
            dag_nodes,
            lets,
            per_fn,
            bytes: e.source.len(),
            compile_s,
            compile_runs,
        };
        eprintln!(
            "scaling: n = {n}: emission {} (best of {}), {} ops, rustc {}",
            fmt_s(row.emit_s),
            row.emit_runs,
            row.total_ops(),
            row.compile_s.map_or("skipped".into(), |c| format!(
                "{} (best of {})",
                fmt_s(c),
                row.compile_runs
            ))
        );
        rows.push(row);
        if emit_s > EMIT_LIMIT_S {
            stopped = Some(n);
            break;
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);

    let table = tables(&rows);
    let detail = breakdown(&rows);
    let (growth_text, _) = growth(&rows);
    let cmd = format!(
        "cargo run --release -p codegen --example scaling -- --max-n {} --out {}",
        args.max_n,
        args.out.display()
    );
    let mut md = String::new();
    let _ = writeln!(md, "# Codegen scaling\n");
    let _ = writeln!(
        md,
        "Measured {} on the project machine ({cores} cores, shared with other jobs: 1-minute load average \
         {load} at the start, so the times are noisy), {rustc_version}, by\n\n```sh\n{cmd}\n```\n",
        utc_now()
    );
    let _ = writeln!(
        md,
        "- **emission**: wall time of `codegen::files::emit(n)` in a release build (model, lowering, \
         `syn` + `prettyplease` formatting of all seven functions; no file I/O), best of {} runs while one \
         run takes under {REPEAT_BELOW_S:.0} s.\n\
         - **tree nodes**: the outputs' expression trees with no sharing at all (what hash-consing and \
         memoisation avoid), summed over the seven functions; **arena nodes**: every node the hash-consed, simplifying arena created while \
         building the model (including intermediates that end up unused); **DAG nodes**: simplified nodes \
         reachable from each function's outputs, summed over the seven functions (a node shared by several \
         functions counts once for each, so the sum can exceed the arena count); **lets**: emitted \
         bindings after lowering to binary operations, the second hash-consing (CSE) and dead-code removal.\n\
         - **ops** = add + mul + div + sqrt + trig after CSE (a sin/cos pair of one angle counts once); \
         \"mature tools\" is the flat-map count of mature symbolic tools after their CSE (math.md, \"Reference figures\").\n\
         - **rustc -O3**: wall time of `rustc --edition 2021 --crate-type lib -C opt-level=3 nN.rs` on the \
         emitted module alone (it is self-contained), best of {} runs while one takes under {REPEAT_BELOW_S:.0} s.\n",
        args.reps, args.reps
    );
    if let Some(n) = stopped {
        let _ = writeln!(
            md,
            "Stopped after n = {n}: its emission took over {EMIT_LIMIT_S:.0} s.\n"
        );
    }
    let _ = writeln!(md, "{table}");
    let _ = writeln!(md, "![codegen scaling](codegen-scaling.svg)\n");
    let _ = writeln!(md, "{growth_text}");
    let _ = writeln!(md, "Operations per function:\n\n{detail}");

    print!("{md}");
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let md_path = args.out.join("codegen-scaling.md");
    let svg_path = args.out.join("codegen-scaling.svg");
    std::fs::write(&md_path, &md).with_context(|| format!("cannot write {}", md_path.display()))?;
    std::fs::write(&svg_path, svg(&rows)).with_context(|| format!("cannot write {}", svg_path.display()))?;
    eprintln!("scaling: wrote {} and {}", md_path.display(), svg_path.display());
    Ok(())
}
