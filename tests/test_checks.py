"""discoverage.checks: one definition of each domain the Python layer checks itself, and
every module that takes such a value uses it."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest

import discoverage as dc
from discoverage import bench, checks, cli, reproduce
from discoverage.sweep import expand, run_scenarios


def test_counts_limits_seeds_and_threads_accept_their_domain() -> None:
    assert checks.positive_int(1, "robots") == 1
    assert checks.positive_int(np.int64(7), "robots") == 7
    assert type(checks.positive_int(np.int64(7), "robots")) is int
    assert checks.nonnegative_int(0, "max_iterations") == 0
    assert checks.seed(0) == 0 and checks.seed(2**64 - 1) == 2**64 - 1
    assert checks.threads(None) is None and checks.threads(2) == 2


@pytest.mark.parametrize(
    ("check", "value", "reason"),
    [
        (checks.positive_int, 0, "must be at least 1, got 0"),
        (checks.positive_int, -3, "must be at least 1, got -3"),
        (checks.positive_int, 2.0, "must be a whole number, got 2.0"),
        (checks.positive_int, True, "must be a whole number, got True"),
        (checks.positive_int, "4", "must be a whole number, got '4'"),
        (checks.nonnegative_int, -1, "must be at least 0, got -1"),
        (checks.seed, -5, "must be a whole number from 0 to 2**64 - 1, got -5"),
        (
            checks.seed,
            2**64,
            "must be a whole number from 0 to 2**64 - 1, got 18446744073709551616",
        ),
        (checks.threads, 0, "must be at least 1, got 0"),
    ],
)
def test_a_value_outside_its_domain_raises_a_parameter_error_naming_it(
    check: object, value: object, reason: str
) -> None:
    assert callable(check)
    with pytest.raises(dc.ParameterError) as e:
        check(value, "count")
    assert str(e.value) == f"count: {reason}"
    assert e.value.parameter == "count"
    assert isinstance(e.value, ValueError)


def test_seed_range_reads_a_count_an_interval_or_a_list() -> None:
    assert checks.seed_range("3") == [0, 1, 2]
    assert checks.seed_range(" 2:5 ") == [2, 3, 4]
    assert checks.seed_range("9,1,") == [9, 1]
    for bad, reason in [
        ("5:2", "not an interval"),
        ("-1:2", "not an interval"),
        ("1,-2", "from 0 to 2**64 - 1"),
        (f"0,{2**64}", "from 0 to 2**64 - 1"),
        ("0", "at least 1"),
        ("x", "not N, A:B or a comma list"),
        ("1:y", "not N, A:B or a comma list"),
    ]:
        with pytest.raises(dc.ParameterError) as e:
            checks.seed_range(bad, "--seeds")
        assert e.value.parameter == "--seeds" and str(e.value).startswith("--seeds: ")
        assert reason in str(e.value)


def test_argparse_types_give_the_domains_reason(capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser(prog="p")
    parser.add_argument("--threads", type=checks.POSITIVE.argument)
    assert parser.parse_args(["--threads", "3"]).threads == 3
    for text, reason in [
        ("0", "must be at least 1, got 0"),
        ("x", "must be a whole number, got 'x'"),
    ]:
        with pytest.raises(SystemExit) as e:
            parser.parse_args(["--threads", text])
        assert e.value.code == 2
        assert f"argument --threads: {reason}" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["sweep", "paper-fig7", "--threads", "0", "--out", "x.csv"], "--threads: must be at"),
        (["sweep", "paper-fig7", "--robots", "0", "--out", "x.csv"], "--robots: must be at"),
        (["sweep", "paper-fig7", "--seeds", "0", "--out", "x.csv"], "--seeds: must be at"),
        (["reproduce", "--threads", "-2", "--out", "x"], "--threads: must be at least 1"),
        (["run", "paper-fig7", "--fps", "0", "--out", "x"], "--fps: must be at least 1"),
        (["run", "paper-fig7", "--max-iterations", "-1", "--out", "x"], "--max-iterations"),
    ],
)
def test_cli_options_exit_2_with_the_domains_reason(
    args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [str(tmp_path / a) if a in ("x", "x.csv") else a for a in args]
    try:
        code = cli.main(args)
    except SystemExit as e:  # argparse rejects the value
        code = int(e.code or 0)
    assert code == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_sweeps_check_robots_seeds_and_threads_before_running(fig7: dc.Scenario) -> None:
    with pytest.raises(dc.ParameterError) as e:
        expand(fig7, seeds=[0, 1], robots=0)
    assert e.value.parameter == "robots"
    with pytest.raises(dc.ParameterError) as e:
        expand(fig7, seeds=[0, -1])
    assert e.value.parameter == "seeds"
    with pytest.raises(dc.ParameterError) as e:
        expand(fig7, seeds=[0], robots=2.5)  # type: ignore[arg-type]
    assert e.value.parameter == "robots"
    with pytest.raises(dc.ParameterError, match="threads: must be at least 1") as e:
        run_scenarios([fig7], threads=0)
    assert e.value.parameter == "threads"


def test_reproduce_checks_threads_before_running(tmp_path: Path) -> None:
    with pytest.raises(dc.ParameterError) as e:
        reproduce.reproduce(tmp_path / "out", quick=True, threads=0, progress=False)
    assert e.value.parameter == "threads"
    assert not (tmp_path / "out").exists()
    with pytest.raises(dc.ParameterError) as e:
        reproduce.Settings(sweep_points=0)
    assert e.value.parameter == "sweep_points"


def test_bench_settings_check_every_size() -> None:
    for change, name in [
        ({"batch_runs": 0}, "batch_runs"),
        ({"scaling_grids": (256, 0)}, "scaling_grids"),
        ({"scaling_grids": ()}, "scaling_grids"),
        ({"warmup_iterations": -1}, "warmup_iterations"),
        ({"seed": -1}, "seed"),
        ({"explored_fraction": 1.0}, "explored_fraction"),
    ]:
        with pytest.raises(dc.ParameterError) as e:
            bench.Settings(**change)  # type: ignore[arg-type]
        assert e.value.parameter == name
    assert bench.Settings(warmup_iterations=0, scipy_max=0).scipy_max == 0
    with pytest.raises(SystemExit) as exit_info:
        bench.main(["--memory-probe", "0"])
    assert exit_info.value.code == 2
    with pytest.raises(dc.InputError, match="equally long"):
        bench.paired_speedup([1.0], [1.0, 2.0])
