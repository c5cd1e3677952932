"""Twelve robots explore the university building of the built-in ``campus`` map.

The preset ``explore-campus``: MRPT's laser map of the Malaga university building (2006;
944 x 1369 cells of 0.16 m, 151 x 219 m), 12 robots with line of sight 4 m, geodesic cells.
Runs ``--iterations`` iterations (or to the end of the run, if sooner) and writes into
``--out``:

- ``campus.png``: the last state: walls seen (dark), the walls not yet seen (faintly, from
  the truth: the building's plan), unknown space (grey), known free space (white), the
  frontier (orange), each robot's cell filled in its colour, its trail from the start and
  its path to the frontier cell it heads for (``discoverage.plot.plot_map``);
- ``campus.gif``: an animation of the run, at most ``--frames`` frames (every n-th
  iteration and the last), drawn while the run goes on (``discoverage.plot.GifRecorder``).

Both are written atomically (``discoverage.atomic``: both or neither; an earlier run's
files only with ``--force``). Needs ``discoverage[plot]``::

    python examples/campus.py --out out/campus                  # 8 iterations, 20-45 s
    python examples/campus.py --preset explore-maze-1 --iterations 300 --out out/maze
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import discoverage as dc
from discoverage import checks
from discoverage.atomic import refuse_overwrite, write_outputs

FILES = ("campus.png", "campus.gif")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        description="Explore the campus map with 12 robots; write campus.png and campus.gif."
    )
    parser.add_argument(
        "--preset",
        default="explore-campus",
        help="the preset to run (default explore-campus; see `discoverage presets`)",
    )
    parser.add_argument(
        "--iterations",
        type=checks.POSITIVE.argument,
        default=8,
        help="iterations to run at most (default 8, under a minute: on the campus the "
        "geodesic cells after iteration 9 take about 19 minutes to compute, see README)",
    )
    parser.add_argument("--out", required=True, type=checks.output_path, help="output folder")
    parser.add_argument(
        "--frames",
        type=checks.POSITIVE.argument,
        default=40,
        help="frames of the GIF at most, the first and the last iteration included (default 40)",
    )
    parser.add_argument("--fps", type=checks.POSITIVE.argument, default=6, help="GIF frame rate")
    parser.add_argument("--gif-dpi", type=checks.POSITIVE.argument, default=40, help="GIF dpi")
    parser.add_argument("--dpi", type=checks.POSITIVE.argument, default=110, help="PNG dpi")
    parser.add_argument("--force", action="store_true", help="overwrite an earlier run's files")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    return parser


def explore(args: argparse.Namespace) -> dict[str, bytes]:
    """Runs the preset, drawing the GIF's frames on the way; the files' bytes."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from discoverage import plot

    if args.frames < 2:
        raise dc.InputError(f"--frames: must be >= 2, got {args.frames}")
    scenario = dc.Scenario.preset(args.preset)
    scenario = scenario.replace(max_iterations=min(args.iterations, scenario.max_iterations))
    last = scenario.max_iterations
    stride = max(1, math.ceil(last / (args.frames - 1)))
    recorder = plot.GifRecorder(scenario, fps=args.fps, dpi=args.gif_dpi, truth=True)
    sim = dc.Simulation(scenario)
    start = time.perf_counter()
    recorder.add(sim)
    while not sim.done:
        sim.step()
        if sim.iteration % stride == 0 or sim.done:
            recorder.add(sim)
        if not args.quiet and (sim.iteration % 10 == 0 or sim.done):
            print(
                f"iteration {sim.iteration}: {100 * sim.explored_fraction:.1f}% explored, "
                f"{time.perf_counter() - start:.1f} s",
                file=sys.stderr,
            )
    gif = recorder.gif()
    fig = plot.plot_map(sim, truth=True).figure
    assert isinstance(fig, Figure)  # the axes of a new figure of their own
    png = plot.figure_png(fig, dpi=args.dpi)
    args.seconds = time.perf_counter() - start
    args.result = sim.result()
    return {"campus.png": png, "campus.gif": gif}


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    out = Path(args.out)
    try:
        refuse_overwrite(out, FILES, args.force)  # before the run, not after it
        files = explore(args)
        write_outputs(out, files, force=args.force)
    except dc.DiscoverageError as e:
        print(f"campus: error: {e}", file=sys.stderr)
        return 2
    r = args.result
    print(
        f"{args.preset}: {r.iterations} iterations ({r.end_reason or 'stopped'}), "
        f"{100 * r.explored_fraction[-1]:.1f}% explored, {args.seconds:.1f} s; "
        f"wrote {', '.join(f'{n} ({len(files[n]) // 1024} KB)' for n in FILES)} to {out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
