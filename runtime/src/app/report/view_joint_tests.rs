//! The interactive view of a serial base plots every bound its check checks, as margins.png
//! does: the per-joint bounds' use along the plan (with the run's torques from the CSV beside
//! the plan's) and the joint ranges (the run's joints beside the plan's).

use super::{joint_plots, Plot};
use crate::app::report::margins_serial::joint_curves;
use crate::app::report::trace::Trace;
use crate::app::resolve::resolve;
use crate::app::run::run;
use crate::app::scenario::Scenario;

const RRR: &str = include_str!("../../../../scenarios/arm-rrr-wrist-level.toml");

/// The largest |y| of the series `label` of `plot`.
fn peak(plot: &Plot, label: &str) -> f64 {
    let s = plot
        .series
        .iter()
        .find(|s| s.label == label)
        .unwrap_or_else(|| panic!("no series {label} in {}", plot.id));
    s.y.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn the_rrr_view_plots_every_per_joint_bound_and_range() {
    let r = resolve(&Scenario::parse("rrr.toml", RRR).unwrap()).unwrap();
    let mut csv = Vec::new();
    run(&r, crate::maps::Impl::Auto, &mut csv).unwrap();
    let tr = Trace::parse(std::str::from_utf8(&csv).unwrap()).unwrap();
    let plots = joint_plots(&r, &tr).unwrap();
    assert_eq!(
        plots.iter().map(|p| p.id).collect::<Vec<_>>(),
        ["joint-limits", "joint-ranges"]
    );
    let (bounds, ranges) = (&plots[0], &plots[1]);
    let roles = |p: &Plot, role: &str| p.series.iter().filter(|s| s.role == role).count();
    // nine bounds along the plan, the three torques along the run too, the line at 1
    assert_eq!(
        (
            roles(bounds, "nominal"),
            roles(bounds, "actual"),
            roles(bounds, "bound")
        ),
        (9, 3, 1)
    );
    assert_eq!(
        (
            roles(ranges, "nominal"),
            roles(ranges, "actual"),
            roles(ranges, "bound")
        ),
        (3, 3, 2)
    );
    // the plan's curves are margins.png's, thinned without losing a peak
    for c in joint_curves(&r).unwrap() {
        let (plot, name) = match c.limit {
            super::super::margins_serial::RANGE => (ranges, c.label.clone()),
            _ => (bounds, format!("{} {}", c.limit, c.label)),
        };
        let want = c.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert_eq!(peak(plot, &format!("{name} nominal")), want, "{name}");
    }
    // the run's torques over their bounds, from the CSV's tau columns
    let b = r.scenario.joint_bounds.torque.clone().unwrap();
    for (k, bound) in b.iter().enumerate() {
        let col = tr.col(&format!("tau{}", k + 1)).unwrap();
        let want = col.iter().fold(0.0f64, |m, v| m.max(v.abs())) / bound;
        assert_eq!(peak(bounds, &format!("torque |tau{}|", k + 1)), want);
    }
    // the run's joints inside their ranges, near the plan's (the run starts 5 cm off the path)
    let limits = r.scenario.base.serial().unwrap().base.limits().unwrap().to_vec();
    for (k, [lo, hi]) in limits.into_iter().enumerate() {
        let label = format!("q{} in [{lo}, {hi}]", k + 1);
        let got = peak(ranges, &label);
        let plan = peak(ranges, &format!("{label} nominal"));
        assert!(got < 1.0 && (got - plan).abs() < 0.1, "{label}: run {got}, plan {plan}");
    }
    // a two-joint base has no joint plot: its joints are the base-point check's channels
    let (file, text) = crate::app::paper::SCENARIOS[3];
    let text = text.replace("dt = 0.001", "dt = 0.01");
    let r = resolve(&Scenario::parse(file, &text).unwrap()).unwrap();
    let mut csv = Vec::new();
    run(&r, crate::maps::Impl::Auto, &mut csv).unwrap();
    let tr = Trace::parse(std::str::from_utf8(&csv).unwrap()).unwrap();
    assert!(joint_plots(&r, &tr).unwrap().is_empty());
}
