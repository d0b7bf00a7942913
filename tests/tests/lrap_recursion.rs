//! Why the maps use Eq. (20) and not Eq. (19) (docs/math.md): on the independent plant's motion,
//! the one-step recursion of Eq. (19), P_i'' = P_{i+1}'' + (λ_{i,i+1} − l_{i+1}) e_{i+1}'', gives
//! LRAP accelerations along their links for n = 2 but not for n = 3, where λ_13 ≠ λ_23; Eq. (20),
//! P_i'' = CP_n'' + Σ_{j>i} (λ_ij − l_j) e_j'', gives them along their links for every n.

use rand::Rng;
use runtime::model::ChainPlant;
use runtime::Robot;
use xynr_tests::*;

/// |e_i × (A)| / |A|: how far the vector A = P_i'' + (0, g0) is from the direction of link i.
fn misalignment(theta_i: f64, a: [f64; 2]) -> f64 {
    let (s, c) = theta_i.sin_cos();
    (c * a[1] - s * a[0]).abs() / a[0].hypot(a[1])
}

/// P_i'' + (0, g0) for every link by Eq. (19) (`one_step`) or Eq. (20), from the plant's θ̈ at a
/// random state and base acceleration; also returns the angles.
fn lrap_accelerations(robot: &Robot, r: &mut TestRng, one_step: bool) -> (Vec<[f64; 2]>, Vec<f64>) {
    let n = robot.n();
    let g0 = robot.g0();
    let mut plant = ChainPlant::from_robot(robot);
    let th: Vec<f64> = (0..n).map(|_| r.gen_range(-3.0..3.0)).collect();
    let thd: Vec<f64> = (0..n).map(|_| r.gen_range(-2.0..2.0)).collect();
    let base = [r.gen_range(-5.0..5.0), r.gen_range(-5.0..5.0)];
    let mut thdd = vec![0.0; n];
    plant.theta_ddot(&th, &thd, base, &mut thdd).unwrap();
    // e_j'' = θ̈_j e_j^⊥ − θ̇_j² e_j
    let edd: Vec<[f64; 2]> = (0..n)
        .map(|j| {
            let (s, c) = th[j].sin_cos();
            [-s * thdd[j] - c * thd[j] * thd[j], c * thdd[j] - s * thd[j] * thd[j]]
        })
        .collect();
    let l = robot.l();
    // A_n = CP_n'' + (0, g0), with CP_n = (x0, y0) + Σ_j l_j e_j.
    let mut a = vec![[0.0; 2]; n];
    a[n - 1] = [base[0], base[1] + g0];
    for (j, e) in edd.iter().enumerate() {
        a[n - 1][0] += l[j] * e[0];
        a[n - 1][1] += l[j] * e[1];
    }
    for i in (0..n - 1).rev() {
        let (from, terms) = if one_step {
            (a[i + 1], i + 1..i + 2)
        } else {
            (a[n - 1], i + 1..n)
        };
        a[i] = from;
        for j in terms {
            let k = if one_step {
                robot.lambda(i, i + 1) - l[i + 1]
            } else {
                robot.lambda(i, j) - l[j]
            };
            a[i][0] += k * edd[j][0];
            a[i][1] += k * edd[j][1];
        }
    }
    (a, th)
}

#[test]
fn eq_20_gives_every_lrap_acceleration_along_its_link_for_every_n() {
    let mut r = rng(190);
    for n in 1..=5 {
        for trial in 0..100 {
            let g0 = if trial % 2 == 0 { 0.0 } else { 9.81 };
            let robot = random_robot(&mut r, n, g0);
            let (a, th) = lrap_accelerations(&robot, &mut r, false);
            for i in 0..n {
                let off = misalignment(th[i], a[i]);
                assert!(
                    off < 1e-10,
                    "n = {n}, link {}: Eq. (20) is off its link by {off:e}",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn eq_19_is_exact_for_two_links_and_not_for_three() {
    let mut r = rng(191);
    for trial in 0..100 {
        let g0 = if trial % 2 == 0 { 0.0 } else { 9.81 };
        let robot = random_robot(&mut r, 2, g0);
        let (a, th) = lrap_accelerations(&robot, &mut r, true);
        assert!(misalignment(th[0], a[0]) < 1e-10, "n = 2: Eq. (19) holds");
    }
    // For n = 3, P_1'' by Eq. (19) misses (λ_13 − λ_23) e_3'': off link 1 on almost every motion.
    let mut off = Vec::new();
    for trial in 0..100 {
        let g0 = if trial % 2 == 0 { 0.0 } else { 9.81 };
        let robot = random_robot(&mut r, 3, g0);
        assert!(
            (robot.lambda(0, 2) - robot.lambda(1, 2)).abs() > 1e-6,
            "random robots have λ_13 ≠ λ_23"
        );
        let (a, th) = lrap_accelerations(&robot, &mut r, true);
        off.push(misalignment(th[0], a[0]));
    }
    let wrong = off.iter().filter(|&&x| x > 1e-3).count();
    assert!(
        wrong >= 90,
        "Eq. (19) left link 1 by more than 1e-3 on only {wrong} of 100 motions: {off:?}"
    );
}
