//! Robot model: l_n, λ_ij and the hinge check, on the paper's robot and random chains (n = 1..4).

use runtime::InputError;
use runtime::{PassiveLink, Robot};
use xynr_tests::*;

#[test]
fn paper_robot_geometry() {
    let r = Robot::paper(0.0);
    assert_relative_eq!(r.l()[0], 2.0 / 3.0, epsilon = 1e-15, max_relative = 0.0);
    assert_relative_eq!(r.l()[1], 2.0 / 3.0, epsilon = 1e-15, max_relative = 0.0);
    assert_relative_eq!(r.lambda(0, 1), 2.0 / 7.0, epsilon = 1e-15, max_relative = 0.0);
}

/// λ_ij from its definition, Eq. (13): M_ij / Σ_k m_k l_ik with M from Eq. (7) and l_jk from Eq. (5).
fn lambda_from_mass_matrix(links: &[PassiveLink], l: &[f64], i: usize, j: usize) -> f64 {
    let n = links.len();
    let ljk = |j: usize, k: usize| {
        if j < k {
            l[j]
        } else if j == k {
            links[j].com
        } else {
            0.0
        }
    };
    let mij: f64 = if i == j {
        links[i].inertia + (0..n).map(|q| links[q].mass * ljk(i, q).powi(2)).sum::<f64>()
    } else {
        (0..n).map(|q| links[q].mass * ljk(i, q) * ljk(j, q)).sum()
    };
    let den: f64 = (0..n).map(|k| links[k].mass * ljk(i, k)).sum();
    mij / den
}

#[test]
fn lambda_agrees_with_the_mass_matrix_definition() {
    let mut r = rng(20);
    for n in 1..=4 {
        for _ in 0..50 {
            let robot = random_robot(&mut r, n, 0.0);
            for i in 0..n {
                for j in 0..n {
                    let want = lambda_from_mass_matrix(robot.links(), robot.l(), i, j);
                    assert_relative_eq!(robot.lambda(i, j), want, epsilon = 1e-12, max_relative = 1e-12);
                }
                // l_n is the centre-of-percussion distance of the last link
                let last = robot.links()[n - 1];
                let cp = (last.inertia + last.mass * last.com.powi(2)) / (last.mass * last.com);
                assert_relative_eq!(robot.l()[n - 1], cp, epsilon = 1e-15, max_relative = 1e-15);
            }
        }
    }
}

#[test]
fn broken_hinge_names_the_link_and_the_fix() {
    let mut bad = PassiveLink::rod(1.0, 1.0);
    bad.inertia *= 1.1;
    let err = Robot::new(vec![PassiveLink::rod(1.0, 1.0), bad], 0.0).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("robot.passive[1]"), "{msg}");
    match err {
        InputError::HingeViolated {
            link,
            inertia_fix,
            length_fix,
            ..
        } => {
            assert_eq!(link, 2);
            assert_relative_eq!(inertia_fix, 1.0 / 12.0, epsilon = 1e-15, max_relative = 0.0);
            // and the suggested fixes really satisfy the hinge
            let fixed = PassiveLink {
                inertia: inertia_fix,
                ..bad
            };
            assert!(Robot::new(vec![PassiveLink::rod(1.0, 1.0), fixed], 0.0).is_ok());
            let fixed = PassiveLink {
                spacing: Some(length_fix),
                ..bad
            };
            assert!(Robot::new(vec![PassiveLink::rod(1.0, 1.0), fixed], 0.0).is_ok());
        }
        other => panic!("wrong error {other:?}"),
    }
}

#[test]
fn invalid_numbers_are_rejected_with_the_field_name() {
    for (k, link) in [
        PassiveLink {
            mass: -1.0,
            ..PassiveLink::rod(1.0, 1.0)
        },
        PassiveLink {
            com: f64::NAN,
            ..PassiveLink::rod(1.0, 1.0)
        },
        PassiveLink {
            inertia: 0.0,
            ..PassiveLink::rod(1.0, 1.0)
        },
    ]
    .into_iter()
    .enumerate()
    {
        let msg = Robot::new(vec![link], 0.0).unwrap_err().to_string();
        let field = ["mass", "com", "inertia"][k];
        assert!(msg.contains(&format!("robot.passive[0].{field}")), "{msg}");
    }
    assert!(Robot::new(vec![], 0.0).is_err());
}
