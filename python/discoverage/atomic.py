"""All-or-nothing writing of result files.

Every command that writes results (``discoverage run``, ``sweep``, ``reproduce``,
``discoverage-bench --out``, :meth:`discoverage.sweep.SweepResult.to_csv`) goes through
:func:`write_outputs`. What it guarantees:

- **Staged, then renamed.** Every file is first written whole into a fresh hidden staging
  folder inside the output folder (``.discoverage-staging-*``), flushed to the disk
  (``fsync``, as is the staging folder), and only then renamed into place, one by one, with
  ``os.replace``. An earlier file of the same name is moved into the staging folder first
  and kept there until every rename has succeeded.
- **Errors and Ctrl-C.** If a rename fails, the files already placed are taken back and the
  earlier ones restored: the folder holds the whole earlier run. Ctrl-C (SIGINT) is held
  back while the files are renamed (and while a failed rename is undone): it takes effect
  right after, so the folder holds the whole new run and the interrupt says so
  (:class:`InterruptedAfterWriting`), or the whole earlier one and nothing was written.
- **Durable once done.** When :func:`write_outputs` returns, the files and the renames are
  on the disk (the files and the folder are fsync'ed), so a power loss afterwards does not
  empty them.
- **Crashes.** A process killed outright (SIGKILL) or a power loss during the renames can
  leave a mix: some files new, the earlier ones of the others, and the staging folder with
  a journal of the renames. The next :func:`write_outputs` or :func:`refuse_overwrite` on
  that folder (any ``discoverage`` command writing there) finds the staging folders whose
  writer is gone (the writer holds a lock on its folder while it lives), undoes their
  renames, so the folder again holds the whole earlier run, removes them and logs what it
  did (the ``discoverage.atomic`` logger; :func:`recover` does it on its own). A crash
  before the renames began leaves only the staging folder, which is removed the same way.
- **Only regular files are replaced.** An output name taken by anything else (a folder, a
  symbolic link, a device such as ``/dev/null``, a pipe) is an error, with or without
  ``force``; so is an output folder that is not a folder.

Not covered: other programs writing the same names at the same time, and file systems that
do not honour ``fsync`` or rename atomically (some network file systems).

This module knows nothing of the commands, so the command line and the modules it drives
(``reproduce``, ``bench``, ``sweep``) all import it without importing one another.
"""

from __future__ import annotations

import contextlib
import errno
import json
import logging
import os
import shutil
import signal
import stat
import tempfile
import threading
import time
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any, Callable, Union

from discoverage.errors import DiscoverageIOError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "STAGING_PREFIX",
    "InterruptedAfterWriting",
    "recover",
    "refuse_overwrite",
    "write_outputs",
]

#: The name of every staging folder starts with this.
STAGING_PREFIX = ".discoverage-staging-"
_JOURNAL = "journal.json"
_LOCK = "lock"
_NEW = "new"
_OLD = "old"
#: When this process (near enough) started: without locks, a staging folder older than this
#: is one whose writer is gone.
_STARTED = time.time()

log = logging.getLogger("discoverage.atomic")


class InterruptedAfterWriting(KeyboardInterrupt):
    """Ctrl-C came while the files were being renamed into place, which it does not
    interrupt: every file was written whole, then this is raised. ``written`` lists them."""

    def __init__(self, written: list[Path]) -> None:
        super().__init__(f"interrupted after writing {', '.join(str(p) for p in written)}")
        self.written = written


def refuse_overwrite(out: Path, names: Iterable[str], force: bool) -> None:
    """Checks that the files ``names`` can be written into the folder ``out`` (checked
    before a long run too, so that the run is not wasted): ``out`` is a folder or can be
    made one; each name is a plain file name whose path is free or a regular file; and,
    unless ``force``, none of them exists yet. Raises :class:`DiscoverageIOError` naming
    the path otherwise. Interrupted writes into ``out`` whose writer is gone are undone
    first (:func:`recover`)."""
    out = Path(out)
    names = list(names)
    recover(out)
    _check_folder(out)
    clashes = []
    for name in names:
        _check_name(out, name)
        path = out / name
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            continue
        except NotADirectoryError:
            continue  # out does not exist yet and a parent of it is a file: _check_folder
        except (OSError, ValueError) as e:
            raise DiscoverageIOError(f"{path}: cannot be an output file: {_reason(e)}") from e
        if not stat.S_ISREG(st.st_mode):
            raise DiscoverageIOError(
                f"{path}: is {_kind(st.st_mode)}, not a regular file; only regular files are "
                "replaced (with or without --force): choose another output path"
            )
        clashes.append(name)
    if len(clashes) == 1 and not force:  # the file itself, not only its folder
        raise DiscoverageIOError(
            f"{out / clashes[0]}: exists; would overwrite it (from an earlier run); "
            "pass --force to replace it or choose another --out"
        )
    if clashes and not force:
        raise DiscoverageIOError(
            f"{out}: would overwrite {', '.join(clashes)} from an earlier run; "
            "pass --force to replace them or choose another --out"
        )


def write_outputs(out: Path, files: Mapping[str, str | bytes], force: bool) -> list[Path]:
    """Writes every file into the folder ``out`` (made if missing), or none: see the module
    documentation for what is guaranteed. Text is written as UTF-8, bytes as they are.
    Returns the paths written. Raises :class:`DiscoverageIOError` when the files cannot be
    written (the folder then holds the earlier run), :class:`KeyboardInterrupt` when Ctrl-C
    came before the renames (nothing was written) and :class:`InterruptedAfterWriting`
    when it came during them (everything was written)."""
    out = Path(out)
    refuse_overwrite(out, files, force)
    _make_folder(out)
    try:
        staging = _Staging.create(out)
    except OSError as e:
        raise DiscoverageIOError(f"{out}: cannot write the results: {_reason(e)}") from e
    try:
        identities = staging.write(files)
    except BaseException as e:
        staging.discard()
        if isinstance(e, OSError):
            raise DiscoverageIOError(f"{out}: cannot write the results: {_reason(e)}") from e
        raise
    written = [out / name for name in files]
    failure: BaseException | None = None
    undone = True  # whether a failed write was undone whole
    with _interrupts_held() as held:
        plan: Plan = {}
        try:
            plan = {
                name: (*identity, os.path.lexists(out / name))
                for name, identity in identities.items()
            }
            staging.write_journal(plan)
            for name in files:
                _move_into_place(out, staging.path, name)
            _fsync_folder(out)
            staging.close_journal()  # the commit: from here on, nothing is undone
        except BaseException as e:
            failure = e
            left = _roll_back(out, staging.path, plan)
            if left:
                undone = False
                staging.release()  # kept, with its journal, for the next run to restore
                failure = DiscoverageIOError(
                    f"{out}: cannot write the results: {_reason(e)}; and the earlier files "
                    f"could not all be put back: {'; '.join(left)}. The next discoverage "
                    f"command writing into {out} puts them back."
                )
                failure.__cause__ = e
            else:
                staging.discard()
        else:
            staging.discard()
    if failure is not None:
        if held.interrupted and undone and not isinstance(failure, KeyboardInterrupt):
            try:
                held.deliver(None)  # the Ctrl-C, after the rollback: nothing was written
            except BaseException as interrupt:
                raise interrupt from failure
        if isinstance(failure, OSError) and not isinstance(failure, DiscoverageIOError):
            raise DiscoverageIOError(
                f"{out}: cannot write the results: {_reason(failure)}; the earlier files "
                "are back in place"
            ) from failure
        raise failure
    if held.interrupted:
        held.deliver(written)
    return written


def recover(out: Path) -> list[str]:
    """Undoes the interrupted writes into the folder ``out`` whose writer is gone (killed,
    or the machine lost power, during the renames): each earlier file is put back, each new
    file that had replaced nothing is removed, and the staging folder is removed. Staging
    folders of writers still at work are left alone. Returns (and logs as warnings) what was
    done; an empty list when there was nothing to do."""
    out = Path(out)
    try:
        entries = [e for e in os.scandir(out) if e.name.startswith(STAGING_PREFIX)]
    except (OSError, ValueError):
        return []  # no folder (yet), or not one: nothing of ours in it
    done: list[str] = []
    for entry in entries:
        if not entry.is_dir(follow_symlinks=False):
            continue
        path = Path(entry.path)
        lock = _lock_if_abandoned(path)
        if lock is None:
            continue  # its writer is at work
        try:
            journal = _read_journal(path)
            restored, removed, left = _undo(out, path, journal)
            if left:
                done.append(
                    f"{out}: an interrupted write left {path.name}, which could not be "
                    f"undone yet: {'; '.join(left)}"
                )
                continue
            shutil.rmtree(path, ignore_errors=True)
            if journal is None:
                done.append(
                    f"{out}: removed {path.name}, left by an interrupted write that had no "
                    "renames to undo"
                )
            else:
                what = []
                if restored:
                    what.append(f"restored the earlier {', '.join(restored)}")
                if removed:
                    what.append(f"removed the new {', '.join(removed)}")
                done.append(
                    f"{out}: undid a write interrupted during its renames "
                    f"({'; '.join(what) or 'nothing had been renamed yet'}); removed {path.name}"
                )
        finally:
            if lock >= 0:
                os.close(lock)
    for message in done:
        log.warning("discoverage: %s", message)
    return done


# --------------------------------------------------------------------------------------------
# Checks of the output paths
# --------------------------------------------------------------------------------------------


def _check_name(out: Path, name: str) -> None:
    if (
        not isinstance(name, str)
        or name in ("", ".", "..")
        or "/" in name
        or "\0" in name
        or (os.altsep is not None and os.altsep in name)
        or os.sep in name
        or name.startswith(STAGING_PREFIX)
    ):
        raise DiscoverageIOError(f"{out}: {name!r} is not a file name for an output file")


def _check_folder(out: Path) -> None:
    """``out`` is a folder, or the nearest existing folder above it is one (it can be made)."""
    probe = out
    while True:
        try:
            st = os.stat(probe)
        except FileNotFoundError:
            if probe.parent == probe:
                return
            probe = probe.parent
            continue
        except NotADirectoryError as e:
            raise DiscoverageIOError(
                f"{out}: cannot be an output folder: a part of the path is a file, not a folder"
            ) from e
        except (OSError, ValueError) as e:
            raise DiscoverageIOError(f"{out}: cannot be an output folder: {_reason(e)}") from e
        if not stat.S_ISDIR(st.st_mode):
            what = "it" if probe == out else f"{probe}"
            raise DiscoverageIOError(
                f"{out}: cannot be an output folder: {what} is {_kind(st.st_mode)}"
            )
        return


def _make_folder(out: Path) -> None:
    missing = []
    probe = out
    while not probe.exists() and probe.parent != probe:
        missing.append(probe)
        probe = probe.parent
    try:
        out.mkdir(parents=True, exist_ok=True)
        for folder in reversed(missing):
            _fsync_folder(folder.parent)  # the new folder's name is on the disk too
    except OSError as e:
        raise DiscoverageIOError(f"{out}: cannot create the output folder: {_reason(e)}") from e


def _kind(mode: int) -> str:
    if stat.S_ISREG(mode):
        return "a file"
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a named pipe"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "something other than a regular file"


def _reason(e: BaseException) -> str:
    if isinstance(e, OSError) and e.strerror and not isinstance(e, DiscoverageIOError):
        return e.strerror
    return str(e)


# --------------------------------------------------------------------------------------------
# The staging folder
# --------------------------------------------------------------------------------------------

#: (st_dev, st_ino) of each staged file, by name: how its rename is recognised afterwards.
Identities = dict[str, tuple[int, int]]
#: The journal: by name, the staged file's (st_dev, st_ino) and whether an earlier file had
#: the name.
Plan = dict[str, tuple[int, int, bool]]


class _Staging:
    """A staging folder in ``out``: ``new/`` (the staged files), ``old/`` (the earlier
    files moved aside), ``journal.json`` (written before the first rename) and ``lock``
    (held while the writer lives)."""

    def __init__(self, path: Path, lock: int | None) -> None:
        self.path = path
        self.lock = lock

    @classmethod
    def create(cls, out: Path) -> _Staging:
        path = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=out))
        try:
            lock = _take_lock(path)
            (path / _NEW).mkdir()
            (path / _OLD).mkdir()
        except BaseException:
            shutil.rmtree(path, ignore_errors=True)
            raise
        return cls(path, lock)

    def write(self, files: Mapping[str, str | bytes]) -> Identities:
        identities: Identities = {}
        for name, content in files.items():
            target = self.path / _NEW / name
            fd = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _BINARY, 0o666)
            try:
                f: IO[Any] = (
                    os.fdopen(fd, "wb")
                    if isinstance(content, bytes)
                    else os.fdopen(fd, "w", encoding="utf-8", newline="")
                )
            except BaseException:
                os.close(fd)
                raise
            with f:
                f.write(content)
                f.flush()
                os.fsync(f.fileno())
                st = os.fstat(f.fileno())
            identities[name] = (st.st_dev, st.st_ino)
        _fsync_folder(self.path / _NEW)
        return identities

    def write_journal(self, plan: Plan) -> None:
        """Says which files are about to be renamed: from here on, a crash is undone by the
        next run."""
        text = json.dumps(
            {"pid": os.getpid(), "files": [[n, d, i, e] for n, (d, i, e) in plan.items()]}
        )
        fd = os.open(self.path / _JOURNAL, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _BINARY, 0o600)
        try:
            os.write(fd, text.encode("utf-8"))
            os.fsync(fd)
        finally:
            os.close(fd)
        _fsync_folder(self.path)

    def close_journal(self) -> None:
        """Every file is in place: without the journal, a later run undoes nothing (the
        earlier files in ``old/`` are then removed with the folder)."""
        os.unlink(self.path / _JOURNAL)
        _fsync_folder(self.path)

    def discard(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)
        self.release()

    def release(self) -> None:
        if self.lock is not None:
            os.close(self.lock)
            self.lock = None


_BINARY = getattr(os, "O_BINARY", 0)


#: What ``flock`` fails with on a file system without locks (some network file systems):
#: staging folders there are judged by age.
_NO_LOCKS = {errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EINVAL}


def _take_lock(path: Path) -> int | None:
    """Creates and locks ``path/lock`` (POSIX); the lock goes when the process does. None
    where there are no locks (the folder is then judged by age)."""
    if fcntl is None:  # pragma: no cover - not POSIX
        return None
    fd = os.open(path / _LOCK, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        os.close(fd)
        if e.errno in _NO_LOCKS:
            os.unlink(path / _LOCK)
            return None
        raise
    except BaseException:
        os.close(fd)
        raise
    return fd


def _lock_if_abandoned(path: Path) -> int | None:
    """When the writer of the staging folder ``path`` is gone, a descriptor holding its
    lock (-1: no lock to hold); None when it is at work (or the folder went away)."""

    def by_age() -> int | None:
        try:
            return None if os.stat(path).st_mtime >= _STARTED else -1
        except OSError:
            return None

    if fcntl is None:  # pragma: no cover - not POSIX
        return by_age()
    try:
        fd = os.open(path / _LOCK, os.O_RDWR)
    except FileNotFoundError:
        return by_age()  # killed between making the folder and locking it
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        os.close(fd)
        return by_age() if e.errno in _NO_LOCKS else None  # else: locked, at work
    return fd


def _read_journal(path: Path) -> Plan | None:
    """The journal of the staging folder ``path``; None when there is none (the renames
    never began, or all of them were done)."""
    try:
        text = (path / _JOURNAL).read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    try:
        files = json.loads(text)["files"]
        return {str(n): (int(d), int(i), bool(e)) for n, d, i, e in files}
    except (ValueError, KeyError, TypeError):
        # Cut short by a crash while it was written: no rename had begun.
        return None


# --------------------------------------------------------------------------------------------
# Renames, and undoing them
# --------------------------------------------------------------------------------------------


def _move_into_place(out: Path, staging: Path, name: str) -> None:
    final = out / name
    try:
        st: os.stat_result | None = os.lstat(final)
    except FileNotFoundError:
        st = None
    if st is not None:
        if not stat.S_ISREG(st.st_mode):
            raise DiscoverageIOError(f"{final}: is {_kind(st.st_mode)}, not a regular file")
        os.replace(final, staging / _OLD / name)
    os.replace(staging / _NEW / name, final)


def _roll_back(out: Path, staging: Path, plan: Plan) -> list[str]:
    """Undoes the renames of a failed write; what could not be undone (empty: all was)."""
    _, _, left = _undo(out, staging, plan)
    with contextlib.suppress(OSError):
        _fsync_folder(out)
    return left


def _undo(out: Path, staging: Path, plan: Plan | None) -> tuple[list[str], list[str], list[str]]:
    """Puts the folder ``out`` back as it was before the renames of ``staging``, judging
    each name by what is on the disk (so it can be repeated, and works after a crash):
    an earlier file moved aside goes back, a new file placed where there was none goes.
    Returns the names restored, the names removed, and what could not be done."""
    restored: list[str] = []
    removed: list[str] = []
    left: list[str] = []
    for name, (dev, ino, earlier) in (plan or {}).items():
        final = out / name
        aside = staging / _OLD / name
        try:
            now = _identity(final)
            ours = now == (dev, ino)
            if os.path.lexists(aside):
                if ours or now is None:
                    os.replace(aside, final)
                    restored.append(name)
                else:
                    left.append(f"{final} was changed since; the earlier file is kept at {aside}")
            elif ours and not earlier:
                os.unlink(final)
                removed.append(name)
            elif ours:
                left.append(f"{final}: the earlier file is missing; the new one is kept")
        except OSError as e:
            left.append(f"{final}: {_reason(e)} (the earlier file, if any, is at {aside})")
    return restored, removed, left


def _identity(path: Path) -> tuple[int, int] | None:
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    return (st.st_dev, st.st_ino)


def _fsync_folder(path: Path) -> None:
    """Makes the names in the folder ``path`` durable (POSIX; elsewhere a no-op)."""
    if os.name == "nt":  # pragma: no cover - folders cannot be opened there
        return
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError as e:
        if e.errno not in (errno.EINVAL, errno.ENOTSUP, errno.EBADF):
            raise  # some file systems cannot sync a folder, and need not
    finally:
        os.close(fd)


# --------------------------------------------------------------------------------------------
# Ctrl-C held back during the renames
# --------------------------------------------------------------------------------------------

Handler = Union[Callable[[int, Any], Any], int, None]


class _Held:
    """The SIGINT handler in force before, and whether a SIGINT came meanwhile."""

    def __init__(self, previous: Handler) -> None:
        self.previous = previous
        self.interrupted = False

    def deliver(self, written: list[Path] | None) -> None:
        """Acts on the held-back SIGINT as the handler in force would have. Python's
        default raises :class:`InterruptedAfterWriting` when the files were written, else
        :class:`KeyboardInterrupt`."""
        previous = self.previous
        if previous is signal.default_int_handler:
            if written is not None:
                raise InterruptedAfterWriting(written)
            raise KeyboardInterrupt
        if callable(previous):
            previous(signal.SIGINT, None)
        elif previous == signal.SIG_DFL:
            signal.raise_signal(signal.SIGINT)


@contextlib.contextmanager
def _interrupts_held() -> Iterator[_Held]:
    """Holds SIGINT back: a Ctrl-C inside the block is recorded, not raised (in the main
    thread, the only one Python raises it in; whichever thread the signal lands on, Python
    runs the handler there). Nothing is held where no Python handler can be replaced (not
    the main thread, or a handler installed outside Python)."""
    held = _Held(None)
    if threading.current_thread() is not threading.main_thread():
        yield held
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous is None or previous == signal.SIG_IGN:
        yield held
        return
    held.previous = previous

    def record(signum: int, frame: Any) -> None:
        held.interrupted = True

    try:
        signal.signal(signal.SIGINT, record)
    except (ValueError, OSError):  # pragma: no cover - not the main interpreter
        yield _Held(None)
        return
    try:
        yield held
    finally:
        signal.signal(signal.SIGINT, previous)
