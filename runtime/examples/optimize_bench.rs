//! The plan optimiser's measured figures (BENCHMARKS.md, "Optimised plans"): cost ratios and
//! solve times for extra = 2, 4, 8 at n = 2, 3, 4; the time-optimal search; the gradient routes
//! (dual per coefficient, dual per jet entry, central differences); SLSQP against COBYLA on the
//! same problems; xynr on python-control's problems; and the family's conditioning against
//! extra. Times are wall clock and this thread's CPU time (the figure that survives a shared
//! machine). Run with
//! `cargo run --release -p runtime --example optimize_bench`.

use nalgebra::DMatrix;
use num_dual::Dual64;
use runtime::model::{Base, BaseKind, Elbow, Layout};
use runtime::plan::internals::{
    choose_quadrature, cost_and_gradient, cost_and_gradient_by_jet, cost_and_gradient_with, Family, Measure, NodeJets,
    Quadrature,
};
use runtime::plan::{
    shortest_duration, CostWeights, LimitCheck, Limits, OptimizeSpec, Optimized, Optimizer, Plan, Usage, MAX_EXTRA,
};
use runtime::{Generic, PassiveLink, Robot};
use std::time::Instant;

const UP: f64 = std::f64::consts::FRAC_PI_2;

fn rest(n: usize, base: [f64; 2], theta: &[f64], zeta0: f64) -> Vec<f64> {
    let mut s = vec![0.0; 4 * n + 4];
    (s[0], s[1]) = (base[0], base[1]);
    s[2..2 + n].copy_from_slice(theta);
    s[Layout::new(n).zeta_at(0)] = zeta0;
    s
}

struct Case {
    name: &'static str,
    robot: Robot,
    start: Vec<f64>,
    goal: Vec<f64>,
}

impl Case {
    fn minimal(&self, maps: &mut Generic) -> Plan {
        Plan::new(maps, &self.start, &self.goal, 10.0).unwrap()
    }
}

/// n rods of 1 m with gravity, upright, 1 m sideways (python-control's "gravity-n3" at n = 3).
fn rods(n: usize) -> Case {
    let names = ["", "", "", "three rods, gravity", "four rods, gravity"];
    Case {
        name: names[n],
        robot: Robot::new(vec![PassiveLink::rod(1.0, 1.0); n], 9.81).unwrap(),
        start: rest(n, [1.0, 1.0], &vec![UP; n], 9.81),
        goal: rest(n, [2.0, 1.0], &vec![UP; n], 9.81),
    }
}

fn gravity() -> Case {
    Case {
        name: "paper-planning-gravity",
        robot: Robot::paper(9.81),
        start: rest(2, [1.0, 1.0], &[UP, UP], 9.81),
        goal: rest(2, [2.0, 1.0], &[UP, UP], 9.81),
    }
}

fn no_gravity() -> Case {
    let q8 = std::f64::consts::FRAC_PI_8;
    Case {
        name: "paper-planning-no-gravity",
        robot: Robot::paper(0.0),
        start: rest(2, [1.0, 1.0], &[0.0, q8], 0.1),
        goal: rest(2, [1.0, 2.0], &[0.0, 2.0 * q8], 0.1),
    }
}

fn base() -> Base {
    Base::new(BaseKind::RR {
        a1: 3.5,
        a2: 2.5,
        elbow: Elbow::Right,
    })
    .unwrap()
}

/// CPU time of this thread (s), from clock_gettime(CLOCK_THREAD_CPUTIME_ID).
fn cpu() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through the valid pointer it is given.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// (wall ms, CPU ms) of the run with the median CPU time among `reps`, and its result.
fn timed<R>(reps: usize, mut f: impl FnMut() -> R) -> (f64, f64, R) {
    let mut runs: Vec<(f64, f64, R)> = (0..reps)
        .map(|_| {
            let (w, c) = (Instant::now(), cpu());
            let r = f();
            (w.elapsed().as_secs_f64() * 1e3, (cpu() - c) * 1e3, r)
        })
        .collect();
    runs.sort_by(|a, b| a.1.total_cmp(&b.1));
    runs.swap_remove(reps / 2)
}

fn solve(case: &Case, maps: &mut Generic, minimal: &Plan, limits: &Limits, spec: &OptimizeSpec) -> Optimized {
    Optimizer::new(&case.robot, &base(), limits, spec, &mut |_| {})
        .optimize(maps, minimal)
        .unwrap()
}

/// Worst usage of every limit along a plan, by the continuous check (usage > 1 is a violation);
/// a check that errs (a violation) is rescored on 20 001 samples to report how far.
fn worst_usage(case: &Case, maps: &mut Generic, plan: &Plan, limits: &Limits) -> Option<Usage> {
    let b = base();
    let mut check = LimitCheck::new(&case.robot, &b, limits).unwrap();
    match check.check(plan, maps) {
        Ok(u) => u.first().cloned(),
        Err(_) => {
            let mut worst: Option<Usage> = None;
            for i in 0..=20_000 {
                let t = plan.duration() * i as f64 / 20_000.0;
                let (u, v) = check.usage_at_time(plan, maps, t).unwrap();
                for (k, c) in check.channels().iter().enumerate() {
                    if worst.as_ref().map_or(true, |w| u[k] > w.usage) {
                        worst = Some(Usage {
                            channel: c.clone(),
                            usage: u[k],
                            time: t,
                            value: v[k],
                        });
                    }
                }
            }
            worst
        }
    }
}

fn cost_tables() {
    let accel = CostWeights::named("accel").unwrap();
    println!("## Cost ratio (accel), no [plan.limits] (the default singularity margin only), T = 10 s\n");
    println!(
        "| case | n | extra | optimised / minimal cost | evaluations | cost nodes | solve wall (ms) | solve CPU (ms) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for case in [gravity(), no_gravity(), rods(3), rods(4)] {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = case.minimal(&mut maps);
        for extra in [2, 4, 8] {
            let spec = OptimizeSpec::new(accel, extra);
            let (wall, cpu, o) = timed(3, || solve(&case, &mut maps, &minimal, &Limits::default(), &spec));
            println!(
                "| {} | {} | {extra} | {:.4} | {} | {} | {wall:.1} | {cpu:.1} |",
                case.name,
                case.robot.n(),
                o.stats.ratio,
                o.stats.evaluations,
                o.stats.quadrature_points
            );
        }
    }

    println!("\n## Other costs, extra = 4, paper-planning-gravity\n");
    println!("| cost | optimised / minimal | evaluations | solve CPU (ms) |");
    println!("|---|---|---|---|");
    let case = gravity();
    let mut maps = Generic::new(&case.robot).unwrap();
    let minimal = case.minimal(&mut maps);
    for cost in ["force", "swing"] {
        let spec = OptimizeSpec::new(CostWeights::named(cost).unwrap(), 4);
        let (_, cpu, o) = timed(3, || solve(&case, &mut maps, &minimal, &Limits::default(), &spec));
        println!("| {cost} | {:.4} | {} | {cpu:.1} |", o.stats.ratio, o.stats.evaluations);
    }
}

fn time_optimal() {
    println!(
        "\n## Time-optimal (paper gravity robot, 1 m sideways; accel 12, base_speed 1, force 40, zeta_margin 5; cost accel)\n"
    );
    println!("| extra | minimal T* (s) | optimised T* (s) | reduction | durations tried | search wall (s) | search CPU (s) |");
    println!("|---|---|---|---|---|---|---|");
    let case = gravity();
    let mut maps = Generic::new(&case.robot).unwrap();
    let limits = Limits {
        accel: Some(12.0),
        base_speed: Some(1.0),
        force: Some(40.0),
        zeta_margin: Some(5.0),
        ..Limits::default()
    };
    let b = base();
    let mut check = LimitCheck::new(&case.robot, &b, &limits).unwrap();
    let minimal = shortest_duration(&mut maps, &mut check, &case.start, &case.goal, &[], 30.0).unwrap();
    for extra in [2, 4, 8] {
        let spec = OptimizeSpec::new(CostWeights::named("accel").unwrap(), extra);
        let (wall, cpu, s) = timed(1, || {
            Optimizer::new(&case.robot, &b, &limits, &spec, &mut |_| {})
                .shortest(&mut maps, &case.start, &case.goal, &[], minimal.duration)
                .unwrap()
                .1
        });
        println!(
            "| {extra} | {:.4} | {:.4} | {:.1} % | {} | {:.2} | {:.2} |",
            minimal.duration,
            s.duration,
            100.0 * (1.0 - s.duration / minimal.duration),
            s.tried,
            wall * 1e-3,
            cpu * 1e-3
        );
    }
}

/// The slow cases the optimiser is timed on: the time-optimal search on the gravity move under
/// accel ≤ 10.3 and zeta_margin = 5 (extra = 4 and 8) beside the minimal plan's own shortest
/// search in the same run, with how many solves ended RoundoffLimited; the swing cost without a
/// margin; the no-gravity move at extra = 8; and six rods without gravity.
fn slow_cases() {
    println!("\n## Slow cases (CPU s of this thread; the time-optimal rows beside the minimal plan's shortest search in the same run)\n");
    let case = gravity();
    let mut maps = Generic::new(&case.robot).unwrap();
    let limits = Limits {
        accel: Some(10.3),
        zeta_margin: Some(5.0),
        ..Limits::default()
    };
    let b = base();
    let mut check = LimitCheck::new(&case.robot, &b, &limits).unwrap();
    let (_, minimal_cpu, minimal) = timed(3, || {
        shortest_duration(&mut maps, &mut check, &case.start, &case.goal, &[], 30.0).unwrap()
    });
    let minimal_cpu = minimal_cpu * 1e-3;
    println!(
        "minimal plan's shortest search: T* = {:.6} s, CPU {minimal_cpu:.3} s\n",
        minimal.duration
    );
    println!("| extra | optimised T* (s) | vs 2.618 s | durations tried | solves | RoundoffLimited | search CPU (s) | / minimal search |");
    println!("|---|---|---|---|---|---|---|---|");
    for extra in [4, 8] {
        let spec = OptimizeSpec::new(CostWeights::named("accel").unwrap(), extra);
        let (_, cpu, (s, statuses)) = timed(1, || {
            let mut quiet = |_: &_| {};
            let mut opt = Optimizer::new(&case.robot, &b, &limits, &spec, &mut quiet);
            let s = opt
                .shortest(&mut maps, &case.start, &case.goal, &[], minimal.duration)
                .unwrap()
                .1;
            (s, opt.solve_statuses().to_vec())
        });
        let cpu = cpu * 1e-3;
        println!(
            "| {extra} | {:.6} | {:+.2} % | {} | {} | {} | {cpu:.2} | {:.1} × |",
            s.duration,
            100.0 * (s.duration / 2.618 - 1.0),
            s.tried,
            statuses.len(),
            statuses.iter().filter(|s| *s == "RoundoffLimited").count(),
            cpu / minimal_cpu
        );
    }
    println!("\n| case | cost | extra | optimised / minimal | evaluations | rounds | cost nodes | constraint points | solve CPU (s) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let swing = OptimizeSpec::new(CostWeights::named("swing").unwrap(), 4);
    let accel8 = OptimizeSpec::new(CostWeights::named("accel").unwrap(), 8);
    let accel4 = OptimizeSpec::new(CostWeights::named("accel").unwrap(), 4);
    for (case, spec, cost) in [
        (gravity(), swing, "swing"),
        (no_gravity(), accel8, "accel"),
        (six_rods_no_gravity(), accel4, "accel"),
    ] {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = case.minimal(&mut maps);
        let (_, cpu, o) = timed(1, || solve(&case, &mut maps, &minimal, &Limits::default(), &spec));
        println!(
            "| {} | {cost} | {} | {:.8} | {} | {} | {} | {} | {:.3} |",
            case.name,
            spec.extra,
            o.stats.ratio,
            o.stats.evaluations,
            o.stats.rounds,
            o.stats.quadrature_points,
            o.stats.constraint_points,
            cpu * 1e-3
        );
    }
}

/// Cost solves of `cases` (case, spec, cost name), each repeated `reps` times (median CPU), with
/// the optimum's cost under one fine rule common to every build (2048 subintervals of 8 points,
/// so the figure does not depend on the rule the solve chose) to 10 digits, and the continuous
/// check of the returned plan: the before/after comparison of the cost side of the optimiser.
fn cost_solves(title: &str, reps: usize, cases: Vec<(Case, OptimizeSpec, &str)>) {
    println!("\n## {title} (CPU s of this thread, median of {reps}; cost of the optimum on 16384 nodes)\n");
    println!("| case | cost | extra | optimised / minimal | cost on 16384 nodes | evaluations | cost nodes | constraint points | continuous check | solve CPU (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (case, spec, cost) in cases {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = case.minimal(&mut maps);
        let (_, cpu, o) = timed(reps, || solve(&case, &mut maps, &minimal, &Limits::default(), &spec));
        let family = Family::new(&minimal, spec.extra).unwrap();
        let fine = Quadrature::new(minimal.duration(), 2048, 8);
        let (j, _) = cost_and_gradient_with(&case.robot, &family, spec.cost, &o.coefficients, &fine).unwrap();
        let checked = match o.plan.check_feasible(&mut maps) {
            Ok(_) => "passes".to_string(),
            Err(e) => format!("FAILS: {e}"),
        };
        println!(
            "| {} | {cost} | {} | {:.10} | {j:.10e} | {} | {} | {} | {checked} | {:.3} |",
            case.name,
            spec.extra,
            o.stats.ratio,
            o.stats.evaluations,
            o.stats.quadrature_points,
            o.stats.constraint_points,
            cpu * 1e-3
        );
    }
}

/// The three slow cost solves: the swing cost without a margin, the no-gravity move at
/// extra = 8 and six rods without gravity.
fn slow_cost_cases() -> Vec<(Case, OptimizeSpec, &'static str)> {
    let spec = |cost: &str, extra| OptimizeSpec::new(CostWeights::named(cost).unwrap(), extra);
    vec![
        (gravity(), spec("swing", 4), "swing"),
        (no_gravity(), spec("accel", 8), "accel"),
        (six_rods_no_gravity(), spec("accel", 4), "accel"),
    ]
}

/// Every solve of the cost tables ([`cost_tables`]: accel at extra = 2, 4, 8 on four cases,
/// force and swing on the gravity move), for the cost comparison.
fn cost_table_cases() -> Vec<(Case, OptimizeSpec, &'static str)> {
    let mut v = Vec::new();
    for make in [gravity as fn() -> Case, no_gravity, || rods(3), || rods(4)] {
        for extra in [2, 4, 8] {
            v.push((
                make(),
                OptimizeSpec::new(CostWeights::named("accel").unwrap(), extra),
                "accel",
            ));
        }
    }
    for cost in ["force", "swing"] {
        v.push((gravity(), OptimizeSpec::new(CostWeights::named(cost).unwrap(), 4), cost));
    }
    v
}

/// Six rods of 1 m without gravity, fanned out (θ_i = i π/16) and moved 1 m along y with
/// ζ_i^(0) = 0.1 at rest, as the paper's no-gravity move.
fn six_rods_no_gravity() -> Case {
    let n = 6;
    let fan: Vec<f64> = (0..n).map(|i| i as f64 * std::f64::consts::PI / 16.0).collect();
    Case {
        name: "six rods, no gravity",
        robot: Robot::new(vec![PassiveLink::rod(1.0, 1.0); n], 0.0).unwrap(),
        start: rest(n, [1.0, 1.0], &fan, 0.1),
        goal: rest(n, [1.0, 2.0], &fan, 0.1),
    }
}

/// ∫ |(ẍ0, ÿ0)|² dt at nodes whose jets are already computed (the central-difference route).
fn accel_cost(measure: &mut Measure, nodes: &[NodeJets], w: &[f64], c: &[f64]) -> f64 {
    let mut zeta = vec![0.0; measure.n()];
    nodes
        .iter()
        .zip(w)
        .map(|(node, w)| {
            let a = measure.real(node, c, &mut zeta).unwrap().base_acc;
            w * (a[0] * a[0] + a[1] * a[1])
        })
        .sum()
}

fn gradient_routes() {
    let accel = CostWeights::named("accel").unwrap();
    println!("\n## Gradient routes (accel cost + gradient, 128 quadrature nodes, extra = 4, 8 free coefficients; µs of CPU per call, median of 21)\n");
    println!("| case | n | dual, per free coefficient (8 passes) | dual, per jet entry (2(2n+3) passes) | of which the node jets | central differences (17 real passes, node jets reused) | largest difference, central vs dual (relative) |");
    println!("|---|---|---|---|---|---|---|");
    for case in [gravity(), rods(3), rods(4)] {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = case.minimal(&mut maps);
        let family = Family::new(&minimal, 4).unwrap();
        let c = vec![0.01; family.dim()];
        let (_, a, (_, g)) = timed(21, || cost_and_gradient(&case.robot, &family, accel, &c).unwrap());
        let (_, b, _) = timed(21, || {
            cost_and_gradient_by_jet(&case.robot, &family, accel, &c).unwrap()
        });
        // and the node jets alone, which both dual routes compute per call
        let quad = Quadrature::default_for(10.0);
        let (_, jets, _) = timed(21, || quad.nodes.iter().map(|&t| family.jets_at(t)).collect::<Vec<_>>());
        let nodes: Vec<NodeJets> = quad.nodes.iter().map(|&t| family.jets_at(t)).collect();
        let mut measure = Measure::new(&case.robot, minimal.sigma());
        let h = 1e-5;
        let (_, fd, fd_grad) = timed(21, || {
            let j0 = accel_cost(&mut measure, &nodes, &quad.weights, &c);
            let grad: Vec<f64> = (0..c.len())
                .map(|d| {
                    let (mut up, mut dn) = (c.clone(), c.clone());
                    up[d] += h;
                    dn[d] -= h;
                    let f = |x: &[f64], m: &mut Measure| accel_cost(m, &nodes, &quad.weights, x);
                    (f(&up, &mut measure) - f(&dn, &mut measure)) / (2.0 * h)
                })
                .collect();
            (j0, grad)
        });
        let scale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = g.iter().zip(&fd_grad.1).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
        println!(
            "| {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {diff:.1e} |",
            case.name,
            case.robot.n(),
            a * 1e3,
            b * 1e3,
            jets * 1e3,
            fd * 1e3
        );
    }
}

/// COBYLA (derivative-free, the `cobyla` crate) on the problem SLSQP solves: the same scaled
/// cost on the same quadrature, the same bounds at the same nodes as g(c) ≥ 0.
fn cobyla_solve(case: &Case, minimal: &Plan, weights: CostWeights, zeta_margin: Option<f64>) -> (Vec<f64>, usize) {
    let family = Family::new(minimal, 4).unwrap();
    let dim = family.dim();
    let zero = vec![0.0; dim];
    let (quad, _) = choose_quadrature(&case.robot, &family, weights, &zero).unwrap();
    let nodes: Vec<NodeJets> = quad.nodes.iter().map(|&t| family.jets_at(t)).collect();
    let n = case.robot.n();
    let measure = std::cell::RefCell::new(Measure::new(&case.robot, minimal.sigma()));
    // the cost and every ζ at every node for coefficients x
    let eval = |x: &[f64]| -> Option<(f64, Vec<f64>)> {
        let mut m = measure.borrow_mut();
        let (mut j, mut zs) = (0.0, Vec::with_capacity(nodes.len() * n));
        let mut zeta = vec![0.0; n];
        for (node, w) in nodes.iter().zip(&quad.weights) {
            let q = m.real(node, x, &mut zeta).ok()?;
            let a = q.base_acc;
            let f = q.force;
            j += w
                * (weights.accel * (a[0] * a[0] + a[1] * a[1])
                    + weights.force * (f[0] * f[0] + f[1] * f[1])
                    + weights.swing * q.swing);
            zs.extend_from_slice(&zeta);
        }
        Some((j, zs))
    };
    let j0 = eval(&zero).unwrap().0;
    let zmin = eval(&zero).unwrap().1.iter().fold(f64::INFINITY, |m, z| m.min(z.abs()));
    let bound = zeta_margin.unwrap_or(0.1 * zmin);
    let cache = std::cell::RefCell::new((Vec::<f64>::new(), None::<(f64, Vec<f64>)>));
    let evals = std::cell::Cell::new(0usize);
    let get = |x: &[f64]| {
        let mut c = cache.borrow_mut();
        if c.0.as_slice() != x {
            evals.set(evals.get() + 1);
            *c = (x.to_vec(), eval(x));
        }
        c.1.clone()
    };
    let f = |x: &[f64], _: &mut ()| get(x).map_or(1e30, |r| r.0 / j0);
    let cons: Vec<_> = (0..nodes.len() * n)
        .map(|k| {
            let get = &get;
            move |x: &[f64], _: &mut ()| get(x).map_or(-1.0, |r| r.1[k] * r.1[k] / (bound * bound) - (1.0 + 1e-6))
        })
        .collect();
    let tol = cobyla::StopTols {
        ftol_rel: 1e-10,
        ..Default::default()
    };
    let r = cobyla::minimize(
        f,
        &zero,
        &vec![(-1e4, 1e4); dim],
        &cons,
        (),
        20_000,
        cobyla::RhoBeg::All(0.05),
        Some(tol),
    );
    let x = match r {
        Ok((_, x, _)) | Err((_, x, _)) => x,
    };
    (x, evals.get())
}

fn solvers() {
    println!("\n## Solvers on the same problems (extra = 4, 8 free coefficients; cost on the chosen quadrature, the ζ bounds at its nodes)\n");
    println!("| case | cost | limits | SLSQP ratio | SLSQP evaluations | SLSQP CPU (ms) | SLSQP worst limit use (continuous) | COBYLA ratio | COBYLA evaluations | COBYLA CPU (ms) | COBYLA worst limit use (continuous) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let rows: Vec<(Case, &str, Option<f64>)> = vec![
        (gravity(), "accel", None),
        (no_gravity(), "accel", None),
        (rods(3), "accel", None),
        (gravity(), "swing", Some(5.0)),
    ];
    for (case, cost, zeta) in rows {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = case.minimal(&mut maps);
        let weights = CostWeights::named(cost).unwrap();
        let limits = Limits {
            zeta_margin: zeta,
            ..Limits::default()
        };
        let spec = OptimizeSpec::new(weights, 4);
        let (_, s_cpu, o) = timed(1, || solve(&case, &mut maps, &minimal, &limits, &spec));
        let s_use = worst_usage(&case, &mut maps, &o.plan, &limits);
        let (_, c_cpu, (x, evals)) = timed(1, || cobyla_solve(&case, &minimal, weights, zeta));
        let family = Family::new(&minimal, 4).unwrap();
        let plan = family.plan(&x).unwrap();
        let j = cost_and_gradient_with_rule(&case, &family, weights, &x);
        let j0 = cost_and_gradient_with_rule(&case, &family, weights, &vec![0.0; x.len()]);
        let limits_text = zeta.map_or("–".to_string(), |z| format!("zeta_margin = {z}"));
        let c_use = worst_usage(&case, &mut maps, &plan, &limits).map_or("–".into(), |u| format!("{:.6}", u.usage));
        let s_use_text = s_use.map_or("–".into(), |u| format!("{:.6}", u.usage));
        println!(
            "| {} | {cost} | {limits_text} | {:.4} | {} | {s_cpu:.0} | {s_use_text} | {:.4} | {evals} | {c_cpu:.0} | {c_use} |",
            case.name,
            o.stats.ratio,
            o.stats.evaluations,
            j / j0
        );
    }
}

/// The cost on the rule the optimiser chooses for the minimal plan.
fn cost_and_gradient_with_rule(case: &Case, family: &Family, weights: CostWeights, c: &[f64]) -> f64 {
    let (quad, _) = choose_quadrature(&case.robot, family, weights, &vec![0.0; c.len()]).unwrap();
    cost_and_gradient_with(&case.robot, family, weights, c, &quad)
        .unwrap()
        .0
}

fn python_control() {
    println!(
        "\n## xynr on python-control's problems (pc_compare.py: gravity robot, 1 m sideways in 10 s, extra = 4)\n"
    );
    println!("| problem | cost | limits | xynr cost / minimal | worst limit use (continuous check) | xynr wall (ms) | xynr CPU (ms) | boundary error |");
    println!("|---|---|---|---|---|---|---|---|");
    for (case, cost, zeta) in [
        (gravity(), "accel", None),
        (gravity(), "swing", Some(5.0)),
        (rods(3), "accel", None),
    ] {
        let mut maps = Generic::new(&case.robot).unwrap();
        let minimal = case.minimal(&mut maps);
        let limits = Limits {
            zeta_margin: zeta,
            ..Limits::default()
        };
        let spec = OptimizeSpec::new(CostWeights::named(cost).unwrap(), 4);
        let (wall, cpu, o) = timed(3, || solve(&case, &mut maps, &minimal, &limits, &spec));
        let u = worst_usage(&case, &mut maps, &o.plan, &limits);
        // boundary error: the jets of orders 0..2n+1 at both ends against the minimal plan's
        let k = 2 * case.robot.n() + 3;
        let mut err = 0.0f64;
        for t in [0.0, 10.0] {
            let (mut a, mut b, mut c, mut d) = (vec![0.0; k], vec![0.0; k], vec![0.0; k], vec![0.0; k]);
            minimal.jet_at(t, &mut a, &mut b);
            o.plan.jet_at(t, &mut c, &mut d);
            for j in 0..k - 1 {
                err = err.max((a[j] - c[j]).abs()).max((b[j] - d[j]).abs());
            }
        }
        let use_text = u.map_or("–".into(), |u| {
            format!("{:.6} ({} at t = {:.3} s)", u.usage, u.channel.quantity, u.time)
        });
        println!(
            "| {} | {cost} | {} | {:.4} | {use_text} | {wall:.1} | {cpu:.1} | {err:.1e} |",
            case.name,
            zeta.map_or("–".to_string(), |z| format!("zeta_margin = {z}")),
            o.stats.ratio
        );
    }
}

/// The 2-norm condition number of a symmetric positive semi-definite matrix.
fn cond(m: DMatrix<f64>) -> f64 {
    let e = m.symmetric_eigen().eigenvalues;
    let (lo, hi) = e
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    hi / lo
}

fn conditioning() {
    println!("\n## Conditioning against extra (paper-planning-gravity, T = 10 s)\n");
    println!("| extra | degree | cond Gram (positions) | cond Gauss–Newton (accel) | boundary error, random c in [-1, 1] | accel ratio | evaluations | solve CPU (ms) |");
    println!("|---|---|---|---|---|---|---|---|");
    let case = gravity();
    let mut maps = Generic::new(&case.robot).unwrap();
    let minimal = case.minimal(&mut maps);
    let quad = Quadrature::new(10.0, 64, 8);
    let mut measure = Measure::new(&case.robot, minimal.sigma());
    let k = 2 * case.robot.n() + 3;
    for extra in 1..=16 {
        let family = Family::new(&minimal, extra).unwrap();
        let nodes: Vec<NodeJets> = quad.nodes.iter().map(|&t| family.jets_at(t)).collect();
        // Gram matrix of the directions (one axis) and the accel cost's Gauss–Newton matrix
        let mut gram = DMatrix::<f64>::zeros(extra, extra);
        let mut gn = DMatrix::<f64>::zeros(2 * extra, 2 * extra);
        let zero = vec![0.0; 2 * extra];
        let mut zeta = vec![Dual64::from(0.0); case.robot.n()];
        for (node, &w) in nodes.iter().zip(&quad.weights) {
            let p = DMatrix::from_fn(extra, 1, |i, _| node.dirs[i][0]);
            gram += &p * p.transpose() * w;
            let a = DMatrix::from_fn(2, 2 * extra, |r, d| {
                measure.along(node, &zero, d, &mut zeta).unwrap().base_acc[r].eps
            });
            gn += a.transpose() * &a * w;
        }
        // a random unit-size member keeps the boundary jets (orders 0..2n+1)
        let c: Vec<f64> = (0..2 * extra).map(|i| ((i * 7919 % 13) as f64 / 6.0) - 1.0).collect();
        let plan = family.plan(&c).unwrap();
        let mut err = 0.0f64;
        for t in [0.0, 10.0] {
            let (mut a, mut b, mut x, mut y) = (vec![0.0; k], vec![0.0; k], vec![0.0; k], vec![0.0; k]);
            minimal.jet_at(t, &mut a, &mut b);
            plan.jet_at(t, &mut x, &mut y);
            for j in 0..k - 1 {
                err = err.max((a[j] - x[j]).abs() / a[j].abs().max(1.0));
                err = err.max((b[j] - y[j]).abs() / b[j].abs().max(1.0));
            }
        }
        let solved = if extra <= MAX_EXTRA {
            let spec = OptimizeSpec::new(CostWeights::named("accel").unwrap(), extra);
            let (_, cpu, o) = timed(1, || solve(&case, &mut maps, &minimal, &Limits::default(), &spec));
            format!("{:.4} | {} | {cpu:.0}", o.stats.ratio, o.stats.evaluations)
        } else {
            "– | – | – (above MAX_EXTRA)".into()
        };
        println!(
            "| {extra} | {} | {:.2e} | {:.2e} | {err:.1e} | {solved} |",
            family.minimal().degree() + extra,
            cond(gram),
            cond(gn)
        );
    }
}

fn main() {
    let which: Vec<String> = std::env::args().skip(1).collect();
    let run = |name: &str| which.is_empty() || which.iter().any(|w| w == name);
    if run("cost") {
        cost_tables();
    }
    if run("time") {
        time_optimal();
    }
    if run("slow") {
        slow_cases();
    }
    if which.iter().any(|w| w == "slowcost") {
        cost_solves("Slow cost solves", 3, slow_cost_cases());
    }
    if which.iter().any(|w| w == "costcheck") {
        cost_solves("Every cost table solve", 1, cost_table_cases());
    }
    if run("gradient") {
        gradient_routes();
    }
    if run("solvers") {
        solvers();
    }
    if run("pc") {
        python_control();
    }
    if run("conditioning") {
        conditioning();
    }
}
