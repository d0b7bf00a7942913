//! `xynr.Run`: a finished (or stopped) closed-loop run: the CSV `xynr run` writes, its columns
//! as numpy arrays, and the self-check figures (status, residual, deviation from the nominal).

use crate::errors::{guard, internal, to_py, SimulationError};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use runtime::app::Scenario;
use runtime::app::Summary;
use runtime::maps::Impl;

/// A run of a scenario on the independent plant.
#[pyclass(module = "xynr", frozen)]
pub struct Run {
    summary: Summary,
    /// The CSV text, byte for byte what `xynr run` writes (header, rows, `#` footer lines).
    #[pyo3(get)]
    csv: String,
    header: Vec<String>,
    columns: Vec<Vec<f64>>,
}

/// Runs the scenario with the GIL released. The columns are the run's own numbers, from the
/// table that writes the CSV's header and rows (`runtime::app::run_with_columns`), so they
/// equal the CSV's cells without reading the text back.
pub fn run(py: Python<'_>, sc: &Scenario, which: Impl) -> PyResult<Run> {
    let (summary, bytes, columns) = py.detach(|| {
        guard(|| {
            let (mut buf, mut columns) = (Vec::new(), Vec::new());
            let resolved = runtime::app::resolve(sc).map_err(to_py)?;
            let s = runtime::app::run_with_columns(&resolved, which, &mut buf, &mut columns).map_err(to_py)?;
            Ok((s, buf, columns))
        })
    })?;
    let csv = String::from_utf8(bytes).map_err(|e| internal(format!("the run's CSV is not UTF-8: {e}")))?;
    let header = runtime::app::column_names_for(summary.n, summary.m);
    Ok(Run {
        summary,
        csv,
        header,
        columns,
    })
}

#[pymethods]
impl Run {
    /// "ok" (the error-dynamics residual is below 1e-6 m), "inaccurate" or "stopped".
    #[getter]
    fn status(&self) -> &'static str {
        self.summary.status()
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.summary.name
    }

    /// Error-dynamics residual (m): max over the rows of |e_actual - e_model|.
    #[getter]
    fn residual(&self) -> f64 {
        self.summary.residual
    }

    /// For runs that start on the path: dict with the largest deviation from the nominal of the
    /// base position (`base`, m), the link angles (`angle`, rad) and the base acceleration
    /// (`accel`, m/s^2); None for runs that start off the path.
    #[getter]
    fn deviation<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        match &self.summary.deviation {
            None => Ok(None),
            Some(d) => {
                let out = PyDict::new(py);
                out.set_item("base", d.base)?;
                out.set_item("angle", d.angle)?;
                out.set_item("accel", d.accel)?;
                Ok(Some(out))
            }
        }
    }

    /// Max |CP_n error| over the run (m).
    #[getter]
    fn max_error(&self) -> f64 {
        self.summary.max_error
    }

    /// |CP_n error| at the last row (m).
    #[getter]
    fn final_error(&self) -> f64 {
        self.summary.final_error
    }

    /// |CP_n error| at the first row (m).
    #[getter]
    fn initial_error(&self) -> f64 {
        self.summary.initial_error
    }

    /// Peak |a| over the run (m/s^2).
    #[getter]
    fn peak_a(&self) -> f64 {
        self.summary.peak_a
    }

    /// Signed min over the plan of zeta_i^(0), per link.
    #[getter]
    fn min_lrap(&self) -> Vec<f64> {
        self.summary.min_lrap.clone()
    }

    /// (time, reason) when the run stopped early, else None.
    #[getter]
    fn stopped(&self) -> Option<(f64, String)> {
        self.summary.stopped.clone()
    }

    /// For an inaccurate run: the residual and what to change; else None.
    #[getter]
    fn hint(&self) -> Option<String> {
        self.summary.hint()
    }

    /// The CSV's column names, in order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.header.clone()
    }

    /// The CSV's columns: {name: 1-d float64 array}, one value per row.
    #[getter]
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (h, c) in self.header.iter().zip(&self.columns) {
            d.set_item(h, PyArray1::from_slice(py, c))?;
        }
        Ok(d)
    }

    /// One column by name, e.g. run["ex"].
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        match self.header.iter().position(|h| h == name) {
            Some(j) => Ok(PyArray1::from_slice(py, &self.columns[j])),
            None => Err(pyo3::exceptions::PyKeyError::new_err(format!(
                "{name}: no such column; the columns are {}",
                self.header.join(", ")
            ))),
        }
    }

    /// Raises SimulationError, with the stop reason or the self-check's figure and fix, unless
    /// the status is "ok".
    fn raise_for_status(&self) -> PyResult<()> {
        let name = &self.summary.name;
        match (&self.summary.stopped, self.summary.hint()) {
            (Some((t, why)), _) => Err(SimulationError::new_err(format!("{name}: stopped at t = {t}: {why}"))),
            (None, Some(h)) => Err(SimulationError::new_err(format!("{name}: inaccurate: {h}"))),
            (None, None) => Ok(()),
        }
    }

    fn __len__(&self) -> usize {
        self.summary.rows
    }

    fn __repr__(&self) -> String {
        format!(
            "Run(name={:?}, status={:?}, rows={}, max_error={:.3e}, residual={:.3e})",
            self.summary.name,
            self.summary.status(),
            self.summary.rows,
            self.summary.max_error,
            self.summary.residual
        )
    }
}
