//! `Scenario`: the dict and keyword forms, TOML, presets, pickling. Every form goes through
//! the one schema (`crate::scenario::schema`, read from Python by `super::schema`).

use std::hash::{Hash, Hasher};

use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::geometry::Vec2;
use crate::scenario::{schema, MapSource, Scenario};

use super::convert::*;
use super::errors::*;
use super::maps::PyMap;
use super::schema::{density_to_py, scenario_from_py, scenario_to_py, value_to_py};

/// A complete description of one exploration run: region, density, robots, parameters.
#[pyclass(
    name = "Scenario",
    module = "discoverage._core",
    frozen,
    eq,
    hash,
    skip_from_py_object
)]
#[derive(Clone, PartialEq)]
pub(crate) struct PyScenario {
    pub(crate) inner: Scenario,
}

impl Hash for PyScenario {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.inner.hash_into(state);
    }
}

#[pymethods]
impl PyScenario {
    #[new]
    #[pyo3(signature = (region=None, robots=None, **kwargs))]
    fn new(
        py: Python<'_>,
        region: Option<Bound<'_, PyAny>>,
        robots: Option<Bound<'_, PyAny>>,
        kwargs: Option<Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let d = match kwargs {
            Some(k) => k.copy()?,
            None => PyDict::new(py),
        };
        if let Some(region) = region {
            d.set_item("region", region)?;
        }
        if let Some(robots) = robots {
            d.set_item("robots", robots)?;
        }
        Ok(PyScenario {
            inner: scenario_from_py(d.as_any())?,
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

    /// Reads a scenario file (TOML): a regular file of at most 64 MiB, read without the GIL.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let read = guarded(py, || Scenario::from_toml_file(&path))?;
        py.check_signals()?; // a Ctrl-C while the file was read comes first
        Ok(PyScenario {
            inner: read.or_raise(py)?,
        })
    }

    /// A scenario from its dict form (as `to_dict` returns, or parsed from JSON).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PyScenario {
            inner: scenario_from_py(d)?,
        })
    }

    /// The scenario as TOML text (reads back identical).
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The default of every optional key: the paper's parameters.
    #[staticmethod]
    fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        value_to_py(py, &schema::defaults())
    }

    /// The scenario as a dict of plain values (lists, floats, ints, strings): the TOML
    /// document as a dict, ready for `json.dumps`; `from_dict` reads it back equal.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        scenario_to_py(py, &self.inner, false)
    }

    /// The same scenario with `count` robots at seeded random start positions (uniform in
    /// the region, at least `min_separation` metres apart), with random headings, or all
    /// with `heading` (the paper starts every robot at heading 0): the positions are the
    /// same either way. Runs without the GIL; Ctrl-C stops it with KeyboardInterrupt.
    #[pyo3(signature = (count, seed, min_separation=None, heading=None))]
    fn random_starts(
        &self,
        py: Python<'_>,
        count: Whole,
        seed: Bound<'_, PyAny>,
        min_separation: Option<Real>,
        heading: Option<Real>,
    ) -> PyResult<Self> {
        let min_separation = min_separation
            .map(|m| m.get(py, "min_separation"))
            .transpose()?;
        let heading = heading.map(|h| h.get(py, "heading")).transpose()?;
        if let Some(h) = heading {
            if !(h.is_finite() && h.abs() <= 1e9) {
                return Err(param_error(
                    py,
                    "heading",
                    format!("must be finite with abs(heading) <= 1e9 rad, got {h}"),
                ));
            }
        }
        // Beyond usize (a 32-bit machine) is beyond the core's limit too, which says so.
        let count = usize::try_from(non_negative(py, &count, "count")?).unwrap_or(usize::MAX);
        let seed: u64 = seed.extract().map_err(|e| {
            unless_interrupt(py, e, |_| {
                let shown = seed.repr().map_or_else(|_| "?".into(), |r| r.to_string());
                param_error(
                    py,
                    "seed",
                    format!("must be a whole number from 0 to 2**64 - 1, got {shown}"),
                )
            })
        })?;
        let sep = min_separation.unwrap_or(self.inner.resolution);
        let base = &self.inner;
        let mut interrupt: Option<PyErr> = None;
        let placed = guarded(py, || {
            let mut cancelled = || {
                // The calling thread takes the GIL back for a moment to run the signal
                // handlers (Ctrl-C), as `Simulation.run` does between its slices.
                Python::attach(|py| match py.check_signals() {
                    Ok(()) => false,
                    Err(e) => {
                        interrupt = Some(e);
                        true
                    }
                })
            };
            base.with_random_starts_cancellable(count, seed, sep, &mut cancelled)
        })?;
        if let Some(e) = interrupt {
            return Err(e);
        }
        py.check_signals()?; // an interrupt since the last look comes before the result
        match placed.or_raise(py)? {
            Some(mut inner) => {
                if let Some(h) = heading {
                    inner.robots.iter_mut().for_each(|r| r.heading = h);
                }
                Ok(PyScenario { inner })
            }
            None => Err(internal("random placement cancelled without an interrupt")),
        }
    }

    /// A copy with some parameters changed, e.g. `s.replace(theta=0.8)`.
    #[pyo3(signature = (**changes))]
    fn replace(&self, py: Python<'_>, changes: Option<Bound<'_, PyDict>>) -> PyResult<Self> {
        // The dict form with the robots as arrays: new robots bring their own headings.
        let d = scenario_to_py(py, &self.inner, true)?;
        if let Some(changes) = changes {
            if changes.contains("robots")? && !changes.contains("headings")? {
                d.del_item("headings")?;
            }
            d.update(changes.as_mapping())?;
        }
        Ok(PyScenario {
            inner: scenario_from_py(d.as_any())?,
        })
    }

    /// The density phi at `points` (n, 2), metres: shape (n,), the values the engine weighs
    /// a frontier cell with when its centre is the point. A grid density gives the value of
    /// the map cell containing each point; a point outside the map grid is an error.
    fn density_at<'py>(
        &self,
        py: Python<'py>,
        points: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pts = self::points(&points, "points")?;
        let s = &self.inner;
        let phi = guarded(py, move || s.density_at(&pts))?.or_raise(py)?;
        Ok(PyArray1::from_vec(py, phi))
    }

    /// Pickles through the dict form (bulky arrays as numpy arrays).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let from_dict = slf.get_type().getattr("from_dict")?;
        let state = scenario_to_py(slf.py(), &slf.get().inner, true)?;
        Ok((from_dict, (state,)))
    }
    /// A scenario is immutable: its copy is itself.
    fn __copy__(slf: Bound<'_, Self>) -> Bound<'_, Self> {
        slf
    }
    fn __deepcopy__<'py>(slf: Bound<'py, Self>, _memo: Bound<'py, PyAny>) -> Bound<'py, Self> {
        slf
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
        density_to_py(py, &self.inner.density, true)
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
    /// The planner that decides (`docs/planners.md`).
    #[getter]
    fn planner(&self) -> &'static str {
        self.inner.planner.name()
    }
    /// Every planner's parameters: one dict per planner that has any.
    #[getter]
    fn planner_params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        super::schema::value_to_py(
            py,
            &crate::scenario::schema::planner_params_value(&self.inner.planner_params),
        )
    }
    #[getter]
    fn max_iterations(&self) -> u64 {
        self.inner.max_iterations
    }
    #[getter]
    fn stall_iterations(&self) -> u64 {
        self.inner.stall_iterations
    }
    /// The map explored (a `Map`), or None for the convex region without walls.
    #[getter]
    fn map(&self) -> Option<PyMap> {
        self.inner.map.as_ref().map(|m| PyMap {
            inner: (*m.map).clone(),
        })
    }
    /// The obstacle polygons inside the region, each (k, 2) metres, or None.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> Option<Vec<Bound<'py, PyArray2<f64>>>> {
        match self.inner.map.as_ref().map(|m| &m.source) {
            Some(MapSource::Obstacles(o)) => Some(
                o.iter()
                    .map(|p| {
                        let pts: Vec<Vec2> = p.iter().map(|c| Vec2::new(c[0], c[1])).collect();
                        points_to_py(py, &pts)
                    })
                    .collect(),
            ),
            _ => None,
        }
    }
    /// The sensor: "disc" or "line-of-sight" (the default: line of sight with walls).
    #[getter]
    fn sensor(&self) -> &'static str {
        self.inner.sensor_kind().name()
    }
    /// The cells: "convex" or "geodesic" (the default: geodesic with walls).
    #[getter]
    fn partition(&self) -> &'static str {
        self.inner.cell_kind().name()
    }
    /// Where geodesic paths run: "freespace" (unknown cells count as free) or "known-free".
    #[getter]
    fn paths(&self) -> &'static str {
        self.inner.paths.name()
    }
    /// Which cells the vision disc covers: "centre", "cell_inside" or "cell_touches".
    #[getter]
    fn sensing_rule(&self) -> &'static str {
        self.inner.sensing_rule.name()
    }
    /// The shift of the cell lattice against the region, (x, y) fractions of a cell.
    #[getter]
    fn grid_offset(&self) -> (f64, f64) {
        (self.inner.grid_offset[0], self.inner.grid_offset[1])
    }
    /// Whether runs keep the cells each robot sees (the summary's overlap figures).
    #[getter]
    fn record_overlap(&self) -> bool {
        self.inner.record_overlap
    }
    /// Shape of the map grid, (ny, nx).
    #[getter]
    fn grid_shape(&self, py: Python<'_>) -> PyResult<(usize, usize)> {
        let (_, spec) = self.inner.validate().or_raise(py)?;
        Ok((spec.ny, spec.nx))
    }
    /// Centres of the map grid's cells, (ny, nx, 2) metres, row 0 the lowest y: what a grid
    /// density's `values` (ny, nx) are given at.
    fn cell_centres<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let (_, spec) = self.inner.validate().or_raise(py)?;
        let mut out = Array3::<f64>::zeros((spec.ny, spec.nx, 2));
        for iy in 0..spec.ny {
            for ix in 0..spec.nx {
                let c = spec.centre_of(ix, iy);
                out[[iy, ix, 0]] = c.x;
                out[[iy, ix, 1]] = c.y;
            }
        }
        Ok(out.into_pyarray(py))
    }
    /// The paper's time-optimal exploration rate 2 N v r / A, cells per iteration.
    #[getter]
    fn time_optimal_rate(&self) -> f64 {
        self.inner.time_optimal_rate()
    }
    fn __repr__(&self) -> String {
        let s = &self.inner;
        let c = &s.controller;
        format!(
            "Scenario(name={}, robots={}, {}, density={}, resolution={}, \
             vision_radius={}, speed={}, theta={}, sigma={}, heading_mode={})",
            py_quoted(&s.name),
            s.robots.len(),
            match s.map.as_ref().map(|m| &m.source) {
                None => format!("region corners={}", s.region.len()),
                Some(MapSource::Obstacles(o)) => format!(
                    "region corners={}, obstacles={}, sensor={}, partition={}",
                    s.region.len(),
                    o.len(),
                    py_quoted(s.sensor_kind().name()),
                    py_quoted(s.cell_kind().name())
                ),
                Some(source) => format!(
                    "map={}, sensor={}, partition={}",
                    py_quoted(&match source {
                        MapSource::Builtin(name) => name.clone(),
                        MapSource::Ros(path) | MapSource::Image { path, .. } =>
                            path.display().to_string(),
                        _ => "inline".to_string(),
                    }),
                    py_quoted(s.sensor_kind().name()),
                    py_quoted(s.cell_kind().name())
                ),
            },
            py_quoted(s.density.kind()),
            s.resolution,
            s.vision_radius,
            c.speed,
            c.theta,
            c.sigma,
            py_quoted(c.heading_mode.name())
        )
    }
}
