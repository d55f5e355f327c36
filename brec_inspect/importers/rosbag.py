"""ROS1 bags and ROS2 bags (folders with metadata.yaml, .db3 files) → event streams, through rosbags.

rosbags' `AnyReader` builds one typestore from every connection's definition when it opens, so a single
unparsable schema (a service-event bag stores the .srv text) makes the whole bag unreadable. Here the
same low-level readers (`rosbags.rosbag1.Reader`, `rosbags.rosbag2.Reader`) are used, and each message
type gets its own typestore, so one bad schema only makes its own topics undecodable. ROS2 bags without
definitions use the typestore of `--ros-distro`. Databases are opened read-only with `immutable=1`
(rosbags does this), so a read never writes -shm/-wal files beside the log.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable, Collection, Iterable, Mapping
from functools import partial
from pathlib import Path
from typing import Any

from rosbags.interfaces import Connection, MessageDefinitionFormat
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

from brec_inspect.errors import BrecError, LogReadError
from brec_inspect.importers.base import ImportOptions, TopicMeta
from brec_inspect.importers.collector import TopicCollector
from brec_inspect.importers.fields import normalize_type
from brec_inspect.importers.ros2_metadata import (
    StorageFigures,
    check_metadata_text,
    span_text,
    storage_figures,
    unmatched_connections,
)
from brec_inspect.importers.topic_log import (
    Sink,
    SourceInfo,
    TopicLogImporter,
    Undecodable,
    cached_decoder,
    first_per_topic,
    topic_problem,
)

ROS1_MAGIC = b"#ROSBAG"
SQLITE_MAGIC = b"SQLite format 3\x00"

DISTROS = {
    s.name.removeprefix("ROS2_").removeprefix("ROS1_").lower(): s for s in Stores if s is not Stores.EMPTY
}
"""`--ros-distro` names: humble, jazzy, foxy, ..., noetic, latest."""


def _head(path: Path, n: int = 16) -> bytes:
    try:
        with path.open("rb") as f:
            return f.read(n)
    except OSError:
        return b""


@functools.lru_cache(maxsize=16)
def typestore_for(distro: str):
    """The rosbags typestore of a ROS distribution named by `--ros-distro` (one per process: a typestore
    compiles each message type's deserializer on first use, which costs more than reading a small bag)."""
    key = distro.strip().lower()
    if key not in DISTROS:
        raise BrecError(f"--ros-distro {distro!r} is not known; choose one of {', '.join(sorted(DISTROS))}")
    return get_typestore(DISTROS[key])


@functools.lru_cache(maxsize=256)
def _definition_store(msgtype: str, idl: bool, data: str) -> Any:
    """A typestore of one message definition as the log stores it, shared by every log that stores the
    same text (the key is the whole text, so a changed definition gets its own store); Undecodable if the
    text does not define `msgtype`."""
    fmt = "ros2idl" if idl else "msg"
    try:
        types = _idl_types(data) if idl else get_types_from_msg(data, msgtype)
        store = get_typestore(Stores.EMPTY)
        store.register(types)
    except Exception as err:  # rosbags' parsers raise several types on bad text
        if "\n---" in data:
            raise Undecodable(
                f"its schema {msgtype!r} is a service definition (request --- response), not a message"
            ) from None
        text = " ".join(str(err).split())[:160] or type(err).__name__
        raise Undecodable(f"its {fmt} schema {msgtype!r} does not parse: {text}") from None
    if msgtype not in store.fielddefs:
        raise Undecodable(f"its {fmt} schema does not define {msgtype!r}")
    return store


class RosbagSource:
    """An open ROS1 or ROS2 bag: topics, first messages, and streaming decoded messages."""

    def __init__(
        self,
        path: Path,
        reader: Any,
        ros1: bool,
        format: str,
        options: ImportOptions,
        notes: list[str] | None = None,
    ) -> None:
        self.path = path
        self.format = format
        self.label = "ROS1 bag" if ros1 else "ROS2 bag"
        self.reader = reader
        self.ros1 = ros1
        self.distro = options.ros_distro
        if self.distro.strip().lower() not in DISTROS:
            typestore_for(self.distro)  # raises the error that lists the known names
        self._notes = notes or []
        self._decoders: dict[tuple, Callable[[bytes], Any] | str] = {}
        self._info: SourceInfo | None = None

    # ------------------------------------------------------------------------------------------- decoding

    def _decoder(self, conn: Connection) -> Callable[[bytes], Any]:
        """The deserializer of a connection, built once per message definition; Undecodable if impossible."""
        key = (conn.msgtype, conn.msgdef.format, conn.msgdef.data)
        return cached_decoder(self._decoders, key, lambda: self._build_decoder(conn))

    def _build_decoder(self, conn: Connection) -> Callable[[bytes], Any]:
        msgtype = conn.msgtype
        if conn.msgdef.format == MessageDefinitionFormat.NONE or not conn.msgdef.data.strip():
            store = typestore_for(self.distro)
            if msgtype not in store.fielddefs:
                raise Undecodable(
                    f"the bag has no definition of {msgtype} and the ROS {self.distro} typestore "
                    f"does not know it "
                    "(--ros-distro picks another)"
                )
        else:
            idl = conn.msgdef.format == MessageDefinitionFormat.IDL
            store = _definition_store(msgtype, idl, conn.msgdef.data)
        deserialize = store.deserialize_ros1 if self.ros1 else store.deserialize_cdr

        def decode(raw: bytes, deserialize: Callable = deserialize, msgtype: str = msgtype) -> Any:
            return deserialize(raw, msgtype)

        return decode

    # ------------------------------------------------------------------------------------------- topics

    def info(self) -> SourceInfo:
        if self._info is not None:
            return self._info
        by_topic: dict[str, list[Connection]] = {}
        for conn in self.reader.connections:
            by_topic.setdefault(conn.topic, []).append(conn)
        stored = None if self.ros1 else storage_figures(self.reader)
        topics = []
        for name, conns in by_topic.items():
            types = sorted({c.msgtype for c in conns})
            error = topic_problem(types, partial(self._decoder, conns[0]))
            # rosbags writes ROS1 types as 'pkg/msg/Name'; show them as the bag has them ('pkg/Name').
            shown = normalize_type(types[0]) if self.ros1 else types[0]
            count, counted = self._topic_count(name, conns, stored)
            topics.append(TopicMeta(name, shown, count, "ros1" if self.ros1 else "cdr", error, counted))
        count = sum(t.count or 0 for t in topics)
        # rosbags' end_time is one nanosecond after the last message; an empty bag has start INT64_MAX.
        start, end = self.reader.start_time, self.reader.end_time - 1
        if stored is not None and stored.span is not None and (start, end) != stored.span:
            # metadata.yaml's starting_time, duration and message_count are text anyone can edit.
            self._notes.append(
                f"metadata.yaml gives {self.reader.message_count!r} messages over "
                f"{span_text(start, end)}; the storage holds {stored.total} over "
                f"{span_text(*stored.span)}: the storage's time range is used"
            )
            start, end = stored.span
        self._info = SourceInfo(topics, start if count else None, end if count else None, list(self._notes))
        return self._info

    def _topic_count(
        self, name: str, conns: list[Connection], stored: StorageFigures | None
    ) -> tuple[int | None, bool]:
        """A topic's message count and whether it was counted over the stored messages (True) or taken
        from an index (False). A ROS2 count from metadata.yaml is used only where the storage agrees."""
        listed = [c.msgcount if isinstance(c.msgcount, int) else -1 for c in conns]  # YAML may hold text
        if self.ros1:
            return sum(max(n, 0) for n in listed), False
        in_storage = None if stored is None else stored.counts.get(name, 0)
        if all(n >= 0 for n in listed) and sum(listed) > 0 and in_storage in (None, sum(listed)):
            return sum(listed), stored is not None and stored.exact
        said = f"{name}: metadata.yaml lists {', '.join(repr(c.msgcount) for c in conns)} messages"
        if stored is not None and stored.exact:
            self._notes.append(f"{said}; counted from the storage file instead ({in_storage})")
            return in_storage, True
        counted = self._stored_count(conns)
        if counted is None:
            self._notes.append(
                f"{said}; the storage file cannot be read to count them (damaged?), so the count is unknown"
            )
            return None, False
        self._notes.append(f"{said}; counted from the storage file instead ({counted})")
        return counted, True

    def _connections(self, topics: Iterable[str]) -> list[Connection]:
        wanted = set(topics)
        return [c for c in self.reader.connections if c.topic in wanted]

    def _stored_count(self, conns: list[Connection]) -> int | None:
        """How many messages the storage file holds for these connections (read through); None where it
        cannot be read."""
        try:
            return sum(1 for _ in self.reader.messages(connections=conns))
        except Exception:  # a damaged storage file: the caller notes that the count is unknown
            return None

    def first_messages(self, topics: Iterable[str]) -> tuple[dict[str, Any], dict[str, str]]:
        conns = [c for c in self._connections(topics) if c.msgcount != 0 or not self.ros1]
        first: dict[str, Any] = {}
        errors: dict[str, str] = {}
        pending = {c.topic for c in conns}
        for c in conns:
            try:
                self._decoder(c)
            except Undecodable as err:
                errors[c.topic] = str(err)
                pending.discard(c.topic)
        conns = [c for c in conns if c.topic in pending]
        if not conns:
            return first, errors
        messages = self.reader.messages(connections=conns)
        try:
            for conn, _, raw in first_per_topic(messages, lambda m: m[0].topic, pending):
                try:
                    first[conn.topic] = self._decoder(conn)(raw)
                except Exception as err:
                    errors[conn.topic] = (
                        f"the first message does not decode with its definition: {_reason(err)}"
                    )
        except BrecError:
            raise
        except Exception as err:
            raise LogReadError(f"{self.path}: cannot read the {self.label}: {_reason(err)}") from err
        return first, errors

    def raw_decoder(self, topic: str) -> Callable[[bytes], Any] | None:
        """ROS2 bags hand raw CDR bytes of a topic to cdr_fast (its decoder checks and backs them up)."""
        conns = self._connections([topic])
        if self.ros1 or not conns:
            return None
        try:
            decoders = {id(self._decoder(c)) for c in conns}
            return self._decoder(conns[0]) if len(decoders) == 1 else None
        except Undecodable:
            return None

    def stream(self, sinks: Mapping[str, Sink], raw_topics: Collection[str] = ()) -> None:
        conns = self._connections(sinks)
        raw_set = set(raw_topics)
        routes: dict[int, tuple[Callable | None, Sink]] = {}
        for c in conns:
            try:
                routes[c.id] = (None if c.topic in raw_set else self._decoder(c), sinks[c.topic])
            except Undecodable as err:
                raise LogReadError(f"{self.path}: {c.topic}: {err}") from None
        t0 = self.info().start_ns or 0
        t = t0
        try:
            for conn, t, raw in self.reader.messages(connections=conns):
                decode, sink = routes[conn.id]
                if decode is None:
                    if not isinstance(raw, bytes | bytearray | memoryview):  # a .db3 row holding text
                        raise LogReadError(
                            f"{self.path}: {conn.topic} at t={(t - t0) / 1e9:.3f} s: the message is stored "
                            f"as {type(raw).__name__}, not bytes; the log is damaged"
                        )
                    sink(t, raw)
                    continue
                try:
                    msg = decode(raw)
                except Exception as err:
                    raise LogReadError(
                        f"{self.path}: {conn.topic} at t={(t - t0) / 1e9:.3f} s: "
                        f"cannot decode {conn.msgtype}: "
                        f"{_reason(err)}"
                    ) from err
                sink(t, msg)
        except BrecError:
            raise
        except Exception as err:  # rosbags raises ReaderError, struct/zlib/lz4 errors on damaged data
            raise LogReadError(
                f"{self.path}: cannot read the {self.label} after t={(t - t0) / 1e9:.3f} s: {_reason(err)}"
            ) from err

    def stream_chunks(self, collectors: Mapping[str, TopicCollector]) -> bool:
        """Every message of the collectors' topics from whole MCAP chunks (mcap_chunks), chunk by chunk,
        when the bag's storage and every message fit that path; False otherwise, after which what was
        handed on is discarded (new collectors) and `stream` reads the bag."""
        if self.ros1 or any(c.stamp is not None for c in collectors.values()):
            return False
        # numba: imported (and its cached code loaded) only when a bag is read this way
        from brec_inspect.importers.mcap_chunks import chunked_storage, read_chunked

        topics = list(collectors)
        generic = {t: self.raw_decoder(t) for t in topics if collectors[t].fast is None}
        if None in generic.values():
            return False
        storage = chunked_storage(self.reader, self._connections(collectors))
        if storage is None:
            return False
        decoders = [partial(collectors[t].decode_rows, decode=generic.get(t)) for t in topics]
        by_index = [collectors[t] for t in topics]
        return read_chunked(storage, topics, decoders, lambda k, t, v: by_index[k].add_values(t, v))

    def close(self) -> None:
        # Closing a reader that failed half-way must not hide the real error.
        with contextlib.suppress(Exception):
            self.reader.close()


def _idl_types(data: str) -> dict:
    sep = "=" * 80 + "\n"
    types: dict = {}
    if data.startswith(f"{sep}IDL: "):
        for block in data.split(sep)[1:]:
            _, idl = block.split("\n", 1)
            types.update(get_types_from_idl(idl))
    else:
        types.update(get_types_from_idl(data))
    return types


def _reason(err: BaseException) -> str:
    text = " ".join(str(err).split())
    if isinstance(err, AssertionError) or not text:
        text = "inconsistent data" + (f" ({text})" if text else "")
    return (
        f"{type(err).__name__}: {text[:300]}"
        if type(err).__name__ not in ("ReaderError", "LogReadError")
        else text
    )


# ------------------------------------------------------------------------------------------------ opening


def _open_ros1(path: Path, options: ImportOptions) -> RosbagSource:
    from rosbags.rosbag1 import Reader

    head = _head(path, 16)
    if head.startswith(ROS1_MAGIC) and not head.startswith(b"#ROSBAG V2.0"):
        version = head[len(ROS1_MAGIC) :].split(b"\n")[0].decode("ascii", "replace").strip()
        raise LogReadError(
            f"{path}: ROS1 bag format {version} is not supported (only V2.0, ROS Groovy and later)"
        )
    reader = Reader(path)
    try:
        reader.open()
    except Exception as err:
        text = _reason(err)
        if "not indexed" in text:
            text = "the bag has no index (the recording was interrupted?); run `rosbag reindex` on it"
        raise LogReadError(f"{path}: cannot open the ROS1 bag: {text}") from err
    return RosbagSource(path, reader, ros1=True, format="ros1-bag", options=options)


def _open_ros2(path: Path, options: ImportOptions) -> RosbagSource:
    from rosbags.rosbag2 import Reader

    if path.is_dir() and not (path / "metadata.yaml").is_file():
        inside = sorted(p.name for p in path.iterdir())[:8]
        raise LogReadError(
            f"{path}: a folder, but not a ROS2 bag: it has no metadata.yaml"
            + (f" (it holds {', '.join(inside)})" if inside else " (it is empty)")
        )
    if path.is_dir():
        check_metadata_text(path / "metadata.yaml")
    reader = _open_reader(Reader, path)
    notes: list[str] = []
    if path.is_dir():
        unmatched, files = unmatched_connections(reader)
        if unmatched and len(files) == 1:
            # rosbags pairs metadata.yaml's topics with the storage's by type and QoS; when the two disagree
            # (ros2/rosbag2's talker test bag) it silently yields nothing. The storage file alone is complete.
            reader.close()
            reader = _open_reader(Reader, files[0])
            notes.append(
                f"metadata.yaml does not match {files[0].name} for {', '.join(sorted(unmatched))} "
                f"(QoS or type): "
                f"read {files[0].name} directly"
            )
        elif unmatched:
            reader.close()
            raise LogReadError(
                f"{path}: metadata.yaml does not match the storage files for {', '.join(sorted(unmatched))}; "
                "open one storage file directly"
            )
    return RosbagSource(path, reader, ros1=False, format="ros2-bag", options=options, notes=notes)


def _open_reader(reader_class: Any, path: Path) -> Any:
    try:
        reader = reader_class(path)
        reader.open()
    except Exception as err:  # ReaderError, FileNotFoundError, YAML and sqlite errors
        raise LogReadError(f"{path}: cannot open the ROS2 bag: {_reason(err)}") from err
    return reader


class Ros1BagImporter(TopicLogImporter):
    """ROS1 bag files (format 2.0, any chunk compression rosbags reads: none, bz2, lz4)."""

    name = "ros1-bag"
    extensions = (".bag",)

    def sniff(self, path: Path) -> bool:
        return path.is_file() and _head(path, len(ROS1_MAGIC)) == ROS1_MAGIC

    def open_source(self, path: Path, options: ImportOptions) -> RosbagSource:
        return _open_ros1(path, options)


class Ros2BagImporter(TopicLogImporter):
    """ROS2 bags: a folder with metadata.yaml (sqlite3 or mcap storage), or one .db3 file."""

    name = "ros2-bag"
    extensions = (".db3",)

    def sniff(self, path: Path) -> bool:
        # The only importer for folders: a folder that is not a bag gets this importer's clear error.
        return path.is_dir() or (path.is_file() and _head(path, len(SQLITE_MAGIC)) == SQLITE_MAGIC)

    def open_source(self, path: Path, options: ImportOptions) -> RosbagSource:
        return _open_ros2(path, options)
