"""Quiet frames and holds: how long a segment goes on into nothing in sight (segmentation/quiet.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from brec_inspect.interpretations import interpret
from brec_inspect.segmentation import SegmentationParams, segment_activity
from brec_inspect.segmentation.quiet import (
    HOLD_QUANTILE,
    NOISE_WIDTH,
    hold_quiet,
    hold_seconds,
    noise_level,
    quiet_mask,
    quiet_runs,
    rest_level,
    side_sensor_mask,
    sight_side,
)
from brec_inspect.stream import EventStream, StreamSource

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


def _scaled(x: np.ndarray) -> EventStream:
    n = len(x)
    names = tuple(f"s{j}" for j in range(x.shape[1]))
    return EventStream(
        time_s=np.arange(n) / RATE, x=x, y=np.zeros((n, 2)), sensor_names=names,
        action_names=("left", "right"), source=StreamSource("test", "hand-made"),
    )  # fmt: skip


def _demonstrations(seed: int = 0, noise: tuple[float, ...] = (0.005,) * 4) -> dict[str, list[EventStream]]:
    """Four sensors: 0 beside the robot on the left, 1 ahead, 2 beside on the right, 3 ahead at an angle
    (IR-like: nothing in sight reads 0.1, a wall more). FOLLOW_LEFT keeps a wall beside sensor 0 for its
    whole demonstration; TURNS sees walls ahead now and then, for two seconds at a time; FOLLOW_RIGHT is
    sensor 2's. Each sensor has its own noise."""
    rng = np.random.default_rng(seed)
    n = 600

    def floor() -> np.ndarray:
        return 0.1 + rng.normal(0, noise, (n, 4))

    left, turns, right = floor(), floor(), floor()
    left[:, 0] += 0.5 + 0.05 * np.sin(np.arange(n) / 9)
    right[:, 2] += 0.4
    for start in range(40, n - 40, 90):
        turns[start : start + 20, 1] += 0.6
        turns[start + 5 : start + 25, 3] += 0.3
    return {"FOLLOW_LEFT": [_scaled(left)], "TURNS": [_scaled(turns)], "FOLLOW_RIGHT": [_scaled(right)]}


def test_side_sensors_are_the_ones_a_skill_keeps_in_sight_for_long() -> None:
    demos = _demonstrations()
    rest = rest_level(s for streams in demos.values() for s in streams)
    side = side_sensor_mask(demos, rest, noise_level(demos, rest))
    np.testing.assert_array_equal(side, [True, False, True, False])
    # A range sensor reads less, not more, when a wall is near: the same sensors, mirrored.
    mirrored = {k: [dataclasses.replace(s, x=1.0 - s.x) for s in v] for k, v in demos.items()}
    rest_m = rest_level(s for streams in mirrored.values() for s in streams)
    np.testing.assert_array_equal(side_sensor_mask(mirrored, rest_m, noise_level(mirrored, rest_m)), side)
    # A sensor that sees only its own wide noise crosses its rest level all the time: never a side sensor.
    noisy = _demonstrations(noise=(0.005, 0.005, 0.005, 0.2))
    rest_n = rest_level(s for streams in noisy.values() for s in streams)
    assert not side_sensor_mask(noisy, rest_n, noise_level(noisy, rest_n))[3]


def test_the_noise_band_is_each_sensors_own_spread_where_it_sees_nothing() -> None:
    demos = _demonstrations(noise=(0.005, 0.01, 0.02, 0.08))
    rest = rest_level(s for streams in demos.values() for s in streams)
    noise = noise_level(demos, rest)
    # The spread where the sensor sees nothing (the wall follower's own sensor is ignored: in another
    # skill it rests), within sampling error.
    np.testing.assert_allclose(noise, [0.005, 0.01, 0.02, 0.08], rtol=0.25)
    # A frame at rest on every sensor but 1.5 σ off on the noisiest one is quiet with the noise band,
    # not at the fixed tolerance alone.
    frame = rest + np.array([0, 0, 0, 1.5 * 0.08])
    side = np.zeros(4, dtype=bool)
    assert not quiet_mask(frame[None, :], rest, side, 0.03, 0.06)[0]
    assert quiet_mask(frame[None, :], rest, side, 0.03, 0.06, noise)[0]
    assert NOISE_WIDTH > 1.5  # what the frame above relies on


def test_a_sensor_breaks_quiet_only_on_the_side_where_it_sees_something() -> None:
    # Sensor 0 rests low and rises when something is near (IR counts), sensor 1 rests high and falls
    # (a range in metres), sensor 2 rests mid-range (judged both ways).
    rest = np.array([0.05, 0.85, 0.5])
    np.testing.assert_array_equal(sight_side(rest), [1.0, -1.0, 0.0])
    side = np.zeros(3, dtype=bool)
    frames = rest + np.array(
        [
            [0.0, 0.0, 0.0],  # at rest
            [0.2, 0.0, 0.0],  # something before the IR sensor
            [-0.04, 0.0, 0.0],  # the IR sensor below its rest level: sees less
            [0.0, -0.2, 0.0],  # something before the range sensor
            [0.0, 0.14, 0.0],  # the range sensor reads further than its rest level: sees less
            [0.0, 0.0, 0.2],  # the mid-range sensor off rest upwards
            [0.0, 0.0, -0.2],  # and downwards
        ]
    )
    np.testing.assert_array_equal(
        quiet_mask(frames, rest, side, 0.03, 0.06), [True, False, True, False, True, False, False]
    )
    # The same sensors in the other unit (mirrored): the same quiet frames.
    np.testing.assert_array_equal(
        quiet_mask(1.0 - frames, 1.0 - rest, side, 0.03, 0.06), quiet_mask(frames, rest, side, 0.03, 0.06)
    )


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
