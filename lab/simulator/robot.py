"""The Khepera body: a 55 mm disc on two wheels, with motors that lag the command and wheels that slip."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lab.simulator.geometry import Arena, push_out

RADIUS_M = 0.0275
"""Half the Khepera's 55 mm diameter."""

WHEEL_BASE_M = 0.053
"""Distance between the wheel contact points."""

SPEED_UNIT_M_S = 0.008
"""One raw speed unit of the Khepera motor controller is 8 mm/s."""

POSE_GRID = 1e-6
"""The pose is snapped to this grid (m, rad) after every step. A last-bit difference in a library's sin or
exp (numpy picks SIMD code by CPU) then vanishes instead of growing into a different trajectory, so the
shipped sample logs regenerate bit for bit on other machines."""


@dataclass(frozen=True)
class Motors:
    """How the wheels follow the commanded raw speeds: a first-order lag, a fixed per-robot gain error
    (which is why a human has to keep correcting a 'straight' run) and per-step slip."""

    lag: float = 0.55  # fraction of the remaining error closed per 0.1 s step
    gain_left: float = 1.0
    gain_right: float = 1.0
    slip: float = 0.03  # relative standard deviation per step

    @classmethod
    def sample(cls, rng: np.random.Generator) -> Motors:
        bias = float(rng.uniform(-0.025, 0.025))
        return cls(lag=float(rng.uniform(0.45, 0.65)), gain_left=1.0 + bias, gain_right=1.0 - bias)


def move(
    arena: Arena,
    pose: tuple[float, float, float],
    wheels: tuple[float, float],
    dt: float,
) -> tuple[tuple[float, float, float], bool]:
    """Drive for `dt` seconds at actual wheel speeds `wheels` (raw units); walls stop the robot.

    Returns the new pose (snapped to POSE_GRID) and whether the robot touched something.
    """
    x, y, heading = pose
    vl, vr = wheels[0] * SPEED_UNIT_M_S, wheels[1] * SPEED_UNIT_M_S
    v = 0.5 * (vl + vr)
    omega = (vr - vl) / WHEEL_BASE_M
    mid = heading + 0.5 * omega * dt
    x += v * math.cos(mid) * dt
    y += v * math.sin(mid) * dt
    heading = math.remainder(heading + omega * dt, 2 * math.pi)
    x, y, touched = push_out(arena, x, y, RADIUS_M)
    return (_snap(x), _snap(y), _snap(heading)), touched


def _snap(value: float) -> float:
    return round(value / POSE_GRID) * POSE_GRID
