"""The world with walls in plain numpy and Python: the test oracle of docs/algorithm.md
sections 10-12 (line-of-sight sensing, geodesic cells, the objective on paths).

Written from the documentation, not from ``rust/src/sensing.rs`` or
``rust/src/partition/geodesic.rs``. Slow is fine; exact is the point:

- **Segments** (:func:`segments_clear`): a cell-by-cell walk in grid units (``(p - origin) /
  res``, so cell ``(ix, iy)`` is the square ``[ix, ix + 1] x [iy, iy + 1]`` and its centre is
  exactly ``(ix + 0.5, iy + 0.5)``). Which grid line a segment crosses first is the sign of one
  orientation determinant, evaluated in floats and, where the float value is within its
  rounding error bound of 0, again in exact rationals (``fractions.Fraction``): every decision
  is the exact one for the segment between the two float points. The touching rules of
  section 10 are applied as stated there: a segment is blocked where it enters an occluding
  cell's interior, passes through a grid point (not an end) between two diagonal occluding
  cells, or runs along an edge between two occluding cells; a touch of one cell is clear;
  cells outside the grid occlude. A segment that starts or ends on a grid line belongs to the
  cell it leaves into or arrives from.
- **Sensing** (:func:`line_of_sight_sense`): section 3's disc test (the same ``EPS_SENSE`` and
  ``dx*dx + dy*dy`` as :func:`discoverage.reference.sense`), then one segment per unknown cell
  of the disc. An obstacle cell is seen when the segment to its centre crosses no *other*
  occluding cell.
- **Geodesic cells** (:func:`geodesic_paths`): the exact shortest paths, by a visibility graph
  over the robots and the convex corners (grid points with exactly one occluding cell around:
  where shortest paths around squares bend) and Dijkstra, one per robot; a cell's path is the
  shortest ``dist(v) + |v - c|`` over the nodes ``v`` that see its centre ``c``. The engine
  approximates these lengths within 2 % (section 11; its corner apex sits 1e-3 cell off the
  grid point, so its lengths are a hair longer); this module computes them exactly, up to the
  float rounding of the sums.
- **The objective on paths** (:func:`path_objective`): section 6's objective at the apparent
  points ``p + L (w - p) / |w - p|`` (section 12), reusing the reference's
  :class:`~discoverage.reference.FrontierObjective` and heading search.

Where the documentation leaves a detail open, the choice made here is marked **(open)**.
"""

import heapq
import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import (
    EPS_SENSE,
    FREE,
    FRONTIER,
    OBSTACLE,
    UNKNOWN,
    FrontierObjective,
    Grid,
    argmin_by_position,
    heading_global,
    heading_local,
    owners,
    wrap_heading,
)

__all__ = [
    "GeodesicPaths",
    "apparent_points",
    "convex_corners",
    "geodesic_paths",
    "line_of_sight_sense",
    "map_grid",
    "path_heading",
    "path_objective",
    "region_walls",
    "segments_clear",
    "to_grid_units",
    "visible_cells",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
StateArray = NDArray[np.uint8]
IntArray = NDArray[np.int64]

# Shewchuk's bound for the float orientation determinant is (3 + 16 eps) eps (|l| + |r|),
# eps = 2**-53, about 3.3e-16; this is three times that. Below it the sign is computed again
# in exact rationals.
_ORIENT_ERR = 1e-15


# --------------------------------------------------------------------------------------------
# Grids and walls
# --------------------------------------------------------------------------------------------


def map_grid(shape: tuple[int, int], origin: tuple[float, float], resolution: float) -> Grid:
    """The grid of a map (its own rectangle): shape ``(ny, nx)``, ``origin`` the lower-left
    corner of cell (0, 0) in metres, cell side ``resolution`` metres. Every cell is "in Q"
    (the map has no region; its unknown cells are known obstacles instead)."""
    ny, nx = int(shape[0]), int(shape[1])
    res = float(resolution)
    ox, oy = float(origin[0]), float(origin[1])
    cx_row = ox + (np.arange(nx, dtype=float) + 0.5) * res
    cy_col = oy + (np.arange(ny, dtype=float) + 0.5) * res
    cx = np.broadcast_to(cx_row[None, :], (ny, nx)).copy()
    cy = np.broadcast_to(cy_col[:, None], (ny, nx)).copy()
    return Grid((ox, oy), res, nx, ny, cx, cy, np.ones((ny, nx), dtype=bool))


def region_walls(states: StateArray, grid: Grid) -> BoolArray:
    """The walls of a world in a convex region (sections 10 and 11, ``in_region``): the
    obstacle cells whose centre is inside the region. The region's border (cells whose centre
    is outside) bounds the motion and occludes nothing."""
    return np.asarray((states == OBSTACLE) & grid.in_q, dtype=bool)


def to_grid_units(grid: Grid, points: ArrayLike) -> FloatArray:
    """Points in metres to grid units, ``(p - origin) / res`` in floats (section 10)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    out = np.empty_like(pts)
    out[:, 0] = (pts[:, 0] - grid.origin[0]) / grid.resolution
    out[:, 1] = (pts[:, 1] - grid.origin[1]) / grid.resolution
    return out


def convex_corners(occluding: BoolArray) -> IntArray:
    """The grid points ``(i, j)`` (grid units, ``0 <= i <= nx``, ``0 <= j <= ny``) where exactly
    one of the four cells around occludes, cells outside the grid occluding (section 11): the
    points where shortest paths around squares bend. Shape (K, 2), in row-major order of j,
    then i."""
    pad = _padded(occluding)
    # corner (i, j) has the cells (i-1, j-1), (i, j-1), (i-1, j), (i, j): padded [j..j+1, i..i+1]
    count = (
        pad[:-1, :-1].astype(np.int8)
        + pad[:-1, 1:].astype(np.int8)
        + pad[1:, :-1].astype(np.int8)
        + pad[1:, 1:].astype(np.int8)
    )
    j, i = np.nonzero(count == 1)
    return np.stack([i, j], axis=1).astype(np.int64)


def _padded(occluding: BoolArray) -> BoolArray:
    """The occluding mask with a ring of occluding cells around it: cell (ix, iy) is
    ``pad[iy + 1, ix + 1]``."""
    occ = np.asarray(occluding, dtype=bool)
    pad = np.ones((occ.shape[0] + 2, occ.shape[1] + 2), dtype=bool)
    pad[1:-1, 1:-1] = occ
    return pad


# --------------------------------------------------------------------------------------------
# Segments (section 10: the traversal and the touching rules)
# --------------------------------------------------------------------------------------------


def _exact_orientation(sx: float, sy: float, tx: float, ty: float, gx: float, gy: float) -> int:
    """The sign of ``(t - s) x (g - s)`` in exact rationals."""
    fsx, fsy = Fraction(sx), Fraction(sy)
    v = (Fraction(tx) - fsx) * (Fraction(gy) - fsy) - (Fraction(ty) - fsy) * (Fraction(gx) - fsx)
    return (v > 0) - (v < 0)


def _on_lattice(v: FloatArray) -> BoolArray:
    """Coordinates that are multiples of 1/2 and small: the float orientation determinant of
    two such points and a grid point is exact (every product below 2**53)."""
    return np.asarray((2.0 * v == np.floor(2.0 * v)) & (np.abs(v) < 2.0**20), dtype=bool)


def segments_clear(
    start: ArrayLike,
    end: ArrayLike,
    occluding: BoolArray,
    exclude: Optional[ArrayLike] = None,
) -> BoolArray:
    """For each segment ``start[k] -> end[k]`` (grid units, (n, 2)), whether it is clear of the
    ``occluding`` cells (an (ny, nx) mask; cells outside the grid occlude) under the touching
    rules of section 10. ``exclude[k]`` (a linear cell index ``iy * nx + ix``, or -1) is a cell
    that does not occlude for segment k: the target cell, for an obstacle seen or a frontier
    cell at the end of a path."""
    s = np.asarray(start, dtype=float).reshape(-1, 2)
    t = np.asarray(end, dtype=float).reshape(-1, 2)
    n = len(s)
    occ = np.asarray(occluding, dtype=bool)
    nx = occ.shape[1]
    width = nx + 2
    flat = _padded(occ).reshape(-1)
    # the excluded cell as a padded linear index (-1: none)
    ex = np.full(n, -1, dtype=np.int64)
    if exclude is not None:
        e = np.asarray(exclude, dtype=np.int64).reshape(-1)
        ex = np.where(e >= 0, (e // nx + 1) * width + (e % nx + 1), -1)
    clear = np.ones(n, dtype=bool)
    dx = t[:, 0] - s[:, 0]
    dy = t[:, 1] - s[:, 1]
    zero = (dx == 0) & (dy == 0)
    on_line = ~zero & (
        ((dx == 0) & (s[:, 0] == np.floor(s[:, 0]))) | ((dy == 0) & (s[:, 1] == np.floor(s[:, 1])))
    )
    for k in np.flatnonzero(on_line):
        clear[k] = _clear_along_grid_line(s[k], t[k], flat, width, int(ex[k]))
    idx = np.flatnonzero(~zero & ~on_line)
    if idx.size == 0:
        return clear
    sx, sy, tx, ty = s[idx, 0], s[idx, 1], t[idx, 0], t[idx, 1]
    ddx, ddy = dx[idx], dy[idx]
    stx = np.sign(ddx).astype(np.int64)
    sty = np.sign(ddy).astype(np.int64)
    exact = _on_lattice(sx) & _on_lattice(sy) & _on_lattice(tx) & _on_lattice(ty)
    exk = ex[idx]
    # the first cell: the one the segment leaves into (a start on a grid line) or holds it
    fx = np.floor(sx)
    fy = np.floor(sy)
    cx = np.where((sx == fx) & (stx < 0), fx - 1, fx).astype(np.int64)
    cy = np.where((sy == fy) & (sty < 0), fy - 1, fy).astype(np.int64)

    def occ_at(ix: IntArray, iy: IntArray, exc: IntArray) -> BoolArray:
        lin = (iy + 1) * width + (ix + 1)
        return np.asarray(flat[lin] & (lin != exc), dtype=bool)

    blocked = occ_at(cx, cy, exk)
    alive = ~blocked
    clear[idx[blocked]] = False
    # Walk all live segments one cell per round.
    a = np.flatnonzero(alive)
    while a.size:
        ax_, ay_ = cx[a], cy[a]
        gx = (ax_ + (stx[a] > 0)).astype(float)  # the next x line (meaningless if stx == 0)
        gy = (ay_ + (sty[a] > 0)).astype(float)
        x_before = ((stx[a] > 0) & (gx < tx[a])) | ((stx[a] < 0) & (gx > tx[a]))
        y_before = ((sty[a] > 0) & (gy < ty[a])) | ((sty[a] < 0) & (gy > ty[a]))
        moving = x_before | y_before
        a = a[moving]
        if a.size == 0:
            break
        ax_, ay_, gx, gy = ax_[moving], ay_[moving], gx[moving], gy[moving]
        x_before, y_before = x_before[moving], y_before[moving]
        both = x_before & y_before
        # Both lines ahead: which comes first is the sign of (t - s) x (g - s) times
        # stx * sty (x first when positive, the grid point itself when zero).
        left = ddx[a] * (gy - sy[a])
        right = ddy[a] * (gx - sx[a])
        o = left - right
        sign = np.sign(o).astype(np.int64)
        unsure = both & ~exact[a] & (np.abs(o) <= _ORIENT_ERR * (np.abs(left) + np.abs(right)))
        for m in np.flatnonzero(unsure):
            k = a[m]
            sign[m] = _exact_orientation(sx[k], sy[k], tx[k], ty[k], gx[m], gy[m])
        order = stx[a] * sty[a] * sign
        move_x = x_before & (~both | (order >= 0))
        move_y = y_before & (~both | (order <= 0))
        through_point = both & (order == 0)
        pinch = (
            through_point & occ_at(ax_ + stx[a], ay_, exk[a]) & occ_at(ax_, ay_ + sty[a], exk[a])
        )
        cx[a] = ax_ + stx[a] * move_x
        cy[a] = ay_ + sty[a] * move_y
        hit = pinch | occ_at(cx[a], cy[a], exk[a])
        clear[idx[a[hit]]] = False
        a = a[~hit]
    return clear


def _clear_along_grid_line(
    s: FloatArray, t: FloatArray, flat: BoolArray, width: int, exc: int
) -> bool:
    """A segment lying on a grid line (both ends on it): blocked where it runs along an edge
    between two occluding cells, or through a grid point between two diagonal ones."""

    def occ(ix: int, iy: int) -> bool:
        lin = (iy + 1) * width + (ix + 1)
        return bool(flat[lin]) and lin != exc

    vertical = s[0] == t[0]
    line = int(s[0]) if vertical else int(s[1])
    lo, hi = (min(s[1], t[1]), max(s[1], t[1])) if vertical else (min(s[0], t[0]), max(s[0], t[0]))

    def cell(along: int, side: int) -> bool:  # side 0: below / left of the line, 1: above / right
        return occ(line - 1 + side, along) if vertical else occ(along, line - 1 + side)

    for j in range(math.floor(lo), math.ceil(hi)):  # the edges (j, j + 1) the segment runs along
        if cell(j, 0) and cell(j, 1):
            return False
    for j in range(math.floor(lo) + 1, math.ceil(hi)):  # grid points strictly inside
        if not lo < j < hi:
            continue
        if (cell(j - 1, 0) and cell(j, 1)) or (cell(j - 1, 1) and cell(j, 0)):
            return False
    return True


# --------------------------------------------------------------------------------------------
# 10. Line-of-sight sensing
# --------------------------------------------------------------------------------------------


def visible_cells(
    occluding: BoolArray,
    grid: Grid,
    position: ArrayLike,
    cells: ArrayLike,
) -> BoolArray:
    """Whether the robot at ``position`` (metres) sees the centre of each of ``cells`` (linear
    indices): the segment crosses no occluding cell other than the target itself."""
    c = np.asarray(cells, dtype=np.int64).reshape(-1)
    p = to_grid_units(grid, position)
    ends = np.stack([c % grid.nx + 0.5, c // grid.nx + 0.5], axis=1)
    starts = np.broadcast_to(p, ends.shape)
    return segments_clear(starts, ends, occluding, exclude=c)


def line_of_sight_sense(
    truth: StateArray,
    belief: StateArray,
    grid: Grid,
    positions: ArrayLike,
    radius: float,
    walls: Optional[BoolArray] = None,
) -> int:
    """Reveal, in place in ``belief``, every unknown cell (``UNKNOWN`` or ``FRONTIER``) of Q
    within ``radius`` of a robot (the disc of section 3) whose centre the robot sees
    (section 10): it becomes ``FREE`` where the truth is ``FREE`` and ``OBSTACLE`` elsewhere.
    ``walls`` are the cells that block sight, by default every cell of the truth that is not
    ``FREE`` (a map's world: walls, and the cells that are not ground); a world in a convex
    region passes :func:`region_walls`. Known cells are not tested again. Returns the number
    of cells that turned ``FREE``; the frontier is not updated
    (:func:`~discoverage.reference.recompute_frontier`)."""
    occ = np.asarray(truth != FREE, dtype=bool) if walls is None else np.asarray(walls, bool)
    limit = radius * radius * (1.0 + EPS_SENSE)
    unknown = ((belief == UNKNOWN) | (belief == FRONTIER)) & grid.in_q
    seen = np.zeros(grid.shape, dtype=bool)
    for px, py in np.asarray(positions, dtype=float).reshape(-1, 2):
        dx = grid.cx - px
        dy = grid.cy - py
        candidates = np.flatnonzero((unknown & ~seen & ((dx * dx + dy * dy) <= limit)).ravel())
        if candidates.size:
            ok = visible_cells(occ, grid, (px, py), candidates)
            seen.ravel()[candidates[ok]] = True
    free = seen & (truth == FREE)
    belief[free] = FREE
    belief[seen & ~free] = OBSTACLE
    return int(free.sum())


# --------------------------------------------------------------------------------------------
# 11. Geodesic cells
# --------------------------------------------------------------------------------------------


@dataclass
class GeodesicPaths:
    """The exact geodesic partition of one belief (section 11), arrays of the grid's shape
    (ny, nx). Lengths in metres."""

    owners: IntArray  # robot with the shortest path (ties: smaller position); -1 no path
    lengths: FloatArray  # the owner's path length; inf no path
    waypoints: FloatArray  # (ny, nx, 2) the owner's first waypoint (the centre when straight)
    robot_lengths: FloatArray  # (N, ny, nx) every robot's shortest path length; inf none
    straight: BoolArray  # the owner's path is the straight segment
    corners: IntArray  # (K, 2) the convex corners, grid units

    @property
    def second_lengths(self) -> FloatArray:
        """The second-shortest robot path length of each cell (inf if fewer than 2 paths)."""
        if self.robot_lengths.shape[0] < 2:
            return np.full(self.lengths.shape, math.inf)
        return np.asarray(np.sort(self.robot_lengths, axis=0)[1], dtype=float)


def _corner_graph(
    corners_gu: FloatArray,
    corners_m: FloatArray,
    robots_gu: FloatArray,
    robots_m: FloatArray,
    occ: BoolArray,
) -> tuple[FloatArray, IntArray]:
    """Dijkstra from each robot over the visibility graph of the convex corners. Returns
    ``dist`` (N, K) in metres (inf unreachable) and ``first`` (N, K), the first corner of the
    shortest path to each corner (-1 unreachable)."""
    k = len(corners_gu)
    n = len(robots_gu)
    dist = np.full((n, k), math.inf)
    first = np.full((n, k), -1, dtype=np.int64)
    if k == 0:
        return dist, first
    # corner-corner visibility (each pair once)
    ii, jj = np.triu_indices(k, 1)
    vis = segments_clear(corners_gu[ii], corners_gu[jj], occ)
    adj: list[list[tuple[int, float]]] = [[] for _ in range(k)]
    for a, b in zip(ii[vis].tolist(), jj[vis].tolist()):
        w = float(math.hypot(*(corners_m[a] - corners_m[b])))
        adj[a].append((b, w))
        adj[b].append((a, w))
    sees_all = segments_clear(np.repeat(robots_gu, k, axis=0), np.tile(corners_gu, (n, 1)), occ)
    for r in range(n):
        sees = sees_all[r * k : (r + 1) * k]
        heap: list[tuple[float, int, int]] = []
        for c in np.flatnonzero(sees).tolist():
            d = float(math.hypot(*(corners_m[c] - robots_m[r])))
            dist[r, c] = d
            first[r, c] = c
            heap.append((d, c, c))
        heapq.heapify(heap)
        done = np.zeros(k, dtype=bool)
        while heap:
            d, c, f = heapq.heappop(heap)
            if done[c] or d > dist[r, c]:
                continue
            done[c] = True
            first[r, c] = f
            for b, w in adj[c]:
                nd = d + w
                if nd < dist[r, b]:
                    dist[r, b] = nd
                    heapq.heappush(heap, (nd, b, f))
    return dist, first


class _Graph:
    """The corner visibility graph of one belief, with each robot's Dijkstra distances: the
    last leg of the shortest paths to any points."""

    def __init__(
        self,
        robots_gu: FloatArray,
        robots_m: FloatArray,
        corners_gu: FloatArray,
        corners_m: FloatArray,
        dist: FloatArray,
        first: IntArray,
        occ: BoolArray,
    ) -> None:
        self.robots_gu, self.robots_m = robots_gu, robots_m
        self.corners_gu, self.corners_m = corners_gu, corners_m
        self.dist, self.first, self.occ = dist, first, occ

    def last_leg(
        self, targets_gu: FloatArray, targets_m: FloatArray, exclude: Optional[IntArray]
    ) -> tuple[FloatArray, FloatArray, BoolArray]:
        """For each robot and target point: the shortest length (metres, inf none), the first
        waypoint of that path (metres; the target itself when straight), and whether the
        path is the straight segment. ``exclude``: the target's own cell, per target."""
        n, t, k = len(self.robots_gu), len(targets_gu), len(self.corners_gu)
        length = np.full((n, t), math.inf)
        wp = np.full((n, t, 2), math.nan)
        ex = None if exclude is None else np.tile(exclude, n)
        # straight sight: every robot to every target, in one batch
        sees = segments_clear(
            np.repeat(self.robots_gu, t, axis=0), np.tile(targets_gu, (n, 1)), self.occ, ex
        ).reshape(n, t)
        for r in range(n):
            d = targets_m - self.robots_m[r]
            length[r, sees[r]] = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])[sees[r]]
            wp[r, sees[r]] = targets_m[sees[r]]
        # around corners: for each (robot, target) not in straight sight, the candidates in
        # increasing dist_r(v) + |v - q|; the first that sees q ends the shortest path. All
        # pairs advance one candidate per round; (target, corner) sight is computed once, for
        # all robots.
        pr, prow = np.nonzero(~sees)
        if pr.size == 0 or k == 0:
            return length, wp, sees
        dx = targets_m[prow, None, 0] - self.corners_m[None, :, 0]
        dy = targets_m[prow, None, 1] - self.corners_m[None, :, 1]
        key = self.dist[pr] + np.sqrt(dx * dx + dy * dy)  # inf where the corner is unreachable
        order = np.argsort(key, axis=1, kind="stable")
        seen_from = np.full((t, k), -1, dtype=np.int8)  # -1 not yet known
        pending = np.arange(len(pr))
        for rank in range(k):
            v = order[pending, rank]
            reachable = np.isfinite(key[pending, v])  # beyond: no path
            pending, v = pending[reachable], v[reachable]
            if pending.size == 0:
                break
            rows = prow[pending]
            todo = seen_from[rows, v] < 0
            if np.any(todo):
                pair = np.unique(rows[todo] * k + v[todo])
                tr, tv = pair // k, pair % k
                ok = segments_clear(
                    self.corners_gu[tv],
                    targets_gu[tr],
                    self.occ,
                    None if exclude is None else exclude[tr],
                )
                seen_from[tr, tv] = ok.astype(np.int8)
            hit = seen_from[rows, v] == 1
            got_r, got_t, got_v = pr[pending[hit]], rows[hit], v[hit]
            length[got_r, got_t] = key[pending[hit], got_v]
            wp[got_r, got_t] = self.corners_m[self.first[got_r, got_v]]
            pending = pending[~hit]
        return length, wp, sees


def geodesic_paths(
    belief: StateArray,
    grid: Grid,
    positions: ArrayLike,
    walls: Optional[BoolArray] = None,
    known_only: bool = False,
) -> GeodesicPaths:
    """The exact geodesic cells of section 11 on ``belief``, for robots at ``positions``
    (metres). ``walls`` occlude (default: every ``OBSTACLE`` cell, a map's world; a world in a
    convex region passes :func:`region_walls`); with ``known_only`` the unknown cells
    (``UNKNOWN``, ``FRONTIER``) occlude too, a frontier cell still being the end of a path.

    The cells with a path are the passable ones: every cell that is neither occluding nor an
    ``OBSTACLE`` of the belief, and with ``known_only`` the ``FREE`` and ``FRONTIER`` cells.
    A cell's length for robot r is ``min dist_r(v) + |v - c|`` over the nodes v (robot r and
    the convex corners) whose segment to the centre c is clear, ``dist_r`` the Dijkstra
    distance over the corner visibility graph; with ``known_only`` a frontier cell's path may
    also bend last at a corner of the cell itself that is convex once the cell is left out of
    the occluding cells (section 11; a shortest path into an occluding end cell can bend
    there, around the other cell at that corner).

    Its owner: the Euclidean-nearest robot (the convex partition's owner, smallest
    ``dx*dx + dy*dy``, ties to the smaller position) when that robot sees the centre, with
    the length ``sqrt(dx*dx + dy*dy)``; else the robot of the shortest length, ties to the
    smaller position."""
    b = np.asarray(belief)
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    n = len(pos)
    wall = np.asarray(b == OBSTACLE, dtype=bool) if walls is None else np.asarray(walls, bool)
    unknown = (b == UNKNOWN) | (b == FRONTIER)
    occ = wall | unknown if known_only else wall
    passable = ~occ & (b != OBSTACLE)
    if known_only:
        passable = passable | ((b == FRONTIER) & ~wall)
    cells = np.flatnonzero(passable.ravel())
    ncells = grid.nx * grid.ny
    robot_len = np.full((n, ncells), math.inf)
    corners = convex_corners(occ)
    corners_gu = corners.astype(float)
    corners_m = np.stack(
        [
            grid.origin[0] + corners_gu[:, 0] * grid.resolution,
            grid.origin[1] + corners_gu[:, 1] * grid.resolution,
        ],
        axis=1,
    ).reshape(-1, 2)
    robots_gu = to_grid_units(grid, pos)
    dist, first = _corner_graph(corners_gu, corners_m, robots_gu, pos, occ)

    ccx = grid.cx.ravel()[cells]
    ccy = grid.cy.ravel()[cells]
    centres_gu = np.stack([cells % grid.nx + 0.5, cells // grid.nx + 0.5], axis=1)
    centres_m = np.stack([ccx, ccy], axis=1)
    graph = _Graph(robots_gu, pos, corners_gu, corners_m, dist, first, occ)
    length, wp, straight_to = graph.last_leg(centres_gu, centres_m, exclude=cells)
    if known_only and cells.size:
        # A path into a frontier cell may bend at a corner of that cell itself, where the cell
        # and one other occluding cell meet: a convex corner once the target is left out of
        # the occluding cells (its own corners are not convex corners while it occludes).
        frontier = np.flatnonzero(b.ravel()[cells] == FRONTIER)
        pad = _padded(occ)
        extra: dict[tuple[int, int], int] = {}
        pairs: list[tuple[int, int]] = []
        for row in frontier.tolist():
            ix, iy = int(cells[row] % grid.nx), int(cells[row] // grid.nx)
            for gx, gy in ((ix, iy), (ix + 1, iy), (ix, iy + 1), (ix + 1, iy + 1)):
                if int(pad[gy : gy + 2, gx : gx + 2].sum()) == 2:
                    pairs.append((row, extra.setdefault((gx, gy), len(extra))))
        if pairs:
            g_gu = np.array(list(extra), dtype=float).reshape(-1, 2)
            g_m = np.stack(
                [
                    grid.origin[0] + g_gu[:, 0] * grid.resolution,
                    grid.origin[1] + g_gu[:, 1] * grid.resolution,
                ],
                axis=1,
            )
            g_len, g_wp, g_straight = graph.last_leg(g_gu, g_m, exclude=None)
            for row, gi in pairs:
                leg = math.hypot(*(centres_m[row] - g_m[gi]))
                for r in range(n):
                    via = g_len[r, gi] + leg
                    if via < length[r, row]:
                        length[r, row] = via
                        wp[r, row] = g_m[gi] if g_straight[r, gi] else g_wp[r, gi]
                        straight_to[r, row] = False
    robot_len[:, cells] = length

    own = np.full(ncells, -1, dtype=np.int64)
    lengths = np.full(ncells, math.inf)
    waypoints = np.full((ncells, 2), math.nan)
    straight = np.zeros(ncells, dtype=bool)
    if n and cells.size:
        nearest = owners(ccx, ccy, pos)
        columns = np.arange(len(cells))
        best = argmin_by_position(length, pos)
        choice = np.where(straight_to[nearest, columns], nearest, best)
        has = np.isfinite(length[choice, columns])
        own[cells[has]] = choice[has]
        lengths[cells[has]] = length[choice, columns][has]
        waypoints[cells[has]] = wp[choice, columns][has]
        straight[cells[has]] = straight_to[choice, columns][has]
    shape = grid.shape
    return GeodesicPaths(
        owners=own.reshape(shape),
        lengths=lengths.reshape(shape),
        waypoints=waypoints.reshape((*shape, 2)),
        robot_lengths=robot_len.reshape((n, *shape)),
        straight=straight.reshape(shape),
        corners=corners,
    )


# --------------------------------------------------------------------------------------------
# 12. The objective on paths
# --------------------------------------------------------------------------------------------


def apparent_points(
    position: ArrayLike,
    centres: ArrayLike,
    lengths: ArrayLike,
    waypoints: ArrayLike,
    straight: ArrayLike,
) -> FloatArray:
    """The apparent point of each cell (section 12): its centre where the path is the straight
    segment, else ``p + L (w - p) / |w - p|`` (w the first waypoint, L the path length); NaN
    where the cell has no path (infinite length)."""
    p = np.asarray(position, dtype=float).reshape(2)
    q = np.asarray(centres, dtype=float).reshape(-1, 2)
    L = np.asarray(lengths, dtype=float).reshape(-1)
    w = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    st = np.asarray(straight, dtype=bool).reshape(-1)
    u = w - p
    norm = np.sqrt(u[:, 0] * u[:, 0] + u[:, 1] * u[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        bent = p + (L / norm)[:, None] * u
    out = np.where(st[:, None], q, bent)
    out[~np.isfinite(L)] = math.nan
    return np.asarray(out, dtype=float)


def path_objective(
    paths: GeodesicPaths,
    grid: Grid,
    robot: int,
    position: ArrayLike,
    frontier: ArrayLike,
    weights: ArrayLike,
    theta: float,
    sigma: float,
) -> FrontierObjective:
    """Robot ``robot``'s objective (section 12) over the frontier cells ``frontier`` (linear
    indices) with their weights, evaluated at the apparent points of the robot's own paths
    (``paths.robot_lengths[robot]`` and the waypoints where it owns the cell). The cells it
    does not own or that have no path are left out, as are weights <= 0."""
    f = np.asarray(frontier, dtype=np.int64).reshape(-1)
    w = np.asarray(weights, dtype=float).reshape(-1)
    own = paths.owners.ravel()[f] == robot
    f, w = f[own], w[own]
    centres = np.stack([grid.cx.ravel()[f], grid.cy.ravel()[f]], axis=1)
    pts = apparent_points(
        position,
        centres,
        paths.lengths.ravel()[f],
        paths.waypoints.reshape(-1, 2)[f],
        paths.straight.ravel()[f],
    )
    keep = np.all(np.isfinite(pts), axis=1)
    return FrontierObjective(position, pts[keep], w[keep], theta, sigma)


def path_heading(obj: FrontierObjective, d0: float, theta: float, heading_mode: str) -> float:
    """The heading search of section 7 on a path objective (``"local"`` from ``d0`` or
    ``"global"``); ``d0`` (wrapped) when the objective has no cell."""
    if obj.empty:
        return wrap_heading(d0)
    if heading_mode == "global":
        return heading_global(obj, d0, theta)
    return heading_local(obj, d0, theta)
