"""The real web viewer shows the recording: `brec-inspect LOG --web`, opened in headless chromium.

Chromium's own `--screenshot` mode often catches the viewer's loading splash, so the page is driven over
the DevTools protocol: load, then take screenshots until two in a row are the same (the frame is stable),
then check the plot area is not one flat colour. The screenshot is kept under artifacts/.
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
import sys
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
    "--hide-scrollbars", "--mute-audio",
)  # fmt: skip


def chromium_path() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


class DevTools:
    """The few DevTools-protocol calls a screenshot needs, over one page's websocket."""

    def __init__(self, ws_url: str) -> None:
        import websocket

        self.ws = websocket.create_connection(ws_url, timeout=60, suppress_origin=True)
        self.next_id = 0

    def call(self, method: str, **params: object) -> dict:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            message = json.loads(self.ws.recv())
            if message.get("id") == self.next_id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})

    def screenshot(self) -> bytes:
        return base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.ws.close()


@contextlib.contextmanager
def headless_chromium(width: int, height: int) -> Iterator[DevTools]:
    """A fresh headless chromium (own profile folder) and a DevTools connection to its one page."""
    binary = chromium_path()
    assert binary is not None
    profile = tempfile.mkdtemp(prefix="brec-chromium-")
    port_file = Path(profile) / "DevToolsActivePort"
    proc = subprocess.Popen(
        [binary, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0",
         f"--window-size={width},{height}", "about:blank"],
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
        tools = DevTools(pages[0]["webSocketDebuggerUrl"])
        tools.call("Page.enable")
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
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        shutil.rmtree(profile, ignore_errors=True)


def stable_screenshot(tools: DevTools, url: str, timeout_s: float = 150.0, settle_s: float = 2.0) -> bytes:
    """Load `url` and return the first screenshot equal to the one taken `settle_s` earlier."""
    tools.call("Page.navigate", url=url)
    deadline = time.monotonic() + timeout_s
    time.sleep(settle_s * 2)
    previous = tools.screenshot()
    while time.monotonic() < deadline:
        time.sleep(settle_s)
        current = tools.screenshot()
        if current == previous and _pixels(current).std() > 1.0:
            return current
        previous = current
    raise AssertionError(f"the viewer frame did not settle within {timeout_s:.0f} s")


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.float64)


def capture_viewer(rrd_or_log: Path, out: Path, width: int = 1600, height: int = 1000,
                   extra_args: tuple[str, ...] = ()) -> tuple[np.ndarray, int | None]:  # fmt: skip
    """Run `brec-inspect LOG --web` (or serve an .rrd), screenshot the page once stable, save it to `out`.

    Returns the screenshot's pixels (H × W × 3) and the exit code of `brec-inspect` after Ctrl-C (None for
    an .rrd served directly).
    """
    if rrd_or_log.suffix == ".rrd":
        from brec_inspect.views.launch import start_web_viewer

        viewer = start_web_viewer(rrd_or_log)
        url, stop = viewer.url, lambda: viewer.stop()
    else:
        url, stop = _start_cli_web(rrd_or_log, extra_args)
    try:
        with headless_chromium(width, height) as tools:
            png = stable_screenshot(tools, url)
    finally:
        code = stop()
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(png)
    return _pixels(png), code


def _start_cli_web(log: Path, extra_args: tuple[str, ...]):
    """`brec-inspect LOG --web` as a user runs it; returns the URL it printed and how to stop it."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "brec_inspect", str(log), "--web", *extra_args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO, start_new_session=True,
        env={**os.environ, "DISPLAY": "", "WAYLAND_DISPLAY": ""},
    )  # fmt: skip

    def stop() -> int:
        """Ctrl-C, as a user stops it (the whole process group, as a terminal sends it)."""
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        return proc.returncode

    assert proc.stdout is not None
    deadline = time.monotonic() + 120
    for line in proc.stdout:
        if "http://127.0.0.1:" in line:
            return line[line.index("http://") :].strip(), stop
        if time.monotonic() > deadline:
            break
    stop()
    raise AssertionError(f"no URL printed; stderr: {proc.stderr.read() if proc.stderr else ''}")


@pytest.mark.browser
@pytest.mark.slow
def test_web_viewer_renders_the_l_demonstration(artifacts: Path) -> None:
    if chromium_path() is None:
        pytest.skip("chromium is not installed (apt-get install chromium)")
    log = REPO / "sample_logs" / "l_demonstration.csv"
    if not log.is_file():
        pytest.skip("sample_logs/l_demonstration.csv not generated yet")
    from brec_inspect.models.library import default_library_path

    if not default_library_path().is_file():
        pytest.skip("the default skill library is not built yet")
    # 1280 × 800: software rendering in chromium costs ~1 s a frame at larger sizes on this machine.
    pixels, exit_code = capture_viewer(log, artifacts / "viewer_l_demonstration.png", width=1280, height=800)
    assert exit_code == 0, "brec-inspect --web did not stop cleanly on Ctrl-C"
    height, width, _ = pixels.shape
    # The plot area (left three quarters, below the top bar) is not the flat splash / loading screen:
    plot_area = pixels[int(0.08 * height) : int(0.9 * height), : int(0.7 * width)]
    assert plot_area.std() > 10.0
    distinct = np.unique(plot_area.reshape(-1, 3).astype(np.uint8), axis=0)
    assert len(distinct) > 200, f"only {len(distinct)} distinct colours: still the splash screen?"
    # The skill colours of the lanes and curves are on screen (FLW blue, FRW vermillion).
    from brec_inspect.colors import skill_color

    for skill in ("FLW", "FRW"):
        rgb = np.array(skill_color(skill), dtype=np.float64)
        near = np.all(np.abs(plot_area - rgb) < 12, axis=-1)
        assert near.sum() > 200, f"{skill} colour {tuple(rgb)} barely on screen ({near.sum()} px)"
