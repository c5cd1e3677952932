"""`discoverage-bench`: every section runs on tiny cases and gives a well-formed report.

Timings are never asserted (they are measurements, and the machine may be busy); what is
checked is the shape of the report and the bookkeeping around the timings (fractions,
frontier held fixed, identical batch results). The report holds measurements only; the
targets they are held against are in benches/RESULTS.md.
"""

from __future__ import annotations

import dataclasses
import json
import math
import statistics
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import discoverage as dc
from discoverage import bench

TINY = bench.Settings(
    fig7_engine_runs=2,
    fig7_reference_runs=1,
    scaling_grids=(40, 64),
    scaling_robots=(3, 20),
    explored_fraction=0.2,
    scaling_rounds=2,
    scaling_chunk=1,
    warmup_iterations=1,
    fixed_grids=(96, 128),
    fixed_robots=3,
    fixed_blob_cells=4,
    fixed_rounds=2,
    fixed_chunk=1,
    partition_counts=(20, 200),
    partition_repeats=1,
    scipy_repeats=1,
    scipy_max=200,
    batch_runs=2,
    batch_repeats=1,
    memory_grids=(64, 96),
    walls_grid=64,
    walls_fraction=0.3,
    walls_robots=4,
    walls_iterations=1,
    walls_campus_robots=0,
    controller_grid=64,
    controller_geodesic_grid=100,
    controller_robots=3,
    controller_repeats=2,
    controller_geodesic_repeats=1,
    planners_grid=64,
    planners_robots=5,
    planners_iterations=2,
    sweep_runs=20,
    sweep_repeats=1,
    env_grids=(32, 40),
    env_grid=32,
    env_team_sizes=(2,),
    env_steps=5,
    env_budget_ms=20,
    env_repeats=1,
    viewer_grid=64,
    viewer_robots=4,
    viewer_loads=1,
    viewer_frames=3,
)


@pytest.fixture(scope="module")
def tiny_report() -> dict[str, Any]:
    return bench.make_report(TINY, bench.SECTIONS, ["discoverage-bench", "--test"])


def test_median_time_calls_once_more_than_repeats() -> None:
    calls = []
    median, times = bench.median_time(lambda: calls.append(1), 3)
    assert len(calls) == 4 and len(times) == 3
    assert median == sorted(times)[1]


def test_scaling_case_reaches_the_fraction_and_times_every_phase() -> None:
    case = bench.scaling_case(64, 3, 0.2, iterations=3, warmup=1, seed=2)
    assert "skipped" not in case
    assert 0.2 <= case["explored_fraction"] < 0.25
    assert case["frontier_cells"] > 0 and case["fallback_robots_max"] == 0
    assert case["iterations"] == 3
    for name in (*bench.PHASES, "total"):
        raw = case["raw_s"][name]
        assert len(raw) == 3 and all(math.isfinite(x) and x >= 0.0 for x in raw)
        assert case[f"{name}_s"] == statistics.median(raw)
    # Each iteration's total holds its phases (they are laps of one clock inside it).
    for k in range(3):
        phases = sum(case["raw_s"][name][k] for name in bench.PHASES)
        assert case["raw_s"]["total"][k] >= phases * (1 - 1e-9)


def test_scaling_case_too_dense_for_the_fraction_is_skipped() -> None:
    case = bench.scaling_case(40, 20, 0.2, iterations=2)
    assert "first sensing already explores" in case["skipped"]
    assert "total_s" not in case


def test_fixed_frontier_has_the_same_frontier_on_every_grid() -> None:
    fixed = bench.bench_fixed_frontier((96, 128, 160), 3, 4, rounds=2, chunk=2, seed=3)
    cases = fixed["cases"]
    assert [c["grid"] for c in cases] == [96, 128, 160]
    assert len({c["frontier_cells_start"] for c in cases}) == 1
    assert all(c["build_s"] > 0 for c in cases)
    assert len({(c["frontier_cells_min"], c["frontier_cells_max"]) for c in cases}) == 1
    assert all(c["iterations"] == 4 for c in cases)
    assert fixed["growth"] == pytest.approx(cases[-1]["total_s"] / cases[0]["total_s"])


def test_partition_bench_without_scipy_comparison() -> None:
    part = bench.bench_partition((30,), repeats=2, scipy_repeats=1, scipy_max=0)
    (case,) = part["cases"]
    assert case["robots"] == 30 and len(case["rust_times_s"]) == 2
    assert "scipy_bounded_median_s" not in case
    assert part["brute_force"]["max_vertex_difference_m"] < 1e-9


def test_scipy_bounded_cells_are_the_engines_cells() -> None:
    pytest.importorskip("scipy")
    rng = np.random.default_rng(4)
    points = rng.uniform(0.0, 50.0, (150, 2))
    ours = dc.partition([[0, 0], [50, 0], [50, 50], [0, 50]], points)
    theirs = bench._scipy_bounded_cells(points, 50.0)
    assert len(theirs) == 150
    np.testing.assert_allclose(bench._areas(theirs), bench._areas(ours), atol=1e-8)
    assert bench._areas(theirs).sum() == pytest.approx(2500.0)


def test_batch_gives_the_same_runs_on_every_thread_count() -> None:
    batch = bench.bench_batch(3, 1, seed=5)
    assert batch["same_results"]
    assert set(batch["median_s"]) >= {"1", "2"}
    times = batch["times_s"]
    assert batch["speedup_2_threads"] == bench.paired_speedup(times["1"], times["2"])
    assert batch["median_s"]["1"] == statistics.median(times["1"])


def test_controller_bench_decides_on_convex_and_geodesic_cells_and_times_each_phase() -> None:
    result = bench.bench_controller(80, 100, robots=4, repeats=3, geodesic_repeats=2, seed=2)
    cases = result["cases"]
    assert [c["case"] for c in cases] == ["convex", "geodesic freespace", "geodesic known-free"]
    assert [c["cell_model"] for c in cases] == ["convex", "geodesic", "geodesic"]
    assert [c["paths"] for c in cases] == ["freespace", "freespace", "known-free"]
    assert [c["grid"] for c in cases] == [[80, 80], [100, 100], [100, 100]]
    for c, repeats in zip(cases, (3, 2, 2)):
        assert c["robots"] == 4 and c["frontier_cells"] > 0
        assert 0.45 <= c["known_fraction"] <= 0.55
        assert len(c["times_s"]) == repeats
        assert c["median_s"] == statistics.median(c["times_s"])
        for p in bench.CONTROLLER_PHASES:
            raw = c["phase_times_s"][p]
            assert len(raw) == repeats and all(math.isfinite(x) and x >= 0.0 for x in raw)
            assert c["phases_s"][p] == statistics.median(raw)
        # The phases are laps inside one decision: together no longer than it.
        for k in range(repeats):
            inside = sum(c["phase_times_s"][p][k] for p in bench.CONTROLLER_PHASES)
            assert inside <= c["times_s"][k] * (1 + 1e-9)
    # Known-free paths leave the unknown half out of the labelling; the frontier is the
    # grid's, the same for both.
    assert cases[1]["frontier_cells"] == cases[2]["frontier_cells"]


def test_quick_settings_keep_the_controller_section_on_smaller_geodesic_grids() -> None:
    quick, full = bench.Settings.quick(), bench.Settings.full()
    assert "controller" in bench.SECTIONS
    assert quick.controller_grid == full.controller_grid == 2000
    assert quick.controller_geodesic_grid < full.controller_geodesic_grid == 2000


def test_paired_speedup_cancels_a_drift_that_the_ratio_of_medians_keeps() -> None:
    # Each two-thread batch takes half the one-thread batch just before it, but the
    # machine slows down 3x in the middle of the third repeat.
    one = [1.0, 1.0, 1.0, 3.0, 3.0]
    two = [0.5, 0.5, 1.5, 1.5, 1.5]
    assert bench.paired_speedup(one, two) == 2.0
    assert statistics.median(one) / statistics.median(two) == pytest.approx(2.0 / 3.0)
    assert bench.paired_speedup([2.0, 4.0, 9.0], [1.0, 1.0, 1.0]) == 4.0
    with pytest.raises(ValueError, match="equally long"):
        bench.paired_speedup([1.0], [1.0, 2.0])


def test_memory_probe_reports_peak_rss() -> None:
    probe = bench.memory_probe(48, robots=2, steps=1)
    assert probe["cells"] == 48 * 48
    assert probe["peak_rss_bytes"] >= probe["rss_before_bytes"] > 0


def test_every_section_gives_json_and_a_table(tiny_report: dict[str, Any]) -> None:
    text = json.dumps(tiny_report)
    again = json.loads(text)
    assert again["command"] == ["discoverage-bench", "--test"]
    assert again["machine"]["nproc"] >= 1
    assert set(again["results"]) >= set(bench.SECTIONS)
    assert "targets" not in again  # measurements only: the targets are in benches/RESULTS.md
    assert json.loads(json.dumps(dataclasses.asdict(TINY))) == again["settings"]
    table = bench.render(tiny_report)
    for heading in (
        "paper-fig7",
        "one iteration by phase",
        "frontier held fixed",
        "Voronoi partition",
        "batch of",
        "peak memory",
        "walls: line of sight",
        "Controller.decide",
        "planners: one decision",
        "env: discoverage.env ParallelEnv.step",
        "viewer: a run of N=4 on 64^2",
    ):
        assert heading in table
    assert "target" not in table and "NOT MET" not in table
    assert "skipped N=20 on 40^2" in table
    mem = again["results"]["memory"]
    assert [p["grid"] for p in mem["probes"]] == [64, 96]
    assert math.isfinite(mem["bytes_per_cell"])


def test_main_writes_json_and_prints_the_table(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "sub" / "bench.json"
    assert bench.main(["--quick", "--only", "fig7", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    report = json.loads(out.read_text(encoding="utf-8"))
    assert report["command"] == [
        "discoverage-bench",
        "--quick",
        "--only",
        "fig7",
        "--out",
        str(out),
    ]
    fig7 = report["results"]["fig7"]
    assert fig7["same_iterations"] and fig7["speedup"] > 0
    assert "paper-fig7 to completion" in printed and "speedup" in printed
    assert "one iteration by phase" not in printed  # only the section asked for
    assert "target" not in printed and "verdict" not in printed


def test_main_rejects_an_unknown_section() -> None:
    with pytest.raises(SystemExit) as exit_info:
        bench.main(["--only", "nothing"])
    assert exit_info.value.code == 2


def test_main_refuses_an_out_it_cannot_write_before_measuring(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a_file = tmp_path / "taken"
    a_file.write_text("x", encoding="utf-8")
    for out, reason in [(tmp_path, "is a directory"), (a_file / "b.json", "is not a folder")]:
        with pytest.raises(SystemExit) as exit_info:
            bench.main(["--quick", "--only", "fig7", "--out", str(out)])
        assert exit_info.value.code == 2
        captured = capsys.readouterr()
        assert "--out" in captured.err and reason in captured.err
        assert captured.out == ""  # nothing was measured
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]


def test_main_reports_a_failed_write_in_one_line_and_leaves_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def disk_full(out: Path, files: Any, force: bool) -> None:
        raise dc.DiscoverageIOError(f"{out}: cannot write the results: No space left")

    monkeypatch.setattr(bench, "write_outputs", disk_full)
    out = tmp_path / "bench.json"
    assert bench.main(["--quick", "--only", "fig7", "--out", str(out)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith("discoverage-bench: error: ") and "No space left" in err[-1]
    assert not any("Traceback" in line for line in err)
    assert not out.exists()


def test_walls_office_case_reaches_the_fraction_with_both_path_spaces(
    tiny_report: dict[str, Any],
) -> None:
    office = tiny_report["results"]["walls"]["office"]
    assert [c["paths"] for c in office] == ["freespace", "known-free"]
    for c in office:
        assert c["cells"] == 64 * 64 and 0 < c["ground_cells"] < c["cells"]
        # A disc reveal of a few robots on a small map overshoots by a few percent.
        assert 0.3 <= c["explored_fraction"] < 0.45 and c["frontier_cells"] > 0
        assert c["iterations"] == 1 and c["total_s"] >= c["partition_s"] > 0.0
        assert math.isfinite(c["paths_s"]) and c["paths_s"] > 0.0
    assert "campus" not in tiny_report["results"]["walls"]


def test_walls_campus_case_profiles_the_campus_preset() -> None:
    c = bench.walls_campus_case(12, 1, 2)
    assert c["robots"] == 12 and c["grid_shape"] == list(
        dc.Scenario.preset("explore-campus").grid_shape
    )
    assert c["iterations"] == 2 and 0.0 < c["explored_fraction"] < 0.05
    assert c["total_s"] > 0.0


def test_json_has_null_where_a_number_is_not_finite() -> None:
    ready = bench._json_ready({"a": [1.0, float("nan")], "b": (float("inf"), 2), "c": "x"})
    assert ready == {"a": [1.0, None], "b": [None, 2], "c": "x"}
    json.dumps(ready, allow_nan=False)


def test_run_signatures_tell_apart_runs_that_differ_anywhere() -> None:
    base = dc.Scenario.preset("paper-fig7").replace(max_iterations=6)
    one, other = base.random_starts(5, 1, min_separation=1.0), base.random_starts(5, 2)
    a = bench.run_signatures(dc.run_batch([one, other], threads=1))
    b = bench.run_signatures(dc.run_batch([one, other], threads=2))
    swapped = bench.run_signatures(dc.run_batch([other, one], threads=1))
    assert a == b
    assert a != swapped
    # Same iteration count, different positions: still told apart.
    assert a[0][0] == swapped[0][0] and a[0][1] != swapped[0][1]


def test_planners_section_times_every_planner_against_discoverage(
    tiny_report: dict[str, Any],
) -> None:
    pl = tiny_report["results"]["planners"]
    assert (pl["grid"], pl["robots"]) == (64, 5)
    assert "obstacle-free" in pl["map"]
    assert pl["explored_fraction"] >= 0.2
    assert tuple(pl["planners"]) == bench.PLANNERS
    assert set(bench.PLANNERS) == {
        "discoverage",
        "nearest-frontier",
        "utility",
        "voronoi-frontier",
        "lloyd",
        "random-walk",
    }
    base = pl["planners"]["discoverage"]["raw_s"]
    assert pl["rounds"] == 2
    for name, e in pl["planners"].items():
        assert len(e["raw_s"]) == 2, name
        assert e["decide_s"] == statistics.median(e["raw_s"]), name
        # Paired within each round (the planners of a round share the machine's state).
        ratios = [t / b for t, b in zip(e["raw_s"], base)]
        assert e["ratio"] == statistics.median(ratios), name
        assert e["frontier_cells"] > 0, name
    assert pl["planners"]["discoverage"]["ratio"] == 1.0
