"""Reprs a reader can trust: Python's spelling (no Rust `Some(...)`), every setting shown."""

from __future__ import annotations

from conftest import GOLDEN

import discoverage as dc


def test_run_result_and_simulation_reprs_read_as_python() -> None:
    sim = dc.Simulation(dc.Scenario.preset("paper-fig7"))
    assert repr(sim) == (
        "Simulation(scenario='paper-fig7', iteration=0, explored=0.1635, end_reason=None)"
    )
    result = sim.run()
    iterations = GOLDEN["paper-fig7"]["iterations"]
    assert repr(result) == f"RunResult(iterations={iterations}, end_reason='complete')"
    assert "Some(" not in repr(sim)


def test_scenario_repr_shows_the_parameters() -> None:
    s = dc.Scenario.preset("paper-fig7").replace(theta=0.7, heading_mode="global")
    assert repr(s) == (
        "Scenario(name='paper-fig7', robots=5, region corners=7, density='gaussian_mixture', "
        "resolution=0.4, vision_radius=2, speed=0.4, theta=0.7, sigma=2, heading_mode='global')"
    )


def test_controller_exposes_and_shows_its_settings() -> None:
    c = dc.Controller(
        [[0, 0], [4, 0], [4, 4], [0, 4]], theta=0.6, neighbourhood=4, robot_radius=0.1
    )
    assert (c.theta, c.neighbourhood, c.robot_radius, c.stay_in_cell) == (0.6, 4, 0.1, True)
    assert (c.free_threshold, c.occupied_threshold) == (25, 65)
    assert c.region.shape == (4, 2)
    assert repr(c) == (
        "Controller(region corners=4, density='uniform', theta=0.6, sigma=2, speed=0.4, "
        "heading_mode='local', neighbourhood=4, stay_in_cell=True, robot_radius=0.1, "
        "free_threshold=25, occupied_threshold=65, partition='auto', paths='freespace')"
    )
    assert (c.partition, c.paths) == ("auto", "freespace")
