//! The library's errors, one thiserror enum per layer joined under [`XynrError`] by `#[from]`;
//! every failure names the quantity, the link or time, and a fix.
//!
//! The layers follow the code's: [`InputError`] (a field or an array is wrong), [`MapError`] (a
//! map of the model is undefined or breaks down at a state), [`PlanError`] (a planned motion is
//! infeasible), [`SimError`] (an integrator or the closed loop failed) and [`FileError`] (a file
//! or stream could not be read, written or parsed). A function whose failures all lie in one layer
//! may return that layer's error; `?` lifts it into [`XynrError`].

use std::path::PathBuf;
use thiserror::Error;

/// Errors returned by the `runtime` library: one variant per layer, each displayed (and
/// `source()`d) exactly as the layer's error it wraps.
#[derive(Debug, Error, PartialEq)]
pub enum XynrError {
    /// A field, a robot's data or an array is wrong.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A map of the model is undefined or breaks down at the given state.
    #[error(transparent)]
    Map(#[from] MapError),
    /// A planned motion is infeasible.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// An integrator or the closed loop failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A file or stream could not be read, written or parsed.
    #[error(transparent)]
    File(#[from] FileError),
}

/// Bad input: the variants carry the field and the numbers involved so a caller can report or
/// recover without parsing the message.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum InputError {
    /// A physical parameter is out of range (non-finite, non-positive, or inconsistent).
    #[error("{field}: {message}")]
    InvalidParameter { field: String, message: String },

    /// The centre-of-percussion hinge I_i + m_i d_i^2 = m_i d_i l_i fails for link `link`.
    #[error(
        "robot.passive[{index}]: centre-of-percussion hinge fails: I + m d^2 = {lhs} but m d l = {rhs} \
         (relative error {rel:.3e}); use inertia = {inertia_fix} or length = {length_fix} to hinge the next link at this link's centre of percussion",
        index = link - 1
    )]
    HingeViolated {
        /// 1-based link number.
        link: usize,
        lhs: f64,
        rhs: f64,
        rel: f64,
        /// The inertia about the centre of mass that satisfies the hinge with the given spacing.
        inertia_fix: f64,
        /// The joint spacing that satisfies the hinge with the given inertia.
        length_fix: f64,
    },

    /// A slice has the wrong length: for this robot's n passive links (`n` is `Some`), or for a
    /// routine that only knows its own size (an integrator, a plant state, a matrix).
    #[error("{what}: expected {expected} values{}, got {got}", for_links(*.n))]
    WrongLength {
        what: &'static str,
        n: Option<usize>,
        expected: usize,
        got: usize,
    },

    /// A sweep's grid is wrong (`app::sweep`): `arg` names the argument that sets it, so that
    /// each front end can spell it its own way (`xynr sweep` as its flag, Python as its keyword).
    #[error("{arg}: {message}")]
    Sweep { arg: SweepArg, message: String },

    /// A sweep's table that `xynr merge` cannot read or join (not a sweep table, a shard of
    /// another sweep, a shard missing or repeated); the message names the table.
    #[error("{0}")]
    SweepTable(String),

    /// An input value is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value}); every input must be a finite number")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
}

/// A map of the model (the base's kinematics, the flat map and its inverses, Eq. (10)'s mass
/// matrix) is undefined or breaks down at the given state.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MapError {
    /// An LRAP acceleration zeta_i^(0) vanishes (dynamic singularity, paper Eq. 36-39).
    #[error("{}", lrap_singular(*link, *value))]
    LrapSingular { link: usize, value: f64 },

    /// Adjacent passive links at right angles: the pivot (l_{i+1} - lambda_{i,i+1}) cos(theta_i - theta_{i+1}) vanishes.
    #[error(
        "configuration singularity: passive links {link} and {next} are (nearly) orthogonal, \
         cos(theta_{link} - theta_{next}) = {cos:.3e}; keep adjacent links away from right angles",
        next = link + 1
    )]
    OrthogonalLinks { link: usize, cos: f64 },

    /// A computation produced a non-finite number despite finite inputs (overflow).
    #[error("numerical overflow while computing {what}; the inputs are too large to be physical")]
    Overflow { what: &'static str },

    /// A matrix that physics says is symmetric positive definite failed its Cholesky factorisation.
    #[error(
        "{what}: matrix is not positive definite (the Cholesky pivot of row {row} is not positive and finite); \
         check that every mass and inertia is positive and the state is finite"
    )]
    NotPositiveDefinite { what: &'static str, row: usize },

    /// The actuated base cannot place the first passive joint at the requested point.
    #[error("base point ({}, {}) is unreachable: {reason}", num(*x), num(*y))]
    Unreachable { x: f64, y: f64, reason: String },

    /// The actuated base's Jacobian is (nearly) singular, so joint rates are undefined.
    #[error("{kind} base at a kinematic singularity (Jacobian determinant {det:.3e}): {hint}")]
    KinematicSingularity { kind: &'static str, det: f64, hint: String },

    /// A serial base's Jacobian (or its orientation task) is (nearly) rank-deficient:
    /// `sigma` is σ_min(J) / σ_max(J) (for the orientation task, its own measure), `joints` the
    /// joint letters.
    #[error("{joints} base at a kinematic singularity (sigma_min/sigma_max of its Jacobian {sigma:.3e}): {hint}")]
    SerialSingularity { joints: String, sigma: f64, hint: String },
}

/// A planned motion is infeasible: it meets a singularity or breaks a `[plan.limits]` bound.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlanError {
    /// A planned trajectory passes through a singularity (LRAP acceleration zero or orthogonal links).
    #[error("plan infeasible: {quantity} of link {link} reaches zero at t = {time:.6} s (value {value:.3e}); {hint}")]
    PlanSingular {
        quantity: &'static str,
        link: usize,
        time: f64,
        value: f64,
        hint: String,
    },

    /// The nominal plan breaks a `[plan.limits]` bound: which, where it first crosses, and its peak.
    #[error(
        "plan violates plan.limits.{limit}: {quantity} {relation} the bound {bound_text} from t = {first:.6} s, reaching {value:.6e} at t = {time:.6} s; \
         use a longer plan.duration (or duration = \"shortest\"), or relax plan.limits.{limit}",
        bound_text = num(*.bound)
    )]
    LimitViolated {
        limit: &'static str,
        quantity: String,
        first: f64,
        time: f64,
        value: f64,
        bound: f64,
        relation: &'static str,
    },

    /// The nominal plan takes a joint outside its range (`robot.base.limits[j]`): where it
    /// first leaves it, and how far it goes.
    #[error(
        "plan leaves {field} = [{min_text}, {max_text}]: {joint} leaves the range at t = {first:.6} s and reaches {value:.6} at t = {time:.6} s; \
         widen {field}, or change the plan (its start, goal, via points or duration) so that the base stays where every joint is in range",
        min_text = num(*.min),
        max_text = num(*.max)
    )]
    RangeViolated {
        field: String,
        joint: String,
        min: f64,
        max: f64,
        first: f64,
        time: f64,
        value: f64,
    },

    /// A link of the arm enters a keep-out zone (`plan.keep_out[i]`): which link, where it first
    /// enters, and how deep it goes.
    #[error(
        "plan enters {field} ({zone}): {link} enters it at t = {first:.6} s and reaches {depth:.3e} m inside at t = {time:.6} s; \
         move or shrink the zone, or change the plan (its path, start, goal or duration) so that the arm passes clear of it"
    )]
    KeepOut {
        field: String,
        zone: String,
        link: String,
        first: f64,
        time: f64,
        depth: f64,
    },

    /// The plan optimiser (`[plan.optimize]`) found no member of its family that meets the
    /// limits: `field` is the limit that could not be met (or the section, when none is named),
    /// and the message says what was tried and how to fix it.
    #[error("{field}: {message}")]
    Infeasible { field: String, message: String },
}

/// An integrator or the closed loop failed, or the closed loop stopped near a singularity.
#[derive(Debug, Error, PartialEq)]
pub enum SimError {
    /// The adaptive integrator needed a step smaller than its minimum.
    #[error(
        "integration failed at t = {t}: step size {h:.3e} fell below the minimum {h_min:.3e} ({reason}); \
         the system is too stiff or is blowing up (loosen rtol/atol, lower min_step, or check the input)"
    )]
    StepSizeUnderflow { t: f64, h: f64, h_min: f64, reason: String },

    /// The closed loop's adaptive step size fell below its floor: the motion is (near) singular.
    #[error(
        "the step size collapsed to {h:.3e} s (floor {h_min:.3e} s); {cause}; last rejected trial: {last_failure}. \
         Likely cause: the state is at a singularity that the watch thresholds (sim.stop_zeta, sim.stop_cos) did not catch; \
         raise those thresholds, enable track.zeta_reset, or choose a plan with larger zeta_n^(0)"
    )]
    StepSizeCollapsed {
        h: f64,
        h_min: f64,
        cause: String,
        last_failure: String,
    },

    /// The closed loop's adaptive integrator used up its step budget: the motion is far faster
    /// than the plan's, or (n ≥ 7) the tracking law is below f64 resolution; `cause` says which
    /// is likely and what to do.
    #[error("the adaptive integrator took {steps} steps ({per_row} per output row allowed) to get here; {cause}")]
    StepBudget { steps: usize, per_row: f64, cause: String },

    /// The adaptive integrator hit its step budget before reaching the end time.
    #[error(
        "integration stopped at t = {t} after {steps} steps without reaching t1 = {t1}; \
         raise max_steps or loosen rtol/atol"
    )]
    TooManySteps { t: f64, t1: f64, steps: usize },

    /// The commanded base acceleration ran away (the state is near a singularity).
    #[error("commanded |a| = {value:.3e} m/s^2 exceeds the limit {limit:.3e} m/s^2: the state is near a singularity (start closer to the path, use slower poles, or raise sim.max_accel)")]
    AccelerationLimit { value: f64, limit: f64 },

    /// The closed loop carried the base out of its workspace, or through a kinematic
    /// singularity, mid-run: the base's joints are undefined at the point where the loop (or,
    /// for the nominal torques, the plan) put it at `time`. `what` says which; `source` is the
    /// base's own error (the annulus or the rail it left, the singular Jacobian).
    #[error("robot.base: {what} at t = {time}: {source}")]
    BaseLeftWorkspace {
        what: &'static str,
        time: f64,
        source: Box<XynrError>,
    },

    /// The closed-loop simulation stopped because the state neared a singularity; `source` is
    /// what the loop met there (any layer's error).
    #[error("simulation stopped at t = {time:.6} s: {source}")]
    SimulationStopped { time: f64, source: Box<XynrError> },
}

/// A file or stream could not be read, written or parsed. The operating system's error is kept
/// whole, as the `source()`, so a caller can test its kind.
#[derive(Debug, Error)]
pub enum FileError {
    /// Reading or writing the file at `path` failed.
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        source: std::io::Error,
    },
    /// Writing to a stream the library was handed (it has no path) failed; `what` names it.
    #[error("{what}: cannot {action}: {source}")]
    Stream {
        what: &'static str,
        action: &'static str,
        source: std::io::Error,
    },
    /// A scenario file is not valid TOML or has the wrong shape (unknown key, wrong type).
    #[error("{file}: {message}")]
    Scenario { file: String, message: String },
}

/// Two I/O errors are equal when they name the same file or stream and action and their
/// operating-system errors have the same kind and message (`std::io::Error` has no `==`: its
/// custom payloads need not be comparable).
impl PartialEq for FileError {
    fn eq(&self, other: &Self) -> bool {
        let same_io = |a: &std::io::Error, b: &std::io::Error| a.kind() == b.kind() && a.to_string() == b.to_string();
        match (self, other) {
            (
                FileError::Io { path, action, source },
                FileError::Io {
                    path: p,
                    action: a,
                    source: s,
                },
            ) => path == p && action == a && same_io(source, s),
            (
                FileError::Stream { what, action, source },
                FileError::Stream {
                    what: w,
                    action: a,
                    source: s,
                },
            ) => what == w && action == a && same_io(source, s),
            (FileError::Scenario { file, message }, FileError::Scenario { file: f, message: m }) => {
                file == f && message == m
            }
            _ => false,
        }
    }
}

/// The argument of a sweep an [`InputError::Sweep`] is about.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepArg {
    /// One varied field, as given (`FIELD=SPEC`, or the field alone).
    Varied(String),
    /// The varied fields as a whole (none given).
    Vary,
    /// The largest number of points the grid may have.
    MaxPoints,
    /// The robustness score of each point.
    Robust,
}

impl std::fmt::Display for SweepArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SweepArg::Varied(v) => v,
            SweepArg::Vary => "vary",
            SweepArg::MaxPoints => "max_points",
            SweepArg::Robust => "robust",
        })
    }
}

/// `v` for a message: as written (`{}`) in the usual range, in exponent form (`1e300`) beyond
/// it, where `{}` would write hundreds of digits.
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 || (1e-6..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The text of [`MapError::LrapSingular`]: a NaN or infinite ζ is no singularity but an
/// overflow of the state (a perturbation or input far beyond the physical), said in words so
/// that no "NaN" reaches a message or a file that quotes it (the robust CSV's stop_reason).
fn lrap_singular(link: usize, value: f64) -> String {
    if value.is_finite() {
        format!(
            "dynamic singularity: LRAP acceleration zeta_{link}^(0) = {value:.3e} is (near) zero; \
             the link angle is undefined there (keep |zeta_n^(0)| away from zero, e.g. a larger boundary zeta or a longer duration)"
        )
    } else {
        format!(
            "numerical overflow: LRAP acceleration zeta_{link}^(0) is not a finite number, so the state overflowed \
             (an input, a perturbation or a push far too large to be physical); keep every value at a physical size"
        )
    }
}

/// The robot-size part of an [`InputError::WrongLength`] message.
fn for_links(n: Option<usize>) -> String {
    n.map(|n| format!(" for n = {n} passive links")).unwrap_or_default()
}

/// Library result alias.
pub type Result<T> = std::result::Result<T, XynrError>;

/// The message of an error and its `source()` chain joined by ": ", leaving out a cause whose
/// text its parent already ends with (the layers quote their cause: an I/O error, the reason a
/// simulation stopped), so that no cause is printed twice.
pub fn chain_message<'a>(chain: impl IntoIterator<Item = &'a (dyn std::error::Error + 'static)>) -> String {
    let mut out = String::new();
    let mut last = String::new();
    for e in chain {
        let text = e.to_string();
        if last.ends_with(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
        last = text;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    /// A NaN ζ (a state overflowed by a far too large push) is said in words, not as "NaN",
    /// since the robust CSV quotes the message; a finite one is the singularity with its value.
    #[test]
    fn a_non_finite_lrap_acceleration_is_an_overflow_in_words() {
        for v in [f64::NAN, f64::INFINITY] {
            let e = MapError::LrapSingular { link: 1, value: v }.to_string();
            assert!(
                e.starts_with("numerical overflow: LRAP acceleration zeta_1^(0) is not a finite number"),
                "{e}"
            );
            assert!(!e.contains("NaN") && !e.contains(" inf"), "{e}");
        }
        let e = MapError::LrapSingular { link: 2, value: 1e-9 }.to_string();
        assert!(
            e.starts_with("dynamic singularity: LRAP acceleration zeta_2^(0) = 1.000e-9"),
            "{e}"
        );
    }

    #[test]
    fn io_error_keeps_the_os_error_and_the_path_as_source_and_message() {
        let e: XynrError = FileError::Io {
            path: PathBuf::from("/no/such/dir/run.csv"),
            action: "write",
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        }
        .into();
        assert_eq!(e.to_string(), "/no/such/dir/run.csv: cannot write: no such file");
        let io = e
            .source()
            .and_then(|s| s.downcast_ref::<std::io::Error>())
            .expect("io source");
        assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
        assert_eq!(
            chain_message(std::iter::successors(Some(&e as &dyn std::error::Error), |e| (*e).source())),
            e.to_string()
        );
    }

    #[test]
    fn a_stopped_simulation_has_its_cause_as_source_through_the_layers() {
        let cause: XynrError = MapError::LrapSingular { link: 2, value: 1e-9 }.into();
        let e: XynrError = SimError::SimulationStopped {
            time: 1.5,
            source: Box::new(cause),
        }
        .into();
        assert!(
            e.to_string()
                .starts_with("simulation stopped at t = 1.500000 s: dynamic singularity"),
            "{e}"
        );
        // the cause is held boxed (the type is recursive), so `source()` is the box
        let src = e
            .source()
            .and_then(|s| s.downcast_ref::<Box<XynrError>>())
            .expect("cause");
        assert!(matches!(**src, XynrError::Map(MapError::LrapSingular { link: 2, .. })));
        let chain: Vec<&dyn std::error::Error> =
            std::iter::successors(Some(&e as &dyn std::error::Error), |e| (*e).source()).collect();
        assert_eq!(chain.len(), 2);
        assert_eq!(chain_message(chain), e.to_string());
    }

    #[test]
    fn chain_message_keeps_causes_not_already_quoted() {
        /// A context that names its cause only through `source()`.
        #[derive(Debug, Error)]
        #[error("scenario a.toml")]
        struct Context(#[source] XynrError);
        let e = Context(
            InputError::InvalidParameter {
                field: "plan.duration".into(),
                message: "must be positive".into(),
            }
            .into(),
        );
        let chain = std::iter::successors(Some(&e as &dyn std::error::Error), |e| (*e).source());
        assert_eq!(chain_message(chain), "scenario a.toml: plan.duration: must be positive");
    }
}
