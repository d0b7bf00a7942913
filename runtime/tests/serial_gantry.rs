//! The PPR gantry example (two slides and a turning wrist under `joint_centre`, three rods) runs
//! "ok" with its self-check, as the RRR arm does (serial_scenarios.rs): the error dynamics' residual
//! under its tolerance, every CSV row's joints placing the plant's base point, the wrist turning
//! back toward the middle of its range while its slides stay inside theirs.

use runtime::app::{resolve, run, Scenario, JOINT_TOLERANCE};

const PPR: &str = include_str!("../../scenarios/gantry-ppr.toml");

#[test]
fn the_ppr_gantry_runs_ok_with_its_self_check() {
    let r = resolve(&Scenario::parse("gantry-ppr.toml", PPR).unwrap()).unwrap();
    let arm = r.scenario.base.serial().expect("a serial base");
    assert_eq!(arm.base.name(), "PPR");
    let mut csv = Vec::new();
    let s = run(&r, runtime::maps::Impl::Auto, &mut csv).unwrap();
    assert_eq!(s.status(), "ok", "{s:?}");
    assert!(s.residual < 1e-6, "{:e}", s.residual);
    let joints = s.joint_residual.expect("a serial base's joint check");
    assert!(joints < JOINT_TOLERANCE, "{joints:e}");
    let text = String::from_utf8(csv).unwrap();
    assert!(
        text.trim_end().ends_with("status ok"),
        "{}",
        text.lines().last().unwrap()
    );
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let limits = arm.base.limits().expect("joint_centre needs the ranges").to_vec();
    let centre = 0.5 * (limits[2][0] + limits[2][1]);
    for v in &rows {
        let q = [v[col("q1")], v[col("q2")], v[col("q3")]];
        let p = arm.base.forward(&q).unwrap();
        assert!((p[0] - v[col("x0")]).hypot(p[1] - v[col("y0")]) < JOINT_TOLERANCE);
        for (k, [lo, hi]) in limits.iter().enumerate() {
            assert!(q[k] >= *lo && q[k] <= *hi, "q{} = {} outside [{lo}, {hi}]", k + 1, q[k]);
        }
    }
    // the wrist, started turned, ends nearer the middle of its range
    let (first, last) = (rows[0][col("q3")], rows[rows.len() - 1][col("q3")]);
    assert!(
        (last - centre).abs() < 0.5 * (first - centre).abs(),
        "q3 {first} -> {last}, centre {centre}"
    );
}
