"""Picks the importer for a file from its content, so new formats drop in without touching the CLI.

The built-in importers (ROS1 bag, ROS2 bag, MCAP, Khepera CSV) are always there. A plugin adds a format:

- a third-party package declares an entry point in the group `brec_inspect.importers`, e.g. in its
  pyproject.toml `[project.entry-points."brec_inspect.importers"]` `my-format = "my_pkg:MyImporter"`;
  the object named is an importer instance, or a class / function that makes one (see `base.Importer`);
- or code calls `register(MyImporter())` before reading logs.

Plugins are tried before the built-ins (a plugin is more specific than the ROS2 importer, which claims
every folder), in the order they were added. A plugin with the name of an importer already there
replaces it only when asked (`register(importer, replace=True)`, or `replace = True` on an entry
point's importer); otherwise `register` refuses it and an entry point is skipped with a warning.
"""

from __future__ import annotations

import dataclasses
import warnings
from importlib.metadata import entry_points
from pathlib import Path

from brec_inspect.errors import LogReadError
from brec_inspect.importers.base import Importer, ImportOptions, LogDescription
from brec_inspect.stream import EventStream, validate

ENTRY_POINT_GROUP = "brec_inspect.importers"


class Registry:
    """The importers known to brec-inspect: plugins (registered or from entry points), then built-ins."""

    def __init__(self, entry_point_group: str | None = ENTRY_POINT_GROUP) -> None:
        self.entry_point_group = entry_point_group
        self._plugins: list[Importer] = []
        self._builtins: list[Importer] | None = None

    def _load(self) -> list[Importer]:
        """The built-ins and the entry points' importers, loaded once, on first use."""
        if self._builtins is None:
            from brec_inspect.importers.builtin import builtin_importers

            self._builtins = builtin_importers()
            if self.entry_point_group:
                for ep in entry_points(group=self.entry_point_group):
                    self._add_entry_point(ep)
        return self._builtins

    def _add_entry_point(self, ep) -> None:
        try:
            found = ep.load()
            made = isinstance(found, type) or (callable(found) and not hasattr(found, "sniff"))
            importer = found() if made else found
            if isinstance(importer, type) or not all(
                hasattr(importer, a) for a in ("name", "sniff", "describe", "read")
            ):
                raise TypeError("it is not an importer (name, extensions, sniff, describe, read)")
            self.register(importer, replace=bool(getattr(importer, "replace", False)))
        except Exception as err:  # a broken plugin must not stop the built-in formats
            text = " ".join(str(err).split())[:200]
            warnings.warn(
                f"brec-inspect: importer plugin {ep.name!r} ({ep.value}) not loaded: {text}", stacklevel=2
            )

    def register(self, importer: Importer, replace: bool = False) -> Importer:
        """Add an importer (tried before the built-ins); `replace=True` lets it take the place of the
        importer of the same name.

        Raises:
            ValueError: an importer of that name is already there and `replace` is False.
        """
        builtins = self._load()
        for group in (self._plugins, builtins):
            for i, known in enumerate(group):
                if known.name == importer.name:
                    if not replace:
                        raise ValueError(
                            f"an importer named {importer.name!r} is already registered; "
                            "pass replace=True to replace it"
                        )
                    group[i] = importer
                    return importer
        self._plugins.append(importer)
        return importer

    def registered(self) -> tuple[Importer, ...]:
        """Every importer, in the order `sniff` is tried."""
        builtins = self._load()
        return (*self._plugins, *builtins)

    def importer_for(self, path: Path) -> Importer:
        """The importer for `path`: by content first (magic bytes), then by file name ending.

        Raises:
            LogReadError: the path does not exist, is empty, or no importer knows it.
        """
        importers = self.registered()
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


REGISTRY = Registry()
"""The registry every command uses."""


def register(importer: Importer, replace: bool = False) -> Importer:
    """Add an importer to the registry every command uses (see `Registry.register`)."""
    return REGISTRY.register(importer, replace=replace)


def registered() -> tuple[Importer, ...]:
    return REGISTRY.registered()


def importer_for(path: Path) -> Importer:
    """The importer for `path` (see `Registry.importer_for`)."""
    return REGISTRY.importer_for(path)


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
