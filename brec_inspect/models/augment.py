"""Demonstrations as another robot and another operator would have made them, for training only.

A user's log comes from a robot whose sensors have other gains, offsets, response curves and noise than the
one that recorded the skills, driven by an operator with another speed and reaction time. Training a model
on many such variations of the skills' own demonstrations (and nothing else) teaches it what does not
matter. Everything acts on scaled streams (values on [0, 1], the library's ChannelScaler applied), so it
is the same for any robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Augmentation:
    """How far each variation goes (each drawn uniformly, gains and speeds on a log scale).

    sensor_gain: per-sensor gain range; sensor_offset: ± per-sensor offset (scaled units);
    response_shape: range of the exponent γ of x ↦ x^γ per sensor (another response curve);
    noise: the largest standard deviation of added Gaussian noise; spike_rate: share of readings replaced
    by a random value; action_offset: ± per-action offset (another operator's speed);
    speed: range of the operator's speed relative to the demonstration (time-warp, changing every
    `speed_change_s` seconds); delay_s: the largest reaction delay of the actions behind the sensors;
    operator_gain: range of another operator's pace g, one per copy: every action's distance from
    standstill (the `standstill` given to `augmented`) × g, and the stream read g times as fast (a faster
    driver passes the same walls and cones sooner); (1, 1): none (no random draw, so a recognizer trained
    without it is the one it was);
    falloff_scale, falloff_power: ranges of another sensor response's falloff with distance, one (c, p)
    per copy shared by all sensors (a robot's sensors share one kind of response): every sensor's signal
    s, its distance from its rest level as a share of the way to the end of [0, 1] on that side, becomes
    exp(−c · (−ln s)^p) (`falloff`); (1, 1) and (1, 1): none (no random draw).
    """

    sensor_gain: tuple[float, float] = (0.75, 1.33)
    sensor_offset: float = 0.05
    response_shape: tuple[float, float] = (0.7, 1.4)
    noise: float = 0.03
    spike_rate: float = 0.005
    action_offset: float = 0.03
    speed: tuple[float, float] = (0.7, 1.4)
    speed_change_s: float = 5.0
    delay_s: float = 0.3
    operator_gain: tuple[float, float] = (1.0, 1.0)
    falloff_scale: tuple[float, float] = (1.0, 1.0)
    falloff_power: tuple[float, float] = (1.0, 1.0)


def log_uniform(rng: np.random.Generator, bounds: tuple[float, float], size: int | None = None) -> np.ndarray:
    low, high = np.log(bounds[0]), np.log(bounds[1])
    return np.exp(rng.uniform(low, high, size))


def falloff(x: np.ndarray, rest: np.ndarray, scale: float, power: float) -> np.ndarray:
    """Scaled readings x (T × sensors) as a sensor with another falloff would give them: the signal s on
    (0, 1], how far a reading is from its sensor's `rest` level as a share of the way from there to 0 or
    1 (whichever side it is on: counts rise with nearness, ranges fall), becomes exp(−scale · (−ln s) ^
    power). An IR sensor's reading falls as exp(−(d / d0)^k) with distance d; another sensor's d0 and k
    map one such curve onto another by exactly this, and scale alone is x ↦ x^scale. Rest stays rest,
    the end of the range stays the end."""
    rest = np.asarray(rest, dtype=np.float64)
    above = x >= rest
    room = np.where(above, 1.0 - rest, rest)
    signal = np.clip(np.abs(x - rest) / np.maximum(room, 1e-9), 0.0, 1.0)
    with np.errstate(divide="ignore"):
        warped = np.exp(-scale * (-np.log(signal)) ** power)
    return np.where(above, rest + warped * room, rest - warped * room)


def time_warp(
    n: int, rate_hz: float, aug: Augmentation, rng: np.random.Generator, pace: float = 1.0
) -> np.ndarray:
    """Indices into a stream of n frames, read at a speed that changes every `speed_change_s` seconds
    (× `pace` throughout). Without a pace, n // chunk + 2 chunks' speeds are drawn, so a slow draw may
    end before the stream does (the default library was trained so); with one, enough for the slowest
    reading to reach the end."""
    chunk = max(1, round(aug.speed_change_s * rate_hz))
    chunks = n // chunk + 2 if pace == 1.0 else math.ceil(n / (chunk * pace * aug.speed[0])) + 2
    speeds = pace * np.repeat(log_uniform(rng, aug.speed, chunks), chunk)
    position = np.concatenate([[0.0], np.cumsum(speeds)])
    position = position[position < n - 1]
    return np.round(position).astype(np.int64)


def augmented(
    x: np.ndarray,
    y: np.ndarray,
    rate_hz: float,
    aug: Augmentation,
    rng: np.random.Generator,
    standstill: np.ndarray | None = None,
    rest: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """One variation of a scaled demonstration (x: T × sensors, y: T × actions), values kept on [0, 1].
    `standstill`: each action's scaled level at rest (the scaled value of a raw 0), which another
    operator's pace (`operator_gain`) scales the actions about; None: their median. `rest`: each sensor's
    scaled rest level, which another falloff (`falloff_scale`, `falloff_power`) keeps; None: the median."""
    pace = 1.0 if aug.operator_gain == (1.0, 1.0) else float(log_uniform(rng, aug.operator_gain))
    index = time_warp(len(x), rate_hz, aug, rng, pace)
    delay = int(rng.integers(0, max(1, round(aug.delay_s * rate_hz)) + 1))
    x_new = np.clip(x[index], 0.0, 1.0)
    y_new = y[index][np.maximum(np.arange(len(index)) - delay, 0)]
    if pace != 1.0:
        zero = np.median(y, axis=0) if standstill is None else np.asarray(standstill, dtype=np.float64)
        y_new = zero + pace * (y_new - zero)
    if (aug.falloff_scale, aug.falloff_power) != ((1.0, 1.0), (1.0, 1.0)):
        c, p = float(log_uniform(rng, aug.falloff_scale)), float(log_uniform(rng, aug.falloff_power))
        x_new = falloff(x_new, np.median(x, axis=0) if rest is None else rest, c, p)
    n_s, n_a = x.shape[1], y.shape[1]
    shape = log_uniform(rng, aug.response_shape, n_s)
    gain = log_uniform(rng, aug.sensor_gain, n_s)
    offset = rng.uniform(-aug.sensor_offset, aug.sensor_offset, n_s)
    x_new = x_new**shape * gain + offset + rng.normal(0.0, rng.uniform(0, aug.noise), x_new.shape)
    spikes = rng.random(x_new.shape) < aug.spike_rate
    x_new[spikes] = rng.random(int(spikes.sum()))
    y_new = y_new + rng.uniform(-aug.action_offset, aug.action_offset, n_a)
    return np.clip(x_new, 0.0, 1.0), np.clip(y_new, 0.0, 1.0)


def spliced(
    pieces: Sequence[tuple[np.ndarray, np.ndarray, int]],
    rate_hz: float,
    piece_s: tuple[float, float],
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One stream made of random stretches (`piece_s` seconds long) of the given (x, y, skill index)
    streams in random order, and the skill of every frame: windows that span two skills, as every
    boundary of a task has them, although no demonstration shows one."""
    cuts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for x, y, skill in pieces:
        start = 0
        while start < len(x):
            length = max(1, round(rng.uniform(*piece_s) * rate_hz))
            stop = min(start + length, len(x))
            cuts.append((x[start:stop], y[start:stop], np.full(stop - start, skill, dtype=np.int64)))
            start = stop
    order = rng.permutation(len(cuts))
    return (
        np.vstack([cuts[i][0] for i in order]),
        np.vstack([cuts[i][1] for i in order]),
        np.concatenate([cuts[i][2] for i in order]),
    )
