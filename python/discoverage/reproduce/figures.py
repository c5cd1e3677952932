"""The paper's figures, drawn from what the experiments returned.

One function per figure, each taking an experiment's result (:mod:`.experiments`) and
returning the image's bytes; :func:`draw_all` makes every file. Figures are drawn on
``matplotlib.figure.Figure`` objects, never through pyplot, so no display backend is
involved; matplotlib is imported only when a figure is drawn.
"""

from __future__ import annotations

import io
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from discoverage import plot
from discoverage.reproduce.experiments import (
    FIG5_BAND,
    LEVELS,
    PAPER,
    SPANS,
    Experiments,
    Fig3,
    Fig5,
    Fig6,
    Fig7,
    RandomStarts,
    Settings,
    Sweeps,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "draw_all",
    "fig3_png",
    "fig5_figure",
    "fig5_png",
    "fig6_png",
    "fig7_gif",
    "fig7_png",
    "random_starts_png",
    "sweeps_png",
]


def draw_all(exps: Experiments) -> dict[str, bytes]:
    """Every figure of a reproduction (file name -> bytes); the GIF when the settings ask."""
    st = exps.settings
    files = {
        "fig3.png": fig3_png(exps.fig3, st),
        "fig5.png": fig5_png(exps.fig5, st),
        "fig6.png": fig6_png(exps.fig6, st),
        "fig7.png": fig7_png(exps.fig7, st),
        "sweeps.png": sweeps_png(exps.sweeps, st),
        "random_starts.png": random_starts_png(exps.random_starts, exps.fig7.numbers, st),
    }
    if st.gif:
        files["fig7.gif"] = fig7_gif(exps.fig7)
    return files


def _new_figure(figsize: tuple[float, float]) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained")


def _png(fig: Figure, st: Settings) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=st.dpi)
    return buf.getvalue()


def fig3_png(data: Fig3, st: Settings) -> bytes:
    """(a) the scene with the maxima at theta = 0.5, (b) the angular component, (c)-(d) H
    over the heading for theta = 0.5 and 2."""
    snap, (c05, c2) = data.snapshot, data.curves
    p = snap.positions[0]
    fig = _new_figure((11, 8.2))
    axs = fig.subplots(2, 2)
    plot.plot_map(snap, ax=axs[0, 0], voronoi=False, headings=False, title="(a) the scene")
    for x in c05.top:
        axs[0, 0].annotate(
            "",
            xy=(p[0] + 1.6 * math.cos(x), p[1] + 1.6 * math.sin(x)),
            xytext=(p[0], p[1]),
            arrowprops={"arrowstyle": "->", "color": "#1f77b4", "lw": 1.5},
        )
    plot.plot_angular_component((0.5, 2.0), ax=axs[0, 1])
    axs[0, 1].set_title("(b) angular component", fontsize=10)
    plot.plot_objective(c05, ax=axs[1, 0], colour="#1f77b4")
    axs[1, 0].set_title("(c) H over the heading, θ = 0.5 (paper: -π/4 and 3π/4)", fontsize=10)
    plot.plot_objective(c2, ax=axs[1, 1], colour="#ff7f0e")
    axs[1, 1].set_title("(d) θ = 2 (paper: π/4 and -3π/4)", fontsize=10)
    return _png(fig, st)


def fig5_png(data: Fig5, st: Settings) -> bytes:
    """Fig. 5 (:func:`fig5_figure`) as PNG."""
    return _png(fig5_figure(data), st)


def fig5_figure(data: Fig5) -> Figure:
    """(a)-(b) the corridor at the end without and with the distance component, (c) H at
    the start, (d) x over the iterations, (e) explored over the iterations."""
    runs, first = data.runs, data.first
    swing = data.numbers["runs"][0]["x_range_last_20"]
    fig = _new_figure((11, 9))
    gs = fig.add_gridspec(4, 2, height_ratios=[1, 1, 1.25, 1.25])
    ax_a = fig.add_subplot(gs[0, :])
    ax_b = fig.add_subplot(gs[1, :])
    plot.plot_map(
        runs[0].snapshot(True),
        ax=ax_a,
        voronoi=False,
        title=f"(a) without the distance component (global maximum):\nafter {runs[0].iterations} "
        f"iterations the robot still swings between x = {swing[0]:.1f} "
        f"and {swing[1]:.1f} m, {100 * runs[0].explored[-1]:.0f}% explored",
    )
    plot.plot_map(
        runs[2].snapshot(True),
        ax=ax_b,
        voronoi=False,
        title=f"(b) the same scene with it (σ = 2): complete after {runs[2].iterations} iterations",
    )
    ax_c = fig.add_subplot(gs[2, 0])
    plot.plot_objective(first[0], ax=ax_c, normalise=True, label="without distance", maxima=1)
    plot.plot_objective(first[1], ax=ax_c, normalise=True, label="with distance, σ = 2", maxima=1)
    ax_c.set_title("(c) H at the start, robot at (9, 1.5)", fontsize=10)
    ax_c.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.28), ncol=2)
    ax_d = fig.add_subplot(gs[2, 1])
    styles = [("#1f77b4", "-"), ("#1f77b4", "--"), ("#d62728", "-"), ("#d62728", "--")]
    for r, (colour, dash) in zip(runs, styles):
        ax_d.plot(
            np.arange(len(r.positions)),
            r.positions[:, 0],
            color=colour,
            linestyle=dash,
            label=r.label,
            linewidth=1.2,
        )
    ax_d.axhspan(*FIG5_BAND, color="0.92", zorder=0)
    ax_d.set_xlabel("iteration k")
    ax_d.set_ylabel("x (m)")
    ax_d.set_title("(d) x position (grey: explored at the start)", fontsize=10)
    # beside the axes, not over the four curves it names
    ax_d.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax_d.grid(True, alpha=0.3)
    ax_e = fig.add_subplot(gs[3, :])
    for r, (colour, dash) in zip(runs, styles):
        ax_e.plot(
            np.arange(len(r.explored)),
            100 * r.explored,
            color=colour,
            linestyle=dash,
            label=r.label,
            linewidth=1.2,
        )
    ax_e.set_xlabel("iteration k")
    ax_e.set_ylabel("explored (%)")
    ax_e.set_title("(e) explored over the iterations", fontsize=10)
    ax_e.legend(fontsize=7, loc="center right")
    ax_e.grid(True, alpha=0.3)
    return fig


def fig6_png(data: Fig6, st: Settings) -> bytes:
    """(a) the map at the iteration shown, (b) H there with its two highest maxima."""
    snap, curve = data.snapshot, data.curve
    k = data.numbers["iteration_shown"]
    two = data.numbers["maxima"]
    fig = _new_figure((12, 4.8))
    ax_a, ax_b = fig.subplots(1, 2, width_ratios=[1.15, 1])
    plot.plot_map(
        snap,
        ax=ax_a,
        voronoi=False,
        title=f"(a) iteration {k}, {100 * snap.explored_fraction:.0f}% explored",
    )
    low, high = PAPER["fig6_maxima"]
    plot.plot_objective(curve, ax=ax_b, maxima=2, mark_heading=True)
    ax_b.set_title(
        f"(b) H at iteration {k}: maxima {two[1]:.2f} and {two[0]:.2f} "
        f"(paper: ≈{high:g} and ≈{low:g})",
        fontsize=10,
    )
    return _png(fig, st)


def fig7_png(data: Fig7, st: Settings) -> bytes:
    """(a)-(d) the map at four moments of the run, (e) explored over the iterations of
    the three runs, (f) the run with phi = 1."""
    local, flat, glob = data.local, data.flat, data.glob
    moments = data.numbers["moments"]
    last = local.iterations
    fig = _new_figure((12, 14.5))
    axs = fig.subplots(3, 2)
    letters = "abcd"
    for j, k in enumerate(moments):
        ax = axs[j // 2, j % 2]
        end = k == last
        snap = plot.snapshot(local, k)
        plot.plot_map(
            snap,
            ax=ax,
            voronoi=not end,
            states=not end,
            grid_lines=not end,
            title=f"({letters[j]}) iteration {k}, {100 * snap.explored_fraction:.1f}% explored"
            + (" (complete; trajectories)" if end else ""),
        )
    plot.plot_coverage(
        [local, flat, glob],
        ax=axs[2, 0],
        labels=["eq. 11 density (local)", "φ = 1 (local)", "eq. 11 density (global)"],
    )
    axs[2, 0].set_title("(e) explored over the iterations", fontsize=10)
    plot.plot_map(
        flat,
        ax=axs[2, 1],
        voronoi=False,
        states=False,
        title=f"(f) φ = 1: complete after {flat.iterations} iterations",
    )
    return _png(fig, st)


def fig7_gif(data: Fig7) -> bytes:
    """The Fig. 7 run as an animation."""
    return plot.gif_bytes(data.local, fps=5, dpi=60)


def sweeps_png(data: Sweeps, st: Settings) -> bytes:
    """Iterations to complete over theta and over sigma, local and global, against the
    paper's mean ± sd."""
    fig = _new_figure((12, 4.5))
    axs = fig.subplots(1, 2)
    for ax, (name, paper_key, symbol) in zip(
        axs, (("theta", "theta_sweep", "θ"), ("sigma", "sigma_sweep", "σ"))
    ):
        t = data.tables[name]
        pm, ps = PAPER[paper_key]
        x0, x1 = SPANS[name]
        ax.axhspan(pm - ps, pm + ps, color="0.88", zorder=0, label=f"paper {pm:g} ± {ps:g}")
        ax.axhline(pm, color="0.5", linewidth=1, zorder=0)
        for mode, marker in (("local", "o-"), ("global", "s--")):
            sub = t.where(heading_mode=mode)
            stt = sub.stats("iterations")
            ax.plot(
                sub.values(name),
                sub.values("iterations"),
                marker,
                markersize=3,
                linewidth=0.8,
                label=f"ours, {mode}: {stt.mean:.1f} ± {stt.sd:.2f}",
            )
        ax.set_xlim(x0, x1)
        ax.set_xlabel(symbol)
        ax.set_ylabel("iterations to complete")
        ax.set_title(f"{symbol} over [{x0:g}, {x1:g}], paper-fig7", fontsize=10)
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    return _png(fig, st)


def random_starts_png(data: RandomStarts, fig7: dict[str, Any], st: Settings) -> bytes:
    """Box plots of the iterations to each level over the random starts, local and
    global, with the paper's start (``fig7``: the Fig. 7 numbers) marked."""
    table = data.table
    fig = _new_figure((10, 4.2))
    ax = fig.subplots(1, 1)
    values, pos, colours = [], [], []
    for j, lv in enumerate(LEVELS):
        for m, (mode, colour) in enumerate((("local", "#1f77b4"), ("global", "#ff7f0e"))):
            v = table.where(heading_mode=mode).values(f"iterations_to_{lv}")
            values.append(v[~np.isnan(v)])
            pos.append(3 * j + m)
            colours.append(colour)
    box = ax.boxplot(
        values, positions=pos, widths=0.7, patch_artist=True, medianprops={"color": "black"}
    )
    for patch, colour in zip(box["boxes"], colours):
        patch.set_facecolor(colour)
        patch.set_alpha(0.5)
    fixed = fig7["iterations_to"]
    ax.plot(
        [3 * j + 0.5 for j in range(len(LEVELS))],
        [fixed[str(lv)] for lv in LEVELS],
        "k*",
        label="paper's start (ours)",
    )
    ax.set_xticks([3 * j + 0.5 for j in range(len(LEVELS))])
    ax.set_xticklabels([f"{lv} %" for lv in LEVELS])
    ax.set_ylabel("iterations")
    ax.set_title(
        f"{st.random_starts} seeded random starts of five robots in the Fig. 7 region "
        "(blue: local, orange: global)",
        fontsize=10,
    )
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, axis="y", alpha=0.3)
    return _png(fig, st)
