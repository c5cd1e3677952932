"""`discoverage reproduce`: every preset completes, the experiments' numbers, the files."""

from __future__ import annotations

import json
import re
import types
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import GOLDEN

import discoverage as dc
from discoverage import cli, reproduce
from discoverage.reproduce import report

pytest.importorskip("matplotlib")

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reproduce") / "quick"
    assert cli.main(["reproduce", "--out", str(out), "--quick", "--no-progress"]) == 0
    return out


def test_every_preset_runs_to_completion() -> None:
    names = [name for name, _ in dc.presets() if name.startswith("paper-")]
    assert names == ["paper-fig3", "paper-fig6", "paper-fig7", "paper-fig7f"]
    results = dc.run_batch([dc.Scenario.preset(n) for n in names])
    assert [r.end_reason for r in results] == ["complete"] * 4
    assert [r.explored_fraction[-1] for r in results] == [1.0] * 4
    g = GOLDEN
    assert [r.iterations for r in results][2:] == [
        g["paper-fig7"]["iterations"],
        g["paper-fig7f"]["iterations"],
    ]


def test_reproduce_writes_every_file(quick_out: Path) -> None:
    names = sorted(p.name for p in quick_out.iterdir())
    assert names == sorted(reproduce.output_names(quick=True))
    for name in names:
        if name.endswith(".png"):
            assert (quick_out / name).read_bytes()[:8] == PNG, name
    report = (quick_out / "report.md").read_text()
    embedded = set(re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", report))
    assert embedded == {n for n in names if n.endswith(".png")}
    k = GOLDEN["paper-fig7"]["iterations"]
    change = f"{k - 70:+d} ({round(100 * (k - 70) / 70):+d} %)"
    assert f"| Fig. 7, iterations to 100 % | 70 | {k} | {change} |" in report
    assert "**Quick run**" in report


def test_reproduce_numbers_beside_the_papers(quick_out: Path) -> None:
    n = json.loads((quick_out / "numbers.json").read_text())
    f7 = n["fig7"]
    g = GOLDEN["paper-fig7"]
    assert f7["iterations_to"] == {
        "90": g["iterations_to_90"],
        "95": g["iterations_to_95"],
        "98": g["iterations_to_98"],
        "100": g["iterations"],
    }
    assert f7["global_iterations_to"]["100"] == g["global_iterations"]
    assert f7["fig7f_iterations_to"]["100"] == GOLDEN["paper-fig7f"]["iterations"]
    assert f7["mean_newly_1_20"] == pytest.approx(g["mean_newly_1_20"])
    assert sum(f7["mean_newly_1_20_by_robot"]) == pytest.approx(g["mean_newly_1_20"])
    assert f7["time_optimal_rate"] == pytest.approx(50.0)
    np.testing.assert_allclose(
        n["fig3"]["maxima_theta_0.5"], [-np.pi / 4, 3 * np.pi / 4], atol=1e-6
    )
    assert all(
        abs(abs(x) - np.pi / 4) < 0.03 or abs(abs(x) - 3 * np.pi / 4) < 0.03
        for x in n["fig3"]["maxima_theta_2"]
    )
    runs = {(r["mode"], r["sigma"] < 1e5): r for r in n["fig5"]["runs"]}
    oscillating = runs[("global", False)]
    assert not oscillating["complete"] and oscillating["explored_fraction"] == 0.5
    assert runs[("global", True)]["complete"]
    assert n["fig6"]["iteration_shown"] == 52
    sweeps = n["sweeps"]
    assert sweeps["theta_local"]["n"] == sweeps["sigma_local"]["n"] == 5
    csv_rows = (quick_out / "sweep_theta.csv").read_text().splitlines()
    assert len(csv_rows) == 1 + 2 * 5
    rs = n["random_starts"]
    assert rs["local"]["complete"] == rs["global"]["complete"] == 10
    offsets = f7["grid_offsets"]
    assert offsets["runs"] == len(offsets["iterations_to_98"]) == 16
    assert offsets["iterations_to_98"][0] == g["iterations_to_98"]  # the unshifted grid
    assert offsets["iterations_to_100"][0] == g["iterations"]
    assert offsets["before_paper_98"] == sum(k < 50 for k in offsets["iterations_to_98"])
    assert n["choices"][0]["choice"] == "ours"
    assert n["choices"][0]["fig7_iterations_to_100"] == GOLDEN["paper-fig7"]["iterations"]


def test_report_is_rendered_from_numbers_json_alone(quick_out: Path) -> None:
    numbers = json.loads((quick_out / "numbers.json").read_text(encoding="utf-8"))
    assert report.render(numbers) == (quick_out / "report.md").read_text(encoding="utf-8")
    # The report module imports nothing of discoverage: not the engine, not the experiments.
    modules = [v for v in vars(report).values() if isinstance(v, types.ModuleType)]
    assert not [m.__name__ for m in modules if m.__name__.startswith("discoverage")]


def test_report_shows_altered_numbers(quick_out: Path) -> None:
    n = json.loads((quick_out / "numbers.json").read_text(encoding="utf-8"))
    n["fig7"]["iterations_to"]["100"] = 61
    n["paper"]["fig7_iterations_to_100"] = 71
    n["fig7"]["mean_newly_1_20"] = 33.21
    n["paper"]["fig7_mean_newly_1_20"] = 37
    n["paper"]["theta_sweep"] = [59.3, 7.01]
    n["sweeps"]["theta_local"]["mean"] = 71.44
    n["paper"]["fig3_maxima_theta_0.5"] = [-0.8, 2.4]
    n["fig7"]["scene"]["vision_radius"] = 2.5
    n["fig7"]["scene"]["robots"][0] = [8.5, 7.25]
    n["settings"]["engine_version"] = "9.8.7"
    n["settings"]["sweep_points"] = 7
    text = report.render(n)
    for expected in [
        "| Fig. 7, iterations to 100 % | 71 | 61 | -10 (-14 %) | (D) |",
        "| Fig. 7, mean newly explored, iterations 1-20 | about 37 | 33.21 | -3.79 | differs |",
        "| θ over [0.5, 1]: iterations to complete | 59.3 ± 7.01 | 71.4 ± 6.65 | +12.1 (+20 %) |",
        "| Fig. 3, maxima of H, θ = 0.5 | -0.80, 2.40 |",
        "| iterations to 100 % | 71 | 61 | 54 | 52 |",
        "Ours is complete after 61 iterations, the paper's after 71;",
        "The first 20 iterations agree (33.21 against 'about 37')",
        "robots from (8.5, 7.25), (9, 6), (10, 9), (10, 10), (11, 9) with heading 0, r = 2.5 m",
        "the robot at (8.5, 7.25) 'only explores very few cells' (37 × 5/4 = 46.25",
        "(discoverage 9.8.7)",
        "**Quick run**: 7 sweep values instead of 51",
        "| paper | | 50 | 71 | about 37 | 59.3 ± 7.01 | 57 ± 6.75 |",
    ]:
        assert expected in text, expected
    for gone in ["about 36", "58.6 ± 6.68", "(8, 7)", "-π/4", "r = 2 m", "0.1.0", "| 70 |"]:
        assert gone not in text, gone
    assert report.console_summary(n).splitlines()[:2] == [
        "paper-fig7: 98 % at 45 (paper 50), complete at 61 (paper 71); mean newly explored "
        "1-20 33.21 (paper about 37)",
        "theta sweep: 71.4 ± 6.65 iterations (paper 59.3 ± 7.01)",
    ]


#: What the report writes by hand: the paper's labels (figures, equations, the preset
#: names, the venue), the files it embeds, the engine's heading-search step (theta/4, at
#: least 16 samples a turn: a constant of the algorithm, docs/algorithm.md), the levels
#: (keys of numbers.json), phi = 1 (the name of the uniform density), and counts the
#: report makes of what numbers.json holds (corners, robots, numbers closer to the paper).
_LABELS = [
    r"paper-fig\w+",
    r"Fig\. \d+",
    r"fig\d+\.(?:png|gif)",
    r"eq\. \d+",
    r"ICRA 2010",
    r"θ/4",
    r"at least 16 per turn",
    r"φ = 1",
    r"\(n - 1\)",
    r"2Nvr/A",
    r"\b(?:90|95|98|100) %",
    r"\d+-corner",
    r"\d+ of the \d+ numbers",
    r"× \d+/\d+",
    r"rate × \d+",
]


def _affine(o: Any, a: float, b: float, key: str = "") -> Any:
    """Every number of ``o`` through x -> a + b x (ints stay ints; the index of a robot
    stays)."""
    if isinstance(o, bool) or o is None or isinstance(o, str):
        return o
    if isinstance(o, int):
        return o if key == "least_robot" else int(a) + int(b) * o
    if isinstance(o, float):
        return a + b * o
    if isinstance(o, dict):
        return {k: _affine(v, a, b, k) for k, v in o.items()}
    return [_affine(v, a, b, key) for v in o]


def _numbers_by_line(text: str, numbers: Any) -> list[Counter[str]]:
    """The numbers written in each line of a report, without the labels and without the
    text that numbers.json itself holds (choice names, versions)."""

    def strings(o: Any) -> list[str]:
        if isinstance(o, str):
            return [o]
        items = o.values() if isinstance(o, dict) else o if isinstance(o, list) else []
        return [s for v in items for s in strings(v)]

    for s in sorted(set(strings(numbers)), key=len, reverse=True):
        text = text.replace(s, "") if len(s) > 1 else text
    for label in _LABELS:
        text = re.sub(label, "", text)
    token = re.compile(r"-?\d+(?:\.\d+)?(?:e[+-]?\d+)?")
    return [Counter(token.findall(line)) for line in text.splitlines()]


def test_no_number_in_the_report_is_typed_by_hand(quick_out: Path) -> None:
    """Every number of numbers.json moved by three different affine maps: a number of the
    report that stays put in the same line under all three was not read from numbers.json
    (one map alone lets a few numbers fall on their old value by chance)."""
    n = json.loads((quick_out / "numbers.json").read_text(encoding="utf-8"))
    ours = _numbers_by_line(report.render(n), n)
    moved = [
        _numbers_by_line(report.render(_affine(n, a, b)), n)
        for a, b in ((100, 2), (7, 3), (-40, 1.5))
    ]
    stayed = []
    for i, line in enumerate(ours):
        for other in moved:
            assert len(other) == len(ours)
            line = line & other[i]
        stayed += [(i, token) for token in line]
    assert stayed == []


def test_reproduce_refuses_to_overwrite_without_force(
    quick_out: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = (quick_out / "report.md").read_text()
    assert cli.main(["reproduce", "--out", str(quick_out), "--quick", "--no-progress"]) == 2
    assert "would overwrite" in capsys.readouterr().err
    assert (quick_out / "report.md").read_text() == before
    assert not list(quick_out.glob(".*.tmp"))


def test_newly_explored_shares_add_up(fig7: dc.Scenario, fig7_result: dc.RunResult) -> None:
    att = reproduce.newly_explored_by_robot(fig7, 20)
    assert att.shares.shape == (20, 5)
    np.testing.assert_allclose(att.total, fig7_result.newly_explored[1:21])
    assert np.all(att.alone <= att.shares + 1e-12)


def test_fig5_corridor_oscillates_without_the_distance_component() -> None:
    without = reproduce.fig5_run(1e6, "global", steps=60)
    assert without.headings[1] == pytest.approx(0.0, abs=1e-9)  # the far frontier
    assert not without.complete and without.explored[-1] == without.explored[0]
    assert np.all(np.abs(without.positions[10:, 0] - 10.0) <= 0.2 + 1e-9)
    with_it = reproduce.fig5_run(2.0, "global")
    assert abs(with_it.headings[1]) == pytest.approx(np.pi)  # the near frontier
    assert with_it.complete


@pytest.mark.slow
def test_full_reproduce(tmp_path: Path) -> None:
    rep = reproduce.reproduce(tmp_path / "full", progress=False)
    assert sorted(p.name for p in (tmp_path / "full").iterdir()) == sorted(reproduce.output_names())
    assert (tmp_path / "full" / "fig7.gif").read_bytes()[:6] == b"GIF89a"
    assert rep.numbers["sweeps"]["theta_local"]["n"] == 51
    assert rep.numbers["random_starts"]["count"] == 100


def test_written_files_follow_the_umask(quick_out: Path) -> None:
    import os

    umask = os.umask(0)
    os.umask(umask)
    for p in quick_out.iterdir():
        assert p.stat().st_mode & 0o777 == 0o666 & ~umask, p.name


@pytest.mark.parametrize("command", ["reproduce", "sweep"])
def test_new_commands_have_help(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        cli.main([command, "--help"])
    assert e.value.code == 0
    assert f"usage: discoverage {command}" in capsys.readouterr().out
