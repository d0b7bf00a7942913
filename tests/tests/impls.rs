//! Generated and generic implementations behind one interface: the paper's four scenarios give
//! the same CSV with either, every shipped n has a wrapper, and a missing n names the command.

use approx::relative_eq;
use runtime::app;
use runtime::app::paper::SCENARIOS;
use runtime::app::resolve;
use runtime::app::Scenario;
use runtime::maps::{select, shipped, Impl};
use runtime::{PassiveLink, Robot};

fn csv(sc: &Scenario, which: Impl) -> Vec<Vec<f64>> {
    let mut buf = Vec::new();
    app::run(&resolve(sc).unwrap(), which, &mut buf).unwrap();
    String::from_utf8(buf)
        .unwrap()
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn paper_csvs_agree_between_implementations() {
    for (file, text) in SCENARIOS {
        let sc = Scenario::parse(file, text).unwrap();
        let a = csv(&sc, Impl::Generic);
        let b = csv(&sc, Impl::Generated);
        assert_eq!(a.len(), b.len());
        // Per column, differences are measured against the column's largest magnitude: the two
        // implementations round differently, and the closed loop carries those roundings along
        // 10 000 steps, so 1e-9 of the column scale is the meaningful bound.
        let cols = a[0].len();
        for c in 0..cols {
            let scale = a.iter().map(|r| r[c].abs()).fold(1.0, f64::max);
            for (r, (ra, rb)) in a.iter().zip(&b).enumerate() {
                assert!(
                    relative_eq!(ra[c], rb[c], epsilon = 1e-9 * scale, max_relative = 0.0),
                    "{file} row {r} col {c}: {} vs {}",
                    ra[c],
                    rb[c]
                );
            }
        }
    }
}

#[test]
fn every_shipped_n_has_a_wrapper_and_others_name_the_codegen_command() {
    for n in 1..=8 {
        let robot = Robot::new(vec![PassiveLink::rod(1.0, 1.0); n], 0.0).unwrap();
        let got = select(&robot, Impl::Generated);
        if shipped().contains(&n) {
            assert_eq!(got.unwrap().kind(), "generated", "n = {n}");
        } else {
            let msg = got.err().unwrap().to_string();
            assert!(msg.contains(&format!("cargo run -p codegen -- --n {n}")), "{msg}");
            assert_eq!(select(&robot, Impl::Auto).unwrap().kind(), "generic");
        }
    }
}
