//! Resolving a scenario whose base is a serial chain of three or more joints: what the plan's
//! stages cannot take yet is refused by field, and the plan's joint trajectory is integrated and
//! checked (singular poses, joint ranges, the per-joint bounds of `[plan.limits]`, the keep-out
//! zones with the chain's links on that trajectory).

use crate::app::scenario::Scenario;
use crate::error::Result;
use crate::maps::generic::Generic;
use crate::maps::FlatOutput;
use crate::model::any_base::{AnyBase, SerialArm};
use crate::model::base::{Base, BaseKind};
use crate::model::serial_path::JointSample;
use crate::plan::keep_out::KeepOut;
use crate::plan::limits::{shortest_duration_bounded, LimitCheck, Shortest, Usage};
use crate::plan::path::plan_along;
use crate::plan::planner::Plan;
use crate::plan::serial_check::{
    check_joint_bounds, joints_between, serial_joints, serial_torques, JointBounds, SAMPLES_PER_DT,
};
use crate::validate::invalid;

/// A serial base's joints along the plan.
#[derive(Debug, Clone)]
pub struct SerialJoints {
    /// The joint trajectory: `SAMPLES_PER_DT` samples per `sim.dt`, from the plan's start joints.
    pub samples: Vec<JointSample>,
    /// The joint torques of the massless arm at each sample (when `plan.limits.torque` is given).
    pub torques: Option<Vec<Vec<f64>>>,
    /// Peak use of each per-joint bound (`joint_speed`, `joint_accel`, `torque`).
    pub usage: Vec<Usage>,
    /// The largest distance between the joints' base point and the plan's, over the samples (m).
    pub base_error: f64,
    /// The smallest σ_min/σ_max of the Jacobian over the samples, and its time.
    pub min_sigma: (f64, f64),
}

/// Refuses, by field, what does not take a serial base yet.
pub(crate) fn refuse_unsupported(sc: &Scenario, arm: &SerialArm) -> Result<()> {
    let name = arm.base.name();
    if sc.optimizes() {
        // what the serial optimiser does not take yet, each by its field
        let serial = |field: &str, what: &str| -> Result<()> {
            Err(invalid(
                field,
                format!("{what} is not taken with [plan.optimize] on a serial base yet (robot.base.joints is the {name} base); [plan.optimize] on it takes a given or the shortest plan.duration, through via points or along a path, with the joint_speed, joint_accel and torque bounds, the joint ranges and the keep-out zones as constraints; remove {field} or [plan.optimize]"),
            ))
        };
        if sc.optimize.is_some_and(|o| o.cost.needs_torques()) {
            return serial(
                "plan.optimize.cost",
                "the torque cost (the chain's torques in dual numbers)",
            );
        }
    }
    // the two-joint channels are never filled for a serial base (its bounds are in
    // Scenario::joint_bounds): the stand-in base below is then never asked for joints
    let l = &sc.plan_limits;
    if l.joint_speed.is_some() || l.joint_accel.is_some() || l.torque.is_some() || l.joint_range.is_some() {
        return Err(invalid(
            "plan.limits",
            "a serial base's per-joint bounds belong in its own list (internal: they reached the two-joint check)",
        ));
    }
    Ok(())
}

/// The base the base-point limit check is built with for a serial base. That check reads no
/// joint (its per-joint channels are empty, [`refuse_unsupported`]), only the chain's reaction,
/// which does not depend on the base; PP has no workspace bound.
fn stand_in() -> Result<Base> {
    Ok(Base::with_origin(BaseKind::PP, [0.0, 0.0])?)
}

/// The base the base-point limit check of `sc` is built with: its own two-joint base, or for a
/// serial base the [`stand_in`] (its per-joint channels are empty).
pub(crate) fn limit_base(sc: &Scenario) -> Result<Base> {
    match &sc.base {
        AnyBase::Two(b) => Ok(*b),
        AnyBase::Serial(_) => stand_in(),
    }
}

/// The joint trajectory of `arm` along `plan`, checked: singular poses and joint ranges (by
/// the integration), the per-joint bounds, and that the joints place the base point on the plan.
pub(crate) fn joints(sc: &Scenario, arm: &SerialArm, plan: &Plan, maps: &mut Generic) -> Result<SerialJoints> {
    let steps = ((plan.duration() / sc.dt).round().max(1.0) as usize) * SAMPLES_PER_DT;
    let samples = serial_joints(arm, plan, maps, steps)?;
    let torques = match sc.joint_bounds.torque {
        Some(_) => Some(serial_torques(&sc.robot, arm, plan, maps, &samples)?),
        None => None,
    };
    // q̈ and the torques between samples, for the continuous check of their bounds
    let mut at = joints_between(&sc.robot, arm, plan, maps, &samples, torques.is_some())?;
    let usage = check_joint_bounds(&sc.joint_bounds, &samples, torques.as_deref(), &mut at)?;
    drop(at);
    let mut out = FlatOutput::new(sc.n());
    let mut base_error = 0.0f64;
    let mut min_sigma = (f64::INFINITY, 0.0);
    for s in &samples {
        plan.reference_at(maps, s.t, &mut out)?;
        let p = arm.base.forward(&s.q)?;
        base_error = base_error.max((p[0] - out.q[0]).hypot(p[1] - out.q[1]));
        let sigma = arm.base.check_regular(&s.q)?;
        if sigma < min_sigma.0 {
            min_sigma = (sigma, s.t);
        }
    }
    Ok(SerialJoints {
        samples,
        torques,
        usage,
        base_error,
        min_sigma,
    })
}

/// The keep-out zones of `sc` for `arm` along the joint trajectory `samples`: the passive links
/// and the chain's actuated ones ([`KeepOut::serial`]).
pub(crate) fn zones(sc: &Scenario, arm: &SerialArm, samples: &[JointSample]) -> Result<KeepOut> {
    KeepOut::serial(&sc.robot, &arm.base, samples, &sc.keep_out)
}

/// The plan of `sc` over `duration`: along its path, or through its via points.
fn plan_of(sc: &Scenario, maps: &mut Generic, duration: f64) -> Result<Plan> {
    match &sc.path {
        Some(shape) => Ok(plan_along(maps, &sc.start, &sc.goal, duration, shape)?.plan),
        None => Plan::with_vias(maps, &sc.start, &sc.goal, duration, &sc.vias),
    }
}

/// `plan.duration = "shortest"` on a serial base: the search over minimal plans of
/// [`shortest_duration_bounded`], each plan also refused when its joint trajectory fails
/// ([`joints`]: a singular pose, a joint range, a per-joint bound) or when a link enters a
/// keep-out zone. The usage at T* has the
/// per-joint bounds beside the base point's, the active one first.
pub(crate) fn shortest(
    sc: &Scenario,
    arm: &SerialArm,
    maps: &mut Generic,
    check: &mut LimitCheck,
    max: f64,
) -> Result<Shortest> {
    let bounded = sc.joint_bounds != JointBounds::default();
    let after = match &sc.path {
        Some(_) => 0.0,
        None => sc.vias.iter().map(|v| v.t).fold(0.0, f64::max),
    };
    let mut s = shortest_duration_bounded(maps, check, after, max, bounded, &mut |maps, t| {
        let plan = plan_of(sc, maps, t)?;
        let j = joints(sc, arm, &plan, maps)?;
        // the zones are constraints of the search, as for a two-joint base
        if !sc.keep_out.is_empty() {
            zones(sc, arm, &j.samples)?.check(&plan, maps)?;
        }
        Ok(plan)
    })?;
    let plan = plan_of(sc, maps, s.duration)?;
    s.usage.extend(joints(sc, arm, &plan, maps)?.usage);
    s.usage.sort_by(|a, b| b.usage.total_cmp(&a.usage));
    Ok(s)
}
