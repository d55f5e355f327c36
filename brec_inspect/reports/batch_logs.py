"""Which logs a batch report covers: paths, folders and glob patterns expanded once each, and a unique,
safe output stem per log."""

from __future__ import annotations

import glob
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from brec_inspect.errors import BrecError

_RESERVED_STEMS = frozenset({"index", "timings"})
"""Output names the batch itself uses: a log called index.csv must not overwrite index.html."""


@dataclass(frozen=True)
class LogTask:
    """One log of the batch: its path as the user gave it and the unique stem of its output files."""

    log: str
    stem: str


def expand_logs(
    arguments: Sequence[str], extensions: Sequence[str] | None = None, exclude: str | Path | None = None
) -> list[str]:
    """The logs named by paths, folders (searched recursively) and glob patterns, once each, in order.

    A folder that is itself a log (a ROS2 bag) is one log. A path that does not exist is kept, so the
    batch reports it as a failed log; a pattern that matches nothing is an error. Files under `exclude`
    (the report's own output folder, whose segment CSVs would otherwise be read as logs) are left out.

    Raises:
        BrecError: a glob pattern matches no file, or no logs were named at all.
    """
    from brec_inspect.importers.registry import registered

    importers = registered()
    endings = (
        tuple(extensions) if extensions is not None else tuple(e for i in importers for e in i.extensions)
    )
    found: list[str] = []
    for argument in arguments:
        path = Path(argument)
        if path.exists() or not glob.has_magic(argument):
            found.extend(_expand_path(path, argument, endings))
            continue
        matches = sorted(glob.glob(argument, recursive=True))
        if not matches:
            raise BrecError(f"{argument}: no file matches this pattern")
        for match in matches:
            found.extend(_expand_path(Path(match), match, endings))
    if exclude is not None:
        skip = Path(exclude).resolve()
        found = [f for f in found if not Path(f).resolve().is_relative_to(skip)]
    unique = list(dict.fromkeys(found))
    if not unique:
        raise BrecError(f"no logs found in {' '.join(arguments)} (looked for {' '.join(endings)})")
    return unique


def _expand_path(path: Path, given: str, endings: tuple[str, ...]) -> list[str]:
    if not path.is_dir() or is_bag_folder(path):
        return [given]
    logs = []
    for child in sorted(path.iterdir()):
        if child.name.startswith("."):
            continue
        if child.is_dir():
            logs.extend(_expand_path(child, str(child), endings))
        elif child.name.lower().endswith(endings):
            logs.append(str(child))
    return logs


def is_bag_folder(path: Path) -> bool:
    """A ROS2 bag is a folder with a metadata.yaml: one log, whatever files it holds."""
    return (path / "metadata.yaml").is_file()


def make_tasks(logs: Sequence[str]) -> list[LogTask]:
    """One task per log, each with a unique, file-system- and URL-safe stem for its output files."""
    used: set[str] = set()
    tasks = []
    for log in logs:
        base = safe_stem(log)
        stem, n = base, 1
        while stem.lower() in used:
            n += 1
            stem = f"{base}-{n}"
        used.add(stem.lower())
        tasks.append(LogTask(log, stem))
    return tasks


def safe_stem(log: str) -> str:
    """`runs/<b>Tür</b> 1.csv` -> `b_T_r_b_1`: the log's name kept readable, anything odd replaced."""
    name = Path(log.rstrip("/")).name
    stem = name[: -len(Path(name).suffix)] if Path(name).suffix else name
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", stem).strip("._") or "log"
    return f"{stem}-log" if stem.lower() in _RESERVED_STEMS else stem


def longest_first(tasks: Sequence[LogTask]) -> list[LogTask]:
    """The tasks by the size of their logs, largest first (ties in the given order): run in that order
    by a pool, a long log never starts last and keeps one process busy while the others idle."""
    return sorted(tasks, key=lambda task: -_size(Path(task.log)))


def _size(path: Path) -> int:
    """Bytes of a log file, or of every file in a log folder (a ROS2 bag); 0 where it cannot be read."""
    try:
        if path.is_dir():
            return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
        return path.stat().st_size
    except OSError:
        return 0
