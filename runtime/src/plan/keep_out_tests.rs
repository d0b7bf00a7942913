//! Tests of the keep-out check: a segment's clearance against dense sampling, a thin zone
//! planted between two scan samples is found (sampling alone misses it) with its first entry
//! bisected inside that interval, a clear zone's closest approach equals a dense brute-force
//! minimum, and a zone holding the start is refused naming it; a serial base's joints between
//! samples are exact for a cubic joint motion.

use crate::maps::generic::Generic;
use crate::maps::FlatOutput;
use crate::model::robot::Robot;
use crate::plan::keep_out::{segments, KeepOut, Zone};
use crate::plan::planner::Plan;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fixtures::{rr, upright as rest};

/// The paper's gravity move: the base 1 m sideways in 10 s, the links upright.
fn setup() -> (Robot, Generic, Plan) {
    let robot = Robot::paper(9.81);
    let mut maps = Generic::new(&robot).unwrap();
    let plan = Plan::new(&mut maps, &rest([1.0, 1.0]), &rest([2.0, 1.0]), 10.0).unwrap();
    (robot, maps, plan)
}

#[test]
fn segment_clearance_matches_dense_sampling() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..200 {
        let mut p = || [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0)];
        let (a, b, c, d) = (p(), p(), p(), p());
        let zones = [
            Zone::Circle {
                center: c,
                radius: d[0].abs() + 0.1,
            },
            Zone::Box {
                min: [c[0].min(d[0]), c[1].min(d[1])],
                max: [c[0].max(d[0]), c[1].max(d[1])],
            },
        ];
        for z in zones {
            let dense = (0..=20_000)
                .map(|i| {
                    let u = i as f64 / 20_000.0;
                    z.clearance(
                        [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])],
                        [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])],
                    )
                })
                .fold(f64::INFINITY, f64::min);
            let got = z.clearance(a, b);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            assert!(
                got <= dense + 1e-12 && got >= dense - len / 20_000.0,
                "{z}: {got} vs {dense}"
            );
        }
    }
}

/// Where passive link 1's x is at time t (it stands upright on the base at every sample).
fn base_x(plan: &Plan, maps: &mut Generic, t: f64) -> f64 {
    let mut out = FlatOutput::new(2);
    plan.reference_at(maps, t, &mut out).unwrap();
    out.q[0]
}

#[test]
fn a_thin_zone_between_samples_is_found() {
    let (robot, mut maps, plan) = setup();
    let samples = plan.scan_samples();
    let dt = plan.duration() / samples as f64;
    // mid-plan, where the base is fastest: a slab 0.1 mm wide between samples k and k + 1
    let k = samples / 2;
    let (xa, xb) = (
        base_x(&plan, &mut maps, k as f64 * dt),
        base_x(&plan, &mut maps, (k + 1) as f64 * dt),
    );
    assert!(xb - xa > 4e-4, "the base moves {} m between samples", xb - xa);
    let x = xa + 0.4 * (xb - xa);
    let zone = Zone::Box {
        min: [x, 1.2],
        max: [x + 1e-4, 1.4],
    };
    // no scan sample sees it
    let mut segs = Vec::new();
    let mut out = FlatOutput::new(2);
    for s in 0..=samples {
        plan.reference_at(&mut maps, s as f64 * dt, &mut out).unwrap();
        segments(robot.l(), &rr(), &out, &mut segs).unwrap();
        for (link, a, b) in &segs {
            assert!(zone.clearance(*a, *b) > 0.0, "{link} is inside at sample {s}");
        }
    }
    let check = KeepOut::new(&robot, &rr(), &[zone]);
    let e = check.check(&plan, &mut maps).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("plan enters plan.keep_out[0] (box") && text.contains("passive link 1 enters it at t = "),
        "{text}"
    );
    let crate::error::XynrError::Plan(crate::error::PlanError::KeepOut { first, .. }) = e else {
        panic!("{e}")
    };
    assert!(
        first > k as f64 * dt && first < (k + 1) as f64 * dt,
        "first entry {first}"
    );
    // link 1 touches the slab then
    plan.reference_at(&mut maps, first, &mut out).unwrap();
    segments(robot.l(), &rr(), &out, &mut segs).unwrap();
    approx::assert_abs_diff_eq!(zone.clearance(segs[0].1, segs[0].2), 0.0, epsilon = 1e-9);
}

#[test]
fn a_clear_zone_reports_its_closest_approach() {
    let (robot, mut maps, plan) = setup();
    let zone = Zone::Circle {
        center: [1.5, 2.6],
        radius: 0.2,
    };
    let check = KeepOut::new(&robot, &rr(), &[zone]);
    let a = check.check(&plan, &mut maps).unwrap();
    assert_eq!(a.len(), 1);
    // brute force: every link at 20 000 times
    let mut segs = Vec::new();
    let mut out = FlatOutput::new(2);
    let mut best = (f64::INFINITY, 0.0);
    for i in 0..=20_000 {
        let t = 10.0 * i as f64 / 20_000.0;
        plan.reference_at(&mut maps, t, &mut out).unwrap();
        segments(robot.l(), &rr(), &out, &mut segs).unwrap();
        for (_, p, q) in &segs {
            let c = zone.clearance(*p, *q);
            if c < best.0 {
                best = (c, t);
            }
        }
    }
    assert!(
        a[0].clearance <= best.0 + 1e-12 && a[0].clearance > best.0 - 1e-6,
        "{a:?} vs {best:?}"
    );
    approx::assert_abs_diff_eq!(a[0].time, best.1, epsilon = 1e-3);
    assert_eq!(a[0].link.to_string(), "passive link 2");
}

#[test]
fn a_zone_holding_the_start_is_refused() {
    let (robot, mut maps, plan) = setup();
    let zone = Zone::Circle {
        center: [1.0, 1.3],
        radius: 0.05,
    };
    let e = KeepOut::new(&robot, &rr(), &[zone])
        .check(&plan, &mut maps)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("plan.keep_out[0]")
            && e.contains("already holds the start configuration")
            && e.contains("passive link 1"),
        "{e}"
    );
}

/// The serial links' joints between samples: the cubic Hermite interpolant of (q, q̇), so a
/// joint motion cubic in t is reproduced exactly at any time, the samples' own times included,
/// and times outside the samples take the end samples.
#[test]
fn serial_joints_between_samples_are_exact_for_a_cubic_motion() {
    use crate::model::serial::test_rrr;
    use crate::model::serial::Redundancy;
    use crate::model::serial_path::JointSample;
    use crate::plan::keep_out::SerialLinks;
    let c = [
        [0.3, -0.2, 0.05, 0.01],
        [1.8, 0.1, -0.03, 0.002],
        [-2.1, 0.0, 0.02, -0.004],
    ];
    let q = |j: usize, t: f64| c[j][0] + t * (c[j][1] + t * (c[j][2] + t * c[j][3]));
    let qd = |j: usize, t: f64| c[j][1] + t * (2.0 * c[j][2] + 3.0 * t * c[j][3]);
    let samples: Vec<JointSample> = (0..=7)
        .map(|k| {
            let t = 0.4 * k as f64;
            JointSample {
                t,
                q: (0..3).map(|j| q(j, t)).collect(),
                qd: (0..3).map(|j| qd(j, t)).collect(),
                qdd: vec![0.0; 3],
            }
        })
        .collect();
    let arm = SerialLinks {
        base: test_rrr(None, Redundancy::MinSpeed),
        samples,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for i in 0..200 {
        let t = if i < 8 { 0.4 * i as f64 } else { rng.gen_range(0.0..2.8) };
        let got = arm.joints_at(t);
        for (j, g) in got.iter().enumerate() {
            approx::assert_relative_eq!(*g, q(j, t), epsilon = 1e-12);
        }
    }
    approx::assert_relative_eq!(arm.joints_at(-1.0)[0], q(0, 0.0), epsilon = 1e-12);
    approx::assert_relative_eq!(arm.joints_at(5.0)[0], q(0, 2.8), epsilon = 1e-12);
}
