"""Two builds of discoverage measured side by side: ``discoverage-bench`` run alternately
from two Python environments, each case's median over the runs, and the ratio new / old.

    python benches/side_by_side.py --old /tmp/venv-old/bin/python --new python --runs 3

Each environment must have its own build of discoverage installed (``pip install`` of the old
commit's wheel into a venv, say). The runs alternate (old, new, old, new, ...) so a drift of
the machine's load hits both builds alike. Prints a markdown table; a case whose ratio is above
``--tolerance`` (default 1.05) is marked. Raw outputs go to ``--keep DIR`` when given.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any


def cases(results: dict[str, Any]) -> dict[str, float]:
    """The seconds of every headline case of one ``discoverage-bench --out`` file."""
    r = results["results"]
    out: dict[str, float] = {}
    if "fig7" in r:
        out["fig7 engine run"] = r["fig7"]["engine_median_s"]
    for c in r.get("scaling", []):
        if "total_s" in c:
            out[f"iteration N={c['robots']} on {c['grid']}²"] = c["total_s"]
    for c in r.get("fixed-frontier", {}).get("cases", []):
        out[f"fixed frontier on {c['grid']}²"] = c["total_s"]
    for c in r.get("partition", {}).get("cases", []):
        out[f"partition of {c['robots']} robots"] = c["rust_median_s"]
    for threads, median in r.get("batch", {}).get("median_s", {}).items():
        out[f"batch on {threads} thread(s)"] = median
    return out


def run(python: str, out: Path, quick: bool) -> dict[str, float]:
    args = [python, "-m", "discoverage.bench", "--out", str(out)]
    if quick:
        args.append("--quick")
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    return cases(json.loads(out.read_text(encoding="utf-8")))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--old", required=True, help="Python of the old build")
    parser.add_argument("--new", required=True, help="Python of the new build")
    parser.add_argument("--runs", type=int, default=3, help="runs of each build")
    parser.add_argument("--quick", action="store_true", help="discoverage-bench --quick")
    parser.add_argument("--tolerance", type=float, default=1.05)
    parser.add_argument("--keep", type=Path, help="folder for the raw JSON outputs")
    a = parser.parse_args(argv)
    folder = a.keep or Path(tempfile.mkdtemp(prefix="side-by-side-"))
    folder.mkdir(parents=True, exist_ok=True)
    seen: dict[str, dict[str, list[float]]] = {"old": {}, "new": {}}
    for k in range(a.runs):
        for build, python in (("old", a.old), ("new", a.new)):
            print(f"run {k + 1}/{a.runs}: {build}", file=sys.stderr)
            for name, seconds in run(python, folder / f"{build}-{k}.json", a.quick).items():
                seen[build].setdefault(name, []).append(seconds)
    print("| case | old median | new median | new / old |")
    print("| --- | --- | --- | --- |")
    worst = 0.0
    for name, old in seen["old"].items():
        new = seen["new"].get(name)
        if not new:
            continue
        mo, mn = statistics.median(old), statistics.median(new)
        ratio = mn / mo
        worst = max(worst, ratio)
        mark = " **slower**" if ratio > a.tolerance else ""
        print(f"| {name} | {mo * 1e3:.4g} ms | {mn * 1e3:.4g} ms | {ratio:.3f}{mark} |")
    print(f"\nworst ratio {worst:.3f} over {a.runs} alternating runs each; raw files in {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
