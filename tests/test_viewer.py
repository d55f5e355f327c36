"""The Rerun recording holds what the analysis says, read back from the .rrd with Rerun's own reader.

Unit tests build an Analysis from an event stream made here (real values, no viewer mocks) and write it
with the same function the CLI uses; the CLI tests run `brec-inspect` on the sample L-demonstration and
compare the recording with the `segment` command's JSON.
"""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from conftest import SAMPLE_LOGS, assert_clean_error, run_cli

from brec_inspect.colors import skill_color
from brec_inspect.errors import BrecError
from brec_inspect.results import Analysis, Interpretation, LibrarySummary, Segment
from brec_inspect.stream import EventStream, StreamSource

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from brec_inspect.views import launch  # noqa: E402
from brec_inspect.views import rerun_recording as recording  # noqa: E402
from brec_inspect.views.blueprint import build_blueprint  # noqa: E402

SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
NO_DISPLAY = {"DISPLAY": "", "WAYLAND_DISPLAY": ""}
L_DEMO = SAMPLE_LOGS / "l_demonstration.csv"


# ---------------------------------------------------------------- reading a recording back


@dataclass
class Entity:
    """What one entity holds in an .rrd: static components, and the rows logged on the timelines."""

    static: dict[str, list] = field(default_factory=dict)
    batches: list[pa.RecordBatch] = field(default_factory=list)

    def column(self, name: str) -> list:
        """All rows of one component (or timeline), in the order of the `sample` timeline."""
        table = pa.Table.from_batches(self.batches).sort_by([("sample", "ascending"), ("time", "ascending")])
        return table.column(name).to_pylist() if ":" in name else table.column(name).to_numpy()

    def scalars(self) -> np.ndarray:
        """Rows × series."""
        return np.array(self.column("Scalars:scalars"), dtype=np.float64)


def read_recording(path: Path, blueprint: bool = False) -> dict[str, Entity]:
    """Every entity of the file's recording (or of its blueprint), with Rerun's own .rrd reader."""
    reader = RrdReader(path)
    store = reader.blueprints()[0] if blueprint else None
    entities: dict[str, Entity] = defaultdict(Entity)
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        if chunk.is_static or blueprint:  # a blueprint's rows are on its own timeline: keep the last
            for name in batch.schema.names:
                if ":" in name:
                    entities[chunk.entity_path].static[name] = _last_row(batch.column(name))
        else:
            entities[chunk.entity_path].batches.append(batch)
    return dict(entities)


def _last_row(column: pa.Array) -> list:
    """The last row of a component; union values (time range boundaries) as the name of their kind."""
    items = column.flatten()
    if pa.types.is_struct(items.type) and any(pa.types.is_union(f.type) for f in items.type):
        return [
            {f.name: _union_kinds(items.field(f.name))[-1] if pa.types.is_union(f.type) else None
             for f in items.type}
        ]  # fmt: skip
    return column.to_pylist()[-1]


def _union_kinds(union: pa.UnionArray) -> list[str]:
    return [union.type.field(code).name for code in union.type_codes.to_pylist()]


def rgba(color: tuple[int, int, int]) -> int:
    r, g, b = color
    return (r << 24) | (g << 16) | (b << 8) | 0xFF


# ---------------------------------------------------------------- an analysis made here


def make_analysis(n: int = 390, pose: bool = True, start_time_ns: int = 0, sensor_names=None) -> Analysis:
    """An L-shaped run at 10 Hz: FLW, then FRW, then FLW again, with activity that says so."""
    rng = np.random.default_rng(7)
    t = np.arange(n) / 10.0
    sensor_names = sensor_names or tuple(f"ir{i}" for i in range(8))
    x = np.clip(300 + 200 * np.sin(0.3 * t[:, None] + np.arange(len(sensor_names))), 0, 1023)
    x += rng.normal(0, 5, x.shape)
    y = np.stack([10 + 3 * np.sin(0.5 * t), 10 - 3 * np.sin(0.5 * t)], axis=1)
    path = np.stack([np.minimum(t, 20) * 0.05, np.maximum(t - 20, 0) * 0.05, np.where(t < 20, 0, 1.57)], 1)
    end = float(t[-1]) + 0.1
    segments = (
        Segment(0.0, 14.0, "FLW", 0.91),
        Segment(14.0, 26.0, "FRW", 0.84),
        Segment(26.0, end, "FLW", 0.88),
    )
    activity = {}
    for method in ("beta", "aann", "s", "combined"):
        levels = rng.uniform(0.0, 0.3, (n, len(SKILLS)))
        for seg in segments:
            inside = (t >= seg.start_s) & (t < seg.end_s)
            levels[inside, SKILLS.index(seg.skill)] = rng.uniform(0.6, 1.0, inside.sum())
        activity[method] = levels
    coarse = (Segment(0.0, 20.0, "FLW", 0.7), Segment(20.0, end, "CORRIDOR", 0.6))
    stream = EventStream(
        time_s=t, x=x, y=y, sensor_names=sensor_names, action_names=("left", "right"),
        source=StreamSource("l_demo.csv", "khepera-csv", {}), start_time_ns=start_time_ns,
        pose=path if pose else None,
    )  # fmt: skip
    return Analysis(
        log="l_demo.csv", stream=stream, skills=SKILLS, activity=activity, segmenting_method="combined",
        interpretations=(Interpretation(0.9, segments, "fine"), Interpretation(0.7, coarse, "coarse")),
        library=LibrarySummary("default.brec", SKILLS),
    )  # fmt: skip


LABELS = (Segment(0.0, 13.5, "FLW", 0.91, label="wall on the left"), Segment(13.5, 26.0, "FRW", 0.84, "FRW"))


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> tuple[Analysis, Path, dict[str, Entity]]:
    analysis = make_analysis()
    path = launch.save_recording(analysis, tmp_path_factory.mktemp("rrd") / "demo.rrd", LABELS)
    return analysis, path, read_recording(path)


# ---------------------------------------------------------------- the recording module


def test_recording_has_every_entity(saved) -> None:
    analysis, _, entities = saved
    expected = {"/sensors", "/actions"} | {f"/activity/{m}" for m in analysis.activity}
    expected |= {recording.POINTS, recording.POINT_LOG, recording.LABELS, "/path/trail", "/path/robot"}
    expected |= {"/segments/1_suggested", "/segments/2_coarse"}
    assert expected <= set(entities)


def test_sensor_and_action_values_and_timelines_equal_the_stream(saved) -> None:
    analysis, _, entities = saved
    stream = analysis.stream
    sensors, actions = entities[recording.SENSORS], entities[recording.ACTIONS]
    np.testing.assert_array_equal(sensors.scalars(), stream.x)
    np.testing.assert_array_equal(actions.scalars(), stream.y)
    assert sensors.static["SeriesLines:names"] == list(stream.sensor_names)
    assert actions.static["SeriesLines:names"] == ["left", "right"]
    ir0 = sensors
    np.testing.assert_array_equal(ir0.column("sample"), np.arange(stream.n_samples))
    # No absolute clock in this log: the time timeline is the duration since the first event.
    ns = ir0.column("time").astype("timedelta64[ns]").astype(np.int64)
    np.testing.assert_array_equal(ns, np.round(stream.time_s * 1e9).astype(np.int64))


def test_activity_values_and_skill_colours(saved) -> None:
    analysis, _, entities = saved
    for method, levels in analysis.activity.items():
        e = entities[f"/activity/{method}"]
        np.testing.assert_array_equal(e.scalars(), levels)
        assert e.static["SeriesLines:names"] == list(SKILLS)
        assert e.static["SeriesLines:colors"] == [rgba(skill_color(skill, SKILLS)) for skill in SKILLS]


def test_segment_lanes_best_first_with_skill_colours(saved) -> None:
    analysis, _, entities = saved
    for lane, interp in zip(recording.lane_entities(analysis), analysis.interpretations, strict=True):
        e = entities[lane]
        starts = e.column("time").astype("timedelta64[ns]").astype(np.int64) / 1e9
        states = [row[0] if row else "" for row in e.column("StateChange:state")]
        assert states == [s.skill for s in interp.segments] + [""]  # the lane ends where the log ends
        np.testing.assert_allclose(starts, [s.start_s for s in interp.segments] + [interp.segments[-1].end_s])
        config = e.static
        for value, color in zip(
            config["StateConfiguration:values"], config["StateConfiguration:colors"], strict=True
        ):
            assert color == rgba(skill_color(value, SKILLS))
    assert recording.lane_entities(analysis) == ["/segments/1_suggested", "/segments/2_coarse"]


def test_user_labels_lane_shows_the_labels(saved) -> None:
    _, _, entities = saved
    e = entities[recording.LABELS]
    states = [row[0] if row else "" for row in e.column("StateChange:state")]
    assert states == ["wall on the left", "FRW", ""]
    starts = e.column("time").astype("timedelta64[ns]").astype(np.int64) / 1e9
    np.testing.assert_allclose(starts, [0.0, 13.5, 26.0])
    # A label that is not a skill takes the colour of the suggestion it came from.
    colors = dict(
        zip(e.static["StateConfiguration:values"], e.static["StateConfiguration:colors"], strict=True)
    )
    assert colors["wall on the left"] == rgba(skill_color("FLW", SKILLS))


def test_segmentation_points_are_vertical_markers_and_log_entries(saved) -> None:
    analysis, _, entities = saved
    markers = entities[recording.POINTS]
    values = markers.scalars()[:, 0]
    ns = markers.column("time").astype("timedelta64[ns]").astype(np.int64)
    boundaries = analysis.interpretations[0].boundaries_s
    assert len(values) == 3 * len(boundaries)
    for k, b in enumerate(boundaries):
        t0 = round(b * 1e9)
        assert list(ns[3 * k : 3 * k + 3]) == [t0, t0 + 1, t0 + 2]
        assert values[3 * k] == 0.0 and values[3 * k + 1] == 1.0 and np.isnan(values[3 * k + 2])
    assert markers.static["SeriesLines:aggregation_policy"] == [1]  # Off: never averaged away
    log = entities[recording.POINT_LOG]
    texts = log.column("TextLog:text")
    assert [row[0] for row in texts] == [
        "14.00 s: FLW → FRW  (score 0.91 → 0.84)",
        "26.00 s: FRW → FLW  (score 0.84 → 0.88)",
    ]
    np.testing.assert_allclose(
        log.column("time").astype("timedelta64[ns]").astype(np.int64) / 1e9, boundaries
    )


def test_path_in_2d_coloured_by_skill(saved) -> None:
    analysis, _, entities = saved
    robot = entities["/path/robot"]
    positions = np.array([row[0] for row in robot.column("Points2D:positions")])
    np.testing.assert_allclose(positions, recording.path_points(analysis.stream.pose))
    trail = entities["/path/trail"].static
    assert len(trail["LineStrips2D:strips"]) == len(analysis.segments)
    assert trail["LineStrips2D:colors"] == [rgba(skill_color(s.skill, SKILLS)) for s in analysis.segments]


def test_an_absolute_clock_still_counts_seconds_from_the_start(tmp_path: Path) -> None:
    """A bag's wall clock would put dates on every tick: the timeline is the time since the first event,
    and the absolute start is in the summary."""
    start = 1_700_000_000_123_456_789
    analysis = make_analysis(n=50, pose=False, start_time_ns=start)
    entities = read_recording(launch.save_recording(analysis, tmp_path / "abs.rrd"))
    assert not any(p.startswith("/path") for p in entities)
    assert recording.LABELS not in entities
    ns = entities[recording.SENSORS].column("time").astype("timedelta64[ns]").astype(np.int64)
    np.testing.assert_array_equal(ns, np.round(analysis.time_s * 1e9).astype(np.int64))
    summary = entities[recording.SUMMARY].static["TextDocument:text"][0]
    assert "Started 2023-11-14 22:13:20.123 UTC" in summary
    assert "4.9 s, 50 samples at 10 Hz; 8 sensors, 2 actions." in summary
    assert "Skills (default.brec): FLW, FRW, AVOID, CORRIDOR, SLALOM." in summary


def test_ros_channel_names_and_units(tmp_path: Path) -> None:
    names = ("/scan:sector0", "/odom:twist.twist.linear.x")
    analysis = make_analysis(n=30, pose=False, sensor_names=names)
    stream = analysis.stream
    source = StreamSource("run.mcap", "mcap", {names[0]: "/scan ranges sector 0", names[1]: names[1]})
    analysis = Analysis(
        **{**analysis.__dict__, "stream": EventStream(**{**stream.__dict__, "source": source})}
    )
    sensors = read_recording(launch.save_recording(analysis, tmp_path / "ros.rrd"))[recording.SENSORS]
    np.testing.assert_array_equal(sensors.scalars(), stream.x)
    assert sensors.static["SeriesLines:names"] == ["/scan:sector0 [m]", "/odom:twist.twist.linear.x [m/s]"]
    # Raw counts put in a range message (the sample bags' infrared sensors) are whole numbers: no unit.
    assert recording.series_name("ir0", "/ir0:range", np.array([5.0, 662.0, np.inf])) == "ir0"
    assert recording.series_name("ir0", "/ir0:range", np.array([0.05, 0.662])) == "ir0 [m]"
    imu = "/imu_data:angular_velocity.x", "/imu_data:linear_acceleration.z"  # sensor_msgs/Imu: SI units
    assert recording.series_name("gyro_x", imu[0]) == "gyro_x [rad/s]"
    assert recording.series_name("imu_data.linear_acceleration.z", imu[1]).endswith(" [m/s²]")
    wheel = "/cmd_vel:linear.x - angular.z * 6.625/2"  # in the wheel base's unit per second: unknown
    assert recording.series_name("left", wheel) == "left"
    assert recording.entity(recording.PATH, "/odom:x") == "/path/\\/odom\\:x"  # escaped, not a level


def test_blueprint_in_the_file_shows_the_whole_log_in_every_plot(saved) -> None:
    analysis, path, _ = saved
    blueprint = read_recording(path, blueprint=True)
    views = {p: e for p, e in blueprint.items() if "ViewBlueprint:class_identifier" in e.static}
    kinds = sorted(e.static["ViewBlueprint:class_identifier"][0] for e in views.values())
    n_plots = 2 + len(analysis.activity)  # sensors, wheel speeds, one per recognizer
    assert kinds.count("TimeSeries") == n_plots
    assert kinds.count("StateTimeline") == 2  # the suggestion with the labels, and the alternatives
    assert kinds.count("TextLog") == 1 and kinds.count("2D") == 1 and kinds.count("TextDocument") == 1
    names = [e.static["ViewBlueprint:display_name"][0] for e in views.values()]
    assert "Sensors" in names and "Wheel speeds (actions)" in names and "Summary" in names
    axes = [e for p, e in blueprint.items() if "TimeAxis:view_range" in e.static]
    assert len(axes) == n_plots + 2  # every plot and both lane panels
    for axis in axes:  # from the log's start to past its end (the legends' strip)
        assert axis.static["TimeAxis:view_range"] == [{"start": "Absolute", "end": "Absolute"}]
    collapsed = int(rr.blueprint.components.PanelState.Collapsed.value)
    hidden = int(rr.blueprint.components.PanelState.Hidden.value)
    assert blueprint["/blueprint_panel"].static["PanelBlueprint:state"] == [collapsed]
    assert blueprint["/selection_panel"].static["PanelBlueprint:state"] == [collapsed]
    assert blueprint["/time_panel"].static["TimePanelBlueprint:state"] == [hidden]
    assert blueprint["/time_panel"].static["TimePanelBlueprint:timeline"] == [recording.TIME]


def test_blueprint_orders_the_segmenting_method_first() -> None:
    analysis = make_analysis(n=20, pose=False)
    from dataclasses import replace

    from brec_inspect.views.blueprint import method_order

    assert method_order(analysis)[0] == "combined"
    assert method_order(replace(analysis, segmenting_method="aann"))[0] == "aann"
    build_blueprint(replace(analysis, segmenting_method="aann"), has_labels=True)


def test_rerun_verifies_the_file(saved) -> None:
    _, path, _ = saved
    result = subprocess.run([launch.rerun_executable(), "rrd", "verify", str(path)], capture_output=True,
                            text=True, timeout=60)  # fmt: skip
    assert result.returncode == 0, result.stderr


def test_save_is_whole_or_nothing_and_readable(tmp_path: Path) -> None:
    target = tmp_path / "out.rrd"
    launch.save_recording(make_analysis(n=20, pose=False), target)
    assert target.stat().st_mode & 0o044  # an ordinary file, not mkstemp's private one
    assert [p.name for p in tmp_path.iterdir()] == ["out.rrd"]  # no temporary left behind


def test_display_detection_and_targets(tmp_path: Path) -> None:
    assert not launch.has_display({})
    assert not launch.has_display({"DISPLAY": "", "WAYLAND_DISPLAY": ""})
    assert launch.has_display({"DISPLAY": ":0"}) and launch.has_display({"WAYLAND_DISPLAY": "wayland-0"})
    log = tmp_path / "run.csv"
    log.write_text("time,a\n0,1\n")
    assert launch.rrd_beside(log) == tmp_path / "run.rrd"
    bag = tmp_path / "rosbag2_run"
    bag.mkdir()
    assert launch.rrd_beside(bag) == tmp_path / "rosbag2_run.rrd"
    with pytest.raises(BrecError, match=r"must end in \.rrd"):
        launch.check_rrd_target(tmp_path / "x.png")
    with pytest.raises(BrecError, match="does not exist"):
        launch.check_rrd_target(tmp_path / "missing" / "x.rrd")


def test_no_display_writes_beside_the_log_promptly(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The no-display path never tries a viewer: it writes LOG.rrd and returns at once (no 11 s wait)."""
    from brec_inspect.cli.view import show

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    log = tmp_path / "l_demo.csv"
    log.write_text("time,ir0\n")
    started = time.monotonic()
    written = show(make_analysis(), LABELS, log)
    elapsed = time.monotonic() - started
    assert written == tmp_path / "l_demo.rrd" and written.is_file()
    assert elapsed < 5.0, f"no-display path took {elapsed:.1f} s"
    assert recording.LABELS in read_recording(written)


def test_native_viewer_path_streams_the_whole_recording(tmp_path: Path) -> None:
    """What `brec-inspect LOG` sends where there is a display, received by a real Rerun gRPC server that
    writes it to disk (`rr.spawn` connects to a viewer already listening on the port instead of starting
    one, so no window is needed)."""
    port = launch.free_port()
    received = tmp_path / "received.rrd"
    server = subprocess.Popen(
        [launch.rerun_executable(), "--bind", "127.0.0.1", "--port", str(port), "--save", str(received)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 30
        while not launch._listening(port):
            assert server.poll() is None and time.monotonic() < deadline, "rerun --save did not start"
            time.sleep(0.1)
        analysis = make_analysis()
        launch.open_native_viewer(analysis, LABELS, port=port)
        time.sleep(1.0)
    finally:
        server.terminate()
        server.wait(timeout=10)
    with pytest.warns(Warning, match="footer"):  # a streamed file has no footer: Rerun scans it
        entities = read_recording(received)
        assert RrdReader(received).blueprints(), "the blueprint was not sent with the recording"
    np.testing.assert_array_equal(entities[recording.SENSORS].scalars(), analysis.stream.x)
    np.testing.assert_array_equal(entities["/activity/combined"].scalars(), analysis.activity["combined"])
    assert recording.LABELS in entities and "/segments/2_coarse" in entities


class _RepeatingPorts:
    """A stand-in for socket.socket whose bound port is the next of `ports`, as an OS may hand a port
    that was just released out again."""

    def __init__(self, ports: list[int]) -> None:
        self.ports = iter(ports)

    def __call__(self, *_args: object) -> _RepeatingPorts:
        return self

    def __enter__(self) -> _RepeatingPorts:
        return self

    def __exit__(self, *_exc: object) -> None:
        return None

    def bind(self, _address: object) -> None:
        self.port = next(self.ports)

    def getsockname(self) -> tuple[str, int]:
        return ("127.0.0.1", self.port)


def test_the_web_viewer_gets_two_different_ports_even_where_a_released_port_comes_back(monkeypatch) -> None:
    """Its page and data ports both on one port would not start ("already used by the server we're
    connecting to"), which is what two separate asks for a free port could give."""
    monkeypatch.setattr(launch.socket, "socket", _RepeatingPorts([5000, 5000, 5001]))
    assert launch.viewer_ports() == (5000, 5001)
    monkeypatch.setattr(launch.socket, "socket", _RepeatingPorts([5000, 5002]))
    assert launch.viewer_ports(web_port=5000) == (5000, 5002)
    monkeypatch.setattr(launch.socket, "socket", _RepeatingPorts([5003]))
    assert launch.viewer_ports(grpc_port=5001) == (5003, 5001)
    with pytest.raises(BrecError, match="two ports"):
        launch.viewer_ports(5000, 5000)


def test_free_ports_are_distinct_and_really_free() -> None:
    ports = launch.free_ports(8)
    assert len(set(ports)) == 8
    for port in ports:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind(("127.0.0.1", port))  # nothing holds it any more


def test_web_viewer_listens_on_localhost_only(saved) -> None:
    _, path, _ = saved
    viewer = launch.start_web_viewer(path)
    try:
        assert viewer.url.startswith("http://127.0.0.1:")
        out = (
            subprocess.run(["ss", "-ltnp"], capture_output=True, text=True).stdout
            if shutil.which("ss")
            else ""
        )
        mine = [ln for ln in out.splitlines() if f"pid={viewer.process.pid}," in ln]
        if out:
            assert mine and all("127.0.0.1:" in ln.split()[3] for ln in mine), mine
        import urllib.request

        with urllib.request.urlopen(viewer.url, timeout=10) as response:
            assert b"<html" in response.read(2000).lower()
    finally:
        viewer.stop()
    assert viewer.process.poll() is not None
    assert not viewer.output.exists(), "the viewer's log outlived it"


# ---------------------------------------------------------------- the command, on the sample log


def _need_pipeline() -> None:
    if not L_DEMO.is_file():
        pytest.skip("sample_logs/l_demonstration.csv not generated yet")
    try:
        from brec_inspect.models.library import default_library_path

        if not default_library_path().is_file():
            pytest.skip("the default skill library is not built yet")
    except ImportError:
        pytest.skip("brec_inspect.models.library not available yet")


@pytest.fixture(scope="module")
def cli_recording(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict[str, Entity], float]:
    """`brec-inspect LOG --save` and `brec-inspect segment LOG -o` on the L-demonstration."""
    _need_pipeline()
    from brec_inspect.labels.spans import LabelSet, Span
    from brec_inspect.labels.store import open_labels, save_labels

    folder = tmp_path_factory.mktemp("cli")
    log, rrd, segments = folder / L_DEMO.name, folder / "l.rrd", folder / "l.json"
    shutil.copy(L_DEMO, log)
    # The user's labels beside the log, with a gap between them (written by the labels store itself).
    labels = LabelSet(
        (Span(0.0, 10.0, "FLW", 0.9, "along the wall"), Span(20.0, 30.0, "CORRIDOR", 0.8, "hall"))
    )
    save_labels(open_labels(log), labels)
    started = time.monotonic()
    result = run_cli(log, "--save", rrd, env=NO_DISPLAY)
    elapsed = time.monotonic() - started
    assert result.returncode == 0, result.stderr
    assert f"Wrote {rrd}" in result.stdout
    seg = run_cli("segment", log, "-o", segments)
    assert seg.returncode == 0, seg.stderr
    return json.loads(segments.read_text()), read_recording(rrd), elapsed


def test_cli_save_matches_the_stream_and_the_segment_json(cli_recording) -> None:
    from brec_inspect.importers import load_log
    from brec_inspect.stream import resample

    document, entities, _ = cli_recording
    stream = resample(load_log(L_DEMO), document["rate_hz"])
    np.testing.assert_array_equal(entities[recording.SENSORS].scalars(), stream.x)
    np.testing.assert_array_equal(entities[recording.ACTIONS].scalars(), stream.y)
    assert entities[recording.SENSORS].static["SeriesLines:names"][: len(stream.sensor_names)] == [
        n for n in stream.sensor_names
    ]
    for method, per_skill in document["activity"].items():
        levels = np.array([per_skill[skill] for skill in document["skills"]]).T
        np.testing.assert_allclose(entities[f"/activity/{method}"].scalars(), levels, rtol=0, atol=1e-12)
    lane = entities["/segments/1_suggested"]
    states = [row[0] if row else "" for row in lane.column("StateChange:state")]
    starts = lane.column("time").astype("timedelta64[ns]").astype(np.int64) / 1e9
    assert states[:-1] == [s["skill"] for s in document["segments"]] and states[-1] == ""
    np.testing.assert_allclose(starts[:-1], [s["start_s"] for s in document["segments"]], atol=1e-9)
    lanes = sorted(p for p in entities if p.startswith("/segments/"))
    assert len(lanes) == len(document["interpretations"])
    boundaries = [s["start_s"] for s in document["segments"][1:]]
    assert len(entities[recording.POINT_LOG].column("TextLog:text")) == len(boundaries)


def test_cli_shows_where_nothing_is_in_sight_as_a_lane(cli_recording) -> None:
    """The L-demonstration's crossings see nothing: the lane's spans are the quiet frames `analyse`
    finds with the shipped library."""
    from brec_inspect.analysis import analyse, load_library
    from brec_inspect.importers import load_log

    _, entities, _ = cli_recording
    analysis = analyse(load_log(L_DEMO), load_library())
    assert analysis.quiet is not None and 0 < analysis.quiet.sum() < len(analysis.quiet)
    spans = recording.nothing_in_sight(analysis)
    lane = entities[recording.QUIET]
    states = [row[0] if row else "" for row in lane.column("StateChange:state")]
    times = lane.column("time").astype("timedelta64[ns]").astype(np.int64) / 1e9
    expected_states, expected_times = [], []
    for k, span in enumerate(spans):
        if k and span.start_s > spans[k - 1].end_s + 1e-9:
            expected_states.append("")
            expected_times.append(spans[k - 1].end_s)
        expected_states.append(recording.QUIET_STATE)
        expected_times.append(span.start_s)
    assert states == [*expected_states, ""]
    np.testing.assert_allclose(times, [*expected_times, spans[-1].end_s], atol=1e-9)
    quiet_samples = sum(round((s.end_s - s.start_s) * analysis.rate_hz) for s in spans)
    assert quiet_samples == int(analysis.quiet.sum())


def test_nothing_in_sight_spans_follow_the_quiet_samples(tmp_path: Path) -> None:
    from dataclasses import replace

    analysis = make_analysis(n=20, pose=False)
    quiet = np.zeros(20, dtype=bool)
    quiet[[0, 1, 5, 6, 7, 19]] = True
    spans = recording.nothing_in_sight(replace(analysis, quiet=quiet))
    np.testing.assert_allclose([(s.start_s, s.end_s) for s in spans], [(0.0, 0.2), (0.5, 0.8), (1.9, 2.0)])
    assert recording.nothing_in_sight(replace(analysis, quiet=np.zeros(20, dtype=bool))) == ()
    assert recording.nothing_in_sight(analysis) == ()  # no rest level: no lane
    path = launch.save_recording(replace(analysis, quiet=quiet), tmp_path / "quiet.rrd")
    assert recording.QUIET in read_recording(path)
    views = read_recording(path, blueprint=True).values()
    names = [
        e.static["ViewBlueprint:display_name"][0] for e in views if "ViewBlueprint:display_name" in e.static
    ]
    assert any(name.endswith("where nothing is in sight") for name in names)


def test_cli_shows_the_labels_file_as_its_own_lane(cli_recording) -> None:
    _, entities, _ = cli_recording
    lane = entities[recording.LABELS]
    states = [row[0] if row else "" for row in lane.column("StateChange:state")]
    assert states == ["along the wall", "", "hall", ""]  # the gap between the labels is a gap
    starts = lane.column("time").astype("timedelta64[ns]").astype(np.int64) / 1e9
    np.testing.assert_allclose(starts, [0.0, 10.0, 20.0, 30.0])


def test_cli_no_display_writes_beside_the_log(tmp_path: Path, cli_recording) -> None:
    _, _, save_elapsed = cli_recording
    log = tmp_path / L_DEMO.name
    shutil.copy(L_DEMO, log)
    started = time.monotonic()
    result = run_cli(log, env=NO_DISPLAY, timeout=120)
    elapsed = time.monotonic() - started
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "l_demonstration.rrd").is_file()
    assert "No display" in result.stdout and "rerun " in result.stdout
    # Same work as --save: anything like rr.spawn()'s 11 s wait would show here.
    assert elapsed < save_elapsed + 4.0, (elapsed, save_elapsed)


def test_cli_bad_inputs_fail_before_any_viewer(tmp_path: Path) -> None:
    _need_pipeline()
    assert_clean_error(run_cli(tmp_path / "nope.csv", env=NO_DISPLAY), "nope.csv")
    assert not list(tmp_path.glob("*.rrd"))


def test_a_log_of_another_robot_opens_without_activity(tmp_path: Path) -> None:
    """No skill of the library fits: the viewer shows the log's own channels, one note says why and how to
    teach it skills; `segment` still refuses."""
    _need_pipeline()
    other_robot = tmp_path / "other.csv"
    rows = "\n".join(f"{i / 10},{i % 7},{i % 5},{i % 3},1,2" for i in range(50))
    other_robot.write_text("time,sonar0,sonar1,sonar2,left,right\n" + rows + "\n")
    result = run_cli(other_robot, env=NO_DISPLAY)
    assert result.returncode == 0, result.stderr
    warnings = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(warnings) == 1 and warnings[0].startswith("brec-inspect: warning: no activity panels")
    assert "sonar0" in warnings[0] and "brec-inspect train -o" in warnings[0]
    entities = read_recording(tmp_path / "other.rrd")
    assert entities[recording.SENSORS].static["SeriesLines:names"] == ["sonar0", "sonar1", "sonar2"]
    assert recording.ACTIONS in entities
    assert not any(p.startswith(("/activity", "/segments", "/segmentation")) for p in entities)
    summary = entities[recording.SUMMARY].static["TextDocument:text"][0]
    assert "**Note:** no activity panels" in summary and "brec-inspect train" in summary
    assert_clean_error(run_cli("segment", other_robot), "sonar0")


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--save", "out.png"), ".rrd"),
        (("--method", "magic"), "magic"),
        (("--save", "no/such/dir/x.rrd"), "does not exist"),
    ],
)
def test_cli_bad_options_fail_at_once(
    args: tuple[str, ...], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    """Checked before the log is read or a library loaded (in-process: the same entry point as the script)."""
    from brec_inspect.cli.main import run

    monkeypatch.chdir(tmp_path)
    started = time.monotonic()
    with pytest.raises(SystemExit) as done:
        run([str(L_DEMO), *args])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert time.monotonic() - started < 3.0
    assert not list(tmp_path.rglob("*.rrd"))
