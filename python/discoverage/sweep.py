"""Sweeps and batches: many runs of one scenario over parameters, seeds and start positions.

A sweep is a pure-Python expansion of a parameter grid (and of seeded random start
configurations, or given ones) into a list of scenarios, one call of
:func:`discoverage.run_batch` (Rust, rayon, all cores, GIL released, Ctrl-C safe) and a table
of the results. A run's numbers do not depend on the thread count, and random starts come
from a seed, so a sweep gives the same table every time, on any number of threads.

>>> import discoverage as dc
>>> from discoverage.sweep import run_sweep
>>> table = run_sweep(
...     dc.Scenario.preset("paper-fig7"), params={"theta": [0.5, 0.75, 1.0]}, progress=False
... )
>>> table.stats("iterations").n
3
>>> csv_text = table.to_csv()
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
import sys
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Callable, Union

import numpy as np
import numpy.typing as npt

from discoverage import _core, checks
from discoverage.atomic import write_outputs
from discoverage.errors import InputError

__all__ = [
    "METRICS",
    "ProgressBar",
    "Stats",
    "SweepResult",
    "expand",
    "metrics",
    "parse_values",
    "run_scenarios",
    "run_sweep",
]

#: The per-run columns of a sweep table, after the columns that say which run it is.
METRICS = (
    "end_reason",
    "iterations",
    "explored_fraction",
    "iterations_to_90",
    "iterations_to_95",
    "iterations_to_98",
    "iterations_to_100",
    "mean_newly_explored",
    "mean_newly_explored_1_20",
    "min_distance",
)

Progress = Union[bool, Callable[[int, int], object], None]


# --------------------------------------------------------------------------------------------
# Expansion of a sweep into scenarios
# --------------------------------------------------------------------------------------------


def expand(
    base: _core.Scenario,
    params: Mapping[str, Sequence[Any]] | None = None,
    *,
    seeds: Sequence[int] | None = None,
    robots: int | None = None,
    min_separation: float | None = None,
    starts: Sequence[npt.ArrayLike] | None = None,
    start_heading: float | None = None,
) -> list[tuple[dict[str, Any], _core.Scenario]]:
    """Every combination of the ``params`` values (the first name varies slowest) with every
    start configuration: the base's own, or ``robots`` robots (default: as many as the base
    has) at seeded random positions for each of ``seeds`` (:meth:`Scenario.random_starts`;
    random headings, or every robot at ``start_heading``: 0.0 is the paper's start), or
    each of the given ``starts`` ((n, 2) positions, headings 0). Returns (row, scenario) pairs;
    a row names the run: ``run`` (its index), the parameter values, then ``seed`` or
    ``start`` when starts vary."""
    if seeds is not None and starts is not None:
        raise InputError("seeds, starts: give one of them, not both")
    if start_heading is not None and seeds is None:
        raise InputError("start_heading: only with seeds (random start configurations)")
    params = dict(params or {})
    for name, values in params.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
            raise InputError(f"params.{name}: must be a list of values, got {values!r}")
        if len(values) == 0:
            raise InputError(f"params.{name}: needs at least one value")
    configs: list[tuple[dict[str, Any], Callable[[_core.Scenario], _core.Scenario]]]
    if seeds is not None:
        count = base.num_robots if robots is None else checks.positive_int(robots, "robots")

        def seeded(seed: int) -> Callable[[_core.Scenario], _core.Scenario]:
            return lambda s: s.random_starts(count, seed, min_separation, start_heading)

        checked = [checks.seed(seed, "seeds") for seed in seeds]
        configs = [({"seed": seed}, seeded(seed)) for seed in checked]
    elif starts is not None:

        def placed(p: npt.ArrayLike) -> Callable[[_core.Scenario], _core.Scenario]:
            arr = np.asarray(p, dtype=float).reshape(-1, 2)
            return lambda s: s.replace(robots=arr.tolist())

        configs = [({"start": j}, placed(p)) for j, p in enumerate(starts)]
    else:
        if robots is not None:
            raise InputError("robots: only with seeds (random start configurations)")
        configs = [({}, lambda s: s)]
    names = list(params)
    out: list[tuple[dict[str, Any], _core.Scenario]] = []
    for combo in itertools.product(*(params[n] for n in names)):
        changed = base.replace(**dict(zip(names, combo))) if names else base
        for labels, place in configs:
            row: dict[str, Any] = {"run": len(out), **dict(zip(names, combo)), **labels}
            out.append((row, place(changed)))
    return out


def parse_values(spec: str) -> list[Any]:
    """A command-line list of values: ``start:stop:count`` (``count`` evenly spaced values,
    both ends included), or values separated by commas. Each value becomes an int, a float,
    a bool (true/false) or stays a string (e.g. ``local,global``)."""
    spec = spec.strip()
    if not spec:
        raise InputError("values: empty")
    parts = spec.split(":")
    if len(parts) == 3:
        try:
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError as e:
            raise InputError(f"values: {spec!r} is not start:stop:count ({e})") from e
        if n < 1 or not (math.isfinite(lo) and math.isfinite(hi)):
            raise InputError(f"values: {spec!r} needs finite ends and count >= 1")
        if n > checks.MAX_RUNS:
            raise InputError(f"values: {spec!r} is {n} values; at most {checks.MAX_RUNS}")
        if n == 1:
            return [lo]
        return [round(float(x), 12) for x in np.linspace(lo, hi, n)]
    if len(parts) != 1:
        raise InputError(f"values: {spec!r} is neither start:stop:count nor a comma list")
    return [_scalar(v.strip()) for v in spec.split(",") if v.strip()]


def _scalar(text: str) -> Any:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    return text


# --------------------------------------------------------------------------------------------
# The results
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Stats:
    """Mean and sample standard deviation (n - 1 in the denominator) of the runs that have
    a value; ``missing`` runs had none (e.g. never reached the level)."""

    mean: float
    sd: float
    n: int
    missing: int
    minimum: float
    maximum: float

    def __str__(self) -> str:
        # One run has no spread to show: its value alone (not "± 0.00").
        if self.n == 0:
            text = "no value (n = 0"
        elif self.n == 1:
            text = f"{self.mean:.2f} (n = 1"
        else:
            text = f"{self.mean:.2f} ± {self.sd:.2f} (n = {self.n}"
        return text + (f", {self.missing} without a value)" if self.missing else ")")


@dataclass
class SweepResult:
    """A sweep's table: one row per run (see :func:`expand` and :data:`METRICS`), and the
    runs themselves (``results``, in the same order)."""

    rows: list[dict[str, Any]]
    #: The runs, when kept (``keep_results``); empty otherwise, and after a resume.
    results: list[_core.RunResult]
    seconds: float = 0.0

    @property
    def columns(self) -> list[str]:
        cols: list[str] = []
        for row in self.rows:
            cols.extend(c for c in row if c not in cols)
        return cols

    def values(self, column: str) -> npt.NDArray[np.float64]:
        """A numeric column as floats, NaN where a run has no value."""
        if self.rows and column not in self.columns:
            raise KeyError(f"column: no {column!r} in {self.columns}")
        return np.array(
            [math.nan if r.get(column) is None else float(r[column]) for r in self.rows],
            dtype=float,
        )

    def stats(self, column: str) -> Stats:
        v = self.values(column)
        have = v[~np.isnan(v)]
        if len(have) == 0:
            return Stats(math.nan, math.nan, 0, len(v), math.nan, math.nan)
        sd = float(np.std(have, ddof=1)) if len(have) > 1 else 0.0
        return Stats(
            float(np.mean(have)),
            sd,
            len(have),
            len(v) - len(have),
            float(have.min()),
            float(have.max()),
        )

    def where(self, **equal: Any) -> SweepResult:
        """The rows (and runs, when kept) whose columns equal the given values."""
        keep = [j for j, r in enumerate(self.rows) if all(r.get(k) == v for k, v in equal.items())]
        runs = [self.results[j] for j in keep] if self.results else []
        return SweepResult([self.rows[j] for j in keep], runs)

    def to_csv(self, file: str | os.PathLike[str] | IO[str] | None = None) -> str:
        """The table as CSV (a header, one line per run; floats at full precision, empty for
        no value); also written to ``file`` (a path or an open text file) when given. A path
        is replaced whole or not at all (:func:`discoverage.atomic.write_outputs`)."""
        buf = io.StringIO()
        cols = self.columns
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for row in self.rows:
            w.writerow([_cell(row.get(c)) for c in cols])
        text = buf.getvalue()
        if isinstance(file, (str, os.PathLike)):
            path = Path(file)
            write_outputs(path.parent, {path.name: text}, force=True)  # all or nothing
        elif file is not None:
            file.write(text)
        return text


def _cell(v: Any) -> str:
    if isinstance(v, np.generic):
        v = v.item()  # numpy scalars (np.float64, np.bool_) as plain Python values
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return str(v)


def metrics(result: _core.RunResult) -> dict[str, Any]:
    """The :data:`METRICS` of one run."""
    s = result.summary
    newly = result.newly_explored[1:21]
    return {
        "end_reason": s["end_reason"],
        "iterations": s["iterations"],
        "explored_fraction": s["explored_fraction"],
        "iterations_to_90": s["iterations_to_90"],
        "iterations_to_95": s["iterations_to_95"],
        "iterations_to_98": s["iterations_to_98"],
        "iterations_to_100": s["iterations_to_100"],
        "mean_newly_explored": s["mean_newly_explored"],
        "mean_newly_explored_1_20": float(np.mean(newly)) if len(newly) else None,
        "min_distance": s["min_distance"],
    }


# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------


class ProgressBar:
    """A one-line text progress bar on a stream (stderr by default), fed ``(done, total)``.
    Draws nothing when the stream is not a terminal, unless ``force``."""

    def __init__(
        self,
        label: str = "runs",
        stream: IO[str] | None = None,
        width: int = 30,
        force: bool = False,
    ) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = force or bool(isatty and isatty())
        self.start = time.perf_counter()
        self.drawn = False
        self.last = -1

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or done == self.last:
            return
        self.last = done
        frac = done / total if total else 1.0
        filled = round(self.width * frac)
        bar = "#" * filled + "-" * (self.width - filled)
        elapsed = time.perf_counter() - self.start
        self.stream.write(f"\r{self.label} [{bar}] {done}/{total} {elapsed:5.1f} s")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
            self.drawn = False


def run_scenarios(
    scenarios: Sequence[_core.Scenario],
    *,
    threads: int | None = None,
    progress: Progress = True,
    label: str = "runs",
) -> list[_core.RunResult]:
    """:func:`discoverage.run_batch` with a progress bar (``progress=True``: on stderr when
    it is a terminal; False/None: none; or a callable ``(done, total)`` of one's own)."""
    threads = checks.threads(threads)
    if callable(progress):
        return _core.run_batch(list(scenarios), threads=threads, progress=progress)
    if not progress:
        return _core.run_batch(list(scenarios), threads=threads)
    bar = ProgressBar(label)
    try:
        return _core.run_batch(list(scenarios), threads=threads, progress=bar)
    finally:
        bar.close()


def run_sweep(
    base: _core.Scenario,
    params: Mapping[str, Sequence[Any]] | None = None,
    *,
    seeds: Sequence[int] | None = None,
    robots: int | None = None,
    min_separation: float | None = None,
    starts: Sequence[npt.ArrayLike] | None = None,
    start_heading: float | None = None,
    threads: int | None = None,
    progress: Progress = True,
    label: str = "sweep",
    executor: Executor | None = None,
    chunk_size: int | None = None,
    out: str | os.PathLike[str] | None = None,
    resume: bool = False,
    force: bool = False,
    keep_results: bool | None = None,
) -> SweepResult:
    """Runs every scenario of :func:`expand` and returns the table. Same arguments, same
    table, for any thread count, executor, number of workers and chunk size.

    By default the runs go to one rayon batch in this process (``threads``: None for all
    cores). ``executor``: any :class:`concurrent.futures.Executor` (a process pool, Dask's
    ``Client.get_executor()``) gets them in chunks of ``chunk_size`` runs.  ``out``: a folder
    that keeps the sweep's definition and each finished chunk as a Parquet file, and at the
    end the table as ``table.parquet`` and ``table.csv``; ``resume`` runs only the chunks
    missing there, ``force`` starts afresh (see :func:`discoverage.distributed.run_chunked`
    and docs/sweeps.md). ``keep_results``: keep the runs themselves in ``results``
    (trajectories); by default only for a sweep in this process without ``out``."""
    from discoverage import distributed

    plan = expand(
        base,
        params,
        seeds=seeds,
        robots=robots,
        min_separation=min_separation,
        starts=starts,
        start_heading=start_heading,
    )
    keep = (executor is None and out is None) if keep_results is None else bool(keep_results)
    definition = {
        "kind": "sweep",
        "base": base.to_dict(),
        "params": {k: list(v) for k, v in (params or {}).items()},
        "seeds": None if seeds is None else [int(x) for x in seeds],
        "robots": robots,
        "min_separation": min_separation,
        "starts": None if starts is None else [np.asarray(p).tolist() for p in starts],
        # Only when given: the definitions of earlier sweep folders stay as they were.
        **({} if start_heading is None else {"start_heading": float(start_heading)}),
    }
    done = distributed.run_chunked(
        [(row["run"], s) for row, s in plan],
        metrics,
        executor=executor,
        chunk_size=chunk_size,
        out=out,
        resume=resume,
        force=force,
        definition=definition,
        threads=threads,
        keep_results=keep,
        progress=progress,
        label=label,
    )
    rows = [
        {**row, **{k: v for k, v in rec.items() if k != "run"}}
        for (row, _), rec in zip(plan, done.rows)
    ]
    results = done.results or []
    if any(r is None for r in results):
        results = []  # some runs were read from chunk files: no trajectories for them
    table = SweepResult(rows, [r for r in results if r is not None], done.seconds)
    if out is not None:
        distributed.write_table(out, rows)
    return table
