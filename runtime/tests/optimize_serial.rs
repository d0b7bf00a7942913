//! `[plan.optimize]` on a serial base end to end: the RRR example (scenarios/arm-rrr-optimised.toml)
//! whose minimal plan breaks a joint-speed bound is optimised at its duration into a plan that
//! meets every per-joint bound, the joint speed and a torque active, that passes the serial
//! continuous check `xynr check` makes, and whose run checks itself; with `plan.duration =
//! "shortest"` the optimised plans' T* is below the minimal plans'; along a path the optimised
//! timing law meets the bound the lowest-degree one breaks.

use runtime::app::{resolve, run, Scenario};
use runtime::plan::{Quantity, JOINT_TOL};

const RRR: &str = include_str!("../../scenarios/arm-rrr-optimised.toml");

fn parse(text: &str) -> Scenario {
    Scenario::parse("arm-rrr-optimised.toml", text).unwrap()
}

#[test]
fn the_optimised_rrr_plan_meets_the_bounds_its_minimal_plan_breaks() {
    // without [plan.optimize] the minimal plan over the same 4 s turns the wrist too fast
    let i = RRR.find("\n[plan.optimize]").unwrap();
    let j = RRR.find("\n[track]").unwrap();
    let minimal = format!("{}{}", &RRR[..i], &RRR[j..]);
    let e = resolve(&parse(&minimal)).unwrap_err().to_string();
    assert!(e.starts_with("plan violates plan.limits.joint_speed: |dq3|"), "{e}");

    let r = resolve(&parse(RRR)).unwrap();
    let o = r.optimization.as_ref().expect("optimised");
    assert!(o.stats.ratio < 1.0, "{}", o.stats.ratio);
    assert!(o.stats.warning.is_none(), "{:?}", o.stats.warning);
    // the joint speed of the wrist and the shoulder's torque are the limits it ends against
    let active: Vec<Quantity> = o.stats.active.iter().map(|u| u.channel.quantity).collect();
    assert!(active.contains(&Quantity::JointSpeed(2)), "{active:?}");
    assert!(active.contains(&Quantity::Torque(0)), "{active:?}");
    // the serial check of the returned plan (the one `xynr check` prints) meets every bound
    let joints = r.joints.as_ref().expect("a serial base's joints");
    assert_eq!(joints.usage.len(), 9);
    assert!(joints.usage.iter().all(|u| u.usage <= 1.0), "{:?}", joints.usage);
    assert!(joints.base_error < 1e-10, "{:e}", joints.base_error);
    let grid = o.stats.joint_grid.expect("the joints' grid");
    assert!(
        grid.error <= JOINT_TOL && grid.steps >= o.stats.constraint_points,
        "{grid:?}"
    );

    let mut csv = Vec::new();
    let s = run(&r, runtime::maps::Impl::Auto, &mut csv).unwrap();
    assert_eq!(s.status(), "ok");
}

/// `plan.duration = "shortest"` with `[plan.optimize]` on the RRR example: the bisection over
/// optimised plans finds a T* below the minimal plan's, and the plan at T* passes the serial
/// check with a per-joint bound active.
#[test]
fn the_shortest_optimised_rrr_plan_is_shorter_than_the_minimal_ones() {
    assert!(RRR.contains("duration = 4.0"));
    let text = RRR.replace("duration = 4.0", "duration = \"shortest\"\nmax_duration = 10.0");
    let r = resolve(&parse(&text)).unwrap();
    let minimal = r.shortest.as_ref().expect("the minimal plans' search").duration;
    let o = r.optimization.as_ref().expect("optimised");
    let s = o.shortest.as_ref().expect("the optimised plans' search");
    assert!(!s.program, "a serial base bisects");
    assert!(s.duration < 0.9 * minimal, "{} vs {minimal}", s.duration);
    assert!(s.infeasible_below < s.duration && s.duration - s.infeasible_below <= 1e-3 * s.duration);
    assert!((r.duration() - s.duration).abs() < 1e-12);
    let joints = r.joints.as_ref().unwrap();
    assert!(joints.usage.iter().all(|u| u.usage <= 1.0), "{:?}", joints.usage);
    assert!(
        o.stats.active.iter().any(|u| matches!(
            u.channel.quantity,
            Quantity::JointSpeed(_) | Quantity::JointAccel(_) | Quantity::Torque(_)
        )),
        "{:?}",
        o.stats.active
    );
}

/// Along a path (`[plan.path]`): the free coefficients are the timing law's, the joints are
/// integrated along each law's plan the same way, and the optimised law meets the wrist's
/// joint-speed bound the lowest-degree law breaks, with it active.
#[test]
fn the_optimised_timing_law_along_a_path_meets_the_joint_bounds() {
    let path = "\n[plan.path]\nthrough = [[1.0, 2.3333333333333335], [1.5, 2.2], [2.0, 2.3333333333333335]]\n";
    let text = RRR.replace("\n[plan.optimize]", &format!("{path}\n[plan.optimize]"));
    assert!(text.contains("[plan.path]"));
    let r = resolve(&parse(&text)).unwrap();
    assert!(r.path.is_some());
    let o = r.optimization.as_ref().expect("optimised");
    assert!(o.stats.ratio < 1.0, "{}", o.stats.ratio);
    let active: Vec<Quantity> = o.stats.active.iter().map(|u| u.channel.quantity).collect();
    assert!(active.contains(&Quantity::JointSpeed(2)), "{active:?}");
    let joints = r.joints.as_ref().unwrap();
    assert!(joints.usage.iter().all(|u| u.usage <= 1.0), "{:?}", joints.usage);
    // the lowest-degree law along the same path breaks the bound
    let i = text.find("\n[plan.optimize]").unwrap();
    let j = text.find("\n[track]").unwrap();
    let lowest = format!("{}{}", &text[..i], &text[j..]);
    let e = resolve(&parse(&lowest)).unwrap_err().to_string();
    assert!(e.starts_with("plan violates plan.limits.joint_speed: |dq3|"), "{e}");
}
