//! Module-level functions: the objective, the heading search, batches, the partition.

use std::time::{Duration, Instant};

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::batch::{run_batch as core_run_batch, BatchControl};
use crate::geometry::{ConvexRegion, Vec2};
use crate::objective::{self as core_objective, HeadingMode};
use crate::scenario::{Scenario, PRESETS};

use super::convert::*;
use super::errors::*;
use super::scenario::*;
use super::simulation::*;

/// Position, headings, frontier points and weights of the objective functions.
pub(crate) type ObjectiveInputs = (Vec2, Vec<f64>, Vec<Vec2>, Vec<f64>);

pub(crate) fn objective_inputs(
    position: &Bound<'_, PyAny>,
    headings: &Bound<'_, PyAny>,
    points_obj: &Bound<'_, PyAny>,
    weights: &Bound<'_, PyAny>,
) -> PyResult<ObjectiveInputs> {
    Ok((
        point(position, "position")?,
        values1(headings, "headings")?,
        points(points_obj, "points")?,
        values1(weights, "weights")?,
    ))
}

/// H(delta) of eq. 4-5 for a robot at `position`, at each of `headings`, over frontier
/// `points` (f, 2) with `weights` (f,) (phi times cell area).
#[pyfunction]
#[pyo3(signature = (position, headings, points, weights, theta=Real::from(0.5), sigma=Real::from(2.0)),
    text_signature = "(position, headings, points, weights, theta=0.5, sigma=2.0)")]
pub(crate) fn objective<'py>(
    py: Python<'py>,
    position: Bound<'py, PyAny>,
    headings: Bound<'py, PyAny>,
    points: Bound<'py, PyAny>,
    weights: Bound<'py, PyAny>,
    theta: Real,
    sigma: Real,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (theta, sigma) = (theta.get(py, "theta")?, sigma.get(py, "sigma")?);
    let (p, h, pts, w) = objective_inputs(&position, &headings, &points, &weights)?;
    let out = guarded(py, move || {
        core_objective::objective(p, &h, &pts, &w, theta, sigma)
    })?;
    Ok(PyArray1::from_vec(py, out.or_raise(py)?))
}

/// dH/d delta of eq. 7 (same arguments as `objective`).
#[pyfunction]
#[pyo3(signature = (position, headings, points, weights, theta=Real::from(0.5), sigma=Real::from(2.0)),
    text_signature = "(position, headings, points, weights, theta=0.5, sigma=2.0)")]
pub(crate) fn objective_derivative<'py>(
    py: Python<'py>,
    position: Bound<'py, PyAny>,
    headings: Bound<'py, PyAny>,
    points: Bound<'py, PyAny>,
    weights: Bound<'py, PyAny>,
    theta: Real,
    sigma: Real,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (theta, sigma) = (theta.get(py, "theta")?, sigma.get(py, "sigma")?);
    let (p, h, pts, w) = objective_inputs(&position, &headings, &points, &weights)?;
    let out = guarded(py, move || {
        core_objective::objective_derivative(p, &h, &pts, &w, theta, sigma)
    })?;
    Ok(PyArray1::from_vec(py, out.or_raise(py)?))
}

/// The heading search of the engine on given frontier points: the maximiser of H from
/// `previous` ("local") or the global maximiser ("global"), as a scenario's `heading_mode`
/// (`mode` is its old name, kept for one release).
#[pyfunction]
#[pyo3(signature = (position, points, weights, previous=Real::from(0.0), theta=Real::from(0.5),
    sigma=Real::from(2.0), heading_mode=None, *, mode=None),
    text_signature = "(position, points, weights, previous=0.0, theta=0.5, sigma=2.0, heading_mode=None, *, mode=None)")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn best_heading(
    py: Python<'_>,
    position: Bound<'_, PyAny>,
    points: Bound<'_, PyAny>,
    weights: Bound<'_, PyAny>,
    previous: Real,
    theta: Real,
    sigma: Real,
    heading_mode: Option<Bound<'_, PyAny>>,
    mode: Option<Bound<'_, PyAny>>,
) -> PyResult<f64> {
    let (heading_mode, mode_name) = renamed(
        py,
        (heading_mode, "heading_mode"),
        (mode, "mode"),
        ("best_heading(mode=...)", "best_heading(heading_mode=...)"),
    )?;
    let heading_mode =
        heading_mode.map_or_else(|| Ok("local".to_string()), |h| text_arg(&h, mode_name))?;
    let (previous, theta, sigma) = (
        previous.get(py, "previous")?,
        theta.get(py, "theta")?,
        sigma.get(py, "sigma")?,
    );
    let (p, pts, w) = (
        point(&position, "position")?,
        self::points(&points, "points")?,
        values1(&weights, "weights")?,
    );
    // The core names its parameters as a scenario does (`heading_mode`, `headings`): say
    // them as the caller did.
    let named = |e: crate::error::Error| match e {
        crate::error::Error::InvalidParameter { name, reason } => {
            let name = match name.as_str() {
                "heading_mode" => mode_name.to_string(),
                "headings" | "heading" => "previous".to_string(),
                _ => name,
            };
            crate::error::Error::InvalidParameter { name, reason }
        }
        other => other,
    };
    let mode = HeadingMode::from_name(&heading_mode)
        .map_err(named)
        .or_raise(py)?;
    guarded(py, move || {
        core_objective::best_heading(p, &pts, &w, previous, theta, sigma, mode)
    })?
    .map_err(named)
    .or_raise(py)
}

/// Runs every scenario to its end in parallel on `threads` threads (None: all cores), with
/// the GIL released; returns the results in order. `progress(done, total)` is called a few
/// times a second. Ctrl-C cancels the batch and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scenarios, threads=None, progress=None))]
pub(crate) fn run_batch(
    py: Python<'_>,
    scenarios: Vec<PyRef<'_, PyScenario>>,
    threads: Option<Whole>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Vec<PyRunResult>> {
    let threads = threads
        .map(|t| non_negative(py, &t, "threads"))
        .transpose()?
        .map(|t| t as usize);
    let list: Vec<Scenario> = scenarios.iter().map(|s| s.inner.clone()).collect();
    let total = list.len();
    let control = std::sync::Arc::new(BatchControl::default());
    let worker = {
        let control = control.clone();
        std::thread::Builder::new()
            .name("discoverage-batch".into())
            .spawn(move || core_run_batch(&list, threads, &control))
            .map_err(|e| os_error("cannot start the batch", e))?
    };
    let mut interrupted = None;
    // Each count is reported once: the last one, `total`, after the batch's end.
    let mut reported = None;
    while !worker.is_finished() {
        py.detach(|| {
            let start = Instant::now();
            while !worker.is_finished() && start.elapsed() < Duration::from_millis(100) {
                std::thread::sleep(Duration::from_millis(2));
            }
        });
        if let Err(e) = py.check_signals() {
            control.cancel();
            interrupted = Some(e);
            break;
        }
        let done = control.done();
        if let (Some(cb), true) = (&progress, done < total && reported != Some(done)) {
            reported = Some(done);
            if let Err(e) = cb.call1(py, (done, total)) {
                control.cancel();
                interrupted = Some(e);
                break;
            }
        }
    }
    let records = py
        .detach(|| worker.join())
        .map_err(|payload| internal_error(py, &payload))?;
    if let Some(e) = interrupted {
        return Err(e);
    }
    if let Some(cb) = &progress {
        cb.call1(py, (control.done(), total))?;
    }
    records
        .or_raise(py)?
        .iter()
        .map(|r| {
            PyRunResult::from_parts(py, &r.scenario, &r.history, &r.summary, r.cells_in_region)
        })
        .collect()
}

/// The Voronoi cells of robots at `positions` (n, 2) within the convex `region`: a list of
/// (k, 2) arrays, counter-clockwise.
#[pyfunction]
pub(crate) fn partition<'py>(
    py: Python<'py>,
    region: Bound<'py, PyAny>,
    positions: Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyList>> {
    let (region, pts) = partition_inputs(py, &region, &positions)?;
    let cells = guarded(py, move || crate::partition::voronoi_cells(&region, &pts))?;
    cells_to_py(py, &cells)
}

/// Seconds taken by each of `repeats` computations of the Voronoi partition (inside Rust,
/// without converting the cells to Python): for benchmarks.
#[pyfunction]
#[pyo3(signature = (region, positions, repeats=Whole::from(5), threads=None),
    text_signature = "(region, positions, repeats=5, threads=None)")]
pub(crate) fn time_partition(
    py: Python<'_>,
    region: Bound<'_, PyAny>,
    positions: Bound<'_, PyAny>,
    repeats: Whole,
    threads: Option<Whole>,
) -> PyResult<Vec<f64>> {
    let repeats = non_negative(py, &repeats, "repeats")? as usize;
    let threads = threads
        .map(|t| non_negative(py, &t, "threads"))
        .transpose()?
        .map(|t| t as usize);
    let (region, pts) = partition_inputs(py, &region, &positions)?;
    if repeats > 100_000 {
        return Err(param_error(
            py,
            "repeats",
            format!("at most 100000, got {repeats}"),
        ));
    }
    let pool = match threads {
        Some(0) => return Err(param_error(py, "threads", "must be at least 1")),
        Some(t) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| param_error(py, "threads", e.to_string()))?,
        ),
        None => None,
    };
    guarded(py, move || {
        let once = || {
            let start = Instant::now();
            let cells = crate::partition::voronoi_cells(&region, &pts);
            let dt = start.elapsed().as_secs_f64();
            drop(cells);
            dt
        };
        (0..repeats)
            .map(|_| match &pool {
                Some(p) => p.install(once),
                None => once(),
            })
            .collect()
    })
}

pub(crate) fn partition_inputs(
    py: Python<'_>,
    region: &Bound<'_, PyAny>,
    positions: &Bound<'_, PyAny>,
) -> PyResult<(ConvexRegion, Vec<Vec2>)> {
    let region = region_from_py(region)?;
    let pts = points(positions, "positions")?;
    crate::partition::validate_positions(&region, &pts).or_raise(py)?;
    Ok((region, pts))
}

/// The presets: a list of (name, description).
#[pyfunction]
pub(crate) fn presets() -> Vec<(&'static str, &'static str)> {
    PRESETS.to_vec()
}
