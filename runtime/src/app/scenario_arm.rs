//! `[robot.base.joint1]` ... `[robot.base.jointM]`: the actuated links' inertia in the scenario
//! file (`mass`, and for a revolute joint's link `com` and `inertia`), one table per joint,
//! checked into an [`ArmInertia`] (two joints) or a [`SerialInertia`] (three or more). No table:
//! a massless arm, and every output as without them.

use crate::error::Result;
use crate::model::arm::{ArmInertia, ArmLink};
use crate::model::base::BaseKind;
use crate::model::serial::{JointType, SerialBase};
use crate::model::serial_dynamics::SerialInertia;
use crate::validate::invalid;
use serde::Deserialize;

/// One actuated joint's table as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawArmJoint {
    /// The moving mass (kg): an R joint's link, a P joint's carriage.
    mass: Option<f64>,
    /// An R link's centre of mass: distance from its joint along the link (m).
    com: Option<f64>,
    /// An R link's inertia about its centre of mass (kg m²).
    inertia: Option<f64>,
}

/// The tables `joint1`, `joint2`, ... of `[robot.base]` by joint (index 0 is `joint1`), from the
/// keys serde did not take: a key that is not `jointK` (K >= 1) is refused as an unknown field.
pub(crate) fn tables<'a>(
    keys: impl Iterator<Item = (&'a String, &'a toml::Value)>,
) -> Result<Vec<Option<RawArmJoint>>> {
    let mut out: Vec<Option<RawArmJoint>> = Vec::new();
    for (key, value) in keys {
        let k = key
            .strip_prefix("joint")
            .and_then(|d| d.parse::<usize>().ok())
            .filter(|&k| k >= 1 && format!("joint{k}") == *key);
        let Some(k) = k else {
            return Err(invalid(
                format!("robot.base.{key}"),
                format!("unknown field `{key}`: [robot.base] takes kind or joints, links, axes, q_min, q_max, redundancy, redundancy_gain, phi, q_start, elbow, origin, limits and the joint tables joint1, joint2, ..."),
            ));
        };
        let raw: RawArmJoint = value.clone().try_into().map_err(|e: toml::de::Error| {
            invalid(
                format!("robot.base.{key}"),
                format!(
                    "{}; a joint's table is {{ mass, com, inertia }} (R) or {{ mass }} (P)",
                    e.message().trim()
                ),
            )
        })?;
        if out.len() < k {
            out.resize(k, None);
        }
        out[k - 1] = Some(raw);
    }
    Ok(out)
}

/// Joint `j`'s link (0-based) from its table: a revolute joint's needs mass, com and inertia, a
/// prismatic joint's a mass only.
fn link(j: usize, raw: &RawArmJoint, revolute: bool) -> Result<ArmLink> {
    let field = |what: &str| format!("robot.base.joint{}.{what}", j + 1);
    let mass = raw.mass.ok_or_else(|| {
        invalid(
            field("mass"),
            "is missing: every actuated joint's table needs the moving mass (kg)",
        )
    })?;
    if revolute {
        let need = |v: Option<f64>, what: &str, unit: &str| {
            v.ok_or_else(|| {
                invalid(
                    field(what),
                    format!(
                        "is missing: joint {} is revolute, so its link needs mass, com and inertia ({unit})",
                        j + 1
                    ),
                )
            })
        };
        return Ok(ArmLink::Revolute {
            mass,
            com: need(raw.com, "com", "com: m from the joint along the link")?,
            inertia: need(raw.inertia, "inertia", "inertia: kg m^2 about the centre of mass")?,
        });
    }
    if raw.inertia.is_some() || raw.com.is_some() {
        let what = if raw.inertia.is_some() { "inertia" } else { "com" };
        return Err(invalid(
            field(what),
            format!(
                "joint {} is prismatic: its carriage does not turn, so give it a mass only",
                j + 1
            ),
        ));
    }
    Ok(ArmLink::Prismatic { mass })
}

/// Every joint's link when any table is given (`None`: none is, a massless arm); `m` joints,
/// `revolute[j]` joint j's type, `name` the base's in the errors.
fn links(joints: &[Option<RawArmJoint>], revolute: &[bool], name: &str) -> Result<Option<Vec<ArmLink>>> {
    let m = revolute.len();
    let Some(given) = joints.iter().position(Option::is_some) else {
        return Ok(None);
    };
    if joints.len() > m {
        return Err(invalid(
            format!("robot.base.joint{}", joints.len()),
            format!("the {name} base has {m} joints, so its tables are joint1 to joint{m}: remove this one"),
        ));
    }
    (0..m)
        .map(|j| match joints.get(j).and_then(Option::as_ref) {
            Some(raw) => link(j, raw, revolute[j]),
            None => Err(invalid(
                format!("robot.base.joint{}", j + 1),
                format!(
                    "is missing while robot.base.joint{} is given: give every joint's masses (joint1 to joint{m}), or none for a massless arm",
                    given + 1
                ),
            )),
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// The two-joint arm's inertia from its tables, or `None` when none is given.
pub(crate) fn parse(kind: BaseKind, joints: &[Option<RawArmJoint>]) -> Result<Option<ArmInertia>> {
    let (revolute, name) = match kind {
        BaseKind::RR { .. } => ([true, true], "RR"),
        BaseKind::RP => ([true, false], "RP"),
        BaseKind::PR { .. } => ([false, true], "PR"),
        BaseKind::PP => ([false, false], "PP"),
    };
    let Some(l) = links(joints, &revolute, name)? else {
        return Ok(None);
    };
    Ok(Some(ArmInertia::new(kind, [l[0], l[1]])?))
}

/// A serial base's inertia from its tables, one per joint, or `None` when none is given.
pub(crate) fn parse_serial(base: &SerialBase, joints: &[Option<RawArmJoint>]) -> Result<Option<SerialInertia>> {
    let revolute: Vec<bool> = base.joints().iter().map(|j| j.kind == JointType::Revolute).collect();
    let Some(l) = links(joints, &revolute, &base.name())? else {
        return Ok(None);
    };
    Ok(Some(SerialInertia::new(base, l)?))
}
