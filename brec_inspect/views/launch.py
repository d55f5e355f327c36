"""Where a recording goes: a file, the native viewer, or the web viewer served on this machine only.

The native viewer is the `rerun` binary shipped in the rerun-sdk wheel, started here (not with
`rr.spawn()`, which looks `rerun` up on PATH and listens on every interface) bound to 127.0.0.1. A window
that cannot open (no display, a display that is gone, no GPU) makes the viewer exit within a second of
listening, so the viewer is only used once it has listened and stayed up for a moment; otherwise the
caller writes the recording to a file and tells the user how to open it. The web viewer is Rerun's own
`rerun --web-viewer` bound to 127.0.0.1 (`rr.serve_web_viewer` would listen on every interface).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import rerun as rr

from brec_inspect.errors import BrecError
from brec_inspect.results import Analysis, Segment
from brec_inspect.views import child_process
from brec_inspect.views.blueprint import build_blueprint
from brec_inspect.views.rerun_recording import log_analysis

APPLICATION_ID = "brec-inspect"
LOCALHOST = "127.0.0.1"
VIEWER_PORT = 9876
"""Rerun's default viewer port: a second `brec-inspect LOG` adds its recording to the open viewer."""


def has_display(env: Mapping[str, str] | None = None) -> bool:
    """True where a native window can open (an X11 or Wayland display is set)."""
    env = os.environ if env is None else env
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def rrd_beside(log: Path) -> Path:
    """LOG.rrd beside the log (`run.csv` -> `run.rrd`; a ROS2 bag folder `bag/` -> `bag.rrd`)."""
    return log.with_name((log.stem if log.is_file() else log.name) + ".rrd")


def check_rrd_target(path: Path, what: str = "--save") -> Path:
    """Refuse a recording target that cannot be written, before any analysis runs.

    Raises:
        BrecError: naming `what` (the option, or "the recording") and the path.
    """
    if path.suffix.lower() != ".rrd":
        raise BrecError(f"{what} {path}: a Rerun recording file must end in .rrd")
    if path.is_dir():
        raise BrecError(f"{what} {path}: is a folder")
    parent = path.parent
    if not parent.is_dir():
        raise BrecError(f"{what} {path}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise BrecError(f"{what} {path}: the folder {parent} is not writable")
    return path


def _new_recording(analysis: Analysis) -> rr.RecordingStream:
    # A new recording id per run, so a viewer that already shows this log shows the new analysis beside it.
    rec = rr.RecordingStream(APPLICATION_ID, send_properties=False)
    rec.send_recording_name(Path(analysis.log).name or "log")
    return rec


def save_recording(analysis: Analysis, path: Path, labels: Sequence[Segment] | None = None) -> Path:
    """Write the recording and its blueprint to `path` (whole or not at all: written beside it, renamed)."""
    path = Path(path)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp.rrd", dir=path.parent or ".")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        rec = _new_recording(analysis)
        rec.save(tmp, default_blueprint=build_blueprint(analysis, has_labels=bool(labels)))
        log_analysis(rec, analysis, labels)
        rec.flush()
        rec.disconnect()
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; the recording is an ordinary file
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class ViewerUnavailable(Exception):
    """The native viewer could not start or take the recording (the caller writes a file instead)."""


VIEWER_START_S = 5.0
"""How long the native viewer may take to listen on its port."""
VIEWER_SETTLE_S = 1.5
"""How long it must then stay up: without a usable display it exits within a second of listening."""


def open_native_viewer(
    analysis: Analysis,
    labels: Sequence[Segment] | None = None,
    port: int = VIEWER_PORT,
    env: Mapping[str, str] | None = None,
) -> None:
    """Stream the recording to the native viewer listening on `port` on 127.0.0.1, starting one first
    when none listens there; the viewer outlives this process.

    Raises:
        ViewerUnavailable: the viewer did not start, closed, or did not take the whole recording in time.
    """
    viewer = None if _listening(port) else start_native_viewer(port, env)
    rec = _new_recording(analysis)
    try:
        rec.connect_grpc(
            f"rerun+http://{LOCALHOST}:{port}/proxy",
            default_blueprint=build_blueprint(analysis, has_labels=bool(labels)),
        )
        log_analysis(rec, analysis, labels)
        rec.flush(timeout_sec=30.0)
    except RuntimeError as err:  # Rerun's gRPC client reports a lost or refused connection this way
        raise ViewerUnavailable(f"the viewer did not take the recording: {str(err).splitlines()[0]}") from err
    finally:
        rec.disconnect()
    if viewer is not None and viewer.poll() is not None:
        raise ViewerUnavailable(f"the viewer closed (exit code {viewer.returncode})")


def start_native_viewer(port: int, env: Mapping[str, str] | None = None) -> subprocess.Popen:
    """Start the bundled viewer on 127.0.0.1:`port`, in its own session so that it outlives this process,
    and return it once it listens and has stayed up for VIEWER_SETTLE_S.

    Raises:
        ViewerUnavailable: it exited or did not listen in time (with the last line it printed).
    """
    command = [rerun_executable(), "--bind", LOCALHOST, "--port", str(port), "--memory-limit", "75%"]
    fd, log_name = tempfile.mkstemp(prefix="brec-inspect-viewer-", suffix=".log")
    # RERUN_APP_ONLY: the viewer is an app here (no first-run analytics notice), as rr.spawn() sets it.
    environment = {**(os.environ if env is None else env), "RERUN_APP_ONLY": "true"}
    try:
        with os.fdopen(fd, "wb") as sink:
            process = subprocess.Popen(
                command, stdout=sink, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env=environment, start_new_session=True,
            )  # fmt: skip
        deadline = time.monotonic() + VIEWER_START_S
        while not _listening(port) and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        settled = time.monotonic() + VIEWER_SETTLE_S
        while process.poll() is None and time.monotonic() < settled and _listening(port):
            time.sleep(0.05)
        if process.poll() is not None or not _listening(port):
            try:  # a viewer that stopped listening is on its way out: let it print why
                process.wait(timeout=1.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            raise ViewerUnavailable(_last_line(Path(log_name)))
        return process
    finally:
        with contextlib.suppress(OSError):  # the viewer keeps its open file; nothing is left on disk
            os.unlink(log_name)


def _last_line(output: Path) -> str:
    """The viewer's last error line, without Rerun's log prefix and source location."""
    lines = [ln.strip() for ln in output.read_text(errors="replace").splitlines() if ln.strip()]
    errors = [ln[len("Error: ") :] for ln in lines if ln.startswith("Error: ")] or lines[-1:] or ["no output"]
    line = re.sub(r"\x1b\[[0-9;]*m", "", errors[-1])
    return re.sub(r" at /\S+:\d+:", ":", line)


def rerun_executable() -> str:
    """The `rerun` viewer binary shipped in the rerun-sdk wheel (the venv's bin/ may not be on PATH)."""
    try:
        import rerun_cli

        bundled = Path(rerun_cli.__file__).parent / "rerun"
        if bundled.is_file() and os.access(bundled, os.X_OK):
            return str(bundled)
    except ImportError:
        pass
    found = shutil.which("rerun")
    if not found:
        raise BrecError("cannot find the 'rerun' viewer executable (part of the rerun-sdk package)")
    return found


def free_port(host: str = LOCALHOST) -> int:
    """A port free on `host` now (`free_ports`)."""
    return free_ports(1, host)[0]


def free_ports(count: int, host: str = LOCALHOST, taken: Collection[int] = ()) -> list[int]:
    """`count` distinct ports free on `host` now, none of them in `taken`.

    Every probing socket stays bound until all are chosen: a port asked for once and released can be
    handed out again by the next ask, and a web viewer whose two ports came out the same does not start
    ("this port is already used by the server we're connecting to")."""
    ports: list[int] = []
    with contextlib.ExitStack() as held:
        while len(ports) < count:
            probe = held.enter_context(socket.socket(socket.AF_INET, socket.SOCK_STREAM))
            probe.bind((host, 0))
            port = int(probe.getsockname()[1])
            if port not in taken and port not in ports:
                ports.append(port)
    return ports


def viewer_ports(web_port: int | None = None, grpc_port: int | None = None) -> tuple[int, int]:
    """The web viewer's page and data ports: the given ones, the others free and different from them.

    Raises:
        BrecError: both given and the same.
    """
    if web_port and web_port == grpc_port:
        raise BrecError(f"the web viewer needs two ports, got {web_port} for both")
    given = {port for port in (web_port, grpc_port) if port}  # None or 0: to be chosen
    chosen = iter(free_ports(2 - len(given), taken=given))
    return web_port or next(chosen), grpc_port or next(chosen)


@dataclass
class WebViewer:
    """A running `rerun --web-viewer` bound to 127.0.0.1, serving one .rrd file."""

    process: subprocess.Popen
    web_port: int
    grpc_port: int
    output: Path

    @property
    def url(self) -> str:
        source = f"rerun+http://{LOCALHOST}:{self.grpc_port}/proxy"
        return f"http://{LOCALHOST}:{self.web_port}/?url={urllib.parse.quote(source, safe='')}"

    def stop(self) -> None:
        """End the viewer and remove its log (it only matters while the viewer runs)."""
        self._end()
        with contextlib.suppress(OSError):
            self.output.unlink()

    def _end(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


def start_web_viewer(rrd: Path, web_port: int | None = None, grpc_port: int | None = None,
                     ready_timeout_s: float = 30.0) -> WebViewer:  # fmt: skip
    """Serve `rrd` in Rerun's web viewer on 127.0.0.1 and return once both ports accept connections.

    Raises:
        BrecError: the viewer exited or did not come up in time (with the last line it printed).
    """
    web_port, grpc_port = viewer_ports(web_port, grpc_port)
    child_process.remove_stale()
    output = Path(tempfile.mkstemp(prefix=f"{child_process.own_prefix()}rerun-", suffix=".log")[1])
    command = [
        rerun_executable(), "--web-viewer", "--bind", LOCALHOST, "--web-viewer-port", str(web_port),
        "--port", str(grpc_port), str(rrd),
    ]  # fmt: skip
    with output.open("wb") as sink:
        process = subprocess.Popen(
            command, stdout=sink, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            preexec_fn=child_process.die_with_parent(),  # served only while brec-inspect runs
        )  # fmt: skip
    viewer = WebViewer(process, web_port, grpc_port, output)
    deadline = time.monotonic() + ready_timeout_s
    while not (_listening(web_port) and _listening(grpc_port)):
        if process.poll() is not None or time.monotonic() > deadline:
            viewer._end()
            lines = [ln for ln in output.read_text(errors="replace").splitlines() if ln.strip()]
            last = lines[-1].strip() if lines else "no output"
            viewer.stop()
            raise BrecError(f"the Rerun web viewer did not start on {LOCALHOST}:{web_port}: {last}")
        time.sleep(0.1)
    return viewer


def serve_web(rrd: Path, announce: Callable[[str], None] = print) -> None:
    """Serve `rrd` on 127.0.0.1 until the user stops it: Ctrl-C (the normal way to end: exit code 0),
    or SIGTERM / SIGHUP, which also stop the server instead of leaving it running without us."""
    viewer = start_web_viewer(rrd)
    announce(f"Rerun web viewer (this machine only): {viewer.url}")
    announce("Press Ctrl-C to stop.")
    previous = {sig: signal.signal(sig, _raise_interrupt) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        viewer.process.wait()
    except KeyboardInterrupt:
        announce("Stopped the web viewer.")
    finally:
        viewer.stop()
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex((LOCALHOST, port)) == 0


def open_instructions(rrd: Path) -> str:
    """How to open a written recording, as the user would type it: `rerun` when it is on PATH, else the
    script beside this Python (a venv's bin/ that is not activated)."""
    beside = Path(sys.executable).parent / "rerun"
    rerun = "rerun" if shutil.which("rerun") or not beside.is_file() else str(beside)
    return f"Open it with: {rerun} {rrd}    (or in a browser: {rerun} --web-viewer --bind {LOCALHOST} {rrd})"
