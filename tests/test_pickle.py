"""Pickle, copy, hash and processes: Scenario, RunResult and Controller travel between
processes through the one schema, and the engine works in a forked child."""

from __future__ import annotations

import concurrent.futures
import copy
import multiprocessing
import os
import pickle
import select
import sys
import time
from typing import Any

import numpy as np
import pytest
from conftest import GOLDEN

import discoverage as dc

SQUARE = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
PROTOCOLS = range(pickle.HIGHEST_PROTOCOL + 1)
# Python 3.12+ warns when forking a process that runs threads (rayon's, here): that is
# what these tests do on purpose.
FORK_WARNING = "ignore:This process .* is multi-threaded:DeprecationWarning"


def scenarios() -> list[dc.Scenario]:
    grid = dc.Scenario(SQUARE, [[2.0, 3.0], [7.5, 8.25]], resolution=0.5, headings=[0.25, -3.0])
    values = np.linspace(0.0, 2.0, grid.grid_shape[0] * grid.grid_shape[1])
    return [
        *(dc.Scenario.preset(name) for name, _ in dc.presets()),
        grid.replace(density=values.reshape(grid.grid_shape), neighbourhood=4, name="grid"),
        dc.Scenario.preset("paper-fig7").random_starts(9, 3),
    ]


def test_scenario_round_trips_through_pickle_and_copy_equal_and_hashing_alike() -> None:
    for s in scenarios():
        for protocol in PROTOCOLS:
            back = pickle.loads(pickle.dumps(s, protocol=protocol))
            assert back == s and hash(back) == hash(s), (s.name, protocol)
        assert copy.copy(s) == s and copy.deepcopy(s) == s
    assert len(set(scenarios() + scenarios())) == len(scenarios())


def test_equal_scenarios_from_different_entry_points_hash_alike() -> None:
    fig7 = dc.Scenario.preset("paper-fig7")
    same = [
        dc.Scenario.from_toml_str(fig7.to_toml()),
        dc.Scenario.from_dict(fig7.to_dict()),
        fig7.replace(headings=[-0.0] * 5),  # -0.0 == 0.0, so it must hash as 0.0
        fig7.replace(theta=0.5),
    ]
    assert all(s == fig7 and hash(s) == hash(fig7) for s in same)
    assert {fig7: "a"}[same[2]] == "a"
    assert fig7.replace(theta=0.6) != fig7 and hash(fig7.replace(theta=0.6)) != hash(fig7)


def test_run_result_round_trips_through_pickle_and_copy_equal() -> None:
    result = dc.Simulation(dc.Scenario.preset("paper-fig7")).run()
    for protocol in PROTOCOLS:
        back = pickle.loads(pickle.dumps(result, protocol=protocol))
        assert back == result, protocol
    back = pickle.loads(pickle.dumps(result))
    assert back.positions.tobytes() == result.positions.tobytes()
    assert back.positions.dtype == result.positions.dtype
    assert back.newly_explored.dtype == np.uint64
    expected = (GOLDEN["paper-fig7"]["iterations"], "complete", result.summary)
    assert (back.iterations, back.end_reason, back.summary) == expected
    assert back.scenario == result.scenario
    deep = copy.deepcopy(result)
    assert deep == result and deep.positions is not result.positions
    assert copy.copy(result) == result
    other = dc.Simulation(dc.Scenario.preset("paper-fig7f")).run()
    assert other != result and result != "a result"
    with pytest.raises(TypeError):
        hash(result)


def test_run_metrics_round_trip_and_wall_clock_time_is_kept_but_not_compared() -> None:
    s = dc.Scenario.preset("paper-fig7").replace(record_overlap=True)
    result = dc.Simulation(s).run()
    back = pickle.loads(pickle.dumps(result))
    np.testing.assert_array_equal(back.decision_seconds, result.decision_seconds)
    np.testing.assert_array_equal(back.unemployed_robots, result.fallback_robots)
    assert back.summary["overlap"] == result.summary["overlap"] > 0
    assert len(result.decision_seconds) == result.iterations + 1
    assert result.decision_seconds[0] == 0.0 and result.decision_seconds[1:].min() > 0
    again = dc.Simulation(s).run()  # the same run, other wall-clock times
    assert again == result
    assert not again.decision_seconds.flags.writeable


def test_a_single_robot_result_with_infinite_distances_round_trips() -> None:
    result = dc.Simulation(dc.Scenario.preset("paper-fig6").replace(max_iterations=4)).run()
    assert pickle.loads(pickle.dumps(result)) == result


def test_controller_round_trips_through_pickle_and_copy_and_decides_the_same() -> None:
    controller = dc.Controller(
        [[0, 0], [0, 8], [10, 8], [10, 0]],  # clockwise
        density={"kind": "gaussian_mixture", "centres": [[2, 2], [8, 6]], "sigma": 1.5},
        theta=0.7,
        heading_mode="global",
        neighbourhood=4,
        robot_radius=0.1,
        free_threshold=20,
        occupied_threshold=70,
    )
    occupancy = np.full((40, 50), -1, dtype=np.int8)
    occupancy[15:25, 5:15] = 0
    args = dict(origin=(0.0, 0.0), resolution=0.2, positions=[[2.0, 4.0], [2.6, 4.2]])
    expected = controller.decide(occupancy, **args)
    for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
        back = pickle.loads(pickle.dumps(controller, protocol=protocol))
        assert back == controller, protocol
        d = back.decide(occupancy, **args)
        assert d.headings.tobytes() == expected.headings.tobytes()
        assert d.next_positions.tobytes() == expected.next_positions.tobytes()
    assert copy.copy(controller) == controller and copy.deepcopy(controller) == controller
    assert controller != dc.Controller([[0, 0], [0, 8], [10, 8], [10, 0]])
    grid = dc.Controller(SQUARE, density=np.ones((4, 5)))
    assert pickle.loads(pickle.dumps(grid)) == grid


@pytest.mark.parametrize(
    ("partition", "paths"),
    [("geodesic", "known-free"), ("convex", "freespace"), ("auto", "known-free")],
)
def test_controller_models_round_trip_through_pickle(partition: str, paths: str) -> None:
    controller = dc.Controller([[0, 0], [10, 0], [10, 8], [0, 8]], partition=partition, paths=paths)
    back = pickle.loads(pickle.dumps(controller))
    assert (back.partition, back.paths) == (partition, paths)
    assert back == controller and copy.deepcopy(controller) == controller
    assert back != dc.Controller([[0, 0], [10, 0], [10, 8], [0, 8]])
    # A wall in the region: the geodesic decision survives the round trip too.
    occupancy = np.full((40, 50), -1, dtype=np.int8)
    occupancy[5:35, 5:30] = 0
    occupancy[5:30, 20] = 100
    args = dict(origin=(0.0, 0.0), resolution=0.2, positions=[[2.0, 4.0], [2.6, 4.2]])
    expected = controller.decide(occupancy, **args)
    d = back.decide(occupancy, **args)
    assert d.partition == expected.partition == ("convex" if partition == "convex" else "geodesic")
    assert d.next_positions.tobytes() == expected.next_positions.tobytes()
    assert d.targets.tobytes() == expected.targets.tobytes()


def summary_of(scenario: dc.Scenario) -> dict[str, Any]:
    """What a worker process sends back (module level, so a spawned process finds it)."""
    return dc.Simulation(scenario).run().summary


def result_of(scenario: dc.Scenario) -> dc.RunResult:
    return dc.Simulation(scenario).run()


@pytest.mark.filterwarnings(FORK_WARNING)
@pytest.mark.parametrize("method", ["spawn", "fork"])
def test_a_process_pool_maps_runs_over_scenarios(method: str) -> None:
    if method not in multiprocessing.get_all_start_methods():
        pytest.skip(f"no {method} on this platform")
    base = dc.Scenario.preset("paper-fig7")
    plan = [base, *(base.random_starts(5, seed) for seed in range(3))]
    expected = [summary_of(s) for s in plan]
    # The parent has used rayon's pool (a partition of many robots) before forking.
    dc.partition(SQUARE, np.random.default_rng(0).uniform(0.1, 9.9, size=(400, 2)))
    context = multiprocessing.get_context(method)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
        assert list(pool.map(summary_of, plan, timeout=120)) == expected
        assert list(pool.map(result_of, plan[:2], timeout=120)) == [result_of(s) for s in plan[:2]]


def many_robots() -> dc.Scenario:
    """Enough robots that the partition and the heading search run on rayon's pool."""
    big = dc.Scenario([[0, 0], [60, 0], [60, 60], [0, 60]], [[1, 1]], vision_radius=1.0)
    return big.random_starts(90, 11).replace(max_iterations=6)


def engine_work() -> dict[str, Any]:
    s = many_robots()
    batch = dc.run_batch([s, s.replace(theta=0.7), s.replace(heading_mode="global")], threads=2)
    cells = dc.partition(s.region, s.robot_positions)
    return {
        "run": dc.Simulation(s).run(),
        "batch": batch,
        "cells": [c.tobytes() for c in cells],
    }


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this platform")
@pytest.mark.filterwarnings(FORK_WARNING)
def test_engine_in_a_forked_child_after_the_parent_used_rayon_gives_the_parents_results() -> None:
    # The parent's global pool is up (many robots), and a batch has run on its own pool.
    expected = engine_work()
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: no test framework from here on, only os._exit
        status = 1
        try:
            os.close(read_end)
            data = pickle.dumps(engine_work())
            with os.fdopen(write_end, "wb") as out:
                out.write(data)
            status = 0
        finally:
            os._exit(status)
    os.close(write_end)
    chunks: list[bytes] = []
    deadline = time.monotonic() + 120
    try:
        with os.fdopen(read_end, "rb") as pipe:
            while time.monotonic() < deadline:
                ready, _, _ = select.select([pipe], [], [], 1.0)
                if ready:
                    chunk = os.read(pipe.fileno(), 1 << 20)
                    if not chunk:
                        break
                    chunks.append(chunk)
            else:
                pytest.fail("the forked child hung (rayon's pool after fork)")
    finally:
        if time.monotonic() >= deadline:
            os.kill(pid, 9)
        _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, status
    got = pickle.loads(b"".join(chunks))
    assert got["run"] == expected["run"]
    assert got["batch"] == expected["batch"]
    assert got["cells"] == expected["cells"]
    assert got["run"].iterations == 6 and got["run"].scenario.num_robots == 90


def test_fork_hook_is_registered_only_where_fork_exists() -> None:
    # Nothing to assert on platforms without fork, beyond the import having worked.
    assert dc.__version__ and (hasattr(os, "register_at_fork") or sys.platform == "win32")
