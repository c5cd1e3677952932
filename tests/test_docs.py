"""The docs stay true: README examples run, CI runs the README's test command, the type
stubs match the extension."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def code_blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


@pytest.mark.parametrize("index", range(len(code_blocks("python"))))
def test_readme_python_example_runs(index: int, capsys: pytest.CaptureFixture[str]) -> None:
    exec(compile(code_blocks("python")[index], f"README.md python block {index}", "exec"), {})


def test_readme_fig7_numbers_are_what_the_engine_gives() -> None:
    import discoverage as dc

    s = dc.Simulation(dc.Scenario.preset("paper-fig7")).run().summary
    assert f"98 % at iteration {s['iterations_to_98']}, complete at {s['iterations']}" in README


def test_reproduction_docs_quote_the_golden_numbers() -> None:
    from conftest import GOLDEN

    g = GOLDEN["paper-fig7"]
    text = (ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8")
    assert f"| Fig. 7, iterations to 98 % | 50 | {g['iterations_to_98']} |" in text
    assert f"| Fig. 7, iterations to 100 % | 70 | {g['iterations']} |" in text
    assert (
        f"| Fig. 7, mean newly explored, iterations 1-20 | about 36 | {g['mean_newly_1_20']} |"
        in (text)
    )
    assert f"98 % at iteration {g['iterations_to_98']}, complete at {g['iterations']}" in README


def test_reproduction_docs_quote_the_grid_offset_distribution_and_the_radius_tie() -> None:
    import discoverage as dc

    paper = dc.Scenario.preset("paper-fig7")
    steps = (0.0, 0.25, 0.5, 0.75)
    runs = [
        dc.Simulation(paper.replace(grid_offset=[ox, oy])).run().summary
        for oy in steps
        for ox in steps
    ]
    at98 = sorted(r["iterations_to_98"] for r in runs)
    at100 = sorted(r["iterations_to_100"] for r in runs)
    text = " ".join((ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8").split())
    assert f"98 % comes at {at98[0]}-{at98[-1]} iterations (median {at98[8]})" in text
    assert f"100 % at {at100[0]}-{at100[-1]} (median {at100[8]})" in text
    assert f"({sum(k < 50 for k in at98)} of 16 shifts reach 98 % sooner)" in text
    assert f"({sum(k < 70 for k in at100)} of 16 end sooner)" in text
    strict = dc.Simulation(paper.replace(vision_radius=2.0 * (1 - 1e-9))).run().summary
    s = runs[0]
    tie = (s["iterations_to_98"], s["iterations"], strict["iterations_to_98"], strict["iterations"])
    assert "moves Fig. 7 from {} / {} to {} / {}".format(*tie) in text
    by_rule = {
        rule: dc.Simulation(paper.replace(sensing_rule=rule)).run().summary
        for rule in ("centre", "cell_inside", "cell_touches")
    }
    phrases = {
        "cell_inside": "Fig. 7 reaches 98 % at {} and completes at {};",
        "cell_touches": "(any part within r) at {} and {};",
        "centre": "the default `centre` at {} and {}.",
    }
    for rule, phrase in phrases.items():
        r = by_rule[rule]
        assert phrase.format(r["iterations_to_98"], r["iterations"]) in text, rule


def test_reproduction_docs_fig3_paragraph_is_what_the_experiment_gives() -> None:
    # The numbers of docs/reproduction.md's Fig. 3 section, from reproduce's own experiment
    # (its numbers.json "fig3"): the 0.05 m row had gone stale once.
    from discoverage.reproduce import experiments

    n = experiments.fig3(experiments.Settings()).numbers
    text = " ".join((ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8").split())
    rows = n["theta_2_refinement"]
    sides = " | ".join(f"{r['resolution']:g}" for r in rows)
    assert f"| cell side (m) | {sides} |" in text
    top = " | ".join(f"{r['largest_error_top']:.4f}" for r in rows)
    assert f"| highest maxima's distance to π/4 | {top} |" in text
    engine = " | ".join(f"{r['engine_error']:.4f}" for r in rows)
    assert f"| engine's global heading's distance to π/4 or -3π/4 | {engine} |" in text
    headings = [f"{r['engine_global_heading']:.3f}" for r in rows]
    assert f"{', '.join(headings[:-1])} and {headings[-1]} rad" in text
    assert f"settles on one bump ({rows[0]['engine_global_heading']:.3f} rad on the 0.1 m" in text
    deficit = f"{n['engine_relative_deficit_theta_2']:.0e}".replace("e-0", "e-")
    assert f"lower by {deficit} relative" in text
    assert f"exp(-π²/8) = {n['angular_weight_at_pi_theta_2']:.2f}" in text
    assert f"({n['frontier_cells']} frontier cells on the ring)" in text


def _table_numbers(row: str, skip_label: bool) -> list[str]:
    """The numbers of a Markdown table row (without its first cell, the label)."""
    cells = [c.strip() for c in row.strip().strip("|").split("|")]
    return re.findall(r"-?\d+(?:\.\d+)?", " ".join(cells[1:] if skip_label else cells))


def _same_number(doc: str, engine: str) -> bool:
    """``doc`` is ``engine`` as the docs round it (to its own digits)."""
    digits = len(doc.split(".")[1]) if "." in doc else 0
    return float(doc) == round(float(engine), digits)


#: Rows of docs/reproduction.md laid out unlike the report's: the Fig. 3 refinement table
#: (transposed; test_reproduction_docs_fig3_paragraph_is_what_the_experiment_gives) and the
#: Fig. 3 maxima (more digits than the report prints, pinned by tests/test_plot.py).
_DOC_ROWS_ELSEWHERE = ("| cell side (m) |", "| highest maxima", "| engine's global", "| Fig. 3,")


@pytest.mark.slow
def test_every_table_number_of_the_reproduction_docs_is_in_the_report() -> None:
    # Each table row of docs/reproduction.md has its numbers, as the docs round them, in
    # one row of the report that `discoverage reproduce` renders from numbers.json: a
    # table typed by hand cannot go stale unnoticed.
    from discoverage import reproduce

    rep = reproduce.build(quick=False, progress=False)
    report_rows = [
        _table_numbers(line, skip_label=False)
        for line in rep.report.splitlines()
        if line.startswith("|")
    ]
    docs = (ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8").splitlines()
    stale = []
    for row in docs:
        if not row.startswith("|") or row.startswith(_DOC_ROWS_ELSEWHERE):
            continue
        numbers = _table_numbers(row, skip_label=True)
        found = any(
            all(any(_same_number(d, e) for e in engine) for d in numbers) for engine in report_rows
        )
        if numbers and not found:
            stale.append(row)
    assert stale == []


def test_reproduce_run_time_is_quoted_alike_in_help_readme_and_docs(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from discoverage import cli

    with pytest.raises(SystemExit):
        cli.main(["reproduce", "--help"])
    assert cli.REPRODUCE_TIME in " ".join(capsys.readouterr().out.split())
    assert f"discoverage reproduce --out out/paper   # {cli.REPRODUCE_TIME}" in README
    docs = (ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8")
    assert f"discoverage reproduce --out out/paper            # {cli.REPRODUCE_TIME}" in docs
    for text in (README, docs):
        assert len(re.findall(r"\d+(?:-\d+)? s on \d cores", text)) == 1


def test_ci_runs_exactly_the_readme_test_command() -> None:
    shell = code_blocks("sh")
    test_command = shell[1].strip()
    assert "pytest" in test_command and "cargo test" in test_command
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert test_command in ci


def test_type_stubs_match_the_extension() -> None:
    pytest.importorskip("mypy")
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "discoverage._core"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_python_is_formatted_linted_and_typed() -> None:
    pytest.importorskip("mypy")
    ruff = shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed")
    paths = ["python", "tests"]
    for cmd in (
        [ruff, "format", "--check", *paths],
        [ruff, "check", *paths],
        [sys.executable, "-m", "mypy"],
    ):
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, " ".join(cmd) + "\n" + done.stdout + done.stderr
