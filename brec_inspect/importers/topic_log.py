"""The shape every topic-based log (ROS1 bag, ROS2 bag, MCAP) shares: topics → plan → aligned event stream.

A reader (rosbag.py, mcap_file.py) only lists topics, decodes first messages and streams decoded messages
into callbacks. This module plans the mapping (messages.py), collects each topic's rows in small batches,
checks them (NaN/inf, header time going backwards) and turns them into events: one per step of the
sensor messages (steps.py), or, with `--rate`, resampled onto a fixed event clock (alignment.py).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Collection, Hashable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from brec_inspect.errors import LogReadError
from brec_inspect.importers.alignment import Aligner, Slot, times_ns
from brec_inspect.importers.base import ImportOptions, LogDescription, TopicInfo
from brec_inspect.importers.cdr_fast import FAST_TYPES
from brec_inspect.importers.messages import (
    ACTION,
    POSE,
    SENSOR,
    Plan,
    TopicMeta,
    TopicPlan,
    candidate_topics,
    header_stamp_getter,
    make_plan,
    natural_key,
)
from brec_inspect.importers.steps import StepAligner
from brec_inspect.stream import EventStream, StreamSource

BATCH = 1024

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
    aligner: Aligner | StepAligner
    if options.rate_hz is None:
        aligner = StepAligner(where, slots, widths, options.max_gap_s)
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
    header_time = options.time_source == "header"
    t0 = info.start_ns or 0
    collectors = {}
    for i, p in enumerate(plan.streamed):
        fast = FAST_TYPES.get(p.extraction.fast or "") if not header_time else None
        decode = source.raw_decoder(p.topic) if fast else None
        collectors[p.topic] = _Collector(
            where,
            p,
            i,
            aligner,
            first.get(p.topic),
            header_time,
            t0,
            (fast, decode) if fast and decode else None,
        )
    raw = [topic for topic, c in collectors.items() if c.fast is not None]
    counts = [t.count for t in info.topics if t.name in collectors]
    total = None if any(c is None for c in counts) else sum(counts)  # type: ignore[misc]
    with _import_progress(where, total) as advance:
        for c in collectors.values():
            c.progress = advance
        source.stream({topic: c.add for topic, c in collectors.items()}, raw)
        for c in collectors.values():
            c.flush()
    by_name = {t.name: t for t in info.topics}
    for topic, c in collectors.items():
        expected = by_name[topic].count
        if expected is not None and c.seen < expected:
            raise LogReadError(
                f"{where}: {topic}: the index lists {expected} messages but only {c.seen} could be read "
                f"(truncated or damaged file?)"
            )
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
        source=StreamSource(where, source.format, channels, tuple(dict.fromkeys([*info.notes, *plan.notes]))),
        start_time_ns=aligned.start_time_ns,
        pose=pose,
        gaps=aligned.gaps,
    )


def _layout(plan: Plan) -> tuple[list[Slot], dict[str, int]]:
    slots: list[Slot] = []
    widths = {"x": 0, "y": 0}
    for p in plan.streamed:
        matrix = {SENSOR: "x", ACTION: "y", POSE: "pose"}[p.role]
        width = len(p.extraction.names)
        slots.append(Slot(p.topic, matrix, widths.get(matrix, 0), width, required=p.role != POSE))
        widths[matrix] = widths.get(matrix, 0) + width
    return slots, widths


def _no_fast_path(raws: list[bytes]) -> None:
    return None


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


class _Collector:
    """Rows of one topic, batched: checks them and hands each batch to the aligner."""

    def __init__(
        self,
        where: str,
        plan: TopicPlan,
        slot: int,
        aligner: Aligner | StepAligner,
        first: Any,
        header_time: bool,
        t0_ns: int,
        fast: tuple[Callable, Callable] | None = None,
    ) -> None:
        """`fast`: (batch decoder from cdr_fast, generic decoder): the rows are then raw CDR messages."""
        self.where = where
        self.fast = fast
        self.t0_ns = t0_ns
        self.plan = plan
        self.slot = slot
        self.aligner = aligner
        self.times: list[int] = []
        self.rows: list[Any] = []
        self.flushed = 0
        self.stamp = header_stamp_getter(first) if header_time and first is not None else None
        self.last_stamp: int | None = None
        self.progress: Callable[[int], None] | None = None
        row = plan.extraction.row
        times, rows = self.times, self.rows
        times_append, rows_append = times.append, rows.append
        stamp = self.stamp
        flush = self.flush

        if fast is not None:

            def add_raw(t: int, raw: bytes) -> None:
                rows_append(raw)
                times_append(t)
                if len(times) >= BATCH:
                    flush()

            self.add = add_raw
            return

        def fail(err: Exception) -> LogReadError:
            del rows[len(times) :]
            return LogReadError(
                f"{where}: {plan.topic} message {self.seen}: "
                f"cannot read {', '.join(plan.extraction.fields)}: "
                f"{type(err).__name__}: {err}"
            )

        if stamp is None:

            def add(t: int, msg: Any) -> None:
                try:
                    rows_append(row(msg))
                except Exception as err:  # the message lacks the field, or it has the wrong type
                    raise fail(err) from err
                times_append(t)
                if len(times) >= BATCH:
                    flush()

        else:

            def add(t: int, msg: Any) -> None:
                try:
                    rows_append(row(msg))
                    times_append(stamp(msg))
                except Exception as err:
                    raise fail(err) from err
                if len(times) >= BATCH:
                    flush()

        self.add = add

    @property
    def seen(self) -> int:
        return self.flushed + len(self.times)

    def flush(self) -> None:
        if not self.times:
            return
        plan = self.plan
        rows = self._decode_raw() if self.fast is not None else self.rows
        try:
            values = plan.extraction.to_matrix(rows)
        except (ValueError, TypeError, IndexError) as err:
            text = str(err)
            if text.startswith("row "):
                i, _, rest = text[4:].partition(":")
                text = f"message {self.flushed + int(i)}:{rest}" if i.isdigit() else text
            raise LogReadError(f"{self.where}: {plan.topic}: {text}") from err
        times = times_ns(self.times, lambda i: f"{self.where}: {plan.topic} message {self.flushed + i}")
        bad = ~np.isfinite(values)
        if bad.any():
            i, j = (int(v) for v in np.argwhere(bad)[0])
            raise LogReadError(
                f"{self.where}: {plan.topic} message {self.flushed + i} ({self._clock(times[i])}): "
                f"{plan.extraction.names[j]} is {values[i, j]}"
            )
        if self.stamp is not None:
            self._check_stamps(times)
        self.aligner.add(self.slot, times, values)
        self.flushed += len(self.times)
        if self.progress is not None:
            self.progress(len(self.times))
        self.times.clear()
        self.rows.clear()

    def _decode_raw(self) -> Any:
        """Rows from a batch of raw messages: the fast batch decoder where its layout fits and its first
        message agrees with the generic decoder, else the generic decoder message by message."""
        assert self.fast is not None
        batch, decode = self.fast
        raws = self.rows
        extraction = self.plan.extraction
        fast = batch(raws)
        if fast is not None:
            expected = extraction.to_matrix([extraction.row(self._decode_one(decode, raws[0], 0))])
            if np.array_equal(extraction.to_matrix(fast[:1]), expected, equal_nan=True):
                return fast
            # A type that only shares the name: the generic decoder from now on (the rows stay raw bytes).
            self.fast = (_no_fast_path, decode)
        rows = []
        for i, raw in enumerate(raws):
            msg = self._decode_one(decode, raw, i)
            try:
                rows.append(extraction.row(msg))
            except Exception as err:
                raise LogReadError(
                    f"{self.where}: {self.plan.topic} message {self.flushed + i}: cannot read "
                    f"{', '.join(extraction.fields)}: {type(err).__name__}: {err}"
                ) from err
        return rows

    def _decode_one(self, decode: Callable, raw: bytes, i: int) -> Any:
        try:
            return decode(raw)
        except Exception as err:
            raise LogReadError(
                f"{self.where}: {self.plan.topic} message {self.flushed + i} ({self._clock(self.times[i])}): "
                f"does not decode: {type(err).__name__}: {' '.join(str(err).split())[:200]}"
            ) from err

    def _check_stamps(self, times: np.ndarray) -> None:
        zero = np.flatnonzero(times <= 0)
        if zero.size:
            i = int(zero[0])
            raise LogReadError(
                f"{self.where}: {self.plan.topic} message {self.flushed + i}: "
                f"header stamp is {int(times[i])} "
                "(unset); use --time log"
            )
        previous = np.r_[self.last_stamp if self.last_stamp is not None else times[0], times[:-1]]
        back = np.flatnonzero(times < previous)
        if back.size:
            i = int(back[0])
            raise LogReadError(
                f"{self.where}: {self.plan.topic} message {self.flushed + i}: header time goes backwards "
                f"({self._clock(previous[i])} -> {self._clock(times[i])}); use --time log"
            )
        self.last_stamp = int(times[-1])

    def _clock(self, t_ns: int | np.integer) -> str:
        """A message time for error messages: seconds from the log's start (log time), else absolute."""
        t = int(t_ns)
        if self.stamp is None and self.t0_ns and t >= self.t0_ns:
            return f"t={(t - self.t0_ns) / 1e9:.3f} s"
        return f"stamp {t / 1e9:.9f} s"
