//! Freshness: `generated/` is exactly what the generator emits today (rust-analyzer style
//! `generate(n, Mode::Check)`). On failure the message names the command to run. Also: the
//! workspace is found at run time, and a bare `--check` checks every module lib.rs lists.

use std::path::Path;
use std::process::Command;

use codegen::files::{command_all, default_dir, emit, listed_modules, present_modules};
use codegen::{generate, Mode};

#[test]
fn generated_modules_are_fresh() {
    let dir = default_dir().unwrap();
    let shipped = present_modules(&dir).unwrap();
    assert_eq!(
        shipped,
        generated::SHIPPED,
        "generated/src/lib.rs does not list the nN.rs files present"
    );
    assert_eq!(listed_modules(&dir).unwrap(), generated::SHIPPED);
    for &n in generated::SHIPPED {
        if let Err(e) = generate(n, Mode::Check) {
            panic!("{e:#}\n(or regenerate all: `{}`)", command_all(generated::SHIPPED));
        }
    }
}

#[test]
fn emission_is_deterministic() {
    for n in 1..=3 {
        let a = emit(n).unwrap().source;
        let b = emit(n).unwrap().source;
        assert!(a == b, "two emissions for n = {n} differ");
    }
}

#[test]
fn bad_arguments_give_clear_errors() {
    let e = emit(0).err().expect("n = 0 is rejected").to_string();
    assert!(e.contains("at least one passive link"), "{e}");
    let e = emit(9).err().expect("n = 9 is rejected").to_string();
    assert!(e.contains("too large"), "{e}");
    let m = emit(1).unwrap();
    let bad = std::path::Path::new("/proc/xynr-codegen-unwritable");
    let e = codegen::files::sync_module(bad, &m, Mode::Write).expect_err("unwritable dir is rejected");
    assert!(format!("{e:#}").contains("cannot"), "{e:#}");
}

fn codegen() -> Command {
    Command::new(env!("CARGO_BIN_EXE_codegen"))
}

/// `codegen --check` with no `--n` checks every module of lib.rs (here: the committed ones, fresh).
#[test]
fn bare_check_checks_every_listed_module() {
    let o = codegen().arg("--check").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains(&format!("checking n = {:?}", generated::SHIPPED)), "{err}");
    // Without --check, --n is required and the message says so.
    let o = codegen().output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--n N is required"));
}

/// The output directory comes from where the binary runs, never from where it was built: a
/// minimal workspace elsewhere gets the files, found through CARGO_MANIFEST_DIR or, without it,
/// by walking up from the current directory. A stale file there fails a bare `--check`.
#[test]
fn the_workspace_is_found_at_run_time() {
    let tmp = std::env::temp_dir().join(format!("xynr-codegen-ws-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let deep = tmp.join("codegen").join("src");
    std::fs::create_dir_all(&deep).unwrap();
    std::fs::create_dir_all(tmp.join("generated").join("src")).unwrap();
    std::fs::write(tmp.join("Cargo.toml"), "[workspace]\nmembers = []\n").unwrap();
    let has = |p: &Path| p.exists();
    // 1. From cargo's CARGO_MANIFEST_DIR (what `cargo run -p codegen` sets), any current dir.
    let o = codegen()
        .args(["--n", "1"])
        .env("CARGO_MANIFEST_DIR", tmp.join("codegen"))
        .current_dir("/")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        has(&tmp.join("generated/src/n1.rs"))
            && has(&tmp.join("generated/src/lib.rs"))
            && has(&tmp.join("generated/src/contract.rs"))
    );
    // 2. Without it: walk up from the current directory.
    let o = codegen()
        .args(["--n", "2"])
        .env_remove("CARGO_MANIFEST_DIR")
        .current_dir(&deep)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(has(&tmp.join("generated/src/n2.rs")));
    let lib = std::fs::read_to_string(tmp.join("generated/src/lib.rs")).unwrap();
    assert!(lib.contains("pub mod n1;") && lib.contains("pub mod n2;"), "{lib}");
    // 3. A bare --check there checks n = 1 and 2 and names the fix for a stale file.
    std::fs::write(tmp.join("generated/src/n2.rs"), "// stale\n").unwrap();
    let o = codegen()
        .arg("--check")
        .env_remove("CARGO_MANIFEST_DIR")
        .current_dir(&deep)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("checking n = [1, 2]") && err.contains("cargo run -p codegen -- --n 2"),
        "{err}"
    );
    // 4. Outside any workspace: a clear error naming --out.
    let o = codegen()
        .args(["--n", "1"])
        .env_remove("CARGO_MANIFEST_DIR")
        .current_dir("/")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out"));
    let _ = std::fs::remove_dir_all(&tmp);
}
