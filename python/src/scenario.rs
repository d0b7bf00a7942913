//! `xynr.Scenario`: a validated scenario file (TOML), with field overrides from Python and the
//! four things the CLI does with one: check, plan, run and the robustness sweep.

use crate::check::{check, Check};
use crate::errors::{guard, input, to_py};
use crate::overrides;
use crate::plan::Plan;
use crate::robot::{parse_impl, Robot};
use crate::robust::{robust, Robust};
use crate::run::{run, Run};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use runtime::maps::Impl;

/// A scenario: robot, plan, tracking and simulation settings, every field validated.
#[pyclass(module = "xynr", frozen)]
pub struct Scenario {
    sc: runtime::app::Scenario,
    /// The file name errors are reported under.
    file: String,
}

/// Parses (and, with duration = "shortest", searches) with the GIL released.
fn parse(py: Python<'_>, file: String, text: String) -> PyResult<Scenario> {
    py.detach(|| {
        guard(|| {
            let sc = runtime::app::Scenario::parse(&file, &text).map_err(to_py)?;
            Ok(Scenario { sc, file })
        })
    })
}

impl Scenario {
    /// The parsed scenario and the file name its errors name (for `xynr.sweep`).
    pub(crate) fn parts(&self) -> (&runtime::app::Scenario, &str) {
        (&self.sc, &self.file)
    }
}

#[pymethods]
impl Scenario {
    /// Reads and validates a scenario file (the format `xynr run` reads; see the README).
    #[staticmethod]
    fn from_file(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Scenario> {
        let file = path.display().to_string();
        py.detach(|| {
            guard(|| {
                let sc = runtime::Scenario::from_file(&path).map_err(to_py)?;
                Ok(Scenario { sc, file })
            })
        })
    }

    /// Validates a scenario given as TOML text; `name` is what error messages call it.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml(py: Python<'_>, text: String, name: &str) -> PyResult<Scenario> {
        parse(py, name.to_string(), text)
    }

    /// A copy with some fields replaced, validated afresh.
    ///
    /// Keys are dotted paths of the TOML file (`{"plan.duration": 8.0, "sim.dt": 0.01}`), or a
    /// field's last name when only one field has it (`duration=8.0`, `poles=[-3.0]`); in keyword
    /// arguments `__` stands for the dot (`sim__dt=0.01`). Values are numbers, strings, bools,
    /// lists (or numpy arrays) and dicts (tables); None removes the field.
    #[pyo3(signature = (overrides = None, **kwargs))]
    fn replace(
        &self,
        py: Python<'_>,
        overrides: Option<&Bound<'_, PyDict>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Scenario> {
        let mut table: toml::Table = self
            .sc
            .source
            .parse()
            .map_err(|e| input(format!("{}: {e}", self.file)))?;
        for d in [overrides, kwargs].into_iter().flatten() {
            for (k, v) in d.iter() {
                let k: String = k
                    .extract()
                    .map_err(|_| input("replace: keys must be strings (dotted TOML paths)"))?;
                let path = overrides::resolve(&table, &k)?;
                overrides::set(&mut table, &path, &v)?;
            }
        }
        let text = toml::to_string(&table).map_err(|e| input(format!("{}: {e}", self.file)))?;
        parse(py, self.file.clone(), text)
    }

    /// The scenario as TOML text (the file's, or the rewritten text after `replace`).
    fn to_toml(&self) -> String {
        self.sc.source.clone()
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.sc.name
    }

    /// Number of passive links n.
    #[getter]
    fn n(&self) -> usize {
        self.sc.n()
    }

    /// The plan's duration T (s) as the file gives it; None for duration = "shortest" (then
    /// `check().duration` is the one the search finds).
    #[getter]
    fn duration(&self) -> Option<f64> {
        match self.sc.duration {
            runtime::app::PlanDuration::Seconds(s) => Some(s),
            _ => None,
        }
    }

    /// The closed loop's poles as the file gives them; None for track.poles = "auto" (the
    /// default; then `check().poles` are the ones chosen for the plan).
    #[getter]
    fn poles(&self) -> Option<Vec<f64>> {
        self.sc.poles.given().map(<[f64]>::to_vec)
    }

    /// The output grid (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.sc.dt
    }

    /// True when the closed loop starts on the plan.
    #[getter]
    fn on_path(&self) -> bool {
        self.sc.on_path
    }

    /// The robot (its maps use the generated module where one is shipped).
    #[getter]
    fn robot(&self) -> PyResult<Robot> {
        Robot::build(self.sc.robot.clone(), Impl::Auto)
    }

    /// The plan's feasibility, its margins and the closed loop's rounding floor (`xynr check`).
    fn check(&self, py: Python<'_>) -> PyResult<Check> {
        check(py, &self.sc)
    }

    /// Plans the motion (through the via points, every [plan.limits] bound checked);
    /// raises SingularityError or LimitError when the plan is infeasible.
    fn plan(&self, py: Python<'_>) -> PyResult<Plan> {
        let r = py.detach(|| guard(|| runtime::app::resolve(&self.sc).map_err(to_py)))?;
        Ok(Plan {
            plan: r.plan,
            robot: self.sc.robot.clone(),
            base: *self.sc.base.two("Scenario.plan()").map_err(to_py)?,
            arm: self.sc.arm,
        })
    }

    /// Runs the closed loop on the independent plant (`xynr run`), with the GIL released.
    /// `impl`: "auto" (generated where shipped), "generated" or "generic". A run that stops early
    /// returns with status "stopped"; an infeasible plan or bad data raises.
    #[pyo3(signature = (r#impl = "auto"))]
    fn run(&self, py: Python<'_>, r#impl: &str) -> PyResult<Run> {
        run(py, &self.sc, parse_impl(r#impl)?)
    }

    /// The robustness sweep (`xynr robust`): `quick` the short sweep, `seed` the random seed,
    /// `threads` the worker threads (0: one per core; the result does not depend on it).
    #[pyo3(signature = (quick = true, seed = 1, threads = 0))]
    fn robust(&self, py: Python<'_>, quick: bool, seed: u64, threads: usize) -> PyResult<Robust> {
        robust(py, &self.sc, quick, seed, threads)
    }

    /// Pickles by the TOML text and the file name (executors send scenarios to other processes).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let me = slf.get();
        let make = slf.get_type().getattr("from_toml")?;
        Ok((make, (me.sc.source.clone(), me.file.clone())))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, n={}, duration={:?})",
            self.sc.name,
            self.sc.n(),
            self.duration()
        )
    }
}
