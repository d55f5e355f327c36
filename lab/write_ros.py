"""Write ROS1, ROS2 (mcap and sqlite3 storage) and JSON-encoded MCAP copies of a sample log.

Each copy carries what the Khepera CSV carries, in the messages a ROS robot would publish:
- eight `sensor_msgs/Range` topics /ir0 ... /ir7 (in the ROS2 .db3 copy instead: one
  `std_msgs/Float32MultiArray` topic /ir with the eight values, to exercise array topics);
- `geometry_msgs/Twist` on /cmd_vel, the wheel commands as linear.x = (left + right) / 2 and
  angular.z = (right − left) / b;
- `std_msgs/Float64` /wheel_base (one message: b), so the importer turns /cmd_vel back into `left`, `right`;
- `nav_msgs/Odometry` /odom from the simulator's pose (when the log has one), for the viewer.

Units, and why: Range.range holds the Khepera's raw IR count (0..1023, larger = nearer), not metres, and
linear.x is in the Khepera's raw speed unit (8 mm/s), so that the imported channels equal the CSV's
exactly and a skill library trained on the CSVs scores the ROS copies directly. The wheel base is given in
the matching length unit: 53 mm / 8 mm = 6.625, which makes angular.z a true rad/s and makes
Twist → (left, right) exact for the integer wheel commands. /odom is in SI units (m, rad, m/s, rad/s).

Usage (lab/generate_samples.py calls `write_ros_copies` for the demonstrations):
    .venv/bin/python -m lab.write_ros sample_logs/l_demonstration.csv ...
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag1 import Writer as Ros1Writer
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_typestore

from brec_inspect.stream import EventStream
from lab.simulator.robot import SPEED_UNIT_M_S, WHEEL_BASE_M

START_NS = 1_704_067_200_000_000_000
"""2024-01-01T00:00:00Z: the copies' absolute clock (the CSVs have none), fixed: reproducible files."""
WHEEL_BASE_UNITS = WHEEL_BASE_M / SPEED_UNIT_M_S
"""The Khepera's 53 mm wheel base in its raw length unit (8 mm): 6.625."""
IR_MAX = 1023.0
FORMATS = ("ros1", "ros2-mcap", "ros2-db3", "mcap-json")


@dataclass(frozen=True)
class LogArrays:
    """What a copy is written from: time (s from 0), IR (T × 8 raw), wheels (T × 2 raw), pose (T × 3)."""

    time_s: np.ndarray
    ir: np.ndarray
    wheels: np.ndarray
    pose: np.ndarray | None = None

    @classmethod
    def of(cls, time_s, ir=None, wheels=None, pose=None) -> LogArrays:
        """From arrays, or from an EventStream (ir0..ir7, left, right) passed as the first argument."""
        if isinstance(time_s, EventStream):
            stream = time_s
            return cls(stream.time_s - stream.time_s[0], stream.x, stream.y, stream.pose)
        return cls(
            np.asarray(time_s, dtype=np.float64),
            np.asarray(ir),
            np.asarray(wheels),
            None if pose is None else np.asarray(pose),
        )

    def stamps_ns(self, start_ns: int = START_NS) -> np.ndarray:
        return start_ns + np.round(self.time_s * 1e9).astype(np.int64)


# ------------------------------------------------------------------------------------------------ messages


class _Messages:
    """Builds the sample topics' messages as rosbags objects for one typestore (ROS1 or ROS2)."""

    def __init__(self, ros1: bool) -> None:
        self.ros1 = ros1
        self.store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
        self.types = self.store.types

    def _header(self, t_ns: int, frame: str, seq: int):
        stamp = self.types["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
        if self.ros1:
            return self.types["std_msgs/msg/Header"](seq=seq, stamp=stamp, frame_id=frame)
        return self.types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def range(self, t_ns: int, i: int, value: float, seq: int):
        t = self.types["sensor_msgs/msg/Range"]
        return t(
            header=self._header(t_ns, f"ir{i}", seq),
            radiation_type=t.INFRARED,
            field_of_view=0.5,
            min_range=0.0,
            max_range=IR_MAX,
            range=float(value),
        )

    def ir_array(self, values: np.ndarray):
        dim = self.types["std_msgs/msg/MultiArrayDimension"](label="ir", size=len(values), stride=len(values))
        layout = self.types["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0)
        return self.types["std_msgs/msg/Float32MultiArray"](
            layout=layout, data=np.asarray(values, np.float32)
        )

    def _vector(self, x: float = 0.0, y: float = 0.0, z: float = 0.0):
        return self.types["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def twist(self, left: float, right: float, wheel_base: float):
        linear, angular = wheel_command(left, right, wheel_base)
        return self.types["geometry_msgs/msg/Twist"](
            linear=self._vector(linear), angular=self._vector(z=angular)
        )

    def wheel_base(self, value: float):
        return self.types["std_msgs/msg/Float64"](data=float(value))

    def odometry(self, t_ns: int, pose: np.ndarray, left: float, right: float, seq: int):
        ty = self.types
        x, y, heading = (float(v) for v in pose)
        orientation = ty["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(heading / 2), w=math.cos(heading / 2)
        )
        point = ty["geometry_msgs/msg/Point"](x=x, y=y, z=0.0)
        p = ty["geometry_msgs/msg/PoseWithCovariance"](
            pose=ty["geometry_msgs/msg/Pose"](position=point, orientation=orientation),
            covariance=np.zeros(36),
        )
        v = (left + right) / 2 * SPEED_UNIT_M_S
        w = (right - left) * SPEED_UNIT_M_S / WHEEL_BASE_M
        twist = ty["geometry_msgs/msg/Twist"](linear=self._vector(v), angular=self._vector(z=w))
        tw = ty["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36))
        return ty["nav_msgs/msg/Odometry"](
            header=self._header(t_ns, "odom", seq), child_frame_id="base_link", pose=p, twist=tw
        )

    def serialize(self, msg, msgtype: str) -> bytes:
        data = (
            self.store.serialize_ros1(msg, msgtype) if self.ros1 else self.store.serialize_cdr(msg, msgtype)
        )
        return bytes(data)


def wheel_command(left: float, right: float, wheel_base: float) -> tuple[float, float]:
    """(linear.x, angular.z) of a differential drive: the inverse of the importer's v ∓ ω·b/2."""
    return (left + right) / 2, (right - left) / wheel_base


RANGE = "sensor_msgs/msg/Range"
TWIST = "geometry_msgs/msg/Twist"
FLOAT64 = "std_msgs/msg/Float64"
ODOM = "nav_msgs/msg/Odometry"
ARRAY = "std_msgs/msg/Float32MultiArray"


def _topics(log: LogArrays, ir_as_array: bool) -> list[tuple[str, str]]:
    topics = [("/ir", ARRAY)] if ir_as_array else [(f"/ir{i}", RANGE) for i in range(log.ir.shape[1])]
    topics += [("/cmd_vel", TWIST), ("/wheel_base", FLOAT64)]
    if log.pose is not None:
        topics.append(("/odom", ODOM))
    return topics


def _messages(
    m: _Messages,
    log: LogArrays,
    wheel_base: float,
    start_ns: int,
    ir_as_array: bool,
    offsets_ns: Mapping[str, int] | None = None,
) -> Iterator[tuple[str, int, object]]:
    """(topic, time ns, message) in time order; at each sample the sensors, then the command.

    `offsets_ns`: per topic, nanoseconds added to its messages' times (a robot whose topics are published
    a few ms apart); the messages are then sorted by time (stable)."""
    if offsets_ns:
        shifted = [(t, topic, msg) for topic, t, msg in _messages(m, log, wheel_base, start_ns, ir_as_array)]
        shifted = [(t + offsets_ns.get(topic, 0), topic, msg) for t, topic, msg in shifted]
        shifted.sort(key=lambda item: item[0])
        yield from ((topic, t, msg) for t, topic, msg in shifted)
        return
    stamps = log.stamps_ns(start_ns)
    yield "/wheel_base", int(stamps[0]), m.wheel_base(wheel_base)
    for k, t in enumerate(stamps):
        t = int(t)
        if ir_as_array:
            yield "/ir", t, m.ir_array(log.ir[k])
        else:
            for i, value in enumerate(log.ir[k]):
                yield f"/ir{i}", t, m.range(t, i, value, k)
        left, right = (float(v) for v in log.wheels[k])
        yield "/cmd_vel", t, m.twist(left, right, wheel_base)
        if log.pose is not None:
            yield "/odom", t, m.odometry(t, log.pose[k], left, right, k)


# ------------------------------------------------------------------------------------------------ writers


def _replace(target: Path, write) -> Path:
    """Write into a temporary sibling, then move it over `target`: never a half-written sample log."""
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        built = tmp / target.name
        write(built)
        if target.is_dir():
            shutil.rmtree(target)
        elif target.exists():
            target.unlink()
        os.replace(built, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return target


def write_ros1_bag(
    path: str | Path,
    log: LogArrays,
    wheel_base: float = WHEEL_BASE_UNITS,
    start_ns: int = START_NS,
    offsets_ns: Mapping[str, int] | None = None,
) -> Path:
    """A ROS1 bag (format 2.0, bz2 chunks)."""
    m = _Messages(ros1=True)

    def write(target: Path) -> None:
        writer = Ros1Writer(target)
        writer.set_compression(Ros1Writer.CompressionFormat.BZ2)
        with writer:
            conns = {
                topic: writer.add_connection(
                    topic,
                    msgtype,
                    typestore=m.store,
                    callerid="/khepera",
                    latching=1 if topic == "/wheel_base" else None,
                )
                for topic, msgtype in _topics(log, ir_as_array=False)
            }
            types = dict(_topics(log, ir_as_array=False))
            for topic, t, msg in _messages(m, log, wheel_base, start_ns, False, offsets_ns):
                writer.write(conns[topic], t, m.serialize(msg, types[topic]))

    return _replace(Path(path), write)


def write_ros2_bag(
    path: str | Path,
    log: LogArrays,
    storage: str = "mcap",
    ir_as_array: bool = False,
    wheel_base: float = WHEEL_BASE_UNITS,
    start_ns: int = START_NS,
    offsets_ns: Mapping[str, int] | None = None,
) -> Path:
    """A ROS2 bag folder: mcap storage (zstd chunks) or sqlite3 (.db3)."""
    m = _Messages(ros1=False)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3

    def write(target: Path) -> None:
        writer = Ros2Writer(target, version=9, storage_plugin=plugin)
        if plugin == StoragePlugin.MCAP:
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        with writer:
            types = dict(_topics(log, ir_as_array))
            conns = {
                topic: writer.add_connection(topic, msgtype, typestore=m.store)
                for topic, msgtype in types.items()
            }
            for topic, t, msg in _messages(m, log, wheel_base, start_ns, ir_as_array, offsets_ns):
                writer.write(conns[topic], t, m.serialize(msg, types[topic]))

    return _replace(Path(path), write)


JSON_SCHEMAS = {
    RANGE: {
        "type": "object",
        "properties": {
            "header": {"type": "object"},
            "radiation_type": {"type": "integer"},
            "field_of_view": {"type": "number"},
            "min_range": {"type": "number"},
            "max_range": {"type": "number"},
            "range": {"type": "number"},
        },
    },
    TWIST: {"type": "object", "properties": {"linear": {"type": "object"}, "angular": {"type": "object"}}},
    FLOAT64: {"type": "object", "properties": {"data": {"type": "number"}}},
    ODOM: {
        "type": "object",
        "properties": {
            "header": {"type": "object"},
            "child_frame_id": {"type": "string"},
            "pose": {"type": "object"},
            "twist": {"type": "object"},
        },
    },
}


def _as_json(value):
    """A rosbags message as plain JSON values, with the ROS field names."""
    if hasattr(value, "__dataclass_fields__"):
        return {k: _as_json(getattr(value, k)) for k in value.__dataclass_fields__ if not k.startswith("__")}
    if isinstance(value, np.ndarray):
        return [_as_json(v) for v in value.tolist()]
    if isinstance(value, list | tuple):
        return [_as_json(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_json_mcap(
    path: str | Path,
    log: LogArrays,
    wheel_base: float = WHEEL_BASE_UNITS,
    start_ns: int = START_NS,
    offsets_ns: Mapping[str, int] | None = None,
) -> Path:
    """A plain MCAP file (no profile) with JSON messages and jsonschema schemas named after the ROS types."""
    m = _Messages(ros1=False)

    def write(target: Path) -> None:
        with target.open("wb") as f:
            writer = McapWriter(f, compression=CompressionType.ZSTD)
            writer.start(profile="", library="brec-inspect sample_logs/write_ros.py")
            channels = {}
            for topic, msgtype in _topics(log, ir_as_array=False):
                schema = writer.register_schema(
                    msgtype, "jsonschema", json.dumps(JSON_SCHEMAS[msgtype]).encode()
                )
                channels[topic] = writer.register_channel(topic, "json", schema)
            messages = _messages(m, log, wheel_base, start_ns, False, offsets_ns)
            for seq, (topic, t, msg) in enumerate(messages):
                data = json.dumps(_as_json(msg), separators=(",", ":")).encode()
                writer.add_message(channels[topic], log_time=t, data=data, publish_time=t, sequence=seq)
            writer.finish()

    return _replace(Path(path), write)


def write_ros_copies(
    out_dir: str | Path,
    name: str,
    time_s,
    ir=None,
    wheels=None,
    pose=None,
    formats: Sequence[str] = FORMATS,
    offsets_ns: Mapping[str, int] | None = None,
) -> list[Path]:
    """The ROS copies of one log: NAME.bag, NAME_ros2_mcap/, NAME_ros2_db3/ (IR as Float32MultiArray,
    no /odom),
    NAME.mcap (JSON).

    `time_s` may be an EventStream (ir0..ir7, left, right, optional pose) instead of the arrays.
    `offsets_ns` shifts each named topic's messages (see `_messages`); jittered stamps come from `time_s`.
    """
    log = LogArrays.of(time_s, ir, wheels, pose)
    out = Path(out_dir)
    written = []
    for fmt in formats:
        if fmt == "ros1":
            written.append(write_ros1_bag(out / f"{name}.bag", log, offsets_ns=offsets_ns))
        elif fmt == "ros2-mcap":
            written.append(
                write_ros2_bag(out / f"{name}_ros2_mcap", log, storage="mcap", offsets_ns=offsets_ns)
            )
        elif fmt == "ros2-db3":
            # sqlite3 storage is not compressed: without /odom (its covariances dominate) it stays small.
            bare = LogArrays(log.time_s, log.ir, log.wheels, None)
            written.append(
                write_ros2_bag(
                    out / f"{name}_ros2_db3", bare, storage="sqlite3", ir_as_array=True, offsets_ns=offsets_ns
                )
            )
        elif fmt == "mcap-json":
            written.append(write_json_mcap(out / f"{name}.mcap", log, offsets_ns=offsets_ns))
        else:
            raise ValueError(f"unknown format {fmt!r}; choose from {', '.join(FORMATS)}")
    return written


def main(argv: Sequence[str]) -> None:
    """Write the ROS copies of sample CSVs into sample_logs/ros/."""
    from brec_inspect.importers import load_log

    for csv_path in map(Path, argv):
        stream = load_log(csv_path)
        for p in write_ros_copies(csv_path.parent / "ros", csv_path.stem, stream):
            print(p)


if __name__ == "__main__":
    main(sys.argv[1:])
