"""The engine's world with walls against the reference (discoverage.reference.walls),
iteration by iteration, on small obstacle maps.

At every iteration the reference is computed from the engine's state (its belief, positions
and previous headings), and compared:

- sensing: the cells the engine revealed are exactly the reference's line-of-sight reveal
  from the new positions on the previous belief, cell for cell;
- geodesic cells: the engine has a path wherever one exists, and every engine length is a real
  path (>= the exact length) at most 2 % longer (plus the engine's corner offsets of 1e-3 cell
  per bend, up to 4 bends); the owners agree wherever the
  reference's best and second-best lengths differ by more than 2 %;
- the heading: the reference's heading search on the engine's own paths gives the engine's
  heading (sections 6, 7 and 12 read alike), and under the reference's exact path objective
  the engine's heading scores within ``HEADING_LOG_TOL`` of the reference's own heading from
  the same previous heading;
- motion: every position is in a free cell of the truth, and each move's straight segment
  crosses no obstacle of the truth and no unknown cell of the previous belief.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pytest

import discoverage as dc
from discoverage import reference as ref
from discoverage.reference import walls as W

# Length bound of the engine's geodesic search (docs/algorithm.md section 11: measured at most
# 1.06 % longer, held to 2 %), and its corner apex offset: 1e-3 cell per bend along both axes.
LENGTH_RTOL = 0.02
APEX_OFFSET_CELLS = 1e-3 * math.sqrt(2.0)

# The engine's objective is the exact one on straight paths; on bent paths its lengths are
# longer (at most 0.2 % in these runs, asserted <= 2 %) and its first segment points at an
# apex 1e-3 cell off the corner. That offset turns the first segment's direction by up to
# 1e-3 cell / (distance from the robot to the corner): robots slide along walls and stop
# next to corners, a few hundredths of a cell away, where the direction of the nearest (so
# heaviest) cells around the corner turns by ~0.1 rad. Measured on 21 maps, 15 iterations
# each: the engine's heading loses at most 1 % of the exact H (0.0096 in log H, a robot
# 0.02 cell from a corner), typically 1e-4. 2 % is a heading measurably worse than the
# exact maximiser (at theta = 0.5 about 0.1 rad off it), not an apex effect.
HEADING_LOG_TOL = 0.02
# The reference's heading search on the engine's own paths (its owners, lengths and first
# waypoints) is the engine's heading: sections 6, 7 and 12 to the refinement's precision.
HEADING_REPRODUCED = 1e-9


def _ring(a: np.ndarray) -> np.ndarray:
    a[0, :] = a[-1, :] = a[:, 0] = a[:, -1] = ref.OBSTACLE
    return a


def rooms_map() -> np.ndarray:
    """30 x 30 cells: four rooms, a door in each inner wall."""
    a = _ring(np.full((30, 30), ref.FREE, dtype=np.uint8))
    a[15, :] = ref.OBSTACLE
    a[:, 14] = ref.OBSTACLE
    a[15, 5:8] = ref.FREE
    a[15, 21:24] = ref.FREE
    a[4:7, 14] = ref.FREE
    a[22:25, 14] = ref.FREE
    return a


def boxes_map(seed: int, n: int = 40) -> np.ndarray:
    """n x n cells with a dozen random boxes of 1 to 5 cells a side."""
    rng = np.random.default_rng(seed)
    a = _ring(np.full((n, n), ref.FREE, dtype=np.uint8))
    for _ in range(12):
        w, h = rng.integers(1, 6, size=2)
        x, y = rng.integers(2, n - 7, size=2)
        a[y : y + h, x : x + w] = ref.OBSTACLE
    return a


def diagonal_map() -> np.ndarray:
    """24 x 24 cells: a diagonal wall of cells touching at their corners (no gap, section 10),
    open at both ends."""
    a = _ring(np.full((24, 24), ref.FREE, dtype=np.uint8))
    for k in range(4, 19):
        a[k, k] = ref.OBSTACLE
    return a


def pillars_map() -> np.ndarray:
    """60 x 40 cells: a hall with 2 x 2 pillars and a long wall with two gaps."""
    a = _ring(np.full((40, 60), ref.FREE, dtype=np.uint8))
    for y in range(6, 36, 8):
        for x in range(6, 56, 8):
            a[y : y + 2, x : x + 2] = ref.OBSTACLE
    a[20, 3:57] = ref.OBSTACLE
    a[20, 12:14] = ref.FREE
    a[20, 44:47] = ref.FREE
    return a


@dataclass
class Case:
    name: str
    states: np.ndarray | None  # a map's cells, or None: a region with obstacle polygons
    robots: list[tuple[float, float]]  # cells (column, row) + fractions, in cell units
    steps: int
    resolution: float = 0.2
    keys: dict = field(default_factory=dict)
    region: list | None = None  # metres
    obstacles: list | None = None  # metres


CASES = [
    Case("rooms", rooms_map(), [(3.3, 3.6), (5.2, 4.1), (4.4, 7.7), (8.1, 3.2)], 14),
    Case("boxes-1", boxes_map(1), [(20.4, 20.3), (22.5, 21.2), (19.3, 23.6)], 10),
    Case("boxes-2", boxes_map(2, 32), [(3.5, 3.5), (28.2, 28.7)], 12),
    # starts on a cell centre and on a grid point (exact in binary at 0.25 m cells): segments
    # through grid points, the touching rules' cases, in the start's sensing and paths
    Case("diagonal", diagonal_map(), [(8.5, 4.5), (14.0, 20.0)], 12, resolution=0.25),
    Case(
        "rooms-global",
        rooms_map(),
        [(3.3, 3.6), (20.2, 24.1), (9.4, 21.7)],
        10,
        keys={"heading_mode": "global"},
    ),
    Case(
        "pillars",
        pillars_map(),
        [(4.5, 4.5), (10.3, 3.2), (30.2, 10.7), (50.5, 5.5), (52.1, 17.3), (20.2, 16.1)],
        6,
    ),
]
CASES.append(
    Case(
        "region-with-obstacles",
        None,
        [(10.5, 6.5), (25.3, 8.2), (12.4, 20.7)],
        10,
        region=[[0, 0], [7, 0], [8, 3], [6, 6], [1, 5.4]],
        obstacles=[
            [[2.0, 1.6], [3.4, 1.6], [3.4, 2.4], [2.0, 2.4]],
            [[4.6, 2.0], [5.6, 3.1], [4.4, 3.6]],
            [[2.6, 3.6], [3.2, 3.6], [3.2, 4.6], [2.6, 4.6]],
        ],
    )
)


def _named(name: str) -> Case:
    return next(c for c in CASES if c.name == name)


KNOWN_FREE = [
    Case(
        "rooms-known-free",
        rooms_map(),
        [(3.3, 3.6), (9.2, 9.1)],
        10,
        keys={"paths": "known-free"},
    ),
    replace(_named("pillars"), name="pillars-known-free", keys={"paths": "known-free"}),
    replace(_named("boxes-1"), name="boxes-1-known-free", keys={"paths": "known-free"}),
]


def _scenario(case: Case) -> dc.Scenario:
    res = case.resolution
    robots = [
        {"position": [x * res, y * res], "heading": 0.3 * k} for k, (x, y) in enumerate(case.robots)
    ]
    if case.states is None:
        world: dict = {"region": case.region, "obstacles": case.obstacles, "resolution": res}
    else:
        world = {"map": dc.Map.from_array(case.states, res, (0.0, 0.0))}
    return dc.Scenario(
        **world,
        robots=robots,
        vision_radius=6 * res,
        speed=res,
        sigma=1.0,
        max_iterations=case.steps,
        **case.keys,
    )


def _start_cell_free(case: Case) -> None:
    if case.states is None:
        return  # the engine checks a region's starts itself
    for x, y in case.robots:
        assert case.states[int(y), int(x)] == ref.FREE, (case.name, x, y)


def _check_paths(eng: dict, exact: W.GeodesicPaths, grid: ref.Grid, stats: dict) -> np.ndarray:
    """Lengths and owners; returns the cells where the engine has a path."""
    lengths = np.asarray(eng["lengths"])
    owners = np.asarray(eng["owners"])
    has = np.isfinite(lengths)
    # the engine never has a path where there is none, and has one wherever there is one
    assert not np.any(has & ~np.isfinite(exact.lengths))
    missing = ~has & np.isfinite(exact.lengths)
    stats["missing"] = stats.get("missing", 0) + int(missing.sum())
    # every engine length is a real path (never shorter than the exact one); the engine's
    # length is its owner's, compared with that robot's exact length
    own = owners[has]
    mine = exact.robot_lengths[(own, *np.nonzero(has))]
    e = lengths[has]
    assert np.all(e >= mine - 1e-9), float(np.min(e - mine))
    # ... and at most 2 % (plus the apex offsets) longer
    assert np.all(e <= (1 + LENGTH_RTOL) * mine + 4 * APEX_OFFSET_CELLS * grid.resolution), float(
        np.max(e / mine)
    )
    ratio = e[mine > 0] / mine[mine > 0]
    stats["max_length_ratio"] = max(stats.get("max_length_ratio", 1.0), float(ratio.max()))
    # owners agree wherever the exact best and second-best differ by more than 2 %
    clear_cut = exact.second_lengths[has] > (1 + LENGTH_RTOL) * exact.lengths[has]
    np.testing.assert_array_equal(own[clear_cut], exact.owners[has][clear_cut])
    stats["cells"] = stats.get("cells", 0) + int(has.sum())
    stats["owners_differ"] = stats.get("owners_differ", 0) + int((own != exact.owners[has]).sum())
    return has


def _check_sensing(truth, before, after, grid, positions, radius) -> int:
    expected = before.copy()
    W.line_of_sight_sense(truth, expected, grid, positions, radius)
    known = (after == ref.FREE) | (after == ref.OBSTACLE)
    known_ref = (expected == ref.FREE) | (expected == ref.OBSTACLE)
    np.testing.assert_array_equal(known, known_ref)
    np.testing.assert_array_equal(after[known], expected[known])
    was_known = (before == ref.FREE) | (before == ref.OBSTACLE)
    return int((known & ~was_known).sum())


def _check_motion(truth, before, grid, p0, p1) -> None:
    cells = np.floor(W.to_grid_units(grid, p1)).astype(int)
    assert np.all(truth[cells[:, 1], cells[:, 0]] == ref.FREE)
    blocked = (truth != ref.FREE) | (before == ref.UNKNOWN) | (before == ref.FRONTIER)
    moved = np.any(p0 != p1, axis=1)
    clear = W.segments_clear(
        W.to_grid_units(grid, p0[moved]), W.to_grid_units(grid, p1[moved]), blocked
    )
    assert clear.all()


def _apparent_objective(eng: dict, grid, i, p, frontier, weights, sc) -> ref.FrontierObjective:
    """Robot i's objective over the frontier cells the engine gives it, at the engine's own
    apparent points (a straight path's waypoint is the cell centre itself)."""
    mine = np.asarray(eng["owners"]).ravel()[frontier] == i
    cells, w = frontier[mine], weights[mine]
    centres = np.stack([grid.cx.ravel()[cells], grid.cy.ravel()[cells]], axis=1)
    wp = np.asarray(eng["waypoints"]).reshape(-1, 2)[cells]
    lengths = np.asarray(eng["lengths"]).ravel()[cells]
    pts = W.apparent_points(p, centres, lengths, wp, np.all(wp == centres, axis=1))
    keep = np.all(np.isfinite(pts), axis=1)
    return ref.FrontierObjective(p, pts[keep], w[keep], sc.theta, sc.sigma)


def _check_heading(sim, eng, exact, grid, belief, p0, d0, chosen, stats) -> None:
    """The engine's heading: the reference's search on the engine's own paths gives it; and
    under the exact path objective it scores within HEADING_LOG_TOL of the reference's
    heading from the same previous heading. Frontier cells the engine has no path to are out
    of both objectives (they are out of the engine's; with freespace paths there are none)."""
    sc = sim.scenario
    has = np.isfinite(np.asarray(eng["lengths"]))
    fidx = np.flatnonzero((belief == ref.FRONTIER).ravel() & has.ravel())
    weights = np.full(fidx.shape, grid.resolution**2)  # uniform density
    fallback = np.asarray(sim.fallback)
    for i in range(len(p0)):
        if fallback[i]:
            continue
        own = _apparent_objective(eng, grid, i, p0[i], fidx, weights, sc)
        again = W.path_heading(own, d0[i], sc.theta, sc.heading_mode)
        assert abs(float(ref.wrap(again - chosen[i]))) <= HEADING_REPRODUCED, (i, again, chosen[i])
        stats["headings"] = stats.get("headings", 0) + 1
        obj = W.path_objective(exact, grid, i, p0[i], fidx, weights, sc.theta, sc.sigma)
        assert not obj.empty  # a robot with frontier cells of its own does not fall back
        best = W.path_heading(obj, d0[i], sc.theta, sc.heading_mode)
        gap = obj.log_h(best) - obj.log_h(chosen[i])
        stats["max_heading_gap"] = max(stats.get("max_heading_gap", 0.0), gap)
        assert gap <= HEADING_LOG_TOL, (i, chosen[i], best, gap)


def _run_and_compare(case: Case) -> dict:
    """Steps the engine through ``case``, comparing every iteration with the reference."""
    _start_cell_free(case)
    sim = dc.Simulation(_scenario(case))
    if case.region is None:
        grid = W.map_grid(sim.states.shape, sim.origin, sim.resolution)
        walls = None  # a map of its own: every known obstacle is a wall
    else:
        grid = ref.make_grid(ref.normalise_region(case.region), case.resolution)
        assert grid.shape == sim.states.shape and grid.origin == sim.origin
    truth = np.asarray(sim.truth)
    known_only = case.keys.get("paths") == "known-free"
    radius = sim.scenario.vision_radius
    # the start's sensing, on the belief before it: the map's unknown cells (none in these
    # maps) or the region's border known as obstacles, nothing else
    start = np.full(truth.shape, ref.UNKNOWN, dtype=np.uint8)
    if case.region is not None:
        start[~grid.in_q] = ref.OBSTACLE
    stats: dict = {
        "revealed": _check_sensing(truth, start, sim.states, grid, sim.positions, radius)
    }
    for _ in range(case.steps):
        belief = sim.states.copy()
        p0 = sim.positions.copy()
        d0 = sim.headings.copy()
        if case.region is not None:  # the walls inside the region; its border bounds
            walls = W.region_walls(belief, grid)
        exact = W.geodesic_paths(belief, grid, p0, walls=walls, known_only=known_only)
        eng = sim.paths()
        _check_paths(eng, exact, grid, stats)
        if sim.step() is not None:
            break
        p1 = sim.positions.copy()
        _check_heading(sim, eng, exact, grid, belief, p0, d0, sim.headings, stats)
        stats["revealed"] += _check_sensing(truth, belief, sim.states, grid, p1, radius)
        _check_motion(truth, belief, grid, p0, p1)
    return stats


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_engine_matches_the_walls_reference_every_iteration(case: Case) -> None:
    stats = _run_and_compare(case)
    # the comparisons had something to compare
    assert stats["revealed"] > 100 and stats["headings"] > 10 and stats["cells"] > 1000
    assert stats["missing"] == 0


@pytest.mark.parametrize("case", KNOWN_FREE, ids=lambda c: c.name)
def test_engine_with_known_free_paths_matches_the_reference_at_the_frontier_too(
    case: Case,
) -> None:
    """Known-free paths (unknown cells occlude, a frontier cell ends a path): the frontier
    cells' paths as well, which bend at the cell's own corners (convex once the cell is left
    out) and around the blocking cell nearest to them. Before: on the rooms map up to 59 %
    longer than the shortest, 45 cells without a path though one exists; 5.7 % on pillars."""
    stats = _run_and_compare(case)
    assert stats["revealed"] > 50 and stats["headings"] > 10 and stats["cells"] > 1000
    assert stats["missing"] == 0
    assert stats["max_length_ratio"] < 1.002  # measured 1.0005 (rooms), 1.001 (pillars)


def test_engine_on_an_open_map_is_the_convex_reference() -> None:
    """No walls: the walls world's sensing and cells are the convex world's (sections 10 and
    11), for the engine as for the reference, and the engine's run is the convex reference's
    run, iteration by iteration."""
    keys = {"robots": [[1.1, 1.3], [4.7, 2.9], [2.5, 3.1]], "vision_radius": 1.0, "speed": 0.4}
    states = np.full((20, 30), ref.FREE, dtype=np.uint8)
    sim = dc.Simulation(
        dc.Scenario(map=dc.Map.from_array(states, 0.2, (0.0, 0.0)), max_iterations=100, **keys)
    )
    region = [[0, 0], [6, 0], [6, 4], [0, 4]]
    convex = ref.run({"region": region, "resolution": 0.2, "max_iterations": 100, **keys})
    grid = ref.make_grid(ref.normalise_region(region), 0.2)
    truth = np.asarray(sim.truth)
    assert (truth == ref.FREE).all()
    for k in range(convex.iterations):
        p = sim.positions
        np.testing.assert_allclose(p, convex.positions[k], rtol=0, atol=1e-6)
        own = ref.owners(grid.cx.ravel(), grid.cy.ravel(), p).reshape(grid.shape)
        np.testing.assert_array_equal(sim.paths()["owners"], own)
        np.testing.assert_array_equal(W.geodesic_paths(sim.states, grid, p).owners, own)
        before = sim.states
        sim.step()
        disc, los = before.copy(), before.copy()
        assert ref.sense(disc, grid, sim.positions, 1.0) == W.line_of_sight_sense(
            truth, los, grid, sim.positions, 1.0
        )
        np.testing.assert_array_equal(disc, los)
        ref.recompute_frontier(disc)
        np.testing.assert_array_equal(sim.states, disc)
    result = sim.result()
    assert result.end_reason == convex.end_reason == "complete"
    np.testing.assert_array_equal(result.explored_cells, convex.explored_cells)
