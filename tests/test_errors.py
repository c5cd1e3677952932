"""Each kind of core error arrives as its own class of discoverage.errors, never a bare one."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Callable

import pytest

import discoverage as dc
from discoverage import errors

SQUARE = [[0, 0], [4, 0], [4, 4], [0, 4]]


@pytest.mark.parametrize(
    ("call", "cls", "bases"),
    [
        (
            lambda _: dc.partition([[0, 0], [1, 1], [2, 2]], [[0.5, 0.5]]),
            errors.RegionError,
            (errors.InputError, ValueError),
        ),
        (
            lambda _: dc.Controller(SQUARE, theta=0.0),
            errors.ParameterError,
            (errors.InputError, ValueError),
        ),
        (
            lambda _: dc.Scenario.from_toml_str("region = [[0, 0]\n"),  # not TOML
            errors.ScenarioFileError,
            (errors.InputError, ValueError),
        ),
        (
            lambda _: dc.Scenario.preset("paper-fig99"),
            errors.UnknownPresetError,
            (errors.InputError, ValueError),
        ),
        (
            lambda tmp: dc.Scenario.from_toml(tmp / "missing.toml"),
            errors.DiscoverageIOError,
            (OSError,),
        ),
    ],
    ids=["region", "parameter", "scenario-file", "unknown-preset", "io"],
)
def test_each_core_error_kind_raises_exactly_its_class(
    tmp_path: Path, call: Callable[[Path], object], cls: type, bases: tuple[type, ...]
) -> None:
    with pytest.raises(errors.DiscoverageError) as e:
        call(tmp_path)
    assert type(e.value) is cls
    assert all(isinstance(e.value, b) for b in bases)
    assert str(e.value)  # the core's message, not empty


def test_parameter_and_key_travel_as_attributes() -> None:
    with pytest.raises(errors.ParameterError) as p:
        dc.Controller(SQUARE, occupied_threshold=10)
    assert p.value.parameter == "occupied_threshold"
    assert p.value.args[0].startswith("invalid parameter `occupied_threshold`")
    with pytest.raises(errors.ParameterError) as m:
        dc.Scenario.from_toml_str("region = [[0, 0], [1, 0], [0, 1]]\n")
    assert m.value.parameter == "robots"
    with pytest.raises(errors.ScenarioFileError) as s:
        dc.Scenario.from_toml_str('name = "x"\nregion = [[0, 0]\n')  # not TOML
    assert s.value.key == "region"


@pytest.mark.parametrize(
    ("internal_error", "expected"),
    [
        ("", "InternalError"),  # missing
        ("InternalError = 42", "discoverage.errors.InternalError is not an exception class"),
    ],
    ids=["missing", "not-a-class"],
)
def test_importing_discoverage_checks_that_every_class_exists(
    internal_error: str, expected: str
) -> None:
    # A stand-in for errors.py that lacks InternalError (or spoils it): the import of the
    # extension fails with a clear error, instead of a later raise failing.
    script = textwrap.dedent(
        f"""
        import sys, types
        stub = types.ModuleType("discoverage.errors")
        for name in ["RegionError", "ParameterError", "ScenarioFileError",
                     "UnknownPresetError", "DiscoverageIOError"]:
            setattr(stub, name, type(name, (Exception,), {{}}))
        exec({internal_error!r}, stub.__dict__)
        sys.modules["discoverage.errors"] = stub
        try:
            import discoverage
        except (AttributeError, TypeError) as e:
            print(type(e).__name__, e)
        else:
            print("imported")
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=60
    ).stdout
    assert expected in out
    assert "imported" not in out
