//! A serial base's kinematics against central differences of its forward kinematics, at the
//! tolerances asked of them and absolute (not "absolute or relative", which loosens a check on
//! entries above 1): on random RRR, RPR, PRR and RRRR bases, every entry of J and J̇ q̇ to 1e-8;
//! and under every redundancy rule the resolved q̈ gives J q̈ + J̇ q̇ = p̈, the commanded base
//! acceleration, to 1e-10 (J and J̇ q̇ being the ones just checked), with J q̇ = v likewise.

use nalgebra::DVector;
use rand::Rng;
use runtime::model::{default_axes, JointType, Redundancy, SerialBase, SerialJoint};
use xynr_tests::*;

const CHAINS: [&str; 4] = ["RRR", "RPR", "PRR", "RRRR"];

/// A random base of `letters`: R links 0.3..1.5 m, P offsets −0.5..0.5 m on axes turned up to
/// 0.3 rad off the defaults, a random origin, joint ranges [−2, 2.5] (for `joint_centre`).
fn random_base(rng: &mut TestRng, letters: &str, rule: Redundancy) -> SerialBase {
    let kinds: Vec<JointType> = letters.chars().map(|c| JointType::from_letter(c).unwrap()).collect();
    let joints = kinds
        .iter()
        .zip(default_axes(&kinds))
        .map(|(k, axis)| match k {
            JointType::Revolute => SerialJoint::revolute(rng.gen_range(0.3..1.5)),
            JointType::Prismatic => SerialJoint::prismatic(rng.gen_range(-0.5..0.5), axis + rng.gen_range(-0.3..0.3)),
        })
        .collect();
    let origin = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
    let limits = Some(vec![[-2.0, 2.5]; kinds.len()]);
    SerialBase::new(joints, origin, limits, rule).unwrap()
}

/// Joints at a regular pose (σ_min/σ_max of J at least 0.05).
fn regular_q(rng: &mut TestRng, base: &SerialBase) -> Vec<f64> {
    loop {
        let q: Vec<f64> = (0..base.m()).map(|_| rng.gen_range(-2.0..2.0)).collect();
        if base.check_regular(&q).is_ok_and(|r| r >= 0.05) {
            return q;
        }
    }
}

/// First and second derivatives at s = 0 of `f` along s: central differences at h and h/2,
/// Richardson-extrapolated (truncation O(h⁴)). Along a unit direction, with |f| of a few metres:
/// at h = 1e-3 the first is good to about 1e-12 (rounding), at h = 1e-2 the second to about
/// 3e-10 (rounding, 4 ε |f| / (h/2)²).
fn derivatives(f: impl Fn(f64) -> [f64; 2], h: f64) -> [[f64; 2]; 2] {
    let d1 = |h: f64| {
        let (a, b) = (f(h), f(-h));
        [0, 1].map(|i| (a[i] - b[i]) / (2.0 * h))
    };
    let d2 = |h: f64| {
        let (a, b, c) = (f(h), f(0.0), f(-h));
        [0, 1].map(|i| (a[i] - 2.0 * b[i] + c[i]) / (h * h))
    };
    let (p, q) = (d1(h), d1(h / 2.0));
    let (r, s) = (d2(h), d2(h / 2.0));
    [
        [0, 1].map(|i| (4.0 * q[i] - p[i]) / 3.0),
        [0, 1].map(|i| (4.0 * s[i] - r[i]) / 3.0),
    ]
}

#[test]
fn j_and_jdot_qd_equal_central_differences_to_1e_8_absolute() {
    let mut rng = rng(3201);
    let (mut worst_j, mut worst_jd) = (0.0f64, 0.0f64);
    for letters in CHAINS {
        for _ in 0..40 {
            let base = random_base(&mut rng, letters, Redundancy::MinSpeed);
            let q = regular_q(&mut rng, &base);
            let qd: Vec<f64> = (0..base.m()).map(|_| rng.gen_range(-1.5..1.5)).collect();
            let jac = base.jacobian(&q).unwrap();
            // each column: the derivative along that joint alone
            for k in 0..base.m() {
                let along = |s: f64| {
                    let mut qs = q.clone();
                    qs[k] += s;
                    base.forward(&qs).unwrap()
                };
                let [d, _] = derivatives(along, 1e-3);
                for i in 0..2 {
                    let e = (jac[(i, k)] - d[i]).abs();
                    worst_j = worst_j.max(e);
                    assert!(
                        e <= 1e-8,
                        "{letters} q = {q:?}: J[{i}][{k}] = {} vs {} ({e:.1e})",
                        jac[(i, k)],
                        d[i]
                    );
                }
            }
            // J̇ q̇: the second derivative along q + s q̇ (the acceleration at q̈ = 0), taken along
            // the unit direction u = q̇ / |q̇| and scaled by |q̇|² (J̇ q̇ is quadratic in q̇), so
            // that the step's rounding and truncation do not grow with the speed
            let speed = qd.iter().map(|v| v * v).sum::<f64>().sqrt();
            let along = |s: f64| {
                let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b / speed).collect();
                base.forward(&qs).unwrap()
            };
            let [v_fd, a_fd] = derivatives(along, 1e-2);
            let jdqd = base.jacobian_dot_times(&q, &qd).unwrap();
            let v = base.forward_velocity(&q, &qd).unwrap();
            for i in 0..2 {
                let want = a_fd[i] * speed * speed;
                let e = (jdqd[i] - want).abs();
                worst_jd = worst_jd.max(e);
                assert!(
                    e <= 1e-8,
                    "{letters} q = {q:?} qd = {qd:?}: J̇q̇[{i}] = {} vs {want} ({e:.1e})",
                    jdqd[i]
                );
                assert!((v[i] - v_fd[i] * speed).abs() <= 1e-8, "{letters}: J q̇");
            }
        }
    }
    println!("largest |J − FD| {worst_j:.1e}, |J̇q̇ − FD| {worst_jd:.1e}");
}

#[test]
fn resolved_joint_accelerations_give_the_commanded_base_acceleration_to_1e_10_absolute() {
    let mut rng = rng(3202);
    let rules = [
        Redundancy::MinSpeed,
        Redundancy::JointCentre { gain: 0.8 },
        Redundancy::Orientation { gain: 1.5 },
    ];
    let (mut worst, mut cases) = (0.0f64, 0);
    for letters in CHAINS {
        for rule in rules {
            for _ in 0..30 {
                let base = random_base(&mut rng, letters, rule);
                let q = regular_q(&mut rng, &base);
                let v = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                let pdd = [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)];
                let phi = base.end_angle(&q).unwrap();
                let end = Some([
                    phi + rng.gen_range(-0.2..0.2),
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                ]);
                if let Redundancy::Orientation { .. } = rule {
                    // the orientation task's singular poses: [J; J_φ] (J_φ = 1 for an R joint, 0
                    // for a P) well conditioned, as J is. Near them the rule still answers, with
                    // q̈ up to 1e7 here, good to a relative 1e-16 of that only.
                    let mut aug = base.jacobian(&q).unwrap().insert_row(2, 0.0);
                    for (k, c) in letters.chars().enumerate() {
                        aug[(2, k)] = if c == 'R' { 1.0 } else { 0.0 };
                    }
                    let sv = aug.singular_values();
                    if sv.min() < 0.05 * sv.max() {
                        continue;
                    }
                }
                let qd = match base.rates(&q, v, end) {
                    Ok(qd) => qd,
                    // the orientation task's own singular poses
                    Err(runtime::XynrError::Map(runtime::MapError::SerialSingularity { .. })) => continue,
                    Err(e) => panic!("{letters}: {e}"),
                };
                let qdd = base.accelerations(&q, &qd, pdd, end).unwrap();
                let jac = base.jacobian(&q).unwrap();
                let jdqd = base.jacobian_dot_times(&q, &qd).unwrap();
                let vel = &jac * DVector::from_column_slice(&qd);
                let acc = &jac * DVector::from_column_slice(&qdd);
                for i in 0..2 {
                    let e = (acc[i] + jdqd[i] - pdd[i]).abs();
                    worst = worst.max(e);
                    assert!(
                        e <= 1e-10,
                        "{letters} {rule:?}: J q̈ + J̇ q̇ = {} vs p̈ {} ({e:.1e})",
                        acc[i] + jdqd[i],
                        pdd[i]
                    );
                    assert!(
                        (vel[i] - v[i]).abs() <= 1e-10,
                        "{letters} {rule:?}: J q̇ = {} vs v {}",
                        vel[i],
                        v[i]
                    );
                }
                cases += 1;
            }
        }
    }
    assert!(cases >= 300, "only {cases} regular cases");
    println!("{cases} cases: largest |J q̈ + J̇ q̇ − p̈| {worst:.1e}");
}
