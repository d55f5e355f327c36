"""What every importer is: a small module with the same shape (sniff → describe → read)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Protocol

from brec_inspect.stream import DEFAULT_MAX_GAP_S, EventStream


@dataclass(frozen=True)
class ImportOptions:
    """What the user said about how to read a log. Every command that reads a log takes the same options.

    `sensors` / `actions`: column names or glob patterns (CSV), or topics / `topic:field.path` (ROS, MCAP);
    None means auto-detect. `rate_hz` is the clock for logs without a time column; a topic log is
    resampled onto it only when it is given (by default a topic log has one event per sensor step).
    `channel_map` renames channels (`--map old=new`) so a log from the same robot under other names fits
    a skill library.
    """

    sensors: tuple[str, ...] | None = None
    actions: tuple[str, ...] | None = None
    rate_hz: float | None = None
    delimiter: str | None = None
    time_column: str | None = None
    has_header: bool | None = None
    ros_distro: str = "humble"
    time_source: Literal["log", "header"] = "log"
    wheel_base_m: float | None = None
    laser_sectors: int = 8
    max_gap_s: float = DEFAULT_MAX_GAP_S
    channel_map: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class TopicMeta:
    """One topic of a log as its reader sees it, before any message is decoded."""

    name: str
    msgtype: str
    count: int | None
    encoding: str = ""
    error: str | None = None
    """Why its messages cannot be decoded (schema, encoding), or None."""
    counted: bool = False
    """True where `count` was counted over the stored messages (sqlite rows, a scan of the file); False
    where it is what an index promises (an MCAP summary, a bag's chunk index), unchecked until read."""


@dataclass(frozen=True)
class TopicInfo:
    """One topic (or CSV column) found in a log, as `info` prints it."""

    name: str
    type: str
    count: int
    role: str = ""  # "sensor", "action", "pose", "" (unused), as the proposed mapping assigns it
    detail: str = ""  # e.g. "8 sectors", "linear.x, angular.z -> left, right"


@dataclass(frozen=True)
class LogDescription:
    """What an importer found in a file, before (or without) turning it into a stream."""

    path: str
    format: str
    topics: tuple[TopicInfo, ...]
    duration_s: float | None = None
    message_count: int | None = None
    notes: tuple[str, ...] = ()


class Importer(Protocol):
    """The shape every importer has. Register instances with `brec_inspect.importers.registry.register`."""

    name: str
    """Short format name shown to users: "khepera-csv", "ros1-bag", "ros2-bag", "mcap"."""

    extensions: tuple[str, ...]
    """File name endings this importer claims when the magic bytes say nothing (".csv", ".bag")."""

    def sniff(self, path: Path) -> bool:
        """True if the file's content (magic bytes, layout) is this importer's format."""
        ...

    def describe(self, path: Path, options: ImportOptions) -> LogDescription:
        """The topics/columns and the proposed mapping, without building the stream."""
        ...

    def read(self, path: Path, options: ImportOptions) -> EventStream:
        """The log as an event stream (raw values, the log's own clock; not resampled, not scaled).

        Raises:
            LogReadError: one line naming the file and what/where is wrong.
        """
        ...
