//! The system C compiler for the tests that compile the committed C (`generated/c/`): finding
//! it, the strict flags every such test holds the C to, compiling files into objects, linking,
//! and building and loading a shared library that a test calls through FFI.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The flags every compile of the committed C uses: C99, optimised, every warning an error.
pub const FLAGS: [&str; 6] = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic"];

/// The C compiler the runtime builds with ([`runtime::app::native::c_compiler`]: `$CC` or
/// `cc`), if it runs (without one the C tests print why and pass).
pub fn compiler() -> Option<String> {
    let cc = runtime::app::native::c_compiler();
    let ok = Command::new(&cc)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some(cc)
}

/// The committed C: `generated/c/`.
pub fn c_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../generated/c")
        .canonicalize()
        .expect("generated/c exists")
}

/// Compiles `files` of `generated/c/` with [`FLAGS`] and `extra` into objects in `dir`, two at
/// a time (the machines have two cores); every file must compile warning-free.
pub fn compile(cc: &str, dir: &Path, files: &[String], extra: &[&str]) -> Vec<PathBuf> {
    let mut objs = Vec::new();
    for chunk in files.chunks(2) {
        let mut jobs = Vec::new();
        for f in chunk {
            let obj = dir.join(f.replace(".c", ".o"));
            let child = Command::new(cc)
                .args(FLAGS)
                .args(extra)
                .arg("-c")
                .arg(c_dir().join(f))
                .arg("-o")
                .arg(&obj)
                .stderr(Stdio::piped())
                .spawn()
                .expect("the C compiler starts");
            jobs.push((f, child));
            objs.push(obj);
        }
        for (f, child) in jobs {
            let o = child.wait_with_output().expect("the C compiler finishes");
            assert!(
                o.status.success(),
                "{f} does not compile cleanly with {cc} {FLAGS:?} {extra:?}:\n{}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    objs
}

/// Builds `out` from `args` (whatever the caller links: `-I` folders, sources, objects,
/// `-shared`) with [`FLAGS`] and libm; `what` says what failed to build in the panic message.
pub fn link<A: AsRef<OsStr>>(cc: &str, args: impl IntoIterator<Item = A>, out: &Path, what: &str) {
    let o = Command::new(cc)
        .args(FLAGS)
        .args(args)
        .arg("-o")
        .arg(out)
        .arg("-lm")
        .output()
        .expect("the C compiler starts");
    assert!(o.status.success(), "{what}:\n{}", String::from_utf8_lossy(&o.stderr));
}

/// Compiles `files` of `generated/c/` (position-independent, with [`FLAGS`]) into the shared
/// library `dir/name` and loads it. Loading runs no code: the committed C has no initialisers.
pub fn shared_library(cc: &str, dir: &Path, files: &[String], name: &str) -> libloading::Library {
    let objs = compile(cc, dir, files, &["-fPIC"]);
    let lib = dir.join(name);
    let mut args = vec![PathBuf::from("-shared")];
    args.extend(objs);
    link(cc, &args, &lib, &format!("{name} does not link"));
    // SAFETY: the library is the project's committed C, which runs nothing when loaded
    unsafe { libloading::Library::new(&lib) }.unwrap_or_else(|e| panic!("cannot load {}: {e}", lib.display()))
}
