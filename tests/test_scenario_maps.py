"""Scenarios with walls from Python: the map keys, their forms, the runs, and the engine's
per-cell answers (truth, owners, paths)."""

from __future__ import annotations

import copy
import json
import pickle
from pathlib import Path

import numpy as np
import pytest
from conftest import GOLDEN

import discoverage as dc

REGION = [[0, 0], [20, 0], [20, 10], [0, 10]]
WALL = [[10.0, 0], [10.5, 0], [10.5, 8], [10.0, 8]]


#: A free cell of the maze-1 map (its preset's first robot).
MAZE_START = dc.Scenario.preset("explore-maze-1").robot_positions[:1].tolist()


def walled(**changes: object) -> dc.Scenario:
    keys: dict[str, object] = {
        "region": REGION,
        "obstacles": [WALL],
        "robots": [[2.0, 5.0], [18.0, 5.0]],
        "resolution": 0.5,
        "vision_radius": 3.0,
    }
    keys.update(changes)
    return dc.Scenario(**keys)  # type: ignore[arg-type]


def room() -> dc.Map:
    """A 12 x 8 cell room (0.5 m cells) with walls round it and a pillar of 2 x 2 cells."""
    states = np.full((8, 12), dc.OBSTACLE, dtype=np.uint8)
    states[1:-1, 1:-1] = dc.FREE
    states[3:5, 5:7] = dc.OBSTACLE
    return dc.Map.from_array(states, 0.5, (0.0, 0.0))


def test_a_scenario_on_a_builtin_map_takes_its_rectangle_and_cells() -> None:
    s = dc.Scenario(map="maze-1", robots=MAZE_START)
    m = dc.Map.builtin("maze-1")
    assert s.map == m
    assert s.resolution == m.resolution
    (x0, y0), (x1, y1) = m.bounds
    np.testing.assert_array_equal(s.region, [[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    assert (s.sensor, s.partition, s.paths) == ("line-of-sight", "geodesic", "freespace")
    assert s.grid_shape == m.shape
    assert "map='maze-1'" in repr(s)
    assert s.to_dict()["map"] == "maze-1"
    assert "region" not in s.to_dict()


def test_the_paper_scenario_keeps_the_disc_and_convex_cells() -> None:
    s = dc.Scenario.preset("paper-fig7")
    assert (s.sensor, s.partition, s.map, s.obstacles) == ("disc", "convex", None, None)
    assert "sensor" not in s.to_dict() and "paths" not in s.to_dict()


def test_the_paper_run_is_unchanged_with_line_of_sight_and_geodesic_cells(
    fig7_result: dc.RunResult,
) -> None:
    s = dc.Scenario.preset("paper-fig7").replace(sensor="line-of-sight", partition="geodesic")
    r = dc.Simulation(s).run()
    np.testing.assert_array_equal(r.positions, fig7_result.positions)
    np.testing.assert_array_equal(r.explored_cells, fig7_result.explored_cells)
    assert r.iterations == fig7_result.iterations == GOLDEN["paper-fig7"]["iterations"]


def test_every_form_of_a_walled_scenario_reads_back_equal() -> None:
    for s in [
        walled(),
        dc.Scenario(map=room(), robots=[[1.0, 1.0]]),
        dc.Scenario.preset("explore-hall"),
    ]:
        d = s.to_dict()
        assert dc.Scenario.from_dict(json.loads(json.dumps(d))) == s
        assert dc.Scenario.from_toml_str(s.to_toml()) == s
        back = pickle.loads(pickle.dumps(s))
        assert back == s and hash(back) == hash(s)
        assert copy.deepcopy(s) == s


def test_an_inline_map_is_written_as_its_cells() -> None:
    s = dc.Scenario(map=room(), robots=[[1.0, 1.0]])
    table = s.to_dict()["map"]
    assert table["resolution"] == 0.5 and table["origin"] == [0.0, 0.0]
    np.testing.assert_array_equal(np.array(table["states"]), room().states)
    assert s.map == room()


def test_obstacles_are_walls_that_no_robot_enters() -> None:
    s = walled()
    assert len(s.obstacles or []) == 1
    np.testing.assert_array_equal((s.obstacles or [])[0], WALL)
    sim = dc.Simulation(s)
    truth = sim.truth
    assert truth.shape == s.grid_shape == (20, 40)
    # The wall: cells with centre x = 10.25 (column 20) in rows 0-15.
    assert (truth[:16, 20] == dc.OBSTACLE).all() and (truth[16:, 20] == dc.FREE).all()
    assert sim.cells_in_region == 40 * 20 - 16
    result = sim.run()
    assert result.end_reason == "complete"
    res = s.resolution
    columns = np.floor(result.positions[..., 0] / res).astype(int)
    rows = np.floor(result.positions[..., 1] / res).astype(int)
    assert (truth[rows, columns] == dc.FREE).all()


def test_the_robots_own_the_cells_by_path_length_around_the_wall() -> None:
    s = walled(robots=[[9.0, 2.0], [11.0, 2.0]])
    sim = dc.Simulation(s)
    paths = sim.paths()
    owners, lengths, waypoints = paths["owners"], paths["lengths"], paths["waypoints"]
    assert owners.shape == lengths.shape == (20, 40) and waypoints.shape == (20, 40, 2)
    # Known obstacles have no owner; unknown wall cells count as free (freespace).
    assert (owners[sim.states == dc.OBSTACLE] == -1).all()
    # The robots see the wall cells of rows 1-6 (row 0 and rows 7-15 are out of sight or
    # reach): those have no owner, the rest of the wall is owned as unknown space.
    seen = np.nonzero(sim.states[:, 20] == dc.OBSTACLE)[0]
    np.testing.assert_array_equal(seen, np.arange(1, 7))
    assert (owners[7:16, 20] >= 0).all()
    # Left of the wall the left robot, right of it the right one, far from the gap.
    assert (owners[:10, :18] == 0).all() and (owners[:10, 21:] == 1).all()
    # A path is never shorter than the straight line from its owner.
    ys, xs = np.nonzero(owners >= 0)
    centres = np.stack([(xs + 0.5) * 0.5, (ys + 0.5) * 0.5], axis=-1)
    straight = np.linalg.norm(centres - sim.positions[owners[ys, xs]], axis=-1)
    assert (lengths[ys, xs] >= straight - 1e-9).all()
    # Behind the wall the path goes round its end: the cell (x 12.25, y 0.25) from the
    # left robot would be 3.3 m straight, but it is the right robot's, by 1.7 m.
    assert owners[0, 24] == 1
    np.testing.assert_allclose(lengths[0, 24], np.hypot(1.25, 1.75), rtol=1e-12)
    # Its first waypoint is its own centre (the straight line is the path).
    np.testing.assert_allclose(waypoints[0, 24], [12.25, 0.25])


def test_convex_cells_give_straight_paths() -> None:
    sim = dc.Simulation(dc.Scenario.preset("paper-fig7"))
    paths = sim.paths()
    owners, lengths, waypoints = paths["owners"], paths["lengths"], paths["waypoints"]
    ys, xs = np.nonzero(owners >= 0)
    res, (ox, oy) = sim.resolution, sim.origin
    centres = np.stack([ox + (xs + 0.5) * res, oy + (ys + 0.5) * res], axis=-1)
    d = np.linalg.norm(centres[:, None] - sim.positions[None], axis=-1)
    np.testing.assert_array_equal(owners[ys, xs], np.argmin(d, axis=1))
    np.testing.assert_allclose(lengths[ys, xs], d.min(axis=1), rtol=1e-15)
    np.testing.assert_allclose(waypoints[ys, xs], centres)
    assert np.isinf(lengths[owners < 0]).all()


def test_a_map_file_is_found_beside_the_scenario_file(tmp_path: Path) -> None:
    office = dc.Map.generate("office", seed=3, width=12, height=8)
    office.to_file(str(tmp_path / "office.yaml"))
    free = np.argwhere(office.states == dc.FREE)[0]
    start = [(free[1] + 0.5) * office.resolution, (free[0] + 0.5) * office.resolution]
    (tmp_path / "run.toml").write_text(
        f'map = "office.yaml"\nrobots = [[{start[0]}, {start[1]}]]\n', encoding="utf-8"
    )
    s = dc.Scenario.from_toml(str(tmp_path / "run.toml"))
    assert s.map == office
    assert Path(s.to_dict()["map"]) == (tmp_path / "office.yaml").resolve()
    missing = tmp_path / "elsewhere.toml"
    missing.write_text(f'map = "nowhere.yaml"\nrobots = [[{start[0]}, {start[1]}]]\n')
    with pytest.raises(dc.DiscoverageIOError, match=r"nowhere\.yaml"):
        dc.Scenario.from_toml(str(missing))


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"map": "maze-1", "region": [[0, 0], [1, 0], [0, 1]]}, "region"),
        ({"map": "maze-1", "obstacles": [WALL]}, "obstacles"),
        ({"map": "no-such-map"}, "map"),
        ({"map": "floor.png"}, "map"),
        ({"map": {"image": "floor.png"}}, "map.resolution"),
        ({"map": "maze-1", "resolution": 0.1}, "resolution"),
        ({"map": "maze-1", "partition": "convex"}, "partition"),
        ({"map": "maze-1", "sensor": "sonar"}, "sensor"),
        ({"map": "maze-1", "paths": "straight"}, "paths"),
        ({"map": {"resolution": 1.0, "states": [[1, 7]]}}, "map.states"),
    ],
)
def test_map_mistakes_name_their_key(changes: dict, key: str) -> None:
    with pytest.raises(dc.ParameterError) as e:
        dc.Scenario(**{"robots": MAZE_START, **changes})
    assert e.value.parameter == key


def test_a_start_inside_a_wall_is_refused_naming_the_robot() -> None:
    with pytest.raises(dc.ParameterError, match=r"robot 1 at \(10, 5\).*obstacle") as e:
        walled(robots=[[2.0, 5.0], [10.0, 5.0]])
    assert e.value.parameter == "robots.position"


def test_random_starts_on_a_map_stand_on_its_ground() -> None:
    s = dc.Scenario.preset("explore-maze-1")
    r = s.random_starts(30, 4, min_separation=0.5)
    assert r == s.random_starts(30, 4, min_separation=0.5)
    m = s.map
    assert m is not None
    ground = m.reachable(s.robot_positions)
    cols = np.floor((r.robot_positions[:, 0] - m.origin[0]) / m.resolution).astype(int)
    rows = np.floor((r.robot_positions[:, 1] - m.origin[1]) / m.resolution).astype(int)
    assert ground[rows, cols].all()


def test_the_presets_on_maps_are_listed_and_run() -> None:
    names = [name for name, _ in dc.presets() if name.startswith("explore-")]
    assert names == [
        "explore-office-1",
        "explore-office-2",
        "explore-cave-1",
        "explore-cave-2",
        "explore-maze-1",
        "explore-obstacles-1",
        "explore-hall",
        "explore-hall-full",
        "explore-campus",
        "explore-campus-full",
    ]
    assert {f"explore-{m}" for m, _ in dc.maps()} == set(names)
    sim = dc.Simulation(dc.Scenario.preset("explore-maze-1"))
    for _ in range(20):
        sim.step()
    assert 0.0 < sim.explored_fraction < 1.0
    truth = sim.truth
    m = sim.scenario.map
    assert m is not None
    cols = np.floor((sim.positions[:, 0] - m.origin[0]) / m.resolution).astype(int)
    rows = np.floor((sim.positions[:, 1] - m.origin[1]) / m.resolution).astype(int)
    assert (truth[rows, cols] == dc.FREE).all()


def test_map_presets_give_robots_a_fifth_of_a_cell_so_the_maze_is_finished() -> None:
    """Point robots slide along wall faces, from which the wall cells beside them are never
    seen: their owner shuttles along the wall and the run stalls (docs/algorithm.md section
    13). The presets on maps give the robots a radius of a fifth of a cell."""
    for name, _ in dc.presets():
        if name.startswith("explore-"):
            s = dc.Scenario.preset(name)
            assert s.robot_radius == s.resolution / 5, name
    maze = dc.Scenario.preset("explore-maze-1")
    assert maze.robot_radius == 0.04
    done = dc.Simulation(maze).run()
    assert (done.end_reason, done.iterations, done.summary["iterations_to_98"]) == (
        "complete",
        511,
        488,
    )
    points = dc.Simulation(maze.replace(robot_radius=0.0)).run()
    assert points.end_reason == "stalled" and points.explored_fraction[-1] < 0.98
    assert points.summary["wall_contacts"] == done.summary["wall_contacts"] == 0
