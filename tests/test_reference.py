"""Tests of the numpy reference implementation (python/discoverage/reference/, the convex
world of its ``__init__.py``; the walls world is tested in test_reference_walls.py).

The package is loaded from its folder, so these tests run without the compiled extension.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import time
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from conftest import GOLDEN

_FOLDER = Path(__file__).resolve().parents[1] / "python" / "discoverage" / "reference"
_NAME = "discoverage_reference_under_test"
if _NAME in sys.modules:  # test_reference_walls.py loaded it first
    ref = sys.modules[_NAME]
else:
    _spec = importlib.util.spec_from_file_location(
        _NAME, _FOLDER / "__init__.py", submodule_search_locations=[str(_FOLDER)]
    )
    ref = importlib.util.module_from_spec(_spec)
    sys.modules[_NAME] = ref  # registered like a normal import (walls imports from it)
    _spec.loader.exec_module(ref)

PI = math.pi
SQUARE4 = [[0, 0], [4, 0], [4, 4], [0, 4]]


def paper_scenario(**overrides):
    sc = dict(ref.PAPER_FIG7)
    sc.update(overrides)
    return sc


# ------------------------------------------------------------------------------------------
# Region (section 1)
# ------------------------------------------------------------------------------------------


def test_region_clockwise_is_normalised_to_ccw():
    cw = [[0, 0], [0, 4], [4, 4], [4, 0]]
    c = ref.normalise_region(cw)
    area2 = sum(c[k, 0] * c[(k + 1) % 4, 1] - c[(k + 1) % 4, 0] * c[k, 1] for k in range(4))
    assert area2 == pytest.approx(32.0)


@pytest.mark.parametrize(
    "corners, what",
    [
        ([[0, 0], [2, 0], [4, 0], [4, 4], [0, 4]], "collinear"),
        ([[0, 0], [4, 0], [2, 1], [4, 4], [0, 4]], "reflex"),
        ([[0, 0], [1, 0]], "too few"),
        ([[0, 0], [4, 0], [4, 0], [0, 4]], "coincident"),
        ([[0, 0], [4, 0], [float("nan"), 4]], "nan"),
        # pentagram: every turn has the same sign, but it winds twice
        (
            [[math.cos(a), math.sin(a)] for a in (PI / 2 + k * 4 * PI / 5 for k in range(5))],
            "star",
        ),
    ],
)
def test_region_rejects_non_convex_or_degenerate(corners, what):
    with pytest.raises(ValueError):
        ref.normalise_region(corners)


def test_run_rejects_non_convex_region():
    with pytest.raises(ValueError):
        ref.run(
            paper_scenario(region=[[0, 0], [4, 0], [2, 1], [4, 4], [0, 4]]),
            max_iterations=1,
        )


# ------------------------------------------------------------------------------------------
# Grid (section 2)
# ------------------------------------------------------------------------------------------


def _exact_inside(corners, x: Fraction, y: Fraction) -> bool:
    """Exact rational point-in-convex-CCW-polygon (boundary counts as inside)."""
    n = len(corners)
    for k in range(n):
        ax, ay = (Fraction(v) for v in corners[k])
        bx, by = (Fraction(v) for v in corners[(k + 1) % n])
        if (bx - ax) * (y - ay) - (by - ay) * (x - ax) < 0:
            return False
    return True


def test_paper_grid_shape_and_cells_in_region():
    region = ref.normalise_region(ref.PAPER_FIG7["region"])
    g = ref.make_grid(region, 0.4)
    assert g.origin == (0.0, 0.0)
    assert (g.ny, g.nx) == (38, 50)  # ceil(15/0.4) = 38, ceil(20/0.4) = 50
    assert g.cx[0, 0] == pytest.approx(0.2) and g.cy[37, 49] == pytest.approx(15.0)
    # independent count with exact rationals: centre = (2i+1)/5
    corners = [[int(a), int(b)] for a, b in region]
    exact = sum(
        _exact_inside(corners, Fraction(2 * ix + 1, 5), Fraction(2 * iy + 1, 5))
        for iy in range(38)
        for ix in range(50)
    )
    assert int(g.in_q.sum()) == exact == GOLDEN["paper-fig7"]["cells_in_region"]
    r = ref.run(paper_scenario(), max_iterations=0)
    assert (
        r.cells_in_region == GOLDEN["paper-fig7"]["cells_in_region"]
        and r.end_reason == "max_iterations"
    )
    assert (
        int((r.states == ref.OBSTACLE).sum()) == 38 * 50 - GOLDEN["paper-fig7"]["cells_in_region"]
    )


def test_grid_extent_not_padded_by_rounding():
    # 4 / 0.1 = 40.000000000000001 in floats; the -1e-9 keeps it at 40
    g = ref.make_grid(ref.normalise_region(SQUARE4), 0.1)
    assert g.shape == (40, 40) and int(g.in_q.sum()) == 1600


# ------------------------------------------------------------------------------------------
# Sensing (section 3) and frontier (section 2)
# ------------------------------------------------------------------------------------------


def _brute_disc(nx, ny, res, p, r):
    cells = set()
    for iy in range(ny):
        for ix in range(nx):
            # exact: centre offset from p in units of res/2 is an integer in these tests
            u = Fraction(2 * ix + 1) - Fraction(p[0]) * 2 / Fraction(res)
            v = Fraction(2 * iy + 1) - Fraction(p[1]) * 2 / Fraction(res)
            if (u * u + v * v) * Fraction(res) ** 2 / 4 <= Fraction(r) ** 2:
                cells.add((iy, ix))
    return cells


@pytest.mark.parametrize(
    "p, expected",
    [
        # robot at a grid corner: (2a+1)^2 + (2b+1)^2 <= 100, no centre on the circle
        ((4.0, 4.0), 80),
        # robot at a cell centre: a^2 + b^2 <= 25 (Gauss circle N(5) = 81), 12 centres at
        # exactly distance r: only the relative tolerance keeps them (naive d2 <= r*r gives 73)
        ((4.2, 4.2), 81),
    ],
)
def test_sensing_disc_count(p, expected):
    g = ref.make_grid(ref.normalise_region([[0, 0], [8, 0], [8, 8], [0, 8]]), 0.4)
    st = ref.initial_states(g)
    n = ref.sense(st, g, [p], 2.0)
    assert n == expected
    brute = _brute_disc(20, 20, Fraction(2, 5), (Fraction(str(p[0])), Fraction(str(p[1]))), 2)
    assert len(brute) == expected
    assert set(zip(*np.nonzero(st == ref.FREE))) == brute
    # sensing again reveals nothing new
    assert ref.sense(st, g, [p], 2.0) == 0


def _brute_frontier(free, nb):
    ny, nx = free.shape
    offs = (
        [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]
        if nb == 8
        else [(0, 1), (0, -1), (1, 0), (-1, 0)]
    )
    count = 0
    for iy in range(ny):
        for ix in range(nx):
            if free[iy, ix]:
                continue
            if any(
                0 <= iy + dy < ny and 0 <= ix + dx < nx and free[iy + dy, ix + dx]
                for dy, dx in offs
            ):
                count += 1
    return count


def test_frontier_of_single_disc_is_ring_8_vs_4():
    g = ref.make_grid(ref.normalise_region([[0, 0], [8, 0], [8, 8], [0, 8]]), 0.4)
    counts = {}
    for nb in (8, 4):
        st = ref.initial_states(g)
        ref.sense(st, g, [(4.0, 4.0)], 2.0)
        ref.recompute_frontier(st, nb)
        counts[nb] = int((st == ref.FRONTIER).sum())
        assert counts[nb] == _brute_frontier(st == ref.FREE, nb)
        assert int((st == ref.FREE).sum()) == 80
    # disc of 80 cells: its 8-ring has 44 cells, its 4-ring 32 (12 cells at the staircase
    # corners of the digital circle touch it only diagonally)
    assert counts == {8: 44, 4: 32}


def _brute_frontier_cell(free, iy, ix):
    ny, nx = free.shape
    return any(
        0 <= iy + dy < ny and 0 <= ix + dx < nx and free[iy + dy, ix + dx]
        for dy in (-1, 0, 1)
        for dx in (-1, 0, 1)
        if (dy, dx) != (0, 0)
    )


def test_frontier_ignores_obstacles_and_grid_edge():
    # robot near the lower-left corner of the paper region: the disc is cut by the region;
    # FREE and FRONTIER cells are only cells of Q
    region = ref.normalise_region(ref.PAPER_FIG7["region"])
    g = ref.make_grid(region, 0.4)
    st = ref.initial_states(g)
    ref.sense(st, g, [(1.0, 1.0)], 2.0)
    ref.recompute_frontier(st, 8)
    assert not np.any((st == ref.FRONTIER) & ~g.in_q)
    assert not np.any((st == ref.FREE) & ~g.in_q)
    free = st == ref.FREE
    brute = sum(
        1
        for iy in range(g.ny)
        for ix in range(g.nx)
        if g.in_q[iy, ix] and not free[iy, ix] and _brute_frontier_cell(free, iy, ix)
    )
    assert int((st == ref.FRONTIER).sum()) == brute > 0


# ------------------------------------------------------------------------------------------
# Partition (section 4)
# ------------------------------------------------------------------------------------------


def test_voronoi_cells_partition_the_paper_region():
    region = ref.normalise_region(ref.PAPER_FIG7["region"])
    pos = np.array([r["position"] for r in ref.PAPER_FIG7["robots"]], dtype=float)
    area_q, _ = ref.polygon_area_centroid(region)
    areas = []
    for i in range(5):
        cell = ref.voronoi_cell(region, pos, i)
        a, _ = ref.polygon_area_centroid(cell)
        areas.append(a)
        assert a > 0
        assert ref.inside_region(cell, pos[i, 0], pos[i, 1])  # robot in its own (convex) cell
    assert sum(areas) == pytest.approx(area_q, rel=1e-12)
    assert area_q == pytest.approx(
        0.5
        * abs(sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(region, np.roll(region, -1, 0))))
    )


def test_voronoi_two_robots_in_square():
    region = ref.normalise_region(SQUARE4)
    cell = ref.voronoi_cell(region, [(1, 1), (3, 3)], 0)
    a, c = ref.polygon_area_centroid(cell)
    assert a == pytest.approx(8.0)
    np.testing.assert_allclose(c, [4 / 3, 4 / 3], atol=1e-12)


def test_ownership_ties_go_to_the_smaller_position():
    pos = [(0.0, 0.0), (2.0, 0.0), (1.0, 5.0)]
    own = ref.owners([1.0, 1.0, 1.9], [0.0, 4.0, 0.0], pos)
    assert own.tolist() == [0, 2, 1]
    # (1, 0) is as far from (2, 0) as from (0, 0): the smaller x wins, whatever the order.
    assert ref.owners([1.0], [0.0], [(2.0, 0.0), (0.0, 0.0)]).tolist() == [1]
    assert ref.owners([1.0], [0.0], [(0.0, 0.0), (2.0, 0.0)]).tolist() == [0]
    # The same x: the smaller y.
    assert ref.owners([0.0], [1.0], [(0.0, 2.0), (0.0, 0.0)]).tolist() == [1]


# ------------------------------------------------------------------------------------------
# Objective (section 6)
# ------------------------------------------------------------------------------------------


def test_objective_derivative_matches_central_differences():
    rng = np.random.default_rng(7)
    pts = rng.uniform(-3, 3, size=(60, 2))
    w = rng.uniform(0.1, 1.0, size=60)
    p = np.array([0.3, -0.2])
    for theta in (0.5, 1.0, 2.0):
        deltas = np.linspace(-3.0, 3.0, 41)
        eps = 1e-6
        fd = (
            ref.objective(p, deltas + eps, pts, w, theta, 2.0)
            - ref.objective(p, deltas - eps, pts, w, theta, 2.0)
        ) / (2 * eps)
        an = ref.objective_derivative(p, deltas, pts, w, theta, 2.0)
        # skip headings within eps of a point exactly behind (alpha jumps at +-pi)
        gam = np.arctan2(pts[:, 1] - p[1], pts[:, 0] - p[0])
        behind = np.abs(ref.wrap(gam[None, :] - deltas[:, None] + PI)) < 1e-4
        ok = ~behind.any(axis=1)
        assert ok.sum() > 30
        np.testing.assert_allclose(an[ok], fd[ok], rtol=1e-6, atol=1e-8)


def test_log_domain_agrees_with_raw_objective():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-3, 3, size=(40, 2))
    w = rng.uniform(0.0, 1.0, size=40)
    w[:5] = 0.0  # zero-weight cells are left out of the log domain
    obj = ref.FrontierObjective([0.0, 0.0], pts, w, 0.5, 2.0)
    for d in (-2.0, 0.1, 1.7):
        h = ref.objective([0.0, 0.0], [d], pts, w, 0.5, 2.0)[0]
        dh = ref.objective_derivative([0.0, 0.0], [d], pts, w, 0.5, 2.0)[0]
        assert obj.log_h(d) == pytest.approx(math.log(h), rel=1e-12)
        _, m, _e = obj._terms(d)
        assert obj.dscaled(d) * math.exp(m) == pytest.approx(dh, rel=1e-9)


def test_wrap_range():
    assert ref.wrap(PI) == pytest.approx(-PI)
    assert ref.wrap(-PI) == -PI
    assert ref.wrap_heading(-PI) == PI and ref.wrap_heading(PI) == PI
    assert ref.wrap_heading(3 * PI / 2) == pytest.approx(-PI / 2)
    assert ref.heading_step_count(0.5) == 51 and ref.heading_step_count(2.0) == 16


# ------------------------------------------------------------------------------------------
# Heading search (section 7): the Fig. 3 scene
# ------------------------------------------------------------------------------------------


def fig3_frontier(res=0.1):
    region = ref.normalise_region(SQUARE4)
    g = ref.make_grid(region, res)
    phi = ref.density_values(
        {
            "kind": "gaussian_mixture",
            "centres": [[1, 3], [3, 1]],
            "sigma": 1.0,
            "scale": 1.0,
        },
        g,
    )
    st = ref.initial_states(g)
    ref.sense(st, g, [(2.0, 2.0)], 1.0)
    ref.recompute_frontier(st, 8)
    idx = np.flatnonzero(st.reshape(-1) == ref.FRONTIER)
    pts = np.stack([g.cx.reshape(-1)[idx], g.cy.reshape(-1)[idx]], axis=1)
    return pts, phi.reshape(-1)[idx] * res * res


def test_fig3_theta_half_global_finds_both_maxima():
    pts, w = fig3_frontier()
    obj = ref.FrontierObjective([2, 2], pts, w, 0.5, 2.0)
    cands = ref.global_candidates(obj, 0.5)
    xs = sorted(x for _, x, _ in cands)
    assert len(xs) == 2
    np.testing.assert_allclose(xs, [-PI / 4, 3 * PI / 4], atol=1e-6)
    assert abs(cands[0][2] - cands[1][2]) < 1e-9  # equally good (symmetric scene)
    # each is a maximum of the raw objective
    for x in xs:
        h = ref.objective([2, 2], [x - 1e-3, x, x + 1e-3], pts, w, 0.5, 2.0)
        assert h[1] > h[0] and h[1] > h[2]
    # tie rule: closest to the previous heading
    assert ref.heading_global(obj, 0.0, 0.5) == pytest.approx(-PI / 4, abs=1e-6)
    assert ref.heading_global(obj, 2.0, 0.5) == pytest.approx(3 * PI / 4, abs=1e-6)


def test_fig3_theta_half_local_climbs_to_nearer_maximum():
    pts, w = fig3_frontier()
    obj = ref.FrontierObjective([2, 2], pts, w, 0.5, 2.0)
    assert ref.heading_local(obj, 0.0, 0.5) == pytest.approx(-PI / 4, abs=1e-6)
    assert ref.heading_local(obj, 1.5, 0.5) == pytest.approx(3 * PI / 4, abs=1e-6)
    assert ref.heading_local(obj, -2.0, 0.5) == pytest.approx(-PI / 4, abs=1e-6)
    # unwrapped start heading: result wrapped into (-pi, pi]
    assert ref.heading_local(obj, 2.0 + 2 * PI, 0.5) == pytest.approx(3 * PI / 4, abs=1e-6)


def _ring(n, radius=1.0, centre=(2.0, 2.0)):
    # n divisible by 4, points at half-offsets: mirror symmetric about y = x, no point exactly
    # on a diagonal
    ang = (np.arange(n) + 0.5) * 2 * PI / n
    pts = np.stack([centre[0] + radius * np.cos(ang), centre[1] + radius * np.sin(ang)], axis=1)
    d1 = (pts[:, 0] - 1) ** 2 + (pts[:, 1] - 3) ** 2
    d2 = (pts[:, 0] - 3) ** 2 + (pts[:, 1] - 1) ** 2
    return pts, np.exp(-d1 / 2) + np.exp(-d2 / 2)


def test_fig3_theta_half_continuous_ring_gives_paper_maxima():
    pts, w = _ring(400)
    obj = ref.FrontierObjective([2, 2], pts, w, 0.5, 2.0)
    xs = sorted(x for _, x, _ in ref.global_candidates(obj, 0.5))
    np.testing.assert_allclose(xs, [-PI / 4, 3 * PI / 4], atol=1e-6)


def test_fig3_theta_two_continuous_ring_maximum_at_paper_value():
    # The paper: with theta = 2 the maxima are pi/4 and -3pi/4. On a sampled ring pi/4 is the
    # stationary global maximum of H. But exp(-pi^2/8) = 0.29: every frontier point exactly
    # behind the heading (alpha = +-pi, where wrap() jumps) puts a convex kink into H, so the
    # flat top of H carries one local maximum between consecutive kinks, and the bracket
    # refinement lands on one of them: within ~1/n of pi/4, and within 1e-5 of the top in H.
    for n, tol in ((400, 0.012), (4000, 0.0012)):
        pts, w = _ring(n)
        assert abs(ref.objective_derivative([2, 2], [PI / 4], pts, w, 2.0, 2.0)[0]) < 1e-9
        fine = np.linspace(-PI, PI, 20001)
        h_fine = ref.objective([2, 2], fine, pts, w, 2.0, 2.0)
        h_top = ref.objective([2, 2], [PI / 4, -3 * PI / 4], pts, w, 2.0, 2.0)
        assert h_top[0] >= h_fine.max() * (1 - 1e-12) and h_top[1] >= h_fine.max() * (1 - 1e-12)
        obj = ref.FrontierObjective([2, 2], pts, w, 2.0, 2.0)
        xs = sorted(x for _, x, _ in ref.global_candidates(obj, 2.0))
        assert len(xs) == 2
        np.testing.assert_allclose(xs, [-3 * PI / 4, PI / 4], atol=tol)
        h = ref.objective([2, 2], xs, pts, w, 2.0, 2.0)
        np.testing.assert_allclose(h, h_top[::-1], rtol=1e-5)


def test_far_frontier_still_attracts_heading():
    # frontier cells 1400 m away along pi/4, placed symmetrically about that direction: the
    # raw objective underflows to 0, the log domain does not
    pts = np.array([[1000.0 + t, 1000.0 - t] for t in np.linspace(-2, 2, 11)])
    w = np.full(len(pts), 0.16)
    assert np.all(ref.objective([0, 0], np.linspace(-PI, PI, 9), pts, w, 0.5, 2.0) == 0.0)
    obj = ref.FrontierObjective([0, 0], pts, w, 0.5, 2.0)
    expected = PI / 4
    assert ref.heading_local(obj, 0.0, 0.5) == pytest.approx(expected, abs=1e-9)
    assert ref.heading_local(obj, 3.0, 0.5) == pytest.approx(expected, abs=1e-9)
    assert ref.heading_global(obj, 0.0, 0.5) == pytest.approx(expected, abs=1e-9)


def test_far_frontier_in_a_run_decision():
    # a 1004 m corridor explored except its far end: the robot heads for it, not into fallback
    region = ref.normalise_region([[0, 0], [1004, 0], [1004, 4], [0, 4]])
    g = ref.make_grid(region, 1.0)
    st = ref.initial_states(g)
    st[g.in_q] = ref.FREE
    st[:, 1002:] = ref.UNKNOWN
    ref.recompute_frontier(st, 8)
    assert int((st == ref.FRONTIER).sum()) == 4
    phi = ref.density_values(None, g)
    params = ref.Params(resolution=1.0, theta=0.5, sigma=2.0, speed=0.4)
    new_pos, new_head, nfb = ref.decide(
        st, g, phi, region, np.array([[2.0, 2.0]]), np.array([2.0]), params
    )
    assert nfb == 0
    assert new_head[0] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(new_pos[0], [2.4, 2.0], atol=1e-9)


def test_small_theta_still_finds_direction():
    # theta = 0.01: exp(-alpha^2/(2 theta^2)) underflows for |alpha| > 0.39; the sign of the
    # scaled H' is still exact, so the walk from 0 reaches the cell at 1.0 rad
    theta = 0.01
    assert ref.heading_step_count(theta) == 2514
    pts = np.array([[3 * math.cos(1.0), 3 * math.sin(1.0)], [3 * math.cos(1.5), 3 * math.sin(1.5)]])
    w = np.array([0.16, 0.5])
    assert ref.objective([0, 0], [0.0], pts, w, theta, 2.0)[0] == 0.0
    obj = ref.FrontierObjective([0, 0], pts, w, theta, 2.0)
    assert ref.heading_local(obj, 0.0, theta) == pytest.approx(1.0, abs=1e-9)
    assert ref.heading_local(obj, 2.0, theta) == pytest.approx(1.5, abs=1e-9)
    assert ref.heading_global(obj, 0.0, theta) == pytest.approx(1.5, abs=1e-9)  # heavier cell


def test_small_theta_fig3_points_at_a_frontier_cell():
    pts, w = fig3_frontier()
    theta = 0.01
    obj = ref.FrontierObjective([2, 2], pts, w, theta, 2.0)
    gam = np.arctan2(pts[:, 1] - 2, pts[:, 0] - 2)
    for d0 in (0.0, 1.0, -2.5):
        x = ref.heading_local(obj, d0, theta)
        assert np.min(np.abs(ref.wrap(gam - x))) < theta
    x = ref.heading_global(obj, 0.0, theta)
    assert np.min(np.abs(ref.wrap(gam - x))) < theta
    # and it is one of the heaviest directions (near 3pi/4 or -pi/4)
    assert min(abs(ref.wrap(x - 3 * PI / 4)), abs(ref.wrap(x + PI / 4))) < 0.2


# ------------------------------------------------------------------------------------------
# Motion (section 8)
# ------------------------------------------------------------------------------------------


def test_motion_cut_at_region_edge():
    region = ref.normalise_region(SQUARE4)
    pos = np.array([[3.9, 2.0]])
    assert ref.motion_fraction(pos[0], (0.4, 0.0), region, pos, 0) == pytest.approx(0.25)
    assert ref.motion_fraction(pos[0], (-0.4, 0.0), region, pos, 0) == 1.0
    # diagonal toward the corner (3.9, 3.9) -> limited by both edges, the nearer wins
    p = np.array([3.9, 3.8])
    assert ref.motion_fraction(p, (0.4, 0.4), region, p[None], 0) == pytest.approx(0.25)
    # robot radius moves the edge inward
    assert ref.motion_fraction(
        pos[0], (0.4, 0.0), region, pos, 0, robot_radius=0.05
    ) == pytest.approx(0.125)
    # on the edge moving out: 0; already outside (s0 > 0): 0 outward, free inward
    assert ref.motion_fraction((4.0, 2.0), (0.4, 0.0), region, pos, 0) == 0.0
    assert ref.motion_fraction((4.1, 2.0), (0.4, 0.0), region, pos, 0) == 0.0
    assert ref.motion_fraction((4.1, 2.0), (-0.4, 0.0), region, pos, 0) == 1.0


def test_motion_cut_at_bisector():
    region = ref.normalise_region(SQUARE4)
    pos = np.array([[1.0, 2.0], [2.0, 2.0]])
    assert ref.motion_fraction(pos[0], (0.4, 0.0), region, pos, 0) == 1.0
    assert ref.motion_fraction(pos[0], (1.0, 0.0), region, pos, 0) == pytest.approx(0.5)
    assert ref.motion_fraction(
        pos[0], (1.0, 0.0), region, pos, 0, robot_radius=0.1
    ) == pytest.approx(0.4)
    assert ref.motion_fraction(pos[0], (1.0, 0.0), region, pos, 0, stay_in_cell=False) == 1.0
    # robots closer than 2 rho: the robot may only move away
    close = np.array([[1.0, 2.0], [1.1, 2.0]])
    assert ref.motion_fraction(close[0], (0.4, 0.0), region, close, 0, robot_radius=0.1) == 0.0
    assert ref.motion_fraction(close[0], (-0.4, 0.0), region, close, 0, robot_radius=0.1) == 1.0


def _fallback_setup(density):
    region = ref.normalise_region(SQUARE4)
    g = ref.make_grid(region, 0.4)
    st = ref.initial_states(g)
    st[g.in_q] = ref.FREE
    st[9, 9] = ref.UNKNOWN  # one unknown cell in the top-right corner, owned by robot 1
    ref.recompute_frontier(st, 8)
    phi = ref.density_values(density, g)
    return region, g, st, phi


def test_fallback_target_is_weighted_centroid_of_owned_cells():
    density = {
        "kind": "gaussian_mixture",
        "centres": [[0.5, 3.0]],
        "sigma": 1.0,
        "scale": 2.0,
    }
    region, g, st, phi = _fallback_setup(density)
    pos = np.array([[1.0, 1.0], [3.0, 3.0]])
    # brute force: cells of Q nearer to robot 0 (ties to robot 0), phi-weighted
    sw = sx = sy = 0.0
    for iy in range(g.ny):
        for ix in range(g.nx):
            cx, cy = (ix + 0.5) * 0.4, (iy + 0.5) * 0.4
            if (cx - 1) ** 2 + (cy - 1) ** 2 <= (cx - 3) ** 2 + (cy - 3) ** 2:
                f = 2.0 * math.exp(-((cx - 0.5) ** 2 + (cy - 3.0) ** 2) / 2.0)
                sw += f
                sx += f * cx
                sy += f * cy
    expected = np.array([sx / sw, sy / sw])
    c = ref.fallback_target(0, pos, g, phi, region)
    np.testing.assert_allclose(c, expected, rtol=1e-12)
    params = ref.Params(speed=0.4)
    new_pos, new_head, nfb = ref.decide(st, g, phi, region, pos, np.array([0.0, 0.0]), params)
    assert nfb == 1  # robot 0 has no frontier cell; robot 1 owns the corner frontier
    u = expected - pos[0]
    step = u / np.linalg.norm(u) * 0.4 if np.linalg.norm(u) > 0.4 else u
    np.testing.assert_allclose(new_pos[0], pos[0] + step, atol=1e-12)
    assert new_head[0] == pytest.approx(math.atan2(u[1], u[0]))
    assert new_head[1] == pytest.approx(PI / 4, abs=0.1)  # robot 1 heads for the corner


def test_fallback_zero_density_uses_area_centroid_of_voronoi_cell():
    region, g, st, phi = _fallback_setup({"kind": "grid", "values": np.zeros((10, 10))})
    pos = np.array([[1.0, 1.0], [3.0, 3.0]])
    c = ref.fallback_target(0, pos, g, phi, region)
    np.testing.assert_allclose(c, [4 / 3, 4 / 3], atol=1e-12)
    # zero density everywhere: no frontier cell has w > 0, both robots fall back
    new_pos, new_head, nfb = ref.decide(st, g, phi, region, pos, np.array([0.5, 0.5]), ref.Params())
    assert nfb == 2
    # target 0.471 m away: the step is scaled to v = 0.4 along the diagonal
    d = 0.4 / math.sqrt(2)
    np.testing.assert_allclose(new_pos[0], [1 + d, 1 + d], atol=1e-12)
    np.testing.assert_allclose(new_pos[1], [3 - d, 3 - d], atol=1e-12)
    assert new_head.tolist() == pytest.approx([PI / 4, -3 * PI / 4])


# ------------------------------------------------------------------------------------------
# The run (section 9)
# ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fig7():
    t0 = time.perf_counter()
    r = ref.run(paper_scenario())
    return r, time.perf_counter() - t0


def test_paper_fig7_runs_to_completion(fig7):
    r, seconds = fig7
    frac = r.explored_cells / r.cells_in_region
    k98 = int(np.argmax(frac >= 0.98))
    print(
        f"\npaper-fig7 reference: {r.end_reason} after {len(r.newly_explored)} iterations, "
        f"98% at iteration {k98}, mean newly explored over the first 20 iterations "
        f"{r.newly_explored[:20].mean():.2f}, S(0) = {r.explored_cells[0]} cells, {seconds:.2f} s"
    )
    assert r.end_reason == "complete"
    K = len(r.newly_explored)
    assert 10 < K < 1000
    assert r.positions.shape == (K + 1, 5, 2) and r.headings.shape == (K + 1, 5)
    assert r.explored_cells.shape == (K + 1,) and r.frontier_cells.shape == (K + 1,)
    assert r.fallback.shape == (K,)
    assert np.all(np.diff(r.explored_cells) >= 0)
    assert np.array_equal(np.diff(r.explored_cells), r.newly_explored)
    assert r.explored_cells[-1] == r.cells_in_region == GOLDEN["paper-fig7"]["cells_in_region"]
    assert r.frontier_cells[-1] == 0
    assert not np.any((r.states == ref.UNKNOWN) | (r.states == ref.FRONTIER))
    np.testing.assert_array_equal(r.positions[0], [[8, 7], [9, 6], [10, 9], [10, 10], [11, 9]])
    # time-optimal rate 2 N v r / A = 50 bounds the first iterations
    assert np.all(r.newly_explored[:20] <= 50)


def test_paper_fig7_motion_invariants(fig7):
    r, _ = fig7
    region = ref.normalise_region(ref.PAPER_FIG7["region"])
    for k in range(len(r.newly_explored)):
        p, q = r.positions[k], r.positions[k + 1]
        steps = np.linalg.norm(q - p, axis=1)
        assert np.all(steps <= 0.4 + 1e-12)
        assert np.all(ref.inside_region(region, q[:, 0], q[:, 1]))
        for i in range(5):
            for j in range(5):
                if i != j:  # stays in its Voronoi cell of iteration k
                    m = (p[i] + p[j]) / 2
                    assert np.dot(q[i] - m, p[j] - p[i]) <= 1e-9
    assert np.all(np.abs(r.headings[1:]) <= PI)


def test_paper_fig7_deterministic_and_reproducible():
    a = ref.run(paper_scenario(), max_iterations=15)
    b = ref.run(paper_scenario(), max_iterations=15)
    assert a.end_reason == "max_iterations" and len(a.newly_explored) == 15
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.newly_explored, b.newly_explored)


def test_global_mode_completes_paper_scene():
    r = ref.run(paper_scenario(heading_mode="global"))
    assert r.end_reason == "complete"
    assert np.all(np.diff(r.explored_cells) >= 0)


def test_stalled_when_robots_cannot_move():
    r = ref.run(paper_scenario(speed=0.0, stall_iterations=5), max_iterations=50)
    assert r.end_reason == "stalled"
    assert len(r.newly_explored) == 5 and r.newly_explored.sum() == 0
    np.testing.assert_array_equal(r.positions[-1], r.positions[0])


def test_defaults_and_robot_forms():
    sc = {"region": SQUARE4, "robots": [{"position": [2.0, 2.0]}], "resolution": 0.4}
    r = ref.run(sc, max_iterations=3)
    assert r.headings[0].tolist() == [0.0]
    assert r.explored_cells[0] == 80  # robot at a grid corner, r = 2 (fully inside [0,4]^2)
    assert len(r.newly_explored) <= 3
