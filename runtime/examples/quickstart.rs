//! Quickstart: build the paper's robot in code, plan a rest-to-rest motion, track it from an
//! off-path start on the independent plant, and print the final error.
//! Run with `cargo run --release -p runtime --example quickstart`.

use runtime::{track, Generic, PassiveLink, Plan, Robot, TrackConfig};
use std::f64::consts::PI;

fn main() -> Result<(), runtime::XynrError> {
    // Two uniform 1 m rods, the second hinged at the first one's centre of percussion (2/3 m).
    let robot = Robot::new(vec![PassiveLink::rod(1.0, 1.0), PassiveLink::rod(1.0, 1.0)], 0.0)?;
    println!("l = {:?}, lambda12 = {}", robot.l(), robot.lambda(0, 1));

    // Extended states (x0, y0, θ1, θ2, ẋ0, ẏ0, θ̇1, θ̇2, ζ^(0..3)): at rest, ζ_2^(0) = 0.1.
    let start = [1.0, 1.0, 0.0, PI / 8.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0];
    let goal = [1.0, 2.0, 0.0, PI / 4.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0];
    let mut maps = Generic::new(&robot)?;
    let plan = Plan::new(&mut maps, &start, &goal, 10.0)?;
    let feasible = plan.check_feasible(&mut maps)?;
    println!("min |zeta_i^(0)| along the plan: {:?}", feasible.min_lrap);

    // Track from 14 cm off the path, all poles of the linear law at -2.
    let mut actual = start;
    actual[0] = 0.9;
    actual[1] = 1.1;
    let cfg = TrackConfig::new(1e-3, vec![-2.0]);
    let mut last_error = 0.0;
    track(&robot, &plan, &actual, &cfg, |s| {
        last_error = (s.cp_ref[0] - s.cp[0]).hypot(s.cp_ref[1] - s.cp[1]);
        Ok(())
    })?;
    println!("final CP_2 error after {} s: {last_error:.3e} m", plan.duration());
    Ok(())
}
