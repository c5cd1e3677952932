"""Shared fixtures."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import discoverage as dc


def ticks_while(work: Callable[[], object]) -> int:
    """How often a second thread woke (about once per ms) while ``work`` ran: a call that
    holds the GIL leaves it a tick or two, one that releases it dozens even on a loaded
    machine."""
    ticks = 0
    stop = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    try:
        work()
    finally:
        stop.set()
        t.join()
    return ticks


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
