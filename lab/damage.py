"""Damaged copies of a short log in every format brec-inspect reads, for the fuzz tests and `bench/fuzz.py`.

Each case is reproducible from (seed, format, index) alone: `damaged_case(originals, fmt, i, seed, folder)`
writes the same bytes on every machine, so a failure seen in the bench is re-made in a test by its index.

Two kinds of damage:
- bytes: cut, flipped, overwritten or zeroed bytes anywhere in the file (what a bad disk or a killed
  writer leaves);
- format-aware: what a buggy or hostile writer produces while the container stays valid — CSV cells,
  headers, time columns and encodings; bag and MCAP records (lengths, times ≥ 2^63, channel ids, message
  definitions) and CDR payloads written through an uncompressed writer so the damage reaches the readers
  rather than stopping at the decompressor; sqlite rows of a .db3 (text timestamps, dangling topic ids,
  truncated blobs); the `metadata.yaml` of a ROS2 bag (message counts 0 or negative, deep nesting, aliases).
"""

from __future__ import annotations

import shutil
import sqlite3
import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from lab import write_ros

FORMATS = ("csv", *write_ros.FORMATS)
SAMPLES = 40
"""Samples in each original: short, so that hundreds of variants run in seconds."""
CSV_FIELD_LIMIT = 128 * 1024
"""Python's csv module refuses a field longer than this (its default field_size_limit)."""

Rng = np.random.Generator


@dataclass(frozen=True)
class Case:
    """One damaged log: its format, index, what was done to it, and the path to open."""

    fmt: str
    index: int
    kind: str
    path: Path


def write_originals(folder: Path, samples: int = SAMPLES) -> dict[str, Path]:
    """The undamaged logs: the simulator's L-demonstration as CSV and as every ROS/MCAP copy."""
    from lab.simulator import simulate_l_demonstration

    run = simulate_l_demonstration()
    folder.mkdir(parents=True, exist_ok=True)
    t, ir, wheels, pose = run.time_s[:samples], run.ir[:samples], run.wheels[:samples], run.pose[:samples]
    csv_path = folder / "l.csv"
    rows = ["time," + ",".join(f"ir{i}" for i in range(8)) + ",left,right"]
    for k in range(samples):
        values = [f"{t[k]:.3f}", *(f"{v:g}" for v in ir[k]), *(f"{v:g}" for v in wheels[k])]
        rows.append(",".join(values))
    csv_path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    ros = write_ros.write_ros_copies(folder, "l", t, ir, wheels, pose)
    return {"csv": csv_path, **dict(zip(write_ros.FORMATS, ros, strict=True))}


def case_rng(seed: int, fmt: str, index: int) -> Rng:
    return np.random.default_rng([seed, FORMATS.index(fmt), index])


def damaged_case(originals: dict[str, Path], fmt: str, index: int, seed: int, folder: Path) -> Case:
    """Write damaged copy `index` of format `fmt` under `folder` (a new sub-folder) and say what it is."""
    rng = case_rng(seed, fmt, index)
    original = originals[fmt]
    case_dir = folder / f"{fmt}_{index}"
    if case_dir.exists():
        shutil.rmtree(case_dir)
    if original.is_dir():
        shutil.copytree(original, case_dir)
        log = case_dir
    else:
        case_dir.mkdir(parents=True)
        log = case_dir / original.name
        shutil.copyfile(original, log)
    damages = _DAMAGES[fmt]
    name, damage = damages[int(rng.integers(len(damages)))]
    detail = damage(log, rng)
    return Case(fmt, index, f"{name}:{detail}" if detail else name, log)


def storage_file(log: Path) -> Path:
    """The file holding the messages: the log itself, or a bag folder's .mcap / .db3."""
    if log.is_dir():
        return next(p for p in sorted(log.iterdir()) if p.suffix in (".mcap", ".db3"))
    return log


# ------------------------------------------------------------------------------------------------ bytes
def damage_bytes(data: bytes, rng: Rng) -> tuple[str, bytes]:
    kind = str(rng.choice(["cut", "flip", "overwrite", "zero", "cut+flip"]))
    b = bytearray(data)
    if kind in ("cut", "cut+flip"):
        b = b[: int(rng.integers(0, len(b)))]
    if kind in ("flip", "cut+flip") and b:
        for i in rng.integers(0, len(b), size=int(rng.integers(1, 9))):
            b[i] ^= 1 << int(rng.integers(0, 8))
    if kind in ("overwrite", "zero") and b:
        start = int(rng.integers(0, len(b)))
        length = int(rng.integers(1, 65))
        span = (
            rng.integers(0, 256, size=length, dtype=np.uint8).tobytes()
            if kind == "overwrite"
            else bytes(length)
        )
        b[start : start + length] = span[: len(b) - start]
    return kind, bytes(b)


def _bytes(log: Path, rng: Rng) -> str:
    target = storage_file(log)
    kind, bad = damage_bytes(target.read_bytes(), rng)
    target.write_bytes(bad)
    return kind


# ------------------------------------------------------------------------------------------------ CSV
def _csv_rows(log: Path) -> list[list[str]]:
    return [line.split(",") for line in log.read_text(encoding="utf-8").splitlines()]


def _write_rows(log: Path, rows: list[list[str]], encoding: str = "utf-8", newline: str = "\n") -> None:
    log.write_bytes(newline.join(",".join(r) for r in rows).encode(encoding, "surrogateescape") + b"\n")


_BAD_CELLS = (
    "",
    "abc",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e400",
    "-1e400",
    "0x10",
    "1_000",
    "١٢٣",
    " 5 ",
    "5,5",
    '"',
    '"unclosed',
    "=1+1",
    "1e-400",
    "9" * 5000,
    "1." + "0" * 5000,
    "\u00a05",
    "5\u200b",
    "+-5",
    "--5",
    "∞",
    "True",
    "None",
    "[1]",
    "\x7f",
    "5" * 400,
)


def _csv_cell(log: Path, rng: Rng) -> str:
    rows = _csv_rows(log)
    i, j = int(rng.integers(1, len(rows))), int(rng.integers(0, len(rows[0])))
    choice = int(rng.integers(len(_BAD_CELLS) + 2))
    if choice == len(_BAD_CELLS):
        rows[i][j] = "7" * int(rng.integers(CSV_FIELD_LIMIT, 2 * CSV_FIELD_LIMIT))
        what = "huge-number"
    elif choice == len(_BAD_CELLS) + 1:
        rows[i][j] = '"' + "x" * int(rng.integers(CSV_FIELD_LIMIT, 2 * CSV_FIELD_LIMIT)) + '"'
        what = "huge-text"
    else:
        rows[i][j] = _BAD_CELLS[choice]
        what = repr(_BAD_CELLS[choice][:12])
    _write_rows(log, rows)
    return f"row {i} col {j} {what}"


def _csv_header(log: Path, rng: Rng) -> str:
    rows = _csv_rows(log)
    header = rows[0]
    kind = str(
        rng.choice(
            [
                "duplicate",
                "drop",
                "extra",
                "empty",
                "only",
                "rename-time",
                "repeat",
                "wide",
                "blank-name",
                "quoted",
                "spaces",
                "unicode",
            ]
        )
    )
    j = int(rng.integers(len(header)))
    if kind == "duplicate":
        header[j] = header[(j + 1) % len(header)]
    elif kind == "drop":
        del header[j]
    elif kind == "extra":
        header.append("extra")
    elif kind == "empty":
        rows[0] = [""]
    elif kind == "only":
        rows = rows[:1]
    elif kind == "rename-time":
        header[0] = str(rng.choice(["Time", "t_ms", "stamp", "seconds", "step", "index", "zeit"]))
    elif kind == "repeat":
        rows.insert(int(rng.integers(2, len(rows))), list(header))
    elif kind == "wide":
        rows = [r + [str(k) for k in range(5000)] for r in rows[:1]] + rows[1:]
    elif kind == "blank-name":
        header[j] = ""
    elif kind == "quoted":
        header[j] = f'"{header[j]}'
    elif kind == "spaces":
        header[j] = f"  {header[j]}  "
    else:
        header[j] = "ir\u0301" + header[j]
    _write_rows(log, rows)
    return kind


def _csv_time(log: Path, rng: Rng) -> str:
    rows = _csv_rows(log)
    times = np.array([float(r[0]) for r in rows[1:]])
    kind = str(
        rng.choice(
            [
                "zero",
                "ms",
                "us",
                "ns",
                "backwards",
                "repeat",
                "nan",
                "negative",
                "huge",
                "epoch",
                "one-row",
                "jitter",
                "text",
                "constant",
                "gap",
            ]
        )
    )
    if kind == "zero":
        times[:] = 0
    elif kind == "ms":
        times = times * 1000
    elif kind == "us":
        times = times * 1e6
    elif kind == "ns":
        times = times * 1e9
    elif kind == "backwards":
        k = int(rng.integers(1, len(times)))
        times[k] = times[k - 1] - 1
    elif kind == "repeat":
        k = int(rng.integers(1, len(times)))
        times[k] = times[k - 1]
    elif kind == "negative":
        times = times - 1e6
    elif kind == "huge":
        times = times + 1e300
    elif kind == "epoch":
        times = times + 1.7e9
    elif kind == "jitter":
        times = np.sort(times + rng.normal(0, 0.03, size=len(times)))
    elif kind == "constant":
        times[:] = 5.0
    elif kind == "gap":
        times[len(times) // 2 :] += 1e5
    cells = [repr(float(v)) for v in times]
    if kind == "nan":
        cells[int(rng.integers(len(cells)))] = "nan"
    elif kind == "text":
        cells = [f"00:00:{v:06.3f}" for v in times]
    for row, cell in zip(rows[1:], cells, strict=True):
        row[0] = cell
    if kind == "one-row":
        rows = rows[:2]
    _write_rows(log, rows)
    return kind


def _csv_encoding(log: Path, rng: Rng) -> str:
    rows = _csv_rows(log)
    kind = str(
        rng.choice(
            [
                "utf-16",
                "utf-32",
                "latin-1",
                "bom-twice",
                "cr",
                "crlf-mix",
                "nul-late",
                "bad-utf8",
                "tabs",
                "semicolon",
                "trailing-delimiter",
                "blank-lines",
            ]
        )
    )
    text_rows = [",".join(r) for r in rows]
    if kind in ("utf-16", "utf-32"):
        log.write_bytes(("\n".join(text_rows) + "\n").encode(kind))
        return kind
    data = ("\n".join(text_rows) + "\n").encode()
    if kind == "latin-1":
        data = data.replace(b"left", b"l\xe9ft", 1)
    elif kind == "bom-twice":
        data = b"\xef\xbb\xbf\xef\xbb\xbf" + data
    elif kind == "cr":
        data = data.replace(b"\n", b"\r")
    elif kind == "crlf-mix":
        data = data.replace(b"\n", b"\r\n", len(rows) // 2)
    elif kind == "nul-late":
        data = data + b"1" * 70_000 + b"\x00\n"
    elif kind == "bad-utf8":
        data = data[:-1] + b"\xe2\x82"
    elif kind == "tabs":
        data = data.replace(b",", b"\t")
    elif kind == "semicolon":
        data = data.replace(b",", b";").replace(b".", b",")
    elif kind == "trailing-delimiter":
        data = data.replace(b"\n", b",\n", len(rows) // 2)
    else:
        data = data.replace(b"\n", b"\n\n  \n")
    log.write_bytes(data)
    return kind


def _csv_rows_damage(log: Path, rng: Rng) -> str:
    rows = _csv_rows(log)
    kind = str(rng.choice(["short", "long", "drop-all", "duplicate", "many"]))
    i = int(rng.integers(1, len(rows)))
    if kind == "short":
        rows[i] = rows[i][:-1]
    elif kind == "long":
        rows[i] = rows[i] + ["1"]
    elif kind == "drop-all":
        rows = rows[:1]
    elif kind == "duplicate":
        rows.insert(i, list(rows[i]))
    else:
        rows = rows[:1] + rows[1:] * 250
    _write_rows(log, rows)
    return kind


# ------------------------------------------------------------------------------------------------ MCAP
@dataclass
class _McapMessage:
    topic: str
    schema_name: str
    schema_encoding: str
    schema_data: bytes
    message_encoding: str
    log_time: int
    publish_time: int
    data: bytes


def _read_mcap(path: Path) -> list[_McapMessage]:
    from mcap.reader import make_reader

    with path.open("rb") as f:
        out = []
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            out.append(
                _McapMessage(
                    channel.topic,
                    schema.name if schema else "",
                    schema.encoding if schema else "",
                    schema.data if schema else b"",
                    channel.message_encoding,
                    message.log_time,
                    message.publish_time,
                    message.data,
                )
            )
    return out


def _write_mcap(path: Path, messages: list[_McapMessage], profile: str) -> None:
    """Uncompressed, so that damage in a record reaches the reader instead of the decompressor."""
    from mcap.writer import CompressionType
    from mcap.writer import Writer as McapWriter

    with path.open("wb") as f:
        writer = McapWriter(f, compression=CompressionType.NONE, chunk_size=4096)
        writer.start(profile=profile, library="lab/damage.py")
        schemas: dict[tuple, int] = {}
        channels: dict[tuple, int] = {}
        for seq, m in enumerate(messages):
            skey = (m.schema_name, m.schema_encoding, m.schema_data)
            if skey not in schemas:
                schemas[skey] = writer.register_schema(m.schema_name, m.schema_encoding, m.schema_data)
            ckey = (m.topic, m.message_encoding, schemas[skey])
            if ckey not in channels:
                channels[ckey] = writer.register_channel(m.topic, m.message_encoding, schemas[skey])
            writer.add_message(channels[ckey], m.log_time, m.data, m.publish_time, seq & 0xFFFFFFFF)
        writer.finish()


def damage_payload(data: bytes, rng: Rng) -> tuple[str, bytes]:
    """A message payload (CDR, ROS1 or JSON) cut, extended, flipped, or with a length field blown up."""
    kind = str(rng.choice(["cut", "empty", "extend", "flip", "length", "header", "garbage"]))
    b = bytearray(data)
    if kind == "cut":
        b = b[: int(rng.integers(0, max(1, len(b))))]
    elif kind == "empty":
        b = bytearray()
    elif kind == "extend":
        b += rng.integers(0, 256, size=int(rng.integers(1, 64)), dtype=np.uint8).tobytes()
    elif kind == "flip" and b:
        i = int(rng.integers(len(b)))
        b[i] ^= 1 << int(rng.integers(8))
    elif kind == "length" and len(b) >= 8:
        # A u32 somewhere past the encapsulation header: string/sequence lengths live at such offsets.
        i = 4 * int(rng.integers(1, len(b) // 4))
        b[i : i + 4] = struct.pack("<I", int(rng.choice([0xFFFFFFFF, 0x7FFFFFFF, 1 << 24, len(b) + 1])))
    elif kind == "header" and len(b) >= 4:
        b[0:4] = rng.integers(0, 256, size=4, dtype=np.uint8).tobytes()
    else:
        b = bytearray(rng.integers(0, 256, size=len(b), dtype=np.uint8).tobytes())
    return kind, bytes(b)


_U64 = (1 << 64) - 1


def _mcap_records(log: Path, rng: Rng) -> str:
    target = storage_file(log)
    messages = _read_mcap(target)
    profile = "ros2" if log.is_dir() else ""
    kind = str(
        rng.choice(
            [
                "log-time-2^63",
                "log-time-max",
                "time-backwards",
                "time-zero",
                "publish-time",
                "payload",
                "payloads",
                "schema-data",
                "schema-name",
                "schema-encoding",
                "message-encoding",
                "topic-rename",
                "drop-topic",
                "duplicate",
                "empty",
            ]
        )
    )
    k = int(rng.integers(len(messages)))
    detail = kind
    if kind == "log-time-2^63":
        messages[k].log_time = (1 << 63) + int(rng.integers(0, 1 << 20))
    elif kind == "log-time-max":
        for m in messages[k:]:
            m.log_time = _U64
    elif kind == "time-backwards":
        messages[k].log_time = max(0, messages[k].log_time - int(rng.integers(1, 10**12)))
    elif kind == "time-zero":
        for m in messages:
            m.log_time = 0
    elif kind == "publish-time":
        messages[k].publish_time = _U64
    elif kind == "payload":
        sub, messages[k].data = damage_payload(messages[k].data, rng)
        detail = f"{kind}:{sub}"
    elif kind == "payloads":
        topic = messages[k].topic
        for m in messages:
            if m.topic == topic:
                m.data = damage_payload(m.data, rng)[1]
    elif kind in ("schema-data", "schema-name", "schema-encoding", "message-encoding"):
        topic = messages[k].topic
        replacement = {
            "schema-data": b"float64 x\nthis is not a definition {{{" + bytes(range(256)),
            "schema-name": "no_such_pkg/msg/Nothing",
            "schema-encoding": "protobuf",
            "message-encoding": "flatbuffer",
        }[kind]
        for m in messages:
            if m.topic == topic:
                if kind == "schema-data":
                    m.schema_data = replacement  # type: ignore[assignment]
                elif kind == "schema-name":
                    m.schema_name = replacement  # type: ignore[assignment]
                elif kind == "schema-encoding":
                    m.schema_encoding = replacement  # type: ignore[assignment]
                else:
                    m.message_encoding = replacement  # type: ignore[assignment]
    elif kind == "topic-rename":
        topic = messages[k].topic
        for m in messages:
            if m.topic == topic:
                m.topic = "/\u0000" + topic
    elif kind == "drop-topic":
        topic = messages[k].topic
        messages = [m for m in messages if m.topic != topic]
    elif kind == "duplicate":
        messages = messages + messages
    else:
        messages = []
    _write_mcap(target, messages, profile)
    if rng.random() < 0.3:
        detail += "+" + _raw_record_damage(target, rng, opcode_len=9)
    return detail


def _raw_record_damage(target: Path, rng: Rng, opcode_len: int) -> str:
    """An MCAP record's length field (opcode u8 + length u64) set to something impossible."""
    data = bytearray(target.read_bytes())
    offsets = []
    pos = 8
    while pos + opcode_len <= len(data) - 8:
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        offsets.append(pos)
        pos += opcode_len + length
    if not offsets:
        return "no-record"
    at = int(rng.choice(offsets))
    values = [0, 1, _U64, 1 << 62, len(data), 3]
    value = values[int(rng.integers(len(values)))]
    struct.pack_into("<Q", data, at + 1, value)
    target.write_bytes(bytes(data))
    return f"length@{at}={value}"


# ------------------------------------------------------------------------------------------------ ROS1 bag
def _ros1_records(log: Path, rng: Rng) -> str:
    from rosbags.rosbag1 import Reader, Writer

    with Reader(log) as reader:
        conns = list(reader.connections)
        messages = [(c.id, t, bytes(d)) for c, t, d in reader.messages()]
    kind = str(
        rng.choice(
            [
                "payload",
                "payloads",
                "time-zero",
                "time-max",
                "time-backwards",
                "msgdef",
                "md5",
                "msgtype",
                "drop-topic",
                "empty",
            ]
        )
    )
    k = int(rng.integers(len(messages)))
    target_conn = messages[k][0]
    detail = kind
    if kind == "payload":
        sub, data = damage_payload(messages[k][2], rng)
        messages[k] = (messages[k][0], messages[k][1], data)
        detail = f"{kind}:{sub}"
    elif kind == "payloads":
        messages = [(c, t, damage_payload(d, rng)[1] if c == target_conn else d) for c, t, d in messages]
    elif kind == "time-zero":
        messages = [(c, 0, d) for c, _, d in messages]
    elif kind == "time-max":
        messages[k] = (messages[k][0], (1 << 32) * 1_000_000_000 - 1, messages[k][2])
    elif kind == "time-backwards":
        messages[k] = (messages[k][0], max(0, messages[k][1] - 10**12), messages[k][2])
    elif kind == "drop-topic":
        messages = [m for m in messages if m[0] != target_conn]
    elif kind == "empty":
        messages = []
    log.unlink()
    writer = Writer(log)
    with writer:
        new = {}
        for c in conns:
            msgdef, md5, msgtype = c.msgdef.data, c.digest, c.msgtype
            if c.id == target_conn:
                if kind == "msgdef":
                    msgdef = "float64 x\nthis is not { a definition\n" + "Header header\n" * 3
                elif kind == "md5":
                    md5 = "0" * 32
                elif kind == "msgtype":
                    msgtype = "no_such_pkg/msg/Nothing"
            new[c.id] = writer.add_connection(
                c.topic, msgtype, msgdef=msgdef, md5sum=md5, callerid=c.ext.callerid, latching=c.ext.latching
            )
        for c, t, d in messages:
            writer.write(new[c], t, d)
    if rng.random() < 0.3:
        detail += "+" + _ros1_raw_damage(log, rng)
    return detail


def _ros1_raw_damage(log: Path, rng: Rng) -> str:
    """A bag record's header or data length (u32) set to something impossible."""
    data = bytearray(log.read_bytes())
    pos = len(b"#ROSBAG V2.0\n")
    fields = []
    while pos + 4 <= len(data):
        (header_len,) = struct.unpack_from("<I", data, pos)
        fields.append(pos)
        data_at = pos + 4 + header_len
        if data_at + 4 > len(data):
            break
        (data_len,) = struct.unpack_from("<I", data, data_at)
        fields.append(data_at)
        pos = data_at + 4 + data_len
    at = int(rng.choice(fields))
    value = int(rng.choice([0, 1, 0xFFFFFFFF, len(data), 0x7FFFFFFF]))
    struct.pack_into("<I", data, at, value)
    log.write_bytes(bytes(data))
    return f"length@{at}={value}"


# ------------------------------------------------------------------------------------------------ sqlite
def _db3_rows(log: Path, rng: Rng) -> str:
    db = storage_file(log)
    kind = str(
        rng.choice(
            [
                "text-timestamp",
                "null-data",
                "timestamp-2^63",
                "timestamp-negative",
                "timestamp-real",
                "dangling-topic",
                "truncate-blob",
                "blob-text",
                "drop-topics",
                "drop-messages",
                "topic-type",
                "serialization",
                "qos",
                "no-rows",
                "duplicate-topic",
                "definition",
            ]
        )
    )
    con = sqlite3.connect(db)
    try:
        ids = [r[0] for r in con.execute("SELECT id FROM messages")]
        row = int(rng.choice(ids))
        statements = {
            "text-timestamp": ("UPDATE messages SET timestamp = 'noon' WHERE id = ?", (row,)),
            "null-data": ("UPDATE messages SET data = x'' WHERE id = ?", (row,)),
            "timestamp-2^63": ("UPDATE messages SET timestamp = 9223372036854775807 WHERE id = ?", (row,)),
            "timestamp-negative": ("UPDATE messages SET timestamp = -5 WHERE id = ?", (row,)),
            "timestamp-real": ("UPDATE messages SET timestamp = 1.5e30 WHERE id = ?", (row,)),
            "dangling-topic": ("UPDATE messages SET topic_id = 99 WHERE id = ?", (row,)),
            "truncate-blob": ("UPDATE messages SET data = substr(data, 1, 5) WHERE id = ?", (row,)),
            "blob-text": ("UPDATE messages SET data = 'text' WHERE id = ?", (row,)),
            "drop-topics": ("DROP TABLE topics", ()),
            "drop-messages": ("DROP TABLE messages", ()),
            "topic-type": ("UPDATE topics SET type = 'no_such_pkg/msg/Nothing' WHERE id = 1", ()),
            "serialization": ("UPDATE topics SET serialization_format = 'json'", ()),
            "qos": ("UPDATE topics SET offered_qos_profiles = '- {{{'", ()),
            "no-rows": ("DELETE FROM messages", ()),
            "duplicate-topic": ("UPDATE topics SET name = '/ir'", ()),
            "definition": ("UPDATE message_definitions SET encoded_message_definition = 'int32[ x'", ()),
        }
        sql, args = statements[kind]
        con.execute(sql, args)
        con.commit()
    finally:
        con.close()
    return kind


# ------------------------------------------------------------------------------------------------ metadata
def _metadata(log: Path, rng: Rng) -> str:
    meta = log / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    info = doc["rosbag2_bagfile_information"]
    topics = info["topics_with_message_count"]
    kind = str(
        rng.choice(
            [
                "count-zero",
                "count-negative",
                "count-huge",
                "count-text",
                "top-count-zero",
                "top-count-negative",
                "no-topics",
                "missing-file",
                "storage",
                "version",
                "no-info",
                "deep",
                "aliases",
                "not-yaml",
                "duration",
                "topic-type",
                "serialization",
                "extra-topic",
                "not-utf8",
            ]
        )
    )
    j = int(rng.integers(len(topics)))
    text = None
    if kind == "count-zero":
        topics[j]["message_count"] = 0
    elif kind == "count-negative":
        topics[j]["message_count"] = -int(rng.integers(1, 10**6))
    elif kind == "count-huge":
        topics[j]["message_count"] = 10**30
    elif kind == "count-text":
        topics[j]["message_count"] = "many"
    elif kind == "top-count-zero":
        info["message_count"] = 0
    elif kind == "top-count-negative":
        info["message_count"] = -1
    elif kind == "no-topics":
        info["topics_with_message_count"] = []
    elif kind == "missing-file":
        info["relative_file_paths"] = ["nowhere.mcap"]
    elif kind == "storage":
        info["storage_identifier"] = "rocksdb"
    elif kind == "version":
        info["version"] = 99
    elif kind == "no-info":
        doc = {"something_else": 1}
    elif kind == "deep":
        text = "rosbag2_bagfile_information: " + "[" * 50_000 + "]" * 50_000 + "\n"
    elif kind == "aliases":
        lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
        lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 9)]
        text = "\n".join(lines) + "\nrosbag2_bagfile_information:\n  topics_with_message_count: *a8\n"
    elif kind == "not-yaml":
        text = "rosbag2_bagfile_information: {unclosed: [\n"
    elif kind == "duration":
        info["duration"] = {"nanoseconds": -(10**20)}
    elif kind == "topic-type":
        topics[j]["topic_metadata"]["type"] = "no_such_pkg/msg/Nothing"
    elif kind == "serialization":
        topics[j]["topic_metadata"]["serialization_format"] = "json"
    elif kind == "extra-topic":
        extra = {"message_count": 472, "topic_metadata": dict(topics[j]["topic_metadata"], name="/ghost")}
        topics.append(extra)
    if kind == "not-utf8":
        meta.write_bytes(meta.read_bytes().replace(b"message_count", b"message_\xffcount", 1))
        return kind
    meta.write_text(text if text is not None else yaml.safe_dump(doc, sort_keys=False))
    return kind


# ------------------------------------------------------------------------------------------------ table
_Damage = tuple[str, Callable[[Path, Rng], str]]
_BYTE = ("bytes", _bytes)
_DAMAGES: dict[str, tuple[_Damage, ...]] = {
    "csv": (
        _BYTE,
        ("cell", _csv_cell),
        ("cell", _csv_cell),
        ("header", _csv_header),
        ("time", _csv_time),
        ("time", _csv_time),
        ("encoding", _csv_encoding),
        ("rows", _csv_rows_damage),
    ),
    "ros1": (
        _BYTE,
        _BYTE,
        ("bag-record", _ros1_records),
        ("bag-record", _ros1_records),
        ("bag-record", _ros1_records),
    ),
    "ros2-mcap": (
        _BYTE,
        ("mcap-record", _mcap_records),
        ("mcap-record", _mcap_records),
        ("metadata.yaml", _metadata),
        ("metadata.yaml", _metadata),
    ),
    "ros2-db3": (
        _BYTE,
        ("sqlite-row", _db3_rows),
        ("sqlite-row", _db3_rows),
        ("metadata.yaml", _metadata),
        ("metadata.yaml", _metadata),
    ),
    "mcap-json": (
        _BYTE,
        _BYTE,
        ("mcap-record", _mcap_records),
        ("mcap-record", _mcap_records),
        ("mcap-record", _mcap_records),
    ),
}
