//! The whole on-board tracker in closed loop. The committed C (`generated/c/xynr_nN_tracker.c`,
//! `xynr_nN.c`, `xynr_plan.c`, `xynr_arm.c`) is compiled with the system C compiler under
//! `-std=c99 -O2 -Wall -Wextra -Werror -pedantic` into a shared library and called through FFI;
//! it drives the runtime's independent plant (Eq. (10), DOP853 as in `xynr run`) at periods of
//! 1 ms and 5 ms, with its command held between samples, on the paper's two tracking scenarios
//! (n = 2) and a three-rod version of the gravity one (n = 3). At every sample:
//! - the Rust `generated::Tracker` on the same measurement gives the same bits (status, command,
//!   u, CP error, force);
//! - the plant state equals the runtime's own sampled-controller run (`track_with` with
//!   `Perturbation::period`, the same compensator rule in Rust) to 1e-9 of its scale;
//! - the force output equals the runtime's Eq. (3) (`CartesianForce`, a Cholesky solve of
//!   Eq. (10)'s D_u) at the measured state and the held command to 1e-12 of |F|.
//!
//! Stepped from the measured joints (`step_joints`) with an arm of random masses on each base
//! kind (RR, RP, PR, PP; n = 2 and 3), the C and the Rust tracker give the same bits again, and
//! their torque output is the runtime's whole-robot computed torque (`ArmDynamics::torques`) at
//! the measured state and the held command to 1e-12 of |τ|. A bad arm, a missing one and an arm
//! over lumped base masses are refused by both.
//!
//! The final CP error is printed beside the continuous controller's (`track`): under gravity it
//! must be within a factor 2 of it, without gravity within 25 % of the exact period mean of the
//! continuous command (the best a held command can do, computed here; docs/firmware.md). A guard
//! fired mid-run (a measurement with two links at right angles, then a NaN, later one with link
//! 1 turned round, off the plan's branch) is reported with its code and the command repeats the
//! last good one, finite; the loop recovers. Every tracker file of every shipped n compiles
//! warning-free. Without a C compiler the test prints why and passes without comparing.

use std::ffi::c_int;
use std::path::Path;
use std::sync::OnceLock;

use generated::{Fault, Guard, Masses, Module, PlanJet, TrackBuf, Tracker, TrackerOut};
use rand::Rng;
use runtime::app::Scenario;
use runtime::model::CartesianForce;
use runtime::model::ChainPlant;
use runtime::model::{ArmDynamics, ArmInertia, ArmLink, Base, BaseKind, Elbow};
use runtime::plan::Plan;
use runtime::sim::gains_from_poles;
use runtime::sim::Perturbation;
use runtime::sim::{track, track_with, TrackConfig, DEFAULT_ATOL, DEFAULT_RTOL};
use runtime::sim::{Dop853, Dop853Options};
use runtime::Robot;
use xynr_tests::c::{compile, compiler, shared_library};

/// The shared library of the trackers for n = 2 and 3, loaded (and, compiled only, every
/// shipped n's tracker file: they must all be warning-free).
fn build_library(cc: &str) -> libloading::Library {
    let dir = std::env::temp_dir().join(format!("xynr-tracker-ffi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let others: Vec<String> = generated::SHIPPED
        .iter()
        .filter(|n| !matches!(n, 2 | 3))
        .map(|n| format!("xynr_n{n}_tracker.c"))
        .collect();
    compile(cc, &dir, &others, &["-fPIC"]);
    let mut files = vec!["xynr_plan.c".to_string(), "xynr_arm.c".to_string()];
    for n in [2, 3] {
        files.push(format!("xynr_n{n}.c"));
        files.push(format!("xynr_n{n}_tracker.c"));
    }
    shared_library(cc, &dir, &files, "libxynr_tracker.so")
}

/// The trackers' shared library, built and loaded once per test process (the tests run at once
/// and would otherwise compile into the same folder together); `None`, said on stdout, without a
/// C compiler.
fn library(what: &str) -> Option<&'static libloading::Library> {
    static LIB: OnceLock<Option<libloading::Library>> = OnceLock::new();
    let lib = LIB.get_or_init(|| compiler().map(|cc| build_library(&cc)));
    if lib.is_none() {
        println!("no C compiler (set CC): {what} did not run");
    }
    lib.as_ref()
}

/// `xynr_plan` of xynr_plan.h.
#[repr(C)]
struct CPlan {
    duration: f64,
    origin: [f64; 2],
    degree: c_int,
    orders: c_int,
    rows: [*const f64; 2],
}

impl CPlan {
    /// The C view of a plan jet (its rows stay where they are).
    fn of(pj: &PlanJet<'_>) -> CPlan {
        CPlan {
            duration: pj.duration,
            origin: pj.origin,
            degree: pj.degree as c_int,
            orders: pj.orders as c_int,
            rows: [pj.rows[0].as_ptr(), pj.rows[1].as_ptr()],
        }
    }
}

/// `xynr_nN_tracker_out`.
#[repr(C)]
#[derive(Clone, Copy, Default)]
struct COut {
    a: [f64; 2],
    u: [f64; 2],
    cp_error: [f64; 2],
    force: [f64; 2],
    tau: [f64; 2],
    tau_sample: [f64; 2],
}

impl COut {
    fn out(&self) -> TrackerOut {
        TrackerOut {
            a: self.a,
            u: self.u,
            cp_error: self.cp_error,
            force: self.force,
            tau: self.tau,
            tau_sample: self.tau_sample,
        }
    }
}

type InitFn =
    unsafe extern "C" fn(*mut f64, *const f64, *const CPlan, *const f64, *const f64, f64, *const f64) -> c_int;
type StepFn = unsafe extern "C" fn(*mut f64, f64, *const f64, *const f64, *mut COut) -> c_int;
type MassesFn = unsafe extern "C" fn(*mut f64, *const f64) -> c_int;
/// `xynr_nN_tracker_set_arm`: the arm is `generated::Arm`, laid out as `xynr_nN_arm`.
type ArmFn = unsafe extern "C" fn(*mut f64, *const generated::Arm) -> c_int;

/// D_T0 of the tests' actuated links (kg): not zero, so that its term of Eq. (3) is checked.
const BASE_MASS: [[f64; 2]; 2] = [[2.0, 0.3], [0.3, 1.5]];

/// The C return code of a Rust fault (the module's guard codes, the tracker's 200).
fn code(r: Result<(), Fault>) -> c_int {
    match r {
        Ok(()) => 0,
        Err(Fault::Guard(Guard::Lrap { link, .. })) => link as c_int,
        Err(Fault::Guard(Guard::Orthogonal { link, .. })) => 100 + link as c_int,
        // the flat map's own overflow test, passed on from the step's predicted commands (the
        // same code as the tracker's NONFINITE)
        Err(Fault::Guard(Guard::Overflow)) => codegen::emit_c::OVERFLOW,
        Err(Fault::NonFinite) => codegen::emit_tracker::NONFINITE,
        Err(Fault::Branch { link }) => codegen::emit_tracker::BRANCH + link as c_int,
        Err(Fault::NoArm) => codegen::emit_tracker::NO_ARM,
    }
}

fn bits(o: &TrackerOut) -> [u64; 12] {
    let v = [o.a, o.u, o.cp_error, o.force, o.tau, o.tau_sample].concat();
    std::array::from_fn(|i| v[i].to_bits())
}

/// The poles a test scenario gives (each of them sets `track.poles`).
fn given_poles(sc: &Scenario) -> &[f64] {
    sc.poles.given().expect("the tracker tests' scenarios give track.poles")
}

fn scenario(name: &str) -> Scenario {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml")))
        .unwrap();
    Scenario::parse(name, &text).unwrap()
}

/// The gravity tracking scenario with a third rod: n = 3, 10 cm off the path at the start.
fn three_rods() -> Scenario {
    let th = "1.5707963267948966";
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-tracking-gravity.toml"))
            .unwrap()
            .replacen(
                "[[robot.passive]]\nrod = 1.0\n",
                "[[robot.passive]]\nrod = 1.0\n\n[[robot.passive]]\nrod = 1.0\n",
                1,
            )
            .replace(&format!("theta = [{th}, {th}]"), &format!("theta = [{th}, {th}, {th}]"))
            .replace("[9.81, 0.0, 0.0, 0.0]", "[9.81, 0.0, 0.0, 0.0, 0.0, 0.0]")
            .replace(
                "name = \"paper-tracking-gravity\"",
                "name = \"three-rods-tracking-gravity\"",
            );
    let sc = Scenario::parse("three-rods-tracking-gravity", &text).unwrap();
    assert_eq!(sc.robot.n(), 3, "{text}");
    sc
}

/// Robot parameters as the C struct lays them out: l[n], lambda[n][n], g0.
fn c_params(robot: &Robot) -> Vec<f64> {
    let n = robot.n();
    let mut v = robot.l().to_vec();
    for i in 0..n {
        for j in 0..n {
            v.push(if i < j { robot.lambda(i, j) } else { 0.0 });
        }
    }
    v.push(robot.g0());
    v
}

/// `xynr_nN_masses` as the C struct lays it out: m, d, inertia, spacing (n each), base_mass.
/// The Rust tracker's masses from the C record of [`c_masses`] (m, d, I, spacings, each n long).
fn rust_masses<M: Module>(cm: &[f64]) -> Masses<M> {
    let n = M::N;
    let links = |v: &[f64]| *<M::Links as generated::Arr>::from_ref(v).unwrap();
    Masses::<M> {
        m: links(&cm[..n]),
        d: links(&cm[n..2 * n]),
        inertia: links(&cm[2 * n..3 * n]),
        spacing: links(&cm[3 * n..4 * n]),
        base_mass: BASE_MASS,
    }
}

fn c_masses(robot: &Robot) -> Vec<f64> {
    let links = robot.links();
    let mut v: Vec<f64> = links.iter().map(|k| k.mass).collect();
    v.extend(links.iter().map(|k| k.com));
    v.extend(links.iter().map(|k| k.inertia));
    v.extend_from_slice(robot.l());
    v.extend(BASE_MASS.as_flattened());
    v
}

/// What one FFI closed-loop run logged: the plant state at every sample, the last output, and
/// the faults (sample index, code, output); and the largest difference of the trackers' force
/// from the runtime's Eq. (3) at the same state and command, relative to |F|.
struct Run {
    plant: Vec<Vec<f64>>,
    outs: Vec<TrackerOut>,
    last: TrackerOut,
    faults: Vec<(usize, c_int, TrackerOut)>,
    force_error: f64,
}

/// Which measurement to corrupt at a sample.
#[derive(Clone, Copy)]
enum Corrupt {
    /// Links 1 and 2 at right angles: the reverse map's ORTHOGONAL_1 guard.
    Orthogonal,
    /// θ_1 = NaN.
    Nan,
    /// Link 1 measured the other way round (θ_1 + π): off the plan's branch.
    Flip,
}

/// The closed loop: the C tracker (and the Rust one, compared bit for bit) at period `h` on the
/// runtime's plant, integrated with DOP853 at the runtime's default tolerances and restarted at
/// every sample like the runtime's sampled run (its state also carries the 2n ζ slots the
/// runtime integrates, held constant, so that the two take the same steps).
fn closed_loop<M: Module>(
    lib: &libloading::Library,
    sc: &Scenario,
    plan: &Plan,
    h: f64,
    corrupt: &[(usize, Corrupt)],
) -> Run {
    let n = M::N;
    let (np, nz) = (2 * n + 4, 4 * n + 4);
    let robot = &sc.robot;
    let gains = gains_from_poles(given_poles(sc), 2 * n + 2).unwrap();
    let zeta0 = &sc.track_start[np..nz];
    let pj: PlanJet<'_> = plan.plan_jet();
    let cplan = CPlan::of(&pj);
    let (init, step, set_masses): (
        libloading::Symbol<InitFn>,
        libloading::Symbol<StepFn>,
        libloading::Symbol<MassesFn>,
    ) = unsafe {
        (
            lib.get(format!("xynr_n{n}_tracker_init").as_bytes()).unwrap(),
            lib.get(format!("xynr_n{n}_tracker_step").as_bytes()).unwrap(),
            lib.get(format!("xynr_n{n}_tracker_set_masses").as_bytes()).unwrap(),
        )
    };
    // the C struct, opaque here (a few hundred bytes for n = 3), in f64-aligned storage
    let mut ctr = vec![0.0f64; 4096];
    let cp = c_params(robot);
    let sigma = plan.sigma();
    let status = unsafe {
        init(
            ctr.as_mut_ptr(),
            cp.as_ptr(),
            &cplan,
            sigma.as_ptr(),
            gains.as_ptr(),
            h,
            zeta0.as_ptr(),
        )
    };
    assert_eq!(status, 0, "xynr_n{n}_tracker_init");
    let cm = c_masses(robot);
    assert_eq!(
        unsafe { set_masses(ctr.as_mut_ptr(), cm.as_ptr()) },
        0,
        "xynr_n{n}_tracker_set_masses"
    );
    let l = <M::Links as generated::Arr>::from_ref(robot.l()).unwrap();
    let params = M::params(l, &|i, j| robot.lambda(i, j), robot.g0());
    let g = <M::StateJet as generated::Arr>::from_ref(&gains).unwrap();
    let z0 = <M::ZetaDot as generated::Arr>::from_ref(zeta0).unwrap();
    let sg = <M::Links as generated::Arr>::from_ref(sigma).unwrap();
    let masses = rust_masses::<M>(&cm);
    let mut rtr = Tracker::<M>::new(&params, pj, sg, g, h, z0)
        .unwrap()
        .with_masses(&masses)
        .unwrap();
    let mut eq3 = CartesianForce::new(ChainPlant::from_robot(robot), Some(BASE_MASS)).unwrap();

    let t_end = plan.duration();
    let steps = (t_end / h).round() as usize;
    let mut plant = ChainPlant::from_robot(robot);
    let opts = Dop853Options {
        rtol: DEFAULT_RTOL,
        atol: DEFAULT_ATOL,
        min_step: 1e-12 * t_end.max(1.0),
        max_step: f64::INFINITY,
    };
    let mut dp = Dop853::new(nz, opts).unwrap();
    let mut y = vec![0.0; nz];
    y[..np].copy_from_slice(&sc.track_start[..np]);
    let mut run = Run {
        plant: Vec::new(),
        outs: Vec::new(),
        last: TrackerOut::default(),
        faults: Vec::new(),
        force_error: 0.0,
    };
    for k in 0..=steps {
        let t = k as f64 * h;
        let (mut q, qd) = (y[..n + 2].to_vec(), y[n + 2..np].to_vec());
        match corrupt.iter().find(|c| c.0 == k).map(|c| c.1) {
            Some(Corrupt::Orthogonal) => q[3] = q[2] + std::f64::consts::FRAC_PI_2,
            Some(Corrupt::Nan) => q[2] = f64::NAN,
            Some(Corrupt::Flip) => q[2] += std::f64::consts::PI,
            None => {}
        }
        let mut cout = COut::default();
        let cs = unsafe { step(ctr.as_mut_ptr(), t, q.as_ptr(), qd.as_ptr(), &mut cout) };
        let mut rout = TrackerOut::default();
        let qa = <M::Q as generated::Arr>::from_ref(&q).unwrap();
        let qda = <M::Q as generated::Arr>::from_ref(&qd).unwrap();
        let rs = code(rtr.step(t, qa, qda, &mut rout));
        let cout = cout.out();
        assert_eq!(
            (cs, bits(&cout)),
            (rs, bits(&rout)),
            "n = {n}, t = {t}: C and Rust trackers differ"
        );
        assert!(bits(&cout).iter().all(|b| f64::from_bits(*b).is_finite()));
        if cs != 0 {
            run.faults.push((k, cs, cout));
        } else {
            // the runtime's Eq. (3) (Cholesky of D_u) at the measured state and the held command
            let f = eq3.force(&q[2..], &qd[2..], cout.a).unwrap();
            let scale = f[0].hypot(f[1]);
            let d = (cout.force[0] - f[0]).hypot(cout.force[1] - f[1]) / scale;
            run.force_error = run.force_error.max(d);
        }
        run.plant.push(y[..np].to_vec());
        run.last = cout;
        run.outs.push(cout);
        if k == steps {
            break;
        }
        let base_acc = [cout.a[0], cout.a[1] - robot.g0()];
        let mut f = |_t: f64, yy: &[f64], dd: &mut [f64]| {
            plant.derivative(&yy[..np], base_acc, &mut dd[..np])?;
            dd[np..].iter_mut().for_each(|d| *d = 0.0);
            Ok(())
        };
        let t1 = ((k + 1) as f64 * h).min(t_end);
        dp.start(&mut f, t, &y, t_end - t).unwrap();
        while dp.t() < t1 {
            dp.step(&mut f, t1).unwrap();
        }
        y.copy_from_slice(dp.y());
    }
    run
}

fn final_error(e: [f64; 2]) -> f64 {
    e[0].hypot(e[1])
}

/// The runtime's own runs of the scenario: continuous, and sampled at `h` (rows at every sample).
fn runtime_runs(sc: &Scenario, plan: &Plan, h: f64) -> (f64, Vec<Vec<f64>>, f64) {
    let cfg = TrackConfig {
        limits: sc.limits,
        ..TrackConfig::new(sc.dt, given_poles(sc).to_vec())
    };
    let mut last = None;
    track(&sc.robot, plan, &sc.track_start, &cfg, |s| {
        last = Some([s.cp_ref[0] - s.cp[0], s.cp_ref[1] - s.cp[1]]);
        Ok(())
    })
    .unwrap();
    let continuous = final_error(last.unwrap());
    let cfg = TrackConfig {
        limits: sc.limits,
        ..TrackConfig::new(h, given_poles(sc).to_vec())
    };
    let p = Perturbation {
        period: h,
        ..Perturbation::default()
    };
    let mut rows = Vec::new();
    let mut last = None;
    track_with(&sc.robot, plan, &sc.track_start, &cfg, Some(&p), |s| {
        rows.push(s.plant.clone());
        last = Some([s.cp_ref[0] - s.cp[0], s.cp_ref[1] - s.cp[1]]);
        Ok(())
    })
    .unwrap();
    (continuous, rows, final_error(last.unwrap()))
}

fn plan_of(sc: &Scenario) -> Plan {
    runtime::app::resolve(sc).unwrap().plan
}

/// The trackers' library with the paper's tracking scenario under gravity and its plan, which
/// the guard and the refusal tests both drive (`None` without a C compiler, as [`library`]).
fn gravity_case(what: &str) -> Option<(&'static libloading::Library, Scenario, Plan)> {
    let lib = library(what)?;
    let sc = scenario("paper-tracking-gravity");
    let plan = plan_of(&sc);
    Some((lib, sc, plan))
}

/// The best a zero-order hold can do, as a yardstick: at every sample the continuous loop
/// (plant, law and compensator, Eq. 33) is integrated over the coming period from the plant's
/// state and the continuous compensator's ζ, and the plant is driven by the exact period mean of
/// its command, a = Δ(ẋ0, ẏ0)/h + (0, g0); ζ then takes the continuous loop's value. Returns the
/// final CP error. No rule computed from one sample's measurement can know this mean better.
fn held_mean_final_error<M: Module>(sc: &Scenario, plan: &Plan, h: f64) -> f64 {
    let n = M::N;
    let (np, nz, k) = (2 * n + 4, 4 * n + 4, 2 * n + 2);
    let robot = &sc.robot;
    let gains = gains_from_poles(given_poles(sc), k).unwrap();
    let l = <M::Links as generated::Arr>::from_ref(robot.l()).unwrap();
    let params = M::params(l, &|i, j| robot.lambda(i, j), robot.g0());
    let g = <M::StateJet as generated::Arr>::from_ref(&gains).unwrap();
    let t_end = plan.duration();
    let steps = (t_end / h).round() as usize;
    let (mut plant, mut inner) = (ChainPlant::from_robot(robot), ChainPlant::from_robot(robot));
    let held_opts = Dop853Options {
        rtol: DEFAULT_RTOL,
        atol: DEFAULT_ATOL,
        min_step: 1e-12 * t_end,
        max_step: f64::INFINITY,
    };
    let tight = Dop853Options {
        rtol: 1e-12,
        atol: 1e-14,
        ..held_opts
    };
    let (mut dp, mut dc) = (Dop853::new(np, held_opts).unwrap(), Dop853::new(nz, tight).unwrap());
    let mut y = sc.track_start.clone();
    let mut buf = TrackBuf::<M>::default();
    let (mut rx, mut ry) = (vec![0.0; k + 1], vec![0.0; k + 1]);
    let mut step_at = |t: f64, yy: &[f64], buf: &mut TrackBuf<M>| {
        plan.jet_at(t, &mut rx, &mut ry);
        let state = <M::State as generated::Arr>::from_ref(yy).unwrap();
        let refs = [&rx, &ry].map(|r| <M::FlatJet as generated::Arr>::from_ref(r).unwrap());
        M::track_step(&params, state, refs, g, buf.out()).unwrap();
        [rx[0] - buf.cp[0].as_ref()[0], ry[0] - buf.cp[1].as_ref()[0]]
    };
    let mut error = [0.0; 2];
    for s in 0..=steps {
        let t = s as f64 * h;
        error = step_at(t, &y, &mut buf);
        if s == steps {
            break;
        }
        let t1 = ((s + 1) as f64 * h).min(t_end);
        let mut fc = |tt: f64, yy: &[f64], dd: &mut [f64]| {
            let mut b = TrackBuf::<M>::default();
            step_at(tt, yy, &mut b);
            inner.derivative(&yy[..np], [b.a[0], b.a[1] - robot.g0()], &mut dd[..np])?;
            dd[np..].copy_from_slice(b.zeta_dot.as_ref());
            Ok(())
        };
        dc.start(&mut fc, t, &y, t1 - t).unwrap();
        while dc.t() < t1 {
            dc.step(&mut fc, t1).unwrap();
        }
        let yc = dc.y().to_vec();
        let a = [(yc[n + 2] - y[n + 2]) / (t1 - t), (yc[n + 3] - y[n + 3]) / (t1 - t)];
        let mut f = |_t: f64, yy: &[f64], dd: &mut [f64]| plant.derivative(yy, a, dd);
        dp.start(&mut f, t, &y[..np], t1 - t).unwrap();
        while dp.t() < t1 {
            dp.step(&mut f, t1).unwrap();
        }
        y[..np].copy_from_slice(dp.y());
        y[np..].copy_from_slice(&yc[np..]);
    }
    final_error(error)
}

/// What a scenario's sampled runs must reach at t = T.
#[derive(Clone, Copy)]
enum Expect {
    /// A final CP error within this factor of the continuous controller's.
    Continuous(f64),
    /// Within this factor of [`held_mean_final_error`]'s.
    HeldMean(f64),
}

/// The runs of one scenario at both periods: C = Rust bit for bit, C = runtime to 1e-9, final
/// error against the continuous controller's (and the held mean's when that is the bound).
fn check_scenario<M: Module>(lib: &libloading::Library, sc: &Scenario, expect: Expect) -> Vec<String> {
    let plan = plan_of(sc);
    let mut report = Vec::new();
    for h in [0.001, 0.005] {
        let run = closed_loop::<M>(lib, sc, &plan, h, &[]);
        assert!(
            run.faults.is_empty(),
            "{}: faults {:?}",
            sc.name,
            run.faults.iter().map(|f| f.1).collect::<Vec<_>>()
        );
        let (continuous, rows, sampled) = runtime_runs(sc, &plan, h);
        assert_eq!(rows.len(), run.plant.len(), "{} at h = {h}: sample counts", sc.name);
        let mut worst = 0.0f64;
        for (a, b) in run.plant.iter().zip(&rows) {
            for (x, y) in a.iter().zip(b) {
                worst = worst.max((x - y).abs() / x.abs().max(1.0));
            }
        }
        assert!(
            worst <= 1e-9,
            "{} at h = {h}: the FFI run leaves the runtime's sampled run by {worst:e}",
            sc.name
        );
        assert!(
            run.force_error <= 1e-12,
            "{} at h = {h}: the trackers' force leaves the runtime's Eq. (3) by {:e} of |F|",
            sc.name,
            run.force_error
        );
        let ffi = final_error(run.last.cp_error);
        approx::assert_relative_eq!(ffi, sampled, max_relative = 1e-6, epsilon = 1e-12);
        let mut line = format!(
            "{} (n = {}) at h = {} ms: final CP error {ffi:.3e} m (continuous {continuous:.3e} m, ratio {:.2}); FFI = runtime within {worst:.1e}; force = Eq. (3) within {:.1e}",
            sc.name,
            M::N,
            h * 1e3,
            ffi / continuous,
            run.force_error
        );
        match expect {
            Expect::Continuous(factor) => {
                assert!(
                    ffi <= factor * continuous,
                    "{line}: not within {factor} times the continuous controller's"
                );
            }
            Expect::HeldMean(factor) => {
                let mean = held_mean_final_error::<M>(sc, &plan, h);
                line += &format!("; exact held mean {mean:.3e} m (ratio {:.2})", ffi / mean);
                assert!(
                    ffi <= factor * mean,
                    "{line}: not within {factor} times the exact held mean's"
                );
            }
        }
        println!("{line}");
        report.push(line);
    }
    report
}

#[test]
fn the_c_tracker_drives_the_plant_like_the_runtime_and_the_rust_tracker() {
    let Some(lib) = library("the closed-loop FFI test") else {
        return;
    };
    // 10 cm off the path at the start. Under gravity the sampled loop ends within a factor 2 of
    // the continuous controller at both periods (n = 2 and 3; measured 0.55 to 0.98 of it).
    // Without gravity the plan's command is large and fast-turning (up to 44 m/s²), and any
    // zero-order hold leaves an error of order h² times its rate of change: the bound is the exact
    // period mean of the continuous command (2.4 and 79 times the continuous error at 1 and 5 ms),
    // which the tracker must come within 25 % of.
    check_scenario::<generated::n2::N2>(lib, &scenario("paper-tracking-gravity"), Expect::Continuous(2.0));
    check_scenario::<generated::n2::N2>(lib, &scenario("paper-tracking-no-gravity"), Expect::HeldMean(1.25));
    check_scenario::<generated::n3::N3>(lib, &three_rods(), Expect::Continuous(2.0));
}

#[test]
fn a_guard_mid_run_is_reported_and_the_command_stays_finite() {
    let Some((lib, sc, plan)) = gravity_case("the guard test") else {
        return;
    };
    let h = 0.005;
    let clean = closed_loop::<generated::n2::N2>(lib, &sc, &plan, h, &[]);
    let run = closed_loop::<generated::n2::N2>(
        lib,
        &sc,
        &plan,
        h,
        &[(1000, Corrupt::Orthogonal), (1001, Corrupt::Nan), (1500, Corrupt::Flip)],
    );
    let codes: Vec<(usize, c_int)> = run.faults.iter().map(|f| (f.0, f.1)).collect();
    let branch_1 = codegen::emit_tracker::BRANCH + 1;
    assert_eq!(
        codes,
        [(1000, 101), (1001, codegen::emit_tracker::NONFINITE), (1500, branch_1)]
    );
    // the faulted samples repeat the last good command (of sample 999, then of 1499)
    for f in &run.faults {
        let last_good = if f.0 < 1500 { 999 } else { 1499 };
        assert_eq!(
            bits(&f.2),
            bits(&run.outs[last_good]),
            "a fault must repeat the last good command"
        );
    }
    assert_ne!(
        bits(&run.outs[1002]),
        bits(&run.outs[999]),
        "the loop resumes after the faults"
    );
    // three held samples (15 ms) bridged, the loop converges as the clean run does (the error left
    // at T is the decaying transient's, which the bridged samples reshape, so only its size is
    // compared)
    let (e, e0) = (final_error(run.last.cp_error), final_error(clean.last.cp_error));
    assert!(e <= 2.0 * e0, "final CP error {e:e} after the faults, {e0:e} without");
}

#[test]
fn bad_branch_signs_and_masses_are_refused_by_name() {
    let Some((lib, sc, plan)) = gravity_case("the refusal test") else {
        return;
    };
    let robot = &sc.robot;
    let (init, set_masses): (libloading::Symbol<InitFn>, libloading::Symbol<MassesFn>) = unsafe {
        (
            lib.get(b"xynr_n2_tracker_init").unwrap(),
            lib.get(b"xynr_n2_tracker_set_masses").unwrap(),
        )
    };
    let pj = plan.plan_jet();
    let cplan = CPlan::of(&pj);
    let gains = gains_from_poles(given_poles(&sc), 6).unwrap();
    let zeta0 = &sc.track_start[8..12];
    let cp = c_params(robot);
    let mut ctr = vec![0.0f64; 4096];
    let mut c_init = |sigma: [f64; 2]| unsafe {
        init(
            ctr.as_mut_ptr(),
            cp.as_ptr(),
            &cplan,
            sigma.as_ptr(),
            gains.as_ptr(),
            0.001,
            zeta0.as_ptr(),
        )
    };
    assert_eq!(c_init([1.0, 0.5]), codegen::emit_tracker::BAD_SIGMA);
    assert_eq!(c_init([1.0, 1.0]), 0);
    let params = generated::n2::N2::params(&[robot.l()[0], robot.l()[1]], &|i, j| robot.lambda(i, j), robot.g0());
    let g = <[f64; 6] as generated::Arr>::from_ref(&gains).unwrap();
    let z0 = <[f64; 4] as generated::Arr>::from_ref(zeta0).unwrap();
    let r = Tracker::<generated::n2::N2>::new(&params, pj, &[1.0, 0.5], g, 0.001, z0);
    let e = r.unwrap_err();
    assert_eq!(e, generated::TrackerInitError::Sigma);
    assert!(e.to_string().starts_with("sigma:"), "{e}");
    let tr = Tracker::<generated::n2::N2>::new(&params, pj, &[1.0, 1.0], g, 0.001, z0).unwrap();
    // each bad field in turn: a zero mass, a negative inertia, a NaN d, a zero spacing
    let good = c_masses(robot);
    for (slot, value) in [(0, 0.0), (4, -1.0), (2, f64::NAN), (7, 0.0)] {
        let mut cm = good.clone();
        cm[slot] = value;
        assert_eq!(
            unsafe { set_masses(ctr.as_mut_ptr(), cm.as_ptr()) },
            codegen::emit_tracker::BAD_MASSES,
            "slot {slot} = {value}"
        );
        let masses = rust_masses::<generated::n2::N2>(&cm);
        let e = tr.with_masses(&masses).unwrap_err();
        assert_eq!(e, generated::TrackerInitError::Masses);
        assert!(e.to_string().starts_with("masses:"), "{e}");
    }
    assert_eq!(unsafe { set_masses(ctr.as_mut_ptr(), good.as_ptr()) }, 0);
}

/// Random arm data for `kind`: an R body of 1..20 kg with its centre of mass on its link (RP's
/// rotating link: within 2 m of the shoulder) and its inertia 0.1..5 kg m²; a P body of a fixed
/// 5..12 kg.
fn random_arm(kind: BaseKind, rng: &mut xynr_tests::TestRng) -> ArmInertia {
    let mut r = |len: f64| ArmLink::Revolute {
        mass: rng.gen_range(1.0..20.0),
        com: rng.gen_range(0.0..len),
        inertia: rng.gen_range(0.1..5.0),
    };
    let links = match kind {
        BaseKind::RR { a1, a2, .. } => [r(a1), r(a2)],
        BaseKind::RP => [r(2.0), ArmLink::Prismatic { mass: 7.0 }],
        BaseKind::PR { a, .. } => [ArmLink::Prismatic { mass: 12.0 }, r(a)],
        BaseKind::PP => [ArmLink::Prismatic { mass: 9.0 }, ArmLink::Prismatic { mass: 5.0 }],
    };
    ArmInertia::new(kind, links).unwrap()
}

/// The C and the Rust tracker's torque output along `samples` periods of `h` of the closed loop
/// (the runtime's chain plant under the held command, as [`closed_loop`]), both stepped from the
/// measured joints (`step_joints`; the joints from the base's inverse kinematics of the plant's
/// base point): the same bits at every sample, and the torques those of the runtime's whole-robot
/// model (`ArmDynamics::torques`: its Eq. (3) a Cholesky solve, its arm terms held to an
/// independent Lagrangian by `tests/tests/arm.rs`) at the measured state and the held command.
/// Returns the largest difference from the runtime's, relative to |τ|.
fn torque_loop<M: Module>(
    lib: &libloading::Library,
    sc: &Scenario,
    plan: &Plan,
    base: Base,
    arm: ArmInertia,
    h: f64,
    samples: usize,
) -> f64 {
    let n = M::N;
    let (np, nz) = (2 * n + 4, 4 * n + 4);
    let robot = &sc.robot;
    let gains = gains_from_poles(given_poles(sc), 2 * n + 2).unwrap();
    let zeta0 = &sc.track_start[np..nz];
    let pj: PlanJet<'_> = plan.plan_jet();
    let cplan = CPlan::of(&pj);
    let sym = |name: &str| format!("xynr_n{n}_tracker_{name}");
    let (init, step_joints, set_masses, set_arm): (
        libloading::Symbol<InitFn>,
        libloading::Symbol<StepFn>,
        libloading::Symbol<MassesFn>,
        libloading::Symbol<ArmFn>,
    ) = unsafe {
        (
            lib.get(sym("init").as_bytes()).unwrap(),
            lib.get(sym("step_joints").as_bytes()).unwrap(),
            lib.get(sym("set_masses").as_bytes()).unwrap(),
            lib.get(sym("set_arm").as_bytes()).unwrap(),
        )
    };
    let mut ctr = vec![0.0f64; 4096];
    let cp = c_params(robot);
    let sigma = plan.sigma();
    let on_board = arm.on_board(&base);
    // the arm's own inertia replaces the lumped D_T0: zero here
    let mut cm = c_masses(robot);
    let len = cm.len();
    cm[len - 4..].iter_mut().for_each(|v| *v = 0.0);
    unsafe {
        assert_eq!(
            init(
                ctr.as_mut_ptr(),
                cp.as_ptr(),
                &cplan,
                sigma.as_ptr(),
                gains.as_ptr(),
                h,
                zeta0.as_ptr()
            ),
            0
        );
        assert_eq!(set_masses(ctr.as_mut_ptr(), cm.as_ptr()), 0);
        assert_eq!(set_arm(ctr.as_mut_ptr(), &on_board), 0, "{on_board:?}");
    }
    let l = <M::Links as generated::Arr>::from_ref(robot.l()).unwrap();
    let params = M::params(l, &|i, j| robot.lambda(i, j), robot.g0());
    let g = <M::StateJet as generated::Arr>::from_ref(&gains).unwrap();
    let z0 = <M::ZetaDot as generated::Arr>::from_ref(zeta0).unwrap();
    let sg = <M::Links as generated::Arr>::from_ref(sigma).unwrap();
    let masses = Masses::<M> {
        base_mass: [[0.0; 2]; 2],
        ..rust_masses::<M>(&cm)
    };
    let mut rtr = Tracker::<M>::new(&params, pj, sg, g, h, z0)
        .unwrap()
        .with_masses(&masses)
        .unwrap()
        .with_arm(&on_board)
        .unwrap();
    let mut dynamics = ArmDynamics::new(base, Some(arm), ChainPlant::from_robot(robot)).unwrap();

    let t_end = plan.duration();
    let mut plant = ChainPlant::from_robot(robot);
    let opts = Dop853Options {
        rtol: DEFAULT_RTOL,
        atol: DEFAULT_ATOL,
        min_step: 1e-12 * t_end.max(1.0),
        max_step: f64::INFINITY,
    };
    let mut dp = Dop853::new(nz, opts).unwrap();
    let mut y = vec![0.0; nz];
    y[..np].copy_from_slice(&sc.track_start[..np]);
    let mut joints: Option<[f64; 2]> = None;
    let mut worst = 0.0f64;
    for k in 0..samples {
        let t = k as f64 * h;
        let p = [y[0], y[1]];
        let q = match joints {
            Some(prev) => base.inverse_near(p, prev).unwrap(),
            None => base.inverse(p).unwrap(),
        };
        joints = Some(q);
        let qd = base.inverse_velocity(q, [y[n + 2], y[n + 3]]).unwrap();
        let x: Vec<f64> = q.iter().chain(&y[2..n + 2]).copied().collect();
        let xd: Vec<f64> = qd.iter().chain(&y[n + 4..np]).copied().collect();
        let mut cout = COut::default();
        let cs = unsafe { step_joints(ctr.as_mut_ptr(), t, x.as_ptr(), xd.as_ptr(), &mut cout) };
        let mut rout = TrackerOut::default();
        let xa = <M::Q as generated::Arr>::from_ref(&x).unwrap();
        let xda = <M::Q as generated::Arr>::from_ref(&xd).unwrap();
        let rs = code(rtr.step_joints(t, xa, xda, &mut rout));
        let cout = cout.out();
        assert_eq!(
            (cs, bits(&cout)),
            (rs, bits(&rout)),
            "{} n = {n}, t = {t}: C and Rust trackers differ",
            base.kind_name()
        );
        assert_eq!(cs, 0, "{} n = {n}, t = {t}: the step faulted", base.kind_name());
        let want = dynamics.torques(q, qd, &y[2..n + 2], &y[n + 4..np], cout.a).unwrap();
        let scale = want[0].hypot(want[1]);
        let d = (cout.tau_sample[0] - want[0]).hypot(cout.tau_sample[1] - want[1]) / scale;
        worst = worst.max(d);
        // the held torques are the period's mean along the motion: near the sample's, O(h) apart
        let mean = (cout.tau[0] - want[0]).hypot(cout.tau[1] - want[1]) / scale;
        assert!(
            mean < 0.05,
            "t = {t}: the period's mean torque is {mean:e} of |tau| away"
        );
        let base_acc = [cout.a[0], cout.a[1] - robot.g0()];
        let mut f = |_t: f64, yy: &[f64], dd: &mut [f64]| {
            plant.derivative(&yy[..np], base_acc, &mut dd[..np])?;
            dd[np..].iter_mut().for_each(|d| *d = 0.0);
            Ok(())
        };
        dp.start(&mut f, t, &y, t_end - t).unwrap();
        while dp.t() < t + h {
            dp.step(&mut f, t + h).unwrap();
        }
        y.copy_from_slice(dp.y());
    }
    worst
}

#[test]
fn the_torque_output_is_the_whole_robots_computed_torque_in_c_and_rust() {
    let Some((lib, sc2, plan2)) = gravity_case("the torque-output test") else {
        return;
    };
    let sc3 = three_rods();
    let plan3 = plan_of(&sc3);
    let mut rng = xynr_tests::rng(30);
    // the plans' base point stays near (0.9..2, 1): every base below reaches it away from a
    // kinematic singularity
    let bases = [
        Base::new(BaseKind::RR {
            a1: 3.5,
            a2: 2.5,
            elbow: Elbow::Right,
        })
        .unwrap(),
        Base::with_origin(BaseKind::RP, [-0.5, -0.3]).unwrap(),
        Base::with_origin(
            BaseKind::PR {
                a: 2.0,
                elbow: Elbow::Right,
            },
            [0.2, 0.1],
        )
        .unwrap(),
        Base::with_origin(BaseKind::PP, [0.3, -0.2]).unwrap(),
    ];
    for base in bases {
        for _ in 0..3 {
            let arm = random_arm(base.kind(), &mut rng);
            // 2 s at 5 ms: the off-path start's transient, where the joints move most
            let d2 = torque_loop::<generated::n2::N2>(lib, &sc2, &plan2, base, arm, 0.005, 400);
            let d3 = torque_loop::<generated::n3::N3>(lib, &sc3, &plan3, base, arm, 0.005, 400);
            println!(
                "{}: C = Rust bit for bit; torques = the runtime's whole robot within {d2:.1e} (n = 2), {d3:.1e} (n = 3) of |tau|",
                base.kind_name()
            );
            assert!(d2 <= 1e-12 && d3 <= 1e-12, "{}: {d2:e}, {d3:e}", base.kind_name());
        }
    }
}

#[test]
fn a_bad_arm_and_a_missing_one_are_refused() {
    let Some((lib, sc, plan)) = gravity_case("the arm refusal test") else {
        return;
    };
    let robot = &sc.robot;
    let (init, set_masses, set_arm, step_joints): (
        libloading::Symbol<InitFn>,
        libloading::Symbol<MassesFn>,
        libloading::Symbol<ArmFn>,
        libloading::Symbol<StepFn>,
    ) = unsafe {
        (
            lib.get(b"xynr_n2_tracker_init").unwrap(),
            lib.get(b"xynr_n2_tracker_set_masses").unwrap(),
            lib.get(b"xynr_n2_tracker_set_arm").unwrap(),
            lib.get(b"xynr_n2_tracker_step_joints").unwrap(),
        )
    };
    let pj = plan.plan_jet();
    let cplan = CPlan::of(&pj);
    let gains = gains_from_poles(given_poles(&sc), 6).unwrap();
    let zeta0 = &sc.track_start[8..12];
    let cp = c_params(robot);
    let mut ctr = vec![0.0f64; 4096];
    let c_init = |ctr: &mut Vec<f64>| unsafe {
        init(
            ctr.as_mut_ptr(),
            cp.as_ptr(),
            &cplan,
            plan.sigma().as_ptr(),
            gains.as_ptr(),
            0.001,
            zeta0.as_ptr(),
        )
    };
    assert_eq!(c_init(&mut ctr), 0);
    let params = generated::n2::N2::params(&[robot.l()[0], robot.l()[1]], &|i, j| robot.lambda(i, j), robot.g0());
    let g = <[f64; 6] as generated::Arr>::from_ref(&gains).unwrap();
    let z0 = <[f64; 4] as generated::Arr>::from_ref(zeta0).unwrap();
    let sg = <[f64; 2] as generated::Arr>::from_ref(plan.sigma()).unwrap();
    let fresh = || Tracker::<generated::n2::N2>::new(&params, pj, sg, g, 0.001, z0).unwrap();
    let base = Base::new(BaseKind::RR {
        a1: 3.5,
        a2: 2.5,
        elbow: Elbow::Right,
    })
    .unwrap();
    let good = random_arm(base.kind(), &mut xynr_tests::rng(31)).on_board(&base);
    // no masses yet: refused; and step_joints without an arm says so, repeating the held output
    assert_eq!(
        unsafe { set_arm(ctr.as_mut_ptr(), &good) },
        codegen::emit_tracker::BAD_ARM
    );
    assert_eq!(fresh().with_arm(&good).unwrap_err(), generated::TrackerInitError::Arm);
    let x = [0.1, 1.5, std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2];
    let mut cout = COut::default();
    let cs = unsafe { step_joints(ctr.as_mut_ptr(), 0.0, x.as_ptr(), [0.0; 4].as_ptr(), &mut cout) };
    let mut rout = TrackerOut::default();
    let rs = code(fresh().step_joints(0.0, &x, &[0.0; 4], &mut rout));
    assert_eq!((cs, rs), (codegen::emit_tracker::NO_ARM, codegen::emit_tracker::NO_ARM));
    assert_eq!(bits(&cout.out()), bits(&TrackerOut::default()));
    // lumped masses (a non-zero D_T0) with an arm: refused
    let lumped = c_masses(robot);
    assert_eq!(unsafe { set_masses(ctr.as_mut_ptr(), lumped.as_ptr()) }, 0);
    assert_eq!(
        unsafe { set_arm(ctr.as_mut_ptr(), &good) },
        codegen::emit_tracker::BAD_ARM
    );
    let lumped_rust = fresh().with_masses(&rust_masses(&lumped)).unwrap();
    let e = lumped_rust.with_arm(&good).unwrap_err();
    assert!(e.to_string().starts_with("arm:"), "{e}");
    // each bad value in turn, with massless-base masses
    let mut cm = lumped.clone();
    let len = cm.len();
    cm[len - 4..].iter_mut().for_each(|v| *v = 0.0);
    assert_eq!(c_init(&mut ctr), 0);
    assert_eq!(unsafe { set_masses(ctr.as_mut_ptr(), cm.as_ptr()) }, 0);
    let ok = fresh()
        .with_masses(&Masses {
            base_mass: [[0.0; 2]; 2],
            ..rust_masses(&cm)
        })
        .unwrap();
    let bad: [fn(&mut generated::Arm); 5] = [
        |a| a.mass[0] = 0.0,
        |a| a.mass[1] = f64::NAN,
        |a| a.inertia[1] = -1.0,
        |a| a.length[0] = 0.0,
        |a| a.origin[1] = f64::INFINITY,
    ];
    for (i, spoil) in bad.iter().enumerate() {
        let mut arm = good;
        spoil(&mut arm);
        assert_eq!(
            unsafe { set_arm(ctr.as_mut_ptr(), &arm) },
            codegen::emit_tracker::BAD_ARM,
            "case {i}"
        );
        assert_eq!(
            ok.with_arm(&arm).unwrap_err(),
            generated::TrackerInitError::Arm,
            "case {i}"
        );
    }
    assert_eq!(unsafe { set_arm(ctr.as_mut_ptr(), &good) }, 0);
    assert!(ok.with_arm(&good).is_ok());
    // with the arm, masses with a lumped D_T0 are refused
    assert_eq!(
        unsafe { set_masses(ctr.as_mut_ptr(), lumped.as_ptr()) },
        codegen::emit_tracker::BAD_MASSES
    );
}
