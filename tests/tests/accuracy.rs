//! Trustworthy runs: the default adaptive integration follows the nominal motion and
//! the designed error dynamics on a near-singular n = 3 plan, and the self-check flags runs
//! that do not (RK4 at 1 ms on the same plan, degenerate rods).

use approx::assert_relative_eq;
use runtime::app::resolve;
use runtime::app::Scenario;
use runtime::app::{self, Summary, RESIDUAL_TOLERANCE};
use runtime::maps::Impl;

/// n = 3, no gravity, unequal links, aligned rest-to-rest, ζ_3^(0) = 0.05 at the ends, dt = 1 ms,
/// default [sim] settings; min ζ_3^(0) ≈ 0.0155 along the plan.
const N3: &str = include_str!("../../scenarios/n3-low-zeta.toml");

fn run_text(text: &str) -> (Summary, Vec<String>, Vec<Vec<f64>>) {
    let sc = Scenario::parse("n3.toml", text).unwrap();
    let mut buf = Vec::new();
    let s = app::run(&resolve(&sc).unwrap(), Impl::Auto, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (s, header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn off_path() -> String {
    let t = N3.replace(
        "[sim]",
        "[track]\nstart = { x0 = 1.002, y0 = 1.0, theta = [0.0, 0.0, 0.0] }\n\n[sim]",
    );
    assert!(t.contains("x0 = 1.002"), "the shipped scenario changed");
    t
}

#[test]
fn scenario_is_the_near_singular_n3_plan() {
    let sc = Scenario::parse("n3.toml", N3).unwrap();
    assert_eq!(sc.n(), 3);
    assert_eq!(sc.robot.g0(), 0.0);
    assert_eq!(sc.dt, 1e-3);
    let r = resolve(&sc).unwrap();
    assert_eq!(r.tracking.method, runtime::sim::Method::default());
    let feas = &r.feasibility;
    assert!(
        feas.min_lrap[2].0 < 0.02 && feas.min_lrap[2].0 > 0.01,
        "{:?}",
        feas.min_lrap
    );
}

#[test]
fn on_path_run_follows_the_nominal_and_its_velocity_integrates_the_logged_acceleration() {
    let (s, h, rows) = run_text(N3);
    assert!(s.stopped.is_none(), "{:?}", s.stopped);
    assert_eq!(rows.len(), 10001, "one row per multiple of dt");
    assert_eq!(s.status(), "ok", "{:?}", s.hint());
    for (actual, nominal) in [
        ("x0", "x0_ref"),
        ("y0", "y0_ref"),
        ("th1", "th1_ref"),
        ("th2", "th2_ref"),
        ("th3", "th3_ref"),
    ] {
        let (a, b) = (col(&h, actual), col(&h, nominal));
        let worst = rows.iter().map(|r| (r[a] - r[b]).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-6, "{actual} strays {worst:e} from {nominal}");
    }
    let d = s.deviation.expect("an on-path run reports its deviation");
    assert!(d.base < 1e-6 && d.angle < 1e-6, "{d:?}");
    // d(dx0)/dt = ax between rows: the logged acceleration is the one the state integrated.
    // Simpson's rule over each 2 ms (the trapezoid's own error, dt²/12·|ȧ'|, is 0.1 m/s² at the
    // sharp acceleration peaks; Simpson's is 4e-5 m/s² here, against 7 m/s² for RK4's logs)
    let dt = 1e-3;
    for (v, acc) in [("dx0", "ax"), ("dy0", "ay")] {
        let (iv, ia) = (col(&h, v), col(&h, acc));
        let worst = rows
            .windows(3)
            .map(|w| ((w[2][iv] - w[0][iv]) - dt / 3.0 * (w[0][ia] + 4.0 * w[1][ia] + w[2][ia])).abs() / (2.0 * dt))
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-3,
            "{v} does not integrate {acc}: worst mismatch {worst:e} m/s²"
        );
    }
}

#[test]
fn off_path_run_completes_and_follows_the_designed_error_dynamics() {
    let (s, h, rows) = run_text(&off_path());
    assert!(s.stopped.is_none(), "{:?}", s.stopped);
    assert_relative_eq!(s.initial_error, 2e-3, max_relative = 1e-9);
    assert!(
        s.residual < 1e-6 * s.initial_error,
        "residual {:e} vs initial error {:e}",
        s.residual,
        s.initial_error
    );
    assert!(s.deviation.is_none());
    assert_eq!(s.status(), "ok");
    // the error decays as designed (all poles at −2: e ~ t^7 e^{−2t} terms, tiny by t = 10 s)
    let (ex, ey) = (col(&h, "ex"), col(&h, "ey"));
    let last = rows.last().unwrap();
    assert!(
        last[ex].hypot(last[ey]) < 1e-3 * s.initial_error,
        "final error {:e}",
        last[ex].hypot(last[ey])
    );
}

#[test]
fn rk4_at_one_millisecond_is_flagged_inaccurate_on_the_same_plan() {
    let (s, _, _) = run_text(&N3.replace("dt = 0.001 ", "dt = 0.001\nmethod = \"rk4\" "));
    assert_eq!(s.method, runtime::sim::Method::Rk4);
    assert!(s.residual > RESIDUAL_TOLERANCE, "{s:?}");
    assert_eq!(s.status(), "inaccurate");
    let hint = s.hint().unwrap();
    assert!(hint.contains("adaptive") && hint.contains("residual"), "{hint}");
    let d = s.deviation.unwrap();
    assert!(d.base > 1e-4, "RK4 visibly leaves the nominal: {d:?}");
}

#[test]
fn degenerate_rods_are_not_ok() {
    let text = include_str!("../../scenarios/paper-tracking-gravity.toml").replace("rod = 1.0", "rod = 1e-12");
    assert_eq!(text.matches("rod = 1e-12").count(), 2);
    match Scenario::parse("tiny.toml", &text) {
        Err(e) => {
            let e = e.to_string();
            assert!(e.starts_with("robot.passive[0].rod: ") && e.contains("pendulum"), "{e}");
        }
        Ok(sc) => {
            let mut buf = Vec::new();
            let s = app::run(&resolve(&sc).unwrap(), Impl::Auto, &mut buf).unwrap();
            assert_ne!(s.status(), "ok", "{s:?}");
            let csv = String::from_utf8(buf).unwrap();
            assert!(
                csv.lines()
                    .any(|l| l.starts_with("# self-check:") && !l.ends_with("status ok")),
                "no honest footer"
            );
        }
    }
}

#[test]
fn csv_footer_carries_the_self_check() {
    let sc = Scenario::parse("n3.toml", &off_path().replace("dt = 0.001", "dt = 0.01")).unwrap();
    let mut buf = Vec::new();
    let s = app::run(&resolve(&sc).unwrap(), Impl::Auto, &mut buf).unwrap();
    let csv = String::from_utf8(buf).unwrap();
    let footer = csv.lines().last().unwrap();
    assert_eq!(footer, s.footer());
    assert!(
        footer.starts_with("# self-check: error-dynamics residual ") && footer.ends_with("status ok"),
        "{footer}"
    );
    let on = Scenario::parse("n3.toml", &N3.replace("dt = 0.001", "dt = 0.01")).unwrap();
    let mut buf = Vec::new();
    app::run(&resolve(&on).unwrap(), Impl::Auto, &mut buf).unwrap();
    assert!(String::from_utf8(buf)
        .unwrap()
        .lines()
        .last()
        .unwrap()
        .contains("max deviation from nominal: base "));
}

#[test]
fn method_and_tolerances_are_validated_by_field() {
    for (edit, field) in [
        ("method = \"euler\"", "sim.method"),
        ("rtol = 0.5", "sim.rtol"),
        ("atol = -1.0", "sim.atol"),
        ("method = \"rk4\"\nrtol = 1e-8", "sim.rtol"),
        ("cp_tol = 0.5", "sim.cp_tol"),
        ("cp_tol = -1e-8", "sim.cp_tol"),
        ("cp_tol = nan", "sim.cp_tol"),
        ("method = \"rk4\"\ncp_tol = 1e-8", "sim.cp_tol"),
    ] {
        let text = N3.replace("[sim]", &format!("[sim]\n{edit}"));
        let e = Scenario::parse("n3.toml", &text).unwrap_err().to_string();
        assert!(e.contains(field), "{edit}: {e}");
    }
    for name in ["../../x", "a/b", "/abs", ".hidden", ".."] {
        let text = N3.replace("name = \"n3-low-zeta\"", &format!("name = {name:?}"));
        let e = Scenario::parse("n3.toml", &text).unwrap_err().to_string();
        assert!(e.starts_with("name: "), "{name}: {e}");
    }
}
