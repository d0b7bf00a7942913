//! The torque-held sampled run: the whole robot (the arm with its link masses and the passive
//! chain) driven by the joint torques a torque-controlled arm holds over each controller period,
//! instead of the held base acceleration of the ideal robot.
//!
//! The acceleration-held run (`perturb`'s sampled data) prescribes the base point's motion: the
//! plant is the chain alone, Eq. (10), under the held a. A real arm's motors hold a torque, and
//! under a held torque the base acceleration drifts within the period as the arm and the chain
//! move. So this run integrates the whole robot's forward dynamics in x = (q1, q2, θ1..θn),
//!   M(x) ẍ = (τ, 0) − bias(x, ẋ),
//! with M and bias of [`ArmDynamics`] (the equations the MJCF export is checked against), and τ
//! held. The held τ is the on-board tracker's (`generated::Tracker`, its torque output): the
//! period's mean, by Simpson's rule, of the computed torque for the held (mean) command at the
//! sample and at t + h/2 and t + h predicted along the chain, with the joints advanced by Taylor
//! under that command.
//!
//! The loop's state stays in the chain's coordinates (x0, y0, θ, ẋ0, ẏ0, θ̇), so rows, limits
//! and the CP_n error are what every other run reports; each right-hand side takes the joints
//! from the base's inverse kinematics on its configured branch (continuous off the base's
//! singular set; the dynamics are periodic in the joint angles, so a wrap of an angle does not
//! matter), solves for (q̈, θ̈), and returns p̈ = J q̈ + J̇ q̇ and θ̈. That is the same ODE in
//! other coordinates, integrated by DOP853 under its tolerances and restarted at every sample.

use crate::error::{InputError, MapError, Result};
use crate::model::arm::{ArmDynamics, ArmInertia};
use crate::model::base::Base;
use crate::model::plant::ChainPlant;
use crate::model::state::Layout;
use nalgebra::DVector;

/// What a torque-held run needs beyond the acceleration-held one: the base and the arm's
/// inertia (the torques of a massless arm do not determine its motion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueHold {
    /// The actuated base (kind, lengths, origin, branch).
    pub base: Base,
    /// The arm's link masses.
    pub arm: ArmInertia,
}

/// The whole robot's accelerations (q̈, θ̈) under joint torques `tau` (N m for R joints, N for P
/// joints) at joints (q, q̇) with the chain at (θ, θ̇): the solution of
/// M(x) ẍ = (τ, 0) − bias(x, ẋ) by Cholesky (M is symmetric positive definite for a robot with
/// mass). The inverse of [`ArmDynamics::torques`]: the torques of the base acceleration
/// p̈ = J q̈ + J̇ q̇ that these accelerations give are `tau` again.
pub fn forward_dynamics(
    dynamics: &mut ArmDynamics,
    q: [f64; 2],
    qd: [f64; 2],
    theta: &[f64],
    theta_dot: &[f64],
    tau: [f64; 2],
) -> Result<([f64; 2], Vec<f64>)> {
    crate::validate::check_finite("joint torques", &tau)?;
    let m = dynamics.mass_matrix(q, theta)?;
    let bias = dynamics.bias(q, qd, theta, theta_dot)?;
    let mut rhs = -bias;
    rhs[0] += tau[0];
    rhs[1] += tau[1];
    let Some(chol) = m.cholesky() else {
        return Err(MapError::NotPositiveDefinite {
            what: "whole-robot mass matrix",
            row: 0,
        }
        .into());
    };
    let xdd: DVector<f64> = chol.solve(&rhs);
    crate::validate::check_output("whole-robot accelerations", xdd.as_slice())?;
    Ok(([xdd[0], xdd[1]], xdd.as_slice()[2..].to_vec()))
}

/// The hold's run-time part of the sampled loop: the controller's model of the whole robot (for
/// the held torque), the simulated one (the perturbed chain when the plant is perturbed), and
/// the torque held now.
#[derive(Debug)]
pub(crate) struct Held {
    base: Base,
    model: ArmDynamics,
    plant: ArmDynamics,
    n: usize,
    /// The torque held since the last sample.
    pub(crate) tau: [f64; 2],
}

impl Held {
    /// The hold of `hold` with the controller's chain `model` and the simulated chain `plant`.
    pub(crate) fn new(hold: &TorqueHold, model: ChainPlant, plant: ChainPlant) -> Result<Self> {
        let n = model.n();
        Ok(Held {
            base: hold.base,
            model: ArmDynamics::new(hold.base, Some(hold.arm), model)?,
            plant: ArmDynamics::new(hold.base, Some(hold.arm), plant)?,
            n,
            tau: [0.0; 2],
        })
    }

    /// The base joints (q, q̇) of a chain-coordinate plant state (x0, y0, θ, ẋ0, ẏ0, θ̇).
    fn joints(&self, state: &[f64]) -> Result<([f64; 2], [f64; 2])> {
        let n = self.n;
        let q = self.base.inverse([state[0], state[1]])?;
        let qd = self.base.inverse_velocity(q, [state[n + 2], state[n + 3]])?;
        Ok((q, qd))
    }

    /// Sets the held torque of one sample: the tracker's rule (module doc) for the held command
    /// a = (ẍ0, ÿ0 + g0) at the measured plant state `meas`, with the chain's states `mid` and
    /// `end` (q, q̇ in chain coordinates) the flat map predicts at t + h/2 and t + h.
    pub(crate) fn set_mean_torque(
        &mut self,
        meas: &[f64],
        a: [f64; 2],
        mid: (&[f64], &[f64]),
        end: (&[f64], &[f64]),
        h: f64,
    ) -> Result<()> {
        let n = self.n;
        let (qj, qdj) = self.joints(meas)?;
        let (th, thd) = (Layout::new(n).theta(), Layout::new(n).theta_dot());
        let at_sample = self.model.torques(qj, qdj, &meas[th.clone()], &meas[thd], a)?;
        let g0 = self.model.plant().g0();
        let qdd = self.base.inverse_acceleration(qj, qdj, [a[0], a[1] - g0])?;
        let mut ahead = |tau: f64, (q, qd): (&[f64], &[f64])| -> Result<[f64; 2]> {
            let jq = [0, 1].map(|i| qj[i] + qdj[i] * tau + 0.5 * qdd[i] * tau * tau);
            let jqd = [0, 1].map(|i| qdj[i] + qdd[i] * tau);
            let f = self.model.chain_force(&q[th.clone()], &qd[th.clone()], a)?;
            self.model.torques_with_force(jq, jqd, a, f)
        };
        let mid = ahead(0.5 * h, mid)?;
        let end = ahead(h, end)?;
        self.tau = [0, 1].map(|i| (at_sample[i] + 4.0 * mid[i] + end[i]) / 6.0);
        Ok(())
    }

    /// The simulated whole robot's derivative of the plant state `y` (chain coordinates) under
    /// the held torque into `dy`. Returns the base acceleration it gives, a = (ẍ0, ÿ0 + g0).
    pub(crate) fn derivative(&mut self, y: &[f64], dy: &mut [f64]) -> Result<[f64; 2]> {
        let n = self.n;
        let np = Layout::new(n).plant_len();
        crate::validate::check_len("plant state", np, y.len())?;
        crate::validate::check_finite("plant state", y)?;
        let (q, qd) = self.joints(y)?;
        let (qdd, thdd) = forward_dynamics(&mut self.plant, q, qd, &y[2..n + 2], &y[n + 4..np], self.tau)?;
        let pdd = self.base.forward_acceleration(q, qd, qdd)?;
        dy[..n + 2].copy_from_slice(&y[n + 2..np]);
        dy[n + 2] = pdd[0];
        dy[n + 3] = pdd[1];
        dy[n + 4..np].copy_from_slice(&thdd);
        Ok([pdd[0], pdd[1] + self.plant.plant().g0()])
    }
}

/// Checks that a torque hold fits the rest of `p`'s perturbation: a sampled controller (the
/// torque is held over its period), no actuator lag (which filters a base acceleration the
/// torque-held arm does not take) and no pushes (whose reaction at the first passive joint
/// would act on the free arm, which the pushes' model leaves out).
pub(crate) fn check_fits(period: f64, lag: f64, pushes: usize) -> Result<()> {
    let bad = |field: &str, message: &str| -> Result<()> {
        Err(InputError::InvalidParameter {
            field: field.into(),
            message: message.into(),
        }
        .into())
    };
    if period <= 0.0 {
        return bad(
            "perturbation.period",
            "a torque hold holds the torque over the controller's period: give a sampling period > 0",
        );
    }
    if lag > 0.0 {
        return bad(
            "perturbation.lag",
            "an actuator lag filters the base acceleration, which a torque-held arm does not take: set lag = 0 with a torque hold",
        );
    }
    if pushes > 0 {
        return bad(
            "perturbation.pushes",
            "pushes are modelled on an arm whose motion the base acceleration prescribes: remove them with a torque hold",
        );
    }
    Ok(())
}
