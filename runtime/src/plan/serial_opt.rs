//! `[plan.optimize]` on a serial base (three or more joints): the per-joint bounds and the
//! keep-out zones of the chain's links as constraints of the optimiser's program, read from the
//! integrated joints at the constraint points (`plan::serial_nodes`), and the continuous check
//! every candidate passes, the same as a serial plan's in `xynr check` (`plan::serial_check`),
//! whose findings between constraint points become constraint points of the next round.

use crate::error::{PlanError, Result, XynrError};
use crate::maps::generic::Generic;
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::model::serial_dynamics::SerialDynamics;
use crate::plan::family::{Family, Measure, NodeJets};
use crate::plan::keep_out::{KeepOut, Link, Scan};
use crate::plan::limits::{Quantity, Usage};
use crate::plan::optimize::{link_zone_bounds, Bound, Kind, Rejected, SerialOpt};
use crate::plan::planner::Plan;
use crate::plan::serial_check::{check_joint_bounds, joints_between, serial_joints, serial_torques, SAMPLES_PER_DT};
use crate::plan::serial_nodes::{choose_step, JointGrid, SerialNodes};

/// The joints' peak uses, and the zones' scan with the zones it was made with (none without).
type Checked = (Vec<Usage>, Option<(KeepOut, Scan)>);

impl SerialOpt<'_> {
    /// Joints of the chain.
    fn m(&self) -> usize {
        self.arm.base.m()
    }

    /// The per-joint bounds as constraints: |q̇_k|, |q̈_k|, |τ_k| and the joint ranges (when the
    /// chain has them), joint by joint within each kind.
    pub(super) fn joint_bounds(&self) -> Vec<Bound> {
        let mut b = Vec::new();
        for (values, kind) in [
            (&self.bounds.speed, Kind::JointSpeed as fn(usize) -> Kind),
            (&self.bounds.accel, Kind::JointAccel),
            (&self.bounds.torque, Kind::Torque),
        ] {
            if let Some(v) = values {
                b.extend(v.iter().enumerate().map(|(k, &v)| Bound::new(kind(k), v)));
            }
        }
        if let Some(r) = self.arm.base.limits() {
            b.extend(r.iter().enumerate().map(|(k, &r)| Bound::new(Kind::Range(k, r), 1.0)));
        }
        b
    }

    /// The zones' constraints, zone-major: each passive link (1..n), then each actuated link of
    /// the chain (1..m, origin to the first joint's end, ..., the last to the base point), in the
    /// order the serial segments are built (`plan::optimize::each_bound`).
    pub(super) fn zone_bounds(&self, n: usize) -> Vec<Bound> {
        let links: Vec<Link> = (1..=n)
            .map(Link::Passive)
            .chain((1..=self.m()).map(Link::Actuated))
            .collect();
        link_zone_bounds(self.zones, &links)
    }

    /// The joints at the constraint points `nodes` along `family`, on the grid chosen for them
    /// ([`choose_step`]).
    pub(crate) fn nodes(
        &self,
        robot: &Robot,
        family: &Family,
        nodes: &[NodeJets],
        measure: &mut Measure,
    ) -> Result<(SerialNodes, JointGrid)> {
        let arm = self.arm;
        let mut s = SerialNodes::new(&arm.base, arm.phi, &arm.q_start, family, 0.0);
        if self.bounds.torque.is_some() {
            let plant = ChainPlant::from_robot(robot);
            s = s.with_dynamics(SerialDynamics::new(arm.base.clone(), arm.inertia.clone(), plant)?);
        }
        choose_step(&s, nodes, measure, family.dim())
    }

    /// The continuous check of a candidate's joints, as `xynr check` makes it: the joint
    /// trajectory (singular poses, joint ranges), the per-joint bounds and the zones with the
    /// chain's links. Where a bound or a zone is exceeded, the time and value of its peak.
    pub(super) fn verify(
        &self,
        robot: &Robot,
        plan: &Plan,
        maps: &mut Generic,
    ) -> std::result::Result<Vec<Usage>, Box<Rejected>> {
        let arm = self.arm;
        let steps = ((plan.duration() / self.dt).round().max(1.0) as usize) * SAMPLES_PER_DT;
        let checked = (|| -> Result<Checked> {
            let samples = serial_joints(arm, plan, maps, steps)?;
            for s in &samples {
                arm.base.check_regular(&s.q)?;
            }
            let torques = match self.bounds.torque {
                Some(_) => Some(serial_torques(robot, arm, plan, maps, &samples)?),
                None => None,
            };
            let mut at = joints_between(robot, arm, plan, maps, &samples, torques.is_some())?;
            let usage = check_joint_bounds(self.bounds, &samples, torques.as_deref(), &mut at)?;
            drop(at);
            let scan = match self.zones.is_empty() {
                true => None,
                false => {
                    let zones = KeepOut::serial(robot, &arm.base, &samples, self.zones)?;
                    let scan = zones.scan(plan, maps)?;
                    Some((zones, scan))
                }
            };
            Ok((usage, scan))
        })();
        let rejected = |error: XynrError| {
            let (time, exceeded) = self.peak_of(&error);
            Box::new(Rejected {
                error,
                time,
                exceeded,
                zone: None,
            })
        };
        match checked {
            Ok((usage, None | Some((_, Scan { entry: None, .. })))) => Ok(usage),
            Ok((_, Some((zones, Scan { entry: Some(e), .. })))) => Err(Box::new(Rejected {
                error: zones.entry_error(&e),
                time: e.time,
                exceeded: None,
                zone: Some((e.zone, e.clearance)),
            })),
            Err(error) => Err(rejected(error)),
        }
    }

    /// The time of an exceeded joint bound's peak, and its quantity and value there (NaN and
    /// none for an error with no time: a singular pose, a point out of reach).
    fn peak_of(&self, error: &XynrError) -> (f64, Option<(Quantity, f64)>) {
        let m = self.m();
        match error {
            XynrError::Plan(PlanError::LimitViolated {
                quantity, time, value, ..
            }) => {
                let found = (0..m)
                    .flat_map(|k| [Quantity::JointSpeed(k), Quantity::JointAccel(k), Quantity::Torque(k)])
                    .find(|q| q.to_string() == *quantity);
                (*time, found.map(|q| (q, *value)))
            }
            XynrError::Plan(PlanError::RangeViolated { joint, time, value, .. }) => {
                let k = joint
                    .trim_start_matches('q')
                    .parse::<usize>()
                    .ok()
                    .and_then(|k| k.checked_sub(1));
                (*time, k.map(|k| (Quantity::Range(k), *value)))
            }
            _ => (f64::NAN, None),
        }
    }
}
