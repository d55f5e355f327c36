"""What a ROS2 bag's metadata.yaml claims, checked against what its storage files hold.

metadata.yaml is text anyone can edit: its counts, start time and duration are used only where the storage
agrees, and its text is bounded before a YAML parser sees it (a 50,000-deep flow sequence takes the
parser tens of seconds).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from brec_inspect.errors import LogReadError

MAX_METADATA_BYTES = 16 << 20
"""A metadata.yaml of a bag with thousands of topics and files is well under a megabyte."""
MAX_FLOW_DEPTH = 64
"""Nesting of [ ] and { } in metadata.yaml (rosbag2 writes at most a few levels)."""
_QUOTED = re.compile(rb"'[^'\n]*'|\"(?:[^\"\\\n]|\\.)*\"")


def check_metadata_text(meta: Path) -> None:
    """Refuse a metadata.yaml too large or nested too deep to be a bag's, before it is parsed.

    Raises:
        LogReadError: naming the file and the limit.
    """
    try:
        size = meta.stat().st_size
        if size > MAX_METADATA_BYTES:
            raise LogReadError(
                f"{meta}: {size} bytes; a bag's metadata.yaml is at most {MAX_METADATA_BYTES >> 20} MiB"
            )
        text = meta.read_bytes()
    except OSError as err:
        raise LogReadError(f"{meta}: cannot read it: {err.strerror or err}") from err
    brackets = np.frombuffer(_QUOTED.sub(b"''", text).translate(None, _NOT_BRACKETS), dtype=np.uint8)
    steps = np.where((brackets == ord("[")) | (brackets == ord("{")), 1, -1)
    if steps.size and int(np.cumsum(steps).max()) > MAX_FLOW_DEPTH:
        raise LogReadError(
            f"{meta}: [ ] or {{ }} nested more than {MAX_FLOW_DEPTH} levels deep; not a bag's metadata"
        )


_NOT_BRACKETS = bytes(b for b in range(256) if b not in b"[]{}")


@dataclass(frozen=True)
class StorageFigures:
    """What a ROS2 bag's storage files themselves say: counts per topic, the total, the time range
    (first and last message, ns) and whether the counts are exact (sqlite counts its rows; an MCAP
    storage's counts are its summary's)."""

    counts: dict[str, int]
    total: int
    span: tuple[int, int] | None
    exact: bool


def storage_figures(reader: Any) -> StorageFigures | None:
    storage = getattr(reader, "storage", None)
    storages = getattr(storage, "storages", None)
    storages = [storage] if storages is None and storage is not None else storages or []
    try:
        counts: dict[str, int] = {}
        for s in storages:
            for c in s.connections:
                counts[c.topic] = counts.get(c.topic, 0) + int(c.msgcount)
        held = [s.metadata for s in storages if s.metadata.message_count]
        span = (min(m.start_time for m in held), max(m.end_time for m in held) - 1) if held else None
        total = sum(int(m.message_count) for m in held)
    except (AttributeError, TypeError, ValueError):  # a rosbags without these attributes: metadata only
        return None
    exact = all(type(s).__name__ == "Sqlite3Reader" for s in storages)
    return StorageFigures(counts, total, span, exact) if storages else None


def span_text(start: int, end: int) -> str:
    if end < start:
        return "no time"
    return f"{(end - start) / 1e9:.3f} s from t={start / 1e9:.3f} s"


def unmatched_connections(reader: Any) -> tuple[set[str], list[Path]]:
    """Topics of metadata.yaml (with messages) that no storage file connection matches the way rosbags
    matches them (topic, type, ext), and the storage files."""
    directory = getattr(reader, "storage", None)
    storages = getattr(directory, "storages", None)
    if storages is None:
        return set(), []
    files = [Path(s.path) for s in storages if hasattr(s, "path")]
    have = [c for s in storages for c in s.connections]
    unmatched = set()
    for conn in reader.connections:
        if conn.msgcount == 0:
            continue
        if not any(c.topic == conn.topic and c.msgtype == conn.msgtype and c.ext == conn.ext for c in have):
            unmatched.add(conn.topic)
    return unmatched, files
