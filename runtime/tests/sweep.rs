//! `xynr sweep` and `xynr merge`: the shards of a sweep merge into the unsharded table byte for
//! byte for any shard count and thread count, a point that fails is a row with its error, a
//! robust-scored point matches `xynr robust`, and every bad flag is refused by name.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BASE: &str = include_str!("../../scenarios/paper-tracking-no-gravity.toml");

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("xynr-sweep-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn xynr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xynr")).args(args).output().unwrap()
}

fn ok(args: &[&str]) -> Output {
    let out = xynr(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Fails, with one line on stderr that contains every one of `words`.
fn refused(args: &[&str], words: &[&str]) {
    let out = xynr(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(
        err.starts_with("error: ") && !err.contains("panicked"),
        "{args:?}: {err}"
    );
    for w in words {
        assert!(err.contains(w), "{args:?}: {w:?} not in {err}");
    }
}

/// A short, coarse variant of the paper's tracking scenario.
fn scenario(d: &Path) -> String {
    let f = d.join("s.toml");
    std::fs::write(
        &f,
        BASE.replace("dt = 0.001", "dt = 0.01")
            .replace("duration = 10.0", "duration = 6.0"),
    )
    .unwrap();
    f.display().to_string()
}

fn table(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("paper-tracking-no-gravity-sweep.csv")).unwrap()
}

/// Two durations × three rods, one rod refused by validation: six points, two failed rows.
const VARY: [&str; 4] = [
    "--vary",
    "plan.duration=[5.0, 6.0]",
    "--vary",
    "robot.passive[1].rod=[-1.0, 0.9, 1.1]",
];

#[test]
fn shards_merge_into_the_unsharded_table_byte_for_byte() {
    let d = tmpdir("shards");
    let file = scenario(&d);
    let whole = d.join("whole");
    let mut args = vec!["sweep", &file];
    args.extend(VARY);
    let w = whole.to_str().unwrap();
    ok(&[&args[..], &["--threads", "2", "--out", w]].concat());
    let text = table(&whole);
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("# xynr sweep of paper-tracking-no-gravity: 6 points, fingerprint "),
        "{text}"
    );
    assert_eq!(
        lines[1],
        "point,plan.duration,robot.passive[1].rod,status,max_error,final_error,residual,peak_a,min_zeta,t_star,cost,robust_score,error"
    );
    assert_eq!(lines.len(), 8, "{text}");
    for (i, l) in lines[2..].iter().enumerate() {
        let c: Vec<&str> = l.splitn(4, ',').collect();
        assert_eq!(c[0], i.to_string());
        assert_eq!(c[1], ["5.0", "6.0"][i / 3]);
        assert_eq!(c[2], ["-1.0", "0.9", "1.1"][i % 3]);
        if i % 3 == 0 {
            assert!(
                l.contains(",failed,") && l.contains("robot.passive[1].rod: must be positive"),
                "{l}"
            );
        } else {
            // a run that checked itself, with its numbers
            assert!(c[3].starts_with("ok,"), "{l}");
            let max: f64 = c[3].split(',').nth(1).unwrap().parse().unwrap();
            assert!(max > 0.01 && max < 1.0, "{l}");
        }
    }
    assert!(std::fs::read_to_string(whole.join("index.html"))
        .unwrap()
        .contains("paper-tracking-no-gravity-sweep/outputs.png"));
    for n in [2usize, 4, 7] {
        let mut dirs = Vec::new();
        // given in reverse order, and with shards beyond the points (n = 7: shard 7 is empty)
        for k in (1..=n).rev() {
            let dir = d.join(format!("s{n}-{k}"));
            let shard = format!("{k}/{n}");
            ok(&[
                &args[..],
                &["--shard", &shard, "--threads", "1", "--out", dir.to_str().unwrap()],
            ]
            .concat());
            dirs.push(dir.display().to_string());
        }
        let m = d.join(format!("m{n}"));
        let mut margs: Vec<&str> = vec!["merge"];
        margs.extend(dirs.iter().map(String::as_str));
        ok(&[&margs[..], &["--out", m.to_str().unwrap()]].concat());
        assert_eq!(table(&m), text, "{n} shards");
        // a missing shard is named
        refused(
            &[&margs[..n], &["--out", m.to_str().unwrap()]].concat(),
            &["shard 1/", "missing"],
        );
    }
    // a shard of another sweep (another vary list) is refused by its fingerprint
    let other = d.join("other");
    ok(&[
        "sweep",
        &file,
        "--vary",
        "plan.duration=[5.0, 6.0]",
        "--shard",
        "2/2",
        "--out",
        other.to_str().unwrap(),
    ]);
    refused(
        &[
            "merge",
            d.join("s2-1").to_str().unwrap(),
            other.to_str().unwrap(),
            "--out",
            d.join("x").to_str().unwrap(),
        ],
        &["another sweep", "fingerprint"],
    );
}

#[test]
fn a_robust_point_scores_as_xynr_robust() {
    let d = tmpdir("robust");
    let file = scenario(&d);
    let o = d.join("o");
    ok(&[
        "sweep",
        &file,
        "--vary",
        "track.poles=[[-2.0]]",
        "--robust",
        "--quick",
        "--out",
        o.to_str().unwrap(),
    ]);
    let text = table(&o);
    let row = text.lines().nth(2).unwrap();
    let score: f64 = row.split(',').nth(10).unwrap().parse().unwrap();
    let r = ok(&["robust", &file, "--quick", "--out", d.join("r").to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    let line = stdout.lines().find(|l| l.starts_with("robust overall score=")).unwrap();
    assert_eq!(line, format!("robust overall score={score:.3}"), "{row}");
}

#[test]
fn bad_flags_are_refused_by_name() {
    let d = tmpdir("bad");
    let file = scenario(&d);
    let o = d.join("o");
    let o = o.to_str().unwrap();
    let f = file.as_str();
    refused(
        &["sweep", f, "--vary", "plan.durationx=1:2:2", "--out", o],
        &["--vary plan.durationx", "not a field"],
    );
    refused(
        &["sweep", f, "--vary", "robot.passive[5].rod=1:2:2", "--out", o],
        &["--vary", "no [5]"],
    );
    refused(
        &["sweep", f, "--vary", "nope=1:2:2", "--out", o],
        &["--vary nope", "no such field"],
    );
    refused(
        &["sweep", f, "--vary", "plan.duration=[]", "--out", o],
        &["--vary plan.duration", "no values"],
    );
    refused(
        &["sweep", f, "--vary", "plan.duration=5:6", "--out", o],
        &["--vary plan.duration", "a:b:k"],
    );
    refused(
        &[
            "sweep",
            f,
            "--vary",
            "plan.duration=5:6:11",
            "--max-points",
            "10",
            "--out",
            o,
        ],
        &["--max-points", "11 points"],
    );
    refused(
        &[
            "sweep",
            f,
            "--vary",
            "plan.duration=5:6:2",
            "--shard",
            "3/2",
            "--out",
            o,
        ],
        &["--shard 3/2", "1..2"],
    );
    refused(
        &[
            "sweep",
            f,
            "--vary",
            "plan.duration=5:6:2",
            "--shard",
            "0/2",
            "--out",
            o,
        ],
        &["--shard 0/2"],
    );
    refused(
        &[
            "sweep",
            f,
            "--vary",
            "plan.duration=5:6:2",
            "--shard",
            "two",
            "--out",
            o,
        ],
        &["--shard two", "K/N"],
    );
    refused(&["merge", d.to_str().unwrap(), "--out", o], &["no NAME-sweep.csv"]);
    // nothing was written by the refused sweeps
    assert!(!Path::new(o).join("paper-tracking-no-gravity-sweep.csv").exists());
}
