"""Each log's operator pace mapped onto the library's: another operator's speed.

One operator drives faster than another: every wheel command, every twist of a tele-operated run is larger
or smaller by about one factor. To β, AANN and S, which judge what the robot did at what it saw, a wall
followed at another speed is a wall followed otherwise; to Context-Comparison's windows, turns of another
size. On 16 spaced draws of our own simulator (docs/experiments.md "What each part of the domain's shift
costs") the tasks' own operator cost 0.040 of frame accuracy; training Context-Comparison on copies driven
at other paces gained in ROS units only, and lost 0.06 on independent_sim's ROS2 logs ("Training
Context-Comparison for other operators and other curves").

So before the recognizers read a log, its actions are scaled by one factor, its pace against the
demonstrations':

- An action frame's *speed* is its distance from standstill in the library's scaled units: the Euclidean
  norm over the action channels of scaled(y) − scaled(0), the scaler unclipped (a raw 0 is standstill for
  a velocity command: wheel speeds, a twist, in any unit; scaled units put the channels on one footing).
- The log's pace is the mean speed of its moving frames (speed above `moving_floor`) over the training
  demonstrations', less the `tolerance` (below), bounded to `bounds`. A log with fewer than `min_frames`
  moving frames is left as it is. The mean, not the median: a keyboard operator's commands take a few
  values, and a median lands on one of them (the default library's own sample logs read at 1.0 or 1.31
  by the median, within 0.95–1.05 by the mean).
- A log's own mix of skills moves its mean speed a little: the default library's sample logs and
  demonstrations, all from its own robot and operator, read at 0.95–1.05 of its pace. A pace within a
  factor 1 + `tolerance` (1.1) of 1 is read as 1, one beyond it as that much less (1.5 as 1.5 / 1.1), so
  the library's own operator is read as recorded and the pace grows continuously from there. Without it
  the nominal robot's figures fell from 98.5 % to 97.7 % and the sample slalom's FLW/FRW reading left the
  top three (`bench.accuracy`).
- Every raw action is divided by the pace, so its mean speed is about the demonstrations'. A raw 0 stays 0,
  the order and the sign of every command are kept, and the unit does not matter: the pace is a ratio of
  two speeds in the library's own units, whatever they are. (With the quantile scaler, not the default,
  a speed is not linear in the commands, and the pace read is only near the operator's.)

What it assumes: that the actions are velocity commands, zero at standstill, and that a log is driven at
about one pace throughout, its mix of skills moving the mean speed little (the robot cruises under
every skill). What it does not do: read a faster log as a slower one in time (a faster operator passes
the same walls sooner; the stream keeps its clock).

The moving floor (0.02), the least count (100 frames) and the bounds (0.5–2: the simulator's operators
differ by up to 2×) were set before measuring accuracy; the tolerance was added after the version without
it cost the nominal robot (above), its size taken from the spread of the library's own sample logs, not
tuned. On 16 spaced random-domain draws, frame accuracy +0.009 ± 0.007 in IR counts and +0.012 ± 0.006
in ROS units; on the nominal robot unchanged (docs/experiments.md "Each log's operator pace mapped onto
the library's"). Nothing here knows the robot: the action channels, their scaling and the reference speed
are the library's.
"""

from __future__ import annotations

import dataclasses
import reprlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.json_values import is_finite_number

if TYPE_CHECKING:
    from brec_inspect.scaling import ChannelScaler
    from brec_inspect.stream import EventStream

DEFAULT_MOVING_FLOOR = 0.02
"""An action frame with a speed (scaled units from standstill) at or below this is standing still: not
counted."""

DEFAULT_MIN_FRAMES = 100
"""The fewest moving frames a log needs for its pace to be measured."""

DEFAULT_BOUNDS = (0.5, 2.0)
"""The least and the most pace a log is read at (against the demonstrations')."""

DEFAULT_TOLERANCE = 0.1
"""A pace within a factor 1 + this of 1 is read as 1; one beyond it, as that much less: twice the spread
of the library's own sample logs (0.95–1.05)."""

FIELDS = ("reference", "moving_floor", "min_frames", "bounds", "tolerance")


def action_speeds(scaler: ChannelScaler, events: np.ndarray, n_sensors: int) -> np.ndarray:
    """(T,) each frame's distance from standstill: the norm over the action channels of its scaled
    (unclipped) actions less the scaled level of a raw 0. `events`: raw, in the scaler's channel order."""
    scaled = scaler.scale_values(events)[:, n_sensors:]
    standstill = scaler.scale_values(np.zeros((1, events.shape[1])))[0, n_sensors:]
    return np.linalg.norm(scaled - standstill, axis=1)


def moving_speed(speeds: np.ndarray, moving_floor: float, min_frames: int) -> float | None:
    """The mean speed of the frames above `moving_floor`; None with fewer than `min_frames` of them."""
    moving = speeds[np.isfinite(speeds) & (speeds > moving_floor)]
    return float(np.mean(moving)) if moving.size >= min_frames else None


@dataclass(frozen=True)
class PaceAlignment:
    """The demonstrations' mean moving speed, and how a log's pace is read against it (module docstring)."""

    reference: float
    moving_floor: float = DEFAULT_MOVING_FLOOR
    min_frames: int = DEFAULT_MIN_FRAMES
    bounds: tuple[float, float] = DEFAULT_BOUNDS
    tolerance: float = DEFAULT_TOLERANCE

    def __post_init__(self) -> None:
        if not (is_finite_number(self.reference) and self.reference > 0):
            raise BrecError(f"pace alignment reference must be a number > 0, got {self.reference!r}")
        if not (is_finite_number(self.moving_floor) and self.moving_floor >= 0):
            raise BrecError(f"pace alignment moving_floor must be a number ≥ 0, got {self.moving_floor!r}")
        whole = isinstance(self.min_frames, int) and not isinstance(self.min_frames, bool)
        if not (whole and self.min_frames >= 1):
            raise BrecError(
                f"pace alignment min_frames must be a whole number ≥ 1, got {reprlib.repr(self.min_frames)}"
            )
        low, high = self.bounds
        if not (is_finite_number(low) and is_finite_number(high) and 0 < low <= 1 <= high):
            raise BrecError(f"pace alignment bounds must be numbers, 0 < low ≤ 1 ≤ high; got {self.bounds!r}")
        if not (is_finite_number(self.tolerance) and 0 <= self.tolerance < 1):
            raise BrecError(f"pace alignment tolerance must be a number in [0, 1), got {self.tolerance!r}")

    @classmethod
    def learned(
        cls,
        scaler: ChannelScaler,
        events: np.ndarray,
        n_sensors: int,
        moving_floor: float = DEFAULT_MOVING_FLOOR,
        min_frames: int = DEFAULT_MIN_FRAMES,
        bounds: tuple[float, float] = DEFAULT_BOUNDS,
        tolerance: float = DEFAULT_TOLERANCE,
    ) -> PaceAlignment | None:
        """The alignment onto these (training) events' moving speed; None where fewer than `min_frames`
        of them move (a library whose demonstrations stand still, or that has no actions)."""
        if events.shape[1] <= n_sensors:
            return None
        reference = moving_speed(action_speeds(scaler, events, n_sensors), moving_floor, min_frames)
        if reference is None:
            return None
        return cls(reference, float(moving_floor), int(min_frames), (float(bounds[0]), float(bounds[1])),
                   float(tolerance))  # fmt: skip

    def speed_ratio(self, scaler: ChannelScaler, events: np.ndarray, n_sensors: int) -> float | None:
        """A log's mean moving speed over the demonstrations'; None where too few of its frames move."""
        own = moving_speed(action_speeds(scaler, events, n_sensors), self.moving_floor, self.min_frames)
        return None if own is None else own / self.reference

    def pace(self, scaler: ChannelScaler, events: np.ndarray, n_sensors: int) -> float | None:
        """A log's pace against the demonstrations' (its speed ratio less the tolerance, bounded); None
        where too few of its frames move."""
        ratio = self.speed_ratio(scaler, events, n_sensors)
        return None if ratio is None else self.pace_at(ratio)

    def pace_at(self, ratio: float) -> float:
        """The pace a speed ratio is read at: less the tolerance, bounded."""
        log_ratio = np.log(ratio)
        beyond = np.sign(log_ratio) * max(abs(log_ratio) - np.log1p(self.tolerance), 0.0)
        return float(np.clip(np.exp(beyond), *self.bounds))

    def aligned(self, stream: EventStream, scaler: ChannelScaler) -> EventStream:
        """The stream (raw, in the scaler's channel order) with its actions divided by its pace; as it is
        where its pace cannot be measured or is 1."""
        pace = self.pace(scaler, stream.events, len(stream.sensor_names))
        if pace is None or pace == 1.0:
            return stream
        return dataclasses.replace(stream, y=stream.y / pace)

    def to_dict(self) -> dict:
        return {"reference": self.reference, "moving_floor": self.moving_floor, "min_frames": self.min_frames,
                "bounds": list(self.bounds), "tolerance": self.tolerance}  # fmt: skip

    @classmethod
    def from_dict(cls, entry: Mapping) -> PaceAlignment:
        """Raises BrecError on anything but the five fields, of their types and in range."""
        if not isinstance(entry, Mapping) or set(entry) != set(FIELDS):
            raise BrecError(f"pace alignment must be {{{', '.join(FIELDS)}}}")
        bounds = entry["bounds"]
        if not (isinstance(bounds, list) and len(bounds) == 2 and all(is_finite_number(b) for b in bounds)):
            raise BrecError(
                f"pace alignment bounds must be a list of two numbers, got {reprlib.repr(bounds)}"
            )
        for name in ("reference", "moving_floor", "tolerance"):
            if not is_finite_number(entry[name]):
                raise BrecError(f"pace alignment {name} must be a number, got {reprlib.repr(entry[name])}")
        return cls(float(entry["reference"]), float(entry["moving_floor"]), entry["min_frames"],
                   (float(bounds[0]), float(bounds[1])), float(entry["tolerance"]))  # fmt: skip
