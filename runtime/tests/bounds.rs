//! Work that would run away or mislead is refused before it starts, naming the field and the
//! fix: a CSV projected above its bound, an absurd `--threads`, a tracking start at a
//! singularity, poles too slow to converge, and a `[robust]` table that any one command refuses.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BASE: &str = include_str!("../../scenarios/paper-tracking-no-gravity.toml");

fn write(dir: &Path, text: &str) -> PathBuf {
    let f = dir.join("s.toml");
    std::fs::write(&f, text).unwrap();
    f
}

fn xynr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xynr")).args(args).output().unwrap()
}

/// Runs `args` and asserts it fails with stderr containing every one of `needles`.
fn refused(args: &[&str], needles: &[&str]) {
    let o = xynr(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} succeeded: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {n:?} missing from: {err}");
    }
}

#[test]
fn a_runaway_csv_is_refused_and_check_projects_it() {
    let d = tempfile::tempdir().unwrap();
    // 1e-7 s over 10 s: 1e8 rows of 43 columns, about 86 GB
    let f = write(d.path(), &BASE.replace("dt = 0.001", "dt = 1e-7"));
    let out = d.path().join("o");
    refused(
        &["run", f.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-plots"],
        &["sim.dt", "sim.csv_every", "GB", "--max-csv-gb"],
    );
    assert!(!out.join("paper-tracking-no-gravity.csv").exists());
    let ok = write(d.path(), BASE);
    let o = xynr(&["check", ok.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.contains("CSV: 10001 rows of 43 columns, about 8.6 MB"), "{text}");
}

#[test]
fn an_absurd_thread_count_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), BASE);
    refused(
        &[
            "robust",
            f.to_str().unwrap(),
            "--quick",
            "--threads",
            "100000",
            "--out",
            d.path().join("o").to_str().unwrap(),
        ],
        &["--threads 100000", "--threads 0"],
    );
}

#[test]
fn a_start_at_a_singularity_is_refused_by_check_and_run() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    let zero = BASE.replace("poles = [-2.0]", "poles = [-2.0]\nzeta = [0.0, 0.0, 0.0, 0.0]");
    let right_angle = BASE.replace(
        "start = { x0 = 0.9, y0 = 1.1, theta = [0.0, 0.39269908169872414] }",
        "start = { x0 = 0.9, y0 = 1.1, theta = [0.0, 1.5707963267948966] }",
    );
    for (text, field) in [(zero, "track.zeta[0]"), (right_angle, "track.start.theta")] {
        let f = write(d.path(), &text);
        refused(&["check", f.to_str().unwrap()], &[field, "t = 0"]);
        refused(
            &["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()],
            &[field, "t = 0"],
        );
        refused(
            &["robust", f.to_str().unwrap(), "--quick", "--out", out.to_str().unwrap()],
            &[field],
        );
    }
    assert!(!out.join("paper-tracking-no-gravity-robust.csv").exists());
}

#[test]
fn very_slow_poles_are_refused_as_slow() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), &BASE.replace("poles = [-2.0]", "poles = [-1e-100]"));
    refused(&["check", f.to_str().unwrap()], &["track.poles[0]", "too slow"]);
}

#[test]
fn every_command_validates_robust_alike() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), &format!("{BASE}\n[robust]\npoints = 100000\n"));
    let (file, out) = (f.to_str().unwrap(), d.path().join("o"));
    let out = out.to_str().unwrap();
    for args in [
        vec!["check", file],
        vec!["run", file, "--out", out, "--no-plots"],
        vec!["robust", file, "--out", out],
        vec!["robust", file, "--quick", "--out", out],
    ] {
        refused(&args, &["robust.points", "1..=1001"]);
    }
}
