"""A headless Chromium driven over the DevTools protocol on a loopback port, for the
viewer's tests and its load-time measurement (``docs/figures.md``). Not part of the API.

Needs Debian's ``chromium`` (``apt-get install chromium``) and the PyPI package
``websocket-client`` (in the ``test`` extra). The browser listens on 127.0.0.1 only, with a
profile of its own in a temporary folder, and is ended when the session closes.
"""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from typing import Any

__all__ = ["Browser", "chromium_path"]


def chromium_path() -> str | None:
    """The Chromium program, or None when none is installed."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


class Browser:
    """One headless Chromium with one page. ``errors`` collects what the page reported as
    an error: uncaught exceptions, ``console.error`` and the browser's own error log."""

    def __init__(self, width: int = 1200, height: int = 900, timeout: float = 60.0) -> None:
        import websocket  # websocket-client

        program = chromium_path()
        if program is None:
            raise RuntimeError("no chromium found: apt-get install chromium")
        self._profile = tempfile.mkdtemp(prefix="discoverage-chromium-")
        # the browser's log into a file, not a pipe nobody reads (a full pipe blocks it)
        self._log = open(os.path.join(self._profile, "stderr.log"), "w+", encoding="utf-8")
        self._proc = subprocess.Popen(
            [
                program,
                "--headless=new",
                "--no-sandbox",
                "--disable-gpu",
                "--no-first-run",
                "--no-default-browser-check",
                "--disable-extensions",
                "--disable-background-networking",
                "--remote-debugging-address=127.0.0.1",
                "--remote-debugging-port=0",
                f"--user-data-dir={self._profile}",
                f"--window-size={width},{height}",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=self._log,
        )
        self.timeout = timeout
        self.errors: list[str] = []
        self._id = 0
        try:
            port = self._read_port()
            self._ws = websocket.create_connection(
                self._page_socket(port), timeout=timeout, suppress_origin=True
            )
            self.call("Runtime.enable")
            self.call("Log.enable")
            self.call("Page.enable")
        except BaseException:
            self.close()
            raise

    def _read_port(self) -> int:
        path = os.path.join(self._profile, "DevToolsActivePort")
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            if self._proc.poll() is not None:
                self._log.seek(0)
                raise RuntimeError(f"chromium exited at start: {self._log.read()[-2000:]}")
            try:
                with open(path, encoding="ascii") as f:
                    first = f.readline().strip()
                if first:
                    return int(first)
            except (OSError, ValueError):
                pass
            time.sleep(0.05)
        raise RuntimeError("chromium did not open its DevTools port")

    def _page_socket(self, port: int) -> str:
        import urllib.request

        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
                targets = json.loads(r.read().decode("utf-8"))
            pages = [t for t in targets if t.get("type") == "page"]
            if pages:
                url = str(pages[0]["webSocketDebuggerUrl"])
                if not re.match(r"^ws://127\.0\.0\.1:\d+/", url):
                    raise RuntimeError(f"unexpected DevTools address {url}")
                return url
            time.sleep(0.05)
        raise RuntimeError("chromium opened no page")

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        """One DevTools command; its result. Events that arrive meanwhile are read for
        errors."""
        self._id += 1
        mine = self._id
        self._ws.send(json.dumps({"id": mine, "method": method, "params": params}))
        while True:
            message = json.loads(self._ws.recv())
            if message.get("id") == mine:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                result: dict[str, Any] = message.get("result", {})
                return result
            self._event(message)

    def _event(self, message: dict[str, Any]) -> None:
        method = message.get("method")
        params = message.get("params", {})
        if method == "Runtime.exceptionThrown":
            details = params.get("exceptionDetails", {})
            text = details.get("exception", {}).get("description") or details.get("text")
            self.errors.append(f"exception: {text}")
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            args = [str(a.get("value", a.get("description", ""))) for a in params.get("args", [])]
            self.errors.append("console.error: " + " ".join(args))
        elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
            self.errors.append("log: " + str(params["entry"].get("text")))

    def open(self, url: str) -> None:
        """Loads ``url`` and waits for its load event."""
        self.call("Page.navigate", url=url)
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            message = json.loads(self._ws.recv())
            if message.get("method") == "Page.loadEventFired":
                return
            self._event(message)
        raise RuntimeError(f"{url} did not load")

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression (awaited when it is a promise)."""
        out = self.call(
            "Runtime.evaluate", expression=expression, awaitPromise=True, returnByValue=True
        )
        if "exceptionDetails" in out:
            details = out["exceptionDetails"]
            text = details.get("exception", {}).get("description") or details.get("text")
            raise RuntimeError(f"{expression}: {text}")
        return out.get("result", {}).get("value")

    def screenshot(self) -> bytes:
        """The page's viewport as PNG bytes."""
        data = self.call("Page.captureScreenshot", format="png")["data"]
        return base64.b64decode(data)

    def close(self) -> None:
        """Ends the browser (only the process this session started) and removes its
        profile."""
        ws = getattr(self, "_ws", None)
        if ws is not None:
            try:
                ws.close()
            except Exception:
                pass
        if self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        self._log.close()
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
