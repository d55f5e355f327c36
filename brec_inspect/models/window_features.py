"""Multi-scale window features of a scaled event stream: what a skill looks like over seconds, not one event.

β and AANN judge one event, S short patterns; a slalom and a wall follower can read alike at any instant
and differ only over several seconds (the slalom alternates its turns, the wall follower keeps one side).
For every frame and every time scale w (seconds) the features summarise the centred window of w seconds:

- the mean and the spread (standard deviation) of every sensor and action channel;
- for every *turn signal* (each action channel and each difference of two action channels, centred on its
  median over the training demonstrations: with a differential drive's two wheels the difference is the
  turning rate, with a Twist the angular channel already is one), how often its sign changes per second
  (turn alternation) and the mean of its sign (which side the robot turns to: side balance).

Nothing here knows the robot: the channels are whatever the library was trained on, already on [0, 1] by
its ChannelScaler. Windows shrink at the ends of the stream. Every feature is a difference of cumulative
sums, so a 100k-sample log costs a few vectorised passes.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

TURN_DEAD_ZONE = 0.02
"""A turn signal within this of its median (scaled units) counts as driving straight (sign 0), so
quantisation noise of a straight drive is not read as alternating turns."""


def turn_signals(y: np.ndarray) -> np.ndarray:
    """(T, n_turn): each action channel, then each pairwise difference of action channels."""
    y = np.asarray(y, dtype=np.float64)
    columns = [y[:, i] for i in range(y.shape[1])]
    columns += [y[:, i] - y[:, j] for i, j in itertools.combinations(range(y.shape[1]), 2)]
    return np.column_stack(columns) if columns else np.zeros((len(y), 0))


def window_bounds(n: int, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """[lo, hi) of the centred window of `frames` frames around every frame, clipped to the stream."""
    half = frames // 2
    index = np.arange(n)
    return np.maximum(index - half, 0), np.minimum(index + half + 1, n)


def window_means(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The mean of every column of `values` (T, k) over each frame's window [lo, hi)."""
    sums = np.vstack([np.zeros((1, values.shape[1])), np.cumsum(values, axis=0)])
    return (sums[hi] - sums[lo]) / (hi - lo)[:, None]


def window_features(
    x: np.ndarray,
    y: np.ndarray,
    rate_hz: float,
    scales_s: Sequence[float],
    turn_median: np.ndarray,
) -> np.ndarray:
    """(T, n_features): for every scale, means and spreads of all channels, sign-change rate and mean
    sign of every turn signal (see the module docstring). `turn_median`: the training median of each
    turn signal (`turn_signals`)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    channels = np.hstack([x, y])
    turns = turn_signals(y) - np.asarray(turn_median, dtype=np.float64)
    sign = np.where(np.abs(turns) > TURN_DEAD_ZONE, np.sign(turns), 0.0)
    # a change is counted at the frame where the sign differs from the last non-zero sign before it
    flips = np.zeros_like(sign)
    for j in range(sign.shape[1]):
        nonzero = np.flatnonzero(sign[:, j])
        if len(nonzero) > 1:
            changed = sign[nonzero[1:], j] != sign[nonzero[:-1], j]
            flips[nonzero[1:][changed], j] = 1.0
    n = len(channels)
    blocks = []
    for scale in scales_s:
        lo, hi = window_bounds(n, max(1, round(scale * rate_hz)))
        mean = window_means(channels, lo, hi)
        square = window_means(channels**2, lo, hi)
        spread = np.sqrt(np.maximum(square - mean**2, 0.0))
        flip_rate = window_means(flips, lo, hi) * rate_hz
        balance = window_means(sign, lo, hi)
        blocks += [mean, spread, flip_rate, balance]
    return np.hstack(blocks)
