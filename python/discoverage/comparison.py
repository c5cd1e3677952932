"""Planners side by side: every combination of maps, planners, team sizes and seeded start
positions, run on the same engine, with one table row per run, a summary per group and a
report (``docs/compare.md`` defines every column and where it comes from).

The start positions of a (map, team size, seed) are the same for every planner, and every
number in the tables but ``decision_ms`` (wall-clock time) is the same on every machine and
thread count.

>>> import discoverage as dc
>>> table = dc.compare(
...     maps=["paper-fig7"], planners=["discoverage", "nearest-frontier"], robots=[3],
...     seeds=2, progress=False,
... )
>>> len(table.runs), sorted({r["planner"] for r in table.runs})
(4, ['discoverage', 'nearest-frontier'])
>>> [g["runs"] for g in table.summary]
[2, 2]
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import re
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Union

import numpy as np

from discoverage import _core, checks, distributed
from discoverage.atomic import refuse_overwrite, write_outputs
from discoverage.errors import InputError, ParameterError
from discoverage.planning import apply_output, view_of
from discoverage.sweep import ProgressBar, run_scenarios

__all__ = [
    "LEVELS",
    "RUN_COLUMNS",
    "SUMMARY_METRICS",
    "CompareResult",
    "compare",
    "output_names",
    "plan_runs",
    "record",
    "scenario_for",
    "t975",
    "write",
]

#: The explored fractions whose first iteration the table gives (Explore-Bench's T90, T99).
LEVELS = (90, 95, 98, 99, 100)

#: The files every comparison writes (with figures, ``runs.parquet`` and viewer pages
#: beside them); refused before the runs when they exist, unless forced.
OUTPUT_FILES = ("runs.csv", "robots.csv", "summary.csv", "report.md")

#: The columns of ``runs.csv``, in order.
RUN_COLUMNS = (
    "map",
    "planner",
    "robots",
    "seed",
    "end_reason",
    "iterations",
    "explored_fraction",
    *(f"t{level}" for level in LEVELS),
    *(f"t{level}_s" for level in LEVELS),
    "path_length_total",
    "path_length_mean",
    "path_length_max",
    "overlap",
    "contribution_cv",
    "contribution_min_share",
    "contribution_max_share",
    "unemployed_fraction",
    "wall_contacts",
    "robot_contacts",
    "decision_ms",
)

#: The columns ``summary.csv`` gives mean, sd and a 95 % interval of, per group.
SUMMARY_METRICS = (
    "iterations",
    "explored_fraction",
    "t90",
    "t95",
    "t99",
    "t100",
    "path_length_total",
    "path_length_mean",
    "overlap",
    "contribution_cv",
    "unemployed_fraction",
    "wall_contacts",
    "robot_contacts",
    "decision_ms",
)

#: A planner for :func:`compare`: a built-in name, or a zero-argument callable returning a
#: fresh Python planner (an object with ``plan(view)``, see :mod:`discoverage.planning`).
PlannerSpec = Union[str, Callable[[], Any]]


@dataclass
class CompareResult:
    """The tables of a comparison: ``runs`` (one dict per run, :data:`RUN_COLUMNS`),
    ``robots`` (one dict per robot of each run: path length, cells first explored, cells
    seen), ``summary`` (one dict per map, planner and team size: ``runs``, ``complete``,
    then ``<metric>_mean``, ``_sd``, ``_lo``, ``_hi``, ``_n`` for each of
    :data:`SUMMARY_METRICS`), and ``curves``: per group, the explored fraction of each run
    per iteration (a run that ended is held at its last value)."""

    runs: list[dict[str, Any]]
    robots: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    curves: dict[tuple[str, str, int], list[np.ndarray]] = field(repr=False)
    time_step: float = 1.0
    seconds: float = 0.0
    #: The viewer page of each run (``viewers=True``), by file name, in run order.
    pages: dict[str, str] = field(default_factory=dict, repr=False)

    def to_csv(self, table: str = "runs") -> str:
        """``runs``, ``robots`` or ``summary`` as CSV (floats at full precision, empty
        where a run has no value)."""
        rows = {"runs": self.runs, "robots": self.robots, "summary": self.summary}.get(table)
        if rows is None:
            raise InputError(f"table: must be 'runs', 'robots' or 'summary', got {table!r}")
        return distributed.table_csv(rows)  # the sweeps' CSV: one format

    def report(self, command: str | None = None, figures: Mapping[str, str] | None = None) -> str:
        """``report.md``: what was run, the summary tables (T90 / T99 by team size, path
        length, overlap, unemployed robots, contacts) and links to ``figures`` (name to
        file; an empty mapping says that matplotlib was missing)."""
        return _report(self, command, figures)


# --------------------------------------------------------------------------------------------
# What runs
# --------------------------------------------------------------------------------------------


def scenario_for(name: str | os.PathLike[str] | _core.Scenario) -> _core.Scenario:
    """The scenario a ``maps`` entry names: a scenario as it is, a preset
    (``explore-office-1``, ``paper-fig7``), a built-in map (``office-1``: its
    ``explore-`` preset where there is one, else the map with the default keys), or a
    scenario TOML file."""
    if isinstance(name, _core.Scenario):
        return name
    text = os.fspath(name)
    presets = {p for p, _ in _core.presets()}
    if text in presets:
        return _core.Scenario.preset(text)
    if f"explore-{text}" in presets:
        return _core.Scenario.preset(f"explore-{text}")
    if text in {m for m, _ in _core.maps()}:
        return _core.Scenario(map=text, name=text)
    if text.endswith(".toml"):
        return _core.Scenario.from_toml(text)
    raise InputError(
        f"maps: {text!r} is no preset, built-in map or .toml file "
        f"(built-in maps: {', '.join(m for m, _ in _core.maps())})"
    )


def _label(entry: str | os.PathLike[str] | _core.Scenario, scenario: _core.Scenario) -> str:
    if isinstance(entry, _core.Scenario):
        return scenario.name
    text = os.fspath(entry)
    return Path(text).stem if text.endswith(".toml") else text.removeprefix("explore-")


def _planners(
    planners: Sequence[PlannerSpec] | Mapping[str, PlannerSpec],
) -> list[tuple[str, PlannerSpec]]:
    items = (
        list(planners.items())
        if isinstance(planners, Mapping)
        else [
            (p if isinstance(p, str) else getattr(p, "__name__", type(p).__name__), p)
            for p in planners
        ]
    )
    if not items:
        raise InputError("planners: needs at least one planner")
    names = [n for n, _ in items]
    if len(set(names)) != len(names):
        raise InputError(f"planners: names must differ, got {names}")
    probe = _core.Scenario.preset("paper-fig7")
    for name, p in items:
        if isinstance(p, str):
            try:  # the engine's list of planners is the one list
                probe.replace(planner=p)
            except ParameterError as e:
                raise InputError(
                    f"planners: {p!r} is no built-in planner ({e}); a Python planner is "
                    "given as a class or factory"
                ) from None
        elif not callable(p):
            raise InputError(f"planners.{name}: must be a planner name or a factory, got {p!r}")
    return items


# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------


def plan_runs(
    maps: Sequence[str | os.PathLike[str] | _core.Scenario] | str | _core.Scenario,
    planners: Sequence[PlannerSpec] | Mapping[str, PlannerSpec],
    robots: Sequence[int],
    seeds: int | Sequence[int],
    *,
    max_iterations: int | None = None,
    min_separation: float | None = None,
) -> list[tuple[dict[str, Any], _core.Scenario, PlannerSpec]]:
    """Every run of a comparison, checked and in table order: (labels, scenario, planner).
    The labels are ``map``, ``planner``, ``robots`` and ``seed``; the scenario carries the
    seed's start positions (the same for every planner), its planner (for a Python
    planner: the default, unused) and ``record_overlap``."""
    if isinstance(maps, (str, os.PathLike, _core.Scenario)):
        maps = [maps]
    if not maps:
        raise InputError("maps: needs at least one map")
    chosen = _planners(planners)
    teams = [checks.positive_int(n, "robots") for n in robots]
    if not teams:
        raise InputError("robots: needs at least one team size")
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        seed_list = list(range(checks.positive_int(int(seeds), "seeds")))
    else:
        seed_list = [checks.seed(s, "seeds") for s in seeds]  # type: ignore[union-attr]
        if not seed_list:
            raise InputError("seeds: needs at least one seed")
    if max_iterations is not None:
        max_iterations = checks.positive_int(max_iterations, "max_iterations")
    bases = []
    for entry in maps:
        base = scenario_for(entry)
        bases.append((_label(entry, base), base))
    labels = [label for label, _ in bases]
    if len(set(labels)) != len(labels):
        raise InputError(f"maps: names must differ, got {labels}")
    changes: dict[str, Any] = {"record_overlap": True}
    if max_iterations is not None:
        changes["max_iterations"] = max_iterations
    jobs: list[tuple[dict[str, Any], _core.Scenario, PlannerSpec]] = []
    for label, base in bases:
        for n in teams:
            for seed in seed_list:
                placed = base.random_starts(n, seed, min_separation).replace(**changes)
                for name, spec in chosen:
                    planner = spec if isinstance(spec, str) else "discoverage"
                    jobs.append(
                        (
                            {"map": label, "planner": name, "robots": n, "seed": seed},
                            placed.replace(planner=planner),
                            spec,
                        )
                    )
    return jobs


def compare(
    maps: Sequence[str | os.PathLike[str] | _core.Scenario] | str | _core.Scenario = ("office-1",),
    planners: Sequence[PlannerSpec] | Mapping[str, PlannerSpec] = (
        "discoverage",
        "nearest-frontier",
        "utility",
    ),
    robots: Sequence[int] = (2, 4, 8),
    seeds: int | Sequence[int] = 5,
    *,
    max_iterations: int | None = None,
    time_step: float = 1.0,
    min_separation: float | None = None,
    threads: int | None = None,
    progress: bool | Callable[[int, int], object] = True,
    out: str | os.PathLike[str] | None = None,
    force: bool = False,
    figures: bool = True,
    command: str | None = None,
    executor: Executor | None = None,
    chunk_size: int | None = None,
    viewers: bool = False,
    check_out: str | os.PathLike[str] | None = None,
) -> CompareResult:
    """Runs every planner on every map with every team size from every seed's start
    positions (``seeds``: a count, the seeds 0..count-1, or the seeds themselves; the
    positions come from :meth:`Scenario.random_starts` with that seed and are the same for
    every planner), and returns the tables (:class:`CompareResult`). Built-in planners run
    in parallel on ``threads`` (all cores by default), Python planners one after the other
    in this process. ``max_iterations`` caps every run (default: each scenario's own); a
    run that cannot finish (a start in a closed room) ends stalled or at the cap, with its
    reason in the table. ``time_step`` is the simulated seconds per iteration of the
    ``t*_s`` columns. With ``out``, writes ``runs.csv``, ``robots.csv``, ``summary.csv``,
    ``report.md`` (and ``runs.parquet`` where pyarrow is installed, the figures where
    matplotlib is) into that folder, all or nothing (``force`` to replace them).
    ``check_out``: a folder the caller writes the tables into itself (:func:`write`): its
    clashes are refused before the runs, as with ``out``, and nothing is written there.
    ``executor``: any :class:`concurrent.futures.Executor` (a process pool, a Dask
    cluster's: ``docs/sweeps.md``) runs the built-in planners' runs in chunks of
    ``chunk_size`` (:func:`discoverage.distributed.run_chunked`; ``threads`` per chunk);
    the tables are the same as without one. ``viewers``: also make one self-contained
    viewer page per run (:func:`discoverage.viewer.html`, written as ``run-K.html`` beside
    the report, which links them); each run is made again for its page."""
    t0 = time.perf_counter()
    if not (
        isinstance(time_step, (int, float))
        and not isinstance(time_step, bool)
        and math.isfinite(time_step)
        and time_step > 0
    ):
        raise InputError(f"time_step: must be a positive number of seconds, got {time_step!r}")
    jobs = plan_runs(
        maps,
        planners,
        robots,
        seeds,
        max_iterations=max_iterations,
        min_separation=min_separation,
    )
    target = out if out is not None else check_out
    if target is not None:
        names = output_names(jobs, viewers=viewers, figures=figures)
        refuse_overwrite(Path(target), names, force)
    total = len(jobs)
    bar = ProgressBar("compare") if progress is True else None
    report = bar if bar is not None else (progress if callable(progress) else None)
    done = 0
    results: list[Any] = [None] * total
    try:
        native = [j for j, (_, _, spec) in enumerate(jobs) if isinstance(spec, str)]
        chunk = 64  # results are reduced to rows chunk by chunk: memory stays flat
        if executor is not None and native:
            chunked = distributed.run_chunked(
                [(j, jobs[j][1]) for j in native],
                record,
                executor=executor,
                chunk_size=chunk_size,
                threads=threads,
                progress=(lambda k, _n: report(k, total)) if report is not None else False,
                label="compare",
            )
            for j, rec in zip(native, chunked.rows):
                results[j] = _from_record(jobs[j][0], rec, time_step)
            done += len(native)
            native = []
        for start in range(0, len(native), chunk):
            part = native[start : start + chunk]
            base_done = done

            def tick(k: int, _total: int, base_done: int = base_done) -> None:
                if report is not None:
                    report(base_done + k, total)

            runs = run_scenarios([jobs[j][1] for j in part], threads=threads, progress=tick)
            for j, r in zip(part, runs):
                results[j] = _rows(jobs[j][0], r, None, time_step)
            done += len(part)
        for j, (_, scenario, spec) in enumerate(jobs):
            if isinstance(spec, str):
                continue
            r, seconds = _run_python(scenario, spec)
            results[j] = _rows(jobs[j][0], r, seconds, time_step)
            done += 1
            if report is not None:
                report(done, total)
    finally:
        if bar is not None:
            bar.close()
    run_rows = [row for row, _, _ in results]
    robot_rows = [r for _, rs, _ in results for r in rs]
    curves: dict[tuple[str, str, int], list[np.ndarray]] = {}
    for row, _, curve in results:
        curves.setdefault((row["map"], row["planner"], row["robots"]), []).append(curve)
    table = CompareResult(
        runs=run_rows,
        robots=robot_rows,
        summary=_summarise(run_rows),
        curves=curves,
        time_step=float(time_step),
        seconds=time.perf_counter() - t0,
    )
    if viewers:
        from discoverage import viewer

        for j, (labels, scenario, spec) in enumerate(jobs):
            result = (
                _core.Simulation(scenario).run()
                if isinstance(spec, str)
                else _run_python(scenario, spec)[0]
            )
            title = (
                f"{labels['map']}: {labels['planner']}, {labels['robots']} robots, "
                f"seed {labels['seed']}"
            )
            table.pages[_page_name(j)] = viewer.html(result, title=title)
    if out is not None:
        write(table, out, force=force, figures=figures, command=command)
    return table


def _run_python(
    scenario: _core.Scenario, factory: Callable[[], Any]
) -> tuple[_core.RunResult, list[float]]:
    """A Python planner through the engine's motion law, timed per decision."""
    planner = factory()
    if not callable(getattr(planner, "plan", None)):
        raise InputError(
            f"planners: {factory!r} did not make a planner (an object with plan(view))"
        )
    sim = _core.Simulation(scenario)
    seconds: list[float] = []
    while not sim.done:
        view = view_of(sim)
        t = time.perf_counter()
        output = planner.plan(view)
        seconds.append(time.perf_counter() - t)
        apply_output(sim, output)
    return sim.result(), seconds


def _first(explored: np.ndarray, cells: int, level: int) -> int | None:
    hit = np.nonzero(explored >= level / 100 * cells - 1e-9)[0]
    return int(hit[0]) if len(hit) else None


def _rows(
    labels: dict[str, Any],
    r: _core.RunResult,
    python_seconds: list[float] | None,
    time_step: float,
) -> tuple[dict[str, Any], list[dict[str, Any]], np.ndarray]:
    """The run's row, its robots' rows and its coverage curve."""
    s = r.summary
    explored = np.asarray(r.explored_cells, dtype=float)
    cells = r.cells_in_region
    row: dict[str, Any] = dict(labels)
    row["end_reason"] = s["end_reason"]
    row["iterations"] = s["iterations"]
    row["explored_fraction"] = s["explored_fraction"]
    at = {level: _first(explored, cells, level) for level in LEVELS}
    for level in LEVELS:
        row[f"t{level}"] = at[level]
    for level in LEVELS:
        k = at[level]
        row[f"t{level}_s"] = None if k is None else k * time_step
    lengths = np.asarray(s["path_lengths"], dtype=float)
    row["path_length_total"] = float(lengths.sum())
    row["path_length_mean"] = float(lengths.mean())
    row["path_length_max"] = float(lengths.max())
    row["overlap"] = s["overlap"]
    first = np.asarray(r.newly_explored_by_robot, dtype=float)[1:].sum(axis=0)
    total_first = float(first.sum())
    if total_first > 0 and len(first) > 1:
        row["contribution_cv"] = float(np.std(first, ddof=1) / np.mean(first))
    else:
        row["contribution_cv"] = 0.0 if total_first > 0 else None
    row["contribution_min_share"] = float(first.min() / total_first) if total_first > 0 else None
    row["contribution_max_share"] = float(first.max() / total_first) if total_first > 0 else None
    row["unemployed_fraction"] = s["unemployed_fraction"]
    row["wall_contacts"] = s["wall_contacts"]
    row["robot_contacts"] = s["robot_contacts"]
    decisions = python_seconds if python_seconds is not None else list(r.decision_seconds[1:])
    row["decision_ms"] = float(np.mean(decisions)) * 1e3 if decisions else None
    seen = s["seen_by_robot"] or [None] * len(lengths)
    robot_rows = [
        {
            **labels,
            "robot": i,
            "path_length": float(lengths[i]),
            "cells_first_explored": int(first[i]),
            "cells_seen": seen[i],
        }
        for i in range(len(lengths))
    ]
    return row, robot_rows, np.asarray(r.explored_fraction, dtype=float)


def record(result: _core.RunResult) -> dict[str, Any]:
    """A run's metrics as plain values, for :func:`discoverage.distributed.run_chunked` (the
    work of an executor's worker): the row's metric columns (in simulated iterations; the
    ``t*_s`` columns are made on the driver), and the robots' rows and the coverage curve
    as JSON text (``robots_json``, ``curve_json``)."""
    row, robots, curve = _rows({}, result, None, 1.0)
    for level in LEVELS:
        del row[f"t{level}_s"]
    return {
        **row,
        "robots_json": json.dumps(robots, allow_nan=False),
        "curve_json": json.dumps(curve.tolist(), allow_nan=False),
    }


def _from_record(
    labels: dict[str, Any], rec: Mapping[str, Any], time_step: float
) -> tuple[dict[str, Any], list[dict[str, Any]], np.ndarray]:
    """The row, robots' rows and curve of :func:`record`'s output, labelled."""
    row: dict[str, Any] = dict(labels)
    for column in RUN_COLUMNS:
        if column in labels:
            continue
        if column.endswith("_s") and column[1:-2].isdigit():
            k = rec[column[:-2]]
            row[column] = None if k is None else k * time_step
        else:
            row[column] = rec[column]
    robots = [{**labels, **r} for r in json.loads(rec["robots_json"])]
    return row, robots, np.asarray(json.loads(rec["curve_json"]), dtype=float)


# --------------------------------------------------------------------------------------------
# Summaries
# --------------------------------------------------------------------------------------------

# Two-sided 95 % quantiles of Student's t, by degrees of freedom 1..30.
_T975 = (
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
    2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
)  # fmt: skip


def t975(df: int) -> float:
    """The 0.975 quantile of Student's t with ``df`` degrees of freedom (a table to 30,
    then the Cornish-Fisher expansion about the normal, within 1e-3)."""
    if df < 1:
        return math.nan
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959964
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)


def _summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[tuple[str, str, int], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["map"], row["planner"], row["robots"]), []).append(row)
    out = []
    for (m, p, n), members in groups.items():
        g: dict[str, Any] = {
            "map": m,
            "planner": p,
            "robots": n,
            "runs": len(members),
            "complete": sum(r["end_reason"] == "complete" for r in members),
        }
        for metric in SUMMARY_METRICS:
            v = np.array([r[metric] for r in members if r[metric] is not None], dtype=float)
            k = len(v)
            mean = float(v.mean()) if k else None
            sd = float(v.std(ddof=1)) if k > 1 else (0.0 if k == 1 else None)
            half = t975(k - 1) * sd / math.sqrt(k) if k > 1 and sd is not None else None
            g[f"{metric}_mean"] = mean
            g[f"{metric}_sd"] = sd
            g[f"{metric}_lo"] = None if half is None or mean is None else mean - half
            g[f"{metric}_hi"] = None if half is None or mean is None else mean + half
            g[f"{metric}_n"] = k
        out.append(g)
    return out


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------


def write(
    table: CompareResult,
    out: str | os.PathLike[str],
    *,
    force: bool = False,
    figures: bool = True,
    command: str | None = None,
) -> list[Path]:
    """Writes the tables, the report and (with matplotlib, and ``figures``) its figures
    into ``out``, all or nothing."""
    files: dict[str, str | bytes] = {
        "runs.csv": table.to_csv("runs"),
        "robots.csv": table.to_csv("robots"),
        "summary.csv": table.to_csv("summary"),
    }
    parquet = _parquet(table.runs)
    if parquet is not None:
        files["runs.parquet"] = parquet
    links: dict[str, str] = {}
    if figures:
        try:
            from discoverage import comparison_figures
        except ImportError:  # matplotlib missing: the report says so
            comparison_figures = None  # type: ignore[assignment]
        if comparison_figures is not None:
            for name, png in comparison_figures.figures(table).items():
                files[name] = png
                links[name] = name
    files.update(table.pages)
    files["report.md"] = table.report(command, links if figures else None)
    return write_outputs(Path(out), files, force)


def _page_name(run: int) -> str:
    return f"run-{run:04d}.html"


def figure_stem(map_name: str) -> str:
    """The part of a figure's file name that names its map (``coverage-STEM.png``)."""
    return re.sub(r"[^A-Za-z0-9._-]+", "-", map_name).strip("-.") or "map"


def output_names(
    jobs: Sequence[tuple[dict[str, Any], Any, Any]], *, viewers: bool = False, figures: bool = True
) -> list[str]:
    """Every file a comparison of ``jobs`` (:func:`plan_runs`) writes: the tables and the
    report, ``runs.parquet`` where pyarrow is installed, the figures where matplotlib is
    (with ``figures``) and, with ``viewers``, one page per run. Checked before the runs, so
    that a clash does not waste them."""
    names = list(OUTPUT_FILES)
    if importlib.util.find_spec("pyarrow") is not None:
        names.append("runs.parquet")
    if figures and importlib.util.find_spec("matplotlib") is not None:
        for m in dict.fromkeys(str(labels["map"]) for labels, _, _ in jobs):
            names += [f"coverage-{figure_stem(m)}.png", f"levels-{figure_stem(m)}.png"]
    if viewers:
        names += [_page_name(j) for j in range(len(jobs))]
    return names


def _parquet(rows: list[dict[str, Any]]) -> bytes | None:
    """The runs as Parquet (the sweeps' writer), or None without pyarrow."""
    import importlib.util

    if importlib.util.find_spec("pyarrow") is None:
        return None
    return distributed.table_parquet(rows)


def _fmt(v: Any, digits: int = 1) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def _interval(g: dict[str, Any], metric: str, digits: int = 1) -> str:
    mean, lo, hi, n = (g[f"{metric}_{k}"] for k in ("mean", "lo", "hi", "n"))
    if mean is None:
        return "–"
    text = _fmt(mean, digits)
    if lo is not None and hi is not None:
        text += f" ± {_fmt((hi - lo) / 2, digits)}"
    if n < g["runs"]:
        text += f" ({n}/{g['runs']})"
    return text


def _report(table: CompareResult, command: str | None, figures: Mapping[str, str] | None) -> str:
    runs = table.runs
    maps = list(dict.fromkeys(r["map"] for r in runs))
    planners = list(dict.fromkeys(r["planner"] for r in runs))
    teams = sorted({r["robots"] for r in runs})
    seeds = sorted({r["seed"] for r in runs})
    lines = [
        "# Comparison",
        "",
        f"{len(runs)} runs: maps {', '.join(maps)}; planners {', '.join(planners)}; "
        f"{', '.join(map(str, teams))} robots; seeds {seeds[0]}..{seeds[-1]} "
        f"({len(seeds)} start configurations per map and team size, the same for every "
        f"planner). One iteration = {table.time_step:g} simulated s.",
        "",
    ]
    if command:
        lines += ["Made by:", "", "```sh", command, "```", ""]
    lines += [
        "Cells: mean ± half-width of the 95 % interval (Student's t) over the runs; "
        "(k/n) where only k of n runs reached the level. Definitions: `docs/compare.md`.",
        "",
    ]
    by = {(g["map"], g["planner"], g["robots"]): g for g in table.summary}

    def section(title: str, metric: str, digits: int = 1) -> None:
        lines.extend([f"## {title}", ""])
        for m in maps:
            lines.append(f"**{m}**")
            lines.append("")
            lines.append("| planner | " + " | ".join(f"{n} robots" for n in teams) + " |")
            lines.append("|---|" + "---|" * len(teams))
            for p in planners:
                cells = [
                    _interval(by[(m, p, n)], metric, digits) if (m, p, n) in by else "–"
                    for n in teams
                ]
                lines.append(f"| {p} | " + " | ".join(cells) + " |")
            lines.append("")

    section("Iterations to 90 % explored (T90)", "t90")
    section("Iterations to 99 % explored (T99)", "t99")
    section("Total path length, m", "path_length_total")
    section("Overlap (sum of what each robot saw over the union, minus 1)", "overlap", 2)
    section(
        "Unemployed robot-iterations (no frontier in the robot's cell)", "unemployed_fraction", 3
    )
    section("Decision time per iteration, ms (wall clock)", "decision_ms", 2)
    complete = sum(r["end_reason"] == "complete" for r in runs)
    contacts = sum(r["wall_contacts"] + r["robot_contacts"] for r in runs)
    reasons: dict[str, int] = {}
    for r in runs:
        reasons[str(r["end_reason"])] = reasons.get(str(r["end_reason"]), 0) + 1
    lines += [
        "## Runs",
        "",
        f"{complete} of {len(runs)} runs explored everything; end reasons: "
        + ", ".join(f"{k} {v}" for k, v in sorted(reasons.items()))
        + f". Contacts with walls or between robots over all runs: {contacts}.",
        "",
    ]
    if table.pages:
        lines += [
            "## Viewers",
            "",
            "One page per run (play, scrub, layers; opens offline in a browser):",
            "",
            "| run | map | planner | robots | seed | end | page |",
            "|---|---|---|---|---|---|---|",
        ]
        for j, r in enumerate(runs):
            name = _page_name(j)
            if name in table.pages:
                lines.append(
                    f"| {j} | {r['map']} | {r['planner']} | {r['robots']} | {r['seed']} | "
                    f"{r['end_reason']} | [{name}]({name}) |"
                )
        lines.append("")
    if figures:
        lines += ["## Figures", ""]
        for name, link in figures.items():
            lines.append(f"![{name}]({link})")
            lines.append("")
    elif figures is not None:
        lines += ["(No figures: matplotlib is not installed.)", ""]
    return "\n".join(lines)
