//! Figures, animation and report: `xynr run` on a coarse paper scenario draws every file, each decodes and is not blank.

use approx::assert_relative_eq;
use runtime::app::report::{self, figures, gif, plot, strobe, Geometry, Trace};
use runtime::app::Scenario;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh directory under the system temp dir.
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("xynr-figures-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper's gravity tracking scenario with a coarse step (fast) written to `dir`.
fn coarse_scenario(dir: &Path) -> (PathBuf, Scenario) {
    let (file, text) = runtime::app::paper::SCENARIOS[3];
    assert!(text.contains("dt = 0.001"), "{file} no longer sets dt = 0.001");
    let text = text.replace("dt = 0.001", "dt = 0.01");
    let path = dir.join(file);
    std::fs::write(&path, &text).unwrap();
    let sc = Scenario::parse(file, &text).unwrap();
    (path, sc)
}

fn xynr(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_xynr"))
        .args(args)
        .output()
        .expect("xynr runs");
    assert!(
        out.status.success(),
        "xynr {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// RGB8 pixels and size of a PNG.
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let mut reader = png::Decoder::new(File::open(path).unwrap())
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Coloured (not white, grey or black: data, not axes or grid) pixels inside the rectangle [x0, x1) x [y0, y1).
fn ink(w: u32, px: &[u8], (x0, y0, x1, y1): (u32, u32, u32, u32)) -> usize {
    let mut count = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let i = ((y * w + x) * 3) as usize;
            let (mx, mn) = (px[i..i + 3].iter().max().unwrap(), px[i..i + 3].iter().min().unwrap());
            if mx - mn > 40 {
                count += 1;
            }
        }
    }
    count
}

fn colours(px: &[u8]) -> usize {
    let mut seen = std::collections::HashSet::new();
    for p in px.chunks_exact(3) {
        seen.insert([p[0], p[1], p[2]]);
        if seen.len() > 8 {
            break;
        }
    }
    seen.len()
}

#[test]
fn every_figure_is_drawn_decodes_and_has_ink() {
    let dir = temp_dir("all");
    let (scen, sc) = coarse_scenario(&dir);
    let out = dir.join("out");
    xynr(&["run", scen.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let run_dir = out.join(&sc.name);
    let n = sc.n();

    // time plots: size from the panel count, ink inside every panel's plot area
    for (k, (file, _)) in figures::TIME_FIGURES.iter().enumerate() {
        let path = run_dir.join(file);
        let (w, h, px) = decode_png(&path);
        let panels = figures::panel_count(k, n);
        assert_eq!((w, h), (plot::WIDTH, plot::figure_height(panels)), "{file}");
        assert!(colours(&px) > 2, "{file} is blank");
        for p in 0..panels as u32 {
            let top = plot::TITLE_HEIGHT + p * plot::PANEL_HEIGHT;
            // inside the axes: right of the y labels, above the x labels
            let area = (140, top + 20, w - 40, top + plot::PANEL_HEIGHT - 60);
            let got = ink(w, &px, area);
            assert!(got > 500, "{file} panel {p}: only {got} inked pixels in the plot area");
        }
    }
    // the margin figure: no [plan.limits] here, so one panel (the LRAP accelerations)
    assert_margin_ink(&run_dir.join(report::margins::MARGIN_FIGURE.0), 1);
    // stroboscopic views
    for (file, _) in strobe::STROBE_FIGURES {
        let (w, h, px) = decode_png(&run_dir.join(file));
        assert_eq!((w, h), strobe::STROBE_SIZE, "{file}");
        assert!(colours(&px) > 2, "{file} is blank");
        let got = ink(w, &px, (100, 120, w - 30, h - 70));
        assert!(got > 2000, "{file}: only {got} inked pixels in the plot area");
    }
    // animation
    let mut opts = ::gif::DecodeOptions::new();
    opts.set_color_output(::gif::ColorOutput::Indexed);
    let mut dec = opts
        .read_info(File::open(run_dir.join(gif::GIF_FILE)).unwrap())
        .unwrap();
    assert_eq!((dec.width() as u32, dec.height() as u32), gif::GIF_SIZE);
    let mut frames = 0;
    while dec.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert!(frames > 1, "the GIF has {frames} frame(s)");
    assert_eq!(frames, gif::FRAMES);

    // the minimal plan is not optimised: no comparison figure
    assert!(!run_dir.join(report::compare::COMPARE_FIGURE.0).exists());

    // index.html: every src / href names a file that exists; every drawn file is linked
    let (html, links) = index_links(&out);
    for file in report::file_names() {
        let rel = format!("{}/{file}", sc.name);
        assert!(links.contains(&rel), "index.html does not show {rel}");
    }
    assert!(
        html.contains("paper-tracking-gravity") && html.contains("poles = [-2.0]"),
        "index.html lacks the scenario text"
    );
    assert!(html.contains("&quot;RR&quot;"), "the scenario text is not HTML-escaped");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The text of `out/index.html` and its links (src and href, page anchors left out), each
/// checked to name a file that exists inside `out`.
fn index_links(out: &Path) -> (String, Vec<String>) {
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let mut links = Vec::new();
    for attr in ["src=\"", "href=\""] {
        for part in html.split(attr).skip(1) {
            let link = &part[..part.find('"').unwrap()];
            if !link.starts_with('#') {
                links.push(link.to_string());
            }
        }
    }
    for link in &links {
        assert!(
            !link.contains("://") && !link.starts_with('/'),
            "index.html links outside the directory: {link}"
        );
        assert!(
            out.join(link).is_file(),
            "index.html links to {link}, which does not exist"
        );
    }
    (html, links)
}

/// An optimised scenario's run draws `plan_compare.png` (the minimal and the optimised plan),
/// with data in both halves, and index.html shows it through a link that resolves.
#[test]
fn an_optimised_run_draws_the_plan_comparison_and_links_it() {
    let dir = temp_dir("compare");
    let text = include_str!("../../scenarios/gravity-optimised.toml").replace("dt = 0.001", "dt = 0.01");
    let scen = dir.join("gravity-optimised.toml");
    std::fs::write(&scen, &text).unwrap();
    let out = dir.join("out");
    xynr(&["run", scen.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let (file, caption) = report::compare::COMPARE_FIGURE;
    let rel = format!("gravity-optimised/{file}");
    let (w, h, px) = decode_png(&out.join(&rel));
    assert_eq!((w, h), report::compare::SIZE);
    assert!(colours(&px) > 2, "{file} is blank");
    let path = ink(
        w,
        &px,
        (60, plot::TITLE_HEIGHT + 20, report::compare::PATH_WIDTH - 20, h - 60),
    );
    let time = ink(
        w,
        &px,
        (
            report::compare::PATH_WIDTH + 140,
            plot::TITLE_HEIGHT + 20,
            w - 40,
            h - 60,
        ),
    );
    assert!(
        path > 500 && time > 500,
        "{file}: {path} and {time} inked pixels in the path and time panels"
    );
    let (html, links) = index_links(&out);
    assert!(links.contains(&rel), "index.html does not show {rel}");
    assert!(html.contains(caption), "index.html lacks the caption");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Checks that a margin figure has `panels` panels, each with data drawn inside its axes.
fn assert_margin_ink(path: &Path, panels: usize) {
    let (w, h, px) = decode_png(path);
    assert_eq!((w, h), (plot::WIDTH, plot::figure_height(panels)), "{}", path.display());
    for p in 0..panels as u32 {
        let top = plot::TITLE_HEIGHT + p * plot::PANEL_HEIGHT;
        let area = (140, top + 20, w - 40, top + plot::PANEL_HEIGHT - 60);
        let got = ink(w, &px, area);
        assert!(
            got > 500,
            "{} panel {p}: only {got} inked pixels in the plot area",
            path.display()
        );
    }
}

/// margins.png of a scenario with limits: the usage panel (one curve per bound, crossing the
/// plot as the plan speeds up and slows down) and the ζ panel both carry ink.
#[test]
fn the_margin_figure_draws_every_limit_and_the_zeta_margins() {
    let dir = temp_dir("margins");
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/limits-shortest.toml");
    let sc = Scenario::parse(file, &std::fs::read_to_string(file).unwrap()).unwrap();
    assert!(
        sc.plan_limits.accel.is_some() && sc.plan_limits.zeta_margin.is_some(),
        "{file} lost its limits"
    );
    report::register_font();
    report::margins::draw_margins(&runtime::app::resolve(&sc).unwrap(), &dir).unwrap();
    assert_margin_ink(&dir.join(report::margins::MARGIN_FIGURE.0), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn arm_geometry_ends_at_the_flat_output() {
    let dir = temp_dir("geo");
    let (scen, sc) = coarse_scenario(&dir);
    let out = dir.join("out");
    xynr(&[
        "run",
        scen.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(out.join(format!("{}.csv", sc.name)).is_file());
    assert!(
        !out.join(&sc.name).exists() && !out.join("index.html").exists(),
        "--no-plots drew figures"
    );
    let tr = Trace::read(&out.join(format!("{}.csv", sc.name))).unwrap();
    let geo = Geometry::new(&tr, &sc.robot, &sc.base).unwrap();
    let (cx, cy, x0, y0) = (
        tr.col("cpx").unwrap(),
        tr.col("cpy").unwrap(),
        tr.col("x0").unwrap(),
        tr.col("y0").unwrap(),
    );
    for i in (0..tr.len()).step_by(97) {
        let pose = geo.pose(i).unwrap();
        let tip = pose.passive[sc.n()];
        assert_relative_eq!(&tip[..], &[cx[i], cy[i]][..], epsilon = 1e-9, max_relative = 0.0);
        // the actuated links run from the base origin to the first passive joint
        assert_eq!(pose.actuated[0], sc.base.origin());
        let end = pose.actuated[pose.actuated.len() - 1];
        assert_eq!(end, [x0[i], y0[i]]);
        // and the joint values reproduce that point
        let q = [tr.col("q1").unwrap()[i], tr.col("q2").unwrap()[i]];
        let p = sc.base.two("test").unwrap().forward(q).unwrap();
        assert_relative_eq!(&p[..], &[x0[i], y0[i]][..], epsilon = 1e-9, max_relative = 0.0);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run that stops early keeps its rows and figures under `NAME.stopped` and leaves the
/// earlier finished run of the same scenario (its CSV, figures and index entry) as it was.
#[test]
fn a_run_that_stops_early_is_drawn_beside_the_earlier_run_not_over_it() {
    let dir = temp_dir("stop");
    let (file, text) = runtime::app::paper::SCENARIOS[1];
    let sc = Scenario::parse(file, &text.replace("dt = 0.001", "dt = 0.01")).unwrap();
    let out = dir.join("out");
    // first a finished run of the scenario (coarse rows: fast)
    let good = dir.join("good.toml");
    std::fs::write(&good, text.replace("dt = 0.001", "dt = 0.01")).unwrap();
    xynr(&["run", good.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let csv = out.join(format!("{}.csv", sc.name));
    let fig = out.join(&sc.name).join(figures::TIME_FIGURES[0].0);
    let (csv_before, fig_before) = (std::fs::read(&csv).unwrap(), std::fs::read(&fig).unwrap());
    // then the same scenario from a start it cannot hold
    let from = "theta = [0.0, 0.39269908169872414] }\npoles = [-2.0]";
    assert!(text.contains(from), "{file} changed its tracking start");
    let scen = dir.join(file);
    std::fs::write(&scen, text.replace(from, "theta = [0.0, 1.2] }\npoles = [-4.0]")).unwrap();
    let res = Command::new(env!("CARGO_BIN_EXE_xynr"))
        .args(["run", scen.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!res.status.success(), "a stopped run must exit non-zero");
    let stem = runtime::app::output_name(&sc.name, true);
    let stderr = String::from_utf8_lossy(&res.stderr);
    assert!(stderr.contains(&format!("{stem}.csv keeps every row")), "{stderr}");
    let tr = Trace::read(&out.join(format!("{stem}.csv"))).unwrap();
    assert!(tr.stopped.is_some() && tr.len() > 2);
    for file in report::file_names() {
        assert!(
            out.join(&stem).join(file).is_file(),
            "{file} was not drawn for the stopped run"
        );
    }
    assert!(
        std::fs::read(&csv).unwrap() == csv_before,
        "the stopped run changed the earlier {}",
        csv.display()
    );
    assert!(
        std::fs::read(&fig).unwrap() == fig_before,
        "the stopped run redrew the earlier {}",
        fig.display()
    );
    assert!(Trace::read(&csv).unwrap().stopped.is_none());
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        html.contains("stopped at t = "),
        "index.html does not say the run stopped"
    );
    assert!(
        html.contains(&format!("{}/{}", sc.name, figures::TIME_FIGURES[0].0)),
        "index.html lost the earlier run"
    );
    assert!(
        html.contains(&format!("{stem}/{}", figures::TIME_FIGURES[0].0)),
        "index.html lacks the stopped run"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// plan_compare.png from two plans of the paper's gravity robot over the same move, 10 s and
/// 7 s (standing in for a minimal and an optimised one: the figure draws what it is handed):
/// it decodes at its size and carries ink in the path panel and in both time panels.
#[test]
fn the_plan_comparison_draws_both_plans_in_every_panel() {
    use runtime::app::report::compare::{draw_plan_compare, COMPARE_FIGURE, PATH_WIDTH, SIZE};
    use runtime::plan::Plan;
    let dir = temp_dir("compare");
    let robot = runtime::Robot::paper(9.81);
    let mut maps = runtime::Generic::new(&robot).unwrap();
    let up = std::f64::consts::FRAC_PI_2;
    let rest = |x0: f64| vec![x0, 1.0, up, up, 0.0, 0.0, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0];
    let slow = Plan::new(&mut maps, &rest(1.0), &rest(2.0), 10.0).unwrap();
    let fast = Plan::new(&mut maps, &rest(1.0), &rest(2.0), 7.0).unwrap();
    report::register_font();
    draw_plan_compare("two-plans", &robot, &slow, &fast, Some(9.9), &dir).unwrap();
    let (w, h, px) = decode_png(&dir.join(COMPARE_FIGURE.0));
    assert_eq!((w, h), SIZE);
    assert!(colours(&px) > 2, "plan_compare.png is blank");
    let path = ink(w, &px, (90, plot::TITLE_HEIGHT + 20, PATH_WIDTH - 20, h - 60));
    assert!(path > 300, "the CP path panel has only {path} inked pixels");
    for row in 0..2 {
        let top = plot::TITLE_HEIGHT + row * plot::PANEL_HEIGHT;
        let area = (PATH_WIDTH + 110, top + 20, w - 30, top + plot::PANEL_HEIGHT - 60);
        let got = ink(w, &px, area);
        assert!(got > 500, "time panel {row}: only {got} inked pixels in the plot area");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
