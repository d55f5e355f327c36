"""The real web viewer shows the recording: `brec-inspect LOG --web`, opened in headless chromium.

Chromium's own `--screenshot` mode often catches the viewer's loading splash, so the page is driven over
the DevTools protocol: load, then take screenshots until two in a row are the same (the frame is stable),
then check the plot area is not one flat colour. The screenshot is kept under artifacts/.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from chromium import (
    SOFTWARE_WEBGL_FLAGS,
    DevTools,
    headless_chromium,
    png_pixels,
    require_chromium,
    stop_process_group,
)

REPO = Path(__file__).resolve().parents[1]


def stable_screenshot(tools: DevTools, url: str, timeout_s: float = 240.0, settle_s: float = 2.0) -> bytes:
    """Load `url` and return the first screenshot equal to the one taken `settle_s` earlier."""
    tools.call("Page.navigate", url=url)
    deadline = time.monotonic() + timeout_s
    time.sleep(settle_s * 2)
    previous = tools.screenshot()
    while time.monotonic() < deadline:
        time.sleep(settle_s)
        current = tools.screenshot()
        if current == previous and _pixels(current).std() > 1.0 and not _welcome_screen(_pixels(current)):
            return current
        previous = current
    raise AssertionError(f"the viewer frame did not settle within {timeout_s:.0f} s")


WELCOME_SELECTION_RGB = (24, 106, 221)
"""The highlight of "Welcome to rerun" in the sources panel, shown until the recording has arrived."""


def _welcome_screen(pixels: np.ndarray) -> bool:
    """Rerun's welcome page (still waiting for the recording: on a loaded machine it can be stable for
    seconds): its sources panel, at the top left, has the welcome entry selected."""
    blue = np.all(np.abs(pixels[66:84, 10:190] - WELCOME_SELECTION_RGB) < 12, axis=-1)
    return bool(blue.mean() > 0.5)


def _pixels(png: bytes) -> np.ndarray:
    return png_pixels(png).astype(np.float64)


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
        with headless_chromium(
            width,
            height,
            extra_flags=(*SOFTWARE_WEBGL_FLAGS, f"--window-size={width},{height}"),
            timeout_s=60,
        ) as tools:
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
            stop_process_group(proc, signal.SIGINT, timeout_s=15)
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


def lane_color(rgb: tuple[int, int, int]) -> np.ndarray:
    """How Rerun's state-timeline lanes draw a colour: 80 % of it over white (measured)."""
    return 0.8 * np.array(rgb, dtype=np.float64) + 0.2 * 255


SIZES = ((1280, 800), (1920, 1080))
"""The smallest screen the layout is made for, and a common desktop one."""


@pytest.mark.browser
@pytest.mark.slow
@pytest.mark.parametrize(("width", "height"), SIZES, ids=[f"{w}x{h}" for w, h in SIZES])
def test_web_viewer_renders_the_l_demonstration(artifacts: Path, width: int, height: int) -> None:
    """The screenshots (artifacts/viewer_l_demonstration_WxH.png) are for looking at: every panel of
    the layout reads at both sizes; this checks what can be checked by pixels."""
    require_chromium()
    log = REPO / "sample_logs" / "l_demonstration.csv"
    if not log.is_file():
        pytest.skip("sample_logs/l_demonstration.csv not generated yet")
    from brec_inspect.models.library import default_library_path

    if not default_library_path().is_file():
        pytest.skip("the default skill library is not built yet")
    out = artifacts / f"viewer_l_demonstration_{width}x{height}.png"
    pixels, exit_code = capture_viewer(log, out, width=width, height=height)
    assert exit_code == 0, "brec-inspect --web did not stop cleanly on Ctrl-C"
    h, w, _ = pixels.shape
    assert (w, h) == (width, height)
    # The timeline column (left 70 %, below the top bar) is not the flat splash / loading screen:
    plot_area = pixels[int(0.06 * h) :, : int(0.68 * w)]
    assert plot_area.std() > 10.0
    distinct = np.unique(plot_area.reshape(-1, 3).astype(np.uint8), axis=0)
    assert len(distinct) > 200, f"only {len(distinct)} distinct colours: still the splash screen?"
    from brec_inspect.colors import skill_color

    # The skill colours of the lanes and curves are on screen (FLW blue, FRW vermillion), and the
    # alternative readings' lanes in the right column too.
    side = pixels[int(0.06 * h) : int(0.6 * h), int(0.71 * w) :]
    for skill in ("FLW", "FRW"):
        rgb = np.array(skill_color(skill), dtype=np.float64)
        near = np.all(np.abs(plot_area - rgb) < 12, axis=-1)
        assert near.sum() > 200, f"{skill} colour {tuple(rgb)} barely on screen ({near.sum()} px)"
    flw = np.all(np.abs(side - lane_color(skill_color("FLW"))) < 12, axis=-1)
    assert flw.sum() > 500, "the alternative readings' lanes are not on screen"
    # The last lane (nothing in sight) is not cut off: its yellow spans show in the bottom rows.
    bottom = pixels[int(0.85 * h) :, : int(0.68 * w)]
    from brec_inspect.views.rerun_recording import QUIET_STATE

    quiet_rgb = lane_color(skill_color(QUIET_STATE, ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")))
    quiet = np.all(np.abs(bottom - quiet_rgb) < 12, axis=-1)
    assert quiet.sum() > 50, "the 'nothing in sight' lane is not on screen"
