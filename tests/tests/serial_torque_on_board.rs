//! The on-board joint torques of a serial base (`generated::Serial::torques`, no_std Rust, and its
//! C twin `xynr_serial_torques` in `generated/c/xynr_serial.c`) against the runtime's
//! `SerialDynamics`, and the C against the Rust bit for bit.
//!
//! The whole robot: on random RRR, RPR, PRR, RRRR, PPR, RRRRRR and PRPRRP bases (random links,
//! slide axes, origin and link inertia, or a massless arm) carrying a random chain of 1..4 rods,
//! under each redundancy rule, at random regular poses and chain states, the firmware's route —
//! q̈ from `Serial::joint_acceleration` for the base acceleration a, the tip load f from the
//! chain's reaction (Eq. (3)), τ from `Serial::torques` — gives the runtime's
//! `SerialDynamics::torques` (q̈ by the runtime's rule, τ by Newton–Euler) to 1e-12 of the
//! torques' scale (max |τ_j| + m_tot |a| + the chain's weight). The torque pass itself is the
//! runtime's operations in the runtime's order, so with the same q̈ it gives the same bits (std's
//! sin and cos on both sides, checked); the gap comes from q̈ alone, which the on-board resolution
//! reproduces to about 1e-13 of max|q̈| (`serial_on_board.rs`), times the arm's inertia, and the
//! chain's reaction does not depend on q̈. 1e-12 leaves that a margin; the worst is printed.
//!
//! docs/firmware.md's torque example (its ```C block calling `xynr_serial_torques`) compiles with
//! `xynr_serial.c` under the strict flags, runs, and prints the line the page quotes, which is
//! the Rust's numbers for the same data.
//!
//! The C, compiled with the system C compiler under the strict flags, returns the same code and
//! the same bits as the Rust on those states, with and without masses, and on invalid bases,
//! invalid masses and non-finite inputs. Without a C compiler the C half says so and passes
//! without comparing.

use std::ffi::c_int;
use std::path::Path;
use std::sync::OnceLock;

use generated::{Serial, SerialFault, SerialMasses, SERIAL_MAX};
use rand::Rng;
use runtime::model::{
    cartesian_force, default_axes, ArmLink, ChainPlant, JointType, Redundancy, SerialBase, SerialDynamics,
    SerialInertia, SerialJoint,
};
use xynr_tests::c::{c_dir, compiler, link, shared_library};
use xynr_tests::*;

const CHAINS: [&str; 7] = ["RRR", "RPR", "PRR", "RRRR", "PPR", "RRRRRR", "PRPRRP"];

const RULES: [Redundancy; 3] = [
    Redundancy::MinSpeed,
    Redundancy::JointCentre { gain: 0.7 },
    Redundancy::Orientation { gain: 2.0 },
];

/// A random base of these joint letters (R links 0.3..1.5 m, P offsets ±0.5 m, axes within 0.3
/// rad of the default ones, ranges [−2.5, 2]) and, with `masses`, random link inertia.
fn chain(letters: &str, rng: &mut TestRng, rule: Redundancy, masses: bool) -> (SerialBase, Option<SerialInertia>) {
    let kinds: Vec<JointType> = letters.chars().map(|c| JointType::from_letter(c).unwrap()).collect();
    let joints: Vec<SerialJoint> = kinds
        .iter()
        .zip(default_axes(&kinds))
        .map(|(k, ax)| match k {
            JointType::Revolute => SerialJoint::revolute(rng.gen_range(0.3..1.5)),
            JointType::Prismatic => SerialJoint::prismatic(rng.gen_range(-0.5..0.5), ax + rng.gen_range(-0.3..0.3)),
        })
        .collect();
    let links: Vec<ArmLink> = joints
        .iter()
        .map(|j| match j.kind {
            JointType::Revolute => ArmLink::Revolute {
                mass: rng.gen_range(0.2..4.0),
                com: rng.gen_range(0.0..=j.link),
                inertia: rng.gen_range(0.0..0.5),
            },
            JointType::Prismatic => ArmLink::Prismatic {
                mass: rng.gen_range(0.2..4.0),
            },
        })
        .collect();
    let limits = (0..letters.len()).map(|_| [-2.5, 2.0]).collect();
    let origin = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
    let base = SerialBase::new(joints, origin, Some(limits), rule).unwrap();
    let inertia = masses.then(|| SerialInertia::new(&base, links).unwrap());
    (base, inertia)
}

/// A pose with σ_min/σ_max(J) > 0.05 and, under the orientation rule, the same for [J; J_φ].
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

/// One random whole-robot state.
struct Case {
    base: SerialBase,
    inertia: Option<SerialInertia>,
    plant: ChainPlant,
    q: [f64; SERIAL_MAX],
    qd: [f64; SERIAL_MAX],
    theta: Vec<f64>,
    theta_dot: Vec<f64>,
    /// (ẍ0, ÿ0 + g0)
    a: [f64; 2],
    end: [f64; 3],
}

fn cases(seed: u64, per_rule: usize) -> Vec<Case> {
    let mut rng = rng(seed);
    let mut out = Vec::new();
    for letters in CHAINS {
        for rule in RULES {
            for i in 0..per_rule {
                let (base, inertia) = chain(letters, &mut rng, rule, i % 4 != 3);
                let n = rng.gen_range(1..=4);
                let g0 = if i % 5 == 4 { 0.0 } else { 9.81 };
                let plant = ChainPlant::from_robot(&random_robot(&mut rng, n, g0));
                let q = regular_q(&base, &mut rng);
                let mut qd = [0.0; SERIAL_MAX];
                for v in qd.iter_mut().take(base.m()) {
                    *v = rng.gen_range(-1.5..1.5);
                }
                let phi = base.end_angle(&q[..base.m()]).unwrap();
                let mut r =
                    |lo: f64, hi: f64, len: usize| (0..len).map(|_| rng.gen_range(lo..hi)).collect::<Vec<f64>>();
                let (theta, theta_dot, a, e) = (r(-2.5, -0.6, n), r(-1.0, 1.0, n), r(-3.0, 3.0, 2), r(-1.0, 1.0, 3));
                out.push(Case {
                    a: [a[0], a[1] + g0],
                    end: [phi + 0.1 * e[0], e[1], e[2]],
                    base,
                    inertia,
                    plant,
                    q,
                    qd,
                    theta,
                    theta_dot,
                });
            }
        }
    }
    out
}

impl Case {
    /// The on-board inputs: the base, its masses, q̈ for the commanded a and the tip load.
    fn on_board(&self) -> (Serial, Option<SerialMasses>, [f64; SERIAL_MAX], [f64; 2]) {
        let ob = self.base.on_board().unwrap();
        let g0 = self.plant.g0();
        let qdd = ob
            .joint_acceleration(&self.q, &self.qd, [self.a[0], self.a[1] - g0], self.end)
            .unwrap();
        let f = cartesian_force(&self.plant, None, &self.theta, &self.theta_dot, self.a).unwrap();
        (ob, self.inertia.as_ref().map(|w| w.on_board()), qdd, f)
    }
}

#[test]
fn on_board_torques_equal_the_runtimes_whole_robot() {
    let (mut worst, mut count, mut same_bits) = (0.0f64, 0, 0);
    for c in cases(3210, 12) {
        let m = c.base.m();
        let (ob, masses, qdd, f) = c.on_board();
        if let Some(w) = &masses {
            assert!(w.is_valid(&ob), "{w:?}");
        }
        let g0 = c.plant.g0();
        let tau = ob.torques(masses.as_ref(), g0, &c.q, &c.qd, &qdd, f).unwrap();
        assert!(tau[m..].iter().all(|v| *v == 0.0));
        let mut dy = SerialDynamics::new(c.base.clone(), c.inertia.clone(), c.plant.clone()).unwrap();
        let (qdd_rt, tau_rt) = dy
            .torques(&c.q[..m], &c.qd[..m], &c.theta, &c.theta_dot, c.a, Some(c.end))
            .unwrap();
        // the torques' scale: the largest torque, and the chain's inertial and gravity loads
        let m_tot = c.plant.total_mass();
        let scale = tau_rt.iter().fold(0.0f64, |s, v| s.max(v.abs())) + m_tot * (c.a[0].hypot(c.a[1]) + g0);
        let gap = tau[..m]
            .iter()
            .zip(&tau_rt)
            .fold(0.0f64, |g, (a, b)| g.max((a - b).abs()))
            / scale;
        worst = worst.max(gap);
        assert!(
            gap <= 1e-12,
            "{} {:?}: τ {:?} vs {tau_rt:?}",
            c.base.name(),
            c.base.redundancy(),
            &tau[..m]
        );
        // the torque pass alone, on the runtime's q̈: the runtime's bits
        let mut qdd_same = [0.0; SERIAL_MAX];
        qdd_same[..m].copy_from_slice(&qdd_rt);
        let tau_same = ob.torques(masses.as_ref(), g0, &c.q, &c.qd, &qdd_same, f).unwrap();
        let want = dy.arm_torques(&c.q[..m], &c.qd[..m], &qdd_rt, g0, f);
        assert_eq!(bits(&tau_same[..m]), bits(&want), "{}", c.base.name());
        same_bits += usize::from(bits(&tau[..m]) == bits(&tau_rt));
        count += 1;
    }
    println!(
        "{count} whole-robot states: largest |τ on board − τ runtime| / scale {worst:.2e}; {same_bits} of them equal to the bit; the torque pass on the runtime's q̈ is the runtime's to the bit in every one"
    );
}

/// Without masses the on-board torques are Jᵀ f (the runtime's Jacobian), to rounding.
#[test]
fn a_massless_arm_passes_the_tip_load_through_the_jacobian() {
    for c in cases(3211, 3) {
        let m = c.base.m();
        let (ob, _, qdd, f) = c.on_board();
        let tau = ob.torques(None, c.plant.g0(), &c.q, &c.qd, &qdd, f).unwrap();
        let j = c.base.jacobian(&c.q[..m]).unwrap();
        for k in 0..m {
            let want = j[(0, k)] * f[0] + j[(1, k)] * f[1];
            assert_relative_eq!(tau[k], want, epsilon = 1e-12 * (1.0 + f[0].hypot(f[1])));
        }
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The C library of `xynr_serial.c`, built once per test process; `None`, said on stdout, without
/// a C compiler.
fn library() -> Option<&'static libloading::Library> {
    static LIB: OnceLock<Option<libloading::Library>> = OnceLock::new();
    let lib = LIB.get_or_init(|| {
        compiler().map(|cc| {
            let dir = std::env::temp_dir().join(format!("xynr-serial-torque-ffi-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            shared_library(&cc, &dir, &["xynr_serial.c".to_string()], "libxynr_serial_torque.so")
        })
    });
    if lib.is_none() {
        println!("no C compiler (set CC): the C serial torques were not compared");
    }
    lib.as_ref()
}

type MassesValid = unsafe extern "C" fn(*const Serial, *const SerialMasses) -> c_int;
type Torques = unsafe extern "C" fn(
    *const Serial,
    *const SerialMasses,
    f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *mut f64,
) -> c_int;

/// The C functions, called like the Rust ones.
struct C {
    valid: MassesValid,
    torques: Torques,
}

/// The inputs of one torque call.
struct Call<'a> {
    s: &'a Serial,
    w: Option<&'a SerialMasses>,
    g0: f64,
    q: [f64; SERIAL_MAX],
    qd: [f64; SERIAL_MAX],
    qdd: [f64; SERIAL_MAX],
    f: [f64; 2],
}

impl C {
    fn load(lib: &'static libloading::Library) -> C {
        // SAFETY: the symbols are the committed C's, with these signatures (xynr_serial.h)
        unsafe {
            C {
                valid: *lib.get::<MassesValid>(b"xynr_serial_masses_valid").unwrap(),
                torques: *lib.get::<Torques>(b"xynr_serial_torques").unwrap(),
            }
        }
    }

    /// One call, C against Rust: the same code and, when done, the same bits. Returns the code.
    fn compare(&self, x: &Call) -> c_int {
        let r = x.s.torques(x.w, x.g0, &x.q, &x.qd, &x.qdd, x.f);
        let want = r.as_ref().err().map_or(0, |e| *e as c_int);
        let mut out = [f64::NAN; SERIAL_MAX];
        let w = x.w.map_or(std::ptr::null(), |w| w as *const SerialMasses);
        // SAFETY: the arrays have the sizes the header declares; w is null or a valid struct
        let code = unsafe {
            if let Some(w) = x.w {
                assert_eq!((self.valid)(x.s, w) == 1, w.is_valid(x.s), "{w:?}");
            }
            (self.torques)(
                x.s,
                w,
                x.g0,
                x.q.as_ptr(),
                x.qd.as_ptr(),
                x.qdd.as_ptr(),
                x.f.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        assert_eq!(code, want, "{:?} {:?}", x.s, x.w);
        if let Ok(tau) = r {
            assert_eq!(bits(&out), bits(&tau), "{:?} {:?} q {:?}", x.s, x.w, x.q);
        }
        code
    }
}

#[test]
fn c_torques_are_the_rusts_bit_for_bit() {
    let Some(lib) = library() else {
        return;
    };
    let c = C::load(lib);
    let mut compared = 0;
    for case in cases(3212, 8) {
        let (s, w, qdd, f) = case.on_board();
        let g0 = case.plant.g0();
        let call = |w| Call {
            s: &s,
            w,
            g0,
            q: case.q,
            qd: case.qd,
            qdd,
            f,
        };
        assert_eq!(c.compare(&call(w.as_ref())), 0);
        assert_eq!(c.compare(&call(None)), 0);
        compared += 2;
    }
    // invalid bases, masses that do not fit and non-finite inputs
    let (base, inertia) = chain("RPR", &mut rng(5), Redundancy::MinSpeed, true);
    let (good, gw) = (base.on_board().unwrap(), inertia.unwrap().on_board());
    let q = [0.3, 0.2, -0.7, 0.0, 0.0, 0.0, 0.0, 0.0];
    let ok = Call {
        s: &good,
        w: Some(&gw),
        g0: 9.81,
        q,
        qd: q,
        qdd: q,
        f: [0.5, -2.0],
    };
    assert_eq!(c.compare(&ok), 0);
    let mut faults = 0;
    for spoil in 0..7 {
        let mut w = gw;
        match spoil {
            0 => w.mass[0] = 0.0,
            1 => w.mass[1] = f64::NAN,
            2 => w.com[0] = -0.1,
            3 => w.com[2] = good.link[2] * 1.5,
            4 => w.inertia[2] = -1.0,
            5 => w.inertia[0] = f64::INFINITY,
            _ => w.com[2] = f64::NAN,
        }
        assert!(!w.is_valid(&good), "spoil {spoil}");
        assert_eq!(c.compare(&Call { w: Some(&w), ..ok }), SerialFault::Masses as c_int);
        faults += 1;
    }
    // a P carriage's com and inertia are not read
    let mut w = gw;
    (w.com[1], w.inertia[1]) = (f64::NAN, -1.0);
    assert!(w.is_valid(&good));
    assert_eq!(c.compare(&Call { w: Some(&w), ..ok }), 0);
    let mut bad = good;
    bad.kind[1] = 5;
    assert_eq!(c.compare(&Call { s: &bad, ..ok }), SerialFault::Invalid as c_int);
    assert_eq!(
        c.compare(&Call { s: &bad, w: None, ..ok }),
        SerialFault::Invalid as c_int
    );
    let nan = |mut v: [f64; SERIAL_MAX]| {
        v[2] = f64::NAN;
        v
    };
    let nonfinite = [
        Call { q: nan(q), ..ok },
        Call { qd: nan(q), ..ok },
        Call { qdd: nan(q), ..ok },
        Call { g0: f64::NAN, ..ok },
        Call {
            f: [f64::INFINITY, 0.0],
            ..ok
        },
        Call {
            f: [1e308, 0.0],
            q: [1e308; SERIAL_MAX],
            ..ok
        },
    ];
    for call in &nonfinite {
        assert_eq!(c.compare(call), SerialFault::NonFinite as c_int);
    }
    faults += 2 + nonfinite.len();
    // entries past m are not read
    let mut past = ok.q;
    past[5] = f64::NAN;
    assert_eq!(c.compare(&Call { q: past, ..ok }), 0);
    println!("{compared} random states and {faults} fault cases: C and Rust give the same codes and bits");
}

/// Hostile input: random bases (m from −1 to SERIAL_MAX + 2, unknown joint types), masses and
/// states drawn from extremes (±1e300, ±1e-300, ±f64::MAX, subnormals, ±0, NaN, ±∞) and ordinary
/// values: no panic, every `Ok` finite, and (with a C compiler) the C's codes and bits the same.
#[test]
fn hostile_input_gives_a_code_never_a_panic_or_a_nan() {
    let mut rng = rng(3213);
    let c = library().map(C::load);
    let extremes = [
        1e300,
        -1e300,
        1e-300,
        -1e-300,
        f64::MAX,
        -f64::MAX,
        5e-324,
        0.0,
        -0.0,
        f64::NAN,
        f64::INFINITY,
        -f64::INFINITY,
    ];
    let mut x = |rng: &mut TestRng| {
        if rng.gen_bool(0.15) {
            extremes[rng.gen_range(0..extremes.len())]
        } else {
            rng.gen_range(-3.0..3.0)
        }
    };
    let (mut ok, mut faults) = (0, 0);
    for _ in 0..20_000 {
        let arr = |rng: &mut TestRng, x: &mut dyn FnMut(&mut TestRng) -> f64| -> [f64; SERIAL_MAX] {
            core::array::from_fn(|_| x(rng))
        };
        let mut s = Serial {
            m: rng.gen_range(-1..=SERIAL_MAX as i32 + 2),
            kind: core::array::from_fn(|_| rng.gen_range(1..=2)),
            redundancy: generated::SERIAL_MIN_SPEED,
            origin: [x(&mut rng), x(&mut rng)],
            link: arr(&mut rng, &mut x).map(f64::abs),
            axis: arr(&mut rng, &mut x),
            q_min: [0.0; SERIAL_MAX],
            q_max: [0.0; SERIAL_MAX],
            gain: 0.0,
        };
        if rng.gen_bool(0.05) {
            s.kind[rng.gen_range(0..SERIAL_MAX)] = rng.gen_range(-1..4);
        }
        let w = SerialMasses {
            mass: arr(&mut rng, &mut x).map(f64::abs),
            com: arr(&mut rng, &mut x).map(|v| v.abs() * 0.2),
            inertia: arr(&mut rng, &mut x).map(f64::abs),
        };
        let call = Call {
            s: &s,
            w: rng.gen_bool(0.7).then_some(&w),
            g0: x(&mut rng),
            q: arr(&mut rng, &mut x),
            qd: arr(&mut rng, &mut x),
            qdd: arr(&mut rng, &mut x),
            f: [x(&mut rng), x(&mut rng)],
        };
        match s.torques(call.w, call.g0, &call.q, &call.qd, &call.qdd, call.f) {
            Ok(tau) => {
                assert!(tau.iter().all(|v| v.is_finite()), "{tau:?}");
                ok += 1;
            }
            Err(e) => {
                assert!(!e.to_string().is_empty());
                faults += 1;
            }
        }
        if let Some(c) = &c {
            c.compare(&call);
        }
    }
    assert!(
        ok > 1000 && faults > 1000,
        "{ok} done, {faults} faults: the draw misses a side"
    );
    println!(
        "{ok} hostile calls done (finite), {faults} refused with a code; C compared: {}",
        c.is_some()
    );
}

/// docs/firmware.md's C torque example compiles, runs and prints what the page says it prints,
/// and the Rust gives the same numbers for its data (read here from the same example, so that the
/// page cannot drift from either).
#[test]
fn the_firmware_page_torque_example_runs_and_prints_what_it_says() {
    let page = std::fs::read_to_string(c_dir().join("../../docs/firmware.md")).unwrap();
    let blocks: Vec<&str> = page
        .split("```C\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap())
        .filter(|b| b.contains("xynr_serial_torques("))
        .collect();
    assert_eq!(
        blocks.len(),
        1,
        "docs/firmware.md: one ```C block calls xynr_serial_torques"
    );
    let quoted = page
        .split("It prints `tau = ")
        .nth(1)
        .and_then(|r| r.split('`').next())
        .map(|r| format!("tau = {r}"))
        .expect("docs/firmware.md says what the torque example prints");
    // the Rust on the example's data
    let pad = |v: &[f64]| -> [f64; SERIAL_MAX] { core::array::from_fn(|k| v.get(k).copied().unwrap_or(0.0)) };
    let arm = Serial {
        m: 3,
        kind: [
            generated::SERIAL_R,
            generated::SERIAL_R,
            generated::SERIAL_R,
            0,
            0,
            0,
            0,
            0,
        ],
        redundancy: generated::SERIAL_ORIENTATION,
        origin: [0.0, 0.0],
        link: pad(&[0.5, 0.4, 0.3]),
        axis: [0.0; SERIAL_MAX],
        q_min: [0.0; SERIAL_MAX],
        q_max: [0.0; SERIAL_MAX],
        gain: 2.0,
    };
    let links = SerialMasses {
        mass: pad(&[2.0, 1.5, 0.8]),
        com: pad(&[0.25, 0.2, 0.15]),
        inertia: pad(&[2.0 * 0.25 / 12.0, 1.5 * 0.16 / 12.0, 0.8 * 0.09 / 12.0]),
    };
    let (g0, q, qd, a, f) = (
        9.81,
        pad(&[0.3, 0.9, -1.2]),
        pad(&[0.1, -0.2, 0.1]),
        [0.5, 9.6],
        [1.5, 12.0],
    );
    for needle in [
        "{0.0, 0.0}, {0.5, 0.4, 0.3}, {0.0}, {0.0}, {0.0}, 2.0",
        "{2.0, 1.5, 0.8}, {0.25, 0.2, 0.15}, {2.0 * 0.25 / 12, 1.5 * 0.16 / 12, 0.8 * 0.09 / 12}",
        "g0 = 9.81;",
        "q[XYNR_SERIAL_MAX] = {0.3, 0.9, -1.2}, qd[XYNR_SERIAL_MAX] = {0.1, -0.2, 0.1};",
        "a[2] = {0.5, 9.6};",
        "f[2] = {1.5, 12.0};",
        "end[3] = {0.0, 0.0, 0.0};",
    ] {
        assert!(
            blocks[0].contains(needle),
            "the example's data changed: `{needle}` (update this test)"
        );
    }
    let qdd = arm.joint_acceleration(&q, &qd, [a[0], a[1] - g0], [0.0; 3]).unwrap();
    let tau = arm.torques(Some(&links), g0, &q, &qd, &qdd, f).unwrap();
    let rust = format!("tau = ({:.6}, {:.6}, {:.6}) N m", tau[0], tau[1], tau[2]);
    assert_eq!(quoted, rust, "docs/firmware.md quotes another output than the Rust's");
    let Some(cc) = compiler() else {
        println!("no C compiler (set CC): the page's C example was not compiled");
        return;
    };
    let dir = std::env::temp_dir().join(format!("xynr-serial-torque-doc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("example.c"), blocks[0]).unwrap();
    let exe = dir.join("example");
    let include = format!("-I{}", c_dir().display());
    let args = [
        include.into(),
        dir.join("example.c").into_os_string(),
        c_dir().join("xynr_serial.c").into_os_string(),
    ];
    link(&cc, &args, &exe, "docs/firmware.md's torque example does not build");
    let out = std::process::Command::new(&exe).output().unwrap();
    assert!(out.status.success(), "the example exits with {:?}", out.status);
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), quoted);
    println!("the page's example prints `{quoted}`, the Rust's numbers");
}

/// `xynr export` of the RRR example (its links' masses given) writes the masses beside the base:
/// the Rust module's `BASE_MASSES` reads back to the scenario's numbers, and the C header, compiled
/// with `xynr_serial.c`, drives `xynr_serial_torques` to the Rust's bits.
#[test]
fn the_exported_masses_drive_the_on_board_torques() {
    use runtime::app::command::export::{export, Lang};
    let name = "arm-rrr-wrist-level";
    let path = c_dir().join(format!("../../scenarios/{name}.toml"));
    let sc = runtime::app::Scenario::parse(name, &std::fs::read_to_string(path).unwrap()).unwrap();
    let serial = sc.base.serial().expect("a serial base");
    let (base, w) = (
        serial.base.on_board().unwrap(),
        serial.inertia.as_ref().unwrap().on_board(),
    );
    let resolved = runtime::app::resolve(&sc).unwrap();
    let dir = std::env::temp_dir().join(format!("xynr-serial-torque-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // the Rust module
    let rust = std::fs::read_to_string(export(&resolved, Lang::Rust, &dir).unwrap()).unwrap();
    assert!(rust.contains("the serial base and its link masses"), "{rust}");
    let at = rust
        .find("pub const BASE_MASSES: generated::SerialMasses")
        .expect("BASE_MASSES");
    let field = |f: &str| -> Vec<f64> {
        let body = &rust[at..];
        let open = body.find(&format!("    {f}: [")).unwrap() + f.len() + 7;
        let close = open + body[open..].find(']').unwrap();
        body[open..close]
            .split(',')
            .map(|v| v.trim().parse().unwrap())
            .collect()
    };
    assert_eq!(bits(&field("mass")), bits(&w.mass));
    assert_eq!(bits(&field("com")), bits(&w.com));
    assert_eq!(bits(&field("inertia")), bits(&w.inertia));
    assert_eq!(w.mass[..3], [4.0, 3.0, 1.0]);
    // the C header
    let Some(cc) = compiler() else {
        println!("no C compiler (set CC): the exported C masses were not compiled");
        return;
    };
    let header = export(&resolved, Lang::C, &dir).unwrap();
    let text = std::fs::read_to_string(&header).unwrap();
    let id = "xynr_plan_arm_rrr_wrist_level";
    assert!(text.contains(&format!("static const xynr_serial_masses {id}_base_masses = {{")));
    let (q, qd, qdd, f) = ([0.3, 1.8, -2.1], [0.2, -0.1, 0.3], [0.5, -0.4, 0.2], [3.0, 25.0]);
    let pad = |v: &[f64]| -> [f64; SERIAL_MAX] { core::array::from_fn(|k| v.get(k).copied().unwrap_or(0.0)) };
    let want = base
        .torques(Some(&w), 9.81, &pad(&q), &pad(&qd), &pad(&qdd), f)
        .unwrap();
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    let main = dir.join("main.c");
    let unused = ["", "_params", "_gains", "_zeta0", "_sigma", "_masses", "_end"]
        .map(|s| format!("(void){id}{s};"))
        .join(" ");
    std::fs::write(
        &main,
        format!(
            "#include <stdio.h>\n#include <string.h>\n#include \"{}\"\n\
             int main(void) {{\n    const double q[8] = {{{}}}, qd[8] = {{{}}}, qdd[8] = {{{}}}, f[2] = {{{}}};\n    \
             double tau[8];\n    int k;\n    {unused}\n    \
             printf(\"%d\\n\", xynr_serial_torques(&{id}_base, &{id}_base_masses, 9.81, q, qd, qdd, f, tau));\n    \
             for (k = 0; k < 8; k++) {{\n        unsigned long long u;\n        memcpy(&u, &tau[k], sizeof u);\n        \
             printf(\"%llu\\n\", u);\n    }}\n    return 0;\n}}\n",
            header.file_name().unwrap().to_string_lossy(),
            list(&pad(&q)),
            list(&pad(&qd)),
            list(&pad(&qdd)),
            list(&f)
        ),
    )
    .unwrap();
    let exe = dir.join("serial-torque-export");
    let (cdir, serial_c) = (c_dir(), c_dir().join("xynr_serial.c"));
    let args = [Path::new("-I"), &cdir, Path::new("-I"), &dir, &main, &serial_c];
    link(&cc, args, &exe, "the exported serial masses do not compile");
    let out = std::process::Command::new(&exe).output().unwrap();
    assert!(out.status.success());
    let lines: Vec<u64> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(lines[0], 0, "the C torques failed");
    assert_eq!(lines[1..], bits(&want)[..]);
    std::fs::remove_dir_all(&dir).unwrap();
}
