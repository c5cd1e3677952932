"""Planners written in Python: a class with one method, run through the engine's world.

A planner gets a :class:`View` of the robots' belief each iteration and returns what the
robots should do, either a heading per robot (radians, shape ``(n,)``) or a target point per
robot (metres, shape ``(n, 2)``), or both with a mask choosing per robot. The engine then
moves the robots through the same motion law as its own planners (a step of at most
``speed``, cut at the region and, with ``stay_in_cell``, at each robot's Voronoi cell),
senses, updates the frontier and records the metrics::

    import numpy as np
    import discoverage as dc

    class East:
        def plan(self, view):
            return np.zeros(len(view.positions))       # every robot heads east

    result = dc.run_planner(dc.Scenario.preset("paper-fig7"), East(), max_steps=20)

Cost: each iteration copies the belief (one byte per grid cell) and the frontier into numpy
arrays and calls back into Python, so the harness adds O(grid cells + frontier cells) per
iteration to the planner's own work. Measured (median, 2-core machine): building the view
takes 6 µs on the paper's 50 x 38 grid (an engine iteration there: 21 µs) and 0.29 ms on a
1024 x 1024 grid with 100 robots (an engine iteration: 1.6 ms); the move itself
(``Simulation.apply``) costs what the engine's own move, sensing and frontier update cost.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol, Union

import numpy as np
import numpy.typing as npt

from discoverage import _core
from discoverage.errors import ParameterError

FloatArray = npt.NDArray[np.float64]

#: What a planner returns: headings ``(n,)``, targets ``(n, 2)``, or a mapping of the
#: keywords of :meth:`Simulation.apply <discoverage.Simulation.apply>` (``"headings"``,
#: ``"targets"``, and ``"to_target"`` to mix the two per robot).
PlannerOutput = Union[npt.ArrayLike, Mapping[str, npt.ArrayLike]]


@dataclass(frozen=True)
class View:
    """What a planner sees in one iteration (copies: the planner may keep or change them).

    ``states`` holds the belief, shape ``(ny, nx)``, row 0 at ``origin`` (the lower-left
    corner of cell (0, 0)), values 0 unknown, 1 free, 2 obstacle, 3 frontier. The frontier
    arrays are aligned: ``frontier[k]`` is the centre of the cell with linear index
    ``frontier_indices[k]``, owned by robot ``frontier_owners[k]``, weighted
    ``frontier_weights[k]`` (phi times the cell area) in DisCoverage's objective.
    """

    iteration: int
    states: npt.NDArray[np.uint8]
    origin: tuple[float, float]
    resolution: float
    positions: FloatArray
    headings: FloatArray
    frontier: FloatArray
    frontier_indices: npt.NDArray[np.uint32]
    frontier_owners: npt.NDArray[np.uint32]
    frontier_weights: FloatArray
    speed: float


class Planner(Protocol):
    """Anything with a ``plan`` method from a :class:`View` to headings or targets."""

    def plan(self, view: View) -> PlannerOutput: ...


def view_of(sim: _core.Simulation) -> View:
    """The :class:`View` of ``sim`` in its current state."""
    return View(
        iteration=sim.iteration,
        states=sim.states,
        origin=sim.origin,
        resolution=sim.resolution,
        positions=sim.positions,
        headings=sim.headings,
        frontier=sim.frontier,
        frontier_indices=sim.frontier_indices,
        frontier_owners=sim.frontier_owners,
        frontier_weights=sim.frontier_weights,
        speed=sim.scenario.speed,
    )


def apply_output(sim: _core.Simulation, output: PlannerOutput) -> str | None:
    """Moves the robots of ``sim`` by a planner's ``output`` (see :data:`PlannerOutput`);
    returns the end reason once the run is over, else None."""
    if isinstance(output, Mapping):
        keys = set(map(str, output))
        if not keys or not keys <= {"headings", "targets", "to_target"}:
            raise ParameterError(
                "a planner's mapping takes the keys 'headings', 'targets' and 'to_target', "
                f"got {sorted(keys)}",
                "planner",
            )
        return sim.apply(
            headings=output.get("headings"),
            targets=output.get("targets"),
            to_target=output.get("to_target"),  # type: ignore[arg-type]
        )
    array = np.asarray(output, dtype=float)
    if array.ndim == 1:
        return sim.apply(headings=array)
    if array.ndim == 2 and array.shape[1] == 2:
        return sim.apply(targets=array)
    raise ParameterError(
        f"a planner must return headings of shape (n,) or targets of shape (n, 2), "
        f"got shape {array.shape}",
        "planner",
    )


def run_planner(
    scenario: _core.Scenario | _core.Simulation,
    planner: Planner,
    *,
    max_steps: int | None = None,
) -> _core.RunResult:
    """Runs ``planner`` on ``scenario`` (or on a simulation under way) until the run ends or
    ``max_steps`` iterations have run; returns the result."""
    if not callable(getattr(planner, "plan", None)):
        raise ParameterError("must have a plan(view) method", "planner")
    if max_steps is not None and (isinstance(max_steps, bool) or max_steps < 0):
        raise ParameterError(f"must be None or >= 0, got {max_steps!r}", "max_steps")
    sim = scenario if isinstance(scenario, _core.Simulation) else _core.Simulation(scenario)
    steps = 0
    while not sim.done and (max_steps is None or steps < max_steps):
        apply_output(sim, planner.plan(view_of(sim)))
        steps += 1
    return sim.result()
