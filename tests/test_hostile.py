"""Hostile input that once gave silently wrong results or hung (issue 16): each test is
built from its reproduction and stays in the suite."""

from __future__ import annotations

import json
import math
import os
import pickle
import signal
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import ticks_while

import discoverage as dc

SQUARE = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]


def test_result_arrays_are_read_only_so_edits_cannot_flow_into_outputs() -> None:
    result = dc.Simulation(dc.Scenario.preset("paper-fig7")).run(max_steps=5)
    for name in (
        "explored_fraction",
        "explored_cells",
        "newly_explored",
        "newly_explored_by_robot",
        "frontier_cells",
        "fallback_robots",
        "min_distance",
        "positions",
        "headings",
    ):
        array = getattr(result, name)
        assert not array.flags.writeable, name
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 0
    again = pickle.loads(pickle.dumps(result))
    assert again == result
    assert not again.positions.flags.writeable


def test_reveal_after_the_run_ended_is_refused_and_changes_nothing() -> None:
    s = dc.Scenario(SQUARE, [[5.0, 5.0]], max_iterations=3)
    sim = dc.Simulation(s)
    result = sim.run()
    assert result.end_reason == "max_iterations"
    with pytest.raises(dc.ParameterError, match="has ended") as err:
        sim.reveal([[1.0, 1.0]], radius=3.0)
    assert err.value.parameter == "points"
    with pytest.raises(dc.ParameterError) as err:
        sim.reveal_cells(np.ones(sim.states.shape, dtype=bool))
    assert err.value.parameter == "cells"
    assert sim.end_reason == "max_iterations"
    assert sim.result() == result


def test_a_reveal_that_completes_the_map_ends_the_run() -> None:
    sim = dc.Simulation(dc.Scenario(SQUARE, [[5.0, 5.0]]))
    assert sim.reveal_cells(sim.states != dc.OBSTACLE) == 625 - 81
    assert sim.end_reason == "complete"
    assert sim.result().explored_fraction[-1] == 1.0


@pytest.mark.parametrize("radius", [1e300, sys.float_info.max, float("inf")])
def test_a_vision_radius_beyond_the_map_sees_all_of_it(radius: float) -> None:
    # f64::MAX once sensed nothing (its reach overflowed to infinity) while 1e300 sensed
    # everything.
    if radius == float("inf"):
        with pytest.raises(dc.ParameterError):
            dc.Scenario(SQUARE, [[5.0, 5.0]], vision_radius=radius)
        return
    sim = dc.Simulation(dc.Scenario(SQUARE, [[5.0, 5.0]], vision_radius=radius))
    assert sim.end_reason == "complete"
    assert sim.explored_fraction == 1.0


def test_robots_on_a_line_partition_like_brute_force() -> None:
    # 3000 robots on a vertical line took seconds (cubic in N); every cell is a strip.
    n = 3000
    y = 10.0 * (np.arange(n) + 0.5) / n
    positions = np.column_stack([np.full(n, 5.0), y])
    cells = dc.partition(SQUARE, positions)
    assert len(cells) == n
    for k in (0, 1, n // 2, n - 2, n - 1):
        lo = 0.0 if k == 0 else (y[k - 1] + y[k]) / 2
        hi = 10.0 if k == n - 1 else (y[k] + y[k + 1]) / 2
        cell = cells[k]
        np.testing.assert_allclose(cell[:, 1].min(), lo, atol=1e-12)
        np.testing.assert_allclose(cell[:, 1].max(), hi, atol=1e-12)
        np.testing.assert_allclose([cell[:, 0].min(), cell[:, 0].max()], [0.0, 10.0])


HUGE_POINTS = np.broadcast_to(np.array([1.0, 1.0]), (2_000_000_000, 2))  # no memory, 32 GB
HUGE_VALUES = np.broadcast_to(1.0, (3_000_000_000,))


@pytest.mark.parametrize(
    ("call", "parameter"),
    [
        (lambda s: dc.Scenario(SQUARE, HUGE_POINTS), "robots"),
        (lambda s: dc.Scenario(HUGE_POINTS, [[1.0, 1.0]]), "region"),
        (lambda s: s.replace(density=np.broadcast_to(1.0, (100_000, 100_000))), "density.values"),
        (
            lambda s: s.replace(
                density={"kind": "gaussian_mixture", "centres": HUGE_POINTS, "sigma": 1.0}
            ),
            "density.centres",
        ),
        (lambda s: s.replace(headings=HUGE_VALUES), "headings"),
        (lambda s: dc.objective([0.0, 0.0], [0.0], HUGE_POINTS, HUGE_VALUES), "points"),
        (lambda s: dc.Simulation(s).reveal(HUGE_POINTS), "points"),
    ],
    ids=["robots", "region", "grid-density", "centres", "headings", "objective", "reveal"],
)
def test_a_huge_view_is_an_input_error_not_an_abort(call: object, parameter: str) -> None:
    # numpy.broadcast_to makes arrays of any size without memory; converting one once
    # aborted the interpreter with Rust's "memory allocation failed".
    with pytest.raises(dc.ParameterError) as err:
        call(dc.Scenario.preset("paper-fig7"))  # type: ignore[operator]
    assert err.value.parameter == parameter


@pytest.mark.parametrize("heading", [1.7e308, 1e300, 1e10, -2e9])
def test_a_heading_beyond_the_bound_is_refused_not_run_as_nan(heading: float) -> None:
    # 1.7e308 made that robot NaN for a run that still ended "complete"; 1e10..1e300 gave
    # wrong decisions; best_heading(previous=1e300) returned 0.0.
    with pytest.raises(dc.ParameterError, match="1e9") as err:
        dc.Scenario(SQUARE, [[5.0, 5.0]], headings=[heading])
    assert err.value.parameter == "robots.heading"
    with pytest.raises(dc.ParameterError) as err:
        dc.best_heading([5.0, 5.0], [[6.0, 5.0]], [1.0], previous=heading)
    assert err.value.parameter == "previous"
    sim = dc.Simulation(dc.Scenario(SQUARE, [[5.0, 5.0]]))
    with pytest.raises(dc.ParameterError) as err:
        sim.apply(headings=[heading])
    assert err.value.parameter == "headings" and sim.iteration == 0


def test_a_heading_within_the_bound_is_wrapped() -> None:
    sim = dc.Simulation(dc.Scenario(SQUARE, [[5.0, 5.0]], headings=[1e9]))
    sim.apply(headings=[4 * np.pi + 0.25])
    assert sim.headings[0] == pytest.approx(0.25, abs=1e-12)
    assert np.isfinite(dc.Simulation(sim.scenario).run(max_steps=5).positions).all()


@pytest.mark.parametrize(
    ("offset", "side"), [(1e12, 1.0), (1e8, 1e-3), (-1e15, 10.0)], ids=["1m@1e12", "1mm@1e8", "neg"]
)
def test_a_region_tiny_against_its_coordinates_is_refused(offset: float, side: float) -> None:
    # Once: overlapping or vanished cells, silently.
    corners = [[offset, offset], [offset + side, offset], [offset, offset + side]]
    with pytest.raises(dc.RegionError, match="from the origin"):
        dc.Scenario(corners, [[offset + side / 4, offset + side / 4]])


def test_a_huge_region_is_refused_in_short_numbers() -> None:
    # Once: a 301-digit number and "collinear" from an overflowing cross product.
    with pytest.raises(dc.RegionError) as err:
        dc.Scenario([[0.0, 0.0], [1e300, 0.0], [0.0, 1e300]], [[1.0, 1.0]])
    message = str(err.value)
    assert "overflow" in message and "1.000e300 m from the origin" in message
    assert len(max(message.split(), key=len)) < 40


# --------------------------------------------------------------------------------------------
# Scenario files: regular files of bounded size, read without the GIL
# --------------------------------------------------------------------------------------------


def test_a_scenario_file_must_be_a_regular_file(tmp_path: Path) -> None:
    with pytest.raises(dc.DiscoverageIOError, match="is a folder, not a scenario file"):
        dc.Scenario.from_toml(tmp_path)
    if os.path.exists("/dev/zero"):
        # Once read until memory ran out.
        with pytest.raises(dc.DiscoverageIOError, match="is a device"):
            dc.Scenario.from_toml("/dev/zero")
    good = tmp_path / "good.toml"
    good.write_text(dc.Scenario.preset("paper-fig7").to_toml())
    link = tmp_path / "link.toml"
    link.symlink_to(good)
    assert dc.Scenario.from_toml(link) == dc.Scenario.preset("paper-fig7")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are POSIX")
def test_a_named_pipe_is_refused_without_being_opened(tmp_path: Path) -> None:
    # Once blocked forever, with the GIL held and Ctrl-C ignored: run in a child, so that a
    # regression fails the test instead of hanging the suite.
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    code = (
        "import sys, discoverage as dc\n"
        "try:\n"
        "    dc.Scenario.from_toml(sys.argv[1])\n"
        "except dc.DiscoverageIOError as e:\n"
        "    print(e)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(fifo)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "is a named pipe, not a scenario file" in done.stdout


def test_a_scenario_file_beyond_64_mib_is_refused_before_it_is_read(tmp_path: Path) -> None:
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(64 * 2**20 + 1)  # sparse: no disk space
    with pytest.raises(dc.DiscoverageIOError, match="more than the 64 MiB a scenario file may"):
        dc.Scenario.from_toml(big)


# --------------------------------------------------------------------------------------------
# Random starts: bounded, cancellable, and the real exception
# --------------------------------------------------------------------------------------------


def test_random_starts_that_cannot_fit_fail_at_once_naming_min_separation() -> None:
    # A million robots 0.4 m apart in the paper's region once drew 10^9 points (149 s).
    with pytest.raises(dc.ParameterError, match="at most 1642 points fit") as err:
        dc.Scenario.preset("paper-fig7").random_starts(1_000_000, 1)
    assert err.value.parameter == "min_separation"


def test_jammed_random_starts_give_up_naming_min_separation() -> None:
    # 1800 robots fit 0.25 m apart in a 10 m square, but random draws jam near 1200.
    s = dc.Scenario(SQUARE, [[5.0, 5.0]])
    with pytest.raises(dc.ParameterError, match="could not place 1800 robots") as err:
        s.random_starts(1800, 7, 0.25)
    assert err.value.parameter == "min_separation"
    assert s.random_starts(600, 7, 0.25).num_robots == 600


@pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="needs signal.setitimer")
def test_an_interrupt_stops_random_starts_and_reaches_python_as_it_is() -> None:
    # A million robots 1 m apart in a 1 km square: below the bound, beyond what random draws
    # place, so some 6 * 10^7 draws before the error. Ctrl-C once waited for all of them,
    # and then came out as a plain ValueError. An alarm stands in for the Ctrl-C.
    s = dc.Scenario([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0], [0.0, 1000.0]], [[5.0, 5.0]])

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, 0.05)
    try:
        with pytest.raises(KeyboardInterrupt) as err:
            s.random_starts(1_000_000, 3, 1.0)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    # Raised by the poll for Ctrl-C, not on top of a failure that ran to its end.
    assert err.value.__context__ is None


# --------------------------------------------------------------------------------------------
# The error contract: discoverage classes naming the parameter, interrupts as they are
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "parameter"),
    [
        (lambda s: s.random_starts(2**70, 1), "count"),
        (lambda s: s.random_starts(1, 2**64), "seed"),
        (lambda s: dc.Simulation(s).run(max_steps=2**70), "max_steps"),
        (lambda s: dc.Simulation(s).profile(2**64), "steps"),
        (lambda s: dc.run_batch([s], threads=2**70), "threads"),
        (lambda s: dc.time_partition(SQUARE, [[1.0, 1.0]], repeats=2**70), "repeats"),
        (lambda s: dc.Controller(SQUARE, free_threshold=2**70), "free_threshold"),
        (lambda s: dc.Controller(SQUARE, occupied_threshold=-(2**70)), "occupied_threshold"),
        (lambda s: dc.Controller(SQUARE, neighbourhood=2**64), "neighbourhood"),
    ],
    ids=[
        "count",
        "seed",
        "max_steps",
        "steps",
        "threads",
        "repeats",
        "free_threshold",
        "occupied_threshold",
        "neighbourhood",
    ],
)
def test_an_int_beyond_64_bits_is_a_parameter_error_not_an_overflow(
    call: Any, parameter: str
) -> None:
    with pytest.raises(dc.ParameterError) as err:
        call(dc.Scenario(SQUARE, [[5.0, 5.0]]))
    assert err.value.parameter == parameter
    assert str(2**64) in str(err.value) or str(2**70) in str(err.value)


def test_a_float_count_stays_a_type_error_naming_the_argument() -> None:
    with pytest.raises(TypeError, match="max_steps"):
        dc.Simulation(dc.Scenario(SQUARE, [[5.0, 5.0]])).run(max_steps=2.5)  # type: ignore[arg-type]


def test_dicts_with_keys_that_are_not_strings_are_parameter_errors() -> None:
    with pytest.raises(dc.ParameterError, match="keys must be strings") as err:
        dc.Scenario.from_dict({"region": SQUARE, "robots": [[5.0, 5.0]], 1: 2})
    assert err.value.parameter == "scenario"
    with pytest.raises(dc.ParameterError, match="keys must be strings") as err:
        dc.Scenario.from_dict(
            {"region": SQUARE, "robots": [[5.0, 5.0]], "density": {"kind": "uniform", 1: 2}}
        )
    assert err.value.parameter.startswith("density")


def test_a_ragged_occupancy_grid_is_a_parameter_error() -> None:
    controller = dc.Controller(SQUARE)
    with pytest.raises(dc.ParameterError, match="2-D integer array") as err:
        controller.decide([[0, 0], [0]], [0.0, 0.0], 1.0, [[5.0, 5.0]])
    assert err.value.parameter == "occupancy"


class _Interrupting:
    """An array-like whose conversion meets a Ctrl-C."""

    def __init__(self, error: type[BaseException]) -> None:
        self.error = error

    def __array__(self, *args: object, **kwargs: object) -> Any:
        raise self.error("from __array__")


@pytest.mark.parametrize(
    "call",
    [
        lambda x: dc.Scenario(SQUARE, x),
        lambda x: dc.Scenario.from_dict({"region": SQUARE, "robots": [[5.0, 5.0]], "density": x}),
        lambda x: dc.Controller(SQUARE, density=x),
        lambda x: dc.partition(SQUARE, x),
        lambda x: dc.Controller(SQUARE).decide(x, [0.0, 0.0], 1.0, [[5.0, 5.0]]),
    ],
    ids=["robots", "density", "controller-density", "partition", "occupancy"],
)
def test_an_interrupt_while_input_is_read_is_not_turned_into_an_input_error(call: Any) -> None:
    with pytest.raises(KeyboardInterrupt):
        call(_Interrupting(KeyboardInterrupt))
    with pytest.raises(MemoryError):
        call(_Interrupting(MemoryError))
    # Other errors of the input itself are input errors naming the parameter.
    with pytest.raises(dc.ParameterError):
        call(_Interrupting(ZeroDivisionError))


@pytest.mark.parametrize("gap", [1e-30, 1e-20, 1e-12, 1e-8])
def test_robots_closer_than_the_least_separation_are_refused(gap: float) -> None:
    """Issue 16: robots 1e-20 to 1e-30 m apart gave up to 40 % of the frontier to a robot
    that was not the nearest, and robots closer than ~1e-7 of the region's size got empty
    cells. The least separation is 1e-6 of the region's size (its box's diagonal)."""
    square = [[0, 0], [10, 0], [10, 10], [0, 10]]
    with pytest.raises(dc.ParameterError, match=r"robots 0 at .* and 1 at .* apart") as e:
        # Near x = 0 the gap is representable even at 1e-30.
        dc.Scenario(region=square, robots=[[gap, 5], [2 * gap, 5]])
    assert e.value.parameter == "robots.position"
    assert "1.414e-5 m apart" in str(e.value)
    with pytest.raises(dc.ParameterError, match="apart"):
        dc.Controller(square).decide(
            np.zeros((25, 25), np.int8), (0, 0), 0.4, [[5, gap], [5, 2 * gap]]
        )
    # Just beyond the least separation is fine, and runs.
    ok = dc.Scenario(region=square, robots=[[5, 5], [5 + 2e-5, 5]], max_iterations=3)
    assert dc.Simulation(ok).run().iterations == 3


# --- the audit of issue 16 after the new entry points (compare, sweeps, maps, viewer) ------


@pytest.mark.parametrize(
    ("call", "parameter"),
    [
        (lambda: dc.partition(SQUARE, [["5", "5"]]), "positions"),
        (lambda: dc.partition(SQUARE, [[True, 5.0]]), "positions"),
        (lambda: dc.objective([0, 0], ["0"], [[1, 1]], [1.0]), "headings"),
        (lambda: dc.objective([0, 0], [0.0], [[1, 1]], [1.0], theta="0.5"), "theta"),
        (lambda: dc.best_heading([0, 0], [[1, 1]], [True]), "weights"),
        (lambda: dc.best_heading([0, 0], [[1, 1]], [1.0], previous="1"), "previous"),
        (lambda: dc.best_heading([0, 0], [[1, 1]], [1.0], previous=True), "previous"),
        (
            lambda: dc.Controller(SQUARE).decide(
                np.zeros((25, 25), np.int8), (0, 0), 0.4, [["5", "5"]]
            ),
            "positions",
        ),
        (
            lambda: dc.Controller(SQUARE).decide(
                np.zeros((25, 25), np.int8), ("0", "0"), 0.4, [[5, 5]]
            ),
            "origin",
        ),
        (
            lambda: dc.Controller(SQUARE).decide(
                np.zeros((25, 25), np.int8), (0, 0), True, [[5, 5]]
            ),
            "resolution",
        ),
        (lambda: dc.Simulation(dc.Scenario(SQUARE, [[5, 5]])).reveal([[1, 1]], "1"), "radius"),
        (
            lambda: dc.Simulation(dc.Scenario(SQUARE, [[5, 5]])).reveal(np.array([["1", "1"]])),
            "points",
        ),
        (
            lambda: dc.Scenario(SQUARE, [[5, 5]]).random_starts(2, 0, min_separation="1"),
            "min_separation",
        ),
        (lambda: dc.Map.from_array(np.zeros((4, 4), bool), "0.5"), "resolution"),
        (lambda: dc.Map.from_polygon(SQUARE, 0.5, [[["1", "1"], [2, 1], [2, 2]]]), "obstacles[0]"),
        # The scenario's keys and arrays, for the same mistakes (the rule's first home).
        (lambda: dc.Scenario(SQUARE, [[5, 5]], theta="1"), "theta"),
        (lambda: dc.Scenario(SQUARE, [["5", "5"]]), "robots"),
        (lambda: dc.Scenario(SQUARE, [[True, 5]]), "robots"),
    ],
)
def test_a_number_is_an_int_or_a_float_in_every_argument_and_array(
    call: Any, parameter: str
) -> None:
    """Issue 16: numeric strings and bools were numbers in some arrays (`partition`,
    `objective`, `Controller.decide`) but `theta='1'` was refused. One rule now
    (docs/errors.md): an int or a float, Python's or numpy's, alone or in a list, tuple or
    array of an integer or float dtype; anything else is a ParameterError naming it."""
    with pytest.raises(dc.ParameterError) as err:
        call()
    assert err.value.parameter == parameter


def test_numbers_of_any_int_and_float_type_are_still_numbers() -> None:
    cells = dc.partition(SQUARE, [[np.int64(2), np.float32(5)], (8, 5.0)])
    assert len(cells) == 2
    h = dc.objective(np.array([0, 0], np.int16), [0, np.float64(1)], [[1, 1]], [1])
    assert h.shape == (2,)
    assert dc.best_heading([0, 0], [[1, 1]], [1.0], previous=np.int32(1)) == pytest.approx(
        math.pi / 4, abs=0.01
    )


def test_max_iterations_beyond_2_63_is_refused_from_a_file_as_from_a_dict(tmp_path: Path) -> None:
    """Issue 16: `max_iterations` >= 2**63 loaded from TOML and failed everywhere else."""
    text = "region = [[0, 0], [10, 0], [10, 10], [0, 10]]\nrobots = [[5, 5]]\n"
    big, top = tmp_path / "big.toml", tmp_path / "top.toml"
    big.write_text(text + f"max_iterations = {2**63}\n")
    top.write_text(text + f"max_iterations = {2**63 - 1}\n")
    for make in (
        lambda: dc.Scenario.from_toml(big),
        lambda: dc.Scenario.from_dict(
            {"region": SQUARE, "robots": [[5, 5]], "max_iterations": 2**63}
        ),
        lambda: dc.Scenario(SQUARE, [[5, 5]], max_iterations=2**63),
    ):
        with pytest.raises(dc.ParameterError, match=r"at most 2\*\*63 - 1") as err:
            make()
        assert err.value.parameter == "max_iterations"
    s = dc.Scenario.from_toml(top)
    assert s.max_iterations == 2**63 - 1
    assert dc.Scenario.from_dict(s.to_dict()) == s == dc.Scenario.from_toml_str(s.to_toml())


def test_map_thresholds_beyond_64_bits_are_parameter_errors() -> None:
    with pytest.raises(dc.ParameterError) as err:
        dc.Map.from_array(np.zeros((4, 4), np.int8), 0.5, free_threshold=2**64)
    assert err.value.parameter == "free_threshold"


def _map_yaml(folder: Path, image: str) -> Path:
    path = folder / "map.yaml"
    path.write_text(
        f"image: {image}\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return path


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_map_files_and_their_images_must_be_regular_files(tmp_path: Path) -> None:
    """A map whose image is /dev/zero read until memory ran out (`discoverage map show`
    hung); a named pipe blocked. Both are refused before they are opened, as scenario
    files are."""
    with pytest.raises(dc.DiscoverageIOError, match="is a device, not a map image"):
        dc.Map.from_file(_map_yaml(tmp_path, "/dev/zero"))
    pipe = tmp_path / "pipe.pgm"
    os.mkfifo(pipe)
    with pytest.raises(dc.DiscoverageIOError, match="is a named pipe, not a map image"):
        dc.Map.from_file(_map_yaml(tmp_path, str(pipe)))
    with pytest.raises(dc.DiscoverageIOError, match="is a named pipe, not a map image"):
        dc.Map.from_file(pipe, resolution=0.1)
    yaml_pipe = tmp_path / "pipe.yaml"
    os.mkfifo(yaml_pipe)
    with pytest.raises(dc.DiscoverageIOError, match="is a named pipe, not a map file"):
        dc.Map.from_file(yaml_pipe)
    # A scenario naming such a map, and the CLI: the same error, exit status 2.
    scenario = tmp_path / "s.toml"
    scenario.write_text(f'map = "{_map_yaml(tmp_path, "/dev/zero")}"\nrobots = [[1, 1]]\n')
    with pytest.raises(dc.DiscoverageIOError, match="is a device"):
        dc.Scenario.from_toml(scenario)
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "discoverage.cli",
            "map",
            "show",
            str(tmp_path / "map.yaml"),
            "--out",
            str(tmp_path / "m.png"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    assert "is a device, not a map image" in done.stderr
    assert not (tmp_path / "m.png").exists()


def test_a_map_file_beyond_its_cap_is_refused_before_it_is_read(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    with big.open("wb") as f:
        f.truncate((64 << 20) + 1)  # sparse: no disk space
    with pytest.raises(dc.DiscoverageIOError, match="more than the 64 MiB a map file may have"):
        dc.Map.from_file(big)


def _strict_json(text: str) -> Any:
    def refuse(constant: str) -> None:
        raise AssertionError(f"not strict JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def test_json_outputs_are_strict_json_where_a_metric_is_infinite(tmp_path: Path) -> None:
    """One robot has no nearest robot: its smallest distance is infinite. summary.json,
    the viewer's data and the report's JSON say null, never Infinity or NaN (which
    strict readers refuse)."""
    from discoverage import cli, viewer

    one = tmp_path / "one.toml"
    one.write_text("region = [[0, 0], [10, 0], [10, 10], [0, 10]]\nrobots = [[5, 5]]\n")
    assert cli.main(["run", str(one), "--out", str(tmp_path / "run"), "--max-iterations", "3"]) == 0
    summary = _strict_json((tmp_path / "run" / "summary.json").read_text())
    assert summary["min_distance"] is None and summary["iterations"] == 3
    result = dc.Simulation(dc.Scenario.from_toml(one)).run(max_steps=3)
    assert math.isinf(result.min_distance[0])
    page = viewer.html(result)  # allow_nan=False inside: raises on a NaN
    assert "Infinity" not in page and "NaN" not in page
    assert (
        cli.main(
            ["sweep", str(one), "--param", "theta=0.4,0.5", "--out-dir", str(tmp_path / "sweep")]
        )
        == 0
    )
    definition = _strict_json((tmp_path / "sweep" / "sweep.json").read_text())
    assert definition["runs"] == 2


def test_decide_checks_the_grid_size_before_reading_a_huge_view() -> None:
    """Issue 16: `Controller.decide` copied a grid to int64 before its size check (numpy's
    MemoryError on a broadcast view). It now borrows the grid in its own dtype and checks
    the grid's size first: a ParameterError naming the resolution, nothing allocated."""
    huge = np.broadcast_to(np.int8(0), (100_000, 100_000))  # 1e10 cells, no memory
    with pytest.raises(dc.ParameterError, match="1073741824") as err:
        dc.Controller(SQUARE).decide(huge, (0, 0), 0.0001, [[5, 5]])
    assert err.value.parameter == "resolution"


@pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")
def test_ctrl_c_inside_one_long_step_stops_it_and_changes_nothing() -> None:
    """Issue 16: run() looked for Ctrl-C only between steps, so one long step (a large
    map's geodesic partition: about 5 s a step on campus-full here) held it that long
    (2.8 s measured from the SIGINT). The partition now sees the cancel (the core's
    `cancel` module) and the step gives up: KeyboardInterrupt, nothing changed, and the
    next step is the one an uninterrupted run takes."""
    scenario = dc.Scenario.preset("explore-campus").replace(map="campus-full")
    sim = dc.Simulation(scenario)
    start_states, start_positions = sim.states, sim.positions
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.run(max_steps=1)
    timer.join()
    assert sim.iteration == 0  # the step under way was dropped, not finished
    assert np.array_equal(sim.states, start_states)
    assert np.array_equal(sim.positions, start_positions)
    sim.step()
    again = dc.Simulation(scenario)
    again.step()
    assert sim.iteration == again.iteration == 1
    assert np.array_equal(sim.positions, again.positions)
    assert np.array_equal(sim.headings, again.headings)
    assert np.array_equal(sim.states, again.states)


@pytest.mark.latency
def test_decide_reads_the_occupancy_grid_without_the_gil() -> None:
    """Issue 16: the occupancy conversion held the GIL (1.2 s on 12 000^2). The grid is
    now borrowed in its own dtype and read without the GIL: another thread runs meanwhile."""
    grid = np.zeros((6000, 6000), np.int8)
    controller = dc.Controller([[0, 0], [600, 0], [600, 600], [0, 600]])

    def decide() -> None:
        for _ in range(3):
            controller.decide(grid, (0, 0), 0.1, [[300, 300], [100, 100]])

    assert ticks_while(decide) > 20
