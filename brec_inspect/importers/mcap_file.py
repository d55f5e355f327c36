"""Plain MCAP files → event streams, through the `mcap` reader and its decoders.

Message encodings: `ros1` (mcap_ros1), `cdr` with a ros2msg schema (mcap_ros2) or a ros2idl schema
(rosbags), `protobuf` (mcap_protobuf) and `json` (decoded here: mcap ships no JSON decoder). A decoder is
made per channel, so a channel whose schema does not parse (service events) only fails itself. Files
without a usable summary (a recorder that crashed) are scanned from the start.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping
from functools import partial
from pathlib import Path
from types import SimpleNamespace
from typing import IO, Any

from mcap.reader import SeekingReader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from brec_inspect.errors import BrecError, LogReadError
from brec_inspect.importers.base import ImportOptions, TopicMeta
from brec_inspect.importers.topic_log import (
    Sink,
    SourceInfo,
    TopicLogImporter,
    Undecodable,
    cached_decoder,
    first_per_topic,
    topic_problem,
)

MAGIC = b"\x89MCAP0\r\n"
ENCODINGS = ("ros1", "cdr", "protobuf", "json")


def _namespace(obj: dict) -> SimpleNamespace:
    return SimpleNamespace(**obj)


def _json_decoder(data: bytes | memoryview) -> Any:
    return json.loads(bytes(data), object_hook=_namespace)


def make_decoder(channel: Channel, schema: Schema | None) -> Callable[[bytes], Any]:
    """The decoder for a channel's messages; Undecodable naming the encoding and schema if there is none."""
    enc = channel.message_encoding
    schema_enc = schema.encoding if schema else ""
    name = schema.name if schema else "(no schema)"
    if enc == "json":
        return _json_decoder
    try:
        if enc == "cdr" and schema_enc == "ros2msg":
            from mcap_ros2.decoder import DecoderFactory as Ros2Factory

            # Its vendored parser prints 'Error with: ...' to stderr before raising: keep the CLI to one line.
            with contextlib.redirect_stderr(io.StringIO()):
                decoder = Ros2Factory().decoder_for(enc, schema)
        elif enc == "cdr" and schema_enc == "ros2idl" and schema is not None:
            from rosbags.typesys import Stores, get_typestore

            from brec_inspect.importers.rosbag import _idl_types

            store = get_typestore(Stores.EMPTY)
            store.register(_idl_types(schema.data.decode()))
            msgtype = schema.name

            def decoder(data: bytes, store: Any = store, msgtype: str = msgtype) -> Any:
                return store.deserialize_cdr(bytes(data), msgtype)

        elif enc == "ros1" and schema_enc == "ros1msg":
            from mcap_ros1.decoder import DecoderFactory as Ros1Factory

            decoder = Ros1Factory().decoder_for(enc, schema)
        elif enc == "protobuf" and schema_enc == "protobuf":
            from mcap_protobuf.decoder import DecoderFactory as ProtobufFactory

            decoder = ProtobufFactory().decoder_for(enc, schema)
        else:
            raise Undecodable(
                f"message encoding {enc!r} with schema {name!r} ({schema_enc or 'no schema encoding'}) "
                f"is not one "
                f"brec-inspect decodes ({', '.join(ENCODINGS)}; cdr needs a ros2msg or ros2idl schema)"
            )
    except Undecodable:
        raise
    except Exception as err:  # the decoder libraries raise many types on a schema they cannot parse
        if schema is not None and b"\n---" in schema.data:
            raise Undecodable(
                f"its schema {name!r} is a service definition (request --- response), not a message"
            ) from None
        raise Undecodable(f"its {schema_enc} schema {name!r} does not parse: {_short(err)}") from None
    if decoder is None:
        raise Undecodable(f"no decoder for message encoding {enc!r} with schema {name!r} ({schema_enc})")
    return decoder


def _short(err: BaseException) -> str:
    text = " ".join(str(err).split())[:200]
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


class McapSource:
    """An open MCAP file."""

    format = "mcap"

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            self._file: IO[bytes] = path.open("rb")
        except OSError as err:
            raise LogReadError(f"{path}: cannot open: {err.strerror}") from err
        head = self._file.read(len(MAGIC))
        if head != MAGIC:
            self._file.close()
            raise LogReadError(f"{path}: {_bad_magic(head)}")
        size = os.fstat(self._file.fileno()).st_size
        self._size = size
        self._file.seek(0)
        try:
            self._reader = SeekingReader(self._file, record_size_limit=max(size, 4096))
        except Exception as err:
            self._file.close()
            raise LogReadError(f"{path}: cannot read the MCAP header: {_short(err)}") from err
        self._summary = None
        self._notes: list[str] = []
        try:
            self._summary = self._reader.get_summary()
        except Exception as err:
            self._notes.append(
                f"no readable summary at the end ({_short(err)}): the file was scanned from the start"
            )
        if self._summary is not None and not self._summary.chunk_indexes and self._summary.statistics is None:
            self._summary = None
        self._decoders: dict[int, Callable | str] = {}
        self._info: SourceInfo | None = None
        self._channels: dict[int, Channel] = {}
        self._schemas: dict[int, Schema] = {}

    def close(self) -> None:
        self._file.close()

    # ------------------------------------------------------------------------------------------- records

    def _linear(self) -> Iterator[tuple[Schema | None, Channel, Message]]:
        """Every message in file order, reading records from the start (no summary needed)."""
        self._file.seek(0)
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        count = 0
        try:
            for record in StreamReader(self._file, record_size_limit=max(self._size, 4096)).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    channel = channels.get(record.channel_id)
                    if channel is None:
                        raise LogReadError(
                            f"{self.path}: message {count} names channel {record.channel_id}, "
                            "which the file never defines"
                        )
                    count += 1
                    yield schemas.get(channel.schema_id), channel, record
        except BrecError:
            raise
        except Exception as err:
            raise LogReadError(
                f"{self.path}: the MCAP file is truncated or damaged near byte {self._file.tell()} "
                f"(after {count} messages): {_short(err)}"
            ) from err

    def _messages(
        self, topics: Iterable[str] | None, ordered: bool
    ) -> Iterator[tuple[Schema | None, Channel, Message]]:
        wanted = None if topics is None else set(topics)
        if self._summary is None:
            for item in self._linear():
                if wanted is None or item[1].topic in wanted:
                    yield item
            return
        try:
            yield from self._reader.iter_messages(
                topics=None if wanted is None else sorted(wanted), log_time_order=ordered
            )
        except BrecError:
            raise
        except Exception as err:
            raise LogReadError(f"{self.path}: cannot read the MCAP file: {_short(err)}") from err

    def _decoder(self, channel: Channel, schema: Schema | None) -> Callable:
        return cached_decoder(self._decoders, channel.id, lambda: make_decoder(channel, schema))

    # ------------------------------------------------------------------------------------------- topics

    def info(self) -> SourceInfo:
        if self._info is not None:
            return self._info
        counts: dict[int, int] = {}
        start = end = None
        if self._summary is not None:
            self._channels = dict(self._summary.channels)
            self._schemas = dict(self._summary.schemas)
            stats = self._summary.statistics
            if stats is not None:
                counts = dict(stats.channel_message_counts)
                if stats.message_count:
                    start, end = stats.message_start_time, stats.message_end_time
        scanned = self._summary is None or self._summary.statistics is None
        if scanned:
            for schema, channel, message in self._messages(None, ordered=False):
                self._channels.setdefault(channel.id, channel)
                if schema is not None:
                    self._schemas.setdefault(schema.id, schema)
                counts[channel.id] = counts.get(channel.id, 0) + 1
                start = message.log_time if start is None else min(start, message.log_time)
                end = message.log_time if end is None else max(end, message.log_time)
        by_topic: dict[str, list[Channel]] = {}
        for channel in self._channels.values():
            by_topic.setdefault(channel.topic, []).append(channel)
        topics = []
        for name, channels in by_topic.items():
            schemas = [self._schemas.get(c.schema_id) for c in channels]
            types = sorted({s.name if s else "" for s in schemas})
            encodings = sorted({c.message_encoding for c in channels})
            error = topic_problem(types, partial(self._decoder, channels[0], schemas[0]))
            topics.append(
                TopicMeta(
                    name,
                    types[0] or f"(schemaless {encodings[0]})",
                    sum(counts.get(c.id, 0) for c in channels),
                    "/".join(encodings),
                    error,
                    counted=scanned,
                )
            )
        self._info = SourceInfo(topics, start, end, list(self._notes))
        return self._info

    def first_messages(self, topics: Iterable[str]) -> tuple[dict[str, Any], dict[str, str]]:
        info = self.info()
        wanted = set(topics)
        errors = {t.name: t.error for t in info.topics if t.name in wanted and t.error}
        pending = {t.name for t in info.topics if t.name in wanted and not t.error and t.count != 0}
        first: dict[str, Any] = {}
        if not pending:
            return first, errors
        messages = self._messages(pending, ordered=False)
        for schema, channel, message in first_per_topic(messages, lambda m: m[1].topic, pending):
            try:
                first[channel.topic] = self._decoder(channel, schema)(message.data)
            except Exception as err:
                errors[channel.topic] = f"the first message does not decode: {_short(err)}"
        return first, errors

    def raw_decoder(self, topic: str) -> Callable[[bytes], Any] | None:
        return None  # every message is decoded by its channel's decoder

    def stream(self, sinks: Mapping[str, Sink], raw_topics: Collection[str] = ()) -> None:
        t0 = self.info().start_ns or 0
        decoders: dict[int, tuple[Callable, Sink]] = {}
        for schema, channel, message in self._messages(sinks, ordered=self._summary is not None):
            route = decoders.get(channel.id)
            if route is None:
                try:
                    route = decoders[channel.id] = (self._decoder(channel, schema), sinks[channel.topic])
                except Undecodable as err:
                    raise LogReadError(f"{self.path}: {channel.topic}: {err}") from None
            decode, sink = route
            try:
                msg = decode(message.data)
            except Exception as err:
                raise LogReadError(
                    f"{self.path}: {channel.topic} at t={(message.log_time - t0) / 1e9:.3f} s: "
                    f"message does not "
                    f"decode ({channel.message_encoding}): {_short(err)}"
                ) from err
            sink(message.log_time, msg)


def _bad_magic(head: bytes) -> str:
    shown = " ".join(f"{b:02X}" for b in head) or "nothing"
    text = f"not a valid MCAP file: it starts with {shown}, not 89 4D 43 41 50 30 0D 0A"
    if head.startswith(b"\x89MCAP0\n"):
        text += " (its CR LF bytes became LF: a text-mode copy or git's eol conversion damaged it)"
    elif head.startswith(b"\x89MCAP"):
        text += " (damaged, or an MCAP version this reader does not know)"
    return text


class McapImporter(TopicLogImporter):
    """Plain MCAP files (any profile: ros1, ros2, none) with ros1, cdr, protobuf or json messages."""

    name = "mcap"
    extensions = (".mcap",)

    def sniff(self, path: Path) -> bool:
        if not path.is_file():
            return False
        with path.open("rb") as f:
            return f.read(len(MAGIC)) == MAGIC

    def open_source(self, path: Path, options: ImportOptions) -> McapSource:
        return McapSource(path)
