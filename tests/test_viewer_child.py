"""`view --web` killed with SIGKILL: its rerun child dies with it, and what it left in the temporary folder
is removed by the next brec-inspect."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from conftest import REPO, SAMPLE_LOGS

from brec_inspect.views import child_process

START_S = 240.0
DIE_S = 10.0


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


def test_a_killed_web_view_takes_its_viewer_and_temporary_files_with_it(tmp_path):
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    env.pop("DISPLAY", None)
    proc = subprocess.Popen(
        [sys.executable, "-m", "brec_inspect", "view", str(SAMPLE_LOGS / "l_demonstration.csv"), "--web"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=REPO, env=env,
    )  # fmt: skip
    ports: list[int] = []
    deadline = time.monotonic() + START_S
    try:
        for line in proc.stdout:  # type: ignore[union-attr]
            if "Rerun web viewer" in line:
                ports = [int(p) for p in re.findall(r"127\.0\.0\.1(?::|%3A)(\d+)", line)]
                break
            assert time.monotonic() < deadline, "the web viewer did not start"
        assert len(ports) == 2 and all(_listening(p) for p in ports), ports
        left = sorted(p.name for p in tmp_path.iterdir())
        assert any(name.startswith(f"brec-inspect-{proc.pid}-recording-") for name in left), left
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        gone = time.monotonic() + DIE_S
        while any(_listening(p) for p in ports) and time.monotonic() < gone:
            time.sleep(0.1)
        assert not any(_listening(p) for p in ports), "the rerun child outlived brec-inspect"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    child_process.remove_stale(tmp_path)
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith("brec-inspect-")]
    assert tempfile.gettempdir() != str(tmp_path)  # this process's own temporary folder is untouched


def test_stale_files_of_running_processes_are_kept(tmp_path):
    mine = tmp_path / f"{child_process.own_prefix()}recording-x"
    mine.mkdir()
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    theirs = tmp_path / f"brec-inspect-{dead.stdout.strip()}-rerun-x.log"
    theirs.write_text("x")
    other = tmp_path / "brec-inspect-notapid.txt"
    other.write_text("x")
    child_process.remove_stale(tmp_path)
    assert mine.is_dir() and not theirs.exists() and other.exists()
    assert Path(tmp_path).is_dir()
