"""A simulated run as a ROS driver would publish it: ranges in metres and a body twist, not IR counts and
wheel commands.

A ROS `sensor_msgs/Range` driver turns a raw IR count into a distance by inverting the sensor's *nominal*
response (it does not know this robot's gains, ambient light or response curve) and clips it to its
`max_range`; `geometry_msgs/Twist` holds the forward speed and turning rate, not the two wheel commands.
Both are monotone or linear changes of unit, so a skill library trained and used in them should find the
same skills as one in counts; `bench.accuracy --ros-units` measures whether it does.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from brec_inspect.stream import EventStream
from lab.simulator.domain import NOMINAL_AMBIENT, SensorModel

MAX_RANGE_M = 0.06
"""What the driver reports when nothing echoes (and clips every larger distance to)."""

WHEEL_UNIT_M_S = 0.008
"""One Khepera wheel-command unit in m/s."""

WHEEL_BASE_M = 0.053

ACTION_NAMES = ("linear_x", "angular_z")

NOMINAL = SensorModel()
"""The response a driver inverts: the nominal Khepera's, whatever robot recorded the log."""


def ranges_m(counts: np.ndarray, model: SensorModel = NOMINAL) -> np.ndarray:
    """Distances (m) from raw IR counts (T × 8) by the nominal response's inverse, ambient removed,
    clipped to [0, MAX_RANGE_M]."""
    echo = (counts - np.asarray(NOMINAL_AMBIENT)) / (1023.0 * model.gain)
    with np.errstate(divide="ignore", invalid="ignore"):
        distance = model.d0_m * (-np.log(np.clip(echo, 1e-12, 1.0))) ** (1.0 / model.shape)
    return np.clip(np.where(echo > 0, distance, MAX_RANGE_M), 0.0, MAX_RANGE_M)


def body_twist(wheels: np.ndarray) -> np.ndarray:
    """(forward m/s, turning rad/s) from wheel commands (T × 2: left, right)."""
    left, right = wheels[:, 0], wheels[:, 1]
    linear = (left + right) / 2.0 * WHEEL_UNIT_M_S
    angular = (right - left) * WHEEL_UNIT_M_S / WHEEL_BASE_M
    return np.column_stack([linear, angular])


RANGE_NOISE = (0.01, 0.05)
"""The relative error of a range in metres (its standard deviation as a share of the distance) that
`with_range_noise` draws from: the order IR and time-of-flight rangers are specified to (a few per cent
of the distance). The counts' own noise reaches the metres through the driver's inversion as well."""


def with_range_noise(stream: EventStream, rng: np.random.Generator) -> EventStream:
    """The stream's ranges (in metres, `in_ros_units`) with a ranger's own noise: Gaussian, its standard
    deviation a share of the distance drawn once for the stream from `RANGE_NOISE`, clipped to
    [0, MAX_RANGE_M] as the driver clips. A reading at the maximum (nothing in sight) spreads below it
    too, as a ranger's readings do at the far end of its range."""
    share = rng.uniform(*RANGE_NOISE)
    noisy = stream.x + rng.normal(0.0, 1.0, stream.x.shape) * share * stream.x
    return dataclasses.replace(stream, x=np.clip(noisy, 0.0, MAX_RANGE_M))


def in_ros_units(stream: EventStream) -> EventStream:
    """The simulated stream (IR counts, wheel commands) in ROS units: ranges and a twist."""
    channels = {n: n for n in (*stream.sensor_names, *ACTION_NAMES)}
    return dataclasses.replace(
        stream, x=ranges_m(stream.x), y=body_twist(stream.y), action_names=ACTION_NAMES,
        source=dataclasses.replace(stream.source, channels=channels),
    )  # fmt: skip
