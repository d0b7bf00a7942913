//! The actuated base a scenario carries: one of the four two-joint kinds ([`Base`]), or a serial
//! chain of three or more joints ([`SerialBase`]) with the end-link angle its redundancy rule
//! may hold and the joints its plan starts from. Code that takes only two joints asks for the
//! [`Base`] through [`AnyBase::two`], which refuses a serial base by field name.

use crate::error::InputError;
use crate::model::base::Base;
use crate::model::serial::SerialBase;
use crate::model::serial_dynamics::SerialInertia;

/// A serial base of three or more joints as a scenario gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialArm {
    /// The chain, its joint ranges and its redundancy rule.
    pub base: SerialBase,
    /// `robot.base.phi`: the end-link angle held under `redundancy = "orientation"`.
    pub phi: Option<f64>,
    /// The links' masses (`[robot.base.joint1]` ... `[robot.base.jointM]`); `None`: a massless
    /// arm, whose torques are Jᵀ F.
    pub inertia: Option<SerialInertia>,
    /// The joints at the plan's start (reached from `robot.base.q_start`, else the middle of
    /// the ranges), from which the joint trajectory is integrated.
    pub q_start: Vec<f64>,
    /// The joints at the closed loop's start (`track.start`), reached from the same guess.
    pub q_track: Vec<f64>,
}

/// The actuated base.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyBase {
    /// RR, RP, PR or PP, in closed form.
    Two(Base),
    /// Three or more joints, resolved rates.
    Serial(SerialArm),
}

impl AnyBase {
    /// The two-joint base, or, for a serial base, the error naming `robot.base.joints` and
    /// saying that `what` (e.g. "`xynr export`") takes two joints only so far.
    pub fn two(&self, what: &str) -> Result<&Base, InputError> {
        match self {
            AnyBase::Two(b) => Ok(b),
            AnyBase::Serial(s) => Err(InputError::InvalidParameter {
                field: "robot.base.joints".into(),
                message: format!(
                    "the {} base ({} joints) is valid and reaches its starts, but {what} takes a two-joint base (RR, RP, PR, PP) only so far; give two joints, or leave out what needs them",
                    s.base.name(),
                    s.base.m()
                ),
            }),
        }
    }

    /// The serial base, when it is one.
    pub fn serial(&self) -> Option<&SerialArm> {
        match self {
            AnyBase::Two(_) => None,
            AnyBase::Serial(s) => Some(s),
        }
    }

    /// Number of actuated joints.
    pub fn m(&self) -> usize {
        match self {
            AnyBase::Two(_) => 2,
            AnyBase::Serial(s) => s.base.m(),
        }
    }

    /// Where the first joint sits.
    pub fn origin(&self) -> [f64; 2] {
        match self {
            AnyBase::Two(b) => b.origin(),
            AnyBase::Serial(s) => s.base.origin(),
        }
    }

    /// The base's name: "RR", "RP", "PR", "PP", or the joint letters ("RRR", "PPR", ...).
    pub fn name(&self) -> String {
        match self {
            AnyBase::Two(b) => b.kind_name().to_string(),
            AnyBase::Serial(s) => s.base.name(),
        }
    }
}
