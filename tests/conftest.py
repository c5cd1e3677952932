"""Shared fixtures."""

from __future__ import annotations

import pytest

import discoverage as dc


@pytest.fixture(scope="session")
def fig7() -> dc.Scenario:
    return dc.Scenario.preset("paper-fig7")


@pytest.fixture(scope="session")
def fig7_result(fig7: dc.Scenario) -> dc.RunResult:
    return dc.Simulation(fig7).run()
