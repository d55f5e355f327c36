"""Importers keep every event: a CSV and bags written from it (every format, jittered stamps, topics a few ms
apart) import to the same events; missing, duplicated and out-of-order messages; 100 Hz and 1 Hz logs; the
dev set's CSV and ROS copies; `info` on a log with nothing the auto-mapping knows."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import REAL_LOGS, REPO, SAMPLE_LOGS, assert_clean_error, run_cli
from mcap.reader import make_reader
from mcap.writer import Writer as McapWriter

from brec_inspect.importers import load_log
from brec_inspect.stream import EventStream, resample
from lab import write_ros

T0 = write_ros.START_NS
DEV_SET = REPO.parent / "shared" / "devsets" / "independent_sim"
OFFSETS_MS = {**{f"/ir{i}": 0.4 * i for i in range(8)}, "/cmd_vel": 3.0, "/odom": 1.0}
"""Per-topic publishing offsets, 0-3 ms (scaled with the period for other rates)."""


def jittered(stream: EventStream, jitter_s: float, seed: int = 0) -> write_ros.LogArrays:
    """The log's arrays with every step's stamps moved by up to ±jitter_s (all topics of a step alike)."""
    rng = np.random.default_rng(seed)
    time_s = stream.time_s - stream.time_s[0] + rng.uniform(-jitter_s, jitter_s, stream.n_samples)
    return write_ros.LogArrays(time_s, stream.x, stream.y, stream.pose)


def offsets_ns(scale: float = 1.0) -> dict[str, int]:
    return {topic: round(ms * 1e6 * scale) for topic, ms in OFFSETS_MS.items()}


def assert_same_events(stream: EventStream, reference: EventStream, within_ns: float) -> None:
    assert stream.n_samples == reference.n_samples
    assert np.array_equal(stream.x, reference.x)
    assert np.array_equal(stream.y, reference.y)
    absolute = stream.start_time_ns + np.round(stream.time_s * 1e9)
    expected = T0 + np.round((reference.time_s - reference.time_s[0]) * 1e9)
    assert np.abs(absolute - expected).max() <= within_ns


@pytest.fixture(scope="module")
def jittered_copies(tmp_path_factory):
    """l_demonstration.csv in the four formats, stamps jittered ±5 ms, topics 0-3 ms apart."""
    out = tmp_path_factory.mktemp("jittered")
    csv = load_log(SAMPLE_LOGS / "l_demonstration.csv")
    log = jittered(csv, 0.005)
    paths = write_ros.write_ros_copies(
        out, "l", log.time_s, log.ir, log.wheels, log.pose, offsets_ns=offsets_ns()
    )
    return csv, dict(zip(write_ros.FORMATS, paths, strict=True))


@pytest.mark.parametrize("fmt", write_ros.FORMATS)
def test_a_jittered_copy_imports_to_the_csv_events(jittered_copies, fmt):
    csv, paths = jittered_copies
    stream = load_log(paths[fmt])
    # Same count, identical x and y, each event within 5 ms of its CSV row (the stamp jitter).
    assert_same_events(stream, csv, within_ns=5e6 + 1)
    assert stream.rate_hz == pytest.approx(10.0, rel=0.02)
    # On the library clock both are the same stream too: no event dropped or doubled by the jitter.
    on_clock, reference = resample(stream), resample(csv)
    assert np.array_equal(on_clock.x, reference.x) and np.array_equal(on_clock.y, reference.y)


def test_the_sample_csvs_copies_import_to_their_events(tmp_path):
    csv = load_log(SAMPLE_LOGS / "slalom_demonstration.csv")
    log = jittered(csv, 0.005, seed=1)
    bag = write_ros.write_ros1_bag(tmp_path / "slalom.bag", log, offsets_ns=offsets_ns())
    assert_same_events(load_log(bag), csv, within_ns=5e6 + 1)


def _rewrite_mcap(source: Path, target: Path, edit) -> None:
    """Copy an MCAP file message by message, `edit(messages)` choosing which are written, in which order."""
    with source.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [
            (channel.topic, message) for _, channel, message in reader.iter_messages(log_time_order=True)
        ]
    with target.open("wb") as f:
        writer = McapWriter(f)
        writer.start(profile="", library="test")
        ids = {}
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            schema_id = writer.register_schema(schema.name, schema.encoding, schema.data)
            ids[channel.id] = writer.register_channel(channel.topic, channel.message_encoding, schema_id)
        for _, m in edit(messages):
            writer.add_message(
                ids[m.channel_id], log_time=m.log_time, data=m.data, publish_time=m.publish_time
            )
        writer.finish()


def test_missing_step_duplicated_and_out_of_order_messages(tmp_path):
    csv = load_log(SAMPLE_LOGS / "l_demonstration.csv")
    source = write_ros.write_json_mcap(tmp_path / "clean.mcap", jittered(csv, 0.005), offsets_ns=offsets_ns())
    step_ns = {}  # the log time of each step's /ir0 message

    def edit(messages):
        ir0 = [m.log_time for topic, m in messages if topic == "/ir0"]
        step_ns.update(enumerate(ir0))
        missing = (ir0[50], ir0[51])  # every message of step 50
        out = [(t, m) for t, m in messages if not (missing[0] <= m.log_time < missing[1])]
        doubled = [(t, m) for t, m in out if m.log_time >= ir0[100] and t in ("/ir3", "/cmd_vel")][:2]
        late = next(i for i, (t, m) in enumerate(out) if t == "/ir5" and m.log_time >= ir0[200])
        moved = out.pop(late)
        out.insert(late + 30, moved)  # written after step 201's messages
        at = out.index(doubled[-1]) + 1
        return out[:at] + doubled + out[at:]

    broken = tmp_path / "broken.mcap"
    _rewrite_mcap(source, broken, edit)
    stream = load_log(broken)
    kept = np.r_[0:50, 51 : csv.n_samples]
    assert stream.n_samples == csv.n_samples - 1  # the missing step is missing, nothing doubled
    assert np.array_equal(stream.x, csv.x[kept]) and np.array_equal(stream.y, csv.y[kept])
    on_clock = resample(stream)
    assert on_clock.n_samples == resample(csv).n_samples
    # On the library clock the missing step holds the step before; every other tick is its CSV row.
    assert np.array_equal(on_clock.x[50], csv.x[49]) and np.array_equal(on_clock.x[51:], resample(csv).x[51:])


@pytest.mark.parametrize("rate_hz", [100.0, 1.0])
def test_a_100_hz_and_a_1_hz_log_keep_every_step(tmp_path, rate_hz):
    rng = np.random.default_rng(int(rate_hz))
    n = 300
    period = 1.0 / rate_hz
    time_s = np.arange(n) * period + rng.uniform(-0.05, 0.05, n) * period
    ir = rng.integers(0, 1024, size=(n, 8)).astype(np.float64)
    wheels = rng.integers(-20, 21, size=(n, 2)).astype(np.float64)
    log = write_ros.LogArrays(time_s, ir, wheels)
    reference = EventStream(
        time_s=time_s - time_s[0], x=ir, y=wheels, sensor_names=tuple(f"ir{i}" for i in range(8)),
        action_names=("left", "right"), source=write_ros_source(),
    )  # fmt: skip
    shifts = offsets_ns(scale=period / 0.1)  # 0-3 % of the period, as 0-3 ms at 10 Hz
    for path in (
        write_ros.write_ros1_bag(tmp_path / "log.bag", log, offsets_ns=shifts),
        write_ros.write_ros2_bag(tmp_path / "log_ros2", log, offsets_ns=shifts),
    ):
        stream = load_log(path)
        assert_same_events(stream, reference, within_ns=0.05 * period * 1e9 + 1)
        assert stream.rate_hz == pytest.approx(rate_hz, rel=0.02)
        assert not stream.gaps


def write_ros_source():
    from brec_inspect.stream import StreamSource

    return StreamSource(path="reference", format="arrays")


def test_the_dev_set_csv_and_ros_copies_give_the_same_events():
    manifest = DEV_SET / "manifest.json"
    if not manifest.is_file():
        pytest.skip(f"dev set not found at {DEV_SET}")
    tasks = json.loads(manifest.read_text())["tasks"]
    for name in ("L_demo", "task01", "task02"):
        entry = tasks[name]
        csv = load_log(DEV_SET / entry["csv"])
        ros1 = load_log(DEV_SET / entry["ros1"])
        ros2 = load_log(DEV_SET / entry["ros2"])  # Range in metres: the same steps, other values
        assert csv.n_samples == ros1.n_samples == ros2.n_samples == entry["n_samples"], name
        assert np.array_equal(csv.x, ros1.x) and np.array_equal(csv.y, ros1.y), name
        assert np.abs(csv.time_s - ros1.time_s).max() < 0.005, name
        assert np.abs(csv.time_s - ros2.time_s).max() < 0.005, name


def test_info_describes_a_log_it_cannot_map_and_the_others_refuse_it(tmp_path):
    log = REAL_LOGS / "ros2_mcap" / "cdr_test"
    if not log.is_dir():
        pytest.skip(f"real logs not found at {REAL_LOGS}")
    info = run_cli("info", log)
    assert info.returncode == 0, info.stderr
    assert "/array_topic" in info.stdout and "--sensors" in info.stdout
    assert_clean_error(run_cli("segment", log), "no topic of a type brec-inspect maps by itself")
    assert_clean_error(
        run_cli("view", log, "--save", tmp_path / "x.rrd"), "no topic of a type brec-inspect maps"
    )


def _stream(time_s: np.ndarray, x: np.ndarray) -> EventStream:
    names = tuple(f"s{j}" for j in range(x.shape[1]))
    return EventStream(time_s, x, np.zeros((len(time_s), 0)), names, (), write_ros_source())


def test_resampling_a_log_already_at_the_library_rate_keeps_every_event():
    rng = np.random.default_rng(3)
    # Steps of 0.1 s ± 4 ms: after 3000 steps the log has drifted far more than half a period.
    time_s = np.r_[0.0, np.cumsum(0.1 + rng.uniform(-0.004, 0.004, 2999))]
    x = rng.normal(size=(3000, 2))
    assert abs(time_s[-1] - 299.9) > 0.05
    on_clock = resample(_stream(time_s, x), 10.0)
    assert np.array_equal(on_clock.x, x)
    # Each event keeps its own time: fixed ticks (k / rate) would be 0.05 s and more off by the end.
    assert np.array_equal(on_clock.time_s, time_s)
    # A missing step is held once, one period after the step it holds; everything after it stays one
    # event per tick, at its own time.
    kept = np.r_[0:1000, 1001:3000]
    holed = resample(_stream(time_s[kept], x[kept]), 10.0)
    assert holed.n_samples == 3000
    assert np.array_equal(holed.x[1000], x[999]) and np.array_equal(holed.x[1001:], x[1001:])
    assert holed.time_s[1000] == pytest.approx(time_s[999] + 0.1)
    assert np.array_equal(holed.time_s[1001:], time_s[1001:])
    assert np.all(np.diff(holed.time_s) > 0)
    # A log at another rate is resampled as before: the last event at or before each tick.
    fast = np.arange(400) / 40.0
    down = resample(_stream(fast, np.arange(400.0)[:, None]), 10.0)
    assert np.array_equal(down.x[:, 0], np.arange(0, 400, 4))
