"""``discoverage-bench``: speed of the engine, measured side by side with the reference.

Every case is timed over repeated runs in one process and reported as a median, so the
ratios compare like with like on the same machine at the same moment.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Callable

from discoverage import _core, reference


def median_time(fn: Callable[[], object], repeats: int) -> tuple[float, list[float]]:
    """Median wall time of ``fn`` over ``repeats`` calls (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def bench_paper_fig7(repeats: int, reference_repeats: int) -> dict[str, Any]:
    """paper-fig7 run to completion: engine against the numpy reference."""
    scenario = _core.Scenario.preset("paper-fig7")
    as_dict = scenario.to_dict()
    engine, engine_times = median_time(lambda: _core.Simulation(scenario).run(), repeats)
    ref, ref_times = median_time(lambda: reference.run(as_dict), reference_repeats)
    return {
        "case": "paper-fig7 to completion",
        "engine_median_s": engine,
        "reference_median_s": ref,
        "speedup": ref / engine,
        "engine_times_s": engine_times,
        "reference_times_s": ref_times,
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="discoverage-bench",
        description="Measure discoverage against the numpy reference (medians, one run).",
    )
    parser.add_argument("--quick", action="store_true", help="fewer repeats (under a minute)")
    parser.add_argument("--out", help="write the results as JSON to this file")
    args = parser.parse_args(argv)
    repeats, ref_repeats = (5, 3) if args.quick else (30, 10)
    results = [bench_paper_fig7(repeats, ref_repeats)]
    report = {
        "machine": {"python": sys.version.split()[0], "platform": platform.platform()},
        "version": _core.__version__,
        "results": results,
    }
    print(f"{'case':<28} {'engine':>12} {'reference':>12} {'speedup':>9}")
    for r in results:
        print(
            f"{r['case']:<28} {1e3 * r['engine_median_s']:>10.3f}ms "
            f"{1e3 * r['reference_median_s']:>10.3f}ms {r['speedup']:>8.1f}x"
        )
    if args.out:
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
