"""What the benchmarks that run brec-inspect as a user does share: a fresh process's wall-clock time, CPU
time and peak memory from the kernel's accounting of the finished child, and a git revision's files to run
side by side with this checkout."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class ProcessCost:
    """What one finished process cost: wall-clock seconds (they include the wait for a core on a busy
    machine), CPU seconds (user + system, all threads) and its maximum resident set in GB."""

    wall_s: float
    cpu_s: float
    peak_gb: float


def fresh_process(command: list[str], checkout: Path = REPO) -> ProcessCost:
    """Run `command` in a fresh process from `checkout` (that checkout's code first on the path); exit with
    its last error lines when it fails."""
    with tempfile.TemporaryFile() as errors:
        start = time.perf_counter()
        env = {**os.environ, "PYTHONPATH": str(checkout)}
        proc = subprocess.Popen(command, cwd=checkout, env=env, stdout=subprocess.DEVNULL, stderr=errors)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped by wait4: tell Popen
        if proc.returncode != 0:
            errors.seek(0)
            message = errors.read().decode(errors="replace").strip()[-2000:]
            sys.exit(f"{' '.join(command[2:])} failed ({proc.returncode}) in {checkout}: {message}")
    return ProcessCost(wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1e6)  # ru_maxrss: KiB


def checkout_of(revision: str, folder: Path) -> Path:
    """The files of `revision` (git archive) under `folder`, to run as it was."""
    archive = subprocess.run(["git", "archive", revision], cwd=REPO, capture_output=True)
    if archive.returncode != 0:
        sys.exit(f"--before {revision}: {archive.stderr.decode().strip()}")
    folder.mkdir(parents=True)
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    return folder
