//! `xynr`: plan, track and report XYnR scenarios from the command line. This file parses the
//! arguments and dispatches; each subcommand is a module of `runtime::app::command`.

use clap::{Parser, Subcommand};
use runtime::app::command::{bench, check, export, robust, run, sweep};
use std::any::Any;
use std::panic::{self, AssertUnwindSafe};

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

/// Whether a panic is `print!`'s on a closed stdout or stderr: a reader that went away
/// (`xynr check FILE | head`). Rust ignores SIGPIPE, so the next print fails and panics.
fn is_broken_pipe(payload: &(dyn Any + Send)) -> bool {
    let msg = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied());
    msg.is_some_and(|m| m.starts_with("failed printing to std") && m.contains("Broken pipe"))
}

fn main() {
    let cli = Cli::parse();
    // A closed pipe ends the command quietly, as it ends any Unix tool, and not as a panic: the
    // hook stays silent for it, and the unwinding still drops (removes) unpublished staging.
    let default_hook = panic::take_hook();
    panic::set_hook(Box::new(move |info| {
        if !is_broken_pipe(info.payload()) {
            default_hook(info)
        }
    }));
    let outcome = panic::catch_unwind(AssertUnwindSafe(|| {
        // an interrupted command removes what it had not yet published
        runtime::app::remove_on_interrupt().and_then(|()| match cli.cmd {
            Cmd::Paper(a) => run::paper(a),
            Cmd::Run(a) => run::main(a),
            Cmd::Check(a) => check::main(a),
            Cmd::Robust(a) => robust::main(a),
            Cmd::Export(a) => export::main(a),
            Cmd::Bench(a) => bench::main(a),
            Cmd::Sweep(a) => sweep::main(a),
            Cmd::Merge(a) => sweep::merge(a),
        })
    }));
    let result = match outcome {
        Ok(result) => result,
        // 141 = 128 + SIGPIPE, the status a shell shows for a tool its pipe's reader closed
        Err(payload) if is_broken_pipe(&*payload) => std::process::exit(141),
        Err(payload) => panic::resume_unwind(payload),
    };
    if let Err(e) = result {
        // one clear line (causes joined, each once), never a backtrace
        let msg = runtime::chain_message(e.chain());
        eprintln!("error: {msg}");
        std::process::exit(1);
    }
}
