//! `xynr.Robot`: the passive chain and its maps (flat map, reverse map, controller) on numpy
//! arrays, through the generated module where one is shipped and the generic code otherwise.

use crate::convert::{dict, Batch, Column};
use crate::errors::{guard, input, internal, to_py};
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use runtime::maps::{flat_jet_len, state_jet_len, state_len, ControlOutput, FlatOutput};
use runtime::maps::{select, FlatMaps, Impl};
use std::sync::Mutex;

/// Parses the `impl` argument: "auto" (generated where shipped), "generated" or "generic".
pub fn parse_impl(s: &str) -> PyResult<Impl> {
    match s {
        "auto" => Ok(Impl::Auto),
        "generated" => Ok(Impl::Generated),
        "generic" => Ok(Impl::Generic),
        other => Err(input(format!(
            "impl: must be \"auto\", \"generated\" or \"generic\", got \"{other}\""
        ))),
    }
}

/// One passive link from a dict with the keys of a scenario's `[[robot.passive]]`: `mass`, `com`,
/// `inertia` and optionally `length`, or the shorthand `rod` (a uniform rod, `mass` 1 by default).
/// The dict is only read here; the link is built and checked by the scenario file's own
/// constructor ([`runtime::model::LinkSpec`]), so both refuse the same links with the same message.
fn link(k: usize, d: &Bound<'_, PyDict>) -> PyResult<runtime::PassiveLink> {
    let field = |name: &str| format!("links[{k}].{name}");
    for key in d.keys() {
        let key: String = key.extract()?;
        if !["mass", "com", "inertia", "length", "rod"].contains(&key.as_str()) {
            return Err(input(format!(
                "{}: unknown key; a link has mass, com, inertia and length, or rod (and mass)",
                field(&key)
            )));
        }
    }
    let get = |name: &str| -> PyResult<Option<f64>> {
        match d.get_item(name)? {
            None => Ok(None),
            Some(v) => v
                .extract::<f64>()
                .map(Some)
                .map_err(|_| input(format!("{}: must be a number", field(name)))),
        }
    };
    let spec = runtime::model::LinkSpec {
        mass: get("mass")?,
        com: get("com")?,
        inertia: get("inertia")?,
        length: get("length")?,
        rod: get("rod")?,
    };
    spec.link(k).map_err(to_py)
}

/// A validated XYnR passive chain with its flat maps.
#[pyclass(module = "xynr")]
pub struct Robot {
    pub robot: runtime::Robot,
    maps: Mutex<Box<dyn FlatMaps>>,
}

impl Robot {
    pub fn build(robot: runtime::Robot, which: Impl) -> PyResult<Robot> {
        let maps = select(&robot, which).map_err(to_py)?;
        Ok(Robot {
            robot,
            maps: Mutex::new(maps),
        })
    }

    /// Runs `f` on the maps, point by point, with the GIL released and panics caught.
    fn with_maps<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut dyn FlatMaps) -> PyResult<T> + Send,
    ) -> PyResult<T> {
        let mut maps = self
            .maps
            .lock()
            .map_err(|_| internal("Robot: its maps were poisoned by an earlier panic"))?;
        let maps: &mut dyn FlatMaps = maps.as_mut();
        py.detach(|| guard(|| f(maps)))
    }
}

#[pymethods]
impl Robot {
    /// Robot(links, gravity=0.0, impl="auto")
    ///
    /// `links`: one dict per passive link, joint to tip, with `mass` (kg), `com` (joint to
    /// centre of mass, m), `inertia` (about the centre of mass, kg m^2) and optionally `length`
    /// (joint spacing, checked against the centre-of-percussion hinge), or `rod` = L for a
    /// uniform rod. `gravity`: g0 in the plane of motion (m/s^2). `impl`: "auto" (the generated
    /// module where one is shipped, n = 1..6), "generated" or "generic".
    #[new]
    #[pyo3(signature = (links, gravity = 0.0, r#impl = "auto"))]
    fn new(links: &Bound<'_, PyList>, gravity: f64, r#impl: &str) -> PyResult<Robot> {
        let which = parse_impl(r#impl)?;
        let mut v = Vec::with_capacity(links.len());
        for (k, d) in links.iter().enumerate() {
            let d = d
                .cast::<PyDict>()
                .map_err(|_| input(format!("links[{k}]: must be a dict such as {{\"rod\": 1.0}}")))?;
            v.push(link(k, d)?);
        }
        Robot::build(runtime::Robot::new(v, gravity).map_err(to_py)?, which)
    }

    /// The paper's robot (Section 7): two uniform 1 m rods of 1 kg, with gravity `gravity`.
    #[staticmethod]
    #[pyo3(signature = (gravity = 0.0, r#impl = "auto"))]
    fn paper(gravity: f64, r#impl: &str) -> PyResult<Robot> {
        Robot::build(runtime::Robot::paper(gravity), parse_impl(r#impl)?)
    }

    /// Number of passive links n.
    #[getter]
    fn n(&self) -> usize {
        self.robot.n()
    }

    /// Gravity g0 in the plane of motion (m/s^2).
    #[getter]
    fn gravity(&self) -> f64 {
        self.robot.g0()
    }

    /// "generated" or "generic": which implementation the maps run.
    #[getter]
    #[pyo3(name = "impl")]
    fn implementation(&self) -> PyResult<&'static str> {
        Ok(self
            .maps
            .lock()
            .map_err(|_| internal("Robot: its maps were poisoned by an earlier panic"))?
            .kind())
    }

    /// l_1..l_n: the joint spacings; l_n is the last link's centre-of-percussion distance (m).
    #[getter]
    fn l<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.robot.l().to_vec())
    }

    /// The n x n matrix lambda_ij (Eq. 12-13): lambda_ij for i < j, l_i on the diagonal, l_j below.
    #[getter]
    fn lam<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.robot.n();
        let v: Vec<f64> = (0..n * n).map(|k| self.robot.lambda(k / n, k % n)).collect();
        crate::convert::array(py, &[], &[n, n], v)
    }

    /// The links as dicts (mass, com, inertia, length).
    #[getter]
    fn links<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.robot
            .links()
            .iter()
            .zip(self.robot.l())
            .map(|(k, &l)| {
                let d = PyDict::new(py);
                d.set_item("mass", k.mass)?;
                d.set_item("com", k.com)?;
                d.set_item("inertia", k.inertia)?;
                d.set_item("length", l)?;
                Ok(d)
            })
            .collect()
    }

    /// The flat map: CP_n jets → states, controller states and LRAP accelerations.
    ///
    /// `jet` has shape (..., 2, 2n+3): x then y, derivatives of orders 0..2n+2 (plain
    /// derivatives, not Taylor coefficients); any leading shape is mapped point by point.
    /// `sigma` (n values of ±1) picks the branch sign of each zeta_i^(0); default all +1.
    /// Returns a dict of arrays with the jet's leading shape: `state` (4n+4: q, qdot,
    /// zeta_n^(0..2n-1)), `q` and `qd` (n+2: x0, y0, theta_1..n), `a` (2: the base acceleration
    /// plus gravity), `base_acc`, `frame_acc` (2), `thdd` (n), `zeta` and `xi` (2n+1) and `lrap`
    /// (n: zeta_1^(0)..zeta_n^(0)).
    #[pyo3(signature = (jet, sigma = None))]
    fn flat_map<'py>(
        &self,
        py: Python<'py>,
        jet: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        sigma: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.robot.n();
        let k = flat_jet_len(n);
        let b = Batch::read(jet, &[2, k], "jet", "x then y, derivatives 0..2n+2")?;
        let sigma = sigma.unwrap_or_else(|| vec![1.0; n]);
        let rows = b.rows();
        let cols = self.with_maps(py, |maps| {
            let mut c = [
                Column::new("state", &[state_len(n)], rows),
                Column::new("q", &[n + 2], rows),
                Column::new("qd", &[n + 2], rows),
                Column::new("a", &[2], rows),
                Column::new("base_acc", &[2], rows),
                Column::new("frame_acc", &[2], rows),
                Column::new("thdd", &[n], rows),
                Column::new("zeta", &[2 * n + 1], rows),
                Column::new("xi", &[2 * n + 1], rows),
                Column::new("lrap", &[n], rows),
            ];
            let mut out = FlatOutput::new(n);
            for i in 0..rows {
                let r = b.row(i);
                maps.flat_map_into(&sigma, &r[..k], &r[k..], &mut out).map_err(to_py)?;
                c[0].data.extend(out.ext_state());
                c[1].data.extend(&out.q);
                c[2].data.extend(&out.qd);
                c[3].data.extend(out.a);
                c[4].data.extend(out.base_acc);
                c[5].data.extend(out.frame_acc);
                c[6].data.extend(&out.thdd);
                c[7].data.extend(&out.zeta);
                c[8].data.extend(&out.xi);
                c[9].data.extend(&out.lrap);
            }
            Ok(c)
        })?;
        dict(py, &b.lead, cols.into())
    }

    /// The reverse map: extended states (..., 4n+4) → CP_n jets (..., 2, 2n+2), x then y,
    /// derivatives of orders 0..2n+1.
    fn state_to_flat<'py>(
        &self,
        py: Python<'py>,
        state: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.robot.n();
        let k = state_jet_len(n);
        let b = Batch::read(
            state,
            &[state_len(n)],
            "state",
            "x0, y0, theta_1..n, their rates, zeta_n^(0..2n-1)",
        )?;
        let rows = b.rows();
        let data = self.with_maps(py, |maps| {
            let mut data = Vec::with_capacity(rows * 2 * k);
            let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
            for i in 0..rows {
                maps.state_to_flat_into(b.row(i), &mut cx, &mut cy).map_err(to_py)?;
                data.extend(&cx);
                data.extend(&cy);
            }
            Ok(data)
        })?;
        crate::convert::array(py, &b.lead, &[2, k], data)
    }

    /// One controller step (Eq. 33) per point: extended states (..., 4n+4) and new inputs
    /// u (..., 2) (the commanded CP_n derivative of order 2n+2) → a dict with `a` (..., 2, the
    /// base acceleration plus gravity to apply), `frame_acc` (..., 2) and `zeta_dot` (..., 2n).
    fn controller<'py>(
        &self,
        py: Python<'py>,
        state: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        u: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.robot.n();
        let s = Batch::read(
            state,
            &[state_len(n)],
            "state",
            "x0, y0, theta_1..n, their rates, zeta_n^(0..2n-1)",
        )?;
        let u = Batch::read(u, &[2], "u", "the commanded CP_n derivative of order 2n+2, x then y")?;
        if s.lead != u.lead {
            return Err(input(format!(
                "u: its leading shape {:?} must match state's {:?} (one input per state)",
                u.lead, s.lead
            )));
        }
        let rows = s.rows();
        let cols = self.with_maps(py, |maps| {
            let mut c = [
                Column::new("a", &[2], rows),
                Column::new("frame_acc", &[2], rows),
                Column::new("zeta_dot", &[2 * n], rows),
            ];
            let mut out = ControlOutput::new(n);
            for i in 0..rows {
                let ui = u.row(i);
                maps.controller_into(s.row(i), [ui[0], ui[1]], &mut out)
                    .map_err(to_py)?;
                c[0].data.extend(out.a);
                c[1].data.extend(out.frame_acc);
                c[2].data.extend(&out.zeta_dot);
            }
            Ok(c)
        })?;
        dict(py, &s.lead, cols.into())
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(n={}, gravity={}, l={:?})",
            self.robot.n(),
            self.robot.g0(),
            self.robot.l()
        )
    }
}
