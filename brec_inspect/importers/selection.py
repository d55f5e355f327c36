"""The user's `--sensors` / `--actions` for topic logs: items resolved against the log's topics (exact
name, then glob, in natural order), each with an optional field path (`/odom:twist.twist.angular.z`)."""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from dataclasses import dataclass

from brec_inspect.errors import LogReadError
from brec_inspect.importers.base import ImportOptions, TopicMeta
from brec_inspect.importers.fields import (
    AUTO_TYPES,
    FIRST_MESSAGE_TYPES,
    natural_key,
    normalize_type,
    parse_field_path,
)


@dataclass(frozen=True)
class Selection:
    """One item of --sensors / --actions: a topic (or glob) and optionally a field path."""

    text: str
    topics: tuple[str, ...]
    field: tuple[str | int, ...] | None


def parse_selection(
    where: str, option: str, items: Sequence[str], topics: Sequence[TopicMeta]
) -> list[Selection]:
    """Resolve `--sensors` / `--actions` items against the log's topics (exact, then glob; natural order)."""
    names = [t.name for t in topics]
    by_stripped: dict[str, str] = {}
    for n in names:
        by_stripped.setdefault(n.strip("/"), n)
    out = []
    for item in items:
        topic_part, field_part = item, None
        if item.strip("/") not in by_stripped and ":" in item:
            topic_part, _, field_part = item.rpartition(":")
        pattern = topic_part.strip().strip("/")
        if pattern in by_stripped:
            matched = [by_stripped[pattern]]
        else:
            matched = sorted(
                (n for n in names if fnmatch.fnmatchcase(n.strip("/"), pattern)), key=natural_key
            )
        if not matched:
            shown = ", ".join(sorted(names, key=natural_key)[:12]) + (", ..." if len(names) > 12 else "")
            raise LogReadError(
                f"{where}: {option} {item!r}: no such topic; the log has {shown or 'no topics'}"
            )
        path = None
        if field_part is not None:
            try:
                path = parse_field_path(field_part)
            except ValueError as err:
                raise LogReadError(f"{where}: {option} {item!r}: {err}") from None
        out.append(Selection(item, tuple(matched), path))
    return out


def candidate_topics(where: str, topics: Sequence[TopicMeta], options: ImportOptions) -> set[str]:
    """The topics whose first message the planner needs: selected ones and auto-detectable ones."""
    wanted: set[str] = set()
    for option, items in (("--sensors", options.sensors), ("--actions", options.actions)):
        if items:
            for sel in parse_selection(where, option, items, topics):
                wanted.update(sel.topics)
    for t in topics:
        kind = normalize_type(t.msgtype)
        if kind in FIRST_MESSAGE_TYPES or (
            kind in AUTO_TYPES and (options.sensors is None or options.actions is None)
        ):
            wanted.add(t.name)
    return wanted
