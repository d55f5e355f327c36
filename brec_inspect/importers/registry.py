"""Picks the importer for a file from its content, so new formats drop in without touching the CLI."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from brec_inspect.errors import LogReadError
from brec_inspect.importers.base import Importer, ImportOptions, LogDescription
from brec_inspect.stream import EventStream, validate

_IMPORTERS: list[Importer] = []


def register(importer: Importer) -> Importer:
    """Add an importer; the first registered whose `sniff` accepts a file wins."""
    _IMPORTERS.append(importer)
    return importer


def registered() -> tuple[Importer, ...]:
    _load_builtin_importers()
    return tuple(_IMPORTERS)


def importer_for(path: Path) -> Importer:
    """The importer for `path`: by content first (magic bytes), then by file name ending.

    Raises:
        LogReadError: the path does not exist, is empty, or no importer knows it.
    """
    importers = registered()
    if not path.exists():
        raise LogReadError(f"{path}: no such file or folder")
    if path.is_file() and path.stat().st_size == 0:
        raise LogReadError(f"{path}: the file is empty")
    for importer in importers:
        if importer.sniff(path):
            return importer
    for importer in importers:
        if path.name.lower().endswith(importer.extensions):
            return importer
    known = ", ".join(f"{i.name} ({' '.join(i.extensions)})" for i in importers)
    raise LogReadError(f"{path}: not a log format brec-inspect reads; it reads {known}")


def describe_log(path: str | Path, options: ImportOptions | None = None) -> LogDescription:
    path = Path(path)
    return importer_for(path).describe(path, options or ImportOptions())


def load_log(path: str | Path, options: ImportOptions | None = None) -> EventStream:
    """Read any supported log into a validated event stream on the log's own clock.

    Channels are renamed with `options.channel_map` here, once, so every importer gets `--map` for free.
    """
    path = Path(path)
    options = options or ImportOptions()
    stream = importer_for(path).read(path, options)
    if options.channel_map:
        stream = rename_channels(stream, options.channel_map)
    return validate(stream)


def rename_channels(stream: EventStream, mapping: dict[str, str] | object) -> EventStream:
    mapping = dict(mapping)  # type: ignore[arg-type]
    unknown = sorted(set(mapping) - set(stream.channel_names))
    if unknown:
        raise LogReadError(
            f"{stream.source.path}: --map names channels the log does not have: {unknown}; "
            f"it has {list(stream.channel_names)}"
        )
    return dataclasses.replace(
        stream,
        sensor_names=tuple(mapping.get(n, n) for n in stream.sensor_names),
        action_names=tuple(mapping.get(n, n) for n in stream.action_names),
    )


def _load_builtin_importers() -> None:
    """Import the built-in importer modules once; each registers itself on import."""
    if _IMPORTERS:
        return
    from brec_inspect.importers import builtin  # noqa: F401
