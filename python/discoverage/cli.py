"""The ``discoverage`` command line.

``discoverage run <preset|file.toml> --out DIR`` runs a scenario and writes ``summary.json``,
``iterations.csv``, ``trajectories.csv`` and ``scenario.toml`` into DIR;
``discoverage presets`` lists the presets; ``discoverage scenario NAME`` prints a preset as
TOML, a starting point for a scenario file of one's own.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from discoverage import _core
from discoverage.errors import DiscoverageError, DiscoverageIOError

OUTPUT_FILES = ("summary.json", "iterations.csv", "trajectories.csv", "scenario.toml")


def load_scenario(spec: str) -> _core.Scenario:
    """A preset name, or the path of a TOML scenario file."""
    if spec.endswith(".toml") or os.sep in spec or Path(spec).exists():
        return _core.Scenario.from_toml(spec)
    return _core.Scenario.preset(spec)


def write_outputs(out: Path, files: dict[str, str], force: bool) -> None:
    """Writes every file or none: each goes to a temporary file in ``out`` first, and only
    when all are written are they renamed into place (a rename is atomic)."""
    clashes = [name for name in files if (out / name).exists()]
    if clashes and not force:
        raise DiscoverageIOError(
            f"{out}: would overwrite {', '.join(clashes)} from an earlier run; "
            "pass --force to replace them or choose another --out"
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise DiscoverageIOError(f"{out}: cannot create the output folder: {e}") from e
    staged: list[tuple[str, Path]] = []
    try:
        for name, text in files.items():
            fd, tmp_name = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=out)
            staged.append((name, Path(tmp_name)))  # before writing: cleaned up if interrupted
            try:
                f = os.fdopen(fd, "w", encoding="utf-8", newline="")
            except BaseException:
                os.close(fd)
                raise
            with f:
                f.write(text)
        for name, tmp in staged:
            os.replace(tmp, out / name)
    except OSError as e:
        raise DiscoverageIOError(f"{out}: cannot write the results: {e}") from e
    finally:
        for _, tmp in staged:
            if tmp.exists():
                tmp.unlink()


def result_files(result: _core.RunResult) -> dict[str, str]:
    """The text of every output file of a run."""
    summary = result.summary
    iterations = io.StringIO()
    w = csv.writer(iterations, lineterminator="\n")
    w.writerow(
        [
            "iteration",
            "explored_fraction",
            "explored_cells",
            "newly_explored",
            "frontier_cells",
            "fallback_robots",
            "min_distance",
        ]
    )
    for k in range(len(result.explored_fraction)):
        d = float(result.min_distance[k])
        w.writerow(
            [
                k,
                repr(float(result.explored_fraction[k])),
                int(result.explored_cells[k]),
                int(result.newly_explored[k]),
                int(result.frontier_cells[k]),
                int(result.fallback_robots[k]),
                repr(d) if math.isfinite(d) else "",
            ]
        )
    trajectories = io.StringIO()
    w = csv.writer(trajectories, lineterminator="\n")
    w.writerow(["iteration", "robot", "x", "y", "heading"])
    pos, head = result.positions, result.headings
    for k in range(pos.shape[0]):
        for i in range(pos.shape[1]):
            w.writerow(
                [
                    k,
                    i,
                    repr(float(pos[k, i, 0])),
                    repr(float(pos[k, i, 1])),
                    repr(float(head[k, i])),
                ]
            )
    return {
        "summary.json": json.dumps(summary, indent=2) + "\n",
        "iterations.csv": iterations.getvalue(),
        "trajectories.csv": trajectories.getvalue(),
        "scenario.toml": result.scenario.to_toml(),
    }


def format_summary(summary: dict[str, Any]) -> str:
    """A few lines a person reads."""
    lines = [
        f"{summary['scenario'] or 'scenario'}: {summary['end_reason']} after "
        f"{summary['iterations']} iterations, {100 * summary['explored_fraction']:.1f}% of "
        f"{summary['cells_in_region']} cells explored",
    ]
    marks = [
        f"{level}% at {summary[f'iterations_to_{level}']}"
        for level in (90, 95, 98, 100)
        if summary[f"iterations_to_{level}"] is not None
    ]
    if marks:
        lines.append("  reached " + ", ".join(marks))
    lines.append(
        f"  mean newly explored {summary['mean_newly_explored']:.2f} cells/iteration "
        f"(time-optimal {summary['time_optimal_rate']:.1f})"
    )
    if summary["min_distance"] is not None:
        lines.append(f"  closest two robots came: {summary['min_distance']:.3f} m")
    return "\n".join(lines)


def cmd_run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    changes: dict[str, Any] = {}
    if args.max_iterations is not None:
        changes["max_iterations"] = args.max_iterations
    if args.heading_mode is not None:
        changes["heading_mode"] = args.heading_mode
    if changes:
        scenario = scenario.replace(**changes)
    out = Path(args.out)
    if not args.force:
        clashes = [n for n in OUTPUT_FILES if (out / n).exists()]
        if clashes:  # refuse before the run, not after it
            raise DiscoverageIOError(
                f"{out}: would overwrite {', '.join(clashes)} from an earlier run; "
                "pass --force to replace them or choose another --out"
            )
    result = _core.Simulation(scenario).run()
    write_outputs(out, result_files(result), force=args.force)
    print(format_summary(result.summary))
    print(f"  wrote {', '.join(OUTPUT_FILES)} to {out}")
    return 0


def cmd_presets(args: argparse.Namespace) -> int:
    for name, description in _core.presets():
        print(f"{name:<12} {description}")
    return 0


def cmd_scenario(args: argparse.Namespace) -> int:
    sys.stdout.write(load_scenario(args.scenario).to_toml())
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="discoverage",
        description="DisCoverage multi-robot exploration (Haumann et al., ICRA 2010).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_core.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    run = sub.add_parser(
        "run",
        help="run a scenario and write its results",
        description="Run a preset or a TOML scenario file to its end and write summary.json, "
        "iterations.csv (one row per iteration), trajectories.csv (one row per robot and "
        "iteration) and scenario.toml into --out.",
    )
    run.add_argument("scenario", help="a preset name (see `discoverage presets`) or a .toml file")
    run.add_argument("--out", required=True, help="output folder (created if missing)")
    run.add_argument("--max-iterations", type=int, help="override the scenario's limit")
    run.add_argument(
        "--heading-mode", choices=["local", "global"], help="override the heading search"
    )
    run.add_argument("--force", action="store_true", help="overwrite results already in --out")
    run.set_defaults(func=cmd_run)

    presets = sub.add_parser("presets", help="list the presets", description="List the presets.")
    presets.set_defaults(func=cmd_presets)

    scen = sub.add_parser(
        "scenario",
        help="print a scenario as TOML",
        description="Print a preset (or a scenario file, validated) as TOML.",
    )
    scen.add_argument("scenario", help="a preset name or a .toml file")
    scen.set_defaults(func=cmd_scenario)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code: int = args.func(args)
    except DiscoverageError as e:
        print(f"discoverage: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("discoverage: interrupted; nothing was written", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
