//! The C backend computes what the Rust modules compute. The committed `generated/c/xynr_nN.c`
//! (fresh: `codegen/tests/fresh_c.rs`) are compiled with the system C compiler (`$CC`, else `cc`)
//! under `-std=c99 -O2 -Wall -Wextra -Werror -pedantic`, linked with the harness that
//! `codegen::emit_c::harness_source` emits (it reads records on stdin and prints `%.17g`), and
//! run on 1000 random cases per shipped module: a random robot, CP jet and branch signs, an
//! extended state (a quarter pushed near a dynamic singularity, a quarter near orthogonal links,
//! a few exactly at one), an input u, a tracking reference and gains, through all six functions.
//! Every status must be the same (0, or the same named guard: LRAP_i or ORTHOGONAL_i), and every
//! output of a successful call equal to the Rust module's within 1e-10·max(1, |a|, |b|) (NaN and
//! infinities must match exactly).
//!
//! The tolerance is the one of generated = generic (`generated_vs_generic.rs`), kept although
//! C and Rust should agree bit for bit here: both run the same lowered operations in the same
//! order (one emitter schedule), IEEE double arithmetic is exact per operation, gcc does not
//! contract a·b + c into an FMA under -std=c99, and Rust's sin/cos/atan2 are the same glibc
//! calls C makes. What 1e-10 leaves room for is a platform where they are not (another libm,
//! one ulp apart, amplified by the maps' conditioning near singularities); an algebraic
//! difference would show at 1e-3 or worse. The test prints how many values were bit-identical.
//! The flat map, written with two-lane values (GCC's vector extension), is compiled a second time
//! with `-DXYNR_PORTABLE` (the plain C99 fallback) for n = 1..3 and must be bit-identical there.
//! Without a C compiler the test prints why and passes without comparing (CI has one).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use codegen::emit_c::{harness_source, output_len, record_len, status_code, OVERFLOW};
use codegen::model::{FnKind, GuardKind};
use generated::{Arr, ControllerBuf, FlatMapBuf, Guard, Module, TrackBuf};
use rand::Rng;
use runtime::maps::Generated;
use xynr_tests::c::{c_dir, compile, compiler, link};
use xynr_tests::{near_singular_state, random_jet, random_robot, rng, TestRng};

const CASES: u64 = 1000;
const TOL: f64 = 1e-10;
/// Compiles the C files of modules `ns` with `FLAGS` and `extra`, and the harness, and links
/// them; returns the harness binary.
fn build_harness(cc: &str, dir: &Path, ns: &[usize], extra: &[&str]) -> PathBuf {
    let cdir = c_dir();
    std::fs::create_dir_all(dir).unwrap();
    let files: Vec<String> = ns.iter().map(|n| format!("xynr_n{n}.c")).collect();
    let objs = compile(cc, dir, &files, extra);
    let harness = dir.join("harness.c");
    std::fs::write(&harness, harness_source(ns)).unwrap();
    let exe = dir.join("harness");
    let mut args = vec![PathBuf::from("-I"), cdir, harness];
    args.extend(objs);
    link(cc, &args, &exe, "the harness does not build");
    exe
}

/// One batch: the records of one function of one module and what the Rust module returned.
struct Batch {
    n: usize,
    kind: FnKind,
    records: Vec<Vec<f64>>,
    /// (status, outputs) per record.
    want: Vec<(i32, Vec<f64>)>,
}

fn code(r: Result<(), Guard>) -> i32 {
    match r {
        Ok(()) => 0,
        Err(Guard::Lrap { link, .. }) => status_code(GuardKind::Lrap, link),
        Err(Guard::Orthogonal { link, .. }) => status_code(GuardKind::Orthogonal, link),
        Err(Guard::Overflow) => OVERFLOW,
    }
}

fn arr<A: Arr>(v: &[f64]) -> A {
    *A::from_ref(v).expect("length")
}

/// A random extended state: as in generated_vs_generic (a quarter near a small ζ_n^(0), a
/// quarter with two adjacent links near orthogonal), plus 5% exactly at ζ_n^(0) = 0 and 5% at
/// exactly orthogonal links, so that every guard kind fires.
fn state_for(r: &mut TestRng, n: usize) -> Vec<f64> {
    let mut s = near_singular_state(r, n);
    if r.gen_bool(0.05) {
        s[2 * n + 4] = 0.0;
    }
    if n >= 2 && r.gen_bool(0.05) {
        let i = r.gen_range(0..n - 1);
        s[3 + i] = s[2 + i] + std::f64::consts::FRAC_PI_2;
    }
    s
}

/// The 1000 cases of module M as six batches, with the Rust module's results.
fn batches<M: Module>() -> Vec<Batch> {
    let n = M::N;
    let mut out: Vec<Batch> = FnKind::ALL
        .iter()
        .map(|&kind| Batch {
            n,
            kind,
            records: vec![],
            want: vec![],
        })
        .collect();
    for seed in 0..CASES {
        let mut r = rng(0xc0de_0000 + seed);
        let g0 = if r.gen_bool(0.5) { 0.0 } else { 9.81 };
        let robot = random_robot(&mut r, n, g0);
        let p = *Generated::<M>::new(&robot).unwrap().params();
        // the harness reads the parameters as the params struct lays them out
        let head = robot.param_vector();
        let rec = |parts: &[&[f64]]| -> Vec<f64> {
            head.iter()
                .chain(parts.iter().flat_map(|p| p.iter()))
                .copied()
                .collect()
        };

        let (mut cx, mut cy) = random_jet(&mut r, n, g0);
        if r.gen_bool(0.05) {
            // A_n = CP'' + g = 0 with every higher derivative zero: the outermost LRAP vanishes.
            for k in 2..2 * n + 3 {
                cx[k] = 0.0;
                cy[k] = 0.0;
            }
            cy[2] = -g0;
        } else if r.gen_bool(0.05) {
            // The top derivative (u, which no guard reads) at the top of the f64 range: ζ_n^(2n) =
            // c_n u_x + s_n u_y and ξ_n^(2n) overflow unless e_n is on an axis, and the flat map's
            // own output test returns OVERFLOW in both languages.
            cx[2 * n + 2] = f64::MAX;
            cy[2 * n + 2] = f64::MAX;
        }
        let sigma: Vec<f64> = (0..n).map(|_| if r.gen_bool(0.3) { -1.0 } else { 1.0 }).collect();
        let state = state_for(&mut r, n);
        let st: M::State = arr(&state);
        let u = [r.gen_range(-2.0..2.0), r.gen_range(-2.0..2.0)];
        let k0 = 2 * n + 2;
        let reference: [Vec<f64>; 2] = std::array::from_fn(|_| (0..k0 + 1).map(|_| r.gen_range(-1.0..1.0)).collect());
        let gains: Vec<f64> = (0..k0).map(|_| r.gen_range(0.0..3.0)).collect();

        for b in &mut out {
            let (record, res, outs): (Vec<f64>, Result<(), Guard>, Vec<f64>) = match b.kind {
                FnKind::FlatMap => {
                    let mut o = FlatMapBuf::<M>::default();
                    let res = M::flat_map(&p, &arr(&sigma), &arr(&cx), &arr(&cy), o.out());
                    let v = o.fields().concat();
                    (rec(&[&sigma, &cx, &cy]), res, v)
                }
                FnKind::StateToFlat => {
                    let (mut x, mut y) = (M::StateJet::zeroed(), M::StateJet::zeroed());
                    let res = M::state_to_flat(&p, &st, &mut x, &mut y);
                    (rec(&[&state]), res, [x.as_ref(), y.as_ref()].concat())
                }
                FnKind::F => {
                    let res = M::f(&p, &st);
                    (
                        rec(&[&state]),
                        res.map(|_| ()),
                        res.map(|v| vec![v]).unwrap_or_default(),
                    )
                }
                FnKind::G => {
                    let res = M::g(&p, &st, &u);
                    (
                        rec(&[&state, &u]),
                        res.map(|_| ()),
                        res.map(|v| vec![v]).unwrap_or_default(),
                    )
                }
                FnKind::Controller => {
                    let mut o = ControllerBuf::<M>::default();
                    let res = M::controller(&p, &st, &u, o.out());
                    (
                        rec(&[&state, &u]),
                        res,
                        [&o.a[..], &o.frame_acc, o.zeta_dot.as_ref()].concat(),
                    )
                }
                FnKind::TrackStep => {
                    let mut o = TrackBuf::<M>::default();
                    let res = M::track_step(
                        &p,
                        &st,
                        [&arr(&reference[0]), &arr(&reference[1])],
                        &arr(&gains),
                        o.out(),
                    );
                    let v = [
                        o.cp[0].as_ref(),
                        o.cp[1].as_ref(),
                        &o.u,
                        &o.a,
                        &o.frame_acc,
                        o.zeta_dot.as_ref(),
                    ]
                    .concat();
                    (rec(&[&state, &reference[0], &reference[1], &gains]), res, v)
                }
            };
            assert_eq!(record.len(), record_len(b.kind, n));
            let status = code(res);
            if status == 0 {
                assert_eq!(outs.len(), output_len(b.kind, n));
            }
            b.records.push(record);
            b.want.push((status, if status == 0 { outs } else { vec![] }));
        }
    }
    out
}

/// `%.17g` as C prints it, non-finite values included.
fn parse(s: &str) -> f64 {
    match s {
        "inf" => f64::INFINITY,
        "-inf" => f64::NEG_INFINITY,
        "nan" | "-nan" => f64::NAN,
        _ => s.parse().unwrap_or_else(|e| panic!("harness printed {s:?}: {e}")),
    }
}

#[test]
fn c_equals_rust_on_random_states() {
    let Some(cc) = compiler() else {
        println!("SKIPPED: no C compiler found ($CC or `cc`); the C backend was not compared with the Rust modules");
        return;
    };
    let t = std::time::Instant::now();
    let exe = build_harness(
        &cc,
        &Path::new(env!("CARGO_TARGET_TMPDIR")).join("c-backend"),
        generated::SHIPPED,
        &[],
    );
    println!(
        "compiled generated/c and the harness with {cc} in {:.1} s",
        t.elapsed().as_secs_f64()
    );

    let mut all = Vec::new();
    macro_rules! collect {
        ($n:literal, $m:ident, $t:ty) => {
            all.extend(batches::<$t>());
        };
    }
    generated::for_each_module!(collect);
    let (values, identical, worst) = compare(&exe, &all.iter().collect::<Vec<_>>());
    println!(
        "C = Rust on {CASES} cases x 6 functions x n = {:?}: {values} output values, {identical} bit-identical, worst relative difference {worst:e}",
        generated::SHIPPED
    );

    // The plain C99 two-lane fallback (what a compiler without GCC's vector extension gets) on
    // the flat map, the one function written with two-lane values; n = 1..3 keep it cheap.
    let small: Vec<usize> = generated::SHIPPED.iter().copied().filter(|&n| n <= 3).collect();
    let exe = build_harness(
        &cc,
        &Path::new(env!("CARGO_TARGET_TMPDIR")).join("c-backend-portable"),
        &small,
        &["-DXYNR_PORTABLE"],
    );
    let flat: Vec<&Batch> = all
        .iter()
        .filter(|b| b.kind == FnKind::FlatMap && small.contains(&b.n))
        .collect();
    let (values, identical, _) = compare(&exe, &flat);
    assert_eq!(
        identical, values,
        "the -DXYNR_PORTABLE flat map is not bit-identical to the Rust"
    );
    println!("-DXYNR_PORTABLE: the flat map for n = {small:?}: {values} output values, all bit-identical");
}

/// Runs the harness `exe` on `all` and checks every status and output against the Rust's;
/// returns (outputs compared, bit-identical ones, worst relative difference).
fn compare(exe: &Path, all: &[&Batch]) -> (usize, usize, f64) {
    let mut input = String::new();
    for b in all {
        input.push_str(&format!("{} {} 0 {}\n", b.n, b.kind.name(), b.records.len()));
        for r in &b.records {
            let line: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
            input.push_str(&line.join(" "));
            input.push('\n');
        }
    }
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(
        o.status.success(),
        "harness failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();

    let (mut values, mut identical, mut worst) = (0usize, 0usize, 0.0f64);
    for b in all {
        let mut fired = [0usize; 3];
        for (i, (status, want)) in b.want.iter().enumerate() {
            let line = lines
                .next()
                .unwrap_or_else(|| panic!("harness output ends early at n = {} {}", b.n, b.kind.name()));
            let mut it = line.split_whitespace();
            let got_status: i32 = it.next().unwrap().parse().unwrap();
            let what = format!("n = {} {} case {i}", b.n, b.kind.name());
            assert_eq!(
                got_status, *status,
                "{what}: C returned status {got_status}, Rust {status} (0 = ok, i = LRAP_i, 100 + i = ORTHOGONAL_i, 200 = OVERFLOW)"
            );
            if *status != 0 {
                fired[if *status == OVERFLOW {
                    2
                } else {
                    usize::from(*status > 100)
                }] += 1;
                assert!(it.next().is_none(), "{what}: C printed outputs after a guard");
                continue;
            }
            let got: Vec<f64> = it.map(parse).collect();
            assert_eq!(got.len(), want.len(), "{what}: output count");
            for (k, (&c, &r)) in got.iter().zip(want).enumerate() {
                values += 1;
                if c.to_bits() == r.to_bits() || (c.is_nan() && r.is_nan()) {
                    identical += 1;
                    continue;
                }
                let d = (c - r).abs() / 1f64.max(c.abs()).max(r.abs());
                worst = worst.max(d);
                assert!(
                    c.is_finite() && r.is_finite() && d <= TOL,
                    "{what}: output {k}: C {c:e} vs Rust {r:e} (relative {d:e})"
                );
            }
        }
        // The guards fired (the comparison above covered failures, not only successes).
        if b.kind != FnKind::FlatMap {
            assert!(
                fired[0] > 0,
                "n = {} {}: no LRAP guard fired in {CASES} cases",
                b.n,
                b.kind.name()
            );
            if b.n >= 2 {
                assert!(
                    fired[1] > 0,
                    "n = {} {}: no ORTHOGONAL guard fired in {CASES} cases",
                    b.n,
                    b.kind.name()
                );
            }
        } else {
            assert!(
                fired[0] > 0 && fired[2] > 0,
                "n = {} flat_map: LRAP fired {} times, OVERFLOW {} times in {CASES} cases",
                b.n,
                fired[0],
                fired[2]
            );
        }
    }
    assert!(lines.next().is_none(), "harness printed more lines than records");
    (values, identical, worst)
}
