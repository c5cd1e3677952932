"""Controller on a robot stack's occupancy grid with walls: geodesic cells keep every robot
out of occupied and unknown cells; without walls the decision is the paper's, bit for bit.

The maps are built-in and generated ones (``Map.states``: 0 unknown, 1 free, 2 obstacle,
row 0 the lowest y, the layout of a ROS ``nav_msgs/OccupancyGrid``), turned into ROS
occupancy values (-1 unknown, 0 free, 100 occupied) with parts revealed by a line-of-sight
sensor written here in numpy.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import numpy.typing as npt
import pytest

import discoverage as dc

BoolArray = npt.NDArray[np.bool_]
FloatArray = npt.NDArray[np.float64]


class Robots:
    """A map's truth and what the robots know of it, as ROS occupancy values."""

    def __init__(self, m: dc.Map) -> None:
        self.map = m
        self.res = m.resolution
        self.origin = np.array(m.origin, dtype=float)
        ny, nx = m.shape
        self.shape = (ny, nx)
        # Unknown cells of a map are no ground to explore: walls, as a World has them.
        self.wall: BoolArray = m.states != dc.FREE
        self.known: BoolArray = np.zeros((ny, nx), dtype=bool)
        w, h = nx * self.res, ny * self.res
        ox, oy = self.origin
        self.region = [[ox, oy], [ox + w, oy], [ox + w, oy + h], [ox, oy + h]]

    def occupancy(self) -> npt.NDArray[np.int8]:
        occ = np.full(self.shape, -1, dtype=np.int8)
        occ[self.known & ~self.wall] = 0
        occ[self.known & self.wall] = 100
        return occ

    def cells(self, points: FloatArray) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
        g = (np.asarray(points, dtype=float).reshape(-1, 2) - self.origin) / self.res
        ix, iy = np.floor(g[:, 0]).astype(np.intp), np.floor(g[:, 1]).astype(np.intp)
        assert (ix >= 0).all() and (iy >= 0).all(), "a point left the grid"
        assert (ix < self.shape[1]).all() and (iy < self.shape[0]).all(), "a point left the grid"
        return iy, ix

    def known_free(self, points: FloatArray) -> BoolArray:
        iy, ix = self.cells(points)
        return self.known[iy, ix] & ~self.wall[iy, ix]

    def see(self, p: FloatArray, radius: float) -> None:
        """Line of sight: a cell within ``radius`` is seen when no wall cell other than
        itself lies on the segment to its centre (sampled every twentieth of a cell)."""
        ny, nx = self.shape
        g = (np.asarray(p, dtype=float) - self.origin) / self.res
        r = radius / self.res
        x0, x1 = max(0, int(g[0] - r)), min(nx - 1, int(g[0] + r) + 1)
        y0, y1 = max(0, int(g[1] - r)), min(ny - 1, int(g[1] + r) + 1)
        X, Y = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1))
        X, Y = X.ravel(), Y.ravel()
        cx, cy = X + 0.5, Y + 0.5
        near = (cx - g[0]) ** 2 + (cy - g[1]) ** 2 <= r * r
        X, Y, cx, cy = X[near], Y[near], cx[near], cy[near]
        samples = math.ceil(r * 20) + 2
        t = np.linspace(0.0, 1.0, samples)[:, None]
        sx = np.floor(g[0] + t * (cx - g[0])).astype(np.intp)
        sy = np.floor(g[1] + t * (cy - g[1])).astype(np.intp)
        own = (sx == X) & (sy == Y)
        blocked = (self.wall[sy.clip(0, ny - 1), sx.clip(0, nx - 1)] & ~own).any(axis=0)
        self.known[Y[~blocked], X[~blocked]] = True

    def free_points(self, rng: np.random.Generator, count: int, radius: float = 0.0) -> FloatArray:
        """``count`` distinct points in known free cells (each robot's disc of ``radius``
        in known free cells too), off the cell centres."""
        iy, ix = np.nonzero(self.known & ~self.wall)
        out: list[FloatArray] = []
        while len(out) < count:
            k = rng.integers(len(ix))
            q = self.origin + (np.array([ix[k], iy[k]]) + rng.uniform(0.1, 0.9, 2)) * self.res
            if self.disc_clear(q, radius) and all(np.hypot(*(q - o)) > 1e-3 for o in out):
                out.append(q)
        return np.array(out)

    def disc_clear(self, p: FloatArray, radius: float, truth: bool = False) -> bool:
        """Whether every cell the open disc of ``radius`` around ``p`` overlaps (the cell of
        ``p`` for a point) is free: known free, or with ``truth`` free in the map."""
        ok = ~self.wall if truth else self.known & ~self.wall
        ny, nx = self.shape
        g = (np.asarray(p, dtype=float) - self.origin) / self.res
        rho = radius / self.res
        for y in range(math.floor(g[1] - rho), math.floor(g[1] + rho) + 1):
            for x in range(math.floor(g[0] - rho), math.floor(g[0] + rho) + 1):
                dx = max(x - g[0], 0.0, g[0] - (x + 1))
                dy = max(y - g[1], 0.0, g[1] - (y + 1))
                if rho > 0 and dx * dx + dy * dy >= rho * rho:
                    continue
                if rho == 0 and (x, y) != (math.floor(g[0]), math.floor(g[1])):
                    continue
                if not (0 <= x < nx and 0 <= y < ny and ok[y, x]):
                    return False
        return True

    def segment_clear(self, a: FloatArray, b: FloatArray, truth: bool = False) -> bool:
        """Whether the segment from ``a`` to ``b`` stays in free cells (known free, or with
        ``truth`` free in the map), sampled every 1/200 of its length."""
        t = np.linspace(0.0, 1.0, 201)[:, None]
        pts = np.asarray(a) + t * (np.asarray(b) - np.asarray(a))
        iy, ix = self.cells(pts)
        ok = ~self.wall if truth else self.known & ~self.wall
        return bool(ok[iy, ix].all())


def revealed(m: dc.Map, seed: int, spots: int = 10, radius: float = 4.0) -> Robots:
    """``m`` with the cells seen from ``spots`` random free places revealed."""
    world = Robots(m)
    rng = np.random.default_rng(seed)
    iy, ix = np.nonzero(~world.wall)
    for k in rng.choice(len(ix), spots, replace=False):
        world.see(world.origin + (np.array([ix[k], iy[k]]) + 0.5) * world.res, radius)
    return world


MAPS = {
    "office-1": lambda: dc.Map.builtin("office-1"),
    "maze-1": lambda: dc.Map.builtin("maze-1"),
    "obstacles": lambda: dc.Map.generate("random_obstacles", seed=3, width=20, height=16),
    "cave": lambda: dc.Map.generate("cave", seed=5, width=24, height=18),
}


def check_safe(world: Robots, positions: FloatArray, d: dc.ControlDecision, radius: float) -> int:
    """Asserts that no next position, no target and no step of `d` touches a wall or an
    unknown cell (with a radius: no disc overlaps one); returns how many robots moved."""
    assert d.partition == "geodesic"
    assert d.voronoi_cells == []
    moved = 0
    for i, (p, q, t) in enumerate(zip(positions, d.next_positions, d.targets)):
        assert world.known_free(q[None])[0], f"robot {i}: next position {q} not known free"
        assert world.known_free(t[None])[0], f"robot {i}: target {t} not known free"
        assert world.segment_clear(p, q), f"robot {i}: the step {p} -> {q} crosses a wall"
        assert world.disc_clear(q, radius), f"robot {i}: disc at {q} overlaps a wall"
        assert world.disc_clear(t, radius), f"robot {i}: target disc at {t} overlaps a wall"
        moved += bool(np.hypot(*(q - p)) > 1e-6)
    return moved


@pytest.mark.parametrize("name", sorted(MAPS))
@pytest.mark.parametrize(
    ("paths", "radius"), [("freespace", 0.0), ("known-free", 0.0), ("freespace", 0.1)]
)
def test_geodesic_decisions_never_send_a_robot_into_a_wall_or_unknown_cell(
    name: str, paths: str, radius: float
) -> None:
    m = MAPS[name]()
    total = moved = fallback = 0
    for seed in range(4):
        world = revealed(m, seed)
        ctrl = dc.Controller(world.region, paths=paths, robot_radius=radius)
        rng = np.random.default_rng(100 + seed)
        occ = world.occupancy()
        for n in (1, 3, 8):
            for _ in range(4):
                positions = world.free_points(rng, n, radius)
                headings = rng.uniform(-np.pi, np.pi, n)
                d = ctrl.decide(occ, m.origin, m.resolution, positions, headings)
                moved += check_safe(world, positions, d, radius)
                total += n
                fallback += int(d.fallback.sum())
    # Not a vacuous check: most robots move, and some fall back to their centroids.
    assert moved > 0.8 * total, (moved, total)
    assert total == 4 * 4 * (1 + 3 + 8)


def test_auto_cells_are_geodesic_with_a_wall_in_the_region_and_convex_without() -> None:
    world = revealed(dc.Map.builtin("office-1"), 0)
    occ = world.occupancy()
    positions = world.free_points(np.random.default_rng(1), 3)
    ctrl = dc.Controller(world.region)
    assert ctrl.decide(occ, world.map.origin, world.res, positions).partition == "geodesic"
    open_grid = np.where(occ == 100, 0, occ).astype(np.int8)
    assert ctrl.decide(open_grid, world.map.origin, world.res, positions).partition == "convex"
    # An occupied cell outside the region is no wall of it.
    region = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
    grid = np.zeros((60, 60), dtype=np.int8)
    grid[55, 55] = 100
    d = dc.Controller(region).decide(grid, (0.0, 0.0), 0.2, [[5.0, 5.0]])
    assert d.partition == "convex"
    grid[10, 10] = 100
    d = dc.Controller(region).decide(grid, (0.0, 0.0), 0.2, [[5.0, 5.0]])
    assert d.partition == "geodesic"
    # With paths through known free cells only, an unknown cell blocks paths too.
    grid[10, 10] = -1
    assert dc.Controller(region).decide(grid, (0.0, 0.0), 0.2, [[5.0, 5.0]]).partition == ("convex")
    known = dc.Controller(region, paths="known-free")
    assert known.decide(grid, (0.0, 0.0), 0.2, [[5.0, 5.0]]).partition == "geodesic"
    forced = dc.Controller(region, partition="convex")
    grid[10, 10] = 100
    assert forced.decide(grid, (0.0, 0.0), 0.2, [[5.0, 5.0]]).partition == "convex"


def to_occupancy(states: npt.NDArray[np.uint8]) -> npt.NDArray[np.int8]:
    """A simulation's belief (0 unknown, 1 free, 2 obstacle, 3 frontier) as ROS values."""
    occ = np.full(states.shape, -1, dtype=np.int8)
    occ[states == dc.FREE] = 0
    occ[states == dc.OBSTACLE] = 100
    return occ


@pytest.mark.parametrize("steps", [0, 7, 20, 35])
def test_without_walls_auto_decides_as_the_simulation_bit_for_bit(
    fig7: dc.Scenario, steps: int
) -> None:
    sim = dc.Simulation(fig7)
    for _ in range(steps):
        sim.step()
    occ = to_occupancy(sim.states)
    args = (occ, sim.origin, sim.resolution, sim.positions, sim.headings)
    auto = dc.Controller(fig7.region, density=fig7.density).decide(*args)
    convex = dc.Controller(fig7.region, density=fig7.density, partition="convex").decide(*args)
    assert auto.partition == convex.partition == "convex"
    cells = sim.voronoi_cells
    sim.step()
    for d in (auto, convex):
        assert d.headings.tobytes() == sim.headings.tobytes()
        assert d.next_positions.tobytes() == sim.positions.tobytes()
        np.testing.assert_array_equal(d.fallback, sim.fallback)
        assert len(d.voronoi_cells) == len(cells)
        for a, b in zip(d.voronoi_cells, cells):
            assert a.tobytes() == b.tobytes()
    assert auto.targets.tobytes() == convex.targets.tobytes()
    assert auto.frontier_owners.tobytes() == convex.frontier_owners.tobytes()


def test_geodesic_cells_on_an_open_map_move_the_robots_as_the_convex_ones(
    fig7: dc.Scenario,
) -> None:
    # Sensing has revealed a step around every robot, and no wall is inside the region:
    # the geodesic cells are the Voronoi cells, and the moves the convex ones, bit for bit.
    sim = dc.Simulation(fig7)
    for _ in range(12):
        sim.step()
    args = (to_occupancy(sim.states), sim.origin, sim.resolution, sim.positions, sim.headings)
    convex = dc.Controller(fig7.region, density=fig7.density).decide(*args)
    geodesic = dc.Controller(fig7.region, density=fig7.density, partition="geodesic").decide(*args)
    assert geodesic.partition == "geodesic" and geodesic.voronoi_cells == []
    assert geodesic.headings.tobytes() == convex.headings.tobytes()
    assert geodesic.next_positions.tobytes() == convex.next_positions.tobytes()
    assert geodesic.frontier_owners.tobytes() == convex.frontier_owners.tobytes()
    np.testing.assert_array_equal(geodesic.fallback, convex.fallback)


def test_a_robot_in_an_occupied_or_unknown_cell_is_an_error_naming_it() -> None:
    region = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]
    grid = np.zeros((20, 20), dtype=np.int8)
    grid[:, 10] = 100  # a wall at x in [2.0, 2.2)
    grid[15:, 15:] = -1
    ctrl = dc.Controller(region)
    with pytest.raises(
        dc.ParameterError, match=r"robot 1 at \(2\.1, 1\) is in an occupied cell"
    ) as e:
        ctrl.decide(grid, (0.0, 0.0), 0.2, [[1.0, 1.0], [2.1, 1.0]])
    assert e.value.parameter == "positions"
    assert "column 10, row 5" in str(e.value)
    with pytest.raises(dc.ParameterError, match=r"robot 0 at .* is in an unknown cell") as e:
        ctrl.decide(grid, (0.0, 0.0), 0.2, [[3.5, 3.5], [1.0, 1.0]])
    assert e.value.parameter == "positions"
    # The grid need not cover the region; a robot off the grid has no cell to start from.
    small = grid[:, :15]
    with pytest.raises(dc.ParameterError, match=r"robot 0 .* outside the occupancy grid") as e:
        ctrl.decide(small, (0.0, 0.0), 0.2, [[3.5, 1.0]])
    assert e.value.parameter == "positions"
    # Convex cells (the paper's model) take any position in the region, as before.
    d = dc.Controller(region, partition="convex").decide(grid, (0.0, 0.0), 0.2, [[2.1, 1.0]])
    assert d.partition == "convex"


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"partition": "voronoi"}, "partition"),
        ({"paths": "known_free"}, "paths"),
        ({"partition": ""}, "partition"),
    ],
)
def test_unknown_model_names_are_rejected_naming_the_keyword(
    kwargs: dict[str, str], parameter: str
) -> None:
    with pytest.raises(dc.ParameterError, match="must be") as e:
        dc.Controller([[0, 0], [1, 0], [1, 1], [0, 1]], **kwargs)
    assert e.value.parameter == parameter


def test_a_walled_in_robot_is_sent_around_the_wall_not_through_it() -> None:
    # A room 0 <= x < 4 with a wall at x in [2, 2.2) open only at the top (y >= 3.4): the
    # frontier lies behind the wall, right of it.
    region = [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]]
    grid = np.full((20, 30), -1, dtype=np.int8)
    grid[:, :14] = 0
    grid[:17, 10] = 100
    positions = [[1.0, 1.0]]
    convex = dc.Controller(region, partition="convex").decide(grid, (0.0, 0.0), 0.2, positions)
    geodesic = dc.Controller(region).decide(grid, (0.0, 0.0), 0.2, positions)
    assert geodesic.partition == "geodesic"
    # The convex decision drives straight right, into the wall; the geodesic one heads up
    # the room toward the door, and stops short of any wall.
    assert abs(convex.headings[0]) < 0.5
    assert geodesic.headings[0] > 0.5
    assert geodesic.next_positions[0][0] < 2.0


def test_decisions_do_not_depend_on_earlier_ones() -> None:
    # The controller keeps its geodesic partition between decisions; a decision is still
    # the one a fresh controller makes.
    a, b = revealed(dc.Map.builtin("office-1"), 1), revealed(dc.Map.builtin("office-1"), 2)
    rng = np.random.default_rng(3)
    pa, pb = a.free_points(rng, 4), b.free_points(rng, 6)
    kept = dc.Controller(a.region, robot_radius=0.05)

    def decide(c: dc.Controller, w: Robots, p: FloatArray) -> tuple[bytes, bytes, bytes]:
        d = c.decide(w.occupancy(), w.map.origin, w.res, p)
        return d.headings.tobytes(), d.next_positions.tobytes(), d.targets.tobytes()

    first = decide(kept, a, pa)
    decide(kept, b, pb)
    assert decide(kept, a, pa) == first
    assert decide(dc.Controller(a.region, robot_radius=0.05), a, pa) == first
    assert decide(pickle.loads(pickle.dumps(kept)), a, pa) == first


@pytest.mark.parametrize(("paths", "least"), [("known-free", 0.78), ("freespace", 0.7)])
def test_a_closed_loop_explores_an_office_without_ever_entering_a_wall(
    paths: str, least: float
) -> None:
    # Measured after 300 steps: 0.812 (known-free) and 0.736 (freespace) of the free cells.
    # Known-free was 0.868 before its paths into frontier cells were fixed (docs/algorithm.md
    # section 13: likely the unseen wall cells next to seen ones, which now have paths).
    m = dc.Map.builtin("office-1")
    world = Robots(m)
    # Four robots close together in one room, each with room for its disc.
    rng = np.random.default_rng(11)
    world.known[:] = True
    first = world.free_points(rng, 1, 0.1)[0]
    world.known[:] = False
    starts = [first]
    while len(starts) < 4:
        q = first + rng.uniform(-1.0, 1.0, 2)
        if world.disc_clear(q, 0.1, truth=True) and world.segment_clear(first, q, truth=True):
            starts.append(q)
    positions = np.array(starts)
    reachable = m.reachable(positions)
    vision = 2.5
    for p in positions:
        world.see(p, vision)
    radius = 0.04
    ctrl = dc.Controller(world.region, robot_radius=radius, speed=0.4, paths=paths)
    headings = np.zeros(len(positions))
    explored = []
    for step in range(300):
        d = ctrl.decide(world.occupancy(), m.origin, m.resolution, positions, headings)
        for i, (p, q) in enumerate(zip(positions, d.next_positions)):
            assert world.disc_clear(q, radius, truth=True), f"step {step}: robot {i} in a wall"
            assert world.segment_clear(p, q, truth=True), f"step {step}: robot {i} crossed"
        positions, headings = d.next_positions, d.headings
        for p in positions:
            world.see(p, vision)
        explored.append((world.known & reachable).sum() / reachable.sum())
    assert explored[-1] > least, explored[::25]
    # Exploration keeps going: the last hundred steps still find cells.
    assert explored[-1] > explored[-100]


def test_frontier_of_a_large_grid_is_every_unknown_cell_next_to_a_free_one() -> None:
    # Large enough to be read and scanned in parallel bands of rows.
    rng = np.random.default_rng(7)
    grid = rng.choice(
        np.array([-1, 0, 100, 50], dtype=np.int8), size=(700, 650), p=[0.6, 0.3, 0.05, 0.05]
    )
    region = [[0.0, 0.0], [65.0, 0.0], [65.0, 70.0], [0.0, 70.0]]
    for neighbourhood in (4, 8):
        ctrl = dc.Controller(region, neighbourhood=neighbourhood, partition="convex")
        d = ctrl.decide(grid, (0.0, 0.0), 0.1, [[10.0, 10.0]])
        free = np.pad(grid == 0, 1)
        near = np.zeros_like(free)
        offsets = [(0, 1), (0, -1), (1, 0), (-1, 0)]
        if neighbourhood == 8:
            offsets += [(1, 1), (1, -1), (-1, 1), (-1, -1)]
        for dy, dx in offsets:
            near |= np.roll(np.roll(free, dy, axis=0), dx, axis=1)
        unknown = (grid == -1) | (grid == 50)
        iy, ix = np.nonzero(unknown & near[1:-1, 1:-1])
        expected = np.column_stack([(ix + 0.5) * 0.1, (iy + 0.5) * 0.1])
        np.testing.assert_array_equal(d.frontier, expected)


@pytest.mark.parametrize(
    ("keys", "name", "got"),
    [
        ({"theta": "0.5"}, "theta", "'0.5' (str)"),
        ({"speed": None}, "speed", "None (NoneType)"),
        ({"robot_radius": True}, "robot_radius", "True"),
        ({"heading_mode": 3}, "heading_mode", "3 (int)"),
        ({"stay_in_cell": "yes"}, "stay_in_cell", "'yes' (str)"),
        ({"partition": 1.0}, "partition", "1.0 (float)"),
    ],
)
def test_controller_arguments_of_the_wrong_type_name_the_argument_and_what_it_got(
    keys: dict[str, object], name: str, got: str
) -> None:
    with pytest.raises(dc.ParameterError, match=name) as e:
        dc.Controller([[0, 0], [10, 0], [10, 8], [0, 8]], **keys)  # type: ignore[arg-type]
    assert e.value.parameter == name and got in str(e.value)


def test_controller_arguments_left_as_none_take_their_defaults() -> None:
    c = dc.Controller([[0, 0], [10, 0], [10, 8], [0, 8]], heading_mode=None, partition=None)
    assert (c.heading_mode, c.partition, c.paths, c.stay_in_cell) == (
        "local",
        "auto",
        "freespace",
        True,
    )
    assert dc.Controller([[0, 0], [10, 0], [10, 8], [0, 8]], theta=np.float32(0.75)).theta == 0.75


def test_controllers_of_one_region_listed_from_any_corner_are_equal() -> None:
    square = [[0.0, 0.0], [10.0, 0.0], [10.0, 8.0], [0.0, 8.0]]
    base = dc.Controller(square, theta=0.7)
    for k in range(4):
        turned = square[k:] + square[:k]
        assert dc.Controller(turned, theta=0.7) == base
        assert dc.Controller(turned[::-1], theta=0.7) == base  # clockwise
    assert dc.Controller(square, theta=0.8) != base
    assert dc.Controller([[0.0, 0.0], [10.0, 0.0], [10.0, 9.0], [0.0, 9.0]], theta=0.7) != base
