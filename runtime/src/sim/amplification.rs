//! How far the exact closed loop strays from its plan after one unit in the last place of one
//! state component: the floor that rounding sets on every run, and how the poles move it.
//!
//! The closed loop makes the CP error e follow the designed linear dynamics (Eqs. 41–42 with the
//! gains of `track.poles`), so a perturbation δy of the extended state at time t₀ becomes the
//! error jet E = −J δy (J the Jacobian of the reverse map, state → CP jet) and then
//! e(t) = [exp(A(t − t₀)) E]₀. For a chain of n links J spans many orders of magnitude: its
//! order-j rows grow like the chain's frequencies to the power j. With poles slower than those
//! frequencies the dynamics amplify those high-order entries on their way to e: at n = 12 with 26
//! poles at −2, one ulp of one state component (2.2e-16 relative) is predicted to move CP_n by
//! 1.5e8 m, so no run in any finite precision can hold its plan. With poles at −20 the same ulp
//! moves it by 3e-12 m, and the f64 run stays within 1e-9 m (BENCHMARKS.md, "Large n").
//!
//! J comes from central differences of the generic reverse map at a relative step of 1e-6 of each
//! component's scale. The result is a linear estimate. It is not a bound: a run collects rounding
//! at every step, and its error is typically 10 to 100 times the one-ulp figure.

use crate::error::InputError;
use crate::error::{Result, XynrError};
use crate::maps::generic::Generic;
use crate::maps::{state_jet_len, FlatOutput};
use crate::model::robot::Robot;
use crate::model::state::Layout;
use crate::plan::planner::Plan;
use crate::sim::error_model::ErrorModel;
use crate::sim::gains::gains_from_poles;
use nalgebra::{DMatrix, DVector};
use std::sync::{Arc, OnceLock};

/// Times along the plan at which the nominal state is perturbed (both ends included).
const SAMPLE_TIMES: usize = 9;

/// A sample time with the nominal extended state there.
type TimedState = (f64, Vec<f64>);

/// Points of the response grid at least (over the horizon, below).
const RESPONSE_GRID: usize = 200;
/// Grid steps per time constant 1/|p| of the fastest pole: the transient peaks at (K−1)/|p|.
const STEPS_PER_TIME_CONSTANT: f64 = 4.0;
/// Central-difference step, relative to each component's scale along the plan.
const FD_STEP: f64 = 1e-6;

/// The largest predicted CP deviation from one ulp of one state component.
#[derive(Debug, Clone, PartialEq)]
pub struct Amplification {
    /// max over components, perturbation times and the response horizon of |e(t)| (m).
    pub deviation: f64,
    /// The component that gives it: `x0`, `y0`, `theta_i`, `xd0`, `yd0`, `thetad_i` or
    /// `zeta_n^(k)` (the CSV's x0 … th_i … dth_i … zeta_k), from [`component_name`].
    pub component: String,
    /// When that perturbation was applied (s).
    pub time: f64,
}

/// The name of extended-state component `i` for n links.
pub fn component_name(n: usize, i: usize) -> String {
    let lay = Layout::new(n);
    match i {
        0 => "x0".into(),
        1 => "y0".into(),
        _ if lay.theta().contains(&i) => format!("theta_{}", i - lay.theta().start + 1),
        _ if i == lay.base_velocity() => "xd0".into(),
        _ if i == lay.base_velocity() + 1 => "yd0".into(),
        _ if lay.theta_dot().contains(&i) => format!("thetad_{}", i - lay.theta_dot().start + 1),
        _ => format!("zeta_n^({})", i - lay.zeta().start),
    }
}

/// The linear response of the designed error dynamics to perturbations of the nominal state.
struct Probe {
    n: usize,
    k: usize,
    /// Grid points of the response: to the horizon, which is the plan duration or, when the
    /// error dynamics have died out before it, (K + 30)/|p|_min (t^(K−1) e^(pt) has fallen by
    /// 1e-8 from its peak there).
    points: usize,
    model: ErrorModel,
    /// The CP error at each grid time as a linear map of the initial error jet
    /// ([`ErrorModel::position_rows`]), computed at the first response.
    rows: Option<DMatrix<f64>>,
    /// The tracking law's gains w_0..w_{K−1} (u = CP_ref^(K) + Σ_j w_j (CP_ref^(j) − CP^(j))).
    gains: Vec<f64>,
    maps: Generic,
    plus: [Vec<f64>; 2],
    minus: [Vec<f64>; 2],
}

impl Probe {
    fn new(robot: &Robot, plan: &Plan, poles: &[f64]) -> Result<Self> {
        let n = robot.n();
        let k = state_jet_len(n);
        let gains = gains_from_poles(poles, k)?;
        let (slow, fast) = poles
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(s, f), p| (s.min(p.abs()), f.max(p.abs())));
        let horizon = plan.duration().min((k as f64 + 30.0) / slow);
        let h = (horizon / RESPONSE_GRID as f64).min(1.0 / (STEPS_PER_TIME_CONSTANT * fast));
        let points = ((horizon / h).ceil() as usize).clamp(RESPONSE_GRID, 100 * RESPONSE_GRID);
        let model = ErrorModel::new(&gains, h)?;
        let gains = gains.to_vec();
        Ok(Probe {
            n,
            k,
            points,
            model,
            rows: None,
            gains,
            maps: Generic::new(robot)?,
            plus: [vec![0.0; k], vec![0.0; k]],
            minus: [vec![0.0; k], vec![0.0; k]],
        })
    }

    /// The nominal extended state at t.
    fn nominal(&mut self, plan: &Plan, t: f64) -> Result<Vec<f64>> {
        let lay = Layout::new(self.n);
        let mut out = FlatOutput::new(self.n);
        plan.reference_at(&mut self.maps, t, &mut out)?;
        let mut y = vec![0.0; lay.extended_len()];
        y[lay.q()].copy_from_slice(&out.q);
        y[lay.qd()].copy_from_slice(&out.qd);
        y[lay.zeta()].copy_from_slice(&out.zeta[..2 * self.n]);
        Ok(y)
    }

    /// The nominal extended states at the sample times (with the times), and each component's
    /// scale: its largest magnitude along them.
    fn samples(&mut self, plan: &Plan) -> Result<(Vec<TimedState>, Vec<f64>)> {
        let states = (0..SAMPLE_TIMES)
            .map(|s| {
                let t = plan.duration() * s as f64 / (SAMPLE_TIMES - 1) as f64;
                self.nominal(plan, t).map(|y| (t, y))
            })
            .collect::<Result<Vec<_>>>()?;
        let scale = (0..Layout::new(self.n).extended_len())
            .map(|i| states.iter().fold(0.0f64, |m, (_, y)| m.max(y[i].abs())))
            .collect();
        Ok((states, scale))
    }

    /// max over the horizon of |e(t)| after component `i` of `y` moves by `size`; `scale`
    /// sets the central-difference step.
    fn response(&mut self, y: &[f64], i: usize, size: f64, scale: f64) -> Result<f64> {
        let jet = self.error_jet(y, i, size, scale)?;
        self.response_to(&jet, i)
    }

    /// max over the horizon of |e(t)| from the error jet `jet` of a perturbation of component `i`.
    fn response_to(&mut self, jet: &[Vec<f64>; 2], i: usize) -> Result<f64> {
        let rows = match self.rows.take() {
            Some(r) => r,
            None => self.model.position_rows(self.points).map_err(|_| self.overflow(i))?,
        };
        let (ex, ey) = (
            &rows * DVector::from_column_slice(&jet[0]),
            &rows * DVector::from_column_slice(&jet[1]),
        );
        self.rows = Some(rows);
        // row 0 is the perturbation's own CP error at t = 0, which counts too
        let mut worst = 0.0f64;
        for (x, y) in ex.iter().zip(ey.iter()) {
            let d = x.hypot(*y);
            if !d.is_finite() {
                return Err(self.overflow(i));
            }
            worst = worst.max(d);
        }
        Ok(worst)
    }

    /// The error of a response to component `i` that overflows.
    fn overflow(&self, i: usize) -> XynrError {
        InputError::InvalidParameter {
            field: "track.poles".into(),
            message: format!("the error dynamics overflow when following a perturbation of {}: the poles are too slow or too fast for this chain", component_name(self.n, i)),
        }.into()
    }

    /// The error jet E = −J δy (per axis, orders 0..K−1) when component `i` of `y` moves by
    /// `size`; `scale` sets the central-difference step.
    fn error_jet(&mut self, y: &[f64], i: usize, size: f64, scale: f64) -> Result<[Vec<f64>; 2]> {
        let unit = self.unit_error_jet(y, i, scale)?;
        Ok(unit.map(|e| e.iter().map(|v| v * size).collect()))
    }

    /// The error jet per unit perturbation of component `i` (the central difference with a
    /// step of FD_STEP · `scale`); [`Probe::error_jet`] scales it, after the same operations.
    fn unit_error_jet(&mut self, y: &[f64], i: usize, scale: f64) -> Result<[Vec<f64>; 2]> {
        let step = FD_STEP * scale;
        let mut yp = y.to_vec();
        yp[i] += step;
        let [px, py] = &mut self.plus;
        self.maps.state_to_flat_into(&yp, px, py)?;
        yp[i] = y[i] - step;
        let [mx, my] = &mut self.minus;
        self.maps.state_to_flat_into(&yp, mx, my)?;
        let (plus, minus, k) = (&self.plus, &self.minus, self.k);
        // e = CP_ref − CP: the reverse map's change with the opposite sign
        let jet = [0, 1].map(|a| {
            (0..k)
                .map(|j| -(plus[a][j] - minus[a][j]) / (2.0 * step))
                .collect::<Vec<f64>>()
        });
        Ok(jet)
    }
}

/// The rounding amplification of the closed loop with `poles` on `plan` (see the module text).
pub fn ulp_amplification(robot: &Robot, plan: &Plan, poles: &[f64]) -> Result<Amplification> {
    Sensitivity::new(robot, plan, poles)?.ulp_amplification(robot, plan, poles)
}

/// The part of [`ulp_amplification`] that does not depend on the poles: the nominal states at
/// the sample times and the error jet of a unit perturbation of each component there (two
/// reverse maps each, most of the probe's time at large n: 2·9·164 of them at n = 40). Built
/// once, it gives the floor for any number of pole sets (`xynr check` asks for four,
/// `track.poles = "auto"` for a dozen) at the cost of the linear responses alone.
#[derive(Debug)]
pub(crate) struct Sensitivity {
    n: usize,
    states: Vec<TimedState>,
    scale: Vec<f64>,
    /// Per sample time and component: the unit error jet, or None for a component that is
    /// zero along the whole plan (it has no rounding of its own to carry).
    unit: Vec<Vec<Option<[Vec<f64>; 2]>>>,
}

impl Sensitivity {
    /// The sensitivities of `plan`; `poles` only sizes the probe that computes them.
    pub(crate) fn new(robot: &Robot, plan: &Plan, poles: &[f64]) -> Result<Sensitivity> {
        let mut probe = Probe::new(robot, plan, poles)?;
        let (states, scale) = probe.samples(plan)?;
        let unit = states
            .iter()
            .map(|(_, y)| {
                scale
                    .iter()
                    .enumerate()
                    .map(|(i, &s)| {
                        if s == 0.0 {
                            Ok(None)
                        } else {
                            probe.unit_error_jet(y, i, s).map(Some)
                        }
                    })
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Sensitivity {
            n: robot.n(),
            states,
            scale,
            unit,
        })
    }

    /// [`ulp_amplification`] with `poles`, from the stored jets.
    pub(crate) fn ulp_amplification(&self, robot: &Robot, plan: &Plan, poles: &[f64]) -> Result<Amplification> {
        let mut probe = Probe::new(robot, plan, poles)?;
        let mut best = Amplification {
            deviation: 0.0,
            component: component_name(self.n, 0),
            time: 0.0,
        };
        for ((t0, _), unit) in self.states.iter().zip(&self.unit) {
            for (i, (jet, &s)) in unit.iter().zip(&self.scale).enumerate() {
                let Some(jet) = jet else { continue };
                // one ulp: f64::EPSILON relative to the component's scale
                let size = f64::EPSILON * s;
                let scaled = [0, 1].map(|a| jet[a].iter().map(|v| v * size).collect());
                let d = probe.response_to(&scaled, i)?;
                if d > best.deviation {
                    best = Amplification {
                        deviation: d,
                        component: component_name(self.n, i),
                        time: *t0,
                    };
                }
            }
        }
        Ok(best)
    }
}

/// A plan's [`Sensitivity`], built by the first caller that needs it and then shared: resolve's
/// tracking stage holds one, so `track.poles = "auto"`, `sim.cp_tol = "auto"`, `xynr run`'s
/// floor check and `xynr check`'s report use one set of error jets per command. It belongs to
/// the plan it was resolved with. A failure is kept as its message, which is all its users show.
#[derive(Clone, Default)]
pub(crate) struct SharedSensitivity(Arc<OnceLock<std::result::Result<Sensitivity, String>>>);

impl SharedSensitivity {
    /// The sensitivities of `plan`, built now with a probe sized by `poles` unless they were
    /// built before (the jets do not depend on the poles).
    pub(crate) fn get(&self, robot: &Robot, plan: &Plan, poles: &[f64]) -> std::result::Result<&Sensitivity, &str> {
        self.0
            .get_or_init(|| Sensitivity::new(robot, plan, poles).map_err(|e| e.to_string()))
            .as_ref()
            .map_err(String::as_str)
    }
}

/// A cache of what the plan determines: it takes no part in comparing resolved settings.
impl PartialEq for SharedSensitivity {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for SharedSensitivity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let state = match self.0.get() {
            None => "not built",
            Some(Ok(_)) => "built",
            Some(Err(_)) => "failed",
        };
        write!(f, "SharedSensitivity({state})")
    }
}

/// What one ulp of one state component does to the command u of the tracking law.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct UNoise {
    /// max over components, sample times and both axes of |δu| = |Σ_j w_j E_j| (m/s^(2n+2)),
    /// with E = −J δy the error jet of one ulp δy: u's rounding noise, to first order.
    pub noise: f64,
    /// The largest |ζ_n^(2n−1)| along the plan: the controller state whose rate is u, so the
    /// one whose integration error a noisy u drives.
    pub rate_scale: f64,
}

impl Sensitivity {
    /// u's predicted rounding noise with `poles` on the plan (see [`UNoise`]): the same
    /// Jacobian as [`ulp_amplification`], through the gains instead of the error dynamics.
    pub(crate) fn u_noise(&self, robot: &Robot, plan: &Plan, poles: &[f64]) -> Result<UNoise> {
        let gains = Probe::new(robot, plan, poles)?.gains;
        let last = Layout::new(self.n).zeta().end - 1;
        let mut noise = 0.0f64;
        for unit in &self.unit {
            for (jet, &s) in unit.iter().zip(&self.scale) {
                let Some(jet) = jet else { continue };
                // one ulp of the component, as in the floor
                let size = f64::EPSILON * s;
                for e in jet {
                    let du: f64 = gains.iter().zip(e).map(|(w, e)| w * (e * size)).sum();
                    noise = noise.max(du.abs());
                }
            }
        }
        Ok(UNoise {
            noise,
            rate_scale: self.scale[last],
        })
    }
}

/// For each extended-state component: the largest predicted CP deviation (m) per unit
/// perturbation of it, over the sample times along the plan.
pub(crate) fn sensitivities(robot: &Robot, plan: &Plan, poles: &[f64]) -> Result<Vec<f64>> {
    let mut probe = Probe::new(robot, plan, poles)?;
    let (states, scale) = probe.samples(plan)?;
    // a floor for the difference step of components that are (nearly) zero along the plan
    let scale: Vec<f64> = scale.iter().map(|s| s.max(1e-3)).collect();
    let len = scale.len();
    let mut out = vec![0.0f64; len];
    for (_, y) in &states {
        for i in 0..len {
            let size = FD_STEP * scale[i];
            out[i] = out[i].max(probe.response(y, i, size, scale[i])? / size);
        }
    }
    Ok(out)
}

/// The predicted max |CP error| (over the horizon of [`ulp_amplification`]) when the closed loop starts on the plan
/// except for component `i` of the extended state, moved by `size`: the linear model that
/// [`ulp_amplification`] evaluates, exposed so that tests can hold it against a simulation.
pub fn start_response(robot: &Robot, plan: &Plan, poles: &[f64], i: usize, size: f64) -> Result<f64> {
    let mut probe = Probe::new(robot, plan, poles)?;
    let y = probe.nominal(plan, 0.0)?;
    let scale = y[i].abs().max(size.abs());
    probe.response(&y, i, size, scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn component_names_follow_the_extended_state_layout() {
        let names: Vec<String> = (0..Layout::new(2).extended_len())
            .map(|i| component_name(2, i))
            .collect();
        assert_eq!(
            names,
            [
                "x0",
                "y0",
                "theta_1",
                "theta_2",
                "xd0",
                "yd0",
                "thetad_1",
                "thetad_2",
                "zeta_n^(0)",
                "zeta_n^(1)",
                "zeta_n^(2)",
                "zeta_n^(3)"
            ]
        );
    }
}
