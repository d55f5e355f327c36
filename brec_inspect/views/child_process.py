"""The viewer processes brec-inspect starts for itself die with it and leave nothing in the temporary folder.

A web viewer serves a recording only while `brec-inspect view --web` runs. If brec-inspect is killed
(SIGKILL, a closed terminal) no `finally` runs, so: the child asks the kernel for a signal when its parent
dies (Linux `PR_SET_PDEATHSIG`), and every temporary file or folder is named after the process that made it
(`brec-inspect-PID-...`), so the next brec-inspect removes those of processes that are gone.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

PREFIX = "brec-inspect-"
_OWNED = re.compile(rf"^{re.escape(PREFIX)}(\d+)-")
_PR_SET_PDEATHSIG = 1


def die_with_parent() -> Callable[[], None] | None:
    """A `preexec_fn` that makes the child get SIGTERM when this process dies (None where the kernel
    offers no such signal: then the child is stopped by the usual `finally` only)."""
    if not sys.platform.startswith("linux"):
        return None
    parent = os.getpid()

    def arm() -> None:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        if os.getppid() != parent:  # the parent died before the signal was armed
            os._exit(1)

    return arm


def own_prefix() -> str:
    """The name prefix of this process's temporary files and folders."""
    return f"{PREFIX}{os.getpid()}-"


def remove_stale(folder: Path | None = None) -> None:
    """Remove the temporary files and folders of brec-inspect processes that no longer run."""
    folder = Path(folder or tempfile.gettempdir())
    with contextlib.suppress(OSError):
        for entry in folder.iterdir():
            match = _OWNED.match(entry.name)
            if match is None or _alive(int(match.group(1))):
                continue
            with contextlib.suppress(OSError):
                if entry.is_dir() and not entry.is_symlink():
                    shutil.rmtree(entry)
                else:
                    entry.unlink()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


@contextlib.contextmanager
def temporary_folder(what: str) -> Iterator[Path]:
    """A private temporary folder named after this process, removed on the way out (and by the next run
    if this one is killed)."""
    remove_stale()
    folder = Path(tempfile.mkdtemp(prefix=f"{own_prefix()}{what}-"))
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)
