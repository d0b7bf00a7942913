//! The path/timing split against the minimal and the fully optimised plans (BENCHMARKS.md and
//! docs/planning.md, "Path, timing and optimised plans compared"): on the paper's two moves (its
//! four runs plan these two; the tracking runs start off the same plans) and three rods with
//! gravity, at the scenario's 10 s the minimal plan, the path plan on the straight CP_n segment
//! (the lowest-degree timing law, and with `[plan.optimize]` cost = "swing" on its timing law),
//! and the fully optimised plan of the same cost and `extra`; for each the swing ∫Σθ̇_i² dt, the
//! accel effort ∫|(ẍ0, ÿ0)|² dt, the peak |a|, the min ζ_i^(0), the time to resolve it, and T*
//! under accel ≤ 12 m/s² and base_speed ≤ 1 m/s with gravity, accel ≤ 50 m/s² without
//! (searched up to 60 s) (cost "accel" for the optimised searches).
//!
//! `cargo run --release -p runtime --example path_table`

use runtime::app::{resolve, PlanDuration, Resolved, Scenario};
use runtime::plan::{CostWeights, Limits, OptimizeSpec, PathShape};
use runtime::{FlatOutput, Generic};
use std::time::Instant;

const EXTRA: usize = 4;

/// One plan of the table: its label, its path, and `[plan.optimize]` at the fixed duration and
/// for the shortest search.
type Variant = (String, Option<PathShape>, Option<OptimizeSpec>, Option<OptimizeSpec>);

/// What the table reports of one resolved plan.
struct Row {
    swing: f64,
    effort: f64,
    peak_a: f64,
    min_zeta: f64,
}

/// Simpson's rule over 4000 intervals of the plan's flat map.
fn measure(r: &Resolved) -> Row {
    let sc = &r.scenario;
    let n = sc.n();
    let mut maps = Generic::new(&sc.robot).unwrap();
    let mut out = FlatOutput::new(n);
    let m = 4000;
    let h = r.duration() / m as f64;
    let (mut swing, mut effort, mut peak_a, mut min_zeta) = (0.0, 0.0, 0.0f64, f64::INFINITY);
    for k in 0..=m {
        r.plan.reference_at(&mut maps, k as f64 * h, &mut out).unwrap();
        let w = if k == 0 || k == m {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        } * h
            / 3.0;
        swing += w * out.qd[2..2 + n].iter().map(|v| v * v).sum::<f64>();
        effort += w * (out.base_acc[0].powi(2) + out.base_acc[1].powi(2));
        peak_a = peak_a.max(out.a[0].hypot(out.a[1]));
        min_zeta = out.lrap.iter().fold(min_zeta, |z, v| z.min(v.abs()));
    }
    Row {
        swing,
        effort,
        peak_a,
        min_zeta,
    }
}

/// The scenario's CP_n at the start and the goal.
fn ends(sc: &Scenario) -> Vec<[f64; 2]> {
    let mut maps = Generic::new(&sc.robot).unwrap();
    [&sc.start, &sc.goal]
        .iter()
        .map(|s| {
            let (x, y) = maps.state_to_flat(s).unwrap();
            [x[0], y[0]]
        })
        .collect()
}

fn timed(sc: &Scenario) -> (Result<Resolved, String>, f64) {
    let t0 = Instant::now();
    let r = resolve(sc).map_err(|e| e.to_string());
    (r, t0.elapsed().as_secs_f64())
}

fn main() {
    let n3 = include_str!("../../scenarios/paper-planning-gravity.toml")
        .replace("name = \"paper-planning-gravity\"", "name = \"three-rods-gravity\"")
        .replacen(
            "[[robot.passive]]\nrod = 1.0\n",
            "[[robot.passive]]\nrod = 1.0\n[[robot.passive]]\nrod = 1.0\n",
            1,
        )
        .replace(
            "[1.5707963267948966, 1.5707963267948966]",
            "[1.5707963267948966, 1.5707963267948966, 1.5707963267948966]",
        )
        .replace("[9.81, 0.0, 0.0, 0.0]", "[9.81, 0.0, 0.0, 0.0, 0.0, 0.0]");
    let moves = [
        (
            "paper planning gravity",
            include_str!("../../scenarios/paper-planning-gravity.toml").to_string(),
        ),
        (
            "paper planning no gravity",
            include_str!("../../scenarios/paper-planning-no-gravity.toml").to_string(),
        ),
        ("three rods gravity", n3),
    ];
    println!("| move | plan | swing ∫Σθ̇² dt (rad²/s) | accel effort ∫|(ẍ0,ÿ0)|² dt (m²/s³) | peak |a| (m/s²) | min ζ_i^(0) (m/s²) | resolve (s) | T* (s) | T* search (s) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, text) in moves {
        let base = Scenario::parse("s.toml", &text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let [a, b] = ends(&base)[..] else { unreachable!() };
        // a line where the states allow it (rest with gravity); the no-gravity states start
        // CP_n accelerating along e_n, which no line follows: the two-point curve instead
        let line = if base.robot.g0() > 0.0 {
            (PathShape::Line, "line")
        } else {
            (PathShape::Through(vec![a, b]), "two-point curve")
        };
        // the no-gravity move's boundary states fix CP_n's acceleration (zeta e_n), so its base
        // travels further the longer the plan: no duration meets a speed bound, and the search
        // bounds |a| alone (its minimal plan peaks at 44 m/s^2 over 10 s)
        let limits = if base.robot.g0() > 0.0 {
            Limits {
                accel: Some(12.0),
                base_speed: Some(1.0),
                ..Limits::default()
            }
        } else {
            Limits {
                accel: Some(50.0),
                ..Limits::default()
            }
        };
        let swing = OptimizeSpec::new(CostWeights::named("swing").unwrap(), EXTRA);
        let accel = OptimizeSpec::new(CostWeights::named("accel").unwrap(), EXTRA);
        let variants: [Variant; 4] = [
            ("minimal".into(), None, None, None),
            (
                format!("{}, lowest-degree law", line.1),
                Some(line.0.clone()),
                None,
                None,
            ),
            (
                format!("{}, timing law swing, extra {EXTRA}", line.1),
                Some(line.0.clone()),
                Some(swing),
                Some(accel),
            ),
            (
                format!("optimised swing, extra {EXTRA}"),
                None,
                Some(swing),
                Some(accel),
            ),
        ];
        for (label, path, at_t, for_shortest) in variants {
            let sc = Scenario {
                path: path.clone(),
                optimize: at_t,
                ..base.clone()
            };
            let (r, secs) = timed(&sc);
            let fixed = match r {
                Ok(r) => {
                    let m = measure(&r);
                    format!(
                        "{:.6e} | {:.6e} | {:.4} | {:.4} | {secs:.3}",
                        m.swing, m.effort, m.peak_a, m.min_zeta
                    )
                }
                Err(e) => format!("fails: {e} | | | | {secs:.3}"),
            };
            let sc = Scenario {
                path,
                optimize: for_shortest,
                duration: PlanDuration::Shortest { max: 60.0 },
                plan_limits: limits,
                ..base.clone()
            };
            let (r, secs) = timed(&sc);
            let t_star = match r {
                Ok(r) => format!("{:.4}", r.duration()),
                Err(e) => format!("fails: {}", e.chars().take(160).collect::<String>()),
            };
            println!("| {name} | {label} | {fixed} | {t_star} | {secs:.3} |");
        }
    }
}
