//! `Scenario`: the dict and keyword forms, TOML, presets.

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::controller::ControllerParams;
use crate::density::Density;
use crate::geometry::Vec2;
use crate::grid::Neighbourhood;
use crate::objective::HeadingMode;
use crate::scenario::{RobotStart, Scenario};

use super::convert::*;
use super::errors::*;

pub(crate) const SCENARIO_KEYS: &[&str] = &[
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
pub(crate) fn scenario_from_dict(d: &Bound<'_, PyDict>) -> PyResult<Scenario> {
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
pub(crate) struct PyScenario {
    pub(crate) inner: Scenario,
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
        self.inner.time_optimal_rate()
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
