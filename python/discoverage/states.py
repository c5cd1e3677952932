"""The states of a grid cell, as ``Simulation.states`` and ``Simulation.truth`` hold them.

``CellState`` is an :class:`~enum.IntEnum`: its members are the very integers of the state
arrays (uint8), so ``sim.states == CellState.FREE`` and ``sim.states == 1`` are the same
test, and ``CellState(int(sim.states[iy, ix]))`` names one cell's state.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["CellState"]


class CellState(IntEnum):
    """A grid cell's state. ``Map.states`` uses the first three (a map has no frontier)."""

    #: Not seen yet (and no frontier cell).
    UNKNOWN = 0
    #: Seen, free.
    FREE = 1
    #: Seen, an obstacle (or outside the region).
    OBSTACLE = 2
    #: Unknown and next to a free cell (4 or 8 neighbours: the scenario's ``neighbourhood``).
    FRONTIER = 3
