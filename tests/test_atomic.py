"""discoverage.atomic: result files are written whole or not at all."""

from __future__ import annotations

import logging
import os
import signal
import stat
import subprocess
import sys
from pathlib import Path
from typing import Any, Callable

import pytest

import discoverage as dc
from discoverage import atomic, cli
from discoverage.sweep import SweepResult


def test_interrupted_write_leaves_no_partial_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    files = {"a.txt": "x" * 1000, "b.txt": "y" * 1000, "c.txt": "z"}
    real_fdopen = os.fdopen
    calls = 0

    def failing_fdopen(*args: Any, **kwargs: Any) -> Any:
        nonlocal calls
        calls += 1
        if calls == 3:
            raise KeyboardInterrupt
        return real_fdopen(*args, **kwargs)

    monkeypatch.setattr(atomic.os, "fdopen", failing_fdopen)
    with pytest.raises(KeyboardInterrupt):
        atomic.write_outputs(tmp_path, files, force=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_failed_rename_keeps_earlier_results_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    atomic.write_outputs(tmp_path, {"a.txt": "old a", "b.txt": "old b"}, force=False)

    def failing_replace(src: Any, dst: Any) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(atomic.os, "replace", failing_replace)
    with pytest.raises(dc.DiscoverageIOError, match="disk full"):
        atomic.write_outputs(tmp_path, {"a.txt": "new a", "b.txt": "new b"}, force=True)
    assert (tmp_path / "a.txt").read_text() == "old a"
    assert (tmp_path / "b.txt").read_text() == "old b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]


@pytest.mark.parametrize("fail_at", [1, 2, 3, 4, 5])
def test_rename_failing_midway_restores_the_whole_earlier_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fail_at: int
) -> None:
    """a and c exist from an earlier run, b is new; whichever rename fails (moving an
    earlier file aside or placing a new one), the folder ends as the earlier run left it."""
    atomic.write_outputs(tmp_path, {"a.txt": "old a", "c.txt": "old c"}, force=False)
    real_replace = os.replace
    calls = 0

    def replace_failing_once(src: Any, dst: Any) -> None:
        nonlocal calls
        calls += 1
        if calls == fail_at:
            raise OSError("disk full")
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace_failing_once)
    new = {"a.txt": "new a", "b.txt": "new b", "c.txt": "new c"}
    with pytest.raises(dc.DiscoverageIOError, match="disk full"):
        atomic.write_outputs(tmp_path, new, force=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "c.txt"]
    assert (tmp_path / "a.txt").read_text() == "old a"
    assert (tmp_path / "c.txt").read_text() == "old c"
    # Five renames in a successful write: a aside, a, b, c aside, c.
    monkeypatch.setattr(atomic.os, "replace", real_replace)
    atomic.write_outputs(tmp_path, new, force=True)
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == new


def test_refuse_overwrite_names_every_clash_unless_forced(tmp_path: Path) -> None:
    atomic.write_outputs(tmp_path, {"a.txt": "a", "b.txt": "b"}, force=False)
    with pytest.raises(dc.DiscoverageIOError, match=r"would overwrite a\.txt, b\.txt"):
        atomic.refuse_overwrite(tmp_path, ["a.txt", "b.txt", "c.txt"], force=False)
    atomic.refuse_overwrite(tmp_path, ["a.txt"], force=True)
    atomic.refuse_overwrite(tmp_path, ["c.txt"], force=False)


def test_sweep_csv_to_a_path_is_replaced_whole_or_not_at_all(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "t.csv"
    path.write_text("earlier table\n", encoding="utf-8")
    table = SweepResult([{"run": 0, "iterations": 53}], [])

    def failing_replace(src: Any, dst: Any) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(atomic.os, "replace", failing_replace)
    with pytest.raises(dc.DiscoverageIOError, match="disk full"):
        table.to_csv(path)
    assert path.read_text(encoding="utf-8") == "earlier table\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]
    monkeypatch.undo()
    assert table.to_csv(path) == "run,iterations\n0,53\n"
    assert path.read_text(encoding="utf-8") == "run,iterations\n0,53\n"


def test_commands_and_their_modules_do_not_import_one_another() -> None:
    """cli drives reproduce, bench and sweep; none of them imports cli (the file writing
    they share lives in atomic)."""
    package = Path(atomic.__file__).parent
    for path in [*package.glob("*.py"), *package.glob("*/*.py")]:
        if path.name == "cli.py":
            continue
        text = path.read_text(encoding="utf-8")
        assert "discoverage.cli" not in text and "import cli" not in text, path.name


# --------------------------------------------------------------------------------------------
# Issue 16: nothing lost, whatever interrupts the renames
# --------------------------------------------------------------------------------------------

RUN_FILES = ["iterations.csv", "scenario.toml", "summary.json", "trajectories.csv"]


def _contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, bytes], dict[str, bytes]]:
    """The files of an earlier run (paper-fig6) and of the run that replaces it."""
    earlier, new = tmp_path_factory.mktemp("earlier"), tmp_path_factory.mktemp("new")
    assert cli.main(["run", "paper-fig6", "--out", str(earlier), "--max-iterations", "3"]) == 0
    assert cli.main(["run", "paper-fig7", "--out", str(new), "--max-iterations", "2"]) == 0
    return _contents(earlier), _contents(new)


def _replace_interrupted_at(k: int, how: str) -> Callable[[Any, Any], None]:
    """os.replace, with a Ctrl-C at its k-th call: raised there (before or after the
    rename), or as a real SIGINT (before or after the rename)."""
    real_replace = os.replace
    calls = 0

    def interrupt() -> None:
        if how.startswith("raise"):
            raise KeyboardInterrupt
        signal.raise_signal(signal.SIGINT)

    def replace(src: Any, dst: Any) -> None:
        nonlocal calls
        calls += 1
        if calls == k and how.endswith("before"):
            interrupt()
        real_replace(src, dst)
        if calls == k and how.endswith("after"):
            interrupt()

    return replace


@pytest.mark.parametrize("how", ["raise-before", "raise-after", "sigint-before", "sigint-after"])
@pytest.mark.parametrize("k", range(1, 9))
def test_ctrl_c_in_any_rename_window_of_run_force_loses_nothing_and_says_what_was_written(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    runs: tuple[dict[str, bytes], dict[str, bytes]],
    k: int,
    how: str,
) -> None:
    """`run --force` over an earlier run renames 8 times (each earlier file aside, each new
    one in). Ctrl-C in any of those windows once deleted an earlier file and still said
    "nothing was written". A SIGINT is now held back until the renames are done: the new
    run is written whole and the message says so. A KeyboardInterrupt raised in a rename
    itself undoes them: the earlier run is whole and nothing was written."""
    earlier, new = runs
    for name, data in earlier.items():
        (tmp_path / name).write_bytes(data)
    monkeypatch.setattr(atomic.os, "replace", _replace_interrupted_at(k, how))
    args = ["run", "paper-fig7", "--out", str(tmp_path), "--force", "--max-iterations", "2"]
    assert cli.main(args) == 130
    monkeypatch.undo()
    err = capsys.readouterr().err
    if how.startswith("sigint"):
        assert _contents(tmp_path) == new
        assert "interrupted after the results were written whole" in err
        assert all(name in err for name in RUN_FILES)
    else:
        assert _contents(tmp_path) == earlier
        assert "interrupted; nothing was written" in err


@pytest.mark.parametrize("k", range(1, 9))
def test_a_second_ctrl_c_during_the_rollback_is_held_back_too(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    runs: tuple[dict[str, bytes], dict[str, bytes]],
    k: int,
) -> None:
    """A rename fails at step k (a KeyboardInterrupt there); while the earlier files are put
    back, a SIGINT comes at every rename of the rollback. The rollback completes."""
    earlier, _ = runs
    for name, data in earlier.items():
        (tmp_path / name).write_bytes(data)
    real_replace = os.replace
    calls = 0

    def replace(src: Any, dst: Any) -> None:
        nonlocal calls
        calls += 1
        if calls == k:
            raise KeyboardInterrupt
        if calls > k:
            signal.raise_signal(signal.SIGINT)
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace)
    args = ["run", "paper-fig7", "--out", str(tmp_path), "--force", "--max-iterations", "2"]
    assert cli.main(args) == 130
    monkeypatch.undo()
    assert _contents(tmp_path) == earlier
    assert "nothing was written" in capsys.readouterr().err


def test_ctrl_c_after_a_failed_rename_comes_after_the_rollback(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    atomic.write_outputs(tmp_path, {"a.txt": "old a", "b.txt": "old b"}, force=False)
    real_replace = os.replace
    calls = 0

    def replace(src: Any, dst: Any) -> None:
        nonlocal calls
        calls += 1
        if calls == 3:  # b aside: a SIGINT, then the disk fills
            signal.raise_signal(signal.SIGINT)
            raise OSError("disk full")
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace)
    with pytest.raises(KeyboardInterrupt) as err:
        atomic.write_outputs(tmp_path, {"a.txt": "new a", "b.txt": "new b"}, force=True)
    assert not isinstance(err.value, atomic.InterruptedAfterWriting)
    assert isinstance(err.value.__cause__, OSError)
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == {
        "a.txt": "old a",
        "b.txt": "old b",
    }


def test_interrupted_after_writing_lists_the_files_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(atomic.os, "replace", _replace_interrupted_at(1, "sigint-after"))
    with pytest.raises(atomic.InterruptedAfterWriting) as err:
        atomic.write_outputs(tmp_path, {"a.txt": "a", "b.txt": "b"}, force=False)
    assert isinstance(err.value, KeyboardInterrupt)
    assert err.value.written == [tmp_path / "a.txt", tmp_path / "b.txt"]
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == {"a.txt": "a", "b.txt": "b"}
    # The handler in force before is back.
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are POSIX")
@pytest.mark.parametrize("kind", ["folder", "symlink", "fifo"])
@pytest.mark.parametrize("force", [False, True])
def test_only_regular_files_are_replaced_with_or_without_force(
    tmp_path: Path, kind: str, force: bool
) -> None:
    target = tmp_path / "a.txt"
    if kind == "folder":
        target.mkdir()
    elif kind == "symlink":
        (tmp_path / "elsewhere.txt").write_text("not ours")
        target.symlink_to(tmp_path / "elsewhere.txt")
    else:
        os.mkfifo(target)
    before = os.lstat(target)
    with pytest.raises(dc.DiscoverageIOError, match="not a regular file"):
        atomic.write_outputs(tmp_path, {"a.txt": "new"}, force=force)
    after = os.lstat(target)
    assert (after.st_mode, after.st_ino) == (before.st_mode, before.st_ino)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(atomic.STAGING_PREFIX)]
    if kind == "symlink":
        assert (tmp_path / "elsewhere.txt").read_text() == "not ours"


@pytest.mark.skipif(not os.path.exists("/dev/null"), reason="needs /dev/null")
@pytest.mark.parametrize("force", [[], ["--force"]])
def test_sweep_out_dev_null_is_a_usage_error_and_dev_null_stays_a_device(
    force: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["sweep", "paper-fig7", "--param", "theta=0.5", "--out", "/dev/null", *force]
    assert cli.main(args) == 2
    assert "/dev/null: is a device, not a regular file" in capsys.readouterr().err
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_an_output_folder_that_is_a_file_is_refused_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "taken").write_text("a file")
    assert cli.main(["run", "paper-fig7", "--out", str(tmp_path / "taken")]) == 2
    assert "taken: cannot be an output folder: it is a file" in capsys.readouterr().err
    assert (tmp_path / "taken").read_text() == "a file"
    with pytest.raises(dc.DiscoverageIOError, match="a part of the path is a file"):
        atomic.refuse_overwrite(tmp_path / "taken" / "below", ["a.txt"], force=True)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/fd")
def test_staged_files_and_the_folder_are_fsynced_before_and_after_the_renames(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    events: list[tuple[str, str]] = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd: int) -> None:
        events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
        real_fsync(fd)

    def replace(src: Any, dst: Any) -> None:
        events.append(("replace", str(dst)))
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "fsync", fsync)
    monkeypatch.setattr(atomic.os, "replace", replace)
    atomic.write_outputs(tmp_path, {"a.txt": "a", "b.bin": b"b"}, force=False)
    first_rename = next(k for k, (what, _) in enumerate(events) if what == "replace")
    last_rename = max(k for k, (what, _) in enumerate(events) if what == "replace")
    synced_before = [path for what, path in events[:first_rename] if what == "fsync"]
    assert sum(p.endswith("/new/a.txt") for p in synced_before) == 1
    assert sum(p.endswith("/new/b.bin") for p in synced_before) == 1
    assert any(p.endswith("/new") for p in synced_before)  # the staged names
    synced_after = [path for what, path in events[last_rename:] if what == "fsync"]
    assert str(tmp_path.resolve()) in synced_after  # the renames


# --------------------------------------------------------------------------------------------
# A writer killed outright: the next run undoes what it left
# --------------------------------------------------------------------------------------------

_KILLED_WRITER = """
import os, signal, sys
from pathlib import Path
from discoverage import atomic

k = int(sys.argv[2])
real_replace, calls = os.replace, 0

def replace(src, dst):
    global calls
    calls += 1
    if calls == k:
        os.kill(os.getpid(), signal.SIGKILL)
    real_replace(src, dst)

os.replace = replace
new = {"a.txt": "new a", "b.txt": "new b", "c.txt": "new c"}
atomic.write_outputs(Path(sys.argv[1]), new, force=True)
"""


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="POSIX")
@pytest.mark.parametrize("k", range(1, 6))
def test_a_write_killed_during_its_renames_is_undone_by_the_next_run(
    tmp_path: Path, k: int, caplog: pytest.LogCaptureFixture
) -> None:
    """SIGKILL at the k-th of the 5 renames (a aside, a, b, c aside, c; b is new) left a
    mix of old and new files and hidden temporaries that no later run removed. The next
    run (here its check before a run) puts the earlier run back and removes them."""
    earlier = {"a.txt": "old a", "c.txt": "old c"}
    atomic.write_outputs(tmp_path, earlier, force=False)
    done = subprocess.run(
        [sys.executable, "-c", _KILLED_WRITER, str(tmp_path), str(k)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == -signal.SIGKILL, done.stderr
    staging = [p for p in tmp_path.iterdir() if p.name.startswith(atomic.STAGING_PREFIX)]
    assert len(staging) == 1
    with caplog.at_level(logging.WARNING, logger="discoverage.atomic"):
        atomic.refuse_overwrite(tmp_path, ["a.txt"], force=True)
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == earlier
    assert "undid a write interrupted during its renames" in caplog.text
    assert staging[0].name in caplog.text
    # And the run itself then goes through.
    atomic.write_outputs(tmp_path, {"a.txt": "x"}, force=True)
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == {"a.txt": "x", "c.txt": "old c"}


def test_a_staging_folder_of_a_writer_at_work_is_left_alone(tmp_path: Path) -> None:
    staging = atomic._Staging.create(tmp_path)
    try:
        assert atomic.recover(tmp_path) == []
        assert staging.path.is_dir()
        atomic.write_outputs(tmp_path, {"a.txt": "a"}, force=False)
        assert staging.path.is_dir()
    finally:
        staging.discard()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_a_stale_staging_folder_that_never_began_its_renames_is_removed(tmp_path: Path) -> None:
    """Killed while staging (before any rename): the staged files go, nothing else."""
    (tmp_path / "a.txt").write_text("old a")
    staging = atomic._Staging.create(tmp_path)
    staging.write({"a.txt": "half-written new a"})
    staging.release()  # the writer is gone; its lock with it
    messages = atomic.recover(tmp_path)
    assert len(messages) == 1 and "no renames to undo" in messages[0]
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == {"a.txt": "old a"}


def test_a_rollback_that_cannot_finish_says_where_the_earlier_file_waits(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The disk fails at the second rename and again when the earlier file is put back:
    the error says so, the earlier file is kept, and the next write puts it back."""
    atomic.write_outputs(tmp_path, {"a.txt": "old a"}, force=False)
    real_replace = os.replace
    calls = 0

    def replace(src: Any, dst: Any) -> None:
        nonlocal calls
        calls += 1
        if calls >= 2:
            raise OSError("disk gone")
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace)
    with pytest.raises(dc.DiscoverageIOError, match="could not all be put back") as err:
        atomic.write_outputs(tmp_path, {"a.txt": "new a"}, force=True)
    monkeypatch.undo()
    assert "the earlier file, if any, is at" in str(err.value)
    assert not (tmp_path / "a.txt").exists()
    (staging,) = [p for p in tmp_path.iterdir() if p.name.startswith(atomic.STAGING_PREFIX)]
    assert (staging / "old" / "a.txt").read_text() == "old a"
    assert len(atomic.recover(tmp_path)) == 1
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == {"a.txt": "old a"}


# --------------------------------------------------------------------------------------------
# The same guarantee for the commands that came after issue 16: compare, map
# --------------------------------------------------------------------------------------------

COMPARE = [
    "compare",
    "--maps",
    "paper-fig7",
    "--planners",
    "discoverage",
    "--robots",
    "2",
    "--seeds",
    "1",
    "--no-figures",
    "--no-progress",
]
COMPARE_FILES = {"runs.csv", "robots.csv", "summary.csv", "report.md"}


@pytest.mark.parametrize("how", ["raise-before", "sigint-after"])
@pytest.mark.parametrize("k", [1, 4, 9])
def test_ctrl_c_during_compare_force_writes_loses_nothing_and_says_what_was_written(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    k: int,
    how: str,
) -> None:
    """`compare --force` over an earlier comparison: a Ctrl-C in its renames either undoes
    them (the earlier files whole, "nothing was written") or is held back until they are
    done (every new file written whole, and the message lists them)."""
    assert cli.main([*COMPARE, "--out", str(tmp_path)]) == 0
    earlier = _contents(tmp_path)
    assert COMPARE_FILES <= set(earlier)
    capsys.readouterr()
    monkeypatch.setattr(atomic.os, "replace", _replace_interrupted_at(k, how))
    assert cli.main([*COMPARE, "--out", str(tmp_path), "--force"]) == 130
    monkeypatch.undo()
    err = capsys.readouterr().err
    after = _contents(tmp_path)
    assert set(after) == set(earlier)  # no staging folder, no file missing
    if how.startswith("sigint"):
        assert "interrupted after the results were written whole" in err
        assert all(name in err for name in COMPARE_FILES)
        assert after["runs.csv"].startswith(b"map,") and after != earlier  # the new run
    else:
        assert after == earlier
        assert "interrupted; nothing was written" in err


def test_compare_refuses_an_earlier_comparison_before_its_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "summary.csv").write_text("mine\n")
    ran = []
    monkeypatch.setattr("discoverage.comparison.plan_runs", lambda *a, **k: ran.append(1) or [])
    assert cli.main([*COMPARE, "--out", str(tmp_path)]) == 2
    assert "summary.csv" in capsys.readouterr().err and not ran
    assert (tmp_path / "summary.csv").read_text() == "mine\n"


def test_map_outputs_replace_only_regular_files(tmp_path: Path) -> None:
    (tmp_path / "m.png").mkdir()
    for args in (
        ["map", "show", "office-1", "--out", str(tmp_path / "m.png"), "--force"],
        ["map", "generate", "office", "--out", str(tmp_path / "m.png"), "--force"],
    ):
        assert cli.main(args) == 2
    assert (tmp_path / "m.png").is_dir()
