//! Keeps the README true: every `cargo run` line in its shell blocks is run here and must
//! succeed, and every `cp SRC DST` line's source must exist afterwards. The commands run in a
//! temporary copy of the workspace, never in the source tree: several of them write (`xynr paper`
//! into out/, `codegen --n 3` into generated/src/), and a test must not change the repository.
//! The copy's generated/src/ must still equal the committed one after the codegen commands.
//! (`cargo test --workspace` itself is what runs this file, so it is not re-run.)

use std::fs;
use std::path::Path;
use std::process::Command;

fn readme_commands(root: &Path) -> Vec<String> {
    let text = fs::read_to_string(root.join("README.md")).unwrap();
    let mut in_sh = false;
    let mut cmds = Vec::new();
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with("```") {
            in_sh = t == "```sh";
            continue;
        }
        if in_sh && (t.starts_with("cargo run") || t.starts_with("cp ")) {
            let cmd = t.split(" #").next().unwrap().trim().to_string();
            cmds.push(cmd);
        }
    }
    cmds
}

/// Copies the workspace's sources (everything but target/, out/ and .git) into `dst`, keeping
/// modification times so that cargo's fingerprints see unchanged files on the next run.
fn copy_tree(src: &Path, dst: &Path) {
    fs::create_dir_all(dst).unwrap();
    for entry in fs::read_dir(src).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name();
        if ["target", "out", ".git"].iter().any(|skip| name == *skip) {
            continue;
        }
        let (from, to) = (entry.path(), dst.join(&name));
        let kind = entry.file_type().unwrap();
        if kind.is_dir() {
            copy_tree(&from, &to);
        } else if kind.is_file() {
            fs::copy(&from, &to).unwrap();
            let modified = entry.metadata().unwrap().modified().unwrap();
            fs::File::options().write(true).open(&to).unwrap().set_modified(modified).unwrap();
        }
    }
}

/// The files of `dir` (one level) with their contents, sorted by name.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = fs::read_dir(dir).unwrap().map(|e| e.unwrap()).map(|e| (e.file_name().to_string_lossy().into_owned(), fs::read(e.path()).unwrap())).collect();
    v.sort();
    v
}

#[test]
fn every_readme_command_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").canonicalize().unwrap();
    let cmds = readme_commands(&root);
    assert!(cmds.len() >= 10, "found only {cmds:?}");
    // The copy and its target directory live in this checkout's target directory, not in a
    // machine-wide temp path: cargo names path crates by their path relative to the workspace,
    // so checkouts sharing a directory overwrite each other's `generated` and `runtime` there,
    // and a stale one can even look fresh. The target directory is the one the new-module
    // workflow test (codegen/tests/new_module_workflow.rs) builds in too, so CI compiles the
    // release dependencies once for both; it also keeps the outer `cargo test`'s lock free.
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let copy = tmp.join("readme-workspace");
    let _ = fs::remove_dir_all(&copy);
    copy_tree(&root, &copy);
    let target = tmp.join("copies-target");
    for cmd in cmds {
        let args: Vec<&str> = cmd.split_whitespace().collect();
        if args[0] == "cp" {
            assert!(copy.join(args[1]).is_file(), "README copies {}, which the commands before it did not produce", args[1]);
            continue;
        }
        let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .args(&args[1..])
            .current_dir(&copy)
            .env("CARGO_TARGET_DIR", &target)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README command failed: {cmd}\n--- stderr ---\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // The README's codegen commands rewrote generated/src/ in the copy: byte for byte the committed files.
    let (ours, theirs) = (contents(&root.join("generated/src")), contents(&copy.join("generated/src")));
    assert_eq!(ours.iter().map(|(n, _)| n).collect::<Vec<_>>(), theirs.iter().map(|(n, _)| n).collect::<Vec<_>>());
    for ((name, a), (_, b)) in ours.iter().zip(&theirs) {
        assert!(a == b, "generated/src/{name} differs after the README's codegen commands: the committed file is stale");
    }
    let _ = fs::remove_dir_all(&copy);
}
