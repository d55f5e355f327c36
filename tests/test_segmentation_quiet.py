"""Quiet frames and holds: how long a segment goes on into nothing in sight (segmentation/quiet.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from brec_inspect.interpretations import interpret
from brec_inspect.segmentation import SegmentationParams, segment_activity
from brec_inspect.segmentation.quiet import HOLD_QUANTILE, hold_quiet, hold_seconds, quiet_runs

SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
RATE = 10.0


def test_quiet_runs_are_the_runs_of_true() -> None:
    assert quiet_runs(np.array([1, 1, 0, 0, 1, 0, 1, 1, 1], dtype=bool)) == [(0, 2), (4, 5), (6, 9)]
    assert quiet_runs(np.zeros(4, dtype=bool)) == []
    assert quiet_runs(np.ones(3, dtype=bool)) == [(0, 3)]


def test_hold_seconds_is_a_percentile_of_the_quiet_run_lengths() -> None:
    runs = [np.array([1] * n + [0], dtype=bool) for n in (2, 4, 6, 8, 10)]
    expected = np.percentile([2, 4, 6, 8, 10], HOLD_QUANTILE) / RATE
    assert hold_seconds(runs, RATE) == pytest.approx(expected)
    assert hold_seconds([np.zeros(5, dtype=bool)], RATE) == 0.0


def test_only_the_segment_in_progress_holds_and_only_for_its_time() -> None:
    activity = np.array([[0.9, 0.1], [0.9, 0.1], [0.2, 0.8], [0.2, 0.8], [0.2, 0.8], [0.5, 0.5]])
    states = np.array([0, 0, 1, 1, 1, 1])
    quiet = np.array([False, False, True, True, True, False])
    held = hold_quiet(activity, states, quiet, hold_frames=[2, 0])
    np.testing.assert_array_equal(held[:, 0], [0.9, 0.9, 0.8, 0.8, 0.2, 0.5])  # skill 0 holds 2 frames
    np.testing.assert_array_equal(held[:, 1], activity[:, 1])
    assert activity[2, 0] == 0.2  # the input is left as it was
    unknown = hold_quiet(activity, np.array([2, 2, 1, 1, 1, 1]), quiet, hold_frames=[2, 0])
    np.testing.assert_array_equal(unknown, activity)  # `unknown` (state 2) holds nothing
    at_start = hold_quiet(activity, states, np.array([True, True, False, False, False, False]), [2, 2])
    np.testing.assert_array_equal(at_start, activity)  # a quiet run at the log's start follows nothing


def slalom_end_activity() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """SLALOM for 20 s; then nothing in sight for 10 s, where open floor reads a little more as AVOID
    than as SLALOM and, at 24 s, a 1-s turn reads as FRW (the approach to the right wall); FRW along
    the wall from 30 s. The truth (as in the simulator): SLALOM until 24 s."""
    n = 500
    activity = np.full((n, len(SKILLS)), 0.1)
    activity[:200, SKILLS.index("SLALOM")] = 0.9
    activity[200:300, SKILLS.index("AVOID")] = 0.9
    activity[200:300, SKILLS.index("SLALOM")] = 0.8
    activity[240:250, SKILLS.index("FRW")] = 0.9
    activity[240:250, SKILLS.index("AVOID")] = 0.4
    activity[240:250, SKILLS.index("SLALOM")] = 0.4
    activity[300:, SKILLS.index("FRW")] = 0.9
    quiet = np.zeros(n, dtype=bool)
    quiet[200:300] = True
    return activity, np.arange(n) / RATE, quiet


def test_a_hold_keeps_the_slalom_until_the_approach_turn() -> None:
    activity, time_s, quiet = slalom_end_activity()
    hold_s = [0.0, 0.0, 0.0, 0.0, 4.0]  # SLALOM may hold 4 s of nothing in sight
    params = SegmentationParams(lead_in_s=8.0, lead_in_min_evidence_s=15.0)
    without = segment_activity(activity, SKILLS, time_s, params, quiet=quiet)
    assert [(s.skill, s.start_s) for s in without.segments] == [("SLALOM", 0.0), ("FRW", 22.0)]  # 8-s lead-in
    held = segment_activity(activity, SKILLS, time_s, params, quiet=quiet, hold_s=hold_s)
    assert [(s.skill, s.start_s) for s in held.segments] == [("SLALOM", 0.0), ("FRW", 24.0)]
    off = dataclasses.replace(params, quiet_hold=False)
    assert (
        segment_activity(activity, SKILLS, time_s, off, quiet=quiet, hold_s=hold_s).segments
        == without.segments
    )
    assert segment_activity(activity, SKILLS, time_s, params, hold_s=hold_s).segments == (
        segment_activity(activity, SKILLS, time_s, params).segments
    )  # no quiet frames: nothing to hold
    with pytest.raises(BrecError, match="hold times for 5 skills"):
        segment_activity(activity, SKILLS, time_s, params, quiet=quiet, hold_s=[1.0])


def test_interpretations_are_ranked_on_the_held_activity_best_first() -> None:
    activity, time_s, quiet = slalom_end_activity()
    hold_s = [0.0, 0.0, 0.0, 0.0, 4.0]
    ranked = interpret(activity, SKILLS, time_s, quiet=quiet, hold_s=hold_s)
    best = segment_activity(activity, SKILLS, time_s, quiet=quiet, hold_s=hold_s)
    assert ranked[0].segments == best.segments
    assert [r.score for r in ranked] == sorted((r.score for r in ranked), reverse=True)
