"""discoverage.sweep and `discoverage sweep`: expansion, parallel runs, the table, the CSV."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest
from conftest import GOLDEN

import discoverage as dc
from discoverage import cli
from discoverage.sweep import (
    ProgressBar,
    SweepResult,
    expand,
    metrics,
    parse_values,
    run_scenarios,
    run_sweep,
)


def test_expand_is_the_grid_with_the_first_name_slowest(fig7: dc.Scenario) -> None:
    plan = expand(fig7, {"theta": [0.5, 1.0], "heading_mode": ["local", "global"]})
    assert [row for row, _ in plan] == [
        {"run": 0, "theta": 0.5, "heading_mode": "local"},
        {"run": 1, "theta": 0.5, "heading_mode": "global"},
        {"run": 2, "theta": 1.0, "heading_mode": "local"},
        {"run": 3, "theta": 1.0, "heading_mode": "global"},
    ]
    assert [(s.theta, s.heading_mode) for _, s in plan] == [
        (0.5, "local"),
        (0.5, "global"),
        (1.0, "local"),
        (1.0, "global"),
    ]
    assert expand(fig7)[0][1] == fig7


def test_expand_seeds_and_starts(fig7: dc.Scenario) -> None:
    plan = expand(fig7, {"sigma": [1.5, 3.0]}, seeds=[7, 8], robots=3)
    assert [(r["sigma"], r["seed"]) for r, _ in plan] == [(1.5, 7), (1.5, 8), (3.0, 7), (3.0, 8)]
    assert plan[0][1] == fig7.replace(sigma=1.5).random_starts(3, 7)
    assert plan[2][1].robot_positions.tolist() == plan[0][1].robot_positions.tolist()
    assert plan[0][1].num_robots == 3
    starts = [[[1.0, 1.0], [3.0, 3.0]], [[5.0, 5.0]]]
    placed = expand(fig7, starts=starts)
    assert [r["start"] for r, _ in placed] == [0, 1]
    assert placed[1][1].robot_positions.tolist() == [[5.0, 5.0]]
    with pytest.raises(dc.InputError, match="seeds, starts"):
        expand(fig7, seeds=[1], starts=starts)
    with pytest.raises(dc.InputError, match="robots"):
        expand(fig7, robots=3)
    with pytest.raises(dc.InputError, match=r"params\.theta"):
        expand(fig7, {"theta": []})
    with pytest.raises(dc.InputError, match=r"params\.theta"):
        expand(fig7, {"theta": 0.5})  # type: ignore[dict-item]


def test_parse_values() -> None:
    assert parse_values("0.5:1.0:3") == [0.5, 0.75, 1.0]
    assert parse_values("1.5:3:6") == [1.5, 1.8, 2.1, 2.4, 2.7, 3.0]
    assert parse_values("4,8") == [4, 8]
    assert parse_values("local, global") == ["local", "global"]
    assert parse_values("true,False") == [True, False]
    assert parse_values("2:2:1") == [2.0]
    for bad in ("", "1:2", "a:b:3", "0:1:0", "1:2:3:4"):
        with pytest.raises(dc.InputError):
            parse_values(bad)


def test_sweep_is_the_same_on_one_and_two_threads(fig7: dc.Scenario) -> None:
    args = {"params": {"theta": [0.5, 0.75, 1.0]}, "seeds": [0, 1, 2], "progress": False}
    one = run_sweep(fig7, threads=1, **args)  # type: ignore[arg-type]
    two = run_sweep(fig7, threads=2, **args)  # type: ignore[arg-type]
    assert one.to_csv() == two.to_csv()
    assert len(one.rows) == 9
    for a, b in zip(one.results, two.results):
        assert np.array_equal(a.positions, b.positions)


def test_sweep_table_holds_each_runs_numbers(fig7: dc.Scenario, fig7_result: dc.RunResult) -> None:
    table = run_sweep(fig7, {"theta": [0.5, 1.0]}, progress=False)
    first = table.rows[0]
    assert first["run"] == 0 and first["theta"] == 0.5
    g = GOLDEN["paper-fig7"]
    assert first["iterations"] == g["iterations"]
    assert first["iterations_to_98"] == g["iterations_to_98"]
    assert first["mean_newly_explored_1_20"] == pytest.approx(g["mean_newly_1_20"])
    assert first == {"run": 0, "theta": 0.5, **metrics(fig7_result)}
    iterations = [r.iterations for r in table.results]
    s = table.stats("iterations")
    assert (s.mean, s.n, s.missing) == (np.mean(iterations), 2, 0)
    assert s.sd == pytest.approx(np.std(iterations, ddof=1))
    assert table.where(theta=1.0).rows == table.rows[1:]


def test_stats_leave_out_runs_without_a_value() -> None:
    rows = [{"x": 1.0}, {"x": None}, {"x": 3.0}]
    s = SweepResult(rows, []).stats("x")
    assert (s.mean, s.sd, s.n, s.missing, s.minimum, s.maximum) == (2.0, np.sqrt(2), 2, 1, 1, 3)
    assert str(s) == "2.00 ± 1.41 (n = 2, 1 without a value)"
    with pytest.raises(KeyError):
        SweepResult(rows, []).values("y")


def test_where_selects_rows_of_a_table_that_kept_no_runs() -> None:
    # A sweep that keeps no runs (the CLI's, keep_results=False) once raised IndexError.
    rows = [{"theta": 0.5, "x": 1}, {"theta": 0.6, "x": 2}, {"theta": 0.5, "x": 3}]
    picked = SweepResult(rows, []).where(theta=0.5)
    assert picked.rows == [rows[0], rows[2]] and picked.results == []


def test_random_starts_of_a_sweep_can_all_take_the_papers_heading(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], fig7: dc.Scenario
) -> None:
    plan = expand(fig7, seeds=[0, 1], start_heading=0.0)
    for (row, s), seed in zip(plan, [0, 1]):
        assert row["seed"] == seed and s.robot_headings.tolist() == [0.0] * 5
        drawn = fig7.random_starts(5, seed)
        np.testing.assert_array_equal(s.robot_positions, drawn.robot_positions)
    out = tmp_path / "starts.csv"
    args = ["sweep", "paper-fig7", "--seeds", "2", "--start-heading", "0", "--no-progress"]
    assert cli.main([*args, "--out", str(out)]) == 0
    rows = list(csv.DictReader(out.read_text().splitlines()))
    expected = dc.Simulation(fig7.random_starts(5, 1, heading=0.0)).run()
    assert int(rows[1]["iterations"]) == expected.iterations
    capsys.readouterr()
    bad = ["sweep", "paper-fig7", "--start-heading", "0", "--out", str(tmp_path / "x.csv")]
    assert cli.main(bad) == 2
    assert "--start-heading: only with --seeds" in capsys.readouterr().err
    with pytest.raises(dc.InputError, match="start_heading: only with seeds"):
        expand(fig7, start_heading=0.0)


def test_one_run_shows_its_value_without_a_spread() -> None:
    assert str(SweepResult([{"x": 64}], []).stats("x")) == "64.00 (n = 1)"
    assert str(SweepResult([{"x": 64}, {"x": None}], []).stats("x")) == (
        "64.00 (n = 1, 1 without a value)"
    )
    assert str(SweepResult([{"x": None}], []).stats("x")) == "no value (n = 0, 1 without a value)"


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--param", "theta=0.5", "--param", "theta=0.6"], "--param theta: given twice"),
        (
            ["--param", "heading_mode=local", "--heading-mode", "global"],
            "--param heading_mode, --heading-mode: give heading_mode once",
        ),
        (
            ["--param", "max_iterations=5,6", "--max-iterations", "7"],
            "--param max_iterations, --max-iterations",
        ),
    ],
)
def test_cli_sweep_refuses_a_parameter_given_twice(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    # Before: the last --param theta, or the --param over --heading-mode, won silently.
    out = tmp_path / "x.csv"
    assert cli.main(["sweep", "paper-fig7", *extra, "--out", str(out), "--no-progress"]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_csv_reads_back(fig7: dc.Scenario, tmp_path: Path) -> None:
    table = run_sweep(
        fig7.replace(max_iterations=10), {"heading_mode": ["local", "global"]}, progress=False
    )
    path = tmp_path / "t.csv"
    text = table.to_csv(path)
    assert path.read_text() == text
    rows = list(csv.DictReader(io.StringIO(text)))
    assert [r["heading_mode"] for r in rows] == ["local", "global"]
    assert rows[0]["end_reason"] == "max_iterations"
    assert rows[0]["iterations_to_100"] == ""  # never reached
    assert float(rows[0]["explored_fraction"]) == table.results[0].explored_fraction[-1]


def test_progress_bar_draws_on_a_terminal_only() -> None:
    out = io.StringIO()
    bar = ProgressBar("runs", stream=out, width=10, force=True)
    bar(1, 4)
    bar(4, 4)
    bar.close()
    text = out.getvalue()
    assert "\rruns [##--------] 1/4" in text  # round(2.5) = 2
    assert "\rruns [##########] 4/4" in text and text.endswith("\n")
    quiet = io.StringIO()  # a StringIO is no terminal
    bar = ProgressBar(stream=quiet)
    bar(1, 2)
    bar.close()
    assert quiet.getvalue() == ""


def test_progress_callback_sees_the_end(fig7: dc.Scenario) -> None:
    seen: list[tuple[int, int]] = []
    run_scenarios([fig7] * 4, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (4, 4)


def test_cli_sweep_writes_the_csv(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], fig7: dc.Scenario
) -> None:
    out = tmp_path / "sweep.csv"
    args = ["sweep", "paper-fig7", "--param", "theta=0.5:1.0:3", "--seeds", "2"]
    assert cli.main([*args, "--out", str(out), "--threads", "2"]) == 0
    printed = capsys.readouterr().out
    assert "6 runs" in printed
    # One line per value of theta, each over its two seeds.
    lines = [line for line in printed.splitlines() if line.startswith("theta=")]
    assert [line.split(":")[0] for line in lines] == ["theta=0.5", "theta=0.75", "theta=1.0"]
    assert all("iterations " in line and "(n = 2)" in line for line in lines)
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert [(float(r["theta"]), int(r["seed"])) for r in rows] == [
        (0.5, 0),
        (0.5, 1),
        (0.75, 0),
        (0.75, 1),
        (1.0, 0),
        (1.0, 1),
    ]
    expected = dc.Simulation(fig7.replace(theta=0.75).random_starts(5, 1)).run()
    assert int(rows[3]["iterations"]) == expected.iterations
    before = out.read_text()
    assert cli.main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{out}: exists; would overwrite it" in err  # the file, not its folder
    assert out.read_text() == before
    assert cli.main([*args, "--out", str(out), "--force", "--threads", "1"]) == 0
    assert out.read_text() == before  # same sweep, other thread count, same table
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--param", "theta"], "NAME=VALUES"),
        (["--param", "theta=a:b:2"], "--param theta"),
        (["--param", "nonsense=1,2"], "nonsense"),
        (["--seeds", "5:2"], "--seeds"),
        (["--robots", "3"], "--robots"),
        (["--param", "theta=0,1"], "theta"),
    ],
)
def test_cli_sweep_bad_input_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    out = tmp_path / "x.csv"
    assert cli.main(["sweep", "paper-fig7", *extra, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
