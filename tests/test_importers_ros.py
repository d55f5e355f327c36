"""ROS1 bags, ROS2 bags (.db3, mcap storage) and MCAP files: real files written with rosbags / mcap, read back
through the registry (load_log / describe_log) and the real CLI."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, SAMPLE_LOGS, assert_clean_error, run_cli
from rosbags.rosbag1 import Writer as Ros1Writer
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from brec_inspect.errors import LogReadError
from brec_inspect.importers import describe_log, load_log
from brec_inspect.importers.base import ImportOptions
from brec_inspect.importers.cdr_fast import range_batch, twist_batch
from brec_inspect.stream import resample
from lab import write_ros
from lab.simulator import simulate_l_demonstration

T0 = write_ros.START_NS
ROS2 = get_typestore(Stores.ROS2_HUMBLE)
ROS1 = get_typestore(Stores.ROS1_NOETIC)


# ------------------------------------------------------------------------------------------------ helpers


def stamp(store, t_ns: int):
    return store.types["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)


def header(store, t_ns: int, frame: str = "base"):
    if store is ROS1:
        return store.types["std_msgs/msg/Header"](seq=0, stamp=stamp(store, t_ns), frame_id=frame)
    return store.types["std_msgs/msg/Header"](stamp=stamp(store, t_ns), frame_id=frame)


def range_msg(store, t_ns: int, value: float, frame: str = "ir"):
    extra = (
        {"variance": 0.25}
        if "variance" in [f for f, _ in store.fielddefs["sensor_msgs/msg/Range"][1]]
        else {}
    )
    return store.types["sensor_msgs/msg/Range"](
        header=header(store, t_ns, frame),
        radiation_type=1,
        field_of_view=0.5,
        min_range=0.0,
        max_range=1023.0,
        range=value,
        **extra,
    )


def twist_msg(store, v: float, w: float):
    vec = store.types["geometry_msgs/msg/Vector3"]
    return store.types["geometry_msgs/msg/Twist"](
        linear=vec(x=v, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=w)
    )


def write_bag(path: Path, messages, ros1: bool = False, storage: str = "mcap") -> Path:
    """messages: (topic, msgtype, t_ns, msg) in any order; one connection per topic."""
    store = ROS1 if ros1 else ROS2
    if ros1:
        writer = Ros1Writer(path)
    else:
        writer = Ros2Writer(
            path, version=9, storage_plugin=StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        )
    conns = {}
    with writer:
        for topic, msgtype, t, msg in sorted(messages, key=lambda m: m[2]):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
            data = store.serialize_ros1(msg, msgtype) if ros1 else store.serialize_cdr(msg, msgtype)
            writer.write(conns[topic], t, bytes(data))
    return path


# -------------------------------------------------------------------------------------------- sample copies


@pytest.fixture(scope="module")
def copies(tmp_path_factory):
    """The L-demonstration as CSV and in the four ROS formats, written by lab/write_ros.py."""
    out = tmp_path_factory.mktemp("copies")
    run = simulate_l_demonstration()
    run.write_csv(out / "l.csv")
    paths = write_ros.write_ros_copies(out, "l", run.time_s, run.ir, run.wheels, run.pose)
    return run, out / "l.csv", dict(zip(write_ros.FORMATS, paths, strict=True))


@pytest.mark.parametrize("fmt", ["ros1", "ros2-mcap", "ros2-db3", "mcap-json"])
def test_ros_copies_equal_the_csv_after_resampling(copies, fmt):
    run, csv_path, paths = copies
    reference = resample(load_log(csv_path))
    stream = load_log(paths[fmt])
    assert stream.sensor_names == tuple(f"ir{i}" for i in range(8))
    assert stream.action_names == ("left", "right")
    on_clock = resample(stream)
    # Exactly equal, bit for bit: what makes the recognizers' segments the same as the CSV's.
    assert np.array_equal(on_clock.time_s, reference.time_s)
    assert np.array_equal(on_clock.x, reference.x)
    assert np.array_equal(on_clock.y, reference.y)
    assert stream.start_time_ns == T0
    if fmt == "ros2-db3":
        assert stream.pose is None
    else:
        assert np.allclose(stream.pose[:, :2], run.pose[:, :2])
        dheading = np.angle(np.exp(1j * (stream.pose[:, 2] - run.pose[:, 2])))
        assert np.abs(dheading).max() < 1e-9


def test_shipped_sample_copies_equal_their_csvs():
    ros = SAMPLE_LOGS / "ros"
    if not ros.is_dir():
        pytest.skip("sample_logs/ros/ not generated yet (sample_logs/generate.py writes it)")
    checked = 0
    for csv_path in sorted(SAMPLE_LOGS.glob("*_demonstration.csv")):
        reference = resample(load_log(csv_path))
        for copy in sorted(ros.glob(csv_path.stem + "*")):
            on_clock = resample(load_log(copy))
            assert on_clock.channel_names == reference.channel_names, copy
            assert np.array_equal(on_clock.x, reference.x) and np.array_equal(on_clock.y, reference.y), copy
            checked += 1
    assert checked >= 4
    size = sum(p.stat().st_size for p in SAMPLE_LOGS.rglob("*") if p.is_file())
    assert size < 5_000_000


def test_describe_gives_the_proposed_mapping(copies):
    _, _, paths = copies
    d = describe_log(paths["ros2-mcap"])
    assert d.format == "ros2-bag"
    names = [t.name for t in d.topics]
    assert names == ["/cmd_vel", *(f"/ir{i}" for i in range(8)), "/odom", "/wheel_base"]
    roles = {t.name: t.role for t in d.topics}
    assert roles["/ir3"] == "sensor" and roles["/cmd_vel"] == "action"
    assert roles["/odom"] == "pose" and roles["/wheel_base"] == "parameter"
    cmd = next(t for t in d.topics if t.name == "/cmd_vel")
    assert "left, right" in cmd.detail and "6.625" in cmd.detail
    n = load_log(paths["ros2-mcap"]).n_samples
    assert cmd.count == n and d.message_count == 10 * n + 1
    assert d.duration_s == pytest.approx((n - 1) / 10)
    db3 = describe_log(paths["ros2-db3"])
    ir = next(t for t in db3.topics if t.name == "/ir")
    assert ir.role == "sensor" and "ir0..ir7" in ir.detail and "Float32MultiArray" in ir.type


def test_topics_in_natural_order_ir2_before_ir10(tmp_path):
    msgs = [
        (f"/ir{i}", "sensor_msgs/msg/Range", T0 + k * 10**8, range_msg(ROS2, T0 + k * 10**8, 10.0 * i + k))
        for i in range(12)
        for k in range(3)
    ]
    bag = write_bag(tmp_path / "bag", msgs)
    stream = load_log(bag)
    assert stream.sensor_names == tuple(f"ir{i}" for i in range(12))
    assert np.array_equal(stream.x[:, 10], [100.0, 101.0, 102.0])
    assert [t.name for t in describe_log(bag).topics][:3] == ["/ir0", "/ir1", "/ir2"]


def test_twist_is_linear_angular_without_wheel_base_and_left_right_with_it(tmp_path):
    msgs = [
        ("/ir0", "sensor_msgs/msg/Range", T0 + k * 10**8, range_msg(ROS2, T0 + k * 10**8, 5.0))
        for k in range(5)
    ]
    msgs += [
        ("/cmd_vel", "geometry_msgs/msg/Twist", T0 + k * 10**8, twist_msg(ROS2, 0.2, 0.5 * k))
        for k in range(5)
    ]
    bag = write_bag(tmp_path / "bag", msgs)
    plain = load_log(bag)
    assert plain.action_names == ("linear", "angular")
    assert np.allclose(plain.y[:, 1], [0.0, 0.5, 1.0, 1.5, 2.0])
    wheels = load_log(bag, ImportOptions(wheel_base_m=0.4))
    assert wheels.action_names == ("left", "right")
    w = 0.5 * np.arange(5)
    assert np.allclose(wheels.y[:, 0], 0.2 - w * 0.2) and np.allclose(wheels.y[:, 1], 0.2 + w * 0.2)
    cli = run_cli("info", bag, "--wheel-base", "0.4")
    assert cli.returncode == 0, cli.stderr
    assert "left, right (wheel base 0.4)" in cli.stdout


def test_explicit_fields_and_globs(copies):
    _, _, paths = copies
    options = ImportOptions(
        sensors=("/ir[0-2]", "/odom:pose.pose.position.x"), actions=("/cmd_vel:angular.z",)
    )
    stream = load_log(paths["ros1"], options)
    assert stream.sensor_names == ("ir0", "ir1", "ir2", "odom.pose.pose.position.x")
    assert stream.action_names == ("cmd_vel.angular.z",)
    full = load_log(paths["ros1"])
    assert np.array_equal(stream.x[:, :3], full.x[:, :3])
    assert np.allclose(stream.x[:, 3], full.pose[:, 0])
    assert np.allclose(stream.y[:, 0], (full.y[:, 1] - full.y[:, 0]) / write_ros.WHEEL_BASE_UNITS)
    assert stream.source.channels["odom.pose.pose.position.x"] == "/odom:pose.pose.position.x"


def test_laser_scan_sectors_take_the_minimum_valid_range(tmp_path):
    ty = ROS1.types
    ranges = np.array([5.0, np.inf, 0.01, 3.0, 7.0, np.nan, 2.5, 9.0, 4.0, 1.5, 30.0, 8.0])
    scan = ty["sensor_msgs/msg/LaserScan"](
        header=header(ROS1, T0),
        angle_min=-1.0,
        angle_max=1.0,
        angle_increment=2 / 11,
        time_increment=0.0,
        scan_time=0.1,
        range_min=0.1,
        range_max=10.0,
        ranges=ranges.astype(np.float32),
        intensities=np.zeros(0, np.float32),
    )
    msgs = [("/scan", "sensor_msgs/msg/LaserScan", T0 + k * 10**8, scan) for k in range(3)]
    bag = write_bag(tmp_path / "scan.bag", msgs, ros1=True)
    stream = load_log(bag, ImportOptions(laser_sectors=4))
    assert stream.sensor_names == tuple(f"scan.sector{j}" for j in range(4))
    # Sectors of 3 beams; inf, NaN, below range_min and above range_max read as range_max (10).
    assert np.allclose(stream.x[0], [5.0, 3.0, 2.5, 1.5])


def test_joint_state_imu_arrays_and_pose(tmp_path):
    ty = ROS2.types
    msgs = []
    for k in range(4):
        t = T0 + k * 10**8
        order = ["left_wheel", "caster", "right_wheel"] if k % 2 else ["right_wheel", "left_wheel", "caster"]
        vel = {"left_wheel": 1.0 + k, "right_wheel": -1.0 - k, "caster": 99.0}
        joints = ty["sensor_msgs/msg/JointState"](
            header=header(ROS2, t),
            name=order,
            position=np.zeros(3),
            velocity=np.array([vel[n] for n in order]),
            effort=np.zeros(0),
        )
        msgs.append(("/joint_states", "sensor_msgs/msg/JointState", t, joints))
        v3 = ty["geometry_msgs/msg/Vector3"]
        imu = ty["sensor_msgs/msg/Imu"](
            header=header(ROS2, t),
            orientation=ty["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            orientation_covariance=np.zeros(9),
            angular_velocity=v3(x=0.0, y=0.0, z=k),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=v3(x=1.0, y=2.0, z=9.8),
            linear_acceleration_covariance=np.zeros(9),
        )
        msgs.append(("/imu", "sensor_msgs/msg/Imu", t, imu))
        arr = ty["std_msgs/msg/Float64MultiArray"](
            layout=ty["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0),
            data=np.array([k, 2.0 * k, 3.0 * k]),
        )
        msgs.append(("/proximity", "std_msgs/msg/Float64MultiArray", t, arr))
        q = ty["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(0.3 * k / 2), w=math.cos(0.3 * k / 2))
        pose = ty["geometry_msgs/msg/PoseStamped"](
            header=header(ROS2, t),
            pose=ty["geometry_msgs/msg/Pose"](
                position=ty["geometry_msgs/msg/Point"](x=float(k), y=-float(k), z=0.0), orientation=q
            ),
        )
        msgs.append(("/pose", "geometry_msgs/msg/PoseStamped", t, pose))
    bag = write_bag(tmp_path / "bag", msgs, storage="sqlite3")
    stream = load_log(bag)
    assert stream.sensor_names == (
        "imu.angular_velocity.x",
        "imu.angular_velocity.y",
        "imu.angular_velocity.z",
        "imu.linear_acceleration.x",
        "imu.linear_acceleration.y",
        "imu.linear_acceleration.z",
        "proximity0",
        "proximity1",
        "proximity2",
    )
    assert stream.action_names == ("left_wheel", "right_wheel")  # only the wheel joints, found by name
    assert np.array_equal(stream.y, [[1, -1], [2, -2], [3, -3], [4, -4]])
    assert np.array_equal(stream.x[:, 2], [0, 1, 2, 3]) and np.array_equal(stream.x[:, 8], [0, 3, 6, 9])
    assert np.allclose(stream.pose, [[k, -k, 0.3 * k] for k in range(4)])


def test_topics_at_different_rates_give_one_event_per_sensor_step_and_report_stale_ones(tmp_path):
    msgs = [
        ("/ir0", "sensor_msgs/msg/Range", T0 + k * 2 * 10**7, range_msg(ROS2, T0 + k * 2 * 10**7, float(k)))
        for k in range(200)
    ]  # 50 Hz for 4 s
    cmd_times = [0.0, 0.35, 0.7, 3.0]  # 3 Hz, then silent for 2.3 s
    msgs += [
        ("/cmd_vel", "geometry_msgs/msg/Twist", T0 + round(t * 1e9), twist_msg(ROS2, float(i), 0.0))
        for i, t in enumerate(cmd_times)
    ]
    bag = write_bag(tmp_path / "bag", msgs)
    # By default one event per sensor message (50 Hz); the command stamped at 0.35 s is the 0.34 s
    # step's (within half a period after it).
    steps = load_log(bag)
    assert steps.n_samples == 200 and steps.rate_hz == pytest.approx(50.0)
    assert np.array_equal(steps.x[:, 0], np.arange(200))
    assert np.array_equal(steps.y[:19, 0], [0] * 17 + [1, 1]) and steps.y[34, 0] == 1 and steps.y[35, 0] == 2
    assert len(steps.gaps) == 1 and steps.gaps[0].start_s == pytest.approx(0.7)
    # --rate 10: resampled onto that clock, holding the last value.
    stream = load_log(bag, ImportOptions(rate_hz=10))
    assert stream.rate_hz == pytest.approx(10.0)
    assert np.allclose(stream.time_s[:5], [0.0, 0.1, 0.2, 0.3, 0.4])
    assert np.array_equal(stream.x[:5, 0], [0, 5, 10, 15, 20])  # the 50 Hz topic: the sample at each tick
    assert np.array_equal(stream.y[:9, 0], [0, 0, 0, 0, 1, 1, 1, 2, 2])  # 0.35 s is held from tick 0.4
    assert stream.y[30, 0] == 3
    assert len(stream.gaps) == 1
    assert stream.gaps[0].start_s == pytest.approx(0.7) and stream.gaps[0].end_s == pytest.approx(3.0)
    assert resample(stream).gaps == stream.gaps  # the analysis' resampling keeps them


def test_header_time_uses_the_stamps(tmp_path):
    # Received 0.25 s after they were stamped: with --time header the values sit on their stamps.
    msgs = [
        (
            "/ir0",
            "sensor_msgs/msg/Range",
            T0 + k * 10**8 + 25 * 10**7,
            range_msg(ROS2, T0 + k * 10**8, float(k)),
        )
        for k in range(10)
    ]
    bag = write_bag(tmp_path / "bag", msgs)
    log_time = load_log(bag)
    stamped = load_log(bag, ImportOptions(time_source="header"))
    assert log_time.start_time_ns == T0 + 25 * 10**7
    assert stamped.start_time_ns == T0
    assert np.array_equal(stamped.x[:, 0], np.arange(10.0))


# ------------------------------------------------------------------------------------------------ bad input


def test_bad_inputs_give_one_clear_line(tmp_path, copies):
    _, _, paths = copies
    cases = []
    empty = tmp_path / "empty.bag"
    empty.write_bytes(b"")
    cases.append((empty, ("empty",)))
    data = paths["ros1"].read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: len(data) // 2])
    cases.append((cut, ("cut.bag", "ROS1 bag")))
    mc = tmp_path / "cut.mcap"
    mc.write_bytes(paths["mcap-json"].read_bytes()[:5000])
    cases.append((mc, ("cut.mcap", "truncated")))
    folder = tmp_path / "not_a_bag"
    folder.mkdir()
    (folder / "notes.txt").write_text("hello")
    cases.append((folder, ("not a ROS2 bag", "metadata.yaml", "notes.txt")))
    for path, needles in cases:
        assert_clean_error(run_cli("info", path), *needles)


def test_zero_message_bag_and_missing_topics(tmp_path, copies):
    _, _, paths = copies
    bag = tmp_path / "none.bag"
    with Ros1Writer(bag) as w:
        w.add_connection("/ir0", "sensor_msgs/msg/Range", typestore=ROS1)
    with pytest.raises(LogReadError, match="holds no messages"):
        load_log(bag)
    assert describe_log(bag).duration_s == 0.0
    with pytest.raises(LogReadError, match=r"--sensors '/sonar': no such topic; the log has /cmd_vel, /ir0"):
        load_log(paths["ros2-mcap"], ImportOptions(sensors=("/sonar",)))
    with pytest.raises(LogReadError, match=r"Range has no field 'rnage'.*range"):
        load_log(paths["ros2-mcap"], ImportOptions(sensors=("/ir0:rnage",)))
    with pytest.raises(LogReadError, match=r"frame_id is text"):
        load_log(paths["ros2-mcap"], ImportOptions(sensors=("/ir0:header.frame_id",)))


def test_undecodable_schema_is_named(tmp_path):
    bag = tmp_path / "bag"
    writer = Ros2Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    with writer:
        good = writer.add_connection("/ir0", "sensor_msgs/msg/Range", typestore=ROS2)
        bad = writer.add_connection(
            "/weird", "acme_msgs/msg/Thing", msgdef="int32 x\n---\nint32 y\n", rihs01="RIHS01_0"
        )
        for k in range(3):
            writer.write(
                good, T0 + k, bytes(ROS2.serialize_cdr(range_msg(ROS2, T0, 1.0), "sensor_msgs/msg/Range"))
            )
            writer.write(bad, T0 + k, b"\x00\x01\x00\x00\x01\x00\x00\x00")
    d = describe_log(bag)
    weird = next(t for t in d.topics if t.name == "/weird")
    assert "acme_msgs/msg/Thing" in weird.detail and "service definition" in weird.detail
    assert load_log(bag).sensor_names == ("ir0",)  # one bad schema does not block the others
    result = run_cli("info", bag, "--sensors", "/weird")
    assert_clean_error(result, "/weird", "acme_msgs/msg/Thing")
    assert_clean_error(run_cli("info", REPO / "lab" / "write_ros.py"), "write_ros.py")


def test_nan_and_backwards_header_time_name_topic_and_message(tmp_path):
    msgs = [
        ("/ir0", "sensor_msgs/msg/Range", T0 + k * 10**8, range_msg(ROS2, T0 + k * 10**8, float(k)))
        for k in range(10)
    ]
    msgs[6] = ("/ir0", "sensor_msgs/msg/Range", T0 + 6 * 10**8, range_msg(ROS2, T0 + 6 * 10**8, math.nan))
    bag = write_bag(tmp_path / "nan", msgs)
    assert_clean_error(run_cli("info", bag), "/ir0 message 6", "t=0.600 s", "ir0 is nan")
    msgs = [
        (
            "/ir0",
            "sensor_msgs/msg/Range",
            T0 + k * 10**8,
            range_msg(ROS2, T0 + (k if k != 4 else 1) * 10**8, 1.0),
        )
        for k in range(10)
    ]
    bag = write_bag(tmp_path / "back", msgs, ros1=False)
    assert load_log(bag).n_samples == 10  # log time is fine
    assert_clean_error(
        run_cli("info", bag, "--time", "header"), "/ir0 message 4", "header time goes backwards"
    )


def test_range_infinity_follows_rep_117(tmp_path):
    values = [1.0, math.inf, -math.inf, 4.0]
    msgs = [
        ("/ir0", "sensor_msgs/msg/Range", T0 + k * 10**8, range_msg(ROS1, T0 + k * 10**8, v))
        for k, v in enumerate(values)
    ]
    stream = load_log(write_bag(tmp_path / "inf.bag", msgs, ros1=True))
    assert np.array_equal(stream.x[:, 0], [1.0, 1023.0, 0.0, 4.0])  # +inf: nothing in range; -inf: too close


# ------------------------------------------------------------------------------------------------ fast path


def test_cdr_fast_path_equals_the_generic_decoder():
    rng = np.random.default_rng(3)
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    for store in (ROS2, jazzy):
        for frame in ("", "ir", "a_longer_frame_id", "ü"):
            values = rng.uniform(-5, 1100, 64).astype(np.float32)
            values[[3, 9]] = [np.inf, -np.inf]
            raws = [
                bytes(store.serialize_cdr(range_msg(store, T0 + i, float(v), frame), "sensor_msgs/msg/Range"))
                for i, v in enumerate(values)
            ]
            fast = range_batch(raws)
            assert fast is not None
            generic = []
            for raw in raws:
                m = store.deserialize_cdr(raw, "sensor_msgs/msg/Range")
                r = m.range
                generic.append(m.max_range if r == math.inf else m.min_range if r == -math.inf else r)
            assert np.array_equal(fast[:, 0], np.asarray(generic, dtype=np.float64))
    v, w = rng.normal(size=50), rng.normal(size=50)
    raws = [
        bytes(ROS2.serialize_cdr(twist_msg(ROS2, a, b), "geometry_msgs/msg/Twist"))
        for a, b in zip(v, w, strict=True)
    ]
    assert np.array_equal(twist_batch(raws), np.column_stack([v, w]))
    # Messages that do not fit the layout (mixed lengths, big-endian) go to the generic decoder.
    mixed = [
        bytes(ROS2.serialize_cdr(range_msg(ROS2, T0, 1.0, "a" * n), "sensor_msgs/msg/Range")) for n in (1, 5)
    ]
    assert range_batch(mixed) is None
    big = bytes(ROS2.serialize_cdr(twist_msg(ROS2, 1.0, 2.0), "geometry_msgs/msg/Twist", little_endian=False))
    assert twist_batch([big]) is None


def test_a_custom_type_named_like_range_is_not_misread(tmp_path):
    # Same name and same size as a Humble Range, other field order: the per-batch check catches it.
    sep = "=" * 80 + "\n"
    definition = (
        "std_msgs/Header header\nuint8 radiation_type\nfloat32 range\nfloat32 field_of_view\n"
        f"float32 min_range\nfloat32 max_range\n{sep}"
        f"MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n{sep}"
        "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    )

    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(definition, "sensor_msgs/msg/Range"))
    bag = tmp_path / "bag"
    with Ros2Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/ir0", "sensor_msgs/msg/Range", msgdef=definition, rihs01="RIHS01_x")
        for k in range(5):
            msg = store.types["sensor_msgs/msg/Range"](
                header=header(ROS2, T0 + k * 10**8, "ir"),
                radiation_type=1,
                range=float(k),
                field_of_view=0.5,
                min_range=0.0,
                max_range=1023.0,
            )
            writer.write(conn, T0 + k * 10**8, bytes(store.serialize_cdr(msg, "sensor_msgs/msg/Range")))
    assert np.array_equal(load_log(bag).x[:, 0], np.arange(5.0))


def test_info_cli_on_a_bag(copies, tmp_path):
    _, _, paths = copies
    bag = tmp_path / "copy_ros2_db3"
    shutil.copytree(paths["ros2-db3"], bag)
    result = run_cli("info", bag)
    assert result.returncode == 0, result.stderr
    assert "ros2-bag" in result.stdout and "/cmd_vel" in result.stdout and "ir0..ir7" in result.stdout
    assert sorted(p.name for p in bag.iterdir()) == sorted(p.name for p in paths["ros2-db3"].iterdir())


# ------------------------------------------------------------------------------------------------ recognizers


def test_a_library_trained_on_a_ros_format_segments_like_the_csv_pipeline(tmp_path):
    """Train on the skill demos as CSV and as ROS2 bags; score the L-demonstration in every format."""
    library = pytest.importorskip("brec_inspect.models.library")
    from brec_inspect.analysis import analyse
    from lab.simulator import simulate_skill_demo

    csv_demos, ros_demos = {}, {}
    for skill in ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM"):
        run = simulate_skill_demo(skill, seed=1, n_samples=400)
        run.write_csv(tmp_path / f"{skill}.csv")
        (bag,) = write_ros.write_ros_copies(
            tmp_path, skill, run.time_s, run.ir, run.wheels, formats=("ros2-mcap",)
        )
        csv_demos[skill] = [load_log(tmp_path / f"{skill}.csv")]
        ros_demos[skill] = [load_log(bag)]
    params = library.TrainingParams(epochs=3, seed=0)
    from_csv = library.SkillLibrary.train(csv_demos, params)
    from_ros = library.SkillLibrary.train(ros_demos, params)
    assert np.array_equal(from_csv.scaler.low, from_ros.scaler.low)
    assert np.array_equal(from_csv.scaler.high, from_ros.scaler.high)

    demo = simulate_l_demonstration()
    demo.write_csv(tmp_path / "l.csv")
    reference = analyse(load_log(tmp_path / "l.csv"), from_csv)
    expected = [(s.start_s, s.end_s, s.skill) for s in reference.interpretations[0].segments]
    assert len({skill for *_, skill in expected}) >= 2  # a real segmentation, not one trivial segment
    for path in write_ros.write_ros_copies(tmp_path, "l", demo.time_s, demo.ir, demo.wheels, demo.pose):
        result = analyse(load_log(path), from_ros)
        assert [(s.start_s, s.end_s, s.skill) for s in result.interpretations[0].segments] == expected, (
            path.name
        )
        for method, activity in reference.activity.items():
            assert np.array_equal(result.activity[method], activity), (path.name, method)


def test_aligner_gives_the_same_stream_whatever_the_message_order():
    from brec_inspect.importers.alignment import Aligner, Slot

    rng = np.random.default_rng(0)
    t = T0 + np.sort(rng.integers(0, 5 * 10**9, 300))
    values = rng.normal(size=(300, 2))

    def aligned(order: np.ndarray, batch: int):
        aligner = Aligner("test", [Slot("/a", "x", 0, 2)], {"x": 2, "y": 0}, 10.0, 1.0, origin_ns=T0)
        for i in range(0, len(order), batch):
            chunk = order[i : i + batch]
            aligner.add(0, t[chunk], values[chunk])
        return aligner.finish()

    reference = aligned(np.arange(300), 300)
    shuffled = aligned(rng.permutation(300), 37)
    assert np.array_equal(reference.matrices["x"], shuffled.matrices["x"])
    assert reference.start_time_ns == shuffled.start_time_ns
    # Each tick holds the latest message at or before it.
    ticks = reference.start_time_ns + np.round(reference.time_s * 1e9).astype(np.int64)
    latest = np.searchsorted(t, ticks, side="right") - 1
    assert np.array_equal(reference.matrices["x"], values[latest])
