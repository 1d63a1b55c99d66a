//! Python overrides (`{"particles.spacing": 0.05, "walls.model": "mirror"}`) as the core's
//! (dotted key, TOML value) pairs, the same as the CLI's `--set KEY=VALUE`.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::with_source;

/// The overrides in the dict's order, each value written as TOML; errors name `source` and the key.
pub fn toml_pairs(source: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let Some(overrides) = overrides else {
        return Ok(Vec::new());
    };
    overrides
        .iter()
        .map(|(key, value)| {
            let key: String = key.extract().map_err(|_| {
                PyTypeError::new_err(with_source(
                    source,
                    format!("override keys are dotted paths as strings, not {}", type_name(&key)),
                ))
            })?;
            let value = toml_text(source, &key, &value)?;
            Ok((key, value))
        })
        .collect()
}

/// The override `key = value` as TOML text; errors name `source` and the key.
pub fn toml_text(source: &str, key: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    Ok(toml_value(value, true).map_err(|e| e.in_context(source, key))?.to_string())
}

/// Why a Python value has no TOML form.
enum Unconvertible {
    /// Not a bool, int, float, str, list, tuple, dict or numpy value.
    Type(String),
    /// An int beyond TOML's 64 bits, or a dict key that is not a string.
    Value(String),
}

impl Unconvertible {
    fn in_context(self, source: &str, key: &str) -> PyErr {
        match self {
            Self::Type(m) => PyTypeError::new_err(with_source(source, format!("override {key}: {m}"))),
            Self::Value(m) => PyValueError::new_err(with_source(source, format!("override {key}: {m}"))),
        }
    }
}

fn type_name(value: &Bound<'_, PyAny>) -> String {
    value.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string())
}

/// `value` as a TOML value; numpy arrays and scalars (anything with `tolist`, if `tolist` is
/// allowed) go through their `tolist()`.
fn toml_value(value: &Bound<'_, PyAny>, tolist: bool) -> Result<toml::Value, Unconvertible> {
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if let Ok(i) = value.cast::<PyInt>() {
        return i
            .extract::<i64>()
            .map(toml::Value::Integer)
            .map_err(|_| Unconvertible::Value(format!("{i} does not fit in a 64-bit TOML integer")));
    }
    if let Ok(f) = value.cast::<PyFloat>() {
        return Ok(toml::Value::Float(f.value()));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_string()));
    }
    if value.cast::<PyList>().is_ok() || value.cast::<PyTuple>().is_ok() {
        let items = value.try_iter().map_err(|_| Unconvertible::Type(type_name(value)))?;
        return items
            .map(|item| toml_value(&item.map_err(|e| Unconvertible::Value(e.to_string()))?, true))
            .collect::<Result<_, _>>()
            .map(toml::Value::Array);
    }
    if let Ok(d) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| Unconvertible::Value(format!("table keys are strings, not {}", type_name(&k))))?;
            table.insert(k, toml_value(&v, true)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if tolist && let Ok(plain) = value.call_method0("tolist") {
        return toml_value(&plain, false);
    }
    Err(Unconvertible::Type(format!(
        "a {} has no TOML form (give a bool, int, float, str, list, tuple, dict or numpy value)",
        type_name(value)
    )))
}
