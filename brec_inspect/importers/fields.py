"""Message types and how a decoded ROS / MCAP message's fields are read: type and topic names, field paths
(`twist.twist.angular.z`, `ranges[3]`), compiled getters, the numeric leaves of a message, its stamp."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from operator import attrgetter
from typing import Any

import numpy as np

_TYPE_RE = re.compile(r"^(?P<pkg>[\w.]+)/(?:msg/)?(?P<name>\w+)$")
_PATH_RE = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*|\[\d+\])*")
_STEP_RE = re.compile(r"([A-Za-z_]\w*)|\[(\d+)\]")

LASER = "sensor_msgs/LaserScan"
RANGE = "sensor_msgs/Range"
IMU = "sensor_msgs/Imu"
JOINTS = "sensor_msgs/JointState"
TWIST = "geometry_msgs/Twist"
TWIST_STAMPED = "geometry_msgs/TwistStamped"
ODOMETRY = "nav_msgs/Odometry"
POSE_STAMPED = "geometry_msgs/PoseStamped"
POSE_COV = "geometry_msgs/PoseWithCovarianceStamped"
ARRAYS = ("std_msgs/Float32MultiArray", "std_msgs/Float64MultiArray")
SCALARS = ("std_msgs/Float32", "std_msgs/Float64")
AUTO_TYPES = (RANGE, LASER, IMU, JOINTS, TWIST, TWIST_STAMPED, ODOMETRY, POSE_STAMPED, *ARRAYS, *SCALARS)
"""Types whose first message the planner looks at (to read names, widths, parameter values)."""
FIRST_MESSAGE_TYPES = (JOINTS, *ARRAYS, *SCALARS)


def natural_key(text: str) -> tuple:
    """Sort key that puts ir2 before ir10."""
    return tuple(int(p) if p.isdigit() else p.lower() for p in re.split(r"(\d+)", text))


def normalize_type(msgtype: str) -> str:
    """'sensor_msgs/msg/Range' and 'sensor_msgs/Range' are the same type: 'sensor_msgs/Range'."""
    m = _TYPE_RE.match(msgtype.strip())
    return f"{m['pkg']}/{m['name']}" if m else msgtype.strip()


def topic_base(topic: str) -> str:
    """The last part of a topic name: '/robot/ir3' → 'ir3' (the channel name of a Range topic)."""
    parts = [p for p in re.split(r"[/.]", topic) if p]
    return parts[-1] if parts else topic


def parse_field_path(text: str) -> tuple[str | int, ...]:
    """'twist.twist.angular.z' → ('twist', 'twist', 'angular', 'z'); 'ranges[3]' → ('ranges', 3)."""
    text = text.strip()
    if not _PATH_RE.fullmatch(text):
        raise ValueError(f"bad field path {text!r} (expected e.g. 'twist.linear.x' or 'ranges[3]')")
    return tuple(int(i) if i else n for n, i in _STEP_RE.findall(text))


def format_field_path(path: Sequence[str | int]) -> str:
    out = ""
    for step in path:
        out += f"[{step}]" if isinstance(step, int) else (f".{step}" if out else step)
    return out


def compile_getter(path: Sequence[str | int]) -> Callable[[Any], Any]:
    """A fast callable msg → value for a field path (attribute access; JSON messages are namespaces too)."""
    if all(isinstance(s, str) for s in path):
        return attrgetter(".".join(path))  # type: ignore[arg-type]
    steps = tuple(path)

    def get(msg: Any) -> Any:
        for step in steps:
            msg = msg[step] if isinstance(step, int) else getattr(msg, step)
        return msg

    return get


def message_fields(msg: Any) -> list[str]:
    """The field names of a decoded message, whatever decoded it (rosbags, mcap_ros1/2, protobuf, JSON)."""
    descriptor = getattr(type(msg), "DESCRIPTOR", None)
    if descriptor is not None and hasattr(descriptor, "fields"):  # protobuf
        return [f.name for f in descriptor.fields]
    fields = getattr(type(msg), "__dataclass_fields__", None)
    if fields is not None:  # rosbags
        return [n for n in fields if not n.startswith("__")]
    slots = getattr(type(msg), "__slots__", None)
    if slots:  # genpy (mcap_ros1), mcap_ros2 dynamic types
        return [s for s in slots if not s.startswith("_")]
    if hasattr(msg, "__dict__"):  # JSON namespaces
        return [k for k in vars(msg) if not k.startswith("__")]
    return []


def is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.number | np.bool_) and not isinstance(value, str)


def is_numeric_sequence(value: Any) -> bool:
    if isinstance(value, str | bytes | bytearray):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 1 and value.dtype.kind in "biuf"
    try:
        n = len(value)
    except TypeError:
        return False
    return n > 0 and all(is_number(v) for v in value)


def numeric_leaves(msg: Any, prefix: tuple = (), depth: int = 0) -> list[tuple[str | int, ...]]:
    """Field paths of every scalar number in a message (not inside `header`), for whole-topic selections."""
    out: list[tuple[str | int, ...]] = []
    if depth > 8:
        return out
    for name in message_fields(msg):
        if not prefix and name == "header":
            continue
        value = getattr(msg, name, None)
        if is_number(value):
            out.append((*prefix, name))
        elif message_fields(value) and not isinstance(value, str | bytes | list | tuple | np.ndarray):
            out.extend(numeric_leaves(value, (*prefix, name), depth + 1))
    return out


def header_stamp_getter(msg: Any) -> Callable[[Any], int] | None:
    """msg → header stamp in ns, for the stamp layout this message uses (ROS2, ROS1 genpy), or None."""
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return None
    for sec, nsec in (("sec", "nanosec"), ("secs", "nsecs"), ("sec", "nsec"), ("seconds", "nanos")):
        if hasattr(stamp, sec) and hasattr(stamp, nsec):
            get = attrgetter(f"header.stamp.{sec}", f"header.stamp.{nsec}")

            def stamp_ns(m: Any, get: Callable = get) -> int:
                s, ns = get(m)
                return int(s) * 1_000_000_000 + int(ns)

            return stamp_ns
    return None
