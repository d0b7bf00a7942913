//! The margin figure of a serial base shows every bound its check checks: the RRR example's
//! `margins.png` has a panel per kind of per-joint bound (`joint_speed`, `joint_accel`,
//! `torque`, one curve per joint) and one of the joint ranges, each curve the use along the
//! plan's joint trajectory that the check reports the peak of; a two-joint base's figure is
//! unchanged (no joint panels: its joints are channels of the base-point check).

use runtime::app::report::margins::margin_panels;
use runtime::app::report::margins_serial::{joint_curves, RANGE};
use runtime::app::report::plot::Panel;
use runtime::app::{resolve, Scenario};
use runtime::plan::Quantity;

const RRR: &str = include_str!("../../scenarios/arm-rrr-wrist-level.toml");

/// A kind of per-joint bound: its panel's label, its bounds, the quantity of joint k.
type Kind<'a> = (&'a str, &'a Vec<f64>, fn(usize) -> Quantity);

/// The panel whose y label starts with `start`.
fn panel<'a>(panels: &'a [Panel], start: &str) -> &'a Panel {
    panels.iter().find(|p| p.y_label.starts_with(start)).unwrap_or_else(|| {
        panic!(
            "no panel {start}: {:?}",
            panels.iter().map(|p| &p.y_label).collect::<Vec<_>>()
        )
    })
}

/// The largest |y| of a line.
fn peak(y: &[f64]) -> f64 {
    y.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn the_rrr_margins_show_every_per_joint_bound_and_joint_range() {
    let r = resolve(&Scenario::parse("rrr.toml", RRR).unwrap()).unwrap();
    let j = r.joints.as_ref().unwrap();
    let arm = r.scenario.base.serial().unwrap();
    let b = &r.scenario.joint_bounds;
    let panels = margin_panels(&r).unwrap();
    let labels: Vec<&str> = panels.iter().map(|p| p.y_label.as_str()).collect();
    // no base-point bound in the example: the joint panels, then the ζ margins
    assert_eq!(panels.len(), 5, "{labels:?}");
    for (i, start) in [
        "joint_speed / bound",
        "joint_accel / bound",
        "torque / bound",
        "joint range",
        "LRAP",
    ]
    .iter()
    .enumerate()
    {
        assert!(labels[i].starts_with(start), "{labels:?}");
    }
    let t: Vec<f64> = j.samples.iter().map(|s| s.t).collect();
    let tau = j.torques.as_ref().unwrap();
    // each bound's curves: one per joint at the samples, |value| / bound, its peak the check's
    // reported peak use to within the refinement between samples, and the bound line at 1
    let kinds: [Kind; 3] = [
        ("joint_speed / bound", b.speed.as_ref().unwrap(), Quantity::JointSpeed),
        ("joint_accel / bound", b.accel.as_ref().unwrap(), Quantity::JointAccel),
        ("torque / bound", b.torque.as_ref().unwrap(), Quantity::Torque),
    ];
    for (start, bounds, quantity) in kinds {
        let p = panel(&panels, start);
        assert_eq!(p.lines.len(), 3 + 1, "{start}");
        for k in 0..3 {
            let q = quantity(k);
            let line = &p.lines[k];
            assert_eq!(line.label, q.to_string());
            assert_eq!(line.t, t);
            for (i, s) in j.samples.iter().enumerate() {
                let v = match q {
                    Quantity::JointSpeed(_) => s.qd[k],
                    Quantity::JointAccel(_) => s.qdd[k],
                    _ => tau[i][k],
                };
                assert_eq!(line.y[i], v.abs() / bounds[k], "{start} joint {k} at t = {}", s.t);
            }
            let u = j.usage.iter().find(|u| u.channel.quantity == q).unwrap();
            let top = peak(&line.y);
            assert!(top > 1e-3, "{start} joint {k}: {top}");
            assert!(
                top <= u.usage * (1.0 + 1e-12) && top >= u.usage * (1.0 - 1e-4),
                "{start} joint {k}: the curve peaks at {top}, the check at {}",
                u.usage
            );
        }
        let bound = &p.lines[3];
        assert!(bound.dashed && bound.y == [1.0, 1.0], "{start}");
    }
    // the ranges: (2q − lo − hi)/(hi − lo) at the samples, inside [−1, 1], both ends drawn
    let p = panel(&panels, "joint range");
    let limits = arm.base.limits().unwrap();
    assert_eq!(p.lines.len(), 3 + 2);
    for (k, &[lo, hi]) in limits.iter().enumerate() {
        let line = &p.lines[k];
        assert_eq!(line.label, format!("q{} in [{lo}, {hi}]", k + 1));
        for (i, s) in j.samples.iter().enumerate() {
            let want = (2.0 * s.q[k] - lo - hi) / (hi - lo);
            assert_eq!(line.y[i], want);
            assert!(want.abs() < 1.0, "q{} leaves its range at t = {}", k + 1, s.t);
        }
        // the joints move: no flat curve drawn from a wrong sample
        let (min, max) = line
            .y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(max - min > 1e-3, "q{}: {min}..{max}", k + 1);
    }
    assert_eq!(p.lines[3].y, [1.0, 1.0]);
    assert_eq!(p.lines[4].y, [-1.0, -1.0]);
    // the curves the figure draws are the ones the interactive view plots too
    let curves = joint_curves(&r).unwrap();
    assert_eq!(curves.len(), 12);
    assert_eq!(curves.iter().filter(|c| c.limit == RANGE).count(), 3);
}

#[test]
fn a_serial_base_without_bounds_draws_no_joint_panel_and_a_two_joint_base_none() {
    // the RRR example with no per-joint bound and no range: only the ζ margins
    let bare: String = RRR
        .lines()
        .filter(|l| {
            !["q_min", "q_max", "joint_speed", "joint_accel", "torque"]
                .iter()
                .any(|f| l.starts_with(f))
        })
        .collect::<Vec<_>>()
        .join("\n");
    let r = resolve(&Scenario::parse("bare.toml", &bare).unwrap()).unwrap();
    assert!(joint_curves(&r).unwrap().is_empty());
    let panels = margin_panels(&r).unwrap();
    assert_eq!(panels.len(), 1);
    assert!(panels[0].y_label.starts_with("LRAP"));
    // a two-joint base: its joints are the base-point check's channels, no joint curve
    let (file, text) = runtime::app::paper::SCENARIOS[3];
    let r = resolve(&Scenario::parse(file, text).unwrap()).unwrap();
    assert!(r.joints.is_none());
    assert!(joint_curves(&r).unwrap().is_empty());
}
