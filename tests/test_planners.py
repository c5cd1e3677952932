"""The baseline planners from Python (docs/planners.md): chosen by the scenario key
``planner`` or by ``Simulation(..., planner=...)``, parameters under ``planner_params``,
errors naming the key, every planner exploring a map with walls without entering one, the
same run for the same seed."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from conftest import GOLDEN

import discoverage as dc

PLANNERS = (
    "discoverage",
    "nearest-frontier",
    "utility",
    "voronoi-frontier",
    "lloyd",
    "random-walk",
)
SQUARE = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]


def walls() -> dc.Scenario:
    """A 12 x 8 m room of 0.4 m cells split by a wall with a door, two robots on the left."""
    occupancy = np.zeros((20, 30), dtype=np.int8)  # ROS values: 0 free, 100 occupied
    occupancy[0, :] = occupancy[-1, :] = occupancy[:, 0] = occupancy[:, -1] = 100
    occupancy[:, 15] = 100
    occupancy[8:11, 15] = 0  # the door
    m = dc.Map.from_array(occupancy, resolution=0.4)
    return dc.Scenario(map=m, robots=[[1.0, 1.0], [1.0, 6.8]], vision_radius=1.6)


def test_the_scenario_key_chooses_the_planner_and_the_keyword_overrides_it() -> None:
    s = dc.Scenario(SQUARE, [[2.0, 2.0], [8.0, 8.0]])
    assert s.planner == "discoverage"
    for name in PLANNERS:
        chosen = s.replace(planner=name)
        assert chosen.planner == name
        assert dc.Scenario.from_toml_str(chosen.to_toml()) == chosen
        by_key = dc.Simulation(chosen).run()
        by_keyword = dc.Simulation(s, planner=name).run()
        np.testing.assert_array_equal(by_key.positions, by_keyword.positions, err_msg=name)
        assert by_key.iterations == by_keyword.iterations, name
    # The default is DisCoverage's run, the paper's numbers.
    fig7 = dc.Scenario.preset("paper-fig7")
    assert dc.Simulation(fig7).run() == dc.Simulation(fig7, planner="discoverage").run()
    assert dc.Simulation(fig7).run().iterations == GOLDEN["paper-fig7"]["iterations"]


def test_planner_params_are_read_with_defaults_for_what_is_left_out() -> None:
    s = dc.Scenario(
        SQUARE,
        [[2.0, 2.0]],
        planner="nearest-frontier",
        planner_params={"nearest-frontier": {"gain_scale": 0.5}},
    )
    nf = s.planner_params["nearest-frontier"]
    assert nf == {
        "potential_scale": 3.0,
        "gain_scale": 0.5,
        "min_frontier_size": 0.75,
        "progress_iterations": 30,
    }
    assert s.planner_params["random-walk"] == {"seed": 0, "min_hold": 5, "max_hold": 20}
    text = s.to_toml()
    assert "[planner_params.nearest-frontier]" in text and "gain_scale = 0.5" in text
    assert dc.Scenario.from_toml_str(text) == s
    assert s != s.replace(planner_params={"nearest-frontier": {"gain_scale": 0.25}})


@pytest.mark.parametrize(
    ("keys", "parameter"),
    [
        ({"planner": "nearest"}, "planner"),
        ({"planner_params": {"utility": {"beta": -0.1}}}, "planner_params.utility.beta"),
        (
            {"planner_params": {"random-walk": {"min_hold": 4, "max_hold": 3}}},
            "planner_params.random-walk.max_hold",
        ),
        ({"planner_params": {"lloyd": {}}}, "planner_params.lloyd"),
    ],
)
def test_bad_planner_keys_raise_errors_naming_the_key(keys: dict[str, Any], parameter: str) -> None:
    with pytest.raises(dc.ParameterError) as e:
        dc.Scenario(SQUARE, [[2.0, 2.0]], **keys)
    assert e.value.parameter == parameter


def test_a_bad_planner_keyword_names_planner() -> None:
    with pytest.raises(dc.ParameterError, match="random-walk") as e:
        dc.Simulation(dc.Scenario(SQUARE, [[2.0, 2.0]]), planner="greedy")  # type: ignore[arg-type]
    assert e.value.parameter == "planner"


def free_cells_only(sim: dc.Simulation, positions: np.ndarray) -> None:
    """Every position of every iteration lies in a free cell of the truth."""
    states = sim.truth
    res = sim.scenario.resolution
    cells = np.floor(positions.reshape(-1, 2) / res).astype(int)
    assert (states[cells[:, 1], cells[:, 0]] == 1).all()


@pytest.mark.parametrize("name", PLANNERS)
def test_every_planner_explores_a_map_with_walls_without_entering_one(name: str) -> None:
    s = walls().replace(planner=name, max_iterations=150)
    sim = dc.Simulation(s)
    start = sim.explored_fraction
    result = sim.run()
    free_cells_only(sim, result.positions)
    assert result.explored_fraction[-1] > start
    if name in ("discoverage", "nearest-frontier", "utility", "voronoi-frontier"):
        # Through the door: the right half is explored too.
        assert result.explored_fraction[-1] > 0.9, result.explored_fraction[-1]
    again = dc.Simulation(s).run()
    assert again == result


def test_the_random_walk_is_the_same_for_a_seed_and_another_for_another() -> None:
    s = walls().replace(planner="random-walk", max_iterations=40)
    a = dc.Simulation(s).run()
    b = dc.Simulation(s).run()
    c = dc.Simulation(s.replace(planner_params={"random-walk": {"seed": 1}})).run()
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, c.positions)


def test_run_batch_runs_the_scenarios_planner() -> None:
    s = dc.Scenario(SQUARE, [[2.0, 2.0], [8.0, 8.0]], planner="utility")
    [batch] = dc.run_batch([s])
    assert batch == dc.Simulation(s).run()
    other = dc.Simulation(s, planner="discoverage").run()
    assert batch.positions.shape != other.positions.shape or not np.array_equal(
        batch.positions, other.positions
    )


def test_the_planner_given_to_simulation_is_the_one_its_result_records() -> None:
    s = dc.Scenario.preset("paper-fig7")
    result = dc.Simulation(s, planner="lloyd").run()
    assert result.scenario.planner == "lloyd"
    again = dc.Simulation(result.scenario).run()
    assert again == result
