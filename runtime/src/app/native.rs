//! Native code that `xynr bench` loads next to its own: the system C compiler building a shared
//! library, and one loader for shared libraries whose errors name the file and the symbol. The
//! emitted C (`--c`, `crate::app::bench::emitted_c`) and CasADi's C (`--casadi`, `crate::app::bench::casadi`)
//! both go through it.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};

/// The C compiler: `$CC` when set and not empty, else `cc`.
pub fn c_compiler() -> String {
    std::env::var("CC")
        .ok()
        .filter(|s| !s.trim().is_empty())
        .unwrap_or_else(|| "cc".into())
}

/// The flags of [`compile_shared`]: C99, `-O3` (the setting of CasADi's reference figures in
/// docs/math.md, and of `codegen/examples/c_bench.rs`), position-independent, shared; `$CFLAGS`
/// (split at whitespace) is appended, as `c_bench` does.
fn flags() -> Vec<String> {
    let mut f: Vec<String> = ["-std=c99", "-O3", "-fPIC", "-shared"].map(String::from).into();
    f.extend(
        std::env::var("CFLAGS")
            .unwrap_or_default()
            .split_whitespace()
            .map(String::from),
    );
    f
}

/// Compiles the C file `src` into the shared library `out` with [`c_compiler`] and returns the
/// command line it ran. The library is written under a temporary name in `out`'s directory and
/// renamed into place, so a failed compile leaves an earlier library as it was, and a process
/// that has the earlier one loaded keeps it.
pub fn compile_shared(src: &Path, out: &Path) -> Result<String> {
    compile_shared_with(&c_compiler(), src, out)
}

/// [`compile_shared`] with the compiler `cc`.
fn compile_shared_with(cc: &str, src: &Path, out: &Path) -> Result<String> {
    let dir = out.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let tmp = tempfile::Builder::new()
        .prefix(".compiling-")
        .suffix(".so")
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
    let flags = flags();
    let o = Command::new(cc)
        .args(&flags)
        .arg("-o")
        .arg(tmp.path())
        .arg(src)
        .arg("-lm")
        .output();
    let line = format!("{cc} {} -o {} {} -lm", flags.join(" "), out.display(), src.display());
    let o = match o {
        Ok(o) => o,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            bail!("no C compiler: `{cc}` was not found; install one (gcc or clang) or set $CC to its name")
        }
        Err(e) => return Err(e).with_context(|| format!("cannot run the C compiler `{cc}`")),
    };
    if !o.status.success() {
        bail!("`{line}` failed:\n{}", String::from_utf8_lossy(&o.stderr));
    }
    tmp.persist(out)
        .with_context(|| format!("cannot move the compiled library to {}", out.display()))?;
    Ok(line)
}

/// A loaded shared library; the symbols read from it stay valid while it lives.
pub struct Library {
    lib: libloading::Library,
    path: PathBuf,
}

impl Library {
    /// Loads `path`; the error names the file.
    ///
    /// # Safety
    /// Loading runs the library's initialisers: `path` must be a library that runs no code when
    /// loaded, as C the project compiled or CasADi generated does.
    pub unsafe fn open(path: &Path) -> Result<Self> {
        let lib = libloading::Library::new(path).with_context(|| format!("cannot load {}", path.display()))?;
        Ok(Library {
            lib,
            path: path.to_path_buf(),
        })
    }

    /// The function `name` as `T`; the error names the symbol and the file.
    ///
    /// # Safety
    /// `T` must be the symbol's C signature, and the value must not outlive `self`.
    pub unsafe fn get<T: Copy>(&self, name: &str) -> Result<T> {
        let sym = format!("{name}\0");
        let f: libloading::Symbol<T> = self
            .lib
            .get(sym.as_bytes())
            .with_context(|| format!("{}: no symbol {name}", self.path.display()))?;
        Ok(*f)
    }

    /// The file it was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_compiler_is_named_and_leaves_no_library() {
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("x.c");
        std::fs::write(&src, "int x(void) { return 1; }\n").unwrap();
        let out = dir.path().join("libx.so");
        let e = compile_shared_with("/nonexistent/xynr-cc", &src, &out).unwrap_err();
        let msg = format!("{e:#}");
        assert!(msg.contains("no C compiler") && msg.contains("$CC"), "{msg}");
        assert!(!out.exists());
        // nothing half-written is left behind either
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_failed_compile_keeps_the_earlier_library() {
        let cc = c_compiler();
        if Command::new(&cc).arg("--version").output().is_err() {
            println!("SKIPPED: no C compiler ({cc})");
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let (good, bad) = (dir.path().join("good.c"), dir.path().join("bad.c"));
        std::fs::write(&good, "int xynr_answer(void) { return 42; }\n").unwrap();
        std::fs::write(&bad, "int xynr_answer(void) { return }\n").unwrap();
        let out = dir.path().join("libanswer.so");
        compile_shared_with(&cc, &good, &out).unwrap();
        let before = std::fs::read(&out).unwrap();
        let e = compile_shared_with(&cc, &bad, &out).unwrap_err();
        assert!(format!("{e:#}").contains("failed"), "{e:#}");
        assert_eq!(std::fs::read(&out).unwrap(), before);
        // SAFETY: the library was compiled above from one function without initialisers.
        unsafe {
            let lib = Library::open(&out).unwrap();
            let f: unsafe extern "C" fn() -> i32 = lib.get("xynr_answer").unwrap();
            assert_eq!(f(), 42);
            let e = lib.get::<unsafe extern "C" fn() -> i32>("xynr_question").err().unwrap();
            assert!(format!("{e:#}").contains("no symbol xynr_question"), "{e:#}");
        }
    }
}
