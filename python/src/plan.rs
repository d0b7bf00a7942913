//! `xynr.Plan`: a scenario's rest-to-rest plan, sampled on numpy time grids (the CP_n jet and
//! its flat map: the nominal state, base acceleration, controller states, LRAP accelerations and
//! the force on the first passive joint and the joint torques).

use crate::convert::{array, dict, Column};
use crate::errors::{guard, to_py};
use numpy::{AllowTypeChange, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use runtime::maps::{flat_jet_len, FlatOutput};
use runtime::maps::{select, Impl};
use runtime::model::ChainPlant;
use runtime::model::Layout;
use runtime::model::{ArmDynamics, CartesianForce};

/// A feasible plan of CP_n from the start to the goal (Bernstein polynomial in t/T).
#[pyclass(module = "xynr", frozen)]
pub struct Plan {
    pub plan: runtime::plan::Plan,
    pub robot: runtime::Robot,
    /// The base and the arm's inertia, for the joint torques.
    pub base: runtime::model::Base,
    pub arm: Option<runtime::model::ArmInertia>,
}

#[pymethods]
impl Plan {
    /// The duration T (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.plan.duration()
    }

    /// Number of passive links n.
    #[getter]
    fn n(&self) -> usize {
        self.plan.n()
    }

    /// The polynomial's degree in t/T.
    #[getter]
    fn degree(&self) -> usize {
        self.plan.degree()
    }

    /// Branch signs of zeta_i^(0), taken from the start state.
    #[getter]
    fn sigma(&self) -> Vec<f64> {
        self.plan.sigma().to_vec()
    }

    /// Samples the plan at the times `t` (a number or an array of any shape, s; clamped to
    /// [0, T]). Returns a dict of arrays with t's shape in front: `t`, `cp` (2, 2n+3: the CP_n
    /// jet, x then y, derivatives 0..2n+2), `q` and `qd` (n+2: x0, y0, theta_1..n), `a` (2: the
    /// base acceleration plus gravity), `zeta` (2n+1: zeta_n^(0..2n)), `lrap` (n:
    /// zeta_1^(0)..zeta_n^(0)), `force` (2: the force on the first passive joint, N) and `tau`
    /// (2: the joint torques of the whole robot, N m for R joints and N for P joints; the
    /// joints follow the base's inverse kinematics continuously in the order of the times).
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let lead = t.shape().to_vec();
        let times: Vec<f64> = t.as_array().iter().copied().collect();
        if let Some(bad) = times.iter().position(|v| !v.is_finite()) {
            return Err(crate::errors::input(format!(
                "t[{bad}] is not finite ({}); every time must be a finite number",
                times[bad]
            )));
        }
        let n = self.plan.n();
        let k = flat_jet_len(n);
        let rows = times.len();
        let cols = py.detach(|| {
            guard(|| {
                let mut maps = select(&self.robot, Impl::Auto).map_err(to_py)?;
                let mut force = CartesianForce::new(ChainPlant::from_robot(&self.robot), None).map_err(to_py)?;
                let mut dynamics =
                    ArmDynamics::new(self.base, self.arm, ChainPlant::from_robot(&self.robot)).map_err(to_py)?;
                let mut joints: Option<[f64; 2]> = None;
                let layout = Layout::new(n);
                let mut c = [
                    Column::new("cp", &[2, k], rows),
                    Column::new("q", &[n + 2], rows),
                    Column::new("qd", &[n + 2], rows),
                    Column::new("a", &[2], rows),
                    Column::new("zeta", &[2 * n + 1], rows),
                    Column::new("lrap", &[n], rows),
                    Column::new("force", &[2], rows),
                    Column::new("tau", &[2], rows),
                ];
                let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
                let mut out = FlatOutput::new(n);
                for &ti in &times {
                    self.plan.jet_at(ti, &mut cx, &mut cy);
                    maps.flat_map_into(self.plan.sigma(), &cx, &cy, &mut out)
                        .map_err(to_py)?;
                    let f = force
                        .force(&out.q[layout.theta()], &out.qd[layout.theta()], out.a)
                        .map_err(to_py)?;
                    c[0].data.extend(&cx);
                    c[0].data.extend(&cy);
                    c[1].data.extend(&out.q);
                    c[2].data.extend(&out.qd);
                    c[3].data.extend(out.a);
                    c[4].data.extend(&out.zeta);
                    c[5].data.extend(&out.lrap);
                    c[6].data.extend(f);
                    let (q, tau) = dynamics.torques_at(&out.q, &out.qd, out.a, joints).map_err(to_py)?;
                    joints = Some(q);
                    c[7].data.extend(tau);
                }
                Ok(c)
            })
        })?;
        let d = dict(py, &lead, cols.into())?;
        d.set_item("t", array(py, &lead, &[], times)?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan(n={}, duration={}, degree={})",
            self.plan.n(),
            self.plan.duration(),
            self.plan.degree()
        )
    }
}
