"""How one topic's messages become columns of numbers: an `Extraction` per message type (Range, Twist,
LaserScan, Imu, JointState, arrays, poses), built per message with cheap attribute access and turned into a
matrix per batch, vectorized (unit conversions such as Twist → wheel speeds included)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from operator import attrgetter
from typing import Any

import numpy as np

from brec_inspect.importers.fields import RANGE, TWIST, compile_getter, format_field_path, topic_base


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
