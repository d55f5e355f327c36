"""Headless chromium driven over the DevTools protocol, shared by the browser tests.

Chromium's own `--screenshot` mode cannot wait for a page to settle nor see console messages, so the tests
start a fresh chromium (own profile folder, DevTools on a free port) and talk to its one page over a
websocket (websocket-client). Events that arrive while waiting for a reply are kept, so a test can look at
console errors and dialogs afterwards; a JavaScript dialog is accepted at once so it never blocks the page.
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
import pytest

CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars", "--mute-audio",
)  # fmt: skip
SOFTWARE_WEBGL_FLAGS = ("--use-angle=swiftshader", "--enable-unsafe-swiftshader")
"""WebGL without a GPU (the Rerun web viewer needs it)."""


def chromium_path() -> str | None:
    """The chromium binary on PATH, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def require_chromium() -> str:
    """The chromium binary; skips the test where there is none."""
    binary = chromium_path()
    if binary is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    return binary


class DevTools:
    """One page of a headless chromium over its DevTools websocket; events are kept as they arrive."""

    def __init__(self, ws_url: str, timeout_s: float = 30.0) -> None:
        import websocket

        self.ws = websocket.create_connection(ws_url, timeout=timeout_s, suppress_origin=True)
        self.next_id = 0
        self.events: list[dict] = []

    def call(self, method: str, **params: object) -> dict:
        """Send one command and return its result; events that come first go to `events`."""
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            message = json.loads(self.ws.recv())
            if message.get("id") == self.next_id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            if "method" in message:
                self.events.append(message)
                if message["method"] == "Page.javascriptDialogOpening":  # never leave a dialog blocking
                    self.ws.send(json.dumps({"id": 0, "method": "Page.handleJavaScriptDialog",
                                             "params": {"accept": True}}))  # fmt: skip

    def evaluate(self, expression: str) -> object:
        """The value of a JavaScript expression in the page."""
        return self.call("Runtime.evaluate", expression=expression, returnByValue=True)["result"].get("value")

    def screenshot(self) -> bytes:
        """The page as PNG bytes."""
        return base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.ws.close()


def png_pixels(png: bytes) -> np.ndarray:
    """A PNG's pixels as an H × W × 3 uint8 array."""
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def stop_process_group(proc: subprocess.Popen, sig: int = signal.SIGTERM, timeout_s: float = 10.0) -> None:
    """Send `sig` to the process group of `proc` (started with start_new_session), SIGKILL if it lingers."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, sig)
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


@contextlib.contextmanager
def headless_chromium(width: int, height: int, *, extra_flags: Iterable[str] = (),
                      domains: Iterable[str] = ("Page",), timeout_s: float = 30.0,
                      profile_prefix: str = "brec-chromium-") -> Iterator[DevTools]:  # fmt: skip
    """A fresh headless chromium (own profile folder) and a DevTools connection to its one page.

    `domains` are enabled (events of e.g. "Runtime" and "Log" then land in `events`) and the page's
    viewport is set to width × height. Skips the test where chromium is not installed.
    """
    binary = require_chromium()
    profile = tempfile.mkdtemp(prefix=profile_prefix)
    port_file = Path(profile) / "DevToolsActivePort"
    proc = subprocess.Popen(
        [binary, *CHROMIUM_FLAGS, *extra_flags, f"--user-data-dir={profile}", "--remote-debugging-port=0",
         "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    tools = None
    try:
        deadline = time.monotonic() + 30
        while not (port_file.is_file() and port_file.read_text().strip()):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("chromium did not start its DevTools server")
            time.sleep(0.1)
        port = int(port_file.read_text().splitlines()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as response:
            pages = [t for t in json.load(response) if t.get("type") == "page"]
        tools = DevTools(pages[0]["webSocketDebuggerUrl"], timeout_s=timeout_s)
        for domain in domains:
            tools.call(f"{domain}.enable")
        tools.call(
            "Emulation.setDeviceMetricsOverride",
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=False,
        )
        yield tools
    finally:
        if tools is not None:
            tools.close()
        stop_process_group(proc)
        shutil.rmtree(profile, ignore_errors=True)
