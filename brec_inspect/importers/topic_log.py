"""The shape every topic-based log (ROS1 bag, ROS2 bag, MCAP) shares: topics → plan → aligned event stream.

A reader (rosbag.py, mcap_file.py) only lists topics, decodes first messages and streams decoded messages
into callbacks. This module plans the mapping (messages.py), collects each topic's rows (collector.py),
checks them (NaN/inf, header time going backwards) and turns them into events: one per step of the
sensor messages (steps.py), or, with `--rate`, resampled onto a fixed event clock (alignment.py).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Collection, Hashable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from brec_inspect.errors import LogReadError
from brec_inspect.importers.alignment import Aligner, Slot
from brec_inspect.importers.base import ImportOptions, LogDescription, TopicInfo, TopicMeta
from brec_inspect.importers.cdr_fast import FAST_TYPES
from brec_inspect.importers.collector import TopicCollector
from brec_inspect.importers.fields import header_stamp_getter, natural_key
from brec_inspect.importers.messages import ACTION, POSE, SENSOR, Plan, make_plan
from brec_inspect.importers.selection import candidate_topics
from brec_inspect.importers.steps import StepAligner
from brec_inspect.stream import EventStream, StreamSource

PROGRESS_MIN_MESSAGES = 200_000
"""Imports of at least this many messages show a progress bar on stderr (a big bag takes seconds)."""
"""Rows per topic collected in Python lists before they become one numpy batch."""

Sink = Callable[[int, Any], None]
"""Called by a reader for every message of a topic: (log time in ns, decoded message)."""


@dataclass
class SourceInfo:
    """What a reader knows about a log before decoding messages."""

    topics: list[TopicMeta]
    start_ns: int | None = None
    end_ns: int | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def message_count(self) -> int | None:
        counts = [t.count for t in self.topics]
        return None if any(c is None for c in counts) else sum(counts)  # type: ignore[misc]

    @property
    def duration_s(self) -> float:
        # An empty bag reports start = INT64_MAX, end = 0: no negative durations.
        if self.start_ns is None or self.end_ns is None or self.end_ns < self.start_ns:
            return 0.0
        return (self.end_ns - self.start_ns) / 1e9


class TopicSource(Protocol):
    """An open topic-based log."""

    path: Path
    format: str

    def info(self) -> SourceInfo: ...

    def first_messages(self, topics: Iterable[str]) -> tuple[dict[str, Any], dict[str, str]]:
        """The first decoded message of each topic, and per topic why decoding failed."""
        ...

    def raw_decoder(self, topic: str) -> Callable[[bytes], Any] | None:
        """The generic decoder of a topic whose raw CDR bytes the reader can hand over, else None."""
        ...

    def stream(self, sinks: Mapping[str, Sink], raw_topics: Collection[str] = ()) -> None:
        """Decode every message of the sinks' topics into them (in log-time order or not); the topics in
        `raw_topics` get the undecoded bytes instead (for cdr_fast).

        Raises:
            LogReadError: the file cannot be read further, or a message cannot be decoded (topic, time).
        """
        ...


class Undecodable(Exception):
    """A topic's messages cannot be decoded; the text says why (schema, encoding)."""


def cached_decoder(cache: dict, key: Hashable, build: Callable[[], Callable]) -> Callable:
    """The decoder `build()` makes for `key`, built once; a failure is remembered too and raised again as
    Undecodable each time, so a bad schema is parsed once, not once per message."""
    if key not in cache:
        try:
            cache[key] = build()
        except Undecodable as err:
            cache[key] = str(err)
    found = cache[key]
    if isinstance(found, str):
        raise Undecodable(found)
    return found


def topic_problem(types: Sequence[str], decoder: Callable[[], object]) -> str | None:
    """Why a topic cannot be read, or None: several message types on one topic, or no `decoder()` for
    its one type."""
    if len(types) > 1:
        return f"the topic carries several types: {', '.join(types)}"
    try:
        decoder()
    except Undecodable as err:
        return str(err)
    return None


def first_per_topic(
    messages: Iterable[Any], topic_of: Callable[[Any], str], pending: set[str]
) -> Iterator[Any]:
    """The first message of each topic in `pending` (which it empties), then stop; the reader's iterator
    is closed however the loop ends, so a bag is not read to its end to describe a few topics."""
    try:
        for item in messages:
            topic = topic_of(item)
            if topic in pending:
                pending.discard(topic)
                yield item
                if not pending:
                    return
    finally:
        close = getattr(messages, "close", None)
        if close:
            close()


class TopicLogImporter:
    """What every topic-based importer (ROS1, ROS2, MCAP) shares: open the file as a TopicSource, describe
    or read it, close it. A subclass names its format and says how to open and recognise its files."""

    name: str
    extensions: tuple[str, ...]

    def open_source(self, path: Path, options: ImportOptions) -> TopicSource:
        raise NotImplementedError

    def describe(self, path: Path, options: ImportOptions) -> LogDescription:
        with contextlib.closing(self.open_source(path, options)) as source:
            return describe_topics(source, options)

    def read(self, path: Path, options: ImportOptions) -> EventStream:
        with contextlib.closing(self.open_source(path, options)) as source:
            return read_topics(source, options)


def describe_topics(source: TopicSource, options: ImportOptions) -> LogDescription:
    """Every topic with type and count, and the proposed mapping (role, detail), as `info` prints it."""
    info = source.info()
    where = str(source.path)
    notes = list(info.notes)
    plan: Plan | None = None
    first: dict[str, Any] = {}
    errors: dict[str, str] = {}
    if info.topics:
        first, errors = source.first_messages([t.name for t in info.topics if t.count != 0 and not t.error])
        try:
            plan = make_plan(where, info.topics, first, errors, options)
        except LogReadError as err:
            notes.append(f"the selection does not fit this log: {str(err).removeprefix(where + ': ')}")
    topics = []
    for t in sorted(info.topics, key=lambda t: natural_key(t.name)):
        role, detail = plan.role_of(t.name) if plan else ("", "")
        if not role and not detail and (t.error or t.name in errors):
            detail = f"cannot decode: {t.error or errors[t.name]}"
        msgtype = (
            f"{t.msgtype} ({t.encoding})" if t.encoding and t.encoding not in ("ros1", "cdr") else t.msgtype
        )
        count = t.count if t.count is not None else -1
        topics.append(TopicInfo(name=t.name, type=msgtype, count=count, role=role, detail=detail))
    if plan is not None:
        notes.extend(plan.notes)
        notes.extend(unchecked_counts(info, plan))
        if options.time_source == "header":
            bare = [p.topic for p in plan.streamed if header_stamp_getter(first.get(p.topic)) is None]
            if bare:
                notes.append(f"no header stamps on {', '.join(bare)}: log time is used there")
        if plan.sensors or plan.actions:
            clock = (
                f"resampled onto a {options.rate_hz:g} Hz event clock holding the last value"
                if options.rate_hz
                else "one event per step of the " + ("sensor" if plan.sensors else "action") + " messages"
            )
            notes.append(
                f"{len(plan.sensors)} sensor and {len(plan.actions)} action topic(s), {clock} "
                f"(stale after {options.max_gap_s:g} s); "
                "time: " + ("header stamps" if options.time_source == "header" else "log (receive) time")
            )
        else:
            notes.append(
                "no topic maps to sensors or actions by itself: name them with --sensors / --actions"
            )
    if not info.topics or info.message_count == 0:
        notes.append("the log holds no messages")
    return LogDescription(
        path=where,
        format=source.format,
        topics=tuple(topics),
        duration_s=info.duration_s,
        message_count=info.message_count,
        notes=tuple(notes),
    )


def read_topics(source: TopicSource, options: ImportOptions) -> EventStream:
    """The log as an event stream: one event per sensor step (steps.py), or on the `--rate` clock
    (alignment.py); raw values.

    Raises:
        LogReadError: no messages, nothing to map, a bad selection, undecodable or non-finite values.
    """
    where = str(source.path)
    info = source.info()
    if not info.topics or info.message_count == 0:
        raise LogReadError(f"{where}: the log holds no messages")
    wanted = candidate_topics(where, info.topics, options)
    first, errors = source.first_messages(sorted(wanted))
    plan = make_plan(where, info.topics, first, errors, options)
    if not plan.sensors and not plan.actions:
        shown = ", ".join(
            f"{t.name} ({t.msgtype})" for t in sorted(info.topics, key=lambda t: natural_key(t.name))[:6]
        )
        raise LogReadError(
            f"{where}: no topic of a type brec-inspect maps by itself (sensor_msgs/Range, LaserScan, Imu, "
            f"JointState, Twist on cmd_vel, Float32/64MultiArray); name channels with --sensors/--actions "
            f"TOPIC or TOPIC:FIELD (topics: {shown}{', ...' if len(info.topics) > 6 else ''})"
        )
    slots, widths = _layout(plan)
    header_time = options.time_source == "header"

    def start(
        advance: Callable[[int], None] | None,
    ) -> tuple[Aligner | StepAligner, dict[str, TopicCollector]]:
        """An empty aligner and a collector per streamed topic feeding it, each telling `advance`."""
        aligner: Aligner | StepAligner
        if options.rate_hz is None:
            listed = {t.name: t.count for t in info.topics}
            expected = [listed.get(p.topic) for p in plan.streamed]
            aligner = StepAligner(where, slots, widths, options.max_gap_s, expected)
        else:  # resampled onto the clock the user asked for
            aligner = Aligner(
                where,
                slots,
                widths,
                options.rate_hz,
                options.max_gap_s,
                origin_ns=info.start_ns if options.time_source == "log" else None,
                end_ns=info.end_ns if options.time_source == "log" else None,
            )
        collectors = {}
        for i, p in enumerate(plan.streamed):
            fast = FAST_TYPES.get(p.extraction.fast or "") if not header_time else None
            decode = source.raw_decoder(p.topic) if fast else None
            collectors[p.topic] = TopicCollector(
                where,
                p,
                i,
                aligner,
                first.get(p.topic),
                header_time,
                info.start_ns or 0,
                (fast, decode) if fast and decode else None,
            )
            collectors[p.topic].progress = advance
        return aligner, collectors

    streamed = {p.topic for p in plan.streamed}
    counts = [t.count for t in info.topics if t.name in streamed]
    total = None if any(c is None for c in counts) else sum(counts)  # type: ignore[misc]
    with _import_progress(where, total) as advance:
        aligner, collectors = start(advance)
        chunked = getattr(source, "stream_chunks", None)  # whole MCAP chunks, where the source can
        if chunked is None or not chunked(collectors):
            handed = sum(c.seen for c in collectors.values())
            if handed:  # the chunk path stopped part-way: what it handed on goes, the reader starts over
                if advance is not None:
                    advance(-handed)
                aligner, collectors = start(advance)
            raw = [topic for topic, c in collectors.items() if c.fast is not None]
            source.stream({topic: c.add for topic, c in collectors.items()}, raw)
        for c in collectors.values():
            c.flush()
    by_name = {t.name: t for t in info.topics}
    read_notes = []
    for topic, c in collectors.items():
        expected = by_name[topic].count
        if expected is not None and c.seen < expected:
            raise LogReadError(
                f"{where}: {topic}: the index lists {expected} messages but only {c.seen} could be read "
                f"(truncated or damaged file?)"
            )
        if expected is not None and c.seen > expected:
            read_notes.append(f"{topic}: the index lists {expected} messages; {c.seen} were read")
    aligned = aligner.finish()
    channels = {
        name: f"{p.topic}:{p.extraction.origin(j)}"
        for p in [*plan.sensors, *plan.actions]
        for j, name in enumerate(p.extraction.names)
    }
    pose = aligned.matrices["pose"] if plan.pose and plan.pose.topic in aligned.present else None
    return EventStream(
        time_s=aligned.time_s,
        x=aligned.matrices["x"],
        y=aligned.matrices["y"],
        sensor_names=tuple(n for p in plan.sensors for n in p.extraction.names),
        action_names=tuple(n for p in plan.actions for n in p.extraction.names),
        source=StreamSource(
            where,
            source.format,
            channels,
            tuple(dict.fromkeys([*info.notes, *plan.notes, *unchecked_counts(info, plan), *read_notes])),
        ),
        start_time_ns=aligned.start_time_ns,
        pose=pose,
        gaps=aligned.gaps,
    )


def unchecked_counts(info: SourceInfo, plan: Plan) -> list[str]:
    """A note naming the topics that are not read and whose message counts are an index's promise (an
    MCAP summary, a bag's chunk index, metadata.yaml): `info` shows them as listed, not as verified. The
    topics that are read are checked against their counts (`read_topics`)."""
    read = {p.topic for p in plan.streamed}
    names = [t.name for t in info.topics if t.name not in read and t.count and not t.counted]
    if not names:
        return []
    shown = ", ".join(sorted(names, key=natural_key)[:6]) + (", ..." if len(names) > 6 else "")
    return [f"message counts of {shown} are what the log's index lists, not checked (streamed topics are)"]


def _layout(plan: Plan) -> tuple[list[Slot], dict[str, int]]:
    slots: list[Slot] = []
    widths = {"x": 0, "y": 0}
    for p in plan.streamed:
        matrix = {SENSOR: "x", ACTION: "y", POSE: "pose"}[p.role]
        width = len(p.extraction.names)
        slots.append(Slot(p.topic, matrix, widths.get(matrix, 0), width, required=p.role != POSE))
        widths[matrix] = widths.get(matrix, 0) + width
    return slots, widths


@contextlib.contextmanager
def _import_progress(where: str, total: int | None) -> Iterator[Callable[[int], None] | None]:
    """A progress bar over messages for big imports (advanced once per batch, so it costs nothing)."""
    from rich.console import Console

    console = Console(stderr=True)
    if total is None or total < PROGRESS_MIN_MESSAGES or not console.is_terminal:
        yield None
        return
    from rich.progress import Progress

    with Progress(console=console, transient=True) as bar:
        task = bar.add_task(f"importing {Path(where).name}", total=total)
        yield lambda n: bar.advance(task, n)
