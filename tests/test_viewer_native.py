"""`brec-inspect LOG` where there is a display: the bundled native viewer, or the file when it cannot open.

Each test runs the real command (a new process, `run_cli`) on a copy of the sample L-demonstration with
its own viewer port, and with PATH stripped of the virtual environment, as after `make demo` on a machine
where the venv is not activated. A display that does not exist must end in the .rrd beside the log and exit
code 0 within seconds; under Xvfb (Debian's xvfb package) a real viewer window opens where the machine can
render it (Mesa's lavapipe Vulkan driver), and the viewer listens on 127.0.0.1 only.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import SAMPLE_LOGS, run_cli

rr = pytest.importorskip("rerun")

from brec_inspect.views import launch  # noqa: E402

L_DEMO = SAMPLE_LOGS / "l_demonstration.csv"
BARE_PATH = "/usr/local/bin:/usr/bin:/bin"
"""PATH without the virtual environment's bin/ (where the `rerun` shim lies)."""


def _need_pipeline() -> None:
    if not L_DEMO.is_file():
        pytest.skip("sample_logs/l_demonstration.csv not generated yet")
    from brec_inspect.models.library import default_library_path

    if not default_library_path().is_file():
        pytest.skip("the default skill library is not built yet")


def _dead_display() -> str:
    """A display number no X server serves (no socket in /tmp/.X11-unix)."""
    for n in range(90, 200):
        if not Path(f"/tmp/.X11-unix/X{n}").exists() and not Path(f"/tmp/.X{n}-lock").exists():
            return f":{n}"
    pytest.skip("no free display number")


def _listeners(port: int) -> list[str]:
    """Lines of `ss -ltnp` for sockets listening on `port`."""
    out = subprocess.run(["ss", "-ltnp"], capture_output=True, text=True).stdout
    return [ln for ln in out.splitlines() if ln.split()[3:4] and ln.split()[3].endswith(f":{port}")]


def _stop_listener(port: int) -> None:
    """End the viewer a test started on `port` (it runs in its own session, to outlive brec-inspect)."""
    for line in _listeners(port):
        for part in line.split("pid=")[1:]:
            with contextlib.suppress(ProcessLookupError, ValueError):
                os.kill(int(part.split(",")[0]), signal.SIGTERM)


@pytest.fixture
def log_copy(tmp_path: Path) -> Path:
    _need_pipeline()
    log = tmp_path / L_DEMO.name
    shutil.copy(L_DEMO, log)
    return log


def test_the_viewer_is_found_without_the_venv_on_path() -> None:
    executable = Path(launch.rerun_executable())
    assert executable.is_file() and os.access(executable, os.X_OK)
    assert "rerun_cli" in executable.parts  # the binary inside the wheel, not a shim found on PATH


def test_a_dead_display_is_reported_within_seconds() -> None:
    started = time.monotonic()
    with pytest.raises(launch.ViewerUnavailable, match="X server"):
        launch.start_native_viewer(launch.free_port(), env={"DISPLAY": _dead_display(), "PATH": BARE_PATH})
    assert time.monotonic() - started < launch.VIEWER_START_S + launch.VIEWER_SETTLE_S + 2.0


def test_cli_with_a_dead_display_writes_the_recording_and_exits_0(log_copy: Path) -> None:
    port = launch.free_port()
    env = {"DISPLAY": _dead_display(), "WAYLAND_DISPLAY": "", "PATH": BARE_PATH}
    result = run_cli(log_copy, "--port", str(port), env=env, timeout=180)
    assert result.returncode == 0, result.stderr
    rrd = log_copy.with_suffix(".rrd")
    assert rrd.is_file() and rrd.stat().st_size > 10_000
    assert "could not open a window" in result.stdout and "X server" in result.stdout
    assert "Open it with: " in result.stdout and "--web-viewer --bind 127.0.0.1" in result.stdout
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr
    assert not _listeners(port), "a viewer was left running"
    verify = subprocess.run([launch.rerun_executable(), "rrd", "verify", str(rrd)], capture_output=True,
                            text=True, timeout=60)  # fmt: skip
    assert verify.returncode == 0, verify.stderr


@contextlib.contextmanager
def xvfb(width: int = 1920, height: int = 1080) -> Iterator[str]:
    """A virtual X server on a free display; skips where Debian's xvfb is not installed."""
    binary = shutil.which("Xvfb")
    if binary is None:
        pytest.skip("Xvfb is not installed (apt-get install -y xvfb)")
    display = _dead_display()
    server = subprocess.Popen([binary, display, "-screen", "0", f"{width}x{height}x24", "-nolisten", "tcp"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 15
        while not Path(f"/tmp/.X11-unix/X{display[1:]}").exists():
            assert server.poll() is None and time.monotonic() < deadline, "Xvfb did not start"
            time.sleep(0.1)
        yield display
    finally:
        server.terminate()
        server.wait(timeout=10)


def _can_render_without_gpu() -> bool:
    """Mesa's lavapipe (a Vulkan driver on the CPU) is what lets the viewer draw without a GPU."""
    icds = Path("/usr/share/vulkan/icd.d")
    return icds.is_dir() and any(p.name.startswith("lvp_icd") for p in icds.iterdir())


@pytest.mark.slow
def test_cli_under_xvfb_opens_a_native_window(log_copy: Path) -> None:
    port = launch.free_port()
    with xvfb() as display:
        env = {"DISPLAY": display, "WAYLAND_DISPLAY": "", "PATH": BARE_PATH, "XDG_RUNTIME_DIR": ""}
        try:
            result = run_cli(log_copy, "--port", str(port), env=env, timeout=180)
            assert result.returncode == 0, result.stderr
            if not _can_render_without_gpu():
                # Without a GPU and without lavapipe, the viewer cannot draw: the file is the answer.
                assert "could not open a window" in result.stdout, result.stdout
                assert log_copy.with_suffix(".rrd").is_file()
                return
            assert "Sent the recording to the Rerun viewer." in result.stdout, result.stdout
            assert not log_copy.with_suffix(".rrd").exists()
            listening = _listeners(port)
            assert listening and all(" 127.0.0.1:" in f" {ln.split()[3]}" for ln in listening), listening
            if shutil.which("xwininfo") is None:
                pytest.skip("xwininfo (x11-utils) is not installed")
            tree = subprocess.run(["xwininfo", "-root", "-tree"], capture_output=True, text=True,
                                  env={**os.environ, "DISPLAY": display}).stdout  # fmt: skip
            assert '"Rerun"' in tree, tree
        finally:
            _stop_listener(port)
