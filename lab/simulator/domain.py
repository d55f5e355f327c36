"""A family of robots, operators and arenas instead of one: domain randomization for the simulator.

A skill library is judged on logs of robots it has never seen. `Domain.nominal()` is the simulated Khepera,
its demonstrator and its arenas exactly as the sample logs have them; `Domain.sample(rng)` draws another
member of the family: another IR response curve (range and shape), per-sensor gains and ambient offsets, a
slowly drifting ambient level, more noise and spikes; an operator with another speed (keyboard wheel
commands), reaction delay, key hold, hesitations and wall-distance set-point; tracks with other corridor
and track widths, cone sizes and spacing and obstacle sizes. Draws never touch a scenario's own random
generator, so the nominal domain reproduces the sample logs bit for bit.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

SENSOR_PARTS: dict[str, tuple[str, ...]] = {
    "curve": ("d0_m", "shape"),
    "gain": ("gain", "sensor_gain"),
    "ambient": ("ambient", "drift", "drift_period_s"),
    "noise": ("noise_floor", "noise_share", "spike_rate"),
}
"""The sensor model's parts (`Domain.with_parts_of`): the response curve (its range and shape), the
gains, the ambient light (offsets and drift), the noise (and spikes)."""

PARTS = ("sensors", "operator", "geometry", *SENSOR_PARTS)
"""What `Domain.with_parts_of` can take from another domain: a whole group, or one part of the sensors."""

N_SENSORS = 8
NOMINAL_AMBIENT = (9.0, 4.0, 12.0, 6.0, 10.0, 3.0, 14.0, 7.0)
"""What each sensor of the nominal Khepera reads with nothing in front of it."""


@dataclass(frozen=True)
class SensorModel:
    """The IR sensors: reading = min(1023, 1023 · gain · g_i · reflectance · exp(−(d / d0)^shape))
    + ambient_i + drift(t) + noise, noise N(0, noise_floor + noise_share · signal), spikes at random."""

    d0_m: float = 0.024
    shape: float = 1.6
    gain: float = 1.12
    sensor_gain: tuple[float, ...] = (1.0,) * N_SENSORS
    ambient: tuple[float, ...] = NOMINAL_AMBIENT
    drift: float = 0.0  # raw units: amplitude of a slow sinusoidal ambient drift
    drift_period_s: float = 120.0
    noise_floor: float = 2.0
    noise_share: float = 0.04
    spike_rate: float = 0.0  # share of readings replaced by a random value

    @classmethod
    def sample(cls, rng: np.random.Generator) -> SensorModel:
        return cls(
            d0_m=float(rng.uniform(0.018, 0.032)),
            shape=float(rng.uniform(1.1, 2.3)),
            gain=float(rng.uniform(0.85, 1.4)),
            sensor_gain=tuple(float(g) for g in rng.uniform(0.75, 1.3, N_SENSORS)),
            ambient=tuple(float(a) for a in rng.uniform(0.0, 60.0, N_SENSORS)),
            drift=float(rng.uniform(0.0, 25.0)),
            drift_period_s=float(rng.uniform(40.0, 200.0)),
            noise_floor=float(rng.uniform(1.0, 8.0)),
            noise_share=float(rng.uniform(0.02, 0.08)),
            spike_rate=float(rng.uniform(0.0, 0.004)),
        )


@dataclass(frozen=True)
class Operator:
    """The demonstrator's keyboard and habits, as ranges `Human.sample` draws from (see driver.Human)."""

    key_scale: float = 1.0  # wheel commands of every key × this (a faster or slower operator)
    delay: tuple[int, int] = (2, 4)
    switch_delay: tuple[int, int] = (1, 5)
    gap: tuple[float, float] = (0.014, 0.022)
    hesitation: tuple[float, float] = (0.15, 0.3)
    pause_rate: tuple[float, float] = (0.002, 0.004)

    @classmethod
    def sample(cls, rng: np.random.Generator) -> Operator:
        low_delay = int(rng.integers(1, 4))
        low_gap = float(rng.uniform(0.010, 0.024))
        return cls(
            key_scale=float(rng.uniform(0.8, 1.6)),
            delay=(low_delay, low_delay + int(rng.integers(1, 4))),
            switch_delay=(int(rng.integers(0, 3)), int(rng.integers(3, 9))),
            gap=(low_gap, low_gap + float(rng.uniform(0.003, 0.010))),
            hesitation=(float(rng.uniform(0.05, 0.2)), float(rng.uniform(0.2, 0.45))),
            pause_rate=(float(rng.uniform(0.0, 0.003)), float(rng.uniform(0.003, 0.010))),
        )


@dataclass(frozen=True)
class Geometry:
    """Ranges the composite tracks draw their dimensions from (metres)."""

    track_width: tuple[float, float] = (0.32, 0.40)
    corridor_width: tuple[float, float] = (0.09, 0.10)
    cone_radius: tuple[float, float] = (0.015, 0.022)
    cone_spacing: tuple[float, float] = (0.15, 0.22)
    obstacle_size: tuple[float, float] = (0.04, 0.08)
    obstacle_spacing: float = 0.36

    @classmethod
    def sample(cls, rng: np.random.Generator) -> Geometry:
        corridor = float(rng.uniform(0.085, 0.11))
        radius = float(rng.uniform(0.012, 0.026))
        spacing = float(rng.uniform(0.14, 0.2))
        size = float(rng.uniform(0.03, 0.07))
        width = float(rng.uniform(0.28, 0.40))
        return cls(
            track_width=(width, width + 0.05),
            corridor_width=(corridor, corridor + 0.015),
            cone_radius=(radius, radius + 0.006),
            cone_spacing=(spacing, spacing + 0.08),
            obstacle_size=(size, size + 0.04),
            obstacle_spacing=float(rng.uniform(0.3, 0.45)),
        )


@dataclass(frozen=True)
class Domain:
    """One member of the family: sensors, operator and arena dimensions."""

    sensors: SensorModel = field(default_factory=SensorModel)
    operator: Operator = field(default_factory=Operator)
    geometry: Geometry = field(default_factory=Geometry)

    @classmethod
    def nominal(cls) -> Domain:
        return cls()

    @classmethod
    def sample(cls, rng: np.random.Generator) -> Domain:
        return cls(SensorModel.sample(rng), Operator.sample(rng), Geometry.sample(rng))

    def with_parts_of(self, other: Domain, parts: Iterable[str]) -> Domain:
        """This domain with `parts` (`PARTS`) of `other`: "sensors", "operator" or "geometry" whole, or
        one part of the sensor model (`SENSOR_PARTS`). What it costs a library that tasks differ from its
        demonstrations in one part only (bench.draws' `own-` variants)."""
        parts = tuple(parts)
        unknown = [p for p in parts if p not in PARTS]
        if unknown:
            raise ValueError(f"a domain's parts are {', '.join(PARTS)}, not {', '.join(unknown)}")
        groups = {p: getattr(other, p) for p in parts if p not in SENSOR_PARTS}
        sensors = groups.pop("sensors", self.sensors)
        fields = {f: getattr(other.sensors, f) for p in parts if p in SENSOR_PARTS for f in SENSOR_PARTS[p]}
        return dataclasses.replace(self, sensors=dataclasses.replace(sensors, **fields), **groups)
