//! `xynr.Robust`: the robustness sweep of `xynr robust` (model errors, noise, delays, pulses):
//! its trial table as numpy arrays and each criterion's score.

use crate::errors::{guard, to_py};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use runtime::app::robust as rb;
use runtime::app::Scenario;

/// The sweep's outcome.
#[pyclass(module = "xynr", frozen)]
pub struct Robust {
    outcomes: Vec<rb::Outcome>,
    scores: Vec<rb::Score>,
    /// The CSV text, byte for byte what `xynr robust` writes as NAME-robust.csv.
    #[pyo3(get)]
    csv: String,
}

/// Runs the sweep on `threads` threads (0: one per core) with the GIL released. The outcomes
/// do not depend on the thread count.
pub fn robust(py: Python<'_>, sc: &Scenario, quick: bool, seed: u64, threads: usize) -> PyResult<Robust> {
    py.detach(|| {
        guard(|| {
            let spec = rb::Spec::for_table(sc.robust.as_ref(), quick);
            let resolved = rb::prepare(sc).map_err(to_py)?;
            let trials = rb::trials(sc, &spec, seed);
            let outcomes = rb::sweep(&resolved, &spec, &trials, threads, &|| {}).map_err(to_py)?;
            let scores = rb::scores(&outcomes);
            let csv = rb::csv(&outcomes);
            Ok(Robust { outcomes, scores, csv })
        })
    })
}

#[pymethods]
impl Robust {
    /// One row per trial: {column: array}; `criterion`, `parameter` and `stop_reason` are str
    /// arrays, `value`, `final_error` and `max_error` float64, `repetition` int64, `success` bool.
    #[getter]
    fn trials<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let np = py.import("numpy")?;
        let strings = |f: &dyn Fn(&rb::Outcome) -> String| -> PyResult<Bound<'py, PyAny>> {
            np.call_method1("asarray", (self.outcomes.iter().map(f).collect::<Vec<String>>(),))
        };
        let floats = |f: &dyn Fn(&rb::Outcome) -> f64| PyArray1::from_vec(py, self.outcomes.iter().map(f).collect());
        let d = PyDict::new(py);
        d.set_item("criterion", strings(&|o| o.trial.criterion.name().to_string())?)?;
        d.set_item("parameter", strings(&|o| o.trial.parameter.to_string())?)?;
        d.set_item("value", floats(&|o| o.trial.value))?;
        d.set_item(
            "repetition",
            PyArray1::from_vec(py, self.outcomes.iter().map(|o| o.trial.repetition as i64).collect()),
        )?;
        d.set_item(
            "success",
            PyArray1::from_vec(py, self.outcomes.iter().map(|o| o.success).collect()),
        )?;
        d.set_item("final_error", floats(&|o| o.final_error))?;
        d.set_item("max_error", floats(&|o| o.max_error))?;
        d.set_item("stop_reason", strings(&|o| o.stop_reason().to_string())?)?;
        Ok(d)
    }

    /// Per criterion: dict with criterion, score (the fraction of its values that succeed),
    /// trials and values.
    #[getter]
    fn scores<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.scores
            .iter()
            .map(|s| {
                let d = PyDict::new(py);
                d.set_item("criterion", s.criterion.name())?;
                d.set_item("score", s.score)?;
                d.set_item("trials", s.trials)?;
                d.set_item("values", s.values)?;
                Ok(d)
            })
            .collect()
    }

    /// The overall score: the mean of the criteria's scores.
    #[getter]
    fn overall(&self) -> f64 {
        rb::overall(&self.scores)
    }

    fn __len__(&self) -> usize {
        self.outcomes.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Robust(trials={}, overall={:.3})",
            self.outcomes.len(),
            rb::overall(&self.scores)
        )
    }
}
