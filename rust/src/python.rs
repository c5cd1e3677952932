//! Python bindings (`discoverage._core`): conversions and error mapping only, no logic.
//!
//! Arrays come in through `numpy` without copies where the dtype already matches (any
//! strides are read correctly), and go out as arrays that take over Rust's buffers.
//! Heavy calls release the GIL.

use std::time::{Duration, Instant};

use numpy::ndarray::{Array2, Array3};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2,
    PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::batch::{run_batch as core_run_batch, BatchControl};
use crate::controller::{Controller, ControllerParams, Decision};
use crate::density::Density;
use crate::error::Error;
use crate::frontier::Frontier;
use crate::geometry::{ConvexRegion, Vec2};
use crate::grid::{state, GridMap, GridSpec, Neighbourhood};
use crate::objective::{self as core_objective, HeadingMode};
use crate::partition::Cell;
use crate::scenario::{RobotStart, Scenario, PRESETS};
use crate::simulation::{EndReason, History, Simulation, Summary};

// ---------------------------------------------------------------------------------------
// Errors: each kind maps to one class of `discoverage.errors`.

fn to_pyerr(py: Python<'_>, e: Error) -> PyErr {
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
fn guarded<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)))
        .map_err(|payload| internal_error(py, &payload))
}

fn internal_error(py: Python<'_>, payload: &Box<dyn std::any::Any + Send>) -> PyErr {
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

trait OrRaise<T> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> OrRaise<T> for crate::error::Result<T> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_pyerr(py, e))
    }
}

fn param_error(py: Python<'_>, name: &str, reason: impl Into<String>) -> PyErr {
    to_pyerr(py, Error::param(name, reason))
}

/// A count given as a Python int: negative is an error naming the parameter.
fn non_negative(py: Python<'_>, value: i64, name: &str) -> PyResult<u64> {
    u64::try_from(value).map_err(|_| param_error(py, name, format!("must be >= 0, got {value}")))
}

// ---------------------------------------------------------------------------------------
// Array conversions.

/// An `(n, 2)` array-like of finite-or-not floats (finiteness is the core's to judge).
fn points(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Vec2>> {
    let py = obj.py();
    if obj.len().is_ok_and(|n| n == 0) {
        return Ok(Vec::new()); // an empty list or (0,)-shaped array: no points
    }
    let arr: PyArrayLike2<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        param_error(
            py,
            name,
            "must be an array of shape (n, 2) of numbers (metres)",
        )
    })?;
    let view = arr.as_array();
    if view.ncols() != 2 {
        return Err(param_error(
            py,
            name,
            format!(
                "must have shape (n, 2), got ({}, {})",
                view.nrows(),
                view.ncols()
            ),
        ));
    }
    Ok(view
        .rows()
        .into_iter()
        .map(|r| Vec2::new(r[0], r[1]))
        .collect())
}

fn values1(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let py = obj.py();
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(vec![x]);
    }
    let arr: PyArrayLike1<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|_| param_error(py, name, "must be a 1-D array of numbers"))?;
    Ok(arr.as_array().iter().copied().collect())
}

fn point(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec2> {
    let py = obj.py();
    let v = values1(obj, name)?;
    if v.len() != 2 {
        return Err(param_error(
            py,
            name,
            format!("must be a pair (x, y), got {} values", v.len()),
        ));
    }
    Ok(Vec2::new(v[0], v[1]))
}

fn points_to_py<'py>(py: Python<'py>, pts: &[Vec2]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = pts.iter().flat_map(|p| [p.x, p.y]).collect();
    Array2::from_shape_vec((pts.len(), 2), flat)
        .map(|a| a.into_pyarray(py))
        .unwrap_or_else(|_| PyArray2::zeros(py, [0, 2], false))
}

fn cells_to_py<'py>(py: Python<'py>, cells: &[Cell]) -> PyResult<Bound<'py, PyList>> {
    PyList::new(
        py,
        cells.iter().map(|c| points_to_py(py, c.polygon.vertices())),
    )
}

fn states_to_py<'py>(py: Python<'py>, grid: &GridMap) -> Bound<'py, PyArray2<u8>> {
    let spec = grid.spec();
    Array2::from_shape_vec((spec.ny, spec.nx), grid.states().to_vec())
        .map(|a| a.into_pyarray(py))
        .unwrap_or_else(|_| PyArray2::zeros(py, [0, 0], false))
}

/// The density from Python: None / "uniform", a dict with `kind`, or a 2-D array (grid).
fn density_from_py(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Density> {
    let Some(obj) = obj else {
        return Ok(Density::Uniform);
    };
    let py = obj.py();
    if obj.is_none() {
        return Ok(Density::Uniform);
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return match s.to_str()? {
            "uniform" => Ok(Density::Uniform),
            other => Err(param_error(
                py,
                "density",
                format!("a string density must be \"uniform\", got {other:?}"),
            )),
        };
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let kind: String = match d.get_item("kind")? {
            Some(k) => k
                .extract()
                .map_err(|_| param_error(py, "density.kind", "must be a string"))?,
            None => return Err(param_error(py, "density.kind", "is missing")),
        };
        let known: &[&str] = match kind.as_str() {
            "uniform" => &["kind"],
            "gaussian_mixture" => &["kind", "centres", "sigma", "scale"],
            "grid" => &["kind", "values"],
            other => {
                return Err(param_error(
                    py,
                    "density.kind",
                    format!("must be \"uniform\", \"gaussian_mixture\" or \"grid\", got {other:?}"),
                ))
            }
        };
        for key in d.keys() {
            let key: String = key.extract()?;
            if !known.contains(&key.as_str()) {
                return Err(param_error(
                    py,
                    &format!("density.{key}"),
                    format!("is not a key of a {kind} density"),
                ));
            }
        }
        let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
            d.get_item(k)?
                .ok_or_else(|| param_error(py, &format!("density.{k}"), "is missing"))
        };
        return match kind.as_str() {
            "uniform" => Ok(Density::Uniform),
            "gaussian_mixture" => Ok(Density::GaussianMixture {
                centres: points(&get("centres")?, "density.centres")?,
                sigma: get("sigma")?
                    .extract()
                    .map_err(|_| param_error(py, "density.sigma", "must be a number"))?,
                scale: match d.get_item("scale")? {
                    Some(s) => s
                        .extract()
                        .map_err(|_| param_error(py, "density.scale", "must be a number"))?,
                    None => 1.0,
                },
            }),
            _ => grid_density(&get("values")?),
        };
    }
    grid_density(obj)
}

fn grid_density(obj: &Bound<'_, PyAny>) -> PyResult<Density> {
    let py = obj.py();
    let arr: PyArrayLike2<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        param_error(
            py,
            "density",
            "must be None, \"uniform\", a dict with \"kind\", or a 2-D array of shape (ny, nx)",
        )
    })?;
    let view = arr.as_array();
    Ok(Density::Grid {
        values: view.iter().copied().collect(),
        ny: view.nrows(),
        nx: view.ncols(),
    })
}

fn density_to_py<'py>(py: Python<'py>, d: &Density) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("kind", d.kind())?;
    match d {
        Density::Uniform => {}
        Density::GaussianMixture {
            centres,
            sigma,
            scale,
        } => {
            out.set_item("centres", points_to_py(py, centres))?;
            out.set_item("sigma", sigma)?;
            out.set_item("scale", scale)?;
        }
        Density::Grid { values, ny, nx } => {
            let a = Array2::from_shape_vec((*ny, *nx), values.clone())
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            out.set_item("values", a.into_pyarray(py))?;
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Scenario.

const SCENARIO_KEYS: &[&str] = &[
    "name",
    "region",
    "robots",
    "headings",
    "density",
    "resolution",
    "vision_radius",
    "speed",
    "theta",
    "sigma",
    "heading_mode",
    "neighbourhood",
    "stay_in_cell",
    "robot_radius",
    "max_iterations",
    "stall_iterations",
];

/// Builds a scenario from the keys of its dict form (robots either as a list of
/// `{"position", "heading"}` dicts or as an `(n, 2)` array plus `headings`).
fn scenario_from_dict(d: &Bound<'_, PyDict>) -> PyResult<Scenario> {
    let py = d.py();
    for key in d.keys() {
        let key: String = key
            .extract()
            .map_err(|_| PyValueError::new_err("scenario keys must be strings"))?;
        if !SCENARIO_KEYS.contains(&key.as_str()) {
            return Err(param_error(
                py,
                &key,
                format!(
                    "is not a scenario parameter; known: {}",
                    SCENARIO_KEYS.join(", ")
                ),
            ));
        }
    }
    let item = |k: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        Ok(d.get_item(k)?.filter(|v| !v.is_none()))
    };
    let region = points(
        &item("region")?.ok_or_else(|| param_error(py, "region", "is required"))?,
        "region",
    )?;
    let robots_obj = item("robots")?.ok_or_else(|| param_error(py, "robots", "is required"))?;
    let mut robots = Vec::new();
    let dict_list = robots_obj
        .cast::<PyList>()
        .ok()
        .filter(|l| l.iter().next().is_some_and(|x| x.cast::<PyDict>().is_ok()));
    if let Some(list) = dict_list {
        for (i, r) in list.iter().enumerate() {
            let r = r
                .cast::<PyDict>()
                .map_err(|_| param_error(py, "robots", format!("entry {i} is not a dict")))?;
            for key in r.keys() {
                let key: String = key.extract().unwrap_or_default();
                if key != "position" && key != "heading" {
                    return Err(param_error(
                        py,
                        &format!("robots.{key}"),
                        format!("robot {i}: not a robot key (position, heading)"),
                    ));
                }
            }
            let position = point(
                &r.get_item("position")?.ok_or_else(|| {
                    param_error(py, "robots.position", format!("robot {i}: missing"))
                })?,
                "robots.position",
            )?;
            let heading = match r.get_item("heading")? {
                Some(h) => h
                    .extract()
                    .map_err(|_| param_error(py, "robots.heading", "must be a number"))?,
                None => 0.0,
            };
            robots.push(RobotStart { position, heading });
        }
        // `replace(headings=...)` on the dict form: the new headings win.
        if let Some(h) = item("headings")? {
            let headings = values1(&h, "headings")?;
            if headings.len() != robots.len() {
                return Err(param_error(
                    py,
                    "headings",
                    format!("has {} entries for {} robots", headings.len(), robots.len()),
                ));
            }
            for (r, h) in robots.iter_mut().zip(headings) {
                r.heading = h;
            }
        }
    } else {
        let positions = points(&robots_obj, "robots")?;
        let headings = match item("headings")? {
            Some(h) => values1(&h, "headings")?,
            None => vec![0.0; positions.len()],
        };
        if headings.len() != positions.len() {
            return Err(param_error(
                py,
                "headings",
                format!(
                    "has {} entries for {} robots",
                    headings.len(),
                    positions.len()
                ),
            ));
        }
        robots = positions
            .into_iter()
            .zip(headings)
            .map(|(position, heading)| RobotStart { position, heading })
            .collect();
    }
    fn num<T: for<'a> FromPyObject<'a, 'a>>(
        py: Python<'_>,
        v: Option<Bound<'_, PyAny>>,
        name: &str,
        default: T,
        what: &str,
    ) -> PyResult<T> {
        match v {
            Some(v) => v
                .extract::<T>()
                .map_err(|_| param_error(py, name, format!("must be {what}"))),
            None => Ok(default),
        }
    }
    let defaults = Scenario::paper_defaults("", &[], Density::Uniform);
    let c = &defaults.controller;
    let heading_mode: String = num(
        py,
        item("heading_mode")?,
        "heading_mode",
        "local".into(),
        "a string",
    )?;
    let neighbourhood: i64 = num(py, item("neighbourhood")?, "neighbourhood", 8, "4 or 8")?;
    let max_iterations: i64 = num(
        py,
        item("max_iterations")?,
        "max_iterations",
        defaults.max_iterations as i64,
        "a whole number",
    )?;
    let stall_iterations: i64 = num(
        py,
        item("stall_iterations")?,
        "stall_iterations",
        defaults.stall_iterations as i64,
        "a whole number",
    )?;
    if max_iterations < 0 {
        return Err(param_error(py, "max_iterations", "must be >= 0"));
    }
    if stall_iterations < 1 {
        return Err(param_error(py, "stall_iterations", "must be at least 1"));
    }
    let scenario = Scenario {
        name: num(py, item("name")?, "name", String::new(), "a string")?,
        region: region.iter().map(|p| [p.x, p.y]).collect(),
        density: density_from_py(item("density")?.as_ref())?,
        robots,
        resolution: num(
            py,
            item("resolution")?,
            "resolution",
            defaults.resolution,
            "a number",
        )?,
        vision_radius: num(
            py,
            item("vision_radius")?,
            "vision_radius",
            defaults.vision_radius,
            "a number",
        )?,
        controller: ControllerParams {
            theta: num(py, item("theta")?, "theta", c.theta, "a number")?,
            sigma: num(py, item("sigma")?, "sigma", c.sigma, "a number")?,
            speed: num(py, item("speed")?, "speed", c.speed, "a number")?,
            heading_mode: HeadingMode::from_name(&heading_mode).or_raise(py)?,
            stay_in_cell: num(
                py,
                item("stay_in_cell")?,
                "stay_in_cell",
                true,
                "True or False",
            )?,
            robot_radius: num(py, item("robot_radius")?, "robot_radius", 0.0, "a number")?,
        },
        neighbourhood: Neighbourhood::from_size(neighbourhood).or_raise(py)?,
        max_iterations: max_iterations as u64,
        stall_iterations: stall_iterations as u64,
    };
    scenario.validate().or_raise(py)?;
    Ok(scenario)
}

/// A complete description of one exploration run: region, density, robots, parameters.
#[pyclass(
    name = "Scenario",
    module = "discoverage._core",
    frozen,
    eq,
    skip_from_py_object
)]
#[derive(Clone, PartialEq)]
struct PyScenario {
    inner: Scenario,
}

#[pymethods]
impl PyScenario {
    #[new]
    #[pyo3(signature = (region, robots, **kwargs))]
    fn new(
        py: Python<'_>,
        region: Bound<'_, PyAny>,
        robots: Bound<'_, PyAny>,
        kwargs: Option<Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let d = match kwargs {
            Some(k) => k.copy()?,
            None => PyDict::new(py),
        };
        d.set_item("region", region)?;
        d.set_item("robots", robots)?;
        Ok(PyScenario {
            inner: scenario_from_dict(&d)?,
        })
    }

    /// The preset called `name` (`discoverage.presets()` lists them).
    #[staticmethod]
    fn preset(py: Python<'_>, name: &str) -> PyResult<Self> {
        Ok(PyScenario {
            inner: Scenario::preset(name).or_raise(py)?,
        })
    }

    /// Reads a scenario from TOML text.
    #[staticmethod]
    fn from_toml_str(py: Python<'_>, text: &str) -> PyResult<Self> {
        Ok(PyScenario {
            inner: Scenario::from_toml_str(text).or_raise(py)?,
        })
    }

    /// Reads a scenario file (TOML).
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        Ok(PyScenario {
            inner: Scenario::from_toml_file(&path).or_raise(py)?,
        })
    }

    /// A scenario from its dict form (as `to_dict` returns).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        Ok(PyScenario {
            inner: scenario_from_dict(d)?,
        })
    }

    /// The scenario as TOML text (reads back identical).
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The scenario as a dict of plain values and arrays.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner;
        let c = &s.controller;
        let d = PyDict::new(py);
        d.set_item("name", &s.name)?;
        d.set_item("region", self.region(py))?;
        let robots = PyList::empty(py);
        for r in &s.robots {
            let rd = PyDict::new(py);
            rd.set_item("position", (r.position.x, r.position.y))?;
            rd.set_item("heading", r.heading)?;
            robots.append(rd)?;
        }
        d.set_item("robots", robots)?;
        d.set_item("density", density_to_py(py, &s.density)?)?;
        d.set_item("resolution", s.resolution)?;
        d.set_item("vision_radius", s.vision_radius)?;
        d.set_item("speed", c.speed)?;
        d.set_item("theta", c.theta)?;
        d.set_item("sigma", c.sigma)?;
        d.set_item("heading_mode", c.heading_mode.name())?;
        d.set_item("neighbourhood", s.neighbourhood.size())?;
        d.set_item("stay_in_cell", c.stay_in_cell)?;
        d.set_item("robot_radius", c.robot_radius)?;
        d.set_item("max_iterations", s.max_iterations)?;
        d.set_item("stall_iterations", s.stall_iterations)?;
        Ok(d)
    }

    /// The same scenario with `count` robots at seeded random start positions (uniform in
    /// the region, at least `min_separation` metres apart, random headings).
    #[pyo3(signature = (count, seed, min_separation=None))]
    fn random_starts(
        &self,
        py: Python<'_>,
        count: i64,
        seed: Bound<'_, PyAny>,
        min_separation: Option<f64>,
    ) -> PyResult<Self> {
        let count = non_negative(py, count, "count")? as usize;
        let seed: u64 = seed
            .extract()
            .map_err(|_| param_error(py, "seed", "must be a whole number from 0 to 2**64 - 1"))?;
        let sep = min_separation.unwrap_or(self.inner.resolution);
        let base = &self.inner;
        let inner = guarded(py, move || base.with_random_starts(count, seed, sep))?.or_raise(py)?;
        Ok(PyScenario { inner })
    }

    /// A copy with some parameters changed, e.g. `s.replace(theta=0.8)`.
    #[pyo3(signature = (**changes))]
    fn replace(&self, py: Python<'_>, changes: Option<Bound<'_, PyDict>>) -> PyResult<Self> {
        let d = self.to_dict(py)?;
        if let Some(changes) = changes {
            if changes.contains("robots")? && !changes.contains("headings")? {
                d.del_item("robots")?;
            }
            d.update(changes.as_mapping())?;
        }
        Ok(PyScenario {
            inner: scenario_from_dict(&d)?,
        })
    }

    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }
    /// Corners of the region as given, shape (k, 2), metres.
    #[getter]
    fn region<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let pts: Vec<Vec2> = self
            .inner
            .region
            .iter()
            .map(|c| Vec2::new(c[0], c[1]))
            .collect();
        points_to_py(py, &pts)
    }
    /// Start positions, shape (n, 2), metres.
    #[getter]
    fn robot_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let pts: Vec<Vec2> = self.inner.robots.iter().map(|r| r.position).collect();
        points_to_py(py, &pts)
    }
    /// Start headings, shape (n,), radians.
    #[getter]
    fn robot_headings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let h: Vec<f64> = self.inner.robots.iter().map(|r| r.heading).collect();
        PyArray1::from_vec(py, h)
    }
    #[getter]
    fn num_robots(&self) -> usize {
        self.inner.robots.len()
    }
    #[getter]
    fn density<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        density_to_py(py, &self.inner.density)
    }
    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.resolution
    }
    #[getter]
    fn vision_radius(&self) -> f64 {
        self.inner.vision_radius
    }
    #[getter]
    fn speed(&self) -> f64 {
        self.inner.controller.speed
    }
    #[getter]
    fn theta(&self) -> f64 {
        self.inner.controller.theta
    }
    #[getter]
    fn sigma(&self) -> f64 {
        self.inner.controller.sigma
    }
    #[getter]
    fn heading_mode(&self) -> &'static str {
        self.inner.controller.heading_mode.name()
    }
    #[getter]
    fn neighbourhood(&self) -> u32 {
        self.inner.neighbourhood.size()
    }
    #[getter]
    fn stay_in_cell(&self) -> bool {
        self.inner.controller.stay_in_cell
    }
    #[getter]
    fn robot_radius(&self) -> f64 {
        self.inner.controller.robot_radius
    }
    #[getter]
    fn max_iterations(&self) -> u64 {
        self.inner.max_iterations
    }
    #[getter]
    fn stall_iterations(&self) -> u64 {
        self.inner.stall_iterations
    }
    /// Shape of the map grid, (ny, nx).
    #[getter]
    fn grid_shape(&self, py: Python<'_>) -> PyResult<(usize, usize)> {
        let (_, spec) = self.inner.validate().or_raise(py)?;
        Ok((spec.ny, spec.nx))
    }
    /// The paper's time-optimal exploration rate 2 N v r / A, cells per iteration.
    #[getter]
    fn time_optimal_rate(&self) -> f64 {
        let s = &self.inner;
        2.0 * s.robots.len() as f64 * s.controller.speed * s.vision_radius
            / (s.resolution * s.resolution)
    }
    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, robots={}, region corners={}, density={})",
            self.inner.name,
            self.inner.robots.len(),
            self.inner.region.len(),
            self.inner.density.kind()
        )
    }
}

// ---------------------------------------------------------------------------------------
// Simulation and its result.

/// One exploration run: `step()` or `run()`, and read access to the state.
#[pyclass(name = "Simulation", module = "discoverage._core")]
struct PySimulation {
    inner: Simulation,
}

/// How long `run()` works without the GIL before it looks for Ctrl-C.
const SIGNAL_CHECK: Duration = Duration::from_millis(50);

#[pymethods]
impl PySimulation {
    #[new]
    fn new(py: Python<'_>, scenario: &PyScenario) -> PyResult<Self> {
        let s = scenario.inner.clone();
        let inner = guarded(py, move || Simulation::new(&s))?.or_raise(py)?;
        Ok(PySimulation { inner })
    }

    /// One iteration (decide, move, sense). Returns the end reason once the run is over,
    /// else None.
    fn step(&mut self, py: Python<'_>) -> PyResult<Option<&'static str>> {
        let sim = &mut self.inner;
        Ok(guarded(py, move || sim.step())?.map(EndReason::name))
    }

    /// Runs until the run ends (or `max_steps` more iterations), then returns the result.
    /// Ctrl-C raises KeyboardInterrupt within a fraction of a second; the simulation stays
    /// usable.
    #[pyo3(signature = (max_steps=None))]
    fn run(&mut self, py: Python<'_>, max_steps: Option<i64>) -> PyResult<PyRunResult> {
        let mut left = match max_steps {
            Some(k) => non_negative(py, k, "max_steps")?,
            None => u64::MAX,
        };
        while left > 0 && self.inner.end_reason().is_none() {
            let sim = &mut self.inner;
            let done = guarded(py, || {
                let start = Instant::now();
                while left > 0 && start.elapsed() < SIGNAL_CHECK {
                    left -= 1;
                    if sim.step().is_some() {
                        return true;
                    }
                }
                false
            })?;
            py.check_signals()?;
            if done {
                break;
            }
        }
        self.result(py)
    }

    /// Marks as explored every cell within `radius` metres (default: the vision radius) of
    /// each of `points` (n, 2): prior knowledge of the map. Returns the number of cells
    /// newly explored.
    #[pyo3(signature = (points, radius=None))]
    fn reveal(
        &mut self,
        py: Python<'_>,
        points: Bound<'_, PyAny>,
        radius: Option<f64>,
    ) -> PyResult<usize> {
        let pts = self::points(&points, "points")?;
        let sim = &mut self.inner;
        guarded(py, move || sim.reveal(&pts, radius))?.or_raise(py)
    }

    /// Runs up to `steps` iterations with each phase timed; returns a dict of arrays of
    /// seconds per iteration: partition, ownership, heading, motion, sensing, total.
    fn profile<'py>(&mut self, py: Python<'py>, steps: i64) -> PyResult<Bound<'py, PyDict>> {
        let steps = non_negative(py, steps, "steps")?;
        let sim = &mut self.inner;
        let rows = guarded(py, move || {
            sim.set_profiling(true);
            let mut rows = Vec::new();
            for _ in 0..steps {
                if sim.end_reason().is_some() {
                    break;
                }
                let start = Instant::now();
                sim.step();
                let total = start.elapsed().as_secs_f64();
                if let Some(t) = sim.last_phase_times() {
                    rows.push([
                        t.partition,
                        t.ownership,
                        t.heading,
                        t.motion,
                        t.sensing,
                        total,
                    ]);
                }
            }
            sim.set_profiling(false);
            rows
        })?;
        let out = PyDict::new(py);
        let names = [
            "partition",
            "ownership",
            "heading",
            "motion",
            "sensing",
            "total",
        ];
        for (k, name) in names.iter().enumerate() {
            out.set_item(
                *name,
                PyArray1::from_vec(py, rows.iter().map(|r| r[k]).collect()),
            )?;
        }
        Ok(out)
    }

    /// The result so far (metrics per iteration, trajectories, summary).
    fn result(&self, py: Python<'_>) -> PyResult<PyRunResult> {
        PyRunResult::from_simulation(py, &self.inner)
    }

    /// The scenario being run.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.inner.scenario().clone(),
        }
    }
    #[getter]
    fn iteration(&self) -> usize {
        self.inner.iteration()
    }
    /// "complete", "max_iterations", "stalled", or None while the run goes on.
    #[getter]
    fn end_reason(&self) -> Option<&'static str> {
        self.inner.end_reason().map(EndReason::name)
    }
    #[getter]
    fn done(&self) -> bool {
        self.inner.end_reason().is_some()
    }
    /// Robot positions, shape (n, 2), metres.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_to_py(py, self.inner.positions())
    }
    /// Robot headings, shape (n,), radians.
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.headings().to_vec())
    }
    /// Cell states, shape (ny, nx), uint8: 0 unknown, 1 free, 2 obstacle, 3 frontier.
    /// A snapshot (the simulation keeps running on its own copy).
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u8>> {
        states_to_py(py, self.inner.grid())
    }
    /// Lower-left corner of cell (0, 0), metres.
    #[getter]
    fn origin(&self) -> (f64, f64) {
        let o = self.inner.grid().spec().origin;
        (o.x, o.y)
    }
    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.grid().spec().resolution
    }
    /// Voronoi cells of the robots at their current positions: a list of (k, 2) arrays.
    #[getter]
    fn cells<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        cells_to_py(py, &self.inner.cells())
    }
    /// Linear indices (row-major) of the frontier cells, increasing.
    #[getter]
    fn frontier_indices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_vec(py, self.inner.frontier().cells().to_vec())
    }
    /// Centres of the frontier cells, shape (f, 2), metres.
    #[getter]
    fn frontier<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let spec = self.inner.grid().spec();
        let pts: Vec<Vec2> = self
            .inner
            .frontier()
            .cells()
            .iter()
            .map(|&c| spec.centre(c as usize))
            .collect();
        points_to_py(py, &pts)
    }
    /// The robot owning each frontier cell (order of `frontier`).
    #[getter]
    fn frontier_owners<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_vec(py, self.inner.frontier_owners())
    }
    /// Which robots fell back to centroidal search in the last iteration, shape (n,).
    #[getter]
    fn fallback<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let f = self.inner.last_decision().map_or_else(
            || vec![false; self.inner.positions().len()],
            |d| d.fallback.clone(),
        );
        PyArray1::from_vec(py, f)
    }
    #[getter]
    fn explored_fraction(&self) -> f64 {
        self.inner
            .history()
            .metrics
            .last()
            .map_or(0.0, |m| m.explored_fraction)
    }
    #[getter]
    fn cells_in_region(&self) -> usize {
        self.inner.region_cells()
    }
    fn __repr__(&self) -> String {
        format!(
            "Simulation(scenario={:?}, iteration={}, explored={:.4}, end_reason={:?})",
            self.inner.scenario().name,
            self.inner.iteration(),
            self.explored_fraction(),
            self.end_reason()
        )
    }
}

/// What a run recorded: arrays indexed by iteration (index 0 is the start, after the
/// initial sensing), trajectories, and the summary figures.
#[pyclass(name = "RunResult", module = "discoverage._core", frozen)]
struct PyRunResult {
    #[pyo3(get)]
    explored_fraction: Py<PyArray1<f64>>,
    #[pyo3(get)]
    explored_cells: Py<PyArray1<u64>>,
    #[pyo3(get)]
    newly_explored: Py<PyArray1<u64>>,
    #[pyo3(get)]
    frontier_cells: Py<PyArray1<u64>>,
    #[pyo3(get)]
    fallback_robots: Py<PyArray1<u64>>,
    #[pyo3(get)]
    min_distance: Py<PyArray1<f64>>,
    /// (K+1, n, 2)
    #[pyo3(get)]
    positions: Py<PyArray3<f64>>,
    /// (K+1, n)
    #[pyo3(get)]
    headings: Py<PyArray2<f64>>,
    #[pyo3(get)]
    iterations: usize,
    #[pyo3(get)]
    end_reason: Option<&'static str>,
    #[pyo3(get)]
    cells_in_region: usize,
    #[pyo3(get)]
    scenario: Py<PyScenario>,
    summary: Py<PyDict>,
}

impl PyRunResult {
    fn from_simulation(py: Python<'_>, sim: &Simulation) -> PyResult<Self> {
        let summary = sim.summary();
        Self::from_parts(
            py,
            sim.scenario(),
            sim.history(),
            &summary,
            sim.region_cells(),
        )
    }

    fn from_parts(
        py: Python<'_>,
        scenario: &Scenario,
        h: &History,
        s: &Summary,
        region_cells: usize,
    ) -> PyResult<Self> {
        let m = &h.metrics;
        let col_f = |f: fn(&crate::simulation::IterationMetrics) -> f64| {
            PyArray1::from_vec(py, m.iter().map(f).collect()).unbind()
        };
        let col_u = |f: fn(&crate::simulation::IterationMetrics) -> usize| {
            PyArray1::from_vec(py, m.iter().map(|r| f(r) as u64).collect()).unbind()
        };
        let k = h.positions.len();
        let n = scenario.robots.len();
        let flat: Vec<f64> = h
            .positions
            .iter()
            .flat_map(|ps| ps.iter().flat_map(|p| [p.x, p.y]))
            .collect();
        let positions = Array3::from_shape_vec((k, n, 2), flat)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py)
            .unbind();
        let headings = Array2::from_shape_vec((k, n), h.headings.concat())
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py)
            .unbind();
        let summary = PyDict::new(py);
        summary.set_item("scenario", &scenario.name)?;
        summary.set_item("robots", n)?;
        summary.set_item("iterations", s.iterations)?;
        summary.set_item("end_reason", s.end_reason.map(EndReason::name))?;
        summary.set_item("explored_fraction", s.explored_fraction)?;
        summary.set_item("cells_in_region", region_cells)?;
        for (level, at) in s.iterations_to {
            summary.set_item(format!("iterations_to_{level}"), at)?;
        }
        summary.set_item("mean_newly_explored", s.mean_newly_explored)?;
        summary.set_item("time_optimal_rate", s.time_optimal_rate)?;
        summary.set_item("path_lengths", s.path_lengths.clone())?;
        summary.set_item(
            "min_distance",
            s.min_distance.is_finite().then_some(s.min_distance),
        )?;
        Ok(PyRunResult {
            explored_fraction: col_f(|r| r.explored_fraction),
            explored_cells: col_u(|r| r.explored_cells),
            newly_explored: col_u(|r| r.newly_explored),
            frontier_cells: col_u(|r| r.frontier_cells),
            fallback_robots: col_u(|r| r.fallback_robots),
            min_distance: col_f(|r| r.min_distance),
            positions,
            headings,
            iterations: s.iterations,
            end_reason: s.end_reason.map(EndReason::name),
            cells_in_region: region_cells,
            scenario: Py::new(
                py,
                PyScenario {
                    inner: scenario.clone(),
                },
            )?,
            summary: summary.unbind(),
        })
    }
}

#[pymethods]
impl PyRunResult {
    /// The summary figures as a dict (a fresh copy each call).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.summary.bind(py).copy()
    }
    fn __repr__(&self) -> String {
        format!(
            "RunResult(iterations={}, end_reason={:?})",
            self.iterations, self.end_reason
        )
    }
}

// ---------------------------------------------------------------------------------------
// Controller for a robot stack with its own map.

/// DisCoverage's decision for a robot stack that brings its own occupancy grid.
#[pyclass(name = "Controller", module = "discoverage._core", frozen)]
struct PyController {
    inner: Controller,
    neighbourhood: Neighbourhood,
    free_threshold: i64,
    occupied_threshold: i64,
}

/// What the controller decided.
#[pyclass(name = "ControlDecision", module = "discoverage._core", frozen)]
struct PyDecision {
    /// New headings, (n,), radians in (-pi, pi].
    #[pyo3(get)]
    headings: Py<PyArray1<f64>>,
    /// Robots that fell back to centroidal search, (n,) bool.
    #[pyo3(get)]
    fallback: Py<PyArray1<bool>>,
    /// Targets (n, 2): the centroid for fallback robots, one step ahead for the others.
    #[pyo3(get)]
    targets: Py<PyArray2<f64>>,
    /// Positions after one step of length `speed`, cut at each robot's cell, (n, 2).
    #[pyo3(get)]
    next_positions: Py<PyArray2<f64>>,
    /// Voronoi cells, a list of (k, 2) arrays.
    #[pyo3(get)]
    cells: Py<PyList>,
    /// Frontier cell centres found in the grid, (f, 2), and their owners (f,).
    #[pyo3(get)]
    frontier: Py<PyArray2<f64>>,
    #[pyo3(get)]
    frontier_owners: Py<PyArray1<u32>>,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (region, *, density=None, theta=0.5, sigma=2.0, speed=0.4,
        heading_mode="local", neighbourhood=8, stay_in_cell=true, robot_radius=0.0,
        free_threshold=25, occupied_threshold=65))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        region: Bound<'_, PyAny>,
        density: Option<Bound<'_, PyAny>>,
        theta: f64,
        sigma: f64,
        speed: f64,
        heading_mode: &str,
        neighbourhood: i64,
        stay_in_cell: bool,
        robot_radius: f64,
        free_threshold: i64,
        occupied_threshold: i64,
    ) -> PyResult<Self> {
        let corners: Vec<[f64; 2]> = points(&region, "region")?
            .iter()
            .map(|p| [p.x, p.y])
            .collect();
        let region = ConvexRegion::new(&corners).or_raise(py)?;
        if !(0..=100).contains(&free_threshold) {
            return Err(param_error(py, "free_threshold", "must be in 0..=100"));
        }
        if !(free_threshold < occupied_threshold && occupied_threshold <= 100) {
            return Err(param_error(
                py,
                "occupied_threshold",
                "must be in free_threshold+1..=100",
            ));
        }
        let params = ControllerParams {
            theta,
            sigma,
            speed,
            heading_mode: HeadingMode::from_name(heading_mode).or_raise(py)?,
            stay_in_cell,
            robot_radius,
        };
        let density = density_from_py(density.as_ref())?;
        Ok(PyController {
            inner: Controller::new(region, density, params).or_raise(py)?,
            neighbourhood: Neighbourhood::from_size(neighbourhood).or_raise(py)?,
            free_threshold,
            occupied_threshold,
        })
    }

    /// Decides new headings from an occupancy grid in the ROS `nav_msgs/OccupancyGrid`
    /// convention: shape (height, width), row 0 at `origin` (the lower-left corner), values
    /// -1 unknown, 0..=100 occupancy probability (<= free_threshold free, >=
    /// occupied_threshold occupied, between: unknown). Cells outside the region are ignored.
    #[pyo3(signature = (occupancy, origin, resolution, positions, headings=None))]
    fn decide(
        &self,
        py: Python<'_>,
        occupancy: Bound<'_, PyAny>,
        origin: Bound<'_, PyAny>,
        resolution: f64,
        positions: Bound<'_, PyAny>,
        headings: Option<Bound<'_, PyAny>>,
    ) -> PyResult<PyDecision> {
        let np = py.import("numpy")?;
        let arr = np.call_method1("asarray", (&occupancy,))?;
        let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
        if kind != "i" && kind != "u" {
            return Err(param_error(
                py,
                "occupancy",
                format!("must be an integer array (ROS int8 convention), got dtype kind {kind:?}"),
            ));
        }
        let arr = arr.call_method1("astype", ("int64",))?;
        let grid: PyReadonlyArray2<'_, i64> = arr.extract().map_err(|_| {
            param_error(
                py,
                "occupancy",
                "must be a 2-D array of shape (height, width)",
            )
        })?;
        let origin = point(&origin, "origin")?;
        let positions = points(&positions, "positions")?;
        let headings = match headings {
            Some(h) => values1(&h, "headings")?,
            None => vec![0.0; positions.len()],
        };
        let view = grid.as_array();
        let spec = GridSpec::new(origin, resolution, view.ncols(), view.nrows()).or_raise(py)?;
        let mut states = Vec::with_capacity(spec.len());
        for (iy, row) in view.rows().into_iter().enumerate() {
            for (ix, &v) in row.iter().enumerate() {
                let s = match v {
                    _ if !self.inner.region().contains(spec.centre_of(ix, iy)) => state::OBSTACLE,
                    -1 => state::UNKNOWN,
                    v if (0..=self.free_threshold).contains(&v) => state::FREE,
                    v if (self.occupied_threshold..=100).contains(&v) => state::OBSTACLE,
                    v if (0..=100).contains(&v) => state::UNKNOWN,
                    v => {
                        return Err(param_error(
                            py,
                            "occupancy",
                            format!(
                                "value {v} at row {iy}, column {ix}: values must be -1 or 0..=100"
                            ),
                        ))
                    }
                };
                states.push(s);
            }
        }
        let neighbourhood = self.neighbourhood;
        let controller = &self.inner;
        let decided = guarded(
            py,
            move || -> crate::error::Result<(Decision, Vec<Vec2>)> {
                let mut map = GridMap::from_states(spec, states)?;
                let frontier = Frontier::scan(&mut map, neighbourhood);
                let d = controller.decide(&map, frontier.cells(), &positions, &headings)?;
                let centres = frontier
                    .cells()
                    .iter()
                    .map(|&c| spec.centre(c as usize))
                    .collect();
                Ok((d, centres))
            },
        )?;
        let (d, centres) = decided.or_raise(py)?;
        Ok(PyDecision {
            headings: PyArray1::from_vec(py, d.headings).unbind(),
            fallback: PyArray1::from_vec(py, d.fallback).unbind(),
            targets: points_to_py(py, &d.targets).unbind(),
            next_positions: points_to_py(py, &d.next_positions).unbind(),
            cells: cells_to_py(py, &d.cells)?.unbind(),
            frontier: points_to_py(py, &centres).unbind(),
            frontier_owners: PyArray1::from_vec(py, d.owners).unbind(),
        })
    }

    #[getter]
    fn theta(&self) -> f64 {
        self.inner.params().theta
    }
    #[getter]
    fn sigma(&self) -> f64 {
        self.inner.params().sigma
    }
    #[getter]
    fn speed(&self) -> f64 {
        self.inner.params().speed
    }
    #[getter]
    fn heading_mode(&self) -> &'static str {
        self.inner.params().heading_mode.name()
    }
}

#[pymethods]
impl PyDecision {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!("ControlDecision(robots={})", self.headings.bind(py).len())
    }
}

// ---------------------------------------------------------------------------------------
// Functions.

/// Position, headings, frontier points and weights of the objective functions.
type ObjectiveInputs = (Vec2, Vec<f64>, Vec<Vec2>, Vec<f64>);

fn objective_inputs(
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
#[pyo3(signature = (position, headings, points, weights, theta=0.5, sigma=2.0))]
fn objective<'py>(
    py: Python<'py>,
    position: Bound<'py, PyAny>,
    headings: Bound<'py, PyAny>,
    points: Bound<'py, PyAny>,
    weights: Bound<'py, PyAny>,
    theta: f64,
    sigma: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (p, h, pts, w) = objective_inputs(&position, &headings, &points, &weights)?;
    let out = guarded(py, move || {
        core_objective::objective(p, &h, &pts, &w, theta, sigma)
    })?;
    Ok(PyArray1::from_vec(py, out.or_raise(py)?))
}

/// dH/d delta of eq. 7 (same arguments as `objective`).
#[pyfunction]
#[pyo3(signature = (position, headings, points, weights, theta=0.5, sigma=2.0))]
fn objective_derivative<'py>(
    py: Python<'py>,
    position: Bound<'py, PyAny>,
    headings: Bound<'py, PyAny>,
    points: Bound<'py, PyAny>,
    weights: Bound<'py, PyAny>,
    theta: f64,
    sigma: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (p, h, pts, w) = objective_inputs(&position, &headings, &points, &weights)?;
    let out = guarded(py, move || {
        core_objective::objective_derivative(p, &h, &pts, &w, theta, sigma)
    })?;
    Ok(PyArray1::from_vec(py, out.or_raise(py)?))
}

/// The heading search of the engine on given frontier points: the maximiser of H from
/// `previous` ("local") or the global maximiser ("global").
#[pyfunction]
#[pyo3(signature = (position, points, weights, previous=0.0, theta=0.5, sigma=2.0, mode="local"))]
#[allow(clippy::too_many_arguments)]
fn best_heading(
    py: Python<'_>,
    position: Bound<'_, PyAny>,
    points: Bound<'_, PyAny>,
    weights: Bound<'_, PyAny>,
    previous: f64,
    theta: f64,
    sigma: f64,
    mode: &str,
) -> PyResult<f64> {
    let (p, _, pts, w) = objective_inputs(&position, &PyTuple::empty(py), &points, &weights)?;
    let mode = HeadingMode::from_name(mode).or_raise(py)?;
    guarded(py, move || {
        core_objective::best_heading(p, &pts, &w, previous, theta, sigma, mode)
    })?
    .or_raise(py)
}

/// Runs every scenario to its end in parallel on `threads` threads (None: all cores), with
/// the GIL released; returns the results in order. `progress(done, total)` is called a few
/// times a second. Ctrl-C cancels the batch and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scenarios, threads=None, progress=None))]
fn run_batch(
    py: Python<'_>,
    scenarios: Vec<PyRef<'_, PyScenario>>,
    threads: Option<i64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Vec<PyRunResult>> {
    let threads = threads
        .map(|t| non_negative(py, t, "threads"))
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
            .map_err(|e| PyValueError::new_err(format!("cannot start the batch: {e}")))?
    };
    let mut interrupted = None;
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
        if let Some(cb) = &progress {
            if let Err(e) = cb.call1(py, (control.done(), total)) {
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
        .map(|r| PyRunResult::from_parts(py, &r.scenario, &r.history, &r.summary, r.region_cells))
        .collect()
}

/// The Voronoi cells of robots at `positions` (n, 2) within the convex `region`: a list of
/// (k, 2) arrays, counter-clockwise.
#[pyfunction]
fn partition<'py>(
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
#[pyo3(signature = (region, positions, repeats=5, threads=None))]
fn time_partition(
    py: Python<'_>,
    region: Bound<'_, PyAny>,
    positions: Bound<'_, PyAny>,
    repeats: i64,
    threads: Option<i64>,
) -> PyResult<Vec<f64>> {
    let repeats = non_negative(py, repeats, "repeats")? as usize;
    let threads = threads
        .map(|t| non_negative(py, t, "threads"))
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

fn partition_inputs(
    py: Python<'_>,
    region: &Bound<'_, PyAny>,
    positions: &Bound<'_, PyAny>,
) -> PyResult<(ConvexRegion, Vec<Vec2>)> {
    let corners: Vec<[f64; 2]> = points(region, "region")?
        .iter()
        .map(|p| [p.x, p.y])
        .collect();
    let region = ConvexRegion::new(&corners).or_raise(py)?;
    let pts = points(positions, "positions")?;
    let headings = vec![0.0; pts.len()];
    crate::controller::validate_robots(&region, &pts, &headings).or_raise(py)?;
    Ok((region, pts))
}

/// The presets: a list of (name, description).
#[pyfunction]
fn presets() -> Vec<(&'static str, &'static str)> {
    PRESETS.to_vec()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PySimulation>()?;
    m.add_class::<PyRunResult>()?;
    m.add_class::<PyController>()?;
    m.add_class::<PyDecision>()?;
    m.add_function(wrap_pyfunction!(objective, m)?)?;
    m.add_function(wrap_pyfunction!(objective_derivative, m)?)?;
    m.add_function(wrap_pyfunction!(best_heading, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(partition, m)?)?;
    m.add_function(wrap_pyfunction!(time_partition, m)?)?;
    Ok(())
}
