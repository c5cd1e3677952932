"""Plain numpy reference implementation of DisCoverage: the test oracle for the Rust engine.

This package follows ``docs/algorithm.md`` to the letter, section by section; every function
names the section it implements. It is deliberately simple: the frontier is recomputed from
scratch each iteration, Voronoi cells are clipped against all N-1 bisectors, ownership is a
brute-force argmin over all robots. This module is the paper's world (a convex region,
sections 1-9); :mod:`discoverage.reference.walls` is the world with walls (line-of-sight
sensing, exact geodesic cells, the objective on paths: sections 10-12). The package is
standalone (numpy and the standard library only), so it can be loaded from its folder without
the compiled extension::

    spec = importlib.util.spec_from_file_location(
        "reference", folder / "__init__.py", submodule_search_locations=[str(folder)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules["reference"] = module  # the relative import of ``walls`` needs it
    spec.loader.exec_module(module)

Entry point: :func:`run` (a scenario mapping in the package's dict form ->
:class:`ReferenceResult`).
"""

# No ``from __future__ import annotations`` here (FA100): it turns the dataclass annotations into
# strings, and ``@dataclass`` then needs the module in ``sys.modules`` (Python < 3.12), which would
# break loading this file via ``spec_from_file_location`` without registering it. Annotations use
# ``Optional``/``Union`` instead so they evaluate on Python 3.9.

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Optional, Union, cast, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "EPS_INSIDE",
    "EPS_SENSE",
    "FREE",
    "FRONTIER",
    "OBSTACLE",
    "PAPER_FIG7",
    "TAU",
    "UNKNOWN",
    "FrontierObjective",
    "GeodesicPaths",
    "Grid",
    "Params",
    "ReferenceResult",
    "clip_half_plane",
    "decide",
    "density_values",
    "fallback_target",
    "geodesic_paths",
    "global_candidates",
    "heading_global",
    "heading_local",
    "heading_step_count",
    "initial_states",
    "inside_region",
    "line_of_sight_sense",
    "make_grid",
    "map_grid",
    "motion_fraction",
    "normalise_region",
    "objective",
    "objective_derivative",
    "owners",
    "parse_scenario",
    "path_objective",
    "polygon_area_centroid",
    "recompute_frontier",
    "refine_bracket",
    "region_walls",
    "run",
    "sense",
    "voronoi_cell",
    "walls",
    "wrap",
    "wrap_heading",
]

# --------------------------------------------------------------------------------------------
# Constants (algorithm.md "Constants", section 2 states)
# --------------------------------------------------------------------------------------------

EPS_INSIDE = 1e-9
EPS_SENSE = 1e-9
TAU = 2.0 * math.pi

UNKNOWN = 0
FREE = 1
OBSTACLE = 2
FRONTIER = 3

FloatArray = NDArray[np.float64]
"""A float64 array (annotations only)."""
BoolArray = NDArray[np.bool_]
StateArray = NDArray[np.uint8]
IndexArray = NDArray[np.intp]


# --------------------------------------------------------------------------------------------
# Angles (section 6 wrap, section 7 result wrap)
# --------------------------------------------------------------------------------------------


@overload
def wrap(x: float) -> float: ...
@overload
def wrap(x: FloatArray) -> FloatArray: ...


def wrap(x: Union[float, FloatArray]) -> Union[float, FloatArray]:
    """``wrap(x) = x - TAU * floor((x + pi) / TAU)``, into [-pi, pi) (section 6, eq. 3)."""
    return x - TAU * np.floor((x + math.pi) / TAU)


def wrap_heading(x: float) -> float:
    """Wrap a heading search result to (-pi, pi]: ``wrap``, and -pi becomes pi (section 7)."""
    w = float(wrap(float(x)))
    if w == -math.pi:
        w = math.pi
    return w


# --------------------------------------------------------------------------------------------
# 1. Region
# --------------------------------------------------------------------------------------------


@overload
def _cross(ux: float, uy: float, wx: float, wy: float) -> float: ...
@overload
def _cross(ux: float, uy: float, wx: FloatArray, wy: FloatArray) -> FloatArray: ...


def _cross(ux: Any, uy: Any, wx: Any, wy: Any) -> Any:
    return ux * wy - uy * wx


def normalise_region(corners: ArrayLike) -> FloatArray:
    """Validate the corner list and return it counter-clockwise, shape (n, 2) (section 1).

    Raises ``ValueError`` for fewer than 3 corners, non-finite values, coincident consecutive
    corners (closer than 1e-9), a turn that is not strictly convex
    (``cross <= 1e-12 * scale**2``, scale = bounding-box diagonal), or total turning not 2 pi.
    """
    c = np.asarray(corners, dtype=float)
    if c.ndim != 2 or c.shape[1] != 2:
        raise ValueError("region: expected a list of [x, y] corners")
    n = c.shape[0]
    if n < 3:
        raise ValueError("region: at least 3 corners are required")
    if not np.all(np.isfinite(c)):
        raise ValueError("region: corners must be finite")
    # signed shoelace area; reverse when clockwise
    area2 = 0.0
    for k in range(n):
        a, b = c[k], c[(k + 1) % n]
        area2 += a[0] * b[1] - b[0] * a[1]
    if area2 < 0:
        c = c[::-1].copy()
    for k in range(n):
        a, b = c[k], c[(k + 1) % n]
        if math.hypot(b[0] - a[0], b[1] - a[1]) < 1e-9:
            raise ValueError(f"region: corners {k} and {(k + 1) % n} coincide")
    ext = c.max(axis=0) - c.min(axis=0)
    scale2 = float(ext[0] * ext[0] + ext[1] * ext[1])
    turning = 0.0
    for k in range(n):
        p0, p1, p2 = c[k], c[(k + 1) % n], c[(k + 2) % n]
        ux, uy = p1[0] - p0[0], p1[1] - p0[1]
        wx, wy = p2[0] - p1[0], p2[1] - p1[1]
        cr = _cross(ux, uy, wx, wy)
        if not cr > 1e-12 * scale2:
            raise ValueError(
                f"region: corner {(k + 1) % n} is not strictly convex "
                "(collinear, reflex or self-intersecting corners)"
            )
        turning += math.atan2(cr, ux * wx + uy * wy)
    if abs(turning - TAU) > 1e-6:
        raise ValueError("region: the corner list winds more than once (self-intersecting)")
    return c


def inside_region(region: FloatArray, qx: ArrayLike, qy: ArrayLike) -> BoolArray:
    """Point-in-Q test (section 1): inside all edge half-planes
    ``cross(b - a, q - a) >= -EPS_INSIDE * |b - a|``. ``region`` must be CCW."""
    qx = np.asarray(qx, dtype=float)
    qy = np.asarray(qy, dtype=float)
    inside = np.ones(np.broadcast(qx, qy).shape, dtype=bool)
    n = region.shape[0]
    for k in range(n):
        ax, ay = region[k]
        bx, by = region[(k + 1) % n]
        ex, ey = bx - ax, by - ay
        length = math.sqrt(ex * ex + ey * ey)
        cr = _cross(ex, ey, qx - ax, qy - ay)
        inside &= cr >= -EPS_INSIDE * length
    return inside


# --------------------------------------------------------------------------------------------
# 2. Grid
# --------------------------------------------------------------------------------------------


@dataclass
class Grid:
    """The map grid (section 2). Arrays have shape (ny, nx), row = y."""

    origin: tuple[float, float]
    resolution: float
    nx: int
    ny: int
    cx: FloatArray  # (ny, nx) cell centre x
    cy: FloatArray  # (ny, nx) cell centre y
    in_q: BoolArray  # (ny, nx) bool, centre inside Q

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nx)


def make_grid(region: FloatArray, resolution: float) -> Grid:
    """Grid over the bounding box of Q (section 2): ``origin = (min x, min y)``,
    ``nx = ceil((max x - min x) / res - 1e-9)`` (at least 1), likewise ny; centres
    ``origin + (i + 0.5) * res``; a cell is in Q when its centre is inside Q."""
    res = float(resolution)
    ox = float(region[:, 0].min())
    oy = float(region[:, 1].min())
    nx = max(1, math.ceil((float(region[:, 0].max()) - ox) / res - 1e-9))
    ny = max(1, math.ceil((float(region[:, 1].max()) - oy) / res - 1e-9))
    ix = np.arange(nx, dtype=float)
    iy = np.arange(ny, dtype=float)
    cx_row = ox + (ix + 0.5) * res
    cy_col = oy + (iy + 0.5) * res
    cx = np.broadcast_to(cx_row[None, :], (ny, nx)).copy()
    cy = np.broadcast_to(cy_col[:, None], (ny, nx)).copy()
    in_q = inside_region(region, cx, cy)
    return Grid((ox, oy), res, nx, ny, cx, cy, in_q)


def initial_states(grid: Grid) -> StateArray:
    """All cells of Q UNKNOWN, all others OBSTACLE (section 2)."""
    return np.where(grid.in_q, UNKNOWN, OBSTACLE).astype(np.uint8)


# --------------------------------------------------------------------------------------------
# 5. Density
# --------------------------------------------------------------------------------------------


def density_values(density: Optional[Mapping[str, Any]], grid: Grid) -> FloatArray:
    """phi at every cell centre, shape (ny, nx) (section 5)."""
    if density is None:
        density = {"kind": "uniform"}
    kind = density.get("kind", "uniform")
    if kind == "uniform":
        return np.ones(grid.shape)
    if kind == "gaussian_mixture":
        centres = np.asarray(density["centres"], dtype=float).reshape(-1, 2)
        s = float(density.get("sigma", 3.0))
        a = float(density.get("scale", 3.0))
        if not s > 0:
            raise ValueError("density.sigma must be > 0")
        acc = np.zeros(grid.shape)
        for cjx, cjy in centres:
            ddx = grid.cx - cjx
            ddy = grid.cy - cjy
            acc = acc + np.exp(-(ddx * ddx + ddy * ddy) / (2.0 * s * s))
        return a * acc
    if kind == "grid":
        values = np.asarray(density["values"], dtype=float)
        if values.shape != grid.shape:
            raise ValueError(f"density.values must have shape {grid.shape}, got {values.shape}")
        if not np.all(np.isfinite(values)) or np.any(values < 0):
            raise ValueError("density.values must be finite and >= 0")
        return values.copy()
    raise ValueError(f"density.kind: unknown kind {kind!r}")


# --------------------------------------------------------------------------------------------
# 3. Sensing, 2. Frontier
# --------------------------------------------------------------------------------------------


def sense(states: StateArray, grid: Grid, positions: ArrayLike, radius: float) -> int:
    """Reveal, in place, every cell of Q within ``radius`` of any robot (section 3):
    ``dx*dx + dy*dy <= r*r*(1 + EPS_SENSE)`` with ``dx = cx - px``. Returns the number of cells
    that turned FREE. Does not update the frontier (call :func:`recompute_frontier`)."""
    limit = radius * radius * (1.0 + EPS_SENSE)
    seen = np.zeros(grid.shape, dtype=bool)
    for px, py in np.asarray(positions, dtype=float).reshape(-1, 2):
        dx = grid.cx - px
        dy = grid.cy - py
        seen |= (dx * dx + dy * dy) <= limit
    seen &= grid.in_q
    newly = seen & (states != FREE)
    states[newly] = FREE
    return int(newly.sum())


def recompute_frontier(states: StateArray, neighbourhood: int = 8) -> StateArray:
    """Frontier from scratch (section 2), in place and returned: an unknown cell of Q
    (UNKNOWN or FRONTIER) is FRONTIER iff one of its neighbours (8: the surrounding cells, 4:
    left/right/below/above; none outside the grid) is FREE, else UNKNOWN."""
    if neighbourhood not in (4, 8):
        raise ValueError("neighbourhood must be 4 or 8")
    free = states == FREE
    ny, nx = free.shape
    padded = np.zeros((ny + 2, nx + 2), dtype=bool)
    padded[1:-1, 1:-1] = free
    if neighbourhood == 8:
        shifts = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]
    else:
        shifts = [(0, -1), (0, 1), (-1, 0), (1, 0)]
    near_free = np.zeros_like(free)
    for dy, dx in shifts:
        near_free |= padded[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx]
    unknown = (states == UNKNOWN) | (states == FRONTIER)
    states[unknown] = UNKNOWN
    states[unknown & near_free] = FRONTIER
    return states


# --------------------------------------------------------------------------------------------
# 4. Partition
# --------------------------------------------------------------------------------------------


def clip_half_plane(poly: FloatArray, f: Callable[[FloatArray], float]) -> FloatArray:
    """Sutherland-Hodgman: keep the part of convex polygon ``poly`` (k, 2) where ``f(q) <= 0``
    (f affine). Returns the clipped polygon (possibly with < 3 vertices = empty)."""
    out: list[FloatArray] = []
    k = len(poly)
    for idx in range(k):
        a = poly[idx]
        b = poly[(idx + 1) % k]
        fa = f(a)
        fb = f(b)
        if fa <= 0:
            out.append(a)
        if (fa <= 0) != (fb <= 0):
            t = fa / (fa - fb)
            out.append(a + (b - a) * t)
    return np.array(out, dtype=float).reshape(-1, 2)


def voronoi_cell(region: ArrayLike, positions: ArrayLike, i: int) -> FloatArray:
    """V_i (section 4): Q (CCW) clipped by ``(q - m_ij) . (p_j - p_i) <= 0`` for every j != i,
    ``m_ij = (p_i + p_j) / 2``. Returns a CCW polygon (k, 2); k < 3 means empty.
    A robot coincident with p_i gives the degenerate half-plane ``0 <= 0``: no cut."""
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    pi = pos[i]
    poly = np.asarray(region, dtype=float)
    for j in range(len(pos)):
        if j == i:
            continue
        pj = pos[j]
        m = (pi + pj) / 2.0
        d = pj - pi

        def f(q: FloatArray, m: FloatArray = m, d: FloatArray = d) -> float:
            return cast(float, (q[0] - m[0]) * d[0] + (q[1] - m[1]) * d[1])

        poly = clip_half_plane(poly, f)
        if len(poly) < 3:
            return np.zeros((0, 2))
    return poly


def polygon_area_centroid(poly: ArrayLike) -> tuple[float, Optional[FloatArray]]:
    """Signed area and area centroid of a simple polygon (shoelace). Returns (area, None)
    when the polygon has < 3 vertices or zero area (treated as empty, section 8)."""
    poly = np.asarray(poly, dtype=float).reshape(-1, 2)
    if len(poly) < 3:
        return 0.0, None
    a2 = 0.0
    sx = 0.0
    sy = 0.0
    k = len(poly)
    for idx in range(k):
        x0, y0 = poly[idx]
        x1, y1 = poly[(idx + 1) % k]
        cr = x0 * y1 - x1 * y0
        a2 += cr
        sx += (x0 + x1) * cr
        sy += (y0 + y1) * cr
    if a2 == 0.0:
        return 0.0, None
    return a2 / 2.0, np.array([sx / (3.0 * a2), sy / (3.0 * a2)])


def argmin_by_position(values: FloatArray, positions: ArrayLike) -> IndexArray:
    """The robot of the smallest value in each column of ``values`` (robots along axis 0),
    ties to the robot with the smaller position, x then y (section 4): np.argmin returns the
    first minimum, so it runs over the robots sorted by position."""
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    order = np.lexsort((pos[:, 1], pos[:, 0]))
    return cast(IndexArray, order[np.argmin(np.asarray(values)[order], axis=0)])


def owners(qx: ArrayLike, qy: ArrayLike, positions: ArrayLike) -> IndexArray:
    """Owner of each point (section 4): argmin over robots of ``dx*dx + dy*dy``, ties to the
    smaller position (:func:`argmin_by_position`)."""
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    qx = np.asarray(qx, dtype=float).reshape(-1)
    qy = np.asarray(qy, dtype=float).reshape(-1)
    dx = qx[None, :] - pos[:, 0, None]
    dy = qy[None, :] - pos[:, 1, None]
    return argmin_by_position(dx * dx + dy * dy, pos)


# --------------------------------------------------------------------------------------------
# 6. Objective
# --------------------------------------------------------------------------------------------


def _geometry(position: ArrayLike, points: ArrayLike) -> tuple[FloatArray, FloatArray]:
    p = np.asarray(position, dtype=float)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    dx = pts[:, 0] - p[0]
    dy = pts[:, 1] - p[1]
    return np.arctan2(dy, dx), dx * dx + dy * dy


def objective(
    position: ArrayLike,
    headings: ArrayLike,
    points: ArrayLike,
    weights: ArrayLike,
    theta: float,
    sigma: float,
) -> FloatArray:
    """Raw ``H(delta) = sum_q w_q exp(-d2_q/(2 sigma^2)) exp(-alpha_q^2/(2 theta^2))`` for each
    heading (section 6, eq. 4-5; no log scaling: underflows for far frontiers)."""
    gamma, d2 = _geometry(position, points)
    w = np.asarray(weights, dtype=float).reshape(-1)
    deltas = np.atleast_1d(np.asarray(headings, dtype=float))
    alpha = wrap(gamma[None, :] - deltas[:, None])
    f = w * np.exp(-d2 / (2.0 * sigma * sigma)) * np.exp(-(alpha * alpha) / (2.0 * theta * theta))
    return cast(FloatArray, f.sum(axis=1))


def objective_derivative(
    position: ArrayLike,
    headings: ArrayLike,
    points: ArrayLike,
    weights: ArrayLike,
    theta: float,
    sigma: float,
) -> FloatArray:
    """Raw ``H'(delta) = sum_q w_q exp(-d2/(2 sigma^2)) exp(-alpha^2/(2 theta^2)) alpha/theta^2``
    for each heading (section 6, eq. 7 with d alpha / d delta = -1)."""
    gamma, d2 = _geometry(position, points)
    w = np.asarray(weights, dtype=float).reshape(-1)
    deltas = np.atleast_1d(np.asarray(headings, dtype=float))
    alpha = wrap(gamma[None, :] - deltas[:, None])
    f = w * np.exp(-d2 / (2.0 * sigma * sigma)) * np.exp(-(alpha * alpha) / (2.0 * theta * theta))
    return cast(FloatArray, (f * alpha / (theta * theta)).sum(axis=1))


class FrontierObjective:
    """Log-domain evaluation of one robot's objective (section 6, "Numerics").

    ``t_q(delta) = ln w_q - d2_q/(2 sigma^2) - alpha_q^2/(2 theta^2)`` over the cells with
    ``w_q > 0``; per evaluation ``m = max t_q``, ``Hs = sum exp(t_q - m)``,
    ``Hs' = sum exp(t_q - m) alpha_q/theta^2``,
    ``Hs'' = sum exp(t_q - m)(alpha^2/theta^4 - 1/theta^2)``,
    ``log H = m + ln Hs``.
    """

    def __init__(
        self,
        position: ArrayLike,
        points: ArrayLike,
        weights: ArrayLike,
        theta: float,
        sigma: float,
    ) -> None:
        w = np.asarray(weights, dtype=float).reshape(-1)
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        keep = w > 0
        self.gamma, self.d2 = _geometry(position, pts[keep])
        self.base: FloatArray = np.log(w[keep]) - self.d2 / (2.0 * sigma * sigma)
        self.theta = float(theta)
        self.theta2 = self.theta * self.theta
        self.evaluations = 0

    @property
    def empty(self) -> bool:
        return self.base.size == 0

    def _terms(self, delta: float) -> tuple[FloatArray, float, FloatArray]:
        self.evaluations += 1
        alpha = wrap(self.gamma - delta)
        t = self.base - (alpha * alpha) / (2.0 * self.theta2)
        m = float(t.max())
        e = np.exp(t - m)
        return alpha, m, e

    def dscaled(self, delta: float) -> float:
        """``Hs'(delta)``: H' scaled by exp(-m) (its sign is the sign of H')."""
        alpha, _, e = self._terms(delta)
        return float(np.sum(e * alpha / self.theta2))

    def d_and_dd(self, delta: float) -> tuple[float, float]:
        """``(Hs'(delta), Hs''(delta))`` with the same scaling."""
        alpha, _, e = self._terms(delta)
        g = float(np.sum(e * alpha / self.theta2))
        gg = float(np.sum(e * (alpha * alpha / (self.theta2 * self.theta2) - 1.0 / self.theta2)))
        return g, gg

    def log_h(self, delta: float) -> float:
        """``log H(delta) = m + ln Hs``."""
        _, m, e = self._terms(delta)
        return m + math.log(float(np.sum(e)))


# --------------------------------------------------------------------------------------------
# 7. Heading search
# --------------------------------------------------------------------------------------------


def heading_step_count(theta: float) -> int:
    """``M = max(16, ceil(TAU / (theta / 4)))``; the step is ``h = TAU / M`` (section 7)."""
    return max(16, math.ceil(TAU / (theta / 4.0)))


def newton_point(obj: FrontierObjective, x: float) -> Optional[float]:
    """``x - H'(x)/H''(x)`` where ``H''(x) < 0``, else None (section 7)."""
    g, gg = obj.d_and_dd(x)
    return x - g / gg if gg < 0 else None


def refine_bracket(
    obj: FrontierObjective, lo: float, hi: float, start: Optional[float] = None
) -> float:
    """Safeguarded Newton on H' inside ``[lo, hi]`` with ``H'(lo) > 0 >= H'(hi)`` (section 7),
    from ``start`` (default: the midpoint). Stops when the bracket is narrower than 1e-12 or
    the Newton step is below 1e-9. Returns the unwrapped maximiser."""
    x = (lo + hi) / 2.0 if start is None else start
    for _ in range(100):
        g, gg = obj.d_and_dd(x)
        if g > 0:
            lo = x
        else:
            hi = x
        if hi - lo <= 1e-12:
            return (lo + hi) / 2.0
        if gg < 0:
            xn = x - g / gg
            # Converged, possibly on a bracket end (a step that rounds to 0 lands on x).
            if lo <= xn <= hi and abs(xn - x) <= 1e-9:
                return xn
            if lo < xn < hi:
                x = xn
                continue
        x = (lo + hi) / 2.0
    return (lo + hi) / 2.0


def newton_start(obj: FrontierObjective, lo: float, hi: float, near: float, far: float) -> float:
    """Where the local search starts refining ``[lo, hi]``: the Newton point of the bracket
    end ``near`` the previous heading if it lies strictly inside, else that of ``far``, else
    the midpoint (section 7)."""
    for x in (near, far):
        xn = newton_point(obj, x)
        if xn is not None and lo < xn < hi:
            return xn
    return (lo + hi) / 2.0


def heading_local(obj: FrontierObjective, d0: float, theta: float) -> float:
    """Local mode (section 7, the paper's direct method): walk from ``d0`` in steps of h
    (up if ``H'(d0) >= 0``, else down; at most M steps, angles unwrapped) to the first sign
    change, refine, wrap to (-pi, pi]. No sign change: the heading stays ``d0`` (wrapped)."""
    M = heading_step_count(theta)
    h = TAU / M
    g0 = obj.dscaled(d0)
    if g0 >= 0:
        prev = d0
        for m in range(1, M + 1):
            xm = d0 + m * h
            if obj.dscaled(xm) <= 0:
                start = newton_start(obj, prev, xm, prev, xm)
                return wrap_heading(refine_bracket(obj, prev, xm, start))
            prev = xm
    else:
        prev = d0
        for m in range(1, M + 1):
            xm = d0 - m * h
            if obj.dscaled(xm) > 0:
                start = newton_start(obj, xm, prev, prev, xm)
                return wrap_heading(refine_bracket(obj, xm, prev, start))
            prev = xm
    return wrap_heading(d0)


def heading_global(obj: FrontierObjective, d0: float, theta: float) -> float:
    """Global mode (section 7): samples ``s_j = -pi + j h``, j = 0..M-1; every j with
    ``H'(s_j) > 0`` and ``H'(s_{j+1}) <= 0`` (cyclic: ``s_M = s_0 + TAU``, sign taken from
    ``H'(s_0)``) is refined; largest log H wins; candidates within 1e-9 in log H are tied and
    resolved by the smallest ``|wrap(x - d0)|``, then the smallest j. No bracket: ``d0``
    (wrapped)."""
    cands = global_candidates(obj, theta)
    if not cands:
        return wrap_heading(d0)
    best = max(lh for _, _, lh in cands)
    tied = [(j, x, lh) for j, x, lh in cands if lh >= best - 1e-9]
    # min over (distance to d0, j): the first in j order among equal distances
    _j, x, _ = min(tied, key=lambda c: (abs(float(wrap(c[1] - d0))), c[0]))
    return x


def global_candidates(obj: FrontierObjective, theta: float) -> list[tuple[int, float, float]]:
    """All local maxima found by the global sample scan: (j, wrapped heading, log H)."""
    M = heading_step_count(theta)
    h = TAU / M
    s = [-math.pi + j * h for j in range(M)]
    g = [obj.dscaled(sj) for sj in s]
    cands: list[tuple[int, float, float]] = []
    for j in range(M):
        jn = (j + 1) % M
        hi = s[j + 1] if j + 1 < M else s[0] + TAU
        if g[j] > 0 and g[jn] <= 0:
            x = wrap_heading(refine_bracket(obj, s[j], hi))
            cands.append((j, x, obj.log_h(x)))
    return cands


# --------------------------------------------------------------------------------------------
# 8. Motion
# --------------------------------------------------------------------------------------------


def motion_fraction(
    p: FloatArray,
    step: FloatArray,
    region: FloatArray,
    positions: ArrayLike,
    i: int,
    stay_in_cell: bool = True,
    robot_radius: float = 0.0,
) -> float:
    """Largest ``t`` in [0, 1] keeping ``p + t * step`` in the motion region (section 8): Q's
    edges and (``stay_in_cell``) the bisectors to every other robot, each moved inward by rho.
    A half-plane ``n . q <= b``: ``s0 = n.p - b``, ``nd = n.step``; ``s0 <= 0, nd > 0`` limits
    ``t <= -s0/nd``; ``s0 > 0, nd > 0`` gives 0; otherwise no limit.
    A robot coincident with robot i defines no bisector and is skipped (not in algorithm.md)."""
    px, py = float(p[0]), float(p[1])
    sx, sy = float(step[0]), float(step[1])
    rho = float(robot_radius)
    planes: list[tuple[float, float, float]] = []
    n = region.shape[0]
    for k in range(n):
        ax, ay = region[k]
        bx, by = region[(k + 1) % n]
        dx, dy = bx - ax, by - ay
        length = math.sqrt(dx * dx + dy * dy)
        nx_, ny_ = dy / length, -dx / length
        planes.append((nx_, ny_, nx_ * ax + ny_ * ay - rho))
    if stay_in_cell:
        pos = np.asarray(positions, dtype=float).reshape(-1, 2)
        pix, piy = pos[i]
        for j in range(len(pos)):
            if j == i:
                continue
            pjx, pjy = pos[j]
            ddx, ddy = pjx - pix, pjy - piy
            length = math.sqrt(ddx * ddx + ddy * ddy)
            if length == 0.0:
                continue
            nx_, ny_ = ddx / length, ddy / length
            mx, my = (pix + pjx) / 2.0, (piy + pjy) / 2.0
            planes.append((nx_, ny_, nx_ * mx + ny_ * my - rho))
    t = 1.0
    for nx_, ny_, b in planes:
        s0 = nx_ * px + ny_ * py - b
        nd = nx_ * sx + ny_ * sy
        if s0 <= 0:
            if nd > 0:
                t = min(t, -s0 / nd)
        elif nd > 0:
            t = min(t, 0.0)
    return max(0.0, min(1.0, t))


def fallback_target(
    i: int,
    positions: ArrayLike,
    grid: Grid,
    phi: FloatArray,
    region: FloatArray,
    cell_owner: Optional[IndexArray] = None,
) -> Optional[FloatArray]:
    """Fallback target of robot i (section 8): the phi-weighted centroid of the grid cells of Q
    it owns (``sum phi q / sum phi``); if it owns none or the weights sum to 0, the area
    centroid of V_i; ``None`` (stay) if V_i is empty. ``cell_owner`` is the owner of each cell
    of Q in increasing linear index (computed if not given)."""
    qx = grid.cx[grid.in_q]
    qy = grid.cy[grid.in_q]
    ph = phi[grid.in_q]
    if cell_owner is None:
        cell_owner = owners(qx, qy, positions)
    mine = cell_owner == i
    if np.any(mine):
        wsum = float(np.sum(ph[mine]))
        if wsum > 0:
            return np.array(
                [
                    float(np.sum(ph[mine] * qx[mine])) / wsum,
                    float(np.sum(ph[mine] * qy[mine])) / wsum,
                ]
            )
    _, c = polygon_area_centroid(voronoi_cell(region, positions, i))
    return c


# --------------------------------------------------------------------------------------------
# One decision and the run (sections 4-9)
# --------------------------------------------------------------------------------------------


@dataclass
class Params:
    resolution: float = 0.4
    vision_radius: float = 2.0
    speed: float = 0.4
    theta: float = 0.5
    sigma: float = 2.0
    heading_mode: str = "local"
    neighbourhood: int = 8
    stay_in_cell: bool = True
    robot_radius: float = 0.0
    max_iterations: int = 1000
    stall_iterations: int = 100


def decide(
    states: StateArray,
    grid: Grid,
    phi: FloatArray,
    region: FloatArray,
    positions: ArrayLike,
    headings: FloatArray,
    params: Params,
) -> tuple[FloatArray, FloatArray, int]:
    """One iteration's decision and move for all robots, on the positions of iteration k
    (sections 4, 6, 7, 8). Returns (new positions, new headings, robots in fallback)."""
    pos = np.asarray(positions, dtype=float)
    n_robots = len(pos)
    res2 = grid.resolution * grid.resolution
    # section 4: frontier cells in increasing linear index, their owners; section 5: weights
    flat = states.reshape(-1)
    fidx = np.flatnonzero(flat == FRONTIER)
    fx = grid.cx.reshape(-1)[fidx]
    fy = grid.cy.reshape(-1)[fidx]
    fw = phi.reshape(-1)[fidx] * res2
    fown = owners(fx, fy, pos) if fidx.size else np.zeros(0, dtype=int)
    cell_owner = None
    new_pos = pos.copy()
    new_head = np.asarray(headings, dtype=float).copy()
    n_fallback = 0
    for i in range(n_robots):
        d0 = float(headings[i])
        mine = (fown == i) & (fw > 0)
        if np.any(mine):
            pts = np.stack([fx[mine], fy[mine]], axis=1)
            obj = FrontierObjective(pos[i], pts, fw[mine], params.theta, params.sigma)
            if params.heading_mode == "global":
                delta = heading_global(obj, d0, params.theta)
            else:
                delta = heading_local(obj, d0, params.theta)
            step = np.array([params.speed * math.cos(delta), params.speed * math.sin(delta)])
            new_head[i] = delta
        else:
            n_fallback += 1
            if cell_owner is None:
                cell_owner = owners(grid.cx[grid.in_q], grid.cy[grid.in_q], pos)
            c = fallback_target(i, pos, grid, phi, region, cell_owner)
            if c is None:
                new_head[i] = d0
                continue
            u = c - pos[i]
            ulen = math.sqrt(u[0] * u[0] + u[1] * u[1])
            if ulen > params.speed:
                u = u * (params.speed / ulen)
            step = u
            new_head[i] = math.atan2(u[1], u[0]) if ulen > 1e-12 else d0
        t = motion_fraction(pos[i], step, region, pos, i, params.stay_in_cell, params.robot_radius)
        new_pos[i] = pos[i] + t * step
    return new_pos, new_head, n_fallback


@dataclass
class ReferenceResult:
    """Trajectory and metrics of a reference run (section 9)."""

    positions: FloatArray  # (K+1, N, 2), index 0 = start
    headings: FloatArray  # (K+1, N), index 0 = start headings
    newly_explored: NDArray[np.int64]  # (K,) cells turned FREE in iteration k+1's sensing
    explored_cells: NDArray[np.int64]  # (K+1,) FREE cells after S(0) and after each iteration
    frontier_cells: NDArray[np.int64]  # (K+1,)
    fallback: NDArray[np.int64]  # (K,) robots in fallback in each decision
    end_reason: str  # "complete" | "max_iterations" | "stalled"
    states: StateArray  # (ny, nx) uint8 final states
    cells_in_region: int

    @property
    def iterations(self) -> int:
        return len(self.newly_explored)

    @property
    def explored_fraction(self) -> FloatArray:
        return self.explored_cells / self.cells_in_region


_DEFAULTS: dict[str, Any] = {
    "resolution": 0.4,
    "vision_radius": 2.0,
    "speed": 0.4,
    "theta": 0.5,
    "sigma": 2.0,
    "heading_mode": "local",
    "neighbourhood": 8,
    "stay_in_cell": True,
    "robot_radius": 0.0,
    "max_iterations": 1000,
    "stall_iterations": 100,
}


ScenarioParts = tuple[FloatArray, Params, Optional[Mapping[str, Any]], FloatArray, FloatArray]


def parse_scenario(scenario: Mapping[str, Any]) -> ScenarioParts:
    """Scenario mapping -> (region CCW, params, density mapping, positions (N,2), headings (N,)).
    Minimal validation; missing optional keys take the defaults."""
    if "region" not in scenario:
        raise ValueError("scenario: `region` is required")
    if not scenario.get("robots"):
        raise ValueError("scenario: `robots` is required (at least one robot)")
    region = normalise_region(scenario["region"])
    kw = {k: scenario.get(k, v) for k, v in _DEFAULTS.items()}
    params = Params(
        resolution=float(kw["resolution"]),
        vision_radius=float(kw["vision_radius"]),
        speed=float(kw["speed"]),
        theta=float(kw["theta"]),
        sigma=float(kw["sigma"]),
        heading_mode=str(kw["heading_mode"]),
        neighbourhood=int(kw["neighbourhood"]),
        stay_in_cell=bool(kw["stay_in_cell"]),
        robot_radius=float(kw["robot_radius"]),
        max_iterations=int(kw["max_iterations"]),
        stall_iterations=int(kw["stall_iterations"]),
    )
    for name in ("resolution", "theta", "sigma"):
        v = getattr(params, name)
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0")
    for name in ("vision_radius", "speed", "robot_radius"):
        v = getattr(params, name)
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be finite and >= 0")
    if params.heading_mode not in ("local", "global"):
        raise ValueError("heading_mode must be 'local' or 'global'")
    if params.neighbourhood not in (4, 8):
        raise ValueError("neighbourhood must be 4 or 8")
    if params.max_iterations < 0 or params.stall_iterations < 0:
        raise ValueError("max_iterations and stall_iterations must be >= 0")
    positions: list[list[float]] = []
    headings: list[float] = []
    for r in scenario["robots"]:
        if isinstance(r, Mapping):
            positions.append([float(r["position"][0]), float(r["position"][1])])
            headings.append(float(r.get("heading", 0.0)))
        else:
            positions.append([float(r[0]), float(r[1])])
            headings.append(0.0)
    pos = np.array(positions, dtype=float)
    head = np.array(headings, dtype=float)
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(head))):
        raise ValueError("robots: positions and headings must be finite")
    return region, params, scenario.get("density"), pos, head


def run(scenario: Mapping[str, Any], max_iterations: Optional[int] = None) -> ReferenceResult:
    """Run the exploration of section 9 to its end; ``max_iterations`` overrides the scenario's.

    ```
    S(0): sense at the start positions; k = 0
    loop: complete? -> "complete"; k == max_iterations? -> "max_iterations";
          last stall_iterations iterations explored nothing? -> "stalled";
          decide on p^k from delta^(k-1); move all; sense at p^(k+1); frontier; metrics
    ```
    """
    region, params, density, pos, head = parse_scenario(scenario)
    if max_iterations is not None:
        params.max_iterations = int(max_iterations)
    grid = make_grid(region, params.resolution)
    phi = density_values(density, grid)
    states = initial_states(grid)
    sense(states, grid, pos, params.vision_radius)
    recompute_frontier(states, params.neighbourhood)

    positions = [pos.copy()]
    headings = [head.copy()]
    newly: list[int] = []
    explored = [int(np.sum(states == FREE))]
    frontier = [int(np.sum(states == FRONTIER))]
    fallback: list[int] = []
    k = 0
    while True:
        if not np.any((states == UNKNOWN) | (states == FRONTIER)):
            end = "complete"
            break
        if k == params.max_iterations:
            end = "max_iterations"
            break
        s = params.stall_iterations
        if s > 0 and k >= s and not any(newly[-s:]):
            end = "stalled"
            break
        pos, head, nfb = decide(states, grid, phi, region, pos, head, params)
        n_new = sense(states, grid, pos, params.vision_radius)
        recompute_frontier(states, params.neighbourhood)
        positions.append(pos.copy())
        headings.append(head.copy())
        newly.append(n_new)
        explored.append(int(np.sum(states == FREE)))
        frontier.append(int(np.sum(states == FRONTIER)))
        fallback.append(nfb)
        k += 1

    return ReferenceResult(
        positions=np.array(positions),
        headings=np.array(headings),
        newly_explored=np.array(newly, dtype=np.int64),
        explored_cells=np.array(explored, dtype=np.int64),
        frontier_cells=np.array(frontier, dtype=np.int64),
        fallback=np.array(fallback, dtype=np.int64),
        end_reason=end,
        states=states.copy(),
        cells_in_region=int(grid.in_q.sum()),
    )


PAPER_FIG7: dict[str, Any] = {
    "name": "paper-fig7",
    "region": [[0, 0], [14, 0], [20, 10], [19, 12], [15, 14], [6, 15], [2, 8]],
    "resolution": 0.4,
    "vision_radius": 2.0,
    "speed": 0.4,
    "theta": 0.5,
    "sigma": 2.0,
    "density": {
        "kind": "gaussian_mixture",
        "centres": [[6, 11], [3, 3], [8, 1], [15, 6]],
        "sigma": 3.0,
        "scale": 3.0,
    },
    "robots": [
        {"position": [8, 7], "heading": 0.0},
        {"position": [9, 6], "heading": 0.0},
        {"position": [10, 9], "heading": 0.0},
        {"position": [10, 10], "heading": 0.0},
        {"position": [11, 9], "heading": 0.0},
    ],
}
"""The paper's Fig. 7 scenario (Section IV-C), for tests and comparisons."""


# The world with walls, last: it imports the names above.
from . import walls  # noqa: E402
from .walls import (  # noqa: E402
    GeodesicPaths,
    geodesic_paths,
    line_of_sight_sense,
    map_grid,
    path_objective,
    region_walls,
)
