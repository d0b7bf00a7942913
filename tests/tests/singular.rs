//! Singular inputs give errors, never NaN: ζ_n^(0) = 0, orthogonal links, CP'' = −g, non-finite input.

use runtime::{FlatOutput, Generic, Robot, XynrError};
use runtime::{InputError, MapError};
use xynr_tests::*;

#[test]
fn zero_zeta_is_a_dynamic_singularity() {
    let mut r = rng(30);
    for n in 1..=4 {
        let robot = random_robot(&mut r, n, 0.0);
        let mut gm = Generic::new(&robot).unwrap();
        let mut s = random_state(&mut r, n);
        s[2 * n + 4] = 0.0;
        assert!(matches!(gm.state_to_flat(&s), Err(XynrError::Map(MapError::LrapSingular { link, .. })) if link == n));
        assert!(matches!(
            gm.controller(&s, [1.0, 1.0]),
            Err(XynrError::Map(MapError::LrapSingular { .. }))
        ));
    }
}

#[test]
fn orthogonal_links_are_a_configuration_singularity() {
    let mut r = rng(31);
    for n in 2..=4 {
        let robot = random_robot(&mut r, n, 9.81);
        let mut gm = Generic::new(&robot).unwrap();
        let mut s = random_state(&mut r, n);
        s[3] = s[2] + std::f64::consts::FRAC_PI_2;
        let err = gm.controller(&s, [0.0, 0.0]).unwrap_err();
        assert!(
            matches!(err, XynrError::Map(MapError::OrthogonalLinks { link: 1, .. })),
            "{err}"
        );
        assert!(gm.state_to_flat(&s).is_err());
    }
}

#[test]
fn free_fall_flat_output_is_singular() {
    // CP'' = −g: ζ_n^(0) = 0, θ_n undefined.
    let robot = Robot::paper(9.81);
    let mut gm = Generic::new(&robot).unwrap();
    let mut cy = vec![0.0; 7];
    cy[2] = -9.81;
    let cx = vec![0.0; 7];
    let err = gm
        .flat_map_into(&[1.0, 1.0], &cx, &cy, &mut FlatOutput::new(2))
        .unwrap_err();
    assert!(
        matches!(err, XynrError::Map(MapError::LrapSingular { link: 2, .. })),
        "{err}"
    );
}

#[test]
fn non_finite_and_wrong_length_inputs_are_errors() {
    let robot = Robot::paper(0.0);
    let mut gm = Generic::new(&robot).unwrap();
    let mut s = vec![0.1; 12];
    s[4] = f64::NAN;
    assert!(matches!(
        gm.controller(&s, [0.0, 0.0]),
        Err(XynrError::Input(InputError::NonFinite { index: 4, .. }))
    ));
    assert!(matches!(
        gm.state_to_flat(&s[..10]),
        Err(XynrError::Input(InputError::WrongLength { .. }))
    ));
    assert!(matches!(
        gm.flat_map(&[0.0; 7], &[0.0; 6]),
        Err(XynrError::Input(InputError::WrongLength { .. }))
    ));
}

#[test]
fn near_singular_states_stay_finite() {
    // Close to, but not at, both singularities: results are large but finite, or a clean error.
    let mut r = rng(32);
    for n in 1..=4 {
        let robot = random_robot(&mut r, n, 0.0);
        let mut gm = Generic::new(&robot).unwrap();
        for eps in [1e-3, 1e-6, 1e-8] {
            let mut s = random_state(&mut r, n);
            s[2 * n + 4] = eps;
            if n > 1 {
                s[3] = s[2] + std::f64::consts::FRAC_PI_2 - eps;
            }
            match gm.controller(&s, [0.5, 0.5]) {
                Ok(c) => assert!(c.a.iter().chain(&c.zeta_dot).all(|v| v.is_finite())),
                // A refusal must name one of the two singularities (or the overflow they cause).
                Err(e) => assert!(
                    matches!(
                        e,
                        XynrError::Map(MapError::LrapSingular { .. })
                            | XynrError::Map(MapError::OrthogonalLinks { .. })
                            | XynrError::Map(MapError::Overflow { .. })
                    ),
                    "n={n} eps={eps}: unexpected error {e}"
                ),
            }
        }
    }
}
