//! Errors: each kind of the core's `Error` maps to one class of `discoverage.errors`.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::error::Error;

pub(crate) fn to_pyerr(py: Python<'_>, e: Error) -> PyErr {
    let message = e.to_string();
    let (class, extra): (&str, Option<String>) = match &e {
        Error::InvalidRegion(_) => ("RegionError", None),
        Error::InvalidParameter { name, .. } => ("ParameterError", Some(name.clone())),
        Error::InvalidScenario { key, .. } => ("ScenarioFileError", Some(key.clone())),
        Error::UnknownPreset { .. } => ("UnknownPresetError", None),
        Error::Io { .. } => ("DiscoverageIOError", None),
    };
    let made = (|| -> PyResult<PyErr> {
        let cls = py.import("discoverage.errors")?.getattr(class)?;
        let value = match extra {
            Some(x) => cls.call1((message.clone(), x))?,
            None => cls.call1((message.clone(),))?,
        };
        Ok(PyErr::from_value(value))
    })();
    made.unwrap_or_else(|_| PyValueError::new_err(message))
}

/// Runs `f` without the GIL; a panic inside (a bug, never an input error) comes back as
/// `discoverage.errors.InternalError` instead of unwinding into Python.
pub(crate) fn guarded<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)))
        .map_err(|payload| internal_error(py, &payload))
}

pub(crate) fn internal_error(py: Python<'_>, payload: &Box<dyn std::any::Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    let message = format!("internal error (please report it): {what}");
    py.import("discoverage.errors")
        .and_then(|m| m.getattr("InternalError"))
        .and_then(|cls| cls.call1((message.clone(),)))
        .map(PyErr::from_value)
        .unwrap_or_else(|_| pyo3::exceptions::PyRuntimeError::new_err(message))
}

pub(crate) trait OrRaise<T> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> OrRaise<T> for crate::error::Result<T> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_pyerr(py, e))
    }
}

pub(crate) fn param_error(py: Python<'_>, name: &str, reason: impl Into<String>) -> PyErr {
    to_pyerr(py, Error::param(name, reason))
}

/// A count given as a Python int: negative is an error naming the parameter.
pub(crate) fn non_negative(py: Python<'_>, value: i64, name: &str) -> PyResult<u64> {
    u64::try_from(value).map_err(|_| param_error(py, name, format!("must be >= 0, got {value}")))
}
