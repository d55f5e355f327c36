"""The chunk path of ROS2 mcap bags (importers/mcap_chunks.py) gives the events the reader's path gives.

Every log is imported twice through `load_log`: as brec-inspect reads it, and with `stream_chunks` taken
off the ROS2 source, so the bag goes through rosbags' message iterator as before the chunk path existed.
Both must give the same event stream (every array bit for bit, the notes, the gaps) or the same error.
A spy on `stream_chunks` (calling through) checks that the chunk path really ran where it should.
"""

from __future__ import annotations

import importlib
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
from conftest import REAL_LOGS, REPO, run_cli

from brec_inspect.errors import BrecError
from brec_inspect.importers import load_log
from brec_inspect.importers.base import ImportOptions
from brec_inspect.importers.mcap_chunks import walk_records
from brec_inspect.importers.rosbag import RosbagSource
from lab import damage

bench_import = importlib.import_module("bench.import")

SAMPLE_BAGS = sorted((REPO / "sample_logs" / "ros").glob("*_ros2_mcap"))
OPTIONS = {
    "steps": ImportOptions(),
    "rate": ImportOptions(rate_hz=7.0),
    "wheels": ImportOptions(wheel_base_m=0.1),
}


def _outcome(path: Path, options: ImportOptions) -> tuple:
    """What load_log gives: the stream's arrays and metadata, or the error text."""
    try:
        s = load_log(path, options)
    except BrecError as err:
        return ("error", str(err))
    return (
        s.time_s.tobytes(),
        s.x.tobytes(),
        s.y.tobytes(),
        None if s.pose is None else s.pose.tobytes(),
        s.sensor_names,
        s.action_names,
        s.source,
        s.start_time_ns,
        s.gaps,
    )


def _both(path: Path, options: ImportOptions, monkeypatch: pytest.MonkeyPatch) -> tuple[tuple, tuple, list]:
    """(chunk path outcome, reader path outcome, what stream_chunks returned)."""
    real = RosbagSource.stream_chunks
    taken: list[bool] = []

    def spy(self, collectors):
        taken.append(real(self, collectors))
        return taken[-1]

    with monkeypatch.context() as m:
        m.setattr(RosbagSource, "stream_chunks", spy)
        fast = _outcome(path, options)
    with monkeypatch.context() as m:
        m.delattr(RosbagSource, "stream_chunks")
        slow = _outcome(path, options)
    return fast, slow, taken


@pytest.mark.parametrize("options", OPTIONS.values(), ids=OPTIONS.keys())
@pytest.mark.parametrize("bag", SAMPLE_BAGS, ids=[b.name for b in SAMPLE_BAGS])
def test_sample_bags_same_events(bag: Path, options: ImportOptions, monkeypatch: pytest.MonkeyPatch) -> None:
    fast, slow, taken = _both(bag, options, monkeypatch)
    assert fast[0] != "error"
    assert fast == slow
    assert taken == [True]


def test_every_sample_log_same_events(monkeypatch: pytest.MonkeyPatch) -> None:
    logs = [p for p in sorted((REPO / "sample_logs").rglob("*")) if p.suffix in (".mcap", ".bag", ".db3")]
    logs += [p.parent for p in logs if p.parent.name.endswith(("_ros2_db3", "_ros2_mcap"))]
    assert len(logs) >= 8
    for log in logs:
        fast, slow, _ = _both(log, ImportOptions(), monkeypatch)
        assert fast == slow, log


@pytest.fixture(scope="module")
def bench_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The benchmark's bag (zstd chunks, Range and Twist only), 30,000 messages long."""
    bag = tmp_path_factory.mktemp("bench") / "bench_bag"
    bench_import.write_bag(bag, 30_000, seed=3)
    return bag


def test_bench_bag_same_events(bench_bag: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    bag = bench_bag
    for options in OPTIONS.values():
        fast, slow, taken = _both(bag, options, monkeypatch)
        assert fast[0] != "error"
        assert fast == slow
        assert taken == [True]


REAL_CASES = [
    ("ros2_mcap/cdr_test", ImportOptions(sensors=("/array_topic:float64_values",))),
    ("ros2_mcap/bag_with_topics_and_service_events", ImportOptions()),
    ("ros2_db3/rosbag2_test", ImportOptions()),
    ("ros2_db3/talker", ImportOptions(sensors=("/topic",))),
]


@pytest.mark.parametrize(("name", "options"), REAL_CASES, ids=[c[0] for c in REAL_CASES])
def test_real_logs_same_events(name: str, options: ImportOptions, monkeypatch: pytest.MonkeyPatch) -> None:
    if not REAL_LOGS.is_dir():
        pytest.skip(f"real logs not found at {REAL_LOGS}")
    fast, slow, _ = _both(REAL_LOGS / name, options, monkeypatch)
    assert fast == slow


def _copy_bag(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return next(dst.glob("*.mcap"))


def _chunk_offsets(data: bytes) -> list[tuple[int, int]]:
    """(start of the chunk's records, their compressed size) of each Chunk record in the data section."""
    found = []
    pos = 8
    while pos < len(data):
        op = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        if op == 0x06:
            (name_len,) = struct.unpack_from("<I", data, pos + 9 + 28)
            (size,) = struct.unpack_from("<Q", data, pos + 9 + 32 + name_len)
            found.append((pos + 9 + 40 + name_len, size))
        if op in (0x02, 0x0E, 0x0F):  # footer, data end, or the summary starts
            break
        pos += 9 + length
    return found


@pytest.mark.parametrize("kind", ["flip", "truncate"])
@pytest.mark.parametrize("which", ["sample", "bench"])
def test_damaged_chunk_falls_back_to_the_readers_error(
    kind: str, which: str, bench_bag: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A chunk that does not decompress, check out or decode leaves the bag to the reader: the same
    outcome, and from the CLI exit 0 or 2 without a traceback."""
    mcap = _copy_bag(SAMPLE_BAGS[0] if which == "sample" else bench_bag, tmp_path / "bag")
    data = bytearray(mcap.read_bytes())
    chunks = _chunk_offsets(bytes(data))
    start, size = chunks[len(chunks) // 2]
    if kind == "flip":
        for k in range(start + size // 3, start + size // 3 + 16):
            data[k] ^= 0x5A
    else:
        del data[start + size // 2 :]
    mcap.write_bytes(bytes(data))
    fast, slow, taken = _both(mcap.parent, ImportOptions(), monkeypatch)
    assert fast == slow
    assert taken == [False] or (kind == "truncate" and fast[0] == "error" and not taken)
    result = run_cli("info", str(mcap.parent))
    assert result.returncode in (0, 2)
    assert "Traceback" not in result.stderr


def test_format_aware_damage_same_outcome(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The fuzz tests' damaged ROS2 mcap bags (lab/damage.py, the first 120 of the seeded set): the chunk
    path and the reader's path end in the same stream or the same error."""
    originals = damage.write_originals(tmp_path / "originals")
    taken_all: list[bool] = []
    for i in range(120):
        case = damage.damaged_case(originals, "ros2-mcap", i, 20240101, tmp_path)
        fast, slow, taken = _both(case.path, ImportOptions(), monkeypatch)
        assert fast == slow, (i, case.kind)
        taken_all += taken
        shutil.rmtree(tmp_path / f"ros2-mcap_{i}")
    assert True in taken_all and False in taken_all  # both paths were exercised


def test_walk_records_reads_messages_and_refuses_what_does_not_parse() -> None:
    def record(op: int, body: bytes) -> bytes:
        return bytes([op]) + struct.pack("<Q", len(body)) + body

    message = struct.pack("<HIQQ", 7, 1, 123, 456) + b"abcde"
    chunk = record(0x05, message) + record(0x09, b"xyz") + record(0x05, struct.pack("<HIQQ", 2, 0, 5, 0))
    parsed, channel, log_time, start, length = walk_records(np.frombuffer(chunk, np.uint8))
    assert parsed
    assert channel.tolist() == [7, 2] and log_time.tolist() == [123, 5] and length.tolist() == [5, 0]
    assert chunk[start[0] : start[0] + 5] == b"abcde"
    for bad in (
        chunk[:-3],  # the last record runs past the end
        chunk + b"\x05\x01",  # a length cut short
        record(0x05, message[:21]),  # shorter than a message head
        record(0x05, struct.pack("<HIQQ", 1, 0, 2**63, 0)),  # a log time past int64
    ):
        assert not walk_records(np.frombuffer(bad, np.uint8))[0]
