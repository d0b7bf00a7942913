//! Faults in closed loop: a far off-path start stops cleanly near the singularity, keeps the CSV
//! rows computed so far and says where it ended; the Section 6 ζ reset rescues a start whose
//! ζ_n^(0) has the wrong sign.

use runtime::app;
use runtime::app::paper::SCENARIOS;
use runtime::app::resolve;
use runtime::app::Scenario;
use runtime::maps::Impl;

fn tracking(edit: impl Fn(&str) -> String) -> Scenario {
    let (file, text) = SCENARIOS[1];
    Scenario::parse(file, &edit(text)).unwrap()
}

fn run_csv(sc: &Scenario) -> (app::Summary, String) {
    let mut buf = Vec::new();
    let s = app::run(&resolve(sc).unwrap(), Impl::Auto, &mut buf).unwrap();
    (s, String::from_utf8(buf).unwrap())
}

#[test]
fn far_off_path_start_stops_cleanly_and_keeps_the_csv() {
    let sc = tracking(|t| {
        t.replace(
            "theta = [0.0, 0.39269908169872414] }\npoles = [-2.0]",
            "theta = [0.0, 1.2] }\npoles = [-4.0]",
        )
    });
    let (s, csv) = run_csv(&sc);
    let (time, why) = s.stopped.clone().expect("the run must stop");
    assert!(time > 0.0 && time < 1.0, "stopped at {time}");
    assert!(
        why.contains("near a singularity") || why.contains("singularity"),
        "{why}"
    );
    let lines: Vec<&str> = csv.lines().collect();
    let last = lines.last().unwrap();
    assert!(last.starts_with(&format!("# stopped at t = {time}")), "{last}");
    // every data row is complete and finite, the last one the grid time before the stop (which
    // is located inside the integrator's step, not rounded to the grid)
    assert!(
        lines[lines.len() - 2].starts_with("# self-check: "),
        "{}",
        lines[lines.len() - 2]
    );
    let rows: Vec<Vec<f64>> = lines[1..lines.len() - 2]
        .iter()
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), s.rows);
    assert!(rows.len() > 2);
    let width = lines[0].split(',').count();
    assert!(rows.iter().all(|r| r.len() == width && r.iter().all(|v| v.is_finite())));
    let before = time - rows.last().unwrap()[0];
    assert!((0.0..=sc.dt).contains(&before), "last row {before} s before the stop");
}

#[test]
fn zeta_reset_rescues_a_wrong_sign_start() {
    let wrong = |t: &str| t.replace("poles = [-2.0]", "poles = [-2.0]\nzeta = [-0.05, 0.0, 0.0, 0.0]");
    let (plain, _) = run_csv(&tracking(wrong));
    let (t, why) = plain.stopped.expect("ζ_2^(0) must cross zero without the reset");
    assert!(why.contains("singularity"), "{why}");
    assert!(t > 0.0 && t < 1.0);
    let (reset, _) = run_csv(&tracking(|t| {
        wrong(t).replace("zeta = [-0.05,", "zeta_reset = 0.05\nzeta = [-0.05,")
    }));
    assert!(reset.stopped.is_none(), "{:?}", reset.stopped);
    assert!(reset.final_error < 1e-3 * reset.initial_error);
}
