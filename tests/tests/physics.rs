//! The flat map and controller against the independent plant of Eq. (10) (n = 1..4, ±gravity).

use runtime::model::ChainPlant;
use runtime::sim::Rk4;
use runtime::{FlatOutput, Generic};
use xynr_tests::*;

#[test]
fn flat_map_theta_ddot_matches_the_lagrangian_plant() {
    let mut r = rng(10);
    for n in 1..=4 {
        let mut checked = 0;
        for trial in 0..300 {
            let g0 = if trial % 2 == 0 { 0.0 } else { 9.81 };
            let robot = random_robot(&mut r, n, g0);
            let mut gm = Generic::new(&robot).unwrap();
            let mut plant = ChainPlant::from_robot(&robot);
            let (cx, cy) = random_jet(&mut r, n, g0);
            let mut out = FlatOutput::new(n);
            if gm.flat_map_into(&vec![1.0; n], &cx, &cy, &mut out).is_err() {
                continue;
            }
            let mut thdd = vec![0.0; n];
            plant
                .theta_ddot(&out.q[2..], &out.qd[2..], out.base_acc, &mut thdd)
                .unwrap();
            let scale = out.thdd.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            // 1e-9 of the largest |θ̈_i| (at least 1), absolute, as before.
            assert_relative_eq!(&thdd[..], &out.thdd[..], epsilon = 1e-9 * scale, max_relative = 0.0);
            checked += 1;
        }
        assert!(checked > 200, "n={n}: only {checked} regular jets");
    }
}

/// CP_n derivatives after time t of a chain of 2n+2 integrators driven by a constant u.
fn integrator_chain(jet0: &[f64], u: f64, t: f64, order: usize) -> f64 {
    let k_top = jet0.len(); // = 2n+2: u enters at this order
    let mut acc = 0.0;
    let mut fact = 1.0;
    for j in order..k_top {
        if j > order {
            fact *= (j - order) as f64;
        }
        acc += jet0[j] * t.powi((j - order) as i32) / fact;
    }
    let p = k_top - order;
    let mut pf = 1.0;
    for i in 2..=p {
        pf *= i as f64;
    }
    acc + u * t.powi(p as i32) / pf
}

#[test]
fn plant_in_closed_loop_is_a_chain_of_integrators() {
    let mut r = rng(11);
    for n in [2usize, 3] {
        let mut checked = 0;
        for trial in 0..12 {
            let g0 = if trial % 2 == 0 { 0.0 } else { 9.81 };
            let robot = random_robot(&mut r, n, g0);
            let mut gm = Generic::new(&robot).unwrap();
            let mut plant = ChainPlant::from_robot(&robot);
            // Start from a gentle flat output: acceleration 2 m/s² along a random direction, small higher orders.
            let (mut cx, mut cy) = random_jet(&mut r, n, g0);
            for k in 3..cx.len() {
                cx[k] *= 0.05;
                cy[k] *= 0.05;
            }
            let mut out = FlatOutput::new(n);
            if gm.flat_map_into(&vec![1.0; n], &cx, &cy, &mut out).is_err() {
                continue;
            }
            let x0 = out.ext_state();
            if !well_conditioned(&mut gm, &x0) {
                continue;
            }
            let (jx, jy) = gm.state_to_flat(&x0).unwrap();
            let u = [0.02, -0.03];
            let np = 2 * n + 4;
            let mut y = x0.clone();
            let mut rk = Rk4::new(y.len());
            let dt = 1e-3;
            let steps = 2000;
            let mut ok = true;
            for s in 0..steps {
                let res = rk.step(
                    |_t, y: &[f64], dy: &mut [f64]| {
                        let ctl = gm.controller(y, u)?;
                        let base = [ctl.a[0], ctl.a[1] - g0];
                        plant.derivative(&y[..np], base, &mut dy[..np])?;
                        dy[np..].copy_from_slice(&ctl.zeta_dot);
                        Ok(())
                    },
                    s as f64 * dt,
                    &mut y,
                    dt,
                );
                if res.is_err() {
                    ok = false;
                    break;
                }
            }
            if !ok {
                continue; // drifted into a singularity: valid behaviour, not this test's subject
            }
            let t = steps as f64 * dt;
            let (ax, ay) = gm.state_to_flat(&y).unwrap();
            for k in 0..2 * n + 2 {
                let ex = integrator_chain(&jx, u[0], t, k);
                let ey = integrator_chain(&jy, u[1], t, k);
                // 1e-6·(1 + max(|ex|, |ey|)) absolute, as before.
                let tol = 1e-6 * (1.0 + ex.abs().max(ey.abs()));
                assert_relative_eq!(ax[k], ex, epsilon = tol, max_relative = 0.0);
                assert_relative_eq!(ay[k], ey, epsilon = tol, max_relative = 0.0);
            }
            checked += 1;
        }
        assert!(checked >= 3, "n={n}: only {checked} closed loops ran");
    }
}
