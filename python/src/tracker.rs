//! `xynr.Tracker`: the on-board tracker (`generated::Tracker`, the C tracker's bit-for-bit twin)
//! of a scenario, stepped from Python with a simulator's joint state and returning the joint
//! torques of a torque-controlled arm; and xynr's own sampled run of the same scenario, to
//! compare a simulator's closed loop with.

use crate::convert::array;
use crate::errors::{guard, input, to_py};
use crate::scenario::Scenario;
use generated::{Arm, Arr, Fault, Masses, Module, PlanJet, TrackerOut};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use runtime::model::Layout;
use runtime::sim::{gains_from_poles, track_with, Perturbation, TorqueHold};
use self_cell::self_cell;

/// One shipped module's tracker behind a uniform face (the module's array types become slices).
trait OnBoard: Send + Sync {
    fn step_joints(&mut self, t: f64, x: &[f64], xd: &[f64], out: &mut TrackerOut) -> Result<(), Fault>;
}

impl<M: Module> OnBoard for generated::Tracker<'_, M>
where
    for<'a> generated::Tracker<'a, M>: Send + Sync,
{
    fn step_joints(&mut self, t: f64, x: &[f64], xd: &[f64], out: &mut TrackerOut) -> Result<(), Fault> {
        match (M::Q::from_ref(x), M::Q::from_ref(xd)) {
            (Some(x), Some(xd)) => generated::Tracker::step_joints(self, t, x, xd, out),
            _ => Err(Fault::NonFinite),
        }
    }
}

/// The tracker behind a uniform face, borrowing its plan's coefficient rows.
type Borrowing<'a> = Box<dyn OnBoard + 'a>;

self_cell!(
    /// The on-board tracker together with the plan's coefficient rows (x then y) it borrows: the
    /// rows live exactly as long as the tracker, and go with it.
    struct Owned {
        owner: [Vec<f64>; 2],
        #[covariant]
        dependent: Borrowing,
    }
);

/// What the tracker of module `M` is built from.
struct Parts<'a, 'p> {
    sc: &'a runtime::app::Scenario,
    plan: PlanJet<'p>,
    sigma: &'a [f64],
    gains: &'a [f64],
    period: f64,
    zeta0: &'a [f64],
    arm: Arm,
}

fn build<'p, M: Module>(p: &Parts<'_, 'p>) -> PyResult<Borrowing<'p>>
where
    for<'b> generated::Tracker<'b, M>: Send + Sync,
{
    let robot = &p.sc.robot;
    let bad = |what: &str| input(format!("tracker: {what} do not fit the n = {} module", M::N));
    let l = M::Links::from_ref(robot.l()).ok_or_else(|| bad("the joint spacings"))?;
    let params = M::params(l, &|i, j| robot.lambda(i, j), robot.g0());
    let links = robot.links();
    let of = |f: fn(&runtime::model::PassiveLink) -> f64| -> PyResult<M::Links> {
        let v: Vec<f64> = links.iter().map(f).collect();
        M::Links::from_ref(&v).copied().ok_or_else(|| bad("the links"))
    };
    let masses = Masses::<M> {
        m: of(|k| k.mass)?,
        d: of(|k| k.com)?,
        inertia: of(|k| k.inertia)?,
        spacing: *l,
        base_mass: [[0.0; 2]; 2],
    };
    let sigma = M::Links::from_ref(p.sigma).ok_or_else(|| bad("the branch signs"))?;
    let gains = M::StateJet::from_ref(p.gains).ok_or_else(|| bad("the gains"))?;
    let zeta0 = M::ZetaDot::from_ref(p.zeta0).ok_or_else(|| bad("the initial zeta"))?;
    let tracker = generated::Tracker::<M>::new(&params, p.plan, sigma, gains, p.period, zeta0)
        .and_then(|t| t.with_masses(&masses))
        .and_then(|t| t.with_arm(&p.arm))
        .map_err(|e| input(format!("tracker: {e}")))?;
    Ok(Box::new(tracker))
}

/// The on-board tracker of a scenario with the arm's masses, stepped every `period` seconds from
/// the measured joints x = (q1, q2, theta_1..theta_n) (the base joints and the absolute angles of
/// the passive links) and their rates; each step returns the joint torques (N m for R joints, N
/// for P joints) to hold until the next.
#[pyclass(module = "xynr")]
pub struct Tracker {
    inner: Owned,
    sc: runtime::app::Scenario,
    resolved: runtime::app::Resolved,
    period: f64,
    last: TrackerOut,
    faults: usize,
    last_fault: Option<String>,
}

#[pymethods]
impl Tracker {
    /// The tracker of `scenario` (planned as `xynr run` plans it; its `[track]` poles and
    /// start's zeta), stepped every `period` seconds.
    #[new]
    #[pyo3(signature = (scenario, period = 0.001))]
    fn new(py: Python<'_>, scenario: PyRef<'_, Scenario>, period: f64) -> PyResult<Tracker> {
        let sc = scenario.parts().0.clone();
        if !(period.is_finite() && period > 0.0) {
            return Err(input(format!(
                "period: must be a positive, finite number of seconds, got {period}"
            )));
        }
        let Some(arm) = sc.arm else {
            return Err(input(
                "the tracker's torques need the arm's masses: give robot.base.joint1.mass and robot.base.joint2.mass (with com and inertia for a revolute joint)",
            ));
        };
        let n = sc.robot.n();
        if !generated::SHIPPED.contains(&n) {
            return Err(input(format!(
                "n = {n} has no emitted module (shipped: {:?}); emit one with `cargo run -p codegen -- --n {n}` and reinstall",
                generated::SHIPPED
            )));
        }
        let base = *sc.base.two("the Tracker").map_err(to_py)?;
        let resolved = py.detach(|| guard(|| runtime::app::resolve(&sc).map_err(to_py)))?;
        let gains = gains_from_poles(&resolved.tracking.poles, 2 * n + 2).map_err(to_py)?;
        // the tracker owns a copy of the plan's rows, which its on-board tracker borrows
        let pj = resolved.plan.plan_jet();
        let len = pj.orders * (pj.degree + 1);
        let rows = [0, 1].map(|axis| pj.rows[axis][..len].to_vec());
        let inner = Owned::try_new(rows, |rows| {
            let parts = Parts {
                sc: &sc,
                plan: PlanJet {
                    rows: [&rows[0], &rows[1]],
                    ..pj
                },
                sigma: resolved.plan.sigma(),
                gains: &gains,
                period,
                zeta0: &sc.track_start[Layout::new(n).zeta()],
                arm: arm.on_board(&base),
            };
            let mut inner = None;
            macro_rules! pick {
                ($n:literal, $m:ident, $t:ty) => {
                    if n == $n {
                        inner = Some(build::<$t>(&parts)?);
                    }
                };
            }
            generated::for_each_module!(pick);
            inner.ok_or_else(|| input(format!("n = {n} has no emitted module")))
        })?;
        Ok(Tracker {
            inner,
            sc,
            resolved,
            period,
            last: TrackerOut::default(),
            faults: 0,
            last_fault: None,
        })
    }

    /// Number of passive links n.
    #[getter]
    fn n(&self) -> usize {
        self.sc.robot.n()
    }

    /// The plan's duration (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.resolved.plan.duration()
    }

    /// The sampling period (s).
    #[getter]
    fn period(&self) -> f64 {
        self.period
    }

    /// One sample at time `t` (s) with the measured joints `q` = (q1, q2, theta_1..theta_n) and
    /// rates `qd`: the joint torques (tau1, tau2) to hold until the next sample. On a fault (a
    /// singular or off-branch state, a non-finite value) the last good torques are returned
    /// again, `faults` counts it and `last_fault` says why.
    fn step(&mut self, t: f64, q: Vec<f64>, qd: Vec<f64>) -> PyResult<[f64; 2]> {
        let m = self.sc.robot.n() + 2;
        if q.len() != m || qd.len() != m {
            return Err(input(format!(
                "q and qd: expected {m} values each (q1, q2, theta_1..theta_n), got {} and {}",
                q.len(),
                qd.len()
            )));
        }
        let mut out = TrackerOut::default();
        let r = guard(|| {
            Ok(self
                .inner
                .with_dependent_mut(|_, t_| t_.step_joints(t, &q, &qd, &mut out)))
        })?;
        if let Err(f) = r {
            self.faults += 1;
            self.last_fault = Some(format!("t = {t}: {f}"));
        }
        self.last = out;
        Ok(out.tau)
    }

    /// The last step's command a = (xdd0, ydd0 + g0) (m/s^2).
    #[getter]
    fn command(&self) -> [f64; 2] {
        self.last.a
    }

    /// The last step's CP_ref - CP (m), CP_n from the measured joints by the tracker's model.
    #[getter]
    fn cp_error(&self) -> [f64; 2] {
        self.last.cp_error
    }

    /// The last step's chain force on the first passive joint (Eq. 3, N).
    #[getter]
    fn force(&self) -> [f64; 2] {
        self.last.force
    }

    /// How many steps faulted.
    #[getter]
    fn faults(&self) -> usize {
        self.faults
    }

    /// The last fault's time and reason, or None.
    #[getter]
    fn last_fault(&self) -> Option<String> {
        self.last_fault.clone()
    }

    /// The scenario's `[track]` start in the tracker's coordinates: (x, xd) with x = (q1, q2,
    /// theta_1..theta_n) from the base's inverse kinematics (its configured branch).
    fn start(&self) -> PyResult<(Vec<f64>, Vec<f64>)> {
        let n = self.sc.robot.n();
        let s = &self.sc.track_start;
        let base = self.sc.base.two("Tracker.start()").map_err(to_py)?;
        let q = base.inverse([s[0], s[1]]).map_err(to_py)?;
        let qd = base.inverse_velocity(q, [s[n + 2], s[n + 3]]).map_err(to_py)?;
        let x = q.iter().chain(&s[2..n + 2]).copied().collect();
        let xd = qd.iter().chain(&s[n + 4..2 * n + 4]).copied().collect();
        Ok((x, xd))
    }

    /// xynr's own sampled run of the scenario at this period: the same tracker rule, every
    /// passive hinge moved `hinge_offset` m along its link as in `WholeRobot.mjcf(hinge_offset)`,
    /// with what is held over each period: `hold = "acceleration"` holds the command a on xynr's
    /// plant (Eq. 10; `xynr robust`'s sampling criterion), `hold = "torque"` holds the tracker's
    /// joint torques on the whole robot, arm and chain (as a torque-controlled arm, and MuJoCo's
    /// motors, hold them). Returns {"t", "cp_error" (|CP_ref - CP|, m)} at every sample; raises
    /// SimulationError when the run stops.
    #[pyo3(signature = (hinge_offset = 0.0, hold = "acceleration"))]
    fn sampled_run<'py>(&self, py: Python<'py>, hinge_offset: f64, hold: &str) -> PyResult<Bound<'py, PyDict>> {
        if !hinge_offset.is_finite() {
            return Err(input(format!("hinge_offset: must be finite, got {hinge_offset}")));
        }
        let torque_hold = match hold {
            "acceleration" => None,
            // the constructor refused a scenario without the arm's masses
            "torque" => match self.sc.arm {
                Some(arm) => Some(TorqueHold {
                    base: *self.sc.base.two("Tracker.sampled_run").map_err(to_py)?,
                    arm,
                }),
                None => None,
            },
            other => {
                return Err(input(format!(
                    "hold: must be \"acceleration\" or \"torque\", got {other:?}"
                )))
            }
        };
        let robot = &self.sc.robot;
        let n = robot.n();
        let spacing: Vec<f64> = robot
            .l()
            .iter()
            .enumerate()
            .map(|(i, l)| if i + 1 < n { l + hinge_offset } else { *l })
            .collect();
        let p = Perturbation {
            period: self.period,
            plant: (hinge_offset != 0.0).then(|| (robot.links().to_vec(), spacing)),
            torque_hold,
            ..Perturbation::default()
        };
        let mut cfg = self.resolved.track_config(runtime::maps::Impl::Auto);
        cfg.dt = self.period;
        let (mut t, mut e) = (Vec::new(), Vec::new());
        py.detach(|| {
            guard(|| {
                track_with(robot, &self.resolved.plan, &self.sc.track_start, &cfg, Some(&p), |s| {
                    t.push(s.t);
                    e.push((s.cp_ref[0] - s.cp[0]).hypot(s.cp_ref[1] - s.cp[1]));
                    Ok(())
                })
                .map(|_| ())
                .map_err(to_py)
            })
        })?;
        let d = PyDict::new(py);
        let len = t.len();
        d.set_item("t", array(py, &[], &[len], t)?)?;
        d.set_item("cp_error", array(py, &[], &[len], e)?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Tracker(scenario={:?}, n={}, period={})",
            self.sc.name,
            self.sc.robot.n(),
            self.period
        )
    }
}
