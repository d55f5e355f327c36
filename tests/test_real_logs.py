"""The public bags and MCAP files in ../shared/real_logs (nobody here wrote them): every one imports with
the counts and durations PROVENANCE.md lists, or fails with one clear line. Read in place, never copied."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import assert_clean_error, run_cli

from brec_inspect.errors import LogReadError
from brec_inspect.importers import describe_log, load_log
from brec_inspect.importers.base import ImportOptions

# path -> (format, {topic: (type, count)} for some topics, total messages, duration s)
DESCRIBED = {
    "ros1/tilt_laser.bag": (
        "ros1-bag",
        {
            "/scan": ("sensor_msgs/LaserScan", 178),
            "/imu_data": ("sensor_msgs/Imu", 356),
            "/info_gps": ("xsens_mtig/GPSInfoStatus2", 356),
            "/velocity": ("geometry_msgs/TwistStamped", 712),
            "/temperature": ("xsens_mtig/Thermistor", 712),
        },
        4093,
        17.694,
    ),
    "ros1/fake_joint_state.bag": (
        "ros1-bag",
        {"/fake_joints_state": ("sensor_msgs/JointState", 2725)},
        2725,
        2.724,
    ),
    "ros1/example-lz4.bag": (
        "ros1-bag",
        {
            "/turtle1/cmd_vel": ("geometry_msgs/Twist", 357),
            "/turtle2/cmd_vel": ("geometry_msgs/Twist", 208),
            "/tf": ("tf/tfMessage", 2688),
            "/rosout": ("rosgraph_msgs/Log", 10),
        },
        8647,
        21.700,
    ),
    "ros1/example-unsorted-chunks.bag": ("ros1-bag", {"foo": ("std_msgs/String", 3)}, 3, 2.000),
    "ros1/no-messages.bag": ("ros1-bag", {}, 0, 0.0),
    "ros2_db3/rosbag2_test": (
        "ros2-bag",
        {
            "/imu": ("sensor_msgs/msg/Imu", 1565),
            "/pose": ("geometry_msgs/msg/PoseStamped", 1565),
            "/battery": ("sensor_msgs/msg/BatteryState", 1565),
            "/rosout": ("rcl_interfaces/msg/Log", 0),
        },
        4695,
        62.560,
    ),
    "ros2_db3/talker": (
        "ros2-bag",
        {"/topic": ("std_msgs/msg/String", 10), "/rosout": ("rcl_interfaces/msg/Log", 10)},
        20,
        4.531,
    ),
    "ros2_mcap/cdr_test": (
        "ros2-bag",
        {"/array_topic": ("test_msgs/msg/Arrays", 4), "/test_topic": ("test_msgs/msg/BasicTypes", 3)},
        7,
        0.151,
    ),
    "ros2_mcap/bag_with_topics_and_service_events": (
        "ros2-bag",
        {
            "/test_service1/_service_event": ("test_msgs/srv/BasicTypes_Event", 4),
            "/test_topic1": ("test_msgs/msg/Strings", 1),
            "/events/write_split": ("rosbag2_interfaces/msg/WriteSplitEvent", 0),
        },
        10,
        0.071,
    ),
    "mcap/lichtblick_example_mouse_json.mcap": ("mcap", {"mouse": ("MouseEvent (json)", 111)}, 111, 3.108),
    "mcap/keelson_test_ais_protobuf.mcap": (
        "mcap",
        {
            "rise/v0/sjofartsverket/pubsub/raw/ais/nmea0183": (
                "keelson.primitives.TimestampedBytes (protobuf)",
                1451,
            )
        },
        2172,
        4.026,
    ),
}

# path -> channel names of the auto-detected stream, or a piece of the one-line error
IMPORTED = {
    "ros1/tilt_laser.bag": ("imu_data.angular_velocity.x", "scan.sector0", "scan.sector7"),
    "ros1/fake_joint_state.bag": ("joint_0", "joint_5"),
    "ros1/example-lz4.bag": ("turtle1/cmd_vel.linear", "turtle2/cmd_vel.angular"),
    "ros2_db3/rosbag2_test": ("imu.linear_acceleration.z",),
}
REFUSED = {
    "ros1/example-unsorted-chunks.bag": "no topic of a type brec-inspect maps by itself",
    "ros1/no-messages.bag": "the log holds no messages",
    "ros2_db3/talker": "no topic of a type brec-inspect maps by itself",
    "ros2_mcap/cdr_test": "no topic of a type brec-inspect maps by itself",
    "ros2_mcap/bag_with_topics_and_service_events": "no topic of a type brec-inspect maps by itself",
    "mcap/lichtblick_example_mouse_json.mcap": "name channels with --sensors/--actions",
    "mcap/keelson_test_ais_protobuf.mcap": "no topic of a type brec-inspect maps by itself",
    "mcap/keelson_klog_2024-05-15_crlf_damaged.mcap": "CR LF bytes became LF",
}


def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*")}


@pytest.fixture(scope="module")
def logs() -> Path:
    folder = Path(__file__).resolve().parents[2] / "shared" / "real_logs"
    if not folder.is_dir():
        pytest.skip(f"real logs not found at {folder}")
    before = _snapshot(folder)
    yield folder
    assert _snapshot(folder) == before, "reading the real logs changed files in shared/ (sqlite side files?)"


@pytest.mark.parametrize("name", sorted(DESCRIBED))
def test_info_describes_topics_counts_and_duration(logs, name):
    fmt, topics, total, duration = DESCRIBED[name]
    d = describe_log(logs / name)
    assert d.format == fmt
    assert d.message_count == total
    assert d.duration_s == pytest.approx(duration, abs=1e-3)
    found = {t.name: (t.type, t.count) for t in d.topics}
    for topic, expected in topics.items():
        assert found[topic] == expected, topic


@pytest.mark.parametrize("name", sorted(IMPORTED))
def test_auto_detected_stream(logs, name):
    stream = load_log(logs / name)
    for channel in IMPORTED[name]:
        assert channel in stream.channel_names
    assert stream.n_samples > 10
    assert np.isfinite(stream.events).all()


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_refused_with_one_clear_line(logs, name):
    with pytest.raises(LogReadError, match=REFUSED[name].replace("(", r"\(").replace(")", r"\)")):
        load_log(logs / name)


def test_cli_exit_codes(logs):
    ok = run_cli("info", logs / "ros1" / "tilt_laser.bag")
    assert ok.returncode == 0, ok.stderr
    assert "/scan" in ok.stdout and "8 sectors" in ok.stdout
    assert_clean_error(
        run_cli("info", logs / "mcap" / "keelson_klog_2024-05-15_crlf_damaged.mcap"),
        "not a valid MCAP file",
        "89 4D 43 41 50 30 0A 01",
    )
    assert_clean_error(run_cli("info", logs / "ros1" / "no-messages.bag"), "no-messages.bag", "no messages")
    assert_clean_error(run_cli("info", logs / "ros2_db3"), "not a ROS2 bag", "rosbag2_test, talker")


def test_quirks(logs):
    # rosbag2_test: metadata v2, file path with the bag folder in it, no definitions (--ros-distro typestore).
    stream = load_log(logs / "ros2_db3" / "rosbag2_test")
    assert stream.pose is not None and stream.duration_s == pytest.approx(62.5, abs=0.2)
    # talker: metadata.yaml's QoS does not match the db, rosbags yields nothing; the db3 is read instead.
    d = describe_log(logs / "ros2_db3" / "talker")
    assert any("read talker.db3 directly" in n for n in d.notes)
    rosout = next(t for t in d.topics if t.name == "/rosout")
    assert "does not decode" in rosout.detail and "size mismatch" in rosout.detail
    with pytest.raises(LogReadError, match=r"/topic: std_msgs/msg/String has no numeric fields"):
        load_log(logs / "ros2_db3" / "talker", ImportOptions(sensors=("/topic",)))
    # Service events: their schema is .srv text; the other topics stay readable and the error names it.
    d = describe_log(logs / "ros2_mcap" / "bag_with_topics_and_service_events")
    events = next(t for t in d.topics if t.name == "/test_service1/_service_event")
    assert "service definition" in events.detail
    with pytest.raises(LogReadError, match=r"test_msgs/srv/BasicTypes_Event"):
        load_log(
            logs
            / "ros2_mcap"
            / "bag_with_topics_and_service_events"
            / "bag_with_topics_and_service_events.mcap",
            ImportOptions(sensors=("/test_service1/_service_event",)),
        )
    # Any numeric field works with --sensors: JSON mouse events, test_msgs arrays.
    mouse = load_log(
        logs / "mcap" / "lichtblick_example_mouse_json.mcap",
        ImportOptions(sensors=("mouse:clientX", "mouse:clientY")),
    )
    # One event per message: 111 mouse events, none merged onto a fixed clock.
    assert mouse.sensor_names == ("mouse.clientX", "mouse.clientY") and mouse.n_samples == 111
    arrays = load_log(
        logs / "ros2_mcap" / "cdr_test", ImportOptions(sensors=("/array_topic:float64_values",))
    )
    assert arrays.sensor_names == tuple(f"array_topic.float64_values[{i}]" for i in range(3))
    # The AIS file: 649 channels, 112 messages out of log-time order; its NMEA channel's timestamps import.
    ais = load_log(
        logs / "mcap" / "keelson_test_ais_protobuf.mcap",
        ImportOptions(sensors=("rise/v0/sjofartsverket/pubsub/raw/ais/nmea0183:timestamp.seconds",)),
    )
    assert ais.n_samples == 1451 and np.all(np.diff(ais.x[:, 0]) >= 0)
    # Two cmd_vel topics and a wheel base: left/right per turtle.
    turtles = load_log(logs / "ros1" / "example-lz4.bag", ImportOptions(wheel_base_m=0.5))
    assert turtles.action_names == (
        "turtle1/cmd_vel.left",
        "turtle1/cmd_vel.right",
        "turtle2/cmd_vel.left",
        "turtle2/cmd_vel.right",
    )
    assert turtles.gaps  # turtle teleop: long silences, reported


def test_laser_sectors_option_sets_how_a_scan_is_reduced(real_logs):
    bag = real_logs / "ros1" / "tilt_laser.bag"
    result = run_cli("info", bag, "--laser-sectors", "4")
    assert result.returncode == 0, result.stderr
    assert "scan.sector3" in result.stdout and "scan.sector4" not in result.stdout
    assert "10 sensors" in result.stdout  # 6 IMU channels + 4 sectors
    assert_clean_error(run_cli("info", bag, "--laser-sectors", "0"), "--laser-sectors")
