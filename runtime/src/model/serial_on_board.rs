//! A serial base as the on-board joint-rate resolution and joint torques take it
//! (`generated::Serial` and `generated::SerialMasses`, the no_std Rust and their C twins
//! `xynr_serial` and `xynr_serial_masses`): the same joints, origin, ranges, redundancy rule and
//! link inertia in fixed-size arrays.

use crate::error::InputError;
use crate::model::arm::ArmLink;
use crate::model::serial::{JointType, Redundancy, SerialBase};
use crate::model::serial_dynamics::SerialInertia;

impl SerialBase {
    /// The base for `generated::Serial`: joint types, links, axes and origin as here, the joint
    /// ranges when given (zeros otherwise: only the joint-centre rule reads them, and it needs
    /// them), the rule and its gain. An error naming `robot.base.joints` past
    /// `generated::SERIAL_MAX` joints.
    pub fn on_board(&self) -> Result<generated::Serial, InputError> {
        let m = self.m();
        if m > generated::SERIAL_MAX {
            return Err(InputError::InvalidParameter {
                field: "robot.base.joints".into(),
                message: format!(
                    "the on-board joint-rate resolution takes at most {} joints, this base has {m}",
                    generated::SERIAL_MAX
                ),
            });
        }
        let mut s = generated::Serial {
            m: m as i32,
            kind: [0; generated::SERIAL_MAX],
            redundancy: generated::SERIAL_MIN_SPEED,
            origin: self.origin(),
            link: [0.0; generated::SERIAL_MAX],
            axis: [0.0; generated::SERIAL_MAX],
            q_min: [0.0; generated::SERIAL_MAX],
            q_max: [0.0; generated::SERIAL_MAX],
            gain: 0.0,
        };
        for (k, j) in self.joints().iter().enumerate() {
            s.kind[k] = match j.kind {
                JointType::Revolute => generated::SERIAL_R,
                JointType::Prismatic => generated::SERIAL_P,
            };
            s.link[k] = j.link;
            s.axis[k] = j.axis;
        }
        for (k, [lo, hi]) in self.limits().unwrap_or_default().iter().enumerate() {
            s.q_min[k] = *lo;
            s.q_max[k] = *hi;
        }
        (s.redundancy, s.gain) = match self.redundancy() {
            Redundancy::MinSpeed => (generated::SERIAL_MIN_SPEED, 0.0),
            Redundancy::JointCentre { gain } => (generated::SERIAL_JOINT_CENTRE, gain),
            Redundancy::Orientation { gain } => (generated::SERIAL_ORIENTATION, gain),
        };
        Ok(s)
    }
}

impl SerialInertia {
    /// The links' inertia for `generated::Serial::torques` (`xynr_serial_torques`): an R link's
    /// mass, centre of mass and inertia, a P carriage's mass (its com and inertia zero, not
    /// read), zeros past the last joint. The base's [`SerialBase::on_board`] bounds the joints.
    pub fn on_board(&self) -> generated::SerialMasses {
        let mut w = generated::SerialMasses {
            mass: [0.0; generated::SERIAL_MAX],
            com: [0.0; generated::SERIAL_MAX],
            inertia: [0.0; generated::SERIAL_MAX],
        };
        for (k, link) in self.links().iter().take(generated::SERIAL_MAX).enumerate() {
            match *link {
                ArmLink::Revolute { mass, com, inertia } => {
                    (w.mass[k], w.com[k], w.inertia[k]) = (mass, com, inertia);
                }
                ArmLink::Prismatic { mass } => w.mass[k] = mass,
            }
        }
        w
    }
}
