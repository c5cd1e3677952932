"""Many runs in chunks, on any executor, saved chunk by chunk, resumable.

:func:`run_chunked` is the machinery under :func:`discoverage.sweep.run_sweep` (and meant
for any other many-runs tool, such as a planner comparison): it takes tasks, ``(index,
scenario)`` pairs, and a ``record`` function that turns one run's result into a compact row,
cuts the tasks into chunks of consecutive runs and runs each chunk with one
:func:`discoverage.run_batch` call:

- **where**: in this process (``executor=None``: the rayon batch on all cores), or on any
  :class:`concurrent.futures.Executor`: a :class:`~concurrent.futures.ProcessPoolExecutor`,
  Dask's ``Client.get_executor()`` (a ``distributed.LocalCluster`` or a cluster of many
  machines, e.g. through dask-jobqueue on SLURM or PBS), an MPI pool;
- **the same table everywhere**: every run is fully given by its scenario (random starts,
  a random planner's seed: drawn from the sweep's seed and the run's index when the tasks
  are made, :func:`run_seed`), and a run does not depend on the thread count, so the rows do
  not depend on the executor, the number of workers, the chunk size or the order in which
  chunks finish;
- **saved as it goes** (``out``, needs pyarrow: ``discoverage[parquet]``): the sweep's
  definition in ``out/sweep.json``, each finished chunk as one Parquet file
  ``out/chunks/chunk-NNNNNN.parquet``, written whole or not at all
  (:func:`discoverage.atomic.write_outputs`);
- **resumable** (``resume=True``): the chunks already on the disk are read, only the missing
  ones run; an interrupt (Ctrl-C, a dead worker, a killed driver) loses at most the chunks in
  flight, and the resumed table is the same, byte for byte, as one that never stopped.

>>> import discoverage as dc
>>> from discoverage.distributed import run_chunked
>>> base = dc.Scenario.preset("paper-fig7")
>>> tasks = [(k, base.random_starts(5, k)) for k in range(4)]
>>> def iterations(result):  # a module-level function, so that it pickles
...     return {"iterations": result.iterations}
>>> done = run_chunked(tasks, iterations, chunk_size=2, progress=False)
>>> [row["run"] for row in done.rows], done.chunks
([0, 1, 2, 3], 2)
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import importlib
import json
import math
import os
import pickle
import sys
import time
import uuid
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Union

import numpy as np

from discoverage import _core, checks
from discoverage.atomic import recover, refuse_overwrite, write_outputs
from discoverage.errors import DiscoverageError, DiscoverageIOError, ExecutorError, InputError

__all__ = [
    "CHUNKS",
    "DEFINITION",
    "TABLE_CSV",
    "TABLE_PARQUET",
    "ChunkedRun",
    "DaskSession",
    "ExecutorError",
    "Record",
    "Task",
    "dask_executor",
    "default_chunk_size",
    "probe_workers",
    "read_table",
    "run_chunk",
    "run_chunked",
    "run_seed",
    "table_csv",
    "table_parquet",
    "write_table",
]

#: One run: its index (the ``run`` column) and its scenario (the planner is a scenario key).
Task = tuple[int, _core.Scenario]
#: One run's result to its compact row (plain values: None, bool, int, float, str). A
#: module-level function, so that it pickles to other processes.
Record = Callable[[_core.RunResult], Mapping[str, Any]]
Progress = Union[bool, Callable[[int, int], object], None]

#: Names in the output folder.
DEFINITION = "sweep.json"
CHUNKS = "chunks"
TABLE_PARQUET = "table.parquet"
TABLE_CSV = "table.csv"
#: The layout of ``sweep.json`` and the chunk files; a resume checks it.
FORMAT = 1
#: The default chunk size aims at this many chunks per worker thread (balance at the end
#: of a sweep: the last chunks are short against the whole) ...
CHUNKS_PER_WORKER = 8
#: ... within these bounds: a chunk costs about 10 ms of CPU as a Dask task (measured:
#: 120 against 12 tasks for the same 6000 runs) and a paper-fig7 run, one of the quickest,
#: about 1.5 ms, so 250 runs keep the per-task overhead under 3 %, 500 runs near 1 %.
MIN_CHUNK = 250
MAX_CHUNK = 500
#: Seconds to wait for the first worker of a Dask cluster before giving up.
WORKER_WAIT = 120.0


@dataclass
class ChunkedRun:
    """What :func:`run_chunked` returns. ``rows``: one per task, in the order of the tasks,
    ``{"run": index, **record(result)}``; ``results``: the runs (only with
    ``keep_results``, and only those run now, None for the chunks read from the disk);
    ``chunks``: the number of chunks, ``resumed``: how many of them were read from earlier
    chunk files; ``seconds``: the wall time."""

    rows: list[dict[str, Any]]
    results: list[_core.RunResult | None] | None
    chunks: int
    resumed: int
    chunk_size: int
    seconds: float


def run_seed(sweep_seed: int, run: int) -> int:
    """A seed for run ``run`` of a sweep seeded ``sweep_seed`` (0 to 2^63 - 1), the same on
    every machine and independent of the chunking: for random starts or a random planner
    when the tasks are made (numpy's ``SeedSequence`` of the pair)."""
    sweep_seed = checks.seed(sweep_seed, "sweep_seed")
    run = checks.nonnegative_int(run, "run")
    words = np.random.SeedSequence([sweep_seed, run]).generate_state(2, dtype=np.uint32)
    return (int(words[0]) << 31) ^ int(words[1])


def default_chunk_size(runs: int, workers: int) -> int:
    """:data:`CHUNKS_PER_WORKER` chunks per worker, at least :data:`MIN_CHUNK` and at most
    :data:`MAX_CHUNK` runs each (never more than the runs)."""
    per = math.ceil(runs / max(1, workers * CHUNKS_PER_WORKER))
    return max(1, min(runs, max(MIN_CHUNK, min(MAX_CHUNK, per))))


# --------------------------------------------------------------------------------------------
# A chunk, on the worker
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Chunk:
    number: int
    tasks: list[Task]
    record: Record
    threads: int | None
    keep_results: bool
    #: Unique to one run_chunked call and chunk.
    token: str = ""

    def __dask_tokenize__(self) -> str:
        # Dask names a task by a hash of its arguments, which for a chunk would mean
        # pickling it once more on the driver; the token is unique and costs nothing (and
        # keeps two calls with the same chunk from sharing a result).
        return self.token

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # On the wire, the first scenario's dictionary and, for each task, only the keys in
        # which its scenario differs from it (a sweep's scenarios share most keys): half
        # the pickling time of whole scenarios, which a driver on the workers' cores feels.
        dicts = [s.to_dict() for _, s in self.tasks]
        first = dicts[0] if dicts else {}
        diffs = [
            ({k: v for k, v in d.items() if k not in first or first[k] != v}, first.keys() - d)
            for d in dicts
        ]
        indices = [int(i) for i, _ in self.tasks]
        state = (self.number, indices, first, diffs, self.record, self.threads, self.keep_results)
        return (_chunk_from_wire, (*state, self.token))


def _chunk_from_wire(
    number: int,
    indices: list[int],
    first: dict[str, Any],
    diffs: list[tuple[dict[str, Any], set[str]]],
    record: Record,
    threads: int | None,
    keep_results: bool,
    token: str,
) -> _Chunk:
    tasks: list[Task] = []
    for index, (changed, missing) in zip(indices, diffs):
        d = {k: v for k, v in first.items() if k not in missing}
        d.update(changed)
        tasks.append((index, _core.Scenario.from_dict(d)))
    return _Chunk(number, tasks, record, threads, keep_results, token)


@dataclass(frozen=True)
class _Done:
    number: int
    rows: list[dict[str, Any]]
    results: list[_core.RunResult] | None
    version: str


def run_chunk(chunk: _Chunk, progress: Callable[[int, int], object] | None = None) -> _Done:
    """Runs one chunk (on a worker): one :func:`discoverage.run_batch` call, then ``record``
    on each result. Module-level, so that executors pickle it by reference."""
    scenarios = [s for _, s in chunk.tasks]
    results = _core.run_batch(scenarios, threads=chunk.threads, progress=progress)
    rows = [
        {"run": int(index), **_plain_row(chunk.record(r), index)}
        for (index, _), r in zip(chunk.tasks, results)
    ]
    return _Done(chunk.number, rows, results if chunk.keep_results else None, _core.__version__)


def _plain_row(row: Mapping[str, Any], index: int) -> dict[str, Any]:
    if not isinstance(row, Mapping):
        raise InputError(f"record: must return a dict of columns, got {type(row).__name__}")
    out: dict[str, Any] = {}
    for name, value in row.items():
        if not isinstance(name, str) or name == "run":
            raise InputError(f"record: column {name!r} is not allowed (a string other than 'run')")
        out[name] = _plain(value, f"record: column {name!r} of run {index}")
    return out


_PLAIN = frozenset({type(None), bool, int, float, str})


def _plain(value: Any, where: str) -> Any:
    if type(value) in _PLAIN:  # the common case, first
        return value
    if isinstance(value, np.generic):
        value = value.item()  # numpy scalars as plain Python values
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise InputError(f"{where}: must be None, a bool, an int, a float or a str, got {value!r}")


# --------------------------------------------------------------------------------------------
# Executors: probes, Dask
# --------------------------------------------------------------------------------------------

#: Evaluated on a worker by the probe (``eval`` pickles by reference as a builtin, so the
#: probe reaches a worker that lacks discoverage and reports the ImportError).
_PROBE = "(__import__('discoverage').__version__, '%d.%d' % __import__('sys').version_info[:2])"


def probe_workers(executor: cf.Executor) -> int:
    """Checks that the executor's workers run this discoverage version (and this Python's
    minor version, so that the pickled chunks read back); returns the number of worker
    threads (a guess for executors that do not say). Dask's executor is asked on every
    worker; any other by one probe task. Raises :class:`ExecutorError` naming the worker."""
    here = (_core.__version__, "{}.{}".format(*sys.version_info[:2]))
    client = _dask_client(executor)
    if client is not None:
        try:  # a cluster of batch jobs (dask-jobqueue) may still be waiting for its nodes
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except TimeoutError as e:
            raise ExecutorError(
                f"the Dask cluster at {client.scheduler.address} has no workers, and none "
                f"joined within {WORKER_WAIT:g} s"
            ) from e
        answers: dict[str, Any] = client.run(eval, _PROBE, on_error="return")
        for worker, answer in sorted(answers.items()):
            _check_answer(worker, answer, here)
        return int(sum(client.nthreads().values())) or 1
    try:
        answer = executor.submit(eval, _PROBE).result()
    except Exception as e:  # the worker's own error, whatever it is
        answer = e
    _check_answer("the executor's worker", answer, here)
    workers = getattr(executor, "_max_workers", None)
    return int(workers) if isinstance(workers, int) and workers > 0 else os.cpu_count() or 1


def _check_answer(worker: str, answer: Any, here: tuple[str, str]) -> None:
    if isinstance(answer, ImportError):
        raise ExecutorError(
            f"worker {worker}: cannot import discoverage ({answer}); install discoverage "
            f"{here[0]} where the workers run (pip install 'discoverage[dask]')"
        )
    if isinstance(answer, BaseException):
        raise ExecutorError(f"worker {worker}: the version probe failed: {answer!r}")
    version, python = (str(a) for a in answer)
    if version != here[0]:
        raise ExecutorError(
            f"worker {worker}: runs discoverage {version}, this process {here[0]}; "
            "install the same version everywhere (runs of two versions may differ)"
        )
    if python != here[1]:
        raise ExecutorError(
            f"worker {worker}: runs Python {python}, this process Python {here[1]}; "
            "use the same Python minor version everywhere"
        )


def _dask_client(executor: cf.Executor) -> Any:
    """The Dask client behind ``Client.get_executor()``, or None for other executors."""
    if not type(executor).__module__.startswith("distributed"):
        return None
    return getattr(executor, "_client", None)


@dataclass
class DaskSession:
    """A Dask client and its executor (and the embedded cluster it started, if any): a
    context manager that closes them."""

    client: Any
    executor: cf.Executor
    cluster: Any = None

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self) -> DaskSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def dask_executor(
    scheduler: str | None = None, workers: int | None = None, timeout: float = 10.0
) -> DaskSession:
    """A Dask executor: on the running cluster at the ``scheduler`` address
    (``tcp://host:8786``), or else on an embedded ``distributed.LocalCluster`` bound to
    127.0.0.1 with ``workers`` worker processes (default: one per core) of one thread each.
    Needs the extra ``discoverage[dask]``; :class:`ExecutorError` when the scheduler cannot
    be reached within ``timeout`` seconds."""
    try:
        dd: Any = importlib.import_module("distributed")
    except ImportError as e:
        raise DiscoverageError(
            "--executor dask needs the optional extra discoverage[dask]: "
            "pip install 'discoverage[dask]'"
        ) from e
    if scheduler is not None:
        try:
            client = dd.Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as e:
            raise ExecutorError(
                f"scheduler: cannot reach the Dask scheduler at {scheduler!r} within "
                f"{timeout:g} s ({e}); is it running, and is the address right?"
            ) from e
        return DaskSession(client, client.get_executor())
    n = checks.positive_int(workers, "workers") if workers is not None else os.cpu_count() or 1
    cluster = dd.LocalCluster(
        host="127.0.0.1",
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address="127.0.0.1:0",  # loopback, any free port
    )
    try:
        client = dd.Client(cluster)
    except BaseException:
        cluster.close()
        raise
    return DaskSession(client, client.get_executor(), cluster)


# --------------------------------------------------------------------------------------------
# Running the chunks
# --------------------------------------------------------------------------------------------


def run_chunked(
    tasks: Sequence[Task],
    record: Record,
    *,
    executor: cf.Executor | None = None,
    chunk_size: int | None = None,
    out: str | os.PathLike[str] | None = None,
    resume: bool = False,
    force: bool = False,
    definition: Mapping[str, Any] | None = None,
    threads: int | None = None,
    keep_results: bool = False,
    progress: Progress = True,
    label: str = "runs",
) -> ChunkedRun:
    """Runs every task (``(index, scenario)``) in chunks of ``chunk_size`` consecutive tasks
    and returns one row per task, ``{"run": index, **record(result)}``, in the tasks' order.

    ``executor``: None runs the chunks here, one rayon batch each on ``threads`` threads
    (None: all cores); any :class:`concurrent.futures.Executor` gets the chunks as tasks
    (``threads`` per chunk, default 1: one chunk per worker thread), at most two per worker
    in flight, after a version probe of its workers (:func:`probe_workers`).
    ``chunk_size``: None for :func:`default_chunk_size` (in this process without ``out``:
    all tasks in one batch). ``out``: a folder for ``sweep.json`` and the chunk files (see
    the module documentation); ``definition``: what the caller wants written into
    ``sweep.json`` to say what the sweep is (JSON values), checked on a resume.
    ``resume``: keep the chunks already in ``out`` (of the same tasks, definition, chunk
    size and discoverage version) and run the rest; ``force``: start afresh in an ``out``
    that holds a sweep. Without either, such an ``out`` is an error. ``keep_results``: also
    return the runs themselves (trajectories; from other processes they cross the wire).
    ``progress``: True for a bar on stderr (when it is a terminal), False/None for none, or
    a callable ``(runs done, runs)``.

    An interrupt (Ctrl-C) or a failed chunk cancels the chunks not yet started; the chunk
    files written so far stay. A dead worker of a process pool raises
    :class:`ExecutorError` (saying how many chunks are saved); Dask reruns a dead worker's
    chunks elsewhere by itself."""
    t0 = time.perf_counter()
    tasks = list(tasks)
    if not callable(record):
        raise InputError(f"record: must be a function of a RunResult, got {record!r}")
    if resume and force:
        raise InputError("resume, force: give one of them, not both")
    if out is None and (resume or force):
        raise InputError("resume, force: only with out (the folder of the chunk files)")
    for k, task in enumerate(tasks):
        if not (isinstance(task, tuple) and len(task) == 2 and isinstance(task[1], _core.Scenario)):
            raise InputError(f"tasks[{k}]: must be an (index, Scenario) pair, got {task!r}")
        checks.nonnegative_int(task[0], f"tasks[{k}] index")
    if chunk_size is not None:
        chunk_size = checks.positive_int(chunk_size, "chunk_size")
    threads = checks.threads(threads)
    workers = probe_workers(executor) if executor is not None else os.cpu_count() or 1
    if chunk_size is None and executor is None and out is None:
        chunk_size = max(1, len(tasks))
    folder = None if out is None else Path(out)
    done_rows: dict[int, list[dict[str, Any]]] = {}
    if folder is not None:
        _need_pyarrow()
        chunk_size = _prepare_folder(
            folder, tasks, chunk_size, workers, definition, resume=resume, force=force
        )
        done_rows = _read_chunks(folder, len(tasks), chunk_size)
    elif chunk_size is None:
        chunk_size = default_chunk_size(len(tasks), workers)
    count = math.ceil(len(tasks) / chunk_size) if tasks else 0
    resumed = len(done_rows)
    results: dict[int, list[_core.RunResult]] = {}
    todo = [k for k in range(count) if k not in done_rows]
    if executor is not None and threads is None:
        threads = 1

    call = uuid.uuid4().hex

    def chunk(k: int) -> _Chunk:
        part = tasks[k * chunk_size : (k + 1) * chunk_size]
        return _Chunk(k, part, record, threads, keep_results, f"discoverage-chunk-{call}-{k}")

    digest = None if folder is None else _digest_of(folder)

    def finished(d: _Done, writer: cf.Executor | None = None) -> cf.Future[None] | None:
        """Takes a chunk in and saves it (on ``writer``, when given: the write's future)."""
        if d.version != _core.__version__:  # a worker that joined after the probe
            raise ExecutorError(
                f"chunk {d.number}: ran on a worker with discoverage {d.version}, this "
                f"process has {_core.__version__}; install the same version everywhere"
            )
        saving = None
        if folder is not None and digest is not None:
            if writer is None:
                _write_chunk(folder, d, digest)
            else:
                saving = writer.submit(_write_chunk, folder, d, digest)
        done_rows[d.number] = d.rows
        if d.results is not None:
            results[d.number] = d.results
        return saving

    with _ProgressContext(progress, label, len(tasks)) as tick:
        runs_done = sum(len(r) for r in done_rows.values())
        tick(runs_done)
        if executor is None:
            # Here, a chunk file is written while the next chunk runs (the batch releases
            # the GIL): the fsyncs of a write would otherwise idle every core.
            with cf.ThreadPoolExecutor(1, thread_name_prefix="discoverage-chunk-writer") as w:
                saving: cf.Future[None] | None = None
                try:
                    for k in todo:
                        c = chunk(k)
                        offset = runs_done

                        def inner(d: int, total: int, offset: int = offset) -> None:
                            tick(offset + d)

                        d = run_chunk(c, inner if tick.on else None)
                        if saving is not None:
                            saving.result()  # one write at a time; its error, if any, here
                        saving = finished(d, w)
                        runs_done += len(d.rows)
                        tick(runs_done)
                finally:
                    if saving is not None:  # even on Ctrl-C: a finished chunk is kept
                        saving.result()
        else:
            for d in _submit_windowed(executor, todo, chunk, 2 * workers, folder, count):
                finished(d)
                runs_done += len(d.rows)
                tick(runs_done)
    if folder is not None:
        done_rows = _read_chunks(folder, len(tasks), chunk_size)  # the same types, always
    rows = _normalise([row for k in range(count) for row in done_rows[k]])
    kept: list[_core.RunResult | None] | None = None
    if keep_results:
        kept = []
        for k in range(count):
            kept.extend(results.get(k) or [None] * len(done_rows[k]))
    return ChunkedRun(rows, kept, count, resumed, chunk_size, time.perf_counter() - t0)


def _submit_windowed(
    executor: cf.Executor,
    todo: list[int],
    chunk: Callable[[int], _Chunk],
    window: int,
    folder: Path | None,
    count: int,
) -> Iterator[_Done]:
    """Yields the chunks as they finish, keeping at most ``window`` in flight. A worker's
    death (a broken pool, Dask's KilledWorker) becomes an :class:`ExecutorError` once the
    chunks that did finish are yielded."""
    pending: set[cf.Future[_Done]] = set()
    queue = iter(todo)
    saved = count - len(todo)
    broken: BaseException | None = None

    def submit(k: int) -> None:
        nonlocal broken
        if broken is None:
            try:
                pending.add(executor.submit(run_chunk, chunk(k)))
            except cf.BrokenExecutor as e:  # a worker died since the last chunk came back
                broken = e

    try:
        for k in queue:
            submit(k)
            if len(pending) >= window or broken is not None:
                break
        while pending:
            finished, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            failed = [f for f in finished if f.cancelled() or f.exception() is not None]
            for f in sorted(set(finished) - set(failed), key=lambda f: f.result().number):
                nxt = next(queue, None)  # first, so that no worker waits while we write
                if nxt is not None:
                    submit(nxt)
                yield f.result()  # saved by the caller before it asks for the next
                saved += 1
            if failed:
                error = failed[0].exception() if not failed[0].cancelled() else None
                if error is None:
                    raise ExecutorError("a chunk was cancelled by the executor")
                if not (
                    isinstance(error, cf.BrokenExecutor) or type(error).__name__ == "KilledWorker"
                ):
                    raise error
                broken = error
            if broken is not None:
                break
        if broken is not None:
            where = f"; {saved} of {count} chunks are saved in {folder}" if folder else ""
            raise ExecutorError(
                f"a worker died ({type(broken).__name__}: {broken}){where}; a resume runs the rest"
            ) from broken
    finally:
        for f in pending:
            f.cancel()


class _Tick:
    def __init__(self, callback: Callable[[int, int], object] | None, total: int) -> None:
        self.callback = callback
        self.total = total
        self.on = callback is not None

    def __call__(self, done: int) -> None:
        if self.callback is not None:
            self.callback(done, self.total)


class _ProgressContext:
    """The progress callback as a context: a bar of :class:`ProgressBar` closed at the end."""

    def __init__(self, progress: Progress, label: str, total: int) -> None:
        from discoverage.sweep import ProgressBar

        self.bar: Any = None
        if callable(progress):
            self.tick = _Tick(progress, total)
        elif progress:
            self.bar = ProgressBar(label)
            self.tick = _Tick(self.bar if self.bar.enabled else None, total)
        else:
            self.tick = _Tick(None, total)

    def __enter__(self) -> _Tick:
        return self.tick

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.close()


def _normalise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """A column of ints and floats becomes floats, so that a table does not depend on how
    its runs fell into chunks (a chunk file holds one type per column)."""
    floats = {c for row in rows for c, v in row.items() if isinstance(v, float)}
    if not floats:
        return rows
    return [
        {
            c: float(v) if c in floats and isinstance(v, int) and not isinstance(v, bool) else v
            for c, v in row.items()
        }
        for row in rows
    ]


# --------------------------------------------------------------------------------------------
# The output folder
# --------------------------------------------------------------------------------------------


def _need_pyarrow() -> Any:
    try:
        pa = importlib.import_module("pyarrow")
        importlib.import_module("pyarrow.parquet")
    except ImportError as e:
        raise DiscoverageError(
            "writing chunk files (out, --out-dir) needs pyarrow, the optional extra "
            "discoverage[parquet]: pip install 'discoverage[parquet]'"
        ) from e
    return pa


def _parquet() -> Any:
    _need_pyarrow()
    return importlib.import_module("pyarrow.parquet")


def _digest(tasks: Sequence[Task]) -> str:
    """What the tasks are, as a hash: their indices and scenarios (as TOML, else their
    whole dictionary)."""
    h = hashlib.sha256()
    for index, scenario in tasks:
        h.update(int(index).to_bytes(8, "little"))
        try:
            h.update(scenario.to_toml().encode("utf-8"))  # exact floats, and the quickest
        except DiscoverageError:  # a scenario TOML cannot hold (e.g. a map made in memory)
            h.update(pickle.dumps(scenario.to_dict(), protocol=4))
    return h.hexdigest()


def _digest_of(folder: Path) -> str:
    return str(json.loads((folder / DEFINITION).read_text(encoding="utf-8"))["digest"])


def _prepare_folder(
    folder: Path,
    tasks: Sequence[Task],
    chunk_size: int | None,
    workers: int,
    definition: Mapping[str, Any] | None,
    *,
    resume: bool,
    force: bool,
) -> int:
    """Writes (or, on a resume, checks) ``sweep.json``; returns the chunk size to use."""
    spec = json.loads(json.dumps(dict(definition or {}), default=_json_default))
    path = folder / DEFINITION
    recover(folder)  # writes cut short by a killed driver: undone, as every command does
    recover(folder / CHUNKS)
    earlier: dict[str, Any] | None = None
    if path.is_file():
        try:
            earlier = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise DiscoverageIOError(f"{path}: cannot read the sweep's definition: {e}") from e
        if not (resume or force):
            raise DiscoverageIOError(
                f"{folder}: holds a sweep already ({DEFINITION}); resume it (--resume) or "
                "start afresh (--force), or choose another folder"
            )
    digest = _digest(tasks)
    if earlier is not None and resume:
        want = {
            "format": FORMAT,
            "discoverage": _core.__version__,
            "runs": len(tasks),
            "digest": digest,
            "definition": spec,
        }
        for key, value in want.items():
            if earlier.get(key) != value:
                raise InputError(
                    f"resume: the sweep in {folder} is not this one: its {key} is "
                    f"{_short(earlier.get(key))}, this sweep's {_short(value)}; "
                    "start afresh (--force) or choose another folder"
                )
        stored = int(earlier["chunk_size"])
        if chunk_size is not None and chunk_size != stored:
            raise InputError(
                f"chunk_size: the sweep in {folder} has chunks of {stored} runs, not "
                f"{chunk_size}; leave it out to resume"
            )
        return stored
    if chunk_size is None:
        chunk_size = default_chunk_size(len(tasks), workers)
    refuse_overwrite(folder, [DEFINITION, TABLE_PARQUET, TABLE_CSV], force=True)
    if earlier is not None:  # force: the earlier sweep's files go
        for name in (TABLE_PARQUET, TABLE_CSV):
            (folder / name).unlink(missing_ok=True)
        for f in _chunk_files(folder):
            f.unlink()
    text = json.dumps(
        {
            "format": FORMAT,
            "discoverage": _core.__version__,
            "runs": len(tasks),
            "chunk_size": chunk_size,
            "chunks": math.ceil(len(tasks) / chunk_size) if tasks else 0,
            "digest": digest,
            "definition": spec,
        },
        indent=2,
        allow_nan=False,
    )
    write_outputs(folder, {DEFINITION: text + "\n"}, force=True)
    return chunk_size


def _short(value: Any) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= 80 else text[:77] + "..."


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, range):
        return list(value)
    raise InputError(f"definition: {value!r} is not a JSON value")


def _chunk_name(k: int) -> str:
    return f"chunk-{k:06d}.parquet"


def _chunk_files(folder: Path) -> list[Path]:
    d = folder / CHUNKS
    if not d.is_dir():
        return []
    return sorted(p for p in d.iterdir() if p.name.startswith("chunk-") and p.suffix == ".parquet")


def _write_chunk(folder: Path, d: _Done, digest: str) -> None:
    table = _arrow_table(d.rows, {"digest": digest, "chunk": str(d.number)})
    write_outputs(folder / CHUNKS, {_chunk_name(d.number): _parquet_bytes(table)}, force=False)


def _read_chunks(folder: Path, runs: int, chunk_size: int) -> dict[int, list[dict[str, Any]]]:
    """The rows of every chunk file in ``folder`` (checked against ``sweep.json``)."""
    pq = _parquet()
    digest = _digest_of(folder)
    count = math.ceil(runs / chunk_size) if runs else 0
    out: dict[int, list[dict[str, Any]]] = {}
    for path in _chunk_files(folder):
        try:
            k = int(path.stem.split("-", 1)[1])
            table = pq.read_table(path)
        except (ValueError, OSError) as e:
            raise DiscoverageIOError(f"{path}: not a chunk file of this sweep: {e}") from e
        meta = table.schema.metadata or {}
        if k >= count or meta.get(b"digest", b"").decode() != digest:
            raise DiscoverageIOError(
                f"{path}: belongs to another sweep than {folder / DEFINITION}; remove it "
                "or start afresh (--force)"
            )
        rows = table.to_pylist()
        want = min(chunk_size, runs - k * chunk_size)
        if len(rows) != want:
            raise DiscoverageIOError(f"{path}: holds {len(rows)} runs, the chunk has {want}")
        out[k] = rows
    return out


# --------------------------------------------------------------------------------------------
# Tables: Parquet and CSV
# --------------------------------------------------------------------------------------------


def _columns(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    cols: list[str] = []
    seen: set[str] = set()
    for row in rows:
        for c in row:
            if c not in seen:
                seen.add(c)
                cols.append(c)
    return cols


def _arrow_table(rows: Sequence[Mapping[str, Any]], metadata: Mapping[str, str]) -> Any:
    """The rows as an Arrow table, one type per column from its values (ints and floats:
    float64; only None: null)."""
    pa = _need_pyarrow()
    arrays = []
    cols = _columns(rows)
    for c in cols:
        values = [_plain(row.get(c), f"column {c!r}") for row in rows]
        kinds = {type(v) for v in values if v is not None}
        if not kinds:
            kind = pa.null()
        elif kinds == {bool}:
            kind = pa.bool_()
        elif kinds == {int}:
            kind = pa.int64()
        elif kinds <= {int, float}:
            kind = pa.float64()
            values = [None if v is None else float(v) for v in values]
        elif kinds == {str}:
            kind = pa.string()
        else:
            names = ", ".join(sorted(k.__name__ for k in kinds))
            raise InputError(f"column {c!r}: mixes values of the types {names}")
        arrays.append(pa.array(values, type=kind))
    return pa.Table.from_arrays(arrays, names=cols, metadata=dict(metadata))


def _parquet_bytes(table: Any) -> bytes:
    pa, pq = _need_pyarrow(), _parquet()
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="zstd")
    return bytes(sink.getvalue().to_pybytes())


def table_parquet(rows: Sequence[Mapping[str, Any]]) -> bytes:
    """The rows as the bytes of a Parquet file (zstd), one type per column."""
    return _parquet_bytes(_arrow_table(rows, {}))


def table_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as CSV, as :meth:`discoverage.sweep.SweepResult.to_csv` writes them."""
    from discoverage.sweep import SweepResult

    return SweepResult(list(map(dict, rows)), []).to_csv()


def write_table(folder: str | os.PathLike[str], rows: Sequence[Mapping[str, Any]]) -> list[Path]:
    """Writes the merged table into ``folder`` as ``table.parquet`` and ``table.csv``, both
    or neither (replacing earlier ones)."""
    files: dict[str, str | bytes] = {TABLE_PARQUET: table_parquet(rows), TABLE_CSV: table_csv(rows)}
    return write_outputs(Path(folder), files, force=True)


def read_table(folder: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of ``folder/table.parquet``."""
    rows: list[dict[str, Any]] = _parquet().read_table(Path(folder) / TABLE_PARQUET).to_pylist()
    return rows
