"""From decoded ROS / MCAP messages to numbers: field paths, and which message types become which channels.

Every topic-based importer (ROS1 bags, ROS2 bags, MCAP) shares this: the readers only decode messages;
this module decides, from the message type and the user's `--sensors` / `--actions`, which topics are
sensors, actions, the robot's pose or a parameter, and how one message becomes one row of numbers.
A row is built per message with cheap attribute access; turning a batch of rows into a matrix (and unit
conversions such as Twist → wheel speeds) is vectorized, so a million messages stay fast.
"""

from __future__ import annotations

import fnmatch
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from operator import attrgetter
from typing import Any

import numpy as np

from brec_inspect.errors import LogReadError
from brec_inspect.importers.base import ImportOptions

SENSOR = "sensor"
ACTION = "action"
POSE = "pose"
PARAMETER = "parameter"

SENSOR_WORDS = ("ir", "prox", "range", "sonar", "sensor", "scan", "dist", "laser", "bump", "light", "ground")
"""Topic-name words that make a numeric array topic (Float32MultiArray, Float64) a sensor."""
ACTION_WORDS = ("cmd", "command", "wheel", "motor", "speed", "vel", "action", "drive", "actuat", "teleop")
"""Topic-name words that make a numeric array topic an action."""
WHEEL_BASE_TOPICS = ("wheel_base", "wheel_separation")
"""A std_msgs/Float32|Float64 topic with one of these last names gives the wheel base (--wheel-base wins)."""
MAX_WIDTH = 4096
"""A selected array field wider than this is refused (one channel per element would be useless)."""

_TYPE_RE = re.compile(r"^(?P<pkg>[\w.]+)/(?:msg/)?(?P<name>\w+)$")
_PATH_RE = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*|\[\d+\])*")
_STEP_RE = re.compile(r"([A-Za-z_]\w*)|\[(\d+)\]")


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


def _words(topic: str) -> list[str]:
    return [w for w in re.split(r"[^a-z]+", topic.lower()) if w]


def _has_word(topic: str, words: Sequence[str]) -> bool:
    return any(w.startswith(word) for w in _words(topic) for word in words)


def is_command_topic(topic: str) -> bool:
    """`cmd_vel`-like: a Twist published as a command (`/cmd_vel`, `/turtle1/cmd_vel`, `/commands/velocity`),
    as opposed to a measured velocity (`/velocity` from an IMU)."""
    return _has_word(topic, ("cmd", "command", "teleop"))


def role_from_name(topic: str) -> str:
    """Sensor or action for a numeric array topic, from words in its name ('' when it says neither)."""
    if _has_word(topic, ACTION_WORDS):
        return ACTION
    if _has_word(topic, SENSOR_WORDS):
        return SENSOR
    return ""


@dataclass(frozen=True)
class TopicMeta:
    """One topic of a log as its reader sees it, before any message is decoded."""

    name: str
    msgtype: str
    count: int | None
    encoding: str = ""
    error: str | None = None
    """Why its messages cannot be decoded (schema, encoding), or None."""


# --------------------------------------------------------------------------------------------- field paths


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


# --------------------------------------------------------------------------------------------- extraction


@dataclass
class Extraction:
    """How one topic's messages become columns: `row(msg)` per message (cheap), `to_matrix(rows)` per batch.

    `to_matrix` returns an (n, len(names)) float64 matrix; it may raise ValueError with a message that
    names the row (the message index within the batch) as `row N: ...`.
    """

    names: tuple[str, ...]
    fields: tuple[str, ...]
    row: Callable[[Any], Any]
    to_matrix: Callable[[list], np.ndarray]
    fast: str | None = None
    """The type whose cdr_fast batch decoder gives exactly the rows `row` gives (None: no fast path)."""
    origins: tuple[str, ...] | None = None
    """Per channel, the field(s) it comes from, when that is not simply `fields` one to one."""

    def origin(self, j: int) -> str:
        if self.origins is not None:
            return self.origins[j]
        return self.fields[j] if len(self.fields) == len(self.names) else ", ".join(self.fields)


def _scalar_matrix(rows: list) -> np.ndarray:
    return np.asarray(rows, dtype=np.float64).reshape(-1, 1)


def _tuple_matrix(rows: list) -> np.ndarray:
    return np.asarray(rows, dtype=np.float64).reshape(len(rows), -1)


def _vector_matrix(width: int) -> Callable[[list], np.ndarray]:
    def to_matrix(rows: list) -> np.ndarray:
        for i, r in enumerate(rows):
            if len(r) != width:
                raise ValueError(f"row {i}: {len(r)} values, the first message had {width}")
        return np.asarray(rows, dtype=np.float64).reshape(len(rows), width)

    return to_matrix


def _range_value(msg: Any) -> float:
    """Range.range, with REP 117's ±inf (nothing in range / too close) mapped to max_range / min_range."""
    r = msg.range
    if -math.inf < r < math.inf:
        return r
    if r == math.inf:
        return msg.max_range
    if r == -math.inf:
        return msg.min_range
    return r  # NaN: refused later, with the message index


def range_extraction(topic: str) -> Extraction:
    return Extraction((topic_base(topic),), ("range",), _range_value, _scalar_matrix, fast=RANGE)


def fields_extraction(
    names: Sequence[str], paths: Sequence[Sequence[str | int]], widths: Sequence[int]
) -> Extraction:
    """Several numeric fields (scalars or fixed-length arrays) of one message type."""
    getters = [compile_getter(p) for p in paths]
    labels = tuple(format_field_path(p) for p in paths)
    if len(paths) == 1 and widths[0] == 1:
        return Extraction(tuple(names), labels, getters[0], _scalar_matrix)
    if all(w == 1 for w in widths) and all(all(isinstance(s, str) for s in p) for p in paths):
        return Extraction(tuple(names), labels, attrgetter(*(".".join(p) for p in paths)), _tuple_matrix)  # type: ignore[arg-type]

    def row(msg: Any) -> tuple:
        return tuple(g(msg) for g in getters)

    def to_matrix(rows: list) -> np.ndarray:
        blocks = []
        for j, w in enumerate(widths):
            column = [r[j] for r in rows]
            blocks.append(_scalar_matrix(column) if w == 1 else _vector_matrix(w)(column))
        return np.hstack(blocks)

    return Extraction(tuple(names), labels, row, to_matrix)


def twist_extraction(topic: str, stamped: bool, wheel_base: float | None, names: Sequence[str]) -> Extraction:
    """Twist → (left, right) wheel speeds v ∓ ω·b/2 with a wheel base b, else (linear.x, angular.z)."""
    prefix = "twist." if stamped else ""
    get = attrgetter(f"{prefix}linear.x", f"{prefix}angular.z")
    fields = (f"{prefix}linear.x", f"{prefix}angular.z")
    fast = None if stamped else TWIST
    if wheel_base is None:
        return Extraction(tuple(names), fields, get, _tuple_matrix, fast=fast)
    b = float(wheel_base)

    def to_wheels(rows: list) -> np.ndarray:
        va = np.asarray(rows, dtype=np.float64).reshape(len(rows), 2)
        v, w = va[:, 0], va[:, 1]
        return np.column_stack([v - w * b / 2, v + w * b / 2])

    origins = (f"{fields[0]} - {fields[1]} * {b:g}/2", f"{fields[0]} + {fields[1]} * {b:g}/2")
    return Extraction(tuple(names), fields, get, to_wheels, fast=fast, origins=origins)


def _yaw_matrix(rows: list) -> np.ndarray:
    a = np.asarray(rows, dtype=np.float64).reshape(len(rows), 6)
    qx, qy, qz, qw = a[:, 2], a[:, 3], a[:, 4], a[:, 5]
    yaw = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return np.column_stack([a[:, 0], a[:, 1], yaw])


def pose_extraction(prefix: str) -> Extraction:
    """Odometry (prefix 'pose.pose') / PoseStamped ('pose') → x, y, heading (yaw of the quaternion)."""
    names = ("position.x", "position.y", "orientation.x", "orientation.y", "orientation.z", "orientation.w")
    get = attrgetter(*(f"{prefix}.{n}" for n in names))
    return Extraction(
        ("x", "y", "heading"), (f"{prefix}.position", f"{prefix}.orientation"), get, _yaw_matrix
    )


IMU_FIELDS = tuple(f"{g}.{a}" for g in ("angular_velocity", "linear_acceleration") for a in "xyz")


def imu_extraction(topic: str) -> Extraction:
    base = topic_base(topic)
    return fields_extraction(
        [f"{base}.{f}" for f in IMU_FIELDS], [tuple(f.split(".")) for f in IMU_FIELDS], [1] * len(IMU_FIELDS)
    )


def laser_extraction(topic: str, sectors: int) -> Extraction:
    """LaserScan → K sectors of equal beam count, each the minimum valid range in it.

    Beams outside [range_min, range_max] or not finite (no return) count as range_max, so an empty sector
    reads 'nothing near'. Sector 0 starts at angle_min (the right side for a ROS counter-clockwise scan).
    """
    base = topic_base(topic)
    k = int(sectors)

    def row(msg: Any) -> np.ndarray:
        r = np.asarray(msg.ranges, dtype=np.float64)
        hi = float(msg.range_max)
        if r.size < k:
            raise ValueError(f"{r.size} beams, fewer than {k} sectors")
        r = np.where(np.isfinite(r) & (r >= msg.range_min) & (r <= hi), r, hi)
        bounds = (np.arange(k) * r.size) // k
        return np.minimum.reduceat(r, bounds)

    return Extraction(tuple(f"{base}.sector{j}" for j in range(k)), ("ranges",), row, _vector_matrix(k))


def joint_extraction(topic: str, joints: Sequence[str], all_names: Sequence[str]) -> Extraction:
    """JointState → the velocities of `joints`, found by name in each message (publishers may reorder)."""
    wanted = tuple(joints)
    reference = list(all_names)
    index = [reference.index(j) for j in wanted]

    def row(msg: Any) -> list:
        names = msg.name
        velocity = msg.velocity
        if list(names) == reference:
            return [velocity[i] for i in index]
        where = {n: i for i, n in enumerate(names)}
        missing = [j for j in wanted if j not in where]
        if missing:
            raise ValueError(f"joint(s) {missing} missing")
        return [velocity[where[j]] for j in wanted]

    return Extraction(
        tuple(wanted), tuple(f"velocity[{j}]" for j in wanted), row, _vector_matrix(len(wanted))
    )


def array_extraction(topic: str, width: int, path: tuple[str | int, ...] = ("data",)) -> Extraction:
    """std_msgs/*MultiArray → one channel per element: '/ir' with 8 values → ir0..ir7."""
    base = topic_base(topic)
    label = format_field_path(path)
    return Extraction(
        tuple(f"{base}{i}" for i in range(width)),
        (label,),
        compile_getter(path),
        _vector_matrix(width),
        origins=tuple(f"{label}[{i}]" for i in range(width)),
    )


# --------------------------------------------------------------------------------------------- the plan


@dataclass
class TopicPlan:
    """What one topic becomes in the event stream."""

    topic: str
    msgtype: str
    role: str
    extraction: Extraction
    detail: str


@dataclass
class Plan:
    """The mapping of a log's topics onto sensors, actions, the pose and parameters (what `info` shows)."""

    sensors: list[TopicPlan] = field(default_factory=list)
    actions: list[TopicPlan] = field(default_factory=list)
    pose: TopicPlan | None = None
    parameters: dict[str, str] = field(default_factory=dict)  # topic -> detail
    unused: dict[str, str] = field(default_factory=dict)  # topic -> why (or "")
    notes: list[str] = field(default_factory=list)

    @property
    def streamed(self) -> list[TopicPlan]:
        return [*self.sensors, *self.actions, *([self.pose] if self.pose else [])]

    def role_of(self, topic: str) -> tuple[str, str]:
        for p in self.streamed:
            if p.topic == topic:
                return p.role, p.detail
        if topic in self.parameters:
            return PARAMETER, self.parameters[topic]
        return "", self.unused.get(topic, "")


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


@dataclass(frozen=True)
class Selection:
    """One item of --sensors / --actions: a topic (or glob) and optionally a field path."""

    text: str
    topics: tuple[str, ...]
    field: tuple[str | int, ...] | None


def parse_selection(
    where: str, option: str, items: Sequence[str], topics: Sequence[TopicMeta]
) -> list[Selection]:
    """Resolve `--sensors` / `--actions` items against the log's topics (exact, then glob; natural order)."""
    names = [t.name for t in topics]
    by_stripped: dict[str, str] = {}
    for n in names:
        by_stripped.setdefault(n.strip("/"), n)
    out = []
    for item in items:
        topic_part, field_part = item, None
        if item.strip("/") not in by_stripped and ":" in item:
            topic_part, _, field_part = item.rpartition(":")
        pattern = topic_part.strip().strip("/")
        if pattern in by_stripped:
            matched = [by_stripped[pattern]]
        else:
            matched = sorted(
                (n for n in names if fnmatch.fnmatchcase(n.strip("/"), pattern)), key=natural_key
            )
        if not matched:
            shown = ", ".join(sorted(names, key=natural_key)[:12]) + (", ..." if len(names) > 12 else "")
            raise LogReadError(
                f"{where}: {option} {item!r}: no such topic; the log has {shown or 'no topics'}"
            )
        path = None
        if field_part is not None:
            try:
                path = parse_field_path(field_part)
            except ValueError as err:
                raise LogReadError(f"{where}: {option} {item!r}: {err}") from None
        out.append(Selection(item, tuple(matched), path))
    return out


def candidate_topics(where: str, topics: Sequence[TopicMeta], options: ImportOptions) -> set[str]:
    """The topics whose first message the planner needs: selected ones and auto-detectable ones."""
    wanted: set[str] = set()
    for option, items in (("--sensors", options.sensors), ("--actions", options.actions)):
        if items:
            for sel in parse_selection(where, option, items, topics):
                wanted.update(sel.topics)
    for t in topics:
        kind = normalize_type(t.msgtype)
        if kind in FIRST_MESSAGE_TYPES or (
            kind in AUTO_TYPES and (options.sensors is None or options.actions is None)
        ):
            wanted.add(t.name)
    return wanted


def _first(
    where: str, meta: TopicMeta, first: Mapping[str, Any], errors: Mapping[str, str], option: str
) -> Any:
    if meta.error or meta.name in errors:
        raise LogReadError(f"{where}: {option} {meta.name}: {meta.error or errors[meta.name]}")
    if meta.name not in first:
        raise LogReadError(f"{where}: {option} {meta.name}: the topic has no messages")
    return first[meta.name]


def _field_extraction(
    where: str,
    meta: TopicMeta,
    msg: Any,
    paths: Sequence[tuple[str | int, ...]],
    option: str,
) -> Extraction:
    base = topic_base(meta.name)
    names, widths = [], []
    for path in paths:
        label = format_field_path(path)
        try:
            value = compile_getter(path)(msg)
        except (AttributeError, IndexError, KeyError, TypeError):
            fields = ", ".join(message_fields(msg)) or "none"
            raise LogReadError(
                f"{where}: {option} {meta.name}:{label}: {meta.msgtype} has no field {label!r} "
                f"(its fields: {fields})"
            ) from None
        if is_number(value):
            names.append(f"{base}.{label}")
            widths.append(1)
        elif is_numeric_sequence(value):
            n = len(value)
            if n > MAX_WIDTH:
                raise LogReadError(
                    f"{where}: {option} {meta.name}:{label} has {n} values; pick elements ({label}[0])"
                )
            names.extend(f"{base}.{label}[{i}]" for i in range(n))
            widths.append(n)
        else:
            what = "text" if isinstance(value, str | bytes) else "not a number"
            sub = message_fields(value)
            hint = f"; name one of its fields: {', '.join(sub)}" if sub else ""
            raise LogReadError(
                f"{where}: {option} {meta.name}:{label} is {what} ({type(value).__name__}){hint}"
            )
    return fields_extraction(names, paths, widths)


def _auto_extraction(
    meta: TopicMeta,
    first: Mapping[str, Any],
    options: ImportOptions,
    wheel_base: float | None,
    single_command: bool,
    explicit: bool = False,
) -> tuple[str, Extraction, str] | None:
    """(role, extraction, detail) for a topic whose type brec-inspect knows, or None.

    `explicit`: the user named the topic, so a Twist counts as a command whatever the topic is called.
    """
    kind = normalize_type(meta.msgtype)
    base = topic_base(meta.name)
    if kind == RANGE:
        return SENSOR, range_extraction(meta.name), f"range → {base}"
    if kind == LASER:
        k = options.laser_sectors
        return (
            SENSOR,
            laser_extraction(meta.name, k),
            f"ranges → {k} sectors {base}.sector0..{k - 1} (min per sector)",
        )
    if kind == IMU:
        return SENSOR, imu_extraction(meta.name), "angular_velocity, linear_acceleration (x, y, z)"
    if kind in (TWIST, TWIST_STAMPED):
        if not explicit and not is_command_topic(meta.name):
            return None
        stamped = kind == TWIST_STAMPED
        if wheel_base is not None:
            names = (
                ["left", "right"]
                if single_command
                else [f"{meta.name.strip('/')}.{n}" for n in ("left", "right")]
            )
            detail = f"linear.x, angular.z → {', '.join(names)} (wheel base {wheel_base:g})"
        else:
            names = (
                ["linear", "angular"]
                if single_command
                else [f"{meta.name.strip('/')}.{n}" for n in ("linear", "angular")]
            )
            detail = f"linear.x, angular.z → {', '.join(names)} (--wheel-base gives left/right)"
        return ACTION, twist_extraction(meta.name, stamped, wheel_base, names), detail
    if kind == JOINTS and meta.name in first:
        msg = first[meta.name]
        names = list(msg.name)
        if len(msg.velocity) != len(names) or not names:
            return None
        wheels = [n for n in names if "wheel" in n.lower()]
        joints = sorted(wheels or names, key=natural_key)  # publishers differ in order; left before right
        return ACTION, joint_extraction(meta.name, joints, names), f"velocity of {', '.join(joints)}"
    if kind in ARRAYS and meta.name in first:
        role = role_from_name(meta.name)
        width = len(first[meta.name].data)
        if not role or not 0 < width <= MAX_WIDTH:
            return None
        return role, array_extraction(meta.name, width), f"data[0..{width - 1}] → {base}0..{base}{width - 1}"
    if kind in SCALARS and meta.name in first and base not in WHEEL_BASE_TOPICS:
        role = role_from_name(meta.name)
        if not role:
            return None
        return role, fields_extraction([base], [("data",)], [1]), f"data → {base}"
    return None


def make_plan(
    where: str,
    topics: Sequence[TopicMeta],
    first: Mapping[str, Any],
    errors: Mapping[str, str],
    options: ImportOptions,
) -> Plan:
    """Map the log's topics onto the event stream: explicit selections first, then auto-detection by type.

    Raises:
        LogReadError: a selected topic is missing, undecodable or has no such numeric field.
    """
    plan = Plan()
    by_name = {t.name: t for t in topics}
    ordered = sorted(topics, key=lambda t: natural_key(t.name))

    wheel_base = options.wheel_base_m
    for t in ordered:
        if (
            normalize_type(t.msgtype) in SCALARS
            and topic_base(t.name) in WHEEL_BASE_TOPICS
            and t.name in first
        ):
            value = float(first[t.name].data)
            if not (math.isfinite(value) and value > 0):
                plan.parameters[t.name] = f"wheel base {value:g}: not a positive number, ignored"
            elif wheel_base is None:
                wheel_base = value
                plan.parameters[t.name] = (
                    f"wheel base {value:g}: Twist commands become left/right wheel speeds"
                )
            else:
                plan.parameters[t.name] = f"wheel base {value:g} (not used: --wheel-base {wheel_base:g})"

    taken: set[str] = set()
    for role, items, option in (
        (SENSOR, options.sensors, "--sensors"),
        (ACTION, options.actions, "--actions"),
    ):
        if not items:
            continue
        target = plan.sensors if role == SENSOR else plan.actions
        # Fields of the same topic are read together, so each message is decoded once.
        grouped: dict[str, list[tuple[str | int, ...] | None]] = {}
        for sel in parse_selection(where, option, items, topics):
            for name in sel.topics:
                grouped.setdefault(name, []).append(sel.field)
        for name, fields in grouped.items():
            if name in taken:
                raise LogReadError(f"{where}: {name} is selected twice (in --sensors and --actions?)")
            meta = by_name[name]
            msg = _first(where, meta, first, errors, option)
            paths = [f for f in fields if f is not None]
            if None in fields:  # the whole topic
                auto = _auto_extraction(meta, first, options, wheel_base, single_command=True, explicit=True)
                if auto is not None and not paths:
                    target.append(TopicPlan(name, meta.msgtype, role, auto[1], auto[2]))
                    taken.add(name)
                    continue
                leaves = numeric_leaves(msg)
                if is_numeric_sequence(getattr(msg, "data", None)):
                    leaves = [("data",)]
                if not leaves:
                    fields_text = ", ".join(message_fields(msg)) or "none"
                    raise LogReadError(
                        f"{where}: {option} {name}: {meta.msgtype} has no numeric fields "
                        f"(its fields: {fields_text})"
                    )
                paths = [*leaves, *(p for p in paths if p not in leaves)]
            extraction = _field_extraction(where, meta, msg, paths, option)
            detail = ", ".join(format_field_path(p) for p in paths)
            target.append(TopicPlan(name, meta.msgtype, role, extraction, detail))
            taken.add(name)

    auto_roles = [r for r, given in ((SENSOR, options.sensors), (ACTION, options.actions)) if given is None]
    commands = [
        t
        for t in ordered
        if normalize_type(t.msgtype) in (TWIST, TWIST_STAMPED)
        and is_command_topic(t.name)
        and not t.error
        and t.name not in taken
    ]
    for t in ordered:
        if t.name in taken or t.name in plan.parameters:
            continue
        if t.error or t.name in errors:
            plan.unused[t.name] = f"cannot decode: {t.error or errors[t.name]}"
            continue
        if t.count == 0 or (t.count is None and t.name not in first):
            plan.unused[t.name] = "no messages"
            continue
        kind = normalize_type(t.msgtype)
        if kind in (ODOMETRY, POSE_STAMPED, POSE_COV):
            if plan.pose is None:
                prefix = "pose" if kind == POSE_STAMPED else "pose.pose"
                plan.pose = TopicPlan(
                    t.name,
                    t.msgtype,
                    POSE,
                    pose_extraction(prefix),
                    "x, y, heading: the robot's path for the viewer (not scored)",
                )
            else:
                plan.unused[t.name] = f"another pose topic ({plan.pose.topic}) is used"
            continue
        auto = _auto_extraction(t, first, options, wheel_base, single_command=len(commands) <= 1)
        if auto is None:
            if kind in (TWIST, TWIST_STAMPED):
                plan.unused[t.name] = "not a cmd_vel-like topic: select it with --actions or --sensors"
            elif kind not in AUTO_TYPES:
                plan.unused[t.name] = ""
            continue
        role, extraction, detail = auto
        if role not in auto_roles:
            plan.unused[t.name] = f"would be a {role}; not used because {'--' + role + 's'} is given"
            continue
        (plan.sensors if role == SENSOR else plan.actions).append(
            TopicPlan(t.name, t.msgtype, role, extraction, detail)
        )
    _make_unique(where, plan)
    return plan


def _make_unique(where: str, plan: Plan) -> None:
    """Channel names must be unique: a clash gets the topic name in front ('turtle1/cmd_vel.linear')."""
    plans = [*plan.sensors, *plan.actions]
    counts: dict[str, int] = {}
    for p in plans:
        for n in p.extraction.names:
            counts[n] = counts.get(n, 0) + 1
    for p in plans:
        if any(counts[n] > 1 for n in p.extraction.names):
            prefix = p.topic.strip("/")
            p.extraction.names = tuple(
                n if n.startswith(prefix) else f"{prefix}.{n}" for n in p.extraction.names
            )
    seen: set[str] = set()
    for p in plans:
        for n in p.extraction.names:
            if n in seen:
                raise LogReadError(f"{where}: two channels would both be called {n!r}; select fewer fields")
            seen.add(n)
