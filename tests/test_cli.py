"""The command line: `discoverage run`, `presets`, `scenario`, and the console scripts."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import discoverage as dc
from discoverage import cli


def test_presets_lists_every_preset(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["presets"]) == 0
    out = capsys.readouterr().out
    for name, description in dc.presets():
        assert name in out and description in out


def test_run_writes_summary_csv_and_trajectories(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], fig7_result: dc.RunResult
) -> None:
    out = tmp_path / "fig7"
    assert cli.main(["run", "paper-fig7", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "complete after" in printed and "time-optimal 50.0" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary == json.loads(json.dumps(fig7_result.summary))
    rows = list(csv.DictReader((out / "iterations.csv").read_text().splitlines()))
    assert len(rows) == fig7_result.iterations + 1
    assert [int(r["explored_cells"]) for r in rows] == fig7_result.explored_cells.tolist()
    traj = list(csv.DictReader((out / "trajectories.csv").read_text().splitlines()))
    assert len(traj) == (fig7_result.iterations + 1) * 5
    last = [r for r in traj if int(r["iteration"]) == fig7_result.iterations]
    assert [float(r["x"]) for r in last] == fig7_result.positions[-1, :, 0].tolist()
    assert dc.Scenario.from_toml(out / "scenario.toml") == dc.Scenario.preset("paper-fig7")
    assert not list(out.glob(".*.tmp"))


def test_run_refuses_to_overwrite_without_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["run", "paper-fig3", "--out", str(tmp_path), "--max-iterations", "3"]
    assert cli.main(args) == 0
    before = (tmp_path / "summary.json").read_text()
    assert cli.main(["run", "paper-fig6", "--out", str(tmp_path)]) == 2
    assert "would overwrite" in capsys.readouterr().err
    assert (tmp_path / "summary.json").read_text() == before
    assert (
        cli.main(["run", "paper-fig6", "--out", str(tmp_path), "--force", "--max-iterations", "2"])
        == 0
    )
    assert json.loads((tmp_path / "summary.json").read_text())["scenario"] == "paper-fig6"


def test_run_accepts_a_scenario_file_and_overrides(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(dc.Scenario.preset("paper-fig7").replace(name="mine").to_toml())
    out = tmp_path / "out"
    assert (
        cli.main(
            [
                "run",
                str(path),
                "--out",
                str(out),
                "--max-iterations",
                "5",
                "--heading-mode",
                "global",
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["scenario"], summary["iterations"], summary["end_reason"]) == (
        "mine",
        5,
        "max_iterations",
    )
    assert dc.Scenario.from_toml(out / "scenario.toml").heading_mode == "global"


def test_bad_input_exits_2_with_a_message(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.main(["run", "paper-fig9", "--out", str(tmp_path / "x")]) == 2
    assert "unknown preset" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text("region = [[0, 0], [1, 0], [0, 1]]\n")
    assert cli.main(["run", str(bad), "--out", str(tmp_path / "y")]) == 2
    assert "robots" in capsys.readouterr().err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_scenario_command_prints_toml_that_reads_back(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["scenario", "paper-fig7f"]) == 0
    assert dc.Scenario.from_toml_str(capsys.readouterr().out) == dc.Scenario.preset("paper-fig7f")


@pytest.mark.parametrize("command", [[], ["run"], ["presets"], ["scenario"]])
def test_every_command_has_help(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        cli.main([*command, "--help"])
    assert e.value.code == 0
    assert "usage: discoverage" in capsys.readouterr().out


@pytest.mark.parametrize("script", ["discoverage", "discoverage-bench"])
def test_console_scripts_are_installed(script: str) -> None:
    path = shutil.which(script) or str(Path(sys.executable).parent / script)
    done = subprocess.run([path, "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert f"usage: {script}" in done.stdout


@pytest.mark.parametrize(
    "args",
    [
        ["sweep", "paper-fig7", "--param", "theta=0.5", "--threads", "-1", "--out", "x.csv"],
        ["sweep", "paper-fig7", "--seeds", "1,-2", "--out", "x.csv"],
        ["run", "paper-fig7", "--out", "x", "--max-iterations", "-3"],
    ],
)
def test_negative_counts_exit_2_with_a_message(
    args: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [a if a not in ("x.csv", "x") else str(tmp_path / a) for a in args]
    try:
        code = cli.main(args)
    except SystemExit as e:  # argparse rejects the value
        code = int(e.code or 0)
    assert code == 2
    err = capsys.readouterr().err
    assert "error" in err and "Traceback" not in err


def _exit_code(args: list[str]) -> int:
    try:
        return cli.main(args)
    except SystemExit as e:  # argparse rejects the value
        return int(e.code or 0)


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--seeds", "18446744073709551616"], "at most 100000 seeds"),
        (["--seeds", "0:1000000000000"], "at most 100000 seeds"),
        (["--seeds", "5:18446744073709551615"], "at most 100000 seeds"),
        (["--param", "theta=0.5:1.0:100000000"], "at most 100000"),
        (["--param", "theta=0.5:1.0:1000", "--param", "sigma=1:2:1000"], "1000000 runs"),
        (["--param", "theta=0.5:1.0:100", "--seeds", "5000"], "500000 runs"),
        (["--param", "theta=0.5", "--min-separation", "0.5"], "--min-separation: only with"),
    ],
    ids=["seeds-N", "seeds-A:B", "seeds-near-2**64", "param-count", "grid", "grid-seeds", "sep"],
)
def test_sweep_counts_are_capped_with_a_message_before_any_list_is_made(
    args: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Each once ended in a traceback (MemoryError, OverflowError), or, for
    # --min-separation without --seeds, was silently ignored.
    out = tmp_path / "t.csv"
    assert _exit_code(["sweep", "paper-fig7", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_an_output_name_too_long_for_the_file_system_exits_2(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    long = str(tmp_path / ("x" * 300))
    args = (
        ["run", "paper-fig7", "--out", long]
        if command == "run"
        else ["sweep", "paper-fig7", "--param", "theta=0.5", "--out", long + ".csv"]
    )
    assert _exit_code(args) == 2
    err = capsys.readouterr().err
    assert "File name too long" in err and "Traceback" not in err


@pytest.mark.parametrize(
    "args",
    [
        ["run", "paper-fig7", "--out", ""],
        ["sweep", "paper-fig7", "--param", "theta=0.5", "--out", ""],
        ["reproduce", "--quick", "--out", ""],
    ],
    ids=["run", "sweep", "reproduce"],
)
def test_an_empty_out_is_refused_instead_of_meaning_the_current_folder(
    args: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert _exit_code(args) == 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("out", [".", "..", "somewhere/"])
def test_sweep_out_naming_a_folder_exits_2(
    out: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert _exit_code(["sweep", "paper-fig7", "--param", "theta=0.5", "--out", out]) == 2
    assert "names a folder" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_preset_name_is_the_preset_even_beside_a_folder_of_that_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # After `run paper-fig7 --out paper-fig7`, every later `run paper-fig7` there failed
    # with "Is a directory".
    monkeypatch.chdir(tmp_path)
    args = ["run", "paper-fig7", "--out", "paper-fig7", "--max-iterations", "2"]
    assert cli.main(args) == 0
    assert cli.main([*args, "--force"]) == 0
    capsys.readouterr()
    assert cli.main(["scenario", "paper-fig7"]) == 0
    assert dc.Scenario.from_toml_str(capsys.readouterr().out) == dc.Scenario.preset("paper-fig7")
    # A file named like a preset is read as ./NAME.
    Path("paper-fig6").write_text(dc.Scenario.preset("paper-fig3").to_toml())
    assert cli.main(["scenario", "./paper-fig6"]) == 0
    assert dc.Scenario.from_toml_str(capsys.readouterr().out) == dc.Scenario.preset("paper-fig3")
    # A folder that is not a preset is a scenario file that cannot be read.
    Path("mine").mkdir()
    assert cli.main(["scenario", "mine"]) == 2
    assert "is a folder, not a scenario file" in capsys.readouterr().err


def test_ctrl_c_after_the_results_were_written_does_not_say_nothing_was_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def interrupted(summary: object) -> str:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "format_summary", interrupted)
    out = tmp_path / "out"
    assert cli.main(["run", "paper-fig7", "--out", str(out), "--max-iterations", "2"]) == 130
    err = capsys.readouterr().err
    assert "interrupted after the results were written whole" in err
    assert "nothing was written" not in err
    assert sorted(p.name for p in out.iterdir()) == sorted(cli.OUTPUT_FILES)


def test_run_plot_and_gif_on_a_map_scenario_file_draw_its_walls_and_cells(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    from PIL import Image

    from discoverage import plot

    maze = dc.Scenario.preset("explore-maze-1").replace(name="maze")
    text = maze.to_toml()
    assert 'map = "maze-1"' in text
    (tmp_path / "maze.toml").write_text(text)
    out = tmp_path / "maze"
    args = ["run", str(tmp_path / "maze.toml"), "--out", str(out), "--max-iterations", "2"]
    assert cli.main([*args, "--plot", "--gif"]) == 0
    assert "run.png, run.gif" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [*cli.OUTPUT_FILES, "run.png", "run.gif"]
    )
    with Image.open(out / "run.gif") as im:
        assert im.n_frames == 3  # iterations 0, 1, 2
        assert im.size == (480, 528)  # 6 x 6.6 inches at 80 dpi: the maze is square
    with Image.open(out / "run.png") as im:
        assert im.format == "PNG"
        rgb = np.asarray(im.convert("RGB")).reshape(-1, 3).astype(int)

    def share(colour: str) -> float:
        c = np.array([int(colour[k : k + 2], 16) for k in (1, 3, 5)])
        return float(np.mean(np.abs(rgb - c).sum(axis=1) < 12))

    assert share(plot.WORLD_COLOURS["wall"]) > 0.001  # the walls seen so far
    assert share(plot.WORLD_COLOURS["frontier"]) > 0.0005
    sim = dc.Simulation(maze)
    sim.run(max_steps=2)
    owners = sim.paths()["owners"][sim.states == 0]
    biggest = int(np.bincount(owners[owners >= 0]).argmax())
    tinted = plot.ROBOT_COLOURS[biggest]  # its cell over unknown space: grey under its colour
    c = np.array([int(tinted[k : k + 2], 16) for k in (1, 3, 5)])
    grey = np.array([0xC8] * 3)
    a = plot.CELL_ALPHA / 2
    assert float(np.mean(np.abs(rgb - (a * c + (1 - a) * grey)).sum(axis=1) < 12)) > 0.01
    assert cli.main([*args, "--plot"]) == 2  # refuses to overwrite run.png
    assert "run.png" in capsys.readouterr().err


def test_run_help_names_the_figure_options(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--plot" in text and "run.png" in text and "walls, unknown space" in text
    assert "map = ..." in text


# --- what a new user meets (issue 15) ---------------------------------------------------


@pytest.mark.parametrize("command", ["run", "sweep", "compare", "reproduce"])
def test_help_prints_percent_signs_as_percent_signs(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        cli.main([command, "--help"])
    text = capsys.readouterr().out
    assert "%%" not in text
    if command == "sweep":
        assert "90/95/98/100 % explored" in text


def test_run_summary_says_why_it_stopped_and_sets_the_first_20_rate_beside_the_paper(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], golden: dict[str, Any]
) -> None:
    g = golden["paper-fig7"]
    assert cli.main(["run", "paper-fig7", "--out", str(tmp_path / "a")]) == 0
    printed = capsys.readouterr().out
    assert f"complete after {g['iterations']} iterations" in printed
    # The rate the paper compares (iterations 1-20) beside the whole run's mean.
    assert f"{g['mean_newly_1_20']:.2f} cells/iteration over iterations 1-20" in printed
    assert "over the whole run (time-optimal 50.0)" in printed
    args = ["run", "paper-fig7", "--out", str(tmp_path / "b"), "--max-iterations", "20"]
    assert cli.main(args) == 0
    printed = capsys.readouterr().out
    assert "stopped at its iteration limit (max_iterations) after 20 iterations" in printed
    assert "max_iterations after" not in printed


def test_run_sets_any_key_with_set(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    fig7 = dc.Scenario.preset("paper-fig7")
    args = ["run", "paper-fig7", "--out", str(tmp_path), "--max-iterations", "3"]
    args += ["--set", "theta=0.6", "--set", "heading_mode=global", "--set", "grid_offset=[0.5,0]"]
    args += ["--set", "density.sigma=3", "--set", 'name="mine"']
    assert cli.main(args) == 0
    written = dc.Scenario.from_toml(tmp_path / "scenario.toml")
    density = dict(fig7.density, sigma=3.0)
    assert written == fig7.replace(
        theta=0.6,
        heading_mode="global",
        grid_offset=[0.5, 0.0],
        density=density,
        name="mine",
        max_iterations=3,
    )
    capsys.readouterr()
    for bad, message in [
        (["--set", "theta"], "--set: expected KEY=VALUE"),
        (["--set", "theta=0.6", "--set", "theta=0.7"], "--set theta: given twice"),
        (["--set", "max_iterations=4", "--max-iterations", "5"], "give max_iterations once"),
        (["--set", "thetaa=0.6"], "thetaa"),
        (["--set", "theta=-1"], "theta"),
    ]:
        assert cli.main(["run", "paper-fig7", "--out", str(tmp_path / "x"), *bad]) == 2, bad
        assert message in capsys.readouterr().err, bad
    assert not (tmp_path / "x").exists()


def test_run_reads_a_scenario_from_standard_input(tmp_path: Path) -> None:
    text = dc.Scenario.preset("paper-fig3").replace(max_iterations=4).to_toml()
    done = subprocess.run(
        [sys.executable, "-m", "discoverage.cli", "run", "-", "--out", str(tmp_path)],
        input=text,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert dc.Scenario.from_toml(tmp_path / "scenario.toml") == dc.Scenario.from_toml_str(text)
    assert json.loads((tmp_path / "summary.json").read_text())["iterations"] == 4
    bad = subprocess.run(
        [sys.executable, "-m", "discoverage.cli", "run", "-", "--out", str(tmp_path / "b")],
        input="theta = \n",
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2 and "line 1, column" in bad.stderr
    empty = subprocess.run(
        [sys.executable, "-m", "discoverage.cli", "run", "-", "--out", str(tmp_path / "c")],
        input="",
        capture_output=True,
        text=True,
        check=False,
    )
    assert empty.returncode == 2 and "standard input is empty" in empty.stderr
