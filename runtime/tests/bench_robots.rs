//! The robot files under `codegen/robots/bench-nN.toml` (l, λ, g0 in `codegen --bake`'s format)
//! hold exactly the robot `xynr bench` times for that n: the folded CasADi build
//! (`python/bench/casadi_flat_map.py --formulation folded`) and the specialised module
//! (`codegen --bake`) read them, and the bench checks both against its own robot, so a file that
//! drifted from the bench would only fail there, later and less clearly.

use runtime::app::bench::inputs::{bench_seed, inputs};
use runtime::Robot;

/// The file's text for `robot`, in the format `codegen --bake` reads (shortest round-trip
/// decimals, so the numbers parse back bit for bit).
fn robot_file(robot: &Robot, n: usize) -> String {
    let lambda: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| robot.lambda(i, j)).collect()).collect();
    format!(
        "# The robot `xynr bench` times for n = {n} (its inputs' seed), as l, lambda and g0 for\n\
         # `codegen --bake` and `python/bench/casadi_flat_map.py --formulation folded`.\n\
         # Kept equal to the bench by runtime/tests/bench_robots.rs; do not edit by hand.\n\
         l = {:?}\nlambda = {:?}\ng0 = {:?}\n",
        robot.l(),
        lambda,
        robot.g0()
    )
}

#[test]
fn the_robot_files_are_the_bench_robots() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../codegen/robots");
    let mut stale = String::new();
    for n in 1..=6 {
        let robot = inputs(n, 0, bench_seed(n)).unwrap().robot;
        let want = robot_file(&robot, n);
        let path = dir.join(format!("bench-n{n}.toml"));
        if std::fs::read_to_string(&path).ok().as_deref() != Some(want.as_str()) {
            stale += &format!(
                "=== {} is not the bench's robot for n = {n}; write it as:\n{want}",
                path.display()
            );
        }
    }
    assert!(stale.is_empty(), "{stale}");
}
