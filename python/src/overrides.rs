//! Field overrides from Python (`Scenario.replace`): Python values become TOML values at a
//! dotted path of the scenario's table, which the runtime then parses and validates afresh.

use crate::errors::{input, to_py};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use runtime::app::fields;
use toml::{Table, Value};

/// A Python value as TOML: bool, int, float, str, sequences (lists, tuples, numpy arrays) and dicts.
/// `like` is the value it replaces: an int given for a float field stays a float.
pub fn value(v: &Bound<'_, PyAny>, like: Option<&Value>, path: &str) -> PyResult<Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v
            .extract()
            .map_err(|_| input(format!("{path}: integer out of range")))?;
        return Ok(match like {
            Some(Value::Float(_)) => Value::Float(i as f64),
            _ => Value::Integer(i),
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = Table::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| input(format!("{path}: dict keys must be strings")))?;
            let old = match like {
                Some(Value::Table(o)) => o.get(&k),
                _ => None,
            };
            let x = value(&x, old, &format!("{path}.{k}"))?;
            t.insert(k, x);
        }
        return Ok(Value::Table(t));
    }
    // numpy arrays and their scalars convert through tolist()/item()
    if v.hasattr("tolist")? && !v.is_instance_of::<PyList>() && !v.is_instance_of::<PyTuple>() {
        return value(&v.call_method0("tolist")?, like, path);
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let old = match like {
            Some(Value::Array(a)) => a.first(),
            _ => None,
        };
        let items = v
            .try_iter()?
            .enumerate()
            .map(|(i, x)| value(&x?, old, &format!("{path}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(Value::Array(items));
    }
    Err(input(format!(
        "{path}: cannot be set from a Python {}; use a number, string, bool, list or dict",
        v.get_type().name()?
    )))
}

/// The dotted path a key names (`runtime::app::fields::resolve`, the one `xynr sweep --vary`
/// uses): itself when it has a dot or an index (`__` counts as a dot, for keyword arguments),
/// otherwise the one path in the table that ends in it (`duration` is `plan.duration`).
pub fn resolve(t: &Table, key: &str) -> PyResult<String> {
    fields::resolve(t, key).map_err(to_py)
}

/// Sets `path` in `t` to the Python value `v`, creating tables on the way; `None` removes the field.
pub fn set(t: &mut Table, path: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
    let new = if v.is_none() {
        None
    } else {
        let old = fields::get(t, path).map_err(to_py)?;
        Some(value(v, old, path)?)
    };
    fields::set(t, path, new).map_err(to_py)
}
