"""Run the real `brec-inspect` command line in a forked child and measure it: exit code, stderr, wall time
and peak memory.

A fork of a process that has already imported brec-inspect starts in milliseconds where a new interpreter
takes a second or more, so thousands of damaged files can go through the same entry point a user runs
(`brec_inspect.cli.main.run`, with its mapping of errors to exit codes) in the fuzz tests and the bench.
The child's peak resident memory comes from `wait4`; it includes what the parent had resident at the
fork, given separately as `baseline_rss_bytes` so that what one case added can be told apart.
"""

from __future__ import annotations

import contextlib
import os
import resource
import signal
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass

HANG = -1
"""`Outcome.exit_code` of a run that did not end within its time limit (killed)."""


@dataclass(frozen=True)
class Outcome:
    exit_code: int  # 0, 2 (a clear error), 1 (internal error), HANG, or 128 + signal
    stderr: str
    stdout_bytes: int
    wall_s: float
    max_rss_bytes: int

    @property
    def stderr_lines(self) -> list[str]:
        return [line for line in self.stderr.splitlines() if line.strip()]


def baseline_rss_bytes() -> int:
    """This process's resident memory now (what every forked child starts with)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def run_cli(argv: Sequence[str], limit_s: float = 30.0, memory_limit_bytes: int | None = None) -> Outcome:
    """`brec-inspect ARGV` in a forked child, killed after `limit_s` (exit_code HANG).

    `memory_limit_bytes` caps the child's address space (RLIMIT_AS) on top of what it starts with, so a
    case that would exhaust the machine fails there instead.
    """
    from brec_inspect.cli.main import cli_command, run

    cli_command()  # built in the parent, once: every child inherits it
    with tempfile.TemporaryFile() as err_file, tempfile.TemporaryFile() as out_file:
        start = time.perf_counter()
        pid = os.fork()
        if pid == 0:  # the child: never returns
            code = 1
            try:
                os.dup2(out_file.fileno(), 1)
                os.dup2(err_file.fileno(), 2)
                # The parent's sys.stdout/stderr may be a test runner's capture, not fds 1 and 2.
                sys.stdout = open(1, "w", encoding="utf-8", closefd=False)  # noqa: SIM115
                sys.stderr = open(2, "w", encoding="utf-8", closefd=False)  # noqa: SIM115
                os.setpgid(0, 0)
                if memory_limit_bytes is not None:
                    with open("/proc/self/statm") as f:
                        mapped = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
                    limit = mapped + memory_limit_bytes
                    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
                try:
                    run(list(argv))
                    code = 0
                except SystemExit as exit_:
                    code = exit_.code if isinstance(exit_.code, int) else (0 if exit_.code is None else 1)
            except BaseException:  # anything reaching here is a failure of the run itself
                code = 1
            finally:
                for stream in (sys.stdout, sys.stderr):
                    with contextlib.suppress(Exception):
                        stream.flush()
                os._exit(code)
        deadline = start + limit_s
        status, usage = 0, None
        while True:
            waited, status, usage = os.wait4(pid, os.WNOHANG)
            if waited:
                break
            if time.perf_counter() > deadline:
                try:
                    os.killpg(pid, signal.SIGKILL)
                except ProcessLookupError:  # killed before it made its own group
                    os.kill(pid, signal.SIGKILL)
                _, status, usage = os.wait4(pid, 0)
                status = -1
                break
            time.sleep(0.002)
        wall = time.perf_counter() - start
        if status == -1:
            code = HANG
        elif os.WIFSIGNALED(status):
            code = 128 + os.WTERMSIG(status)
        else:
            code = os.WEXITSTATUS(status)
        err_file.seek(0)
        stderr = err_file.read().decode("utf-8", "replace")
        stdout_bytes = out_file.seek(0, os.SEEK_END)
    return Outcome(code, stderr, stdout_bytes, wall, usage.ru_maxrss * 1024 if usage else 0)
