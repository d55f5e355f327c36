"""Quiet frames (nothing in sight) and how long a skill goes on into them.

A frame is quiet when every sensor reads its rest level (`SkillLibrary.sensor_rest`). With nothing in
sight the recognizers cannot tell the skills apart by what the robot sees, only by how it moves, and the
simulated truth, like a demonstrator, keeps a skill for a while after its geometry is out of sight: the
slalom ends 12–17 cm past the last cone, after the turn back to the line. Each skill's own demonstrations
show how long it goes on with nothing in sight (a slalom between cones, AVOID between obstacles), so the
library records, per skill, the `HOLD_QUANTILE` percentile of the lengths of its demonstrations' quiet runs,
and a segment of that skill may *hold* the first that many seconds of a quiet run that follows it.

Sensors that look sideways (the Khepera's ir0 and ir5, `SkillLibrary.side_sensors`) get a wider
tolerance. They see a wall beside the robot from further off than any skill follows it, and on a narrow
track one is faintly in sight most of the time. Counting that faint reading as "something in sight"
made the slalom's lead-out (straight on past the last cone, a side wall a few centimetres off) not
quiet, so no hold applied and SLALOM ended 3–8 s early.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from brec_inspect.importers.csv_khepera import CANONICAL_SENSORS

DEFAULT_QUIET_TOLERANCE = 0.03
"""How near its rest level (scaled units) every sensor must read for a frame to be quiet (measured with
bench/accuracy.py --tune; `SegmentationParams.quiet_tolerance`)."""

DEFAULT_SIDE_QUIET_TOLERANCE = 0.06
"""The same for the library's side sensors (measured with bench/accuracy.py --tune;
`SegmentationParams.side_quiet_tolerance`). A simulated Khepera side sensor reads this much above its
rest level from a wall about 4.6 cm away. A wall follower keeps the wall about 2 cm from it, where the
sensor reads about 0.5."""

KHEPERA_SIDE_SENSORS: tuple[str, ...] = ("ir0", "ir5")
"""Of the Khepera's eight IR channels as the importers name them (`CANONICAL_SENSORS`: 0 left … 5 right,
6–7 rear), the two that point straight left and straight right (±90°)."""


def default_side_sensors(sensor_names: Sequence[str]) -> tuple[str, ...]:
    """The side sensors a library gets unless told otherwise: the Khepera's ir0 and ir5 for a log with
    exactly the Khepera's eight IR channels, none for any other robot (which sensors look sideways is
    not something the data says; `brec-inspect train --side-sensors` names them)."""
    return KHEPERA_SIDE_SENSORS if sorted(sensor_names) == sorted(CANONICAL_SENSORS) else ()


def sensor_tolerances(side: np.ndarray, tolerance: float, side_tolerance: float) -> np.ndarray:
    """Per sensor, how far from its rest level it may read on a quiet frame: `side_tolerance` where
    `side` (a boolean mask over the sensors) is set, `tolerance` elsewhere."""
    return np.where(np.asarray(side, dtype=bool), float(side_tolerance), float(tolerance))


HOLD_QUANTILE = 90.0
"""The percentile of a skill's quiet-run lengths it may hold (90: as long as nine in ten of the stretches
with nothing in sight in its demonstrations). Measured on the tuning tasks against 50, 75, 95 and 100.
With the side sensors it was measured again on the 30 tuning tasks: F1 0.857 / 0.901 / 0.903 / 0.660 at
75 / 90 / 95 / 100. A gain of 0.002 is within noise, and 95 is worse on the reporting draw (README)."""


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
