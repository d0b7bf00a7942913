//! Keeps the README true: every `cargo run` line in its shell blocks is run here and must
//! succeed, and every `cp SRC DST` line's source must exist afterwards (copying over the
//! committed figures in a test would change the repository, so only the source is checked).
//! (`cargo test --workspace` itself is what runs this file, so it is not re-run.)

use std::path::Path;
use std::process::Command;

fn readme_commands() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("README.md")).unwrap();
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

#[test]
fn every_readme_command_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").canonicalize().unwrap();
    let cmds = readme_commands();
    assert!(cmds.len() >= 10, "found only {cmds:?}");
    // A separate target directory: the outer `cargo test` may hold the lock on its own. One per
    // checkout (inside its target directory), not one per machine: cargo names path crates by
    // their path relative to the workspace, so checkouts sharing a directory overwrite each
    // other's `generated` and `runtime` there, and a stale one can even look fresh.
    let target = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("readme-target");
    for cmd in cmds {
        let args: Vec<&str> = cmd.split_whitespace().collect();
        if args[0] == "cp" {
            assert!(root.join(args[1]).is_file(), "README copies {}, which the commands before it did not produce", args[1]);
            continue;
        }
        let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .args(&args[1..])
            .current_dir(&root)
            .env("CARGO_TARGET_DIR", &target)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README command failed: {cmd}\n--- stderr ---\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
