"""Writing files so that nothing the user wrote is ever lost or half-written."""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path


def atomic_write_bytes(path: str | Path, data: bytes, keep_backup: bool = False) -> None:
    """Write `data` to a temporary file beside `path`, flush it to disk, then rename it over `path`.

    A crash at any moment leaves either the old file or the new one, whole. With `keep_backup`, the
    previous version is kept as `path.bak` (hard-linked or copied before the rename).
    """
    atomic_write_chunks(path, [data], keep_backup)


def atomic_write_chunks(path: str | Path, chunks: Iterable[bytes], keep_backup: bool = False) -> None:
    """`atomic_write_bytes` of the chunks one after another, made while they are written (a long file
    is never whole in memory). An error while making them leaves the old file as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            for chunk in chunks:
                f.write(chunk)
            f.flush()
            # mkstemp makes the file 0600; give it the mode the old file had, or the user's default.
            os.fchmod(f.fileno(), _mode_for(path))
            os.fsync(f.fileno())
        if keep_backup and path.exists():
            _replace_backup(path)
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _mode_for(path: Path) -> int:
    try:
        return path.stat().st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write_text(path: str | Path, text: str, keep_backup: bool = False) -> None:
    atomic_write_bytes(path, text.encode("utf-8"), keep_backup=keep_backup)


def sha256_of(path: str | Path) -> str:
    """The sha256 of a file, or of every file in a folder (a ROS2 bag) in name order."""
    path = Path(path)
    digest = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for file in files:
        with file.open("rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()


def _replace_backup(path: Path) -> None:
    """Make `path.bak` the current `path`, atomically too: a crash mid-backup must not leave a half `.bak`.

    A hard link costs nothing and is whole at once; where links are not supported, a flushed copy is
    renamed into place instead. A `.bak` that already is `path` (a writer killed after the backup and
    before its final rename leaves them as two links of one file) is kept as it is: renaming a link over
    another link of the same file does nothing on POSIX and would leave the temporary link behind.
    """
    backup = path.with_name(path.name + ".bak")
    with contextlib.suppress(FileNotFoundError):
        if os.path.samefile(path, backup):
            return
    fd, tmp = tempfile.mkstemp(prefix=f".{backup.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        os.unlink(tmp)
        try:
            os.link(path, tmp)
        except OSError:
            shutil.copy2(path, tmp)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
        os.replace(tmp, backup)
    finally:
        with contextlib.suppress(FileNotFoundError):  # gone after the rename, unless it was a no-op
            os.unlink(tmp)


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
