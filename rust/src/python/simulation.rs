//! `Simulation` and `RunResult`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::planners::PlannerKind;
use crate::scenario::Scenario;
use crate::simulation::{EndReason, History, Parts, Simulation, Summary};

use super::convert::*;
use super::errors::*;
use super::scenario::*;

/// One exploration run: `step()` or `run()`, and read access to the state.
#[pyclass(name = "Simulation", module = "discoverage._core")]
pub(crate) struct PySimulation {
    pub(crate) inner: Simulation,
}

/// How often `run()` looks for Ctrl-C.
pub(crate) const SIGNAL_CHECK: Duration = Duration::from_millis(50);

#[pymethods]
impl PySimulation {
    /// A run of `scenario`, decided by its own planner (the scenario key `planner`), or by
    /// `planner` when given: "discoverage", "nearest-frontier", "utility",
    /// "voronoi-frontier", "lloyd" or "random-walk" (`docs/planners.md`), with the
    /// scenario's `planner_params`.
    #[new]
    #[pyo3(signature = (scenario, *, planner=None))]
    fn new(py: Python<'_>, scenario: &Bound<'_, PyAny>, planner: Option<&str>) -> PyResult<Self> {
        // A preset's name stands for the preset.
        let mut s = if let Ok(name) = scenario.extract::<String>() {
            Scenario::preset(&name).or_raise(py)?
        } else if let Ok(sc) = scenario.cast::<PyScenario>() {
            sc.get().inner.clone()
        } else {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "scenario must be a Scenario or a preset's name, not {}",
                scenario.get_type().name()?
            )));
        };
        // The planner given is the run's: the scenario the run records says so (its
        // figures, its replay, its table rows).
        if let Some(name) = planner {
            s.planner = PlannerKind::from_name(name).or_raise(py)?;
        }
        let inner =
            guarded(py, move || Simulation::with_parts(&s, Parts::default()))?.or_raise(py)?;
        Ok(PySimulation { inner })
    }

    /// One iteration (decide, move, sense). Returns the end reason once the run is over,
    /// else None.
    fn step(&mut self, py: Python<'_>) -> PyResult<Option<&'static str>> {
        let sim = &mut self.inner;
        Ok(guarded(py, move || sim.step())?
            .or_raise(py)?
            .map(EndReason::name))
    }

    /// One iteration with the robots' moves given instead of decided: `headings` (n,)
    /// radians to drive along, or `targets` (n, 2) metres to drive toward, or both with
    /// `to_target` (n,) bool choosing per robot (True: its target). The same motion law (a
    /// step of at most `speed`, cut at the region and, with `stay_in_cell`, at each robot's
    /// cell), sensing, frontier update and metrics as `step()`. Returns the end reason once
    /// the run is over, else None.
    #[pyo3(signature = (*, headings=None, targets=None, to_target=None))]
    fn apply(
        &mut self,
        py: Python<'_>,
        headings: Option<Bound<'_, PyAny>>,
        targets: Option<Bound<'_, PyAny>>,
        to_target: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Option<&'static str>> {
        let headings = headings.map(|h| values1(&h, "headings")).transpose()?;
        let targets = targets.map(|t| points(&t, "targets")).transpose()?;
        let to_target = to_target
            .map(|m| {
                m.extract::<Vec<bool>>().map_err(|e| {
                    unless_interrupt(py, e, |_| {
                        param_error(py, "to_target", "must be a sequence of bools (n,)")
                    })
                })
            })
            .transpose()?;
        let actions = crate::motion::actions_from(
            headings.as_deref(),
            targets.as_deref(),
            to_target.as_deref(),
        )
        .or_raise(py)?;
        let sim = &mut self.inner;
        Ok(guarded(py, move || sim.apply(&actions))?
            .or_raise(py)?
            .map(EndReason::name))
    }

    /// Runs until the run ends (or `max_steps` more iterations), then returns the result.
    /// Ctrl-C raises KeyboardInterrupt within a fraction of a second; the simulation stays
    /// usable.
    #[pyo3(signature = (max_steps=None))]
    fn run(&mut self, py: Python<'_>, max_steps: Option<Whole>) -> PyResult<PyRunResult> {
        let mut left = match max_steps {
            Some(k) => non_negative(py, &k, "max_steps")?,
            None => u64::MAX,
        };
        if !self.inner.cancels_inside_steps() || rayon::current_thread_index().is_some() {
            // Steps that cannot be given up midway (convex cells: short ones) run on this
            // thread, without a hand-over to another; so does a rayon worker (the thread
            // that forked, in a forked child: `fork.rs`), where a thread of our own would
            // meet the parent's pool. Ctrl-C between steps.
            while left > 0 && self.inner.end_reason().is_none() {
                let sim = &mut self.inner;
                let done = guarded(py, || {
                    let start = Instant::now();
                    while left > 0 && start.elapsed() < SIGNAL_CHECK {
                        left -= 1;
                        if sim.step()?.is_some() {
                            return Ok(true);
                        }
                    }
                    Ok(false)
                })?
                .or_raise(py)?;
                py.check_signals()?;
                if done {
                    break;
                }
            }
            return self.result(py);
        }
        // The steps run on a thread of their own while this one looks for Ctrl-C every
        // SIGNAL_CHECK; a Ctrl-C reaches inside a long step too (its partition gives up,
        // `Simulation::step_or_cancel`), and the simulation keeps every step finished.
        if left == 0 || self.inner.end_reason().is_some() {
            return self.result(py);
        }
        let cancel = Arc::new(AtomicBool::new(false));
        let finished = AtomicBool::new(false);
        let sim = &mut self.inner;
        let caller = std::thread::current();
        let (outcome, interrupt) = std::thread::scope(|scope| {
            let worker = scope.spawn(|| {
                let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    while left > 0 {
                        match sim.step_or_cancel(&cancel)? {
                            Some(None) => left -= 1,
                            Some(Some(_)) | None => break,
                        }
                    }
                    Ok(())
                }));
                finished.store(true, Ordering::Release);
                caller.unpark();
                outcome
            });
            let mut interrupt = None;
            while !finished.load(Ordering::Acquire) {
                py.detach(|| std::thread::park_timeout(SIGNAL_CHECK));
                if interrupt.is_none() && !finished.load(Ordering::Acquire) {
                    if let Err(e) = py.check_signals() {
                        cancel.store(true, Ordering::Relaxed);
                        interrupt = Some(e);
                    }
                }
            }
            let outcome = worker
                .join()
                .unwrap_or_else(Err)
                .map_err(|payload| internal_error(py, &payload));
            (outcome, interrupt)
        });
        let stepped: crate::error::Result<()> = outcome?;
        stepped.or_raise(py)?;
        if let Some(e) = interrupt {
            return Err(e);
        }
        py.check_signals()?;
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
        radius: Option<Real>,
    ) -> PyResult<usize> {
        let radius = radius.map(|r| r.get(py, "radius")).transpose()?;
        let pts = self::points(&points, "points")?;
        let sim = &mut self.inner;
        guarded(py, move || sim.reveal(&pts, radius))?.or_raise(py)
    }

    /// Marks as explored the cells where `mask` (a bool array of the grid's shape
    /// (ny, nx)) is True: a prior map of any shape. Returns the number of cells newly
    /// explored.
    fn reveal_cells(&mut self, py: Python<'_>, mask: Bound<'_, PyAny>) -> PyResult<usize> {
        let spec = *self.inner.spec();
        let mask: numpy::PyReadonlyArray2<'_, bool> = mask.extract().map_err(|_| {
            param_error(
                py,
                "mask",
                "must be a 2-D bool array of the grid's shape (ny, nx)",
            )
        })?;
        let view = mask.as_array();
        if view.dim() != (spec.ny, spec.nx) {
            return Err(param_error(
                py,
                "mask",
                format!(
                    "has shape {:?}, the grid is ({}, {})",
                    view.dim(),
                    spec.ny,
                    spec.nx
                ),
            ));
        }
        let cells: Vec<u32> = view
            .iter()
            .enumerate()
            .filter_map(|(k, &m)| m.then_some(k as u32))
            .collect();
        let sim = &mut self.inner;
        guarded(py, move || sim.reveal_cells(&cells))?.or_raise(py)
    }

    /// Runs up to `steps` iterations with each phase timed; returns a dict of arrays of
    /// seconds per iteration: partition, ownership, heading, motion, sensing, total.
    fn profile<'py>(&mut self, py: Python<'py>, steps: Whole) -> PyResult<Bound<'py, PyDict>> {
        let steps = non_negative(py, &steps, "steps")?;
        let sim = &mut self.inner;
        let rows: Vec<[f64; 6]> = guarded(py, move || sim.profile(steps as usize))?
            .or_raise(py)?
            .into_iter()
            .map(|(t, total)| {
                [
                    t.partition,
                    t.ownership,
                    t.heading,
                    t.motion,
                    t.sensing,
                    total,
                ]
            })
            .collect();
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
    /// The ground truth, shape (ny, nx), uint8: 1 free (the ground to explore), 2 obstacle
    /// (walls, the map's unknown cells, free cells no robot can reach, and outside the
    /// region). A snapshot.
    #[getter]
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u8>>> {
        let spec = *self.inner.grid().spec();
        let flat = PyArray1::from_vec(py, self.inner.truth_states());
        flat.reshape([spec.ny, spec.nx])
    }
    /// Every cell's owner and the owner's path to it, for the robots at their current
    /// positions: a dict of `owners` (ny, nx) int64 (-1 for known obstacles), `lengths`
    /// (ny, nx) float64 (path length, metres; inf where no path reaches) and `waypoints`
    /// (ny, nx, 2) float64 (the path's first vertex after the robot, the cell's centre where
    /// the straight line is the path; NaN where no path reaches). With convex cells every
    /// path is the straight line from the owner.
    fn paths<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let spec = *self.inner.grid().spec();
        let crate::simulation::CellPaths {
            cells,
            owners,
            paths,
        } = self.inner.paths();
        let mut owner = vec![-1i64; spec.len()];
        let mut length = vec![f64::INFINITY; spec.len()];
        let mut waypoint = vec![f64::NAN; 2 * spec.len()];
        for ((&c, &o), p) in cells.iter().zip(&owners).zip(&paths) {
            let c = c as usize;
            owner[c] = i64::from(o);
            if let Some((l, w)) = p {
                length[c] = *l;
                waypoint[2 * c] = w.x;
                waypoint[2 * c + 1] = w.y;
            }
        }
        let d = PyDict::new(py);
        d.set_item(
            "owners",
            PyArray1::from_vec(py, owner).reshape([spec.ny, spec.nx])?,
        )?;
        d.set_item(
            "lengths",
            PyArray1::from_vec(py, length).reshape([spec.ny, spec.nx])?,
        )?;
        d.set_item(
            "waypoints",
            PyArray1::from_vec(py, waypoint).reshape([spec.ny, spec.nx, 2])?,
        )?;
        Ok(d)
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
    fn voronoi_cells<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        cells_to_py(py, &self.inner.cells())
    }
    /// The old name of `voronoi_cells` (one release).
    #[getter]
    fn cells<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        deprecated(py, "Simulation.cells", "Simulation.voronoi_cells")?;
        self.voronoi_cells(py)
    }
    /// Linear indices (row-major) of the frontier cells, increasing.
    #[getter]
    fn frontier_indices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_vec(py, self.inner.frontier().cells().to_vec())
    }
    /// Centres of the frontier cells, shape (f, 2), metres.
    #[getter]
    fn frontier<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let centres = self
            .inner
            .grid()
            .spec()
            .centres(self.inner.frontier().cells());
        points_to_py(py, &centres)
    }
    /// The robot owning each frontier cell (order of `frontier`).
    #[getter]
    fn frontier_owners<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_vec(py, self.inner.frontier_owners())
    }
    /// `phi(q) A` of each frontier cell (order of `frontier`), A the cell area: the weights
    /// of the objective H.
    #[getter]
    fn frontier_weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.frontier_weights())
    }
    /// Which robots fell back to centroidal search in the last iteration, shape (n,).
    #[getter]
    fn fallback<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.fallback())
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
        self.inner.cells_in_region()
    }
    fn __repr__(&self) -> String {
        format!(
            "Simulation(scenario={}, iteration={}, explored={:.4}, end_reason={})",
            py_quoted(&self.inner.scenario().name),
            self.inner.iteration(),
            self.explored_fraction(),
            py_optional(self.end_reason())
        )
    }
}

/// What a run recorded: arrays indexed by iteration (index 0 is the start, after the
/// initial sensing), trajectories, and the summary figures.
#[pyclass(name = "RunResult", module = "discoverage._core", frozen)]
pub(crate) struct PyRunResult {
    #[pyo3(get)]
    explored_fraction: Py<PyArray1<f64>>,
    #[pyo3(get)]
    explored_cells: Py<PyArray1<u64>>,
    #[pyo3(get)]
    newly_explored: Py<PyArray1<u64>>,
    /// (K+1, n): cells each robot newly explored per iteration (a cell goes to the first
    /// robot, in index order, whose sensing revealed it; rows sum to `newly_explored`).
    #[pyo3(get)]
    newly_explored_by_robot: Py<PyArray2<u64>>,
    #[pyo3(get)]
    frontier_cells: Py<PyArray1<u64>>,
    #[pyo3(get)]
    fallback_robots: Py<PyArray1<u64>>,
    #[pyo3(get)]
    min_distance: Py<PyArray1<f64>>,
    #[pyo3(get)]
    unemployed_robots: Py<PyArray1<u64>>,
    #[pyo3(get)]
    wall_contacts: Py<PyArray1<u64>>,
    #[pyo3(get)]
    robot_contacts: Py<PyArray1<u64>>,
    /// Seconds per decision (wall clock: not compared by `==`).
    #[pyo3(get)]
    decision_seconds: Py<PyArray1<f64>>,
    /// (K+1, n, 2)
    #[pyo3(get)]
    positions: Py<PyArray3<f64>>,
    /// (K+1, n)
    #[pyo3(get)]
    headings: Py<PyArray2<f64>>,
    /// (M,): the cells a prior reveal (`Simulation.reveal`, `reveal_cells`) made known, in
    /// the order seen, and (M,) the iteration whose record took each (empty: no reveal, or
    /// a result pickled before results recorded them).
    #[pyo3(get)]
    revealed_cells: Py<PyArray1<u32>>,
    #[pyo3(get)]
    revealed_at: Py<PyArray1<u64>>,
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
    pub(crate) fn from_simulation(py: Python<'_>, sim: &Simulation) -> PyResult<Self> {
        let summary = sim.summary();
        Self::from_parts(
            py,
            sim.scenario(),
            sim.history(),
            &summary,
            sim.cells_in_region(),
        )
    }

    pub(crate) fn from_parts(
        py: Python<'_>,
        scenario: &Scenario,
        h: &History,
        s: &Summary,
        cells_in_region: usize,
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
        let by_robot: Vec<u64> = h
            .newly_by_robot
            .iter()
            .flat_map(|row| row.iter().map(|&c| c as u64))
            .collect();
        let newly_explored_by_robot = Array2::from_shape_vec((h.newly_by_robot.len(), n), by_robot)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py)
            .unbind();
        let summary = PyDict::new(py);
        summary.set_item("scenario", &scenario.name)?;
        summary.set_item("robots", n)?;
        summary.set_item("iterations", s.iterations)?;
        summary.set_item("end_reason", s.end_reason.map(EndReason::name))?;
        summary.set_item("explored_fraction", s.explored_fraction)?;
        summary.set_item("cells_in_region", cells_in_region)?;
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
        summary.set_item("unemployed_fraction", s.unemployed_fraction)?;
        summary.set_item("wall_contacts", s.wall_contacts)?;
        summary.set_item("robot_contacts", s.robot_contacts)?;
        summary.set_item("seen_by_robot", s.seen_by_robot.clone())?;
        summary.set_item("seen_cells", s.seen_cells)?;
        summary.set_item("overlap", s.overlap)?;
        let result = PyRunResult {
            explored_fraction: col_f(|r| r.explored_fraction),
            explored_cells: col_u(|r| r.explored_cells),
            newly_explored: col_u(|r| r.newly_explored),
            newly_explored_by_robot,
            frontier_cells: col_u(|r| r.frontier_cells),
            fallback_robots: col_u(|r| r.fallback_robots),
            min_distance: col_f(|r| r.min_distance),
            unemployed_robots: col_u(|r| r.unemployed_robots),
            wall_contacts: col_u(|r| r.wall_contacts),
            robot_contacts: col_u(|r| r.robot_contacts),
            decision_seconds: PyArray1::from_vec(py, h.decision_seconds.clone()).unbind(),
            positions,
            headings,
            revealed_cells: PyArray1::from_vec(py, h.revealed.iter().map(|r| r.1).collect())
                .unbind(),
            revealed_at: PyArray1::from_vec(py, h.revealed.iter().map(|r| r.0 as u64).collect())
                .unbind(),
            iterations: s.iterations,
            end_reason: s.end_reason.map(EndReason::name),
            cells_in_region,
            scenario: Py::new(
                py,
                PyScenario {
                    inner: scenario.clone(),
                },
            )?,
            summary: summary.unbind(),
        };
        result.freeze(py)?;
        Ok(result)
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
            "RunResult(iterations={}, end_reason={})",
            self.iterations,
            py_optional(self.end_reason)
        )
    }

    /// Pickles through its arrays, figures and scenario (`_from_state` reads them back).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let py = slf.py();
        let r = slf.get();
        let state = PyDict::new(py);
        for (key, array) in r.arrays(py) {
            state.set_item(key, array)?;
        }
        state.set_item("decision_seconds", r.decision_seconds.bind(py))?;
        state.set_item("iterations", r.iterations)?;
        state.set_item("end_reason", r.end_reason)?;
        state.set_item("cells_in_region", r.cells_in_region)?;
        state.set_item("scenario", r.scenario.bind(py))?;
        state.set_item("summary", r.summary(py)?)?;
        Ok((slf.get_type().getattr("_from_state")?, (state,)))
    }

    /// A result from the state `__reduce__` gives (for pickle and copy).
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyDict>) -> PyResult<Self> {
        let py = state.py();
        let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            state
                .get_item(key)?
                .ok_or_else(|| param_error(py, &format!("state.{key}"), "is missing"))
        };
        fn typed<'py, T: pyo3::PyTypeCheck>(
            value: Bound<'py, PyAny>,
            key: &str,
        ) -> PyResult<Py<T>> {
            let py = value.py();
            Ok(value
                .cast_into::<T>()
                .map_err(|_| param_error(py, &format!("state.{key}"), "has the wrong type"))?
                .unbind())
        }
        let end_reason = match get("end_reason")?.extract::<Option<String>>()? {
            None => None,
            Some(name) => Some(
                [
                    crate::EndReason::Complete,
                    crate::EndReason::MaxIterations,
                    crate::EndReason::Stalled,
                ]
                .into_iter()
                .map(crate::EndReason::name)
                .find(|n| *n == name)
                .ok_or_else(|| param_error(py, "state.end_reason", "is not an end reason"))?,
            ),
        };
        let summary: Bound<'_, PyDict> = get("summary")?
            .cast_into()
            .map_err(|_| param_error(py, "state.summary", "must be a dict"))?;
        let result = PyRunResult {
            explored_fraction: typed(get("explored_fraction")?, "explored_fraction")?,
            explored_cells: typed(get("explored_cells")?, "explored_cells")?,
            newly_explored: typed(get("newly_explored")?, "newly_explored")?,
            newly_explored_by_robot: typed(
                get("newly_explored_by_robot")?,
                "newly_explored_by_robot",
            )?,
            frontier_cells: typed(get("frontier_cells")?, "frontier_cells")?,
            fallback_robots: typed(get("fallback_robots")?, "fallback_robots")?,
            min_distance: typed(get("min_distance")?, "min_distance")?,
            unemployed_robots: typed(get("unemployed_robots")?, "unemployed_robots")?,
            wall_contacts: typed(get("wall_contacts")?, "wall_contacts")?,
            robot_contacts: typed(get("robot_contacts")?, "robot_contacts")?,
            decision_seconds: typed(get("decision_seconds")?, "decision_seconds")?,
            positions: typed(get("positions")?, "positions")?,
            headings: typed(get("headings")?, "headings")?,
            revealed_cells: optional_array(state, "revealed_cells")?,
            revealed_at: optional_array(state, "revealed_at")?,
            iterations: get("iterations")?.extract()?,
            end_reason,
            cells_in_region: get("cells_in_region")?.extract()?,
            scenario: typed(get("scenario")?, "scenario")?,
            summary: summary.copy()?.unbind(),
        };
        result.freeze(py)?;
        Ok(result)
    }

    /// Equal when every array holds the same numbers (NaN equal to NaN), and the figures
    /// and the scenario are equal.
    fn __eq__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        let Ok(other) = other.cast::<PyRunResult>() else {
            return Ok(false);
        };
        let o = other.get();
        if (self.iterations, self.end_reason, self.cells_in_region)
            != (o.iterations, o.end_reason, o.cells_in_region)
            || self.scenario.get().inner != o.scenario.get().inner
            || !self.summary.bind(py).eq(o.summary.bind(py))?
        {
            return Ok(false);
        }
        let np = py.import("numpy")?;
        for ((_, a), (_, b)) in self.arrays(py).into_iter().zip(o.arrays(py)) {
            let same_kind = a.getattr("dtype")?.eq(b.getattr("dtype")?)?;
            let kwargs = PyDict::new(py);
            kwargs.set_item("equal_nan", a.getattr("dtype")?.getattr("kind")?.eq("f")?)?;
            let same = np
                .call_method("array_equal", (&a, &b), Some(&kwargs))?
                .is_truthy()?;
            if !(same_kind && same) {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

impl PyRunResult {
    /// Makes every array read-only: a result records a run, and an edit would flow into
    /// everything later made of it (figures, files).
    fn freeze(&self, py: Python<'_>) -> PyResult<()> {
        for (_, array) in self.arrays(py) {
            array.getattr("flags")?.setattr("writeable", false)?;
        }
        self.decision_seconds
            .bind(py)
            .getattr("flags")?
            .setattr("writeable", false)?;
        Ok(())
    }

    /// The arrays of the run's record by attribute name (all but `decision_seconds`,
    /// which is wall-clock time and differs between two runs of one scenario).
    fn arrays<'py>(&self, py: Python<'py>) -> [(&'static str, Bound<'py, PyAny>); 14] {
        [
            (
                "explored_fraction",
                self.explored_fraction.bind(py).clone().into_any(),
            ),
            (
                "explored_cells",
                self.explored_cells.bind(py).clone().into_any(),
            ),
            (
                "newly_explored",
                self.newly_explored.bind(py).clone().into_any(),
            ),
            (
                "newly_explored_by_robot",
                self.newly_explored_by_robot.bind(py).clone().into_any(),
            ),
            (
                "frontier_cells",
                self.frontier_cells.bind(py).clone().into_any(),
            ),
            (
                "fallback_robots",
                self.fallback_robots.bind(py).clone().into_any(),
            ),
            (
                "min_distance",
                self.min_distance.bind(py).clone().into_any(),
            ),
            (
                "unemployed_robots",
                self.unemployed_robots.bind(py).clone().into_any(),
            ),
            (
                "wall_contacts",
                self.wall_contacts.bind(py).clone().into_any(),
            ),
            (
                "robot_contacts",
                self.robot_contacts.bind(py).clone().into_any(),
            ),
            ("positions", self.positions.bind(py).clone().into_any()),
            ("headings", self.headings.bind(py).clone().into_any()),
            (
                "revealed_cells",
                self.revealed_cells.bind(py).clone().into_any(),
            ),
            ("revealed_at", self.revealed_at.bind(py).clone().into_any()),
        ]
    }
}

/// A 1-D array of the pickled `state`, empty where the state has none: a result pickled
/// before results recorded their prior reveals loads as one without reveals.
fn optional_array<T: numpy::Element>(
    state: &Bound<'_, PyDict>,
    key: &str,
) -> PyResult<Py<PyArray1<T>>> {
    let py = state.py();
    match state.get_item(key)? {
        None => Ok(PyArray1::<T>::from_vec(py, Vec::new()).unbind()),
        Some(value) => Ok(value
            .cast_into::<PyArray1<T>>()
            .map_err(|_| param_error(py, &format!("state.{key}"), "has the wrong type"))?
            .unbind()),
    }
}
