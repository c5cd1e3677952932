"""Figures of a run: the map, the coverage curve, the objective H over the heading, a GIF.

Needs matplotlib, the optional extra ``discoverage[plot]`` (``pip install 'discoverage[plot]'``).
``import discoverage`` never imports this module; this module imports matplotlib only when a
function draws, so :func:`snapshot` and :func:`objective_curve` work without it.

Every drawing function takes ``ax=None`` (a new figure when None) and returns the axes it drew
on; the figure is ``ax.figure``. A *source* is a :class:`~discoverage.Simulation` (its current
state) or a :class:`~discoverage.RunResult` with an ``iteration`` index (0 is the start; None is
the last). The state of a result at an iteration is not stored in the result, so it is rebuilt
by running the result's scenario again to that iteration (runs are deterministic; the rebuilt
positions are checked against the recorded ones).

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
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

import numpy as np
import numpy.typing as npt

from discoverage import _core
from discoverage.errors import InputError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "MAP_COLOURS",
    "STATE_COLOURS",
    "ObjectiveCurve",
    "Snapshot",
    "animate",
    "density_at",
    "figure_png",
    "gif_bytes",
    "new_axes",
    "objective_curve",
    "plot_angular_component",
    "plot_coverage",
    "plot_map",
    "plot_objective",
    "plot_occupancy",
    "require_matplotlib",
    "snapshot",
    "time_optimal_curve",
]

FloatArray = npt.NDArray[np.float64]
Source = Union[_core.Simulation, _core.RunResult]

#: Colours of the cell states 0 unknown, 1 free, 2 obstacle (outside Q), 3 frontier.
STATE_COLOURS = ("#c8c8c8", "#ffffff", "#ffffff", "#e6550d")
#: Colours of a map's cell states 0 unknown, 1 free, 2 obstacle (:func:`plot_occupancy`).
MAP_COLOURS = ("#9a9a9a", "#ffffff", "#000000")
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
    fig = plt.figure(figsize=figsize)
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

    @staticmethod
    def of_simulation(sim: _core.Simulation) -> Snapshot:
        """The current state of ``sim``."""
        return Snapshot(
            scenario=sim.scenario,
            iteration=sim.iteration,
            states=sim.states,
            origin=sim.origin,
            resolution=sim.resolution,
            positions=sim.positions,
            headings=sim.headings,
            cells=sim.cells,
            frontier=sim.frontier,
            frontier_indices=sim.frontier_indices,
            frontier_owners=sim.frontier_owners,
            explored_fraction=sim.explored_fraction,
            trajectories=sim.result().positions,
        )

    def frontier_weights(self) -> FloatArray:
        """``w_q = phi(q) * res²`` of every frontier cell (algorithm.md section 5): the
        engine's weights where the snapshot holds them."""
        if self.weights is not None:
            return self.weights
        phi = density_at(self.scenario, self.frontier, self.frontier_indices)
        return phi * self.resolution**2


def snapshot(source: Source, iteration: int | None = None) -> Snapshot:
    """The state of a Simulation now, or of a RunResult at ``iteration`` (None: the last)."""
    if isinstance(source, _core.Simulation):
        if iteration is not None and iteration != source.iteration:
            raise InputError(
                f"iteration: a Simulation is at iteration {source.iteration}, got {iteration}; "
                "pass its RunResult (sim.result()) to look back"
            )
        return Snapshot.of_simulation(source)
    last = source.iterations
    k = last if iteration is None else int(iteration)
    if not 0 <= k <= last:
        raise InputError(f"iteration: must be in 0..{last}, got {iteration}")
    sim = _core.Simulation(source.scenario)
    if k > 0:
        sim.run(max_steps=k)
    if sim.iteration != k or not np.array_equal(sim.positions, source.positions[k]):
        raise InputError(
            f"iteration: rerunning the result's scenario does not reach the recorded state of "
            f"iteration {k} (a result from another version of the engine?)"
        )
    return Snapshot.of_simulation(sim)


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
        ax.plot(marked, vals, "v", color=line.get_color(), markersize=7)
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


def plot_map(
    source: Source | Snapshot,
    iteration: int | None = None,
    *,
    ax: Axes | None = None,
    states: bool = True,
    grid_lines: bool = False,
    voronoi: bool = True,
    density: bool = True,
    trajectories: bool = True,
    headings: bool = True,
    vision: bool = False,
    title: str | None = None,
    density_levels: int = 8,
) -> Axes:
    """The map of one iteration: cell states (grey unknown, white free, orange frontier), the
    region, Voronoi cells (dashed), density contours (green), trajectories from the start
    (hollow circle) to now (filled circle, with an arrow along the heading)."""
    snap = source if isinstance(source, Snapshot) else snapshot(source, iteration)
    plt = require_matplotlib()
    from matplotlib.colors import BoundaryNorm, ListedColormap

    ax = new_axes(ax, (6.0, 5.0))
    sc = snap.scenario
    region = _counter_clockwise(np.asarray(sc.region, dtype=float))
    ny, nx = snap.states.shape
    ox, oy = snap.origin
    res = snap.resolution
    extent = (ox, ox + nx * res, oy, oy + ny * res)
    if states:
        cmap = ListedColormap(list(STATE_COLOURS))
        norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5, 3.5], cmap.N)
        ax.imshow(
            snap.states,
            origin="lower",
            extent=extent,
            cmap=cmap,
            norm=norm,
            interpolation="nearest",
            zorder=0,
        )
    if grid_lines:
        xs = ox + res * np.arange(nx + 1)
        ys = oy + res * np.arange(ny + 1)
        ax.vlines(xs, extent[2], extent[3], colors="0.85", linewidth=0.3, zorder=1)
        ax.hlines(ys, extent[0], extent[1], colors="0.85", linewidth=0.3, zorder=1)
    closed = np.vstack([region, region[:1]])
    ax.plot(closed[:, 0], closed[:, 1], color="black", linewidth=1.2, zorder=4)
    if density:
        _density_contours(ax, sc, region, extent, density_levels)
    if voronoi:
        for cell in snap.cells:
            if len(cell) >= 3:
                poly = np.vstack([cell, cell[:1]])
                ax.plot(poly[:, 0], poly[:, 1], color="0.2", linestyle="--", linewidth=0.8)
    n = len(snap.positions)
    for i in range(n):
        colour = ROBOT_COLOURS[i % len(ROBOT_COLOURS)]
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
        x, y = snap.positions[i]
        ax.plot(x, y, "o", color=colour, markersize=6, zorder=7)
        if headings:
            length = 2.0 * sc.speed
            h = float(snap.headings[i])
            ax.annotate(
                "",
                xy=(x + length * math.cos(h), y + length * math.sin(h)),
                xytext=(x, y),
                arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.2},
                zorder=7,
            )
        if vision:
            circle = plt.Circle((x, y), sc.vision_radius, fill=False, color=colour, lw=0.6)
            ax.add_patch(circle)
    lo, hi = region.min(axis=0), region.max(axis=0)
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
    return ax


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
) -> None:
    """Contour lines of phi inside the region (none for a constant phi: there is nothing to
    draw, and matplotlib would warn)."""
    kind = scenario.density.get("kind", "uniform")
    if kind == "uniform":
        return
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
        return
    masked = np.ma.masked_where(~inside, phi)
    ax.contour(gx, gy, masked, levels=levels, colors="#31a354", linewidths=0.7, zorder=3)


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
            if len(runs) == 1:
                ax.annotate(
                    f"{level}% at {at}",
                    (at, 100 * float(r.explored_fraction[at])),
                    textcoords="offset points",
                    xytext=(4, -12 if level == 100 else -14),
                    fontsize=7,
                    color=line.get_color(),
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
    figsize: tuple[float, float] = (6.0, 5.0),
) -> int:
    """Writes a GIF of a run (a result; a simulation: its iterations so far; a scenario: run
    to its end) to ``path``: every iteration, or every n-th so that at most ``max_frames``
    frames are drawn, the last iteration always included. Returns the number of frames. The
    run is replayed from its scenario, one frame per drawn iteration."""
    plt = require_matplotlib()
    from matplotlib.animation import FuncAnimation, PillowWriter

    if max_frames < 2:
        raise InputError(f"max_frames: must be >= 2, got {max_frames}")
    if isinstance(source, _core.Scenario):
        scenario, last = source, _core.Simulation(source).run().iterations
    elif isinstance(source, _core.Simulation):  # the run so far
        scenario, last = source.scenario, source.iteration
    else:
        scenario, last = source.scenario, source.iterations
    stride = max(1, math.ceil(last / (max_frames - 1)))
    frames = list(range(0, last + 1, stride))
    if frames[-1] != last:
        frames.append(last)
    sim = _core.Simulation(scenario)
    fig = plt.figure(figsize=figsize)
    ax = fig.add_subplot(1, 1, 1)

    def draw(k: int) -> list[Any]:
        if k > sim.iteration:
            sim.run(max_steps=k - sim.iteration)
        ax.clear()
        plot_map(Snapshot.of_simulation(sim), ax=ax)
        return []

    try:
        anim = FuncAnimation(fig, draw, frames=frames, blit=False, repeat=False)
        anim.save(str(Path(path)), writer=PillowWriter(fps=max(1, fps)), dpi=dpi)
    finally:
        plt.close(fig)
    return len(frames)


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
