//! `[plan.optimize]` wired through a scenario: resolving gives the optimised plan beside the
//! minimal one; it meets every boundary condition and via point to 1e-10, costs less than the
//! minimal plan (measured independently of the optimiser's quadrature), meets every limit by a
//! fresh continuous check, and is the plan the closed loop runs, which ends ok. The time-optimal
//! search beats the minimal plan's T*. A solve cut short says so; the progress hook sees every
//! evaluation. Without the section (or with extra = 0) the plans are bit for bit the minimal
//! ones.

use runtime::app;
use runtime::app::paper::SCENARIOS;
use runtime::app::Scenario;
use runtime::app::{resolve, resolve_with, Resolved};
use runtime::maps::Impl;
use runtime::plan::LimitCheck;
use runtime::plan::Plan;
use runtime::{FlatOutput, Generic};

const OPTIMISED: &str = include_str!("../../scenarios/gravity-optimised.toml");
const VIAS: &str = include_str!("../../scenarios/via-points.toml");
const SHORTEST: &str = include_str!("../../scenarios/limits-shortest.toml");

fn resolved(text: &str) -> Resolved {
    resolve(&Scenario::parse("s.toml", text).unwrap()).unwrap()
}

/// ∫ |(ẍ0, ÿ0)|² dt of `plan` by the composite Simpson rule on 4000 intervals of the flat map's
/// base acceleration (a = (ẍ0, ÿ0 + g0)): independent of the optimiser's Gauss–Legendre nodes.
fn accel_effort(plan: &Plan, maps: &mut Generic, g0: f64) -> f64 {
    let k = 4000;
    let h = plan.duration() / k as f64;
    let mut out = FlatOutput::new(plan.n());
    let mut sum = 0.0;
    for i in 0..=k {
        plan.reference_at(maps, i as f64 * h, &mut out).unwrap();
        let f = out.a[0].powi(2) + (out.a[1] - g0).powi(2);
        let w = if i == 0 || i == k {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += w * f;
    }
    sum * h / 3.0
}

/// The plan's extended state at `t` against `want`, entry by entry, to 1e-10 (relative to the
/// entry's size where it exceeds one).
fn assert_state(plan: &Plan, maps: &mut Generic, t: f64, want: &[f64]) {
    let mut out = FlatOutput::new(plan.n());
    plan.reference_at(maps, t, &mut out).unwrap();
    let got = out.ext_state();
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-10 * w.abs().max(1.0),
            "t = {t}: entry {i} is {g}, want {w}"
        );
    }
}

#[test]
fn the_optimised_plan_meets_its_boundary_states_and_costs_less() {
    let r = resolved(OPTIMISED);
    let sc = &r.scenario;
    let o = r.optimization.as_ref().expect("the scenario is optimised");
    let mut maps = Generic::new(&sc.robot).unwrap();
    assert_state(&r.plan, &mut maps, 0.0, &sc.start);
    assert_state(&r.plan, &mut maps, r.duration(), &sc.goal);
    assert_eq!(o.minimal.duration(), r.duration());
    assert_eq!(o.coefficients.len(), 2 * o.spec.extra);
    assert!(o.coefficients.iter().any(|&c| c != 0.0));
    assert!(o.stats.warning.is_none(), "{:?}", o.stats.warning);
    // the cost, measured by another rule on the flat map's output
    let g0 = sc.robot.g0();
    let minimal = accel_effort(&o.minimal, &mut maps, g0);
    let optimised = accel_effort(&r.plan, &mut maps, g0);
    assert!(optimised < 0.6 * minimal, "{optimised} vs {minimal}");
    assert!(
        ((optimised / minimal) / o.stats.ratio - 1.0).abs() < 1e-6,
        "{}",
        o.stats.ratio
    );
    assert!((minimal / o.stats.minimal_cost - 1.0).abs() < 1e-6);
    // the feasibility reported is the optimised plan's
    assert_eq!(r.feasibility, r.plan.check_feasible(&mut maps).unwrap());
}

#[test]
fn via_points_hold_and_every_limit_holds_continuously() {
    let text = format!("{VIAS}\n[plan.optimize]\ncost = \"accel\"\nextra = 3\n");
    let r = resolved(&text);
    let sc = &r.scenario;
    let o = r.optimization.as_ref().unwrap();
    assert!(o.stats.ratio < 1.0, "{}", o.stats.ratio);
    let mut maps = Generic::new(&sc.robot).unwrap();
    assert_state(&r.plan, &mut maps, 0.0, &sc.start);
    assert_state(&r.plan, &mut maps, r.duration(), &sc.goal);
    let k = 2 * sc.n() + 3;
    let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
    for v in &sc.vias {
        r.plan.jet_at(v.t, &mut cx, &mut cy);
        assert!(
            (cx[0] - v.cp[0]).abs() < 1e-10 && (cy[0] - v.cp[1]).abs() < 1e-10,
            "via at {}",
            v.t
        );
        if let Some(vel) = v.velocity {
            assert!(
                (cx[1] - vel[0]).abs() < 1e-10 && (cy[1] - vel[1]).abs() < 1e-10,
                "via velocity at {}",
                v.t
            );
        }
    }
    // a fresh continuous check (sampled, peaks refined, crossings bisected) of every limit
    let mut check = LimitCheck::new(&sc.robot, sc.base.two("test").unwrap(), &sc.plan_limits).unwrap();
    let usage = check.check(&r.plan, &mut maps).unwrap();
    assert_eq!(usage.len(), 3, "accel and one zeta margin per link");
    assert!(usage.iter().all(|u| u.usage <= 1.0), "{usage:?}");
    assert_eq!(usage, r.usage);
}

#[test]
fn the_run_tracks_the_optimised_plan_and_ends_ok() {
    let r = resolved(OPTIMISED);
    let mut csv = Vec::new();
    let s = app::run(&r, Impl::Auto, &mut csv).unwrap();
    assert!(s.stopped.is_none() && s.hint().is_none(), "{s:?}");
    assert_eq!(s.status(), "ok");
    let csv = String::from_utf8(csv).unwrap();
    assert!(
        csv.lines().last().unwrap().ends_with("status ok"),
        "{}",
        csv.lines().last().unwrap()
    );
    // the CSV's reference is the optimised plan's, not the minimal one's
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|&h| h == "ax_ref").unwrap();
    let row: Vec<f64> = csv
        .lines()
        .find(|l| l.starts_with("2.5,"))
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let mut maps = Generic::new(&r.scenario.robot).unwrap();
    let mut out = FlatOutput::new(r.n());
    r.plan.reference_at(&mut maps, 2.5, &mut out).unwrap();
    assert_eq!(row[col], out.a[0]);
    r.optimization
        .as_ref()
        .unwrap()
        .minimal
        .reference_at(&mut maps, 2.5, &mut out)
        .unwrap();
    assert!((row[col] - out.a[0]).abs() > 1e-3, "the minimal plan's reference");
}

/// `limits-shortest` without its joint_speed bound (as scenarios/shortest-optimised.toml) and
/// two free coefficients per axis.
#[test]
fn the_time_optimal_plan_is_faster_than_the_minimal_one() {
    let text =
        SHORTEST.replace("joint_speed = [1.0, 1.5]  # rad/s\n", "") + "[plan.optimize]\ncost = \"accel\"\nextra = 2\n";
    let r = resolved(&text);
    let o = r.optimization.as_ref().unwrap();
    let minimal = r.shortest.as_ref().unwrap().duration;
    let s = o.shortest.as_ref().unwrap();
    assert_eq!(r.duration(), s.duration);
    assert!(s.duration < 0.95 * minimal, "{} vs {minimal}", s.duration);
    assert!(s.infeasible_below < s.duration && s.duration - s.infeasible_below <= 1e-3 * s.duration);
    let mut maps = Generic::new(&r.scenario.robot).unwrap();
    let mut check = LimitCheck::new(
        &r.scenario.robot,
        r.scenario.base.two("test").unwrap(),
        &r.scenario.plan_limits,
    )
    .unwrap();
    let usage = check.check(&r.plan, &mut maps).unwrap();
    assert!(usage.iter().all(|u| u.usage <= 1.0), "{usage:?}");
    assert!(o.stats.active.iter().any(|u| u.usage >= 0.999), "T* is limit-bound");
    // the minimal plan at the optimised T* violates a limit
    assert!(check.check(&o.minimal, &mut maps).is_err());
}

/// The paper's four scenarios have no [plan.optimize]: their plans are the minimal ones bit for
/// bit, and `extra = 0` changes nothing either.
#[test]
fn without_the_section_the_plans_stay_bit_for_bit() {
    for (file, text) in SCENARIOS {
        let sc = Scenario::parse(file, text).unwrap();
        let r = resolve(&sc).unwrap();
        assert!(r.optimization.is_none() && sc.optimize.is_none(), "{file}");
        let mut maps = Generic::new(&sc.robot).unwrap();
        let minimal = Plan::with_vias(&mut maps, &sc.start, &sc.goal, r.duration(), &sc.vias).unwrap();
        for axis in 0..2 {
            assert_eq!(r.plan.control_points(axis), minimal.control_points(axis), "{file}");
        }
        let zero = resolved(&format!("{text}\n[plan.optimize]\ncost = \"accel\"\nextra = 0\n"));
        assert!(zero.optimization.is_none());
        for axis in 0..2 {
            assert_eq!(zero.plan.control_points(axis), r.plan.control_points(axis), "{file}");
        }
        assert_eq!(zero.feasibility, r.feasibility);
    }
}

/// The progress hook sees every evaluation of the solve, in order, ending at the returned cost;
/// a scenario without [plan.optimize] reports nothing.
#[test]
fn progress_reports_each_evaluation_and_only_when_optimising() {
    let sc = Scenario::parse("s.toml", OPTIMISED).unwrap();
    let mut seen = Vec::new();
    let r = resolve_with(&sc, &mut |p| seen.push(*p)).unwrap();
    let st = &r.optimization.as_ref().unwrap().stats;
    assert_eq!(st.rounds, 1);
    assert_eq!(seen.len(), st.evaluations);
    assert!(seen
        .iter()
        .enumerate()
        .all(|(k, p)| p.evaluations == k + 1 && p.duration.is_none()));
    assert!(seen.windows(2).all(|w| w[0].elapsed <= w[1].elapsed));
    let best = seen.iter().map(|p| p.ratio).fold(f64::INFINITY, f64::min);
    assert!((best / st.ratio - 1.0).abs() < 1e-9, "{best} vs {}", st.ratio);
    let (file, text) = SCENARIOS[2];
    let mut calls = 0;
    resolve_with(&Scenario::parse(file, text).unwrap(), &mut |_| calls += 1).unwrap();
    assert_eq!(calls, 0);
}

/// A solve cut short by `max_evaluations` keeps its plan only with a warning that says it may not
/// be optimal and names the tolerance it did not reach: never a silent "converged".
#[test]
fn a_solve_cut_short_says_so() {
    let text = OPTIMISED.replace("extra = 4 ", "extra = 4\nmax_evaluations = 3 ");
    let r = resolved(&text);
    let st = &r.optimization.as_ref().unwrap().stats;
    assert_eq!(st.status, "MaxEvalReached");
    let w = st.warning.as_deref().expect("a warning");
    assert!(
        w.contains("may not be optimal") && w.contains("1e-10") && w.contains("max_evaluations"),
        "{w}"
    );
    // what it kept still meets the boundary states
    let mut maps = Generic::new(&r.scenario.robot).unwrap();
    assert_state(&r.plan, &mut maps, r.duration(), &r.scenario.goal);
}
