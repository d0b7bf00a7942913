//! `xynr`: plan, track and report XYnR scenarios from the command line. This file parses the
//! arguments and dispatches; each subcommand is a module of `runtime::app::command`.

use clap::{Parser, Subcommand};
use runtime::app::command::{bench, check, export, robust, run, sweep};

#[derive(Parser)]
#[command(
    name = "xynr",
    version,
    about = "Planning and dynamic-feedback tracking for XYnR underactuated robots"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the paper's four Section 7 scenarios (embedded; works from any directory).
    Paper(run::PaperArgs),
    /// Run one scenario file.
    Run(run::Args),
    /// Validate a scenario, print the derived geometry and the plan's feasibility; no simulation.
    Check(check::Args),
    /// Sweep model mismatch, noise, lag, delay, sampling and pushes on a tracking scenario and
    /// score how often the controller still converges (out/NAME-robust.csv, figures, index.html).
    Robust(robust::Args),
    /// Write the scenario's nominal plan, robot parameters, gains and initial zeta for the
    /// on-board tracker: DIR/xynr_plan_NAME.h (C) or DIR/xynr_plan_NAME.rs (Rust const module).
    Export(export::Args),
    /// Run a grid of scenario variants (--vary FIELD=SPEC ...) into one table
    /// (out/NAME-sweep.csv) with a figure; --shard K/N runs every N-th point.
    Sweep(sweep::Args),
    /// Join the tables of a sweep's shards (`xynr sweep --shard K/N`) into the whole sweep's.
    Merge(sweep::MergeArgs),
    /// Time generated against generic per function and n (interleaved), and the closed loop.
    Bench(bench::Args),
}

fn main() {
    let cli = Cli::parse();
    // an interrupted command removes what it had not yet published
    let result = runtime::app::remove_on_interrupt().and_then(|()| match cli.cmd {
        Cmd::Paper(a) => run::paper(a),
        Cmd::Run(a) => run::main(a),
        Cmd::Check(a) => check::main(a),
        Cmd::Robust(a) => robust::main(a),
        Cmd::Export(a) => export::main(a),
        Cmd::Bench(a) => bench::main(a),
        Cmd::Sweep(a) => sweep::main(a),
        Cmd::Merge(a) => sweep::merge(a),
    });
    if let Err(e) = result {
        // one clear line (causes joined, each once), never a backtrace
        let msg = runtime::chain_message(e.chain());
        eprintln!("error: {msg}");
        std::process::exit(1);
    }
}
