"""The Python API: scenarios, simulations, results, the objective and the controller."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import GOLDEN

import discoverage as dc

PAPER_REGION = [[0, 0], [2, 8], [6, 15], [15, 14], [19, 12], [20, 10], [14, 0]]


def shoelace(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


# --- scenarios ---------------------------------------------------------------------------


def test_presets_are_the_papers_figures_then_the_maps() -> None:
    names = [name for name, _ in dc.presets()]
    assert names[:4] == ["paper-fig3", "paper-fig6", "paper-fig7", "paper-fig7f"]
    assert all(name.startswith("explore-") for name in names[4:])


def test_paper_fig7_preset_has_the_papers_parameters(fig7: dc.Scenario) -> None:
    np.testing.assert_array_equal(
        fig7.robot_positions, [[8, 7], [9, 6], [10, 9], [10, 10], [11, 9]]
    )
    np.testing.assert_array_equal(fig7.robot_headings, np.zeros(5))
    np.testing.assert_array_equal(fig7.region, PAPER_REGION)
    assert (fig7.theta, fig7.sigma, fig7.vision_radius) == (0.5, 2.0, 2.0)
    assert (fig7.resolution, fig7.speed, fig7.heading_mode) == (0.4, 0.4, "local")
    assert fig7.density["kind"] == "gaussian_mixture"
    np.testing.assert_array_equal(fig7.density["centres"], [[6, 11], [3, 3], [8, 1], [15, 6]])
    assert (fig7.density["sigma"], fig7.density["scale"]) == (3.0, 3.0)
    assert fig7.grid_shape == (38, 50)
    assert fig7.time_optimal_rate == pytest.approx(50.0)
    assert dc.Scenario.preset("paper-fig7f").density == {"kind": "uniform"}


@pytest.mark.parametrize("name", [n for n, _ in dc.presets()])
def test_preset_round_trips_through_toml_text_and_file(name: str, tmp_path: Path) -> None:
    s = dc.Scenario.preset(name)
    assert dc.Scenario.from_toml_str(s.to_toml()) == s
    path = tmp_path / f"{name}.toml"
    path.write_text(s.to_toml())
    assert dc.Scenario.from_toml(path) == s
    assert dc.Scenario.from_dict(s.to_dict()) == s


def test_scenario_from_keywords_equals_the_preset(fig7: dc.Scenario) -> None:
    s = dc.Scenario(
        PAPER_REGION,
        [[8, 7], [9, 6], [10, 9], [10, 10], [11, 9]],
        name="paper-fig7",
        density={
            "kind": "gaussian_mixture",
            "centres": [[6, 11], [3, 3], [8, 1], [15, 6]],
            "sigma": 3.0,
            "scale": 3.0,
        },
    )
    assert s == fig7


def test_replace_changes_only_the_named_parameters(fig7: dc.Scenario) -> None:
    s = fig7.replace(theta=0.8, heading_mode="global")
    assert (s.theta, s.heading_mode, s.sigma) == (0.8, "global", 2.0)
    assert fig7.theta == 0.5
    moved = fig7.replace(robots=[[5, 5], [12, 4]])
    assert moved.num_robots == 2
    np.testing.assert_array_equal(moved.robot_headings, [0, 0])


def test_toml_file_with_only_region_and_robots_takes_paper_defaults() -> None:
    s = dc.Scenario.from_toml_str(
        "region = [[0, 0], [10, 0], [10, 10], [0, 10]]\n[[robots]]\nposition = [5, 5]\n"
    )
    assert (s.resolution, s.vision_radius, s.theta, s.sigma, s.speed) == (0.4, 2.0, 0.5, 2.0, 0.4)
    assert s.density == {"kind": "uniform"}
    assert (s.max_iterations, s.stall_iterations, s.neighbourhood) == (1000, 100, 8)


def test_grid_density_of_ones_runs_like_uniform() -> None:
    uniform = dc.Scenario.preset("paper-fig7f")
    ones = uniform.replace(density=np.ones(uniform.grid_shape))
    a, b = dc.Simulation(uniform).run(), dc.Simulation(ones).run()
    assert a.iterations == b.iterations == 52
    # The same run to rounding: a uniform density sums a row in closed form, a grid density
    # cell by cell (the fallback's centroids differ in their last bits).
    np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-12)
    assert dc.Scenario.from_toml_str(ones.to_toml()) == ones


# --- simulation --------------------------------------------------------------------------


def test_step_advances_one_iteration_and_exposes_state(fig7: dc.Scenario) -> None:
    sim = dc.Simulation(fig7)
    assert sim.iteration == 0 and sim.end_reason is None
    states0 = sim.states
    assert states0.shape == (38, 50) and states0.dtype == np.uint8
    assert sim.cells_in_region == int(np.count_nonzero(states0 != dc.OBSTACLE))
    assert sim.step() is None
    assert sim.iteration == 1
    states1 = sim.states
    # explored only grows; states0 was a snapshot
    assert np.all(states1[states0 == dc.FREE] == dc.FREE)
    assert np.count_nonzero(states1 == dc.FREE) > np.count_nonzero(states0 == dc.FREE)
    np.testing.assert_allclose(np.linalg.norm(sim.positions - fig7.robot_positions, axis=1), 0.4)
    assert sim.positions.shape == (5, 2) and sim.headings.shape == (5,)


def test_frontier_cells_are_unknown_cells_next_to_free_ones(fig7: dc.Scenario) -> None:
    sim = dc.Simulation(fig7)
    for _ in range(5):
        sim.step()
    s = sim.states
    free = np.pad(s == dc.FREE, 1)
    touches = np.zeros_like(s, dtype=bool)
    ny, nx = s.shape
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            touches |= free[1 + dy : 1 + dy + ny, 1 + dx : 1 + dx + nx]
    expected = np.flatnonzero(((s == dc.UNKNOWN) | (s == dc.FRONTIER)) & touches)
    np.testing.assert_array_equal(sim.frontier_indices, expected)
    np.testing.assert_array_equal(np.flatnonzero(s == dc.FRONTIER), expected)
    # owners: nearest robot to each frontier centre, ties to the lowest index
    d = np.linalg.norm(sim.frontier[:, None, :] - sim.positions[None, :, :], axis=2)
    np.testing.assert_array_equal(sim.frontier_owners, np.argmin(d, axis=1))


def test_voronoi_cells_partition_the_region(fig7: dc.Scenario) -> None:
    sim = dc.Simulation(fig7)
    for _ in range(10):
        sim.step()
    cells = sim.voronoi_cells
    assert len(cells) == 5
    assert sum(shoelace(c) for c in cells) == pytest.approx(
        shoelace(np.array(PAPER_REGION[::-1], float)), rel=1e-9
    )
    for i, cell in enumerate(cells):
        assert shoelace(cell) > 0  # counter-clockwise
        p = sim.positions[i]
        for a, b in zip(cell, np.roll(cell, -1, axis=0)):
            assert (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= -1e-9


def test_run_result_arrays_and_summary(fig7: dc.Scenario, fig7_result: dc.RunResult) -> None:
    r = fig7_result
    k = r.iterations
    assert r.end_reason == "complete"
    assert r.explored_fraction.shape == (k + 1,) and r.positions.shape == (k + 1, 5, 2)
    assert r.headings.shape == (k + 1, 5)
    assert r.explored_fraction[-1] == 1.0
    assert np.all(np.diff(r.explored_cells.astype(np.int64)) >= 0)
    np.testing.assert_array_equal(np.cumsum(r.newly_explored), r.explored_cells)
    assert r.explored_cells[-1] == r.cells_in_region == GOLDEN["paper-fig7"]["cells_in_region"]
    s = r.summary
    assert s["iterations"] == k and s["iterations_to_100"] == k
    assert s["iterations_to_90"] <= s["iterations_to_95"] <= s["iterations_to_98"] <= k
    first98 = int(np.argmax(r.explored_fraction >= 0.98))
    assert s["iterations_to_98"] == first98
    assert s["mean_newly_explored"] == pytest.approx(r.newly_explored[1:].mean())
    assert s["time_optimal_rate"] == pytest.approx(50.0)
    steps = np.linalg.norm(np.diff(r.positions, axis=0), axis=2)
    np.testing.assert_allclose(s["path_lengths"], steps.sum(axis=0))
    assert np.all(steps <= 0.4 + 1e-12)
    pair = min(
        np.linalg.norm(r.positions[:, i] - r.positions[:, j], axis=1).min()
        for i in range(5)
        for j in range(i + 1, 5)
    )
    assert s["min_distance"] == pytest.approx(pair)
    np.testing.assert_allclose(r.min_distance.min(), pair)


def test_run_respects_max_steps_and_iteration_limit(fig7: dc.Scenario) -> None:
    sim = dc.Simulation(fig7)
    r = sim.run(max_steps=7)
    assert r.iterations == 7 and r.end_reason is None and sim.iteration == 7
    limited = dc.Simulation(fig7.replace(max_iterations=12)).run()
    assert limited.iterations == 12 and limited.end_reason == "max_iterations"


def test_stall_is_reported_not_looped() -> None:
    # A robot that cannot move (speed tiny) in a big region explores nothing new.
    s = dc.Scenario(
        [[0, 0], [30, 0], [30, 30], [0, 30]], [[15, 15]], speed=1e-6, stall_iterations=5
    )
    r = dc.Simulation(s).run()
    assert r.end_reason == "stalled"
    assert r.iterations == 5


# --- objective ---------------------------------------------------------------------------


def fig3_frontier() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    scenario = dc.Scenario.preset("paper-fig3")
    sim = dc.Simulation(scenario)
    pts = sim.frontier
    c = np.array([[1.0, 3.0], [3.0, 1.0]])
    phi = np.exp(-((pts[:, None, :] - c[None]) ** 2).sum(axis=2) / 2.0).sum(axis=1)
    return sim.positions[0], pts, phi * scenario.resolution**2


def test_fig3_objective_has_maxima_at_3pi4_and_minus_pi4() -> None:
    p, pts, w = fig3_frontier()
    h = np.linspace(-np.pi, np.pi, 3601)
    H = dc.objective(p, h, pts, w, theta=0.5, sigma=2.0)
    # two equal maxima (the scene is symmetric), at -pi/4 and 3pi/4
    peaks = h[1:-1][(H[1:-1] > H[:-2]) & (H[1:-1] >= H[2:])]
    np.testing.assert_allclose(sorted(peaks), [-np.pi / 4, 3 * np.pi / 4], atol=2e-3)
    a = dc.best_heading(p, pts, w, previous=-1.0, theta=0.5, heading_mode="local")
    b = dc.best_heading(p, pts, w, previous=2.0, theta=0.5, heading_mode="local")
    assert a == pytest.approx(-np.pi / 4, abs=1e-6)
    assert b == pytest.approx(3 * np.pi / 4, abs=1e-6)
    g = dc.best_heading(p, pts, w, previous=2.0, theta=0.5, heading_mode="global")
    assert g == pytest.approx(3 * np.pi / 4, abs=1e-6)


def test_objective_derivative_matches_finite_differences() -> None:
    p, pts, w = fig3_frontier()
    h = np.linspace(-3.0, 3.0, 61)
    e = 1e-6
    fd = (dc.objective(p, h + e, pts, w) - dc.objective(p, h - e, pts, w)) / (2 * e)
    np.testing.assert_allclose(dc.objective_derivative(p, h, pts, w), fd, atol=1e-7)


def test_far_frontier_keeps_a_heading_where_the_raw_objective_underflows() -> None:
    # two frontier points 5 km away, 0.2 rad apart: the maximum lies midway by symmetry
    angles = np.array([-0.9, -0.7])
    pts = 5000.0 * np.column_stack([np.cos(angles), np.sin(angles)])
    w = np.ones(2)
    assert dc.objective([0, 0], [-0.8], pts, w)[0] == 0.0
    h = dc.best_heading([0, 0], pts, w, previous=2.0)
    assert h == pytest.approx(-0.8, abs=1e-9)


# --- controller --------------------------------------------------------------------------


def to_occupancy(states: np.ndarray) -> np.ndarray:
    occ = np.full(states.shape, -1, dtype=np.int8)
    occ[states == dc.FREE] = 0
    occ[states == dc.OBSTACLE] = 100
    return occ


def test_controller_on_a_ros_grid_decides_as_the_simulation(fig7: dc.Scenario) -> None:
    sim = dc.Simulation(fig7)
    for _ in range(20):
        sim.step()
    ctrl = dc.Controller(fig7.region, density=fig7.density)
    d = ctrl.decide(
        to_occupancy(sim.states), sim.origin, sim.resolution, sim.positions, sim.headings
    )
    np.testing.assert_array_equal(d.frontier, sim.frontier)
    sim.step()
    np.testing.assert_array_equal(d.headings, sim.headings)
    np.testing.assert_array_equal(d.next_positions, sim.positions)
    np.testing.assert_array_equal(d.fallback, sim.fallback)
    assert d.targets.shape == (5, 2) and len(d.voronoi_cells) == 5


def test_controller_falls_back_to_the_centroid_without_frontier() -> None:
    region = [[0, 0], [4, 0], [4, 4], [0, 4]]
    ctrl = dc.Controller(region, speed=0.5)
    occ = np.zeros((10, 10), dtype=np.int8)  # all free: no frontier
    d = ctrl.decide(occ, (0.0, 0.0), 0.4, [[1.0, 1.0], [3.0, 3.0]], [0.0, 0.0])
    assert d.fallback.tolist() == [True, True]
    # cell of robot 0 is the lower-left triangle x + y <= 4: centroid of its grid cells
    c = (np.arange(10) + 0.5) * 0.4
    X, Y = np.meshgrid(c, c)
    mine = (X - 1) ** 2 + (Y - 1) ** 2 <= (X - 3) ** 2 + (Y - 3) ** 2
    np.testing.assert_allclose(d.targets[0], [X[mine].mean(), Y[mine].mean()], atol=1e-12)
    step = d.next_positions[0] - [1.0, 1.0]
    assert np.linalg.norm(step) == pytest.approx(min(0.5, np.linalg.norm(d.targets[0] - 1.0)))


def test_controller_reads_occupancy_thresholds() -> None:
    region = [[0, 0], [4, 0], [4, 4], [0, 4]]
    ctrl = dc.Controller(region)
    occ = np.full((10, 10), -1, dtype=np.int16)
    occ[:, :3] = 10  # free (<= 25)
    occ[:, 3] = 50  # uncertain: unknown
    occ[:, 4] = 90  # occupied
    d = ctrl.decide(occ, (0, 0), 0.4, [[0.5, 2.0]])
    # frontier = unknown cells next to free: the uncertain column x = 3 only
    np.testing.assert_allclose(sorted(set(d.frontier[:, 0].round(6))), [1.4])
    assert d.fallback.tolist() == [False]
    assert abs(d.headings[0]) < np.pi / 2  # heads toward the frontier at +x


@pytest.mark.parametrize(
    ("occupancy", "message"),
    [
        (np.zeros((4, 4), dtype=np.float64), "integer"),
        (np.full((4, 4), 101, dtype=np.int16), "-1 or 0..=100"),
        (np.full((4, 4), -2, dtype=np.int16), "-1 or 0..=100"),
        (np.zeros(4, dtype=np.int8), "2-D"),
        (np.zeros((0, 0), dtype=np.int8), "at least one cell"),  # once named `grid`
    ],
)
def test_controller_rejects_bad_occupancy(occupancy: np.ndarray, message: str) -> None:
    ctrl = dc.Controller([[0, 0], [4, 0], [4, 4], [0, 4]])
    with pytest.raises(dc.ParameterError, match=message) as e:
        ctrl.decide(occupancy, (0, 0), 1.0, [[1.0, 1.0]])
    assert e.value.parameter == "occupancy"
    assert isinstance(e.value, ValueError)


# --- errors ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"theta": 0.0}, "theta"),
        ({"sigma": -1.0}, "sigma"),
        ({"vision_radius": float("nan")}, "vision_radius"),
        ({"speed": 0}, "speed"),
        ({"resolution": -0.4}, "resolution"),
        ({"resolution": 1e-6}, "resolution"),
        ({"heading_mode": "best"}, "heading_mode"),
        ({"neighbourhood": 6}, "neighbourhood"),
        ({"robots": [[100.0, 100.0]]}, "robots.position"),
        ({"robots": [[5.0, 5.0], [5.0, 5.0]]}, "robots.position"),
        ({"robots": [[5.0, 5.0, 1.0]]}, "robots"),
        ({"robot_radius": -1.0}, "robot_radius"),
        ({"density": np.ones((3, 3))}, "density.values"),
        ({"density": {"kind": "gaussian_mixture", "centres": [[1, 1]]}}, "density.sigma"),
        ({"thetaa": 1.0}, "thetaa"),
    ],
)
def test_bad_parameters_raise_parameter_error_naming_them(kwargs: dict, parameter: str) -> None:
    args = {"robots": [[5.0, 5.0]], **kwargs}
    with pytest.raises(dc.ParameterError) as e:
        dc.Scenario([[0, 0], [10, 0], [10, 10], [0, 10]], **args)
    assert e.value.parameter == parameter
    assert parameter in str(e.value)


@pytest.mark.parametrize(
    "region",
    [
        [[0, 0], [1, 0]],
        [[0, 0], [2, 0], [1, 0.1], [2, 2], [0, 2]],  # reflex corner
        [[0, 0], [1, 0], [2, 0], [1, 1]],  # collinear corners
        [[0, 0], [1, 0], [1, 0], [0, 1]],  # repeated corner
        [[0, 0], [2, 1], [0, 2], [2, 2], [1, -1]],  # self-intersecting
    ],
)
def test_bad_regions_raise_region_error(region: list) -> None:
    with pytest.raises(dc.RegionError, match="region"):
        dc.Scenario(region, [[0.5, 0.5]])


def test_scenario_file_errors_name_the_key(tmp_path: Path) -> None:
    # A key missing from a file is the same mistake as from a dict: a ParameterError.
    with pytest.raises(dc.ParameterError) as p:
        dc.Scenario.from_toml_str("region = [[0, 0], [1, 0], [0, 1]]\n")
    assert p.value.parameter == "robots"
    with pytest.raises(dc.ScenarioFileError) as e:
        dc.Scenario.from_toml_str("region = [[0, 0], [1, 0]\n")
    assert e.value.key == "region"
    with pytest.raises(dc.UnknownPresetError, match="paper-fig7"):
        dc.Scenario.preset("paper-fig8")
    with pytest.raises(dc.DiscoverageIOError):
        dc.Scenario.from_toml(tmp_path / "missing.toml")


def test_objective_over_no_frontier_is_zero_not_minus_zero() -> None:
    empty = np.zeros((0, 2))
    for f in (dc.objective, dc.objective_derivative):
        h = f([0.0, 0.0], [0.0, 1.0], empty, np.zeros(0))
        assert h.tolist() == [0.0, 0.0]
        assert not np.signbit(h).any()


def test_time_optimal_rate_of_decimal_settings_is_exact(golden: dict[str, Any]) -> None:
    fig7 = dc.Scenario.preset("paper-fig7")
    assert fig7.time_optimal_rate == golden["paper-fig7"]["time_optimal_rate"] == 50.0
    assert dc.Simulation(fig7).run(max_steps=1).summary["time_optimal_rate"] == 50.0
    # 2 N v r / A in general: 2 * 3 * 0.3 * 1.5 / 0.25**2
    other = fig7.replace(robots=fig7.robot_positions[:3], speed=0.3, vision_radius=1.5)
    assert other.replace(resolution=0.25).time_optimal_rate == pytest.approx(43.2, rel=1e-15)


def test_run_batch_reports_each_count_once_and_the_end_once() -> None:
    s = dc.Scenario.preset("paper-fig3").replace(max_iterations=5)
    seen: list[tuple[int, int]] = []
    dc.run_batch([s] * 3, threads=1, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (3, 3) and seen.count((3, 3)) == 1
    counts = [d for d, _ in seen]
    assert counts == sorted(set(counts))  # increasing, no count twice


def test_random_starts_can_take_the_papers_initial_heading() -> None:
    fig7 = dc.Scenario.preset("paper-fig7")
    drawn = fig7.random_starts(5, 3)
    paper = fig7.random_starts(5, 3, heading=0.0)
    np.testing.assert_array_equal(paper.robot_positions, drawn.robot_positions)
    assert paper.robot_headings.tolist() == [0.0] * 5
    assert len(set(drawn.robot_headings.tolist())) == 5  # random headings by default
    assert fig7.random_starts(5, 3, heading=1.5).robot_headings.tolist() == [1.5] * 5
    with pytest.raises(dc.ParameterError) as e:
        fig7.random_starts(5, 3, heading=float("nan"))
    assert e.value.parameter == "heading"
