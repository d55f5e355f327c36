"""Progress of long commands: shown on a terminal, never where output goes to a pipe or a file.

The command runs in a real pseudo-terminal (what a user's shell gives it) and with plain pipes.
"""

from __future__ import annotations

import io
import os
import pty
import re
import select
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import REPO, SAMPLE_LOGS, run_cli
from rich.console import Console

from brec_inspect.cli.progress import SHOWN_AFTER_S, Progress

L_DEMO = SAMPLE_LOGS / "l_demonstration.csv"


def test_a_step_of_a_second_or_more_leaves_a_line_on_a_terminal() -> None:
    out = io.StringIO()
    progress = Progress(Console(file=out, force_terminal=True, width=100), enabled=None)
    assert progress.enabled
    with progress.step("Scoring the skills"):
        time.sleep(SHOWN_AFTER_S + 0.05)
    assert re.search(r"Scoring the skills: \d+\.\d s", out.getvalue()), out.getvalue()


def test_nothing_is_shown_where_the_output_is_not_a_terminal() -> None:
    out = io.StringIO()
    progress = Progress(Console(file=out, width=100))
    assert not progress.enabled
    with progress.step("Scoring the skills"):
        time.sleep(SHOWN_AFTER_S + 0.05)
    assert out.getvalue() == ""


def _run_in_terminal(args: list[str], timeout_s: float = 240.0) -> tuple[int, str]:
    """`brec-inspect ARGS` with stdout and stderr on a pseudo-terminal; returns its exit code and output."""
    leader, follower = pty.openpty()
    env = {**os.environ, "COLUMNS": "120", "TERM": "xterm-256color", "DISPLAY": "", "WAYLAND_DISPLAY": ""}
    proc = subprocess.Popen([sys.executable, "-m", "brec_inspect", *args], stdin=subprocess.DEVNULL,
                            stdout=follower, stderr=follower, cwd=REPO, env=env)  # fmt: skip
    os.close(follower)
    chunks, deadline = [], time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ready, _, _ = select.select([leader], [], [], 1.0)
        if ready:
            try:
                data = os.read(leader, 65536)
            except OSError:  # the command ended and closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        elif proc.poll() is not None:
            break
    os.close(leader)
    return proc.wait(timeout=30), b"".join(chunks).decode(errors="replace")


@pytest.mark.slow
def test_view_save_shows_its_steps_on_a_terminal_only(tmp_path: Path) -> None:
    if not L_DEMO.is_file():
        pytest.skip("sample_logs/l_demonstration.csv not generated yet")
    code, shown = _run_in_terminal([str(L_DEMO), "--save", str(tmp_path / "t.rrd")])
    assert code == 0, shown
    assert "Scoring the skills and segmenting" in shown and f"Wrote {tmp_path / 't.rrd'}" in shown
    piped = run_cli(L_DEMO, "--save", tmp_path / "p.rrd")
    assert piped.returncode == 0, piped.stderr
    assert "Scoring" not in piped.stderr + piped.stdout and "…" not in piped.stderr


@pytest.mark.slow
def test_report_shows_its_batch_on_a_terminal(tmp_path: Path) -> None:
    if not L_DEMO.is_file():
        pytest.skip("sample_logs/l_demonstration.csv not generated yet")
    code, shown = _run_in_terminal(["report", str(L_DEMO), "--out", str(tmp_path / "r"), "--jobs", "1"])
    assert code == 0, shown
    assert "Reporting 1 log" in shown and (tmp_path / "r" / "index.html").is_file()
