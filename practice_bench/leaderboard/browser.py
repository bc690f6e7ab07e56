"""Headless Chromium driven over the DevTools protocol on a pipe: the page checked as people see it.

Chromium (Debian's package ``chromium``) is started with ``--remote-debugging-pipe``: it reads
protocol commands from file descriptor 3 and writes answers and events to 4, each message JSON
ended by a NUL byte, so no port is opened and nothing but the standard library is needed. Every
request the page makes is recorded (``Network.requestWillBeSent``), which is how the tests know
that nothing left the machine. The flags keep Chromium from its own traffic (component updates,
sync, background networking) and resolve no host name at all.
"""

from __future__ import annotations

import base64
import contextlib
import fcntl
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = (
    "--headless",
    "--no-sandbox",  # root in CI: Chromium refuses its own sandbox there
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--host-resolver-rules=MAP * ~NOTFOUND",  # no host name resolves: nothing can leave
    "--hide-scrollbars",
    "--remote-debugging-pipe",
)
TIMEOUT_S = 30.0
WIDTH = 1280


class BrowserError(RuntimeError):
    """Chromium did not start, answer or load the page in time."""


def find_chromium() -> tuple[str | None, str]:
    """Chromium's path, or None and why not."""
    for name in NAMES:
        path = shutil.which(name)
        if path:
            return path, f"Chromium at {path}"
    return None, "Chromium is not installed (apt-get install chromium)"


class Chromium:
    """One headless Chromium with one page (a context manager)."""

    def __init__(self, path: str, timeout_s: float = TIMEOUT_S) -> None:
        self.timeout_s = timeout_s
        self.profile = tempfile.mkdtemp(prefix="practice_bench_chromium_")
        to_browser, self._commands = os.pipe()
        self._answers, from_browser = os.pipe()

        def onto_3_and_4() -> None:
            # Copied above 4 first: a pipe's end may be 3 or 4 already, and dup2 onto itself
            # would keep its close-on-exec flag (dup2 onto another number clears it).
            read_end = fcntl.fcntl(to_browser, fcntl.F_DUPFD, 5)
            write_end = fcntl.fcntl(from_browser, fcntl.F_DUPFD, 5)
            os.dup2(read_end, 3)
            os.dup2(write_end, 4)

        self.process = subprocess.Popen(
            [path, *FLAGS, f"--user-data-dir={self.profile}", f"--window-size={WIDTH},900"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=onto_3_and_4,
            close_fds=False,  # fds 3 and 4 must reach Chromium; every other pipe end is CLOEXEC
        )
        os.close(to_browser)
        os.close(from_browser)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict[str, Any]] = []
        self.session: str | None = None

    def __enter__(self) -> Chromium:
        target = self.call("Target.createTarget", {"url": "about:blank"}, session=False)
        attached = self.call(
            "Target.attachToTarget", {"targetId": target["targetId"], "flatten": True}, False
        )
        self.session = attached["sessionId"]
        for domain in ("Page", "Network", "Runtime"):
            self.call(f"{domain}.enable")
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        try:
            if self.process.poll() is None:
                self.call("Browser.close", session=False)
                self.process.wait(10)
        except (BrowserError, OSError, subprocess.TimeoutExpired):
            self.process.kill()
            self.process.wait()
        finally:
            for end in (self._commands, self._answers):
                with contextlib.suppress(OSError):  # closed already
                    os.close(end)
            shutil.rmtree(self.profile, ignore_errors=True)

    def _read(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError(f"Chromium did not answer within {self.timeout_s:g} s")
            ready, _, _ = select.select([self._answers], [], [], left)
            if ready:
                chunk = os.read(self._answers, 1 << 16)
                if not chunk:
                    raise BrowserError("Chromium closed its pipe (it crashed or did not start)")
                self._buffer += chunk
        message, _, self._buffer = self._buffer.partition(b"\0")
        found: dict[str, Any] = json.loads(message)
        return found

    def call(self, method: str, params: dict[str, Any] | None = None, session: bool = True) -> Any:
        """Send a protocol command and wait for its answer; events met meanwhile are kept."""
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params or {}}
        if session and self.session:
            message["sessionId"] = self.session
        try:
            os.write(self._commands, json.dumps(message).encode() + b"\0")
        except BrokenPipeError:
            raise BrowserError("Chromium closed its pipe (it crashed or did not start)") from None
        deadline = time.monotonic() + self.timeout_s
        while True:
            answer = self._read(deadline)
            if answer.get("id") == self._next_id:
                if "error" in answer:
                    raise BrowserError(f"{method}: {answer['error'].get('message')}")
                return answer.get("result", {})
            self.events.append(answer)

    def open(self, url: str) -> None:
        """Load ``url`` and wait for its load event (images included)."""
        self.events.clear()
        self.call("Page.navigate", {"url": url})
        deadline = time.monotonic() + self.timeout_s
        while not any(event.get("method") == "Page.loadEventFired" for event in self.events):
            self.events.append(self._read(deadline))

    def evaluate(self, expression: str) -> Any:
        """The JSON value of a JavaScript expression in the page (awaited if a promise)."""
        result = self.call(
            "Runtime.evaluate",
            {"expression": expression, "returnByValue": True, "awaitPromise": True},
        )
        if "exceptionDetails" in result:
            detail = result["exceptionDetails"]
            text = detail.get("exception", {}).get("description") or detail.get("text")
            raise BrowserError(f"JavaScript failed: {text}")
        return result["result"].get("value")

    def requests(self) -> list[str]:
        """Every URL the page has requested since it was opened."""
        return [
            event["params"]["request"]["url"]
            for event in self.events
            if event.get("method") == "Network.requestWillBeSent"
        ]

    def screenshot(self, path: Path, max_height: int = 4000) -> Path:
        """The page as a PNG, WIDTH pixels wide and as tall as it is (at most ``max_height``)."""
        size = self.call("Page.getLayoutMetrics")["cssContentSize"]
        height = min(int(size["height"]) + 1, max_height)
        self.call(
            "Emulation.setDeviceMetricsOverride",
            {"width": WIDTH, "height": height, "deviceScaleFactor": 1, "mobile": False},
        )
        shot = self.call(
            "Page.captureScreenshot",
            {
                "format": "png",
                "captureBeyondViewport": True,
                "clip": {"x": 0, "y": 0, "width": WIDTH, "height": height, "scale": 1},
            },
        )
        data = base64.b64decode(shot["data"])
        from practice_bench.results import atomic_write

        atomic_write(Path(path), lambda temporary: temporary.write_bytes(data))
        return Path(path)


def screenshot(chromium: str, page: Path, path: Path) -> Path:
    """Open ``page`` from file:// and save what Chromium shows as ``path``."""
    with Chromium(chromium) as browser:
        browser.open(Path(page).resolve().as_uri())
        return browser.screenshot(path)
