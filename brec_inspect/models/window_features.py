"""Multi-scale window features of a scaled event stream: what a skill looks like over seconds, not one event.

β and AANN judge one event, S short patterns; a slalom and a wall follower can read alike at any instant
and differ only over several seconds (the slalom alternates its turns, the wall follower keeps one side).
For every frame and every time scale w (seconds) the features summarise the centred window of w seconds:

- the mean and the spread (standard deviation) of every sensor and action channel;
- for every sensor and every *sight level* L, the share of the window's frames in which the sensor is
  more than L from its rest level (its training median), either way: whether something is in sight, a
  level that a sensor's gain, response curve or unit moves far less than its mean;
- for every *turn signal* (each action channel and each difference of two action channels, centred on its
  median over the training demonstrations: with a differential drive's two wheels the difference is the
  turning rate, with a Twist the angular channel already is one), how often its sign changes per second
  (turn alternation) and the mean of its sign (which side the robot turns to: side balance).
- with a *coupling level* L: for every turn signal, the mean of its sign over the window while each sensor
  is more than L from its rest level, and while none is (how the robot turns while it sees something
  on each sensor, and while it sees nothing: a skill is a policy, and an obstacle avoider turns away from
  what a wall follower keeps beside it, and drives on where the wall follower turns to find its wall).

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


def window_bounds(n: int, frames: int, index: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """[lo, hi) of the centred window of `frames` frames around every frame (or the frames `index`),
    clipped to the stream of `n` frames."""
    half = frames // 2
    index = np.arange(n) if index is None else index
    return np.maximum(index - half, 0), np.minimum(index + half + 1, n)


def window_means(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The mean of every column of `values` (T, k) over each frame's window [lo, hi)."""
    return window_means_of(cumulative(values), lo, hi)


def cumulative(values: np.ndarray) -> np.ndarray:
    """(T + 1, k) running sums of the columns of `values`, a row of zeros first."""
    return np.vstack([np.zeros((1, values.shape[1])), np.cumsum(values, axis=0)])


def window_means_of(sums: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The mean over each window [lo, hi) of the columns whose running sums are `sums` (`cumulative`)."""
    return (sums[hi] - sums[lo]) / (hi - lo)[:, None]


class WindowFeatures:
    """The features of one stream (see `window_features`), for any rows: the running sums every feature
    is a difference of are computed once for all scales, the features of a block of rows when asked,
    so a long log is scored block by block instead of holding every feature of every frame."""

    def __init__(
        self,
        x: np.ndarray,
        y: np.ndarray,
        rate_hz: float,
        scales_s: Sequence[float],
        turn_median: np.ndarray,
        sensor_rest: np.ndarray | None = None,
        sight_levels: Sequence[float] = (),
        coupling_level: float | None = None,
    ) -> None:
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        channels = np.hstack([x, y])
        turns = turn_signals(y) - np.asarray(turn_median, dtype=np.float64)
        sign = np.where(np.abs(turns) > TURN_DEAD_ZONE, np.sign(turns), 0.0)
        del turns
        # a change is counted at the frame where the sign differs from the last non-zero sign before it
        flips = np.zeros_like(sign)
        for j in range(sign.shape[1]):
            nonzero = np.flatnonzero(sign[:, j])
            if len(nonzero) > 1:
                changed = sign[nonzero[1:], j] != sign[nonzero[:-1], j]
                flips[nonzero[1:][changed], j] = 1.0
        self.n_frames = len(channels)
        self.rate_hz = rate_hz
        self.frames = [max(1, round(scale * rate_hz)) for scale in scales_s]
        self._sums = cumulative(channels)
        self._squares = cumulative(channels**2)
        self._flips = cumulative(flips)
        self._signs = cumulative(sign)
        self._sight = sight_counts(x, sensor_rest, sight_levels) if sight_levels else None
        self._coupling = None
        if coupling_level is not None:
            self._coupling = coupling_sums(x, sign, sensor_rest, coupling_level)

    @property
    def n_features(self) -> int:
        sight = 0 if self._sight is None else self._sight.shape[1]
        coupling = 0 if self._coupling is None else self._coupling.shape[1]
        return len(self.frames) * (2 * self._sums.shape[1] + 2 * self._signs.shape[1] + sight + coupling)

    def rows(self, start: int, stop: int) -> np.ndarray:
        """(stop − start, n_features): the features of frames [start, stop)."""
        out = np.empty((stop - start, self.n_features))
        column = 0

        def put(values: np.ndarray) -> None:
            nonlocal column
            out[:, column : column + values.shape[1]] = values
            column += values.shape[1]

        index = np.arange(start, stop)
        for frames in self.frames:
            first, after = window_bounds(self.n_frames, frames, index)
            count = (after - first)[:, None]
            half = frames // 2  # the same bounds as slices where they are not clipped
            lo = clipped_rows(self.n_frames + 1, start - half, stop - half)
            hi = clipped_rows(self.n_frames + 1, start + half + 1, stop + half + 1)
            mean = (self._sums[hi] - self._sums[lo]) / count
            square = (self._squares[hi] - self._squares[lo]) / count
            put(mean)
            put(np.sqrt(np.maximum(square - mean**2, 0.0)))
            put((self._flips[hi] - self._flips[lo]) / count * self.rate_hz)
            put((self._signs[hi] - self._signs[lo]) / count)
            if self._sight is not None:
                put((self._sight[hi] - self._sight[lo]) / count)
            if self._coupling is not None:
                put((self._coupling[hi] - self._coupling[lo]) / count)
        return out


def coupling_sums(
    x: np.ndarray, sign: np.ndarray, sensor_rest: np.ndarray | None, level: float
) -> np.ndarray:
    """(T + 1, n_turn × (n_sensors + 1)) running sums of each turn signal's sign while each sensor is more
    than `level` from its rest level (turn by turn, sensors within), then of each sign while no sensor is,
    a row of zeros first."""
    if sensor_rest is None:
        raise ValueError("coupling features need the sensors' rest levels")
    seen = np.abs(x - np.asarray(sensor_rest, dtype=np.float64)) > level
    nothing = ~seen.any(axis=1)
    columns = [sign[:, [j]] * seen for j in range(sign.shape[1])] + [sign * nothing[:, None]]
    return cumulative(np.hstack(columns)) if columns else np.zeros((len(x) + 1, 0))


def sight_counts(x: np.ndarray, sensor_rest: np.ndarray, sight_levels: Sequence[float]) -> np.ndarray:
    """(T + 1, n_sensors × n_levels) running counts of the frames each sensor reads more than each level
    from its rest level (level by level, sensors within), a row of zeros first: whole numbers, kept as
    32-bit integers (exact, a quarter of the memory of float sums)."""
    away = np.abs(x - np.asarray(sensor_rest, dtype=np.float64))
    n, n_sensors = away.shape
    counts = np.zeros((n + 1, n_sensors * len(sight_levels)), dtype=np.int32)
    for i, level in enumerate(sight_levels):
        np.cumsum(away > level, axis=0, dtype=np.int32, out=counts[1:, i * n_sensors : (i + 1) * n_sensors])
    return counts


def clipped_rows(n_rows: int, first: int, stop: int) -> slice | np.ndarray:
    """The row indices first, ..., stop − 1 clipped to [0, n_rows − 1]: a slice where none is clipped
    (rows are then read without a gather), else the index array."""
    if first >= 0 and stop <= n_rows:
        return slice(first, stop)
    return np.clip(np.arange(first, stop), 0, n_rows - 1)


def window_features(
    x: np.ndarray,
    y: np.ndarray,
    rate_hz: float,
    scales_s: Sequence[float],
    turn_median: np.ndarray,
    sensor_rest: np.ndarray | None = None,
    sight_levels: Sequence[float] = (),
    coupling_level: float | None = None,
) -> np.ndarray:
    """(T, n_features): for every scale, means and spreads of all channels, sign-change rate and mean
    sign of every turn signal, and (with `sight_levels`) each sensor's share of frames more than each level
    from `sensor_rest`, and (with `coupling_level`) how each turn signal turns while each sensor sees
    something and while none does (see the module docstring). `turn_median`: the training median of each
    turn signal (`turn_signals`)."""
    features = WindowFeatures(x, y, rate_hz, scales_s, turn_median, sensor_rest, sight_levels, coupling_level)
    return features.rows(0, features.n_frames)
