"""discoverage: DisCoverage multi-robot exploration (Haumann et al., ICRA 2010).

Each robot owns its Voronoi cell of a convex region and turns toward the heading that
maximises a sum over the frontier cells of its cell; with no frontier it falls back to
centroidal coverage. The engine is Rust (``discoverage._core``); this package is its face.

>>> import discoverage as dc
>>> sim = dc.Simulation(dc.Scenario.preset("paper-fig7"))
>>> result = sim.run()
>>> result.end_reason
'complete'
"""

from __future__ import annotations

from discoverage._core import (
    ControlDecision,
    Controller,
    Map,
    RunResult,
    Scenario,
    Simulation,
    __version__,
    best_heading,
    map_generators,
    maps,
    objective,
    objective_derivative,
    partition,
    presets,
    run_batch,
)
from discoverage._core import time_partition as time_partition  # for the bench, not the API
from discoverage.comparison import CompareResult, compare
from discoverage.errors import (
    DiscoverageError,
    DiscoverageIOError,
    ExecutorError,
    InputError,
    InternalError,
    ParameterError,
    RegionError,
    ScenarioFileError,
    UnknownPresetError,
)
from discoverage.planning import Planner, View, run_planner
from discoverage.states import CellState

#: The cell states of ``Simulation.states`` one by one (members of :class:`CellState`, equal
#: to the integers 0, 1, 2, 3 of the state arrays).
UNKNOWN, FREE, OBSTACLE, FRONTIER = (
    CellState.UNKNOWN,
    CellState.FREE,
    CellState.OBSTACLE,
    CellState.FRONTIER,
)

__all__ = [
    "FREE",
    "FRONTIER",
    "OBSTACLE",
    "UNKNOWN",
    "CellState",
    "CompareResult",
    "ControlDecision",
    "Controller",
    "DiscoverageError",
    "DiscoverageIOError",
    "ExecutorError",
    "InputError",
    "InternalError",
    "Map",
    "ParameterError",
    "Planner",
    "RegionError",
    "RunResult",
    "Scenario",
    "ScenarioFileError",
    "Simulation",
    "UnknownPresetError",
    "View",
    "__version__",
    "best_heading",
    "compare",
    "map_generators",
    "maps",
    "objective",
    "objective_derivative",
    "partition",
    "presets",
    "run_batch",
    "run_planner",
]
