//! The optimiser, the shortest-duration search, the plan checks and the exports at their edges,
//! through the `xynr` binary as a user meets them: joint ranges that a plan leaves between its
//! ends, names whose files would collide, durations too long for double precision, a quadrature
//! stopped at its cap, rows off the dt grid, an interrupted `check`, and the messages of each.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const PLANNING: &str = include_str!("../../scenarios/paper-planning-no-gravity.toml");
const GRAVITY: &str = include_str!("../../scenarios/paper-planning-gravity.toml");
const OPTIMISED: &str = include_str!("../../scenarios/gravity-optimised.toml");

fn xynr() -> Command {
    Command::new(env!("CARGO_BIN_EXE_xynr"))
}

/// A scenario file `file` in `dir` with `text`.
fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str]) -> Output {
    xynr().args(args).output().unwrap()
}

fn check(file: &Path) -> Output {
    run(&["check", file.to_str().unwrap()])
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// `text` with every `from` replaced, which must be there.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} is not in the scenario");
    text.replace(from, to)
}

/// The paper's no-gravity plan takes q1 from 0.156 (start) down to -0.78 and up to 0.50 before it
/// ends at 0.316: a range [0.1, 0.35] holds at both ends and is left in between.
#[test]
fn a_joint_range_left_between_the_ends_of_the_plan_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let with = |range: &str| {
        edit(
            PLANNING,
            "elbow = \"right\" }",
            &format!("elbow = \"right\", limits = {range} }}"),
        )
    };
    let narrow = write(dir.path(), "narrow.toml", &with("[[0.1, 0.35], [1.0, 3.0]]"));
    let out = dir.path().join("out");
    // check, run and robust all plan through the same check
    for cmd in ["check", "run", "robust"] {
        let o =
            run(&[cmd, narrow.to_str().unwrap(), "--out", out.to_str().unwrap()][..if cmd == "check" { 2 } else { 4 }]);
        let said = text(&o);
        assert!(!o.status.success(), "{cmd}: {said}");
        assert!(
            said.contains("robot.base.limits[0] = [0.1, 0.35]") && said.contains("q1 leaves the range at t = "),
            "{cmd}: {said}"
        );
    }
    // a range the whole plan stays in passes, and check prints its use along the plan
    let o = check(&write(dir.path(), "wide.toml", &with("[[-1.0, 0.6], [1.0, 3.0]]")));
    let said = text(&o);
    assert!(o.status.success(), "{said}");
    assert!(
        said.contains("robot.base.limits[0]") && said.contains("% of the half-range used"),
        "{said}"
    );
}

/// `arm-v1` and `arm v1` both export to `xynr_plan_arm_v1.h`: the second export is refused and the
/// first file stays as it was; the same scenario may replace its own export.
#[test]
fn an_export_never_replaces_the_export_of_another_scenario_with_the_same_identifier() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let named = |name: &str, file: &str| {
        write(
            dir.path(),
            file,
            &edit(
                GRAVITY,
                "name = \"paper-planning-gravity\"",
                &format!("name = \"{name}\""),
            ),
        )
    };
    let (a, b) = (named("arm-v1", "a.toml"), named("arm v1", "b.toml"));
    let export = |f: &Path| run(&["export", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let o = export(&a);
    assert!(o.status.success(), "{}", text(&o));
    let header = out.join("xynr_plan_arm_v1.h");
    let first = std::fs::read(&header).unwrap();
    let o = export(&b);
    let said = text(&o);
    assert!(!o.status.success(), "{said}");
    assert!(
        said.contains("scenario `arm-v1`") && said.contains("refusing to replace it"),
        "{said}"
    );
    assert_eq!(std::fs::read(&header).unwrap(), first, "the first export was replaced");
    let o = export(&a);
    assert!(o.status.success(), "re-exporting the same scenario: {}", text(&o));
}

/// A name of 300 characters fits no file system once xynr adds its suffixes: `check` refuses it
/// with the limit, before anything is written.
#[test]
fn a_name_too_long_for_a_file_name_is_refused_by_check_with_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let long = "a".repeat(300);
    let f = write(
        dir.path(),
        "long.toml",
        &edit(
            GRAVITY,
            "name = \"paper-planning-gravity\"",
            &format!("name = \"{long}\""),
        ),
    );
    let o = check(&f);
    let said = text(&o);
    assert!(!o.status.success(), "{said}");
    assert!(said.contains("name: is 300 bytes long; at most 200 bytes"), "{said}");
}

/// `X-robust` would write the files of `xynr robust X`, `Z-sweep` those of `xynr sweep Z`, and
/// `foo.stopped` those of a stopped run of `foo`: such names are refused, naming the suffix.
#[test]
fn names_ending_in_the_suffixes_of_sweeps_and_stopped_runs_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (name, suffix) in [
        ("X-robust", "\"-robust\""),
        ("foo.stopped", "\".stopped\""),
        ("Y-ROBUST", "\"-robust\""),
        ("Z-sweep", "\"-sweep\""),
    ] {
        let f = write(
            dir.path(),
            "s.toml",
            &edit(
                GRAVITY,
                "name = \"paper-planning-gravity\"",
                &format!("name = \"{name}\""),
            ),
        );
        let o = check(&f);
        let said = text(&o);
        assert!(!o.status.success(), "{name}: {said}");
        assert!(said.contains("name: ") && said.contains(suffix), "{name}: {said}");
    }
}

/// At 1e5 s the rounding of the boundary derivatives, multiplied by powers of T, outweighs the
/// plan: the duration is too long, and a shorter one is the fix (at 1e-4 s it stays too short).
#[test]
fn a_plan_too_long_for_double_precision_is_called_too_long() {
    let dir = tempfile::tempdir().unwrap();
    let at = |t: &str, dt: &str| {
        let s = edit(GRAVITY, "duration = 10.0", &format!("duration = {t}"));
        write(dir.path(), "s.toml", &edit(&s, "dt = 0.001", &format!("dt = {dt}")))
    };
    let said = text(&check(&at("1e5", "10.0")));
    assert!(
        said.contains("100000 s is too long for double precision") && said.contains("use a shorter plan.duration"),
        "{said}"
    );
    // the stationary plan (goal = start) is regular at any duration, and rounding at 1e-4 s
    let still = edit(GRAVITY, "goal  = { x0 = 2.0", "goal  = { x0 = 1.0");
    let s = edit(&still, "duration = 10.0", "duration = 1e-4");
    let said = text(&check(&write(
        dir.path(),
        "s.toml",
        &edit(&s, "dt = 0.001", "dt = 1e-5"),
    )));
    assert!(
        said.contains("too short") && said.contains("use a longer plan.duration"),
        "{said}"
    );
}

/// T = 1.0005 s on a dt = 0.001 grid: the closed loop takes 1000 steps of T/1000 and the rows
/// fall at t = k · 1.0005e-3 s (T/1000 in double precision), which `check` says; at T = 10 s
/// they are multiples of dt.
#[test]
fn check_says_where_the_rows_fall_when_the_duration_is_no_multiple_of_dt() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "s.toml",
        &edit(GRAVITY, "duration = 10.0", "duration = 1.0005"),
    );
    let said = text(&check(&f));
    assert!(
        said.contains(
            "rows at t = k * 1.0004999999999999e-3 s and t = T: T = 1.0005 s is not a multiple of sim.dt = 0.001"
        ),
        "{said}"
    );
    let f = write(dir.path(), "t.toml", GRAVITY);
    let said = text(&check(&f));
    assert!(
        said.contains("rows at t = k * sim.dt = k * 0.001 s and t = T"),
        "{said}"
    );
}

/// The optimised 0.1 s plan of the paper's gravity robot: its cost integrand peaks so sharply
/// that the quadrature stops at its 4096 nodes with an estimated error of 7.5e-4 (four free
/// coefficients) to 4.5e-2 (one), which `check` states instead of calling the cost converged.
fn capped(extra: usize) -> String {
    let s = edit(OPTIMISED, "duration = 10.0", "duration = 0.1");
    let s = edit(&s, "dt = 0.001", "dt = 0.0001");
    edit(&s, "extra = 4 ", &format!("extra = {extra} "))
}

#[test]
fn a_quadrature_stopped_at_its_cap_says_so_with_the_error_it_reached() {
    let dir = tempfile::tempdir().unwrap();
    let said = text(&check(&write(dir.path(), "s.toml", &capped(1))));
    assert!(
        said.contains("the cost quadrature stopped at its cap of 4096 nodes")
            && said.contains("a longer plan.duration"),
        "{said}"
    );
    assert!(
        !said.contains("converged: the relative cost tolerance was met"),
        "{said}"
    );
}

/// `check` writes nothing, so an interrupt has nothing to clean up and must not say it did.
#[cfg(unix)]
#[test]
fn an_interrupted_check_claims_no_cleanup() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "s.toml", &capped(4));
    let child = xynr()
        .args(["check", f.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(500));
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let o = child.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(130),
        "the check finished before the signal: {said}"
    );
    assert!(
        said.contains("interrupted") && !said.contains("removed the unfinished outputs"),
        "{said}"
    );
}

/// `xynr check FILE | head`: a reader that closes the pipe before the report is printed ends the
/// command quietly with the status of a tool killed by SIGPIPE (141), never with a panic.
#[cfg(unix)]
#[test]
fn a_closed_stdout_pipe_ends_check_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "s.toml", PLANNING);
    let mut child = xynr()
        .args(["check", f.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // the only reader goes away at once, long before check has planned anything to print
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(!said.contains("panicked"), "{said}");
    assert_eq!(o.status.code(), Some(141), "{said}");
    assert!(said.is_empty(), "{said}");
}

/// n = 12 has no shipped module; the Rust export says how to emit the Rust one, not to use C.
#[test]
fn the_rust_export_of_an_unshipped_n_says_how_to_emit_the_rust_module() {
    let dir = tempfile::tempdir().unwrap();
    let f = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/twelve-rods-gravity.toml");
    let o = run(&[
        "export",
        f.to_str().unwrap(),
        "--lang",
        "rust",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let said = text(&o);
    assert!(!o.status.success(), "{said}");
    assert!(
        said.contains("`cargo run -p codegen -- --n 12`")
            && said.contains("generated::Tracker")
            && !said.contains("--lang c"),
        "{said}"
    );
}

/// A weight of 1e300 is echoed as written, not as its 301 decimal digits.
#[test]
fn a_huge_cost_weight_is_echoed_in_exponent_form() {
    let dir = tempfile::tempdir().unwrap();
    let s = edit(OPTIMISED, "cost = \"accel\"", "cost = { accel = 1.0, swing = 1e300 }");
    let said = text(&check(&write(dir.path(), "s.toml", &s)));
    assert!(!said.contains("000000000000"), "{said}");
    assert!(said.contains("1e300"), "{said}");
}

/// Runs `xynr check FILE` and kills it if it has not ended after `limit`: an optimisation must end
/// in bounded time whatever its input (this is a hang detector, not a speed test).
fn check_within(file: &Path, limit: std::time::Duration) -> Output {
    let mut child = xynr()
        .args(["check", file.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("xynr check {} did not end within {limit:?}", file.display());
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

/// The optimised gravity scenario with `[plan.optimize]`'s cost line replaced by `cost`.
fn weighted(cost: &str) -> String {
    edit(OPTIMISED, "cost = \"accel\"   # the integral of |(xdd0, ydd0)|^2", cost)
}

/// Weights whose minimal-plan cost overflows a double are refused before any solve, naming the
/// field; a weight near the float limit whose cost is finite is solved within its budget (the
/// solve works with the weights over the largest one), never hanging or printing NaN.
#[test]
fn a_cost_that_overflows_is_refused_and_huge_weights_end_in_bounded_time() {
    let dir = tempfile::tempdir().unwrap();
    let limit = std::time::Duration::from_secs(120);
    for w in ["1e308", "5e307", "2e307", "1e307"] {
        let f = write(
            dir.path(),
            "s.toml",
            &weighted(&format!("cost = {{ force = {w} }}\nmax_evaluations = 10")),
        );
        let o = check_within(&f, limit);
        let said = text(&o);
        assert!(!o.status.success(), "{w}: {said}");
        assert!(
            said.contains("plan.optimize.cost: ") && said.contains("overflows"),
            "{w}: {said}"
        );
        assert!(!said.contains("NaN") && !said.contains(" inf"), "{w}: {said}");
    }
    let f = write(
        dir.path(),
        "s.toml",
        &weighted("cost = { accel = 1.0, force = 1e300 }\nmax_evaluations = 10"),
    );
    let said = text(&check_within(&f, limit));
    assert!(
        said.contains("plan optimised") && said.contains("force = 1e300"),
        "{said}"
    );
    assert!(!said.contains("NaN") && !said.contains(" inf"), "{said}");
}

/// shortest-optimised.toml at a fixed 2.95 s, just above the optimised plans' T* (2.92 s) and
/// well below the minimal plan's (3.84 s): the optimiser works against an active base_speed
/// bound, over 4 rounds of the continuous check (38 evaluations with the default budget).
fn fixed_duration(budget: usize) -> String {
    let s = edit(
        SHORTEST_OPTIMISED,
        "duration = \"shortest\"\nmax_duration = 30.0",
        "duration = 2.95",
    );
    edit(&s, "extra = 2", &format!("extra = 2\nmax_evaluations = {budget}"))
}

const SHORTEST_OPTIMISED: &str = include_str!("../../scenarios/shortest-optimised.toml");

/// With 1 evaluation (the minimal plan, which breaks base_speed at 2.95 s) the solve stops at its
/// budget before meeting the limits: the error says so and names plan.optimize.max_evaluations,
/// not the limits; with the default budget the same scenario is solved. (SLSQP reaches a member
/// meeting the limits within 3 evaluations, so a budget of 3 or more returns a plan.)
#[test]
fn a_solve_stopped_by_its_budget_names_max_evaluations_not_the_limits() {
    let dir = tempfile::tempdir().unwrap();
    let o = check(&write(dir.path(), "s.toml", &fixed_duration(1)));
    let said = text(&o);
    assert!(!o.status.success(), "{said}");
    assert!(
        said.contains("plan.optimize.max_evaluations: ") && said.contains("evaluation budget"),
        "{said}"
    );
    assert!(!said.contains("relax the limits"), "{said}");
    let o = check(&write(dir.path(), "t.toml", &fixed_duration(1000)));
    assert!(o.status.success(), "{}", text(&o));
}

/// The budget holds for the whole optimisation, every refinement round included: the evaluations
/// `check` reports never exceed max_evaluations, and the line says the budget covers all rounds.
#[test]
fn the_evaluation_budget_covers_every_round() {
    let dir = tempfile::tempdir().unwrap();
    for budget in [80, 1000] {
        let o = check(&write(dir.path(), "s.toml", &fixed_duration(budget)));
        let said = text(&o);
        assert!(o.status.success(), "{budget}: {said}");
        let line = said.lines().find(|l| l.trim_start().starts_with("solve")).unwrap();
        let used: usize = line
            .split(": ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let rounds: usize = line
            .split(" in ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(used <= budget && rounds >= 2, "{budget}: {line}");
        assert!(
            line.contains(&format!("at most {budget} evaluations over all rounds")),
            "{line}"
        );
    }
}

/// At 1 ms the paper's gravity move is singular already as a minimal plan, and without a
/// zeta_margin the optimiser has no guard to keep: refused at once, naming plan.duration, before
/// any solve (and without blaming [plan.limits], of which there are none).
#[test]
fn a_hopeless_duration_is_refused_before_any_solve() {
    let dir = tempfile::tempdir().unwrap();
    let s = edit(OPTIMISED, "duration = 10.0", "duration = 0.001");
    let f = write(dir.path(), "s.toml", &edit(&s, "dt = 0.001", "dt = 0.00001"));
    let o = check_within(&f, std::time::Duration::from_secs(120));
    let said = text(&o);
    assert!(!o.status.success(), "{said}");
    assert!(
        said.contains("plan.duration: ") && said.contains("no solve is started"),
        "{said}"
    );
    assert!(!said.contains("relax [plan.limits]"), "{said}");
}

/// The paper's no-gravity move with |a| <= 8: no minimal plan up to max_duration = 10 s meets it
/// (the minimal plan's peak is 44 m/s^2 at 10 s), but the optimiser's family does, so the
/// shortest search over optimised plans starts at max_duration and finds T* below it.
#[test]
fn shortest_with_the_optimiser_searches_where_every_minimal_plan_fails() {
    let dir = tempfile::tempdir().unwrap();
    let s = edit(
        PLANNING,
        "duration = 10.0",
        "duration = \"shortest\"\nmax_duration = 10.0",
    );
    let s = format!("{s}\n[plan.limits]\naccel = 8.0\n\n[plan.optimize]\ncost = \"accel\"\nextra = 4\n");
    let o = check(&write(dir.path(), "s.toml", &s));
    let said = text(&o);
    assert!(o.status.success(), "{said}");
    let line = said
        .lines()
        .find(|l| l.starts_with("shortest duration of the optimised plans T* = "))
        .unwrap_or_else(|| panic!("{said}"));
    let t: f64 = line
        .split("T* = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(t > 1.0 && t <= 10.0, "{line}");
    assert!(said.contains("plan.limits.accel") && said.contains("(<= 8)"), "{said}");
}

/// The optimiser holds the joints' ranges as constraints: with q1 in [-0.7, 0.6] (the minimal
/// plan reaches -0.78) the optimised plan stays inside, the range active; a range no member of
/// the family can keep ([0.1, 0.35]) is an error naming it.
#[test]
fn the_optimiser_keeps_the_joint_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let with = |range: &str| {
        let s = edit(
            PLANNING,
            "elbow = \"right\" }",
            &format!("elbow = \"right\", limits = {range} }}"),
        );
        format!("{s}\n[plan.optimize]\ncost = \"accel\"\nextra = 4\n")
    };
    let o = check(&write(dir.path(), "s.toml", &with("[[-0.7, 0.6], [1.0, 3.0]]")));
    let said = text(&o);
    assert!(o.status.success(), "{said}");
    assert!(
        said.contains("    robot.base.limits[0] q1                 =   -0.700000 (in [-0.7, 0.6]): 100.0 %"),
        "the range is not active: {said}"
    );
    let o = check(&write(dir.path(), "t.toml", &with("[[0.1, 0.35], [1.0, 3.0]]")));
    let said = text(&o);
    assert!(!o.status.success(), "{said}");
    assert!(
        said.contains("robot.base.limits[0]: ") && said.contains("robot.base.limits[0] cannot be met"),
        "{said}"
    );
}
