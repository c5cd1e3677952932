"""Hostile input, invariants, determinism and concurrency.

Fuzz tests throw random and adversarial values at every entry point for a bounded number of
examples: each call either returns a valid result or raises a DiscoverageError, never a
panic, a hang or a crash.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from typing import Any

import numpy as np
import pytest
from conftest import ticks_while
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import discoverage as dc

SQUARE = [[0, 0], [10, 0], [10, 10], [0, 10]]
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

nasty_floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e300, 5e-324, 0.4, 2.0, -1.0]),
)
plain_floats = st.floats(-20, 20, allow_nan=False)


def hull(points: np.ndarray) -> np.ndarray:
    """Convex hull, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, points))

    def cross(o: Any, a: Any, b: Any) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[Any] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[Any] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def inside(region: np.ndarray, p: np.ndarray, eps: float = 1e-7) -> bool:
    a, b = region, np.roll(region, -1, axis=0)
    c = (b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[0] - a[:, 0])
    return bool(np.all(c >= -eps * np.linalg.norm(b - a, axis=1)))


def check_run(sim: dc.Simulation, steps: int) -> None:
    """Runs a few steps and checks what must hold of any valid simulation."""
    region = np.array(sim.scenario.region, dtype=float)
    a, b = region[1] - region[0], region[2] - region[1]
    if a[0] * b[1] - a[1] * b[0] < 0:
        region = region[::-1]
    before = np.count_nonzero(sim.states == dc.FREE)
    for _ in range(steps):
        cells = sim.voronoi_cells
        end = sim.step()
        for i, p in enumerate(sim.positions):
            assert np.all(np.isfinite(p))
            assert inside(region, p)
            if sim.scenario.stay_in_cell and len(cells[i]) >= 3:
                assert inside(cells[i], p, eps=1e-6)
        h = sim.headings
        assert np.all((h > -math.pi) & (h <= math.pi))
        now = np.count_nonzero(sim.states == dc.FREE)
        assert now >= before
        before = now
        if end is not None:
            assert end in ("complete", "max_iterations", "stalled")
            break


# --- fuzz: scenarios ---------------------------------------------------------------------


@FUZZ
@given(
    region=st.lists(st.tuples(nasty_floats, nasty_floats), min_size=0, max_size=7),
    robots=st.lists(st.tuples(nasty_floats, nasty_floats), min_size=0, max_size=4),
    theta=nasty_floats,
    sigma=nasty_floats,
    resolution=nasty_floats,
    vision_radius=nasty_floats,
    speed=nasty_floats,
)
def test_adversarial_scenarios_raise_discoverage_errors(
    region: list[Any],
    robots: list[Any],
    theta: float,
    sigma: float,
    resolution: float,
    vision_radius: float,
    speed: float,
) -> None:
    try:
        s = dc.Scenario(
            region,
            robots,
            theta=theta,
            sigma=sigma,
            resolution=resolution,
            vision_radius=vision_radius,
            speed=speed,
            max_iterations=5,
        )
    except dc.DiscoverageError as e:
        assert isinstance(e, ValueError) and str(e)
        return
    check_run(dc.Simulation(s), 5)


@FUZZ
@given(
    corners=st.lists(st.tuples(plain_floats, plain_floats), min_size=3, max_size=12),
    robots=st.lists(st.tuples(st.floats(0, 1), st.floats(0, 1)), min_size=1, max_size=6),
    theta=st.floats(0.001, 4.0),
    sigma=st.floats(0.01, 50.0),
    resolution=st.floats(0.05, 3.0),
    vision_radius=st.floats(0.01, 10.0),
    speed=st.floats(0.001, 5.0),
    robot_radius=st.floats(0.0, 1.0),
    mode=st.sampled_from(["local", "global"]),
    neighbourhood=st.sampled_from([4, 8]),
)
def test_random_convex_scenarios_run_and_keep_invariants(
    corners: list[Any],
    robots: list[Any],
    theta: float,
    sigma: float,
    resolution: float,
    vision_radius: float,
    speed: float,
    robot_radius: float,
    mode: str,
    neighbourhood: int,
) -> None:
    region = hull(np.array(corners))
    lo, hi = region.min(axis=0), region.max(axis=0)
    starts = [lo + np.array(u) * (hi - lo) for u in robots]
    starts = [p for p in starts if inside(region, p, eps=0)]
    try:
        s = dc.Scenario(
            region,
            starts,
            theta=theta,
            sigma=sigma,
            resolution=resolution,
            vision_radius=vision_radius,
            speed=speed,
            robot_radius=robot_radius,
            heading_mode=mode,
            neighbourhood=neighbourhood,
            max_iterations=30,
            stall_iterations=10,
        )
    except dc.InputError:
        return  # degenerate hull, robots on one point, grid too large ...
    try:
        sim = dc.Simulation(s)
    except dc.InputError:
        return  # no cell centre in the region at this resolution
    check_run(sim, 30)
    r = dc.Simulation(s).run()
    assert r.end_reason in ("complete", "max_iterations", "stalled")
    assert r.iterations <= 30


@FUZZ
@given(text=st.text(max_size=300))
def test_arbitrary_toml_text_is_read_or_rejected(text: str) -> None:
    try:
        dc.Scenario.from_toml_str(text)
    except dc.InputError:
        pass


@FUZZ
@given(
    line=st.integers(0, 40),
    garbage=st.sampled_from(["", "=", "[", "nan", "-1", '"x"', "[[0,0]]", "1e999", "{}"]),
)
def test_mutated_preset_files_are_read_or_rejected_naming_a_key(line: int, garbage: str) -> None:
    lines = dc.Scenario.preset("paper-fig7").to_toml().splitlines()
    if line < len(lines):
        key = lines[line].split("=")[0].strip()
        lines[line] = f"{key} = {garbage}" if "=" in lines[line] else garbage
    try:
        dc.Scenario.from_toml_str("\n".join(lines))
    except dc.ScenarioFileError as e:
        assert e.key
    except dc.InputError:
        pass


# --- fuzz: controller and objective ------------------------------------------------------


@FUZZ
@given(
    shape=st.tuples(st.integers(0, 12), st.integers(0, 12)),
    dtype=st.sampled_from(["int8", "int16", "int64", "uint8", "float64", "bool"]),
    values=st.lists(st.integers(-3, 120), min_size=1, max_size=5),
    origin=st.tuples(nasty_floats, nasty_floats),
    resolution=nasty_floats,
    positions=st.lists(st.tuples(st.floats(-2, 12), st.floats(-2, 12)), min_size=0, max_size=4),
    headings=st.one_of(st.none(), st.lists(nasty_floats, min_size=0, max_size=4)),
)
def test_controller_fuzz_returns_or_raises_cleanly(
    shape: tuple[int, int],
    dtype: str,
    values: list[int],
    origin: tuple[float, float],
    resolution: float,
    positions: list[Any],
    headings: list[float] | None,
) -> None:
    ctrl = dc.Controller(SQUARE)
    rng = np.random.default_rng(len(values))
    grid = rng.choice(values, size=shape).astype(dtype)
    try:
        d = ctrl.decide(grid, origin, resolution, positions, headings)
    except dc.DiscoverageError as e:
        assert isinstance(e, ValueError)
        return
    n = len(positions)
    assert d.headings.shape == (n,) and d.next_positions.shape == (n, 2)
    assert np.all(np.isfinite(d.next_positions))
    for p in d.next_positions:
        assert inside(np.array(SQUARE, float), p)


@FUZZ
@given(
    position=st.tuples(nasty_floats, nasty_floats),
    headings=st.lists(nasty_floats, max_size=5),
    points=st.lists(st.tuples(nasty_floats, nasty_floats), max_size=5),
    weights=st.lists(nasty_floats, max_size=5),
    theta=nasty_floats,
    sigma=nasty_floats,
)
def test_objective_fuzz_returns_or_raises_cleanly(
    position: Any, headings: Any, points: Any, weights: Any, theta: float, sigma: float
) -> None:
    for f in (dc.objective, dc.objective_derivative):
        try:
            out = f(position, headings, points, weights, theta, sigma)
        except dc.InputError:
            continue
        assert out.shape == (len(headings),)
    try:
        h = dc.best_heading(position, points, weights, 0.0, theta, sigma)
    except dc.InputError:
        return
    assert -math.pi < h <= math.pi


# --- input forms -------------------------------------------------------------------------


def test_arrays_of_any_layout_and_numeric_dtype_read_the_same(fig7: dc.Scenario) -> None:
    pos = np.asarray(fig7.robot_positions)
    region = np.asarray(fig7.region)
    variants = [
        (region.astype(np.int64), pos),
        (np.asfortranarray(region), np.asfortranarray(pos)),
        (region.astype(np.float32), pos.astype(np.float32)),
        (np.repeat(region, 2, axis=0)[::2], np.repeat(pos, 3, axis=1)[:, ::3]),  # strided
        (region.tolist(), [tuple(p) for p in pos]),
    ]
    for r, p in variants:
        assert dc.Scenario(r, p, density=fig7.density, name="paper-fig7") == fig7


@pytest.mark.parametrize(
    ("robots", "message"),
    [
        ([], "at least one robot"),
        (np.zeros((0, 2)), "at least one robot"),
        ([["a", "b"]], "shape (n, 2)"),
        ([[1 + 2j, 3]], "shape (n, 2)"),
        ([[1, 2, 3]], "shape (n, 2)"),
        ([1.0, 2.0], "shape (n, 2)"),
        ([[float("nan"), 1.0]], "not finite"),
    ],
)
def test_bad_robot_arrays_are_rejected_clearly(robots: Any, message: str) -> None:
    with pytest.raises(dc.ParameterError, match=message.replace("(", r"\(").replace(")", r"\)")):
        dc.Scenario(SQUARE, robots)


def test_zero_theta_small_theta_and_tiny_sigma_are_rejected_before_any_work() -> None:
    for kwargs, name in [({"theta": 1e-4}, "theta"), ({"sigma": 1e-9}, "sigma")]:
        with pytest.raises(dc.ParameterError) as e:
            dc.Scenario(SQUARE, [[5, 5]], **kwargs)
        assert e.value.parameter == name
    with pytest.raises(dc.ParameterError, match="limit"):
        dc.Scenario([[0, 0], [1e6, 0], [1e6, 1e6], [0, 1e6]], [[5, 5]], resolution=0.01)


# --- determinism -------------------------------------------------------------------------


def test_same_scenario_gives_bit_identical_results(fig7: dc.Scenario) -> None:
    a, b = dc.Simulation(fig7).run(), dc.Simulation(fig7).run()
    assert a.positions.tobytes() == b.positions.tobytes()
    assert a.headings.tobytes() == b.headings.tobytes()


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_results_do_not_depend_on_robot_order(fig7: dc.Scenario, seed: int) -> None:
    s = fig7.random_starts(6, seed) if seed else fig7
    perm = np.random.default_rng(seed).permutation(s.num_robots)
    shuffled = s.replace(robots=s.robot_positions[perm], headings=s.robot_headings[perm])
    a, b = dc.Simulation(s).run(), dc.Simulation(shuffled).run()
    assert a.iterations == b.iterations
    assert a.positions[:, perm].tobytes() == b.positions.tobytes()
    assert a.explored_cells.tobytes() == b.explored_cells.tobytes()


def test_mirror_symmetric_starts_give_one_run_in_either_order() -> None:
    """Exact ties of ownership go to the smaller position, not the lower index: this pair
    gave 67 against 61 iterations when ties went to robot 0 (issue 16)."""
    square = [[0, 0], [10, 0], [10, 10], [0, 10]]
    a = dc.Simulation(dc.Scenario(region=square, robots=[[3, 5], [7, 5]])).run()
    b = dc.Simulation(dc.Scenario(region=square, robots=[[7, 5], [3, 5]])).run()
    assert a.iterations == b.iterations == 67
    assert a.explored_cells.tobytes() == b.explored_cells.tobytes()
    assert a.positions.tobytes() == b.positions[:, ::-1].tobytes()


def test_batch_is_identical_on_one_and_two_threads(fig7: dc.Scenario) -> None:
    scenarios = [fig7.random_starts(5, seed) for seed in range(8)]
    one = dc.run_batch(scenarios, threads=1)
    two = dc.run_batch(scenarios, threads=2)
    for a, b, s in zip(one, two, scenarios):
        assert a.positions.tobytes() == b.positions.tobytes()
        assert a.positions.tobytes() == dc.Simulation(s).run().positions.tobytes()


def test_random_starts_are_reproducible_from_the_seed(fig7: dc.Scenario) -> None:
    a, b, c = fig7.random_starts(5, 11), fig7.random_starts(5, 11), fig7.random_starts(5, 12)
    assert a == b and a != c
    np.testing.assert_array_equal(a.robot_positions, b.robot_positions)


# --- concurrency -------------------------------------------------------------------------


def long_scenario() -> dc.Scenario:
    """Seconds of work: a fine grid, slow robots."""
    return dc.Scenario.preset("paper-fig7").replace(
        resolution=0.05,
        speed=0.01,
        vision_radius=0.3,
        stall_iterations=10**6,
        max_iterations=10**9,
    )


def test_simulations_in_several_threads_match_sequential_runs(fig7: dc.Scenario) -> None:
    scenarios = [fig7.random_starts(5, seed) for seed in range(6)]
    expected = [dc.Simulation(s).run().positions for s in scenarios]
    got: dict[int, np.ndarray] = {}

    def work(k: int) -> None:
        got[k] = dc.Simulation(scenarios[k]).run().positions

    threads = [threading.Thread(target=work, args=(k,)) for k in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(6):
        assert got[k].tobytes() == expected[k].tobytes()


@pytest.mark.latency
def test_run_releases_the_gil() -> None:
    sim = dc.Simulation(long_scenario())
    # About 0.2 s of work (3000 steps): a run that held the GIL would leave the counter
    # a tick or two; released, it ticks about once per ms, and still dozens of times
    # when the machine is loaded. (400 steps, 23 ms since the engine got faster, once
    # gave only 8 ticks on a loaded machine.)
    assert ticks_while(lambda: sim.run(max_steps=3000)) > 20  # the counter ran meanwhile


def _interrupt_run_after(delay: float) -> tuple[dc.Simulation, float]:
    """A long run interrupted by SIGINT after ``delay`` seconds: the simulation, and the
    seconds from the start until KeyboardInterrupt came."""
    sim = dc.Simulation(long_scenario())
    timer = threading.Timer(delay, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    waited = time.monotonic() - start
    timer.join()
    return sim, waited


def _interrupt_batch_after(delay: float) -> float:
    """Seconds until a long batch interrupted by SIGINT after ``delay`` seconds raised."""
    scenarios = [long_scenario()] * 4
    timer = threading.Timer(delay, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        dc.run_batch(scenarios, threads=2)
    timer.join()
    return time.monotonic() - start


@pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")
def test_ctrl_c_interrupts_run_and_the_simulation_stays_usable() -> None:
    sim, _ = _interrupt_run_after(0.3)
    k = sim.iteration
    assert k > 0 and sim.end_reason is None
    assert sim.step() is None and sim.iteration == k + 1
    assert sim.result().iterations == k + 1


@pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")
def test_ctrl_c_cancels_a_batch() -> None:
    _interrupt_batch_after(0.3)


@pytest.mark.latency
@pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")
def test_ctrl_c_is_answered_within_a_second() -> None:
    _, waited = _interrupt_run_after(0.3)
    assert waited < 0.3 + 1.0, f"run() took {waited:.2f} s to answer Ctrl-C"
    waited = _interrupt_batch_after(0.3)
    assert waited < 0.3 + 1.0, f"run_batch() took {waited:.2f} s to answer Ctrl-C"


def test_sharing_one_simulation_between_threads_is_refused_not_raced() -> None:
    sim = dc.Simulation(long_scenario())
    errors: list[BaseException] = []

    def work() -> None:
        try:
            sim.run(max_steps=3000)
        except RuntimeError as e:
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    # Either the runs took turns (6000 iterations, no error) or the second was refused
    # while the first held the simulation (3000 iterations, one error): never a mix.
    assert len(errors) in (0, 1)
    assert all("borrowed" in str(e) for e in errors)
    assert sim.iteration == 3000 * (2 - len(errors))


# --- review fixes ------------------------------------------------------------------------


def test_huge_counts_are_rejected_before_allocating(fig7: dc.Scenario) -> None:
    with pytest.raises(dc.ParameterError) as e:
        fig7.random_starts(10**12, 1)
    assert e.value.parameter == "count"
    with pytest.raises(dc.ParameterError) as e:
        dc._core.time_partition(SQUARE, [[1, 1], [2, 2]], repeats=10**15)
    assert e.value.parameter == "repeats"
    sim = dc.Simulation(fig7.replace(max_iterations=3))
    assert len(sim.profile(10**15)["total"]) == 3  # stops at the end, allocates as it goes


def test_huge_density_values_are_rejected_and_large_ones_run_like_uniform() -> None:
    base = dc.Scenario(SQUARE, [[2.1, 2.3], [7.3, 6.1]], resolution=0.5)
    with pytest.raises(dc.ParameterError) as e:
        base.replace(density=np.full(base.grid_shape, 1e308))
    assert e.value.parameter == "density.values"
    big = base.replace(density=np.full(base.grid_shape, 1e300))
    a, b = dc.Simulation(base).run(), dc.Simulation(big).run()
    assert np.all(np.isfinite(b.positions)) and b.end_reason == "complete"
    # a constant density weighs every frontier cell alike, whatever its value; rounding
    # differences (1e-13) may decide near-ties later on, so compare the first iterations
    np.testing.assert_allclose(a.positions[:10], b.positions[:10], atol=1e-9)


def test_motion_cut_with_robot_radius_matches_reference_for_close_robots() -> None:
    from discoverage import reference

    close = [
        [5.1497, 5.0417],
        [5.2826, 4.5154],
        [5.1026, 4.8115],
        [4.409, 4.9009],
        [5.0778, 4.4874],
        [5.0674, 4.7402],
        [4.7804, 5.3795],
    ]
    s = dc.Scenario(SQUARE, close, robot_radius=0.164, max_iterations=6)
    result = dc.Simulation(s).run()
    ref = reference.run(s.to_dict())
    np.testing.assert_allclose(result.positions, ref.positions, rtol=0, atol=1e-9)


def test_replace_headings_and_robot_dict_keys(fig7: dc.Scenario) -> None:
    s = fig7.replace(headings=[0.1, 0.2, 0.3, 0.4, 0.5])
    np.testing.assert_array_equal(s.robot_headings, [0.1, 0.2, 0.3, 0.4, 0.5])
    with pytest.raises(dc.ParameterError) as e:
        fig7.replace(headings=[0.1])
    assert e.value.parameter == "headings"
    with pytest.raises(dc.ParameterError) as e:
        dc.Scenario(SQUARE, [{"position": [1, 1], "headng": 1.5}])
    assert e.value.parameter == "robots.headng"


def test_toml_points_must_have_two_numbers_and_errors_name_their_key() -> None:
    # A file that does not fit the schema raises what a dict would: a ParameterError.
    base = "region = [[0,0],[4,0],[0,4]]\n[[robots]]\n"
    with pytest.raises(dc.ParameterError) as e:
        dc.Scenario.from_toml_str(base + "position = [1, 1, 99]\n")
    assert e.value.parameter == "robots.position"
    assert "at robots[0].position, line 3" in str(e.value)
    with pytest.raises(dc.ParameterError) as e:
        dc.Scenario.from_toml_str("max_iterations = -1\n" + base + "position = [1, 1]\n")
    assert e.value.parameter == "max_iterations"


def test_region_without_a_cell_centre_is_rejected() -> None:
    s = dc.Scenario([[0, 0], [0.1, 0], [0, 0.1]], [[0.01, 0.01]], resolution=1.0)
    with pytest.raises(dc.ParameterError) as e:
        dc.Simulation(s)
    assert e.value.parameter == "resolution"


def test_sweep_csv_writes_numpy_parameter_values_as_plain_numbers(fig7: dc.Scenario) -> None:
    from discoverage.sweep import run_sweep

    table = run_sweep(
        fig7.replace(max_iterations=3),
        {"theta": list(np.linspace(0.5, 0.6, 2)), "stay_in_cell": [np.bool_(True)]},
        progress=False,
    )
    text = table.to_csv()
    assert "np." not in text
    assert "0.5," in text and "true" in text


@pytest.mark.parametrize(
    ("call", "parameter"),
    [
        (lambda s: s.random_starts(-1, 0), "count"),
        (lambda s: s.random_starts(3, -5), "seed"),
        (lambda s: s.random_starts(3, 2**64), "seed"),
        (lambda s: dc.Simulation(s).run(max_steps=-1), "max_steps"),
        (lambda s: dc.Simulation(s).profile(-2), "steps"),
        (lambda s: dc.run_batch([s], threads=-1), "threads"),
        (lambda s: dc._core.time_partition(SQUARE, [[1, 1]], repeats=-1), "repeats"),
    ],
)
def test_negative_counts_raise_parameter_errors(
    fig7: dc.Scenario, call: Any, parameter: str
) -> None:
    with pytest.raises(dc.ParameterError) as e:
        call(fig7)
    assert e.value.parameter == parameter
