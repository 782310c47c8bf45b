"""Headless Chromium for the tests (Debian's `chromium`, which `scripts/test.sh` installs),
driven over the Chrome DevTools Protocol with the `websockets` package: it opens one page,
evaluates JavaScript in it and saves screenshots. Started with the flags a closed network
and a root user need, in a fresh profile; stopped by its pid."""

from __future__ import annotations

import base64
import contextlib
import itertools
import json
import shutil
import subprocess
import time
import urllib.request
from pathlib import Path
from typing import Any

from websockets.sync.client import ClientConnection, connect

CHROMIUM = "chromium"
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--remote-debugging-port=0",
    "--window-size=1280,800",
)
STARTUP = 30.0  # s for Chromium to open its DevTools port


class Browser:
    """Chromium showing `url`, its profile and log in `folder`."""

    def __init__(self, url: str, folder: Path) -> None:
        program = shutil.which(CHROMIUM)
        if program is None:
            raise RuntimeError("no chromium: `bash scripts/test.sh` installs Debian's chromium")
        profile = folder / "chromium-profile"
        profile.mkdir(parents=True)
        self._log = (folder / "chromium.log").open("wb")
        self.process = subprocess.Popen(
            [program, *FLAGS, f"--user-data-dir={profile}", url],
            stdin=subprocess.DEVNULL,
            stdout=self._log,
            stderr=subprocess.STDOUT,
        )
        self._ids = itertools.count(1)
        self._connection = contextlib.ExitStack()
        try:
            self._page = self._connection.enter_context(
                self._connect(profile / "DevToolsActivePort")
            )
            self._loaded(url)
        except BaseException:
            self.close()
            raise

    def _loaded(self, url: str) -> None:
        """Wait until the page has loaded `url`."""
        deadline = time.monotonic() + STARTUP
        loaded = f"location.href === {json.dumps(url)} && document.readyState === 'complete'"
        while not self.evaluate(loaded):
            assert time.monotonic() < deadline, f"chromium did not load {url}"
            time.sleep(0.1)

    def _connect(self, active: Path) -> ClientConnection:
        """The DevTools connection to the page, once Chromium says its port."""
        deadline = time.monotonic() + STARTUP
        while True:
            assert self.process.poll() is None, f"chromium exited {self.process.returncode}"
            assert time.monotonic() < deadline, "chromium opened no DevTools port"
            lines = active.read_text().splitlines() if active.exists() else []
            if lines:
                with urllib.request.urlopen(f"http://127.0.0.1:{lines[0]}/json/list") as answer:
                    targets = json.load(answer)
                pages = [t for t in targets if t.get("type") == "page"]
                if pages:
                    return connect(pages[0]["webSocketDebuggerUrl"], max_size=None)
            time.sleep(0.1)

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        """One DevTools command's result."""
        number = next(self._ids)
        self._page.send(json.dumps({"id": number, "method": method, "params": params}))
        while True:
            answer = json.loads(self._page.recv(timeout=30))
            if answer.get("id") == number:
                assert "error" not in answer, answer["error"]
                return answer["result"]

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        assert "exceptionDetails" not in result, result["exceptionDetails"]
        return result["result"].get("value")

    def screenshot(self, path: Path) -> bytes:
        """Save the page as a PNG at `path`; its bytes."""
        shot = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        path.write_bytes(shot)
        return shot

    def close(self) -> None:
        self._connection.close()
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log.close()

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
