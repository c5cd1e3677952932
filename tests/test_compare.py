"""`discoverage compare` and `discoverage.compare`: planners side by side on the same starts,
the per-run metrics (docs/compare.md), the summary statistics and the files written."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import discoverage as dc
from discoverage import comparison
from discoverage.cli import main
from discoverage.comparison import plan_runs, t975


def small_room() -> dc.Scenario:
    """A 12 x 8 m room of 0.4 m cells with a wall and a door, line of sight 2 m."""
    states = np.full((20, 30), dc.FREE, dtype=np.uint8)
    states[[0, -1], :] = dc.OBSTACLE
    states[:, [0, -1]] = dc.OBSTACLE
    states[:, 15] = dc.OBSTACLE
    states[8:11, 15] = dc.FREE
    return dc.Scenario(
        map={"states": states, "resolution": 0.4, "origin": [0.0, 0.0]},
        robots=[[1.0, 1.0]],
        vision_radius=2.0,
        speed=0.4,
        max_iterations=150,
        name="room",
    )


@pytest.fixture(scope="module")
def table() -> comparison.CompareResult:
    return dc.compare(
        maps=[small_room()],
        planners=["discoverage", "nearest-frontier", "utility", "lloyd"],
        robots=[2, 3],
        seeds=3,
        progress=False,
    )


def test_every_planner_starts_from_the_same_positions_for_a_seed() -> None:
    names = ["discoverage", "utility", "voronoi-frontier", "random-walk"]
    jobs = plan_runs([small_room()], names, [3], [7, 8])
    assert [j[0]["planner"] for j in jobs[:4]] == names
    assert [j[1].planner for j in jobs[:4]] == names
    first, second = jobs[:4], jobs[4:]
    for group in (first, second):
        starts = [j[1].robot_positions for j in group]
        for s in starts[1:]:
            np.testing.assert_array_equal(s, starts[0])
    assert not np.array_equal(first[0][1].robot_positions, second[0][1].robot_positions)
    assert all(j[1].record_overlap for j in jobs)


def test_the_table_has_one_row_per_run_in_plan_order(table: comparison.CompareResult) -> None:
    assert len(table.runs) == 4 * 2 * 3
    assert list(table.runs[0]) == list(comparison.RUN_COLUMNS)
    keys = [(r["robots"], r["seed"], r["planner"]) for r in table.runs]
    assert keys[:4] == [(2, 0, p) for p in ("discoverage", "nearest-frontier", "utility", "lloyd")]
    assert len(table.robots) == 3 * 4 * (2 + 3)


def test_run_metrics_agree_with_the_engines_own_figures(table: comparison.CompareResult) -> None:
    jobs = plan_runs(
        [small_room()], ["discoverage", "nearest-frontier", "utility", "lloyd"], [2, 3], 3
    )
    for (labels, scenario, _), row in zip(jobs[:6], table.runs[:6]):
        assert {k: row[k] for k in labels} == labels
        result = dc.Simulation(scenario).run()
        s = result.summary
        assert row["iterations"] == result.iterations
        assert row["end_reason"] == result.end_reason
        for level in (90, 95, 98, 100):
            assert row[f"t{level}"] == s[f"iterations_to_{level}"]
            assert row[f"t{level}_s"] == (
                None if s[f"iterations_to_{level}"] is None else float(row[f"t{level}"])
            )
        assert row["path_length_total"] == pytest.approx(sum(s["path_lengths"]), rel=1e-12)
        assert row["overlap"] == s["overlap"]
        assert s["overlap"] == pytest.approx(sum(s["seen_by_robot"]) / s["seen_cells"] - 1)
        assert row["unemployed_fraction"] == s["unemployed_fraction"]
        mine = [r for r in table.robots if {k: r[k] for k in labels} == labels]
        assert [r["path_length"] for r in mine] == s["path_lengths"]
        assert [r["cells_seen"] for r in mine] == s["seen_by_robot"]
        first = result.newly_explored_by_robot[1:].sum(axis=0)
        assert [r["cells_first_explored"] for r in mine] == first.tolist()
        cv = np.std(first, ddof=1) / np.mean(first)
        assert row["contribution_cv"] == pytest.approx(cv, rel=1e-12)


def test_no_planner_touches_a_wall_or_another_robot(table: comparison.CompareResult) -> None:
    assert {(r["wall_contacts"], r["robot_contacts"]) for r in table.runs} == {(0, 0)}


def test_the_table_is_the_same_every_time_but_for_decision_time(
    table: comparison.CompareResult,
) -> None:
    again = dc.compare(
        maps=[small_room()],
        planners=["discoverage", "nearest-frontier", "utility", "lloyd"],
        robots=[2, 3],
        seeds=3,
        progress=False,
        threads=1,
    )

    def strip(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{k: v for k, v in r.items() if not k.startswith("decision_ms")} for r in rows]

    assert strip(again.runs) == strip(table.runs)
    assert strip(again.summary) == strip(table.summary)
    assert all(r["decision_ms"] > 0 for r in table.runs)


def test_an_executor_gives_the_same_tables_as_the_batch_here(
    table: comparison.CompareResult,
) -> None:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        pooled = dc.compare(
            maps=[small_room()],
            planners=["discoverage", "nearest-frontier", "utility", "lloyd"],
            robots=[2, 3],
            seeds=3,
            progress=False,
            executor=pool,
            chunk_size=5,
        )

    def strip(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{k: v for k, v in r.items() if not k.startswith("decision_ms")} for r in rows]

    assert strip(pooled.runs) == strip(table.runs)
    assert pooled.robots == table.robots
    assert strip(pooled.summary) == strip(table.summary)
    for key, curves in table.curves.items():
        for a, b in zip(curves, pooled.curves[key]):
            assert a.tobytes() == b.tobytes()


def test_the_summary_gives_mean_sd_and_a_students_t_interval(
    table: comparison.CompareResult,
) -> None:
    g = table.summary[0]
    assert (g["map"], g["planner"], g["robots"], g["runs"]) == ("room", "discoverage", 2, 3)
    rows = [r for r in table.runs if (r["planner"], r["robots"]) == ("discoverage", 2)]
    v = np.array([r["path_length_total"] for r in rows])
    assert g["path_length_total_mean"] == pytest.approx(v.mean(), rel=1e-12)
    assert g["path_length_total_sd"] == pytest.approx(v.std(ddof=1), rel=1e-12)
    half = 4.303 * v.std(ddof=1) / math.sqrt(3)
    assert g["path_length_total_hi"] - g["path_length_total_lo"] == pytest.approx(2 * half)
    assert g["complete"] == sum(r["end_reason"] == "complete" for r in rows)


def test_t975_matches_students_t_within_a_thousandth() -> None:
    stats = pytest.importorskip("scipy.stats")
    for df in (1, 2, 5, 10, 29, 30, 31, 40, 60, 100, 1000):
        assert abs(t975(df) - stats.t.ppf(0.975, df)) < 1e-3, df


def test_lloyd_never_reaches_what_discoverage_explores(table: comparison.CompareResult) -> None:
    # Lloyd has no frontier term: its robots settle at their centroids and the run stalls
    # short of complete; DisCoverage completes the room. (What the table is for.)
    by = {(g["planner"], g["robots"]): g for g in table.summary}
    for n in (2, 3):
        assert by[("discoverage", n)]["explored_fraction_mean"] > 0.99
        assert (
            by[("lloyd", n)]["explored_fraction_mean"]
            < by[("discoverage", n)]["explored_fraction_mean"]
        )


class Stay:
    """A Python planner whose robots never move: its runs stall."""

    def plan(self, view: dc.View) -> np.ndarray:
        return view.positions


def test_a_python_planner_runs_through_the_same_harness_and_a_stalled_run_says_so() -> None:
    room = small_room().replace(stall_iterations=5)
    t = dc.compare(maps=[room], planners={"stay": Stay, "nf": "nearest-frontier"}, robots=[2],
                   seeds=1, progress=False)  # fmt: skip
    stay, nf = t.runs
    assert (stay["planner"], stay["end_reason"], stay["iterations"]) == ("stay", "stalled", 5)
    assert stay["path_length_total"] == 0.0
    assert stay["decision_ms"] is not None and stay["decision_ms"] >= 0
    assert nf["explored_fraction"] > stay["explored_fraction"]


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"maps": ["no-such-map"]}, "maps"),
        ({"planners": ["a-star"]}, "planners"),
        ({"planners": []}, "planners"),
        ({"robots": [0]}, "robots"),
        ({"seeds": 0}, "seeds"),
        ({"seeds": [-1]}, "seeds"),
        ({"time_step": 0.0}, "time_step"),
        ({"time_step": float("nan")}, "time_step"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"planners": {"x": 3}}, "planners.x"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs: dict[str, Any], name: str) -> None:
    args: dict[str, Any] = {"maps": [small_room()], "robots": [2], "seeds": 1, "progress": False}
    args.update(kwargs)
    with pytest.raises(dc.InputError, match=name.replace(".", r"\.")):
        dc.compare(**args)


def test_the_cli_writes_the_tables_and_a_report(tmp_path: Path) -> None:
    room = tmp_path / "room.toml"
    room.write_text(small_room().to_toml())
    out = tmp_path / "cmp"
    argv = ["compare", "--maps", f"{room},paper-fig7", "--planners", "discoverage,utility",
            "--robots", "2,3", "--seeds", "2", "--max-iterations", "60", "--out", str(out),
            "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    runs = list(csv.DictReader(io.StringIO((out / "runs.csv").read_text())))
    assert len(runs) == 2 * 2 * 2 * 2
    assert {r["map"] for r in runs} == {"room", "paper-fig7"}
    assert all(int(r["iterations"]) <= 60 for r in runs)
    summary = list(csv.DictReader(io.StringIO((out / "summary.csv").read_text())))
    assert len(summary) == 8 and {s["runs"] for s in summary} == {"2"}
    report = (out / "report.md").read_text()
    assert "discoverage compare --maps" in report
    assert "## Iterations to 90 % explored (T90)" in report
    assert "| utility |" in report
    assert (out / "coverage-room.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "![levels-paper-fig7.png](levels-paper-fig7.png)" in report
    # A second run does not overwrite without --force, and leaves the files as they were.
    before = (out / "runs.csv").read_bytes()
    assert main(argv) == 2
    assert (out / "runs.csv").read_bytes() == before


def test_the_cli_refuses_bad_lists(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["compare", "--robots", "two", "--out", str(tmp_path / "x")]) == 2
    assert "--robots" in capsys.readouterr().err
    assert main(["compare", "--maps", " , ", "--out", str(tmp_path / "x")]) == 2
    assert "--maps" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_cli_sends_the_runs_to_a_process_pool_with_the_same_table(tmp_path: Path) -> None:
    room = tmp_path / "room.toml"
    room.write_text(small_room().to_toml())
    common = ["compare", "--maps", str(room), "--planners", "discoverage,lloyd", "--robots",
              "2", "--seeds", "2", "--no-progress", "--no-figures"]  # fmt: skip
    assert main([*common, "--out", str(tmp_path / "here")]) == 0
    assert main([*common, "--executor", "process", "--workers", "2", "--chunk-size", "1",
                 "--out", str(tmp_path / "pool")]) == 0  # fmt: skip

    def table(folder: str) -> list[dict[str, str]]:
        rows = csv.DictReader(io.StringIO((tmp_path / folder / "runs.csv").read_text()))
        return [{k: v for k, v in r.items() if k != "decision_ms"} for r in rows]

    assert table("pool") == table("here")
    assert (tmp_path / "pool" / "runs.parquet").exists()


def test_the_report_links_one_viewer_page_per_run(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    t = dc.compare(maps=["paper-fig7"], planners=["discoverage", "lloyd"], robots=[2], seeds=1,
                   progress=False, viewers=True, out=out, figures=False)  # fmt: skip
    assert sorted(t.pages) == ["run-0000.html", "run-0001.html"]
    report = (out / "report.md").read_text()
    assert "| 1 | paper-fig7 | lloyd | 2 | 0 |" in report
    assert "[run-0001.html](run-0001.html)" in report
    page = (out / "run-0001.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and "paper-fig7: lloyd, 2 robots, seed 0" in page


def test_a_viewer_page_in_the_way_is_refused_before_any_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "cmp"
    out.mkdir()
    (out / "run-0001.html").write_text("an earlier page")
    common = ["compare", "--maps", "paper-fig7", "--planners", "discoverage,lloyd", "--robots",
              "2", "--seeds", "1", "--no-progress", "--no-figures", "--out", str(out)]  # fmt: skip
    assert main([*common, "--html"]) == 2
    err = capsys.readouterr().err
    assert "run-0001.html: exists" in err and "--force" in err
    assert sorted(p.name for p in out.iterdir()) == ["run-0001.html"]  # nothing ran or wrote
    # Without pages the same folder is fine.
    assert main(common) == 0
    assert (out / "run-0001.html").read_text() == "an earlier page"

    # From Python: refused before the first run (the progress callback never called).
    calls: list[tuple[int, int]] = []
    with pytest.raises(dc.DiscoverageIOError, match=r"run-0001\.html"):
        dc.compare(maps=["paper-fig7"], planners=["discoverage", "lloyd"], robots=[2], seeds=1,
                   progress=lambda k, n: calls.append((k, n)), viewers=True, out=out,
                   figures=False, force=False)  # fmt: skip
    assert calls == []


def test_output_names_lists_the_figures_and_pages_of_the_runs() -> None:
    jobs = plan_runs(["paper-fig7"], ["discoverage", "lloyd"], [2, 4], 1)
    names = comparison.output_names(jobs, viewers=True, figures=False)
    assert names[:4] == ["runs.csv", "robots.csv", "summary.csv", "report.md"]
    assert [n for n in names if n.startswith("run-")] == [f"run-{k:04d}.html" for k in range(4)]
    assert not any(n.endswith(".png") for n in names)
    pytest.importorskip("matplotlib")
    with_figures = comparison.output_names(jobs, figures=True)
    assert "coverage-paper-fig7.png" in with_figures and "levels-paper-fig7.png" in with_figures
