//! The independent plant over time and off the centre of percussion. Off it (the robustness
//! sweep's mismatched plants), Eq. (10)'s θ̈ is checked against a route that shares no step with
//! it: the Lagrangian L = T − U written directly from the links' centre-of-mass positions and
//! velocities, the Euler–Lagrange equations d/dt ∂L/∂θ̇ − ∂L/∂θ = Q evaluated by finite differences
//! of that scalar L, and solved by nalgebra's LU. Over time, with the base held still, the plant
//! conserves that energy (at and off the centre of percussion) and swings a pendulum at its
//! period, integrated by the test crate's own Dormand–Prince 5(4), not the closed loop's DOP853.

use rand::Rng;
use runtime::model::{ChainPlant, Layout};
use runtime::{PassiveLink, Robot};
use xynr_tests::dopri5::{Dopri5, Dopri5Options};
use xynr_tests::*;

/// A chain hinged anywhere: links, joint spacings (l_1..l_{n−1}) and gravity.
struct Chain {
    links: Vec<PassiveLink>,
    spacing: Vec<f64>,
    g0: f64,
}

impl Chain {
    /// Random links of physical size, each next hinge placed anywhere from 1.2 to 2.5 times the
    /// centre-of-mass distance: almost never at the centre of percussion.
    fn random(rng: &mut TestRng, n: usize, g0: f64) -> Chain {
        let links = random_links(rng, n);
        let spacing = links
            .iter()
            .take(n - 1)
            .map(|l| l.com * rng.gen_range(1.2..2.5))
            .collect();
        Chain { links, spacing, g0 }
    }

    /// The same links hinged at the centres of percussion, as a [`Robot`] places them.
    fn at_centres_of_percussion(robot: &Robot) -> Chain {
        let n = robot.links().len();
        Chain {
            links: robot.links().to_vec(),
            spacing: robot.l()[..n - 1].to_vec(),
            g0: robot.g0(),
        }
    }

    /// L = T − U from the centres of mass: r_k = p0 + Σ_{j<k} l_j e_j + d_k e_k, and its velocity
    /// with e_j' = θ̇_j (−sin θ_j, cos θ_j); T_k = m_k |ṙ_k|²/2 + I_k θ̇_k²/2, U_k = m_k g0 r_k,y.
    fn lagrangian(&self, th: &[f64], thd: &[f64], v0: [f64; 2]) -> f64 {
        let (t, u) = self.energies(th, thd, v0);
        t - u
    }

    fn energies(&self, th: &[f64], thd: &[f64], v0: [f64; 2]) -> (f64, f64) {
        let (mut px, mut py) = (0.0, 0.0);
        let (mut vx, mut vy) = (v0[0], v0[1]);
        let (mut t, mut u) = (0.0, 0.0);
        for (k, link) in self.links.iter().enumerate() {
            let (s, c) = th[k].sin_cos();
            let (rx, ry) = (px + link.com * c, py + link.com * s);
            let (rvx, rvy) = (vx - link.com * s * thd[k], vy + link.com * c * thd[k]);
            let _ = rx;
            t += 0.5 * link.mass * (rvx * rvx + rvy * rvy) + 0.5 * link.inertia * thd[k] * thd[k];
            u += link.mass * self.g0 * ry;
            if let Some(&l) = self.spacing.get(k) {
                px += l * c;
                py += l * s;
                vx -= l * s * thd[k];
                vy += l * c * thd[k];
            }
        }
        (t, u)
    }

    /// θ̈ from the Euler–Lagrange equations with generalized force q and base acceleration a0:
    /// H θ̈ = q + ∂L/∂θ − (∂²L/∂θ̇∂θ) θ̇ − (∂²L/∂θ̇∂v0) a0 with H = ∂²L/∂θ̇², all by central
    /// differences of L. L is quadratic in (θ̇, v0), so differences along those take a unit step
    /// and are exact up to rounding; along θ the step is 1e-5 (truncation ~1e-10, rounding
    /// ~1e-10 of L's scale).
    fn theta_ddot(&self, th: &[f64], thd: &[f64], v0: [f64; 2], a0: [f64; 2], q: &[f64]) -> Vec<f64> {
        let n = th.len();
        let (h, w) = (1e-5, 1.0);
        // L with θ, θ̇, v0 shifted by the listed (index, amount) pairs
        let l_at = |dth: &[(usize, f64)], dthd: &[(usize, f64)], dv: &[(usize, f64)]| {
            let (mut a, mut b, mut c) = (th.to_vec(), thd.to_vec(), v0);
            dth.iter().for_each(|&(i, s)| a[i] += s);
            dthd.iter().for_each(|&(i, s)| b[i] += s);
            dv.iter().for_each(|&(i, s)| c[i] += s);
            self.lagrangian(&a, &b, c)
        };
        // ∂²f/∂x∂y by the four-point formula with steps hx, hy
        let mixed = |f: &dyn Fn(f64, f64) -> f64, hx: f64, hy: f64| {
            (f(hx, hy) - f(hx, -hy) - f(-hx, hy) + f(-hx, -hy)) / (4.0 * hx * hy)
        };
        let mut hm = vec![vec![0.0; n]; n];
        let mut rhs = q.to_vec();
        for i in 0..n {
            for j in 0..n {
                hm[i][j] = if i == j {
                    (l_at(&[], &[(i, w)], &[]) - 2.0 * l_at(&[], &[], &[]) + l_at(&[], &[(i, -w)], &[])) / (w * w)
                } else {
                    mixed(&|a, b| l_at(&[], &[(i, a), (j, b)], &[]), w, w)
                };
                let bij = mixed(&|a, b| l_at(&[(j, b)], &[(i, a)], &[]), w, h);
                rhs[i] -= bij * thd[j];
            }
            for c in 0..2 {
                let cic = mixed(&|a, b| l_at(&[], &[(i, a)], &[(c, b)]), w, w);
                rhs[i] -= cic * a0[c];
            }
            rhs[i] += (l_at(&[(i, h)], &[], &[]) - l_at(&[(i, -h)], &[], &[])) / (2.0 * h);
        }
        solve(hm, rhs)
    }
}

/// Solves H x = b with nalgebra's LU with partial pivoting: a different factorisation from the
/// plant's Cholesky of D_u, on a matrix assembled independently, so the routes share no step.
fn solve(a: Vec<Vec<f64>>, b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| a[i][j]);
    let x = m
        .lu()
        .solve(&nalgebra::DVector::from_vec(b))
        .expect("the Euler-Lagrange mass matrix of a physical chain is regular");
    x.as_slice().to_vec()
}

#[test]
fn off_cp_plant_matches_the_euler_lagrange_equations_of_its_energies() {
    let mut rng = rng(13);
    for n in 1..=4 {
        for trial in 0..12 {
            let g0 = if trial % 2 == 0 { 9.81 } else { 0.0 };
            let chain = Chain::random(&mut rng, n, g0);
            let mut plant = ChainPlant::new(&chain.links, &chain.spacing, g0).unwrap();
            let th: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let thd: Vec<f64> = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
            let v0 = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
            let a0 = [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)];
            // half the cases unforced, half with a generalized force of the size of gravity's
            let q: Vec<f64> = (0..n)
                .map(|_| if trial % 4 < 2 { 0.0 } else { rng.gen_range(-5.0..5.0) })
                .collect();
            let want = chain.theta_ddot(&th, &thd, v0, a0, &q);
            let mut got = vec![0.0; n];
            plant.theta_ddot_forced(&th, &thd, a0, &q, &mut got).unwrap();
            let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                // differences along θ at 1e-5: ~1e-10 of L's scale each, amplified by D_u's conditioning
                assert_relative_eq!(got[i], want[i], epsilon = 1e-6 * scale, max_relative = 0.0);
            }
            // the unforced call is the forced one at Q = 0, to the bit
            if q.iter().all(|&v| v == 0.0) {
                let mut plain = vec![0.0; n];
                plant.theta_ddot(&th, &thd, a0, &mut plain).unwrap();
                assert_eq!(plain, got);
            }
        }
    }
}

#[test]
fn the_plant_conserves_the_energy_of_its_links_with_the_base_still() {
    let mut rng = rng(31);
    for n in 1..=4 {
        for &g0 in &[9.81, 0.0] {
            let robot = random_robot(&mut rng, n, g0);
            for chain in [Chain::at_centres_of_percussion(&robot), Chain::random(&mut rng, n, g0)] {
                let mut plant = ChainPlant::new(&chain.links, &chain.spacing, g0).unwrap();
                let at = Layout::new(n);
                let mut y = vec![0.0; at.plant_len()];
                (y[0], y[1]) = (0.3, -0.2);
                for k in 1..=n {
                    y[at.theta_at(k)] = rng.gen_range(-3.0..3.0);
                    y[at.theta_dot_at(k)] = rng.gen_range(-1.5..1.5);
                }
                let energy = |y: &[f64]| chain.energies(&y[at.theta()], &y[at.theta_dot()], [0.0, 0.0]);
                let (t0, u0) = energy(&y);
                let e0 = t0 + u0;
                // the plant's own energy agrees; it counts heights from y0 = 0, not from the base
                let mass: f64 = chain.links.iter().map(|l| l.mass).sum();
                let lift = mass * g0 * y[1];
                let e_plant = plant.energy(&y).unwrap();
                assert_relative_eq!(e_plant, e0 + lift, epsilon = 1e-12 * (t0 + u0.abs() + lift.abs()));
                // Energy scale: kinetic energy plus the largest potential swing, so the relative
                // drift is meaningful even when T + U happens to be near zero.
                let reach: f64 = chain.spacing.iter().sum::<f64>() + chain.links[n - 1].com;
                let scale = t0 + g0 * mass * reach;
                let opts = Dopri5Options {
                    rtol: 1e-12,
                    atol: 1e-12,
                    ..Dopri5Options::default()
                };
                let mut dp = Dopri5::new(y.len(), opts).unwrap();
                let stats = dp
                    .integrate(|_t, s, ds| plant.derivative(s, [0.0, 0.0], ds), 0.0, &mut y, 5.0)
                    .unwrap();
                let (t1, u1) = energy(&y);
                assert!(
                    relative_eq!(t1 + u1, e0, epsilon = 1e-8 * scale, max_relative = 0.0),
                    "n={n} g0={g0}: energy {e0} -> {}, scale {scale} ({stats:?})",
                    t1 + u1
                );
                assert_eq!((y[0], y[1]), (0.3, -0.2), "the base stays where it is");
            }
        }
    }
}

/// Small-amplitude period of a single compound pendulum: omega = sqrt(m g d / (I + m d^2)).
#[test]
fn single_pendulum_small_amplitude_frequency() {
    let link = PassiveLink {
        mass: 1.3,
        com: 0.4,
        inertia: 0.05,
        spacing: None,
    };
    let g0 = 9.81;
    let mut plant = ChainPlant::new(&[link], &[], g0).unwrap();
    let omega = (link.mass * g0 * link.com / (link.inertia + link.mass * link.com * link.com)).sqrt();
    let amp = 1e-4;
    // Hanging straight down is theta = -pi/2; start displaced and at rest.
    let mut y = vec![0.0, 0.0, -std::f64::consts::FRAC_PI_2 + amp, 0.0, 0.0, 0.0];
    let mut dp = Dopri5::new(
        6,
        Dopri5Options {
            rtol: 1e-12,
            atol: 1e-14,
            ..Dopri5Options::default()
        },
    )
    .unwrap();
    let period = 2.0 * std::f64::consts::PI / omega;
    let mut swing = |y: &mut [f64], t0: f64, t1: f64| {
        dp.integrate(|_t, s, ds| plant.derivative(s, [0.0, 0.0], ds), t0, y, t1)
            .unwrap()
    };
    // After a quarter period the pendulum passes the bottom; after a full one it is back.
    swing(&mut y, 0.0, 0.25 * period);
    assert_abs_diff_eq!(y[2] + std::f64::consts::FRAC_PI_2, 0.0, epsilon = 1e-9 * 1e3 * amp);
    assert_relative_eq!(y[5], -amp * omega, epsilon = 0.0, max_relative = 1e-6);
    swing(&mut y, 0.25 * period, period);
    assert_relative_eq!(
        y[2] + std::f64::consts::FRAC_PI_2,
        amp,
        epsilon = 0.0,
        max_relative = 1e-6
    );
}
