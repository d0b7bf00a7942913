//! `xynr.sweep`'s Rust side: the grid of a sweep, one point's run and the table's text, each
//! the one `xynr sweep` uses (`runtime::app::sweep`), so the Python table formats to the CLI's
//! byte for byte. The executor, the columns and the DataFrame are in xynr/_sweep.py.

use crate::errors::{guard, input, to_py as error};
use crate::overrides;
use crate::scenario::Scenario;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use pyo3::IntoPyObjectExt;
use runtime::app::sweep as sw;
use toml::Value;

/// A TOML value as Python: numbers, strings and bools as such, arrays as lists, tables as dicts.
fn to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        Value::Float(x) => x.into_py_any(py)?,
        Value::Integer(i) => i.into_py_any(py)?,
        Value::Boolean(b) => b.into_py_any(py)?,
        Value::String(s) => s.into_py_any(py)?,
        Value::Datetime(d) => d.to_string().into_py_any(py)?,
        Value::Array(a) => {
            let items = a.iter().map(|x| to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_py_any(py)?
        }
        Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_py_any(py)?
        }
    })
}

/// The sweep's grid: `(file, title, header, fields, points)`, each point `(index, values,
/// scenario TOML text)`. `vary` maps a field to a SPEC string (`"6:10:3"`, as `--vary` takes)
/// or to its values (a list or array).
#[pyfunction]
#[pyo3(signature = (scenario, vary, robust = false, quick = true, seed = 1, max_points = sw::MAX_POINTS))]
#[allow(clippy::type_complexity)]
pub fn sweep_points(
    py: Python<'_>,
    scenario: &Scenario,
    vary: &Bound<'_, PyDict>,
    robust: bool,
    quick: bool,
    seed: u64,
    max_points: usize,
) -> PyResult<(
    String,
    String,
    String,
    Vec<String>,
    Vec<(usize, Vec<Py<PyAny>>, String)>,
)> {
    let (sc, file) = scenario.parts();
    let table: toml::Table = sc.source.parse().map_err(|e| input(format!("{file}: {e}")))?;
    let mut list = Vec::new();
    for (k, v) in vary.iter() {
        let key: String = k
            .extract()
            .map_err(|_| input("vary: keys must be strings (dotted field paths)"))?;
        if let Ok(spec) = v.cast::<PyString>() {
            let spec = spec.to_string();
            let values = sw::spec_values(&spec).map_err(|e| input(format!("vary[{key:?}]: SPEC {spec:?}: {e}")))?;
            list.push((key, spec, values));
        } else {
            let path = overrides::resolve(&table, &key)?;
            let old = runtime::app::fields::get(&table, &path).map_err(crate::errors::to_py)?;
            let values = match overrides::value(&v, None, &format!("vary[{key:?}]"))? {
                Value::Array(a) => a
                    .into_iter()
                    .map(|x| runtime::app::fields::adapt(x, old))
                    .collect::<Vec<_>>(),
                _ => {
                    return Err(input(format!(
                        "vary[{key:?}]: give a SPEC string such as \"6:10:3\", or a list or array of values"
                    )))
                }
            };
            let spec = Value::Array(values.clone()).to_string();
            list.push((key, spec, values));
        }
    }
    let options = sw::Options { robust, quick, seed };
    let sweep = sw::Sweep::with_values(file, sc, table, list, options, max_points).map_err(error)?;
    let mut points = Vec::with_capacity(sweep.len());
    for i in 0..sweep.len() {
        let values = sweep
            .point(i)
            .into_iter()
            .map(|v| to_py(py, v))
            .collect::<PyResult<Vec<_>>>()?;
        points.push((i, values, sweep.point_text(i).map_err(error)?));
    }
    let fields = sweep.vary.iter().map(|v| v.field.clone()).collect();
    Ok((file.to_string(), sweep.title(), sweep.header(), fields, points))
}

/// Runs one point (its scenario's TOML text, named `file` in messages), with the GIL released:
/// `(status, outputs, error)`, the outputs in the table's order with NaN for an empty cell.
#[pyfunction]
#[pyo3(signature = (file, text, robust = false, quick = true, seed = 1))]
pub fn sweep_run(
    py: Python<'_>,
    file: String,
    text: String,
    robust: bool,
    quick: bool,
    seed: u64,
) -> PyResult<(String, Vec<f64>, String)> {
    let options = sw::Options { robust, quick, seed };
    py.detach(|| {
        guard(|| {
            let o = sw::run_text(&file, &text, &options);
            Ok((o.status, o.outputs.to_vec(), o.error))
        })
    })
}

/// The table's text, as `xynr sweep` writes it: `rows` are `(point, values, status, outputs,
/// error)` as [`sweep_points`] and [`sweep_run`] gave them.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn sweep_csv(
    title: String,
    header: String,
    rows: Vec<(usize, Vec<Bound<'_, PyAny>>, String, Vec<f64>, String)>,
) -> PyResult<String> {
    let mut lines = Vec::with_capacity(rows.len());
    for (point, values, status, outputs, error) in rows {
        let values = values
            .iter()
            .map(|v| overrides::value(v, None, "value").map(|v| sw::value_text(&v)))
            .collect::<PyResult<Vec<_>>>()?;
        let outputs: [f64; sw::OUTPUTS.len()] = outputs
            .try_into()
            .map_err(|_| input(format!("sweep_csv: each row has {} outputs", sw::OUTPUTS.len())))?;
        let result = sw::Outcome { status, outputs, error };
        lines.push(sw::Row { point, values, result }.line());
    }
    Ok(sw::table_text(&title, None, &header, &lines))
}
