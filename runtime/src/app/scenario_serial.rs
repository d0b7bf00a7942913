//! `[robot.base]` given as a joint list: `joints = ["R", "P", ...]` with one `links` entry per
//! joint, optional `axes`, `q_min` / `q_max`, `redundancy` (with `redundancy_gain` and `phi`) and
//! `q_start`. Two joints map exactly onto the four kinds RR, RP, PR, PP (the shorthands `kind =
//! "RR"` and so on mean the same bases); more joints build a [`SerialBase`], checked here with
//! the starts it must reach.

use crate::error::{MapError, Result, XynrError};
use crate::model::base::{BaseKind, Elbow};
use crate::model::serial::{default_axes, num, JointType, Redundancy, SerialBase, SerialJoint};
use crate::validate::{field_finite, invalid};
use std::f64::consts::TAU;

/// The joint-list fields of `[robot.base]` as written.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RawJointList<'a> {
    pub joints: &'a [String],
    pub links: &'a [f64],
    pub axes: Option<&'a [f64]>,
    pub q_min: Option<&'a [f64]>,
    pub q_max: Option<&'a [f64]>,
    pub redundancy: Option<&'a str>,
    pub redundancy_gain: Option<f64>,
    pub phi: Option<f64>,
    pub q_start: Option<&'a [f64]>,
    /// Whether `robot.base.elbow` is given: it picks a two-joint base's branch and is refused
    /// for more joints, whose start joints come from `q_start` and the redundancy rule.
    pub elbow_given: bool,
}

/// What a joint list describes.
#[derive(Debug, Clone)]
pub(crate) enum Parsed {
    /// One of the four two-joint kinds, exactly as `kind = "..."` gives it.
    Kind(BaseKind),
    /// A base of three or more joints.
    Serial(SerialBase),
}

/// What `kind = "{kind}"` is told when it is none of the four two-joint kinds: a longer word of
/// R and P letters was meant as a joint list.
pub(crate) fn unknown_kind(kind: &str) -> String {
    let letters = kind.len() > 2 && kind.chars().all(|c| JointType::from_letter(c).is_some());
    let hint = if letters {
        let list: Vec<String> = kind.chars().map(|c| format!("\"{c}\"")).collect();
        format!(
            "; a base of three or more joints is a joints list instead: joints = [{}] with one links entry per joint",
            list.join(", ")
        )
    } else {
        String::new()
    };
    format!("must be one of RR, RP, PR, PP, got \"{kind}\"{hint}")
}

/// Most joints a base may have. The start's search and every step of the joint trajectory
/// work with m × m matrices: at 5000 joints a start took 40 s to fail, and 20000 would ask for
/// gigabytes, while no planar arm has a hundred joints.
pub(crate) const MAX_JOINTS: usize = 100;

/// The joint letters, each "R" or "P".
fn letters(joints: &[String]) -> Result<Vec<JointType>> {
    if joints.len() > MAX_JOINTS {
        return Err(invalid(
            "robot.base.joints",
            format!(
                "a base takes at most {MAX_JOINTS} joints, got {}: the start's search and the joint trajectory work with m × m matrices",
                joints.len()
            ),
        ));
    }
    if joints.len() < 2 {
        return Err(invalid(
            "robot.base.joints",
            format!(
                "a base needs at least two actuated joints to place the base point in the plane, got {}; give e.g. [\"R\", \"R\"] or [\"R\", \"R\", \"R\"]",
                joints.len()
            ),
        ));
    }
    joints
        .iter()
        .enumerate()
        .map(|(k, s)| match s.as_str() {
            "R" => Ok(JointType::Revolute),
            "P" => Ok(JointType::Prismatic),
            other => Err(invalid(
                format!("robot.base.joints[{k}]"),
                format!("unknown joint \"{other}\": each joint is \"R\" (revolute) or \"P\" (prismatic)"),
            )),
        })
        .collect()
}

/// Largest accepted |q_min|, |q_max| (rad or m) and link length or offset (m). Wider "ranges"
/// are no joint's, and under `joint_centre` their middle, pulled toward at the gain, overflowed
/// the joint rates; a longer link leaves the others below its rounding.
pub(crate) const MAX_RANGE: f64 = 1e6;

/// `robot.base.q_min` and `q_max`: both or neither, one finite value per joint, min < max.
pub(crate) fn limits(q_min: Option<&[f64]>, q_max: Option<&[f64]>, m: usize) -> Result<Option<Vec<[f64; 2]>>> {
    let (lo, hi) = match (q_min, q_max) {
        (None, None) => return Ok(None),
        (Some(lo), Some(hi)) => (lo, hi),
        (Some(_), None) => return Err(invalid("robot.base.q_max", "is missing: give q_min and q_max together")),
        (None, Some(_)) => return Err(invalid("robot.base.q_min", "is missing: give q_min and q_max together")),
    };
    for (name, v) in [("q_min", lo), ("q_max", hi)] {
        if v.len() != m {
            return Err(invalid(
                format!("robot.base.{name}"),
                format!("needs one value per joint ({m}; rad for R, m for P), got {}", v.len()),
            ));
        }
        for (k, &x) in v.iter().enumerate() {
            let field = format!("robot.base.{name}[{k}]");
            field_finite(&field, x)?;
            if x.abs() > MAX_RANGE {
                return Err(invalid(
                    field,
                    format!(
                        "{} is beyond ±{MAX_RANGE:e} (rad for R, m for P), no joint's range: give the joint's real range (even a joint that turns freely needs finite values, e.g. [-1000, 1000])",
                        num(x)
                    ),
                ));
            }
        }
    }
    lo.iter()
        .zip(hi)
        .enumerate()
        .map(|(k, (&a, &b))| {
            if a < b {
                Ok([a, b])
            } else {
                Err(invalid(
                    format!("robot.base.q_max[{k}]"),
                    format!("joint {} needs q_min < q_max, got [{}, {}]", k + 1, num(a), num(b)),
                ))
            }
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// The redundancy rule from `redundancy`, `redundancy_gain` and (for "orientation") `phi`.
fn redundancy(raw: &RawJointList, m: usize) -> Result<Redundancy> {
    let Some(name) = raw.redundancy else {
        for (field, given) in [
            ("robot.base.redundancy_gain", raw.redundancy_gain.is_some()),
            ("robot.base.phi", raw.phi.is_some()),
        ] {
            if given {
                return Err(invalid(
                    field,
                    "is only read with robot.base.redundancy: set it, or remove this field",
                ));
            }
        }
        return Ok(Redundancy::MinSpeed);
    };
    if m == 2 {
        return Err(invalid(
            "robot.base.redundancy",
            format!("a two-joint base is not redundant: its joint rates follow from the base point alone, so remove redundancy = \"{name}\""),
        ));
    }
    let gain = raw.redundancy_gain.unwrap_or(1.0);
    if !(gain.is_finite() && gain >= 0.0) {
        return Err(invalid(
            "robot.base.redundancy_gain",
            format!("must be a finite, non-negative rate (1/s), got {gain}"),
        ));
    }
    let rule = match name {
        "min_speed" if raw.redundancy_gain.is_some() => {
            return Err(invalid(
                "robot.base.redundancy_gain",
                "is not read by redundancy = \"min_speed\", which adds no null-space motion: remove it, or choose \"joint_centre\" or \"orientation\"",
            ))
        }
        "min_speed" => Redundancy::MinSpeed,
        "joint_centre" => Redundancy::JointCentre { gain },
        "orientation" => Redundancy::Orientation { gain },
        other => {
            return Err(invalid(
                "robot.base.redundancy",
                format!("must be \"min_speed\", \"joint_centre\" or \"orientation\", got \"{other}\""),
            ))
        }
    };
    match (rule, raw.phi) {
        (Redundancy::Orientation { .. }, None) => Err(invalid(
            "robot.base.phi",
            "redundancy = \"orientation\" holds the end-link angle: give the angle to hold, phi (rad from the +x axis; 0 keeps the wrist level)",
        )),
        (Redundancy::Orientation { .. }, Some(phi)) => field_finite("robot.base.phi", phi).map(|_| rule).map_err(Into::into),
        (_, Some(_)) => Err(invalid(
            "robot.base.phi",
            format!("is only read with redundancy = \"orientation\", not \"{name}\": remove it"),
        )),
        (_, None) => Ok(rule),
    }
}

/// The two-joint kind a joint list with these links is, or the error saying which links fit.
fn two_joint_kind(kinds: &[JointType], raw: &RawJointList, elbow: Elbow) -> Result<BaseKind> {
    use JointType::{Prismatic as P, Revolute as R};
    let l = raw.links;
    let kind = match (kinds[0], kinds[1]) {
        (R, R) if l[0] > 0.0 && l[1] > 0.0 => Some(BaseKind::RR {
            a1: l[0],
            a2: l[1],
            elbow,
        }),
        (R, P) if l == [0.0, 0.0] => Some(BaseKind::RP),
        (P, R) if l[0] == 0.0 && l[1] > 0.0 => Some(BaseKind::PR { a: l[1], elbow }),
        (P, P) if l == [0.0, 0.0] => Some(BaseKind::PP),
        _ => None,
    };
    kind.ok_or_else(|| {
        invalid(
            "robot.base.links",
            format!(
                "a two-joint base is one of the four kinds, whose links are RR [a1, a2] (both > 0), RP [0, 0], PR [0, a] (a > 0), PP [0, 0]; got {l:?} for {:?}",
                raw.joints
            ),
        )
    })
}

/// Checks a joint list: its letters, one link per joint, the axes, limits and redundancy rule.
pub(crate) fn parse(raw: &RawJointList, elbow: Elbow, origin: [f64; 2]) -> Result<Parsed> {
    let kinds = letters(raw.joints)?;
    let m = kinds.len();
    let name: String = kinds.iter().map(|k| k.letter()).collect();
    if raw.links.len() != m {
        return Err(invalid(
            "robot.base.links",
            format!(
                "the {name} base needs one entry per joint ({m}): an R joint's link length (m, >= 0), a P joint's offset along its slide (m, usually 0); got {}",
                raw.links.len()
            ),
        ));
    }
    for (k, &v) in raw.links.iter().enumerate() {
        let field = format!("robot.base.links[{k}]");
        field_finite(&field, v)?;
        if v.abs() > MAX_RANGE {
            return Err(invalid(
                field,
                format!(
                    "{} m is beyond ±{MAX_RANGE:e} m, no arm's link: give the link's length (beside links of a metre, one of 1e300 m leaves the others below its rounding)",
                    num(v)
                ),
            ));
        }
    }
    let defaults = default_axes(&kinds);
    let axes = match raw.axes {
        None => defaults.clone(),
        Some(a) if a.len() != m => {
            return Err(invalid(
                "robot.base.axes",
                format!(
                    "needs one angle per joint ({m}, rad; R joints' are not read), got {}",
                    a.len()
                ),
            ))
        }
        Some(a) => axes_checked(&kinds, a)?,
    };
    let rule = redundancy(raw, m)?;
    if m == 2 {
        if axes != defaults {
            return Err(invalid(
                "robot.base.axes",
                format!("a two-joint base is one of the four kinds, whose slides have the default axes {defaults:?}; remove axes"),
            ));
        }
        if raw.q_start.is_some() {
            return Err(invalid(
                "robot.base.q_start",
                "a two-joint base's joints follow from the base point (robot.base.elbow picks the branch): remove q_start",
            ));
        }
        return two_joint_kind(&kinds, raw, elbow).map(Parsed::Kind);
    }
    if raw.elbow_given {
        return Err(invalid(
            "robot.base.elbow",
            format!("picks a two-joint base's branch; the {name} base's start joints are sought from robot.base.q_start (else the middle of the ranges) and then follow its redundancy rule: remove elbow"),
        ));
    }
    let joints = kinds
        .iter()
        .zip(raw.links)
        .zip(&axes)
        .map(|((k, &link), &axis)| match k {
            JointType::Revolute => SerialJoint::revolute(link),
            JointType::Prismatic => SerialJoint::prismatic(link, axis),
        })
        .collect();
    let limits = limits(raw.q_min, raw.q_max, m)?;
    let base = SerialBase::new(joints, origin, limits, rule)?;
    movable(&base)?;
    if let Some(g) = raw.q_start {
        q_start_checked(&base, g)?;
    }
    Ok(Parsed::Serial(base))
}

/// The base must move its base point in two directions somewhere: a chain whose Jacobian is
/// singular at every pose (all its links 0, or only parallel slides besides) has no start to
/// find, which the starts would each report as unreachable or singular. Rank 2 holds at almost
/// every pose when it holds at one, so a few scattered poses decide.
fn movable(base: &SerialBase) -> Result<()> {
    let m = base.m();
    // the chain from the origin [0, 0]: far from it (robot.base.origin = [1e300, 0]) the
    // Jacobian's p − pivot would lose every digit
    let chain = SerialBase::new(base.joints().to_vec(), [0.0, 0.0], None, Redundancy::MinSpeed)?;
    let regular = (0..4).any(|i| {
        let q: Vec<f64> = (0..m).map(|k| 0.7 + 0.37 * k as f64 + 1.1 * i as f64).collect();
        chain.check_regular(&q).is_ok()
    });
    if regular {
        return Ok(());
    }
    let slides = base.joints().iter().filter(|j| j.kind == JointType::Prismatic).count();
    let (field, fix) = match slides >= 2 {
        true => (
            "robot.base.axes",
            "give the slides different axis angles, or a revolute link a length",
        ),
        false => ("robot.base.links", "give the revolute joints' links their lengths"),
    };
    Err(invalid(
        field,
        format!(
            "the {} base cannot move its base point in two directions at any pose (its Jacobian is singular everywhere: its revolute links are all 0, or its slides parallel); {fix}",
            base.name()
        ),
    ))
}

/// `robot.base.axes` as given: one finite angle per joint within a full turn (a larger one is
/// most likely degrees), and 0 at every R joint, whose entry is not read (its link turns with
/// the joint), so that a value written there is not silently dropped.
fn axes_checked(kinds: &[JointType], axes: &[f64]) -> Result<Vec<f64>> {
    for (k, (kind, &a)) in kinds.iter().zip(axes).enumerate() {
        let field = format!("robot.base.axes[{k}]");
        field_finite(&field, a)?;
        if a.abs() > TAU {
            return Err(invalid(
                field,
                format!(
                    "{} rad is more than a full turn: axis angles are in rad from the carrying link (a slide at 90 degrees to it is 1.5707963267948966)",
                    num(a)
                ),
            ));
        }
        if *kind == JointType::Revolute && a != 0.0 {
            return Err(invalid(
                field,
                format!(
                    "joint {} is revolute: its link turns with the joint, so an axis angle is not read here; give 0 (axes set the P slides' directions only), got {}",
                    k + 1,
                    num(a)
                ),
            ));
        }
    }
    Ok(axes.to_vec())
}

/// `robot.base.q_start`: one finite value per joint, inside the joint ranges when they are
/// given (the guess is where the start's search begins; a guess outside the ranges would only
/// lead it to a solution outside them).
fn q_start_checked(base: &SerialBase, g: &[f64]) -> Result<()> {
    let m = base.m();
    if g.len() != m {
        return Err(invalid(
            "robot.base.q_start",
            format!("needs one value per joint ({m}), got {}", g.len()),
        ));
    }
    for (k, &v) in g.iter().enumerate() {
        field_finite(&format!("robot.base.q_start[{k}]"), v)?;
    }
    if let Some((k, v, [lo, hi])) = base.outside_limits(g) {
        return Err(invalid(
            format!("robot.base.q_start[{k}]"),
            format!(
                "joint {} starts its search at {}, outside its range [robot.base.q_min[{k}], q_max[{k}]] = [{}, {}]; give a guess inside the range",
                k + 1,
                num(v),
                num(lo),
                num(hi)
            ),
        ));
    }
    Ok(())
}

/// Largest accepted `redundancy_gain` · `sim.dt`. The joint trajectory is integrated in RK4
/// steps of sim.dt / 64 (four samples per dt, sixteen steps per sample): at k·h = 1/4 the
/// rule's correction e^(−k h) is still followed to better than 1e-5 per step, while near
/// k·h = 2.8 the steps stop being stable and the joints run off the base point, which then
/// reads as a singular pose.
pub(crate) const MAX_GAIN_DT: f64 = 16.0;

/// `robot.base.redundancy_gain` against `sim.dt`: a rule faster than the joint trajectory's
/// integration steps resolve is refused by field rather than met as a lost base point.
pub(crate) fn check_gain(base: &SerialBase, dt: f64) -> Result<()> {
    let gain = match base.redundancy() {
        Redundancy::MinSpeed => return Ok(()),
        Redundancy::JointCentre { gain } | Redundancy::Orientation { gain } => gain,
    };
    if gain * dt > MAX_GAIN_DT {
        let max = MAX_GAIN_DT / dt;
        return Err(invalid(
            "robot.base.redundancy_gain",
            format!(
                "{} 1/s is too fast for sim.dt = {} s: the joints are integrated in steps of sim.dt/64, which follow a gain of at most {MAX_GAIN_DT}/sim.dt = {} 1/s; lower redundancy_gain to at most that, or lower sim.dt",
                num(gain),
                num(dt),
                num(max)
            ),
        ));
    }
    Ok(())
}

/// The guess the start's joints are sought from: `q_start`, else the middle of the joint
/// ranges, else 0.5 rad at every R joint and 0 at every P joint (a bent arm, away from the
/// stretched singularity).
pub(crate) fn guess(base: &SerialBase, q_start: Option<&[f64]>) -> Vec<f64> {
    if let Some(g) = q_start {
        return g.to_vec();
    }
    match base.limits() {
        Some(l) => l.iter().map(|[lo, hi]| 0.5 * (lo + hi)).collect(),
        None => base
            .joints()
            .iter()
            .map(|j| if j.kind == JointType::Revolute { 0.5 } else { 0.0 })
            .collect(),
    }
}

/// The joints placing the base point at `p` (the end-link angle at `phi` under the orientation
/// rule) nearest to `guess`, inside the joint ranges and at a regular pose; `field` names the
/// state in the errors.
pub(crate) fn start_joints(
    base: &SerialBase,
    phi: Option<f64>,
    guess: &[f64],
    field: &str,
    p: [f64; 2],
) -> Result<Vec<f64>> {
    let q = base.inverse_near(p, phi, guess).map_err(|e| {
        // the point is already in this message: of an unreachable point, only the reason
        let why = match e {
            XynrError::Map(MapError::Unreachable { reason, .. }) => reason,
            other => other.to_string(),
        };
        invalid(
            format!("{field}.x0"),
            format!(
                "the {} base cannot reach ({}, {}): {why}",
                base.name(),
                num(p[0]),
                num(p[1])
            ),
        )
    })?;
    if let Some((k, v, [lo, hi])) = base.outside_limits(&q) {
        return Err(invalid(
            format!("{field}.x0"),
            format!(
                "reaching ({}, {}){} from the start guess (robot.base.q_start, else the middle of the ranges) needs joint {} = {v:.6}, outside [q_min, q_max] = [{}, {}]; move the point{} or give a q_start nearer a solution inside the ranges",
                num(p[0]),
                num(p[1]),
                match phi {
                    Some(phi) => format!(" with the end-link angle robot.base.phi = {}", num(phi)),
                    None => String::new(),
                },
                k + 1,
                num(lo),
                num(hi),
                if phi.is_some() { ", change phi" } else { "" }
            ),
        ));
    }
    // a regular Jacobian, and the rule defined there: at rest, its rates are what the joint
    // trajectory starts from (the orientation task has its own singular poses)
    base.check_regular(&q)
        .and_then(|_| base.rates(&q, [0.0; 2], phi.map(|v| [v, 0.0, 0.0])))
        .map_err(|e| invalid(format!("{field}.x0"), format!("at ({}, {}): {e}", num(p[0]), num(p[1]))))?;
    Ok(q)
}
