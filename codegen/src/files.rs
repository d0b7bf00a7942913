//! The file layer of the generator (the only library module that touches the filesystem):
//! `generate(n, Mode::Check | Mode::Write)` in the rust-analyzer style, writing or checking
//! `nN.rs` and the `lib.rs` that lists the shipped modules, and `generate_c` for the C pair
//! `generated/c/xynr_nN.{h,c}`; finding the workspace at run time.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};

use crate::emit::{command, lib_source, module_source, FnStats};
use crate::model::build;

/// Largest n the generator accepts (emission time and file size grow polynomially in n; past
/// 8 the files stop being useful to compile).
pub const MAX_N: usize = 8;

/// Whether to write the files or only compare them with what would be written.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Mode {
    /// Fail when a file differs.
    Check,
    /// Write the files.
    Write,
}

/// One emitted module, in memory.
pub struct Emitted {
    /// Number of passive links.
    pub n: usize,
    /// The source of `nN.rs`.
    pub source: String,
    /// Per-function statistics.
    pub stats: Vec<FnStats>,
    /// Total arena nodes created while building the model.
    pub arena_nodes: usize,
    /// Wall-clock seconds to build, lower and format.
    pub seconds: f64,
}

/// Checks that `n` is in 1..=MAX_N.
pub fn check_n(n: usize) -> Result<()> {
    if n == 0 {
        bail!("--n 0: an XYnR robot needs at least one passive link (n >= 1)");
    }
    if n > MAX_N {
        bail!("--n {n}: too large (at most {MAX_N}); emission time and file size grow quickly with n");
    }
    Ok(())
}

/// Builds and emits module `n` (pure: no filesystem access).
pub fn emit(n: usize) -> Result<Emitted> {
    check_n(n)?;
    let t = Instant::now();
    let model = build(n);
    let arena_nodes = model.g.len();
    let (source, stats) = module_source(&model)?;
    Ok(Emitted {
        n,
        source,
        stats,
        arena_nodes,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// Builds and emits module `n` with one robot's numbers baked in as constants (pure). The module
/// is named `n{n}_{name}`; `bake_path` is the file name shown in the header's command.
pub fn emit_baked(n: usize, robot: &crate::bake::Baked, name: &str, bake_path: &str) -> Result<Emitted> {
    check_n(n)?;
    let t = Instant::now();
    let mut model = build(n);
    crate::bake::bake(&mut model, robot);
    let arena_nodes = model.g.len();
    let cmd = format!("{} --bake {bake_path}", command(n));
    let note = format!(
        "Robot `{name}` baked in: l = {:?}, lambda = {:?}, g0 = {:?}; the `Params` argument is not read.",
        robot.l, robot.lambda, robot.g0
    );
    let (source, stats) = crate::emit::module_source_with(&model, &cmd, &note)?;
    Ok(Emitted {
        n,
        source,
        stats,
        arena_nodes,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// Writes a baked module as `dir/n{n}_{name}.rs` (not listed in lib.rs: include it yourself).
pub fn write_baked(dir: &Path, e: &Emitted, name: &str) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join(format!("n{}_{name}.rs", e.n));
    std::fs::write(&path, &e.source).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// The hand-written contract (`generated/src/contract.rs`) that every module implements; written
/// next to the modules when an `--out` directory has none, so that it is a complete `src/`.
pub const CONTRACT: &str = include_str!("../../generated/src/contract.rs");

/// The hand-written files `lib.rs` declares beside the modules (the contract, the plan's jet, the
/// arm's computed torque, the tracker over any module, the serial base's joint rates and torques),
/// written into an `--out` directory that lacks them.
const HAND_WRITTEN: [(&str, &str); 6] = [
    ("contract.rs", CONTRACT),
    ("plan_jet.rs", include_str!("../../generated/src/plan_jet.rs")),
    ("arm.rs", include_str!("../../generated/src/arm.rs")),
    ("tracker.rs", include_str!("../../generated/src/tracker.rs")),
    ("serial.rs", include_str!("../../generated/src/serial.rs")),
    ("serial_torque.rs", include_str!("../../generated/src/serial_torque.rs")),
];

/// `generated/src` of the workspace found at run time (never the path this binary was built
/// in, which another checkout sharing a `CARGO_TARGET_DIR` may have built): the
/// `CARGO_MANIFEST_DIR` that cargo sets for `cargo run`/`cargo test` of `codegen`, else the first
/// directory from the current one up whose `Cargo.toml` is a workspace with `generated/src`.
pub fn default_dir() -> Result<PathBuf> {
    let is_ws = |d: &Path| {
        d.join("generated").join("src").is_dir()
            && std::fs::read_to_string(d.join("Cargo.toml")).is_ok_and(|t| t.contains("[workspace]"))
    };
    if let Some(m) = std::env::var_os("CARGO_MANIFEST_DIR") {
        let m = PathBuf::from(m);
        if let Some(ws) = m.ancestors().find(|d| is_ws(d)) {
            return Ok(ws.join("generated").join("src"));
        }
    }
    let cwd = std::env::current_dir().context("cannot read the current directory")?;
    match cwd.ancestors().find(|d| is_ws(d)) {
        Some(ws) => Ok(ws.join("generated").join("src")),
        None => bail!(
            "no xynr workspace (a Cargo.toml with [workspace] next to generated/src) in {} or above; \
             run from inside the workspace or pass --out DIR",
            cwd.display()
        ),
    }
}

/// The modules `lib.rs` in `dir` lists (`pub mod nK;`), sorted; empty when there is no lib.rs.
pub fn listed_modules(dir: &Path) -> Result<Vec<usize>> {
    let path = dir.join("lib.rs");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(Vec::new());
    };
    let mut v: Vec<usize> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod n")?.strip_suffix(';')?.parse().ok())
        .collect();
    v.sort_unstable();
    Ok(v)
}

/// The modules `nK.rs` present in `dir`, sorted.
pub fn present_modules(dir: &Path) -> Result<Vec<usize>> {
    let mut v = Vec::new();
    if !dir.exists() {
        return Ok(v);
    }
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let name = e?.file_name().to_string_lossy().into_owned();
        if let Some(k) = name
            .strip_prefix('n')
            .and_then(|s| s.strip_suffix(".rs"))
            .and_then(|s| s.parse().ok())
        {
            v.push(k);
        }
    }
    v.sort_unstable();
    Ok(v)
}

fn sync(path: &Path, want: &str, mode: Mode, fix: &str) -> Result<()> {
    match mode {
        Mode::Check => {
            let have = std::fs::read_to_string(path).unwrap_or_default();
            if have != want {
                bail!(
                    "{} is stale (differs from what the generator emits): run `{fix}`",
                    path.display()
                );
            }
        }
        Mode::Write => {
            let have = std::fs::read_to_string(path).ok();
            if have.as_deref() != Some(want) {
                std::fs::write(path, want).with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
    }
    Ok(())
}

/// Writes or checks `dir/nN.rs` for the already emitted module and `dir/lib.rs`.
pub fn sync_module(dir: &Path, e: &Emitted, mode: Mode) -> Result<()> {
    if mode == Mode::Write {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for (name, text) in HAND_WRITTEN {
            let path = dir.join(name);
            if !path.exists() {
                std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
    }
    sync(&dir.join(format!("n{}.rs", e.n)), &e.source, mode, &command(e.n))?;
    let mut shipped = present_modules(dir)?;
    if !shipped.contains(&e.n) {
        shipped.push(e.n);
        shipped.sort_unstable();
    }
    let lib = lib_source(&shipped)?;
    sync(&dir.join("lib.rs"), &lib, mode, &command_all(&shipped))
}

/// Emits module `n` into `generated/src`, or checks that the committed files are fresh.
pub fn generate(n: usize, mode: Mode) -> Result<()> {
    let e = emit(n)?;
    sync_module(&default_dir()?, &e, mode)
}

/// The command that regenerates every module `lib.rs` lists.
pub fn command_all(ns: &[usize]) -> String {
    let list: Vec<String> = ns.iter().map(|n| n.to_string()).collect();
    format!("cargo run -p codegen -- --n {}", list.join(" "))
}

/// Builds module `n` and emits its C pair (pure: no filesystem access).
pub fn emit_c(n: usize) -> Result<crate::emit_c::CModule> {
    check_n(n)?;
    Ok(crate::emit_c::c_module(&build(n)))
}

/// `generated/c` of the workspace found at run time (next to [`default_dir`]'s `generated/src`).
pub fn default_c_dir() -> Result<PathBuf> {
    let src = default_dir()?;
    Ok(src.parent().map_or_else(|| PathBuf::from("c"), |g| g.join("c")))
}

/// The modules with an `xynr_nK.h` or `xynr_nK.c` in `dir`, sorted (what a bare `--lang c --check`
/// checks: the C files have no index like lib.rs).
pub fn present_c_modules(dir: &Path) -> Result<Vec<usize>> {
    let mut v = Vec::new();
    if !dir.exists() {
        return Ok(v);
    }
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let name = e?.file_name().to_string_lossy().into_owned();
        let k = name
            .strip_prefix("xynr_n")
            .and_then(|s| s.strip_suffix(".c").or_else(|| s.strip_suffix(".h")));
        if let Some(k) = k.and_then(|s| s.parse().ok()) {
            v.push(k);
        }
    }
    v.sort_unstable();
    v.dedup();
    Ok(v)
}

/// Writes or checks `dir/xynr_nN.h` and `dir/xynr_nN.c`, the module's tracker
/// `xynr_nN_tracker.{h,c}` and the shared `xynr_plan.{h,c}`, `xynr_arm.{h,c}` and
/// `xynr_serial.{h,c}`.
pub fn sync_c(dir: &Path, c: &crate::emit_c::CModule, mode: Mode) -> Result<()> {
    if mode == Mode::Write {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let fix = crate::emit_c::command(c.n);
    sync(&dir.join(c.header_name()), &c.header, mode, &fix)?;
    sync(&dir.join(c.source_name()), &c.source, mode, &fix)?;
    // the module's tracker, and the plan's jet and the arm's dynamics that every tracker shares
    let t = crate::emit_tracker::c_tracker(c.n);
    sync(&dir.join(t.header_name()), &t.header, mode, &fix)?;
    sync(&dir.join(t.source_name()), &t.source, mode, &fix)?;
    use crate::emit_tracker::{arm_header, arm_source, ARM_HEADER, ARM_SOURCE};
    use crate::emit_tracker::{plan_header, plan_source, PLAN_HEADER, PLAN_SOURCE};
    sync(&dir.join(PLAN_HEADER), &plan_header(), mode, &fix)?;
    sync(&dir.join(PLAN_SOURCE), &plan_source(), mode, &fix)?;
    sync(&dir.join(ARM_HEADER), &arm_header(), mode, &fix)?;
    sync(&dir.join(ARM_SOURCE), &arm_source(), mode, &fix)?;
    use crate::emit_serial::{serial_header, serial_source, SERIAL_HEADER, SERIAL_SOURCE};
    sync(&dir.join(SERIAL_HEADER), &serial_header(), mode, &fix)?;
    sync(&dir.join(SERIAL_SOURCE), &serial_source(), mode, &fix)
}

/// Emits the C pair of module `n` into `generated/c`, or checks that the committed files are fresh.
pub fn generate_c(n: usize, mode: Mode) -> Result<()> {
    let c = emit_c(n)?;
    sync_c(&default_c_dir()?, &c, mode)
}
