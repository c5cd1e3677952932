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

/// A real-number argument as Python gave it: an int or a float (numpy's too), not a bool;
/// anything else is kept as its repr, so that [`Real::get`] raises a `ParameterError`
/// naming the parameter and saying what it got (the rule of scenario keys), not pyo3's
/// nameless `TypeError`.
#[derive(Clone, Debug)]
pub(crate) struct Real(std::result::Result<f64, String>);

impl From<f64> for Real {
    fn from(value: f64) -> Self {
        Real(Ok(value))
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Real {
    type Error = PyErr;

    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        use pyo3::types::PyBool;
        if obj.is_instance_of::<PyBool>() {
            return Ok(Real(Err(obj.repr()?.to_string())));
        }
        let number = obj.hasattr("__float__")? && !obj.hasattr("encode")?;
        match number.then(|| obj.extract::<f64>()) {
            Some(Ok(v)) => Ok(Real(Ok(v))),
            _ => Ok(Real(Err(format!(
                "{} ({})",
                obj.repr()?,
                obj.get_type().name()?
            )))),
        }
    }
}

impl Real {
    /// The value, or a `ParameterError` naming `name` for a value that is not a number.
    pub(crate) fn get(&self, py: Python<'_>, name: &str) -> PyResult<f64> {
        self.0
            .clone()
            .map_err(|got| param_error(py, name, format!("must be a number, got {got}")))
    }
}

/// A bool argument (a Python bool or numpy's), or a `ParameterError` naming `name`.
pub(crate) fn flag_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<bool> {
    let py = obj.py();
    let is_bool = obj.is_instance_of::<pyo3::types::PyBool>() || obj.get_type().name()? == "bool_";
    match is_bool.then(|| obj.is_truthy()) {
        Some(Ok(b)) => Ok(b),
        _ => Err(param_error(
            py,
            name,
            format!(
                "must be true or false, got {} ({})",
                obj.repr()?,
                obj.get_type().name()?
            ),
        )),
    }
}

/// A string argument, or a `ParameterError` naming `name`.
pub(crate) fn text_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<String> {
    obj.extract::<String>().map_err(|_| {
        let got = obj
            .repr()
            .map(|r| {
                format!(
                    "{r} ({})",
                    obj.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                )
            })
            .unwrap_or_else(|_| "?".into());
        param_error(obj.py(), name, format!("must be a string, got {got}"))
    })
}

/// A whole-number argument as Python gave it, of any size: a pyo3 argument type that takes
/// every Python int (and whatever has `__index__`), so that a value beyond 64 bits is a
/// `ParameterError` naming the parameter ([`Whole::non_negative`], [`Whole::i64`]) instead
/// of pyo3's `OverflowError`. Other types keep Python's `TypeError` (pyo3 adds the name).
#[derive(Clone, Debug)]
pub(crate) struct Whole(std::result::Result<i64, String>);

impl From<i64> for Whole {
    fn from(value: i64) -> Self {
        Whole(Ok(value))
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Whole {
    type Error = PyErr;

    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        match obj.extract::<i64>() {
            Ok(v) => Ok(Whole(Ok(v))),
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
                // An int beyond 64 bits: kept as its decimal text for the message.
                let int = obj.call_method0("__index__")?;
                Ok(Whole(Err(int.str()?.to_string())))
            }
            Err(e) => Err(e),
        }
    }
}

impl Whole {
    /// The value as an i64, or a `ParameterError` naming `name` when it is beyond 64 bits.
    pub(crate) fn i64(&self, py: Python<'_>, name: &str) -> PyResult<i64> {
        match &self.0 {
            Ok(v) => Ok(*v),
            Err(text) => Err(param_error(
                py,
                name,
                format!("must fit in 64 bits (-2**63 to 2**63 - 1), got {text}"),
            )),
        }
    }

    /// A count or limit: a whole number from 0 to 2**63 - 1, or a `ParameterError` naming
    /// `name`.
    pub(crate) fn non_negative(&self, py: Python<'_>, name: &str) -> PyResult<u64> {
        let out_of_range = |text: &dyn std::fmt::Display| {
            param_error(
                py,
                name,
                format!("must be a whole number from 0 to 2**63 - 1, got {text}"),
            )
        };
        match &self.0 {
            Ok(v) => u64::try_from(*v).map_err(|_| out_of_range(v)),
            Err(text) => Err(out_of_range(text)),
        }
    }
}

/// A count given as a Python int: negative (or beyond 64 bits) is an error naming the
/// parameter.
pub(crate) fn non_negative(py: Python<'_>, value: &Whole, name: &str) -> PyResult<u64> {
    value.non_negative(py, name)
}

/// `e`, when it must reach Python as it is whatever the mapping meant to raise instead: an
/// interrupt (`KeyboardInterrupt`, `SystemExit`: not an `Exception`) or `MemoryError`;
/// otherwise `instead(e)`. Every mapping of a Python error into a discoverage class goes
/// through it, so that a Ctrl-C is never turned into an input error.
pub(crate) fn unless_interrupt(
    py: Python<'_>,
    e: PyErr,
    instead: impl FnOnce(PyErr) -> PyErr,
) -> PyErr {
    if must_propagate(py, &e) {
        e
    } else {
        instead(e)
    }
}

/// Whether `e` is an interrupt or `MemoryError` (see [`unless_interrupt`]).
pub(crate) fn must_propagate(py: Python<'_>, e: &PyErr) -> bool {
    !e.is_instance_of::<pyo3::exceptions::PyException>(py)
        || e.is_instance_of::<pyo3::exceptions::PyMemoryError>(py)
}

/// A keyword renamed for one release: the value given as `new` or as its old name `old`
/// (which warns, naming the calls `old_call` and `new_call`), and the name it came under, so
/// that errors about the value name what the caller wrote. Both given is a ParameterError.
pub(crate) fn renamed<'py>(
    py: Python<'py>,
    (new, new_name): (Option<Bound<'py, PyAny>>, &'static str),
    (old, old_name): (Option<Bound<'py, PyAny>>, &'static str),
    (old_call, new_call): (&str, &str),
) -> PyResult<(Option<Bound<'py, PyAny>>, &'static str)> {
    match (new, old) {
        (Some(_), Some(_)) => Err(param_error(
            py,
            new_name,
            format!("given twice: as `{new_name}` and as its old name `{old_name}`"),
        )),
        (None, Some(o)) => {
            deprecated(py, old_call, new_call)?;
            Ok((Some(o), old_name))
        }
        (n, None) => Ok((n, new_name)),
    }
}

/// Warns (DeprecationWarning, at the caller's line) that `old` is an old name of `new`, kept
/// for one release.
pub(crate) fn deprecated(py: Python<'_>, old: &str, new: &str) -> PyResult<()> {
    let message = format!(
        "`{old}` is deprecated and will be removed in the next release: use `{new}` (the same \
         thing under its new name)"
    );
    let message = std::ffi::CString::new(message).map_err(internal)?;
    let category = py.get_type::<pyo3::exceptions::PyDeprecationWarning>();
    PyErr::warn(py, category.as_any(), &message, 1)
}
