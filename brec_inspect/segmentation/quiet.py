"""Quiet frames (nothing in sight) and how long a skill goes on into them.

A frame is quiet when no scaled sensor reads beyond its rest level (`rest_level`: the median over the
training demonstrations) on the side where it sees something (`sight_side`) by more than the
segmentation's tolerance, or than its own noise band where that is wider (`noise_level`, learned from the
demonstrations: a range sensor in metres spreads its "nothing in sight" over a quarter of its scale, an IR
count over a few hundredths). With nothing in sight the
recognizers can tell the skills apart only by how the robot moves, while a demonstrator keeps a skill for
a while after its geometry is out of sight (a slalom goes on past the last cone). Each skill's
demonstrations show how long: `hold_seconds` is the `HOLD_QUANTILE` percentile of their quiet runs'
lengths, and a segment of that skill may *hold* that many seconds of a quiet run that follows it
(`hold_quiet`).

Sensors that look sideways get a wider tolerance: they see a wall beside the robot from further off than
any skill follows it, so on a narrow track one is faintly in sight most of the time. Which sensors those
are is learned from the demonstrations (`side_sensor_mask`: a sensor that some skill keeps in sight
without a break for a long stretch follows something beside the robot), so no robot's layout is written
here; the library stores the result (`side_sensors`) and the user may name them instead.

This module computes from scaled demonstrations and streams; the skill library stores what it computed
(`QuietStatistics`) without importing this module.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from brec_inspect.stream import EventStream

DEFAULT_QUIET_TOLERANCE = 0.03
"""How far beyond its rest level (scaled units), on its sight side, a sensor may read on a quiet frame
(`SegmentationParams.quiet_tolerance`, chosen with `python -m bench.accuracy --tune`)."""

DEFAULT_SIDE_QUIET_TOLERANCE = 0.06
"""The same for the library's side sensors (`SegmentationParams.side_quiet_tolerance`, chosen with
`python -m bench.accuracy --tune`): a side sensor of the simulated robot reads this much above its rest
level from a wall about 4.6 cm away, twice as far as a wall follower keeps the wall."""

SIDE_RUN_SHARE = 0.1
"""A sensor looks sideways when some skill's demonstrations keep it in sight (off its rest level by more
than the quiet tolerance) without a break for at least this share of that skill's demonstration frames.
A wall follower keeps the wall beside it in sight for minutes; a sensor that looks ahead or at an angle
sees a wall for the seconds of a turn. Measured on the demonstrations of the default library and of an
independent simulator: the side sensors' longest runs are 0.11–1.0 of a skill's demonstrations, every
other sensor's at most 0.07 (docs/experiments.md, "Side sensors learned from the demonstrations")."""

NOISE_WIDTH = 3.0
"""A sensor's noise band on quiet frames: this many robust standard deviations (`noise_level`) round its
rest level; below the segmentation's tolerance it changes nothing."""

HOLD_QUANTILE = 90.0
"""The percentile of a skill's quiet-run lengths it may hold (90: as long as nine in ten of the stretches
with nothing in sight in its demonstrations); 75, 95 and 100 were measured and not kept
(docs/experiments.md, "Holds at the end of a segment")."""


def quiet_runs(quiet: np.ndarray) -> list[tuple[int, int]]:
    """(first frame, frame after the last) of each run of True in a 1-D boolean array."""
    q = np.concatenate([[False], np.asarray(quiet, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(q.astype(np.int8)))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def hold_seconds(masks: Sequence[np.ndarray], rate_hz: float) -> float:
    """How long a skill may hold a quiet run: the `HOLD_QUANTILE` percentile of the lengths (s) of the
    quiet runs in its demonstrations' quiet masks; 0 when they have none."""
    lengths = [b - a for mask in masks for a, b in quiet_runs(mask)]
    if not lengths:
        return 0.0
    return float(np.percentile(np.asarray(lengths, dtype=np.float64), HOLD_QUANTILE)) / rate_hz


def hold_quiet(
    activity: np.ndarray, states: np.ndarray, quiet: np.ndarray, hold_frames: Sequence[int]
) -> np.ndarray:
    """The activity where, for each quiet run, the skill of the segment in progress when it began
    (`states` at the frame before it) scores as well as the best skill on the run's first
    hold_frames[skill] frames. Other skills, `unknown` (state ≥ n_skills) and runs at the log's start
    are left as they are; the input is not changed."""
    held = np.array(activity, dtype=np.float64, copy=True)
    n_skills = held.shape[1]
    best = held.max(axis=1) if n_skills else np.zeros(len(held))
    for a, b in quiet_runs(quiet):
        if a == 0:
            continue
        skill = int(states[a - 1])
        if skill >= n_skills:
            continue
        stop = min(b, a + int(hold_frames[skill]))
        held[a:stop, skill] = np.maximum(held[a:stop, skill], best[a:stop])
    return held


def sensor_tolerances(
    side: np.ndarray, tolerance: float, side_tolerance: float, noise: np.ndarray | None = None
) -> np.ndarray:
    """Per sensor, how far from its rest level it may read on a quiet frame: `side_tolerance` where
    `side` (a boolean mask over the sensors) is set, `tolerance` elsewhere, and at least NOISE_WIDTH
    times its `noise` level (None: no noise band, as in libraries written before it was stored)."""
    limits = np.where(np.asarray(side, dtype=bool), float(side_tolerance), float(tolerance))
    if noise is None:
        return limits
    return np.maximum(limits, NOISE_WIDTH * np.asarray(noise, dtype=np.float64))


SIGHT_SIDE_MARGIN = 1.0 / 3.0
"""A scaled rest level below this sees something above it, one above 1 − this below it; one between
(a sensor that rests mid-range, as under the quantile scaler) is judged both ways (`sight_side`)."""


def sight_side(rest: np.ndarray) -> np.ndarray:
    """(n_sensors,) on which side of its scaled `rest` level each sensor reads when something is in
    sight: +1 above (an IR count rests near the bottom of its range and rises), −1 below (a range rests
    near its maximum and falls), 0 both (a rest level mid-range, `SIGHT_SIDE_MARGIN`). This is the side
    where the demonstrations' range reaches further from rest, as for the rest anchor
    (brec_inspect.scaling.rest_anchor), read from the scaled rest level: the scaler maps the
    demonstrations' range onto [0, 1]."""
    rest = np.asarray(rest, dtype=np.float64)
    return np.where(rest < SIGHT_SIDE_MARGIN, 1.0, np.where(rest > 1.0 - SIGHT_SIDE_MARGIN, -1.0, 0.0))


def quiet_mask(
    scaled_x: np.ndarray,
    rest: np.ndarray,
    side: np.ndarray,
    tolerance: float = DEFAULT_QUIET_TOLERANCE,
    side_tolerance: float = DEFAULT_SIDE_QUIET_TOLERANCE,
    noise: np.ndarray | None = None,
) -> np.ndarray:
    """(T,) bool: the frames of scaled sensors `scaled_x` (T × n_sensors) where no sensor reads more than
    `tolerance` beyond its `rest` level on its sight side (`sight_side`), the `side` sensors (a boolean
    mask) more than `side_tolerance`, any sensor more than its noise band where that is wider
    (`sensor_tolerances`).

    A reading beyond rest on the other side sees less than at rest, not more: a range sensor of another
    room or robot whose maximum reads further than the demonstrations' rest level (or whose rest level,
    a median, includes a faint wall) is quiet there. Judged both ways, such a sensor kept every frame of
    a metre-unit log from being quiet where the same log in IR counts was quiet half the time, and cut
    the demonstrations' quiet runs, so the holds learned from them came out a fifth as long
    (docs/experiments.md, "Quiet on the sight side only")."""
    limits = sensor_tolerances(side, tolerance, side_tolerance, noise)
    return np.all(sight_distance(scaled_x, rest) <= limits, axis=1)


def sight_distance(scaled_x: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """(T, n_sensors): how far each scaled sensor reads beyond its `rest` level towards its sight side
    (`sight_side`; negative on the other side, the absolute distance for a sensor judged both ways):
    what `quiet_mask` compares with each sensor's tolerance."""
    offset = np.asarray(scaled_x, dtype=np.float64) - np.asarray(rest, dtype=np.float64)
    toward = sight_side(rest)
    return np.where(toward == 0, np.abs(offset), toward * offset)


def quiet_frames(
    scaled: EventStream,
    rest: np.ndarray | None,
    side: np.ndarray,
    tolerance: float,
    side_tolerance: float,
    noise: np.ndarray | None = None,
) -> np.ndarray | None:
    """`quiet_mask` of a scaled stream, or None when there is no rest level (a library file without one)
    or the tolerance is 0 (the segmentation then treats no frame as quiet)."""
    if rest is None or tolerance <= 0:
        return None
    return quiet_mask(scaled.x, rest, side, tolerance, side_tolerance, noise)


def side_sensor_mask(
    scaled: Mapping[str, Sequence[EventStream]],
    rest: np.ndarray,
    noise: np.ndarray | None = None,
    tolerance: float = DEFAULT_QUIET_TOLERANCE,
    share: float = SIDE_RUN_SHARE,
) -> np.ndarray:
    """(n_sensors,) bool: the sensors that look sideways, learned from the scaled demonstrations ({skill:
    [stream, ...]}) and the sensors' `rest` and `noise` levels: those that some skill keeps in sight
    without a break for at least `share` of its demonstrations' frames (see SIDE_RUN_SHARE). In sight
    means off the rest level by more than `tolerance` (or the sensor's noise band, where wider) on one
    side (above for an IR reading, below for a range): a sensor that sees nothing but its own noise
    crosses its rest level all the time and is never in sight long."""
    limits = sensor_tolerances(np.zeros(len(rest), dtype=bool), tolerance, tolerance, noise)
    side = np.zeros(len(rest), dtype=bool)
    for streams in scaled.values():
        frames = sum(stream.n_samples for stream in streams)
        for stream in streams:
            offset = np.asarray(stream.x, dtype=np.float64) - rest
            for j in np.flatnonzero(~side):
                for in_sight in (offset[:, j] > limits[j], offset[:, j] < -limits[j]):
                    runs = quiet_runs(in_sight)
                    if runs and max(b - a for a, b in runs) >= share * frames:
                        side[j] = True
    return side


def rest_level(scaled_demonstrations: Iterable[EventStream]) -> np.ndarray:
    """(n_sensors,) what each scaled sensor reads with nothing in sight: its median over all the
    demonstrations' samples (most sensors see nothing most of the time, whatever the skill: an IR
    sensor's noise floor, a range sensor's maximum)."""
    return np.median(np.vstack([stream.x for stream in scaled_demonstrations]), axis=0)


def noise_level(scaled: Mapping[str, Sequence[EventStream]], rest: np.ndarray) -> np.ndarray:
    """(n_sensors,) each scaled sensor's noise round its `rest` level: a robust standard deviation
    (1.4826 × the median distance from rest) in the skill whose demonstrations keep that sensor quietest.
    Over all demonstrations a sensor beside a followed wall is off rest a third of the time or more; in
    one skill or another every sensor sees nothing most of the time, and there its spread is its noise."""
    spreads = [
        np.median(np.abs(np.vstack([stream.x for stream in streams]) - rest), axis=0)
        for streams in scaled.values()
        if any(stream.n_samples for stream in streams)
    ]
    if not spreads:
        return np.zeros(len(rest))
    return 1.4826 * np.min(np.vstack(spreads), axis=0)


@dataclass(frozen=True)
class QuietStatistics:
    """What a skill library keeps for the quiet frames: the sensors' `rest` level and `noise` level and,
    per skill in order, how long (s) its segments may hold a quiet run that follows them
    (`hold_seconds`)."""

    rest: np.ndarray
    hold_s: tuple[float, ...]
    noise: np.ndarray
    side: np.ndarray
    """(n_sensors,) bool: the side sensors the holds were measured with (given, or learned)."""


def quiet_statistics(
    scaled: Mapping[str, Sequence[EventStream]], side: np.ndarray | None, rate_hz: float
) -> QuietStatistics:
    """The quiet statistics of a library's scaled training demonstrations ({skill: [stream, ...]}, on the
    library clock), at the default quiet tolerances; `side`: the side sensors' mask (None: learned,
    `side_sensor_mask`)."""
    rest = rest_level(stream for streams in scaled.values() for stream in streams)
    noise = noise_level(scaled, rest)
    if side is None:
        side = side_sensor_mask(scaled, rest, noise)
    hold = tuple(
        hold_seconds([quiet_mask(stream.x, rest, side, noise=noise) for stream in streams], rate_hz)
        for streams in scaled.values()
    )
    return QuietStatistics(rest, hold, noise, np.asarray(side, dtype=bool))
