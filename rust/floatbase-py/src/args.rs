//! Argument checks shared by the bindings: each failure is a `ValueError` that names the argument, but for
//! an unknown keyword argument, which is a `TypeError` as Python's own callables raise.

use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

use crate::{num, panic_message};

pub(crate) fn err<T>(msg: impl Into<String>) -> PyResult<T> {
    Err(PyValueError::new_err(msg.into()))
}

/// The `TypeError` of an unknown keyword argument, worded as Python's own (`f() got an unexpected keyword
/// argument 'x'`: clients that probe an optional keyword match that text), with the accepted ones listed.
pub(crate) fn unexpected_keyword(callable: &str, key: &str, accepted: &[&str]) -> PyErr {
    PyTypeError::new_err(format!("{callable}() got an unexpected keyword argument '{key}' (accepted: {})", accepted.join(", ")))
}

pub(crate) fn internal(p: Box<dyn std::any::Any + Send>) -> PyErr {
    PyRuntimeError::new_err(format!("floatbase internal error (please report): {}", panic_message(p)))
}

pub(crate) fn positive(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let x = real(obj, name)?;
    if x <= 0.0 {
        return err(format!("{name} must be > 0, got {}", num(x)));
    }
    Ok(x)
}

/// A real number (int or float, not bool), finite.
pub(crate) fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if obj.is_instance_of::<PyBool>() {
        return err(format!("{name} must be a number, got a bool"));
    }
    let x: f64 = obj.extract().map_err(|_| PyValueError::new_err(format!("{name} must be a number, got {}", type_name(obj))))?;
    if !x.is_finite() {
        return err(format!("{name} must be finite, got {x}"));
    }
    Ok(x)
}

pub(crate) fn string(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<String> {
    obj.cast::<PyString>()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a string, got {}", type_name(obj))))?
        .to_str()
        .map(|s| s.to_owned())
}

pub(crate) fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}
