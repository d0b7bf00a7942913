//! `xynr robust`: the sweep, its CSV, the figures and the index section (staged, and published
//! together once every trial has run and every figure is drawn, so a failed or interrupted sweep
//! leaves an earlier one's files alone), and the score lines on stdout.

use super::{load, prepare_out, progress_bar};
use crate::app::command::publish::publish;
use crate::app::command::staged::{self, Staged, StagedDir};
use crate::app::report;
use crate::app::robust as rb;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::PathBuf;

/// `xynr robust FILE`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario TOML file (needs a `[track]` section; a `[robust]` table may set the ranges).
    pub file: PathBuf,
    /// Fewer values and repetitions (5 values, 3 noise repetitions, 1 push pattern).
    #[arg(long)]
    pub quick: bool,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Worker threads (0: one per core). The results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Seed of the noise draws and push patterns.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs the sweep and writes its outputs.
pub fn main(args: Args) -> Result<()> {
    let Args {
        file,
        quick,
        out,
        threads,
        seed,
    } = args;
    let sc = load(&file)?;
    let spec = rb::Spec::for_table(sc.robust.as_ref(), quick);
    // refused before the sweep rather than after it
    let threads_flag = || format!("--threads {threads} (--threads 0 runs one thread per core)");
    rb::worker_threads(threads, 1).with_context(threads_flag)?;
    let resolved = rb::prepare(&sc).with_context(|| format!("scenario {}", sc.name))?;
    prepare_out(&out)?;
    let trials = rb::trials(&sc, &spec, seed);
    let pb = progress_bar(trials.len() + rb::Criterion::ALL.len());
    pb.set_message(format!("{} trials of {}", trials.len(), sc.name));
    let entry = format!("{}-robust", sc.name);
    staged::check_dir(&out, &entry)?;
    let outcomes = rb::sweep(&resolved, &spec, &trials, threads, &|| pb.inc(1)).with_context(threads_flag)?;
    let path = out.join(format!("{entry}.csv"));
    let csv = Staged::new(&out, &format!("{entry}.csv"))?;
    csv.file()
        .write_all(rb::csv(&outcomes).as_bytes())
        .with_context(|| format!("cannot write {}", csv.path().display()))?;
    let dir = StagedDir::new(&out, &entry)?;
    let figures = report::robust::draw_all(dir.path(), &entry, &sc.name, &outcomes, &spec, &mut |f| {
        pb.set_message(f.to_string());
        pb.inc(1);
    })?;
    let scores = rb::scores(&outcomes);
    let command = format!(
        "xynr robust {}{} --seed {seed}",
        file.display(),
        if quick { " --quick" } else { "" }
    );
    report::robust_view::write_robust_view(dir.path(), &sc.name, &command, &outcomes, &scores, &spec)?;
    let view = format!("{entry}/{}", report::view::VIEW_FILE);
    let section = report::robust::section(
        &sc.name,
        &command,
        &format!("{entry}.csv"),
        &scores,
        &spec,
        &figures,
        &view,
    );
    report::html::stage_robust_entry(dir.path(), &section)?;
    let index = out.join("index.html");
    publish(&out, vec![(csv, format!("{entry}.csv"))], Some((dir, entry.as_str())))?;
    pb.finish_and_clear();
    eprintln!(
        "wrote {} ({} trials), the figures in {}/{entry}/ and {}",
        path.display(),
        outcomes.len(),
        out.display(),
        index.display()
    );
    for line in rb::score_lines(&scores) {
        println!("{line}");
    }
    Ok(())
}
