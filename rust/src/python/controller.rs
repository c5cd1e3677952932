//! `Controller` and `ControlDecision`: the decision for a robot stack with its own map.

use numpy::{PyArray1, PyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::controller::{CellModel, ControlDecision, Controller, ControllerParams, PathModel};
use crate::geometry::{lowest_index, Vec2};
use crate::grid::{GridSpec, Neighbourhood};
use crate::objective::HeadingMode;
use crate::occupancy::OccupancyThresholds;

use super::convert::*;
use super::errors::*;
use super::schema::{density_from_py, density_to_py};

/// DisCoverage's decision for a robot stack that brings its own occupancy grid.
#[pyclass(name = "Controller", module = "discoverage._core", frozen)]
pub(crate) struct PyController {
    pub(crate) inner: Controller,
    neighbourhood: Neighbourhood,
    thresholds: OccupancyThresholds,
}

/// What the controller decided.
#[pyclass(name = "ControlDecision", module = "discoverage._core", frozen)]
pub(crate) struct PyDecision {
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
    voronoi_cells: Py<PyList>,
    /// Frontier cell centres found in the grid, (f, 2), and their owners (f,).
    #[pyo3(get)]
    frontier: Py<PyArray2<f64>>,
    #[pyo3(get)]
    frontier_owners: Py<PyArray1<u32>>,
    /// The partition decided on: "convex" or "geodesic" (the choice of `partition="auto"`).
    #[pyo3(get)]
    partition: &'static str,
    /// Wall-clock seconds of each phase: read (the grid and its frontier), check,
    /// partition, ownership, heading, motion.
    #[pyo3(get)]
    times: Py<PyDict>,
}

#[pymethods]
impl PyController {
    #[new]
    // The decision parameters default to the scenario's defaults, from their one home.
    #[pyo3(signature = (region, *, density=None,
        theta=Real::from(ControllerParams::default().theta),
        sigma=Real::from(ControllerParams::default().sigma),
        speed=Real::from(ControllerParams::default().speed),
        heading_mode=None,
        neighbourhood=Whole::from(i64::from(Neighbourhood::default().size())),
        stay_in_cell=None,
        robot_radius=Real::from(ControllerParams::default().robot_radius),
        free_threshold=Whole::from(25), occupied_threshold=Whole::from(65),
        partition=None, paths=None, cells=None),
        // The thresholds' defaults, shown (a default of a Rust type shows as `...`).
        text_signature = "(region, *, density=None, theta=..., sigma=..., speed=..., \
            heading_mode=None, neighbourhood=..., stay_in_cell=None, robot_radius=..., \
            free_threshold=25, occupied_threshold=65, partition=None, paths=None)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        region: Bound<'_, PyAny>,
        density: Option<Bound<'_, PyAny>>,
        theta: Real,
        sigma: Real,
        speed: Real,
        heading_mode: Option<Bound<'_, PyAny>>,
        neighbourhood: Whole,
        stay_in_cell: Option<Bound<'_, PyAny>>,
        robot_radius: Real,
        free_threshold: Whole,
        occupied_threshold: Whole,
        partition: Option<Bound<'_, PyAny>>,
        paths: Option<Bound<'_, PyAny>>,
        cells: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        // `cells` is the old name of `partition` (one release).
        let (partition, partition_name) = renamed(
            py,
            (partition, "partition"),
            (cells, "cells"),
            ("Controller(cells=...)", "Controller(partition=...)"),
        )?;
        // Wrong types are ParameterErrors naming the argument, as for scenario keys.
        let (theta, sigma, speed) = (
            theta.get(py, "theta")?,
            sigma.get(py, "sigma")?,
            speed.get(py, "speed")?,
        );
        let robot_radius = robot_radius.get(py, "robot_radius")?;
        // None (or left out) takes the default, as for scenario keys.
        let text = |o: Option<Bound<'_, PyAny>>, name: &str, default: &str| -> PyResult<String> {
            o.map_or_else(|| Ok(default.to_string()), |o| text_arg(&o, name))
        };
        let defaults = ControllerParams::default();
        let heading_mode = text(heading_mode, "heading_mode", defaults.heading_mode.name())?;
        let stay_in_cell =
            stay_in_cell.map_or(Ok(defaults.stay_in_cell), |o| flag_arg(&o, "stay_in_cell"))?;
        let partition = text(partition, partition_name, CellModel::default().name())?;
        let paths = text(paths, "paths", PathModel::default().name())?;
        let region = region_from_py(&region)?;
        let thresholds = OccupancyThresholds::new(
            free_threshold.i64(py, "free_threshold")?,
            occupied_threshold.i64(py, "occupied_threshold")?,
        )
        .or_raise(py)?;
        let params = ControllerParams {
            theta,
            sigma,
            speed,
            heading_mode: HeadingMode::from_name(&heading_mode).or_raise(py)?,
            stay_in_cell,
            robot_radius,
        };
        let density = density_from_py(density.as_ref())?;
        let cells = CellModel::from_name(&partition)
            .map_err(|e| match e {
                crate::error::Error::InvalidParameter { reason, .. } => {
                    crate::error::Error::param(partition_name, reason)
                }
                other => other,
            })
            .or_raise(py)?;
        let paths = PathModel::from_name(&paths).or_raise(py)?;
        Ok(PyController {
            inner: Controller::new(region, density, params)
                .or_raise(py)?
                .with_cells(cells)
                .with_paths(paths),
            neighbourhood: Neighbourhood::from_size(neighbourhood.i64(py, "neighbourhood")?)
                .or_raise(py)?,
            thresholds,
        })
    }

    /// Decides new headings from an occupancy grid in the ROS `nav_msgs/OccupancyGrid`
    /// convention: shape (height, width), row 0 at `origin` (the lower-left corner), values
    /// -1 unknown, 0..=100 occupancy probability (<= free_threshold free, >=
    /// occupied_threshold occupied, between: unknown). Cells outside the region are ignored.
    /// With geodesic cells (`partition`; by default where the region holds an occupied cell)
    /// robots are sent around the walls and never into an occupied or unknown cell.
    #[pyo3(signature = (occupancy, origin, resolution, positions, headings=None))]
    fn decide(
        &self,
        py: Python<'_>,
        occupancy: Bound<'_, PyAny>,
        origin: Bound<'_, PyAny>,
        resolution: Real,
        positions: Bound<'_, PyAny>,
        headings: Option<Bound<'_, PyAny>>,
    ) -> PyResult<PyDecision> {
        let resolution = resolution.get(py, "resolution")?;
        let occupancy = occupancy_from_py(&occupancy)?;
        let origin = point(&origin, "origin")?;
        let positions = points(&positions, "positions")?;
        let headings = match headings {
            Some(h) => values1(&h, "headings")?,
            None => vec![0.0; positions.len()],
        };
        let (rows, cols) = occupancy.shape();
        // The grid is the occupancy array here: a mistake in its shape names that argument.
        let spec = GridSpec::new(origin, resolution, cols, rows)
            .map_err(|e| match e {
                crate::error::Error::InvalidParameter { name, reason } if name == "grid" => {
                    crate::error::Error::param("occupancy", reason)
                }
                other => other,
            })
            .or_raise(py)?;
        let view = occupancy.view();
        let (controller, thresholds, neighbourhood) =
            (&self.inner, self.thresholds, self.neighbourhood);
        let decided = guarded(
            py,
            move || -> crate::error::Result<(ControlDecision, Vec<Vec2>, f64)> {
                let start = std::time::Instant::now();
                let (map, frontier) =
                    view.read_with_frontier(spec, controller.region(), thresholds, neighbourhood)?;
                let read = start.elapsed().as_secs_f64();
                let d = controller.decide(&map, frontier.cells(), &positions, &headings)?;
                Ok((d, spec.centres(frontier.cells()), read))
            },
        )?;
        let (d, centres, read) = decided.or_raise(py)?;
        let times = PyDict::new(py);
        let t = d.times;
        for (name, seconds) in [
            ("read", read),
            ("check", t.check),
            ("partition", t.partition),
            ("ownership", t.ownership),
            ("heading", t.heading),
            ("motion", t.motion),
        ] {
            times.set_item(name, seconds)?;
        }
        Ok(PyDecision {
            headings: PyArray1::from_vec(py, d.headings).unbind(),
            fallback: PyArray1::from_vec(py, d.fallback).unbind(),
            targets: points_to_py(py, &d.targets).unbind(),
            next_positions: points_to_py(py, &d.next_positions).unbind(),
            voronoi_cells: cells_to_py(py, &d.cells)?.unbind(),
            frontier: points_to_py(py, &centres).unbind(),
            frontier_owners: PyArray1::from_vec(py, d.owners).unbind(),
            partition: if d.geodesic { "geodesic" } else { "convex" },
            times: times.unbind(),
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
    /// 4 or 8: the neighbourhood of the frontier rule.
    #[getter]
    fn neighbourhood(&self) -> u32 {
        self.neighbourhood.size()
    }
    #[getter]
    fn stay_in_cell(&self) -> bool {
        self.inner.params().stay_in_cell
    }
    #[getter]
    fn robot_radius(&self) -> f64 {
        self.inner.params().robot_radius
    }
    #[getter]
    fn free_threshold(&self) -> u8 {
        self.thresholds.free()
    }
    #[getter]
    fn occupied_threshold(&self) -> u8 {
        self.thresholds.occupied()
    }
    /// "auto", "convex" or "geodesic": the partition decided on.
    #[getter]
    fn partition(&self) -> &'static str {
        self.inner.cells().name()
    }
    /// The old name of `partition` (one release).
    #[getter]
    fn cells(&self, py: Python<'_>) -> PyResult<&'static str> {
        deprecated(py, "Controller.cells", "Controller.partition")?;
        Ok(self.partition())
    }
    /// "freespace" or "known-free": where the geodesic paths run.
    #[getter]
    fn paths(&self) -> &'static str {
        self.inner.paths().name()
    }
    /// Corners of the region, counter-clockwise, shape (k, 2).
    #[getter]
    fn region<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_to_py(py, self.inner.region().corners())
    }

    fn __repr__(&self) -> String {
        let p = self.inner.params();
        format!(
            "Controller(region corners={}, density={}, theta={}, sigma={}, speed={}, \
             heading_mode={}, neighbourhood={}, stay_in_cell={}, robot_radius={}, \
             free_threshold={}, occupied_threshold={}, partition={}, paths={})",
            self.inner.region().corners().len(),
            py_quoted(self.inner.density().kind()),
            p.theta,
            p.sigma,
            p.speed,
            py_quoted(p.heading_mode.name()),
            self.neighbourhood.size(),
            if p.stay_in_cell { "True" } else { "False" },
            p.robot_radius,
            self.thresholds.free(),
            self.thresholds.occupied(),
            py_quoted(self.inner.cells().name()),
            py_quoted(self.inner.paths().name())
        )
    }

    /// Pickles and copies through its settings: `Controller(region, **settings)`.
    #[allow(clippy::type_complexity)]
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        (Bound<'py, PyArray2<f64>>,),
        Bound<'py, pyo3::types::PyDict>,
    )> {
        let p = self.inner.params();
        let settings = pyo3::types::PyDict::new(py);
        settings.set_item("density", density_to_py(py, self.inner.density(), true)?)?;
        settings.set_item("theta", p.theta)?;
        settings.set_item("sigma", p.sigma)?;
        settings.set_item("speed", p.speed)?;
        settings.set_item("heading_mode", p.heading_mode.name())?;
        settings.set_item("neighbourhood", self.neighbourhood.size())?;
        settings.set_item("stay_in_cell", p.stay_in_cell)?;
        settings.set_item("robot_radius", p.robot_radius)?;
        settings.set_item("free_threshold", self.thresholds.free())?;
        settings.set_item("occupied_threshold", self.thresholds.occupied())?;
        settings.set_item("partition", self.inner.cells().name())?;
        settings.set_item("paths", self.inner.paths().name())?;
        let region = points_to_py(py, self.inner.region().corners());
        Ok(((region,), settings))
    }

    /// Equal when every setting is (the region compared counter-clockwise from its
    /// lowest corner, so listed from any corner and either way round it is the same).
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyController>().is_ok_and(|o| {
            let o = o.get();
            from_lowest(self.inner.region().corners()) == from_lowest(o.inner.region().corners())
                && self.inner.params() == o.inner.params()
                && self.inner.density() == o.inner.density()
                && self.neighbourhood == o.neighbourhood
                && (self.inner.cells(), self.inner.paths()) == (o.inner.cells(), o.inner.paths())
                && (self.thresholds.free(), self.thresholds.occupied())
                    == (o.thresholds.free(), o.thresholds.occupied())
        })
    }
}

#[pymethods]
impl PyDecision {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "ControlDecision(robots={}, partition={})",
            self.headings.bind(py).len(),
            py_quoted(self.partition)
        )
    }
    /// The old name of `voronoi_cells` (one release).
    #[getter]
    fn cells(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        deprecated(py, "ControlDecision.cells", "ControlDecision.voronoi_cells")?;
        Ok(self.voronoi_cells.clone_ref(py))
    }
    /// The old name of `partition` (one release).
    #[getter]
    fn cell_model(&self, py: Python<'_>) -> PyResult<&'static str> {
        deprecated(
            py,
            "ControlDecision.cell_model",
            "ControlDecision.partition",
        )?;
        Ok(self.partition)
    }
}

/// The corners (counter-clockwise, as a region keeps them) starting at the lowest one
/// ([`lowest_index`], as a scenario's region compares).
fn from_lowest(corners: &[Vec2]) -> Vec<Vec2> {
    let mut out = corners.to_vec();
    out.rotate_left(lowest_index(corners.iter().map(|c| (c.x, c.y))));
    out
}
