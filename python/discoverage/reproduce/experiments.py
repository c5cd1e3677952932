"""The paper's experiments: runs that return numbers.

Each experiment (:func:`fig3`, :func:`fig5`, :func:`fig6`, :func:`fig7`, :func:`sweeps`,
:func:`random_starts`, :func:`choices`) runs the engine and returns its ``numbers`` (plain
JSON-ready values: what ``numbers.json`` holds and the report is written from) together
with what the figures draw (runs, snapshots, sampled objectives). Nothing here draws or
writes, and nothing needs matplotlib.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from discoverage import _core, checks, plot
from discoverage.sweep import Progress, Stats, SweepResult, run_scenarios, run_sweep

# Cell states of ``Simulation.states``.
FREE, OBSTACLE, FRONTIER = 1, 2, 3


def _wrap(x: float) -> float:
    """``x`` wrapped into [-pi, pi) (eq. 3)."""
    return x - 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))


__all__ = [
    "CHOICES",
    "LEVELS",
    "PAPER",
    "Attribution",
    "Choices",
    "Experiments",
    "Fig3",
    "Fig5",
    "Fig5Run",
    "Fig6",
    "Fig7",
    "RandomStarts",
    "Settings",
    "Sweeps",
    "choices",
    "fig3",
    "fig5",
    "fig5_run",
    "fig6",
    "fig6_moment",
    "fig7",
    "newly_explored_by_robot",
    "random_starts",
    "run_all",
    "sweeps",
    "to_json",
]

FloatArray = npt.NDArray[np.float64]
PI = math.pi

#: The paper's numbers (Sections III-C and IV).
PAPER: dict[str, Any] = {
    "fig3_maxima_theta_0.5": [-PI / 4, 3 * PI / 4],
    "fig3_maxima_theta_2": [-3 * PI / 4, PI / 4],
    "fig6_maxima": [-1.99, 1.31],
    "fig7_iterations_to_98": 50,
    "fig7_iterations_to_100": 70,
    "fig7_mean_newly_1_20": 36,
    "fig7_mean_newly_1_20_without_p1": 45,
    "time_optimal_rate": 50,
    "theta_sweep": [58.6, 6.68],
    "sigma_sweep": [57.0, 6.75],
}

#: Explored percentages whose iteration is reported.
LEVELS = (90, 95, 98, 100)
#: The first phase of a run, whose mean newly explored cells the paper quotes (iterations
#: 1-20; ``RunResult.newly_explored[1:21]``, as ``sweep.metrics`` computes it).
EARLY = (1, 20)
#: The sweeps' ranges (the paper's).
SPANS = {"theta": (0.5, 1.0), "sigma": (1.5, 3.0)}
#: The coarser sweep the paper may have used, for comparison.
COARSE_POINTS = 11


@dataclass(frozen=True)
class Settings:
    """How much to run. ``quick``: 5 sweep values instead of 51, 10 random starts instead
    of 100, two grid resolutions for Fig. 3 instead of four, figures at 90 dpi instead of
    110, no GIF."""

    quick: bool = False
    threads: int | None = None
    progress: Progress = True
    sweep_points: int = 51
    random_starts: int = 100
    fig3_resolutions: tuple[float, ...] = (0.1, 0.05, 0.025, 0.0125)
    dpi: int = 110
    gif: bool = True

    def __post_init__(self) -> None:
        checks.threads(self.threads)
        for name in ("sweep_points", "random_starts", "dpi"):
            checks.positive_int(getattr(self, name), name)

    @staticmethod
    def make(
        quick: bool = False, threads: int | None = None, progress: Progress = True
    ) -> Settings:
        if quick:
            # 90 dpi: quick, and still readable (45 was not)
            return Settings(True, threads, progress, 5, 10, (0.1, 0.05), 90, False)
        return Settings(False, threads, progress)

    def numbers(self) -> dict[str, Any]:
        """What the report says about the run's size."""
        full = Settings()
        return {
            "quick": self.quick,
            "sweep_points": self.sweep_points,
            "random_starts": self.random_starts,
            "fig3_resolutions": list(self.fig3_resolutions),
            "engine_version": _core.__version__,
            "gif": self.gif,
            "early_iterations": list(EARLY),
            "full_run": {"sweep_points": full.sweep_points, "random_starts": full.random_starts},
        }


def _early(result: _core.RunResult) -> npt.NDArray[np.uint64]:
    return result.newly_explored[EARLY[0] : EARLY[1] + 1]


def _scene(s: _core.Scenario) -> dict[str, Any]:
    """A scenario's parameters as the report quotes them."""
    density = s.density
    return {
        "region": s.region.tolist(),
        "robots": s.robot_positions.tolist(),
        "headings": s.robot_headings.tolist(),
        "density": {k: np.asarray(v).tolist() for k, v in density.items()},
        "resolution": s.resolution,
        "vision_radius": s.vision_radius,
        "speed": s.speed,
        "theta": s.theta,
        "sigma": s.sigma,
        "heading_mode": s.heading_mode,
        "neighbourhood": s.neighbourhood,
    }


# --------------------------------------------------------------------------------------------
# Fig. 3: H over the heading for theta = 0.5 and theta = 2
# --------------------------------------------------------------------------------------------

FIG3_THETAS = (0.5, 2.0)
#: Headings at which H is sampled before each local maximum is refined.
FIG3_SAMPLES = 3600
#: Local maxima this close (rad) to a highest one are bumps of the same flat top.
FIG3_TOP_WIDTH = 0.1


@dataclass
class Fig3:
    """The Fig. 3 scene and H over the heading for each of :data:`FIG3_THETAS`."""

    numbers: dict[str, Any]
    snapshot: plot.Snapshot
    curves: tuple[plot.ObjectiveCurve, plot.ObjectiveCurve]


def fig3(st: Settings) -> Fig3:
    scenario = _core.Scenario.preset("paper-fig3")
    snap = plot.snapshot(_core.Simulation(scenario))
    c05, c2 = (plot.objective_curve(snap, theta=th, samples=FIG3_SAMPLES) for th in FIG3_THETAS)
    p = snap.positions[0]
    w = snap.frontier_weights()
    engine = {
        th: [
            _core.best_heading(p, snap.frontier, w, prev, th, snap.scenario.sigma, "global")
            for prev in (-PI / 2, PI / 2)
        ]
        for th in FIG3_THETAS
    }
    refinement = []
    for res in st.fig3_resolutions:
        s = scenario.replace(resolution=res)
        sn = plot.snapshot(_core.Simulation(s))
        cv = plot.objective_curve(sn, theta=2.0, samples=FIG3_SAMPLES)
        pos_top = [float(x) for x in cv.top if 0 < x < PI / 2]
        eng = _core.best_heading(
            sn.positions[0], sn.frontier, sn.frontier_weights(), 0.0, 2.0, s.sigma, "global"
        )
        refinement.append(
            {
                "resolution": res,
                "frontier_cells": len(sn.frontier),
                "top_near_pi_4": pos_top,
                "largest_error_top": max(abs(x - PI / 4) for x in pos_top),
                "engine_global_heading": eng,
                # either maximum of the pair pi apart is right
                "engine_error": min(abs(_wrap(eng - PI / 4)), abs(_wrap(eng + 3 * PI / 4))),
            }
        )
    # The bumps of the flat top at theta = 2: the local maxima next to a highest one.
    on_top = [
        v
        for x, v in zip(c2.maxima, c2.maxima_values)
        if any(abs(_wrap(float(x - t))) <= FIG3_TOP_WIDTH for t in c2.top)
    ]
    best = float(c2.maxima_values[0])
    engine_2 = np.array(engine[2.0])
    engine_h = _core.objective(p, engine_2, snap.frontier, w, 2.0, snap.scenario.sigma)
    numbers = {
        "frontier_cells": len(snap.frontier),
        "maxima_theta_0.5": c05.top.tolist(),
        "maxima_theta_2": c2.top.tolist(),
        "local_maxima_theta_2": c2.maxima.tolist(),
        "local_maxima_values_theta_2": c2.maxima_values.tolist(),
        "engine_global_heading_theta_0.5": engine[0.5],
        "engine_global_heading_theta_2": engine[2.0],
        "theta_2_refinement": refinement,
        "scene": {**_scene(scenario), "samples": FIG3_SAMPLES, "thetas": list(FIG3_THETAS)},
        "angular_weight_at_pi_theta_2": math.exp(-(PI**2) / (2 * 2.0**2)),
        "top_relative_spread_theta_2": (best - min(on_top)) / best,
        "engine_relative_deficit_theta_2": float(np.max(1.0 - engine_h / best)),
        "engine_distance_to_top_theta_2": max(
            min(abs(_wrap(float(e - t))) for t in c2.top) for e in engine_2
        ),
    }
    return Fig3(numbers, snap, (c05, c2))


# --------------------------------------------------------------------------------------------
# Fig. 5: the oscillation without the distance component
# --------------------------------------------------------------------------------------------

FIG5_REGION = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 3.0], [0.0, 3.0]])
FIG5_RESOLUTION = 0.2  # m
FIG5_VISION_RADIUS = 1.5  # m
FIG5_SPEED = 0.2  # m per iteration
FIG5_THETA = 0.5
FIG5_BAND = (5.0, 15.0)  # x range explored at the start, m
FIG5_START = (9.0, 1.5)
FIG5_HEADING = 0.0
FIG5_NO_DISTANCE_SIGMA = 1e6  # m: the distance component is 1 - 2e-10 at 20 m
FIG5_STEPS = 200
FIG5_TAIL = 20  # iterations at the end whose x range shows the oscillation


@dataclass
class Fig5Run:
    """One run of the Fig. 5 corridor: the positions (K+1, 2), headings (K+1,), explored
    fraction (K+1,), and the states at the start and at the end."""

    label: str
    sigma: float
    mode: str
    positions: FloatArray
    headings: FloatArray
    explored: FloatArray
    start_states: npt.NDArray[np.uint8]
    end_states: npt.NDArray[np.uint8]
    scenario: _core.Scenario

    @property
    def complete(self) -> bool:
        return bool(self.explored[-1] >= 1.0)

    @property
    def iterations(self) -> int:
        return len(self.explored) - 1

    def snapshot(self, end: bool) -> plot.Snapshot:
        k = self.iterations if end else 0
        return _corridor_snapshot(
            self.scenario,
            self.end_states if end else self.start_states,
            self.positions[: k + 1],
            float(self.headings[k]),
            k,
        )


def _cell_centres(sim: _core.Simulation) -> tuple[FloatArray, FloatArray]:
    """The x and y of every cell centre of ``sim``'s grid, shape (ny, nx) each."""
    ny, nx = sim.states.shape
    ox, oy = sim.origin
    res = sim.resolution
    return np.meshgrid(ox + res * (np.arange(nx) + 0.5), oy + res * (np.arange(ny) + 0.5))


def _corridor_snapshot(
    scenario: _core.Scenario,
    states: npt.NDArray[np.uint8],
    trajectory: FloatArray,
    heading: float,
    k: int,
) -> plot.Snapshot:
    sim = _core.Simulation(scenario)
    cx, cy = _cell_centres(sim)
    idx = np.flatnonzero(states.ravel() == FRONTIER).astype(np.uint32)
    frontier = np.column_stack([cx.ravel()[idx], cy.ravel()[idx]])
    return plot.Snapshot(
        scenario=scenario,
        iteration=k,
        states=states.copy(),
        origin=sim.origin,
        resolution=sim.resolution,
        positions=trajectory[-1:].copy(),
        headings=np.array([heading]),
        cells=[FIG5_REGION.copy()],
        frontier=frontier,
        frontier_indices=idx,
        frontier_owners=np.zeros(len(idx), dtype=np.uint32),
        explored_fraction=float(np.mean(states[states != OBSTACLE] == FREE)),
        trajectories=trajectory[:, None, :].copy(),
    )


def fig5_run(
    sigma: float, mode: str = "global", heading: float = FIG5_HEADING, steps: int = FIG5_STEPS
) -> Fig5Run:
    """The corridor of Fig. 5 (a scene of our own: the paper gives none): a 20 m x 3 m
    region explored between x = 5 and x = 15 (a prior map: ``Simulation.reveal_cells``),
    one robot at (9, 1.5), run by the engine for at most ``steps`` iterations or until the
    corridor is explored (never stopped as stalled)."""
    steps = checks.nonnegative_int(steps, "steps")
    scenario = _core.Scenario(
        FIG5_REGION,
        [list(FIG5_START)],
        headings=[heading],
        resolution=FIG5_RESOLUTION,
        vision_radius=FIG5_VISION_RADIUS,
        speed=FIG5_SPEED,
        theta=FIG5_THETA,
        sigma=sigma,
        heading_mode=mode,
        name="fig5-corridor",
        max_iterations=steps,
        stall_iterations=steps + 1,
    )
    sim = _core.Simulation(scenario)
    lo, hi = FIG5_BAND
    cx, _ = _cell_centres(sim)
    sim.reveal_cells((sim.states != OBSTACLE) & (cx > lo) & (cx < hi))
    start_states = sim.states
    result = sim.run()
    label = (
        "without distance component" if sigma >= 1e5 else f"with distance component, σ = {sigma:g}"
    )
    return Fig5Run(
        label=f"{label} ({mode})",
        sigma=sigma,
        mode=mode,
        positions=result.positions[:, 0, :].copy(),
        headings=result.headings[:, 0].copy(),
        explored=result.explored_fraction.copy(),
        start_states=start_states,
        end_states=sim.states,
        scenario=scenario,
    )


@dataclass
class Fig5:
    """The four corridor runs (without / with the distance component, global / local) and
    H at the start without and with it."""

    numbers: dict[str, Any]
    runs: list[Fig5Run]
    first: tuple[plot.ObjectiveCurve, plot.ObjectiveCurve]


def fig5(st: Settings) -> Fig5:
    off = FIG5_NO_DISTANCE_SIGMA
    runs = [
        fig5_run(off, "global"),
        fig5_run(off, "local"),
        fig5_run(2.0, "global"),
        fig5_run(2.0, "local"),
    ]
    start = runs[0].snapshot(False)
    first = (plot.objective_curve(start, sigma=off), plot.objective_curve(start, sigma=2.0))
    numbers = {
        "scene": {
            "region": FIG5_REGION.tolist(),
            "resolution": FIG5_RESOLUTION,
            "vision_radius": FIG5_VISION_RADIUS,
            "speed": FIG5_SPEED,
            "theta": FIG5_THETA,
            "explored_band": list(FIG5_BAND),
            "start": list(FIG5_START),
            "no_distance_sigma": FIG5_NO_DISTANCE_SIGMA,
            "start_heading": FIG5_HEADING,
            "steps": FIG5_STEPS,
            "x_range_iterations": FIG5_TAIL,
        },
        "first_heading_without_distance": float(runs[0].headings[1]),
        "first_heading_with_distance": float(runs[2].headings[1]),
        "runs": [
            {
                "label": r.label,
                "sigma": r.sigma,
                "mode": r.mode,
                "iterations": r.iterations,
                "complete": r.complete,
                "explored_fraction": float(r.explored[-1]),
                "x_range_last_20": [
                    float(r.positions[-FIG5_TAIL:, 0].min()),
                    float(r.positions[-FIG5_TAIL:, 0].max()),
                ],
            }
            for r in runs
        ],
    }
    return Fig5(numbers, runs, first)


# --------------------------------------------------------------------------------------------
# Fig. 6: one robot, the map after some iterations and H at that moment
# --------------------------------------------------------------------------------------------


def fig6_moment(result: _core.RunResult, target: Sequence[float] = (-1.99, 1.31)) -> dict[str, Any]:
    """The iteration whose two highest maxima of H come closest to ``target`` (the paper's
    Fig. 6b, whose iteration the paper does not give): sum of the two angle errors."""
    sim = _core.Simulation(result.scenario)
    h = np.linspace(-PI, PI, 721)[:-1]
    best: dict[str, Any] = {"error": math.inf}
    while True:
        snap = plot.Snapshot.of_simulation(sim)
        if len(snap.frontier):
            values = _core.objective(
                snap.positions[0],
                h,
                snap.frontier,
                snap.frontier_weights(),
                snap.scenario.theta,
                snap.scenario.sigma,
            )
            n = len(h)
            peaks = [
                i
                for i in range(n)
                if values[i] > values[i - 1] and values[i] >= values[(i + 1) % n]
            ]
            if len(peaks) >= 2:
                top = sorted(peaks, key=lambda i: -values[i])[:2]
                a, b = sorted(float(h[i]) for i in top)
                err = abs(_wrap(a - target[0])) + abs(_wrap(b - target[1]))
                if err < best["error"]:
                    best = {"error": float(err), "iteration": sim.iteration}
        if sim.done:
            break
        sim.step()
    return best


@dataclass
class Fig6:
    """The ``paper-fig6`` run at the iteration shown, and H there."""

    numbers: dict[str, Any]
    snapshot: plot.Snapshot
    curve: plot.ObjectiveCurve


def fig6(st: Settings) -> Fig6:
    scenario = _core.Scenario.preset("paper-fig6")
    result = _core.Simulation(scenario).run()
    moment = fig6_moment(result, PAPER["fig6_maxima"])
    k = int(moment["iteration"])
    snap = plot.snapshot(result, k)
    curve = plot.objective_curve(snap)
    two = np.sort(curve.maxima[:2])
    numbers = {
        "iterations": result.iterations,
        "end_reason": result.end_reason,
        "iteration_shown": k,
        "position": snap.positions[0].tolist(),
        "explored_fraction": snap.explored_fraction,
        "maxima": two.tolist(),
        "second_over_first": float(curve.maxima_values[1] / curve.maxima_values[0])
        if len(curve.maxima) > 1
        else None,
        "scene": _scene(scenario),
    }
    return Fig6(numbers, snap, curve)


# --------------------------------------------------------------------------------------------
# Fig. 7: the five-robot run
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Attribution:
    """Newly explored cells of iterations 1..K per robot, shape (K, N) each: ``shares``
    credits a cell revealed in iteration k to the robots whose vision disc at p^(k) holds
    its centre (the sensing rule of algorithm.md section 3), in equal shares when several
    do, so each row sums to ``RunResult.newly_explored[k]`` exactly; ``alone`` counts the
    cells that only that robot revealed (what the others would not have revealed in that
    iteration)."""

    shares: FloatArray
    alone: FloatArray

    @property
    def total(self) -> FloatArray:
        return np.asarray(self.shares.sum(axis=1))


def newly_explored_by_robot(scenario: _core.Scenario, iterations: int) -> Attribution:
    """:class:`Attribution` of the first ``iterations`` iterations of a run of ``scenario``."""
    iterations = checks.nonnegative_int(iterations, "iterations")
    sim = _core.Simulation(scenario)
    gx, gy = _cell_centres(sim)
    # The sensing rule of algorithm.md section 3: centre within r, relative tolerance on r².
    limit = scenario.vision_radius**2 * (1.0 + _core.EPS_SENSE)
    shares = np.zeros((iterations, scenario.num_robots))
    alone = np.zeros((iterations, scenario.num_robots))
    for k in range(iterations):
        if sim.done:
            break
        before = sim.states
        sim.step()
        newly = (before != FREE) & (sim.states == FREE)
        cx, cy = gx[newly], gy[newly]
        sees = np.array([(cx - px) ** 2 + (cy - py) ** 2 <= limit for px, py in sim.positions])
        count = sees.sum(axis=0)  # (cells,): how many robots see each new cell
        shares[k] = (sees / np.maximum(count, 1)).sum(axis=1)
        alone[k] = (sees & (count == 1)).sum(axis=1)
    return Attribution(shares, alone)


def _fallback_iterations(scenario: _core.Scenario, iterations: int) -> list[list[int]]:
    """For each robot, the iterations k (1-based, as in RunResult) whose decision put it in
    the centroidal fallback (no frontier cell in its Voronoi cell)."""
    sim = _core.Simulation(scenario)
    out: list[list[int]] = [[] for _ in range(scenario.num_robots)]
    for _ in range(iterations):
        if sim.done:
            break
        sim.step()
        for i in np.flatnonzero(sim.fallback):
            out[int(i)].append(sim.iteration)
    return out


@dataclass
class Fig7:
    """The runs of Fig. 7: the paper's (``local``), with phi = 1 (``flat``) and with the
    global heading search (``glob``)."""

    numbers: dict[str, Any]
    local: _core.RunResult
    flat: _core.RunResult
    glob: _core.RunResult


def fig7(st: Settings) -> Fig7:
    base = _core.Scenario.preset("paper-fig7")
    local, flat, glob, four = run_scenarios(
        [
            base,
            _core.Scenario.preset("paper-fig7f"),
            base.replace(heading_mode="global"),
            base.replace(robots=base.robot_positions[1:].tolist(), name="paper-fig7 without p1"),
        ],
        threads=st.threads,
        progress=False,
    )
    early = EARLY[1] - EARLY[0] + 1
    att = newly_explored_by_robot(base, early)
    if not np.allclose(att.total, _early(local)):
        raise RuntimeError("the attribution does not add up to the recorded newly explored cells")
    by_robot = att.shares
    others = by_robot[:, 1:].sum(axis=1)
    others_union = att.total - att.alone[:, 0]
    n = base.num_robots
    least = int(np.argmin(by_robot.mean(axis=0)))
    s = local.summary
    last = local.iterations
    numbers = {
        "iterations_to": {str(lv): s[f"iterations_to_{lv}"] for lv in LEVELS},
        "end_reason": s["end_reason"],
        "time_optimal_rate": s["time_optimal_rate"],
        "mean_newly_1_20": float(_early(local).mean()),
        "mean_newly_1_20_by_robot": by_robot.mean(axis=0).tolist(),
        "mean_newly_1_20_others": float(others.mean()),
        "mean_newly_1_20_others_per_robot": float(others.mean() / (n - 1)),
        "mean_newly_1_20_others_scaled_to_5": float(others.mean() * n / (n - 1)),
        "mean_newly_1_20_alone_by_robot": att.alone.mean(axis=0).tolist(),
        "mean_newly_1_20_others_union": float(others_union.mean()),
        "fallback_iterations_1_20_by_robot": _fallback_iterations(base, EARLY[1]),
        "least_robot": least,
        "mean_newly_1_20_without_least_scaled_to_5": float(
            (att.total - by_robot[:, least]).mean() * n / (n - 1)
        ),
        "four_robot_run_mean_newly_1_20": float(_early(four).mean()),
        "four_robot_run_iterations": four.iterations,
        "global_iterations_to": {str(lv): glob.summary[f"iterations_to_{lv}"] for lv in LEVELS},
        "global_mean_newly_1_20": float(_early(glob).mean()),
        "fig7f_iterations_to": {str(lv): flat.summary[f"iterations_to_{lv}"] for lv in LEVELS},
        "fig7f_mean_newly_1_20": float(_early(flat).mean()),
        "first_fallback_iteration": int(np.flatnonzero(local.fallback_robots)[0])
        if np.any(local.fallback_robots)
        else None,
        "moments": [0, round(0.3 * last), int(s["iterations_to_90"] or last // 2), last],
        "scene": _scene(base),
        "fig7f_iterations": flat.iterations,
    }
    numbers["grid_offsets"] = grid_offsets(base, st)
    return Fig7(numbers, local, flat, glob)


#: The sub-cell shifts of the lattice that Fig. 7 is run over (``grid_offset``, x and y).
OFFSET_STEPS = (0.0, 0.25, 0.5, 0.75)


def grid_offsets(base: _core.Scenario, st: Settings) -> dict[str, Any]:
    """Fig. 7 over the 16 shifts of the cell lattice against the region (the paper leaves
    the grid's placement open; it moves the run's end most): the iterations to 98 % and to
    100 % of each, and how many reach each level before the paper does."""
    shifts = [(ox, oy) for oy in OFFSET_STEPS for ox in OFFSET_STEPS]
    runs = run_scenarios(
        [base.replace(grid_offset=list(o)) for o in shifts], threads=st.threads, progress=False
    )
    at98 = [r.summary["iterations_to_98"] for r in runs]
    at100 = [r.summary["iterations_to_100"] for r in runs]

    def before(values: list[int | None], paper: int) -> int:
        return sum(v is not None and v < paper for v in values)

    return {
        "runs": len(shifts),
        "steps": list(OFFSET_STEPS),
        "offsets": [list(o) for o in shifts],
        "iterations_to_98": at98,
        "iterations_to_100": at100,
        "before_paper_98": before(at98, PAPER["fig7_iterations_to_98"]),
        "before_paper_100": before(at100, PAPER["fig7_iterations_to_100"]),
    }


# --------------------------------------------------------------------------------------------
# Robustness sweeps over theta and sigma
# --------------------------------------------------------------------------------------------


def _sweep_values(lo: float, hi: float, n: int) -> list[float]:
    return [round(float(x), 12) for x in np.linspace(lo, hi, n)]


def _stats_dict(s: Stats) -> dict[str, Any]:
    return {
        "mean": s.mean,
        "sd": s.sd,
        "n": s.n,
        "missing": s.missing,
        "min": s.minimum,
        "max": s.maximum,
    }


@dataclass
class Sweeps:
    """The theta and sigma sweeps (``tables``: "theta", "sigma"), local and global."""

    numbers: dict[str, Any]
    tables: dict[str, SweepResult]


def sweeps(st: Settings) -> Sweeps:
    base = _core.Scenario.preset("paper-fig7")
    tables: dict[str, SweepResult] = {}
    for name, (lo, hi) in SPANS.items():
        tables[name] = run_sweep(
            base,
            {"heading_mode": ["local", "global"], name: _sweep_values(lo, hi, st.sweep_points)},
            threads=st.threads,
            progress=st.progress,
            label=f"{name} sweep",
        )
    numbers: dict[str, Any] = {}
    for name, t in tables.items():
        for mode in ("local", "global"):
            sub = t.where(heading_mode=mode)
            numbers[f"{name}_{mode}"] = _stats_dict(sub.stats("iterations"))
            numbers[f"{name}_{mode}_population_sd"] = float(np.std(sub.values("iterations")))
            numbers[f"{name}_{mode}_complete"] = sum(
                r["end_reason"] == "complete" for r in sub.rows
            )
        if st.sweep_points >= COARSE_POINTS:
            coarse = _sweep_values(*SPANS[name], COARSE_POINTS)
            sub = t.where(heading_mode="local")
            keep = [
                j for j, r in enumerate(sub.rows) if any(abs(r[name] - c) < 1e-9 for c in coarse)
            ]
            v = sub.values("iterations")[keep]
            numbers[f"{name}_local_11_values"] = {
                "mean": float(v.mean()),
                "sd": float(np.std(v, ddof=1)),
                "n": len(v),
            }
    numbers["spans"] = {name: list(span) for name, span in SPANS.items()}
    return Sweeps(numbers, tables)


# --------------------------------------------------------------------------------------------
# Random start configurations
# --------------------------------------------------------------------------------------------

RANDOM_ROBOTS = 5


@dataclass
class RandomStarts:
    """Seeded random starts of the Fig. 7 robots, local and global."""

    numbers: dict[str, Any]
    table: SweepResult


def random_starts(st: Settings) -> RandomStarts:
    base = _core.Scenario.preset("paper-fig7")
    table = run_sweep(
        base,
        {"heading_mode": ["local", "global"]},
        seeds=list(range(st.random_starts)),
        robots=RANDOM_ROBOTS,
        threads=st.threads,
        progress=st.progress,
        label="random starts",
    )
    numbers: dict[str, Any] = {"count": st.random_starts, "seeds": [0, st.random_starts - 1]}
    for mode in ("local", "global"):
        sub = table.where(heading_mode=mode)
        numbers[mode] = {str(lv): _stats_dict(sub.stats(f"iterations_to_{lv}")) for lv in LEVELS}
        numbers[mode]["complete"] = sum(r["end_reason"] == "complete" for r in sub.rows)
        numbers[mode]["mean_newly_1_20"] = _stats_dict(sub.stats("mean_newly_explored_1_20"))
    numbers["robots"] = RANDOM_ROBOTS
    return RandomStarts(numbers, table)


# --------------------------------------------------------------------------------------------
# Interpretation choices and their effect
# --------------------------------------------------------------------------------------------

CHOICES: list[tuple[str, str, dict[str, Any]]] = [
    ("ours", "as implemented (docs/algorithm.md)", {}),
    ("global heading", "global maximum of H instead of the local one", {"heading_mode": "global"}),
    ("4-neighbourhood", "frontier rule with 4 neighbours instead of 8", {"neighbourhood": 4}),
    ("free motion", "no cut at the own Voronoi cell's border", {"stay_in_cell": False}),
    (
        "sensing: whole cell inside",
        "a cell is seen when all of it lies within r (the authors' later tool)",
        {"sensing_rule": "cell_inside"},
    ),
    (
        "sensing: cell touches",
        "a cell is seen when any part of it lies within r",
        {"sensing_rule": "cell_touches"},
    ),
]


@dataclass
class Choices:
    """One row per interpretation choice: Fig. 7 and both sweeps rerun with it."""

    numbers: list[dict[str, Any]]


def choices(st: Settings) -> Choices:
    base = _core.Scenario.preset("paper-fig7")
    rows: list[dict[str, Any]] = []
    plan: list[_core.Scenario] = []
    for _name, _what, change in CHOICES:
        b = base.replace(**change) if change else base
        plan.append(b)
        for param, (lo, hi) in SPANS.items():
            plan.extend(b.replace(**{param: x}) for x in _sweep_values(lo, hi, st.sweep_points))
    results = run_scenarios(plan, threads=st.threads, progress=st.progress, label="choices")
    step = 1 + 2 * st.sweep_points
    for j, (name, what, change) in enumerate(CHOICES):
        chunk = results[j * step : (j + 1) * step]
        fig7r = chunk[0]
        th = np.array([r.iterations for r in chunk[1 : 1 + st.sweep_points]], dtype=float)
        sg = np.array([r.iterations for r in chunk[1 + st.sweep_points :]], dtype=float)
        rows.append(
            {
                "choice": name,
                "what": what,
                "change": json.dumps(change),
                "fig7_iterations_to_98": fig7r.summary["iterations_to_98"],
                "fig7_iterations_to_100": fig7r.summary["iterations_to_100"],
                "fig7_mean_newly_1_20": float(_early(fig7r).mean()),
                "theta_sweep_mean": float(th.mean()),
                "theta_sweep_sd": float(np.std(th, ddof=1)),
                "sigma_sweep_mean": float(sg.mean()),
                "sigma_sweep_sd": float(np.std(sg, ddof=1)),
            }
        )
    return Choices(rows)


# --------------------------------------------------------------------------------------------
# All of them
# --------------------------------------------------------------------------------------------


@dataclass
class Experiments:
    """Every experiment of one reproduction, run with ``settings``."""

    settings: Settings
    fig3: Fig3
    fig5: Fig5
    fig6: Fig6
    fig7: Fig7
    sweeps: Sweeps
    random_starts: RandomStarts
    choices: Choices

    @property
    def numbers(self) -> dict[str, Any]:
        """Every number, by experiment (``numbers.json``; see :func:`to_json`)."""
        return {
            "settings": self.settings.numbers(),
            "paper": PAPER,
            "fig3": self.fig3.numbers,
            "fig5": self.fig5.numbers,
            "fig6": self.fig6.numbers,
            "fig7": self.fig7.numbers,
            "sweeps": self.sweeps.numbers,
            "random_starts": self.random_starts.numbers,
            "choices": self.choices.numbers,
        }

    def tables(self) -> dict[str, str]:
        """The runs behind the sweeps, one CSV row per run (file name -> text)."""
        return {
            "sweep_theta.csv": self.sweeps.tables["theta"].to_csv(),
            "sweep_sigma.csv": self.sweeps.tables["sigma"].to_csv(),
            "random_starts.csv": self.random_starts.table.to_csv(),
            "choices.csv": SweepResult(self.choices.numbers, []).to_csv(),
        }


def run_all(st: Settings) -> Experiments:
    """Runs every experiment with the settings ``st``."""
    return Experiments(
        st, fig3(st), fig5(st), fig6(st), fig7(st), sweeps(st), random_starts(st), choices(st)
    )


def to_json(numbers: dict[str, Any]) -> str:
    """The numbers as the text of ``numbers.json`` (NaN and infinities as null)."""
    return json.dumps(_finite(numbers), indent=2, default=_json_default, allow_nan=False) + "\n"


def _finite(o: Any) -> Any:
    """The numbers with NaN and infinities as None (null): JSON has no NaN."""
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if isinstance(o, np.ndarray):
        return _finite(o.tolist())
    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
