//! Argument checks shared by the bindings: each failure is a `ValueError` that names the argument, but for
//! an unknown keyword argument, which is a `TypeError` as Python's own callables raise. Keyword options
//! (the env's, `Sim`'s, the controller's gains, the task's parameters) are the core's specs: `kwargs`
//! converts a dict to the core's kwargs struct and `kwargs_dict` back; the core checks the values.

use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use floatbase::spec::{field_names, SpecError};
use pythonize::{pythonize, Depythonizer};
use serde::{de::DeserializeOwned, Serialize};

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

pub(crate) fn at_least(obj: &Bound<'_, PyAny>, name: &str, min: f64) -> PyResult<f64> {
    let x = real(obj, name)?;
    if x < min {
        return err(format!("{name} must be >= {}, got {}", num(min), num(x)));
    }
    Ok(x)
}

pub(crate) fn non_negative(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    at_least(obj, name, 0.0)
}

/// An integer (not a bool, not a float).
pub(crate) fn integer(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<i128> {
    if obj.is_instance_of::<PyBool>() {
        return err(format!("{name} must be an integer, got a bool"));
    }
    obj.extract().map_err(|_| PyValueError::new_err(format!("{name} must be an integer, got {}", type_name(obj))))
}

/// An integer in `[lo, hi]`.
pub(crate) fn integer_in(obj: &Bound<'_, PyAny>, name: &str, lo: i128, hi: i128) -> PyResult<i128> {
    let n = integer(obj, name)?;
    if n < lo || n > hi {
        return err(format!("{name} must be an integer in [{lo}, {hi}], got {n}"));
    }
    Ok(n)
}

/// A seed of the simulator's noise, in [0, 2**64).
pub(crate) fn seed(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    let s = integer(obj, "seed")?;
    u64::try_from(s).map_err(|_| PyValueError::new_err(format!("seed must be an integer in [0, 2**64), got {s}")))
}

pub(crate) fn boolean(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<bool> {
    obj.extract::<bool>().map_err(|_| PyValueError::new_err(format!("{name} must be True or False, got {}", type_name(obj))))
}

/// A number argument (int or float) that is not a bool: `True` is no gain or time step. Its range is
/// the caller's to check (so a NaN keeps its own, range-naming message).
fn number_not_bool(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if obj.is_instance_of::<PyBool>() {
        return err(format!("{name} must be a number, got a bool"));
    }
    obj.extract().map_err(|_| PyValueError::new_err(format!("{name} must be a number, got {}", type_name(obj))))
}

/// [`number_not_bool`] for an argument of that name (PyO3's `from_py_with` passes no name).
macro_rules! named_numbers {
    ($($f:ident: $name:literal),* $(,)?) => {
        $(pub(crate) fn $f(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
            number_not_bool(obj, $name)
        })*
    };
}
named_numbers!(dt_number: "dt", com_gain_number: "com_gain", posture_gain_number: "posture_gain",
               damping_number: "damping", accel_filter_number: "accel_filter", t_number: "t",
               multiplier_number: "multiplier", offset_number: "offset");

/// [`integer`] for an argument of that name: `True` is no count or index.
macro_rules! named_integers {
    ($($f:ident: $name:literal),* $(,)?) => {
        $(pub(crate) fn $f(obj: &Bound<'_, PyAny>) -> PyResult<i128> {
            integer(obj, $name)
        })*
    };
}
named_integers!(n_integer: "n", i_integer: "i", handle_integer: "handle");

/// [`boolean`] for an argument of that name: `1` or `"yes"` is a `ValueError` naming it, as the envs'
/// and `Sim`'s flags are (PyO3's own extraction raises a `TypeError`).
macro_rules! named_booleans {
    ($($f:ident: $name:literal),* $(,)?) => {
        $(pub(crate) fn $f(obj: &Bound<'_, PyAny>) -> PyResult<bool> {
            boolean(obj, $name)
        })*
    };
}
named_booleans!(stepping_bool: "stepping", shared_hip_yaw_pitch_bool: "shared_hip_yaw_pitch",
                floating_base_bool: "floating_base", reset_bool: "reset");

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

pub(crate) fn spec_error(e: SpecError) -> PyErr {
    PyValueError::new_err(e.message)
}

/// numpy arrays and scalars as Python lists and numbers (what serde reads), lists and tuples entry by entry.
fn plain<'py>(v: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v.try_iter()?.map(|x| plain(&x?)).collect::<PyResult<Vec<_>>>()?;
        return Ok(PyList::new(v.py(), items)?.into_any());
    }
    let native = v.is_none() || v.is_instance_of::<PyBool>() || v.is_instance_of::<PyInt>() || v.is_instance_of::<PyFloat>() || v.is_instance_of::<PyString>() || v.is_instance_of::<PyDict>();
    if !native && v.hasattr("tolist")? {
        return v.call_method0("tolist");
    }
    Ok(v.clone())
}

/// A dict of keyword arguments (a `None` value: the default) as the core's kwargs struct `T`: an unknown
/// keyword is Python's `TypeError` for `callable` (listing `T`'s keywords, then `also`), a value of the wrong
/// kind a `ValueError` naming it. The core's `from_kwargs` checks the values.
pub(crate) fn kwargs<T: DeserializeOwned>(py: Python<'_>, callable: &str, kw: Option<&Bound<'_, PyDict>>, also: &[&str]) -> PyResult<T> {
    let unknown = |key: &str, names: &[&str]| unexpected_keyword(callable, key, &[names, also].concat());
    convert(py, kw, "keyword names", unknown, |path| path.to_string())
}

/// The entries of a dict named `what` (`"pushes[0]"`, not keyword arguments) as the core's struct `T`: an
/// unknown key or a bad value is a `ValueError` naming the entry (`"pushes[0]['time']"`).
pub(crate) fn entries<T: DeserializeOwned>(py: Python<'_>, what: &str, d: &Bound<'_, PyDict>) -> PyResult<T> {
    let unknown = |key: &str, names: &[&str]| PyValueError::new_err(format!("{what}: unknown key '{key}' (expected {})", names.join(", ")));
    let path = |p: &str| match p.split_once('[') {
        Some((key, rest)) => format!("{what}['{key}'][{rest}"),
        None => format!("{what}['{p}']"),
    };
    convert(py, Some(d), &format!("{what}: keys"), unknown, path)
}

fn convert<T: DeserializeOwned>(
    py: Python<'_>,
    d: Option<&Bound<'_, PyDict>>,
    keys: &str,
    unknown: impl Fn(&str, &[&str]) -> PyErr,
    path: impl Fn(&str) -> String,
) -> PyResult<T> {
    let names = field_names::<T>();
    let clean = PyDict::new(py);
    for (k, v) in d.into_iter().flat_map(|d| d.iter()) {
        let key = k.cast::<PyString>().map_err(|_| PyValueError::new_err(format!("{keys} must be strings, got {}", type_name(&k))))?.to_str()?.to_owned();
        if !names.contains(&key.as_str()) {
            return Err(unknown(&key, names));
        }
        clean.set_item(&k, plain(&v)?)?;
    }
    let obj = clean.into_any();
    serde_path_to_error::deserialize(&mut Depythonizer::from_object(&obj)).map_err(|e| spec_error(SpecError::at(&path(&e.path().to_string()), &e.inner().to_string())))
}

/// A kwargs struct of the core as a dict.
pub(crate) fn kwargs_dict<'py, T: Serialize>(py: Python<'py>, k: &T) -> PyResult<Bound<'py, PyDict>> {
    Ok(pythonize(py, k)?.cast_into::<PyDict>()?)
}
