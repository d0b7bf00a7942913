//! Issue 14's large-n case (rods of 0.3 m, gravity, links aligned, a 0.3 m move in 10 s) at
//! n = 8 and 12: the plan is right (plan_precision.rs), the closed loop is not, and the run must
//! say so instead of reporting "ok"; and the measured reason, the f64 floor of the tracking law.

use runtime::app::run::{run, RESIDUAL_TOLERANCE};
use runtime::app::scenario::Scenario;
use runtime::maps::specialised::{select, Impl};
use runtime::maps::{FlatOutput, TrackStep};
use runtime::plan::planner::gains_from_poles;

/// The scenario file of issue 14's robot with n rods; `sim` is the `[sim]` table's body.
fn rods(n: usize, sim: &str) -> Scenario {
    let th = vec![format!("{:?}", std::f64::consts::FRAC_PI_2); n].join(", ");
    let mut zeta = vec!["0.0"; 2 * n];
    zeta[0] = "9.81";
    let zeta = zeta.join(", ");
    let links = "[[robot.passive]]\nrod = 0.3\n".repeat(n);
    let text = format!(
        "name = \"rods{n}\"\n[robot]\ngravity = 9.81\nbase = {{ kind = \"RR\", links = [3.5, 2.5], elbow = \"right\" }}\n{links}\
         [plan]\nduration = 10.0\nstart = {{ x0 = 1.0, y0 = 1.0, theta = [{th}] }}\ngoal = {{ x0 = 1.3, y0 = 1.0, theta = [{th}] }}\n\
         zeta_start = [{zeta}]\nzeta_goal = [{zeta}]\n[sim]\n{sim}\n"
    );
    Scenario::parse(&format!("rods{n}.toml"), &text).unwrap()
}

/// The on-path runs leave their plan by far more than 1e-6 m (the target, not met), and
/// the summary says "inaccurate" with its residual, never "ok". Fixed-step RK4 at 10 ms keeps
/// the runs to a fraction of a second; the adaptive default stops at its step budget instead
/// (BENCHMARKS.md, "Large n").
#[test]
fn on_path_runs_at_n_8_and_12_are_flagged_not_ok() {
    for n in [8usize, 12] {
        let sc = rods(n, "dt = 0.01\nmethod = \"rk4\"");
        assert!(sc.on_path);
        let mut csv = Vec::new();
        let s = run(&sc, Impl::Auto, &mut csv).unwrap();
        let dev = s.deviation.unwrap();
        assert!(s.stopped.is_none(), "n = {n}: {:?}", s.stopped);
        assert!(dev.base > 1e-6, "n = {n}: the run now holds its plan ({:.3e} m): tighten this test and update BENCHMARKS.md", dev.base);
        assert_eq!(s.status(), "inaccurate", "n = {n}: deviation {:.3e} m, residual {:.3e} m", dev.base, s.residual);
        assert!(s.residual > RESIDUAL_TOLERANCE);
        let text = String::from_utf8(csv).unwrap();
        assert!(text.lines().last().unwrap().contains("status inaccurate"), "n = {n}: the CSV footer");
    }
}

/// Why: on the exact nominal state the tracking law must return u = u_ref, but a state held in
/// f64 does not determine u at these n. Moving θ_1 by one unit in its last place changes u by
/// 1.2 % of u's scale at n = 8 and by 56 times its scale at n = 12 (the gains w_j of 18 and 26
/// poles at −2 reach 7.6e7 and 4.1e11), so no integrator in f64 state coordinates can track
/// these plans; `cargo run --release -p runtime --example tracking_noise` prints the table.
#[test]
fn one_ulp_of_the_state_moves_u_by_a_large_fraction_of_its_scale_at_n_8_and_12() {
    for (n, floor) in [(8usize, 1e-3), (12, 1.0)] {
        let sc = rods(n, "dt = 0.01");
        let (plan, _) = runtime::app::run::plan(&sc).unwrap();
        let k = 2 * n + 2;
        let gains = gains_from_poles(&[-2.0], k).unwrap();
        let mut maps = select(&sc.robot, Impl::Auto).unwrap();
        let (mut out, mut step) = (FlatOutput::new(n), TrackStep::new(n));
        let (mut rx, mut ry) = (vec![0.0; k + 1], vec![0.0; k + 1]);
        let mut y = vec![0.0; 4 * n + 4];
        let (mut scale, mut moved) = (0.0f64, 0.0f64);
        for i in 0..=20 {
            let t = 0.5 + 9.0 * i as f64 / 20.0;
            plan.reference_at(&mut *maps, t, &mut out).unwrap();
            y[..n + 2].copy_from_slice(&out.q);
            y[n + 2..2 * n + 4].copy_from_slice(&out.qd);
            y[2 * n + 4..].copy_from_slice(&out.zeta[..2 * n]);
            plan.jet_at(t, &mut rx, &mut ry);
            maps.track_step_into(&y, [&rx, &ry], &gains, &mut step).unwrap();
            let u0 = step.u;
            y[2] = f64::from_bits(y[2].to_bits() + 1);
            maps.track_step_into(&y, [&rx, &ry], &gains, &mut step).unwrap();
            scale = scale.max(rx[k].hypot(ry[k]));
            moved = moved.max((step.u[0] - u0[0]).hypot(step.u[1] - u0[1]));
        }
        assert!(moved > floor * scale, "n = {n}: one ulp of theta_1 moves u by {:.2e} of its scale", moved / scale);
    }
}
