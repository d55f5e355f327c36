"""Each log's sensors moved so that their rest levels fall on the library's: another robot's ambient light.

A sensor's rest level (what it reads with nothing in sight) differs from robot to robot and day to day:
ambient light on an IR sensor, a driver's inversion of a nominal response in a Range message (where a few
counts of ambient light near the floor become centimetres). Every recognizer reads a scaled sensor as
"this far from rest": a log whose sensors rest 0.15 below the library's looks, to all of them, as if
something were faintly in sight all the time. So before the recognizers see a log, each of its sensors is
shifted by one constant so that the log's own rest level lands on the library's
(`SkillLibrary.sensor_rest`).

The log's rest level is where its readings pile up near the library's: the mode of the sensor's scaled
readings within `band` of the library's rest level (a histogram of `HISTOGRAM_BIN` bins; the median of the
readings in the fullest bin). A sensor rests for long stretches of almost any log, and at one level, so
the mode finds it where a mean or a low percentile finds a wall or an obstacle instead. It is taken for
the rest level only where it is a pile: at least `MIN_PILE` of the log's frames within a bin of it. A wall
that an operator follows reads over a spread of levels as the distance changes: the side sensors of the
sample FLW, FRW and CORRIDOR demonstrations, which see a wall the whole log, hold 0.04–0.22 of their
frames within a bin of their fullest, the sensors that rest for most of a demonstration 0.72–1.0 (and
half the sensors of our random draws' tasks more than 0.73).
So a sensor that sees a wall the whole log is left as it is, and so is a log shorter than `MIN_FRAMES`.

What it cannot do: a sensor that sees one thing at one steady level for most of a log and never rests is
moved onto the library's rest as if that thing were nothing. A slow drift of the ambient light within a
log is not followed: one shift per sensor and log.

The band (0.3 of the scaled range) and the pile (0.25) were chosen on 16 spaced random-domain draws of our
own simulator (`python -m bench.draws`): the band against 0.2 and 0.45, the pile among 0.1–0.3, which
measure alike there (docs/experiments.md, "Each log's rest levels moved onto the library's"). Nothing here
knows the robot: the sensors and their rest levels are the library's, learned from its demonstrations.
"""

from __future__ import annotations

import numpy as np

DEFAULT_BAND = 0.3
"""How far (scaled units) from the library's rest level a log's rest level is looked for."""

HISTOGRAM_BIN = 0.02
"""The width (scaled units) of the histogram bins the mode is read from: a few times a sensor's noise at
rest, so that a resting sensor's readings fill one or two bins."""

MIN_PILE = 0.25
"""The least share of a log's frames within one bin of the fullest bin for that bin to be the sensor's
rest level."""

MIN_FRAMES = 50
"""Logs shorter than this (5 s at 10 Hz) are left as they are: too short to say where a sensor rests."""


def log_rest_levels(scaled_x: np.ndarray, rest: np.ndarray, band: float = DEFAULT_BAND) -> np.ndarray:
    """(n_sensors,) where each sensor of a log rests (scaled units), looked for within `band` of the
    library's `rest` level; the library's level itself for a sensor whose readings there make no pile."""
    x = np.asarray(scaled_x, dtype=np.float64)
    rest = np.asarray(rest, dtype=np.float64)
    levels = rest.copy()
    if len(x) < MIN_FRAMES:
        return levels
    for j in range(x.shape[1]):
        near = x[np.abs(x[:, j] - rest[j]) <= band, j]
        edges = np.arange(rest[j] - band, rest[j] + band + HISTOGRAM_BIN, HISTOGRAM_BIN)
        counts, edges = np.histogram(near, edges)
        fullest = int(np.argmax(counts))
        if counts[max(fullest - 1, 0) : fullest + 2].sum() < MIN_PILE * len(x):
            continue  # no pile: the sensor does not rest in this log (or not near the library's level)
        levels[j] = np.median(near[(near >= edges[fullest]) & (near <= edges[fullest + 1])])
    return levels


def rest_shifts(scaled_x: np.ndarray, rest: np.ndarray, band: float = DEFAULT_BAND) -> np.ndarray:
    """(n_sensors,) what moves each of a log's scaled sensors from its own rest level
    (`log_rest_levels`) onto the library's `rest` (0 for a sensor left as it is)."""
    return np.asarray(rest, dtype=np.float64) - log_rest_levels(scaled_x, rest, band)


def aligned_to_rest(scaled_x: np.ndarray, rest: np.ndarray, band: float = DEFAULT_BAND) -> np.ndarray:
    """The log's scaled sensors, each shifted so that its own rest level (`log_rest_levels`) lands on the
    library's `rest`, clipped to [0, 1] as the scaler clips."""
    x = np.asarray(scaled_x, dtype=np.float64)
    return np.clip(x + rest_shifts(x, rest, band), 0.0, 1.0)
