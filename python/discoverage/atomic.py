"""All-or-nothing writing of result files.

Every command that writes results (``discoverage run``, ``sweep``, ``reproduce``,
``discoverage-bench --out``, :meth:`discoverage.sweep.SweepResult.to_csv`) goes through
:func:`write_outputs`: each file is staged as a temporary file next to its final name, and
only when all of them are written are they renamed into place. An interrupted write leaves
nothing half-written, and a rename that fails midway puts the earlier run's files back, so
a folder holds either the whole earlier run or the whole new one.

This module knows nothing of the commands, so the command line and the modules it drives
(``reproduce``, ``bench``, ``sweep``) all import it without importing one another.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import IO, Any

from discoverage.errors import DiscoverageIOError

__all__ = ["refuse_overwrite", "write_outputs"]


def refuse_overwrite(out: Path, names: Iterable[str], force: bool) -> None:
    """Raises unless ``force`` when any of ``names`` exists in ``out`` (checked before a
    long run too, so that the run is not wasted)."""
    clashes = [name for name in names if (out / name).exists()]
    if clashes and not force:
        raise DiscoverageIOError(
            f"{out}: would overwrite {', '.join(clashes)} from an earlier run; "
            "pass --force to replace them or choose another --out"
        )


def write_outputs(out: Path, files: Mapping[str, str | bytes], force: bool) -> None:
    """Writes every file or none: each goes to a temporary file in ``out`` first, and only
    when all are written are they renamed into place (a rename is atomic). If a rename
    fails or is interrupted, the files already moved are taken back and the earlier ones
    restored, so the folder holds either the whole earlier run or the whole new one. Text
    is written as UTF-8, bytes as they are."""
    refuse_overwrite(out, files, force)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise DiscoverageIOError(f"{out}: cannot create the output folder: {e}") from e
    umask = os.umask(0)
    os.umask(umask)
    mode = 0o666 & ~umask
    staged: list[tuple[str, Path]] = []
    try:
        for name, text in files.items():
            fd, tmp_name = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=out)
            staged.append((name, Path(tmp_name)))  # before writing: cleaned up if interrupted
            try:
                f: IO[Any] = (
                    os.fdopen(fd, "wb")
                    if isinstance(text, bytes)
                    else os.fdopen(fd, "w", encoding="utf-8", newline="")
                )
            except BaseException:
                os.close(fd)
                raise
            with f:
                f.write(text)
            os.chmod(tmp_name, mode)  # mkstemp makes 0600; results are files like any other
        _rename_all_or_none(out, staged)
    except OSError as e:
        raise DiscoverageIOError(f"{out}: cannot write the results: {e}") from e
    finally:
        for _, tmp in staged:
            if tmp.exists():
                tmp.unlink()


def _rename_all_or_none(out: Path, staged: list[tuple[str, Path]]) -> None:
    """Renames each staged file to its name in ``out``; an existing file is first moved
    aside, and put back if any rename fails (the new files placed so far are removed)."""
    aside: list[tuple[Path, Path]] = []  # (final name, where the earlier file waits)
    placed: list[Path] = []
    try:
        for name, tmp in staged:
            final = out / name
            if final.exists():
                fd, spare_name = tempfile.mkstemp(prefix=f".{name}.", suffix=".old", dir=out)
                os.close(fd)
                try:
                    os.replace(final, spare_name)
                except BaseException:
                    os.unlink(spare_name)
                    raise
                aside.append((final, Path(spare_name)))
            os.replace(tmp, final)
            placed.append(final)
    except BaseException:
        kept = {final for final, _ in aside}
        for final in placed:
            if final not in kept:
                final.unlink(missing_ok=True)
        for final, spare in aside:
            os.replace(spare, final)
        raise
    for _, spare in aside:
        spare.unlink(missing_ok=True)
