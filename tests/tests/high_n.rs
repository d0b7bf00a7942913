//! The large-n case of `scenarios/twelve-rods-gravity.toml` (rods of 0.3 m, gravity, links aligned, a 0.3 m move in 10 s) at
//! n = 8 and 12: the plan is right (plan_precision.rs); with poles at −2 the closed loop amplifies
//! rounding beyond any tolerance and the run says so instead of reporting "ok"; with poles at −20
//! it holds the plan within 1e-6 m; and the rounding floor that predicts which, checked against
//! the plant.

use runtime::app::resolve;
use runtime::app::{run, Summary, RESIDUAL_TOLERANCE};
use runtime::app::{CpTol, Integrator, Poles, Scenario};
use runtime::maps::{select, Impl};
use runtime::maps::{FlatOutput, TrackStep};
use runtime::sim::gains_from_poles;
use runtime::sim::ulp_amplification;

/// The scenario file of `scenarios/twelve-rods-gravity.toml`'s robot with n rods and no `[track]`
/// table (so with `track.poles = "auto"`); `sim` is the `[sim]` table's body.
fn rods(n: usize, sim: &str) -> Scenario {
    rods_with(n, "", sim)
}

/// The same with a `[track]` table body (none when `track` is empty).
fn rods_with(n: usize, track: &str, sim: &str) -> Scenario {
    let track = if track.is_empty() {
        String::new()
    } else {
        format!("[track]\n{track}\n")
    };
    let th = vec![format!("{:?}", std::f64::consts::FRAC_PI_2); n].join(", ");
    let mut zeta = vec!["0.0"; 2 * n];
    zeta[0] = "9.81";
    let zeta = zeta.join(", ");
    let links = "[[robot.passive]]\nrod = 0.3\n".repeat(n);
    let text = format!(
        "name = \"rods{n}\"\n[robot]\ngravity = 9.81\nbase = {{ kind = \"RR\", links = [3.5, 2.5], elbow = \"right\" }}\n{links}\
         [plan]\nduration = 10.0\nstart = {{ x0 = 1.0, y0 = 1.0, theta = [{th}] }}\ngoal = {{ x0 = 1.3, y0 = 1.0, theta = [{th}] }}\n\
         zeta_start = [{zeta}]\nzeta_goal = [{zeta}]\n{track}[sim]\n{sim}\n"
    );
    Scenario::parse(&format!("rods{n}.toml"), &text).unwrap()
}

/// With poles at −2 the on-path runs leave their plan by far more than 1e-6 m, and the summary
/// says "inaccurate" with its residual, never "ok". Fixed-step RK4 at 10 ms keeps
/// the runs to a fraction of a second; the adaptive default stops at its step budget instead
/// (BENCHMARKS.md, "Large n").
#[test]
fn on_path_runs_at_n_8_and_12_are_flagged_not_ok() {
    for n in [8usize, 12] {
        let sc = rods_with(n, "poles = [-2.0]", "dt = 0.01\nmethod = \"rk4\"");
        assert!(sc.on_path);
        let mut csv = Vec::new();
        let s = run(&resolve(&sc).unwrap(), Impl::Auto, &mut csv).unwrap();
        let dev = s.deviation.unwrap();
        assert!(s.stopped.is_none(), "n = {n}: {:?}", s.stopped);
        assert!(
            dev.base > 1e-6,
            "n = {n}: the run now holds its plan ({:.3e} m): tighten this test and update BENCHMARKS.md",
            dev.base
        );
        assert_eq!(
            s.status(),
            "inaccurate",
            "n = {n}: deviation {:.3e} m, residual {:.3e} m",
            dev.base,
            s.residual
        );
        assert!(s.residual > RESIDUAL_TOLERANCE);
        let text = String::from_utf8(csv).unwrap();
        assert!(
            text.lines().last().unwrap().contains("status inaccurate"),
            "n = {n}: the CSV footer"
        );
    }
}

/// Why: on the exact nominal state the tracking law must return u = u_ref, but a state held in
/// f64 does not determine u at these n. Moving θ_1 by one unit in its last place changes u by
/// 1.2 % of u's scale at n = 8 and by 56 times its scale at n = 12 (the gains w_j of 18 and 26
/// poles at −2 reach 7.6e7 and 4.1e11). That noise alone does not decide a run (at −20 the
/// gains are larger still and the runs hold); the rounding floor below does.
/// `cargo run --release -p runtime --example tracking_noise` prints the table.
#[test]
fn one_ulp_of_the_state_moves_u_by_a_large_fraction_of_its_scale_at_n_8_and_12() {
    for (n, floor) in [(8usize, 1e-3), (12, 1.0)] {
        let sc = rods_with(n, "poles = [-2.0]", "dt = 0.01");
        let plan = resolve(&sc).unwrap().plan;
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
        assert!(
            moved > floor * scale,
            "n = {n}: one ulp of theta_1 moves u by {:.2e} of its scale",
            moved / scale
        );
    }
}

/// An on-path run that holds its plan: "ok" (its residual within the tolerance), and the CP, the
/// base and the angles within 1e-6 of the nominal.
fn holds_its_plan(n: usize, s: &Summary) {
    let dev = s.deviation.unwrap();
    assert_eq!(
        s.status(),
        "ok",
        "n = {n}: residual {:.3e} m, stopped {:?}",
        s.residual,
        s.stopped
    );
    assert!(s.residual <= RESIDUAL_TOLERANCE);
    assert!(
        s.max_error < 1e-6 && dev.base < 1e-6 && dev.angle < 1e-6,
        "n = {n}: CP {:.3e} m, base {:.3e} m, angles {:.3e} rad",
        s.max_error,
        dev.base,
        dev.angle
    );
}

/// The large-n target: up to n = 12 an on-path gravity run stays within 1e-6 m of its plan. It
/// does once the poles are faster than the chain (−20; `xynr check` prints the rounding floor
/// that says so) and RK4's 2 ms resolve them: CP error, base deviation and self-check residual
/// all below 1e-6 m, status "ok". Measured: CP error 8.4e-10 m (n = 8) and 9.9e-10 m (n = 12),
/// base 7.7e-9 and 2.4e-8 m (BENCHMARKS.md, "Large n").
#[test]
fn with_poles_at_minus_20_the_on_path_runs_at_n_8_and_12_hold_their_plan_within_1e_6_m() {
    for n in [8usize, 12] {
        let sc = rods_with(n, "poles = [-20.0]", "dt = 0.002\nmethod = \"rk4\"");
        assert!(sc.on_path);
        holds_its_plan(
            n,
            &run(&resolve(&sc).unwrap(), Impl::Auto, &mut std::io::sink()).unwrap(),
        );
    }
}

/// The rounding floor separates the two cases above: with poles at −2, one ulp of one state
/// component moves CP_n of the exact closed loop by more than 1 mm at n = 8 (measured 6.2e-2 m)
/// and by more than a kilometre at n = 12 (1.5e8 m); at −20, by less than 1e-10 m.
#[test]
fn the_rounding_floor_is_huge_with_poles_at_minus_2_and_negligible_at_minus_20() {
    for (n, slow_above) in [(8usize, 1e-3), (12, 1e3)] {
        let sc = rods_with(n, "poles = [-2.0]", "dt = 0.01");
        let plan = resolve(&sc).unwrap().plan;
        let slow = ulp_amplification(&sc.robot, &plan, &[-2.0]).unwrap();
        let fast = ulp_amplification(&sc.robot, &plan, &[-20.0]).unwrap();
        assert!(slow.deviation > slow_above, "n = {n}: poles at -2: {slow:?}");
        assert!(fast.deviation < 1e-10, "n = {n}: poles at -20: {fast:?}");
    }
}

/// The linear prediction behind the floor, held against the independent plant: start the n = 3
/// and n = 4 closed loops on the plan except for one component moved by a small amount (large
/// against rounding, small enough to stay linear), simulate with the adaptive default, and
/// compare the largest CP error with the prediction. Measured: they agree to 1e-4 relative (e.g.
/// θ_2 of n = 3 moved by 1e-6 rad: 4.4773e-3 m simulated, 4.4768e-3 m predicted); the test
/// allows 1 %, since the rows are 10 ms apart and the prediction's grid 50 ms.
#[test]
fn the_predicted_response_to_a_start_perturbation_matches_the_simulated_plant() {
    use runtime::sim::{component_name, start_response};
    use runtime::sim::{track, TrackConfig};
    for (n, comp, size) in [
        (3usize, 3usize, 1e-6),
        (3, 2, 1e-6),
        (4, 4 + 4 + 2, 1e-5),
        (4, 2 * 4 + 4 + 3, 1e-3),
    ] {
        let sc = rods_with(n, "poles = [-2.0]", "dt = 0.01");
        let plan = resolve(&sc).unwrap().plan;
        let predicted = start_response(&sc.robot, &plan, &[-2.0], comp, size).unwrap();
        let mut start = sc.track_start.clone();
        start[comp] += size;
        let mut worst = 0.0f64;
        track(&sc.robot, &plan, &start, &TrackConfig::new(0.01, vec![-2.0]), |s| {
            worst = worst.max((s.cp[0] - s.cp_ref[0]).hypot(s.cp[1] - s.cp_ref[1]));
            Ok(())
        })
        .unwrap();
        let name = component_name(n, comp);
        eprintln!("n = {n}, {name} + {size:e}: simulated {worst:.4e} m, predicted {predicted:.4e} m");
        assert!(
            worst > 1e3 * 1e-12,
            "n = {n}, {name}: the perturbation is lost in rounding ({worst:.3e} m)"
        );
        assert!(
            (worst - predicted).abs() <= 0.01 * predicted,
            "n = {n}, {name} moved by {size:e}: simulated {worst:.4e} m, predicted {predicted:.4e} m"
        );
    }
}

/// Under the defaults, with no `[track]` at all, the n = 8 and 12 on-path runs end "ok":
/// `track.poles = "auto"` picks the slowest uniform pole whose rounding floor is below 1e-10 m
/// (−8.5 and −17 on this robot) and `sim.cp_tol = "auto"` turns the CP error control on, since
/// u's predicted noise there is far above the tolerance of ζ_n^(2n−1) (docs/defaults.md).
/// Without the CP control the step control chases the rounding of the high controller states
/// and stops at its step budget (BENCHMARKS.md, "Large n"). Measured: CP error 3.9e-10 m at
/// n = 8 and 2.6e-10 m at n = 12.
#[test]
fn under_the_defaults_with_no_track_table_the_n_8_and_12_runs_end_ok() {
    for n in [8usize, 12] {
        let sc = rods(n, "dt = 0.01");
        assert!(!sc.has_track && sc.poles == Poles::Auto);
        assert!(matches!(
            sc.method,
            Integrator::Adaptive {
                cp_tol: CpTol::Auto,
                ..
            }
        ));
        let r = resolve(&sc).unwrap();
        assert!(
            matches!(r.tracking.method, runtime::sim::Method::Adaptive { cp_tol, .. } if cp_tol == 1e-8),
            "{:?}",
            r.tracking.method
        );
        let p = r.tracking.poles[0];
        assert!(
            r.tracking.poles.len() == 1 && p < -2.0 && p > -20.0,
            "n = {n}: auto poles {:?}",
            r.tracking.poles
        );
        assert!(
            r.tracking.auto.iter().any(|l| l.starts_with("track.poles = auto")),
            "{:?}",
            r.tracking.auto
        );
        holds_its_plan(n, &run(&r, Impl::Auto, &mut std::io::sink()).unwrap());
    }
}

/// Fast poles need the CP error control below n = 7 too: n = 3 with poles at −20 and
/// `sim.cp_tol = 0` stops at its step budget with a hint that names it, and under the default
/// `"auto"` (which turns it on here) finishes "ok". Measured: stopped at t = 0.54 s; with the
/// default, CP error 4.0e-12 m.
#[test]
fn fast_poles_below_n_7_need_cp_tol_and_auto_turns_it_on() {
    let sc = rods_with(3, "poles = [-20.0]", "dt = 0.01\ncp_tol = 0.0");
    let s = run(&resolve(&sc).unwrap(), Impl::Auto, &mut std::io::sink()).unwrap();
    let (_, why) = s.stopped.clone().unwrap_or_else(|| {
        panic!(
            "the run without CP control now finishes ({:.3e} m): update this test and docs/defaults.md",
            s.max_error
        )
    });
    assert!(why.contains("sim.cp_tol = 1e-8"), "{why}");
    let sc = rods_with(3, "poles = [-20.0]", "dt = 0.01");
    let r = resolve(&sc).unwrap();
    assert!(
        matches!(r.tracking.method, runtime::sim::Method::Adaptive { cp_tol, .. } if cp_tol == 1e-8),
        "{:?}",
        r.tracking.method
    );
    let s = run(&r, Impl::Auto, &mut std::io::sink()).unwrap();
    assert_eq!(s.status(), "ok", "{:?}", s.stopped);
    assert!(s.max_error < 1e-10, "CP error {:.3e} m", s.max_error);
}
