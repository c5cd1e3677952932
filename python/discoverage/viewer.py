"""The run viewer: one self-contained HTML file that plays a run in the browser.

:func:`to_html` writes it, :func:`html` returns its text (for writers that stage their
files). The page needs no network and no library: its script and the run's data are inline.
It plays, pauses and scrubs over the iterations, at a chosen speed; toggles the layers
(belief states, obstacles, the Voronoi cells, the frontier, the density, the paths, the
headings); shows a robot's number, position and heading under the mouse; and draws the
explored-fraction curve with a cursor at the iteration shown. ``docs/figures.md`` describes
the page, its data and what it costs for a large run.

The data (``viewer_data``): the positions and headings of every iteration as float32, and of
every cell the first iteration it was known (uint16) and what it turned out to be (free,
wall, outside the world), each zlib-compressed and base64-encoded; the page derives the
state of every cell at any iteration from these (the frontier: an unknown cell next to a
known free one), and the Voronoi cells of a convex run from the positions. The belief comes
from the run made again (:class:`discoverage.plot.Replay`, with the result's prior reveals),
checked cell count by cell count against the result.

>>> import discoverage as dc
>>> from discoverage import viewer
>>> result = dc.Simulation(dc.Scenario.preset("paper-fig7")).run()
>>> viewer.to_html(result, "fig7.html")                 # doctest: +SKIP
"""

from __future__ import annotations

import base64
import colorsys
import json
import os
import zlib
from importlib import resources
from pathlib import Path
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from discoverage import _core
from discoverage.errors import InputError

__all__ = ["NEVER", "OWNER_BUDGET", "html", "robot_colours", "to_html", "viewer_data"]

Source = Union[_core.RunResult, _core.Simulation, _core.Scenario]

#: ``known_at`` of a cell never known in the run.
NEVER = 65535
#: The most cells x iterations for which the page holds geodesic cells (every cell's owner
#: at every iteration, from ``Simulation.paths()``): the labelling of each iteration costs
#: a run's time again, and the frames memory in the page.
OWNER_BUDGET = 16_000_000
# Cell kinds in the page's data: what a cell turned out to be.
_UNKNOWN_AT_END, _FREE, _WALL, _OUTSIDE = 0, 1, 2, 4
_DENSITY_SIDE = 256


def robot_colours(n: int) -> list[str]:
    """``n`` colours, one per robot: :data:`discoverage.plot.ROBOT_COLOURS` for the first
    ten, then distinct hues (golden-angle steps), so no two robots of a run share one up to
    a few hundred robots."""
    from discoverage.plot import ROBOT_COLOURS

    out = list(ROBOT_COLOURS[:n])
    golden = 0.381966
    for i in range(len(out), n):
        k = i - len(ROBOT_COLOURS)
        h = (0.07 + k * golden) % 1.0
        lightness = (0.38, 0.5, 0.62)[k % 3]
        r, g, b = colorsys.hls_to_rgb(h, lightness, 0.75)
        out.append(f"#{round(255 * r):02x}{round(255 * g):02x}{round(255 * b):02x}")
    return out


def viewer_data(source: Source, *, title: str | None = None) -> dict[str, Any]:
    """The page's data for a run (a result; a simulation: its run so far; a scenario: run
    to its end) as a JSON-ready dict."""
    from discoverage import plot

    result = plot._as_result(source, "source")
    sc = result.scenario
    if result.iterations >= NEVER:
        raise InputError(
            f"source: the viewer takes runs of at most {NEVER - 1} iterations, "
            f"this one has {result.iterations}"
        )
    replay = plot.Replay(result)
    sim = replay.sim
    ny, nx = sim.states.shape
    known_at = np.full(ny * nx, NEVER, dtype=np.uint16)
    states = sim.states.ravel()
    outside = plot.world_outside(sc).ravel() if plot.has_walls(sc) else (states == plot._OBSTACLE)
    geodesic = sc.partition == "geodesic"
    take_owners = geodesic and ny * nx * (result.iterations + 1) <= OWNER_BUDGET
    owner_type = np.uint8 if sc.num_robots < 255 else np.uint16
    none = np.iinfo(owner_type).max
    frames: list[npt.NDArray[Any]] = []
    previous = np.zeros(ny * nx, dtype=owner_type)
    for k in range(result.iterations + 1):
        if k:
            states = replay.advance(k).states.ravel()
        if take_owners:  # each frame XOR the one before: mostly zeros, which zlib packs
            owners = np.asarray(replay.sim.paths()["owners"]).ravel()
            frame = np.where(owners < 0, none, owners).astype(owner_type)
            frames.append(frame ^ previous)
            previous = frame
        known = (states == plot._FREE) | (states == plot._OBSTACLE)
        known_at[known & (known_at == NEVER)] = k
        free = int(np.count_nonzero(states == plot._FREE))
        if free != int(result.explored_cells[k]):
            raise InputError(
                f"source: the run made again has {free} explored cells at iteration {k}, "
                f"the result {int(result.explored_cells[k])}"
            )
    kind = np.zeros(ny * nx, dtype=np.uint8)
    kind[states == plot._FREE] = _FREE
    kind[states == plot._OBSTACLE] = _WALL
    kind[outside] = _OUTSIDE
    known_at[outside] = 0
    origin = sim.origin
    res = sim.resolution
    region = np.asarray(sc.region, dtype=float)
    view = [float(origin[0]), float(origin[1]), origin[0] + nx * res, origin[1] + ny * res]
    if plot.has_walls(sc) and not np.all(outside):
        inside = ~outside.reshape(ny, nx)
        rows = np.flatnonzero(inside.any(axis=1))
        cols = np.flatnonzero(inside.any(axis=0))
        view = [
            origin[0] + res * cols[0],
            origin[1] + res * rows[0],
            origin[0] + res * (cols[-1] + 1),
            origin[1] + res * (rows[-1] + 1),
        ]
    elif sc.map is None:
        lo, hi = region.min(axis=0), region.max(axis=0)
        view = [float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])]
    return {
        "version": 1,
        "title": title if title is not None else (sc.name or "scenario"),
        "end_reason": result.end_reason,
        "iterations": result.iterations,
        "robots": sc.num_robots,
        "grid": {"nx": nx, "ny": ny, "ox": origin[0], "oy": origin[1], "res": res},
        "region": None if sc.map is not None else plot._counter_clockwise(region).tolist(),
        "view": [float(v) for v in view],
        "walls": plot.has_walls(sc),
        "convex": sc.partition == "convex" and sc.region is not None and sc.map is None,
        "neighbourhood": sc.neighbourhood,
        "speed": sc.speed,
        "vision_radius": sc.vision_radius,
        "colours": dict(plot.WORLD_COLOURS),
        "robot_colours": robot_colours(sc.num_robots),
        "positions": _pack(result.positions, np.float32, "f32"),
        "headings": _pack(result.headings, np.float32, "f32"),
        "explored": _pack(result.explored_fraction, np.float32, "f32"),
        "known_at": _pack(known_at, np.uint16, "u16"),
        "kind": _pack(kind, np.uint8, "u8"),
        "density": _density_field(sc, view),
        "owners": (
            _pack(np.concatenate(frames), owner_type, "u8" if owner_type == np.uint8 else "u16")
            if take_owners
            else None
        ),
        "owners_note": (
            None
            if take_owners or not geodesic
            else f"geodesic cells not drawn: {ny * nx} cells x {result.iterations + 1} "
            f"iterations is over the viewer's budget of {OWNER_BUDGET}"
        ),
    }


def html(source: Source, *, title: str | None = None) -> str:
    """The viewer page of a run (see :func:`viewer_data` for ``source``) as text."""
    data = viewer_data(source, title=title)
    page = resources.files("discoverage").joinpath("viewer.html").read_text(encoding="utf-8")
    # no "<" at all inside the script element: neither "</script>" nor "<!--" can end it
    text = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")
    name = str(data["title"]).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return page.replace("__TITLE__", name, 1).replace("__DATA__", text, 1)


def to_html(
    source: Source,
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    force: bool = True,
) -> Path:
    """Writes the viewer page of a run to ``path`` (its folder made if missing), whole or
    not at all (:func:`discoverage.atomic.write_outputs`); ``force=False`` refuses to
    replace a file there. ``title``: the page's heading (None: the scenario's name). Returns
    the path written. One call per run: a report links the files it writes."""
    from discoverage.atomic import write_outputs

    target = Path(path)
    if not target.name:
        raise InputError(f"path: must name a file, got {str(path)!r}")
    text = html(source, title=title)
    write_outputs(target.parent, {target.name: text}, force=force)
    return target


def _pack(array: npt.ArrayLike, dtype: Any, name: str) -> dict[str, Any]:
    """An array as little-endian ``dtype``, zlib-compressed, base64 (the page inflates it
    with the browser's DecompressionStream). Multi-byte values are byte-shuffled first (all
    first bytes, then all second bytes, ...: ``shuffle`` is the value's size), which lets
    zlib find the slowly changing high bytes of positions and headings (a quarter smaller)."""
    raw = np.ascontiguousarray(np.asarray(array), dtype=np.dtype(dtype).newbyteorder("<"))
    size = raw.dtype.itemsize
    data = raw.tobytes()
    if size > 1:
        data = np.ascontiguousarray(raw.view(np.uint8).reshape(-1, size).T).tobytes()
    packed = base64.b64encode(zlib.compress(data, 6)).decode("ascii")
    return {"type": name, "shuffle": size, "data": packed}


def _density_field(scenario: _core.Scenario, view: list[float]) -> dict[str, Any] | None:
    """phi over the view as a small image (at most 256 pixels a side, 0..255 of its range),
    None for a constant phi."""
    from discoverage import plot

    kind = scenario.density.get("kind", "uniform")
    if kind == "uniform":
        return None
    x0, y0, x1, y1 = view
    if kind == "grid":
        values = np.asarray(scenario.density["values"], dtype=float)
        ny, nx = values.shape
        step = max(1, int(np.ceil(max(nx, ny) / _DENSITY_SIDE)))
        phi = values[::step, ::step]
        sim = _core.Simulation(scenario)
        ox, oy = sim.origin
        res = sim.resolution
        extent = [ox, oy, ox + nx * res, oy + ny * res]
    else:
        w = _DENSITY_SIDE
        h = max(2, min(_DENSITY_SIDE, round(w * (y1 - y0) / max(x1 - x0, 1e-12))))
        xs = np.linspace(x0, x1, w)
        ys = np.linspace(y0, y1, h)
        gx, gy = np.meshgrid(xs, ys)
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        phi = plot.density_at(scenario, pts).reshape(h, w)
        extent = [x0, y0, x1, y1]
    lo, hi = float(np.min(phi)), float(np.max(phi))
    if hi - lo <= 1e-12 * max(1.0, abs(hi)):
        return None
    scaled = np.round(255.0 * (phi - lo) / (hi - lo)).astype(np.uint8)
    return {
        "w": int(scaled.shape[1]),
        "h": int(scaled.shape[0]),
        "extent": [float(v) for v in extent],
        "max": hi,
        "values": _pack(scaled, np.uint8, "u8"),
    }
