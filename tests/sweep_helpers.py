"""Functions that worker processes of the sweep tests import (a light module, unlike a test
file): records that kill their own process once, and initialisers that spoil a worker."""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path
from typing import Any

import discoverage as dc
from discoverage.sweep import metrics

_calls = 0


def kill_once(marker: str, after: int, result: dc.RunResult) -> dict[str, Any]:
    """The sweep's record (:func:`metrics`), but the first process to call it ``after``
    times (no ``marker`` file yet) creates the marker and dies of SIGKILL, as a worker
    killed by the OS would."""
    global _calls
    _calls += 1
    if _calls < after:
        return metrics(result)
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return metrics(result)
    os.write(fd, str(os.getpid()).encode())
    os.close(fd)
    os.kill(os.getpid(), signal.SIGKILL)
    raise AssertionError("unreachable")  # pragma: no cover


def iterations_only(result: dc.RunResult) -> dict[str, Any]:
    return {"iterations": result.iterations, "end_reason": result.end_reason}


def hide_discoverage() -> None:
    """A process pool's initializer: this worker cannot import discoverage."""
    sys.modules["discoverage"] = None  # type: ignore[assignment]


def write_preload(folder: Path, kind: str) -> str:
    """A Dask worker preload script: ``missing`` hides discoverage, ``version`` makes the
    worker report another discoverage version. Returns its path."""
    body = {
        "missing": "import sys\nsys.modules['discoverage'] = None\n",
        "version": "import discoverage\ndiscoverage.__version__ = '0.0.0+other'\n",
    }[kind]
    path = folder / f"preload_{kind}.py"
    path.write_text(body, encoding="utf-8")
    return str(path)
