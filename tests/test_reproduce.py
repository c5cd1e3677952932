"""`discoverage reproduce`: every preset completes, the experiments' numbers, the files."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import discoverage as dc
from discoverage import cli, reproduce

pytest.importorskip("matplotlib")

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reproduce") / "quick"
    assert cli.main(["reproduce", "--out", str(out), "--quick", "--no-progress"]) == 0
    return out


def test_every_preset_runs_to_completion() -> None:
    names = [name for name, _ in dc.presets()]
    assert names == ["paper-fig3", "paper-fig6", "paper-fig7", "paper-fig7f"]
    results = dc.run_batch([dc.Scenario.preset(n) for n in names])
    assert [r.end_reason for r in results] == ["complete"] * 4
    assert [r.explored_fraction[-1] for r in results] == [1.0] * 4
    assert [r.iterations for r in results][2:] == [53, 52]


def test_reproduce_writes_every_file(quick_out: Path) -> None:
    names = sorted(p.name for p in quick_out.iterdir())
    assert names == sorted(reproduce.output_names(quick=True))
    for name in names:
        if name.endswith(".png"):
            assert (quick_out / name).read_bytes()[:8] == PNG, name
    report = (quick_out / "report.md").read_text()
    embedded = set(re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", report))
    assert embedded == {n for n in names if n.endswith(".png")}
    assert "| Fig. 7, iterations to 100 % | 70 | 53 | -17 (-24 %) |" in report
    assert "**Quick run**" in report


def test_reproduce_numbers_beside_the_papers(quick_out: Path) -> None:
    n = json.loads((quick_out / "numbers.json").read_text())
    f7 = n["fig7"]
    assert f7["iterations_to"] == {"90": 34, "95": 40, "98": 45, "100": 53}
    assert f7["global_iterations_to"]["100"] == 54
    assert f7["fig7f_iterations_to"]["100"] == 52
    assert f7["mean_newly_1_20"] == pytest.approx(36.55)
    assert sum(f7["mean_newly_1_20_by_robot"]) == pytest.approx(36.55)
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
    assert n["choices"][0]["choice"] == "ours"
    assert n["choices"][0]["fig7_iterations_to_100"] == 53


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
