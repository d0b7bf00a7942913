//! The `xynr` subcommands, one module each: its arguments (`Args`) and its `main`. The binary
//! parses the command line and dispatches here; what the subcommands share (reading a scenario,
//! preparing the output directory, the progress bar and the optimiser's progress line, the stopped-run message) is defined once
//! below, and the plumbing they share beside them: [`late`] (the spinner), `staged` (files and
//! folders written under a temporary name and moved into place when complete), `publish` and
//! `solve_line` (the optimiser's progress line).

pub mod bench;
pub mod check;
pub mod export;
pub mod floor;
pub mod late;
pub(crate) mod publish;
pub mod robust;
pub mod run;
pub(crate) mod solve_line;
pub(crate) mod staged;
pub mod sweep;

use crate::app::scenario::Scenario;
use crate::maps::Impl;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use std::fs;
use std::path::Path;

/// Reads and validates the scenario file `file`.
pub fn load(file: &Path) -> Result<Scenario> {
    Ok(Scenario::from_file(file)?)
}

/// Resolves `sc` ([`crate::app::resolve`]) with the optimiser's progress line on stderr, shown
/// only when a solve runs long and stderr is a terminal (`crate::app::command::solve_line`).
pub fn resolve_line(sc: &Scenario) -> crate::error::Result<crate::app::resolve::Resolved> {
    // without an optimisation the long part is the scan of the plan (and, with "auto", the
    // floor probes): a spinner names it once it takes more than a second
    let _planning = sc
        .optimize
        .is_none()
        .then(|| late::Spinner::new(&format!("planning {}", sc.name)));
    let mut line = crate::app::command::solve_line::SolveLine::new(&sc.name);
    let resolved = crate::app::resolve::resolve_with(sc, &mut |p| line.update(p));
    line.finish();
    resolved
}

/// Creates the output directory and checks that it is writable before anything runs.
pub fn prepare_out(out: &Path) -> Result<()> {
    fs::create_dir_all(out).with_context(|| format!("cannot create output directory {}", out.display()))?;
    // a staged file, created exclusively (never through a link) and removed again
    crate::app::command::staged::Staged::new(out, "xynr-write-test")
        .with_context(|| format!("output directory {} is not writable", out.display()))?;
    Ok(())
}

/// The progress bar of every subcommand, on stderr over `len` steps; hidden when stderr is no
/// terminal.
pub fn progress_bar(len: usize) -> ProgressBar {
    let pb = ProgressBar::new(len as u64);
    pb.set_style(ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed} {msg}").expect("valid template"));
    pb
}

/// What a run that stopped at `t` for `why` says, and where its rows are.
pub fn stopped_message(name: &str, t: f64, why: &str, out: &Path) -> String {
    format!(
        "{name} stopped at t = {t} s: {why}; {}/{}.csv keeps every row up to then",
        out.display(),
        crate::app::run::output_name(name, true)
    )
}

/// Which implementation of the flat maps and controller to run.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum ImplArg {
    /// The generated straight-line module for this n (an error if none is shipped).
    Generated,
    /// The generic jet implementation (any n).
    Generic,
}

impl ImplArg {
    /// The choice, or generated where shipped (else generic) when none was given.
    pub fn or_auto(arg: Option<ImplArg>) -> Impl {
        match arg {
            None => Impl::Auto,
            Some(ImplArg::Generated) => Impl::Generated,
            Some(ImplArg::Generic) => Impl::Generic,
        }
    }
}
