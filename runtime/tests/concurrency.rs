//! Runs started at once into one `--out` (as `xargs -P` or `make -j` start them): every run's
//! entry stays in index.html, and every CSV is one run's complete output with its exit status
//! telling the truth, whatever the interleaving.

use std::path::Path;
use std::process::{Child, Command, Stdio};

const BASE: &str = include_str!("../../scenarios/paper-tracking-no-gravity.toml");

/// The paper's no-gravity tracking run, sampled coarsely (cheap) under another name.
fn scenario(name: &str, dt: &str) -> String {
    BASE.replace("name = \"paper-tracking-no-gravity\"", &format!("name = \"{name}\""))
        .replace("dt = 0.001", &format!("dt = {dt}"))
}

fn start(file: &Path, out: &Path, plots: bool) -> Child {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xynr"));
    c.args(["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    if !plots {
        c.arg("--no-plots");
    }
    c.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()
}

/// Waits for `child`; returns its stderr after asserting it succeeded.
fn finish(child: Child) -> String {
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    err
}

/// Checks that `csv` is one complete run's output: a header, rows of the header's width with
/// time increasing, one self-check line last; returns the number of rows.
fn complete_rows(csv: &Path) -> usize {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let width = lines.next().unwrap().split(',').count();
    let (mut rows, mut checks, mut t_prev) = (0, 0, f64::NEG_INFINITY);
    for line in lines {
        if line.starts_with("# self-check") {
            checks += 1;
            continue;
        }
        assert_eq!(checks, 0, "{}: a row after the self-check line", csv.display());
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(
            fields.len(),
            width,
            "{}: a row of {} fields",
            csv.display(),
            fields.len()
        );
        let t: f64 = fields[0].parse().unwrap();
        assert!(t > t_prev, "{}: time runs backwards at {t}", csv.display());
        t_prev = t;
        rows += 1;
    }
    assert_eq!(checks, 1, "{}: {checks} self-check lines", csv.display());
    rows
}

fn leftovers(out: &Path) -> Vec<String> {
    std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".partial") || n.contains("write-test"))
        .collect()
}

/// How often the eight runs are repeated: each run draws its 14 figures of 101 rows, about 3 s
/// a repeat on two cores, so fifteen keep the test under a minute (twenty took 66 s); without
/// the lock and the rebuild from disk, four runs lost entries in two of six repeats.
const REPEATS: usize = 15;

/// Eight runs of different names into one folder, [`REPEATS`] times: each time every run
/// succeeds, and index.html and the manifest list all eight.
#[test]
fn eight_runs_at_once_keep_every_entry() {
    let root = tempfile::tempdir().unwrap();
    let names: Vec<String> = (0..8).map(|k| format!("c{k}")).collect();
    let files: Vec<_> = names
        .iter()
        .map(|n| {
            let f = root.path().join(format!("{n}.toml"));
            std::fs::write(&f, scenario(n, "0.1")).unwrap();
            f
        })
        .collect();
    for rep in 0..REPEATS {
        let out = root.path().join(format!("out{rep}"));
        let children: Vec<Child> = files.iter().map(|f| start(f, &out, true)).collect();
        children.into_iter().for_each(|c| drop(finish(c)));
        let index = std::fs::read_to_string(out.join("index.html")).unwrap();
        let manifest = std::fs::read_to_string(out.join(".xynr-runs")).unwrap();
        for n in &names {
            assert!(
                index.contains(&format!("<h2 id=\"{n}\">")),
                "repeat {rep}: {n} lost from index.html"
            );
            assert!(
                manifest.lines().any(|l| l == n),
                "repeat {rep}: {n} lost from .xynr-runs"
            );
            assert_eq!(complete_rows(&out.join(format!("{n}.csv"))), 101);
            assert!(out.join(n).join("states.png").metadata().unwrap().len() > 0);
        }
        assert!(leftovers(&out).is_empty(), "{:?}", leftovers(&out));
    }
}

/// Two runs of the same name with different content into one folder: both succeed, and the CSV
/// is one of the two, complete (its row count is one of theirs), never a mixture.
#[test]
fn same_name_pairs_leave_one_complete_csv() {
    let root = tempfile::tempdir().unwrap();
    let (a, b) = (root.path().join("a.toml"), root.path().join("b.toml"));
    std::fs::write(&a, scenario("twin", "0.02")).unwrap();
    std::fs::write(&b, scenario("twin", "0.025")).unwrap();
    for rep in 0..4 {
        let out = root.path().join(format!("out{rep}"));
        // with figures every other time, so the figure folders and the index race too
        let plots = rep % 2 == 1;
        let (ca, cb) = (start(&a, &out, plots), start(&b, &out, plots));
        let (ea, eb) = (finish(ca), finish(cb));
        assert!(ea.contains("(501 rows)") && eb.contains("(401 rows)"), "{ea}\n{eb}");
        let rows = complete_rows(&out.join("twin.csv"));
        assert!(rows == 501 || rows == 401, "repeat {rep}: {rows} rows");
        assert!(leftovers(&out).is_empty(), "{:?}", leftovers(&out));
        if plots {
            let index = std::fs::read_to_string(out.join("index.html")).unwrap();
            assert_eq!(index.matches("<h2 id=\"twin\">").count(), 1);
        }
    }
}
