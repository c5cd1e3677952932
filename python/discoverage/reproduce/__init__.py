"""Reproduce the paper: every figure and number of Haumann et al. (ICRA 2010), Sections III-IV.

``discoverage reproduce --out DIR`` (or :func:`reproduce`) runs the experiments and writes
into DIR the figures as PNG, ``report.md`` (which embeds them and sets the paper's numbers
beside ours, with the difference and why we think it arises), ``numbers.json`` (every number
of the report, for scripts), and the sweep tables as CSV. ``quick=True`` runs a reduced
version (fewer sweep values and random starts, small figures, no GIF) in seconds.

Three layers, each usable alone:

- :mod:`.experiments` runs the engine and returns numbers (JSON-ready) and what the
  figures need; it draws nothing.
- :mod:`.figures` draws those results (matplotlib, imported only when drawing).
- :mod:`.report` renders ``report.md`` from ``numbers.json`` alone, so every number in the
  report is one of ``numbers.json``.

Needs matplotlib (the extra ``discoverage[plot]``). Figures are drawn on
``matplotlib.figure.Figure`` objects, never through pyplot, so no display backend is involved.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from discoverage import checks, plot
from discoverage.atomic import refuse_overwrite, write_outputs
from discoverage.reproduce import experiments, figures, report
from discoverage.reproduce.experiments import (
    PAPER,
    Attribution,
    Fig5Run,
    Settings,
    fig5_run,
    fig6_moment,
    newly_explored_by_robot,
)
from discoverage.sweep import Progress

__all__ = [
    "PAPER",
    "Attribution",
    "Fig5Run",
    "Reproduction",
    "Settings",
    "build",
    "experiments",
    "fig5_run",
    "fig6_moment",
    "figures",
    "newly_explored_by_robot",
    "output_names",
    "report",
    "reproduce",
]


def output_names(quick: bool = False) -> list[str]:
    """The files :func:`reproduce` writes."""
    names = [
        "report.md",
        "numbers.json",
        "fig3.png",
        "fig5.png",
        "fig6.png",
        "fig7.png",
        "sweeps.png",
        "random_starts.png",
        "sweep_theta.csv",
        "sweep_sigma.csv",
        "random_starts.csv",
        "choices.csv",
    ]
    if not quick:
        names.append("fig7.gif")
    return names


@dataclass
class Reproduction:
    """What :func:`build` made: ``files`` (name -> text or bytes) and ``numbers`` (as
    ``numbers.json`` holds them: what ``json.load`` gives back)."""

    files: dict[str, str | bytes] = field(default_factory=dict)
    numbers: dict[str, Any] = field(default_factory=dict)

    @property
    def report(self) -> str:
        text = self.files.get("report.md", "")
        return text if isinstance(text, str) else text.decode("utf-8")


def reproduce(
    out: str | Path,
    *,
    quick: bool = False,
    force: bool = False,
    threads: int | None = None,
    progress: Progress = True,
) -> Reproduction:
    """Runs everything and writes the files of :func:`output_names` into ``out``: all or
    none (staged, then renamed into place); refuses to overwrite unless ``force``."""
    out = Path(out)
    checks.threads(threads)  # before the check of the folder, as the command line does
    refuse_overwrite(out, output_names(quick), force)
    rep = build(quick=quick, threads=threads, progress=progress)
    write_outputs(out, rep.files, force=force)
    return rep


def build(
    quick: bool = False, threads: int | None = None, progress: Progress = True
) -> Reproduction:
    """Runs every experiment, then draws the figures and renders the report in memory.
    The report is rendered from the text of ``numbers.json``, read back."""
    plot.require_matplotlib()
    st = Settings.make(quick, threads, progress)
    exps = experiments.run_all(st)
    text = experiments.to_json(exps.numbers)
    numbers = json.loads(text)
    files: dict[str, str | bytes] = {
        "report.md": report.render(numbers),
        "numbers.json": text,
    }
    files.update(figures.draw_all(exps))
    files.update(exps.tables())
    return Reproduction(files, numbers)
