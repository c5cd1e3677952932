"""discoverage.atomic: result files are written whole or not at all."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

import discoverage as dc
from discoverage import atomic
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
