//! `[robot.base.joint1]` and `[robot.base.joint2]`: the actuated links' inertia in the scenario
//! file (`mass`, and for a revolute joint's link `com` and `inertia`), checked into an
//! [`ArmInertia`]. Both tables absent: a massless arm, and every output as without them.

use crate::error::Result;
use crate::model::arm::{ArmInertia, ArmLink};
use crate::model::base::BaseKind;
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

/// The arm's inertia from the two tables, or `None` when neither is given.
pub(crate) fn parse(kind: BaseKind, joints: [&Option<RawArmJoint>; 2]) -> Result<Option<ArmInertia>> {
    if joints.iter().all(|j| j.is_none()) {
        return Ok(None);
    }
    let revolute = match kind {
        BaseKind::RR { .. } => [true, true],
        BaseKind::RP => [true, false],
        BaseKind::PR { .. } => [false, true],
        BaseKind::PP => [false, false],
    };
    let mut links = [ArmLink::Prismatic { mass: 0.0 }; 2];
    for j in 0..2 {
        let field = |what: &str| format!("robot.base.joint{}.{what}", j + 1);
        let Some(raw) = joints[j] else {
            return Err(invalid(
                format!("robot.base.joint{}", j + 1),
                format!(
                    "is missing while robot.base.joint{} is given: give both joints' masses, or neither for a massless arm",
                    2 - j
                ),
            ));
        };
        let mass = raw.mass.ok_or_else(|| {
            invalid(
                field("mass"),
                "is missing: every actuated joint's table needs the moving mass (kg)",
            )
        })?;
        links[j] = if revolute[j] {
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
            ArmLink::Revolute {
                mass,
                com: need(raw.com, "com", "com: m from the joint along the link")?,
                inertia: need(raw.inertia, "inertia", "inertia: kg m^2 about the centre of mass")?,
            }
        } else {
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
            ArmLink::Prismatic { mass }
        };
    }
    Ok(Some(ArmInertia::new(kind, links)?))
}
