//! How much rounding noise the tracking law's input u carries on the nominal motion, for
//! n = 2..12: `cargo run --release -p runtime --example tracking_noise`.
//!
//! The twelve-rods robot of `scenarios/twelve-rods-gravity.toml` (rods of 0.3 m, gravity, links aligned, a 0.3 m move in 10 s, poles at
//! −2) for every n. At each of 41 times the state is the plan's nominal state (the flat map of the
//! plan), so in exact arithmetic the reverse map returns the planned CP jet and u equals the
//! planned u_ref = CP^(2n+2). The printed |u − u_ref| is therefore the rounding of the reverse map
//! (state → CP jet) amplified by the gains w_j of the tracking law u = u_ref + Σ w_j (CP_ref^(j) −
//! CP^(j)): no integrator is involved, so it is a floor that no step size or tolerance can go below.
//! The last column moves the nominal state's θ_1 by one unit in its last place (2.2e-16 rad near
//! π/2) and prints the change of u: how well a state stored in f64 determines u at all. The
//! last column is the rounding floor `xynr check` prints: how far one ulp of one state component
//! moves CP_n in the exact closed loop, which is what decides whether a run can hold its plan
//! (BENCHMARKS.md, "Large n").
use runtime::maps::{select, Impl};
use runtime::maps::{FlatOutput, TrackStep};
use runtime::plan::Plan;
use runtime::sim::gains_from_poles;
use runtime::{Generic, PassiveLink, Robot};

fn rest(n: usize) -> [Vec<f64>; 2] {
    let state = |x0: f64| {
        let mut s = vec![0.0; 4 * n + 4];
        (s[0], s[1]) = (x0, 1.0);
        s[2..2 + n].iter_mut().for_each(|v| *v = std::f64::consts::FRAC_PI_2);
        s[2 * n + 4] = 9.81;
        s
    };
    [state(1.0), state(1.3)]
}

fn main() -> runtime::Result<()> {
    println!("| n | impl | largest gain w_j | max |u_ref| (m/s^(2n+2)) | max |u − u_ref| | relative | max |Δu| for θ_1 ± 1 ulp, relative | rounding floor (m) |");
    println!("|---|---|---|---|---|---|---|---|");
    for n in 2..=12usize {
        // a uniform rod of 0.3 m: centre of mass at 0.15 m, inertia m·L²/12 about it
        let links = (0..n)
            .map(|_| PassiveLink {
                mass: 1.0,
                com: 0.15,
                inertia: 0.09 / 12.0,
                spacing: None,
            })
            .collect();
        let robot = Robot::new(links, 9.81)?;
        let [start, goal] = rest(n);
        let plan = Plan::new(&mut Generic::new(&robot)?, &start, &goal, 10.0)?;
        let k = 2 * n + 2;
        let gains = gains_from_poles(&[-2.0], k)?;
        let w_max = gains.iter().fold(0.0f64, |m, w| m.max(w.abs()));
        let floor = runtime::sim::ulp_amplification(&robot, &plan, &[-2.0])?.deviation;
        let imps: &[(Impl, &str)] = if n <= 6 {
            &[(Impl::Generated, "generated"), (Impl::Generic, "generic")]
        } else {
            &[(Impl::Generic, "generic")]
        };
        for &(imp, name) in imps {
            let mut maps = select(&robot, imp)?;
            let (mut out, mut step) = (FlatOutput::new(n), TrackStep::new(n));
            let (mut rx, mut ry) = (vec![0.0; k + 1], vec![0.0; k + 1]);
            let mut y = vec![0.0; 4 * n + 4];
            let (mut u_ref, mut noise, mut ulp) = (0.0f64, 0.0f64, 0.0f64);
            for i in 0..=40 {
                let t = 0.5 + 9.0 * i as f64 / 40.0;
                plan.reference_at(&mut *maps, t, &mut out)?;
                y[..n + 2].copy_from_slice(&out.q);
                y[n + 2..2 * n + 4].copy_from_slice(&out.qd);
                y[2 * n + 4..].copy_from_slice(&out.zeta[..2 * n]);
                plan.jet_at(t, &mut rx, &mut ry);
                maps.track_step_into(&y, [&rx, &ry], &gains, &mut step)?;
                u_ref = u_ref.max(rx[k].hypot(ry[k]));
                noise = noise.max((step.u[0] - rx[k]).hypot(step.u[1] - ry[k]));
                let u0 = step.u;
                y[2] = f64::from_bits(y[2].to_bits() + 1);
                maps.track_step_into(&y, [&rx, &ry], &gains, &mut step)?;
                ulp = ulp.max((step.u[0] - u0[0]).hypot(step.u[1] - u0[1]));
            }
            println!(
                "| {n} | {name} | {w_max:.2e} | {u_ref:.3e} | {noise:.3e} | {:.1e} | {:.1e} | {floor:.1e} |",
                noise / u_ref,
                ulp / u_ref
            );
        }
    }
    Ok(())
}
