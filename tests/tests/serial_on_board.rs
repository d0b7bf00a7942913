//! The on-board joint-rate resolution of a serial base (`generated::Serial`, no_std Rust, and its
//! C twin `generated/c/xynr_serial.c`) against the runtime's `SerialBase`, and the C against the
//! Rust bit for bit.
//!
//! On random RRR, RPR, PRR, RRRR, PPR and RRRRRR bases (random links, slide axes and origin)
//! under each redundancy rule, at random regular poses, the on-board q̇ and q̈ equal the runtime's
//! `SerialBase::rates` and `SerialBase::accelerations` to 1e-12 of max|q̇| (max|q̈|), on the rule's
//! own motion and off it (a random q̇). Both evaluate the same formulas, but in another order (the
//! runtime's J̇ q̇ from the acceleration recursion, the on-board one from the Jacobian's dual
//! parts; other dual-number divisions), so they differ by rounding: a few ulp of each term,
//! amplified by (J Jᵀ)⁻¹'s condition number, at most (σ_max/σ_min)² = 400 at the poses drawn
//! (σ_min/σ_max > 0.05), so about 1e-13 of the result; 1e-12 leaves a margin and the worst is
//! printed. The on-board q̈ also reproduces the commanded base acceleration (J q̈ + J̇ q̇ = p̈, checked
//! with the runtime's forward kinematics) to 1e-10.
//!
//! The C, compiled with the system C compiler under the strict flags, returns the same code and
//! the same bits as the Rust for every call: those states, singular poses (a stretched arm, the
//! orientation rule's own singularity), invalid bases and non-finite inputs. Without a C compiler
//! the C half prints why and passes without comparing.

use std::ffi::c_int;
use std::sync::OnceLock;

use generated::{Serial, SerialFault, SERIAL_MAX};
use rand::Rng;
use runtime::model::{default_axes, JointType, Redundancy, SerialBase, SerialJoint};
use xynr_tests::c::{compiler, shared_library};
use xynr_tests::*;

const CHAINS: [&str; 6] = ["RRR", "RPR", "PRR", "RRRR", "PPR", "RRRRRR"];

const RULES: [Redundancy; 3] = [
    Redundancy::MinSpeed,
    Redundancy::JointCentre { gain: 0.7 },
    Redundancy::Orientation { gain: 2.0 },
];

/// A random base of these joint letters: R links 0.3..1.5 m, P offsets ±0.5 m with axes within
/// 0.3 rad of the default ones, joint ranges [−2.5, 2].
fn chain(letters: &str, rng: &mut TestRng, redundancy: Redundancy) -> SerialBase {
    let kinds: Vec<JointType> = letters
        .chars()
        .map(|c| JointType::from_letter(c).expect("R or P"))
        .collect();
    let joints = kinds
        .iter()
        .zip(default_axes(&kinds))
        .map(|(k, ax)| match k {
            JointType::Revolute => SerialJoint::revolute(rng.gen_range(0.3..1.5)),
            JointType::Prismatic => SerialJoint::prismatic(rng.gen_range(-0.5..0.5), ax + rng.gen_range(-0.3..0.3)),
        })
        .collect();
    let limits = (0..letters.len()).map(|_| [-2.5, 2.0]).collect();
    let origin = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
    SerialBase::new(joints, origin, Some(limits), redundancy).unwrap()
}

/// A pose with σ_min/σ_max(J) > 0.05 and, under the orientation rule, the same for the augmented
/// Jacobian [J; J_φ] (away from that rule's own singular poses).
fn regular_q(base: &SerialBase, rng: &mut TestRng) -> [f64; SERIAL_MAX] {
    loop {
        let mut q = [0.0; SERIAL_MAX];
        for v in q.iter_mut().take(base.m()) {
            *v = rng.gen_range(-2.0..2.0);
        }
        let qs = &q[..base.m()];
        if !base.check_regular(qs).is_ok_and(|r| r > 0.05) {
            continue;
        }
        if let Redundancy::Orientation { .. } = base.redundancy() {
            let mut aug = base.jacobian(qs).unwrap().insert_row(2, 0.0);
            for (k, j) in base.joints().iter().enumerate() {
                aug[(2, k)] = if j.kind == JointType::Revolute { 1.0 } else { 0.0 };
            }
            let sv = aug.singular_values();
            if sv.min() < 0.05 * sv.max() {
                continue;
            }
        }
        return q;
    }
}

fn padded(v: &[f64]) -> [f64; SERIAL_MAX] {
    let mut out = [0.0; SERIAL_MAX];
    out[..v.len()].copy_from_slice(v);
    out
}

/// max|a − b| / max|b| over the first m entries (b's scale at least 1e-300).
fn relative_gap(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1e-300f64, |s, v| s.max(v.abs()));
    a.iter().zip(b).fold(0.0f64, |g, (x, y)| g.max((x - y).abs())) / scale
}

/// One random case: a base, a pose, rates on and off the rule, a base velocity and acceleration
/// and an end-link target.
struct Case {
    base: SerialBase,
    q: [f64; SERIAL_MAX],
    v: [f64; 2],
    pdd: [f64; 2],
    end: [f64; 3],
    off_rule: [f64; SERIAL_MAX],
}

fn cases(seed: u64, per_rule: usize) -> Vec<Case> {
    let mut rng = rng(seed);
    let mut out = Vec::new();
    for letters in CHAINS {
        for rule in RULES {
            for _ in 0..per_rule {
                let base = chain(letters, &mut rng, rule);
                let q = regular_q(&base, &mut rng);
                let phi = base.end_angle(&q[..base.m()]).unwrap();
                let mut off_rule = [0.0; SERIAL_MAX];
                for v in off_rule.iter_mut().take(base.m()) {
                    *v = rng.gen_range(-1.5..1.5);
                }
                out.push(Case {
                    v: [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)],
                    pdd: [rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0)],
                    end: [
                        phi + rng.gen_range(-0.1..0.1),
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-1.0..1.0),
                    ],
                    base,
                    q,
                    off_rule,
                });
            }
        }
    }
    out
}

#[test]
fn on_board_resolution_equals_the_runtimes() {
    assert_eq!(runtime::model::SERIAL_SINGULAR_TOL, generated::SERIAL_SINGULAR_TOL);
    let (mut worst_rate, mut worst_acc, mut worst_task) = (0.0f64, 0.0f64, 0.0f64);
    let mut count = 0;
    for c in cases(32, 25) {
        let (base, m) = (&c.base, c.base.m());
        let ob = base.on_board().unwrap();
        assert!(ob.is_valid(), "{ob:?}");
        let q = &c.q[..m];
        let qd_rt = base.rates(q, c.v, Some(c.end)).unwrap();
        let qd_ob = ob.rates(&c.q, c.v, [c.end[0], c.end[1]]).unwrap();
        let gap = relative_gap(&qd_ob[..m], &qd_rt);
        worst_rate = worst_rate.max(gap);
        assert!(
            gap <= 1e-12,
            "{} {:?}: q̇ {qd_ob:?} vs {qd_rt:?}",
            base.name(),
            base.redundancy()
        );
        assert!(qd_ob[m..].iter().all(|v| *v == 0.0));
        for qd in [padded(&qd_rt), c.off_rule] {
            let qdd_rt = base.accelerations(q, &qd[..m], c.pdd, Some(c.end)).unwrap();
            let qdd_ob = ob.joint_acceleration(&c.q, &qd, c.pdd, c.end).unwrap();
            let gap = relative_gap(&qdd_ob[..m], &qdd_rt);
            worst_acc = worst_acc.max(gap);
            assert!(
                gap <= 1e-12,
                "{} {:?}: q̈ {qdd_ob:?} vs {qdd_rt:?}",
                base.name(),
                base.redundancy()
            );
            let a = base.forward_acceleration(q, &qd[..m], &qdd_ob[..m]).unwrap();
            for i in 0..2 {
                worst_task = worst_task.max((a[i] - c.pdd[i]).abs());
                assert_relative_eq!(a[i], c.pdd[i], epsilon = 1e-10, max_relative = 1e-10);
            }
            count += 1;
        }
        let (p, pd, phi) = ob.forward(&c.q, &qd_ob).unwrap();
        assert_relative_eq!(
            &p[..],
            &base.forward(q).unwrap()[..],
            epsilon = 1e-13,
            max_relative = 1e-13
        );
        assert_relative_eq!(&pd[..], &c.v[..], epsilon = 1e-10, max_relative = 1e-10);
        assert_relative_eq!(phi, base.end_angle(q).unwrap(), epsilon = 1e-13);
    }
    println!(
        "{count} states: largest relative gap on board vs runtime: q̇ {worst_rate:.2e}, q̈ {worst_acc:.2e}; largest |J q̈ + J̇ q̇ − p̈| {worst_task:.2e}"
    );
}

/// The C library of `xynr_serial.c`, built once per test process; `None`, said on stdout, without a
/// C compiler.
fn library() -> Option<&'static libloading::Library> {
    static LIB: OnceLock<Option<libloading::Library>> = OnceLock::new();
    let lib = LIB.get_or_init(|| {
        compiler().map(|cc| {
            let dir = std::env::temp_dir().join(format!("xynr-serial-ffi-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            shared_library(&cc, &dir, &["xynr_serial.c".to_string()], "libxynr_serial.so")
        })
    });
    if lib.is_none() {
        println!("no C compiler (set CC): the C serial resolution was not compared");
    }
    lib.as_ref()
}

type Valid = unsafe extern "C" fn(*const Serial) -> c_int;
type Forward = unsafe extern "C" fn(*const Serial, *const f64, *const f64, *mut f64, *mut f64, *mut f64) -> c_int;
type Rates = unsafe extern "C" fn(*const Serial, *const f64, *const f64, *const f64, *mut f64) -> c_int;
type Accel = unsafe extern "C" fn(*const Serial, *const f64, *const f64, *const f64, *const f64, *mut f64) -> c_int;

/// The C functions, called like the Rust methods: (code, outputs).
struct C {
    valid: Valid,
    forward: Forward,
    rates: Rates,
    accel: Accel,
}

fn code<T>(r: &Result<T, SerialFault>) -> c_int {
    r.as_ref().err().map_or(0, |f| *f as c_int)
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

impl C {
    fn load(lib: &'static libloading::Library) -> C {
        // SAFETY: the symbols are the committed C's, with these signatures (xynr_serial.h)
        unsafe {
            C {
                valid: *lib.get::<Valid>(b"xynr_serial_valid").unwrap(),
                forward: *lib.get::<Forward>(b"xynr_serial_forward").unwrap(),
                rates: *lib.get::<Rates>(b"xynr_serial_rates").unwrap(),
                accel: *lib.get::<Accel>(b"xynr_serial_joint_acceleration").unwrap(),
            }
        }
    }

    /// Every function on one input, C against Rust: the same code and, when done, the same bits.
    fn compare(
        &self,
        s: &Serial,
        q: &[f64; SERIAL_MAX],
        qd: &[f64; SERIAL_MAX],
        v: [f64; 2],
        pdd: [f64; 2],
        end: [f64; 3],
    ) {
        // SAFETY: the arrays have the sizes the header declares
        unsafe {
            assert_eq!((self.valid)(s) == 1, s.is_valid(), "{s:?}");
            let (mut p, mut pd, mut phi) = ([f64::NAN; 2], [f64::NAN; 2], f64::NAN);
            let c = (self.forward)(s, q.as_ptr(), qd.as_ptr(), p.as_mut_ptr(), pd.as_mut_ptr(), &mut phi);
            let r = s.forward(q, qd);
            assert_eq!(c, code(&r), "forward {s:?}");
            if let Ok((rp, rpd, rphi)) = r {
                assert_eq!(
                    bits(&[p[0], p[1], pd[0], pd[1], phi]),
                    bits(&[rp[0], rp[1], rpd[0], rpd[1], rphi])
                );
            }
            let mut out = [f64::NAN; SERIAL_MAX];
            let c = (self.rates)(s, q.as_ptr(), v.as_ptr(), end.as_ptr(), out.as_mut_ptr());
            let r = s.rates(q, v, [end[0], end[1]]);
            assert_eq!(c, code(&r), "rates {s:?} q {q:?}");
            if let Ok(r) = r {
                assert_eq!(bits(&out), bits(&r), "rates {s:?} q {q:?}");
            }
            let mut out = [f64::NAN; SERIAL_MAX];
            let c = (self.accel)(s, q.as_ptr(), qd.as_ptr(), pdd.as_ptr(), end.as_ptr(), out.as_mut_ptr());
            let r = s.joint_acceleration(q, qd, pdd, end);
            assert_eq!(c, code(&r), "joint_acceleration {s:?} q {q:?}");
            if let Ok(r) = r {
                assert_eq!(bits(&out), bits(&r), "joint_acceleration {s:?} q {q:?} qd {qd:?}");
            }
        }
    }
}

#[test]
fn c_resolution_is_the_rusts_bit_for_bit() {
    let Some(lib) = library() else {
        return;
    };
    let c = C::load(lib);
    let mut compared = 0;
    for case in cases(36, 15) {
        let s = case.base.on_board().unwrap();
        let qd = s.rates(&case.q, case.v, [case.end[0], case.end[1]]).unwrap();
        for rates in [qd, case.off_rule] {
            c.compare(&s, &case.q, &rates, case.v, case.pdd, case.end);
            compared += 1;
        }
    }
    // singular poses: a stretched RRR arm, and the orientation rule where the end link cannot
    // turn with the base point held (an R joint carrying two parallel slides: the only null-space
    // motion is the slides moving against each other, which leaves the angle alone)
    let rrr = chain("RRR", &mut rng(1), Redundancy::MinSpeed).on_board().unwrap();
    let stretched = padded(&[0.3, 0.0, 0.0]);
    assert_eq!(rrr.rates(&stretched, [1.0, 0.0], [0.0; 2]), Err(SerialFault::Singular));
    c.compare(&rrr, &stretched, &stretched, [1.0, 0.0], [0.5, 0.5], [0.0; 3]);
    let slide = SerialJoint::prismatic(0.0, std::f64::consts::FRAC_PI_2);
    let rpp = SerialBase::new(
        vec![SerialJoint::revolute(0.5), slide, slide],
        [0.0; 2],
        None,
        Redundancy::Orientation { gain: 1.0 },
    )
    .unwrap();
    assert!(rpp.rates(&[0.4, 0.7, 0.3], [0.1, 0.2], Some([0.0; 3])).is_err());
    let rpp = rpp.on_board().unwrap();
    let q = padded(&[0.4, 0.7, 0.3]);
    assert_eq!(rpp.rates(&q, [0.1, 0.2], [0.0; 2]), Err(SerialFault::Orientation));
    c.compare(&rpp, &q, &q, [0.1, 0.2], [0.5, 0.5], [0.0; 3]);
    // invalid bases and non-finite inputs
    let q = padded(&[0.3, 0.9, -0.7]);
    let mut bad = Vec::new();
    for spoil in 0..8 {
        let mut s = chain("RRR", &mut rng(3), Redundancy::JointCentre { gain: 1.0 })
            .on_board()
            .unwrap();
        match spoil {
            0 => s.m = 1,
            1 => s.m = SERIAL_MAX as i32 + 1,
            2 => s.kind[1] = 3,
            3 => s.link[2] = f64::NAN,
            4 => s.link[0] = -0.1,
            5 => s.q_min[1] = s.q_max[1],
            6 => s.gain = -1.0,
            _ => s.redundancy = 7,
        }
        assert!(!s.is_valid(), "spoil {spoil}");
        assert_eq!(s.rates(&q, [0.1, 0.2], [0.0; 2]), Err(SerialFault::Invalid));
        bad.push(s);
    }
    let good = chain("RRR", &mut rng(3), Redundancy::JointCentre { gain: 1.0 })
        .on_board()
        .unwrap();
    for s in &bad {
        c.compare(s, &q, &q, [0.1, 0.2], [0.5, 0.5], [0.0; 3]);
    }
    let mut nan_q = q;
    nan_q[1] = f64::NAN;
    assert_eq!(good.rates(&nan_q, [0.1, 0.2], [0.0; 2]), Err(SerialFault::NonFinite));
    c.compare(&good, &nan_q, &q, [0.1, 0.2], [0.5, 0.5], [0.0; 3]);
    c.compare(&good, &q, &q, [0.1, f64::INFINITY], [0.5, 0.5], [0.0; 3]);
    c.compare(&good, &q, &q, [0.1, 0.2], [0.5, f64::NAN], [0.0; 3]);
    c.compare(&good, &q, &q, [0.1, 0.2], [0.5, 0.5], [0.0, 0.0, f64::NAN]);
    println!("{compared} random states and 14 fault cases: C and Rust give the same codes and bits");
}
