//! Keeps the documentation true: every `cargo run` line in the shell blocks of README.md and of
//! every docs/*.md is run here and must succeed, and every `cp SRC DST` line's source must exist
//! afterwards. The C lines too: the one ```c block of these files is written to `example.c`, and
//! the `cc ...` and `./example` lines are run (`cc` replaced by `$CC` when set; skipped, saying
//! so, when there is no C compiler), and the file with the block must say what it prints. A
//! command shown in several files runs once, at its first appearance (README first, then docs/
//! by name), so linking a command from a second page costs CI nothing. The commands run in a
//! temporary copy of the workspace, never in the source tree: several of them write
//! (`xynr paper` into out/, `codegen --n 3` into generated/src/, `--lang c` into generated/c/),
//! and a test must not change the repository. The copy's generated/src/ and generated/c/ must
//! still equal the committed ones after the codegen commands.
//! (`cargo test --workspace` itself is what runs this file, and `cargo build -p generated
//! --no-default-features` is a line of .ci/run, so neither is re-run.)
//!
//! The quoted outputs are kept true the same way: every ```text block must follow a comment
//! `<!-- output: ARGS -->` naming the `xynr` command whose output it shows (`ARGS` as after
//! `cargo run --release -p runtime --`; `| replace "A" "B"` clauses run it on a copy of its
//! scenario with A replaced by B; `file PATH` quotes a file the commands before it wrote). The
//! commands run in order, in a temporary folder holding a copy of scenarios/, with this test
//! build's `xynr` (optimised like the release one), stdout and stderr together; the block must
//! appear in what the command printed, with wall-clock timings masked.

use std::fs;
use std::path::Path;
use std::process::Command;

/// The documentation files whose commands are run: README.md, then docs/*.md by name.
fn documents(root: &Path) -> Vec<(String, String)> {
    let mut docs: Vec<_> = fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .map(|p| format!("docs/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    docs.sort();
    std::iter::once("README.md".to_string())
        .chain(docs)
        .map(|name| {
            let text = fs::read_to_string(root.join(&name)).unwrap();
            (name, text)
        })
        .collect()
}

/// The one ```c block (the C example) of the documents, and the name of the file it is in.
fn c_example(docs: &[(String, String)]) -> (String, String) {
    let blocks: Vec<_> = docs
        .iter()
        .filter_map(|(name, text)| {
            let start = text.find("```c\n")? + 5;
            let len = text[start..].find("```").unwrap();
            Some((name.clone(), text[start..start + len].to_string()))
        })
        .collect();
    assert_eq!(
        blocks.len(),
        1,
        "expected one ```c block in README.md and docs/*.md, found it in {:?}",
        blocks.iter().map(|(n, _)| n).collect::<Vec<_>>()
    );
    blocks.into_iter().next().unwrap()
}

/// The C compiler: `$CC` or `cc`, if it runs.
fn c_compiler() -> Option<String> {
    let cc = std::env::var("CC")
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "cc".into());
    Command::new(&cc)
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|_| cc)
}

/// The runnable lines of one document's ```sh blocks, trailing `# comment` removed.
fn commands(text: &str) -> Vec<String> {
    let mut in_sh = false;
    let mut cmds = Vec::new();
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with("```") {
            in_sh = t == "```sh";
            continue;
        }

        if in_sh && (t.starts_with("cargo run") || t.starts_with("cp ") || t.starts_with("cc ") || t.starts_with("./"))
        {
            let cmd = t.split(" #").next().unwrap().trim().to_string();
            cmds.push(cmd);
        }
    }
    cmds
}

/// One quoted output: the document, the line of its ```text block, the marker's words and the
/// block's text.
struct Quoted {
    doc: String,
    line: usize,
    marker: String,
    text: String,
}

/// The ```text blocks of a document with the `<!-- output: ... -->` marker before each (the last
/// non-blank line above the block); a block without one is an error naming it.
fn quoted_outputs(doc: &str, text: &str) -> Vec<Quoted> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim() != "```text" {
            i += 1;
            continue;
        }
        let above = lines[..i]
            .iter()
            .rev()
            .find(|l| !l.trim().is_empty())
            .map_or("", |l| l.trim());
        let marker = above
            .strip_prefix("<!-- output:")
            .and_then(|m| m.strip_suffix("-->"))
            .unwrap_or_else(|| {
                panic!(
                    "{doc}:{}: a ```text block must follow `<!-- output: ARGS -->`, the xynr command whose output it quotes",
                    i + 1
                )
            })
            .trim()
            .to_string();
        let len = lines[i + 1..].iter().position(|l| l.trim() == "```").unwrap();
        found.push(Quoted {
            doc: doc.to_string(),
            line: i + 1,
            marker,
            text: lines[i + 1..i + 1 + len].join("\n"),
        });
        i += len + 2;
    }
    found
}

/// Wall-clock timings masked: the number in "in 0.06 s" and "round(s), 0.037 s".
fn mask_timings(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    'scan: while !rest.is_empty() {
        for prefix in ["in ", "round(s), "] {
            if let Some(after) = rest.strip_prefix(prefix) {
                let digits = after
                    .find(|c: char| !(c.is_ascii_digit() || c == '.'))
                    .unwrap_or(after.len());
                if digits > 0 && after[digits..].starts_with(" s") {
                    out.push_str(prefix);
                    out.push_str("<time>");
                    rest = &after[digits..];
                    continue 'scan;
                }
            }
        }
        let c = rest.chars().next().unwrap();
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// The marker's command split into words, each `"..."` one word (with `\n` a line break).
fn words(marker: &str) -> Vec<String> {
    let mut v = Vec::new();
    let mut chars = marker.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c == ' ' {
            chars.next();
        } else if c == '"' {
            chars.next();
            let mut w = String::new();
            while let Some(c) = chars.next() {
                match c {
                    '"' => break,
                    '\\' if chars.peek() == Some(&'n') => {
                        chars.next();
                        w.push('\n');
                    }
                    c => w.push(c),
                }
            }
            v.push(w);
        } else {
            let mut w = String::new();
            while let Some(&c) = chars.peek() {
                if c == ' ' {
                    break;
                }
                w.push(c);
                chars.next();
            }
            v.push(w);
        }
    }
    v
}

/// What the marker's command prints (stdout and stderr in the order written), run in `dir` with
/// the release binary `xynr`; or the file it names.
fn marked_output(marker: &str, xynr: &Path, dir: &Path, k: usize) -> String {
    let w = words(marker);
    if w[0] == "file" {
        return fs::read_to_string(dir.join(&w[1])).unwrap_or_else(|e| panic!("{}: {e}", w[1]));
    }
    let split = w.iter().position(|x| x == "|").unwrap_or(w.len());
    let mut args = w[..split].to_vec();
    let mut edits = w[split..].chunks(4);
    let mut edited = None;
    for e in edits.by_ref() {
        assert!(
            e.len() == 4 && e[0] == "|" && e[1] == "replace",
            "bad edit in {marker:?}"
        );
        let file = args
            .iter()
            .position(|a| a.ends_with(".toml"))
            .expect("a scenario to edit");
        let text = edited
            .take()
            .unwrap_or_else(|| fs::read_to_string(dir.join(&args[file])).unwrap());
        assert!(text.contains(&e[2]), "{marker:?}: {:?} is not in {}", e[2], args[file]);
        edited = Some(text.replace(&e[2], &e[3]));
    }
    if let Some(text) = edited {
        let file = args.iter().position(|a| a.ends_with(".toml")).unwrap();
        let copy = format!("quoted-{k}.toml");
        fs::write(dir.join(&copy), text).unwrap();
        args[file] = copy;
    }
    let log = dir.join(format!("quoted-{k}.log"));
    let f = fs::File::create(&log).unwrap();
    Command::new(xynr)
        .args(&args)
        .current_dir(dir)
        .stdout(f.try_clone().unwrap())
        .stderr(f)
        .status()
        .unwrap();
    fs::read_to_string(&log).unwrap()
}

/// Every document's commands in order, each distinct command once (where it first appears).
fn all_commands(docs: &[(String, String)]) -> Vec<(String, String)> {
    let mut seen = std::collections::HashSet::new();
    let mut cmds = Vec::new();
    for (name, text) in docs {
        for cmd in commands(text) {
            if seen.insert(cmd.clone()) {
                cmds.push((name.clone(), cmd));
            }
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
            fs::File::options()
                .write(true)
                .open(&to)
                .unwrap()
                .set_modified(modified)
                .unwrap();
        }
    }
}

/// The files of `dir` (one level) with their contents, sorted by name.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn every_documented_command_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").canonicalize().unwrap();
    let docs = documents(&root);
    let cmds = all_commands(&docs);
    assert!(cmds.len() >= 10, "found only {cmds:?}");
    let (c_doc, c_text) = c_example(&docs);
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
    fs::write(copy.join("example.c"), c_text).unwrap();
    let cc = c_compiler();
    let mut ran_c = 0;
    for (doc, cmd) in cmds {
        // Each command's wall time, for `cargo test -p runtime --test readme -- --nocapture`.
        let started = std::time::Instant::now();
        let args: Vec<&str> = cmd.split_whitespace().collect();
        if args[0] == "cp" {
            assert!(
                copy.join(args[1]).is_file(),
                "{doc} copies {}, which the commands before it did not produce",
                args[1]
            );
            continue;
        }
        if args[0] == "cc" || args[0].starts_with("./") {
            let Some(cc) = &cc else {
                println!("SKIPPED (no C compiler: $CC or cc): {cmd}");
                continue;
            };
            let program = if args[0] == "cc" {
                cc.clone()
            } else {
                copy.join(args[0]).display().to_string()
            };
            let out = Command::new(&program)
                .args(&args[1..])
                .current_dir(&copy)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{doc}: command failed: {cmd}\n--- stdout ---\n{}\n--- stderr ---\n{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            // The example prints what the page with the example says it prints.
            if args[0].starts_with("./") {
                let said = String::from_utf8_lossy(&out.stdout).trim().to_string();
                let text = &docs.iter().find(|(name, _)| *name == c_doc).unwrap().1;
                assert!(
                    text.contains(&format!("It prints `{said}`")),
                    "{c_doc} does not say the example prints `{said}`"
                );
            }
            ran_c += 1;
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
            "{doc}: command failed: {cmd}\n--- stderr ---\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        println!("{:7.1} s  {doc}: {cmd}", started.elapsed().as_secs_f64());
    }
    assert!(
        cc.is_none() || ran_c >= 2,
        "the cc and ./example lines of {c_doc} were not found"
    );

    // The documented codegen commands rewrote generated/src/ and generated/c/ in the copy: byte for
    // byte the committed files.
    for dir in ["generated/src", "generated/c"] {
        let (ours, theirs) = (contents(&root.join(dir)), contents(&copy.join(dir)));
        assert_eq!(
            ours.iter().map(|(n, _)| n).collect::<Vec<_>>(),
            theirs.iter().map(|(n, _)| n).collect::<Vec<_>>()
        );
        for ((name, a), (_, b)) in ours.iter().zip(&theirs) {
            assert!(
                a == b,
                "{dir}/{name} differs after the documented codegen commands: the committed file is stale"
            );
        }
    }
    let _ = fs::remove_dir_all(&copy);
}

#[test]
fn every_quoted_output_is_what_its_command_prints() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").canonicalize().unwrap();
    let docs = documents(&root);
    let quoted: Vec<Quoted> = docs
        .iter()
        .flat_map(|(name, text)| quoted_outputs(name, text))
        .collect();
    assert!(quoted.len() >= 10, "found only {} quoted outputs", quoted.len());
    let dir = tempfile::tempdir().unwrap();
    copy_tree(&root.join("scenarios"), &dir.path().join("scenarios"));
    let xynr = Path::new(env!("CARGO_BIN_EXE_xynr"));
    let mut stale = Vec::new();
    for (k, q) in quoted.iter().enumerate() {
        let started = std::time::Instant::now();
        let got = marked_output(&q.marker, xynr, dir.path(), k);
        if !mask_timings(&got).contains(&mask_timings(&q.text)) {
            stale.push(format!(
                "{}:{}: the block is not what `xynr {}` prints, which is:\n{got}",
                q.doc, q.line, q.marker
            ));
        }
        println!(
            "{:7.1} s  {}: xynr {}",
            started.elapsed().as_secs_f64(),
            q.doc,
            q.marker
        );
    }
    assert!(stale.is_empty(), "{}", stale.join("\n\n"));
}

/// A heading typed inside a ```sh block renders as one of its commands' comments and drops out
/// of the page's outline.
#[test]
fn no_heading_sits_inside_a_shell_block() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").canonicalize().unwrap();
    for (name, text) in documents(&root) {
        let mut in_sh = false;
        for (k, line) in text.lines().enumerate() {
            if line.trim().starts_with("```") {
                in_sh = line.trim() == "```sh";
            } else {
                assert!(
                    !(in_sh && line.starts_with("## ")),
                    "{name}:{}: a heading inside a ```sh block: {line:?}",
                    k + 1
                );
            }
        }
    }
}
