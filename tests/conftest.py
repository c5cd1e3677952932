"""Shared fixtures."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import discoverage as dc

#: The engine's numbers for the paper presets (tests/golden.toml).
GOLDEN: dict[str, Any] = tomllib.loads(
    (Path(__file__).parent / "golden.toml").read_text(encoding="utf-8")
)


@pytest.fixture(scope="session")
def golden() -> dict[str, Any]:
    return GOLDEN


@pytest.fixture(scope="session")
def fig7() -> dc.Scenario:
    return dc.Scenario.preset("paper-fig7")


@pytest.fixture(scope="session")
def fig7_result(fig7: dc.Scenario) -> dc.RunResult:
    return dc.Simulation(fig7).run()
