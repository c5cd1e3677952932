"""``discoverage-bench``: speed and memory of the engine, measured side by side in one run.

Sections (each a function below, so they can be run and tested on their own):

- ``fig7``: ``paper-fig7`` run to completion, the engine against :mod:`discoverage.reference`
  (plain numpy), interleaved in one process; the speed ratio of the medians.
- ``scaling``: one iteration split into phases (partition, ownership, heading search,
  motion, sensing and frontier update), timed inside the engine
  (:meth:`Simulation.profile`), for N robots on G x G grids at a fixed explored fraction.
- ``fixed-frontier``: the same robots and the same explored map (so the same frontier) on
  ever larger grids: the iteration time must not grow with the grid.
- ``partition``: the Voronoi partition alone, for up to 100 000 robots, against
  ``scipy.spatial.Voronoi`` (optional) with the cells bounded to the region.
- ``batch``: a batch of independent runs on 1 thread against 2 (and all) threads.
- ``sweep``: a sweep of many runs on the local batch against a two-worker Dask cluster.
- ``memory``: peak resident memory per grid cell, from fresh subprocesses.
- ``controller``: :meth:`Controller.decide` on a robot stack's occupancy grid (int8, ROS
  values), half of it known: convex cells on a square, geodesic cells on a generated office
  map (paths through free space and through known free cells), the time split into phases.
- ``env``: the learning environment (``discoverage.env``, PettingZoo) on one core: robot-steps
  per second of ``env.step`` with random headings, observations included, on convex maps and
  generated offices (geodesic cells), by map size and robots; beside it the engine's
  ``apply`` and ``observe`` alone.

Every time is a median over repeats; compared things are measured in the same run, close
together in time (interleaved where cheap), because the machine may be busy. The bench
reports measurements only: the targets they are held against, and the verdicts, are in
``benches/RESULTS.md``. ``--quick`` takes well under a minute; the full run about 40 s on a
2-core machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import functools
import importlib
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Callable

import numpy as np
import numpy.typing as npt

from discoverage import _core, checks, reference
from discoverage.atomic import write_outputs
from discoverage.errors import DiscoverageError, InputError, ParameterError

__all__ = [
    "PHASES",
    "SECTIONS",
    "Settings",
    "bench_batch",
    "bench_controller",
    "bench_env",
    "bench_fixed_frontier",
    "bench_memory",
    "bench_paper_fig7",
    "bench_partition",
    "bench_scaling",
    "bench_sweep",
    "env_probe",
    "machine_info",
    "main",
    "make_report",
    "median_time",
    "memory_probe",
    "paired_speedup",
    "render",
    "run_benchmarks",
    "run_signatures",
    "scaling_case",
]

FloatArray = npt.NDArray[np.float64]

#: Phases of one iteration as :meth:`Simulation.profile` reports them ("sensing" includes
#: the frontier update), then the whole iteration.
PHASES = ("partition", "ownership", "heading", "motion", "sensing")

#: The sections, in the order they run.
SECTIONS = (
    "fig7",
    "scaling",
    "fixed-frontier",
    "partition",
    "batch",
    "memory",
    "controller",
    "walls",
    "planners",
    "sweep",
    "env",
    "viewer",
)

#: Cell side of every synthetic scenario, metres (the paper's).
RESOLUTION = 0.4


@dataclasses.dataclass(frozen=True)
class Settings:
    """Sizes and repeat counts of one bench run (see :meth:`quick` and :meth:`full`)."""

    # paper-fig7: engine runs and reference runs (interleaved: one reference run, then
    # engine_runs / reference_runs engine runs, and so on).
    fig7_engine_runs: int = 300
    fig7_reference_runs: int = 20
    # scaling: every (grid, robots) combination that the explored fraction allows.
    scaling_grids: tuple[int, ...] = (256, 512, 1024, 2048, 4096)
    scaling_robots: tuple[int, ...] = (5, 100, 1000)
    explored_fraction: float = 0.2
    scaling_rounds: int = 5
    scaling_chunk: int = 4
    warmup_iterations: int = 2
    # fixed frontier: the same robots and blobs on every grid, profiled round-robin.
    fixed_grids: tuple[int, ...] = (512, 1024, 2048, 4096)
    fixed_robots: int = 100
    fixed_blob_cells: int = 12
    fixed_rounds: int = 8
    fixed_chunk: int = 4
    # partition: robot counts; Rust repeats; scipy repeats and the largest N given to scipy.
    partition_counts: tuple[int, ...] = (100, 1000, 10_000, 100_000)
    partition_repeats: int = 15
    scipy_repeats: int = 3
    scipy_max: int = 100_000
    # batch: seeded random-start paper-fig7 runs, timed `batch_repeats` times per thread count
    # (a batch of ~0.3 s on one thread: long enough that a thread's start and a moment of
    # the machine's noise are small against it).
    batch_runs: int = 256
    batch_repeats: int = 11
    # memory: grid sides, one fresh subprocess each.
    memory_grids: tuple[int, ...] = (1024, 2048, 4096, 8192)
    # walls: robots on a generated office map of `walls_grid`^2 cells (0.2 m) at the
    # explored fraction `walls_fraction` (issue 10 measures at 50 %), with freespace and
    # known-free paths; `walls_campus_robots` robots on the built-in campus map after
    # `walls_campus_warmup` iterations; `walls_iterations` profiled iterations each (0 campus
    # robots: no campus case).
    walls_grid: int = 1024
    walls_fraction: float = 0.5
    walls_robots: int = 100
    walls_iterations: int = 5
    walls_campus_robots: int = 12
    walls_campus_warmup: int = 20
    # controller: Controller.decide on a grid x grid occupancy grid (convex cells), and on
    # a geodesic_grid x geodesic_grid office map (geodesic cells), robots in the known half.
    controller_grid: int = 2000
    controller_geodesic_grid: int = 2000
    controller_robots: int = 10
    controller_repeats: int = 15
    controller_geodesic_repeats: int = 3
    # planners: one decision of every built-in planner, N robots on a G x G obstacle-free
    # square at the explored fraction, `planners_iterations` rounds (every planner once).
    planners_grid: int = 1024
    planners_robots: int = 100
    planners_iterations: int = 30
    # sweep: `sweep_runs` seeded random-start paper-fig7 runs through run_chunked, the local
    # rayon batch against a LocalCluster of `sweep_workers` worker processes (one thread
    # each) on the same cores, alternating, `sweep_repeats` times (issue 12: 20 000 runs).
    sweep_runs: int = 20_000
    sweep_workers: int = 2
    sweep_repeats: int = 3
    # env: discoverage.env's ParallelEnv on one core (a subprocess with RAYON_NUM_THREADS=1),
    # random headings: env_robots robots on convex squares and generated offices of each of
    # env_grids cells a side, and each count of env_team_sizes on the env_grid square; each
    # repeat steps for env_budget_ms (at most env_steps steps), the median per step.
    env_grids: tuple[int, ...] = (64, 128, 256)
    env_robots: int = 8
    env_grid: int = 128
    env_team_sizes: tuple[int, ...] = (2, 32)
    env_steps: int = 300
    env_budget_ms: int = 300
    env_repeats: int = 5
    # viewer: a run of `viewer_robots` seeded robots on a `viewer_grid`^2 square to its end,
    # its HTML page (size, write time), and in headless Chromium (when installed) the load
    # time, median of `viewer_loads`, and the draw time of `viewer_frames` iterations.
    viewer_grid: int = 1024
    viewer_robots: int = 1000
    viewer_loads: int = 3
    viewer_frames: int = 30
    seed: int = 1

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            name, value = f.name, getattr(self, f.name)
            if name in ("explored_fraction", "walls_fraction"):
                if not (isinstance(value, (int, float)) and 0.0 < value < 1.0):
                    raise ParameterError(f"{name}: must lie in (0, 1), got {value!r}", name)
                continue
            if isinstance(value, tuple) and not value:
                raise ParameterError(f"{name}: needs at least one value", name)
            domain = _SETTINGS_DOMAINS.get(name, checks.POSITIVE)
            for v in value if isinstance(value, tuple) else (value,):
                domain.check(v, name)

    @staticmethod
    def full() -> Settings:
        """The full run (about 40 s on 2 cores)."""
        return Settings()

    @staticmethod
    def quick() -> Settings:
        """A reduced run, well under a minute."""
        return Settings(
            fig7_engine_runs=30,
            fig7_reference_runs=3,
            scaling_rounds=3,
            scaling_chunk=2,
            warmup_iterations=1,
            fixed_rounds=3,
            fixed_chunk=2,
            partition_repeats=3,
            scipy_repeats=1,
            batch_runs=64,
            batch_repeats=3,
            memory_grids=(1024, 4096),
            walls_grid=512,
            walls_robots=50,
            walls_iterations=3,
            walls_campus_warmup=5,
            controller_repeats=5,
            controller_geodesic_grid=1000,
            controller_geodesic_repeats=1,
            planners_iterations=2,
            sweep_runs=2000,
            sweep_repeats=1,
            env_repeats=3,
            env_budget_ms=150,
            viewer_grid=512,
            viewer_robots=250,
            viewer_loads=1,
            viewer_frames=10,
        )


#: The fields of :class:`Settings` that are not counts (>= 1); explored_fraction lies in (0, 1).
_SETTINGS_DOMAINS = {
    "warmup_iterations": checks.NONNEGATIVE,
    "walls_campus_robots": checks.NONNEGATIVE,
    "walls_campus_warmup": checks.NONNEGATIVE,
    "scipy_max": checks.NONNEGATIVE,  # 0: no scipy comparison
    "seed": checks.SEEDS,
}


# ----------------------------------------------------------------------------------------
# Helpers
# ----------------------------------------------------------------------------------------


def _log(message: str) -> None:
    print(f"[bench] {message}", file=sys.stderr, flush=True)


def median_time(fn: Callable[[], object], repeats: int) -> tuple[float, list[float]]:
    """Median wall time of ``fn`` over ``repeats`` calls (after one warm-up call)."""
    fn()
    times = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def _square(side: float) -> list[list[float]]:
    return [[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]


def _median(values: Sequence[float] | FloatArray) -> float:
    return float(np.median(np.asarray(values, dtype=float))) if len(values) else math.nan


def _loadavg() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _cpu_seconds() -> tuple[float, float] | None:
    """(CPU seconds all processes have used, CPU seconds this process and its waited-for
    children have used), from ``/proc/stat`` and ``os.times``; None where there is no
    ``/proc/stat``."""
    try:
        fields = Path("/proc/stat").read_text(encoding="utf-8").split("\n", 1)[0].split()
        ticks = [int(x) for x in fields[1:]]
        hz = os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, AttributeError):
        return None
    # user nice system idle iowait irq softirq steal ...: busy = all but idle and iowait
    busy = (sum(ticks[:8]) - ticks[3] - ticks[4]) / hz
    t = os.times()
    return busy, t.user + t.system + t.children_user + t.children_system


def _others_share(
    before: tuple[float, float] | None, after: tuple[float, float] | None, wall: float
) -> float | None:
    """Share of the machine's CPU time that other processes used between two
    :func:`_cpu_seconds` readings (0: the bench had the machine to itself)."""
    if before is None or after is None or wall <= 0:
        return None
    others = (after[0] - before[0]) - (after[1] - before[1])
    return max(0.0, others / (wall * (os.cpu_count() or 1)))


def machine_info() -> dict[str, Any]:
    """The machine and software the numbers were measured on."""
    scipy = _scipy_spatial()
    scipy_version: str | None = None
    if scipy is not None:
        scipy_version = str(importlib.import_module("scipy").__version__)
    affinity = getattr(os, "sched_getaffinity", None)
    return {
        "nproc": os.cpu_count(),
        "usable_cpus": len(affinity(0)) if affinity is not None else os.cpu_count(),
        "cpu_model": _cpu_model(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy_version,
        "discoverage": _core.__version__,
        "loadavg": _loadavg(),
    }


# ----------------------------------------------------------------------------------------
# paper-fig7: engine against the numpy reference
# ----------------------------------------------------------------------------------------


def bench_paper_fig7(engine_runs: int, reference_runs: int) -> dict[str, Any]:
    """``paper-fig7`` to completion: the engine (``Simulation(s).run()`` from Python, result
    arrays included) against ``reference.run`` in the same process, interleaved so that a
    busy moment of the machine hits both. Returns the medians and their ratio."""
    scenario = _core.Scenario.preset("paper-fig7")
    as_dict = scenario.to_dict()
    reference_runs = max(1, reference_runs)
    per_round = max(1, round(engine_runs / reference_runs))
    engine_result = _core.Simulation(scenario).run()  # warm-up, and the check below
    reference_result = reference.run(as_dict)
    engine_times: list[float] = []
    reference_times: list[float] = []
    for _ in range(reference_runs):
        t0 = time.perf_counter()
        reference.run(as_dict)
        reference_times.append(time.perf_counter() - t0)
        for _ in range(per_round):
            t0 = time.perf_counter()
            _core.Simulation(scenario).run()
            engine_times.append(time.perf_counter() - t0)
    engine = statistics.median(engine_times)
    ref = statistics.median(reference_times)
    breakdown = _fig7_breakdown(scenario, max(3, min(reference_runs, 20)))
    return {
        "case": "paper-fig7 to completion",
        "engine_median_s": engine,
        "reference_median_s": ref,
        "speedup": ref / engine,
        "engine_iterations": engine_result.iterations,
        "reference_iterations": reference_result.iterations,
        "same_iterations": engine_result.iterations == reference_result.iterations,
        "engine_times_s": engine_times,
        "reference_times_s": reference_times,
        "breakdown": breakdown,
    }


def _fig7_breakdown(scenario: _core.Scenario, runs: int) -> dict[str, Any]:
    """Where an engine run of ``scenario`` spends its time (medians over ``runs`` runs of
    the sum over the run's iterations, seconds): building the simulation, each phase of
    the iterations (timed inside Rust), the rest of every step (bookkeeping), and turning
    the result into Python arrays."""
    sums: dict[str, list[float]] = {k: [] for k in ("build", *PHASES, "other", "result")}
    steps: list[float] = []
    for _ in range(runs):
        t0 = time.perf_counter()
        sim = _core.Simulation(scenario)
        sums["build"].append(time.perf_counter() - t0)
        rows = sim.profile(scenario.max_iterations + 1)  # to the end
        parts = 0.0
        for p in PHASES:
            sums[p].append(float(np.sum(rows[p])))
            parts += sums[p][-1]
        total = float(np.sum(rows["total"]))
        sums["other"].append(total - parts)
        steps.append(total)
        t0 = time.perf_counter()
        sim.result()
        sums["result"].append(time.perf_counter() - t0)
    out: dict[str, Any] = {f"{k}_s": statistics.median(v) for k, v in sums.items()}
    out["steps_s"] = statistics.median(steps)
    out["runs"] = runs
    return out


# ----------------------------------------------------------------------------------------
# Scaling: one iteration in phases
# ----------------------------------------------------------------------------------------


def _scenario(grid: int, robots: int, seed: int, name: str) -> _core.Scenario:
    """G x G cells of RESOLUTION (uniform density), ``robots`` seeded random starts 2 m
    apart. No end by iteration count or stall within a bench."""
    side = grid * RESOLUTION
    base = _core.Scenario(
        region=_square(side),
        robots=[[side / 2, side / 2]],
        resolution=RESOLUTION,
        max_iterations=1_000_000,
        stall_iterations=1_000_000,
        name=name,
    )
    return base.random_starts(robots, seed, min_separation=2.0)


def _blob_centres(
    positions: FloatArray, headings: FloatArray, vision: float, radius: float
) -> FloatArray:
    """Centres of the explored discs ("blobs") of ``radius`` behind the robots: each disc
    touches, from inside, the robot's own vision disc at the point ``vision`` metres ahead
    of the robot. So the robot stands inside its blob facing its rim, the frontier starts
    just beyond what it sees (as after a sensing step of a real exploration), and it
    explores from the first iteration on. For a fixed tangent point the discs are nested
    in ``radius``, so growing the radius only adds cells."""
    ahead = np.column_stack([np.cos(headings), np.sin(headings)])
    return np.asarray(positions + (vision - radius) * ahead, dtype=float)


def _reveal_to_fraction(sim: _core.Simulation, fraction: float, area: float) -> float:
    """Reveals a blob (:func:`_blob_centres`) for every robot, growing the common radius by
    1 % until the explored fraction reaches ``fraction``; returns the radius (metres).
    Starts at the radius of non-overlapping discs of the right total area, a lower bound
    of the answer."""
    positions, headings = sim.positions, sim.headings
    vision = sim.scenario.vision_radius
    radius = 0.99 * math.sqrt(fraction * area / (len(positions) * math.pi))
    radius = max(radius, vision)
    largest = 2.0 * math.sqrt(area)  # a disc this wide covers any square of this area
    while sim.explored_fraction < fraction and radius < largest:
        sim.reveal(_blob_centres(positions, headings, vision, radius), radius)
        radius *= 1.01
    return radius / 1.01


def _phase_summary(rows: dict[str, list[float]]) -> dict[str, Any]:
    totals = np.asarray(rows["total"], dtype=float)
    parts = np.sum([np.asarray(rows[p], dtype=float) for p in PHASES], axis=0)
    out: dict[str, Any] = {f"{p}_s": _median(rows[p]) for p in PHASES}
    out["total_s"] = _median(totals)
    out["other_s"] = _median(totals - parts)
    out["iterations"] = len(totals)
    out["raw_s"] = {k: [float(x) for x in v] for k, v in rows.items()}
    return out


def _prepare_scaling(
    grid: int, robots: int, fraction: float, warmup: int, seed: int
) -> tuple[dict[str, Any], _core.Simulation | None]:
    """Builds a scaling case up to its first profiled iteration (None: skipped)."""
    scenario = _scenario(grid, robots, seed, f"scaling-{grid}-{robots}")
    t0 = time.perf_counter()
    sim = _core.Simulation(scenario)
    build = time.perf_counter() - t0
    case: dict[str, Any] = {
        "grid": grid,
        "robots": robots,
        "cells": grid * grid,
        "target_fraction": fraction,
        "build_s": build,
    }
    initial = sim.explored_fraction
    if initial >= fraction:
        case["skipped"] = (
            f"the robots' first sensing already explores {100 * initial:.0f} % "
            f"(> {100 * fraction:.0f} %)"
        )
        return case, None
    side = grid * RESOLUTION
    radius = _reveal_to_fraction(sim, fraction, side * side)
    case["blob_radius_m"] = radius
    case["explored_fraction"] = sim.explored_fraction
    case["frontier_cells"] = len(sim.frontier_indices)
    if warmup > 0:
        sim.profile(warmup)
    case["first_iteration"] = sim.iteration
    return case, sim


def _finish_case(case: dict[str, Any], sim: _core.Simulation, rows: dict[str, list[float]]) -> None:
    """Adds the frontier and fallback counts of the profiled iterations and the phase
    medians to ``case``."""
    result = sim.result()
    first = case.pop("first_iteration") + 1
    frontier = result.frontier_cells[first:]
    fallback = result.fallback_robots[first:]
    case["frontier_cells_profiled"] = _median(frontier.astype(float))
    case["frontier_cells_min"] = int(frontier.min()) if len(frontier) else 0
    case["frontier_cells_max"] = int(frontier.max()) if len(frontier) else 0
    case["fallback_robots_max"] = int(fallback.max()) if len(fallback) else 0
    case["explored_fraction_end"] = sim.explored_fraction
    case.update(_phase_summary(rows))


def _round_robin(
    sims: Sequence[_core.Simulation], rounds: int, chunk: int, label: str
) -> list[dict[str, list[float]]]:
    """Profiles every simulation ``chunk`` iterations at a time, ``rounds`` times, in an
    order turned by one each round: a busy moment of the machine is spread over all the
    cases instead of falling on one, and no case is always first. Each chunk starts with
    one more iteration whose time is dropped: after another case ran, the first iteration
    pays for cold caches and sleeping worker threads, which iterations that follow one
    another in a run do not."""
    rows: list[dict[str, list[float]]] = [{} for _ in sims]
    for r in range(rounds):
        _log(f"{label}: round {r + 1} of {rounds}")
        for j in range(len(sims)):
            k = (j + r) % len(sims)
            for name, values in sims[k].profile(chunk + 1).items():
                rows[k].setdefault(name, []).extend(float(x) for x in values[1:])
    return rows


def scaling_case(
    grid: int,
    robots: int,
    fraction: float,
    iterations: int,
    warmup: int = 1,
    seed: int = 1,
) -> dict[str, Any]:
    """One scaling case: ``robots`` robots on a ``grid`` x ``grid`` square at the explored
    ``fraction`` (an explored disc behind every robot, the robot facing its rim:
    :func:`_blob_centres`; so every robot owns frontier near it), then ``iterations``
    profiled iterations after ``warmup`` unprofiled ones. Returns the median seconds per
    phase, the frontier size and the fallback robots."""
    case, sim = _prepare_scaling(grid, robots, fraction, warmup, seed)
    if sim is not None:
        rows = {k: [float(x) for x in v] for k, v in sim.profile(iterations).items()}
        _finish_case(case, sim, rows)
    return case


def bench_scaling(
    grids: Sequence[int],
    robot_counts: Sequence[int],
    fraction: float,
    rounds: int,
    chunk: int,
    warmup: int = 1,
    seed: int = 1,
) -> list[dict[str, Any]]:
    """Every (grid, robots) scaling case (see :func:`scaling_case`), all built first and
    then profiled round-robin, ``rounds`` times ``chunk`` iterations each; cases the
    fraction does not allow are marked ``skipped``."""
    cases: list[dict[str, Any]] = []
    live: list[tuple[dict[str, Any], _core.Simulation]] = []
    for n in robot_counts:
        for g in grids:
            _log(f"scaling: building N={n} on {g} x {g}")
            case, sim = _prepare_scaling(g, n, fraction, warmup, seed)
            cases.append(case)
            if sim is not None:
                live.append((case, sim))
    rows = _round_robin([sim for _, sim in live], rounds, chunk, "scaling")
    for (case, sim), row in zip(live, rows):
        _finish_case(case, sim, row)
    return cases


def bench_fixed_frontier(
    grids: Sequence[int],
    robots: int,
    blob_cells: int,
    rounds: int,
    chunk: int,
    warmup: int = 1,
    seed: int = 1,
) -> dict[str, Any]:
    """The same robots and the same explored blobs (radius ``blob_cells`` cells) on every
    grid: the robots are placed in the smallest grid's square (with a margin wider than a
    blob, :func:`_blob_centres`, plus the distance they travel), so only the unknown space
    around them grows.
    Profiled round-robin (``rounds`` times ``chunk`` iterations per grid), so every grid
    sees the same moments of the machine's load."""
    iterations = warmup + rounds * (chunk + 1)
    inner = min(grids) * RESOLUTION
    blob = blob_cells * RESOLUTION
    margin = 2 * blob + (iterations + 1) * 0.4 + 1.0  # blob behind, travel, slack
    placement = _core.Scenario(
        region=_square(inner - 2 * margin), robots=[[1.0, 1.0]], resolution=RESOLUTION
    ).random_starts(robots, seed, min_separation=2.0)
    starts = placement.robot_positions + margin
    headings = placement.robot_headings
    sims: list[_core.Simulation] = []
    cases: list[dict[str, Any]] = []
    for g in grids:
        side = g * RESOLUTION
        scenario = _core.Scenario(
            region=_square(side),
            robots=starts,
            headings=headings,
            resolution=RESOLUTION,
            max_iterations=1_000_000,
            stall_iterations=1_000_000,
            name=f"fixed-frontier-{g}",
        )
        t0 = time.perf_counter()
        sim = _core.Simulation(scenario)
        build_s = time.perf_counter() - t0
        sim.reveal(_blob_centres(starts, headings, scenario.vision_radius, blob), blob)
        if warmup > 0:
            sim.profile(warmup)
        sims.append(sim)
        cases.append(
            {
                "grid": g,
                "cells": g * g,
                "robots": robots,
                "build_s": build_s,
                "frontier_cells_start": len(sim.frontier_indices),
                "explored_fraction": sim.explored_fraction,
                "first_iteration": sim.iteration,
            }
        )
    rows = _round_robin(sims, rounds, chunk, "fixed frontier")
    for case, sim, row in zip(cases, sims, rows):
        _finish_case(case, sim, row)
    base, top = cases[0], cases[-1]
    return {
        "robots": robots,
        "blob_radius_cells": blob_cells,
        "cases": cases,
        "from_grid": base["grid"],
        "to_grid": top["grid"],
        "growth": top["total_s"] / base["total_s"],
    }


# ----------------------------------------------------------------------------------------
# Partition: Rust against scipy
# ----------------------------------------------------------------------------------------


def _scipy_spatial() -> Any:
    """``scipy.spatial`` if scipy is installed (the optional ``bench`` extra), else None."""
    try:
        return importlib.import_module("scipy.spatial")
    except ImportError:
        return None


def _scipy_bounded_cells(points: FloatArray, side: float) -> list[FloatArray]:
    """Voronoi cells of ``points`` bounded to the square [0, side]², the way a careful
    scipy user does it: one ``Voronoi`` to find the cells that reach past a side, then a
    second one with those points mirrored across the sides they reach past. A mirror image
    is never nearer than its original to a point of the square, so the mirrored points cut
    exactly the square's sides (exact for a rectangle). Returns the (k, 2) cells."""
    spatial = _scipy_spatial()
    assert spatial is not None, "needs scipy"
    voronoi = spatial.Voronoi
    n = len(points)
    first = voronoi(points)
    regions = [first.regions[r] for r in first.point_region]
    lengths = np.fromiter((len(r) for r in regions), dtype=np.intp, count=n)
    flat = np.fromiter((v for r in regions for v in r), dtype=np.intp, count=int(lengths.sum()))
    owner = np.repeat(np.arange(n), lengths)
    infinite = np.zeros(n, dtype=bool)
    infinite[owner[flat < 0]] = True
    vx = np.where(flat >= 0, first.vertices[flat, 0], np.nan)
    vy = np.where(flat >= 0, first.vertices[flat, 1], np.nan)
    x, y = points[:, 0], points[:, 1]
    mirrors = []
    for beyond, image in (
        (vx < 0, np.c_[-x, y]),
        (vx > side, np.c_[2 * side - x, y]),
        (vy < 0, np.c_[x, -y]),
        (vy > side, np.c_[x, 2 * side - y]),
    ):
        crosses = infinite.copy()
        crosses[owner[beyond]] = True
        mirrors.append(image[crosses])
    second = voronoi(np.concatenate([points, *mirrors]))
    vertices = second.vertices
    return [vertices[second.regions[r]] for r in second.point_region[:n]]


def _areas(cells: Sequence[FloatArray]) -> FloatArray:
    out = np.empty(len(cells))
    for k, c in enumerate(cells):
        x, y = c[:, 0], c[:, 1]
        out[k] = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    return out


def _brute_force_check(count: int, seed: int) -> dict[str, Any]:
    """The engine's cells against the definition (the region clipped by all N - 1
    bisectors, ``reference.voronoi_cell``), for a few robots: the largest vertex distance
    between matching cells (a sanity check; the exactness property test is
    ``rust/tests/partition.rs``)."""
    rng = np.random.default_rng(seed)
    side = 10.0 * math.sqrt(count)
    points = rng.uniform(0.0, side, (count, 2))
    region = np.array(_square(side))
    cells = _core.partition(region, points)
    worst = 0.0
    for i, cell in enumerate(cells):
        exact = reference.voronoi_cell(region, points, i)
        if len(exact) != len(cell):
            worst = math.inf
            break
        # Same cycle up to rotation: align the first vertex.
        k = int(np.argmin(np.hypot(*(exact - cell[0]).T)))
        worst = max(worst, float(np.abs(np.roll(exact, -k, axis=0) - cell).max()))
    return {"robots": count, "max_vertex_difference_m": worst}


def bench_partition(
    counts: Sequence[int],
    repeats: int,
    scipy_repeats: int,
    scipy_max: int,
    seed: int = 1,
) -> dict[str, Any]:
    """The Voronoi partition alone, N robots uniform in a square of 100 m² per robot:
    the engine timed inside Rust (``time_partition``: all threads and 1 thread), the
    engine from Python with the cells converted to numpy (``partition``), and, where scipy
    is installed, ``scipy.spatial.Voronoi`` alone (unbounded cells) and bounded to the
    square (:func:`_scipy_bounded_cells`, cells as numpy arrays like ``partition``)."""
    spatial = _scipy_spatial()
    rng = np.random.default_rng(seed)
    cases: list[dict[str, Any]] = []
    for n in counts:
        _log(f"partition: N={n}")
        side = 10.0 * math.sqrt(n)
        points = rng.uniform(0.0, side, (n, 2))
        region = np.array(_square(side))
        all_threads = _core.time_partition(region, points, repeats=repeats + 1)[1:]
        one_thread = _core.time_partition(region, points, repeats=repeats + 1, threads=1)[1:]
        py_repeats = max(1, min(repeats, 5))
        python_median, python_times = median_time(
            functools.partial(_core.partition, region, points), py_repeats
        )
        case: dict[str, Any] = {
            "robots": n,
            "rust_median_s": _median(all_threads),
            "rust_1thread_median_s": _median(one_thread),
            "python_median_s": python_median,
            "rust_times_s": all_threads,
            "rust_1thread_times_s": one_thread,
            "python_times_s": python_times,
        }
        if spatial is not None and n <= scipy_max:
            alone, alone_times = median_time(
                functools.partial(spatial.Voronoi, points), scipy_repeats
            )
            bounded, bounded_times = median_time(
                functools.partial(_scipy_bounded_cells, points, side), scipy_repeats
            )
            case.update(
                scipy_voronoi_median_s=alone,
                scipy_bounded_median_s=bounded,
                scipy_voronoi_times_s=alone_times,
                scipy_bounded_times_s=bounded_times,
                speedup_vs_scipy_bounded=bounded / case["python_median_s"],
            )
            if n <= 10_000:  # the two partitions agree (cell areas)
                ours = _areas(_core.partition(region, points))
                theirs = _areas(_scipy_bounded_cells(points, side))
                case["max_area_difference_vs_scipy_m2"] = float(np.abs(ours - theirs).max())
        cases.append(case)
    return {
        "cases": cases,
        "scipy": spatial is not None,
        "brute_force": _brute_force_check(60, seed),
    }


# ----------------------------------------------------------------------------------------
# Batch: 1 thread against 2 and all
# ----------------------------------------------------------------------------------------


def run_signatures(results: Sequence[_core.RunResult]) -> list[tuple[int, bytes, bytes]]:
    """What must not depend on the thread count, run by run: the iteration count and the
    exact bytes of every position and of the explored-cell counts."""
    return [
        (r.iterations, np.ascontiguousarray(r.positions).tobytes(), r.explored_cells.tobytes())
        for r in results
    ]


def paired_speedup(base: list[float], other: list[float]) -> float:
    """Median over repeats of ``base[k] / other[k]``. The two timings of one repeat are
    taken back to back, so a slow drift of the machine (clock frequency, a neighbour's
    load) cancels in their ratio, where it would not in a ratio of separate medians."""
    if not base or len(base) != len(other):
        raise InputError("base, other: paired_speedup needs two equally long, non-empty lists")
    return statistics.median(a / b for a, b in zip(base, other))


def bench_batch(runs: int, repeats: int, seed: int = 1) -> dict[str, Any]:
    """``run_batch`` of ``runs`` seeded random-start ``paper-fig7`` runs, 1 thread against 2
    threads (and all threads, if more): thread counts alternate in every repeat, in turned
    order, so a drift of the machine's load hits both. Also checks that the results do not
    depend on the thread count."""
    base = _core.Scenario.preset("paper-fig7")
    scenarios = [base.random_starts(5, seed + k, min_separation=1.0) for k in range(runs)]
    threads = sorted({1, 2, os.cpu_count() or 1})
    for t in threads:  # warm-up: thread start, first touch of the memory
        _core.run_batch(scenarios, threads=t)
    times: dict[int, list[float]] = {t: [] for t in threads}
    runs_seen: dict[int, list[tuple[int, bytes, bytes]]] = {}
    for rep in range(max(1, repeats)):
        order = threads if rep % 2 == 0 else threads[::-1]
        for t in order:
            t0 = time.perf_counter()
            results = _core.run_batch(scenarios, threads=t)
            times[t].append(time.perf_counter() - t0)
            if t not in runs_seen:  # the first repeat's runs, for the comparison
                runs_seen[t] = run_signatures(results)
    medians = {t: statistics.median(v) for t, v in times.items()}
    same = all(v == runs_seen[1] for v in runs_seen.values())
    two = 2 if 2 in medians else max(medians)
    return {
        "runs": runs,
        "threads": threads,
        "median_s": {str(t): m for t, m in medians.items()},
        "times_s": {str(t): v for t, v in times.items()},
        "speedup_2_threads": paired_speedup(times[1], times[two]),
        "speedup_all_threads": paired_speedup(times[1], times[max(threads)]),
        "speedup_of_medians_2_threads": medians[1] / medians[two],
        "same_results": same,
        "mean_iterations": statistics.mean(k for k, _, _ in runs_seen[1]),
    }


# ----------------------------------------------------------------------------------------
# Walls: line-of-sight sensing and geodesic cells on maps
# ----------------------------------------------------------------------------------------

#: Cell side of the generated office maps of the walls section, metres.
WALLS_RESOLUTION = 0.2


def _free_start(m: _core.Map) -> list[float]:
    """The centre of a free cell of the largest free part of ``m`` (its middle row's first)."""
    states = m.states
    free = np.argwhere(states == 1)
    middle = free[np.argmin(np.abs(free[:, 0] - states.shape[0] // 2))]
    ground = m.reachable(
        [
            [
                m.origin[0] + (middle[1] + 0.5) * m.resolution,
                m.origin[1] + (middle[0] + 0.5) * m.resolution,
            ]
        ]
    )
    if ground.sum() < 0.25 * (states == 1).sum():  # a closed room: take the largest part
        ground = m.reachable(
            [
                [
                    m.origin[0] + (free[0][1] + 0.5) * m.resolution,
                    m.origin[1] + (free[0][0] + 0.5) * m.resolution,
                ]
            ]
        )
    row, col = np.argwhere(ground)[0]
    return [m.origin[0] + (col + 0.5) * m.resolution, m.origin[1] + (row + 0.5) * m.resolution]


def walls_office_case(
    grid: int, robots: int, fraction: float, iterations: int, paths: str, seed: int
) -> dict[str, Any]:
    """``robots`` seeded random robots on a generated ``grid`` x ``grid`` office map (0.2 m
    cells), line of sight and geodesic cells with ``paths``, revealed by discs to the
    explored ``fraction``, then ``iterations`` profiled iterations: median seconds per phase;
    and the time of ``Simulation.paths()`` (every cell's owner, path length and first
    waypoint, after a step moved the robots), the geodesic labelling as Python sees it."""
    side = grid * WALLS_RESOLUTION
    office = _core.Map.generate("office", seed=seed, width=side, height=side)
    base = _core.Scenario(
        map=office,
        robots=[_free_start(office)],
        paths=paths,
        vision_radius=3.0,
        speed=0.3,
        name=f"walls-office-{grid}",
    )
    scenario = base.random_starts(robots, seed, min_separation=1.0)
    sim = _core.Simulation(scenario)
    area = sim.cells_in_region * WALLS_RESOLUTION**2
    radius = _reveal_to_fraction(sim, fraction, area)
    case: dict[str, Any] = {
        "grid": grid,
        "robots": robots,
        "paths": paths,
        "cells": office.shape[0] * office.shape[1],
        "ground_cells": sim.cells_in_region,
        "blob_radius_m": radius,
        "explored_fraction": sim.explored_fraction,
        "frontier_cells": len(sim.frontier_indices),
    }
    rows = {k: [float(x) for x in v] for k, v in sim.profile(iterations).items()}
    case.update(_phase_summary(rows))
    labelling = []
    for _ in range(max(1, iterations)):
        sim.step()
        t0 = time.perf_counter()
        sim.paths()
        labelling.append(time.perf_counter() - t0)
    case["paths_s"] = _median(labelling)
    case["skfmm_s"] = _skfmm_distance_time(sim)
    return case


def _skfmm_distance_time(sim: _core.Simulation) -> float | None:
    """Seconds of scikit-fmm's multi-source distance on the same belief (the robots'
    cells the zero contour, known obstacles masked), where scikit-fmm is installed: a
    first-order fast-marching distance, without owners or first waypoints."""
    try:
        import skfmm  # type: ignore[import-not-found]
    except ImportError:
        return None
    states = sim.states
    phi = np.ones(states.shape)
    res, (ox, oy) = sim.resolution, sim.origin
    for x, y in sim.positions:
        phi[int((y - oy) / res), int((x - ox) / res)] = -1.0
    field = np.ma.MaskedArray(phi, states == 2)
    return median_time(lambda: skfmm.distance(field, dx=res), 3)[0]


def walls_campus_case(robots: int, warmup: int, iterations: int) -> dict[str, Any]:
    """The ``explore-campus`` preset with ``robots`` robots (the preset's team, or seeded
    random ones on its ground for another count): ``warmup`` iterations, then
    ``iterations`` profiled ones."""
    scenario = _core.Scenario.preset("explore-campus")
    if robots != scenario.num_robots:
        scenario = scenario.random_starts(robots, 1, min_separation=1.0)
    sim = _core.Simulation(scenario)
    for _ in range(warmup):
        sim.step()
    case: dict[str, Any] = {"robots": robots, "grid_shape": list(scenario.grid_shape)}
    rows = {k: [float(x) for x in v] for k, v in sim.profile(iterations).items()}
    case["explored_fraction"] = sim.explored_fraction
    case.update(_phase_summary(rows))
    return case


def bench_walls(settings: Settings) -> dict[str, Any]:
    """The walls cases: the office map with both path spaces, and the campus."""
    out: dict[str, Any] = {"office": []}
    for paths in ("freespace", "known-free"):
        _log(f"walls: {settings.walls_robots} robots on a {settings.walls_grid}^2 office, {paths}")
        out["office"].append(
            walls_office_case(
                settings.walls_grid,
                settings.walls_robots,
                settings.walls_fraction,
                settings.walls_iterations,
                paths,
                settings.seed,
            )
        )
    if settings.walls_campus_robots > 0:
        _log(f"walls: {settings.walls_campus_robots} robots on the campus")
        out["campus"] = walls_campus_case(
            settings.walls_campus_robots, settings.walls_campus_warmup, settings.walls_iterations
        )
    return out


# ----------------------------------------------------------------------------------------
# Memory: peak RSS per grid cell
# ----------------------------------------------------------------------------------------


def _max_rss_bytes() -> int:
    """Peak resident memory of this process, bytes: ``VmHWM`` of ``/proc/self/status``
    (the peak of this program's memory only; ``ru_maxrss`` on Linux carries the parent's
    peak over ``fork`` and ``exec``), else ``getrusage``."""
    try:
        for line in Path("/proc/self/status").read_text(encoding="utf-8").splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024  # kB
    except (OSError, ValueError, IndexError):
        pass
    import resource

    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(rss) if sys.platform == "darwin" else int(rss) * 1024  # KiB on Linux


def memory_probe(grid: int, robots: int = 5, steps: int = 5) -> dict[str, Any]:
    """Runs in a fresh process: builds a simulation on a ``grid`` x ``grid`` square and
    steps it ``steps`` times; returns the peak resident memory before and after (bytes).
    Nothing of the grid's size is copied to Python."""
    before = _max_rss_bytes()
    sim = _core.Simulation(_scenario(grid, robots, 1, f"memory-{grid}"))
    for _ in range(steps):
        sim.step()
    after = _max_rss_bytes()
    return {
        "grid": grid,
        "cells": grid * grid,
        "robots": robots,
        "frontier_cells": len(sim.frontier_indices),
        "rss_before_bytes": before,
        "peak_rss_bytes": after,
    }


def bench_memory(grids: Sequence[int]) -> dict[str, Any]:
    """Peak RSS of a fresh subprocess per grid size (``--memory-probe``), and the bytes per
    grid cell: the least-squares slope of peak RSS over cells (the fixed cost of Python,
    numpy and the extension cancels)."""
    if sys.platform == "win32":
        return {"skipped": "needs the resource module (Unix)"}
    probes = []
    for g in grids:
        _log(f"memory: {g} x {g} in a subprocess")
        out = subprocess.run(
            [sys.executable, "-m", "discoverage.bench", "--memory-probe", str(g)],
            check=True,
            capture_output=True,
            text=True,
        )
        probes.append(json.loads(out.stdout.strip().splitlines()[-1]))
    cells = np.array([p["cells"] for p in probes], dtype=float)
    peak = np.array([p["peak_rss_bytes"] for p in probes], dtype=float)
    if len(probes) >= 2 and np.ptp(cells) > 0:
        slope = float(np.polyfit(cells, peak, 1)[0])
        pairwise = float((peak[-1] - peak[0]) / (cells[-1] - cells[0]))
    else:
        slope = pairwise = math.nan
    return {"probes": probes, "bytes_per_cell": slope, "bytes_per_cell_end_points": pairwise}


# ----------------------------------------------------------------------------------------
# Controller: one decision on a robot stack's occupancy grid
# ----------------------------------------------------------------------------------------

#: The phases of :attr:`ControlDecision.times`, in order.
CONTROLLER_PHASES = ("read", "check", "partition", "ownership", "heading", "motion")


def _decide_case(
    name: str,
    controller: _core.Controller,
    occupancy: npt.NDArray[np.int8],
    resolution: float,
    positions: FloatArray,
    repeats: int,
) -> dict[str, Any]:
    """Times ``controller.decide`` on ``occupancy`` (after one warm-up decision, which also
    sets up a geodesic partition for the grid, as a robot stack's first decision does):
    the wall-clock median from Python, and the median of each phase inside Rust."""
    _log(f"controller: {name}, {occupancy.shape[1]} x {occupancy.shape[0]}")
    first = controller.decide(occupancy, (0.0, 0.0), resolution, positions)
    totals: list[float] = []
    phases: dict[str, list[float]] = {p: [] for p in CONTROLLER_PHASES}
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        d = controller.decide(occupancy, (0.0, 0.0), resolution, positions)
        totals.append(time.perf_counter() - t0)
        for p in CONTROLLER_PHASES:
            phases[p].append(d.times[p])
    return {
        "case": name,
        "grid": [int(occupancy.shape[1]), int(occupancy.shape[0])],
        "cells": controller.partition,
        "paths": controller.paths,
        "cell_model": first.partition,
        "robots": len(positions),
        "known_fraction": float((occupancy >= 0).mean()),
        "frontier_cells": len(first.frontier),
        "fallback_robots": int(first.fallback.sum()),
        "median_s": statistics.median(totals),
        "times_s": totals,
        "phases_s": {p: statistics.median(v) for p, v in phases.items()},
        "phase_times_s": phases,
    }


def bench_controller(
    grid: int,
    geodesic_grid: int,
    robots: int,
    repeats: int,
    geodesic_repeats: int,
    seed: int = 1,
) -> dict[str, Any]:
    """:meth:`Controller.decide` on int8 occupancy grids (ROS values), the left half known,
    the right half unknown (-1), ``robots`` robots at random known free cells of the left
    half (``partition="auto"`` throughout):

    - ``convex``: a square of ``grid`` x ``grid`` cells of 0.05 m, the known half free (no
      wall: convex cells);
    - ``geodesic``: a generated office map (``Map.generate("office")``, 0.2 m cells,
      ``geodesic_grid`` x ``geodesic_grid``), its walls 100 and its floor 0 in the known
      half (walls: geodesic cells), with paths through free space and, ``known-free``,
      through known free cells only."""
    rng = np.random.default_rng(seed)
    cases = []
    res = 0.05
    side = grid * res
    occupancy = np.full((grid, grid), -1, dtype=np.int8)
    occupancy[:, : grid // 2] = 0
    iy, ix = np.nonzero(occupancy == 0)
    k = rng.choice(len(ix), robots, replace=False)
    positions = np.column_stack([(ix[k] + 0.5) * res, (iy[k] + 0.5) * res])
    controller = _core.Controller(_square(side))
    cases.append(_decide_case("convex", controller, occupancy, res, positions, repeats))
    res = 0.2
    office = _core.Map.generate(
        "office", seed=seed, width=geodesic_grid * res, height=geodesic_grid * res, resolution=res
    )
    states = office.states
    ny, nx = states.shape
    occupancy = np.where(states == 1, 0, 100).astype(np.int8)
    occupancy[:, nx // 2 :] = -1
    iy, ix = np.nonzero(occupancy == 0)
    k = rng.choice(len(ix), robots, replace=False)
    positions = np.column_stack([(ix[k] + 0.5) * res, (iy[k] + 0.5) * res])
    region = [[0.0, 0.0], [nx * res, 0.0], [nx * res, ny * res], [0.0, ny * res]]
    for paths in ("freespace", "known-free"):
        controller = _core.Controller(region, paths=paths)
        cases.append(
            _decide_case(
                f"geodesic {paths}", controller, occupancy, res, positions, geodesic_repeats
            )
        )
    return {"cases": cases}


# ----------------------------------------------------------------------------------------
# The run, the table
# ----------------------------------------------------------------------------------------


# ----------------------------------------------------------------------------------------
# Planners: one decision of every built-in planner against DisCoverage's
# ----------------------------------------------------------------------------------------

#: The built-in planners, DisCoverage (the yardstick) first (docs/planners.md).
PLANNERS = (
    "discoverage",
    "nearest-frontier",
    "utility",
    "voronoi-frontier",
    "lloyd",
    "random-walk",
)


def bench_planners(
    grid: int, robots: int, fraction: float, iterations: int, warmup: int = 1, seed: int = 1
) -> dict[str, Any]:
    """The decision time (the ``heading`` phase: the planner's ``plan``) of every built-in
    planner, each from the same start: ``robots`` seeded robots on an obstacle-free
    ``grid`` x ``grid`` square explored to ``fraction`` as in the scaling section, then
    ``warmup`` unprofiled iterations each and ``iterations`` profiled rounds. A round
    steps every planner's simulation once, in an order turned each round, so the planners
    of one round see the same machine (a shared 2-vCPU machine switches between giving
    one core and two). ``ratio`` is the median over rounds of a planner's time over
    DisCoverage's in the same round; ``decide_s`` each planner's median."""
    out: dict[str, Any] = {
        "grid": grid,
        "robots": robots,
        "map": "obstacle-free square (convex cells, straight-line paths)",
        "target_fraction": fraction,
        "rounds": iterations,
        "planners": {},
    }
    side = grid * RESOLUTION
    sims: dict[str, _core.Simulation] = {}
    frontier: dict[str, int] = {}
    for name in PLANNERS:
        _log(f"planners: {name} on {grid}^2 with N={robots}")
        scenario = _scenario(grid, robots, seed, f"planners-{grid}-{robots}").replace(planner=name)
        sim = _core.Simulation(scenario)
        _reveal_to_fraction(sim, fraction, side * side)
        out["explored_fraction"] = sim.explored_fraction
        frontier[name] = len(sim.frontier_indices)
        if warmup > 0:
            sim.profile(warmup)
        sims[name] = sim
    decide: dict[str, list[float]] = {name: [] for name in PLANNERS}
    order = list(PLANNERS)
    for k in range(max(1, iterations)):
        turned = order[k % len(order) :] + order[: k % len(order)]
        for name in turned:
            decide[name].append(float(sims[name].profile(1)["heading"][0]))
    base = decide["discoverage"]
    for name in PLANNERS:
        out["planners"][name] = {
            "decide_s": _median(decide[name]),
            "raw_s": decide[name],
            "frontier_cells": frontier[name],
            "ratio": paired_speedup(decide[name], base) if min(base) > 0 else math.nan,
        }
    return out


def _sweep_cpu(client: Any) -> float:
    """CPU seconds so far of this process (all its threads) and of the cluster's workers:
    what a sweep costs, whatever the other processes on the machine take."""
    workers = client.run(time.process_time)
    return time.process_time() + float(sum(workers.values()))


def bench_sweep(runs: int, workers: int, repeats: int, seed: int = 1) -> dict[str, Any]:
    """A sweep of ``runs`` seeded random-start ``paper-fig7`` runs through
    :func:`discoverage.distributed.run_chunked`: the local rayon batch (all cores, one batch)
    against a two-worker ``distributed.LocalCluster`` on 127.0.0.1 (``workers`` processes of
    one thread, default chunk size), and the cluster writing every chunk as Parquet into a
    fresh folder. Alternating in every repeat, in turned order; the cluster starts once,
    before the clock. Also checks that every way gives the same rows."""
    import tempfile

    from discoverage import distributed
    from discoverage.sweep import metrics

    base = _core.Scenario.preset("paper-fig7")
    tasks = [(k, base.random_starts(5, seed + k, min_separation=1.0)) for k in range(runs)]
    t0 = time.perf_counter()
    session = distributed.dask_executor(workers=workers)
    startup = time.perf_counter() - t0
    times: dict[str, list[float]] = {"local": [], "cluster": [], "cluster_parquet": []}
    cpu: dict[str, list[float]] = {way: [] for way in times}
    rows: dict[str, list[dict[str, Any]]] = {}
    chunk_size = 0
    try:
        distributed.run_chunked(tasks[: 4 * workers], metrics, executor=session.executor)
        with tempfile.TemporaryDirectory(prefix="discoverage-bench-sweep-") as tmp:
            for rep in range(max(1, repeats)):
                order = list(times) if rep % 2 == 0 else list(times)[::-1]
                for way in order:
                    _log(f"sweep: {runs} runs, {way} (repeat {rep + 1})")
                    out = Path(tmp) / f"{way}-{rep}" if way == "cluster_parquet" else None
                    executor = None if way == "local" else session.executor
                    cpu0 = _sweep_cpu(session.client)
                    done = distributed.run_chunked(
                        tasks, metrics, executor=executor, out=out, progress=False
                    )
                    times[way].append(done.seconds)
                    cpu[way].append(_sweep_cpu(session.client) - cpu0)
                    rows.setdefault(way, done.rows)
                    if way == "cluster":
                        chunk_size = done.chunk_size
    finally:
        session.close()
    medians = {w: statistics.median(v) for w, v in times.items()}
    return {
        "runs": runs,
        "workers": workers,
        "chunk_size": chunk_size,
        "cluster_startup_s": startup,
        "median_s": medians,
        "times_s": times,
        "runs_per_s": {w: runs / m for w, m in medians.items()},
        "cpu_s": {w: statistics.median(v) for w, v in cpu.items()},
        "cpu_raw_s": cpu,
        "cluster_cpu_over_local": paired_speedup(cpu["cluster"], cpu["local"]),
        "cluster_over_local": paired_speedup(times["local"], times["cluster"]),
        "cluster_parquet_over_local": paired_speedup(times["local"], times["cluster_parquet"]),
        "same_rows": rows["cluster"] == rows["local"] == rows["cluster_parquet"],
    }


def bench_env(settings: Settings) -> dict[str, Any]:
    """``discoverage.env``'s ``ParallelEnv`` on one core (a subprocess with
    ``RAYON_NUM_THREADS=1``): for each case, the median time of one ``env.step`` with random
    headings (observations included) and ``robots / step`` the robot-steps per second;
    beside it, measured in the same repeats, ``Simulation.apply`` alone and ``apply`` +
    ``_core.observe`` (the Rust part). Cases: ``env_robots`` robots on convex squares and
    generated offices (geodesic cells, line of sight, 0.2 m cells) of each of ``env_grids``
    cells a side, each of ``env_team_sizes`` on the ``env_grid`` square, and the ``env_grid``
    office with paths through known free cells only."""
    cases: list[dict[str, Any]] = []
    for kind in ("convex", "office"):
        cases += [
            {"map": kind, "grid": g, "robots": settings.env_robots} for g in settings.env_grids
        ]
    cases += [
        {"map": "convex", "grid": settings.env_grid, "robots": n} for n in settings.env_team_sizes
    ]
    # The office with paths through known free cells only (a cheaper geodesic partition).
    cases.append(
        {"map": "office-known-free", "grid": settings.env_grid, "robots": settings.env_robots}
    )
    spec = {
        "cases": cases,
        "steps": settings.env_steps,
        "budget_ms": settings.env_budget_ms,
        "repeats": settings.env_repeats,
        "seed": settings.seed,
    }
    _log(f"env: {len(cases)} cases in a one-thread subprocess")
    script = (
        "import json, sys; from discoverage.bench import env_probe; "
        "print(json.dumps(env_probe(json.loads(sys.argv[1]))))"
    )
    done = subprocess.run(
        [sys.executable, "-c", script, json.dumps(spec)],
        capture_output=True,
        text=True,
        env={**os.environ, "RAYON_NUM_THREADS": "1"},
        timeout=3600,
        check=False,
    )
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1:] or ["failed"], "cases": []}
    return {"threads": 1, "cases": json.loads(done.stdout.strip().splitlines()[-1])}


def env_probe(spec: dict[str, Any]) -> list[dict[str, Any]]:
    """The measurements of :func:`bench_env`, in this process (run it with one thread)."""
    return [
        _env_case(
            c["map"],
            c["grid"],
            c["robots"],
            spec["steps"],
            spec["budget_ms"],
            spec["repeats"],
            spec["seed"],
        )
        for c in spec["cases"]
    ]


def _env_case(
    kind: str, grid: int, robots: int, steps: int, budget_ms: int, repeats: int, seed: int
) -> dict[str, Any]:
    from discoverage.env import parallel_env  # needs discoverage[env]

    if kind == "convex":
        env = parallel_env(_square(grid * RESOLUTION), robots, max_cycles=10**9)
    else:
        side = grid * 0.2
        options = {"paths": "known-free"} if kind == "office-known-free" else None
        env = parallel_env(
            "office",
            robots,
            10**9,
            map_params={"width": side, "height": side},
            scenario_options=options,
        )
    env.reset(seed=seed)
    shape = env.engine.shape
    rng = np.random.default_rng(seed)
    headings = rng.uniform(-math.pi, math.pi, (steps, robots))
    actions = [dict(zip(env.possible_agents, (np.array([h]) for h in row))) for row in headings]
    window, mates = env.engine.config.window, env.engine.config.teammates
    env_s: list[float] = []
    apply_s: list[float] = []
    observe_s: list[float] = []
    fraction = 0.0
    for _ in range(repeats):
        env.reset(seed=seed)
        k = 0
        t0 = time.perf_counter()
        while k < steps and env.agents and time.perf_counter() - t0 < budget_ms / 1e3:
            env.step(actions[k])
            k += 1
        env_s.append((time.perf_counter() - t0) / max(k, 1))
        fraction = env.engine.team_infos()["explored_fraction"]
        # The same k steps through the engine alone, then with the observations.
        sim = _core.Simulation(env.scenario)
        t0 = time.perf_counter()
        for h in headings[:k]:
            sim.apply(headings=h)
        apply_s.append((time.perf_counter() - t0) / max(k, 1))
        sim = _core.Simulation(env.scenario)
        t0 = time.perf_counter()
        for h in headings[:k]:
            sim.apply(headings=h)
            _core.observe(sim, window, mates)
        observe_s.append((time.perf_counter() - t0) / max(k, 1))
    step = _median(env_s)
    return {
        "map": kind,
        "grid": grid,
        "shape": list(shape),
        "robots": robots,
        "partition": env.scenario.partition,
        "paths": env.scenario.paths,
        "steps": k,
        "explored_fraction": fraction,
        "step_s": step,
        "robot_steps_per_s": robots / step if step > 0 else math.nan,
        "apply_s": _median(apply_s),
        "apply_observe_s": _median(observe_s),
        "raw_step_s": env_s,
    }


def _render_env(env: dict[str, Any]) -> list[str]:
    if "error" in env:
        return [f"env: not measured ({' '.join(env['error'])})", ""]
    lines = [
        "env: discoverage.env ParallelEnv.step on one thread, random headings, observations "
        "included (median ms per step; robot-steps per second; the engine's apply and "
        "apply + observe alone)"
    ]
    lines += _table(
        ("map", "cells", "robots", "steps", "step", "robot-steps/s", "apply", "apply+obs"),
        [
            [
                f"{c['map']} ({c['partition']}, {c['paths']})",
                f"{c['shape'][1]}x{c['shape'][0]}",
                str(c["robots"]),
                str(c["steps"]),
                _ms(c["step_s"]),
                f"{c['robot_steps_per_s']:.0f}",
                _ms(c["apply_s"]),
                _ms(c["apply_observe_s"]),
            ]
            for c in env["cases"]
        ],
    )
    lines.append("")
    return lines


def bench_viewer(grid: int, robots: int, loads: int, frames: int, seed: int = 1) -> dict[str, Any]:
    """The run viewer (``discoverage.viewer``) of a whole run: ``robots`` seeded robots on
    an obstacle-free ``grid`` x ``grid`` square to complete exploration. The page's size
    (and each data field's), the time to write it (the run made again included), and in a
    headless Chromium, when one is installed: the time from navigation to a page ready to
    scrub (median of ``loads``; ``in_page_s`` is the page's own decoding and set-up), and
    the time to draw ``frames`` iterations spread over the run, each for the first time
    (every layer on: the belief, the Voronoi cells computed in the page, the headings)."""
    import json as _json
    import tempfile

    from discoverage import viewer

    _log(f"viewer: a run of N={robots} on {grid}^2 and its page")
    scenario = _scenario(grid, robots, seed, f"viewer-{grid}-{robots}")
    t0 = time.perf_counter()
    result = _core.Simulation(scenario).run()
    run_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    text = viewer.html(result)
    html_s = time.perf_counter() - t0
    data = viewer.viewer_data(result)
    fields = {k: len(v["data"]) for k, v in data.items() if isinstance(v, dict) and "data" in v}
    out: dict[str, Any] = {
        "grid": grid,
        "robots": robots,
        "iterations": result.iterations,
        "end_reason": result.end_reason,
        "run_s": run_s,
        "html_s": html_s,
        "bytes": len(text.encode("utf-8")),
        "field_bytes": fields,
        "json_bytes": len(_json.dumps(data)),
        "browser": None,
    }
    from discoverage._chromium import Browser, chromium_path

    if chromium_path() is None:
        out["browser_skipped"] = "no chromium installed"
        return out
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / "run.html"
        page.write_text(text, encoding="utf-8")
        url = page.as_uri()
        with Browser(width=1200, height=900) as b:
            load_s: list[float] = []
            in_page: list[float] = []
            for _ in range(loads):
                b.open("about:blank")
                t0 = time.perf_counter()
                b.open(url)
                b.evaluate("viewer.ready")
                load_s.append(time.perf_counter() - t0)
                in_page.append(float(b.evaluate("viewer.loadMs")) / 1000.0)
            ks = sorted({round(x) for x in np.linspace(0, result.iterations, frames)})
            draw = [float(b.evaluate(f"viewer.timeDraw({k})")) / 1000.0 for k in ks]
            again = [float(b.evaluate(f"viewer.timeDraw({k})")) / 1000.0 for k in ks]
            out["browser"] = {
                "load_s": _median(load_s),
                "load_raw_s": load_s,
                "in_page_s": _median(in_page),
                "draw_s": _median(draw),
                "draw_max_s": max(draw),
                "draw_raw_s": draw,
                "draw_again_s": _median(again),
                "errors": list(b.errors),
            }
    return out


def _run_fig7(s: Settings) -> dict[str, Any]:
    _log("paper-fig7: engine and reference, interleaved")
    return bench_paper_fig7(s.fig7_engine_runs, s.fig7_reference_runs)


def _run_batch(s: Settings) -> dict[str, Any]:
    _log(f"batch: {s.batch_runs} runs")
    return bench_batch(s.batch_runs, s.batch_repeats, s.seed)


#: What each section of SECTIONS runs, from the settings.
_RUNNERS: dict[str, Callable[[Settings], Any]] = {
    "fig7": _run_fig7,
    "scaling": lambda s: bench_scaling(
        s.scaling_grids,
        s.scaling_robots,
        s.explored_fraction,
        s.scaling_rounds,
        s.scaling_chunk,
        s.warmup_iterations,
        s.seed,
    ),
    "fixed-frontier": lambda s: bench_fixed_frontier(
        s.fixed_grids,
        s.fixed_robots,
        s.fixed_blob_cells,
        s.fixed_rounds,
        s.fixed_chunk,
        s.warmup_iterations,
        s.seed,
    ),
    "partition": lambda s: bench_partition(
        s.partition_counts, s.partition_repeats, s.scipy_repeats, s.scipy_max, s.seed
    ),
    "batch": _run_batch,
    "memory": lambda s: bench_memory(s.memory_grids),
    "walls": bench_walls,
    "controller": lambda s: bench_controller(
        s.controller_grid,
        s.controller_geodesic_grid,
        s.controller_robots,
        s.controller_repeats,
        s.controller_geodesic_repeats,
        s.seed,
    ),
    "planners": lambda s: bench_planners(
        s.planners_grid,
        s.planners_robots,
        s.explored_fraction,
        s.planners_iterations,
        s.warmup_iterations,
        s.seed,
    ),
    "sweep": lambda s: bench_sweep(s.sweep_runs, s.sweep_workers, s.sweep_repeats, s.seed),
    "env": bench_env,
    "viewer": lambda s: bench_viewer(
        s.viewer_grid, s.viewer_robots, s.viewer_loads, s.viewer_frames, s.seed
    ),
}
assert set(_RUNNERS) == set(SECTIONS), "every section has its runner"


def run_benchmarks(settings: Settings, sections: Sequence[str] = SECTIONS) -> dict[str, Any]:
    """Runs the chosen sections with ``settings``; returns every raw number, by section."""
    results: dict[str, Any] = {}
    timings: dict[str, float] = {}
    others: dict[str, float | None] = {}
    for section in SECTIONS:
        if section not in sections:
            continue
        t0 = time.perf_counter()
        cpu0 = _cpu_seconds()
        results[section] = _RUNNERS[section](settings)
        timings[section] = time.perf_counter() - t0
        others[section] = _others_share(cpu0, _cpu_seconds(), timings[section])
    results["section_seconds"] = timings
    results["others_cpu_share"] = others
    return results


def _ms(seconds: float | None) -> str:
    if seconds is None or (isinstance(seconds, float) and math.isnan(seconds)):
        return "-"
    return f"{1e3 * seconds:.3f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [
        max(len(h), *(len(r[k]) for r in rows)) if rows else len(h) for k, h in enumerate(header)
    ]
    line = "  ".join(
        h.rjust(w) if k else h.ljust(w) for k, (h, w) in enumerate(zip(header, widths))
    )
    out = [line, "-" * len(line)]
    for r in rows:
        out.append(
            "  ".join(c.rjust(w) if k else c.ljust(w) for k, (c, w) in enumerate(zip(r, widths)))
        )
    return out


def _phase_rows(
    cases: Sequence[dict[str, Any]], first: Callable[[dict[str, Any]], list[str]]
) -> list[list[str]]:
    rows = []
    for c in cases:
        if "skipped" in c:
            continue
        rows.append(
            [
                *first(c),
                *(_ms(c[f"{p}_s"]) for p in PHASES),
                _ms(c["other_s"]),
                _ms(c["total_s"]),
            ]
        )
    return rows


_PHASE_HEADER = ("partition", "ownership", "heading", "motion", "sensing", "other", "total")


def render(report: dict[str, Any]) -> str:
    """The report as a readable table (milliseconds unless stated)."""
    results = report["results"]
    m = report["machine"]
    lines = [
        f"discoverage-bench  ({' '.join(report['command'])})",
        f"machine: {m['nproc']} CPUs, {m['cpu_model']}; {m['platform']}; Python {m['python']}, "
        f"numpy {m['numpy']}, scipy {m['scipy'] or 'not installed'}, "
        f"discoverage {m['discoverage']}",
        f"load average at start {m['loadavg']}, at end {report.get('loadavg_end')}; "
        f"{report['elapsed_s']:.1f} s",
        "share of the CPUs used by other processes during each section (noise): "
        + ", ".join(
            f"{k} {'-' if v is None else f'{100 * v:.0f} %'}"
            for k, v in results.get("others_cpu_share", {}).items()
        ),
        "",
    ]
    if "fig7" in results:
        r = results["fig7"]
        lines += ["paper-fig7 to completion (median ms; engine from Python, result included)"]
        lines += _table(
            ("case", "engine", "reference", "speedup", "runs", "iterations"),
            [
                [
                    "paper-fig7",
                    _ms(r["engine_median_s"]),
                    _ms(r["reference_median_s"]),
                    f"{r['speedup']:.1f}x",
                    f"{len(r['engine_times_s'])}/{len(r['reference_times_s'])}",
                    f"{r['engine_iterations']}/{r['reference_iterations']}",
                ]
            ],
        )
        b = r["breakdown"]
        lines.append(
            "  engine run, where the time goes (median ms per run): build "
            f"{_ms(b['build_s'])}, "
            + ", ".join(f"{p} {_ms(b[p + '_s'])}" for p in (*PHASES, "other"))
            + f", result to Python {_ms(b['result_s'])}"
        )
        lines.append("")
    if "scaling" in results:
        cases = results["scaling"]
        frac = cases[0]["target_fraction"] if cases else 0.0
        lines.append(
            f"one iteration by phase, explored {100 * frac:.0f} % (median ms over "
            f"{next((c['iterations'] for c in cases if 'iterations' in c), 0)} iterations, "
            "round-robin; explored and frontier: first to last profiled iteration; sensing "
            "includes the frontier update; other = bookkeeping)"
        )
        lines += _table(
            ("N", "grid", "explored", "frontier", "fallback", *_PHASE_HEADER),
            _phase_rows(
                cases,
                lambda c: [
                    str(c["robots"]),
                    f"{c['grid']}^2",
                    f"{100 * c['explored_fraction']:.0f}-{100 * c['explored_fraction_end']:.0f}%",
                    f"{c['frontier_cells_min']}-{c['frontier_cells_max']}",
                    str(c["fallback_robots_max"]),
                ],
            ),
        )
        for c in cases:
            if "skipped" in c:
                lines.append(f"  skipped N={c['robots']} on {c['grid']}^2: {c['skipped']}")
        lines.append("")
    if "fixed-frontier" in results:
        f = results["fixed-frontier"]
        lines.append(
            f"N = {f['robots']} and the frontier held fixed (blobs of {f['blob_radius_cells']} "
            f"cells), grid growing (median ms, round-robin); growth {f['growth']:.2f}x"
        )
        lines += _table(
            ("grid", "frontier", *_PHASE_HEADER),
            _phase_rows(
                f["cases"],
                lambda c: [
                    f"{c['grid']}^2",
                    f"{c['frontier_cells_min']}-{c['frontier_cells_max']}",
                ],
            ),
        )
        builds = ", ".join(
            f"{c['grid']}^2 {1e3 * c['build_s']:.1f}" for c in f["cases"] if "build_s" in c
        )
        if builds:
            lines.append(f"  building each simulation, once (ms): {builds}")
        lines.append("")
    if "partition" in results:
        p = results["partition"]
        lines.append(
            "Voronoi partition alone (median ms; rust = inside Rust, python = cells as numpy; "
            "scipy bounded = mirrored points, exact cells)"
        )
        rows = []
        for c in p["cases"]:
            rows.append(
                [
                    str(c["robots"]),
                    _ms(c["rust_median_s"]),
                    _ms(c["rust_1thread_median_s"]),
                    _ms(c["python_median_s"]),
                    _ms(c.get("scipy_voronoi_median_s")),
                    _ms(c.get("scipy_bounded_median_s")),
                    f"{c['speedup_vs_scipy_bounded']:.1f}x"
                    if "speedup_vs_scipy_bounded" in c
                    else "-",
                    f"{c['max_area_difference_vs_scipy_m2']:.1e}"
                    if "max_area_difference_vs_scipy_m2" in c
                    else "-",
                ]
            )
        lines += _table(
            (
                "N",
                "rust",
                "rust 1 thr",
                "python",
                "scipy alone",
                "scipy bounded",
                "speedup",
                "area diff",
            ),
            rows,
        )
        if not p["scipy"]:
            lines.append(
                "  scipy is not installed: the scipy comparison was skipped "
                "(pip install 'discoverage[bench]')"
            )
        lines.append("")
    if "batch" in results:
        b = results["batch"]
        lines.append(
            f"batch of {b['runs']} random-start paper-fig7 runs (median ms; speedup = median "
            "of the 1-thread / n-thread ratios paired within each repeat; same results on "
            f"every thread count: {b['same_results']})"
        )
        paired = {"1": 1.0, "2": b["speedup_2_threads"]}
        paired[str(max(b["threads"]))] = b["speedup_all_threads"]
        lines += _table(
            ("threads", "median", "speedup"),
            [
                [t, _ms(s), f"{paired.get(t, b['median_s']['1'] / s):.2f}x"]
                for t, s in b["median_s"].items()
            ],
        )
        lines.append("")
    if "sweep" in results:
        w = results["sweep"]
        lines.append(
            f"sweep of {w['runs']} random-start paper-fig7 runs: the local batch against a "
            f"{w['workers']}-worker LocalCluster (chunks of {w['chunk_size']} runs; started "
            f"in {w['cluster_startup_s']:.1f} s, not timed); runs/s relative = median of the "
            f"paired local/cluster time ratios; CPU s = this process and the workers; "
            f"same rows: {w['same_rows']}"
        )
        rel = {
            "local": 1.0,
            "cluster": w["cluster_over_local"],
            "cluster_parquet": w["cluster_parquet_over_local"],
        }
        lines += _table(
            ("way", "median s", "runs/s", "runs/s vs local", "CPU s"),
            [
                [
                    way,
                    f"{m:.2f}",
                    f"{w['runs_per_s'][way]:.0f}",
                    f"{rel[way]:.2f}",
                    f"{w['cpu_s'][way]:.1f}",
                ]
                for way, m in w["median_s"].items()
            ],
        )
        lines.append("")
    if "memory" in results:
        mem = results["memory"]
        if "skipped" in mem:
            lines += [f"memory: skipped ({mem['skipped']})", ""]
        else:
            lines.append(
                f"peak memory (fresh process per grid): {mem['bytes_per_cell']:.3f} bytes per "
                "cell (slope)"
            )
            lines += _table(
                ("grid", "cells", "peak RSS MiB"),
                [
                    [f"{p['grid']}^2", str(p["cells"]), f"{p['peak_rss_bytes'] / 2**20:.1f}"]
                    for p in mem["probes"]
                ],
            )
            lines.append("")
    if "walls" in results:
        w = results["walls"]
        lines.append(
            "walls: line of sight and geodesic cells on a generated office map (median ms per "
            "iteration; paths() = every cell's owner, path and waypoint, from Python)"
        )
        lines += _table(
            ("grid", "robots", "paths", "explored", "iteration", "partition", "paths()", "skfmm"),
            [
                [
                    f"{c['grid']}^2",
                    str(c["robots"]),
                    c["paths"],
                    f"{100 * c['explored_fraction']:.0f} %",
                    _ms(c["total_s"]),
                    _ms(c["partition_s"]),
                    _ms(c["paths_s"]),
                    _ms(c["skfmm_s"]) if c["skfmm_s"] is not None else "not installed",
                ]
                for c in w["office"]
            ],
        )
        if "campus" in w:
            c = w["campus"]
            lines.append(
                f"campus ({c['grid_shape'][0]} x {c['grid_shape'][1]} cells, {c['robots']} "
                f"robots, {100 * c['explored_fraction']:.0f} % explored): median iteration "
                f"{_ms(c['total_s'])} ms (partition {_ms(c['partition_s'])} ms)"
            )
        lines.append("")
    if "controller" in results:
        cases = results["controller"]["cases"]
        lines.append(
            "Controller.decide on an int8 occupancy grid, half known (median ms; total = "
            "wall clock from Python, numpy out included; phases inside Rust; read = the grid "
            "and its frontier)"
        )
        lines += _table(
            ("case", "grid", "cells", "frontier", "fallback", *CONTROLLER_PHASES, "total"),
            [
                [
                    c["case"],
                    f"{c['grid'][0]}x{c['grid'][1]}",
                    c["cell_model"],
                    str(c["frontier_cells"]),
                    str(c["fallback_robots"]),
                    *(_ms(c["phases_s"][p]) for p in CONTROLLER_PHASES),
                    _ms(c["median_s"]),
                ]
                for c in cases
            ],
        )
        lines.append("")
    if "planners" in results:
        pl = results["planners"]
        lines.append(
            f"planners: one decision at N={pl['robots']} on {pl['grid']}^2, {pl['map']}, "
            f"explored {100 * pl['explored_fraction']:.0f} %, {pl['rounds']} rounds "
            "(median ms; ratio: median over rounds of its time over DisCoverage's)"
        )
        lines += _table(
            ("planner", "decide", "ratio"),
            [
                [name, _ms(e["decide_s"]), f"{e['ratio']:.2f}x"]
                for name, e in pl["planners"].items()
            ],
        )
        lines.append("")
    if "env" in results:
        lines += _render_env(results["env"])
    if "viewer" in results:
        v = results["viewer"]
        lines.append(
            f"viewer: a run of N={v['robots']} on {v['grid']}^2 ({v['iterations']} iterations, "
            f"{v['end_reason']}): run {v['run_s']:.1f} s, page written in {v['html_s']:.1f} s, "
            f"{v['bytes'] / 1e6:.2f} MB ("
            + ", ".join(f"{k} {n / 1e6:.2f}" for k, n in v["field_bytes"].items())
            + ")"
        )
        br = v["browser"]
        if br is None:
            lines.append(f"  in the browser: not measured ({v.get('browser_skipped')})")
        else:
            lines.append(
                f"  headless Chromium: ready to scrub {_ms(br['load_s'])} ms after navigation "
                f"(in the page {_ms(br['in_page_s'])} ms); an iteration drawn in "
                f"{_ms(br['draw_s'])} ms (median, first time; max {_ms(br['draw_max_s'])}, "
                f"again {_ms(br['draw_again_s'])}); errors: {len(br['errors'])}"
            )
        lines.append("")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="discoverage-bench",
        description=(
            "Measure the discoverage engine side by side in one run (medians over repeats): "
            "paper-fig7 against the numpy reference, one iteration by phase at scale, the "
            "partition against scipy, batch threads, memory per cell, the Controller on a "
            "large occupancy grid (the targets they are held against are in "
            "benches/RESULTS.md)."
        ),
    )
    parser.add_argument("--quick", action="store_true", help="a reduced run (under a minute)")
    parser.add_argument("--out", metavar="FILE", help="write every raw number as JSON to FILE")
    parser.add_argument(
        "--only",
        metavar="SECTION",
        action="append",
        choices=SECTIONS,
        help=f"run only this section (repeatable): {', '.join(SECTIONS)}",
    )
    parser.add_argument(
        "--sweep-runs",
        type=checks.POSITIVE.argument,
        metavar="N",
        help="runs in the sweep section (default 20000; --quick 2000)",
    )
    parser.add_argument(
        "--memory-probe", type=checks.POSITIVE.argument, metavar="GRID", help=argparse.SUPPRESS
    )
    args = parser.parse_args(argv)
    if args.memory_probe is not None:
        print(json.dumps(memory_probe(args.memory_probe)))
        return 0
    out = Path(args.out) if args.out else None
    if out is not None:
        problem = _out_problem(out)
        if problem:  # before the run, so that minutes of measuring are not thrown away
            parser.error(f"--out {out}: {problem}")
    settings = Settings.quick() if args.quick else Settings.full()
    if args.sweep_runs is not None:
        settings = dataclasses.replace(settings, sweep_runs=args.sweep_runs)
    command = ["discoverage-bench", *(sys.argv[1:] if argv is None else argv)]
    report = make_report(settings, args.only or list(SECTIONS), command)
    sys.stdout.write(render(report))
    if out is not None:
        text = json.dumps(_json_ready(report), indent=2, allow_nan=False) + "\n"
        try:  # all or nothing: a temporary file renamed into place
            write_outputs(out.parent, {out.name: text}, force=True)
        except DiscoverageError as e:
            print(f"discoverage-bench: error: {e}", file=sys.stderr)
            return 1
    return 0


def _out_problem(out: Path) -> str | None:
    """Why the JSON cannot go to ``out``, or None: a directory, or a parent that is a file
    or that this process cannot write into (missing folders are created)."""
    if out.is_dir():
        return "is a directory; give a file name"
    folder = out.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        return f"{folder} is not a folder"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"cannot write into {folder}"
    return None


def _json_ready(value: Any) -> Any:
    """``value`` with every NaN or infinite float as None (JSON has no such numbers)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    return value


def make_report(
    settings: Settings, sections: Sequence[str], command: Sequence[str]
) -> dict[str, Any]:
    """Runs the ``sections`` and returns the whole report: the command, the machine, the
    settings and every raw number by section (JSON-ready)."""
    machine = machine_info()
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    t0 = time.perf_counter()
    results = run_benchmarks(settings, sections)
    return {
        "command": list(command),
        "started": started,
        "elapsed_s": time.perf_counter() - t0,
        "machine": machine,
        "loadavg_end": _loadavg(),
        "settings": dataclasses.asdict(settings),
        "sections": list(sections),
        "results": results,
    }


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
