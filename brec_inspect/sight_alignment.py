"""Each log's in-sight sensor levels mapped onto the library's: another robot's response curve.

How a sensor's reading falls with the distance of what it sees differs from robot to robot: an IR sensor's
range and the shape of its falloff, a driver's inversion of a nominal response in a Range message. The same
wall at the same distance then reads at another level, and to every recognizer a wall followed at the
demonstrated distance looks nearer or farther than it is. On 16 spaced draws of our own simulator
(`bench.draws` with tasks in the demonstrations' domain and one part of their own, docs/experiments.md
"What each part of the domain's shift costs"), another response curve alone cost 0.073 of frame accuracy,
nearly all that the sensors' shift cost; training Context-Comparison on demonstrations warped through such
curves did not win it back.

So before the recognizers see a log (after its rest levels are moved onto the library's,
brec_inspect.rest_alignment), its in-sight levels are mapped onto the library's, quantile to quantile:

- A reading's *signal* is how far it is from its sensor's rest level toward the end of [0, 1] with more
  room, as a share of that room: a count rests near the low end of its range and rises with nearness, a
  range in metres rests near the high end and falls; both are read the same. Readings on the other side
  of rest are noise round it, not sight: they are not counted and not moved.
- Signals above `floor` (beyond the noise round rest) are pooled over all sensors and frames of the log, and
  their quantiles at `levels` are mapped onto the quantiles of the library's training demonstrations,
  piecewise linearly, `floor` onto `floor` and 1 onto 1. Pooled over the sensors because a robot's
  sensors share one kind of response; one monotone map for all keeps the order of every sensor's
  readings and which sensor reads more than which.
- A log with fewer than `min_values` signals above the floor, or whose quantiles do not rise, is left as
  it is.

What it assumes: that a log sees things at distances about as the demonstrations did, pooled over all its
sensors. A log that sees walls much nearer throughout than any demonstration did is read as if it saw them
at the demonstrations' distances. What it cannot do: follow a response that changes within a log; tell
apart a sensor that reads lower from a wall that is farther.

The levels (the quartiles) and the least count (300) were set before measuring and not tuned: on 16
spaced random-domain draws, frame accuracy +0.040 ± 0.012 in counts and +0.046 ± 0.015 in ROS units
(docs/experiments.md "Each log's in-sight levels mapped onto the library's"). The floor was 0.05 then; it
is 0.02 now (`DEFAULT_FLOOR` says why). Nothing here knows the robot: the sensors, their rest levels and
the reference quantiles are the library's, learned from its demonstrations.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.json_values import is_finite_number

DEFAULT_LEVELS = (0.25, 0.5, 0.75)
"""The quantile levels of the pooled in-sight signal that are mapped onto the library's."""

DEFAULT_FLOOR = 0.02
"""Signals at or below this (a share of the way from rest to the end of the range) are noise round rest:
not counted, not moved. What another response curve still costs is mostly where the log's sensors reach
less far than the demonstrations' (docs/experiments.md, "What the response curve still costs"): a wall
they see faintly can read between the noise and a floor of 0.05, where it was left, below every level the
recognizers count as in sight. 0.02 is about three noise widths of the default library's noisiest sensor
(its robust deviation is 0.007); on the 16 spaced draws it gained +0.018 to +0.023 of frame accuracy over
0.05, at two seeds and in counts and ROS units alike. Libraries written with another floor keep theirs."""

DEFAULT_MIN_VALUES = 300
"""The fewest in-sight signals (pooled over sensors and frames) a log needs to be aligned."""


def sight_signal(x: np.ndarray, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(toward_high, room, signal) of scaled readings x (T × sensors): whether each sensor sees things
    above its rest level (the side with more room: a count rests near the low end of its range, a range in
    metres near the high end), the room from rest to that end, and each reading's distance from rest
    toward it as a share of the room, on [0, 1] (0 on the other side: noise round rest, not sight)."""
    rest = np.asarray(rest, dtype=np.float64)
    toward_high = rest <= 0.5
    room = np.where(toward_high, 1.0 - rest, rest)
    toward = np.where(toward_high, x - rest, rest - x)
    signal = np.clip(toward / np.maximum(room, 1e-9), 0.0, 1.0)
    return toward_high, room, signal


@dataclass(frozen=True)
class SightAlignment:
    """The library's in-sight quantiles, and how a log's are mapped onto them (see the module docstring)."""

    quantiles: tuple[float, ...]
    levels: tuple[float, ...] = DEFAULT_LEVELS
    floor: float = DEFAULT_FLOOR
    min_values: int = DEFAULT_MIN_VALUES

    def __post_init__(self) -> None:
        levels, quantiles = np.asarray(self.levels, float), np.asarray(self.quantiles, float)
        if len(levels) < 1 or len(levels) > 99 or len(quantiles) != len(levels):
            raise BrecError("sight alignment needs 1 to 99 levels and as many quantiles")
        if not (np.all(np.isfinite(levels)) and np.all(np.diff(np.r_[0.0, levels, 1.0]) > 0)):
            raise BrecError("sight alignment levels must rise strictly within (0, 1)")
        if not (isinstance(self.floor, float | int) and 0.0 <= self.floor < 1.0):
            raise BrecError(f"sight alignment floor must be in [0, 1), got {self.floor!r}")
        if not (np.all(np.isfinite(quantiles)) and np.all(np.diff(np.r_[self.floor, quantiles, 1.0]) > 0)):
            raise BrecError("sight alignment quantiles must rise strictly between the floor and 1")
        whole = isinstance(self.min_values, int) and not isinstance(self.min_values, bool)
        if not (whole and self.min_values >= 1):
            raise BrecError(f"sight alignment min_values must be a whole number ≥ 1, got {self.min_values!r}")

    @classmethod
    def learned(
        cls,
        scaled_x: np.ndarray,
        rest: np.ndarray,
        levels: tuple[float, ...] = DEFAULT_LEVELS,
        floor: float = DEFAULT_FLOOR,
        min_values: int = DEFAULT_MIN_VALUES,
    ) -> SightAlignment | None:
        """The alignment onto these (training) readings' in-sight quantiles; None where they hold too few
        signals above the floor, or their quantiles do not rise (a library that saw nothing)."""
        quantiles = log_quantiles(scaled_x, rest, levels, floor, min_values)
        if quantiles is None:
            return None
        return cls(tuple(float(q) for q in quantiles), tuple(levels), float(floor), int(min_values))

    def aligned(self, scaled_x: np.ndarray, rest: np.ndarray) -> np.ndarray:
        """The readings with their in-sight signals mapped onto the library's quantiles (unchanged where
        the log has too few of them)."""
        toward_high, room, signal = sight_signal(np.asarray(scaled_x, dtype=np.float64), rest)
        own = signal_quantiles(signal, self.levels, self.floor, self.min_values)
        if own is None:
            return scaled_x
        in_sight = signal > self.floor
        moved = np.interp(signal, np.r_[self.floor, own, 1.0], np.r_[self.floor, self.quantiles, 1.0])
        rest = np.asarray(rest, dtype=np.float64)
        out = np.where(toward_high, rest + moved * room, rest - moved * room)
        return np.where(in_sight, out, scaled_x)

    def to_dict(self) -> dict:
        return {"levels": list(self.levels), "quantiles": list(self.quantiles), "floor": self.floor,
                "min_values": self.min_values}  # fmt: skip

    @classmethod
    def from_dict(cls, entry: Mapping) -> SightAlignment:
        """Raises BrecError on anything but the four fields, of their types and in range."""
        if not isinstance(entry, Mapping) or set(entry) != {"levels", "quantiles", "floor", "min_values"}:
            raise BrecError("sight alignment must be {levels, quantiles, floor, min_values}")
        levels, quantiles = entry["levels"], entry["quantiles"]
        if not all(isinstance(v, list) and all(is_finite_number(q) for q in v) for v in (levels, quantiles)):
            raise BrecError("sight alignment levels and quantiles must be lists of numbers")
        if not is_finite_number(entry["floor"]):
            raise BrecError(f"sight alignment floor must be a number, got {entry['floor']!r}")
        return cls(tuple(quantiles), tuple(levels), float(entry["floor"]), entry["min_values"])


def log_quantiles(
    scaled_x: np.ndarray, rest: np.ndarray, levels: tuple[float, ...], floor: float, min_values: int
) -> np.ndarray | None:
    """The quantiles at `levels` of the readings' signals above `floor` (`signal_quantiles`)."""
    _, _, signal = sight_signal(np.asarray(scaled_x, dtype=np.float64), rest)
    return signal_quantiles(signal, levels, floor, min_values)


def signal_quantiles(
    signal: np.ndarray, levels: tuple[float, ...], floor: float, min_values: int
) -> np.ndarray | None:
    """The quantiles at `levels` of the signals (`sight_signal`) above `floor`, pooled over sensors and
    frames; None with fewer than `min_values` of them or quantiles that do not rise strictly from the
    floor."""
    seen = signal[signal > floor]
    if seen.size < min_values:
        return None
    quantiles = np.quantile(seen, levels)
    if np.any(np.diff(np.r_[floor, quantiles, 1.0]) <= 0):
        return None
    return quantiles
