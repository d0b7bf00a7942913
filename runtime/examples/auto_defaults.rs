//! What `track.poles = "auto"` and `sim.cp_tol = "auto"` choose, and how the runs end under them:
//! the rods of `scenarios/twelve-rods-gravity.toml` for n = 2..8 and 12 with no `[track]`, the
//! fast explicit poles the README names (n = 3 at −20, n = 4 and 5 at −10), and the paper's four
//! scenarios, whose poles are explicit and whose cp_tol must stay off (docs/defaults.md).
//! `cargo run --release -p runtime --example auto_defaults -- [N ...]` runs only those rod counts.

use runtime::app::paper::SCENARIOS;
use runtime::app::resolve;
use runtime::app::run;
use runtime::app::Scenario;
use runtime::maps::Impl;
use runtime::sim::Method;
use std::time::Instant;

/// The rods of the twelve-rods scenario, n of them; `track` is the `[track]` table or "".
fn rods(n: usize, track: &str) -> anyhow::Result<Scenario> {
    let th = vec![format!("{:?}", std::f64::consts::FRAC_PI_2); n].join(", ");
    let mut zeta = vec!["0.0"; 2 * n];
    zeta[0] = "9.81";
    let zeta = zeta.join(", ");
    let links = "[[robot.passive]]\nrod = 0.3\n".repeat(n);
    let text = format!(
        "name = \"rods{n}\"\n[robot]\ngravity = 9.81\nbase = {{ kind = \"RR\", links = [3.5, 2.5], elbow = \"right\" }}\n{links}\
         [plan]\nduration = 10.0\nstart = {{ x0 = 1.0, y0 = 1.0, theta = [{th}] }}\ngoal = {{ x0 = 1.3, y0 = 1.0, theta = [{th}] }}\n\
         zeta_start = [{zeta}]\nzeta_goal = [{zeta}]\n{track}\n[sim]\ndt = 0.01\n"
    );
    Ok(Scenario::parse(&format!("rods{n}.toml"), &text)?)
}

fn row(label: &str, sc: &Scenario) -> anyhow::Result<()> {
    let t = Instant::now();
    let r = resolve(sc)?;
    let s = run(&r, Impl::Auto, &mut std::io::sink())?;
    let cp_tol = match r.tracking.method {
        Method::Adaptive { cp_tol, .. } => format!("{cp_tol:e}"),
        Method::Rk4 => "-".into(),
    };
    println!(
        "| {label} | {} | {} | {cp_tol} | {:.1e} | {:.1e} | {} | {:.2} s |",
        sc.n(),
        r.tracking.poles[0],
        s.max_error,
        s.residual,
        s.status(),
        t.elapsed().as_secs_f64()
    );
    for line in &r.tracking.auto {
        println!("|   | {line} |");
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let only: Vec<usize> = std::env::args().skip(1).map(|a| a.parse()).collect::<Result<_, _>>()?;
    println!("| scenario | n | poles | cp_tol | max CP error (m) | residual (m) | status | wall |");
    println!("|---|---|---|---|---|---|---|---|");
    let ns = if only.is_empty() {
        vec![2, 3, 4, 5, 6, 7, 8, 12]
    } else {
        only.clone()
    };
    for n in ns {
        row("rods, no [track]", &rods(n, "")?)?;
    }
    if only.is_empty() {
        row("rods, poles -20", &rods(3, "[track]\npoles = [-20.0]")?)?;
        for n in [4, 5] {
            row("rods, poles -10", &rods(n, "[track]\npoles = [-10.0]")?)?;
        }
        for (file, text) in SCENARIOS {
            row(file, &Scenario::parse(file, text)?)?;
        }
    }
    Ok(())
}
