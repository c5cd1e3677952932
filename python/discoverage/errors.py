"""The exception classes of discoverage.

Every error raised by the library is a :class:`DiscoverageError`. Errors caused by bad input
(a value, an array, a scenario file) are also :class:`ValueError`, so ``except ValueError``
catches them too. ``docs/errors.md`` lists what raises each class.

The Rust bindings raise these very classes: ``discoverage._core`` declares each one it raises
(``RegionError``, ``ParameterError``, ``ScenarioFileError``, ``UnknownPresetError``,
``DiscoverageIOError``, ``InternalError``) as a Rust type and checks, when it is imported,
that this module defines them all. Renaming one here fails that import.
"""

from __future__ import annotations

__all__ = [
    "DiscoverageError",
    "DiscoverageIOError",
    "ExecutorError",
    "InputError",
    "InternalError",
    "ParameterError",
    "RegionError",
    "ScenarioFileError",
    "UnknownPresetError",
]


class DiscoverageError(Exception):
    """Root of every exception raised by discoverage."""


class InputError(DiscoverageError, ValueError):
    """Bad input: the message names the parameter and the rule it breaks."""


class RegionError(InputError):
    """The region's corners do not describe a convex polygon."""


class ParameterError(InputError):
    """A parameter is out of its domain. ``parameter`` is its name."""

    def __init__(self, message: str, parameter: str = "") -> None:
        super().__init__(message)
        self.parameter = parameter


class ScenarioFileError(InputError):
    """A scenario file (TOML) is malformed or incomplete. ``key`` names the offending key."""

    def __init__(self, message: str, key: str = "") -> None:
        super().__init__(message)
        self.key = key


class UnknownPresetError(InputError):
    """No preset has that name."""


class DiscoverageIOError(DiscoverageError, OSError):
    """A file could not be read or written."""


class InternalError(DiscoverageError):
    """A bug in discoverage (a Rust panic caught at the boundary). Please report it."""


class ExecutorError(DiscoverageError):
    """The executor of a sweep or comparison could not run the chunks: the scheduler cannot
    be reached, a worker lacks discoverage or has another version than this process, or a
    worker died. The chunks finished before are saved (with ``out``): a resume runs the
    rest (``docs/sweeps.md``)."""
