"""Whole MCAP chunks of a ROS2 bag → per-topic (log time, values) arrays, without an object per message.

Why a walk of our own instead of the readers' message iterators: on the 1M-message bag of
`python -m bench.import` (Range and Twist in zstd chunks), only iterating the messages, decoding none,
took 44.7 s with the `mcap` package's `iter_messages` (a Message object per record) and 16.7 s with
rosbags' MCAP storage reader (a BytesIO read, a struct unpack and a tuple per record, then a heap merge
over the chunks), while decompressing every chunk took 0.39 s and this module's decompression plus numba
walk 0.44 s (one run each, load average 5 on 2 cores). Here each chunk the reader's own index lists (the
same chunks, chosen the same way) is read and decompressed with rosbags' own `decompress` (size and CRC
checks included); a numba loop walks its records into arrays (channel, log time, data offset and length);
the messages are put in the order the reader yields them (by log time, stable within a chunk; the chunks
follow each other in time); and each topic's share of the chunk goes to its decoder at once (cdr_fast's
batch decoders where they fit, else the generic decoder message by message).

Not covered, so the caller discards what was handed on and reads the bag the usual way (which gives
today's result, or today's error for a damaged file): plain .mcap files (mcap_file.py, the `mcap`
package), .db3 storage, several storage files, per-message compression, a file without chunk indexes,
chunks whose time ranges overlap (their messages interleave), header-stamp times, a topic whose
connections decode differently, a message that does not decode or a non-finite value (today's error names
the message), and a record or chunk that does not parse (truncated, too short, unknown compression, a
size or CRC mismatch, a log time past 2^63).
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np
from numba import njit

MESSAGE = 0x05
"""MCAP opcode of a Message record."""
_MESSAGE_HEAD = 22
"""channel id (u16), sequence (u32), log time (u64), publish time (u64)."""
_CHUNK_CRC = 9 + 24
"""Offset of a Chunk record's uncompressed CRC from the record's start (opcode, length, 3 × u64)."""
_CHUNK_DATA = 9 + 40
"""Offset of a Chunk record's data from its start, less the compression name."""

MATRIX_MAX_LENGTH = 256
"""Equally long messages up to this size go to a decoder as one byte matrix (gathered through an index
eight times their size); longer ones as a list of bytes."""

Decode = Callable[[np.ndarray | list[bytes]], np.ndarray | None]
"""Raw CDR messages (an (n, length) uint8 matrix where they are equally long and short, else a list of
bytes) → (n, width) float64 values, or None (they do not decode or fit)."""


@njit(cache=True, nogil=True)
def _u64(buf: np.ndarray, pos: int) -> np.uint64:
    value = np.uint64(0)
    for k in range(8):
        value |= np.uint64(buf[pos + k]) << np.uint64(8 * k)
    return value


@njit(cache=True, nogil=True)
def walk_records(buf: np.ndarray) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The Message records of a decompressed chunk: (parsed, channel, log time, data start, data length).

    `parsed` is False where a record runs past the chunk's end, a Message record is shorter than its
    22-byte head, or a log time does not fit int64: the caller then leaves the chunk to the reader.
    """
    size = buf.shape[0]
    cap = size // (1 + 8 + _MESSAGE_HEAD) + 1
    channel = np.empty(cap, np.int64)
    log_time = np.empty(cap, np.int64)
    start = np.empty(cap, np.int64)
    length = np.empty(cap, np.int64)
    n = 0
    pos = 0
    while pos < size:
        op = buf[pos]
        pos += 1
        if size - pos < 8:
            return False, channel[:0], log_time[:0], start[:0], length[:0]
        record = _u64(buf, pos)
        pos += 8
        if record > np.uint64(size - pos):
            return False, channel[:0], log_time[:0], start[:0], length[:0]
        record_len = np.int64(record)
        if op == MESSAGE:
            if record_len < _MESSAGE_HEAD:
                return False, channel[:0], log_time[:0], start[:0], length[:0]
            t = _u64(buf, pos + 6)
            if t >> np.uint64(63):
                return False, channel[:0], log_time[:0], start[:0], length[:0]
            channel[n] = np.int64(buf[pos]) | (np.int64(buf[pos + 1]) << 8)
            log_time[n] = np.int64(t)
            start[n] = pos + _MESSAGE_HEAD
            length[n] = record_len - _MESSAGE_HEAD
            n += 1
        pos += record_len
    return True, channel[:n], log_time[:n], start[:n], length[:n]


@dataclass(frozen=True)
class ChunkedStorage:
    """The one MCAP storage file of a bag and the reader's index of its chunks, for the wanted channels."""

    path: Any
    chunks: list[Any]
    """rosbags' ChunkInfo of each chunk holding a wanted channel, in log-time order."""
    topic_of_channel: dict[int, str]
    """Storage channel id → topic, for the wanted connections (as the reader matches them)."""


def chunked_storage(reader: Any, connections: Collection[Any]) -> ChunkedStorage | None:
    """The bag's single MCAP storage with chunk indexes, chunks not overlapping in time, else None.

    `reader` is an open `rosbags.rosbag2.Reader`; `connections` the connections to read (as given to
    `reader.messages`). Channels are matched to connections the way the reader's directory storage does.
    """
    from rosbags.rosbag2.storage_mcap import McapReader

    storage = getattr(reader, "storage", None)
    inner = getattr(storage, "storages", None)
    if inner is not None:  # a bag folder: metadata.yaml + storage files
        metadata = getattr(storage, "metadata", None)
        if len(inner) != 1 or getattr(metadata, "compression_mode", None) == "message":
            return None
        storage = inner[0]
        topic_of_channel = {
            x.id: x.topic
            for x in storage.connections
            if any(
                y.topic == x.topic
                and y.msgtype == x.msgtype
                and y.ext == x.ext
                and (not x.digest or not y.digest or y.digest == x.digest)
                for y in connections
            )
        }
    else:  # one .mcap file opened directly: its connections are the storage's
        topic_of_channel = {c.id: c.topic for c in connections}
    if not isinstance(storage, McapReader) or not storage.chunks or not topic_of_channel:
        return None
    wanted = [c for c in storage.chunks if any(c.channel_count.get(cid, 0) for cid in topic_of_channel)]
    wanted.sort(key=lambda c: (c.message_start_time, c.chunk_start_offset))
    for a, b in pairwise(wanted):
        # The reader merges chunks by (log time, chunk offset): they must follow each other in that order.
        if (a.message_end_time, a.chunk_start_offset) >= (b.message_start_time, b.chunk_start_offset):
            return None
    if any(not 0 <= c.message_start_time <= c.message_end_time < 2**63 - 1 for c in wanted):
        return None
    return ChunkedStorage(storage.path, wanted, topic_of_channel)


def _chunk_data(f: Any, chunk: Any) -> bytes | None:
    """A chunk's records, decompressed and checked as the reader checks them; None where they are not."""
    from rosbags.rosbag2.storage_mcap import decompress

    f.seek(chunk.chunk_start_offset + _CHUNK_CRC)
    head = f.read(4)
    f.seek(chunk.chunk_start_offset + _CHUNK_DATA + len(chunk.compression))
    data = f.read(chunk.compressed_size)
    if len(head) != 4 or len(data) != chunk.compressed_size:
        return None
    try:
        return decompress(data, chunk.compression, chunk.uncompressed_size, int.from_bytes(head, "little"))
    except Exception:  # an unknown compression, lz4/zstd errors, a size or CRC mismatch
        return None


def read_chunked(
    storage: ChunkedStorage,
    topics: Sequence[str],
    decoders: Sequence[Decode],
    deliver: Callable[[int, np.ndarray, np.ndarray], None],
) -> bool:
    """Each topic's (log times ns, values) share of each chunk, in the reader's message order, values from
    `decoders`, handed to `deliver(topic index, times, values)` as soon as it is decoded, so no more than a
    chunk is held here. False where anything does not fit: what was delivered must then be discarded."""
    index = {topic: k for k, topic in enumerate(topics)}
    lookup = np.full(1 << 16, -1, np.int64)
    for cid, topic in storage.topic_of_channel.items():
        if topic in index:
            lookup[cid] = index[topic]
    with open(storage.path, "rb") as f:
        for chunk in storage.chunks:
            data = _chunk_data(f, chunk)
            if data is None:
                return False
            buf = np.frombuffer(data, dtype=np.uint8)
            parsed, channel, log_time, start, length = walk_records(buf)
            if not parsed:
                return False
            which = lookup[channel]
            keep = np.flatnonzero(
                (which >= 0) & (log_time >= chunk.message_start_time) & (log_time <= chunk.message_end_time)
            )
            order = keep[np.argsort(log_time[keep], kind="stable")]
            which = which[order]
            for k in np.unique(which).tolist():
                picked = order[which == k]
                size = int(length[picked[0]])
                if size <= MATRIX_MAX_LENGTH and np.all(length[picked] == size):
                    raws: np.ndarray | list[bytes] = buf[start[picked][:, None] + np.arange(size)]
                else:
                    spans = zip(start[picked].tolist(), length[picked].tolist(), strict=True)
                    raws = [data[s : s + n] for s, n in spans]
                values = decoders[k](raws)
                if values is None or not np.isfinite(values).all():
                    return False
                deliver(k, log_time[picked], values)
    return True
