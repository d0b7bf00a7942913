//! Plan limits, the shortest duration and via points: peaks between samples are found, first
//! crossings are bisected, T* is minimal (0.98 T* violates a limit), via points are met exactly
//! with a continuous jet, and infeasible requests name the limit and the time.

use approx::assert_relative_eq;
use runtime::app::resolve;
use runtime::app::Scenario;
use runtime::plan::{plan_and_check, LimitCheck, Limits};
use runtime::plan::{Plan, Via};
use runtime::PlanError;
use runtime::{FlatOutput, Generic, XynrError};

const SHORTEST: &str = include_str!("../../scenarios/limits-shortest.toml");
const VIA: &str = include_str!("../../scenarios/via-points.toml");

fn accel_at(plan: &Plan, gm: &mut Generic, t: f64) -> f64 {
    let mut out = FlatOutput::new(plan.n());
    plan.reference_at(gm, t, &mut out).unwrap();
    out.a[0].hypot(out.a[1])
}

/// A bound between the sampled maximum of |a| and its true peak is still caught (the peak is
/// refined between samples), and the reported first crossing is where |a| crosses the bound.
#[test]
fn accel_peak_between_samples_is_found_and_crossing_bisected() {
    let sc = Scenario::parse("limits-shortest.toml", SHORTEST).unwrap();
    let mut gm = Generic::new(&sc.robot).unwrap();
    // an asymmetric move (up and sideways), so the peak does not sit on the midpoint sample
    let duration = 4.1;
    let mut goal = sc.goal.clone();
    goal[1] += 0.3;
    let plan = Plan::new(&mut gm, &sc.start, &goal, duration).unwrap();
    // the check's own sample grid: 2000 intervals for T < 5 s
    let sampled = (0..=2000)
        .map(|s| accel_at(&plan, &mut gm, duration * s as f64 / 2000.0))
        .fold(0.0, f64::max);
    // within 10 % of the bound, so the check refines the peak between samples
    let loose = Limits {
        accel: Some(1.05 * sampled),
        ..Limits::default()
    };
    let mut check = LimitCheck::new(&sc.robot, sc.base.two("test").unwrap(), &loose).unwrap();
    let peak = check.check(&plan, &mut gm).unwrap()[0].clone();
    assert!(
        peak.value >= sampled,
        "refined peak {} below the sampled one {sampled}",
        peak.value
    );
    // an independent fine scan around the peak agrees with the refined value
    let fine = (-200..=200)
        .map(|i| accel_at(&plan, &mut gm, peak.time + i as f64 * 1e-6))
        .fold(0.0, f64::max);
    assert_relative_eq!(peak.value, fine, max_relative = 1e-9);
    eprintln!(
        "sampled max {sampled}, refined peak {} at t = {}",
        peak.value, peak.time
    );
    assert!(peak.value > sampled, "the case should put the peak between samples");
    let bound = 0.5 * (sampled + peak.value);
    let tight = Limits {
        accel: Some(bound),
        ..Limits::default()
    };
    let mut check = LimitCheck::new(&sc.robot, sc.base.two("test").unwrap(), &tight).unwrap();
    match check.check(&plan, &mut gm).unwrap_err() {
        XynrError::Plan(PlanError::LimitViolated {
            limit,
            first,
            time,
            value,
            ..
        }) => {
            assert_eq!(limit, "accel");
            assert!(
                value > bound && first <= time,
                "value {value} bound {bound} first {first} peak {time}"
            );
            assert!(
                accel_at(&plan, &mut gm, first - 1e-9) <= bound && accel_at(&plan, &mut gm, first + 1e-9) > bound,
                "first crossing at {first}"
            );
        }
        other => panic!("wrong error {other}"),
    }
    // a clearly violated bound: the first crossing, not the peak, and nothing earlier exceeds it
    let bound = 0.999 * peak.value;
    assert!(
        bound > accel_at(&plan, &mut gm, 0.0),
        "the test needs a bound that the start meets"
    );
    let mut check = LimitCheck::new(
        &sc.robot,
        sc.base.two("test").unwrap(),
        &Limits {
            accel: Some(bound),
            ..Limits::default()
        },
    )
    .unwrap();
    let err = check.check(&plan, &mut gm).unwrap_err();
    let msg = err.to_string();
    let XynrError::Plan(PlanError::LimitViolated { first, .. }) = err else {
        panic!("wrong error {msg}")
    };
    assert!(
        msg.contains("plan.limits.accel") && msg.contains(&format!("t = {first:.6} s")),
        "{msg}"
    );
    let earlier = (0..2000)
        .map(|i| accel_at(&plan, &mut gm, (first - 1e-9) * i as f64 / 2000.0))
        .fold(0.0, f64::max);
    assert!(
        earlier <= bound,
        "|a| = {earlier} exceeds {bound} before the reported {first}"
    );
    assert_relative_eq!(accel_at(&plan, &mut gm, first), bound, max_relative = 1e-8);
}

/// T* meets every limit with one of them active, and 0.98 T* (and the bracket's lower end) violate.
#[test]
fn shortest_duration_is_minimal() {
    let sc = Scenario::parse("limits-shortest.toml", SHORTEST).unwrap();
    let r = resolve(&sc).unwrap();
    let s = r.shortest.clone().expect("duration = \"shortest\"");
    assert_relative_eq!(r.duration(), s.duration, max_relative = 0.0);
    assert!(s.duration - s.infeasible_below <= 1e-6 * s.duration);
    let mut gm = Generic::new(&sc.robot).unwrap();
    let mut check = LimitCheck::new(&sc.robot, sc.base.two("test").unwrap(), &sc.plan_limits).unwrap();
    let usage = plan_and_check(&mut gm, &mut check, &sc.start, &sc.goal, s.duration, &[])
        .unwrap()
        .2;
    assert!(
        usage[0].usage <= 1.0 && usage[0].usage > 1.0 - 1e-4,
        "the active limit binds at T*: {:?}",
        usage[0]
    );
    for t in [0.98 * s.duration, s.infeasible_below] {
        match plan_and_check(&mut gm, &mut check, &sc.start, &sc.goal, t, &[]) {
            Err(XynrError::Plan(PlanError::LimitViolated { limit, .. })) => assert_eq!(limit, usage[0].channel.limit()),
            Err(e) => panic!("T = {t}: wrong error {e}"),
            Ok(_) => panic!("T = {t} < T* = {} meets every limit", s.duration),
        }
    }
}

/// Infeasible requests: too short a max_duration names the field and the violated limit with its
/// time; "shortest" without limits names [plan.limits].
#[test]
fn infeasible_requests_name_the_limit_and_time() {
    let text = SHORTEST.replace("max_duration = 30.0", "max_duration = 2.0");
    let msg = resolve(&Scenario::parse("s.toml", &text).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("plan.max_duration") && msg.contains("plan.limits.") && msg.contains("t = "),
        "{msg}"
    );
    let start = SHORTEST.find("[plan.limits]").unwrap();
    let msg = resolve(&Scenario::parse("s.toml", &SHORTEST[..start]).unwrap())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("plan.duration") && msg.contains("[plan.limits]"), "{msg}");
    let text = SHORTEST.replace("duration = \"shortest\"\nmax_duration = 30.0", "duration = 2.0");
    let sc = Scenario::parse("s.toml", &text).unwrap();
    let msg = resolve(&sc).unwrap_err().to_string();
    assert!(msg.contains("plan.limits.") && msg.contains("t = "), "{msg}");
    let msg = Scenario::parse("s.toml", &SHORTEST.replace("accel = 12.0", "accel = -1.0"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("plan.limits.accel"), "{msg}");
}

/// Via points are met exactly (position, and velocity where given) and the jet up to order 2n+2
/// is continuous across them; the boundary states are untouched.
#[test]
fn via_points_interpolated_with_continuous_jet() {
    let sc = Scenario::parse("via-points.toml", VIA).unwrap();
    assert_eq!(sc.vias.len(), 2);
    let plan = resolve(&sc).unwrap().plan;
    let n = sc.n();
    let k = 2 * n + 3;
    let mut gm = Generic::new(&sc.robot).unwrap();
    let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
    for v in &sc.vias {
        plan.jet_at(v.t, &mut cx, &mut cy);
        assert_relative_eq!(cx[0], v.cp[0], epsilon = 1e-12);
        assert_relative_eq!(cy[0], v.cp[1], epsilon = 1e-12);
        if let Some(vel) = v.velocity {
            assert_relative_eq!(cx[1], vel[0], epsilon = 1e-11);
            assert_relative_eq!(cy[1], vel[1], epsilon = 1e-11);
        }
        // each derivative changes across the via point by no more than its next derivative allows
        let h = 1e-7;
        let (mut lx, mut ly, mut rx, mut ry) = (vec![0.0; k], vec![0.0; k], vec![0.0; k], vec![0.0; k]);
        plan.jet_at(v.t - h, &mut lx, &mut ly);
        plan.jet_at(v.t + h, &mut rx, &mut ry);
        for m in 0..k - 1 {
            for (l, r, c) in [(&lx, &rx, &cx), (&ly, &ry, &cy)] {
                let jump = (r[m] - l[m]).abs();
                assert!(
                    jump <= 2.0 * h * (c[m + 1].abs() + 1.0) * 1.01,
                    "order {m} jumps by {jump:e} at t = {}",
                    v.t
                );
            }
        }
    }
    let (sx, sy) = gm.state_to_flat(&sc.start).unwrap();
    plan.jet_at(0.0, &mut cx, &mut cy);
    for m in 0..k - 1 {
        assert_relative_eq!(cx[m], sx[m], epsilon = 1e-11);
        assert_relative_eq!(cy[m], sy[m], epsilon = 1e-11);
    }
    let (gx, gy) = gm.state_to_flat(&sc.goal).unwrap();
    plan.jet_at(plan.duration(), &mut cx, &mut cy);
    for m in 0..k - 1 {
        assert_relative_eq!(cx[m], gx[m], epsilon = 1e-11, max_relative = 1e-11);
        assert_relative_eq!(cy[m], gy[m], epsilon = 1e-11, max_relative = 1e-11);
    }
    // a via point the chain cannot reach in time is reported with its limit and time
    let far = Via {
        t: 1.0,
        cp: [3.0, 2.5],
        velocity: None,
    };
    let mut check = LimitCheck::new(&sc.robot, sc.base.two("test").unwrap(), &sc.plan_limits).unwrap();
    let msg = plan_and_check(&mut gm, &mut check, &sc.start, &sc.goal, plan.duration(), &[far])
        .unwrap_err()
        .to_string();
    eprintln!("far via: {msg}");
    assert!(msg.contains("t = "), "{msg}");
    // via times out of order or outside (0, T) name the field
    let bad = [
        Via {
            t: 5.0,
            cp: [1.5, 2.4],
            velocity: None,
        },
        Via {
            t: 4.0,
            cp: [1.5, 2.4],
            velocity: None,
        },
    ];
    let msg = Plan::with_vias(&mut gm, &sc.start, &sc.goal, plan.duration(), &bad)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("plan.via[1].t"), "{msg}");
}
