//! `[plan.optimize]` on a serial base end to end: the RRR example (scenarios/arm-rrr-optimised.toml)
//! whose minimal plan breaks a joint-speed bound is optimised at its duration into a plan that
//! meets every per-joint bound, the joint speed and a torque active, that passes the serial
//! continuous check `xynr check` makes, and whose run checks itself.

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
