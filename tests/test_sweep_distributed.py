"""discoverage.distributed: chunked sweeps on a process pool and a Dask cluster (real worker
processes on 127.0.0.1), the chunk files, resume after a killed worker, a killed driver and
Ctrl-C, and the errors for an unreachable scheduler and unfit workers."""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import functools
import json
import multiprocessing
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import dask.base
import distributed
import pyarrow.parquet as pq
import pytest
import sweep_helpers

import discoverage as dc
from discoverage import cli
from discoverage.distributed import (
    ExecutorError,
    dask_executor,
    default_chunk_size,
    probe_workers,
    read_table,
    run_chunked,
    run_seed,
)
from discoverage.sweep import metrics, run_sweep

SPAWN = multiprocessing.get_context("spawn")
SWEEP: dict[str, Any] = {"params": {"theta": [0.5, 1.0]}, "seeds": range(30)}


@pytest.fixture(scope="module")
def cluster() -> Iterator[distributed.Client]:
    """Two worker processes of one thread each, on the loopback address."""
    with (
        distributed.LocalCluster(
            host="127.0.0.1",
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address="127.0.0.1:0",
        ) as c,
        distributed.Client(c) as client,
    ):
        yield client


@pytest.fixture(scope="module")
def pool() -> Iterator[cf.ProcessPoolExecutor]:
    with cf.ProcessPoolExecutor(2, mp_context=SPAWN) as p:
        yield p


def _tables(folder: Path) -> tuple[bytes, bytes]:
    return (folder / "table.csv").read_bytes(), (folder / "table.parquet").read_bytes()


def test_local_batch_process_pool_and_two_worker_cluster_give_byte_identical_tables(
    fig7: dc.Scenario,
    tmp_path: Path,
    pool: cf.ProcessPoolExecutor,
    cluster: distributed.Client,
) -> None:
    local = run_sweep(fig7, **SWEEP, out=tmp_path / "local", progress=False)
    runs = [
        run_sweep(fig7, **SWEEP, out=tmp_path / "pool", executor=pool, chunk_size=7),
        run_sweep(
            fig7, **SWEEP, out=tmp_path / "dask", executor=cluster.get_executor(), chunk_size=4
        ),
    ]
    assert len(local.rows) == 60
    reference = _tables(tmp_path / "local")
    for name in ("pool", "dask"):
        assert _tables(tmp_path / name) == reference, name
    for table in runs:
        assert table.to_csv() == local.to_csv()
    in_memory = run_sweep(fig7, **SWEEP, progress=False)  # one batch, no files
    assert in_memory.to_csv().encode() == reference[0]
    assert len(in_memory.results) == 60 and runs[0].results == []  # kept only when asked
    assert [(r["theta"], r["seed"]) for r in local.rows[28:32]] == [
        (0.5, 28),
        (0.5, 29),
        (1.0, 0),
        (1.0, 1),
    ]
    expected = dc.Simulation(fig7.replace(theta=1.0).random_starts(5, 1)).run()
    assert local.rows[31]["iterations"] == expected.iterations


def test_chunk_files_and_the_definition_beside_them(fig7: dc.Scenario, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    table = run_sweep(fig7, **SWEEP, out=out, chunk_size=16, progress=False)
    spec = json.loads((out / "sweep.json").read_text())
    assert (spec["runs"], spec["chunk_size"], spec["chunks"]) == (60, 16, 4)
    assert spec["discoverage"] == dc.__version__
    assert spec["definition"]["params"] == {"theta": [0.5, 1.0]}
    assert spec["definition"]["seeds"] == list(range(30))
    assert dc.Scenario.from_dict(spec["definition"]["base"]) == fig7
    files = sorted(p.name for p in (out / "chunks").iterdir())
    assert files == [f"chunk-{k:06d}.parquet" for k in range(4)]
    last = pq.read_table(out / "chunks" / files[-1])
    assert last.column("run").to_pylist() == list(range(48, 60))
    assert last.schema.metadata[b"digest"].decode() == spec["digest"]
    assert "theta" not in last.column_names  # chunks hold the records; the labels join later
    assert last.column("iterations").to_pylist() == [r["iterations"] for r in table.rows[48:]]
    assert read_table(out) == table.rows
    assert not [p for p in out.rglob(".discoverage-staging-*")]


def test_resume_runs_only_the_missing_chunks_and_gives_the_same_table(
    fig7: dc.Scenario, tmp_path: Path, pool: cf.ProcessPoolExecutor
) -> None:
    out = tmp_path / "sweep"
    run_sweep(fig7, **SWEEP, out=out, chunk_size=10, progress=False)
    before = _tables(out)
    kept = {p.name: p.stat().st_ino for p in (out / "chunks").iterdir()}
    for k in (1, 4):
        (out / "chunks" / f"chunk-{k:06d}.parquet").unlink()
    (out / "table.csv").unlink()
    seen: list[tuple[int, int]] = []
    run_sweep(
        fig7,
        **SWEEP,
        out=out,
        resume=True,
        executor=pool,
        progress=lambda d, t: seen.append((d, t)),
    )
    assert seen[0] == (40, 60) and seen[-1] == (60, 60)  # 4 chunks read, 2 run
    assert _tables(out) == before
    after = {p.name: p.stat().st_ino for p in (out / "chunks").iterdir()}
    untouched = [n for n in kept if n not in ("chunk-000001.parquet", "chunk-000004.parquet")]
    assert all(after[n] == kept[n] for n in untouched) and len(after) == 6
    # Resuming a finished sweep runs nothing and writes the same table.
    seen.clear()
    run_sweep(fig7, **SWEEP, out=out, resume=True, progress=lambda d, t: seen.append((d, t)))
    assert seen == [(60, 60)] and _tables(out) == before


def test_a_folder_of_another_sweep_is_refused(fig7: dc.Scenario, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    run_sweep(fig7, **SWEEP, out=out, chunk_size=20, progress=False)
    with pytest.raises(dc.DiscoverageIOError, match="holds a sweep already"):
        run_sweep(fig7, **SWEEP, out=out, progress=False)
    with pytest.raises(dc.InputError, match="its runs is 60, this sweep's 62"):
        run_sweep(fig7, SWEEP["params"], seeds=range(31), out=out, resume=True, progress=False)
    with pytest.raises(dc.InputError, match="its digest"):
        run_sweep(fig7.replace(sigma=1.5), **SWEEP, out=out, resume=True, progress=False)
    with pytest.raises(dc.InputError, match=r"chunk_size: the sweep in .* has chunks of 20"):
        run_sweep(fig7, **SWEEP, out=out, resume=True, chunk_size=5, progress=False)
    fresh = run_sweep(fig7, {"theta": [0.5]}, seeds=range(3), out=out, force=True, progress=False)
    assert len(list((out / "chunks").iterdir())) == 1 and len(fresh.rows) == 3
    assert read_table(out) == fresh.rows


def test_a_killed_pool_worker_loses_only_its_chunks_and_resume_completes_the_table(
    fig7: dc.Scenario, tmp_path: Path
) -> None:
    tasks = [(row["run"], s) for row, s in _plan(fig7)]
    reference = run_chunked(tasks, metrics, chunk_size=10, out=tmp_path / "ref", progress=False)
    out = tmp_path / "sweep"
    marker = tmp_path / "killed"
    # A worker dies in its third chunk (its 25th run), after a chunk or two were saved.
    kill = functools.partial(sweep_helpers.kill_once, str(marker), 25)
    with cf.ProcessPoolExecutor(2, mp_context=SPAWN) as p:
        with pytest.raises(ExecutorError, match=r"a worker died .* a resume runs the rest"):
            run_chunked(tasks, kill, executor=p, chunk_size=10, out=out, progress=False)
    assert marker.exists()
    saved = sorted(p.name for p in (out / "chunks").iterdir())
    assert len(saved) < 6
    with cf.ProcessPoolExecutor(2, mp_context=SPAWN) as p:
        done = run_chunked(tasks, metrics, executor=p, out=out, resume=True, progress=False)
    assert done.resumed == len(saved) and done.chunks == 6
    assert done.rows == reference.rows
    for k in range(6):
        name = f"chunk-{k:06d}.parquet"
        assert (out / "chunks" / name).read_bytes() == (tmp_path / "ref/chunks" / name).read_bytes()


def test_a_killed_dask_worker_is_replaced_and_its_chunk_rerun(
    fig7: dc.Scenario, tmp_path: Path, cluster: distributed.Client
) -> None:
    tasks = [(row["run"], s) for row, s in _plan(fig7)]
    reference = run_chunked(tasks, metrics, progress=False)
    marker = tmp_path / "killed"
    kill = functools.partial(sweep_helpers.kill_once, str(marker), 15)
    done = run_chunked(
        tasks, kill, executor=cluster.get_executor(), chunk_size=10, out=tmp_path / "s"
    )
    assert marker.exists()  # a worker died, and Dask ran its chunk on another
    assert done.rows == reference.rows
    cluster.wait_for_workers(2, timeout=30)


def _cli(out: Path, *extra: str) -> subprocess.Popen[bytes]:
    args = ["sweep", "paper-fig7", "--seeds", "2400", "--out-dir", str(out), "--no-progress"]
    code = "import sys; from discoverage.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.Popen(
        [sys.executable, "-c", code, *args, "--chunk-size", "60", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )


def _wait_for_chunks(out: Path, count: int, proc: subprocess.Popen[bytes]) -> None:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "chunks").is_dir() and len(list((out / "chunks").glob("*.parquet"))) >= count:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    raise AssertionError("no chunk files appeared")


@pytest.fixture(scope="module")
def cli_reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[bytes, bytes]:
    out = tmp_path_factory.mktemp("reference") / "sweep"
    assert cli.main(["sweep", "paper-fig7", "--seeds", "2400", "--out-dir", str(out),
                     "--chunk-size", "60", "--no-progress"]) == 0  # fmt: skip
    return _tables(out)


@pytest.mark.parametrize(
    ("how", "executor"),
    [
        (signal.SIGKILL, []),
        (signal.SIGINT, []),
        (signal.SIGINT, ["--executor", "dask", "--workers", "2"]),
    ],
    ids=["sigkill", "ctrl-c", "ctrl-c-dask"],
)
def test_a_killed_or_interrupted_driver_resumes_to_the_same_table(
    tmp_path: Path, cli_reference: tuple[bytes, bytes], how: signal.Signals, executor: list[str]
) -> None:
    out = tmp_path / "sweep"
    proc = _cli(out, *executor)
    _wait_for_chunks(out, 3, proc)
    proc.send_signal(how)
    stdout, stderr = proc.communicate(timeout=60)
    if how == signal.SIGINT:
        assert proc.returncode == 130, stderr
        assert b"--resume" in stderr
    else:
        assert proc.returncode == -signal.SIGKILL
    saved = len(list((out / "chunks").glob("*.parquet")))
    assert 3 <= saved < 40, "the sweep ended before the signal"
    assert not (out / "table.csv").exists()
    resumed = _cli(out, "--resume", "--executor", "process", "--workers", "2")
    stdout, stderr = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, stderr
    assert b"2400 runs" in stdout
    assert _tables(out) == cli_reference
    assert not list(out.rglob(".discoverage-staging-*"))  # a cut-short write is undone


def test_an_unreachable_scheduler_is_a_clear_error() -> None:
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ExecutorError, match=f"cannot reach the Dask scheduler at .*:{port}"):
        dask_executor(f"tcp://127.0.0.1:{port}", timeout=1.0)


@pytest.mark.parametrize(
    ("kind", "message"),
    [("missing", "cannot import discoverage"), ("version", "runs discoverage 0.0.0\\+other")],
)
def test_a_dask_worker_without_discoverage_or_of_another_version_is_refused(
    fig7: dc.Scenario, tmp_path: Path, kind: str, message: str
) -> None:
    preload = sweep_helpers.write_preload(tmp_path, kind)
    with (
        distributed.LocalCluster(
            host="127.0.0.1",
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            dashboard_address="127.0.0.1:0",
            preload=[preload],
        ) as c,
        distributed.Client(c) as client,
    ):
        with pytest.raises(ExecutorError, match=message):
            run_sweep(fig7, seeds=range(2), executor=client.get_executor(), out=tmp_path / "s")
    assert not (tmp_path / "s").exists()  # refused before anything was written


def test_a_pool_worker_without_discoverage_is_refused() -> None:
    with cf.ProcessPoolExecutor(
        1, mp_context=SPAWN, initializer=sweep_helpers.hide_discoverage
    ) as p:
        with pytest.raises(ExecutorError, match="cannot import discoverage"):
            probe_workers(p)


def test_the_probe_counts_the_clusters_worker_threads(cluster: distributed.Client) -> None:
    assert probe_workers(cluster.get_executor()) == 2


def test_progress_reaches_the_end_on_a_cluster(
    fig7: dc.Scenario, cluster: distributed.Client
) -> None:
    seen: list[tuple[int, int]] = []
    tasks = [(k, fig7.random_starts(5, k)) for k in range(25)]
    run_chunked(
        tasks,
        sweep_helpers.iterations_only,
        executor=cluster.get_executor(),
        chunk_size=5,
        progress=lambda d, t: seen.append((d, t)),
    )
    assert [d for d, _ in seen] == [0, 5, 10, 15, 20, 25] and {t for _, t in seen} == {25}


def test_records_must_be_plain_values(fig7: dc.Scenario) -> None:
    with pytest.raises(dc.InputError, match="record: column 'positions' of run 3"):
        run_chunked([(3, fig7)], lambda r: {"positions": r.positions}, progress=False)
    with pytest.raises(dc.InputError, match="'run'"):
        run_chunked([(3, fig7)], lambda r: {"run": 1}, progress=False)
    with pytest.raises(dc.InputError, match=r"tasks\[0\]"):
        run_chunked([fig7], metrics, progress=False)  # type: ignore[list-item]
    with pytest.raises(dc.InputError, match="resume, force: only with out"):
        run_chunked([(0, fig7)], metrics, resume=True)


def test_run_seeds_are_fixed_and_distinct() -> None:
    assert run_seed(7, 0) == run_seed(7, 0)
    seeds = {run_seed(s, r) for s in range(3) for r in range(1000)}
    assert len(seeds) == 3000 and all(0 <= x < 2**63 for x in seeds)
    assert run_seed(0, 1) == 8514611595815388268  # pinned: sweeps made with it must reproduce
    with pytest.raises(dc.ParameterError, match="run"):
        run_seed(0, -1)


def test_default_chunk_sizes() -> None:
    assert default_chunk_size(20_000, 2) == 500  # capped
    assert default_chunk_size(4_000, 2) == 250  # 8 chunks per worker
    assert default_chunk_size(1_000, 8) == 250  # the floor
    assert default_chunk_size(30, 2) == 30  # never more than the runs


def test_cli_sweep_executor_options_are_checked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = ["sweep", "paper-fig7", "--seeds", "2"]
    cases = [
        ([], "--out, --out-dir"),
        (["--out", str(tmp_path / "a.csv"), "--resume"], "--resume: only with --out-dir"),
        (["--out-dir", str(tmp_path / "d"), "--scheduler", "tcp://x:1"], "--scheduler: only"),
        (["--out-dir", str(tmp_path / "d"), "--workers", "2"], "--workers: only"),
        (["--out-dir", str(tmp_path / "d"), "--resume", "--force"], "one of them"),
    ]
    for extra, message in cases:
        assert cli.main([*base, *extra]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "d").exists() and not (tmp_path / "a.csv").exists()


def _plan(fig7: dc.Scenario) -> list[tuple[dict[str, Any], dc.Scenario]]:
    from discoverage.sweep import expand

    return expand(fig7, SWEEP["params"], seeds=SWEEP["seeds"])


def test_a_chunk_pickles_to_the_same_scenarios_with_only_their_differences(
    fig7: dc.Scenario,
) -> None:
    import pickle

    from discoverage.distributed import _Chunk

    campus = dc.Scenario.preset("explore-campus")
    tasks = [
        (0, fig7),
        (5, fig7.random_starts(3, 9)),
        (6, fig7.replace(theta=0.75, planner="random-walk")),
        (9, campus),
    ]
    chunk = _Chunk(2, tasks, metrics, 1, False, "discoverage-chunk-x-2")
    back = pickle.loads(pickle.dumps(chunk))
    assert back == chunk and back.tasks == tasks and back.token == "discoverage-chunk-x-2"
    assert dask.base.tokenize(chunk) == dask.base.tokenize(back)  # by the token, not pickling
    assert dask.base.tokenize(chunk) != dask.base.tokenize(_Chunk(2, tasks, metrics, 1, False))
    starts = [(k, fig7.random_starts(5, k)) for k in range(50)]
    whole = len(pickle.dumps([s for _, s in starts]))
    assert len(pickle.dumps(_Chunk(0, starts, metrics, 1, False))) < whole / 2


def test_resume_on_an_empty_folder_starts_the_sweep(fig7: dc.Scenario, tmp_path: Path) -> None:
    out = tmp_path / "new"
    done = run_sweep(fig7, seeds=range(3), out=out, resume=True, progress=False)
    assert len(done.rows) == 3 and read_table(out) == done.rows


class _LateWorkerPool(cf.ThreadPoolExecutor):
    """Passes the version probe, then runs the chunks as a worker of another version would."""

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> cf.Future[Any]:
        from discoverage import distributed as d

        if fn is not d.run_chunk:
            return super().submit(fn, *args, **kwargs)

        def other(chunk: Any) -> Any:
            done = d.run_chunk(chunk)
            return dataclasses.replace(done, version="0.0.0+late")

        return super().submit(other, *args)


def test_a_chunk_from_a_worker_of_another_version_is_not_saved(
    fig7: dc.Scenario, tmp_path: Path
) -> None:
    tasks = [(k, fig7.random_starts(5, k)) for k in range(4)]
    with _LateWorkerPool(2) as p:
        with pytest.raises(
            ExecutorError, match=r"chunk [01]: ran on a worker with .*0\.0\.0\+late"
        ):
            run_chunked(tasks, metrics, executor=p, chunk_size=2, out=tmp_path, progress=False)
    assert not list((tmp_path / "chunks").glob("*.parquet"))
