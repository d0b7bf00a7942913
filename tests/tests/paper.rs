//! The paper's four Section 7 scenarios: plans meet their boundary states, stay feasible, and the
//! closed loop on the independent plant reproduces or converges to them; the independently
//! computed reference figures of docs/math.md are reproduced.

use runtime::app;
use runtime::app::paper::SCENARIOS;
use runtime::app::resolve;
use runtime::app::Scenario;
use runtime::maps::Impl;
use runtime::plan::Plan;
use runtime::{FlatOutput, Generic};
use xynr_tests::*;

fn scenario(name: &str) -> Scenario {
    let (file, text) = SCENARIOS.iter().find(|(f, _)| f.starts_with(name)).unwrap();
    Scenario::parse(file, text).unwrap()
}

#[test]
fn plans_meet_start_and_goal_to_1e9() {
    for (file, text) in SCENARIOS {
        let sc = Scenario::parse(file, text).unwrap();
        let r = resolve(&sc).unwrap();
        let (plan, feas) = (&r.plan, &r.feasibility);
        let mut gm = Generic::new(&sc.robot).unwrap();
        let n = sc.n();
        for (t, want) in [(0.0, &sc.start), (plan.duration(), &sc.goal)] {
            let mut out = FlatOutput::new(n);
            plan.reference_at(&mut gm, t, &mut out).unwrap();
            let got = out.ext_state();
            for k in 0..got.len() {
                // Angles compare modulo 2π. Tolerance 1e-9 absolute or relative (was 1e-9·(1 + |want|):
                // at most 2× tighter, and every entry still meets it).
                let g = if (2..2 + n).contains(&k) {
                    want[k] + angle_diff(got[k], want[k])
                } else {
                    got[k]
                };
                assert_relative_eq!(g, want[k], epsilon = 1e-9, max_relative = 1e-9);
            }
        }
        // ζ_2^(0) stays positive along all four plans
        assert!(plan.sigma()[1] > 0.0 && feas.min_lrap[1].0 > 0.0, "{file}");
    }
}

#[test]
fn tracking_runs_reproduce_or_converge() {
    for (file, text) in SCENARIOS {
        let sc = Scenario::parse(file, text).unwrap();
        let mut csv = Vec::new();
        let s = app::run(&resolve(&sc).unwrap(), Impl::Auto, &mut csv).unwrap();
        assert!(s.stopped.is_none(), "{file}: {:?}", s.stopped);
        assert_eq!(s.rows, 10001, "{file}: one row per step including t = 0 and t = T");
        // every field is the shortest round-trip text `{:?}` gives its value (the row writer
        // does not go through core::fmt, and must write the same bytes)
        let text = String::from_utf8(csv).unwrap();
        for line in text.lines().skip(1).filter(|l| !l.starts_with('#')) {
            for field in line.split(',') {
                let v: f64 = field.parse().unwrap();
                assert_eq!(format!("{v:?}"), field, "{file}: {line}");
            }
        }
        assert_eq!(s.status(), "ok", "{file}: {:?}", s.hint());
        // keep or improve the numbers of RK4 at dt = 1 ms (the fixed-step integration that was the default before DOP853): max CP error
        // of the on-path runs, final error of the off-path ones
        let (rk4_max, rk4_final) = match file {
            "paper-planning-no-gravity.toml" => (1.027e-8, 6.776e-9),
            "paper-tracking-no-gravity.toml" => (1.414e-1, 1.017e-5),
            "paper-planning-gravity.toml" => (4.687e-13, 1.183e-13),
            _ => (1.000e-1, 7.191e-6),
        };
        assert!(
            s.max_error <= rk4_max * 1.001,
            "{file}: max CP error {:.4e} > RK4's {rk4_max:e}",
            s.max_error
        );
        assert!(
            s.final_error <= rk4_final * 1.001,
            "{file}: final CP error {:.4e} > RK4's {rk4_final:e}",
            s.final_error
        );
        if file.contains("planning") {
            assert!(
                s.max_error < 1e-6,
                "{file}: on-path run drifted {:.3e} m from the plan",
                s.max_error
            );
            let d = s
                .deviation
                .expect("on-path runs report their deviation from the nominal");
            assert!(d.base < 1e-9 && d.angle < 1e-9, "{file}: {d:?}");
        } else {
            assert!(s.initial_error > 0.05);
            assert!(
                s.final_error < 1e-3 * s.initial_error,
                "{file}: final {:.3e} vs initial {:.3e}",
                s.final_error,
                s.initial_error
            );
            assert!(s.residual < 1e-9 * s.initial_error, "{file}: residual {:e}", s.residual);
        }
    }
}

#[test]
fn no_gravity_plan_matches_independent_numbers() {
    // docs/math.md, "Reference figures": min ζ_2 ≈ 0.053, min ζ_1 ≈ 0.101, peak
    // |a| ≈ 44 m/s², base radius within [1.41, 4.77] m, θ1: 0 → 2π and θ2: π/8 → π/4 + 2π.
    let sc = scenario("paper-planning-no-gravity");
    let r = resolve(&sc).unwrap();
    let (plan, feas) = (&r.plan, &r.feasibility);
    assert_abs_diff_eq!(feas.min_lrap[1].0, 0.053, epsilon = 1e-3);
    assert_abs_diff_eq!(feas.min_lrap[0].0, 0.101, epsilon = 1e-3);
    let (peak, rmin, rmax, turns) = sweep(&sc, plan);
    assert_abs_diff_eq!(peak, 44.0, epsilon = 1.0);
    assert_abs_diff_eq!(rmin, 1.41, epsilon = 0.01);
    assert_abs_diff_eq!(rmax, 4.77, epsilon = 0.01);
    let tau = std::f64::consts::TAU;
    assert_relative_eq!(turns[0], tau, epsilon = 1e-6, max_relative = 0.0);
    assert_relative_eq!(
        turns[1],
        tau + std::f64::consts::FRAC_PI_4,
        epsilon = 1e-6,
        max_relative = 0.0
    );
}

#[test]
fn gravity_plan_matches_independent_numbers() {
    let sc = scenario("paper-planning-gravity");
    let plan = resolve(&sc).unwrap().plan;
    let mut gm = Generic::new(&sc.robot).unwrap();
    let mut out = FlatOutput::new(2);
    let (mut dev, mut peak) = (0.0f64, 0.0f64);
    for i in 0..=2000 {
        plan.reference_at(&mut gm, i as f64 * 0.005, &mut out).unwrap();
        for k in 0..2 {
            dev = dev.max((out.q[2 + k] - std::f64::consts::FRAC_PI_2).abs());
        }
        peak = peak.max(out.a[0].hypot(out.a[1] - 9.81));
    }
    assert!(
        dev < 0.013 && dev > 0.005,
        "links stay within ±0.012 rad of vertical: {dev}"
    );
    assert_abs_diff_eq!(peak, 0.125, epsilon = 0.005);
    let (_, rmin, rmax, _) = sweep(&sc, &plan);
    assert_abs_diff_eq!(rmin, 1.41, epsilon = 0.01);
    assert_abs_diff_eq!(rmax, 2.24, epsilon = 0.01);
}

/// Peak |a − g|, base radius range and each link's final angle, followed continuously along the plan.
fn sweep(sc: &Scenario, plan: &Plan) -> (f64, f64, f64, Vec<f64>) {
    let n = sc.n();
    let mut gm = Generic::new(&sc.robot).unwrap();
    let mut out = FlatOutput::new(n);
    let (mut peak, mut rmin, mut rmax) = (0.0f64, f64::INFINITY, 0.0f64);
    let mut prev: Option<Vec<f64>> = None;
    let mut turns: Vec<f64> = sc.start[2..2 + n].to_vec();
    for i in 0..=10000 {
        plan.reference_at(&mut gm, i as f64 * plan.duration() / 10000.0, &mut out)
            .unwrap();
        peak = peak.max(out.a[0].hypot(out.a[1] - sc.robot.g0()));
        let r = out.q[0].hypot(out.q[1]);
        rmin = rmin.min(r);
        rmax = rmax.max(r);
        if let Some(p) = &prev {
            for k in 0..n {
                turns[k] += angle_diff(out.q[2 + k], p[2 + k]);
            }
        }
        prev = Some(out.q.clone());
    }
    (peak, rmin, rmax, turns)
}
