//! The `xynr` binary: `run` writes the CSV interface, and every broken scenario or bad
//! invocation fails with one clear line naming the field, never a panic or a backtrace.

use std::path::PathBuf;
use std::process::Command;

const BASE: &str = include_str!("../../scenarios/paper-tracking-no-gravity.toml");

fn xynr() -> Command {
    Command::new(env!("CARGO_BIN_EXE_xynr"))
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("xynr-cli-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A fast variant of the paper scenario (coarse step) for CLI tests.
fn fast() -> String {
    BASE.replace("dt = 0.001", "dt = 0.01")
}

#[test]
fn run_writes_the_csv_interface() {
    let d = tmpdir("run");
    let file = d.join("s.toml");
    std::fs::write(&file, fast()).unwrap();
    let out = xynr()
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            d.join("o").to_str().unwrap(),
            "--no-plots",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("paper-tracking-no-gravity") && stdout.contains("final CP error"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(d.join("o/paper-tracking-no-gravity.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t", "x0", "y0", "th1", "th2", "dx0", "dy0", "dth1", "dth2", "ax", "ay", "ux", "uy", "zeta0", "zeta1", "zeta2",
        "zeta3", "cpx", "cpy", "cpx_ref", "cpy_ref", "ex", "ey", "x0_ref", "y0_ref", "th1_ref", "th2_ref", "lrap1",
        "lrap2", "q1", "q2", "fx", "fy", "tau1", "tau2", "tau1_ref", "tau2_ref",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    assert!(
        csv.lines()
            .last()
            .unwrap()
            .starts_with("# self-check: error-dynamics residual "),
        "no self-check footer"
    );
    let rows: Vec<Vec<f64>> = lines
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1001, "t = 0, every multiple of dt, t = T");
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[1000][0], 10.0);
    assert!(rows
        .iter()
        .all(|r| r.len() == header.len() && r.iter().all(|v| v.is_finite())));
}

/// (what, edit of the base scenario, text the error must contain)
fn broken() -> Vec<(&'static str, String, &'static str)> {
    let b = fast();
    vec![
        (
            "unknown key",
            b.replace("duration = 10.0", "duration = 10.0\ndurration = 3.0"),
            "durration",
        ),
        (
            "TOML syntax",
            b.replace("duration = 10.0", "duration = = 10.0"),
            "line 19, column 12",
        ),
        (
            "theta length",
            b.replace(
                "goal  = { x0 = 1.0, y0 = 2.0, theta = [0.0, 0.7853981633974483] }",
                "goal = { x0 = 1.0, y0 = 2.0, theta = [0.0] }",
            ),
            "plan.goal.theta",
        ),
        (
            "zeta length",
            b.replace("zeta_goal  = [0.1, 0.0, 0.0, 0.0]", "zeta_goal = [0.1, 0.0]"),
            "plan.zeta_goal",
        ),
        (
            "poles length",
            b.replace("poles = [-2.0]", "poles = [-2.0, -3.0]"),
            "track.poles",
        ),
        (
            "unstable pole",
            b.replace("poles = [-2.0]", "poles = [2.0]"),
            "track.poles[0]",
        ),
        ("non-finite", b.replace("x0 = 0.9", "x0 = nan"), "track.start.x0"),
        (
            "negative mass",
            b.replace("mass = 1.0", "mass = -1.0"),
            "robot.passive[0].mass",
        ),
        (
            "zero inertia",
            b.replace("inertia = 0.08333333333333333", "inertia = 0.0"),
            "robot.passive[0].inertia",
        ),
        (
            "com beyond spacing",
            b.replace("com = 0.5", "com = 0.7"),
            "robot.passive[0].com",
        ),
        (
            "hinge",
            b.replace("inertia = 0.08333333333333333", "inertia = 0.1"),
            "robot.passive[0]",
        ),
        (
            "negative duration",
            b.replace("duration = 10.0", "duration = -1.0"),
            "plan.duration",
        ),
        ("zero dt", b.replace("dt = 0.01", "dt = 0.0"), "sim.dt"),
        (
            "unreachable",
            b.replace("start = { x0 = 1.0, y0 = 1.0,", "start = { x0 = 9.0, y0 = 1.0,"),
            "plan.start",
        ),
        (
            "bad base",
            b.replace("kind = \"RR\"", "kind = \"RX\""),
            "robot.base.kind",
        ),
        (
            "zero zeta",
            b.replace("zeta_start = [0.1,", "zeta_start = [0.0,"),
            "plan.zeta_start[0]",
        ),
        (
            "joint limits",
            b.replace(
                "elbow = \"right\" }",
                "elbow = \"right\", limits = [[-0.1, 0.1], [0.0, 3.0]] }",
            ),
            "robot.base.limits[0]",
        ),
        (
            "bad limits",
            b.replace(
                "elbow = \"right\" }",
                "elbow = \"right\", limits = [[1.0, -1.0], [0.0, 3.0]] }",
            ),
            "robot.base.limits[0]",
        ),
        (
            "opposite zeta signs",
            b.replace("zeta_goal  = [0.1,", "zeta_goal  = [-0.1,"),
            "same sign",
        ),
        (
            "plan through a singularity",
            b.replace("theta = [0.0, 0.39269908169872414] }", "theta = [0.0, 0.0] }")
                .replace(
                    "goal  = { x0 = 1.0, y0 = 2.0, theta = [0.0, 0.7853981633974483] }",
                    "goal = { x0 = 2.0, y0 = 1.0, theta = [0.0, 0.0] }",
                ),
            "reaches zero at t = ",
        ),
        (
            "unknown cost",
            format!("{b}\n[plan.optimize]\ncost = \"jerk\"\n"),
            "plan.optimize.cost: unknown cost \"jerk\"",
        ),
        (
            "negative weight",
            format!("{b}\n[plan.optimize]\ncost = {{ accel = 1.0, swing = -1.0 }}\n"),
            "plan.optimize.cost.swing",
        ),
        (
            "extra too large",
            format!("{b}\n[plan.optimize]\ncost = \"accel\"\nextra = 99\n"),
            "plan.optimize.extra",
        ),
        (
            "optimize without cost",
            format!("{b}\n[plan.optimize]\nextra = 4\n"),
            "plan.optimize.cost: missing",
        ),
        (
            "unknown optimize key",
            format!("{b}\n[plan.optimize]\ncost = \"accel\"\nsolver = \"ipopt\"\n"),
            "plan.optimize.solver",
        ),
        (
            "no passive links",
            b.split("[[robot.passive]]").next().unwrap().to_string() + &b[b.find("[plan]").unwrap()..],
            "robot.passive",
        ),
    ]
}

#[test]
fn check_rejects_each_broken_scenario_by_field() {
    let d = tmpdir("broken");
    for (what, text, needle) in broken() {
        let file = d.join("b.toml");
        std::fs::write(&file, &text).unwrap();
        for sub in ["check", "run"] {
            let mut cmd = xynr();
            cmd.args([sub, file.to_str().unwrap()]);
            if sub == "run" {
                cmd.args(["--out", d.join("o").to_str().unwrap(), "--no-plots"]);
            }
            let out = cmd.output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{what} ({sub}): {err}");
            assert!(
                err.contains(needle),
                "{what} ({sub}): message does not name `{needle}`: {err}"
            );
            assert!(
                !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
                "{what}: {err}"
            );
            assert_eq!(err.trim().lines().count(), 1, "{what}: one line: {err}");
        }
    }
}

#[test]
fn bad_invocations_fail_cleanly() {
    let d = tmpdir("inv");
    let missing = xynr()
        .args(["check", d.join("nope.toml").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(1));
    let said = String::from_utf8_lossy(&missing.stderr);
    // the path, what failed and the operating system's reason, once
    assert!(said.contains("nope.toml: cannot read: No such file"), "{said}");
    assert_eq!(said.matches("No such file").count(), 1, "{said}");
    // an output "directory" that is a file cannot be created or written
    let blocker = d.join("file");
    std::fs::write(&blocker, "x").unwrap();
    let file = d.join("s.toml");
    std::fs::write(&file, fast()).unwrap();
    for args in [
        vec![
            "run",
            file.to_str().unwrap(),
            "--out",
            blocker.to_str().unwrap(),
            "--no-plots",
        ],
        vec!["paper", "--out", blocker.to_str().unwrap(), "--no-plots"],
    ] {
        let out = xynr().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("output directory"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

#[test]
fn generated_impl_for_an_unshipped_n_names_the_codegen_command() {
    let d = tmpdir("impl");
    let up = "1.5707963267948966";
    // the first n without an emitted module (n = 7 now). 10 s and RK4 at 10 ms keep the run
    // short: with poles at -2 no method holds an n = 7 plan to 1e-6 m anyway, since the closed
    // loop's rounding floor is above it (BENCHMARKS.md, "Large n"); this test is about --impl.
    let n = generated::SHIPPED.iter().max().unwrap() + 1;
    let mut text = String::from("name = \"five\"\n[robot]\ngravity = 9.81\nbase = { kind = \"PP\" }\n");
    for _ in 0..n {
        text.push_str("[[robot.passive]]\nrod = 1.0\n");
    }
    let theta = vec![up; n].join(", ");
    let zeta = std::iter::once("9.81")
        .chain(std::iter::repeat("0.0").take(2 * n - 1))
        .collect::<Vec<_>>()
        .join(", ");
    text.push_str(&format!(
        "[plan]\nduration = 10.0\nstart = {{ x0 = 0.0, y0 = 0.0, theta = [{theta}] }}\ngoal = {{ x0 = 0.2, y0 = 0.0, theta = [{theta}] }}\nzeta_start = [{zeta}]\nzeta_goal = [{zeta}]\n[sim]\ndt = 0.01\nmethod = \"rk4\"\n"
    ));
    let file = d.join("five.toml");
    std::fs::write(&file, text).unwrap();
    let out = xynr()
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            d.join("o").to_str().unwrap(),
            "--no-plots",
            "--impl",
            "generated",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains(&format!("cargo run -p codegen -- --n {n}")), "{err}");
    // and the generic implementation runs it
    let ok = xynr()
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            d.join("o").to_str().unwrap(),
            "--no-plots",
            "--impl",
            "generic",
        ])
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
}

/// A failed run (here a plan through a singularity) leaves the earlier CSV of the same name
/// byte for byte, and no temporary file behind.
#[test]
fn a_failed_run_keeps_the_earlier_csv() {
    let d = tmpdir("keep");
    let file = d.join("s.toml");
    let o = d.join("o");
    std::fs::write(&file, fast()).unwrap();
    let ok = xynr()
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
            "--no-plots",
        ])
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    let csv = o.join("paper-tracking-no-gravity.csv");
    let before = std::fs::read(&csv).unwrap();
    assert!(before.len() > 1000);
    let infeasible = fast()
        .replace("theta = [0.0, 0.39269908169872414] }", "theta = [0.0, 0.0] }")
        .replace(
            "goal  = { x0 = 1.0, y0 = 2.0, theta = [0.0, 0.7853981633974483] }",
            "goal = { x0 = 2.0, y0 = 1.0, theta = [0.0, 0.0] }",
        );
    std::fs::write(&file, infeasible).unwrap();
    let bad = xynr()
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
            "--no-plots",
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1), "{}", String::from_utf8_lossy(&bad.stderr));
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        before,
        "the failed run changed the earlier CSV"
    );
    let names: Vec<String> = std::fs::read_dir(&o)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["paper-tracking-no-gravity.csv".to_string()], "{names:?}");
}

/// A scenario name can never put a file outside --out, with or without plots.
#[test]
fn scenario_names_cannot_escape_the_output_directory() {
    let d = tmpdir("escape");
    let inner = d.join("a/b");
    std::fs::create_dir_all(&inner).unwrap();
    let file = d.join("s.toml");
    std::fs::write(
        &file,
        fast().replace("name = \"paper-tracking-no-gravity\"", "name = \"../../x\""),
    )
    .unwrap();
    for plots in [true, false] {
        let mut cmd = xynr();
        cmd.args([
            "run",
            file.to_str().unwrap(),
            "--out",
            inner.join("o").to_str().unwrap(),
        ]);
        if !plots {
            cmd.arg("--no-plots");
        }
        let out = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("name: "), "{err}");
        assert!(
            !d.join("a/x.csv").exists() && !inner.join("x.csv").exists(),
            "a file escaped --out"
        );
    }
}

/// `xynr run` into a directory with earlier runs adds its run to index.html; running a name
/// again replaces only that run's entry.
#[test]
fn run_adds_to_an_existing_index() {
    let d = tmpdir("index");
    let o = d.join("o");
    let run = |name: &str| {
        let file = d.join(format!("{name}.toml"));
        std::fs::write(
            &file,
            fast().replace("name = \"paper-tracking-no-gravity\"", &format!("name = \"{name}\"")),
        )
        .unwrap();
        let out = xynr()
            .args(["run", file.to_str().unwrap(), "--out", o.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        std::fs::read_to_string(o.join("index.html")).unwrap()
    };
    let first = run("first");
    assert!(first.contains("id=\"first\""));
    let both = run("second");
    assert!(
        both.contains("id=\"first\"") && both.contains("id=\"second\""),
        "the second run replaced the page"
    );
    assert!(
        both.find("id=\"first\"") < both.find("id=\"second\""),
        "earlier runs come first"
    );
    let again = run("first");
    assert_eq!(again.matches("id=\"first\"").count(), 1);
    assert!(again.contains("id=\"second\""));
    assert!(again.contains("error-dynamics residual"));
}

/// A small robustness sweep (coarse step, two values per range): the gravity tracking scenario.
fn small_robust(extra: &str) -> String {
    include_str!("../../scenarios/paper-tracking-gravity.toml").replace("dt = 0.001", "dt = 0.01")
        + "\n[robust]\npoints = 2\nquick_points = 2\nnoise_repetitions = 2\npush_repetitions = 1\n"
        + extra
}

/// `xynr robust` writes the same CSV for one and two threads, its figures and score lines, and
/// joins an index.html that already holds a run.
#[test]
fn robust_is_thread_independent_and_joins_the_index() {
    let d = tmpdir("robust");
    let file = d.join("s.toml");
    std::fs::write(&file, small_robust("")).unwrap();
    let o = d.join("o");
    // a run first: the sweep must add to its page, not replace it
    let run = xynr()
        .args(["run", file.to_str().unwrap(), "--out", o.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let mut csvs = Vec::new();
    for threads in ["1", "2"] {
        let out = xynr()
            .args([
                "robust",
                file.to_str().unwrap(),
                "--out",
                o.to_str().unwrap(),
                "--threads",
                threads,
                "--seed",
                "7",
            ])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        let lines: Vec<&str> = stdout.lines().collect();
        assert_eq!(lines.len(), 7, "{stdout}");
        for (line, c) in lines
            .iter()
            .zip(["model", "noise", "lag", "delay", "sampling", "pushes"])
        {
            assert!(
                line.starts_with(&format!("robust criterion={c} score=")) && line.contains(" trials="),
                "{line}"
            );
        }
        assert!(lines[6].starts_with("robust overall score="), "{stdout}");
        csvs.push(std::fs::read_to_string(o.join("paper-tracking-gravity-robust.csv")).unwrap());
    }
    assert_eq!(csvs[0], csvs[1], "the CSV depends on the thread count");
    let rows: Vec<&str> = csvs[0].lines().collect();
    assert_eq!(
        rows[0],
        "criterion,parameter,value,repetition,success,final_error,max_error,stop_reason"
    );
    // n = 2: 7 model parameters, noise 2 x 2, lag, delay, sampling, pushes: 2 values each
    assert_eq!(rows.len() - 1, 7 * 2 + 4 + 2 + 2 + 2 + 2);
    for c in ["model", "noise", "lag", "delay", "sampling", "pushes"] {
        let png = o.join(format!("paper-tracking-gravity-robust/{c}.png"));
        assert!(
            std::fs::metadata(&png).map(|m| m.len() > 1000).unwrap_or(false),
            "{} missing",
            png.display()
        );
    }
    let html = std::fs::read_to_string(o.join("index.html")).unwrap();
    assert!(
        html.contains("<h2 id=\"robustness\">Robustness</h2>")
            && html.contains("paper-tracking-gravity-robust/noise.png"),
        "no robustness section"
    );
    assert!(
        html.contains("paper-tracking-gravity/error.png"),
        "the earlier run left the page"
    );
    // a failing sweep (a bad [robust] value) leaves the earlier CSV as it was
    std::fs::write(&file, small_robust("threshold = -1.0\n")).unwrap();
    let bad = xynr()
        .args(["robust", file.to_str().unwrap(), "--out", o.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("robust.threshold") && !err.contains("panicked"), "{err}");
    assert_eq!(
        std::fs::read_to_string(o.join("paper-tracking-gravity-robust.csv")).unwrap(),
        csvs[0]
    );
    // a scenario without [track] is refused with what to add
    let planning = include_str!("../../scenarios/paper-planning-gravity.toml").replace("[track]\npoles = [-2.0]\n", "");
    assert!(!planning.contains("[track]"));
    std::fs::write(&file, planning).unwrap();
    let no_track = xynr()
        .args(["robust", file.to_str().unwrap(), "--out", o.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!no_track.status.success() && String::from_utf8_lossy(&no_track.stderr).contains("[track]"));
}

/// `xynr check` ends with the closed loop's rounding floor: for the twelve rods of
/// `scenarios/twelve-rods-gravity.toml` with the
/// scenario's poles at −20 it is far below the self-check's tolerance and no warning follows;
/// with the same plan at −2 it is above a kilometre and the warning names the fix.
#[test]
fn check_prints_the_rounding_floor_and_warns_when_the_poles_are_too_slow() {
    let d = tmpdir("floor");
    let fast = include_str!("../../scenarios/twelve-rods-gravity.toml");
    for (poles, warned) in [("-20.0", false), ("-2.0", true)] {
        let file = d.join(format!("rods{poles}.toml"));
        std::fs::write(&file, fast.replace("poles = [-20.0]", &format!("poles = [{poles}]"))).unwrap();
        let out = xynr().args(["check", file.to_str().unwrap()]).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let stdout = String::from_utf8_lossy(&out.stdout);
        let floor = stdout
            .lines()
            .find(|l| l.starts_with("rounding floor (track.poles): one ulp of "))
            .unwrap_or_else(|| panic!("{stdout}"));
        let metres: f64 = floor
            .split("by up to ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{floor}"));
        assert!(
            if warned { metres > 1e3 } else { metres < 1e-10 },
            "poles {poles}: {floor}"
        );
        assert!(stdout.contains("  with the poles scaled x2.5: "), "{stdout}");
        assert_eq!(
            stdout.contains("warning: above 1e-8 m") && stdout.contains("use faster poles"),
            warned,
            "poles {poles}: {stdout}"
        );
    }
}

/// `xynr run` refuses before it integrates when the predicted rounding floor is above 1 m (the
/// twelve rods with poles at −2: above a kilometre), naming the field, the floor and the fix,
/// and leaves no CSV behind.
#[test]
fn run_refuses_a_closed_loop_whose_rounding_floor_is_hopeless() {
    let d = tmpdir("hopeless");
    let rods = include_str!("../../scenarios/twelve-rods-gravity.toml").replace("poles = [-20.0]", "poles = [-2.0]");
    let file = d.join("slow.toml");
    std::fs::write(&file, rods).unwrap();
    let out_dir = d.join("out");
    let out = xynr()
        .args([
            "run",
            file.to_str().unwrap(),
            "--no-plots",
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    for needle in ["track.poles", "rounding floor", "faster poles", "--ignore-floor"] {
        assert!(err.contains(needle), "no {needle:?} in: {err}");
    }
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(!out_dir.join("twelve-rods-gravity.csv").exists());
}

/// A stationary plan of 1e-4 s is rounding (|a| = 240 m/s² where 9.81 is exact): `check` and
/// `run` refuse it and name `plan.duration` as the cause.
#[test]
fn a_plan_too_short_for_double_precision_is_refused_naming_its_duration() {
    let d = tmpdir("tiny");
    let grav = include_str!("../../scenarios/paper-tracking-gravity.toml");
    let tiny = grav
        .replace("duration = 10.0", "duration = 1e-4")
        .replace("x0 = 2.0", "x0 = 1.0")
        .replace("dt = 0.001", "dt = 1e-6");
    let file = d.join("tiny.toml");
    std::fs::write(&file, tiny).unwrap();
    for cmd in ["check", "run"] {
        let out_dir = d.join("out");
        let mut c = xynr();
        c.args([cmd, file.to_str().unwrap()]);
        if cmd == "run" {
            c.args(["--no-plots", "--out", out_dir.to_str().unwrap()]);
        }
        let out = c.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{cmd}: {err}");
        assert!(
            err.contains("plan.duration") && err.contains("too short"),
            "{cmd}: {err}"
        );
    }
}
