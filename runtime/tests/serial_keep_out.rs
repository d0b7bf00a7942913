//! Keep-out zones on a serial base, through the library on the RRR example: a zone planted
//! across an actuated link's sweep is refused naming the zone and the link, a thin zone crossed
//! only between two samples of the check is found, and a zone away from the arm passes with its
//! closest approach, which matches a brute-force scan of the arm rebuilt here (the passive links
//! from the plan, the actuated ones from the joint samples). The interpolant the check places
//! the joints with between samples is measured against the plan's base point.

use runtime::app::{resolve, Resolved, Scenario};
use runtime::{FlatOutput, Generic};

const RRR: &str = include_str!("../../scenarios/arm-rrr-wrist-level.toml");

fn parse(text: &str) -> Scenario {
    Scenario::parse("serial.toml", text).unwrap()
}

/// The RRR example with one circular zone.
fn with_circle(c: [f64; 2], r: f64) -> Scenario {
    assert!(RRR.contains("[track]"));
    let zone = format!(
        "[[plan.keep_out]]\ncenter = [{:?}, {:?}]\nradius = {r:?}\n\n[track]",
        c[0], c[1]
    );
    parse(&RRR.replace("[track]", &zone))
}

/// |p − nearest point of the segment a–b|.
fn dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let u = if len2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a[0] + u * d[0] - p[0]).hypot(a[1] + u * d[1] - p[1])
}

/// The arm's segments at joint sample `k`, named as the check names them: the passive links
/// from the plan's reference, then the actuated links of the chain's joint points.
fn arm_at(r: &Resolved, maps: &mut Generic, k: usize) -> Vec<(String, [f64; 2], [f64; 2])> {
    let s = &r.joints.as_ref().unwrap().samples[k];
    let mut out = FlatOutput::new(r.n());
    r.plan.reference_at(maps, s.t, &mut out).unwrap();
    let mut segs = Vec::new();
    let mut p = [out.q[0], out.q[1]];
    for (i, l) in r.scenario.robot.l().iter().enumerate() {
        let th = out.q[2 + i];
        let next = [p[0] + l * th.cos(), p[1] + l * th.sin()];
        segs.push((format!("passive link {}", i + 1), p, next));
        p = next;
    }
    let points = r.scenario.base.serial().unwrap().base.points(&s.q).unwrap();
    for (j, w) in points.windows(2).enumerate() {
        segs.push((format!("actuated link {}", j + 1), w[0], w[1]));
    }
    segs
}

/// The nearest link to `c` over every joint sample: (distance, link, time).
fn nearest(r: &Resolved, c: [f64; 2]) -> (f64, String, f64) {
    let mut maps = Generic::new(&r.scenario.robot).unwrap();
    let samples = &r.joints.as_ref().unwrap().samples;
    let mut best = (f64::INFINITY, String::new(), 0.0);
    for (k, s) in samples.iter().enumerate() {
        for (link, a, b) in arm_at(r, &mut maps, k) {
            let d = dist(c, a, b);
            if d < best.0 {
                best = (d, link, s.t);
            }
        }
    }
    best
}

/// The cubic Hermite interpolant of (q, q̇) between two samples, at fraction s.
fn hermite(a: (f64, f64), b: (f64, f64), h: f64, s: f64) -> f64 {
    let (h00, h10) = ((1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s), s * (1.0 - s) * (1.0 - s));
    let (h01, h11) = (s * s * (3.0 - 2.0 * s), s * s * (s - 1.0));
    h00 * a.0 + h10 * h * a.1 + h01 * b.0 + h11 * h * b.1
}

/// The middle of actuated link 1 (it turns about the origin, so the point moves across the
/// link) half-way between joint samples k and k + 1.
fn link1_middle_between(r: &Resolved, k: usize) -> [f64; 2] {
    let s = &r.joints.as_ref().unwrap().samples;
    let (a, b) = (&s[k], &s[k + 1]);
    let q: Vec<f64> = (0..a.q.len())
        .map(|j| hermite((a.q[j], a.qd[j]), (b.q[j], b.qd[j]), b.t - a.t, 0.5))
        .collect();
    let p = r.scenario.base.serial().unwrap().base.points(&q).unwrap();
    [0.5 * (p[0][0] + p[1][0]), 0.5 * (p[0][1] + p[1][1])]
}

fn baseline() -> Resolved {
    let r = resolve(&parse(RRR)).unwrap();
    assert!(r.keep_out.is_empty());
    r
}

/// Between joint samples the interpolated joints place the base point on the plan: the error
/// the check's actuated links carry between samples.
#[test]
fn the_interpolated_joints_stay_on_the_plans_base_point() {
    let r = baseline();
    let arm = r.scenario.base.serial().unwrap();
    let s = &r.joints.as_ref().unwrap().samples;
    let mut maps = Generic::new(&r.scenario.robot).unwrap();
    let mut out = FlatOutput::new(r.n());
    let mut worst = 0.0f64;
    for w in s.windows(2) {
        let h = w[1].t - w[0].t;
        for frac in [0.25, 0.5, 0.75] {
            let q: Vec<f64> = (0..3)
                .map(|j| hermite((w[0].q[j], w[0].qd[j]), (w[1].q[j], w[1].qd[j]), h, frac))
                .collect();
            let p = arm.base.forward(&q).unwrap();
            r.plan.reference_at(&mut maps, w[0].t + frac * h, &mut out).unwrap();
            worst = worst.max((p[0] - out.q[0]).hypot(p[1] - out.q[1]));
        }
    }
    println!("interpolated joints vs the plan's base point, between samples: {worst:.3e} m");
    assert!(worst < 1e-9, "{worst:e}");
}

/// A zone planted on actuated link 1 at mid-plan, clear of the arm at the start and the goal,
/// is refused naming the zone and the link.
#[test]
fn a_zone_across_an_actuated_links_sweep_is_refused() {
    let r = baseline();
    let k = r.joints.as_ref().unwrap().samples.len() / 2;
    let c = link1_middle_between(&r, k);
    let mut maps = Generic::new(&r.scenario.robot).unwrap();
    let last = r.joints.as_ref().unwrap().samples.len() - 1;
    let ends = [0, last]
        .iter()
        .flat_map(|&k| arm_at(&r, &mut maps, k))
        .map(|(_, a, b)| dist(c, a, b))
        .fold(f64::INFINITY, f64::min);
    assert!(ends > 0.05, "the zone's centre is {ends} m from the arm at an end");
    let e = resolve(&with_circle(c, 0.5 * ends)).unwrap_err().to_string();
    assert!(e.contains("plan enters plan.keep_out[0]"), "{e}");
    assert!(e.contains("actuated link 1 enters it at t = "), "{e}");
}

/// A zone thinner than the distance link 1 moves between two of the check's samples, where it
/// passes between them: every sample is clear, and the check still finds the entry inside that
/// interval.
#[test]
fn a_thin_zone_crossed_between_samples_is_found() {
    let r = baseline();
    let s = &r.joints.as_ref().unwrap().samples;
    // the check samples the plan where the joints are sampled
    assert_eq!(r.plan.scan_samples(), s.len() - 1);
    // where joint 1 turns fastest
    let k = (0..s.len() - 1)
        .max_by(|&a, &b| s[a].qd[0].abs().total_cmp(&s[b].qd[0].abs()))
        .unwrap();
    assert!(s[k].qd[0].abs() > 0.01, "joint 1 barely turns: {}", s[k].qd[0]);
    let c = link1_middle_between(&r, k);
    let (gap, _, _) = nearest(&r, c);
    assert!(gap > 0.0, "the centre is on the arm at a sample");
    let radius = 0.5 * gap;
    let e = resolve(&with_circle(c, radius)).unwrap_err().to_string();
    assert!(e.contains("plan enters plan.keep_out[0]"), "{e}");
    assert!(e.contains("actuated link 1 enters it at t = "), "{e}");
    let first: f64 = e
        .split("enters it at t = ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        first > s[k].t && first < s[k + 1].t,
        "{first} outside ({}, {}): {e}",
        s[k].t,
        s[k + 1].t
    );
    println!("zone radius {radius:.3e} m, every sample at least {gap:.3e} m away; entry at t = {first:.6} s");
}

/// A zone away from the arm (below actuated link 1, which swings down towards it) passes; its
/// closest approach is the brute-force one over the samples, refined (never farther, and within
/// what the motion between samples allows), at a time where the arm is that close.
#[test]
fn a_zone_away_from_the_arm_reports_its_closest_approach() {
    let (c, radius) = ([1.0, -1.0], 0.2);
    let r = resolve(&with_circle(c, radius)).unwrap();
    assert_eq!(r.keep_out.len(), 1);
    let a = &r.keep_out[0];
    let (d, link, t) = nearest(&r, c);
    assert!(a.clearance > 0.0);
    assert!(a.clearance <= d - radius + 1e-12, "{} vs {}", a.clearance, d - radius);
    assert!(a.clearance > d - radius - 1e-6, "{} vs {}", a.clearance, d - radius);
    assert_eq!(a.link.to_string(), link);
    // the arm at the sample nearest the reported time is as close (the plan ends at rest, so
    // the nearest time is not unique: the clearance there is what is compared)
    let samples = &r.joints.as_ref().unwrap().samples;
    let k = samples
        .iter()
        .position(|s| (s.t - a.time).abs() <= 0.5 * (samples[1].t - samples[0].t) + 1e-12)
        .unwrap();
    let mut maps = Generic::new(&r.scenario.robot).unwrap();
    let there = arm_at(&r, &mut maps, k)
        .iter()
        .map(|(_, p, q)| dist(c, *p, *q))
        .fold(f64::INFINITY, f64::min);
    assert!(
        (there - radius - a.clearance).abs() < 1e-6,
        "{} vs {}",
        there - radius,
        a.clearance
    );
    println!(
        "closest approach: {} at t = {:.4} s, {:.6} m (samples: {link} at t = {t:.4} s, {:.6} m)",
        a.link,
        a.time,
        a.clearance,
        d - radius
    );
}

/// `plan.duration = "shortest"` with a zone: the plan the search settles on passes the zone
/// check (the search refuses plans that enter it), and its closest approach is reported.
#[test]
fn the_shortest_plan_keeps_out_of_the_zones() {
    let text = RRR.replace("duration = 10.0", "duration = \"shortest\"\nmax_duration = 20.0");
    let zone = "[[plan.keep_out]]\ncenter = [1.0, -1.0]\nradius = 0.2\n\n[track]";
    let r = resolve(&parse(&text.replace("[track]", zone))).unwrap();
    assert!(r.shortest.is_some());
    assert_eq!(r.keep_out.len(), 1);
    let (d, _, _) = nearest(&r, [1.0, -1.0]);
    assert!(r.keep_out[0].clearance > 0.0 && r.keep_out[0].clearance <= d - 0.2 + 1e-12);
}

/// `xynr check` on a serial base with zones: the clear zone's closest approach (link, zone,
/// time) is printed, and a zone the arm enters fails the check naming the zone and the link.
#[test]
fn xynr_check_names_the_link_the_zone_and_the_time() {
    let d = std::env::temp_dir().join(format!("xynr-serial-keep-out-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let zone = |c: &str, r: &str| {
        RRR.replace(
            "[track]",
            &format!("[[plan.keep_out]]\ncenter = {c}\nradius = {r}\n\n[track]"),
        )
    };
    let clear = d.join("clear.toml");
    std::fs::write(&clear, zone("[1.0, -1.0]", "0.2")).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_xynr"))
        .args(["check", clear.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let line = stdout
        .lines()
        .find(|l| l.starts_with("keep-out plan.keep_out[0] (circle at (1, -1), radius 0.2) clear"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.contains("closest approach actuated link 1 at t = "), "{line}");
    // a zone on the elbow's path at mid-plan (the elbow moves from (1.93, 0.54) to (1.95, -0.43))
    let entered = d.join("entered.toml");
    std::fs::write(&entered, zone("[2.0, 0.0]", "0.1")).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_xynr"))
        .args(["check", entered.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("plan enters plan.keep_out[0] (circle at (2, 0), radius 0.1)"),
        "{stderr}"
    );
    assert!(stderr.contains("actuated link"), "{stderr}");
    let _ = std::fs::remove_dir_all(&d);
}
