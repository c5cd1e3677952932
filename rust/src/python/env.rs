//! The learning environment's engine calls (`discoverage.env`, `docs/env.md`): the
//! observations of a simulation's team, and the decisions of a built-in planner for a
//! simulation's current state (expert policies).

use numpy::ndarray::{Array1, Array2, Array3, Array4};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::geometry::Vec2;
use crate::motion;
use crate::observation::{self, CHANNELS, POSE, TEAMMATE};
use crate::planner::{Action, Planner};
use crate::planners::{self, PlannerKind};

use super::convert::*;
use super::errors::*;
use super::scenario::PyScenario;
use super::simulation::PySimulation;

/// What the team of `simulation` observes now (`docs/env.md`), as a dict of fresh arrays:
/// `maps` (n, 5, window, window) uint8 (float32 with `float32`), the channels free,
/// obstacle, unknown, frontier, own cell; `poses` (n, 3) float32, x and y in metres from
/// the grid's origin and the heading; `teammates` (n, teammates, 3) float32, the nearest
/// teammates' dx, dy and 1 (0 rows of padding); and of the last iteration
/// `newly_explored` (n,) the cells each robot newly explored, `explored_fraction`, and
/// `positions` (n, 2) float64 metres.
#[pyfunction]
#[pyo3(signature = (simulation, window, teammates, float32=false))]
pub(crate) fn observe<'py>(
    py: Python<'py>,
    simulation: &Bound<'py, PySimulation>,
    window: Whole,
    teammates: Whole,
    float32: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let window = to_usize(py, &window, "window")?;
    let k = to_usize(py, &teammates, "teammates")?;
    observation::check_window(window).or_raise(py)?;
    if k > 1024 {
        return Err(param_error(
            py,
            "teammates",
            format!("is {k}: at most 1024 rows"),
        ));
    }
    let mut sim = simulation.try_borrow_mut()?;
    let sim = &mut sim.inner;
    let n = sim.positions().len();
    let size = n * CHANNELS * window * window;
    room_for(size, if float32 { 4 } else { 1 }).map_err(|e| param_error(py, "window", e))?;
    let out = PyDict::new(py);
    let (maps_u8, maps_f32, poses, mates) = guarded(py, || {
        let (world, partition) = sim.world_and_partition();
        let belief = world.belief();
        let mut poses = vec![0f32; n * POSE];
        let mut mates = vec![0f32; n * k * TEAMMATE];
        observation::poses(
            world.positions(),
            world.headings(),
            belief.spec().origin,
            &mut poses,
        )?;
        observation::teammates(world.positions(), k, &mut mates)?;
        let (mut a, mut b) = (Vec::new(), Vec::new());
        if float32 {
            b = vec![0f32; size];
            observation::local_maps(belief, partition, window, &mut b)?;
        } else {
            a = vec![0u8; size];
            observation::local_maps(belief, partition, window, &mut a)?;
        }
        Ok((a, b, poses, mates))
    })?
    .or_raise(py)?;
    let shape = (n, CHANNELS, window, window);
    if float32 {
        let maps = Array4::from_shape_vec(shape, maps_f32).map_err(internal)?;
        out.set_item("maps", maps.into_pyarray(py))?;
    } else {
        let maps = Array4::from_shape_vec(shape, maps_u8).map_err(internal)?;
        out.set_item("maps", maps.into_pyarray(py))?;
    }
    let poses = Array2::from_shape_vec((n, POSE), poses).map_err(internal)?;
    out.set_item("poses", poses.into_pyarray(py))?;
    let mates = Array3::from_shape_vec((n, k, TEAMMATE), mates).map_err(internal)?;
    out.set_item("teammates", mates.into_pyarray(py))?;
    let history = sim.history();
    let newly: Vec<u32> = history
        .newly_by_robot
        .last()
        .cloned()
        .unwrap_or_else(|| vec![0; n]);
    out.set_item("newly_explored", Array1::from_vec(newly).into_pyarray(py))?;
    let fraction = history.metrics.last().map_or(0.0, |m| m.explored_fraction);
    out.set_item("explored_fraction", fraction)?;
    // The compare metrics of the last cycle (docs/compare.md).
    let last = history.metrics.last();
    out.set_item("unemployed_robots", last.map_or(0, |m| m.unemployed_robots))?;
    out.set_item("wall_contacts", last.map_or(0, |m| m.wall_contacts))?;
    out.set_item("robot_contacts", last.map_or(0, |m| m.robot_contacts))?;
    out.set_item("positions", points_to_py(py, sim.positions()))?;
    Ok(out)
}

/// A built-in planner deciding for a simulation's current state without moving it: the
/// expert policies of `discoverage.env.policy`.
#[pyclass(name = "Expert", module = "discoverage._core")]
pub(crate) struct PyExpert {
    planner: Box<dyn Planner>,
    name: String,
}

#[pymethods]
impl PyExpert {
    /// The planner `planner` ("discoverage", "nearest-frontier", "utility",
    /// "voronoi-frontier", "lloyd", "random-walk") with the parameters of `scenario`, as
    /// `Simulation(scenario, planner=planner)` builds it.
    #[new]
    fn new(py: Python<'_>, scenario: &Bound<'_, PyScenario>, planner: &str) -> PyResult<Self> {
        let kind = PlannerKind::from_name(planner).or_raise(py)?;
        let s = scenario.get().inner.clone();
        let planner_box = guarded(py, move || planners::build_kind(&s, kind))?.or_raise(py)?;
        Ok(PyExpert {
            planner: planner_box,
            name: planner.to_string(),
        })
    }

    /// The planner's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// What the planner decides for `simulation`'s current state, nothing moved: a dict of
    /// `headings` (n,) radians, `targets` (n, 2) metres and `to_target` (n,) bool (True
    /// where the planner sends the robot toward its target point), the arguments that
    /// give its move to `Simulation.apply`; and `move_headings` (n,), the heading each
    /// robot then drives along. Where a robot has a heading, its target is one step ahead;
    /// where it has a target, its heading is its move's. Call it once per iteration: a
    /// planner with state of its own (random-walk) draws anew at each call.
    fn decide<'py>(
        &mut self,
        py: Python<'py>,
        simulation: &Bound<'py, PySimulation>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut sim = simulation.try_borrow_mut()?;
        let sim = &mut sim.inner;
        let planner = &mut self.planner;
        let (actions, moves) = guarded(py, move || {
            let actions = sim.decide_with(planner.as_mut())?;
            let speed = sim.speed();
            let (world, partition) = sim.world_and_partition();
            let moves = motion::moves_in(&actions, partition, world.headings(), speed);
            crate::error::Result::Ok((actions, moves))
        })?
        .or_raise(py)?;
        let n = actions.len();
        let mut headings = Vec::with_capacity(n);
        let mut targets: Vec<Vec2> = Vec::with_capacity(n);
        let mut to_target = Vec::with_capacity(n);
        for (a, m) in actions.iter().zip(&moves) {
            match *a {
                Action::Heading(h) => {
                    headings.push(h);
                    targets.push(m.target);
                    to_target.push(false);
                }
                Action::Target(t) => {
                    headings.push(m.heading);
                    targets.push(t);
                    to_target.push(true);
                }
            }
        }
        let out = PyDict::new(py);
        out.set_item("headings", Array1::from_vec(headings).into_pyarray(py))?;
        out.set_item("targets", points_to_py(py, &targets))?;
        out.set_item("to_target", Array1::from_vec(to_target).into_pyarray(py))?;
        let move_headings: Vec<f64> = moves.iter().map(|m| m.heading).collect();
        out.set_item(
            "move_headings",
            Array1::from_vec(move_headings).into_pyarray(py),
        )?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!("Expert({})", py_quoted(&self.name))
    }
}

/// A whole number argument as a `usize`.
fn to_usize(py: Python<'_>, v: &Whole, name: &str) -> PyResult<usize> {
    let k = non_negative(py, v, name)?;
    usize::try_from(k).map_err(|_| param_error(py, name, format!("is {k}: too large")))
}

/// Adds the environment's classes and functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyExpert>()?;
    m.add_function(wrap_pyfunction!(observe, m)?)?;
    Ok(())
}
