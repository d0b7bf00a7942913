//! `[plan.path]` wired through a scenario: a line is the minimal plan (bit for bit the same
//! shortest duration), a curve's plan follows P(s(t)) and its time-optimal duration T* meets
//! every limit while 0.98 T* does not, the closed loop runs it and ends ok, and the sections it
//! does not combine with are refused naming the field; with `[plan.optimize]` the free timing
//! coefficients give the time-optimal motion along a path through three points around a box,
//! which stays on the path, clears the box and meets every limit.

use runtime::app;
use runtime::app::{resolve, Resolved, Scenario};
use runtime::maps::Impl;
use runtime::plan::{plan_along, LimitCheck};
use runtime::Generic;

const SHORTEST: &str = include_str!("../../scenarios/limits-shortest.toml");
const CURVE: &str = include_str!("../../scenarios/path-curve.toml");
const AROUND: &str = include_str!("../../scenarios/path-around-box.toml");

fn resolved(text: &str) -> Resolved {
    resolve(&Scenario::parse("s.toml", text).unwrap()).unwrap()
}

fn err(text: &str) -> String {
    match Scenario::parse("s.toml", text).and_then(|s| resolve(&s)) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_line_is_the_minimal_plan() {
    let line = resolved(&format!("{SHORTEST}[plan.path]\nkind = \"line\"\n"));
    let minimal = resolved(SHORTEST);
    assert_eq!(line.duration(), minimal.duration());
    assert_eq!(line.plan.degree(), 11);
    for axis in 0..2 {
        for (a, b) in line
            .plan
            .control_points(axis)
            .iter()
            .zip(minimal.plan.control_points(axis))
        {
            approx::assert_abs_diff_eq!(*a, *b, epsilon = 1e-15);
        }
    }
    assert!(line.path.is_some() && minimal.path.is_none());
}

#[test]
fn the_curve_is_followed_and_its_shortest_duration_binds() {
    let r = resolved(CURVE);
    let p = r.path.as_ref().unwrap();
    assert_eq!((p.path_degree(), r.plan.degree()), (2, 22));
    // the plan is the path at the timing law
    let (mut cx, mut cy) = (vec![0.0; 7], vec![0.0; 7]);
    for i in 0..=1000 {
        let t = r.duration() * i as f64 / 1000.0;
        r.plan.jet_at(t, &mut cx, &mut cy);
        let want = p.point(p.timing_at(t / r.duration()));
        assert!((cx[0] - want[0]).hypot(cy[0] - want[1]) < 1e-12, "t = {t}");
    }
    // through the middle point, below the line
    let mid = p.point(0.5);
    assert!(mid[1] < 2.3, "{mid:?}");
    // T* meets every limit; 0.98 T* along the same path does not, and the error names a limit
    let sc = &r.scenario;
    let t_star = r.shortest.as_ref().unwrap().duration;
    let shape = sc.path.as_ref().unwrap();
    let mut maps = Generic::new(&sc.robot).unwrap();
    let mut check = LimitCheck::new(&sc.robot, sc.base.two("test").unwrap(), &sc.plan_limits).unwrap();
    let at = plan_along(&mut maps, &sc.start, &sc.goal, t_star, shape).unwrap();
    at.plan.check_feasible(&mut maps).unwrap();
    let usage = check.check(&at.plan, &mut maps).unwrap();
    assert!(usage.iter().all(|u| u.usage <= 1.0));
    let below = plan_along(&mut maps, &sc.start, &sc.goal, 0.98 * t_star, shape).unwrap();
    let e = check.check(&below.plan, &mut maps).unwrap_err().to_string();
    assert!(e.contains("plan violates plan.limits."), "{e}");
}

#[test]
fn the_run_tracks_the_path_plan_and_ends_ok() {
    let r = resolved(CURVE);
    let mut csv = Vec::new();
    let s = app::run(&r, Impl::Auto, &mut csv).unwrap();
    assert_eq!(s.status(), "ok", "{s:?}");
}

#[test]
fn sections_a_path_does_not_combine_with_are_refused() {
    let via = format!("{CURVE}[[plan.via]]\nt = 1.0\ncp = [1.5, 2.0]\n");
    let e = err(&via);
    assert!(
        e.contains("plan.via") && e.contains("[plan.path]") && e.contains("through"),
        "{e}"
    );
    let off = CURVE.replace("[2.0, 2.3333333333333335]]", "[2.0, 2.4]]");
    let e = err(&off);
    assert!(
        e.contains("plan.path.through[2]") && e.contains("is not the goal's CP_n"),
        "{e}"
    );
}

#[test]
fn the_optimised_timing_law_carries_the_load_around_the_box_along_the_path() {
    let r = resolved(AROUND);
    let p = r.path.as_ref().unwrap();
    let o = r.optimization.as_ref().unwrap();
    // the time-optimal law along the path is faster than the lowest-degree law's T*
    let lowest = r.shortest.as_ref().unwrap().duration;
    let t_star = o.shortest.as_ref().unwrap().duration;
    assert!(t_star < 0.7 * lowest, "T* {t_star} vs {lowest}");
    assert_eq!(r.duration(), t_star);
    assert_eq!((p.path_degree(), p.timing_degree()), (4, 15));
    // it stays on the path: CP_n(t) = P(s(t)) with the optimised law
    let (mut cx, mut cy) = (vec![0.0; 7], vec![0.0; 7]);
    for i in 0..=1000 {
        let t = r.duration() * i as f64 / 1000.0;
        r.plan.jet_at(t, &mut cx, &mut cy);
        let want = p.point(p.timing_at(t / r.duration()));
        assert!((cx[0] - want[0]).hypot(cy[0] - want[1]) < 1e-12, "t = {t}");
    }
    // every limit met continuously, the box cleared, one limit binding
    assert!(r.usage.iter().all(|u| u.usage <= 1.0));
    assert!(r.usage.iter().any(|u| u.usage > 0.999), "{:?}", r.usage);
    assert!(
        !r.keep_out.is_empty() && r.keep_out.iter().all(|a| a.clearance > 0.1),
        "{:?}",
        r.keep_out
    );
    // the closed loop runs it
    let mut csv = Vec::new();
    let s = app::run(&r, Impl::Auto, &mut csv).unwrap();
    assert_eq!(s.status(), "ok", "{s:?}");
}
