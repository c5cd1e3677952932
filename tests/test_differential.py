"""The engine against the plain numpy reference, number by number, for whole runs."""

from __future__ import annotations

import numpy as np
import pytest

import discoverage as dc
from discoverage import reference


def assert_same_run(result: dc.RunResult, ref: reference.ReferenceResult) -> None:
    assert result.end_reason == ref.end_reason
    assert result.iterations == ref.iterations
    np.testing.assert_array_equal(result.explored_cells, ref.explored_cells)
    np.testing.assert_array_equal(result.newly_explored[1:], ref.newly_explored)
    np.testing.assert_array_equal(result.frontier_cells, ref.frontier_cells)
    np.testing.assert_array_equal(result.fallback_robots[1:], ref.fallback)
    np.testing.assert_allclose(result.positions, ref.positions, rtol=0, atol=1e-6)


def test_paper_fig7_matches_reference_every_iteration(
    fig7: dc.Scenario, fig7_result: dc.RunResult
) -> None:
    ref = reference.run(fig7.to_dict())
    assert_same_run(fig7_result, ref)
    assert fig7_result.end_reason == "complete"
    # The headings agree too (both wrapped to (-pi, pi]).
    np.testing.assert_allclose(fig7_result.headings, ref.headings, rtol=0, atol=1e-6)


@pytest.mark.parametrize(
    "changes",
    [
        {"heading_mode": "global"},
        {"density": None},
        {"neighbourhood": 4},
        {"theta": 1.0, "sigma": 3.0},
        {"robot_radius": 0.3},
        {"stay_in_cell": False},
    ],
    ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()),
)
def test_paper_fig7_variants_match_reference(fig7: dc.Scenario, changes: dict) -> None:
    scenario = fig7.replace(**changes)
    result = dc.Simulation(scenario).run()
    assert_same_run(result, reference.run(scenario.to_dict()))


def test_crowd_with_robot_radius_matches_reference(fig7: dc.Scenario) -> None:
    """40 robots (more than the index's brute-force size, so the motion cut finds nearby
    robots through its buckets), some closer than 2 robot radii, where bisectors of robots
    that are not Voronoi neighbours bind too."""
    scenario = fig7.random_starts(40, 3, min_separation=0.5).replace(
        robot_radius=0.4, max_iterations=12
    )
    positions = scenario.robot_positions
    gaps = np.linalg.norm(positions[:, None] - positions[None], axis=-1)
    assert (gaps[np.triu_indices(40, 1)] < 0.8).any()
    result = dc.Simulation(scenario).run()
    assert_same_run(result, reference.run(scenario.to_dict()))


@pytest.mark.parametrize("name", ["paper-fig6", "paper-fig7f"])
def test_other_presets_match_reference(name: str) -> None:
    scenario = dc.Scenario.preset(name)
    result = dc.Simulation(scenario).run()
    assert_same_run(result, reference.run(scenario.to_dict()))


def test_symmetric_fig3_scene_matches_reference_up_to_its_mirror() -> None:
    """paper-fig3 is symmetric under the reflection (x, y) -> (4 - y, 4 - x). When the robot
    reaches the axis of symmetry the two mirror branches tie exactly, and differences of
    1e-9 rad decide which one a run takes: the engine and the reference then follow mirror
    images of each other, exploring exactly the same number of cells."""
    scenario = dc.Scenario.preset("paper-fig3")
    result = dc.Simulation(scenario).run()
    ref = reference.run(scenario.to_dict())
    assert result.end_reason == ref.end_reason == "complete"
    assert result.iterations == ref.iterations
    np.testing.assert_array_equal(result.explored_cells, ref.explored_cells)
    mirrored = 4.0 - ref.positions[..., ::-1]
    same = np.abs(result.positions - ref.positions).max(axis=(1, 2)) <= 1e-6
    mirror = np.abs(result.positions - mirrored).max(axis=(1, 2)) <= 1e-6
    assert np.all(same | mirror)
    if not same.all():  # one switch, from the same branch to the mirror image
        k = int(np.argmin(same))
        assert k > 0 and same[:k].all() and mirror[k:].all()


def test_objective_matches_reference() -> None:
    rng = np.random.default_rng(7)
    points = rng.uniform(-5, 5, size=(200, 2))
    weights = rng.uniform(0.1, 2.0, size=200)
    headings = np.linspace(-np.pi, np.pi, 97)
    p = np.array([0.3, -0.2])
    for theta, sigma in [(0.5, 2.0), (2.0, 1.5), (0.1, 4.0)]:
        np.testing.assert_allclose(
            dc.objective(p, headings, points, weights, theta, sigma),
            reference.objective(p, headings, points, weights, theta, sigma),
            rtol=1e-12,
            atol=1e-300,
        )
        np.testing.assert_allclose(
            dc.objective_derivative(p, headings, points, weights, theta, sigma),
            reference.objective_derivative(p, headings, points, weights, theta, sigma),
            rtol=1e-10,
            atol=1e-12,
        )
