//! `xynr sweep` and `xynr merge`: a grid of scenario variants run into one table
//! (`DIR/NAME-sweep.csv`), its figure and its index section, all staged and published together;
//! `--shard K/N` runs every N-th point for a batch scheduler, and `merge` joins the shards.

use super::{load, prepare_out};
use crate::app::command::publish::publish;
use crate::app::command::staged::{self, Staged, StagedDir};
use crate::app::report;
use crate::app::robust as rb;
use crate::app::sweep::{self as sw, Options, Sweep, Table2};
use crate::error::{InputError, SweepArg, XynrError};
use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};

/// `xynr sweep FILE --vary FIELD=SPEC ...`.
#[derive(clap::Args)]
pub struct Args {
    /// The base scenario TOML file.
    pub file: PathBuf,
    /// A field and its values: FIELD=SPEC, FIELD a dotted path (plan.duration, track.poles,
    /// `robot.passive[1].rod`), SPEC a:b:k (k evenly spaced values), `[v1, v2, ...]` or
    /// random(a, b, k, seed). Several --vary make a grid.
    #[arg(long, required = true)]
    pub vary: Vec<String>,
    /// Score each point with the robustness sweep (as `xynr robust`).
    #[arg(long)]
    pub robust: bool,
    /// With --robust: the short robustness sweep.
    #[arg(long, requires = "robust")]
    pub quick: bool,
    /// With --robust: the seed of its noise draws and push patterns (the same for every point).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only shard K of N: every N-th point from the K-th (K = 1..N); `xynr merge` joins them.
    #[arg(long)]
    pub shard: Option<String>,
    /// Most points the grid may have.
    #[arg(long, default_value_t = sw::MAX_POINTS)]
    pub max_points: usize,
    /// Worker threads (0: one per core). The results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

/// `xynr merge DIR... --out DIR`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The shards' output directories, each holding one NAME-sweep.csv.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output directory of the merged table.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

/// `K/N` of `--shard`, with 1 <= K <= N.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let parsed = s
        .split_once('/')
        .and_then(|(k, n)| Some((k.trim().parse::<usize>().ok()?, n.trim().parse::<usize>().ok()?)));
    match parsed {
        Some((k, n)) if n >= 1 && (1..=n).contains(&k) => Ok((k, n)),
        Some((k, n)) => {
            bail!("--shard {s}: K = {k} is outside 1..N = 1..{n}; shards are numbered from 1 (a Slurm array 1-{n})")
        }
        None => bail!("--shard {s}: write K/N, for example --shard 3/8 (shard 3 of 8)"),
    }
}

/// A sweep error with the flag that set what it is about: the library names its arguments
/// ([`SweepArg`]), the command line spells them as `--vary FIELD=SPEC`, `--max-points` and
/// `--robust`. Any other error (the scenario's own) is passed on as it is.
fn flagged(e: XynrError) -> anyhow::Error {
    match e {
        XynrError::Input(InputError::Sweep { arg, message }) => match arg {
            SweepArg::Varied(v) => anyhow!("--vary {v}: {message}"),
            SweepArg::Vary => anyhow!("--vary: {message}"),
            SweepArg::MaxPoints => anyhow!("--max-points: {message}"),
            SweepArg::Robust => anyhow!("--robust: {message}"),
        },
        e => e.into(),
    }
}

/// The bar over a sweep's points, with the time left.
fn bar(len: usize) -> ProgressBar {
    let pb = ProgressBar::new(len as u64);
    pb.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} points {elapsed}, {eta} left {msg}")
            .expect("valid template"),
    );
    pb
}

/// Runs the sweep (or its shard) and writes its outputs.
pub fn main(args: Args) -> Result<()> {
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let sc = load(&args.file)?;
    let options = Options {
        robust: args.robust,
        quick: args.quick,
        seed: args.seed,
    };
    let file = args.file.display().to_string();
    let sweep = Sweep::new(&file, &sc.source, &args.vary, options, args.max_points).map_err(flagged)?;
    let (k, n) = shard.unwrap_or((1, 1));
    let points = sweep.shard(k, n);
    let threads = rb::worker_threads(args.threads, points.len())
        .with_context(|| format!("--threads {} (--threads 0 runs one thread per core)", args.threads))?;
    let out = &args.out;
    prepare_out(out)?;
    let entry = format!("{}-sweep", sweep.name);
    staged::check_dir(out, &entry)?;
    let pb = bar(points.len());
    pb.set_message(format!("of {}", sweep.name));
    let lines = {
        use rayon::prelude::*;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .context("cannot start the sweep's threads")?;
        pool.install(|| {
            points
                .par_iter()
                .map(|&i| {
                    let line = sweep.run_point(i).line();
                    pb.inc(1);
                    line
                })
                .collect::<Vec<_>>()
        })
    };
    pb.finish_and_clear();
    let text = sw::table_text(&sweep.title(), shard, &sweep.header(), &lines);
    let mut command = format!("xynr sweep {file}");
    for v in &args.vary {
        command.push_str(&format!(" --vary '{v}'"));
    }
    if options.robust {
        command.push_str(&format!(
            " --robust{} --seed {}",
            if options.quick { " --quick" } else { "" },
            options.seed
        ));
    }
    if let Some((k, n)) = shard {
        command.push_str(&format!(" --shard {k}/{n}"));
    }
    write_outputs(out, &sweep.name, &text, &command)
}

/// Joins the shards' tables into `--out`.
pub fn merge(args: MergeArgs) -> Result<()> {
    let mut tables = Vec::new();
    for dir in &args.dirs {
        let found: Vec<PathBuf> = std::fs::read_dir(dir)
            .with_context(|| format!("merge: cannot list {}", dir.display()))?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| {
                p.is_file()
                    && p.file_name()
                        .and_then(|f| f.to_str())
                        .is_some_and(|f| f.ends_with("-sweep.csv"))
            })
            .collect();
        let path = match found.as_slice() {
            [one] => one.clone(),
            [] => bail!(
                "merge: {} holds no NAME-sweep.csv; give the --out directory of each `xynr sweep --shard`",
                dir.display()
            ),
            many => bail!(
                "merge: {} holds {} sweep tables ({}); give directories of one sweep's shards",
                dir.display(),
                many.len(),
                many.iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let text = std::fs::read_to_string(&path).with_context(|| format!("merge: cannot read {}", path.display()))?;
        tables.push((path.display().to_string(), text));
    }
    let text = sw::merge(&tables)?;
    let name = text
        .strip_prefix("# xynr sweep of ")
        .and_then(|r| r.split_once(": "))
        .map(|(n, _)| n.to_string())
        .context("merge: the merged table has no title")?;
    crate::app::scenario::check_name(&name)?;
    prepare_out(&args.out)?;
    let dirs: Vec<String> = args.dirs.iter().map(|d| d.display().to_string()).collect();
    write_outputs(
        &args.out,
        &name,
        &text,
        &format!("xynr merge {} --out {}", dirs.join(" "), args.out.display()),
    )
}

/// Publishes the table `text` as `out/NAME-sweep.csv` with its figure and index section.
fn write_outputs(out: &Path, name: &str, text: &str, command: &str) -> Result<()> {
    let entry = format!("{name}-sweep");
    staged::check_dir(out, &entry)?;
    let table = Table2::parse(text, &entry)?;
    let fields: Vec<String> = table.header[1..table.header.iter().position(|h| h == "status").unwrap_or(1)].to_vec();
    let csv_name = format!("{entry}.csv");
    let csv = Staged::new(out, &csv_name)?;
    csv.file()
        .write_all(text.as_bytes())
        .with_context(|| format!("cannot write {}", csv.path().display()))?;
    let dir = StagedDir::new(out, &entry)?;
    let x = report::sweep::draw(dir.path(), name, &table, &fields)?;
    let figure = format!("{entry}/{}", report::sweep::FIGURE);
    let section = report::sweep::section(
        name,
        command,
        &csv_name,
        &table,
        x.as_deref().map(|x| (figure.as_str(), x)),
    );
    report::html::stage_sweep_entry(dir.path(), &section)?;
    publish(out, vec![(csv, csv_name.clone())], Some((dir, entry.as_str())))?;
    let status = table.header.iter().position(|h| h == "status").unwrap_or(0);
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for (c, _) in &table.rows {
        match counts.iter_mut().find(|(k, _)| *k == c[status]) {
            Some(e) => e.1 += 1,
            None => counts.push((&c[status], 1)),
        }
    }
    let counts: Vec<String> = counts.iter().map(|(k, n)| format!("{n} {k}")).collect();
    eprintln!(
        "wrote {} ({} point{}: {}), the figure in {}/{entry}/ and {}",
        out.join(&csv_name).display(),
        table.rows.len(),
        if table.rows.len() == 1 { "" } else { "s" },
        if counts.is_empty() {
            "none in this shard".to_string()
        } else {
            counts.join(", ")
        },
        out.display(),
        out.join("index.html").display()
    );
    Ok(())
}
