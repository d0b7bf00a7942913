//! Scenario files (TOML): parsing with unknown keys rejected, and validation of every field
//! before anything runs. Errors name the field (`robot.passive[1].inertia`) and what would fix it.
//! Parsing never plans: [`crate::app::resolve`] turns a parsed scenario into its plan.

use crate::app::scenario_robust::RobustTable;
use crate::app::scenario_serial::{Parsed, RawJointList};
use crate::error::FileError;
use crate::error::Result;
use crate::maps::state_len;
use crate::model::any_base::{AnyBase, SerialArm};
use crate::model::arm::ArmInertia;
use crate::model::base::{Base, BaseKind, Elbow};
use crate::model::robot::{LinkSpec, PassiveLink, Robot};
use crate::model::serial::SerialBase;
use crate::model::state::Layout;
use crate::plan::keep_out::Zone;
use crate::plan::limits::{check_static_torque, Limits, TorqueLimit};
use crate::plan::optimize::OptimizeSpec;
use crate::plan::path::PathShape;
use crate::plan::planner::Via;
use crate::plan::serial_check::JointBounds;
use crate::sim::simulate::{StopLimits, DEFAULT_ATOL, DEFAULT_RTOL};
use crate::validate::{field_finite, field_len, field_positive, invalid};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: String,
    #[serde(default)]
    description: Option<String>,
    robot: RawRobot,
    plan: RawPlan,
    #[serde(default)]
    track: Option<RawTrack>,
    #[serde(default)]
    sim: Option<RawSim>,
    /// `[robust]`: the sweep settings of `xynr robust`, read by [`crate::app::scenario_robust`].
    #[serde(default)]
    robust: Option<toml::Table>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    #[serde(default)]
    gravity: Option<f64>,
    /// Tilt ψ of the motion plane from the vertical (rad); g0 = 9.81 cos ψ.
    #[serde(default)]
    tilt: Option<f64>,
    base: RawBase,
    #[serde(default)]
    passive: Vec<RawPassive>,
}

/// Unknown keys are refused by [`crate::app::scenario_arm::tables`], which reads the joint
/// tables from them.
#[derive(Debug, Clone, Deserialize)]
struct RawBase {
    /// One of the four two-joint kinds; or `joints` instead ([`crate::app::scenario_serial`]).
    #[serde(default)]
    kind: Option<String>,
    /// The joint list, e.g. ["R", "R", "R"], with one `links` entry per joint, and its options.
    #[serde(default)]
    joints: Option<Vec<String>>,
    #[serde(default)]
    axes: Option<Vec<f64>>,
    #[serde(default)]
    q_min: Option<Vec<f64>>,
    #[serde(default)]
    q_max: Option<Vec<f64>>,
    #[serde(default)]
    redundancy: Option<String>,
    #[serde(default)]
    redundancy_gain: Option<f64>,
    #[serde(default)]
    phi: Option<f64>,
    #[serde(default)]
    q_start: Option<Vec<f64>>,
    #[serde(default)]
    links: Vec<f64>,
    #[serde(default)]
    elbow: Option<String>,
    #[serde(default)]
    origin: Option<[f64; 2]>,
    /// Joint limits [[q1_min, q1_max], [q2_min, q2_max]] (m for prismatic, rad for revolute).
    #[serde(default)]
    limits: Option<[[f64; 2]; 2]>,
    /// The actuated links' inertia, `joint1` ... `jointM` ([`crate::app::scenario_arm`]), and
    /// any unknown key, refused there.
    #[serde(flatten)]
    tables: std::collections::BTreeMap<String, toml::Value>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPassive {
    mass: Option<f64>,
    com: Option<f64>,
    inertia: Option<f64>,
    length: Option<f64>,
    rod: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawState {
    x0: f64,
    y0: f64,
    theta: Vec<f64>,
    #[serde(default)]
    dx0: f64,
    #[serde(default)]
    dy0: f64,
    #[serde(default)]
    dtheta: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlan {
    duration: RawDuration,
    /// Upper end of the search when duration = "shortest" (s).
    #[serde(default)]
    max_duration: Option<f64>,
    start: RawState,
    goal: RawState,
    zeta_start: Vec<f64>,
    zeta_goal: Vec<f64>,
    #[serde(default)]
    limits: Option<RawLimits>,
    #[serde(default)]
    via: Vec<RawVia>,
    /// `[plan.optimize]`, read key by key by [`crate::app::scenario_optimize`].
    #[serde(default)]
    optimize: Option<toml::Table>,
    /// `[plan.path]`, read key by key by [`crate::app::scenario_path`].
    #[serde(default)]
    path: Option<toml::Table>,
    /// `[[plan.keep_out]]`, read key by key by [`crate::app::scenario_keep_out`].
    #[serde(default)]
    keep_out: Vec<toml::Table>,
}

/// `duration = 10.0` or `duration = "shortest"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum RawDuration {
    Seconds(f64),
    Word(String),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    accel: Option<f64>,
    base_speed: Option<f64>,
    /// One bound per actuated joint, each list read as a list so that a wrong length gets its
    /// own message.
    joint_speed: Option<Vec<f64>>,
    joint_accel: Option<Vec<f64>>,
    force: Option<f64>,
    torque: Option<Vec<f64>>,
    zeta_margin: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVia {
    t: f64,
    cp: [f64; 2],
    #[serde(default)]
    cp_velocity: Option<[f64; 2]>,
}

/// `plan.limits.NAME`: one positive, finite bound per actuated joint (m of them).
fn per_joint(name: &str, v: Option<&[f64]>, m: usize) -> Result<Option<Vec<f64>>> {
    let Some(v) = v else { return Ok(None) };
    if v.len() != m {
        let units = match name {
            "joint_speed" => "rad/s for a revolute joint, m/s for a prismatic one",
            "joint_accel" => "rad/s^2 for a revolute joint, m/s^2 for a prismatic one",
            _ => "N m for a revolute joint, N for a prismatic one",
        };
        return Err(invalid(
            format!("plan.limits.{name}"),
            format!(
                "give {m} bounds, one per actuated joint ({units}), got {} values",
                v.len()
            ),
        ));
    }
    v.iter()
        .enumerate()
        .map(|(k, &x)| Ok(field_positive(&format!("plan.limits.{name}[{k}]"), x)?))
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// Parses `[plan.limits]` for a base of m joints: every bound positive and finite; the
/// per-joint ones go into [`Limits`] for two joints and into [`JointBounds`] for more.
fn plan_limits(raw: &Option<RawLimits>, m: usize) -> Result<(Limits, JointBounds)> {
    let Some(r) = raw else {
        return Ok((Limits::default(), JointBounds::default()));
    };
    if m > 2 {
        let bounds = JointBounds {
            speed: per_joint("joint_speed", r.joint_speed.as_deref(), m)?,
            accel: per_joint("joint_accel", r.joint_accel.as_deref(), m)?,
            torque: per_joint("torque", r.torque.as_deref(), m)?,
        };
        let limits = plan_limits(
            &Some(RawLimits {
                joint_speed: None,
                joint_accel: None,
                torque: None,
                ..r.clone()
            }),
            2,
        )?
        .0;
        return Ok((limits, bounds));
    }
    let one = |name: &str, v: Option<f64>| -> Result<Option<f64>> {
        Ok(v.map(|x| field_positive(&format!("plan.limits.{name}"), x))
            .transpose()?)
    };
    let two = |name: &str, v: Option<&[f64]>| -> Result<Option<[f64; 2]>> {
        Ok(per_joint(name, v, 2)?.map(|b| [b[0], b[1]]))
    };
    let limits = Limits {
        accel: one("accel", r.accel)?,
        base_speed: one("base_speed", r.base_speed)?,
        joint_speed: two("joint_speed", r.joint_speed.as_deref())?,
        joint_accel: two("joint_accel", r.joint_accel.as_deref())?,
        force: one("force", r.force)?,
        torque: r.torque.as_deref().map(torque_limit).transpose()?,
        zeta_margin: one("zeta_margin", r.zeta_margin)?,
        // robot.base.limits, set once the robot is read
        joint_range: None,
    };
    Ok((limits, JointBounds::default()))
}

/// `[plan.path]` fixes where CP_n goes and leaves only the timing free: via points (which fix
/// positions at given times) do not combine with it. `[plan.optimize]` does: along a path its
/// free coefficients are the timing law's (`plan::timing_family`).
fn path_alone(vias: &[Via]) -> Result<()> {
    if !vias.is_empty() {
        return Err(invalid(
            "plan.via",
            "[[plan.via]] cannot be combined with [plan.path]: the path already fixes where CP_n goes; put the via points' positions into plan.path.through instead, or remove [plan.path]",
        ));
    }
    Ok(())
}

/// `plan.limits.torque`: two positive, finite bounds, one per actuated joint (the arm is set
/// once the robot is read).
fn torque_limit(v: &[f64]) -> Result<TorqueLimit> {
    let [a, b] = v else {
        return Err(invalid(
            "plan.limits.torque",
            format!(
                "give two bounds [tau1_max, tau2_max], one per actuated joint (N m for a revolute joint, N for a prismatic one), got {} values",
                v.len()
            ),
        ));
    };
    let max = [
        field_positive("plan.limits.torque[0]", *a)?,
        field_positive("plan.limits.torque[1]", *b)?,
    ];
    Ok(TorqueLimit { max, arm: None })
}

/// Parses `[[plan.via]]`: finite times and points (the planner checks their order and range).
fn plan_vias(raw: &[RawVia]) -> Result<Vec<Via>> {
    raw.iter()
        .enumerate()
        .map(|(j, v)| {
            let f = |name: &str| format!("plan.via[{j}].{name}");
            let t = field_positive(&f("t"), v.t)?;
            let cp = [field_finite(&f("cp[0]"), v.cp[0])?, field_finite(&f("cp[1]"), v.cp[1])?];
            let velocity = match v.cp_velocity {
                Some([a, b]) => Some([
                    field_finite(&f("cp_velocity[0]"), a)?,
                    field_finite(&f("cp_velocity[1]"), b)?,
                ]),
                None => None,
            };
            Ok(Via { t, cp, velocity })
        })
        .collect()
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrack {
    #[serde(default)]
    start: Option<RawState>,
    /// Initial controller state ζ^(0..2n−1); defaults to plan.zeta_start.
    #[serde(default)]
    zeta: Option<Vec<f64>>,
    /// A list of poles, or "auto" (the default): see [`crate::sim::auto`].
    #[serde(default)]
    poles: Option<NumbersOrAuto>,
    /// Section 6 remedy: reset ζ_n^(0) to at least this magnitude when it falls below it.
    #[serde(default)]
    zeta_reset: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSim {
    #[serde(default)]
    dt: Option<f64>,
    /// Write every k-th step to the CSV (1 = every step).
    #[serde(default)]
    csv_every: Option<usize>,
    /// Stop when an actual |ζ_i^(0)| falls below this (m/s²).
    #[serde(default)]
    stop_zeta: Option<f64>,
    /// Stop when |cos(θ_i − θ_{i+1})| falls below this.
    #[serde(default)]
    stop_cos: Option<f64>,
    /// Stop when the commanded |a| exceeds this (m/s²).
    #[serde(default)]
    max_accel: Option<f64>,
    /// "adaptive" (DOP853, default) or "rk4" (fixed step dt).
    #[serde(default)]
    method: Option<String>,
    /// Tolerances of the adaptive method.
    #[serde(default)]
    rtol: Option<f64>,
    #[serde(default)]
    atol: Option<f64>,
    /// Error control on the CP (m) of the adaptive method; 0 turns it off; "auto" (the
    /// default) chooses: see [`crate::sim::auto`].
    #[serde(default)]
    cp_tol: Option<NumberOrAuto>,
}

/// A list of numbers, or a word (only "auto" is accepted).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum NumbersOrAuto {
    List(Vec<f64>),
    Word(String),
}

/// A number, or a word (only "auto" is accepted).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(untagged)]
enum NumberOrAuto {
    Number(f64),
    Word(AutoWord),
}

/// The word "auto" (a struct so that `NumberOrAuto` stays `Copy`; other words fail to parse).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
enum AutoWord {
    #[serde(rename = "auto")]
    Auto,
}

/// `plan.duration`: a fixed number of seconds, or `"shortest"` (the smallest duration that meets
/// every `[plan.limits]` bound, searched up to `plan.max_duration`, when resolving).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanDuration {
    Seconds(f64),
    Shortest { max: f64 },
}

/// Refuses an output grid `dt` coarser than the plan or with more than
/// [`crate::sim::simulate::MAX_STEPS`] steps over it. Parsing checks a fixed duration; resolving
/// checks the duration the shortest search chose.
pub(crate) fn check_grid(duration: f64, dt: f64) -> Result<()> {
    if dt > duration {
        return Err(invalid(
            "sim.dt",
            format!("must not exceed plan.duration = {duration}, got {dt}"),
        ));
    }
    if duration / dt > crate::sim::simulate::MAX_STEPS {
        return Err(invalid("sim.dt", format!("{:e} steps over plan.duration = {duration:e} s is more than {:e}; use a larger dt or a shorter plan.duration", duration / dt, crate::sim::simulate::MAX_STEPS)));
    }
    Ok(())
}

/// `track.poles` as written.
#[derive(Debug, Clone, PartialEq)]
pub enum Poles {
    /// `"auto"` (the default): [`crate::app::resolve`] chooses a uniform pole for the plan
    /// (`crate::sim::auto`); [`crate::app::Tracking::poles`] holds it.
    Auto,
    /// One pole for all 2n + 2, or exactly 2n + 2; each strictly negative.
    Given(Vec<f64>),
}

impl Poles {
    /// The poles the file gives; `None` for `"auto"`.
    pub fn given(&self) -> Option<&[f64]> {
        match self {
            Poles::Auto => None,
            Poles::Given(p) => Some(p),
        }
    }
}

/// `sim.cp_tol` as written: the adaptive method's error control on the CP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CpTol {
    /// `"auto"` (the default): chosen with the poles when resolving (`crate::sim::auto`).
    Auto,
    /// `0`: off.
    Off,
    /// A tolerance on the CP (m), from 1e-14 to 1e-3.
    Given(f64),
}

/// `sim.method` as written, with its tolerances. [`crate::app::Tracking::method`] is the
/// integrator the run uses, with `cp_tol` chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// `method = "rk4"`: fixed steps of `sim.dt`.
    Rk4,
    /// `method = "adaptive"` (the default): DOP853 at `sim.rtol` and `sim.atol`.
    Adaptive { rtol: f64, atol: f64, cp_tol: CpTol },
}

/// A validated scenario, ready to resolve ([`crate::app::resolve`]) and run. It holds the
/// settings as the file gives them: what `"auto"` chooses lives in [`crate::app::Resolved`].
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub description: Option<String>,
    pub robot: Robot,
    /// The actuated base: two joints ([`AnyBase::two`] gives it to code that takes only those),
    /// or a serial chain of more.
    pub base: AnyBase,
    /// The actuated links' inertia (`[robot.base.joint1]`, `[robot.base.joint2]`); `None`: a
    /// massless arm.
    pub arm: Option<ArmInertia>,
    /// `plan.duration` as written: seconds, or the shortest search's upper end.
    pub duration: PlanDuration,
    /// `[plan.limits]` and the joints' ranges (`robot.base.limits`), checked along the whole plan.
    pub plan_limits: Limits,
    /// `[[plan.via]]` points the plan passes through.
    pub vias: Vec<Via>,
    /// `[plan.optimize]`: the cost and free coefficients the optimiser chooses the plan by
    /// ([`crate::app::resolve`]); `None` keeps the minimal plan.
    pub optimize: Option<OptimizeSpec>,
    /// `[plan.path]`: the path CP_n follows, its timing chosen for it (`plan::path`);
    /// `None` plans both axes directly.
    pub path: Option<PathShape>,
    /// `[[plan.keep_out]]`: zones no link may enter along the plan (`plan::keep_out`).
    pub keep_out: Vec<Zone>,
    /// Joint limits of the actuated base, when given (two joints; a serial base has its own).
    pub joint_limits: Option<[[f64; 2]; 2]>,
    /// A serial base's per-joint `[plan.limits]` (`joint_speed`, `joint_accel`, `torque`, one
    /// entry per joint); empty for two joints, whose bounds are in `plan_limits`.
    pub joint_bounds: JointBounds,
    /// Extended start and goal states (q, q̇, ζ^(0..2n−1)).
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    /// Actual start of the closed loop: plant state and controller state (length 4n+4).
    pub track_start: Vec<f64>,
    /// `track.poles`: given, or `"auto"`.
    pub poles: Poles,
    pub zeta_reset: Option<f64>,
    /// Output grid (s), and the fixed step of `method = "rk4"`.
    pub dt: f64,
    pub csv_every: usize,
    /// `sim.method` with its tolerances.
    pub method: Integrator,
    /// True when the closed loop starts on the plan (no `track.start`, no `track.zeta`, or
    /// ones equal to the plan's start): such runs also report their deviation from the nominal.
    pub on_path: bool,
    /// Where the closed loop stops near a singularity.
    pub limits: StopLimits,
    /// The file's text, kept so reports can show what produced them.
    pub source: String,
    /// The `[robust]` table, checked ([`crate::app::scenario_robust`]).
    pub robust: Option<RobustTable>,
    /// True when the file has a `[track]` section (`xynr robust` needs one).
    pub has_track: bool,
}

/// The link as written, for the one link constructor the Python `Robot` shares.
fn passive_link(k: usize, p: &RawPassive) -> Result<PassiveLink> {
    let spec = LinkSpec {
        mass: p.mass,
        com: p.com,
        inertia: p.inertia,
        length: p.length,
        rod: p.rod,
    };
    Ok(spec.link(k)?)
}

/// `[robot.base]`: one of the four kinds (`kind`, or a two-joint `joints` list), or a serial
/// base of more joints.
fn base(raw: &RawBase) -> Result<BaseSpec> {
    let elbow = match raw.elbow.as_deref() {
        None | Some("right") => Elbow::Right,
        Some("left") => Elbow::Left,
        Some(other) => {
            return Err(invalid(
                "robot.base.elbow",
                format!("must be \"left\" or \"right\", got \"{other}\""),
            ))
        }
    };
    let origin = raw.origin.unwrap_or([0.0, 0.0]);
    field_finite("robot.base.origin[0]", origin[0])?;
    field_finite("robot.base.origin[1]", origin[1])?;
    let kind_name = match (&raw.kind, &raw.joints) {
        (Some(_), Some(_)) => {
            return Err(invalid(
                "robot.base.kind",
                "give either kind (RR, RP, PR, PP) or a joints list, not both",
            ))
        }
        (None, None) => {
            return Err(invalid(
                "robot.base.kind",
                "is missing: give kind (RR, RP, PR, PP) or a joints list such as [\"R\", \"R\", \"R\"]",
            ))
        }
        (Some(kind), None) if ["RR", "RP", "PR", "PP"].contains(&kind.as_str()) => kind.as_str(),
        (Some(kind), None) => {
            return Err(invalid(
                "robot.base.kind",
                crate::app::scenario_serial::unknown_kind(kind),
            ))
        }
        (None, Some(joints)) => {
            if raw.limits.is_some() && (raw.q_min.is_some() || raw.q_max.is_some()) {
                return Err(invalid(
                    "robot.base.limits",
                    "give either limits or q_min and q_max, not both",
                ));
            }
            let list = RawJointList {
                joints,
                links: &raw.links,
                axes: raw.axes.as_deref(),
                q_min: raw.q_min.as_deref(),
                q_max: raw.q_max.as_deref(),
                redundancy: raw.redundancy.as_deref(),
                redundancy_gain: raw.redundancy_gain,
                phi: raw.phi,
                q_start: raw.q_start.as_deref(),
                elbow_given: raw.elbow.is_some(),
            };
            return match crate::app::scenario_serial::parse(&list, elbow, origin)? {
                Parsed::Kind(kind) => Base::with_origin(kind, origin)
                    .map(BaseSpec::Two)
                    .map_err(|e| invalid("robot.base", e.to_string())),
                Parsed::Serial(serial) => Ok(BaseSpec::Serial(serial)),
            };
        }
    };
    for (field, given) in [
        ("robot.base.axes", raw.axes.is_some()),
        ("robot.base.redundancy", raw.redundancy.is_some()),
        ("robot.base.redundancy_gain", raw.redundancy_gain.is_some()),
        ("robot.base.phi", raw.phi.is_some()),
        ("robot.base.q_start", raw.q_start.is_some()),
    ] {
        if given {
            return Err(invalid(
                field,
                format!("a {kind_name} base is not redundant and has the default axes: this field is only read with a joints list of three or more joints"),
            ));
        }
    }
    let links = |want: usize| -> Result<Vec<f64>> {
        if raw.links.len() != want {
            return Err(invalid(
                "robot.base.links",
                format!("a {kind_name} base needs {want} link lengths, got {}", raw.links.len()),
            ));
        }
        for (i, &v) in raw.links.iter().enumerate() {
            field_positive(&format!("robot.base.links[{i}]"), v)?;
        }
        Ok(raw.links.clone())
    };
    let kind = match kind_name {
        "RR" => {
            let l = links(2)?;
            BaseKind::RR {
                a1: l[0],
                a2: l[1],
                elbow,
            }
        }
        "PR" => BaseKind::PR { a: links(1)?[0], elbow },
        "RP" => {
            links(0)?;
            BaseKind::RP
        }
        "PP" => {
            links(0)?;
            BaseKind::PP
        }
        other => {
            return Err(invalid(
                "robot.base.kind",
                format!("must be one of RR, RP, PR, PP, got \"{other}\""),
            ))
        }
    };
    Base::with_origin(kind, origin)
        .map(BaseSpec::Two)
        .map_err(|e| invalid("robot.base", e.to_string()))
}

/// What `[robot.base]` describes.
enum BaseSpec {
    /// One of the four two-joint kinds: every part of xynr takes it.
    Two(Base),
    /// Three or more joints ([`crate::app::scenario_serial`]), with its starts' joints sought next.
    Serial(SerialBase),
}

/// The base point must be inside the arm's workspace (the RR annulus, the PR strip) and, when
/// joint limits are given, reachable with both joints inside them.
fn reachable(base: &Base, limits: Option<[[f64; 2]; 2]>, field: &str, p: [f64; 2]) -> Result<()> {
    let q = base.inverse(p).map_err(|e| {
        invalid(
            format!("{field}.x0"),
            format!("the base cannot reach ({}, {}): {e}", p[0], p[1]),
        )
    })?;
    if let Some(lim) = limits {
        for j in 0..2 {
            let [lo, hi] = lim[j];
            if !(lo..=hi).contains(&q[j]) {
                return Err(invalid(
                    format!("{field}.x0"),
                    format!(
                        "reaching ({}, {}) needs joint {} = {:.6}, outside robot.base.limits[{j}] = [{lo}, {hi}]",
                        p[0],
                        p[1],
                        j + 1,
                        q[j]
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn ext_state(field: &str, s: &RawState, zeta: &[f64], n: usize) -> Result<Vec<f64>> {
    field_finite(&format!("{field}.x0"), s.x0)?;
    field_finite(&format!("{field}.y0"), s.y0)?;
    field_finite(&format!("{field}.dx0"), s.dx0)?;
    field_finite(&format!("{field}.dy0"), s.dy0)?;
    field_len(&format!("{field}.theta"), &s.theta, n, n, "one angle per passive link")?;
    let zero = vec![0.0; n];
    let dth = s.dtheta.as_ref().unwrap_or(&zero);
    field_len(&format!("{field}.dtheta"), dth, n, n, "one rate per passive link")?;
    let mut v = Vec::with_capacity(state_len(n));
    v.extend([s.x0, s.y0]);
    v.extend(&s.theta);
    v.extend([s.dx0, s.dy0]);
    v.extend(dth);
    v.extend(zeta);
    Ok(v)
}

/// A scenario name names files under the output directory (NAME.csv, NAME/): one plain path
/// component, so it can never reach outside `--out` (no `..`, no separators, not absolute).
pub(crate) fn check_name(name: &str) -> Result<()> {
    let mut parts = std::path::Path::new(name).components();
    let plain = matches!(
        (parts.next(), parts.next()),
        (Some(std::path::Component::Normal(_)), None)
    );
    if !plain || name.contains(['/', '\\']) || name.starts_with('.') {
        return Err(invalid("name", format!("{name:?} cannot name a file in the output directory: use letters, digits, '-' or '_' (no path separators, no leading '.')")));
    }
    // the suffixes xynr adds to a name for other outputs of the same scenario: a name that
    // already ends in one would share its files with another scenario's sweep or stopped run
    let lower = name.to_lowercase();
    if let Some((suffix, whose)) = RESERVED_SUFFIXES.iter().find(|x| lower.ends_with(x.0)) {
        return Err(invalid(
            "name",
            format!(
                "{name:?} ends in {suffix:?}, the suffix xynr gives the outputs of {whose}; choose a name without it"
            ),
        ));
    }
    if name.len() > MAX_NAME_BYTES {
        return Err(invalid(
            "name",
            format!("is {} bytes long; at most {MAX_NAME_BYTES} bytes, so that every file named after it (such as the staged .NAME-robust.csv.XXXXXX.partial or xynr_plan_NAME.h) stays within the 255 bytes a file name may have", name.len()),
        ));
    }
    Ok(())
}

/// [`check_name`] for the name of an output folder or file stem that xynr writes: a scenario's
/// name, or one with a suffix of [`RESERVED_SUFFIXES`] added (a sweep's or a stopped run's).
#[cfg(feature = "cli")] // only the report (cli) lists and writes output names
pub(crate) fn check_output_name(name: &str) -> Result<()> {
    let scenario = RESERVED_SUFFIXES
        .iter()
        .find_map(|(suffix, _)| name.strip_suffix(suffix))
        .unwrap_or(name);
    check_name(scenario)
}

/// The suffixes other outputs of a scenario add to its name, and whose outputs they are:
/// `NAME-robust.csv` and `NAME-robust/` (`xynr robust`), `NAME-sweep.csv` (`xynr sweep`),
/// `NAME.stopped.csv` and `NAME.stopped/` (a stopped run).
pub(crate) const RESERVED_SUFFIXES: [(&str, &str); 3] = [
    ("-robust", "`xynr robust NAME`"),
    ("-sweep", "`xynr sweep NAME`"),
    (".stopped", "a stopped run of NAME"),
];

/// The longest scenario name (bytes): 255, the longest file name of common file systems, less
/// the longest addition xynr makes to it (29 bytes: the staged export `.xynr_plan_NAME.rs.XXXXXX.partial`),
/// with room to spare.
pub(crate) const MAX_NAME_BYTES: usize = 200;

/// Slowest pole accepted (1/s): a time constant of a million seconds.
const MIN_POLE_SPEED: f64 = 1e-6;

/// Refuses a tracking start at (or within the stop limits of) a singularity, where the closed
/// loop would stop at t = 0: ζ_n^(0) = 0 (the dynamic singularity) or adjacent links at right
/// angles. `own_start` and `own_zeta` say whether `[track]` gave the angles and ζ, for the
/// field named.
fn singular_start(s: &[f64], n: usize, limits: &StopLimits, own_start: bool, own_zeta: bool) -> Result<()> {
    let l = Layout::new(n);
    let zeta = s[l.zeta()][0];
    if zeta.abs() <= limits.zeta_min {
        let f = if own_zeta {
            "track.zeta[0]"
        } else {
            "plan.zeta_start[0]"
        };
        return Err(invalid(f, format!("the tracking start has zeta_n^(0) = {zeta:e}, within sim.stop_zeta = {:e} of the dynamic singularity (zeta_n^(0) = 0), so the run would stop at t = 0; start with a clearly nonzero value", limits.zeta_min)));
    }
    for i in 1..n {
        let c = (s[l.theta_at(i)] - s[l.theta_at(i + 1)]).cos();
        if c.abs() <= limits.cos_min {
            let f = if own_start {
                "track.start.theta"
            } else {
                "plan.start.theta"
            };
            return Err(invalid(f, format!("links {i} and {} start at right angles (|cos(theta{i} - theta{})| = {:.1e}, within sim.stop_cos = {:e}): a singularity of the flat map, so the run would stop at t = 0; start them at another angle", i + 1, i + 1, c.abs(), limits.cos_min)));
        }
    }
    Ok(())
}

/// A TOML syntax or type error on one line: file, line, column and message (toml's own Display
/// spans several lines).
fn syntax_error(file: &str, text: &str, e: &toml::de::Error) -> crate::error::XynrError {
    let (line, col) = match e.span() {
        Some(sp) => {
            let before = &text[..sp.start.min(text.len())];
            (
                before.matches('\n').count() + 1,
                before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1,
            )
        }
        None => (0, 0),
    };
    let message = e.message().trim().replace('\n', " ");
    let message = match type_error_key(text) {
        Some(key) => format!("{key}: {message}; give {key} a value of that type"),
        None => message,
    };
    FileError::Scenario {
        file: format!("{file}, line {line}, column {col}"),
        message,
    }
    .into()
}

/// The dotted key (`robot.base.phi`) of a type error in `text`, or None for a syntax error.
/// toml's error from the text carries the span but shows no key beside it; its deserializer of
/// an already parsed table records the keys and shows them (as "in `robot.base.phi`"), so the
/// error path parses twice, which a good file never pays.
fn type_error_key(text: &str) -> Option<String> {
    let table: toml::Table = toml::from_str(text).ok()?;
    let e = toml::Value::Table(table).try_into::<RawScenario>().err()?;
    e.to_string()
        .lines()
        .rev()
        .find_map(|l| Some(l.trim().strip_prefix("in `")?.strip_suffix('`')?.to_string()))
        .filter(|k| !k.is_empty())
}

/// `[robot]`: the passive chain with its gravity, and the actuated base.
fn robot_section(raw: &RawRobot) -> Result<(Robot, BaseSpec)> {
    if raw.passive.is_empty() {
        return Err(invalid(
            "robot.passive",
            "needs at least one [[robot.passive]] table (n >= 1)",
        ));
    }
    let g0 = match (raw.gravity, raw.tilt) {
        (Some(_), Some(_)) => return Err(invalid("robot.tilt", "give either gravity or tilt, not both")),
        (Some(g), None) => field_finite("robot.gravity", g)?,
        (None, Some(psi)) => crate::model::robot::gravity_from_tilt(field_finite("robot.tilt", psi)?),
        (None, None) => {
            return Err(invalid(
                "robot.gravity",
                "missing; give g0 in m/s^2 (0 for a horizontal plane) or tilt in rad",
            ))
        }
    };
    let links = raw
        .passive
        .iter()
        .enumerate()
        .map(|(k, p)| passive_link(k, p))
        .collect::<Result<Vec<_>>>()?;
    Ok((Robot::new(links, g0)?, base(&raw.base)?))
}

/// A base of three or more joints with the joints of its starts: the plan's and the closed
/// loop's starts must be reachable (inside the joint ranges, at a regular pose), the goal too.
fn serial_arm(raw: &RawScenario, serial: SerialBase) -> Result<SerialArm> {
    let n = raw.robot.passive.len();
    let (start, goal) = plan_states(&raw.plan, n)?;
    let track = raw.track.clone().unwrap_or_default();
    let track_start = track_start(&track, &raw.plan.zeta_start, &start, n)?;
    let b = &raw.robot.base;
    if b.limits.is_some() {
        return Err(invalid(
            "robot.base.limits",
            "a base of three or more joints takes its ranges as q_min and q_max (one value per joint): replace limits by them",
        ));
    }
    let inertia = crate::app::scenario_arm::parse_serial(&serial, &crate::app::scenario_arm::tables(b.tables.iter())?)?;
    let guess = crate::app::scenario_serial::guess(&serial, b.q_start.as_deref());
    let mut joints = Vec::with_capacity(3);
    for (field, s) in [
        ("plan.start", &start),
        ("plan.goal", &goal),
        ("track.start", &track_start),
    ] {
        joints.push(crate::app::scenario_serial::start_joints(
            &serial,
            b.phi,
            &guess,
            field,
            [s[0], s[1]],
        )?);
    }
    let q_track = joints.pop().unwrap_or_default();
    Ok(SerialArm {
        base: serial,
        phi: b.phi,
        inertia,
        q_start: joints.swap_remove(0),
        q_track,
    })
}

/// The base with, for two joints, the base itself, the arm's inertia and the joints' ranges
/// (`robot.base.limits`, or `q_min` and `q_max`); a serial base keeps its ranges in itself.
type BaseParts = (AnyBase, Option<Base>, Option<ArmInertia>, Option<[[f64; 2]; 2]>);

/// [`BaseParts`] of `[robot.base]` as `spec` describes it.
fn base_section(raw: &RawScenario, spec: BaseSpec) -> Result<BaseParts> {
    let b = match spec {
        BaseSpec::Two(b) => b,
        BaseSpec::Serial(serial) => return Ok((AnyBase::Serial(serial_arm(raw, serial)?), None, None, None)),
    };
    let rb = &raw.robot.base;
    let arm = crate::app::scenario_arm::parse(b.kind(), &crate::app::scenario_arm::tables(rb.tables.iter())?)?;
    let joint_limits = match (&rb.q_min, &rb.q_max) {
        (None, None) => joint_limits(rb.limits)?,
        (lo, hi) => {
            if rb.limits.is_some() {
                return Err(invalid(
                    "robot.base.limits",
                    "give either limits or q_min and q_max, not both",
                ));
            }
            crate::app::scenario_serial::limits(lo.as_deref(), hi.as_deref(), 2)?.map(|l| [l[0], l[1]])
        }
    };
    Ok((AnyBase::Two(b), Some(b), arm, joint_limits))
}

/// `robot.base.limits`: finite, each with min < max.
fn joint_limits(raw: Option<[[f64; 2]; 2]>) -> Result<Option<[[f64; 2]; 2]>> {
    let Some(lim) = raw else { return Ok(None) };
    for (j, [lo, hi]) in lim.iter().enumerate() {
        field_finite(&format!("robot.base.limits[{j}][0]"), *lo)?;
        field_finite(&format!("robot.base.limits[{j}][1]"), *hi)?;
        if lo >= hi {
            return Err(invalid(
                format!("robot.base.limits[{j}]"),
                format!("needs min < max, got [{lo}, {hi}]"),
            ));
        }
    }
    Ok(Some(lim))
}

/// `plan.duration` (with `plan.max_duration` for `"shortest"`).
fn plan_duration(raw: &RawPlan) -> Result<PlanDuration> {
    match &raw.duration {
        RawDuration::Seconds(t) => {
            if raw.max_duration.is_some() {
                return Err(invalid(
                    "plan.max_duration",
                    "only applies with duration = \"shortest\"; remove it or set duration = \"shortest\"",
                ));
            }
            Ok(PlanDuration::Seconds(field_positive("plan.duration", *t)?))
        }
        RawDuration::Word(w) if w == "shortest" => Ok(PlanDuration::Shortest {
            max: field_positive("plan.max_duration", raw.max_duration.unwrap_or(100.0))?,
        }),
        RawDuration::Word(w) => Err(invalid(
            "plan.duration",
            format!("must be a number of seconds or \"shortest\", got \"{w}\""),
        )),
    }
}

/// `plan.start`, `plan.goal` with `plan.zeta_start`, `plan.zeta_goal`: the extended boundary
/// states, away from the dynamic singularity.
fn plan_states(raw: &RawPlan, n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    field_len("plan.zeta_start", &raw.zeta_start, 2 * n, n, "zeta_n^(0..2n-1)")?;
    field_len("plan.zeta_goal", &raw.zeta_goal, 2 * n, n, "zeta_n^(0..2n-1)")?;
    if raw.zeta_start[0] == 0.0 || raw.zeta_goal[0] == 0.0 {
        let f = if raw.zeta_start[0] == 0.0 {
            "plan.zeta_start[0]"
        } else {
            "plan.zeta_goal[0]"
        };
        return Err(invalid(f, "zeta_n^(0) = 0 is the dynamic singularity; use a nonzero value (rest with gravity: g0 for links pointing up)"));
    }
    Ok((
        ext_state("plan.start", &raw.start, &raw.zeta_start, n)?,
        ext_state("plan.goal", &raw.goal, &raw.zeta_goal, n)?,
    ))
}

/// `track.start` and `track.zeta`: the closed loop's start, by default the plan's (`start`, with
/// `zeta_start`).
fn track_start(raw: &RawTrack, zeta_start: &[f64], start: &[f64], n: usize) -> Result<Vec<f64>> {
    let zeta0 = match &raw.zeta {
        Some(z) => {
            field_len("track.zeta", z, 2 * n, n, "zeta_n^(0..2n-1)")?;
            z.as_slice()
        }
        None => zeta_start,
    };
    match &raw.start {
        Some(s) => ext_state("track.start", s, zeta0, n),
        None => {
            let mut s = start.to_vec();
            s[Layout::new(n).zeta()].copy_from_slice(zeta0);
            Ok(s)
        }
    }
}

/// `track.poles`: `"auto"` (the default), one pole, or 2n + 2; each strictly negative and not
/// too slow.
fn track_poles(raw: Option<&NumbersOrAuto>, n: usize) -> Result<Poles> {
    let poles = match raw {
        None => return Ok(Poles::Auto),
        Some(NumbersOrAuto::Word(w)) if w == "auto" => return Ok(Poles::Auto),
        Some(NumbersOrAuto::Word(w)) => {
            return Err(invalid(
                "track.poles",
                format!("must be a list of poles or \"auto\" (the default), got \"{w}\""),
            ))
        }
        Some(NumbersOrAuto::List(v)) => v,
    };
    let k = 2 * n + 2;
    if poles.len() != 1 && poles.len() != k {
        return Err(invalid(
            "track.poles",
            format!(
                "give one pole for all {k} or exactly {k} poles for n = {n}, got {}",
                poles.len()
            ),
        ));
    }
    for (i, &p) in poles.iter().enumerate() {
        let f = format!("track.poles[{i}]");
        field_finite(&f, p)?;
        if p >= 0.0 {
            return Err(invalid(
                f,
                format!("must be strictly negative (left half-plane), got {p}"),
            ));
        }
        if p > -MIN_POLE_SPEED {
            return Err(invalid(
                f,
                format!("{p:e} is too slow: an error decaying with a time constant of {:.1e} s never converges within a run, and the error dynamics' coefficients (products of 2n+2 poles) underflow; use a pole of magnitude at least {MIN_POLE_SPEED:e} (the default is -2)", -1.0 / p),
            ));
        }
    }
    Ok(Poles::Given(poles.clone()))
}

/// `[sim]` as checked.
struct SimSection {
    dt: f64,
    csv_every: usize,
    limits: StopLimits,
    method: Integrator,
}

/// `[sim]`: the output grid, the stop limits and the integrator.
fn sim_section(raw: &RawSim) -> Result<SimSection> {
    let d = StopLimits::default();
    let limits = StopLimits {
        zeta_min: field_positive("sim.stop_zeta", raw.stop_zeta.unwrap_or(d.zeta_min))?,
        cos_min: field_positive("sim.stop_cos", raw.stop_cos.unwrap_or(d.cos_min))?,
        accel_max: field_positive("sim.max_accel", raw.max_accel.unwrap_or(d.accel_max))?,
    };
    let dt = field_positive("sim.dt", raw.dt.unwrap_or(1e-3))?;
    let method = sim_method(raw)?;
    let csv_every = raw.csv_every.unwrap_or(1);
    if csv_every == 0 {
        return Err(invalid("sim.csv_every", "must be at least 1"));
    }
    Ok(SimSection {
        dt,
        csv_every,
        limits,
        method,
    })
}

/// `sim.method` with `sim.rtol`, `sim.atol` and `sim.cp_tol` (the adaptive method's alone).
fn sim_method(raw: &RawSim) -> Result<Integrator> {
    match raw.method.as_deref() {
        None | Some("adaptive") => {
            let rtol = raw.rtol.unwrap_or(DEFAULT_RTOL);
            let atol = raw.atol.unwrap_or(DEFAULT_ATOL);
            for (f, v) in [("sim.rtol", rtol), ("sim.atol", atol)] {
                field_finite(f, v)?;
                if !(1e-15..=1e-2).contains(&v) {
                    return Err(invalid(f, format!("must be between 1e-15 (below that rounding dominates) and 1e-2, got {v:e}; the default is {:e}", if f == "sim.rtol" { DEFAULT_RTOL } else { DEFAULT_ATOL })));
                }
            }
            let cp_tol = match raw.cp_tol {
                None | Some(NumberOrAuto::Word(AutoWord::Auto)) => CpTol::Auto,
                Some(NumberOrAuto::Number(v)) => {
                    field_finite("sim.cp_tol", v)?;
                    if v == 0.0 {
                        CpTol::Off
                    } else if (1e-14..=1e-3).contains(&v) {
                        CpTol::Given(v)
                    } else {
                        return Err(invalid("sim.cp_tol", format!("must be 0 (off), \"auto\" (the default) or between 1e-14 and 1e-3 m, got {v:e}")));
                    }
                }
            };
            Ok(Integrator::Adaptive { rtol, atol, cp_tol })
        }
        Some("rk4") => {
            for (f, v) in [
                ("sim.rtol", raw.rtol.is_some()),
                ("sim.atol", raw.atol.is_some()),
                ("sim.cp_tol", raw.cp_tol.is_some()),
            ] {
                if v {
                    return Err(invalid(f, "only applies to method = \"adaptive\"; remove it, or remove method = \"rk4\""));
                }
            }
            Ok(Integrator::Rk4)
        }
        Some(other) => Err(invalid("sim.method", format!("must be \"adaptive\" (DOP853 with error control, the default) or \"rk4\" (fixed step dt), got \"{other}\""))),
    }
}

impl Scenario {
    /// Reads and validates the scenario file at `path`, which names it in error messages. A file
    /// that cannot be read is a [`FileError::Io`] holding the path and the operating system's error.
    pub fn from_file(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|source| FileError::Io {
            path: path.to_path_buf(),
            action: "read",
            source,
        })?;
        Scenario::parse(&path.display().to_string(), &text)
    }

    /// Parses and validates a scenario. `file` names it in error messages. Each section has its
    /// own function; the checks between sections (reachability, the grid, a singular start)
    /// follow once every section is read.
    pub fn parse(file: &str, text: &str) -> Result<Scenario> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| syntax_error(file, text, &e))?;
        let n = raw.robot.passive.len();
        let (robot, spec) = robot_section(&raw.robot)?;
        let (base, two, arm, joint_limits) = base_section(&raw, spec)?;
        let (plan_limits, joint_bounds) = plan_limits(&raw.plan.limits, base.m())?;
        let vias = plan_vias(&raw.plan.via)?;
        let optimize = raw
            .plan
            .optimize
            .as_ref()
            .map(crate::app::scenario_optimize::parse)
            .transpose()?;
        let path = raw
            .plan
            .path
            .as_ref()
            .map(crate::app::scenario_path::parse)
            .transpose()?;
        if path.is_some() {
            path_alone(&vias)?;
        }
        let keep_out = crate::app::scenario_keep_out::parse(&raw.plan.keep_out)?;
        let duration = plan_duration(&raw.plan)?;
        let (start, goal) = plan_states(&raw.plan, n)?;
        if let Some(b) = &two {
            for (field, s) in [("plan.start", &start), ("plan.goal", &goal)] {
                reachable(b, joint_limits, field, [s[0], s[1]])?;
            }
        }
        let plan_limits = Limits {
            joint_range: joint_limits,
            // the torques bounded are the whole robot's, arm included
            torque: plan_limits.torque.map(|t| TorqueLimit { arm, ..t }),
            ..plan_limits
        };
        if let Some(b) = &two {
            check_static_torque(&robot, b, &plan_limits, &[("plan.start", &start), ("plan.goal", &goal)])?;
        }
        let has_track = raw.track.is_some();
        let track = raw.track.unwrap_or_default();
        let track_start = track_start(&track, &raw.plan.zeta_start, &start, n)?;
        if let Some(b) = &two {
            reachable(b, joint_limits, "track.start", [track_start[0], track_start[1]])?;
        }
        let poles = track_poles(track.poles.as_ref(), n)?;
        let zeta_reset = track
            .zeta_reset
            .map(|z| field_positive("track.zeta_reset", z))
            .transpose()?;
        let sim = sim_section(&raw.sim.unwrap_or_default())?;
        if let Some(s) = base.serial() {
            crate::app::scenario_serial::check_gain(&s.base, sim.dt)?;
        }
        if let Some(z) = zeta_reset {
            if z <= sim.limits.zeta_min {
                return Err(invalid(
                    "track.zeta_reset",
                    format!(
                        "must exceed sim.stop_zeta = {} or the reset never acts before the stop",
                        sim.limits.zeta_min
                    ),
                ));
            }
        }
        if let PlanDuration::Seconds(t) = duration {
            check_grid(t, sim.dt)?;
        }
        singular_start(
            &track_start,
            n,
            &sim.limits,
            track.start.is_some(),
            track.zeta.is_some(),
        )?;
        check_name(&raw.name)?;
        let robust = raw
            .robust
            .as_ref()
            .map(crate::app::scenario_robust::parse)
            .transpose()?;
        Ok(Scenario {
            on_path: track_start == start,
            method: sim.method,
            name: raw.name,
            description: raw.description,
            robot,
            base,
            arm,
            joint_limits,
            joint_bounds,
            duration,
            plan_limits,
            vias,
            optimize,
            path,
            keep_out,
            start,
            goal,
            track_start,
            poles,
            zeta_reset,
            dt: sim.dt,
            csv_every: sim.csv_every,
            limits: sim.limits,
            source: text.to_string(),
            robust,
            has_track,
        })
    }

    /// Number of passive links.
    pub fn n(&self) -> usize {
        self.robot.n()
    }

    /// True when `[plan.optimize]` asks for free coefficients (`extra` > 0), so that the plan
    /// is optimised rather than the minimal one.
    pub fn optimizes(&self) -> bool {
        self.optimize.is_some_and(|o| o.extra > 0)
    }
}
