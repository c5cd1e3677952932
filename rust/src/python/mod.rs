//! Python bindings (`discoverage._core`): conversions and error mapping only, no logic.
//!
//! Arrays come in through `numpy` without copies where the dtype already matches (any
//! strides are read correctly), and go out as arrays that take over Rust's buffers.
//! Heavy calls release the GIL. One module per concern:
//!
//! - `errors`: the core's errors to Python exception classes, panics to `InternalError`;
//! - `convert`: arrays and points in and out;
//! - `schema`: Python objects in and out of the one scenario schema;
//! - `scenario`, `simulation`, `controller`: the classes;
//! - `functions`, `geometry`: the module-level functions;
//! - `fork`: rayon made safe in a forked child.

mod controller;
mod convert;
mod env;
mod errors;
mod fork;
mod functions;
mod geometry;
mod maps;
mod scenario;
mod schema;
mod simulation;

use pyo3::prelude::*;

use controller::{PyController, PyDecision};
use functions::*;
use maps::PyMap;
use scenario::PyScenario;
use simulation::{PyRunResult, PySimulation};

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::check_classes(m.py())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("EPS_SENSE", crate::sensing::EPS_SENSE)?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PySimulation>()?;
    m.add_class::<PyRunResult>()?;
    m.add_class::<PyController>()?;
    m.add_class::<PyDecision>()?;
    m.add_function(wrap_pyfunction!(objective, m)?)?;
    m.add_function(wrap_pyfunction!(objective_derivative, m)?)?;
    m.add_function(wrap_pyfunction!(best_heading, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::region_contains, m)?)?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(partition, m)?)?;
    m.add_function(wrap_pyfunction!(time_partition, m)?)?;
    m.add_class::<PyMap>()?;
    m.add_function(wrap_pyfunction!(maps::maps, m)?)?;
    m.add_function(wrap_pyfunction!(maps::map_generators, m)?)?;
    env::register(m)?;
    fork::register(m)?;
    Ok(())
}
