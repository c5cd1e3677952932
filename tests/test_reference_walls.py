"""Tests of the reference's world with walls (python/discoverage/reference/walls.py) against
brute force written another way: segments against squares in exact rationals, rays sampled
densely, shortest paths by Dijkstra on a fine grid; and against the convex reference where
there are no walls.

The package is loaded from its folder, so these tests run without the compiled extension.
"""

from __future__ import annotations

import heapq
import importlib.util
import math
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

_FOLDER = Path(__file__).resolve().parents[1] / "python" / "discoverage" / "reference"
_NAME = "discoverage_reference_under_test"
if _NAME in sys.modules:  # test_reference.py loaded it first
    ref = sys.modules[_NAME]
else:
    _spec = importlib.util.spec_from_file_location(
        _NAME, _FOLDER / "__init__.py", submodule_search_locations=[str(_FOLDER)]
    )
    ref = importlib.util.module_from_spec(_spec)
    sys.modules[_NAME] = ref
    _spec.loader.exec_module(ref)
W = ref.walls


# ------------------------------------------------------------------------------------------
# Brute force: a segment against every occluding square, in exact rationals
# ------------------------------------------------------------------------------------------


def _occ(occ: np.ndarray, ix: int, iy: int, exclude: tuple[int, int] | None) -> bool:
    ny, nx = occ.shape
    if (ix, iy) == exclude:
        return False
    if not (0 <= ix < nx and 0 <= iy < ny):
        return True
    return bool(occ[iy, ix])


def brute_clear(s, t, occ: np.ndarray, exclude: tuple[int, int] | None = None) -> bool:
    """Section 10's rules, one by one, as geometry: the open segment meets no open occluding
    square, passes through no grid point with two diagonal occluding cells, and shares no
    stretch of positive length with an edge between two occluding cells."""
    sx, sy, tx, ty = (Fraction(float(v)) for v in (*s, *t))
    dx, dy = tx - sx, ty - sy
    if dx == 0 and dy == 0:
        return True
    lo_x, hi_x = math.floor(min(sx, tx)) - 1, math.ceil(max(sx, tx)) + 1
    lo_y, hi_y = math.floor(min(sy, ty)) - 1, math.ceil(max(sy, ty)) + 1
    for iy in range(lo_y, hi_y + 1):
        for ix in range(lo_x, hi_x + 1):
            if not _occ(occ, ix, iy, exclude):
                continue
            # the parameters where the line is inside the open square: an open interval
            a, b = Fraction(-(10**9)), Fraction(10**9)
            empty = False
            for p0, d, lo in ((sx, dx, ix), (sy, dy, iy)):
                if d == 0:
                    if not lo < p0 < lo + 1:
                        empty = True
                else:
                    u, v = (lo - p0) / d, (lo + 1 - p0) / d
                    a, b = max(a, min(u, v)), min(b, max(u, v))
            if not empty and max(a, Fraction(0)) < min(b, Fraction(1)):
                return False
    length2 = dx * dx + dy * dy
    for gy in range(lo_y, hi_y + 1):
        for gx in range(lo_x, hi_x + 1):
            if dx * (gy - sy) - dy * (gx - sx) != 0:
                continue
            u = ((gx - sx) * dx + (gy - sy) * dy) / length2
            if not 0 < u < 1:
                continue
            sw, se = _occ(occ, gx - 1, gy - 1, exclude), _occ(occ, gx, gy - 1, exclude)
            nw, ne = _occ(occ, gx - 1, gy, exclude), _occ(occ, gx, gy, exclude)
            if (sw and ne) or (se and nw):
                return False
    # along an edge: the segment on a grid line, sharing a stretch with an edge between two
    # occluding cells
    if dx == 0 and sx.denominator == 1:
        k = int(sx)
        for j in range(lo_y, hi_y + 1):
            if max(Fraction(j), min(sy, ty)) < min(Fraction(j + 1), max(sy, ty)):
                if _occ(occ, k - 1, j, exclude) and _occ(occ, k, j, exclude):
                    return False
    if dy == 0 and sy.denominator == 1:
        k = int(sy)
        for i in range(lo_x, hi_x + 1):
            if max(Fraction(i), min(sx, tx)) < min(Fraction(i + 1), max(sx, tx)):
                if _occ(occ, i, k - 1, exclude) and _occ(occ, i, k, exclude):
                    return False
    return True


def _random_point(rng: np.random.Generator, nx: int, ny: int) -> tuple[float, float]:
    """Points of every kind a segment can start at: grid points, cell centres, points on grid
    lines, quarter points, and generic floats."""
    kind = rng.integers(5)
    if kind == 0:
        return float(rng.integers(0, nx + 1)), float(rng.integers(0, ny + 1))
    if kind == 1:
        return rng.integers(0, nx) + 0.5, rng.integers(0, ny) + 0.5
    if kind == 2:
        return float(rng.integers(0, nx + 1)), float(rng.uniform(0, ny))
    if kind == 3:
        return rng.integers(0, 4 * nx + 1) / 4.0, rng.integers(0, 4 * ny + 1) / 4.0
    return float(rng.uniform(0, nx)), float(rng.uniform(0, ny))


def test_segments_match_exact_brute_force_on_degenerate_and_generic_segments():
    rng = np.random.default_rng(11)
    starts, ends, excl, expect = [], [], [], []
    for _ in range(60):
        nx, ny = int(rng.integers(3, 9)), int(rng.integers(3, 9))
        occ = rng.random((ny, nx)) < 0.3
        ss, tt, ee, xx = [], [], [], []
        for _ in range(60):
            s = _random_point(rng, nx, ny)
            t = _random_point(rng, nx, ny)
            e = -1
            if rng.random() < 0.3:  # a cell centre target, excluded like a seen obstacle
                ix, iy = int(rng.integers(0, nx)), int(rng.integers(0, ny))
                t, e = (ix + 0.5, iy + 0.5), iy * nx + ix
            ss.append(s)
            tt.append(t)
            ee.append(e)
            xx.append(brute_clear(s, t, occ, None if e < 0 else (e % nx, e // nx)))
        got = W.segments_clear(np.array(ss), np.array(tt), occ, exclude=np.array(ee))
        starts += ss
        ends += tt
        excl += ee
        expect += xx
        np.testing.assert_array_equal(got, np.array(xx))
    # the sample holds every kind of case, both answers
    assert 0.2 < np.mean(expect) < 0.8


@pytest.mark.parametrize(
    "occupied, s, t, clear, why",
    [
        ({(2, 2)}, (0.5, 2.5), (4.5, 2.5), False, "through an obstacle's interior"),
        ({(2, 2)}, (0.5, 0.5), (4.5, 0.5), True, "nothing in the way"),
        ({(2, 2)}, (0.5, 3.5), (3.5, 0.5), True, "through one obstacle's corner"),
        ({(2, 2), (1, 1)}, (0.5, 3.5), (3.5, 0.5), False, "between two diagonal obstacles"),
        ({(2, 2), (1, 1)}, (0.5, 0.5), (3.5, 3.5), False, "into the diagonal pair"),
        ({(2, 2)}, (2.0, 0.0), (2.0, 4.0), True, "along one obstacle's edge"),
        ({(2, 2), (1, 2)}, (2.0, 0.0), (2.0, 4.0), False, "along the edge between two"),
        ({(2, 2), (1, 1)}, (2.0, 0.0), (2.0, 4.0), False, "along a grid line past a pinch"),
        ({(2, 2)}, (2.0, 2.0), (4.5, 0.5), True, "from an obstacle's corner, away from it"),
        ({(2, 2)}, (2.0, 2.0), (3.5, 3.5), False, "from an obstacle's corner, into it"),
        ({(1, 1), (2, 2)}, (2.0, 2.0), (0.5, 3.5), True, "starting at a pinch point"),
        (set(), (0.5, 0.5), (5.5, 0.5), False, "out of the grid"),
    ],
)
def test_touching_rules_of_section_10(occupied, s, t, clear, why):
    occ = np.zeros((5, 5), dtype=bool)
    for ix, iy in occupied:
        occ[iy, ix] = True
    assert W.segments_clear([s], [t], occ)[0] == clear, why
    assert brute_clear(s, t, occ) == clear, why


def test_segments_match_densely_sampled_rays_away_from_grid_points():
    """Generic rays that pass no closer than 0.02 cell to any grid point: a ray is blocked
    exactly when one of its points (sampled every 0.001 cell) lies in an occluding cell."""
    rng = np.random.default_rng(5)
    occ = rng.random((20, 20)) < 0.2
    checked = 0
    for _ in range(400):
        s = rng.uniform(0, 20, 2)
        t = np.floor(rng.uniform(0, 20, 2)) + 0.5
        d = t - s
        length = float(np.hypot(*d))
        gx, gy = np.meshgrid(np.arange(21), np.arange(21))
        u = np.clip(((gx - s[0]) * d[0] + (gy - s[1]) * d[1]) / length**2, 0, 1)
        gap = np.hypot(s[0] + u * d[0] - gx, s[1] + u * d[1] - gy)
        if gap.min() < 0.02:
            continue
        checked += 1
        pts = s + np.linspace(0, 1, int(length / 0.001) + 2)[:, None] * d
        ix = np.floor(pts[:, 0]).astype(int)
        iy = np.floor(pts[:, 1]).astype(int)
        target = (ix == int(t[0])) & (iy == int(t[1]))
        sampled = not np.any(occ[iy, ix] & ~target)
        exclude = int(t[1]) * 20 + int(t[0])
        assert W.segments_clear([s], [t], occ, exclude=[exclude])[0] == sampled
    assert checked > 200


# ------------------------------------------------------------------------------------------
# Line-of-sight sensing (section 10)
# ------------------------------------------------------------------------------------------


def test_los_on_an_open_rectangle_is_the_disc_sensor_bit_for_bit():
    region = ref.normalise_region([[0, 0], [12, 0], [12, 8], [0, 8]])
    grid = ref.make_grid(region, 0.4)
    rng = np.random.default_rng(3)
    disc = ref.initial_states(grid)
    los = disc.copy()
    truth = np.full(grid.shape, ref.FREE, dtype=np.uint8)
    for _ in range(8):
        pos = rng.uniform([0, 0], [12, 8], size=(3, 2))
        n_disc = ref.sense(disc, grid, pos, 2.0)
        n_los = W.line_of_sight_sense(truth, los, grid, pos, 2.0)
        assert n_disc == n_los > 0
        np.testing.assert_array_equal(disc, los)


def test_los_in_a_convex_region_with_region_walls_is_the_disc_sensor():
    """The paper's region: the border cells (centres outside Q) occlude nothing, so the
    segments that clip a border cell's corner see through it, as section 10 says."""
    sc = ref.PAPER_FIG7
    region = ref.normalise_region(sc["region"])
    grid = ref.make_grid(region, 0.4)
    truth = np.where(grid.in_q, ref.FREE, ref.OBSTACLE).astype(np.uint8)
    disc = ref.initial_states(grid)
    los = disc.copy()
    walls = W.region_walls(truth, grid)
    assert not walls.any()
    pos = np.array([[2.5, 8.0], [14.0, 0.6], [19.2, 10.5], [6.2, 14.6]])  # near the border
    assert ref.sense(disc, grid, pos, 2.0) == W.line_of_sight_sense(
        truth, los, grid, pos, 2.0, walls=walls
    )
    np.testing.assert_array_equal(disc, los)
    # the full truth as walls (a map's rule) would hide cells behind the slanted border
    other = ref.initial_states(grid)
    W.line_of_sight_sense(truth, other, grid, pos, 2.0)
    assert (other == ref.FREE).sum() < (los == ref.FREE).sum()


def test_los_sees_a_wall_but_not_behind_it():
    # a 9 x 9 map, a wall across column 4 from row 0 to row 6; robot at (1.5, 1.5) cells
    truth = np.full((9, 9), ref.FREE, dtype=np.uint8)
    truth[0:7, 4] = ref.OBSTACLE
    grid = W.map_grid(truth.shape, (0.0, 0.0), 0.5)
    belief = np.zeros_like(truth)
    W.line_of_sight_sense(truth, belief, grid, [[0.75, 0.75]], 10.0)
    # the wall's lower cells are seen, the upper ones hide behind them, and nothing behind
    # the wall below row 6
    assert (belief[0:5, 4] == ref.OBSTACLE).all() and (belief[5:7, 4] == ref.UNKNOWN).all()
    assert (belief[0:6, 5:] == ref.UNKNOWN).all()
    # every revealed cell passes the brute force, every unrevealed one fails it
    occ = truth != ref.FREE
    p = (1.5, 1.5)
    for iy in range(9):
        for ix in range(9):
            seen = brute_clear(p, (ix + 0.5, iy + 0.5), occ, (ix, iy))
            assert (belief[iy, ix] != ref.UNKNOWN) == seen
    assert int((belief == ref.FREE).sum()) == 37


# ------------------------------------------------------------------------------------------
# Geodesic cells (section 11)
# ------------------------------------------------------------------------------------------


def _fine_dijkstra(occ: np.ndarray, start_tenths: tuple[int, int]) -> dict[tuple[int, int], float]:
    """Shortest paths on a fine grid: nodes at (2k + 1) / 10 of a cell (5 per cell side, the
    centre among them, none on a grid line), 16 neighbours, an edge allowed only when it
    meets no closed occluding square (stricter than section 10, so every fine path is a real
    path: its length is never below the exact one). Lengths in cells."""
    ny, nx = occ.shape
    blocked = [
        (ix, iy)
        for iy in range(-1, ny + 1)
        for ix in range(-1, nx + 1)
        if not (0 <= ix < nx and 0 <= iy < ny) or occ[iy, ix]
    ]

    def free_edge(a: tuple[int, int], b: tuple[int, int]) -> bool:
        (ax, ay), (bx, by) = a, b
        dx, dy = bx - ax, by - ay
        for ix, iy in blocked:
            x0, y0, x1, y1 = 10 * ix, 10 * iy, 10 * ix + 10, 10 * iy + 10
            if max(ax, bx) < x0 or min(ax, bx) > x1 or max(ay, by) < y0 or min(ay, by) > y1:
                continue
            sides = {
                (dx * (cy - ay) - dy * (cx - ax) > 0) - (dx * (cy - ay) - dy * (cx - ax) < 0)
                for cx, cy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1))
            }
            if not (sides == {1} or sides == {-1}):
                return False
        return True

    steps = [
        (a, b)
        for a in range(-2, 3)
        for b in range(-2, 3)
        if (a, b) != (0, 0) and math.gcd(abs(a), abs(b)) == 1
    ]
    dist = {start_tenths: 0.0}
    heap = [(0.0, start_tenths)]
    while heap:
        d, node = heapq.heappop(heap)
        if d > dist[node]:
            continue
        for a, b in steps:
            nb = (node[0] + 2 * a, node[1] + 2 * b)
            if not (0 < nb[0] < 10 * nx and 0 < nb[1] < 10 * ny):
                continue
            nd = d + math.hypot(a, b) / 5.0
            if nd < dist.get(nb, math.inf) and free_edge(node, nb):
                dist[nb] = nd
                heapq.heappush(heap, (nd, nb))
    return dist


def _dense_graph_lengths(occ: np.ndarray, p: tuple[float, float]) -> np.ndarray:
    """Shortest paths over the visibility graph of every grid point (but those between two
    diagonal occluding cells, which section 10 closes), the robot and every cell centre
    (Dijkstra), lengths in cells: bends allowed anywhere on the lattice, not only at the
    convex corners, and no shortcut through the robot's straight sight."""
    ny, nx = occ.shape
    pad = np.ones((ny + 2, nx + 2), dtype=bool)
    pad[1:-1, 1:-1] = occ
    # not the grid points between two diagonal occluding cells: no path passes through them
    pinch = (pad[:-1, :-1] & pad[1:, 1:]) | (pad[:-1, 1:] & pad[1:, :-1])
    pts = [p] + [
        (float(i), float(j)) for j in range(ny + 1) for i in range(nx + 1) if not pinch[j, i]
    ]
    centre0 = len(pts)
    pts += [(i + 0.5, j + 0.5) for j in range(ny) for i in range(nx)]
    a, b = np.triu_indices(len(pts), 1)
    arr = np.array(pts)
    # an edge into a centre ends there: the centre's own cell does not block it
    exclude = np.where(b >= centre0, b - centre0, -1)
    ok = W.segments_clear(arr[a], arr[b], occ, exclude=exclude) & (a < centre0)
    adj: list[list[tuple[int, float]]] = [[] for _ in pts]
    for u, v in zip(a[ok].tolist(), b[ok].tolist()):
        w = math.hypot(pts[u][0] - pts[v][0], pts[u][1] - pts[v][1])
        adj[u].append((v, w))
        if v < centre0:
            adj[v].append((u, w))
    dist = [math.inf] * len(pts)
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u] or u >= centre0:
            continue
        for v, w in adj[u]:
            if d + w < dist[v]:
                dist[v] = d + w
                heapq.heappush(heap, (d + w, v))
    return np.array(dist[centre0:]).reshape(ny, nx)


def _tiny_map(seed: int) -> np.ndarray:
    rng = np.random.default_rng(100 + seed)
    occ = rng.random((7, 7)) < 0.25
    occ[3, 1] = False  # the robot's cell
    return occ


@pytest.mark.parametrize("seed", range(6))
def test_geodesic_lengths_equal_a_dense_visibility_graph(seed):
    """Bends only at the convex corners lose nothing: the same lengths as a graph that may
    bend at every grid point, to the rounding of the sums."""
    occ = _tiny_map(seed)
    belief = np.where(occ, ref.OBSTACLE, ref.FREE).astype(np.uint8)
    paths = W.geodesic_paths(belief, W.map_grid(belief.shape, (0.0, 0.0), 1.0), [[1.3, 3.3]])
    dense = _dense_graph_lengths(occ, (1.3, 3.3))
    np.testing.assert_allclose(paths.lengths, np.where(occ, math.inf, dense), rtol=1e-12)
    assert (~np.isfinite(paths.lengths) == (occ | ~np.isfinite(dense))).all()
    assert (~paths.straight & np.isfinite(paths.lengths)).sum() >= 3  # some paths bend


@pytest.mark.parametrize("seed", range(4))
def test_known_only_lengths_equal_a_dense_visibility_graph_with_the_end_cell_opened(seed):
    """With unknown cells occluding, a frontier cell's shortest path is the shortest path to
    its centre in the free space where that one cell is opened: a dense graph per frontier
    cell, bends anywhere on the lattice."""
    rng = np.random.default_rng(200 + seed)
    occ = rng.random((7, 7)) < 0.2
    states = np.where(occ, ref.OBSTACLE, ref.FREE).astype(np.uint8)
    states[rng.random((7, 7)) < 0.15] = ref.UNKNOWN
    states[:, 5:] = ref.UNKNOWN  # an unknown block: column 6 is not frontier
    states[3, 1] = ref.FREE
    ref.recompute_frontier(states)
    grid = W.map_grid(states.shape, (0.0, 0.0), 1.0)
    paths = W.geodesic_paths(states, grid, [[1.3, 3.3]], known_only=True)
    occluding = states != ref.FREE
    free_lengths = _dense_graph_lengths(occluding, (1.3, 3.3))
    frontier = np.argwhere(states == ref.FRONTIER)
    assert len(frontier) >= 5
    for iy, ix in np.argwhere(states == ref.FREE):
        assert paths.lengths[iy, ix] == pytest.approx(free_lengths[iy, ix], rel=1e-12)
    bent = 0
    for iy, ix in frontier:
        opened = occluding.copy()
        opened[iy, ix] = False
        expected = _dense_graph_lengths(opened, (1.3, 3.3))[iy, ix]
        if np.isfinite(expected):
            assert paths.lengths[iy, ix] == pytest.approx(expected, rel=1e-12)
            bent += not paths.straight[iy, ix]
        else:
            assert not np.isfinite(paths.lengths[iy, ix])
    assert (states == ref.UNKNOWN).any() and not np.isfinite(paths.lengths[states == 0]).any()
    assert bent >= 1


@pytest.mark.parametrize("seed", range(3))
def test_geodesic_lengths_are_never_longer_than_a_fine_grid_path(seed):
    """The fine grid's paths keep off every occluding square (closed), so they are real paths
    under any touching rule: the exact length is never longer. Nor much shorter: the fine
    path is at most 3 % (its 16 directions) plus 0.5 cell (0.1 cell of clearance at each
    bend, short legs between nodes 0.2 cell apart) longer, so the exact paths do not cut
    through walls."""
    occ = _tiny_map(seed)
    belief = np.where(occ, ref.OBSTACLE, ref.FREE).astype(np.uint8)
    paths = W.geodesic_paths(belief, W.map_grid(belief.shape, (0.0, 0.0), 1.0), [[1.3, 3.3]])
    fine = _fine_dijkstra(occ, (13, 33))
    compared = 0
    for iy in range(7):
        for ix in range(7):
            exact = paths.lengths[iy, ix]
            centre = (10 * ix + 5, 10 * iy + 5)
            if occ[iy, ix] or centre not in fine:
                continue
            compared += 1
            assert paths.owners[iy, ix] == 0
            assert exact <= fine[centre] + 1e-9
            assert fine[centre] <= 1.03 * exact + 0.5
    assert compared >= 25


def test_geodesic_path_around_one_wall_bends_at_its_corner():
    # a wall of cells (3, 0) .. (3, 3) in an open 8 x 6 map; robot at (1.5, 1.5)
    belief = np.full((6, 8), ref.FREE, dtype=np.uint8)
    belief[0:4, 3] = ref.OBSTACLE
    grid = W.map_grid(belief.shape, (0.0, 0.0), 1.0)
    p = np.array([1.5, 1.5])
    paths = W.geodesic_paths(belief, grid, [p])
    # cell (5, 1) is behind the wall: the path bends at the wall's top corner (4, 4)
    corner, centre = np.array([4.0, 4.0]), np.array([5.5, 1.5])
    assert not paths.straight[1, 5]
    np.testing.assert_array_equal(paths.waypoints[1, 5], [3.0, 4.0])  # first corner
    expected = np.hypot(*(np.array([3.0, 4.0]) - p)) + 1.0 + np.hypot(*(centre - corner))
    assert paths.lengths[1, 5] == pytest.approx(expected, rel=1e-14)
    # a cell in sight: the straight segment, the centre as its waypoint
    assert paths.straight[5, 2] and paths.lengths[5, 2] == math.hypot(1.0, 4.0)
    np.testing.assert_array_equal(paths.waypoints[5, 2], [2.5, 5.5])


def test_geodesic_on_an_open_map_is_the_convex_partition_bit_for_bit():
    sc = ref.PAPER_FIG7
    region = ref.normalise_region(sc["region"])
    grid = ref.make_grid(region, 0.4)
    states = ref.initial_states(grid)
    pos = np.array([r["position"] for r in sc["robots"]], dtype=float)
    ref.sense(states, grid, pos, 2.0)
    ref.recompute_frontier(states)
    paths = W.geodesic_paths(states, grid, pos, walls=W.region_walls(states, grid))
    inside = grid.in_q
    own = ref.owners(grid.cx[inside], grid.cy[inside], pos)
    np.testing.assert_array_equal(paths.owners[inside], own)
    assert (paths.owners[~inside] == -1).all()
    d = np.hypot(grid.cx[inside] - pos[own, 0], grid.cy[inside] - pos[own, 1])
    dx = grid.cx[inside] - pos[own, 0]
    dy = grid.cy[inside] - pos[own, 1]
    np.testing.assert_array_equal(paths.lengths[inside], np.sqrt(dx * dx + dy * dy))
    assert np.allclose(paths.lengths[inside], d) and paths.straight[inside].all()


def test_geodesic_ties_go_to_the_lowest_index_and_second_lengths_are_the_other_robot():
    # a 7 x 5 map, a wall in column 3 from row 0 to row 3; two robots, mirror images across
    # x = 3.5: the cell (3, 4) above the wall is behind it for both, at exactly equal lengths
    belief = np.full((5, 7), ref.FREE, dtype=np.uint8)
    belief[0:4, 3] = ref.OBSTACLE
    grid = W.map_grid(belief.shape, (0.0, 0.0), 1.0)
    pos = np.array([[0.5, 0.5], [6.5, 0.5]])
    paths = W.geodesic_paths(belief, grid, pos)
    tie = math.hypot(2.5, 3.5) + math.hypot(0.5, 0.5)
    assert paths.robot_lengths[0, 4, 3] == paths.robot_lengths[1, 4, 3] == tie
    assert paths.owners[4, 3] == 0 and paths.second_lengths[4, 3] == tie
    assert not paths.straight[4, 3]
    np.testing.assert_array_equal(paths.waypoints[4, 3], [3.0, 4.0])
    # everything else splits by the wall, mirror images of each other
    assert (paths.owners[:, :3] == 0).all() and (paths.owners[:, 4:] == 1).all()
    np.testing.assert_array_equal(paths.robot_lengths[0], paths.robot_lengths[1][:, ::-1])


def test_known_only_paths_stay_on_known_free_cells_and_end_in_frontier_cells():
    # known: the left 4 columns; frontier: column 4; unknown beyond
    states = np.zeros((6, 10), dtype=np.uint8)
    states[:, :4] = ref.FREE
    states[2, 2] = ref.OBSTACLE
    ref.recompute_frontier(states)
    assert (states[:, 4] == ref.FRONTIER).all()
    grid = W.map_grid(states.shape, (0.0, 0.0), 1.0)
    p = [[0.5, 2.5]]
    free_paths = W.geodesic_paths(states, grid, p)
    known = W.geodesic_paths(states, grid, p, known_only=True)
    assert np.isfinite(free_paths.lengths[:, 5:]).all()  # freespace: unknown cells passable
    assert not np.isfinite(known.lengths[:, 5:]).any()  # known only: no path into the unknown
    assert np.isfinite(known.lengths[:, 4]).all()  # but into every frontier cell
    # the cell right behind the obstacle: the same path both ways (nothing unknown in the way)
    assert known.lengths[2, 3] == free_paths.lengths[2, 3] > 3.0
    # every path into the frontier: straight and clear, or bent at a convex corner that the
    # robot sees, and then longer than the straight distance
    occ = (states == ref.OBSTACLE) | (states == ref.UNKNOWN) | (states == ref.FRONTIER)
    corners = {tuple(c) for c in W.convex_corners(occ).tolist()}
    bent = 0
    for iy in range(6):
        centre = [4.5, iy + 0.5]
        if known.straight[iy, 4]:
            assert W.segments_clear(p, [centre], occ, exclude=[iy * 10 + 4])[0]
            assert known.lengths[iy, 4] == math.hypot(4.0, iy - 2.0)
        else:
            bent += 1
            w = known.waypoints[iy, 4]
            assert (int(w[0]), int(w[1])) in corners
            assert W.segments_clear(p, [w], occ)[0]
            assert known.lengths[iy, 4] > math.hypot(4.0, iy - 2.0)
    assert bent >= 1  # the obstacle at (2, 2) hides some of column 4


# ------------------------------------------------------------------------------------------
# The objective on paths (section 12)
# ------------------------------------------------------------------------------------------


def test_path_objective_on_an_open_map_is_the_frontier_objective():
    sc = ref.PAPER_FIG7
    region = ref.normalise_region(sc["region"])
    grid = ref.make_grid(region, 0.4)
    phi = ref.density_values(sc["density"], grid)
    states = ref.initial_states(grid)
    pos = np.array([r["position"] for r in sc["robots"]], dtype=float)
    ref.sense(states, grid, pos, 2.0)
    ref.recompute_frontier(states)
    paths = W.geodesic_paths(states, grid, pos, walls=W.region_walls(states, grid))
    fidx = np.flatnonzero(states.ravel() == ref.FRONTIER)
    fw = phi.ravel()[fidx] * 0.4 * 0.4
    fown = ref.owners(grid.cx.ravel()[fidx], grid.cy.ravel()[fidx], pos)
    for i in range(len(pos)):
        mine = fown == i
        pts = np.stack([grid.cx.ravel()[fidx[mine]], grid.cy.ravel()[fidx[mine]]], axis=1)
        convex = ref.FrontierObjective(pos[i], pts, fw[mine], 0.5, 2.0)
        walls = W.path_objective(paths, grid, i, pos[i], fidx, fw, 0.5, 2.0)
        np.testing.assert_array_equal(walls.gamma, convex.gamma)
        np.testing.assert_array_equal(walls.base, convex.base)
        assert W.path_heading(walls, 0.0, 0.5, "local") == ref.heading_local(convex, 0.0, 0.5)


def test_apparent_point_lies_along_the_first_segment_at_the_path_length():
    p = np.array([1.0, 1.0])
    pts = W.apparent_points(
        p,
        centres=[[5.0, 5.0], [2.0, 1.0], [9.0, 9.0]],
        lengths=[7.0, 1.0, math.inf],
        waypoints=[[1.0, 4.0], [2.0, 1.0], [math.nan, math.nan]],
        straight=[False, True, False],
    )
    np.testing.assert_array_equal(pts[0], [1.0, 8.0])  # 7 m up the first segment
    np.testing.assert_array_equal(pts[1], [2.0, 1.0])  # straight: the centre itself
    assert np.isnan(pts[2]).all()  # no path


def test_known_only_path_into_a_frontier_cell_bends_at_that_cells_own_corner():
    # column 0 unknown (all frontier), the rest known free; the robot at (3.2, 0.5): its
    # straight line to the centre of frontier cell (0, 3) crosses frontier cell (0, 2), and
    # no grid point is a convex corner of the occluding cells; the shortest path bends at
    # (1, 3), where (0, 2) and the target meet
    states = np.full((5, 5), ref.FREE, dtype=np.uint8)
    states[:, 0] = ref.UNKNOWN
    ref.recompute_frontier(states)
    assert (states[:, 0] == ref.FRONTIER).all()
    grid = W.map_grid(states.shape, (0.0, 0.0), 1.0)
    paths = W.geodesic_paths(states, grid, [[3.2, 0.5]], known_only=True)
    assert len(paths.corners) == 0
    assert paths.lengths[3, 0] == pytest.approx(
        math.hypot(2.2, 2.5) + math.hypot(0.5, 0.5), rel=1e-15
    )
    np.testing.assert_array_equal(paths.waypoints[3, 0], [1.0, 3.0])
    assert not paths.straight[3, 0]
    # (0, 1) is in straight sight, entered through its own right edge
    assert paths.straight[1, 0] and paths.lengths[1, 0] == pytest.approx(
        math.hypot(2.7, 1.0), rel=1e-15
    )
