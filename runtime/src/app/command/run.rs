//! `xynr run` and `xynr paper`: resolve scenarios, run them into CSVs, draw their figures and
//! write the index page.

use super::{late, load, prepare_out, progress_bar, resolve_line, stopped_message, ImplArg};
use crate::app::command::publish::publish;
use crate::app::command::staged::{self, Staged, StagedDir};
use crate::app::report;
use crate::app::resolve::{Optimization, Resolved};
use crate::app::run::{self, summary_table, Summary};
use crate::app::scenario::Scenario;
use crate::maps::Impl;
use anyhow::{bail, Context, Result};
use indicatif::ProgressBar;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Options shared by the subcommands that run scenarios.
#[derive(clap::Args)]
pub struct RunOpts {
    /// Output directory for CSVs, figures and index.html.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Skip drawing figures.
    #[arg(long)]
    pub no_plots: bool,
    /// Implementation (default: generated where shipped, else generic).
    #[arg(long = "impl", value_enum)]
    pub implementation: Option<ImplArg>,
    /// Refuse a run whose CSV is projected above this many GB (rows x columns; `xynr check`
    /// prints the projection).
    #[arg(long, default_value_t = run::CSV_LIMIT_BYTES / 1e9)]
    pub max_csv_gb: f64,
    /// Run even when the predicted rounding floor is above 1 m, where the run cannot pass its
    /// self-check (`xynr check` prints the floor).
    #[arg(long)]
    pub ignore_floor: bool,
}

/// `xynr run FILE`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario TOML file.
    pub file: PathBuf,
    #[command(flatten)]
    pub opts: RunOpts,
}

/// `xynr paper`.
#[derive(clap::Args)]
pub struct PaperArgs {
    #[command(flatten)]
    pub opts: RunOpts,
}

/// Runs one scenario file; an error when it stops early (its rows are kept).
pub fn main(args: Args) -> Result<()> {
    let sc = load(&args.file)?;
    let rows = run_all(std::slice::from_ref(&sc), &args.opts)?;
    print!("{}", summary_table(&rows));
    if let Some((t, why)) = &rows[0].stopped {
        bail!("{}", stopped_message(&sc.name, *t, why, &args.opts.out));
    }
    Ok(())
}

/// Runs the paper's scenarios; a run that stops is a warning, the others still run.
pub fn paper(args: PaperArgs) -> Result<()> {
    let scenarios = crate::app::paper::SCENARIOS
        .iter()
        .map(|(file, text)| Scenario::parse(file, text))
        .collect::<Result<Vec<_>, _>>()?;
    let rows = run_all(&scenarios, &args.opts)?;
    for s in &rows {
        if let Some((t, why)) = &s.stopped {
            eprintln!("warning: {}", stopped_message(&s.name, *t, why, &args.opts.out));
        }
    }
    print!("{}", summary_table(&rows));
    Ok(())
}

/// Runs `scenarios` into `--out` under one progress bar (a step per run, and per figure when
/// drawing), draws each run's figures unless `--no-plots`, then writes out/index.html.
fn run_all(scenarios: &[Scenario], opts: &RunOpts) -> Result<Vec<Summary>> {
    let (out, plots, which) = (&opts.out, !opts.no_plots, ImplArg::or_auto(opts.implementation));
    prepare_out(out)?;
    let steps: usize = scenarios
        .iter()
        .map(|sc| 1 + if plots { report::steps(sc) } else { 0 })
        .sum();
    let pb = progress_bar(steps);
    let (mut rows, mut reports) = (Vec::new(), Vec::new());
    for sc in scenarios {
        rows.push(run_and_draw(sc, which, opts, &pb, &mut reports)?);
    }
    pb.finish_and_clear();
    // each run published its entry of the page with its CSV and figures
    if !reports.is_empty() {
        eprintln!(
            "wrote {} and the figures in {}/<scenario>/",
            out.join("index.html").display(),
            out.display()
        );
    }
    Ok(rows)
}

/// Runs one resolved scenario into a staged CSV in `out`, to be published as `out/NAME.csv`,
/// or as `out/NAME.stopped.csv` when the simulation stops early ([`run::output_name`]);
/// returns the summary, the name its outputs go under and the staged CSV. Nothing is renamed
/// into place until the run and its figures are complete, so a run that fails (bad robot, an
/// I/O error) or is interrupted never touches an earlier CSV, and a run that stops keeps its
/// rows without replacing an earlier run's.
fn run_one(resolved: &Resolved, which: Impl, out: &Path) -> Result<(Summary, String, Staged)> {
    let name = &resolved.scenario.name;
    let tmp = Staged::new(out, &format!("{name}.csv"))?;
    // the bar counts the rows the run hands to the buffer; it shows once the run is long
    let mut w = late::RowBar::new(BufWriter::new(tmp.file()), name, run::csv_rows(resolved));
    let result = run::run(resolved, which, &mut w).with_context(|| format!("scenario {name}"));
    let flushed = w.flush();
    drop(w);
    let summary = result?;
    flushed.with_context(|| format!("cannot write {}", tmp.path().display()))?;
    let stem = run::output_name(name, summary.stopped.is_some());
    Ok((summary, stem, tmp))
}

/// Resolves and runs one scenario under the bar, draws its figures unless `plots` is false,
/// and publishes the CSV, the figures in out/NAME/ and index.html together.
fn run_and_draw(
    sc: &Scenario,
    which: Impl,
    opts: &RunOpts,
    pb: &ProgressBar,
    reports: &mut Vec<report::RunReport>,
) -> Result<Summary> {
    let (out, plots, max_csv_gb) = (opts.out.as_path(), !opts.no_plots, opts.max_csv_gb);
    if !(max_csv_gb.is_finite() && max_csv_gb > 0.0) {
        bail!("--max-csv-gb must be a positive number of GB, got {max_csv_gb}");
    }
    // a link or a file where a figure folder goes is refused before the run, not after it
    for stopped in [false, true] {
        staged::check_dir(out, &run::output_name(&sc.name, stopped))?;
    }
    pb.set_message(format!("running {}", sc.name));
    let (resolved, (s, stem, csv)) = pb.suspend(|| -> Result<_> {
        let resolved = resolve_line(sc).with_context(|| format!("scenario {}", sc.name))?;
        run::check_csv_size(&resolved, max_csv_gb * 1e9)
            .with_context(|| format!("scenario {} (--max-csv-gb raises the bound)", sc.name))?;
        if !opts.ignore_floor {
            let _probe = late::Spinner::new(&format!("{}: probing the rounding floor", sc.name));
            run::check_floor(&resolved)
                .with_context(|| format!("scenario {} (--ignore-floor runs without this check)", sc.name))?;
        }
        if let Some(o) = &resolved.optimization {
            eprintln!("{}: {}", sc.name, optimised_line(o));
        }
        // what "auto" chose for track.poles and sim.cp_tol, beside the "wrote" lines
        for line in &resolved.tracking.auto {
            eprintln!("{}: {line}", sc.name);
        }
        let ran = run_one(&resolved, which, out)?;
        Ok((resolved, ran))
    })?;
    pb.inc(1);
    let mut folder = None;
    if plots {
        // a stopped run is drawn under its own name, beside (not over) an earlier run's figures
        let mut named = resolved;
        named.scenario.name = stem.clone();
        let mut shown = s.clone();
        shown.name = stem.clone();
        let dir = StagedDir::new(out, &stem)?;
        let r = report::render_run(
            &named,
            csv.path(),
            &format!("{stem}.csv"),
            dir.path(),
            &shown,
            &mut |f| {
                pb.set_message(format!("{stem}/{f}"));
                pb.inc(1);
            },
        )?;
        reports.push(r);
        folder = Some(dir);
    }
    let path = out.join(format!("{stem}.csv"));
    publish(
        out,
        vec![(csv, format!("{stem}.csv"))],
        folder.map(|d| (d, stem.as_str())),
    )?;
    pb.suspend(|| {
        if s.stopped.is_some() {
            eprintln!(
                "wrote {} ({} rows of a stopped run; {}, if any, is left as it was)",
                path.display(),
                s.rows,
                out.join(format!("{}.csv", sc.name)).display()
            );
        } else {
            eprintln!("wrote {} ({} rows)", path.display(), s.rows);
        }
    });
    Ok(s)
}

/// What a run says about an optimised plan: the cost ratio, and the warning of a solve that
/// stopped short of its tolerance.
fn optimised_line(o: &Optimization) -> String {
    let st = &o.stats;
    let mut s = format!(
        "the plan is optimised (cost = {}, extra = {}): cost {:.4} of the minimal plan's, {} evaluations in {:.2} s",
        o.spec.cost.describe(),
        o.spec.extra,
        st.ratio,
        st.evaluations,
        st.time.as_secs_f64()
    );
    if let Some(sh) = &o.shortest {
        s.push_str(&format!("; time-optimal T* = {:.6} s", sh.duration));
    }
    if let Some(w) = &st.warning {
        s.push_str(&format!("; warning: not converged: {w}"));
    }
    if let Some(c) = super::check::quadrature_capped(o) {
        s.push_str(&format!("; warning: {c}"));
    }
    s
}
