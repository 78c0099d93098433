//! Conversions to Python: JSON values to dicts, lists and numbers; tables to dicts of NumPy
//! columns (moved, not copied, into their arrays); library errors to Python exceptions.

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use pyo3::IntoPyObjectExt;
use rehabtune::output::{Column, Table};
use serde_json::Value;

use crate::{RefusedError, RustPanic};

/// A JSON value as Python: null → None, numbers → int or float, arrays → lists, objects →
/// dicts (keys in the value's order).
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_bound_py_any(py)?,
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_bound_py_any(py)?,
            (None, Some(u)) => u.into_bound_py_any(py)?,
            _ => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?,
        },
        Value::String(s) => s.into_bound_py_any(py)?,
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

/// A table as a dict of columns: floats and integers as NumPy arrays that take over the
/// table's buffers (a missing float is NaN), text as a list of str (the Python side makes it a
/// NumPy str array).
pub fn table_to_py<'py>(py: Python<'py>, t: Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, c) in t.columns {
        let col = match c {
            Column::F64(v) => v.into_pyarray(py).into_any(),
            Column::OptF64(v) => v
                .into_iter()
                .map(|x| x.unwrap_or(f64::NAN))
                .collect::<Vec<f64>>()
                .into_pyarray(py)
                .into_any(),
            Column::I64(v) => v.into_pyarray(py).into_any(),
            Column::Str(v) => PyList::new(py, v)?.into_any(),
        };
        d.set_item(name, col)?;
    }
    Ok(d)
}

/// A library error as a Python exception: bad input (what the command line exits 2 for) as
/// [`RefusedError`], anything else as `RuntimeError`; the message is the command line's.
pub fn error(e: anyhow::Error) -> PyErr {
    let refused = e.downcast_ref::<rehabtune::config::ConfigError>().is_some()
        || e.downcast_ref::<rehabtune::tune::StudyError>().is_some()
        || e.downcast_ref::<rehabtune::cli::study::UsageError>()
            .is_some()
        || e.downcast_ref::<rehabtune::bws::CsvError>().is_some()
        || e.downcast_ref::<rehabtune::tune::log::LogMismatch>()
            .is_some()
        || e.downcast_ref::<rehabtune::tune::point::Refused>()
            .is_some();
    let message = format!("{e:#}");
    if refused {
        RefusedError::new_err(message)
    } else {
        pyo3::exceptions::PyRuntimeError::new_err(message)
    }
}

/// A caught panic as [`RustPanic`].
pub fn panic_error(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_default();
    RustPanic::new_err(format!("the Rust code panicked: {what}"))
}
