"""The domains of the values the Python layer takes itself, checked in one place.

The engine checks every scenario parameter (in Rust). Around it, the command line, the
sweeps, the reproduction and the bench take a few values of their own before any reaches
the engine: counts (robots, runs, repeats, frames per second), iteration limits, thread
counts and seeds. Each domain is defined here once, so that every module accepts the same
values and says the same thing about the others: a
:class:`~discoverage.errors.ParameterError` whose message starts with the parameter's name
and whose ``parameter`` attribute is that name. The command line uses the same domains as
``argparse`` types (:meth:`WholeNumbers.argument`), so a bad option exits with status 2
and the same reason.

>>> from discoverage import checks
>>> checks.positive_int(3, "robots")
3
>>> checks.threads(None) is None
True
>>> checks.seed_range("2:5")
[2, 3, 4]
"""

from __future__ import annotations

import argparse
import numbers
from dataclasses import dataclass

from discoverage.errors import ParameterError

__all__ = [
    "MAX_RUNS",
    "NONNEGATIVE",
    "POSITIVE",
    "SEEDS",
    "WholeNumbers",
    "nonnegative_int",
    "output_path",
    "positive_int",
    "seed",
    "seed_range",
    "threads",
]


@dataclass(frozen=True)
class WholeNumbers:
    """The whole numbers from ``minimum`` to ``maximum`` (None: no upper bound). Python
    ints and numpy integers belong to it; bools, floats and strings do not."""

    minimum: int
    maximum: int | None = None

    def reason(self, value: object) -> str | None:
        """Why ``value`` is not in the domain, or None when it is."""
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            return f"must be a whole number, got {value!r}"
        v = int(value)
        if self.maximum is not None and not self.minimum <= v <= self.maximum:
            return f"must be a whole number from {self.minimum} to {self._top()}, got {v}"
        if v < self.minimum:
            return f"must be at least {self.minimum}, got {v}"
        return None

    def check(self, value: object, name: str) -> int:
        """``value`` as an int, or a :class:`ParameterError` naming ``name``."""
        why = self.reason(value)
        if why is not None:
            raise ParameterError(f"{name}: {why}", name)
        assert isinstance(value, numbers.Integral)
        return int(value)

    def argument(self, text: str) -> int:
        """An ``argparse`` type: the option's text as a whole number of this domain
        (argparse names the option in its message and exits with status 2)."""
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        why = self.reason(value)
        if why is not None:
            raise argparse.ArgumentTypeError(why)
        return value

    def _top(self) -> str:
        return "2**64 - 1" if self.maximum == 2**64 - 1 else str(self.maximum)


#: Counts: robots, runs, repeats, threads, values, frames per second, grid sides.
POSITIVE = WholeNumbers(1)
#: Limits that may be zero: iterations.
NONNEGATIVE = WholeNumbers(0)
#: Seeds of :meth:`Scenario.random_starts` (the engine's SplitMix64 takes 64 bits).
SEEDS = WholeNumbers(0, 2**64 - 1)
#: The most runs of one sweep on the command line, and so the most seeds of ``--seeds`` and
#: values of one ``--param``: the scenarios and results of a sweep are all held in memory.
MAX_RUNS = 100_000


def positive_int(value: object, name: str) -> int:
    """A count: a whole number >= 1."""
    return POSITIVE.check(value, name)


def nonnegative_int(value: object, name: str) -> int:
    """A limit: a whole number >= 0."""
    return NONNEGATIVE.check(value, name)


def seed(value: object, name: str = "seed") -> int:
    """A seed: a whole number from 0 to 2**64 - 1."""
    return SEEDS.check(value, name)


def threads(value: object, name: str = "threads") -> int | None:
    """A thread count: None (all cores) or a whole number >= 1."""
    return None if value is None else POSITIVE.check(value, name)


def seed_range(spec: str, name: str = "seeds") -> list[int]:
    """Seeds written as ``N`` (seeds 0..N-1), ``A:B`` (A..B-1) or a comma list; at most
    :data:`MAX_RUNS` of them."""
    spec = spec.strip()

    def at_most(count: int) -> None:
        if count > MAX_RUNS:
            raise ParameterError(
                f"{name}: {spec!r} is {count} seeds; at most {MAX_RUNS} seeds in one sweep",
                name,
            )

    def whole(text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise ParameterError(
                f"{name}: {spec!r} is not N, A:B or a comma list of whole numbers", name
            ) from None

    if ":" in spec:
        a, _, b = spec.partition(":")
        lo, hi = whole(a), whole(b)
        if hi <= lo or lo < 0:
            raise ParameterError(
                f"{name}: {spec!r} is not an interval A:B of seeds with 0 <= A < B", name
            )
        seed(hi - 1, name)
        at_most(hi - lo)
        return list(range(lo, hi))
    if "," in spec:
        seeds = [seed(whole(x), name) for x in spec.split(",") if x.strip()]
        at_most(len(seeds))
        return seeds
    count = positive_int(whole(spec), name)
    at_most(count)
    return list(range(count))


def output_path(text: str) -> str:
    """An ``argparse`` type for an output path (``--out``): not empty (which would name the
    current folder without saying so) and without a NUL character."""
    if not text:
        raise argparse.ArgumentTypeError("must not be empty (write . for the current folder)")
    if "\0" in text:
        raise argparse.ArgumentTypeError(f"must not contain a NUL character, got {text!r}")
    return text
