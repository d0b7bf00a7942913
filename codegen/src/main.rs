//! `cargo run -p codegen -- --n N [--lang rust|c] [--out DIR] [--check] [--stats] [--dt-route]`:
//! emits `generated/src/nN.rs` and updates `generated/src/lib.rs` (or, with `--lang c`,
//! `generated/c/xynr_nN.h` and `.c`); `--check` alone checks every module `lib.rs` lists (or every
//! C pair present). The workspace is found at run time (see `codegen::files::default_dir`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;
use codegen::bake::Baked;
use codegen::emit::FnStats;
use codegen::files::{
    check_n, default_c_dir, default_dir, emit, emit_baked, emit_c, listed_modules, present_c_modules, sync_c,
    sync_module, write_baked, Mode,
};
use codegen::lower::{lower, Counts};
use codegen::model::flat_map_by_dt;

/// The language to emit.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum Lang {
    /// `nN.rs` and `lib.rs` in generated/src.
    Rust,
    /// `xynr_nN.h` and `xynr_nN.c` (C99) in generated/c, from the same lowered program.
    C,
}

/// Hand-written CAS and code generator for XYnR controllers.
#[derive(Parser, Debug)]
#[command(name = "codegen", version)]
struct Cli {
    /// Numbers of passive links to emit (1..=8), e.g. `--n 3` or `--n 1 2 3 4`; with `--check`
    /// and no `--n`, every module that lib.rs lists.
    #[arg(long = "n", num_args = 1..)]
    n: Vec<usize>,
    /// What to emit: Rust modules (generated/src) or C files (generated/c).
    #[arg(long, value_enum, default_value = "rust")]
    lang: Lang,
    /// Output directory (default: generated/src of the workspace found at run time, from cargo's
    /// CARGO_MANIFEST_DIR or by walking up from the current directory).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Do not write; exit non-zero when the files on disk differ from what would be emitted.
    #[arg(long)]
    check: bool,
    /// Print per-function DAG sizes and operation counts.
    #[arg(long)]
    stats: bool,
    /// With --stats: also measure the flat map built by repeated symbolic d/dt.
    #[arg(long)]
    dt_route: bool,
    /// Fold one robot's numbers (TOML: l, lambda, g0) in as constants; writes `nN_NAME.rs`
    /// (NAME = the file's stem) and leaves lib.rs alone.
    #[arg(long, value_name = "FILE.toml")]
    bake: Option<PathBuf>,
}

fn print_stats(n: usize, stats: &[FnStats], seconds: f64, bytes: usize, arena: usize) {
    println!("n = {n}: emitted in {seconds:.3} s, {bytes} bytes, {arena} arena nodes");
    // the operation columns' widths, add to ops
    let ops = |cells: &[String]| -> String {
        cells
            .iter()
            .zip([7, 7, 5, 5, 5, 7])
            .map(|(c, w)| format!(" {c:>w$}"))
            .collect()
    };
    println!(
        "  {:<16} {:>12} {:>9} {:>7}{}",
        "function",
        "tree nodes",
        "DAG nodes",
        "lets",
        ops(&Counts::COLUMNS.map(String::from))
    );
    println!("  {:<16} {:>12} {:>9} {:>7}", "", "(no sharing)", "(hashcons)", "(CSE)");
    for s in stats {
        println!(
            "  {:<16} {:>12.3e} {:>9} {:>7}{}",
            s.kind.name(),
            s.tree_nodes,
            s.dag_nodes,
            s.lets,
            ops(&s.counts.columns().map(|v| v.to_string()))
        );
    }
}

/// `--lang c`: writes or checks `xynr_nN.h` and `xynr_nN.c` per n.
fn run_c(mut cli: Cli) -> Result<()> {
    if cli.bake.is_some() || cli.stats || cli.dt_route {
        anyhow::bail!("--bake, --stats and --dt-route apply to the Rust emission only (drop --lang c)");
    }
    let dir = match cli.out.clone() {
        Some(d) => d,
        None => default_c_dir()?,
    };
    if cli.n.is_empty() {
        if !cli.check {
            anyhow::bail!("--n N is required (e.g. `--n 3 --lang c`), except with --check alone, which checks every C pair present");
        }
        cli.n = present_c_modules(&dir)?;
        if cli.n.is_empty() {
            anyhow::bail!(
                "{} has no xynr_nN.h/.c; emit one with `cargo run -p codegen -- --n N --lang c`",
                dir.display()
            );
        }
        eprintln!(
            "codegen: checking the C files of n = {:?} (present in {})",
            cli.n,
            dir.display()
        );
    }
    let mode = if cli.check { Mode::Check } else { Mode::Write };
    let mut failed = Vec::new();
    for &n in &cli.n {
        eprintln!("codegen: n = {n}: building the model, lowering, emitting C ...");
        let c = emit_c(n)?;
        match sync_c(&dir, &c, mode) {
            Ok(()) if mode == Mode::Write => eprintln!(
                "codegen: wrote {} and {}",
                dir.join(c.header_name()).display(),
                dir.join(c.source_name()).display()
            ),
            Ok(()) => {}
            Err(err) if mode == Mode::Check => {
                eprintln!("codegen: {err:#}");
                failed.push(n);
            }
            Err(err) => {
                return Err(err).with_context(|| format!("writing the C files of n = {n} into {}", dir.display()))
            }
        }
    }
    if !failed.is_empty() {
        anyhow::bail!("stale C files for n = {failed:?}");
    }
    Ok(())
}

fn run(mut cli: Cli) -> Result<()> {
    for &n in &cli.n {
        check_n(n)?;
    }
    if cli.lang == Lang::C {
        return run_c(cli);
    }
    let dir = match cli.out.clone() {
        Some(d) => d,
        None => default_dir()?,
    };
    if cli.n.is_empty() {
        if !cli.check || cli.bake.is_some() {
            anyhow::bail!(
                "--n N is required (e.g. `--n 3`), except with --check alone, which checks every module lib.rs lists"
            );
        }
        cli.n = listed_modules(&dir)?;
        if cli.n.is_empty() {
            anyhow::bail!(
                "{} lists no modules nN; emit one with `cargo run -p codegen -- --n N`",
                dir.join("lib.rs").display()
            );
        }
        eprintln!(
            "codegen: checking n = {:?} (the modules {} lists)",
            cli.n,
            dir.join("lib.rs").display()
        );
    }
    if let Some(path) = &cli.bake {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        let name: String = path
            .file_stem()
            .map(|s| {
                s.to_string_lossy()
                    .chars()
                    .map(|c| {
                        if c.is_ascii_alphanumeric() {
                            c.to_ascii_lowercase()
                        } else {
                            '_'
                        }
                    })
                    .collect()
            })
            .unwrap_or_else(|| "baked".into());
        for &n in &cli.n {
            let robot = Baked::parse(&text, n).with_context(|| format!("{}", path.display()))?;
            eprintln!("codegen: n = {n}: baking {} ...", path.display());
            let e = emit_baked(n, &robot, &name, &path.display().to_string())?;
            if cli.stats {
                print_stats(n, &e.stats, e.seconds, e.source.len(), e.arena_nodes);
            }
            let out = write_baked(&dir, &e, &name)?;
            eprintln!("codegen: wrote {}", out.display());
        }
        return Ok(());
    }
    let mode = if cli.check { Mode::Check } else { Mode::Write };
    let mut failed = Vec::new();
    for &n in &cli.n {
        eprintln!("codegen: n = {n}: building the model, lowering, formatting ...");
        let e = emit(n)?;
        eprintln!("codegen: n = {n}: {} bytes in {:.3} s", e.source.len(), e.seconds);
        if cli.stats {
            print_stats(n, &e.stats, e.seconds, e.source.len(), e.arena_nodes);
            if cli.dt_route {
                eprintln!("codegen: n = {n}: flat map by repeated d/dt ...");
                let t = std::time::Instant::now();
                let m = flat_map_by_dt(n);
                let lw = lower(&m, &m.functions[0]);
                let c = lw.counts();
                println!(
                    "  flat map by d/dt route (q, q̇, base acceleration only): {} ops (add {}, mul {}, div {}, sqrt {}, trig {}) in {:.3} s",
                    c.total(), c.add, c.mul, c.div, c.sqrt, c.trig, t.elapsed().as_secs_f64()
                );
            }
        }
        match sync_module(&dir, &e, mode) {
            Ok(()) => {}
            Err(err) if mode == Mode::Check => {
                eprintln!("codegen: {err:#}");
                failed.push(n);
            }
            Err(err) => return Err(err).with_context(|| format!("writing module n = {n} into {}", dir.display())),
        }
    }
    if !failed.is_empty() {
        anyhow::bail!("stale generated files for n = {failed:?}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("codegen: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
