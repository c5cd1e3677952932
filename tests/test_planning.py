"""Actions from outside: `Simulation.apply`, planners written in Python, the Lloyd planner,
and the per-robot and per-cell quantities of the engine."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import GOLDEN

import discoverage as dc
from discoverage.planning import View

SQUARE = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]


def controller_of(s: dc.Scenario) -> dc.Controller:
    return dc.Controller(
        s.region,
        density=s.density,
        theta=s.theta,
        sigma=s.sigma,
        speed=s.speed,
        heading_mode=s.heading_mode,
        neighbourhood=s.neighbourhood,
        stay_in_cell=s.stay_in_cell,
        robot_radius=s.robot_radius,
    )


class ControllerPlanner:
    """DisCoverage written as a Python planner: the robot-stack Controller on the view's
    belief, given to the engine as an occupancy grid."""

    def __init__(self, s: dc.Scenario) -> None:
        self.controller = controller_of(s)
        self.calls = 0

    def plan(self, view: View) -> dict[str, object]:
        self.calls += 1
        occupancy = np.where(view.states == dc.FREE, 0, -1).astype(np.int8)
        occupancy[view.states == dc.OBSTACLE] = 100
        d = self.controller.decide(
            occupancy, view.origin, view.resolution, view.positions, view.headings
        )
        return {"headings": d.headings, "targets": d.targets, "to_target": d.fallback}


def test_python_planner_runs_the_paper_run_to_the_same_numbers() -> None:
    s = dc.Scenario.preset("paper-fig7")
    planner = ControllerPlanner(s)
    result = dc.run_planner(s, planner)
    engine = dc.Simulation(s).run()
    assert result.end_reason == "complete"
    g = GOLDEN["paper-fig7"]
    assert result.summary["iterations_to_98"] == g["iterations_to_98"]
    assert result.iterations == planner.calls == g["iterations"]
    np.testing.assert_array_equal(result.positions, engine.positions)
    np.testing.assert_array_equal(result.explored_cells, engine.explored_cells)


def test_applied_headings_move_one_step_and_wrap() -> None:
    s = dc.Scenario(SQUARE, [[2.0, 2.0], [8.0, 8.0]])
    sim = dc.Simulation(s)
    assert sim.apply(headings=[0.0, math.tau + math.pi / 2]) is None
    np.testing.assert_allclose(sim.positions, [[2.4, 2.0], [8.0, 8.4]], atol=1e-12)
    assert sim.headings[1] == pytest.approx(math.pi / 2, abs=1e-12)
    assert sim.iteration == 1
    assert sim.result().fallback_robots[1] == 0


def test_applied_targets_and_the_mix_of_both() -> None:
    s = dc.Scenario(SQUARE, [[2.0, 2.0], [8.0, 8.0]])
    sim = dc.Simulation(s)
    sim.apply(targets=[[2.1, 2.0], [8.0, 4.0]])
    np.testing.assert_allclose(sim.positions, [[2.1, 2.0], [8.0, 7.6]], atol=1e-12)
    assert sim.result().fallback_robots[1] == 2
    sim.apply(headings=[math.pi, 0.0], targets=[[0.0, 0.0], [8.0, 0.0]], to_target=[False, True])
    np.testing.assert_allclose(sim.positions, [[1.7, 2.0], [8.0, 7.2]], atol=1e-12)
    assert sim.result().fallback_robots[2] == 1


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({}, "headings"),
        ({"headings": [0.0]}, "actions"),
        ({"headings": [0.0, float("nan")]}, "headings"),
        ({"targets": [[1.0, 1.0], [1.0, float("inf")]]}, "targets"),
        ({"targets": [1.0, 2.0, 3.0]}, "targets"),
        ({"headings": [0.0, 0.0], "targets": [[1, 1], [2, 2]]}, "to_target"),
        ({"headings": [0.0, 0.0], "to_target": [True, False]}, "to_target"),
        ({"headings": [0.0, 0.0], "targets": [[1, 1], [2, 2]], "to_target": [True]}, "to_target"),
    ],
)
def test_bad_actions_raise_naming_the_parameter_and_move_nothing(
    kwargs: dict[str, object], parameter: str
) -> None:
    sim = dc.Simulation(dc.Scenario(SQUARE, [[2.0, 2.0], [8.0, 8.0]]))
    with pytest.raises(dc.ParameterError) as err:
        sim.apply(**kwargs)  # type: ignore[arg-type]
    assert err.value.parameter == parameter
    assert sim.iteration == 0
    np.testing.assert_array_equal(sim.positions, [[2.0, 2.0], [8.0, 8.0]])


def test_planner_output_of_the_wrong_shape_is_an_error() -> None:
    class Bad:
        def plan(self, view: View) -> object:
            return np.zeros((len(view.positions), 3))

    with pytest.raises(dc.ParameterError, match="shape") as err:
        dc.run_planner(dc.Scenario(SQUARE, [[2.0, 2.0]]), Bad())  # type: ignore[arg-type]
    assert err.value.parameter == "planner"
    with pytest.raises(dc.ParameterError) as err:
        dc.run_planner(dc.Scenario(SQUARE, [[2.0, 2.0]]), object())  # type: ignore[arg-type]
    assert err.value.parameter == "planner"


def test_run_planner_stops_after_max_steps_and_goes_on_from_a_simulation() -> None:
    class East:
        def plan(self, view: View) -> np.ndarray:
            return np.zeros(len(view.positions))

    sim = dc.Simulation(dc.Scenario(SQUARE, [[1.0, 5.0]]))
    first = dc.run_planner(sim, East(), max_steps=5)
    assert first.iterations == 5
    second = dc.run_planner(sim, East(), max_steps=5)
    assert second.iterations == 10
    assert second.positions[-1, 0, 0] == pytest.approx(5.0, abs=1e-12)


def test_lloyd_planner_spreads_two_robots_to_the_half_centroids() -> None:
    s = dc.Scenario(SQUARE, [[3.0, 4.0], [6.0, 6.5]], max_iterations=200, stall_iterations=300)
    result = dc.Simulation(s, planner="lloyd").run()
    p = result.positions[-1]
    assert np.linalg.norm(p[0] - p[1]) == pytest.approx(5.0, abs=0.05)
    np.testing.assert_allclose(p.mean(axis=0), [5.0, 5.0], atol=0.05)
    assert (result.fallback_robots[1:] == 2).all()
    with pytest.raises(dc.ParameterError) as err:
        dc.Simulation(s, planner="nearest")  # type: ignore[arg-type]
    assert err.value.parameter == "planner"


def test_newly_explored_by_robot_sums_to_the_iteration_and_credits_the_first() -> None:
    s = dc.Scenario.preset("paper-fig7")
    result = dc.Simulation(s).run()
    by_robot = result.newly_explored_by_robot
    assert by_robot.shape == (result.iterations + 1, 5)
    np.testing.assert_array_equal(by_robot.sum(axis=1), result.newly_explored)
    # Two robots 1 m apart with r = 2: the second sees only what the first did not.
    two = dc.Scenario(SQUARE, [[5.0, 5.0], [6.0, 5.0]])
    start = dc.Simulation(two).result().newly_explored_by_robot[0]
    c = 0.2 + 0.4 * np.arange(25)
    cx, cy = np.meshgrid(c, c)
    near_a = (cx - 5.0) ** 2 + (cy - 5.0) ** 2 <= 4.0 * (1 + 1e-9)
    near_b = (cx - 6.0) ** 2 + (cy - 5.0) ** 2 <= 4.0 * (1 + 1e-9)
    assert start[0] == near_a.sum() == 81
    assert start[1] == (near_b & ~near_a).sum() == 22


def test_frontier_weights_are_phi_times_the_cell_area() -> None:
    s = dc.Scenario.preset("paper-fig7")
    sim = dc.Simulation(s)
    sim.run(max_steps=5)
    q = sim.frontier
    centres = np.array(s.density["centres"])
    phi = 3.0 * np.exp(
        -((q[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2) / (2 * 3.0**2)
    ).sum(axis=1)
    np.testing.assert_allclose(sim.frontier_weights, phi * 0.4 * 0.4, rtol=1e-12)
    assert len(sim.frontier_weights) == len(sim.frontier_indices)
