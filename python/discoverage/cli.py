"""The ``discoverage`` command line.

``discoverage run <preset|file.toml> --out DIR`` runs a scenario and writes ``summary.json``,
``iterations.csv``, ``trajectories.csv`` and ``scenario.toml`` into DIR;
``discoverage presets`` lists the presets; ``discoverage scenario NAME`` prints a preset as
TOML, a starting point for a scenario file of one's own. ``discoverage sweep`` runs a
scenario over parameter values and random starts in parallel and writes a CSV table;
``discoverage reproduce --out DIR`` reproduces the paper's figures and numbers.
``discoverage maps`` lists the built-in maps; ``discoverage map generate KIND --seed S --out
office.yaml`` writes a generated map as a ROS map_server file; ``discoverage map show
FILE_OR_NAME --out map.png`` draws a map.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import math
import os
import shlex
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path
from typing import Any

from discoverage import _core, checks
from discoverage.atomic import refuse_overwrite, write_outputs
from discoverage.errors import DiscoverageError, DiscoverageIOError, InputError

OUTPUT_FILES = ("summary.json", "iterations.csv", "trajectories.csv", "scenario.toml")

#: How long ``reproduce`` takes (measured: 27 s wall, 15 s CPU on a loaded 2-core machine;
#: --quick 9 s wall, 4.5 s CPU). The README and docs/reproduction.md quote it word for word.
REPRODUCE_TIME = "about 20 s on 2 cores, --quick about 5 s"


def load_scenario(spec: str) -> _core.Scenario:
    """A preset name, the path of a TOML scenario file, or ``-``: a scenario file's text on
    standard input (a relative map path in it is taken from the working folder). A preset's
    name is the preset even where a file or folder of that name exists (``./NAME`` is the
    file)."""
    if spec == "-":
        return _core.Scenario.from_toml_str(_read_stdin())
    if spec in {name for name, _ in _core.presets()}:
        return _core.Scenario.preset(spec)
    separators = [os.sep, *([os.altsep] if os.altsep else [])]
    if spec.endswith(".toml") or any(c in spec for c in separators) or os.path.lexists(spec):
        return _core.Scenario.from_toml(spec)
    return _core.Scenario.preset(spec)


def _read_stdin() -> str:
    """A scenario file's text from standard input, at most the size of a scenario file."""
    if sys.stdin is None or sys.stdin.isatty():
        raise InputError(
            "scenario: '-' reads a scenario file from standard input, e.g. "
            "`discoverage scenario paper-fig7 | discoverage run - --out DIR`; "
            "standard input is a terminal"
        )
    limit = 64 * 2**20
    text = sys.stdin.read(limit + 1)
    if len(text) > limit:
        raise InputError("scenario: standard input is larger than a scenario file (64 MiB)")
    if not text.strip():
        raise InputError("scenario: standard input is empty; '-' reads a scenario file's text")
    return text


def apply_settings(scenario: _core.Scenario, specs: Sequence[str] | None) -> _core.Scenario:
    """The scenario with each ``--set KEY=VALUE`` applied: VALUE is a number, ``true`` or
    ``false``, a list (``[0.1, 0.2]``), a quoted string, or a bare word taken as a string
    (``heading_mode=global``), so any key of a scenario file can be set (``density.sigma``
    a key of its table); a key given twice is refused."""
    changes: dict[str, Any] = {}
    for spec in specs or []:
        key, sep, value = spec.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError(f"--set: expected KEY=VALUE, got {spec!r}")
        if key in changes:
            raise InputError(f"--set {key}: given twice; give each key once")
        try:
            changes[key] = json.loads(value.strip())
        except ValueError:
            changes[key] = value.strip()  # a bare word: a string (heading_mode=global)
    if not changes:
        return scenario
    document = scenario.to_dict()
    for key, value in changes.items():
        if "." in key:  # density.sigma, say: a key of a table
            table, _, sub = key.partition(".")
            inner = document.get(table)
            if not isinstance(inner, dict):
                raise InputError(f"--set {key}: the scenario has no table {table!r}")
            inner[sub] = value
        else:
            document[key] = value
    return _core.Scenario.from_dict(document)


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
        "summary.json": json.dumps(summary, indent=2, allow_nan=False) + "\n",
        "iterations.csv": iterations.getvalue(),
        "trajectories.csv": trajectories.getvalue(),
        "scenario.toml": result.scenario.to_toml(),
    }


#: How a run's end reads in a sentence.
END_PHRASES = {
    "complete": "complete after",
    "max_iterations": "stopped at its iteration limit (max_iterations) after",
    "stalled": "stalled (no new cell for stall_iterations) after",
}


def format_summary(summary: dict[str, Any]) -> str:
    """A few lines a person reads. With ``mean_newly_explored_1_20`` (the mean newly explored
    over iterations 1-20, the rate the paper sets beside the time-optimal one; a sweep's
    column) that rate comes first."""
    first_20 = summary.get("mean_newly_explored_1_20")
    end = END_PHRASES.get(summary["end_reason"], f"{summary['end_reason']} after")
    lines = [
        f"{summary['scenario'] or 'scenario'}: {end} "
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
    rate = f"{summary['mean_newly_explored']:.2f} cells/iteration over the whole run"
    if first_20 is not None and summary["iterations"] > 20:
        rate = f"{first_20:.2f} cells/iteration over iterations 1-20, {rate}"
    lines.append(f"  mean newly explored {rate} (time-optimal {summary['time_optimal_rate']:.1f})")
    if summary["min_distance"] is not None:
        lines.append(f"  closest two robots came: {summary['min_distance']:.3f} m")
    return "\n".join(lines)


def first_20_rate(result: _core.RunResult) -> float | None:
    """The mean newly explored cells over iterations 1-20 (fewer if the run is shorter)."""
    newly = result.newly_explored[1:21]
    return float(newly.mean()) if len(newly) else None


def cmd_run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    _refuse_doubles(
        args.set,
        {"max_iterations": args.max_iterations, "heading_mode": args.heading_mode},
        "--set",
    )
    scenario = apply_settings(scenario, args.set)
    changes: dict[str, Any] = {}
    if args.max_iterations is not None:
        changes["max_iterations"] = args.max_iterations
    if args.heading_mode is not None:
        changes["heading_mode"] = args.heading_mode
    if changes:
        scenario = scenario.replace(**changes)
    out = Path(args.out)
    names = [*OUTPUT_FILES, *(["run.png"] if args.plot else []), *(["run.gif"] if args.gif else [])]
    names += ["run.html"] if args.html else []
    refuse_overwrite(out, names, args.force)  # before the run, not after it
    if args.gif or args.plot:
        _plot_backend()
    sim = _core.Simulation(scenario)
    result = sim.run()
    files: dict[str, str | bytes] = dict(result_files(result))
    if args.plot:
        from matplotlib.figure import Figure

        from discoverage import plot

        fig = plot.plot_map(sim).figure  # the last state: no second run
        assert isinstance(fig, Figure)  # the axes of a new figure of their own
        files["run.png"] = plot.figure_png(fig)
    if args.gif:
        from discoverage import plot

        files["run.gif"] = plot.gif_bytes(result, fps=args.fps, progress=_frame_progress(args))
    if args.html:
        from discoverage import viewer

        files["run.html"] = viewer.html(result)
    args.written = write_outputs(out, files, force=args.force)
    print(format_summary({**result.summary, "mean_newly_explored_1_20": first_20_rate(result)}))
    print(f"  wrote {', '.join(names)} to {out}")
    return 0


def _frame_progress(args: argparse.Namespace) -> Callable[[int, int], None] | None:
    """A progress line on stderr for the GIF's frames, when stderr is a terminal (and
    --no-progress is not given)."""
    if getattr(args, "no_progress", False) or not sys.stderr.isatty():
        return None

    def report(done: int, total: int) -> None:
        end = "\n" if done == total else ""
        print(f"\r  run.gif: frame {done} / {total}", end=end, file=sys.stderr, flush=True)

    return report


def _plot_backend() -> None:
    """matplotlib without a display (Agg), or the error that names the extra."""
    try:
        import matplotlib
    except ImportError as e:
        raise DiscoverageError(
            "this needs matplotlib, the optional extra discoverage[plot]: "
            "pip install 'discoverage[plot]'"
        ) from e
    matplotlib.use("Agg")


def _progress(args: argparse.Namespace) -> bool:
    return not args.no_progress


def cmd_reproduce(args: argparse.Namespace) -> int:
    from discoverage import reproduce

    out = Path(args.out)
    refuse_overwrite(out, reproduce.output_names(args.quick), args.force)
    _plot_backend()
    rep = reproduce.build(quick=args.quick, threads=args.threads, progress=_progress(args))
    args.written = write_outputs(out, rep.files, force=args.force)
    print(reproduce.report.console_summary(rep.numbers))
    print(f"wrote {len(rep.files)} files to {out}; read {out / 'report.md'}")
    return 0


def _refuse_doubles(specs: Sequence[str] | None, flags: dict[str, Any], option: str) -> None:
    """Refuses a key given both as ``option NAME=...`` and as its own flag (``--NAME``):
    one would silently win."""
    for spec in specs or []:
        name = spec.partition("=")[0].strip()
        if flags.get(name) is not None:
            flag = "--" + name.replace("_", "-")
            raise InputError(f"{option} {name}, {flag}: give {name} once, not both")


def cmd_sweep(args: argparse.Namespace) -> int:
    from discoverage import sweep

    _refuse_doubles(
        args.param,
        {"heading_mode": args.heading_mode, "max_iterations": args.max_iterations},
        "--param",
    )
    base = load_scenario(args.scenario)
    if args.heading_mode is not None:
        base = base.replace(heading_mode=args.heading_mode)
    if args.max_iterations is not None:
        base = base.replace(max_iterations=args.max_iterations)
    params: dict[str, list[Any]] = {}
    for spec in args.param or []:
        name, sep, values = spec.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--param: expected NAME=VALUES, got {spec!r}")
        if name.strip() in params:
            raise InputError(
                f"--param {name.strip()}: given twice; give all its values in one --param "
                f"(a comma list: {name.strip()}=0.5,0.6)"
            )
        try:
            params[name.strip()] = sweep.parse_values(values)
        except ValueError as e:
            raise InputError(f"--param {name.strip()}: {e}") from e
    seeds = None if args.seeds is None else checks.seed_range(args.seeds, "--seeds")
    if args.robots is not None and seeds is None:
        raise InputError("--robots: only with --seeds (random start configurations)")
    if args.min_separation is not None and seeds is None:
        raise InputError("--min-separation: only with --seeds (random start configurations)")
    if args.start_heading is not None and seeds is None:
        raise InputError("--start-heading: only with --seeds (random start configurations)")
    if args.start_heading is not None and not math.isfinite(args.start_heading):
        raise InputError(f"--start-heading: must be finite (radians), got {args.start_heading}")
    runs = math.prod(len(v) for v in params.values()) * (1 if seeds is None else len(seeds))
    if runs > checks.MAX_RUNS:
        raise InputError(
            f"--param, --seeds: a sweep of {runs} runs; at most {checks.MAX_RUNS} runs in one sweep"
        )
    if args.out is None and args.out_dir is None:
        raise InputError("--out, --out-dir: give a CSV file (--out) or a sweep folder (--out-dir)")
    if args.resume and args.out_dir is None:
        raise InputError("--resume: only with --out-dir (the folder of the chunk files)")
    if args.resume and args.force:
        raise InputError("--resume, --force: give one of them, not both")
    out = None if args.out is None else Path(args.out)
    if out is not None:
        if out.name in ("", ".", "..") or args.out.endswith(("/", os.sep)):
            raise InputError(f"--out: {args.out!r} names a folder; --out writes a CSV file")
        refuse_overwrite(out.parent, [out.name], args.force or args.resume)
    with _sweep_executor(args) as executor:
        try:
            table = sweep.run_sweep(
                base,
                params,
                seeds=seeds,
                robots=args.robots,
                min_separation=args.min_separation,
                start_heading=args.start_heading,
                threads=args.threads,
                progress=_progress(args),
                executor=executor,
                chunk_size=args.chunk_size,
                out=args.out_dir,
                resume=args.resume,
                force=args.force and args.out_dir is not None,
                keep_results=False,
            )
        except KeyboardInterrupt:
            if args.out_dir is None:
                raise
            print(
                f"discoverage: interrupted; the finished chunks are saved in {args.out_dir}: "
                "run the same command with --resume to run the rest",
                file=sys.stderr,
            )
            return 130
    if out is not None:
        force = args.force or args.resume
        args.written = write_outputs(out.parent, {out.name: table.to_csv()}, force=force)
    print(sweep_summary(table, list(params)))
    reasons: dict[str, int] = {}
    for row in table.rows:
        reasons[row["end_reason"]] = reasons.get(row["end_reason"], 0) + 1
    ends = ", ".join(f"{v} {k}" for k, v in sorted(reasons.items()))
    wrote = ", ".join(str(p) for p in (out, args.out_dir) if p is not None)
    print(f"{len(table.rows)} runs in {table.seconds:.2f} s ({ends}); wrote {wrote}")
    return 0


#: The columns a sweep's console summary shows.
SWEEP_SUMMARY_COLUMNS = ("iterations", "iterations_to_98", "iterations_to_100")


def sweep_summary(table: Any, names: Sequence[str]) -> str:
    """The console summary of a sweep: one line per combination of the swept parameters
    ``names`` (their values first), each column's mean over the group's runs (the seeds);
    without parameters one line per column over all runs."""
    if not names:
        return "\n".join(f"{c}: {table.stats(c)}" for c in SWEEP_SUMMARY_COLUMNS)
    lines = []
    groups: dict[tuple[Any, ...], None] = {}
    for row in table.rows:
        groups.setdefault(tuple(row[n] for n in names), None)
    for key in groups:
        group = table.where(**dict(zip(names, key)))
        label = " ".join(f"{n}={v}" for n, v in zip(names, key))
        stats = ", ".join(f"{c} {group.stats(c)}" for c in SWEEP_SUMMARY_COLUMNS)
        lines.append(f"{label}: {stats}")
    return "\n".join(lines)


def cmd_compare(args: argparse.Namespace) -> int:
    from discoverage import comparison

    def names(text: str, flag: str) -> list[str]:
        items = [t.strip() for t in text.split(",") if t.strip()]
        if not items:
            raise InputError(f"{flag}: give at least one name, comma separated")
        return items

    teams = [checks.positive_int(v, "--robots") for v in sweep_values(args.robots, "--robots")]
    seeds = checks.seed_range(args.seeds, "--seeds")
    command = "discoverage compare " + " ".join(
        shlex.quote(a) for a in (args.argv if args.argv is not None else sys.argv[2:])
    )
    # Refused before the runs (every file: tables, figures, viewer pages); the CLI writes
    # the tables itself so that a Ctrl-C after they were written says so (args.written).
    # (The tables' names at once; compare checks every name again once it has planned.)
    refuse_overwrite(Path(args.out), list(comparison.OUTPUT_FILES), args.force)
    with _sweep_executor(args) as executor:
        table = comparison.compare(
            maps=names(args.maps, "--maps"),
            planners=names(args.planners, "--planners"),
            robots=teams,
            seeds=seeds,
            max_iterations=args.max_iterations,
            time_step=args.time_step,
            threads=args.threads,
            progress=_progress(args),
            executor=executor,
            chunk_size=args.chunk_size,
            viewers=args.html,
            check_out=args.out,
            force=args.force,
            figures=not args.no_figures,
        )
    args.written = comparison.write(
        table, args.out, force=args.force, figures=not args.no_figures, command=command
    )
    complete = sum(r["end_reason"] == "complete" for r in table.runs)
    print(
        f"{len(table.runs)} runs in {table.seconds:.1f} s ({complete} complete); "
        f"wrote runs.csv, summary.csv, report.md into {args.out}"
    )
    return 0


def sweep_values(text: str, flag: str) -> list[Any]:
    from discoverage import sweep

    try:
        return sweep.parse_values(text)
    except InputError as e:
        raise InputError(f"{flag}: {e}") from e


@contextlib.contextmanager
def _sweep_executor(args: argparse.Namespace) -> Iterator[Executor | None]:
    """The executor of ``--executor`` (None: the rayon batch here), shut down at the end."""
    if args.scheduler is not None and args.executor != "dask":
        raise InputError("--scheduler: only with --executor dask")
    if args.workers is not None and args.executor == "local":
        raise InputError("--workers: only with --executor process or dask")
    if args.executor == "local":
        yield None
    elif args.executor == "process":
        import multiprocessing

        pool = ProcessPoolExecutor(
            max_workers=args.workers or os.cpu_count() or 1,
            mp_context=multiprocessing.get_context("spawn"),
        )
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    else:
        from discoverage import distributed

        with distributed.dask_executor(args.scheduler, args.workers) as session:
            yield session.executor


def cmd_presets(args: argparse.Namespace) -> int:
    for name, description in _core.presets():
        print(f"{name:<12} {description}")
    return 0


def cmd_scenario(args: argparse.Namespace) -> int:
    sys.stdout.write(load_scenario(args.scenario).to_toml())
    return 0


MAP_SUFFIXES = (".yaml", ".yml", ".pgm", ".png")


def cmd_maps(args: argparse.Namespace) -> int:
    for name, description in _core.maps():
        print(f"{name:<12} {description}")
    kinds = ", ".join(kind for kind, _, _ in _core.map_generators())
    print(f"\ngenerators (discoverage map generate KIND): {kinds}")
    return 0


def _map_params(specs: Sequence[str] | None) -> dict[str, float]:
    params: dict[str, float] = {}
    for spec in specs or []:
        name, sep, value = spec.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--param: expected NAME=VALUE, got {spec!r}")
        try:
            params[name.strip()] = float(value)
        except ValueError as e:
            raise InputError(f"--param {name.strip()}: {value!r} is not a number") from e
    return params


def _describe(m: _core.Map) -> str:
    ny, nx = m.shape
    c = m.counts
    return (
        f"{nx} x {ny} cells of {m.resolution:g} m ({nx * m.resolution:g} x "
        f"{ny * m.resolution:g} m): {c['free']} free, {c['obstacle']} obstacle, "
        f"{c['unknown']} unknown"
    )


def _map_out(text: str) -> Path:
    out = Path(text)
    if out.suffix.lower() not in MAP_SUFFIXES:
        raise InputError(
            f"--out {text}: a map is written as {', '.join(MAP_SUFFIXES)} "
            "(.yaml: a ROS map_server file and its image)"
        )
    return out


def cmd_map_generate(args: argparse.Namespace) -> int:
    out = _map_out(args.out)
    image_format = args.image_format
    if image_format is not None and out.suffix.lower() in (".pgm", ".png"):
        if out.suffix.lower() != "." + image_format:
            raise InputError(f"--image-format {image_format}: does not match --out {out.name}")
    m = _core.Map.generate(args.kind, args.seed, **_map_params(args.param))
    files = m.encode(out.name, image_format)
    refuse_overwrite(out.parent, files, args.force)
    write_outputs(out.parent, files, force=args.force)
    print(f"{args.kind} seed {args.seed}: {_describe(m)}")
    print(f"  wrote {', '.join(files)} to {out.parent}")
    return 0


def load_map(spec: str, resolution: float | None = None) -> _core.Map:
    """A built-in map's name, or the path of a map file (.yaml, or an image with a
    ``resolution``)."""
    path = Path(spec)
    if path.suffix.lower() in MAP_SUFFIXES or os.sep in spec or path.exists():
        if not path.exists():
            raise DiscoverageIOError(f"{spec}: no such map file")
        return _core.Map.from_file(path, resolution=resolution)
    if resolution is not None:
        raise InputError(f"--resolution: {spec} is a built-in map with its own resolution")
    return _core.Map.builtin(spec)


def cmd_map_show(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise InputError(f"--out {args.out}: the figure is written as .png")
    refuse_overwrite(out.parent, [out.name], args.force)
    m = load_map(args.map, args.resolution)
    _plot_backend()
    from matplotlib.figure import Figure

    from discoverage import plot

    fig = plot.plot_occupancy(m, title=f"{args.map}: {_describe(m)}").figure
    assert isinstance(fig, Figure)  # the axes of a new figure of their own
    write_outputs(out.parent, {out.name: plot.figure_png(fig)}, force=args.force)
    print(f"{args.map}: {_describe(m)}")
    print(f"  wrote {out}")
    return 0


def _generators_help() -> str:
    lines = ["kinds and their parameters (--param NAME=VALUE; defaults in brackets):"]
    for kind, description, params in _core.map_generators():
        lines.append(f"  {kind}: {description}")
        for name, default, help_text in params:
            lines.append(f"    {name} [{default:g}]: {help_text}")
    return "\n".join(lines)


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
        description="Run a preset or a TOML scenario file (convex, or on a map: `map = ...` "
        "or `obstacles = ...`) to its end and write summary.json, iterations.csv (one row "
        "per iteration), trajectories.csv (one row per robot and iteration) and scenario.toml "
        "into --out; with --plot also run.png, with --gif run.gif, with --html run.html.",
    )
    run.add_argument(
        "scenario",
        help="a preset name (see `discoverage presets`), a .toml file (./NAME for a file "
        "named like a preset), or - for a scenario file on standard input",
    )
    run.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="set any key of the scenario (a TOML value: theta=0.6, heading_mode=global, "
        "grid_offset=[0.1,0.2], density.sigma=3); repeat for several",
    )
    run.add_argument(
        "--out", required=True, type=checks.output_path, help="output folder (created if missing)"
    )
    run.add_argument(
        "--max-iterations", type=checks.NONNEGATIVE.argument, help="override the scenario's limit"
    )
    run.add_argument(
        "--heading-mode", choices=["local", "global"], help="override the heading search"
    )
    run.add_argument("--force", action="store_true", help="overwrite results already in --out")
    run.add_argument(
        "--plot",
        action="store_true",
        help="also write run.png, the last state: cells, frontier, trajectories; on a map "
        "also walls, unknown space, the filled cells and the paths (needs discoverage[plot])",
    )
    run.add_argument(
        "--gif",
        action="store_true",
        help="also write run.gif, an animation of the run, replayed after it (at most 150 "
        "frames; needs discoverage[plot])",
    )
    run.add_argument(
        "--fps", type=checks.POSITIVE.argument, default=6, help="frames per second of the GIF"
    )
    run.add_argument(
        "--html",
        action="store_true",
        help="also write run.html, a viewer of the run for the browser (one file, no "
        "network): play, scrub, layers, hover; the run is replayed after it",
    )
    run.add_argument(
        "--no-progress", action="store_true", help="no progress line for --gif on stderr"
    )
    run.set_defaults(func=cmd_run)

    rep = sub.add_parser(
        "reproduce",
        help="reproduce the paper's figures and numbers",
        description="Run the paper's experiments (Fig. 3, 5, 6, 7, the theta and sigma "
        "sweeps, random starts) and write the figures as PNG, report.md (the paper's numbers "
        "beside ours), numbers.json and the sweep tables as CSV into --out. Needs "
        f"discoverage[plot]. It takes {REPRODUCE_TIME}.",
    )
    rep.add_argument(
        "--out", required=True, type=checks.output_path, help="output folder (created if missing)"
    )
    rep.add_argument(
        "--quick", action="store_true", help="a reduced run (fewer sweep values, no GIF)"
    )
    rep.add_argument("--force", action="store_true", help="overwrite files already in --out")
    rep.add_argument(
        "--threads",
        type=checks.POSITIVE.argument,
        help="threads for the batches (default: all cores)",
    )
    rep.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    rep.set_defaults(func=cmd_reproduce)

    sw = sub.add_parser(
        "sweep",
        help="run a scenario over parameters, seeds or start positions; write a CSV",
        description="Run every combination of the --param values (and of the --seeds "
        "random start configurations) in parallel and write one CSV row per run: the "
        "parameters, the end, iterations to 90/95/98/100 % explored, the mean newly "
        "explored cells. The same sweep gives the same table on any number of threads, "
        "on any executor (--executor) and after an interrupt (--out-dir, --resume).",
    )
    sw.add_argument("scenario", help="a preset name or a .toml file")
    sw.add_argument(
        "--param",
        action="append",
        metavar="NAME=VALUES",
        help="a scenario parameter and its values: start:stop:count (evenly spaced, ends "
        "included) or a comma list, e.g. theta=0.5:1.0:11, heading_mode=local,global; "
        "repeat for a grid",
    )
    sw.add_argument(
        "--seeds",
        help="random start configurations: N (seeds 0..N-1), A:B or a comma list",
    )
    sw.add_argument(
        "--robots",
        type=checks.POSITIVE.argument,
        help="robots per random start (default: the scenario's)",
    )
    sw.add_argument(
        "--min-separation", type=float, help="metres between random starts (default: one cell)"
    )
    sw.add_argument(
        "--start-heading",
        type=float,
        metavar="RAD",
        help="every robot of a random start at this heading (0: the paper's start; default: "
        "random headings)",
    )
    sw.add_argument("--heading-mode", choices=["local", "global"], help="override the search")
    sw.add_argument(
        "--max-iterations", type=checks.NONNEGATIVE.argument, help="override the scenario's limit"
    )
    sw.add_argument("--out", type=checks.output_path, help="the CSV file to write")
    sw.add_argument(
        "--out-dir",
        type=checks.output_path,
        help="a sweep folder: sweep.json, one Parquet file per finished chunk (chunks/), "
        "table.parquet and table.csv (needs discoverage[parquet]); --resume continues it",
    )
    sw.add_argument(
        "--resume",
        action="store_true",
        help="run only the chunks missing in --out-dir (after an interrupt)",
    )
    sw.add_argument(
        "--force", action="store_true", help="overwrite --out, or start --out-dir afresh"
    )
    sw.add_argument(
        "--executor",
        choices=["local", "process", "dask"],
        default="local",
        help="local: one rayon batch in this process (default); process: a pool of worker "
        "processes; dask: a Dask cluster (--scheduler, or an embedded one on 127.0.0.1 "
        "sized to the cores; needs discoverage[dask])",
    )
    sw.add_argument(
        "--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786"
    )
    sw.add_argument(
        "--workers",
        type=checks.POSITIVE.argument,
        help="worker processes of --executor process or of the embedded Dask cluster "
        "(default: one per core)",
    )
    sw.add_argument(
        "--chunk-size",
        type=checks.POSITIVE.argument,
        help="runs per chunk (default: about 8 chunks per worker, 250 to 500 runs each)",
    )
    sw.add_argument(
        "--threads",
        type=checks.POSITIVE.argument,
        help="threads per batch (default: all cores here, 1 per chunk on workers)",
    )
    sw.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    sw.set_defaults(func=cmd_sweep)

    cmp = sub.add_parser(
        "compare",
        help="run planners side by side on maps; write tables and a report",
        description="Run every combination of --maps, --planners, --robots and --seeds "
        "(seeded random starts, the same for every planner) in parallel and write "
        "runs.csv (one row per run), robots.csv, summary.csv (mean, sd, 95 % interval per "
        "map, planner and team size), report.md with its figures, and runs.parquet where "
        "pyarrow is installed. docs/compare.md defines every column.",
    )
    cmp.add_argument(
        "--maps",
        default="office-1",
        help="comma list of built-in maps (office-1, cave-2, campus, ...), presets or .toml "
        "files (default: office-1)",
    )
    cmp.add_argument(
        "--planners",
        default="discoverage,nearest-frontier,utility",
        help="comma list of planners: discoverage, nearest-frontier, utility, "
        "voronoi-frontier, lloyd, random-walk (default: the first three)",
    )
    cmp.add_argument("--robots", default="2,4,8", help="team sizes, comma list (default: 2,4,8)")
    cmp.add_argument(
        "--seeds",
        default="5",
        help="start configurations: N (seeds 0..N-1), A:B or a comma list (default: 5)",
    )
    cmp.add_argument(
        "--max-iterations",
        type=checks.POSITIVE.argument,
        help="cap every run (default: each scenario's own limit)",
    )
    cmp.add_argument(
        "--time-step",
        type=float,
        default=1.0,
        help="simulated seconds per iteration, for the t*_s columns (default: 1)",
    )
    cmp.add_argument("--out", required=True, type=checks.output_path, help="output folder")
    cmp.add_argument("--force", action="store_true", help="overwrite files already in --out")
    cmp.add_argument(
        "--threads", type=checks.POSITIVE.argument, help="threads (default: all cores)"
    )
    cmp.add_argument("--no-figures", action="store_true", help="no figures in the report")
    cmp.add_argument(
        "--html",
        action="store_true",
        help="also one viewer page per run (run-K.html), linked from report.md",
    )
    cmp.add_argument(
        "--executor",
        choices=["local", "process", "dask"],
        default="local",
        help="where the runs go: local (the rayon batch here, default), process (a pool of "
        "processes), dask (--scheduler ADDRESS, or an embedded LocalCluster on 127.0.0.1)",
    )
    cmp.add_argument("--scheduler", help="address of a running Dask scheduler")
    cmp.add_argument("--workers", type=checks.POSITIVE.argument, help="processes or Dask workers")
    cmp.add_argument(
        "--chunk-size", type=checks.POSITIVE.argument, help="runs per task on an executor"
    )
    cmp.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    cmp.set_defaults(func=cmd_compare)

    presets = sub.add_parser("presets", help="list the presets", description="List the presets.")
    presets.set_defaults(func=cmd_presets)

    scen = sub.add_parser(
        "scenario",
        help="print a scenario as TOML",
        description="Print a preset (or a scenario file, validated) as TOML.",
    )
    scen.add_argument("scenario", help="a preset name or a .toml file")
    scen.set_defaults(func=cmd_scenario)
    maps = sub.add_parser(
        "maps",
        help="list the built-in maps",
        description="List the built-in maps (names for `discoverage map show`) and the kinds "
        "of generated maps.",
    )
    maps.set_defaults(func=cmd_maps)

    mp = sub.add_parser(
        "map",
        help="generate or draw an occupancy map",
        description="Generate a map as a ROS map_server file, or draw one.",
    )
    msub = mp.add_subparsers(dest="map_command", metavar="MAP_COMMAND", required=True)
    gen = msub.add_parser(
        "generate",
        help="write a seeded generated map",
        description="Generate a map (the same one on every machine for the same seed) and "
        "write it: .yaml gives a ROS map_server YAML file and its image beside it (PGM, or "
        "PNG with --image-format png); .pgm or .png the image alone.",
        epilog=_generators_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    gen.add_argument("kind", help="office, cave, maze or random_obstacles")
    gen.add_argument("--seed", type=checks.SEEDS.argument, default=0, help="the seed (default 0)")
    gen.add_argument(
        "--param",
        action="append",
        metavar="NAME=VALUE",
        help="a parameter of the kind (see below); repeat for several",
    )
    gen.add_argument("--out", required=True, help="the file to write (.yaml, .pgm or .png)")
    gen.add_argument(
        "--image-format", choices=["pgm", "png"], help="the image of a .yaml map (default pgm)"
    )
    gen.add_argument("--force", action="store_true", help="overwrite files that exist")
    gen.set_defaults(func=cmd_map_generate)

    show = msub.add_parser(
        "show",
        help="draw a map as PNG",
        description="Draw a map (a built-in map's name, a .yaml map file, or an image with "
        "--resolution): free white, obstacle black, unknown grey. Needs discoverage[plot].",
    )
    show.add_argument("map", help="a built-in map (see `discoverage maps`) or a map file")
    show.add_argument("--out", required=True, help="the PNG file to write")
    show.add_argument(
        "--resolution", type=float, help="metres per pixel of an image file (not a .yaml)"
    )
    show.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    show.set_defaults(func=cmd_map_show)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = None if argv is None else list(argv)[1:]
    try:
        code: int = args.func(args)
    except DiscoverageError as e:
        print(f"discoverage: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        # Ctrl-C is held back while results are renamed into place: they were written
        # whole (InterruptedAfterWriting, or after write_outputs returned) or not at all.
        written = getattr(e, "written", None) or getattr(args, "written", None)
        if written:
            print(
                f"discoverage: interrupted after the results were written whole: "
                f"{', '.join(p.name for p in written)} in {written[0].parent}",
                file=sys.stderr,
            )
        else:
            print("discoverage: interrupted; nothing was written", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
