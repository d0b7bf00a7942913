//! `xynr robust`: how the tracking controller holds up when the simulated plant and the signal
//! path differ from its model. Six criteria, each swept over a range (the DFKI double-pendulum
//! robustness leaderboard's scheme): model mismatch, measurement noise, actuator lag, delay,
//! sampled-data control, torque pushes. Each trial runs the scenario's closed loop through
//! [`crate::sim::simulate::track_with`] with one [`Perturbation`]; the controller always keeps the
//! scenario's nominal robot.
//!
//! A trial succeeds when the run completes (no singularity stop, no numerical failure) and the
//! final CP error is below the threshold. A value of a criterion succeeds when more than half of
//! its repetitions do (one repetition except for noise and pushes); a criterion's score is the
//! fraction of its values that succeed, and the overall score is the mean of the six.
//!
//! Trials are independent and run in parallel (rayon). Every random choice comes from
//! `splitmix64` of the `--seed` and the trial's criterion and repetition index, never from a
//! generator shared between trials, so the results are the same for any thread count. The
//! repetitions of a criterion share their random numbers across its values (common random
//! numbers: repetition r sees the same noise sequence, or the same pulse pattern, scaled by the
//! value), so a curve over the values shows the effect of the value and not of the draw.

use crate::app::float_text::push_f64;
use crate::app::resolve::{resolve, Resolved};
use crate::app::scenario::Scenario;
use crate::error::XynrError;
use crate::error::{FileError, InputError, SimError};
use crate::maps::Impl;
use crate::model::plant::ChainPlant;
use crate::sim::perturb::{splitmix64, unit, Perturbation, Pulse};
use crate::sim::simulate::{track_with, Method, TrackConfig};

/// The six criteria, in the order of the CSV and the score lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Criterion {
    /// Plant link data and hinge positions differ from the controller's.
    Model,
    /// Gaussian noise on the measured plant state.
    Noise,
    /// First-order lag between the commanded and the applied base acceleration.
    Lag,
    /// The controller sees the state late.
    Delay,
    /// The controller runs at a fixed period with zero-order hold.
    Sampling,
    /// Gaussian torque pulses on the passive joints.
    Pushes,
}

impl Criterion {
    pub const ALL: [Criterion; 6] = [
        Criterion::Model,
        Criterion::Noise,
        Criterion::Lag,
        Criterion::Delay,
        Criterion::Sampling,
        Criterion::Pushes,
    ];

    /// Name in the CSV, the score lines and the figure's file name.
    pub fn name(self) -> &'static str {
        match self {
            Criterion::Model => "model",
            Criterion::Noise => "noise",
            Criterion::Lag => "lag",
            Criterion::Delay => "delay",
            Criterion::Sampling => "sampling",
            Criterion::Pushes => "pushes",
        }
    }

    /// What the swept value is, with its unit (axis labels and the HTML).
    pub fn value_label(self) -> &'static str {
        match self {
            Criterion::Model => "factor on m, d, I; hinge offset / joint spacing",
            Criterion::Noise => "noise σ (m, rad, m/s, rad/s)",
            Criterion::Lag => "actuator time constant τ (s)",
            Criterion::Delay => "delay d (s)",
            Criterion::Sampling => "controller period h (s)",
            Criterion::Pushes => "peak torque / reference torque",
        }
    }
}

pub use crate::app::scenario_robust::Spec;

/// A link's quantity that the model criterion scales.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkQuantity {
    Mass,
    Com,
    Inertia,
}

impl LinkQuantity {
    /// In the CSV's order.
    pub const ALL: [LinkQuantity; 3] = [LinkQuantity::Mass, LinkQuantity::Com, LinkQuantity::Inertia];

    /// Its name in the CSV and in `[robust]` (`mass`, `com`, `inertia`).
    pub fn name(self) -> &'static str {
        match self {
            LinkQuantity::Mass => "mass",
            LinkQuantity::Com => "com",
            LinkQuantity::Inertia => "inertia",
        }
    }
}

/// What one trial varies. `Display` gives the CSV's `parameter` text (`link1.mass`, `hinge2`,
/// `sigma`, `tau`, `delay`, `period`, `amplitude`); links and hinges are numbered from 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parameter {
    /// A quantity of link `link` (1-based), scaled by the trial's value.
    Link { link: usize, quantity: LinkQuantity },
    /// Hinge `j` (2..=n, on link j − 1), moved by the trial's value × that link's spacing.
    Hinge(usize),
    /// The noise's standard deviation.
    Sigma,
    /// The actuator lag.
    Tau,
    /// The measurement delay.
    Delay,
    /// The sampling period.
    Period,
    /// The pushes' amplitude.
    Amplitude,
}

impl std::fmt::Display for Parameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Parameter::Link { link, quantity } => write!(f, "link{link}.{}", quantity.name()),
            Parameter::Hinge(j) => write!(f, "hinge{j}"),
            Parameter::Sigma => f.write_str("sigma"),
            Parameter::Tau => f.write_str("tau"),
            Parameter::Delay => f.write_str("delay"),
            Parameter::Period => f.write_str("period"),
            Parameter::Amplitude => f.write_str("amplitude"),
        }
    }
}

/// One trial of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub criterion: Criterion,
    /// What is varied.
    pub parameter: Parameter,
    pub value: f64,
    pub repetition: usize,
    /// The trial's random seed (noise draws, pulse pattern).
    pub seed: u64,
}

/// What one trial gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub trial: Trial,
    pub success: bool,
    /// |CP_ref − CP| at the last sample and its maximum over the run (m); NaN when no sample
    /// (the CSV then leaves the cell empty and the stop reason says why).
    pub final_error: f64,
    pub max_error: f64,
    /// Why the run ended early (stop or failure), or `None` when it completed.
    pub stop: Option<String>,
}

impl Outcome {
    /// The CSV's stop_reason: "completed" or the reason.
    pub fn stop_reason(&self) -> &str {
        self.stop.as_deref().unwrap_or("completed")
    }
}

/// The seed of repetition `rep` of criterion `c` under the sweep seed `seed`.
fn trial_seed(seed: u64, c: Criterion, rep: usize) -> u64 {
    splitmix64(seed ^ splitmix64(((c as u64) << 32) ^ rep as u64))
}

/// Every trial of the sweep, in the CSV's order.
pub fn trials(sc: &Scenario, spec: &Spec, seed: u64) -> Vec<Trial> {
    let mut v = Vec::new();
    let mut add = |c: Criterion, parameter: Parameter, values: &[f64], reps: usize| {
        for &value in values {
            for r in 0..reps {
                v.push(Trial {
                    criterion: c,
                    parameter,
                    value,
                    repetition: r,
                    seed: trial_seed(seed, c, r),
                });
            }
        }
    };
    let n = sc.n();
    for i in 1..=n {
        for (quantity, range) in LinkQuantity::ALL.into_iter().zip([spec.mass, spec.com, spec.inertia]) {
            add(
                Criterion::Model,
                Parameter::Link { link: i, quantity },
                &spec.values(range),
                1,
            );
        }
    }
    // hinge j + 1 sits on link j at l_j: links 1..n-1 carry one (the last link carries none)
    for j in 1..n {
        add(Criterion::Model, Parameter::Hinge(j + 1), &spec.values(spec.hinge), 1);
    }
    add(
        Criterion::Noise,
        Parameter::Sigma,
        &spec.values(spec.noise),
        spec.noise_repetitions,
    );
    add(Criterion::Lag, Parameter::Tau, &spec.values(spec.lag), 1);
    add(Criterion::Delay, Parameter::Delay, &spec.values(spec.delay), 1);
    add(Criterion::Sampling, Parameter::Period, &spec.values(spec.period), 1);
    add(
        Criterion::Pushes,
        Parameter::Amplitude,
        &spec.values(spec.push),
        spec.push_repetitions,
    );
    v
}

/// The reference torque of joint j for the pushes: the gravity torque g0 S_j of the links it
/// carries held horizontal (S_j = Σ_k m_k l_jk), or without gravity M_jj · 1 rad/s² (the torque
/// that gives the links beyond it, alone, an angular acceleration of 1 rad/s²).
fn reference_torque(plant: &ChainPlant, j: usize) -> f64 {
    if plant.g0() != 0.0 {
        plant.g0().abs() * plant.first_moment(j)
    } else {
        plant.m_const(j, j)
    }
}

/// The pulse pattern of a pushes trial: three pulses per joint, width (FWHM) uniform in
/// [0.5, 1] s, random sign, centres uniform in [1 s, T − 4 s] (so the last one has settled by
/// the end) and at least 1 s apart on each joint; amplitude `value` × the joint's reference
/// torque.
pub fn pulses(resolved: &Resolved, value: f64, seed: u64) -> crate::error::Result<Vec<Pulse>> {
    let (sc, duration) = (&resolved.scenario, resolved.duration());
    let (lo, hi) = (1.0, duration - 4.0);
    if hi - lo < 2.0 {
        return Err(InputError::InvalidParameter {
            field: "plan.duration".into(),
            message: format!(
                "the pushes criterion places three pulses 1 s apart in [1 s, T - 4 s] and needs T >= 7 s, got T = {} s",
                duration
            ),
        }
        .into());
    }
    let plant = ChainPlant::from_robot(&sc.robot);
    let mut h = seed;
    let mut next = || {
        h = splitmix64(h);
        unit(h)
    };
    let mut out = Vec::new();
    for j in 0..sc.n() {
        let mut centres: Vec<f64> = Vec::new();
        // rejection sampling; 3 centres 1 s apart fit easily in a window of at least 2 s
        let mut tries = 0;
        while centres.len() < 3 {
            tries += 1;
            let c = lo + (hi - lo) * next();
            if centres.iter().all(|&d| (c - d).abs() >= 1.0) {
                centres.push(c);
            } else if tries > 10_000 {
                // the window is exactly 2 s wide: take the evenly spaced pattern
                centres = vec![lo, lo + 1.0, lo + 2.0];
            }
        }
        for c in centres {
            let width = 0.5 + 0.5 * next();
            let sign = if next() < 0.5 { -1.0 } else { 1.0 };
            out.push(Pulse {
                joint: j,
                centre: c,
                width,
                amplitude: sign * value * reference_torque(&plant, j),
            });
        }
    }
    Ok(out)
}

/// The perturbation of one trial.
pub fn perturbation(resolved: &Resolved, trial: &Trial) -> crate::error::Result<Perturbation> {
    let sc = &resolved.scenario;
    let mut p = Perturbation::default();
    let v = trial.value;
    match trial.criterion {
        Criterion::Model => {
            let mut links = sc.robot.links().to_vec();
            let mut spacing = sc.robot.l().to_vec();
            let n = links.len();
            let bad = || {
                InputError::InvalidParameter {
                    field: "robust".into(),
                    message: format!(
                        "model parameter {} is not one of this {n}-link robot's",
                        trial.parameter
                    ),
                }
                .into()
            };
            match trial.parameter {
                Parameter::Hinge(j) => {
                    // hinge j sits at l_{j-1} on link j-1 (1-based): moved by value × that spacing
                    let k = j.checked_sub(2).filter(|&k| k + 1 < links.len()).ok_or_else(bad)?;
                    spacing[k] *= 1.0 + v;
                }
                Parameter::Link { link, quantity } => {
                    let l = links.get_mut(link.wrapping_sub(1)).ok_or_else(bad)?;
                    match quantity {
                        LinkQuantity::Mass => l.mass *= v,
                        LinkQuantity::Com => l.com *= v,
                        LinkQuantity::Inertia => l.inertia *= v,
                    }
                }
                _ => return Err(bad()),
            }
            p.plant = Some((links, spacing));
        }
        Criterion::Noise => {
            p.noise_sigma = v;
            p.noise_seed = trial.seed;
        }
        Criterion::Lag => p.lag = v,
        Criterion::Delay => p.delay = v,
        Criterion::Sampling => p.period = v,
        Criterion::Pushes => {
            if v != 0.0 {
                p.pushes = pulses(resolved, v, trial.seed)?;
            }
        }
    }
    Ok(p)
}

/// Runs one trial. Never panics and never fails: a numerical failure, a stop, or even a panic
/// inside the loop is a failed trial with its reason.
fn run_trial(resolved: &Resolved, cfg: &TrackConfig, spec: &Spec, trial: &Trial) -> Outcome {
    let (sc, plan) = (&resolved.scenario, &resolved.plan);
    let run = || -> (f64, f64, Option<String>) {
        let p = match perturbation(resolved, trial) {
            Ok(p) => p,
            Err(e) => return (f64::NAN, f64::NAN, Some(format!("perturbation not built: {e}"))),
        };
        let (mut last, mut max) = (f64::NAN, 0.0f64);
        let r = track_with(&sc.robot, plan, &sc.track_start, cfg, Some(&p), |s| {
            let e = (s.cp_ref[0] - s.cp[0]).hypot(s.cp_ref[1] - s.cp[1]);
            last = e;
            max = if e.is_nan() { f64::NAN } else { max.max(e) };
            Ok(())
        });
        let stop = match r {
            Ok(_) => None,
            Err(XynrError::Sim(SimError::SimulationStopped { time, source })) => {
                Some(format!("stopped at t = {time:.4} s: {source}"))
            }
            Err(e) => Some(format!("failed: {e}")),
        };
        (last, if last.is_nan() && max == 0.0 { f64::NAN } else { max }, stop)
    };
    let (final_error, max_error, stop) = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(v) => v,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            (f64::NAN, f64::NAN, Some(format!("panicked: {what}")))
        }
    };
    // a loop that ran without a finite error (none measured, or the state went non-finite) did
    // not converge, whatever else it reported
    let stop = match stop {
        None if !final_error.is_finite() || !max_error.is_finite() => {
            Some("failed: the tracking error is not finite".to_string())
        }
        s => s,
    };
    let success = stop.is_none() && final_error < spec.threshold;
    Outcome {
        trial: trial.clone(),
        success,
        final_error,
        max_error,
        stop,
    }
}

/// Resolves the scenario once for every trial; refuses a scenario without `[track]` or under RK4.
pub fn prepare(sc: &Scenario) -> crate::error::Result<Resolved> {
    if !sc.has_track {
        return Err(InputError::InvalidParameter {
            field: "track".into(),
            message: "the robustness sweep needs a [track] section (the tracking start and poles it perturbs); add one, e.g. [track] with start = { ... } and poles = [-2.0]".into(),
        }
        .into());
    }
    let resolved = resolve(sc)?;
    if resolved.tracking.method == Method::Rk4 {
        return Err(InputError::InvalidParameter {
            field: "sim.method".into(),
            message: "\"rk4\": the robustness sweep restarts the integrator at each sample and noise draw and needs the adaptive method; remove sim.method".into(),
        }
        .into());
    }
    Ok(resolved)
}

/// Most worker threads anyone may ask for: beyond this a thread count is a mistake, not a
/// machine (the sweep uses at most one per core anyway, see [`worker_threads`]).
const MAX_THREADS: usize = 1024;

/// The worker threads for `trials` trials when the caller asks for `asked` (0: one per core):
/// never more than the machine's cores or the trials, so that an absurd request cannot start
/// thousands of threads; above `MAX_THREADS` it is refused (the CLI names its `--threads` in
/// the error's context, Python its `threads` argument).
pub fn worker_threads(asked: usize, trials: usize) -> crate::error::Result<usize> {
    if asked > MAX_THREADS {
        return Err(InputError::InvalidParameter {
            field: "threads".into(),
            message: format!("{asked} is more than {MAX_THREADS}: the sweep runs at most one thread per core ({} here); ask for 0 for that, or a smaller number", cores()),
        }
        .into());
    }
    let want = if asked == 0 { cores() } else { asked };
    Ok(want.min(cores()).min(trials).max(1))
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs every trial on [`worker_threads`]`(threads, trials.len())` threads, calling `progress`
/// after each. The outcomes are in the order of `trials`, whatever the thread count.
pub fn sweep(
    resolved: &Resolved,
    spec: &Spec,
    trials: &[Trial],
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> crate::error::Result<Vec<Outcome>> {
    use rayon::prelude::*;
    let cfg = resolved.track_config(Impl::Auto);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(worker_threads(threads, trials.len())?)
        .build()
        .map_err(|e| FileError::Stream {
            what: "the sweep's worker threads",
            action: "start",
            source: std::io::Error::other(e),
        })?;
    Ok(pool.install(|| {
        trials
            .par_iter()
            .map(|t| {
                let o = run_trial(resolved, &cfg, spec, t);
                progress();
                o
            })
            .collect()
    }))
}

/// One criterion's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    pub criterion: Criterion,
    /// Fraction of its values (parameter, value) that succeed.
    pub score: f64,
    pub trials: usize,
    pub values: usize,
}

/// The score of each criterion (a value succeeds when more than half its repetitions do).
pub fn scores(outcomes: &[Outcome]) -> Vec<Score> {
    Criterion::ALL
        .iter()
        .map(|&c| {
            let mine: Vec<&Outcome> = outcomes.iter().filter(|o| o.trial.criterion == c).collect();
            // (parameter, value) groups in order of appearance
            let mut groups: Vec<(Parameter, f64, usize, usize)> = Vec::new();
            for o in &mine {
                match groups
                    .iter_mut()
                    .find(|g| g.0 == o.trial.parameter && g.1 == o.trial.value)
                {
                    Some(g) => {
                        g.2 += 1;
                        g.3 += o.success as usize;
                    }
                    None => groups.push((o.trial.parameter, o.trial.value, 1, o.success as usize)),
                }
            }
            let passed = groups.iter().filter(|g| 2 * g.3 > g.2).count();
            let score = if groups.is_empty() {
                0.0
            } else {
                passed as f64 / groups.len() as f64
            };
            Score {
                criterion: c,
                score,
                trials: mine.len(),
                values: groups.len(),
            }
        })
        .collect()
}

/// The overall score: the mean of the criteria's scores.
pub fn overall(scores: &[Score]) -> f64 {
    scores.iter().map(|s| s.score).sum::<f64>() / scores.len().max(1) as f64
}

/// The stdout lines: one per criterion and the overall score.
pub fn score_lines(scores: &[Score]) -> Vec<String> {
    let mut v: Vec<String> = scores
        .iter()
        .map(|s| {
            format!(
                "robust criterion={} score={:.3} trials={}",
                s.criterion.name(),
                s.score,
                s.trials
            )
        })
        .collect();
    v.push(format!("robust overall score={:.3}", overall(scores)));
    v
}

/// The CSV header of `NAME-robust.csv`.
const CSV_HEADER: &str = "criterion,parameter,value,repetition,success,final_error,max_error,stop_reason";

/// An error figure for the CSV: empty when there is none (never "NaN" or "inf").
fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v:e}")
    } else {
        String::new()
    }
}

/// The CSV text: one row per trial, the stop reason quoted.
pub fn csv(outcomes: &[Outcome]) -> String {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for o in outcomes {
        let t = &o.trial;
        s.push_str(&format!("{},{},", t.criterion.name(), t.parameter));
        // the perturbed value in `{:?}`'s text, without `core::fmt`'s float machinery
        push_f64(&mut s, t.value);
        s.push_str(&format!(
            ",{},{},{},{},\"{}\"\n",
            t.repetition,
            o.success,
            cell(o.final_error),
            cell(o.max_error),
            o.stop_reason().replace('"', "\"\"").replace('\n', " ")
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRAVITY: &str = include_str!("../../../scenarios/paper-tracking-gravity.toml");

    #[test]
    fn values_span_the_range_with_the_nominal_inside() {
        let s = Spec::defaults(false);
        let v = s.values(s.mass);
        assert_eq!(v.len(), 21);
        assert_eq!(v[0], 0.75);
        assert_eq!(v[10], 1.0);
        assert_eq!(v[20], 1.25);
        let q = Spec::defaults(true);
        assert!(q.values(q.mass).contains(&1.0));
        assert_eq!(q.values(q.noise)[0], 0.0);
    }

    #[test]
    fn robust_table_overrides_and_errors_name_the_field() {
        let with = |t: &str| Scenario::parse("t", &format!("{GRAVITY}\n[robust]\n{t}\n"));
        let sc = with("threshold = 0.02\nnoise = [0.0, 0.1]\npoints = 7").unwrap();
        let s = Spec::for_table(sc.robust.as_ref(), false);
        assert_eq!((s.threshold, s.noise, s.points), (0.02, [0.0, 0.1], 7));
        assert_eq!(Spec::for_table(sc.robust.as_ref(), true).points, 5);
        let quick = with("points = 7\nquick_points = 2").unwrap();
        assert_eq!(Spec::for_table(quick.robust.as_ref(), true).points, 2);
        // the bad tables themselves are refused by the parse (tests/tests/robust_table.rs)
    }

    #[test]
    fn trials_cover_every_criterion_and_seeds_follow_the_repetition() {
        let sc = Scenario::parse("t", GRAVITY).unwrap();
        let spec = Spec::defaults(false);
        let t = trials(&sc, &spec, 1);
        // n = 2: 2 links x 3 parameters + 1 hinge, 21 values; noise 21 x 10; lag, delay, sampling 21; pushes 21 x 3
        assert_eq!(t.len(), 7 * 21 + 210 + 3 * 21 + 63);
        let noise: Vec<&Trial> = t.iter().filter(|x| x.criterion == Criterion::Noise).collect();
        assert_eq!(
            noise[0].seed, noise[10].seed,
            "repetition 0 of two levels shares its draws"
        );
        assert_ne!(noise[0].seed, noise[1].seed);
        assert_ne!(trials(&sc, &spec, 2)[0].seed, t[0].seed);
    }

    #[test]
    fn pulses_respect_width_spacing_and_window() {
        let sc = Scenario::parse("t", GRAVITY).unwrap();
        let p = pulses(&resolve(&sc).unwrap(), 0.3, 42).unwrap();
        assert_eq!(p.len(), 6);
        let plant = ChainPlant::from_robot(&sc.robot);
        for j in 0..2 {
            let mine: Vec<&Pulse> = p.iter().filter(|q| q.joint == j).collect();
            assert_eq!(mine.len(), 3);
            for a in &mine {
                assert!((0.5..=1.0).contains(&a.width) && (1.0..=6.0).contains(&a.centre));
                approx::assert_relative_eq!(
                    a.amplitude.abs(),
                    0.3 * reference_torque(&plant, j),
                    max_relative = 1e-15
                );
                for b in &mine {
                    assert!(std::ptr::eq(*a, *b) || (a.centre - b.centre).abs() >= 1.0);
                }
            }
        }
        // the gravity torque of the paper's chain about joint 1: g (m1 d1 + m2 l1) = 9.81 (0.5 + 2/3)
        approx::assert_relative_eq!(
            reference_torque(&plant, 0),
            9.81 * (0.5 + 2.0 / 3.0),
            max_relative = 1e-12
        );
    }

    /// Every criterion at its zero perturbation (factor 1, offset 0, σ 0, τ 0, d 0, h 0,
    /// amplitude 0) goes through the perturbed loop and gives the nominal run's errors to the bit.
    #[test]
    fn every_criterion_at_zero_reproduces_the_nominal_run() {
        let sc = Scenario::parse("t", &GRAVITY.replace("dt = 0.001", "dt = 0.01")).unwrap();
        let r = prepare(&sc).unwrap();
        let cfg = r.track_config(Impl::Auto);
        let spec = Spec::defaults(true);
        let (mut last, mut max) = (0.0, 0.0f64);
        crate::sim::simulate::track(&sc.robot, &r.plan, &sc.track_start, &cfg, |s| {
            last = (s.cp_ref[0] - s.cp[0]).hypot(s.cp_ref[1] - s.cp[1]);
            max = max.max(last);
            Ok(())
        })
        .unwrap();
        let zero = |c: Criterion, parameter: Parameter, value: f64| Trial {
            criterion: c,
            parameter,
            value,
            repetition: 0,
            seed: 5,
        };
        let cases = [
            zero(
                Criterion::Model,
                Parameter::Link {
                    link: 1,
                    quantity: LinkQuantity::Mass,
                },
                1.0,
            ),
            zero(
                Criterion::Model,
                Parameter::Link {
                    link: 2,
                    quantity: LinkQuantity::Com,
                },
                1.0,
            ),
            zero(
                Criterion::Model,
                Parameter::Link {
                    link: 1,
                    quantity: LinkQuantity::Inertia,
                },
                1.0,
            ),
            zero(Criterion::Model, Parameter::Hinge(2), 0.0),
            zero(Criterion::Noise, Parameter::Sigma, 0.0),
            zero(Criterion::Lag, Parameter::Tau, 0.0),
            zero(Criterion::Delay, Parameter::Delay, 0.0),
            zero(Criterion::Sampling, Parameter::Period, 0.0),
            zero(Criterion::Pushes, Parameter::Amplitude, 0.0),
        ];
        for t in &cases {
            let o = run_trial(&r, &cfg, &spec, t);
            assert!(o.success && o.stop.is_none(), "{o:?}");
            assert_eq!(
                (o.final_error.to_bits(), o.max_error.to_bits()),
                (last.to_bits(), max.to_bits()),
                "{t:?}"
            );
        }
        // the smallest nonzero value of each moves the final error
        for t in [
            zero(Criterion::Model, Parameter::Hinge(2), 0.01),
            zero(Criterion::Noise, Parameter::Sigma, 1e-5),
            zero(Criterion::Lag, Parameter::Tau, 1e-3),
            zero(Criterion::Delay, Parameter::Delay, 1e-3),
            zero(Criterion::Sampling, Parameter::Period, 1e-3),
            zero(Criterion::Pushes, Parameter::Amplitude, 1e-3),
        ] {
            let o = run_trial(&r, &cfg, &spec, &t);
            assert_ne!(o.final_error, last, "{t:?}");
        }
    }

    /// A perturbation that wrecks the loop is a failed trial with its reason, not a crash.
    #[test]
    fn a_broken_trial_is_reported_as_failed() {
        let sc = Scenario::parse("t", &GRAVITY.replace("dt = 0.001", "dt = 0.01")).unwrap();
        let r = prepare(&sc).unwrap();
        let spec = Spec::defaults(true);
        let cfg = r.track_config(Impl::Auto);
        // pushes 50 times the gravity torque throw the chain over: a singularity stop
        let t = Trial {
            criterion: Criterion::Pushes,
            parameter: Parameter::Amplitude,
            value: 50.0,
            repetition: 0,
            seed: 3,
        };
        let o = run_trial(&r, &cfg, &spec, &t);
        assert!(!o.success);
        assert!(
            o.stop.as_deref().is_some_and(|r| r.starts_with("stopped at t = ")),
            "{o:?}"
        );
        // a plant the model cannot build (a massless link) fails before the loop, with the field
        let t = Trial {
            criterion: Criterion::Model,
            parameter: Parameter::Link {
                link: 2,
                quantity: LinkQuantity::Mass,
            },
            value: 0.0,
            repetition: 0,
            seed: 3,
        };
        let o = run_trial(&r, &cfg, &spec, &t);
        assert!(!o.success && o.final_error.is_nan());
        assert!(o.stop_reason().contains("plant.links[1].mass"), "{o:?}");
        // its CSV row leaves the errors empty and says why: no NaN in an output
        let row = csv(&[o]);
        assert!(!row.to_lowercase().contains("nan") && !row.contains("inf"), "{row}");
        assert!(row.lines().nth(1).unwrap().contains(",false,,,\""), "{row}");
    }

    /// The value column is `{:?}`'s text of the value, byte for byte, also where ryu's own
    /// text differs (1e-5 <= |v| < 1e-4, exact ties): the CSV of before `push_f64`.
    #[test]
    fn csv_value_is_debug_text() {
        let values = crate::app::float_text::DEBUG_TEXT_CASES;
        let outcomes: Vec<Outcome> = values
            .iter()
            .map(|&value| Outcome {
                trial: Trial {
                    criterion: Criterion::Model,
                    parameter: Parameter::Hinge(1),
                    value,
                    repetition: 2,
                    seed: 0,
                },
                success: true,
                final_error: 1.5e-9,
                max_error: 2.0,
                stop: None,
            })
            .collect();
        let text = csv(&outcomes);
        for (line, v) in text.lines().skip(1).zip(values) {
            let want = format!("model,hinge1,{v:?},2,true,1.5e-9,2e0,\"completed\"");
            assert_eq!(line, want);
        }
        assert_eq!(text.lines().count(), values.len() + 1);
    }

    /// An absurd thread count is refused with the fix; any other is capped at the cores and trials.
    #[test]
    fn threads_are_bounded() {
        let e = worker_threads(100_000, 70).unwrap_err().to_string();
        assert!(e.contains("threads: 100000") && e.contains("ask for 0"), "{e}");
        let cores = std::thread::available_parallelism().unwrap().get();
        assert_eq!(worker_threads(1024, 70).unwrap(), cores.min(70));
        assert_eq!(worker_threads(0, 1).unwrap(), 1);
        assert_eq!(worker_threads(5, 0).unwrap(), 1);
        assert_eq!(worker_threads(1, 70).unwrap(), 1);
    }
}
