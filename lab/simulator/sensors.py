"""The eight Khepera IR proximity sensors: where they sit, how far they see, what they read.

Each sensor is a narrow beam of three rays. Its reading falls steeply with distance, as the Khepera's
reflected-light sensors do: about 1023 (saturated) at contact, about 500 at 2 cm, about 100 at 4 cm and
nothing beyond 6–7 cm; plus a small ambient offset per sensor and noise that grows with the signal.
The readings of a whole trajectory are computed in one vectorized pass after the drive, because the
simulated human steers by looking at the robot, not by reading its sensors.
"""

from __future__ import annotations

import numpy as np

from lab.simulator.domain import NOMINAL_AMBIENT, SensorModel
from lab.simulator.geometry import Arena, cast_rays

SENSOR_NAMES = tuple(f"ir{i}" for i in range(8))

SENSOR_ANGLES_DEG = np.array([90.0, 45.0, 10.0, -10.0, -45.0, -90.0, -165.0, 165.0])
"""Pointing directions relative to the heading (left positive): 0 left, 1-2 front-left, 3-4 front-right,
5 right, 6 rear-right, 7 rear-left, as on the Khepera."""

SENSOR_MOUNT_RADIUS_M = 0.026
"""The sensors sit just inside the 27.5 mm body radius, on the rim at their pointing angle."""

BEAM_OFFSETS_DEG = np.array([-12.0, 0.0, 12.0])
BEAM_WEIGHTS = np.array([0.25, 0.5, 0.25])

MAX_RANGE_M = 0.10
"""Beyond this nothing echoes (the response is < 0.1 raw units there)."""

RAW_MAX = 1023

NOMINAL = SensorModel()


def response(
    distance_m: np.ndarray, reflectance: np.ndarray | float = 1.0, model: SensorModel = NOMINAL
) -> np.ndarray:
    """The noiseless raw reading for an echo from `distance_m` (sensor to surface), per-sensor gains aside."""
    d = np.maximum(np.asarray(distance_m, dtype=np.float64), 0.0)
    echo = RAW_MAX * model.gain * reflectance * np.exp(-((d / model.d0_m) ** model.shape))
    return np.minimum(echo, RAW_MAX)


def sensor_rays(poses: np.ndarray) -> tuple[np.ndarray, ...]:
    """Origins and directions of every beam ray, shaped (T, 8, 3) each: ox, oy, dx, dy."""
    heading = poses[:, 2][:, None, None]
    mount = np.deg2rad(SENSOR_ANGLES_DEG)[None, :, None]
    ray = mount + np.deg2rad(BEAM_OFFSETS_DEG)[None, None, :]
    ox = poses[:, 0][:, None, None] + SENSOR_MOUNT_RADIUS_M * np.cos(heading + mount)
    oy = poses[:, 1][:, None, None] + SENSOR_MOUNT_RADIUS_M * np.sin(heading + mount)
    shape = (len(poses), len(SENSOR_ANGLES_DEG), len(BEAM_OFFSETS_DEG))
    return (
        np.broadcast_to(ox, shape),
        np.broadcast_to(oy, shape),
        np.broadcast_to(np.cos(heading + ray), shape),
        np.broadcast_to(np.sin(heading + ray), shape),
    )


def clean_readings(
    arena: Arena, poses: np.ndarray, chunk: int = 400, model: SensorModel = NOMINAL
) -> np.ndarray:
    """Noiseless readings (T × 8, float) for robot poses (T × 3), in chunks of nearby geometry."""
    out = np.zeros((len(poses), len(SENSOR_ANGLES_DEG)), dtype=np.float64)
    reach = SENSOR_MOUNT_RADIUS_M + MAX_RANGE_M
    for start in range(0, len(poses), chunk):
        p = poses[start : start + chunk]
        local = arena.near(
            float(p[:, 0].min()) - reach,
            float(p[:, 1].min()) - reach,
            float(p[:, 0].max()) + reach,
            float(p[:, 1].max()) + reach,
        )
        ox, oy, dx, dy = (a.reshape(-1) for a in sensor_rays(p))
        dist, refl = cast_rays(local, ox, oy, dx, dy, MAX_RANGE_M)
        echo = response(dist, refl, model).reshape(len(p), len(SENSOR_ANGLES_DEG), len(BEAM_OFFSETS_DEG))
        out[start : start + len(p)] = echo @ BEAM_WEIGHTS
    if model.sensor_gain != NOMINAL.sensor_gain:
        out = np.minimum(out * np.asarray(model.sensor_gain), RAW_MAX)
    return out


AMBIENT_OFFSET = np.array(NOMINAL_AMBIENT)
"""What each sensor of the simulated Khepera reads with nothing in front of it. A property of the robot
(the same in every log), as on the real one; a skill library learns it along with the skills."""


def noisy_readings(
    clean: np.ndarray, rng: np.random.Generator, model: SensorModel = NOMINAL, rate_hz: float = 10.0
) -> np.ndarray:
    """Raw integer readings 0..1023: the ambient offset (and its drift), noise growing with the signal,
    and spikes (the nominal model has neither drift nor spikes, and draws nothing for them)."""
    noise = rng.standard_normal(clean.shape) * (model.noise_floor + model.noise_share * clean)
    raw = clean + np.asarray(model.ambient) + noise
    if model.drift > 0:
        t = np.arange(len(clean)) / rate_hz
        raw += model.drift * (1 + np.sin(2 * np.pi * t / model.drift_period_s))[:, None] / 2
    if model.spike_rate > 0:
        spikes = rng.random(clean.shape) < model.spike_rate
        raw[spikes] = rng.uniform(0, RAW_MAX, int(spikes.sum()))
    return np.clip(np.rint(raw), 0, RAW_MAX).astype(np.int64)
