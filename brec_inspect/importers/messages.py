"""From decoded ROS / MCAP messages to numbers: field paths, and which message types become which channels.

Every topic-based importer (ROS1 bags, ROS2 bags, MCAP) shares this: the readers only decode messages;
this module decides, from the message type and the user's `--sensors` / `--actions`, which topics are
sensors, actions, the robot's pose or a parameter, and how one message becomes one row of numbers.
A row is built per message with cheap attribute access; turning a batch of rows into a matrix (and unit
conversions such as Twist → wheel speeds) is vectorized, so a million messages stay fast.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from brec_inspect.errors import LogReadError
from brec_inspect.importers.base import ImportOptions, TopicMeta
from brec_inspect.importers.extraction import (
    Extraction,
    array_extraction,
    fields_extraction,
    imu_extraction,
    joint_extraction,
    laser_extraction,
    pose_extraction,
    range_extraction,
    twist_extraction,
)
from brec_inspect.importers.fields import (
    ARRAYS,
    AUTO_TYPES,
    IMU,
    JOINTS,
    LASER,
    ODOMETRY,
    POSE_COV,
    POSE_STAMPED,
    RANGE,
    SCALARS,
    TWIST,
    TWIST_STAMPED,
    compile_getter,
    format_field_path,
    is_number,
    is_numeric_sequence,
    message_fields,
    natural_key,
    normalize_type,
    numeric_leaves,
    topic_base,
)
from brec_inspect.importers.selection import parse_selection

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
