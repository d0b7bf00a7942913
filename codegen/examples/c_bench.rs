//! `cargo run --release -p codegen --example c_bench [-- --quick]`: the emitted C (generated/c,
//! compiled by `$CC`/`cc` at `-O3`, CasADi's setting in docs/math.md's reference figures) against the raw emitted Rust
//! (release) for the flat map, the controller and the fused closed-loop step, on the inputs
//! `xynr bench` uses (`runtime::app::bench::inputs`: 32 regular states of one robot per n), next to
//! the CasADi figures BENCHMARKS.md quotes. Rounds alternate C and Rust and the fastest of each
//! is kept, as in `xynr bench`. The C is timed inside the harness `codegen::emit_c` emits (one
//! process per round; the clock runs around the calls only). Prints a Markdown table.
//! `$CFLAGS` (split at whitespace) is appended to the compiler's flags, e.g. `-fno-math-errno`.
//! `--rounds N` sets the number of rounds (15, or 3 with `--quick`); `--baseline DIR` also times
//! the C files in DIR (an older emitter's output) in the same rounds, for a before/after table.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use codegen::emit_c::harness_source;
use generated::Module;
use runtime::app::bench::{inputs, Function, Inputs, Raw};

/// CasADi-generated C for the flat map, gcc -O3, ns per call (docs/math.md's reference figures, as BENCHMARKS.md quotes them).
const CASADI_FLAT_MAP: [(usize, f64); 5] = [(2, 108.0), (3, 348.0), (4, 1227.0), (5, 4770.0), (6, 22401.0)];

const FUNCTIONS: [Function; 3] = [Function::FlatMap, Function::Controller, Function::TrackStep];

fn build(cc: &str, cdir: &Path, dir: &Path) -> Result<PathBuf> {
    let cdir = cdir
        .canonicalize()
        .with_context(|| format!("no C directory {}", cdir.display()))?;
    std::fs::create_dir_all(dir)?;
    let harness = dir.join("harness.c");
    std::fs::write(&harness, harness_source(generated::SHIPPED))?;
    let exe = dir.join("harness");
    let mut cmd = Command::new(cc);
    cmd.args(["-std=c99", "-O3", "-Wall", "-Wextra", "-pedantic", "-I"])
        .arg(&cdir)
        .arg(&harness);
    for &n in generated::SHIPPED {
        cmd.arg(cdir.join(format!("xynr_n{n}.c")));
    }
    let extra = std::env::var("CFLAGS").unwrap_or_default();
    cmd.args(extra.split_whitespace());
    let o = cmd
        .arg("-o")
        .arg(&exe)
        .arg("-lm")
        .output()
        .with_context(|| format!("cannot run {cc}"))?;
    if !o.status.success() {
        bail!("{cc} failed:\n{}", String::from_utf8_lossy(&o.stderr));
    }
    Ok(exe)
}

/// The harness records of `function` for these inputs (parameters, then the function's inputs).
fn records(inp: &Inputs, function: Function) -> Result<String> {
    let n = inp.robot.n();
    let mut head: Vec<f64> = inp.robot.l().to_vec();
    head.extend(
        (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| inp.robot.lambda(i, j)),
    );
    head.push(inp.robot.g0());
    let u = [0.1, -0.2];
    let mut s = String::new();
    for (k, state) in inp.states.iter().enumerate() {
        let rest: Vec<f64> = match function {
            Function::FlatMap => [&inp.sigma[..], &inp.jets[k].0, &inp.jets[k].1].concat(),
            Function::Controller => [&state[..], &u].concat(),
            Function::TrackStep => [&state[..], &inp.reference[0], &inp.reference[1], &inp.gains].concat(),
            other => bail!("the C harness does not time {other}"),
        };
        let line: Vec<String> = head.iter().chain(&rest).map(|x| format!("{x:?}")).collect();
        s.push_str(&line.join(" "));
        s.push('\n');
    }
    Ok(s)
}

/// Mean ns per call of the C `function` over the records, `reps` passes (one harness run).
fn time_c(exe: &Path, n: usize, function: Function, reps: usize, recs: &str, count: usize) -> Result<f64> {
    let mut child = Command::new(exe).stdin(Stdio::piped()).stdout(Stdio::piped()).spawn()?;
    let input = format!("{n} {function} {reps} {count}\n{recs}");
    child.stdin.take().context("stdin")?.write_all(input.as_bytes())?;
    let o = child.wait_with_output()?;
    if !o.status.success() {
        bail!("harness failed for n = {n} {function}");
    }
    Ok(String::from_utf8_lossy(&o.stdout).trim().parse()?)
}

struct Row {
    function: Function,
    n: usize,
    rust: f64,
    c: f64,
    /// The baseline C's time, with `--baseline`.
    base: Option<f64>,
}

fn module_rows<M: Module>(
    exe: &Path,
    base: Option<&Path>,
    quick: bool,
    rounds: usize,
    rows: &mut Vec<Row>,
) -> Result<()> {
    let budget_ns = if quick { 2e6 } else { 2e7 };
    let n = M::N;
    let inp = inputs(n, 32, 0x5eed + n as u64)?;
    let raw = Raw::<M>::new(&inp)?;
    for function in FUNCTIONS {
        let recs = records(&inp, function)?;
        let count = inp.states.len();
        let probe = raw.time(function, 10).max(1.0);
        let reps = ((budget_ns / (probe * count as f64)) as usize).max(1);
        let (mut rust, mut c, mut b) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for _ in 0..rounds {
            rust = rust.min(raw.time(function, reps));
            c = c.min(time_c(exe, n, function, reps, &recs, count)?);
            if let Some(base) = base {
                b = b.min(time_c(base, n, function, reps, &recs, count)?);
            }
        }
        eprintln!("c_bench {function} n={n} rust_raw_ns={rust:.1} c_ns={c:.1} baseline_c_ns={b:.1}");
        let base = base.map(|_| b);
        rows.push(Row {
            function,
            n,
            rust,
            c,
            base,
        });
    }
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1));
    let rounds = match value("--rounds") {
        Some(r) => r
            .parse()
            .with_context(|| format!("--rounds {r}: expected a positive count"))?,
        None if quick => 3,
        None => 15,
    };
    if rounds == 0 {
        bail!("--rounds 0: expected a positive count");
    }
    let cdir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/c");
    let cc = std::env::var("CC")
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "cc".into());
    let dir = std::env::temp_dir().join(format!("xynr-c-bench-{}", std::process::id()));
    let t = Instant::now();
    let exe = build(&cc, &cdir, &dir)?;
    let base = match value("--baseline") {
        Some(d) => Some(build(&cc, Path::new(d), &dir.join("baseline"))?),
        None => None,
    };
    eprintln!(
        "c_bench: compiled generated/c{} with {cc} -O3 in {:.1} s",
        if base.is_some() { " and the baseline" } else { "" },
        t.elapsed().as_secs_f64()
    );
    let mut rows = Vec::new();
    macro_rules! run {
        ($n:literal, $m:ident, $t:ty) => {
            module_rows::<$t>(&exe, base.as_deref(), quick, rounds, &mut rows)?;
        };
    }
    generated::for_each_module!(run);
    let _ = std::fs::remove_dir_all(&dir);
    let with_base = rows.iter().any(|r| r.base.is_some());
    let (bh, bs) = if with_base {
        (" baseline C (ns) | baseline C / Rust |", "---|---|")
    } else {
        ("", "")
    };
    println!(
        "| function | n | raw Rust (ns) | C, {cc} -O3 (ns) | C / Rust |{bh} CasADi C, gcc -O3 (ns, docs/math.md) |"
    );
    println!("|---|---|---|---|---|{bs}---|");
    for r in &rows {
        let casadi = match CASADI_FLAT_MAP.iter().find(|(k, _)| *k == r.n) {
            Some((_, v)) if r.function == Function::FlatMap => format!("{v:.0}"),
            _ => "–".into(),
        };
        let base = match r.base {
            Some(b) => format!(" {b:.1} | {:.2} |", b / r.rust),
            None => String::new(),
        };
        println!(
            "| `{}` | {} | {:.1} | {:.1} | {:.2} |{base} {casadi} |",
            r.function,
            r.n,
            r.rust,
            r.c,
            r.c / r.rust
        );
    }
    Ok(())
}
