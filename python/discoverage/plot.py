"""Figures of a run: the map, the coverage curve, the objective H over the heading, a GIF.

Needs matplotlib, the optional extra ``discoverage[plot]`` (``pip install 'discoverage[plot]'``).
``import discoverage`` never imports this module; this module imports matplotlib only when a
function draws, so :func:`snapshot` and :func:`objective_curve` work without it.

Every drawing function takes ``ax=None`` (a new figure when None) and returns the axes it drew
on; the figure is ``ax.figure``. A *source* is a :class:`~discoverage.Simulation` (its current
state) or a :class:`~discoverage.RunResult` with an ``iteration`` index (0 is the start; None is
the last). The state of a result at an iteration is not stored in the result, so it is rebuilt
by running the result's scenario again to that iteration, with the prior reveals the result
recorded (:class:`Replay`; runs are deterministic, and the rebuilt positions are checked
against the recorded ones).

>>> import discoverage as dc
>>> from discoverage import plot
>>> result = dc.Simulation(dc.Scenario.preset("paper-fig7")).run()
>>> ax = plot.plot_map(result, iteration=20)            # doctest: +SKIP
>>> ax = plot.plot_coverage(result)                      # doctest: +SKIP
>>> plot.animate(result, "fig7.gif")                     # doctest: +SKIP
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

import numpy as np
import numpy.typing as npt

from discoverage import _core
from discoverage.errors import InputError
from discoverage.viewer import to_html

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "CELL_ALPHA",
    "DENSITY_COLOUR",
    "MAP_COLOURS",
    "ROBOT_COLOURS",
    "STATE_COLOURS",
    "WORLD_COLOURS",
    "GifRecorder",
    "ObjectiveCurve",
    "Replay",
    "Snapshot",
    "animate",
    "cells_rgba",
    "density_at",
    "figure_png",
    "gif_bytes",
    "has_walls",
    "new_axes",
    "objective_curve",
    "plot_angular_component",
    "plot_coverage",
    "plot_map",
    "plot_objective",
    "plot_occupancy",
    "require_matplotlib",
    "robot_colours",
    "robot_paths",
    "snapshot",
    "time_optimal_curve",
    "to_html",
    "voronoi_edges",
    "world_outside",
    "world_rgba",
]

FloatArray = npt.NDArray[np.float64]
Source = Union[_core.Simulation, _core.RunResult, _core.Scenario]

#: Colours of the cell states 0 unknown, 1 free, 2 obstacle (outside Q), 3 frontier.
STATE_COLOURS = ("#c8c8c8", "#ffffff", "#ffffff", "#e6550d")
#: Colours of a map's cell states 0 unknown, 1 free, 2 obstacle (:func:`plot_occupancy`).
MAP_COLOURS = ("#9a9a9a", "#ffffff", "#000000")
#: Colours of a world with walls (:func:`plot_map`, :func:`world_rgba`): cells outside the
#: world (a map's unknown cells, a region's outside), unknown, known free, known wall,
#: frontier, and (``truth=True``) a wall of the truth not yet seen.
WORLD_COLOURS = {
    "outside": "#ffffff",
    "unknown": "#c8c8c8",
    "free": "#ffffff",
    "wall": "#262626",
    "frontier": "#e6550d",
    "hidden_wall": "#a0a0a0",
}
#: Colour of the density contours (their middle level; lighter below, darker above).
DENSITY_COLOUR = "#31a354"
#: Opacity of the robots' cells over known free space (half of it over unknown space).
CELL_ALPHA = 0.4
ROBOT_COLOURS = (
    "#1f77b4",
    "#2ca02c",
    "#9467bd",
    "#d62728",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
    "#ff7f0e",
)


def require_matplotlib() -> Any:
    """``matplotlib.pyplot``, or an ImportError that names the extra to install."""
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - matplotlib is in the test extra
        raise ImportError(
            "discoverage.plot needs matplotlib, the optional extra discoverage[plot]: "
            "pip install 'discoverage[plot]'"
        ) from e
    return plt


def new_axes(ax: Axes | None = None, figsize: tuple[float, float] = (6.0, 5.0)) -> Axes:
    """``ax``, or the axes of a new figure."""
    if ax is not None:
        return ax
    plt = require_matplotlib()
    # constrained layout: labels, titles and legends outside the axes stay in the figure
    # even when it is saved with a plain savefig
    fig = plt.figure(figsize=figsize, layout="constrained")
    new: Axes = fig.add_subplot(1, 1, 1)
    return new


# --------------------------------------------------------------------------------------------
# The state of a run at one iteration
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Snapshot:
    """Everything a figure needs about one iteration of one run (numpy arrays; see
    :class:`~discoverage.Simulation` for their meaning). ``trajectories`` holds the positions
    of iterations 0..``iteration``, shape (iteration + 1, N, 2)."""

    scenario: _core.Scenario
    iteration: int
    states: npt.NDArray[np.uint8]
    origin: tuple[float, float]
    resolution: float
    positions: FloatArray
    headings: FloatArray
    cells: list[FloatArray]
    frontier: FloatArray
    frontier_indices: npt.NDArray[np.uint32]
    frontier_owners: npt.NDArray[np.uint32]
    explored_fraction: float
    trajectories: FloatArray
    #: ``phi(q) * res²`` of each frontier cell, where given (None: computed from the
    #: scenario's density, as the figures of ``reproduce`` were made).
    weights: FloatArray | None = None
    #: The ground truth (1 ground to explore, 2 obstacle), where taken.
    truth: npt.NDArray[np.uint8] | None = None
    #: ``Simulation.paths()``, where taken: every cell's owner (-1: a known obstacle), the
    #: owner's path length (inf: no path) and first waypoint, shapes (ny, nx), (ny, nx) and
    #: (ny, nx, 2).
    owners: npt.NDArray[np.int64] | None = None
    lengths: FloatArray | None = None
    waypoints: FloatArray | None = None
    #: The cells outside the world (ny, nx): a map's unknown cells, the outside of a region;
    #: known obstacles from the start (:func:`world_outside`). None: not taken.
    outside: npt.NDArray[np.bool_] | None = None

    @staticmethod
    def of_simulation(
        sim: _core.Simulation,
        paths: bool | None = None,
        outside: npt.NDArray[np.bool_] | None = None,
    ) -> Snapshot:
        """The current state of ``sim``. ``paths``: take ``sim.paths()`` too (None: for
        geodesic cells, whose figures fill the cells and draw the paths); ``outside``: the
        scenario's :func:`world_outside`, when already known (computed for a world with
        walls otherwise)."""
        sc = sim.scenario
        take_paths = sc.partition == "geodesic" if paths is None else bool(paths)
        cell_paths = sim.paths() if take_paths else None
        if outside is None and has_walls(sc):
            outside = world_outside(sc)
        return Snapshot(
            scenario=sim.scenario,
            iteration=sim.iteration,
            states=sim.states,
            origin=sim.origin,
            resolution=sim.resolution,
            positions=sim.positions,
            headings=sim.headings,
            cells=sim.voronoi_cells,
            frontier=sim.frontier,
            frontier_indices=sim.frontier_indices,
            frontier_owners=sim.frontier_owners,
            explored_fraction=sim.explored_fraction,
            trajectories=sim.result().positions,
            truth=sim.truth,
            owners=None if cell_paths is None else cell_paths["owners"],
            lengths=None if cell_paths is None else cell_paths["lengths"],
            waypoints=None if cell_paths is None else cell_paths["waypoints"],
            outside=outside,
        )

    def frontier_weights(self) -> FloatArray:
        """``w_q = phi(q) * res²`` of every frontier cell (algorithm.md section 5): the
        engine's weights where the snapshot holds them."""
        if self.weights is not None:
            return self.weights
        phi = density_at(self.scenario, self.frontier, self.frontier_indices)
        return phi * self.resolution**2


def snapshot(
    source: Source, iteration: int | None = None, *, paths: bool | None = None
) -> Snapshot:
    """The state of a Simulation now, or of a RunResult at ``iteration`` (None: the last);
    ``paths`` as in :meth:`Snapshot.of_simulation`."""
    if isinstance(source, _core.Scenario):  # its start
        if iteration not in (None, 0):
            raise InputError(
                f"iteration: a Scenario is its start (iteration 0), got {iteration}; "
                "run it (dc.Simulation(scenario).run()) to look further"
            )
        return Snapshot.of_simulation(_core.Simulation(source), paths)
    if isinstance(source, _core.ControlDecision):
        raise InputError(
            "source: a ControlDecision holds no map (the occupancy grid is the robot "
            "stack's); draw its cells, frontier and targets from decision.voronoi_cells, "
            "decision.frontier and decision.targets, or give a Simulation, a RunResult or "
            "a Scenario"
        )
    if not isinstance(source, _core.RunResult) and not isinstance(source, _core.Simulation):
        raise InputError(
            "source: must be a Simulation, a RunResult, a Scenario or a Snapshot, got "
            f"{type(source).__name__}"
        )
    if isinstance(source, _core.Simulation):
        if iteration is not None and iteration != source.iteration:
            raise InputError(
                f"iteration: a Simulation is at iteration {source.iteration}, got {iteration}; "
                "pass its RunResult (sim.result()) to look back"
            )
        return Snapshot.of_simulation(source, paths)
    last = source.iterations
    k = last if iteration is None else int(iteration)
    if not 0 <= k <= last:
        raise InputError(f"iteration: must be in 0..{last}, got {iteration}")
    replay = Replay(source)
    replay.advance(k)
    return Snapshot.of_simulation(replay.sim, paths)


class Replay:
    """A result's run made again, iteration by iteration: a Simulation of its scenario
    that takes the result's prior reveals (``revealed_cells`` at ``revealed_at``) where the
    run took them, checked against the recorded positions at every iteration it reaches.
    Runs are deterministic, so this is the run that was made, with the scenario's planner.
    A run driven otherwise cannot be made again this way and raises an InputError: by
    ``Simulation(scenario, planner=...)`` (the result's scenario does not record that
    choice), by a planner written in Python (``run_planner``) or by ``Simulation.apply``."""

    def __init__(self, result: _core.RunResult) -> None:
        self.result = result
        self.sim = _core.Simulation(result.scenario)
        at = np.asarray(result.revealed_at, dtype=np.int64)
        cells = np.asarray(result.revealed_cells, dtype=np.int64)
        self._reveals = {int(k): cells[at == k] for k in np.unique(at)}
        self._take_reveals()
        self._check()

    def advance(self, k: int) -> _core.Simulation:
        """The simulation at iteration ``k`` (at or after the one it is at)."""
        if not self.sim.iteration <= k <= self.result.iterations:
            raise InputError(
                f"iteration: must be in {self.sim.iteration}..{self.result.iterations}, got {k}"
            )
        while self.sim.iteration < k:
            self.sim.step()
            self._take_reveals()
            self._check()
        return self.sim

    def _take_reveals(self) -> None:
        cells = self._reveals.get(self.sim.iteration)
        if cells is not None and len(cells):
            mask = np.zeros(self.sim.states.shape, dtype=bool)
            mask.ravel()[cells] = True
            self.sim.reveal_cells(mask)

    def _check(self) -> None:
        k = self.sim.iteration
        recorded = self.result.positions[k]
        if (
            not np.array_equal(self.sim.positions, recorded)
            or self.sim.explored_fraction != self.result.explored_fraction[k]
            or (self.sim.done and k < self.result.iterations)
        ):
            raise InputError(
                f"iteration: running the result's scenario again does not reach the recorded "
                f"state of iteration {k}: a run driven by another planner or by "
                "Simulation.apply, or a result from another version of the engine; draw such "
                "a run from its Simulation while it runs (Snapshot.of_simulation, GifRecorder)"
            )


def density_at(
    scenario: _core.Scenario,
    points: npt.ArrayLike,
    indices: npt.ArrayLike | None = None,
) -> FloatArray:
    """phi at ``points`` (k, 2), as the engine computes it (algorithm.md section 5). A "grid"
    density is defined on the map's cells only: then give the cells' linear ``indices``."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    d = scenario.density
    kind = d.get("kind", "uniform")
    if kind == "uniform":
        return np.ones(len(pts))
    if kind == "gaussian_mixture":
        centres = np.asarray(d["centres"], dtype=float).reshape(-1, 2)
        s, a = float(d["sigma"]), float(d["scale"])
        acc = np.zeros(len(pts))
        for cx, cy in centres:
            dx = pts[:, 0] - cx
            dy = pts[:, 1] - cy
            acc = acc + np.exp(-(dx * dx + dy * dy) / (2.0 * s * s))
        return a * acc
    if kind == "grid":
        if indices is None:
            raise InputError("indices: a grid density needs the cells' linear indices")
        values = np.asarray(d["values"], dtype=float)
        return np.asarray(values.ravel()[np.asarray(indices, dtype=np.intp)], dtype=float)
    raise InputError(f"density.kind: unknown kind {kind!r}")


# --------------------------------------------------------------------------------------------
# The objective H over the heading
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ObjectiveCurve:
    """H(delta) of one robot sampled over the headings, and its maxima.

    ``maxima`` are the local maximisers (each refined by the engine's local heading search
    from the best sample), highest first; ``top`` are those whose H is within ``rel_tol`` of
    the highest (the global maxima; two in a symmetric scene like Fig. 3)."""

    headings: FloatArray
    values: FloatArray
    maxima: FloatArray
    maxima_values: FloatArray
    top: FloatArray
    heading: float
    theta: float
    sigma: float


def objective_curve(
    source: Source | Snapshot,
    robot: int = 0,
    *,
    iteration: int | None = None,
    theta: float | None = None,
    sigma: float | None = None,
    samples: int = 3600,
    rel_tol: float = 1e-6,
) -> ObjectiveCurve:
    """H(delta) of ``robot`` over its own frontier cells, for headings in [-pi, pi]
    (``samples`` + 1 points), with theta and sigma of the scenario unless given."""
    snap = source if isinstance(source, Snapshot) else snapshot(source, iteration)
    if not 0 <= robot < len(snap.positions):
        raise InputError(f"robot: must be in 0..{len(snap.positions) - 1}, got {robot}")
    th = snap.scenario.theta if theta is None else float(theta)
    sg = snap.scenario.sigma if sigma is None else float(sigma)
    mine = snap.frontier_owners == robot
    points = snap.frontier[mine]
    weights = snap.frontier_weights()[mine]
    p = snap.positions[robot]
    h = np.linspace(-math.pi, math.pi, samples + 1)
    values = _core.objective(p, h, points, weights, th, sg)
    maxima: list[float] = []
    if len(points) and np.any(weights > 0):
        ring = values[:-1]  # h[-1] is h[0] + 2 pi
        n = len(ring)
        dh = 2.0 * math.pi / n
        peaks = [i for i in range(n) if ring[i] > ring[i - 1] and ring[i] >= ring[(i + 1) % n]]
        for i in peaks:
            x = _refine_maximum(p, points, weights, float(h[i] - dh), float(h[i] + dh), th, sg)
            if all(abs(_wrap(x - m)) > 1e-6 for m in maxima):
                maxima.append(x)
    mx = np.array(maxima, dtype=float)
    mv = _core.objective(p, mx, points, weights, th, sg) if len(mx) else np.zeros(0)
    order = np.argsort(-mv, kind="stable")
    mx, mv = mx[order], mv[order]
    top = mx[mv >= mv[0] * (1.0 - rel_tol)] if len(mv) else mx
    return ObjectiveCurve(
        headings=h,
        values=values,
        maxima=mx,
        maxima_values=mv,
        top=np.sort(top),
        heading=float(snap.headings[robot]),
        theta=th,
        sigma=sg,
    )


def _refine_maximum(
    p: FloatArray,
    points: FloatArray,
    weights: FloatArray,
    lo: float,
    hi: float,
    theta: float,
    sigma: float,
) -> float:
    """The maximiser of H in [lo, hi] around a sampled peak, by bisection on the sign of
    dH/d delta (eq. 7). Not the engine's heading search: that one steps by theta/4 and can
    step over bumps narrower than that, which is what it should do for a robot but not what
    a figure of H should show."""

    def slope(x: float) -> float:
        return float(_core.objective_derivative(p, [x], points, weights, theta, sigma)[0])

    if slope(lo) <= 0.0 or slope(hi) > 0.0:  # a sampled peak on a flat stretch: take the middle
        return _wrap_heading(0.5 * (lo + hi))
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if slope(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return _wrap_heading(0.5 * (lo + hi))


def _counter_clockwise(corners: FloatArray) -> FloatArray:
    """The corners in counter-clockwise order (reversed when given clockwise)."""
    x, y = corners[:, 0], corners[:, 1]
    twice_area = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return corners[::-1].copy() if twice_area < 0 else corners


def _wrap(x: float) -> float:
    """``x`` wrapped into [-pi, pi) (eq. 3)."""
    return x - 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))


def _wrap_heading(x: float) -> float:
    """``x`` wrapped into (-pi, pi]."""
    y = _wrap(x)
    return math.pi if y <= -math.pi else y


def _clusters(xs: FloatArray, gap: float) -> list[FloatArray]:
    """Sorted values split where two neighbours are more than ``gap`` apart."""
    groups: list[list[float]] = []
    for x in np.sort(xs):
        if groups and float(x) - groups[-1][-1] <= gap:
            groups[-1].append(float(x))
        else:
            groups.append([float(x)])
    return [np.array(g) for g in groups]


def _pi_label(x: float) -> str:
    """A heading as a multiple of pi/4 when it is one (to 1e-3), else in radians."""
    q = x / (math.pi / 4)
    if abs(q - round(q)) < 1e-3:
        n = round(q)
        names = {
            0: "0",
            1: "π/4",
            -1: "-π/4",
            2: "π/2",
            -2: "-π/2",
            3: "3π/4",
            -3: "-3π/4",
            4: "π",
            -4: "-π",
        }
        return names[n]
    return f"{x:.2f}"


def plot_objective(
    source: Source | Snapshot | ObjectiveCurve,
    robot: int = 0,
    *,
    iteration: int | None = None,
    theta: float | None = None,
    sigma: float | None = None,
    ax: Axes | None = None,
    label: str | None = None,
    colour: str | None = None,
    mark_maxima: bool = True,
    maxima: int | None = None,
    mark_heading: bool = False,
    normalise: bool = False,
) -> Axes:
    """H(delta) over the heading in [-pi, pi] (Fig. 3c, Fig. 6b), with the global maxima
    marked (or the ``maxima`` highest local maxima), and the robot's heading when
    ``mark_heading``."""
    curve = (
        source
        if isinstance(source, ObjectiveCurve)
        else objective_curve(source, robot, iteration=iteration, theta=theta, sigma=sigma)
    )
    ax = new_axes(ax, (6.0, 3.5))
    scale = float(curve.values.max()) if normalise and curve.values.max() > 0 else 1.0
    text = label if label is not None else f"θ = {curve.theta:g}, σ = {curve.sigma:g}"
    (line,) = ax.plot(curve.headings, curve.values / scale, color=colour, label=text)
    marked = curve.top if maxima is None else np.sort(curve.maxima[:maxima])
    if mark_maxima and len(marked):
        vals = np.interp(marked, curve.headings, curve.values) / scale
        # not clipped: a maximum at -pi or pi sits on the frame and stays whole
        ax.plot(marked, vals, "v", color=line.get_color(), markersize=7, clip_on=False)
        for group in _clusters(marked, 0.2):
            x = float(np.mean(group))
            text_x = _pi_label(x)
            if len(group) > 1:
                text_x += f" ± {0.5 * (float(group[-1]) - float(group[0])):.2f}"
            y = float(np.max(np.interp(group, curve.headings, curve.values))) / scale
            ax.annotate(
                text_x,
                (x, y),
                textcoords="offset points",
                xytext=(0, 7),
                ha="center",
                fontsize=8,
                color=line.get_color(),
            )
    if mark_heading:
        ax.axvline(curve.heading, color="0.4", linestyle=":", linewidth=1)
    ticks = [-math.pi, -math.pi / 2, 0.0, math.pi / 2, math.pi]
    ax.set_xticks(ticks)
    ax.set_xticklabels(["-π", "-π/2", "0", "π/2", "π"])
    ax.set_xlim(-math.pi, math.pi)
    ax.margins(y=0.2)  # room for the labels of the maxima
    ax.set_ylim(bottom=0.0)  # H is a sum of non-negative terms
    ax.set_xlabel("heading δ (rad)")
    ax.set_ylabel("H (normalised)" if normalise else "H")
    ax.grid(True, alpha=0.3)
    return ax


def plot_angular_component(thetas: Sequence[float] = (0.5, 2.0), ax: Axes | None = None) -> Axes:
    """The angular Gaussian exp(-alpha²/(2 theta²)) over alpha in [-pi, pi] (Fig. 3b)."""
    ax = new_axes(ax, (6.0, 3.5))
    a = np.linspace(-math.pi, math.pi, 721)
    for th in thetas:
        ax.plot(a, np.exp(-(a**2) / (2 * th * th)), label=f"θ = {th:g}")
    ax.set_xticks([-math.pi, -math.pi / 2, 0.0, math.pi / 2, math.pi])
    ax.set_xticklabels(["-π", "-π/2", "0", "π/2", "π"])
    ax.set_xlim(-math.pi, math.pi)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("α (rad)")
    ax.set_ylabel("angular component")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return ax


# --------------------------------------------------------------------------------------------
# The map
# --------------------------------------------------------------------------------------------


def has_walls(scenario: _core.Scenario) -> bool:
    """Whether the scenario explores a world with walls: a map, or obstacles in its region."""
    return scenario.map is not None or bool(scenario.obstacles)


def world_outside(scenario: _core.Scenario) -> npt.NDArray[np.bool_]:
    """The cells outside the world the scenario explores, (ny, nx): a map's unknown cells,
    or the cells whose centre lies outside the region (``docs/maps.md``: the robots know
    them as obstacles from the start; they are no ground and no wall to draw)."""
    ny, nx = scenario.grid_shape
    m = scenario.map
    if m is not None and m.shape == (ny, nx):
        return np.asarray(m.states == _UNKNOWN)
    ox, oy = _core.Simulation(scenario).origin
    res = scenario.resolution
    xs = ox + res * (np.arange(nx) + 0.5)
    ys = oy + res * (np.arange(ny) + 0.5)
    gx, gy = np.meshgrid(xs, ys)
    region = _counter_clockwise(np.asarray(scenario.region, dtype=float))
    inside = _core.region_contains(region, np.column_stack([gx.ravel(), gy.ravel()]))
    return np.asarray(~inside.reshape(ny, nx))


_UNKNOWN, _FREE, _OBSTACLE, _FRONTIER = 0, 1, 2, 3


def _rgba(colour: str, alpha: float = 1.0) -> npt.NDArray[np.uint8]:
    """A ``#rrggbb`` colour as RGBA bytes."""
    c = colour.lstrip("#")
    rgb = [int(c[k : k + 2], 16) for k in (0, 2, 4)]
    return np.array([*rgb, round(255 * alpha)], dtype=np.uint8)


def world_rgba(snap: Snapshot, truth: bool = False) -> npt.NDArray[np.uint8]:
    """The belief of a world with walls as an RGBA image (ny, nx, 4), row 0 the lowest y, in
    :data:`WORLD_COLOURS`: outside the world, unknown, known free, known wall (an obstacle
    cell inside the world), frontier; with ``truth``, the truth's walls not yet seen are drawn
    faintly over the unknown cells (``hidden_wall``)."""
    st = snap.states
    outside = snap.outside if snap.outside is not None else np.zeros(st.shape, dtype=bool)
    if outside.shape != st.shape:
        raise InputError(f"outside: shape {outside.shape} is not the grid's {st.shape}")
    img = np.empty((*st.shape, 4), dtype=np.uint8)
    img[...] = _rgba(WORLD_COLOURS["unknown"])
    img[st == _FREE] = _rgba(WORLD_COLOURS["free"])
    img[(st == _OBSTACLE) & ~outside] = _rgba(WORLD_COLOURS["wall"])
    if truth:
        if snap.truth is None:
            raise InputError("truth: this snapshot holds no truth (take it from a Simulation)")
        hidden = (snap.truth == _OBSTACLE) & ~outside & ((st == _UNKNOWN) | (st == _FRONTIER))
        img[hidden] = _rgba(WORLD_COLOURS["hidden_wall"])
    img[st == _FRONTIER] = _rgba(WORLD_COLOURS["frontier"])
    img[outside & (st == _OBSTACLE)] = _rgba(WORLD_COLOURS["outside"])
    return img


def cells_rgba(snap: Snapshot, alpha: float = CELL_ALPHA) -> npt.NDArray[np.uint8]:
    """The robots' cells as a translucent RGBA image (ny, nx, 4): each cell a robot owns
    (``Simulation.paths()["owners"]``) in that robot's colour (:data:`ROBOT_COLOURS`), at
    opacity ``alpha`` on known free cells and ``alpha / 2`` on unknown ones (geodesic cells
    reach into unknown space: the freespace assumption); the frontier (it stays orange),
    obstacles and unowned cells transparent."""
    if snap.owners is None:
        raise InputError("cells: this snapshot holds no paths (Snapshot.of_simulation(sim, True))")
    if not 0.0 <= alpha <= 1.0:
        raise InputError(f"alpha: must be in [0, 1], got {alpha}")
    owners = snap.owners
    img = np.zeros((*owners.shape, 4), dtype=np.uint8)
    for state, a in ((_FREE, alpha), (_UNKNOWN, alpha / 2)):
        palette = np.array(
            [_rgba(c, a) for c in robot_colours(len(snap.positions))], dtype=np.uint8
        )
        mine = (owners >= 0) & (snap.states == state)
        img[mine] = palette[owners[mine]]
    return img


def robot_paths(snap: Snapshot) -> list[FloatArray | None]:
    """Per robot, the path it is on, as a polyline (k, 2): robot -> first waypoint -> the
    frontier cell it heads for, where that cell is the robot's frontier cell with the largest
    term of H at the robot's heading (eq. 4-5 on paths, ``docs/algorithm.md`` section 12:
    ``w_q exp(-alpha²/(2 theta²)) exp(-L²/(2 sigma²))``, alpha the angle between the heading
    and the first waypoint, L the path length). The waypoint is left out where it is the cell
    itself (in sight). None for a robot with no frontier cell that a path reaches (it falls
    back to its centroid, which a snapshot does not hold)."""
    if snap.lengths is None or snap.waypoints is None:
        raise InputError("paths: this snapshot holds no paths (Snapshot.of_simulation(sim, True))")
    sc = snap.scenario
    lengths = snap.lengths.ravel()
    waypoints = snap.waypoints.reshape(-1, 2)
    weights = snap.frontier_weights()
    idx = np.asarray(snap.frontier_indices, dtype=np.intp)
    out: list[FloatArray | None] = []
    for i, p in enumerate(snap.positions):
        mine = np.flatnonzero(snap.frontier_owners == i)
        length = lengths[idx[mine]]
        ok = np.isfinite(length) & (weights[mine] > 0)
        if not np.any(ok):
            out.append(None)
            continue
        mine, length = mine[ok], length[ok]
        wp = waypoints[idx[mine]]
        angle = np.arctan2(wp[:, 1] - p[1], wp[:, 0] - p[0]) - float(snap.headings[i])
        angle = (angle + math.pi) % (2 * math.pi) - math.pi
        score = np.log(weights[mine]) - angle**2 / (2 * sc.theta**2) - length**2 / (2 * sc.sigma**2)
        best = int(np.argmax(score))
        q, w = snap.frontier[mine[best]], wp[best]
        corners = [p, q] if np.allclose(w, q) else [p, w, q]
        out.append(np.array(corners, dtype=float))
    return out


def plot_map(
    source: Source | Snapshot,
    iteration: int | None = None,
    *,
    ax: Axes | None = None,
    states: bool = True,
    grid_lines: bool = False,
    voronoi: bool = True,
    cells: bool | None = None,
    paths: bool | None = None,
    truth: bool = False,
    density: bool = True,
    trajectories: bool = True,
    headings: bool = True,
    vision: bool = False,
    title: str | None = None,
    density_levels: int = 8,
    legend: bool | None = None,
    colorbar: bool | None = None,
) -> Axes:
    """The map of one iteration: cell states, the region, the robots' cells, density
    contours (green), trajectories from the start (hollow circle) to now (filled circle,
    with an arrow along the heading), one colour per robot (:data:`ROBOT_COLOURS`).

    The states: in a world without walls (the paper's) grey unknown, white free, orange
    frontier (:data:`STATE_COLOURS`), the region's outline in black; in a world with walls
    (a map, or obstacles in the region) known walls dark, unknown grey, known free white,
    the frontier orange and the outside of the world white (:data:`WORLD_COLOURS`,
    :func:`world_rgba`), each an image of the whole grid (one ``imshow``, so a campus of a
    million cells draws in a fraction of a second).

    Options (the defaults keep the look of the paper's figures):

    - ``voronoi``: the edges of the Voronoi cells, dashed (convex cells; geodesic cells have
      no polygons).
    - ``cells``: the robots' cells filled in their colours, translucent, from
      ``Simulation.paths()["owners"]`` (:func:`cells_rgba`). None: for geodesic cells.
    - ``paths``: each robot's path to the frontier cell it heads for (:func:`robot_paths`),
      dotted, with a cross at the cell. None: for geodesic cells.
    - ``truth``: the truth's walls not yet seen, faintly behind the belief (worlds with walls).
    - ``states``, ``grid_lines``, ``density``, ``trajectories``, ``headings``, ``vision``
      (the vision discs): draw these or not; ``title``: None for name, iteration and explored
      share.
    - ``legend``: the key to the states, the contours, the cells and the robots, outside
      the axes on the right; ``colorbar``: the density's colour bar. None: when plot_map
      makes the figure (not on an ``ax`` given).

    ``source`` may also be a :class:`~discoverage.Scenario`: its start (iteration 0).
    """
    if isinstance(source, _core.ControlDecision) or not hasattr(source, "scenario"):
        snapshot(source)  # raises the InputError that says why
    sc = source if isinstance(source, _core.Scenario) else source.scenario
    geodesic = sc.partition == "geodesic"
    draw_cells = geodesic if cells is None else bool(cells)
    draw_paths = geodesic if paths is None else bool(paths)
    need_paths = draw_cells or draw_paths
    if isinstance(source, Snapshot):
        snap = source
        if need_paths and snap.owners is None:
            raise InputError(
                f"{'cells' if draw_cells else 'paths'}: this snapshot holds no paths "
                "(take it with Snapshot.of_simulation(sim, paths=True))"
            )
    else:
        snap = snapshot(source, iteration, paths=need_paths)
    plt = require_matplotlib()
    from matplotlib.colors import BoundaryNorm, ListedColormap

    walls = has_walls(sc)
    region = _counter_clockwise(np.asarray(sc.region, dtype=float))
    ny, nx = snap.states.shape
    ox, oy = snap.origin
    res = snap.resolution
    extent = (ox, ox + nx * res, oy, oy + ny * res)
    lo, hi = region.min(axis=0), region.max(axis=0)
    if walls and snap.outside is not None and not np.all(snap.outside):
        rows = np.flatnonzero(~np.all(snap.outside, axis=1))
        cols = np.flatnonzero(~np.all(snap.outside, axis=0))
        lo = np.array([ox + res * cols[0], oy + res * rows[0]])
        hi = np.array([ox + res * (cols[-1] + 1), oy + res * (rows[-1] + 1)])
    own_figure = ax is None
    if ax is None and walls:
        w, h = float(hi[0] - lo[0]), float(hi[1] - lo[1])
        ax = new_axes(None, (6.0, min(12.0, max(3.0, 6.0 * h / max(w, 1e-9) + 0.6))))
    ax = new_axes(ax, (7.5, 5.0) if own_figure else (6.0, 5.0))
    show_legend = own_figure if legend is None else bool(legend)
    colours = robot_colours(len(snap.positions))
    outline = None
    if sc.map is None:  # the raster clipped to the region: no square sticks out
        from matplotlib.patches import Polygon

        outline = Polygon(region, closed=True, transform=ax.transData, facecolor="none")
    if states:
        if walls:
            # a world of cells (a map; a region with obstacles becomes one): its border
            # is the cells' own, so nothing to clip
            ax.imshow(
                world_rgba(snap, truth),
                origin="lower",
                extent=extent,
                interpolation="antialiased",
                zorder=0,
                gid="states",
            )
        else:
            cmap = ListedColormap(list(STATE_COLOURS))
            norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5, 3.5], cmap.N)
            image = ax.imshow(
                _outline_filled(snap.states, snap.states == _OBSTACLE),
                origin="lower",
                extent=extent,
                cmap=cmap,
                norm=norm,
                interpolation="nearest",
                zorder=0,
                gid="states",
            )
            if outline is not None:
                image.set_clip_path(outline)
    if draw_cells:
        ax.imshow(
            cells_rgba(snap),
            origin="lower",
            extent=extent,
            interpolation="antialiased" if walls else "nearest",
            zorder=0.5,
            gid="cells",
        )
    if grid_lines:
        xs = ox + res * np.arange(nx + 1)
        ys = oy + res * np.arange(ny + 1)
        ax.vlines(xs, extent[2], extent[3], colors="0.85", linewidth=0.3, zorder=1)
        ax.hlines(ys, extent[0], extent[1], colors="0.85", linewidth=0.3, zorder=1)
    if sc.map is None:  # a map's rectangle bounds nothing: its walls do
        closed = np.vstack([region, region[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color="black", linewidth=1.2, zorder=4)
    contours = _density_contours(ax, sc, region, extent, density_levels) if density else None
    if voronoi and snap.cells:
        from matplotlib.collections import LineCollection

        edges = voronoi_edges(snap.cells, region if sc.map is None else None)
        ax.add_collection(
            LineCollection(
                list(edges),
                colors="0.2",
                linestyles="--",
                linewidths=0.8,
                zorder=3.5,
                gid="voronoi",
            )
        )
    n = len(snap.positions)
    heading_length = 2.0 * sc.speed
    if walls:  # arrows and markers readable on a large map
        heading_length = max(heading_length, 0.02 * float(np.max(hi - lo)))
    routes = robot_paths(snap) if draw_paths else [None] * n
    for i in range(n):
        colour = colours[i]
        if trajectories:
            path = snap.trajectories[:, i, :]
            ax.plot(path[:, 0], path[:, 1], color=colour, linewidth=1.3, zorder=5)
            ax.plot(
                path[0, 0],
                path[0, 1],
                "o",
                mfc="none",
                mec=colour,
                markersize=6,
                zorder=6,
            )
        route = routes[i]
        if route is not None:
            ax.plot(
                route[:, 0],
                route[:, 1],
                color=colour,
                linestyle=":",
                linewidth=1.2,
                marker="x",
                markevery=[len(route) - 1],
                markersize=5,
                zorder=6,
                gid=f"path {i}",
            )
        x, y = snap.positions[i]
        ax.plot(x, y, "o", color=colour, markersize=6, zorder=7)
        if headings:
            h = float(snap.headings[i])
            ax.annotate(
                "",
                xy=(x + heading_length * math.cos(h), y + heading_length * math.sin(h)),
                xytext=(x, y),
                arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.2},
                zorder=7,
            )
        if vision:
            circle = plt.Circle((x, y), sc.vision_radius, fill=False, color=colour, lw=0.6)
            ax.add_patch(circle)
    margin = 0.03 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - margin, hi[0] + margin)
    ax.set_ylim(lo[1] - margin, hi[1] + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title is None:
        title = (
            f"{sc.name or 'scenario'}: iteration {snap.iteration}, "
            f"{100 * snap.explored_fraction:.1f}% explored"
        )
    ax.set_title(title, fontsize=10)
    if show_legend:
        _map_legend(ax, snap, walls, draw_cells, density and contours is not None, colours)
    if contours is not None and (own_figure if colorbar is None else colorbar):
        bar = ax.figure.colorbar(contours, ax=ax, shrink=0.7, pad=0.02)
        bar.set_label("density φ")
    return ax


def voronoi_edges(cells: Sequence[FloatArray], region: FloatArray | None = None) -> FloatArray:
    """The edges of the Voronoi cells (E, 2, 2), each once: an edge two cells share is one
    edge (endpoints equal to 1e-9 m), and with ``region`` an edge on its outline is left
    out (the outline is drawn on its own: a dashed edge over it would look solid)."""
    seen: set[tuple[tuple[int, int], tuple[int, int]]] = set()
    out: list[FloatArray] = []
    q = 1e9
    corners = None if region is None else np.asarray(region, dtype=float)
    for cell in cells:
        c = np.asarray(cell, dtype=float)
        if len(c) < 3:
            continue
        for a, b in zip(c, np.roll(c, -1, axis=0)):
            ka = (round(a[0] * q), round(a[1] * q))
            kb = (round(b[0] * q), round(b[1] * q))
            key = (ka, kb) if ka <= kb else (kb, ka)
            if key in seen or ka == kb:
                continue
            seen.add(key)
            if corners is not None and _on_outline(a, b, corners):
                continue
            out.append(np.array([a, b]))
    return np.array(out, dtype=float).reshape(-1, 2, 2)


def _on_outline(a: FloatArray, b: FloatArray, corners: FloatArray, tol: float = 1e-7) -> bool:
    """Whether the segment a-b lies on one side of the polygon ``corners``."""
    for p, r in zip(corners, np.roll(corners, -1, axis=0)):
        d = r - p
        n = math.hypot(float(d[0]), float(d[1]))
        if n == 0.0:
            continue
        da = abs(float(d[0] * (a[1] - p[1]) - d[1] * (a[0] - p[0]))) / n
        db = abs(float(d[0] * (b[1] - p[1]) - d[1] * (b[0] - p[0]))) / n
        if da <= tol and db <= tol:
            return True
    return False


def _outline_filled(values: npt.NDArray[Any], outside: npt.NDArray[np.bool_]) -> npt.NDArray[Any]:
    """``values`` (ny, nx, ...) with every cell ``outside`` the region that touches one
    inside taking that neighbour's value (sides first, then corners), so that the raster,
    clipped to the region's outline, fills the outline to its slanted edges with no gap."""
    out = values.copy()
    ny, nx = outside.shape
    steps = ((0, 1), (0, -1), (1, 0), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1))
    todo = outside.copy()
    for dy, dx in steps:
        # the neighbour at (+dy, +dx) of each cell, where there is one inside the region
        src = np.zeros_like(values)
        ok = np.zeros((ny, nx), dtype=bool)
        ys = slice(max(0, -dy), ny - max(0, dy))
        xs = slice(max(0, -dx), nx - max(0, dx))
        yd = slice(max(0, dy), ny - max(0, -dy))
        xd = slice(max(0, dx), nx - max(0, -dx))
        src[ys, xs] = values[yd, xd]
        ok[ys, xs] = ~outside[yd, xd]
        take = todo & ok
        out[take] = src[take]
        todo &= ~take
    return out


def _map_legend(
    ax: Axes,
    snap: Snapshot,
    walls: bool,
    cells: bool,
    contours: bool,
    colours: Sequence[str],
) -> None:
    """The key to the map, outside the axes on the right: the cell states, the density
    contours, the Voronoi edges and the robots."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if walls:
        states = [
            ("unknown", WORLD_COLOURS["unknown"]),
            ("explored (free)", WORLD_COLOURS["free"]),
            ("wall (seen)", WORLD_COLOURS["wall"]),
            ("frontier", WORLD_COLOURS["frontier"]),
        ]
    else:
        states = [
            ("unknown", STATE_COLOURS[_UNKNOWN]),
            ("explored (free)", STATE_COLOURS[_FREE]),
            ("frontier", STATE_COLOURS[_FRONTIER]),
        ]
    handles: list[Any] = [Patch(facecolor=c, edgecolor="0.5", label=t) for t, c in states]
    if contours:
        handles.append(Line2D([], [], color=DENSITY_COLOUR, lw=0.9, label="density φ contours"))
    if snap.cells and not cells:
        handles.append(Line2D([], [], color="0.2", ls="--", lw=0.8, label="Voronoi cell edges"))
    first = colours[0] if colours else "black"
    handles.append(
        Line2D([], [], color=first, marker="o", lw=1.3, label=f"{len(colours)} robots, paths")
    )
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        fontsize=7,
        frameon=False,
        borderaxespad=0.0,
    )


def robot_colours(n: int) -> list[str]:
    """One colour per robot: :data:`ROBOT_COLOURS` for the first ten, then distinct hues
    (:func:`discoverage.viewer.robot_colours`): no two robots share a colour."""
    from discoverage.viewer import robot_colours as colours

    return colours(n)


def plot_occupancy(
    source: _core.Map | npt.ArrayLike,
    *,
    origin: tuple[float, float] | None = None,
    resolution: float | None = None,
    ax: Axes | None = None,
    title: str | None = None,
) -> Axes:
    """An occupancy map as a plain figure: free white, obstacle black, unknown grey, in
    metres. ``source`` is a :class:`~discoverage.Map`, or a (ny, nx) array of states (row 0
    the lowest y) with its ``origin`` and ``resolution`` (default (0, 0) and 1)."""
    require_matplotlib()
    from matplotlib.colors import BoundaryNorm, ListedColormap

    if isinstance(source, _core.Map):
        states = source.states
        ox, oy = source.origin if origin is None else origin
        res = source.resolution if resolution is None else resolution
    else:
        states = np.asarray(source)
        ox, oy = (0.0, 0.0) if origin is None else origin
        res = 1.0 if resolution is None else resolution
    if states.ndim != 2:
        raise InputError(f"plot_occupancy: states must be a 2-D array, got shape {states.shape}")
    ny, nx = states.shape
    ax = new_axes(ax, (6.0, 6.0 * max(ny, 1) / max(nx, 1) + 0.6))
    cmap = ListedColormap(list(MAP_COLOURS))
    norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], cmap.N)
    ax.imshow(
        states,
        origin="lower",
        extent=(ox, ox + nx * res, oy, oy + ny * res),
        cmap=cmap,
        norm=norm,
        interpolation="nearest",
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title is not None:
        ax.set_title(title, fontsize=10)
    return ax


def _density_contours(
    ax: Axes,
    scenario: _core.Scenario,
    region: FloatArray,
    extent: tuple[float, float, float, float],
    levels: int,
) -> Any:
    """Contour lines of phi inside the region (none for a constant phi: there is nothing to
    draw, and matplotlib would warn)."""
    kind = scenario.density.get("kind", "uniform")
    if kind == "uniform":
        return None
    if kind == "grid":
        values = np.asarray(scenario.density["values"], dtype=float)
        ny, nx = values.shape
        res = scenario.resolution
        xs = extent[0] + res * (np.arange(nx) + 0.5)
        ys = extent[2] + res * (np.arange(ny) + 0.5)
        gx, gy = np.meshgrid(xs, ys)
        phi = values.copy()
    else:
        xs = np.linspace(extent[0], extent[1], 241)
        ys = np.linspace(extent[2], extent[3], 241)
        gx, gy = np.meshgrid(xs, ys)
        phi = density_at(scenario, np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
    inside = _core.region_contains(region, np.column_stack([gx.ravel(), gy.ravel()])).reshape(
        gx.shape
    )
    if not np.any(inside) or np.ptp(phi[inside]) <= 1e-12 * max(1.0, float(np.max(phi))):
        return None
    masked = np.ma.masked_where(~inside, phi)
    from matplotlib.colors import LinearSegmentedColormap

    greens = LinearSegmentedColormap.from_list("phi", ["#a1d99b", DENSITY_COLOUR, "#00441b"])
    return ax.contour(gx, gy, masked, levels=levels, cmap=greens, linewidths=0.8, zorder=3)


# --------------------------------------------------------------------------------------------
# Coverage over the iterations
# --------------------------------------------------------------------------------------------


def time_optimal_curve(result: _core.RunResult, iterations: int) -> FloatArray:
    """Explored percentage if every robot revealed ``2 v r / A`` new cells per iteration
    from the start's map on (the paper's time-optimal solution), for 0..``iterations``."""
    k = np.arange(iterations + 1, dtype=float)
    start = float(result.explored_cells[0])
    rate = result.scenario.time_optimal_rate
    return np.asarray(np.minimum(100.0, 100.0 * (start + rate * k) / result.cells_in_region))


def plot_coverage(
    results: Source | Sequence[_core.RunResult],
    *,
    ax: Axes | None = None,
    labels: Sequence[str] | None = None,
    time_optimal: bool = True,
    marks: Sequence[int] = (98, 100),
) -> Axes:
    """Explored percentage over the iterations, with the time-optimal line of the first
    result (Fig. 7e) and the iterations at which ``marks`` percent were reached."""
    if isinstance(results, _core.Scenario):
        raise InputError(
            "results: a Scenario has not run yet; give its RunResult "
            "(dc.Simulation(scenario).run()) or a Simulation"
        )
    if isinstance(results, _core.Simulation):
        runs: list[_core.RunResult] = [results.result()]
    elif isinstance(results, _core.RunResult):
        runs = [results]
    else:
        runs = list(results)
    if not runs:
        raise InputError("results: nothing to plot")
    ax = new_axes(ax, (6.0, 4.0))
    longest = max(r.iterations for r in runs)
    for j, r in enumerate(runs):
        name = labels[j] if labels is not None else (r.scenario.name or f"run {j}")
        reached: list[tuple[int, int]] = []
        for level in marks:
            at = r.summary.get(f"iterations_to_{level}")
            if at is not None:
                reached.append((level, int(at)))
        if len(runs) > 1 and reached:  # several curves: the marks go into the legend
            name += ": " + ", ".join(f"{lv}% at {at}" for lv, at in reached)
        k = np.arange(r.iterations + 1)
        (line,) = ax.plot(k, 100 * r.explored_fraction, label=name, linewidth=1.5)
        for level, at in reached:
            ax.plot(at, 100 * r.explored_fraction[at], "o", color=line.get_color(), ms=4)
            if len(runs) == 1:  # inside the axes: right of a mark on the left, else left
                right = at > 0.6 * max(longest, 1)
                ax.annotate(
                    f"{level}% at {at}",
                    (at, 100 * float(r.explored_fraction[at])),
                    textcoords="offset points",
                    xytext=(-5 if right else 4, -12 if level == 100 else -22),
                    ha="right" if right else "left",
                    fontsize=7,
                    color=line.get_color(),
                    annotation_clip=False,
                )
    if time_optimal:
        r0 = runs[0]
        opt = time_optimal_curve(r0, longest)
        ax.plot(
            np.arange(longest + 1),
            opt,
            color="black",
            linestyle="--",
            linewidth=1,
            label=f"time-optimal ({r0.scenario.time_optimal_rate:.0f} cells/iteration)",
        )
    ax.set_xlim(0, longest)
    ax.set_ylim(0, 102)
    ax.set_xlabel("iteration k")
    ax.set_ylabel("explored (%)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    return ax


# --------------------------------------------------------------------------------------------
# Animation
# --------------------------------------------------------------------------------------------


def animate(
    source: _core.RunResult | _core.Simulation | _core.Scenario,
    path: str | os.PathLike[str],
    *,
    fps: int = 6,
    max_frames: int = 150,
    dpi: int = 80,
    figsize: tuple[float, float] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> int:
    """Writes a GIF of a run (a result; a simulation: its iterations so far; a scenario: run
    to its end) to ``path``: every iteration, or every n-th so that at most ``max_frames``
    frames are drawn, the last iteration always included. Returns the number of frames. The
    run is replayed from its scenario, one frame per drawn iteration, each drawn by
    :func:`plot_map` with its defaults (in a world with walls: walls, unknown space, the
    filled cells and the paths). ``figsize``: None for (6, 5), or the world's proportions
    in a world with walls. A long run on a large map costs a second run; :class:`GifRecorder`
    draws the frames while the run goes on instead. ``progress(done, total)`` is called
    after each frame drawn."""
    plt = require_matplotlib()
    from matplotlib.animation import FuncAnimation, PillowWriter

    if max_frames < 2:
        raise InputError(f"max_frames: must be >= 2, got {max_frames}")
    result = _as_result(source, "source")
    scenario, last = result.scenario, result.iterations
    stride = max(1, math.ceil(last / (max_frames - 1)))
    frames = list(range(0, last + 1, stride))
    if frames[-1] != last:
        frames.append(last)
    replay = Replay(result)
    outside = world_outside(scenario) if has_walls(scenario) else None
    fig = plt.figure(figsize=_frame_size(scenario, outside) if figsize is None else figsize)
    ax = fig.add_subplot(1, 1, 1)
    done = [0]

    def draw(k: int) -> list[Any]:
        sim = replay.advance(k)
        ax.clear()
        plot_map(Snapshot.of_simulation(sim, outside=outside), ax=ax)
        done[0] += 1
        if progress is not None:
            progress(done[0], len(frames))
        return []

    try:
        # init_func: no extra draw of the first frame before the frames are saved
        anim = FuncAnimation(
            fig, draw, frames=frames, init_func=lambda: [], blit=False, repeat=False
        )
        anim.save(str(Path(path)), writer=PillowWriter(fps=max(1, fps)), dpi=dpi)
    finally:
        plt.close(fig)
    return len(frames)


def _as_result(
    source: _core.RunResult | _core.Simulation | _core.Scenario, name: str
) -> _core.RunResult:
    """A result: the one given, a simulation's run so far, or a scenario run to its end."""
    if isinstance(source, _core.RunResult):
        return source
    if isinstance(source, _core.Simulation):
        return source.result()
    if isinstance(source, _core.Scenario):
        return _core.Simulation(source).run()
    raise InputError(
        f"{name}: must be a RunResult, a Simulation or a Scenario, got {type(source).__name__}"
    )


def _frame_size(
    scenario: _core.Scenario, outside: npt.NDArray[np.bool_] | None
) -> tuple[float, float]:
    """(6, 5) inches, or 6 inches wide in the proportions of a world with walls (the cells
    inside the world), the height within [3, 12]."""
    if outside is None or np.all(outside):
        return (6.0, 5.0)
    rows = np.flatnonzero(~np.all(outside, axis=1))
    cols = np.flatnonzero(~np.all(outside, axis=0))
    h, w = rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1
    return (6.0, min(12.0, max(3.0, 6.0 * float(h) / float(w) + 0.6)))


class GifRecorder:
    """A GIF drawn while a simulation runs: :meth:`add` draws its current state as the next
    frame (:func:`plot_map` with ``plot_options``), :meth:`gif` returns the file's bytes. No
    second run, unlike :func:`animate`; which iterations become frames is the caller's
    choice (every n-th, say, and the last).

    >>> rec = GifRecorder(dc.Scenario.preset("explore-maze-1"), dpi=50)  # doctest: +SKIP
    >>> sim = dc.Simulation(rec.scenario)                                 # doctest: +SKIP
    >>> while not sim.done and sim.iteration < 40:                        # doctest: +SKIP
    ...     if sim.iteration % 5 == 0:
    ...         rec.add(sim)
    ...     sim.step()
    >>> rec.add(sim); data = rec.gif()                                    # doctest: +SKIP
    """

    def __init__(
        self,
        scenario: _core.Scenario,
        *,
        fps: int = 6,
        dpi: int = 80,
        figsize: tuple[float, float] | None = None,
        **plot_options: Any,
    ) -> None:
        require_matplotlib()
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1:
            raise InputError(f"fps: must be an integer >= 1, got {fps!r}")
        if isinstance(dpi, bool) or not isinstance(dpi, int) or dpi < 1:
            raise InputError(f"dpi: must be an integer >= 1, got {dpi!r}")
        self.scenario = scenario
        self.outside = world_outside(scenario) if has_walls(scenario) else None
        self.plot_options = plot_options
        self.fps = fps
        self.dpi = dpi
        size = _frame_size(scenario, self.outside) if figsize is None else figsize
        # a figure of its own, not pyplot's: nothing to close if the recorder is dropped
        self._fig = Figure(figsize=size)
        FigureCanvasAgg(self._fig)
        self._ax = self._fig.add_subplot(1, 1, 1)
        self._frames: list[Any] = []
        self._data: bytes | None = None
        #: The number of frames added.
        self.frames = 0

    def add(self, source: _core.Simulation | Snapshot) -> None:
        """Draws ``source`` (a simulation of the recorder's scenario, or a snapshot of one)
        as the next frame, as matplotlib's PillowWriter grabs one (an RGBA frame)."""
        import io

        from PIL import Image

        if self._data is not None:
            raise InputError("source: the GIF is finished; start a new GifRecorder")
        snap = (
            source
            if isinstance(source, Snapshot)
            else Snapshot.of_simulation(source, outside=self.outside)
        )
        self._ax.clear()
        plot_map(snap, ax=self._ax, **self.plot_options)
        buf = io.BytesIO()
        self._fig.savefig(buf, format="rgba", dpi=self.dpi)
        w, h = (round(v * self.dpi) for v in self._fig.get_size_inches())
        self._frames.append(Image.frombuffer("RGBA", (w, h), buf.getvalue(), "raw", "RGBA", 0, 1))
        self.frames += 1

    def gif(self) -> bytes:
        """The GIF of the frames added so far (at least one), looping; afterwards the
        recorder takes no more frames."""
        import io

        if self._data is None:
            if not self._frames:
                raise InputError("frames: no frame was added")
            buf = io.BytesIO()
            first, *rest = self._frames
            first.save(
                buf,
                format="GIF",
                save_all=True,
                append_images=rest,
                duration=int(1000 / self.fps),
                loop=0,
            )
            self._data = buf.getvalue()
            self._frames = []
        return self._data


def gif_bytes(source: _core.RunResult | _core.Simulation | _core.Scenario, **kwargs: Any) -> bytes:
    """:func:`animate` into memory (for writers that stage their files)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.gif"
        animate(source, path, **kwargs)
        return path.read_bytes()


def figure_png(fig: Figure, dpi: int = 110) -> bytes:
    """A figure as PNG bytes; closes the figure."""
    import io

    plt = require_matplotlib()
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return buf.getvalue()
