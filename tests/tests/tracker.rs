//! The whole on-board tracker in closed loop. The committed C (`generated/c/xynr_nN_tracker.c`,
//! `xynr_nN.c`, `xynr_plan.c`) is compiled with the system C compiler under
//! `-std=c99 -O2 -Wall -Wextra -Werror -pedantic` into a shared library and called through FFI;
//! it drives the runtime's independent plant (Eq. (10), DOP853 as in `xynr run`) at periods of
//! 1 ms and 5 ms, with its command held between samples, on the paper's two tracking scenarios
//! (n = 2) and a three-rod version of the gravity one (n = 3). At every sample:
//! - the Rust `generated::Tracker` on the same measurement gives the same bits (status, command,
//!   u, CP error);
//! - the plant state equals the runtime's own sampled-controller run (`track_with` with
//!   `Perturbation::period`, the same compensator rule in Rust) to 1e-9 of its scale.
//!
//! The final CP error is printed beside the continuous controller's (`track`); under gravity
//! it must be below 1 cm (the runs start 10 cm off the path). A guard fired mid-run (a measurement with two links
//! at right angles, then a NaN) is reported with the module's code and the command repeats the
//! last good one, finite; the loop recovers. Every tracker file of every shipped n compiles
//! warning-free. Without a C compiler the test prints why and passes without comparing.

use std::ffi::c_int;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use generated::{Fault, Guard, Module, PlanJet, Tracker, TrackerOut};
use runtime::app::scenario::Scenario;
use runtime::model::plant::ChainPlant;
use runtime::plan::planner::{gains_from_poles, Plan};
use runtime::sim::dop853::{Dop853, Dop853Options};
use runtime::sim::perturb::Perturbation;
use runtime::sim::simulate::{track, track_with, TrackConfig, DEFAULT_ATOL, DEFAULT_RTOL};
use runtime::Robot;

const FLAGS: [&str; 7] = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fPIC"];

fn compiler() -> Option<String> {
    let cc = std::env::var("CC")
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "cc".into());
    let ok = Command::new(&cc)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some(cc)
}

fn c_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../generated/c")
        .canonicalize()
        .unwrap()
}

/// Compiles `files` of generated/c (two at a time: 2 cores) into objects in `dir`.
fn compile(cc: &str, dir: &Path, files: &[String]) -> Vec<PathBuf> {
    let mut objs = Vec::new();
    for chunk in files.chunks(2) {
        let mut jobs = Vec::new();
        for f in chunk {
            let obj = dir.join(f.replace(".c", ".o"));
            let child = Command::new(cc)
                .args(FLAGS)
                .arg("-c")
                .arg(c_dir().join(f))
                .arg("-o")
                .arg(&obj)
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            jobs.push((f, child));
            objs.push(obj);
        }
        for (f, child) in jobs {
            let o = child.wait_with_output().unwrap();
            assert!(
                o.status.success(),
                "{f} does not compile cleanly with {cc} {FLAGS:?}:\n{}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    objs
}

/// The shared library of the trackers for n = 2 and 3 (and, compiled only, every shipped n's
/// tracker file: they must all be warning-free).
fn build_library(cc: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xynr-tracker-ffi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let others: Vec<String> = generated::SHIPPED
        .iter()
        .filter(|n| !matches!(n, 2 | 3))
        .map(|n| format!("xynr_n{n}_tracker.c"))
        .collect();
    compile(cc, &dir, &others);
    let mut files = vec!["xynr_plan.c".to_string()];
    for n in [2, 3] {
        files.push(format!("xynr_n{n}.c"));
        files.push(format!("xynr_n{n}_tracker.c"));
    }
    let objs = compile(cc, &dir, &files);
    let lib = dir.join("libxynr_tracker.so");
    let o = Command::new(cc)
        .arg("-shared")
        .args(&objs)
        .arg("-o")
        .arg(&lib)
        .arg("-lm")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "linking failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    lib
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

/// `xynr_nN_tracker_out`.
#[repr(C)]
#[derive(Clone, Copy, Default)]
struct COut {
    a: [f64; 2],
    u: [f64; 2],
    cp_error: [f64; 2],
}

type InitFn = unsafe extern "C" fn(*mut f64, *const f64, *const CPlan, *const f64, f64, *const f64) -> c_int;
type StepFn = unsafe extern "C" fn(*mut f64, f64, *const f64, *const f64, *mut COut) -> c_int;

/// The C return code of a Rust fault (the module's guard codes, the tracker's 200).
fn code(r: Result<(), Fault>) -> c_int {
    match r {
        Ok(()) => 0,
        Err(Fault::Guard(Guard::Lrap { link, .. })) => link as c_int,
        Err(Fault::Guard(Guard::Orthogonal { link, .. })) => 100 + link as c_int,
        // the module's flat map only; the tracker's step never calls it
        Err(Fault::Guard(Guard::Overflow)) => codegen::emit_c::OVERFLOW,
        Err(Fault::NonFinite) => codegen::emit_tracker::NONFINITE,
    }
}

fn bits(o: &TrackerOut) -> [u64; 6] {
    let v = [o.a, o.u, o.cp_error].concat();
    std::array::from_fn(|i| v[i].to_bits())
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

/// What one FFI closed-loop run logged: the plant state at every sample, the last output, and
/// the faults (sample index, code, output).
struct Run {
    plant: Vec<Vec<f64>>,
    outs: Vec<TrackerOut>,
    last: TrackerOut,
    faults: Vec<(usize, c_int, TrackerOut)>,
}

/// Which measurement to corrupt at a sample.
#[derive(Clone, Copy)]
enum Corrupt {
    /// Links 1 and 2 at right angles: the reverse map's ORTHOGONAL_1 guard.
    Orthogonal,
    /// θ_1 = NaN.
    Nan,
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
    let gains = gains_from_poles(&sc.poles, 2 * n + 2).unwrap();
    let zeta0 = &sc.track_start[np..nz];
    let pj: PlanJet<'_> = plan.plan_jet();
    let cplan = CPlan {
        duration: pj.duration,
        origin: pj.origin,
        degree: pj.degree as c_int,
        orders: pj.orders as c_int,
        rows: [pj.rows[0].as_ptr(), pj.rows[1].as_ptr()],
    };
    let (init, step): (libloading::Symbol<InitFn>, libloading::Symbol<StepFn>) = unsafe {
        (
            lib.get(format!("xynr_n{n}_tracker_init").as_bytes()).unwrap(),
            lib.get(format!("xynr_n{n}_tracker_step").as_bytes()).unwrap(),
        )
    };
    // the C struct, opaque here (a few hundred bytes for n = 3), in f64-aligned storage
    let mut ctr = vec![0.0f64; 4096];
    let cp = c_params(robot);
    let status = unsafe { init(ctr.as_mut_ptr(), cp.as_ptr(), &cplan, gains.as_ptr(), h, zeta0.as_ptr()) };
    assert_eq!(status, 0, "xynr_n{n}_tracker_init");
    let l = <M::Links as generated::Arr>::from_ref(robot.l()).unwrap();
    let params = M::params(l, &|i, j| robot.lambda(i, j), robot.g0());
    let g = <M::StateJet as generated::Arr>::from_ref(&gains).unwrap();
    let z0 = <M::ZetaDot as generated::Arr>::from_ref(zeta0).unwrap();
    let mut rtr = Tracker::<M>::new(&params, pj, g, h, z0).unwrap();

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
    };
    for k in 0..=steps {
        let t = k as f64 * h;
        let (mut q, qd) = (y[..n + 2].to_vec(), y[n + 2..np].to_vec());
        match corrupt.iter().find(|c| c.0 == k).map(|c| c.1) {
            Some(Corrupt::Orthogonal) => q[3] = q[2] + std::f64::consts::FRAC_PI_2,
            Some(Corrupt::Nan) => q[2] = f64::NAN,
            None => {}
        }
        let mut cout = COut::default();
        let cs = unsafe { step(ctr.as_mut_ptr(), t, q.as_ptr(), qd.as_ptr(), &mut cout) };
        let mut rout = TrackerOut::default();
        let qa = <M::Q as generated::Arr>::from_ref(&q).unwrap();
        let qda = <M::Q as generated::Arr>::from_ref(&qd).unwrap();
        let rs = code(rtr.step(t, qa, qda, &mut rout));
        let cout = TrackerOut {
            a: cout.a,
            u: cout.u,
            cp_error: cout.cp_error,
        };
        assert_eq!(
            (cs, bits(&cout)),
            (rs, bits(&rout)),
            "n = {n}, t = {t}: C and Rust trackers differ"
        );
        assert!(bits(&cout).iter().all(|b| f64::from_bits(*b).is_finite()));
        if cs != 0 {
            run.faults.push((k, cs, cout));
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
        ..TrackConfig::new(sc.dt, sc.poles.clone())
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
        ..TrackConfig::new(h, sc.poles.clone())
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
    runtime::app::resolve::resolve(sc).unwrap().plan
}

/// The runs of one scenario at both periods: C = Rust bit for bit, C = runtime to 1e-9, final
/// error against the continuous controller's.
fn check_scenario<M: Module>(lib: &libloading::Library, sc: &Scenario, converges_below: Option<f64>) -> Vec<String> {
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
        let ffi = final_error(run.last.cp_error);
        approx::assert_relative_eq!(ffi, sampled, max_relative = 1e-6, epsilon = 1e-12);
        let line = format!(
            "{} (n = {}) at h = {} ms: final CP error {ffi:.3e} m (continuous {continuous:.3e} m, ratio {:.2}); FFI = runtime within {worst:.1e}",
            sc.name,
            M::N,
            h * 1e3,
            ffi / continuous
        );
        println!("{line}");
        if let Some(bound) = converges_below {
            assert!(ffi < bound, "{line}: does not converge below {bound} m");
        }
        report.push(line);
    }
    report
}

#[test]
fn the_c_tracker_drives_the_plant_like_the_runtime_and_the_rust_tracker() {
    let Some(cc) = compiler() else {
        println!("no C compiler (set CC): the closed-loop FFI test did not run");
        return;
    };
    let lib_path = build_library(&cc);
    let lib = unsafe { libloading::Library::new(&lib_path) }.unwrap();
    // 10 cm off the path at the start; under gravity the sampled loop ends within `xynr robust`'s
    // 1 cm success threshold (n = 2: 0.05 mm at 1 ms, 0.23 mm at 5 ms; n = 3: 0.67 mm, 2.6 mm).
    // Without gravity the plan's LRAP accelerations are 0.1 m/s², and the command held over one
    // period already leaves centimetres (as in the sampling criterion): that run is compared, not
    // bounded.
    check_scenario::<generated::n2::N2>(&lib, &scenario("paper-tracking-gravity"), Some(1e-2));
    check_scenario::<generated::n2::N2>(&lib, &scenario("paper-tracking-no-gravity"), None);
    check_scenario::<generated::n3::N3>(&lib, &three_rods(), Some(1e-2));
}

#[test]
fn a_guard_mid_run_is_reported_and_the_command_stays_finite() {
    let Some(cc) = compiler() else {
        println!("no C compiler (set CC): the guard test did not run");
        return;
    };
    let lib_path = build_library(&cc);
    let lib = unsafe { libloading::Library::new(&lib_path) }.unwrap();
    let sc = scenario("paper-tracking-gravity");
    let plan = plan_of(&sc);
    let h = 0.005;
    let clean = closed_loop::<generated::n2::N2>(&lib, &sc, &plan, h, &[]);
    let run = closed_loop::<generated::n2::N2>(
        &lib,
        &sc,
        &plan,
        h,
        &[(1000, Corrupt::Orthogonal), (1001, Corrupt::Nan)],
    );
    let codes: Vec<(usize, c_int)> = run.faults.iter().map(|f| (f.0, f.1)).collect();
    assert_eq!(codes, [(1000, 101), (1001, codegen::emit_tracker::NONFINITE)]);
    // the faulted samples repeat the command of sample 999
    for f in &run.faults {
        assert_eq!(
            bits(&f.2),
            bits(&run.outs[999]),
            "a fault must repeat the last good command"
        );
    }
    assert_ne!(
        bits(&run.outs[1002]),
        bits(&run.outs[999]),
        "the loop resumes after the faults"
    );
    // two held samples (10 ms) bridged, the loop ends as the clean run does
    let (e, e0) = (final_error(run.last.cp_error), final_error(clean.last.cp_error));
    assert!(
        (e - e0).abs() < 0.1 * e0,
        "final CP error {e:e} after the faults, {e0:e} without"
    );
}
