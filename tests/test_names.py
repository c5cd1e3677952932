"""One word per idea (issue 15): the renamed attributes and arguments, their old names kept
for one release behind a DeprecationWarning, the cell states as an IntEnum, and what the
package exports."""

from __future__ import annotations

import numpy as np
import pytest

import discoverage as dc
import discoverage.errors

SQUARE = [[0.0, 0.0], [10.0, 0.0], [10.0, 8.0], [0.0, 8.0]]


def _grid() -> np.ndarray:
    occupancy = np.full((40, 50), -1, dtype=np.int8)
    occupancy[10:20, 10:20] = 0
    return occupancy


def test_voronoi_cells_are_named_as_such_and_cells_warns() -> None:
    sim = dc.Simulation("paper-fig7")
    cells = sim.voronoi_cells
    assert len(cells) == 5 and all(c.shape[1] == 2 for c in cells)
    with pytest.deprecated_call(match=r"Simulation\.cells.*Simulation\.voronoi_cells"):
        old = sim.cells
    assert len(old) == 5
    for a, b in zip(old, cells):
        np.testing.assert_array_equal(a, b)


def test_control_decision_voronoi_cells_and_partition_with_their_old_names() -> None:
    d = dc.Controller(SQUARE).decide(_grid(), (0.0, 0.0), 0.2, [[3.0, 3.0], [3.6, 3.2]])
    assert d.partition == "convex" and len(d.voronoi_cells) == 2
    with pytest.deprecated_call(match=r"ControlDecision\.cells"):
        assert len(d.cells) == 2
    with pytest.deprecated_call(match=r"ControlDecision\.cell_model"):
        assert d.cell_model == "convex"
    assert repr(d) == "ControlDecision(robots=2, partition='convex')"


def test_controller_partition_is_the_scenario_word_and_cells_is_its_old_name() -> None:
    c = dc.Controller(SQUARE, partition="geodesic")
    assert c.partition == "geodesic"
    with pytest.deprecated_call(match=r"Controller\(cells=\.\.\.\)"):
        old = dc.Controller(SQUARE, cells="geodesic")
    assert old == c
    with pytest.deprecated_call(match=r"Controller\.cells"):
        assert c.cells == "geodesic"
    with pytest.raises(dc.ParameterError, match="given twice") as e:
        dc.Controller(SQUARE, partition="convex", cells="convex")
    assert e.value.parameter == "partition"
    # A mistake in the old keyword is named as the caller wrote it.
    with pytest.deprecated_call(), pytest.raises(dc.ParameterError) as e:
        dc.Controller(SQUARE, cells="voronoi")
    assert e.value.parameter == "cells"


def test_best_heading_takes_heading_mode_as_a_scenario_does() -> None:
    pts, w = [[1.0, 1.0], [-1.0, -1.0]], [1.0, 1.0]
    local = dc.best_heading([0, 0], pts, w, previous=0.5, heading_mode="local")
    assert local == pytest.approx(np.pi / 4, abs=1e-6)
    assert dc.best_heading([0, 0], pts, w, 0.5, 0.5, 2.0, "local") == local  # positional
    with pytest.deprecated_call(match=r"best_heading\(mode=\.\.\.\)"):
        assert dc.best_heading([0, 0], pts, w, previous=0.5, mode="local") == local
    with pytest.raises(dc.ParameterError) as e:
        dc.best_heading([0, 0], pts, w, heading_mode="globl")  # type: ignore[arg-type]
    assert e.value.parameter == "heading_mode"
    with pytest.raises(dc.ParameterError, match="given twice"):
        dc.best_heading([0, 0], pts, w, heading_mode="local", mode="local")


def test_one_metric_one_name_now_on_a_simulation_and_per_iteration_on_its_result() -> None:
    # A Simulation's attribute is the value now; the RunResult's of the same name is its
    # value at every iteration (index 0 the start): the last entry is the Simulation's.
    sim = dc.Simulation("paper-fig7")
    result = sim.run(max_steps=12)
    for name in ("explored_fraction", "positions", "headings"):
        now = np.asarray(getattr(sim, name))
        series = np.asarray(getattr(result, name))
        assert series.shape == (13, *now.shape), name
        np.testing.assert_array_equal(series[-1], now)
    assert sim.cells_in_region == result.cells_in_region == result.summary["cells_in_region"]


def test_cell_states_are_an_int_enum_equal_to_the_state_codes() -> None:
    assert [int(s) for s in dc.CellState] == [0, 1, 2, 3]
    assert [s.name for s in dc.CellState] == ["UNKNOWN", "FREE", "OBSTACLE", "FRONTIER"]
    assert (dc.UNKNOWN, dc.FREE, dc.OBSTACLE, dc.FRONTIER) == tuple(dc.CellState)
    assert dc.FREE is dc.CellState.FREE and dc.FREE == 1
    sim = dc.Simulation("paper-fig7")
    states = sim.states
    assert states.dtype == np.uint8  # plain integer arrays, as before
    np.testing.assert_array_equal(states == dc.CellState.FRONTIER, states == 3)
    assert int(np.sum(states == dc.FRONTIER)) == len(sim.frontier)
    assert dc.CellState(int(states.flat[sim.frontier_indices[0]])) is dc.CellState.FRONTIER


def test_the_exports_are_the_api() -> None:
    assert "CellState" in dc.__all__
    assert "time_partition" not in dc.__all__  # a bench helper, not the API
    assert callable(dc._core.time_partition)
    assert set(dc.__all__) <= set(dir(dc))
    assert "InternalError" in discoverage.errors.__all__
    for name in discoverage.errors.__all__:
        assert issubclass(getattr(discoverage.errors, name), dc.DiscoverageError)
        assert name in dc.__all__
