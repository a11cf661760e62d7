//! Conversions between serde values and Python objects, and from Python override values to
//! the TOML text that `tankdyn_spec`'s `--set` path reads.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PyString, PyTuple};
use serde_json::Value;

/// A JSON value as Python objects (dict, list, str, int, float, bool, None).
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Any serde value as Python objects.
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let j = serde_json::to_value(v)
        .map_err(|e| PyTypeError::new_err(format!("cannot convert a result: {e}")))?;
    json_to_py(py, &j)
}

/// A Python value as a TOML value: bool, int, float, str, list/tuple and dict (inline table).
pub fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml_edit::Value> {
    let unsupported = || {
        PyTypeError::new_err(format!(
            "override `{key}`: a value must be a bool, int, float, str, list or dict (got {})",
            v.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    };
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(toml_edit::Value::from(b.is_true()));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(toml_edit::Value::from(i)),
            // Beyond TOML's 64-bit integers: as a float, so that the range rules report it.
            Err(_) => Ok(toml_edit::Value::from(v.extract::<f64>()?)),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml_edit::Value::from(v.extract::<f64>()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml_edit::Value::from(s.to_str()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut a = toml_edit::Array::new();
        for x in v.try_iter()? {
            a.push(toml_value(key, &x?)?);
        }
        return Ok(toml_edit::Value::Array(a));
    }
    if let Ok(m) = v.cast::<PyMapping>() {
        let mut t = toml_edit::InlineTable::new();
        for item in m.items()?.iter() {
            let (k, x): (String, Bound<'_, PyAny>) = item.extract()?;
            t.insert(&k, toml_value(key, &x)?);
        }
        return Ok(toml_edit::Value::InlineTable(t));
    }
    // numpy scalars and other numbers: through float() when they offer it.
    if v.hasattr("__float__")? {
        return Ok(toml_edit::Value::from(
            v.call_method0("__float__")?.extract::<f64>()?,
        ));
    }
    Err(unsupported())
}

/// `{"speed.kmh": 30}` → `["speed.kmh=30"]`: the same `PATH=VALUE` text as the command
/// line's `--set`.
pub fn overrides(v: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(v) = v else {
        return Ok(Vec::new());
    };
    if v.is_none() {
        return Ok(Vec::new());
    }
    let m = v.cast::<PyMapping>().map_err(|_| {
        PyTypeError::new_err(
            "overrides must be a dict of key path to value, e.g. {\"speed.kmh\": 30}",
        )
    })?;
    let mut out = Vec::new();
    for item in m.items()?.iter() {
        let (k, x): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("override keys must be strings (key paths)"))?;
        let value = toml_value(&key, &x)?;
        out.push(format!("{key}={}", value.to_string().trim()));
    }
    Ok(out)
}
