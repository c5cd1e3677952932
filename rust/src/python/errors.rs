//! Errors: each kind of the core's `Error` maps to one class of `discoverage.errors`.
//!
//! The classes are defined in Python (`python/discoverage/errors.py`: `InputError` is both a
//! `DiscoverageError` and a `ValueError`, which a class made in Rust cannot be) and declared
//! here as Rust types with `import_exception!`, so the mapping is one exhaustive `match` over
//! the variants and a misspelt class is a compile error. `check_classes` runs when `_core`
//! is imported: a class missing from `errors.py` fails that import, and every later raise
//! finds its class already resolved.

use pyo3::exceptions::PyBaseException;
use pyo3::prelude::*;
use pyo3::types::PyType;
use pyo3::PyTypeInfo;

use crate::error::Error;

/// Declares each named class of `discoverage.errors` as a Rust exception type, and
/// `check_classes` over all of them.
macro_rules! python_classes {
    ($($name:ident),* $(,)?) => {
        $( pyo3::import_exception!(discoverage.errors, $name); )*

        /// Imports `discoverage.errors` and resolves every class the bindings raise; an error
        /// (not a panic) when one is missing or not an exception class. After it succeeded
        /// the classes are cached, so raising one cannot fail.
        pub(crate) fn check_classes(py: Python<'_>) -> PyResult<()> {
            let module = py.import("discoverage.errors")?;
            for name in [$(stringify!($name)),*] {
                let class = module.getattr(name)?;
                let is_exception = class
                    .cast::<PyType>()
                    .is_ok_and(|t| t.is_subclass_of::<PyBaseException>().unwrap_or(false));
                if !is_exception {
                    return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                        "discoverage.errors.{name} is not an exception class"
                    )));
                }
            }
            $( let _ = $name::type_object(py); )*
            Ok(())
        }
    };
}

python_classes!(
    RegionError,
    ParameterError,
    ScenarioFileError,
    UnknownPresetError,
    DiscoverageIOError,
    InternalError,
);

/// The Python exception for a core error (`py` is kept for the call sites' symmetry with
/// the other helpers here).
pub(crate) fn to_pyerr(_py: Python<'_>, e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::InvalidRegion(_) => RegionError::new_err(message),
        Error::InvalidParameter { name, .. } => ParameterError::new_err((message, name)),
        Error::InvalidScenario { key, .. } => ScenarioFileError::new_err((message, key)),
        Error::UnknownPreset { .. } => UnknownPresetError::new_err(message),
        Error::Io { .. } => DiscoverageIOError::new_err(message),
    }
}

/// Runs `f` without the GIL; a panic inside (a bug, never an input error) comes back as
/// `discoverage.errors.InternalError` instead of unwinding into Python.
pub(crate) fn guarded<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)))
        .map_err(|payload| internal_error(py, &payload))
}

/// `discoverage.errors.InternalError` for a caught panic's payload.
pub(crate) fn internal_error(_py: Python<'_>, payload: &Box<dyn std::any::Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    internal(what)
}

/// `discoverage.errors.InternalError`: a bug in discoverage, for the cases that cannot
/// happen (a caught panic, a shape that validation already guarantees).
pub(crate) fn internal(what: impl std::fmt::Display) -> PyErr {
    InternalError::new_err(format!("internal error (please report it): {what}"))
}

/// `discoverage.errors.DiscoverageIOError` for a failure of the operating system (a file,
/// a thread), with what was being done.
pub(crate) fn os_error(doing: &str, e: std::io::Error) -> PyErr {
    DiscoverageIOError::new_err(format!("{doing}: {e}"))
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
