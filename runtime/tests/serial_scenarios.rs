//! The serial-base examples end to end through the library: the RRR arm's joint trajectory
//! reproduces the plan's base point and holds its wrist level, its run writes q1..q3 and
//! tau1..tau3 and checks itself, a joint range crossed between two samples of the joint
//! trajectory is found with its time, so are a joint acceleration and a torque bound crossed
//! only between samples, and what a serial base cannot take yet is refused by
//! field; the shortest duration meets the per-joint bounds, and a shorter one breaks one.

use runtime::app::{resolve, run, Scenario};
use runtime::model::Redundancy;

const RRR: &str = include_str!("../../scenarios/arm-rrr-wrist-level.toml");

fn parse(text: &str) -> Scenario {
    Scenario::parse("serial.toml", text).unwrap()
}

/// `text` with `from` replaced, which must be there.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from}");
    text.replace(from, to)
}

#[test]
fn the_rrr_joints_reproduce_the_plans_base_point_and_hold_the_wrist() {
    let r = resolve(&parse(RRR)).unwrap();
    let j = r.joints.as_ref().expect("a serial base's joints");
    let arm = r.scenario.base.serial().unwrap();
    assert!(matches!(arm.base.redundancy(), Redundancy::Orientation { .. }));
    assert!(j.base_error < 1e-10, "{:e}", j.base_error);
    assert_eq!(j.samples.len(), 4 * 1000 + 1);
    for s in &j.samples {
        assert!(arm.base.end_angle(&s.q).unwrap().abs() < 1e-10, "t = {}", s.t);
    }
    // the three per-joint bounds of each kind, all met
    assert_eq!(j.usage.len(), 9);
    assert!(j.usage.iter().all(|u| u.usage < 1.0));
}

#[test]
fn the_rrr_run_writes_every_joint_and_checks_itself() {
    let r = resolve(&parse(RRR)).unwrap();
    let mut csv = Vec::new();
    let s = run(&r, runtime::maps::Impl::Auto, &mut csv).unwrap();
    assert_eq!(s.status(), "ok");
    let r_joints = s.joint_residual.unwrap();
    assert!(r_joints < 1e-12, "{r_joints:e}");
    let text = String::from_utf8(csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for c in [
        "q1", "q2", "q3", "tau1", "tau2", "tau3", "tau1_ref", "tau2_ref", "tau3_ref",
    ] {
        assert!(header.contains(&c), "{c}");
    }
    assert!(!header.contains(&"q4"));
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    // every row's joints place the base point where the plant's is, wrist level
    let arm = r.scenario.base.serial().unwrap();
    for line in text.lines().skip(1).filter(|l| !l.starts_with('#')) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let q = [v[col("q1")], v[col("q2")], v[col("q3")]];
        let p = arm.base.forward(&q).unwrap();
        assert!((p[0] - v[col("x0")]).hypot(p[1] - v[col("y0")]) < 1e-12);
        assert!(arm.base.end_angle(&q).unwrap().abs() < 1e-9);
    }
    assert!(
        text.trim_end().ends_with("status ok"),
        "{}",
        text.lines().last().unwrap()
    );
}

/// The cubic Hermite interpolant of (q, q̇) at an interval's ends, at fraction s.
fn hermite(a: (f64, f64), b: (f64, f64), h: f64, s: f64) -> f64 {
    let (h00, h10) = ((1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s), s * (1.0 - s) * (1.0 - s));
    let (h01, h11) = (s * s * (3.0 - 2.0 * s), s * s * (s - 1.0));
    h00 * a.0 + h10 * h * a.1 + h01 * b.0 + h11 * h * b.1
}

/// A joint range that every sample of the joint trajectory meets but the motion between two
/// samples leaves is found, with a first crossing inside that interval.
#[test]
fn a_joint_range_crossed_between_samples_is_found() {
    // the closed loop starting on the plan: only the plan's joints meet the range
    let on_plan = edit(
        RRR,
        "start = { x0 = 0.95, y0 = 1.0, theta = [1.5707963267948966, 1.5707963267948966] }\n",
        "",
    );
    let r = resolve(&parse(&on_plan)).unwrap();
    let j = r.joints.as_ref().unwrap();
    // over every joint and side (sign +1: the top, -1: the bottom), the interval whose
    // interpolant goes farthest past every sample's value (evaluated densely here)
    let mut best = (0.0, 0, 1.0, 0usize, 0.0);
    for k in 0..3 {
        for sign in [1.0, -1.0] {
            let top = j.samples.iter().map(|s| sign * s.q[k]).fold(f64::MIN, f64::max);
            for (w, pair) in j.samples.windows(2).enumerate() {
                let (a, b, h) = (
                    (pair[0].q[k], pair[0].qd[k]),
                    (pair[1].q[k], pair[1].qd[k]),
                    pair[1].t - pair[0].t,
                );
                let peak = (0..=400)
                    .map(|i| sign * hermite(a, b, h, i as f64 / 400.0))
                    .fold(f64::MIN, f64::max);
                if peak - top > best.0 {
                    best = (peak - top, k, sign, w, sign * 0.5 * (top + peak));
                }
            }
        }
    }
    let (excursion, k, sign, w, bound) = best;
    assert!(excursion > 1e-10, "no excursion between samples: {excursion:e}");
    let (lo, hi) = if sign > 0.0 { (-3.0, bound) } else { (bound, 3.0) };
    let mut q_min = [-1.0, 0.2, -3.0];
    let mut q_max = [2.5, 2.8, 0.5];
    q_min[k] = lo;
    q_max[k] = hi;
    let text = edit(
        &edit(&on_plan, "q_min = [-1.0, 0.2, -3.0]", &format!("q_min = {q_min:?}")),
        "q_max = [2.5, 2.8, 0.5]",
        &format!("q_max = {q_max:?}"),
    );
    let e = resolve(&parse(&text)).unwrap_err().to_string();
    let field = format!("robot.base.q_min[{k}]..q_max[{k}]");
    assert!(
        e.contains(&field) && e.contains(&format!("q{} leaves the range at t = ", k + 1)),
        "{e}"
    );
    let at = e.split("leaves the range at t = ").nth(1).unwrap();
    let first: f64 = at.split(' ').next().unwrap().parse().unwrap();
    let (t0, t1) = (j.samples[w].t, j.samples[w + 1].t);
    assert!(first > t0 && first < t1, "{first} outside ({t0}, {t1}): {e}");
}

/// The RRR example with only `[plan.limits]`'s `field` bounded by `bound` for joint k (the
/// others far out of reach), at `sim.dt = dt`.
fn with_bound(field: &str, k: usize, bound: f64, dt: f64) -> String {
    let far = |v: f64| {
        let mut b = [v; 3];
        b[k] = bound;
        format!("{b:?}")
    };
    let (accel, torque) = match field {
        "joint_accel" => (far(1e3), "[1e6, 1e6, 1e6]".to_string()),
        _ => ("[1e3, 1e3, 1e3]".to_string(), far(1e6)),
    };
    let text = edit(RRR, "joint_speed = [1.0, 1.0, 1.0]", "joint_speed = [10.0, 10.0, 10.0]");
    let text = edit(
        &text,
        "joint_accel = [2.0, 2.0, 2.0]",
        &format!("joint_accel = {accel}"),
    );
    let text = edit(&text, "torque = [400.0, 300.0, 100.0]", &format!("torque = {torque}"));
    edit(&text, "dt = 0.01", &format!("dt = {dt:?}"))
}

/// A joint acceleration bound and a torque bound that every sample of a coarse joint trajectory
/// (0.125 s apart) meets but the motion between two samples crosses: planted just under the
/// true peak (the peak over the example's own grid, 0.0025 s apart, which holds every coarse
/// sample), each is found with its first crossing inside the coarse interval where the fine
/// grid first crosses it, and its peak the fine one's; a bound just above the peak passes.
#[test]
fn an_acceleration_and_a_torque_crossed_between_samples_are_found() {
    let fine = resolve(&parse(RRR)).unwrap();
    let fine = fine.joints.as_ref().unwrap();
    let coarse_dt = 0.5;
    let coarse = resolve(&parse(&with_bound("joint_accel", 0, 1e3, coarse_dt))).unwrap();
    let coarse = coarse.joints.as_ref().unwrap();
    assert_eq!(coarse.samples.len(), 81);
    let fine_tau = fine.torques.as_ref().unwrap();
    let coarse_tau = coarse.torques.as_ref().unwrap();
    for field in ["joint_accel", "torque"] {
        let value = |s: usize, k: usize, fine_grid: bool| match (field, fine_grid) {
            ("joint_accel", true) => fine.samples[s].qdd[k].abs(),
            ("joint_accel", false) => coarse.samples[s].qdd[k].abs(),
            (_, true) => fine_tau[s][k].abs(),
            _ => coarse_tau[s][k].abs(),
        };
        let peak = |k: usize, fine_grid: bool| {
            let n = if fine_grid {
                fine.samples.len()
            } else {
                coarse.samples.len()
            };
            (0..n).map(|s| value(s, k, fine_grid)).fold(0.0, f64::max)
        };
        // the joint whose true peak rises most (relatively) above its coarse samples'
        let k = (0..3)
            .max_by(|&a, &b| {
                let gap = |k: usize| peak(k, true) / peak(k, false);
                gap(a).total_cmp(&gap(b))
            })
            .unwrap();
        let (true_peak, sampled) = (peak(k, true), peak(k, false));
        assert!(
            true_peak > sampled * (1.0 + 1e-6),
            "{field}[{k}]: {true_peak} vs {sampled}"
        );
        let bound = true_peak - 0.1 * (true_peak - sampled);
        // the fine grid's first crossing, and the coarse interval holding it
        let crossing = (0..fine.samples.len()).find(|&s| value(s, k, true) > bound).unwrap();
        let t_cross = fine.samples[crossing].t;
        let w = coarse.samples.iter().rposition(|s| s.t < t_cross).unwrap();
        let (t0, t1) = (coarse.samples[w].t, coarse.samples[w + 1].t);
        let e = match resolve(&parse(&with_bound(field, k, bound, coarse_dt))) {
            Ok(_) => panic!("{field}[{k}] = {bound} met: the crossing between samples was missed"),
            Err(e) => e.to_string(),
        };
        assert!(e.starts_with(&format!("plan violates plan.limits.{field}")), "{e}");
        let q = if field == "joint_accel" { "ddq" } else { "tau" };
        assert!(e.contains(&format!("|{q}{}| exceeds", k + 1)), "{e}");
        let after = |key: &str| -> f64 {
            let tail = e.split(key).nth(1).unwrap();
            tail.split(' ').next().unwrap().parse().unwrap()
        };
        let first = after("from t = ");
        assert!(
            first > t0 && first < t1,
            "{field}[{k}]: {first} outside ({t0}, {t1}): {e}"
        );
        // within one fine step before the fine grid's first sample over the bound
        assert!(
            first <= t_cross + 1e-6 && first > t_cross - 0.0025 - 1e-6,
            "{first} vs {t_cross}: {e}"
        );
        // the error prints the peak to 7 digits
        let reached = after("reaching ");
        assert!(reached >= true_peak * (1.0 - 1e-6), "{reached} under {true_peak}: {e}");
        assert!(reached < true_peak * (1.0 + 1e-4), "{reached} vs {true_peak}: {e}");
        println!("{field}[{k}]: sampled peak {sampled:.9}, true {true_peak:.9}, bound {bound:.9}, first crossing {first:.6} s in ({t0}, {t1}), refined peak {reached:.9}");
        // just above the true peak: met, the usage's peak the refined one
        let r = resolve(&parse(&with_bound(field, k, true_peak * (1.0 + 1e-4), coarse_dt))).unwrap();
        let u = r
            .joints
            .as_ref()
            .unwrap()
            .usage
            .iter()
            .find(|u| u.channel.field() == format!("plan.limits.{field}") && u.channel.quantity.joint() == Some(k))
            .unwrap()
            .clone();
        assert!((u.value - reached).abs() < 1e-6 * reached, "{u:?} vs {reached}");
        assert!(
            u.value >= true_peak && u.value < true_peak * (1.0 + 1e-4),
            "{u:?} vs {true_peak}"
        );
    }
}

#[test]
fn what_a_serial_base_cannot_take_yet_is_refused_by_field() {
    let cases = [
        (
            // [plan.optimize] takes a serial base, not yet with the torque cost
            edit(
                RRR,
                "[track]",
                "[plan.optimize]\nextra = 2\ncost = \"torque\"\n\n[track]",
            ),
            "plan.optimize.cost: ",
        ),
        (
            edit(RRR, "joint_speed = [1.0, 1.0, 1.0]", "joint_speed = [1.0, 1.0]"),
            "plan.limits.joint_speed: give 3 bounds, one per actuated joint",
        ),
        (
            edit(
                RRR,
                "q_start = [0.3, 1.8, -2.1]",
                "q_start = [0.3, 1.8, -2.1]\njoint4 = { mass = 1.0, com = 0.5, inertia = 0.1 }",
            ),
            "robot.base.joint4: the RRR base has 3 joints, so its tables are joint1 to joint3",
        ),
    ];
    for (text, want) in cases {
        let e = match Scenario::parse("serial.toml", &text) {
            Err(e) => e.to_string(),
            Ok(sc) => match resolve(&sc) {
                Ok(_) => panic!("{want}: resolved"),
                Err(e) => e.to_string(),
            },
        };
        assert!(e.starts_with(want), "want {want}\n got {e}");
    }
}

/// `plan.duration = "shortest"` on the RRR arm: T* meets every per-joint bound with one of them
/// active, and a plan 1 % shorter breaks a bound.
#[test]
fn the_shortest_rrr_plan_meets_its_joint_bounds_and_a_shorter_one_fails() {
    // a coarser grid keeps the search's joint trajectories short in a debug build
    let text = edit(
        &edit(RRR, "duration = 10.0", "duration = \"shortest\"\nmax_duration = 12.0"),
        "dt = 0.01",
        "dt = 0.05",
    );
    let r = resolve(&parse(&text)).unwrap();
    let s = r.shortest.as_ref().unwrap();
    let active = &s.usage[0];
    assert!(
        active.channel.field().starts_with("plan.limits."),
        "{:?}",
        active.channel
    );
    assert!(active.usage <= 1.0 && active.usage > 0.999, "{}", active.usage);
    let j = r.joints.as_ref().unwrap();
    assert!(j.usage.iter().all(|u| u.usage <= 1.0));
    let shorter = edit(
        &text,
        "duration = \"shortest\"\nmax_duration = 12.0",
        &format!("duration = {:?}", 0.99 * s.duration),
    );
    let shorter = edit(&shorter, "dt = 0.05", &format!("dt = {:?}", 0.99 * s.duration / 80.0));
    match resolve(&parse(&shorter)) {
        Ok(_) => panic!("a plan 1 % shorter than T* = {} s met every bound", s.duration),
        Err(e) => assert!(e.to_string().starts_with("plan violates plan.limits."), "{e}"),
    }
}
