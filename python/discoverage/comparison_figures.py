"""The figures of a comparison's report (needs matplotlib: ``pip install discoverage[plot]``):
coverage curves per map (mean and a band of one standard deviation per planner, one panel
per team size) and T90 / T99 by team size (mean and 95 % interval per planner)."""

from __future__ import annotations

import io
from typing import TYPE_CHECKING

import numpy as np

try:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
except ImportError as e:  # pragma: no cover - the import error is the message
    raise ImportError(
        "the comparison figures need matplotlib: pip install 'discoverage[plot]'"
    ) from e

from discoverage.comparison import figure_stem

if TYPE_CHECKING:
    from discoverage.comparison import CompareResult

__all__ = ["coverage_figure", "figures", "levels_figure"]


def _colours(n: int) -> list[tuple[float, float, float, float]]:
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(k % cmap.N) for k in range(n)]


def _png(fig: matplotlib.figure.Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def _order(table: CompareResult) -> tuple[list[str], list[str], list[int]]:
    maps = list(dict.fromkeys(r["map"] for r in table.runs))
    planners = list(dict.fromkeys(r["planner"] for r in table.runs))
    teams = sorted({r["robots"] for r in table.runs})
    return maps, planners, teams


def coverage_figure(table: CompareResult, map_name: str) -> matplotlib.figure.Figure:
    """Explored fraction over the iterations on one map: per planner the mean over the
    seeds and a band of one standard deviation (clipped to [0, 1]); one panel per team
    size. A run that ended is held at its last value."""
    _, planners, teams = _order(table)
    colours = _colours(len(planners))
    fig, axes = plt.subplots(
        1, len(teams), figsize=(4.2 * len(teams), 3.4), squeeze=False, layout="constrained"
    )
    for ax, n in zip(axes[0], teams):
        for colour, p in zip(colours, planners):
            runs = table.curves.get((map_name, p, n))
            if not runs:
                continue
            length = max(len(c) for c in runs)
            padded = np.array([np.pad(c, (0, length - len(c)), mode="edge") for c in runs])
            mean = padded.mean(axis=0)
            sd = padded.std(axis=0, ddof=1) if len(runs) > 1 else np.zeros(length)
            k = np.arange(length)
            ax.plot(k, 100 * mean, color=colour, label=p, lw=1.6)
            ax.fill_between(
                k,
                100 * np.clip(mean - sd, 0, 1),
                100 * np.clip(mean + sd, 0, 1),
                color=colour,
                alpha=0.18,
                lw=0,
            )
        ax.set_title(f"{map_name}, {n} robots")
        ax.set_xlabel("iteration")
        ax.set_ylim(0, 101)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("explored, %")
    axes[0][-1].legend(loc="lower right", fontsize="small")
    return fig


def levels_figure(table: CompareResult, map_name: str) -> matplotlib.figure.Figure:
    """T90 and T99 (iterations) by team size on one map: mean and 95 % interval per
    planner; a planner whose runs did not all reach the level is drawn from those that
    did (the table says how many)."""
    _, planners, teams = _order(table)
    colours = _colours(len(planners))
    by = {(g["map"], g["planner"], g["robots"]): g for g in table.summary}
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.4), squeeze=False, layout="constrained")
    for ax, metric, title in zip(axes[0], ("t90", "t99"), ("T90", "T99")):
        width = 0.8 / max(1, len(planners))
        for j, (colour, p) in enumerate(zip(colours, planners)):
            xs, ys, errs = [], [], []
            for i, n in enumerate(teams):
                g = by.get((map_name, p, n))
                if g is None or g[f"{metric}_mean"] is None:
                    continue
                xs.append(i + (j - (len(planners) - 1) / 2) * width)
                ys.append(g[f"{metric}_mean"])
                lo, hi = g[f"{metric}_lo"], g[f"{metric}_hi"]
                errs.append(0.0 if lo is None or hi is None else (hi - lo) / 2)
            ax.bar(xs, ys, width=width, color=colour, label=p, yerr=errs, capsize=2)
        ax.set_xticks(range(len(teams)), [str(n) for n in teams])
        ax.set_xlabel("robots")
        ax.set_ylabel("iterations")
        ax.set_title(f"{title}, {map_name}")
        ax.grid(alpha=0.3, axis="y")
    axes[0][1].legend(fontsize="small")
    return fig


def figures(table: CompareResult) -> dict[str, bytes]:
    """Every figure of the report as PNG bytes, by file name."""
    maps, _, _ = _order(table)
    out: dict[str, bytes] = {}
    for m in maps:
        stem = figure_stem(m)
        out[f"coverage-{stem}.png"] = _png(coverage_figure(table, m))
        out[f"levels-{stem}.png"] = _png(levels_figure(table, m))
    return out
