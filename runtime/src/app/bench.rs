//! `xynr bench`: per function and n (every module `generated::for_each_module!` lists), three
//! columns timed interleaved in one run so that machine noise hits them alike: the generic
//! implementation, the checked generated one (`Generated<M>` behind `dyn FlatMaps`: lengths,
//! input finiteness, in-line guards, output overflow check) and the raw emitted function (its
//! in-line guards included, no wrapper); the closed loop's simulated-time rate; and the
//! integrators' work–precision (error against a tight reference, against wall time).
//! The criterion benchmarks in `runtime/benches/` measure the same with statistics.

use crate::error::InputError;
use generated::{Arr, ControllerBuf, FlatMapBuf, Module, TrackBuf};

use crate::app::casadi::{library_path, CasadiFlatMap, Formulation};
use crate::app::emitted_c::CFlatMap;
use crate::app::paper::SCENARIOS;
use crate::app::resolve::{resolve, Resolved};
use crate::app::scenario::Scenario;
use crate::error::Result;
use crate::maps::{select, FlatMaps, Generated, Impl};
use crate::maps::{state_jet_len, ControlOutput, FlatOutput, TrackStep};
use crate::model::robot::{PassiveLink, Robot};
use crate::sim::simulate::{track, Method, TrackConfig};
use crate::Generic;
use std::hint::black_box;
use std::time::Instant;

/// The functions compared.
pub const FUNCTIONS: [&str; 6] = ["flat_map", "state_to_flat", "f", "g", "controller", "track_step"];

/// Deterministic inputs for n links: a robot with unequal links and `count` regular states and
/// jets, plus a tracking reference and gains for `track_step`.
pub struct Inputs {
    pub robot: Robot,
    pub states: Vec<Vec<f64>>,
    pub jets: Vec<(Vec<f64>, Vec<f64>)>,
    pub sigma: Vec<f64>,
    /// Reference CP_n derivatives 0..=2n+2 per axis (the first jet; zeros when `count` is 0).
    pub reference: [Vec<f64>; 2],
    /// Tracking-law gains, 2n + 2 of them.
    pub gains: Vec<f64>,
}

/// A small linear congruential generator: the benchmark inputs must not depend on a crate.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// Builds benchmark inputs: states come from the flat map of gentle random jets, so every one
/// is regular (no singularity), as a control loop would see.
pub fn inputs(n: usize, count: usize, seed: u64) -> Result<Inputs> {
    let mut r = Lcg(seed);
    let links = (0..n)
        .map(|_| {
            let mass = r.range(0.5, 2.0);
            let com = r.range(0.3, 0.6);
            PassiveLink {
                mass,
                com,
                inertia: mass * com * com * r.range(0.2, 0.6),
                spacing: None,
            }
        })
        .collect();
    let robot = Robot::new(links, 9.81)?;
    let mut gm = Generic::new(&robot)?;
    let sigma = vec![1.0; n];
    let mut states = Vec::with_capacity(count);
    let mut jets = Vec::with_capacity(count);
    let mut out = FlatOutput::new(n);
    while states.len() < count {
        let len = 2 * n + 3;
        let mut cx: Vec<f64> = (0..len).map(|_| r.range(-0.05, 0.05)).collect();
        let mut cy: Vec<f64> = (0..len).map(|_| r.range(-0.05, 0.05)).collect();
        cx[2] = r.range(-1.0, 1.0);
        cy[2] = r.range(-1.0, 1.0);
        if gm.flat_map_into(&sigma, &cx, &cy, &mut out).is_ok() && gm.controller(&out.ext_state(), [0.1, 0.1]).is_ok() {
            states.push(out.ext_state());
            jets.push((cx, cy));
        }
    }
    let reference = match jets.first() {
        Some((x, y)) => [x.clone(), y.clone()],
        None => [vec![0.0; 2 * n + 3], vec![0.0; 2 * n + 3]],
    };
    let gains = (0..state_jet_len(n)).map(|j| 1.0 + j as f64).collect();
    Ok(Inputs {
        robot,
        states,
        jets,
        sigma,
        reference,
        gains,
    })
}

/// Mean ns per call of `function` over all inputs, `reps` passes.
fn time_one(m: &mut dyn FlatMaps, inp: &Inputs, function: &str, reps: usize) -> f64 {
    let n = inp.robot.n();
    let mut fo = FlatOutput::new(n);
    let mut co = ControlOutput::new(n);
    let k = state_jet_len(n);
    let (mut jx, mut jy) = (vec![0.0; k], vec![0.0; k]);
    let u = [0.1, -0.2];
    let calls = reps * inp.states.len();
    // one loop per function: dispatching on the name inside the loop would add a constant to
    // both sides and blur the ratio
    let t = Instant::now();
    match function {
        "flat_map" => {
            for _ in 0..reps {
                for (cx, cy) in &inp.jets {
                    let _ = m.flat_map_into(black_box(&inp.sigma), black_box(cx), black_box(cy), &mut fo);
                    black_box(&fo);
                }
            }
        }
        "state_to_flat" => {
            for _ in 0..reps {
                for s in &inp.states {
                    let _ = m.state_to_flat_into(black_box(s), &mut jx, &mut jy);
                    black_box(&jx);
                }
            }
        }
        "f" => {
            for _ in 0..reps {
                for s in &inp.states {
                    black_box(m.f(black_box(s)).ok());
                }
            }
        }
        "g" => {
            for _ in 0..reps {
                for s in &inp.states {
                    black_box(m.g(black_box(s), black_box(u)).ok());
                }
            }
        }
        "controller" => {
            for _ in 0..reps {
                for s in &inp.states {
                    let _ = m.controller_into(black_box(s), black_box(u), &mut co);
                    black_box(&co);
                }
            }
        }
        _ => {
            let mut ts = TrackStep::new(n);
            let r = [&inp.reference[0][..], &inp.reference[1][..]];
            for _ in 0..reps {
                for s in &inp.states {
                    let _ = m.track_step_into(black_box(s), black_box(r), black_box(&inp.gains), &mut ts);
                    black_box(&ts);
                }
            }
        }
    }
    t.elapsed().as_secs_f64() * 1e9 / calls as f64
}

/// The raw emitted functions of module M on the same inputs (converted to its arrays first).
/// Public so that other timings of the raw functions (the C comparison,
/// `codegen/examples/c_bench.rs`) measure exactly this loop.
pub struct Raw<M: Module> {
    p: M::Params,
    states: Vec<M::State>,
    jets: Vec<(M::FlatJet, M::FlatJet)>,
    sigma: M::Links,
    reference: [M::FlatJet; 2],
    gains: M::StateJet,
}

impl<M: Module> Raw<M> {
    /// M's arrays of `inp`; `WrongLength` when `inp` is not for M's n.
    pub fn new(inp: &Inputs) -> Result<Self> {
        let bad = || {
            InputError::WrongLength {
                what: "benchmark inputs",
                n: Some(inp.robot.n()),
                expected: M::N,
                got: inp.robot.n(),
            }
            .into()
        };
        let g = Generated::<M>::new(&inp.robot)?;
        let arr = |v: &[f64]| M::FlatJet::from_ref(v).copied().ok_or_else(bad);
        Ok(Raw {
            p: *g.params(),
            states: inp
                .states
                .iter()
                .map(|s| M::State::from_ref(s).copied().ok_or_else(bad))
                .collect::<Result<_>>()?,
            jets: inp
                .jets
                .iter()
                .map(|(x, y)| Ok((arr(x)?, arr(y)?)))
                .collect::<Result<_>>()?,
            sigma: M::Links::from_ref(&inp.sigma).copied().ok_or_else(bad)?,
            reference: [arr(&inp.reference[0])?, arr(&inp.reference[1])?],
            gains: M::StateJet::from_ref(&inp.gains).copied().ok_or_else(bad)?,
        })
    }

    /// The raw flat map's outputs on every jet, each flattened in the order of the emitted C's out
    /// struct (q, q̇, base acceleration, a, frame acceleration, θ̈, ζ_n^(k), ξ_n^(k), LRAP
    /// accelerations); an error names the jet whose guard fired.
    pub fn flat_map_outputs(&self) -> anyhow::Result<Vec<Vec<f64>>> {
        self.jets
            .iter()
            .enumerate()
            .map(|(j, (cx, cy))| {
                let mut o = FlatMapBuf::<M>::default();
                M::flat_map(&self.p, &self.sigma, cx, cy, o.out())
                    .map_err(|g| anyhow::anyhow!("raw flat map n = {}, jet {j}: {g:?}", M::N))?;
                Ok(o.fields().concat())
            })
            .collect()
    }

    /// Mean ns per call of the raw `function` (`flat_map`, `state_to_flat`, `f`, `g`,
    /// `controller`, anything else `track_step`), `reps` passes over the states or jets.
    pub fn time(&self, function: &str, reps: usize) -> f64 {
        let calls = reps * self.states.len();
        let p = &self.p;
        let u = [0.1, -0.2];
        let t = Instant::now();
        match function {
            "flat_map" => {
                let mut o = FlatMapBuf::<M>::default();
                for _ in 0..reps {
                    for (cx, cy) in &self.jets {
                        let _ = black_box(M::flat_map(
                            p,
                            black_box(&self.sigma),
                            black_box(cx),
                            black_box(cy),
                            o.out(),
                        ));
                        black_box(&o);
                    }
                }
            }
            "state_to_flat" => {
                let (mut x, mut y) = (M::StateJet::zeroed(), M::StateJet::zeroed());
                for _ in 0..reps {
                    for s in &self.states {
                        let _ = black_box(M::state_to_flat(p, black_box(s), &mut x, &mut y));
                        black_box(&x);
                    }
                }
            }
            "f" => {
                for _ in 0..reps {
                    for s in &self.states {
                        black_box(M::f(p, black_box(s)).ok());
                    }
                }
            }
            "g" => {
                for _ in 0..reps {
                    for s in &self.states {
                        black_box(M::g(p, black_box(s), black_box(&u)).ok());
                    }
                }
            }
            "controller" => {
                let mut o = ControllerBuf::<M>::default();
                for _ in 0..reps {
                    for s in &self.states {
                        let _ = black_box(M::controller(p, black_box(s), black_box(&u), o.out()));
                        black_box(&o);
                    }
                }
            }
            _ => {
                let mut o = TrackBuf::<M>::default();
                let r = [&self.reference[0], &self.reference[1]];
                for _ in 0..reps {
                    for s in &self.states {
                        let _ = black_box(M::track_step(
                            p,
                            black_box(s),
                            black_box(r),
                            black_box(&self.gains),
                            o.out(),
                        ));
                        black_box(&o);
                    }
                }
            }
        }
        t.elapsed().as_secs_f64() * 1e9 / calls as f64
    }
}

/// One result line.
#[derive(Debug, Clone, PartialEq)]
pub struct PairResult {
    pub function: &'static str,
    pub n: usize,
    /// The generic implementation, through `dyn FlatMaps`.
    pub generic_ns: f64,
    /// The checked generated implementation, `Generated<M>` through `dyn FlatMaps`.
    pub generated_ns: f64,
    /// The raw emitted function (in-line guards included, no wrapper).
    pub raw_ns: f64,
    /// The emitted C (`generated/c`, `cc -O3`; `flat_map` only, with `--c`).
    pub c_ns: Option<f64>,
    /// CasADi's generated C for the same map, per formulation found (`flat_map` only, with
    /// `--casadi DIR`).
    pub casadi_ns: Vec<(Formulation, f64)>,
}

impl PairResult {
    /// `bench FUNCTION n=N generic_ns=X generated_ns=Y raw_ns=Z speedup=X/Y check_overhead=Y/Z-1`,
    /// then ` c_ns=C c_over_raw=C/Z` when the emitted C was timed and
    /// ` casadi_F_ns=D casadi_F_over_checked=D/Y` for each CasADi formulation F timed.
    pub fn line(&self) -> String {
        let mut s = format!(
            "bench {} n={} generic_ns={:.1} generated_ns={:.1} raw_ns={:.1} speedup={:.2} check_overhead={:+.0}%",
            self.function,
            self.n,
            self.generic_ns,
            self.generated_ns,
            self.raw_ns,
            self.generic_ns / self.generated_ns,
            100.0 * (self.generated_ns / self.raw_ns - 1.0)
        );
        if let Some(c) = self.c_ns {
            s += &format!(" c_ns={c:.1} c_over_raw={:.2}", c / self.raw_ns);
        }
        for (f, c) in &self.casadi_ns {
            let f = f.name();
            s += &format!(
                " casadi_{f}_ns={c:.1} casadi_{f}_over_checked={:.2}",
                c / self.generated_ns
            );
        }
        s
    }
}

/// What `xynr bench` times besides xynr's own three columns (flat map only).
#[derive(Clone, Copy, Debug, Default)]
pub struct Contestants<'a> {
    /// CasADi's flat maps from this directory (`python/bench/casadi_flat_map.py` builds them).
    pub casadi: Option<&'a std::path::Path>,
    /// The emitted C (`generated/c/xynr_nN.c`), compiled at bench time.
    pub c: bool,
}

/// The fastest of `rounds` timings (each a mean over one round's calls).
#[derive(Clone, Copy)]
struct Best(f64);
impl Best {
    fn add(&mut self, t: f64) {
        self.0 = self.0.min(t);
    }
}
impl Default for Best {
    fn default() -> Self {
        Best(f64::INFINITY)
    }
}

/// Times every function of module M: rounds alternate generic, checked and raw (and for the flat
/// map the emitted C's and CasADi's, when asked for), and the fastest round of each is kept: the
/// minimum is the least noisy estimate of the cost on a shared machine, and many short rounds
/// make it likely that some round of every column ran without being preempted. Checked and raw
/// swap places every round, so that neither always runs right after the generic code.
fn module_rows<M: Module>(
    quick: bool,
    with: Contestants,
    report: &mut dyn FnMut(&PairResult),
) -> anyhow::Result<Vec<PairResult>> {
    let (rounds, budget_ns) = if quick { (40, 2.5e5) } else { (200, 1e6) };
    let n = M::N;
    let inp = inputs(n, 32, 0x5eed + n as u64)?;
    let mut generic = select(&inp.robot, Impl::Generic)?;
    let mut gen: Box<dyn FlatMaps> = Box::new(Generated::<M>::new(&inp.robot)?);
    let raw = Raw::<M>::new(&inp)?;
    let c = if with.c {
        let (c, line) = CFlatMap::build(&inp)?;
        c.compare(&inp, &raw.flat_map_outputs()?)?;
        eprintln!("bench: n = {n}: emitted C compiled with `{line}`, bit-identical to the Rust on every jet");
        Some(c)
    } else {
        None
    };
    let mut cas = Vec::new();
    for form in Formulation::ALL {
        let Some(dir) = with.casadi else { break };
        let path = library_path(dir, form, n);
        if path.is_file() {
            let mut c = CasadiFlatMap::load(dir, form, n)?;
            let p = c.compare(&inp)?;
            cas.push((form, c, p));
        } else {
            eprintln!(
                "bench: no CasADi ({}) flat map for n = {n} ({} not found)",
                form.name(),
                path.display()
            );
        }
    }
    let mut results = Vec::new();
    for function in FUNCTIONS {
        let flat = function == "flat_map";
        // calibrate repetitions so one round takes about `budget_ns` on the slower side
        let probe = time_one(generic.as_mut(), &inp, function, 1).max(1.0);
        let reps = ((budget_ns / (probe * inp.states.len() as f64)) as usize).max(1);
        let (mut a, mut b, mut r, mut cc) = <(Best, Best, Best, Best)>::default();
        // CasADi's own repetitions, calibrated like the others' (the jtimes formulation is ×30
        // slower at n = 5)
        let cas_reps: Vec<usize> = cas
            .iter_mut()
            .filter(|_| flat)
            .map(|(_, c, p)| {
                let probe = c.time(p, &inp, 1).max(1.0);
                ((budget_ns / (probe * inp.jets.len() as f64)) as usize).max(1)
            })
            .collect();
        let mut d = vec![Best::default(); cas_reps.len()];
        for round in 0..rounds {
            a.add(time_one(generic.as_mut(), &inp, function, reps));
            if round % 2 == 0 {
                b.add(time_one(gen.as_mut(), &inp, function, reps));
                r.add(raw.time(function, reps));
            } else {
                r.add(raw.time(function, reps));
                b.add(time_one(gen.as_mut(), &inp, function, reps));
            }
            if let (Some(c), true) = (&c, flat) {
                cc.add(c.time(&inp, reps));
            }
            for (((_, c, p), &k), d) in cas.iter_mut().zip(&cas_reps).zip(&mut d) {
                d.add(c.time(p, &inp, k));
            }
        }
        let r = PairResult {
            function,
            n,
            generic_ns: a.0,
            generated_ns: b.0,
            raw_ns: r.0,
            c_ns: (c.is_some() && flat).then_some(cc.0),
            casadi_ns: cas.iter().zip(&d).map(|((f, _, _), d)| (*f, d.0)).collect(),
        };
        report(&r);
        results.push(r);
    }
    Ok(results)
}

/// Times every function for every module `generated::for_each_module!` lists (n = 1..6 as
/// shipped, and any n emitted since), with the flat map's other contestants `with` names
/// ([`crate::app::emitted_c`], `crate::app::casadi`).
pub fn pairs(quick: bool, with: Contestants, mut report: impl FnMut(&PairResult)) -> anyhow::Result<Vec<PairResult>> {
    let mut results = Vec::new();
    macro_rules! run {
        ($n:literal, $m:ident, $t:ty) => {
            results.extend(module_rows::<$t>(quick, with, &mut report)?);
        };
    }
    generated::for_each_module!(run);
    Ok(results)
}

/// Simulated seconds per wall-clock second of the paper's no-gravity tracking scenario
/// (controller + independent plant, default adaptive integration with its rows at every 1 ms
/// from the dense output, no CSV written).
pub fn tracking_rate(which: Impl) -> Result<f64> {
    tracking_rate_with(which, Method::default())
}

/// [`closed_loop`] with a given integrator (`xynr bench` times RK4 at 1 ms next to the default).
pub fn tracking_rate_with(which: Impl, method: Method) -> Result<f64> {
    let (file, text) = SCENARIOS[1];
    let r = resolve(&Scenario::parse(file, text)?)?;
    let sc = &r.scenario;
    let cfg = TrackConfig {
        implementation: which,
        method,
        ..TrackConfig::new(sc.dt, r.tracking.poles.clone())
    };
    let t = Instant::now();
    let mut last = 0.0;
    track(&sc.robot, &r.plan, &sc.track_start, &cfg, |s| {
        last = black_box(s.t);
        Ok(())
    })?;
    Ok(last / t.elapsed().as_secs_f64())
}

/// The near-singular n = 3 scenario of the integrator tests (`scenarios/n3-low-zeta.toml`).
pub const N3_LOW_ZETA: (&str, &str) = ("n3-low-zeta.toml", include_str!("../../../scenarios/n3-low-zeta.toml"));

/// One work–precision point.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegrateResult {
    pub scenario: String,
    /// "rk4" or "adaptive".
    pub method: &'static str,
    /// dt for rk4, rtol for adaptive (atol = rtol / 100, the defaults' ratio).
    pub tol: f64,
    /// Max over a 10 ms grid of the plant state's largest component error against the
    /// reference (m, rad, m/s, rad/s); infinite when the run stopped.
    pub max_error: f64,
    /// Best wall time of the run (ms).
    pub wall_ms: f64,
}

impl IntegrateResult {
    /// `bench integrate scenario=NAME method=M tol=X max_error=E wall_ms=W`
    pub fn line(&self) -> String {
        format!(
            "bench integrate scenario={} method={} tol={:e} max_error={:.3e} wall_ms={:.2}",
            self.scenario, self.method, self.tol, self.max_error, self.wall_ms
        )
    }
}

/// Plant states on the 10 ms comparison grid (time index → state), and the wall time.
fn states_on_grid(r: &Resolved, dt: f64, method: Method) -> Result<(Vec<Vec<f64>>, bool, f64)> {
    let sc = &r.scenario;
    let cfg = TrackConfig {
        method,
        limits: sc.limits,
        zeta_reset: sc.zeta_reset,
        ..TrackConfig::new(dt, r.tracking.poles.clone())
    };
    let every = (0.01 / dt).round().max(1.0) as usize;
    let mut out = Vec::new();
    let mut i = 0usize;
    let t = Instant::now();
    let run = track(&sc.robot, &r.plan, &sc.track_start, &cfg, |s| {
        if i % every == 0 {
            out.push(s.plant.clone());
        }
        i += 1;
        Ok(())
    });
    let wall = t.elapsed().as_secs_f64() * 1e3;
    Ok((out, run.is_ok(), wall))
}

/// Work–precision of RK4 at several dt and of the adaptive method at several rtol on the paper's
/// no-gravity tracking scenario and the near-singular n = 3 scenario, each against a reference
/// run at rtol = 1e-13 (1e-12 for the n = 3 plan), atol = rtol / 100. Wall time is the best of
/// `reps` runs.
pub fn integrate(quick: bool, mut report: impl FnMut(&IntegrateResult)) -> Result<Vec<IntegrateResult>> {
    let reps = if quick { 1 } else { 3 };
    let mut results = Vec::new();
    // the reference's rtol: 1e-13 where it is reachable; on the near-singular n = 3 plan the
    // right-hand side's rounding noise makes 1e-13 cost over 100 steps per millisecond
    for ((file, text), ref_rtol) in [(SCENARIOS[1], 1e-13), (N3_LOW_ZETA, 1e-12)] {
        let resolved = resolve(&Scenario::parse(file, text)?)?;
        let (reference, ok, _) = states_on_grid(
            &resolved,
            1e-3,
            Method::Adaptive {
                rtol: ref_rtol,
                atol: 1e-2 * ref_rtol,
                cp_tol: 0.0,
            },
        )?;
        if !ok {
            return Err(InputError::InvalidParameter {
                field: "bench integrate".into(),
                message: format!("the reference run of {file} stopped"),
            }
            .into());
        }
        let dts: &[f64] = if quick {
            &[2e-3, 1e-3, 2.5e-4]
        } else {
            &[2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4]
        };
        let mut cases: Vec<(Method, f64, f64)> = dts.iter().map(|&dt| (Method::Rk4, dt, dt)).collect();
        let rtols: &[f64] = if quick {
            &[1e-6, 1e-10]
        } else {
            &[1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11]
        };
        cases.extend(rtols.iter().map(|&r| {
            (
                Method::Adaptive {
                    rtol: r,
                    atol: 1e-2 * r,
                    cp_tol: 0.0,
                },
                1e-3,
                r,
            )
        }));
        for (method, dt, tol) in cases {
            let mut best = f64::INFINITY;
            let mut err = f64::INFINITY;
            for _ in 0..reps {
                let (states, ok, wall) = states_on_grid(&resolved, dt, method)?;
                best = best.min(wall);
                err = if ok && states.len() == reference.len() {
                    states
                        .iter()
                        .zip(&reference)
                        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
                        .fold(0.0, f64::max)
                } else {
                    f64::INFINITY
                };
            }
            let r = IntegrateResult {
                scenario: resolved.scenario.name.clone(),
                method: method.name(),
                tol,
                max_error: err,
                wall_ms: best,
            };
            report(&r);
            results.push(r);
        }
    }
    Ok(results)
}

/// Draws the work–precision diagram (error against wall time, log–log, one panel per scenario,
/// one line per method) in the style of DifferentialEquations.jl's work–precision plots.
pub fn work_precision_plot(results: &[IntegrateResult], path: &std::path::Path) -> anyhow::Result<()> {
    use plotters::prelude::*;
    crate::app::report::register_font();
    let mut scenarios: Vec<&str> = results.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.dedup();
    let (w, h) = (1200u32, 520u32);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((1, scenarios.len().max(1)));
        for (panel, name) in panels.iter().zip(&scenarios) {
            let pts: Vec<&IntegrateResult> = results
                .iter()
                .filter(|r| r.scenario == *name && r.max_error.is_finite() && r.max_error > 0.0)
                .collect();
            let (emin, emax) = pts.iter().fold((f64::INFINITY, 0f64), |(a, b), r| {
                (a.min(r.max_error), b.max(r.max_error))
            });
            let (tmin, tmax) = pts
                .iter()
                .fold((f64::INFINITY, 0f64), |(a, b), r| (a.min(r.wall_ms), b.max(r.wall_ms)));
            if pts.is_empty() {
                continue;
            }
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("work–precision: {name}"), ("sans-serif", 20))
                .margin(14)
                .x_label_area_size(48)
                .y_label_area_size(64)
                .build_cartesian_2d(
                    (emin / 3.0..emax * 3.0).log_scale(),
                    (tmin / 1.5..tmax * 1.5).log_scale(),
                )?;
            chart
                .configure_mesh()
                .x_desc("max state error against the reference")
                .y_desc("wall time (ms)")
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| {
                    if *v >= 10.0 {
                        format!("{v:.0}")
                    } else {
                        format!("{v:.1}")
                    }
                })
                .light_line_style(RGBColor(238, 238, 238))
                .label_style(("sans-serif", 14))
                .draw()?;
            for (k, method) in ["rk4", "adaptive"].iter().enumerate() {
                let color = crate::app::report::plot::COLORS[k];
                let mut line: Vec<(f64, f64, f64)> = pts
                    .iter()
                    .filter(|r| r.method == *method)
                    .map(|r| (r.max_error, r.wall_ms, r.tol))
                    .collect();
                line.sort_by(|a, b| a.2.total_cmp(&b.2));
                let label = if *method == "rk4" {
                    "RK4 (dt 2e-3 … 1e-4 s)"
                } else {
                    "adaptive DOP853 (rtol 1e-5 … 1e-11)"
                };
                chart
                    .draw_series(LineSeries::new(line.iter().map(|p| (p.0, p.1)), color.stroke_width(2)))?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                chart.draw_series(line.iter().map(|p| Circle::new((p.0, p.1), 4, color.filled())))?;
                chart.draw_series(line.iter().map(|p| {
                    Text::new(
                        format!("{:.0e}", p.2),
                        (p.0, p.1 * 1.08),
                        ("sans-serif", 12).into_font().color(&color),
                    )
                }))?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()?;
        }
        root.present()?;
    }
    crate::app::report::plot::save_png(path, (w, h), &rgb)
}
