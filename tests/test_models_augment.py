"""Context-Comparison's training augmentation (brec_inspect/models/augment.py): another operator's pace and
another sensor falloff, and the scaled standstill the pace is measured from."""

import dataclasses

import numpy as np
import pytest

from brec_inspect.models.augment import Augmentation, augmented, falloff, time_warp
from brec_inspect.scaling import ChannelScaler
from brec_inspect.stream import EventStream, StreamSource

STILL = Augmentation(
    sensor_gain=(1.0, 1.0), sensor_offset=0.0, response_shape=(1.0, 1.0), noise=0.0, spike_rate=0.0,
    action_offset=0.0, speed=(1.0, 1.0), delay_s=0.0,
)  # fmt: skip
"""An augmentation that changes nothing, for one variation at a time."""


def test_another_falloff_keeps_rest_and_the_ends_and_the_order_of_readings():
    rest = np.array([0.05, 0.95])  # a count that rises with nearness, a range that falls with it
    x = np.column_stack([np.linspace(0.0, 1.0, 101), np.linspace(1.0, 0.0, 101)])
    out = falloff(x, rest, 2.0, 1.5)
    assert out[[0, 100], 0] == pytest.approx([0.0, 1.0]) and out[[0, 100], 1] == pytest.approx([1.0, 0.0])
    at_rest = falloff(rest[None, :], rest, 2.0, 1.5)
    assert at_rest == pytest.approx(rest[None, :])
    assert np.all(np.diff(out[:, 0]) >= 0) and np.all(np.diff(out[:, 1]) <= 0)
    assert not np.allclose(out, x)
    # a reading in sight stays on its side of rest
    assert np.all((out[:, 0] >= rest[0]) == (x[:, 0] >= rest[0]))


def test_a_falloff_of_power_one_is_a_power_of_the_signal():
    x = np.linspace(0.0, 1.0, 11)[:, None]
    assert falloff(x, np.zeros(1), 1.7, 1.0) == pytest.approx(x**1.7)
    assert falloff(x, np.zeros(1), 1.0, 1.0) == pytest.approx(x)


def test_another_pace_scales_the_actions_about_standstill_and_reads_the_stream_as_fast():
    n, rate = 200, 10.0
    x = np.tile(np.linspace(0.1, 0.9, n)[:, None], (1, 2))
    y = np.column_stack([np.full(n, 0.6), np.full(n, 0.45)])
    standstill = np.array([0.4, 0.5])
    faster = dataclasses.replace(STILL, operator_gain=(1.5, 1.5))
    x_new, y_new = augmented(x, y, rate, faster, np.random.default_rng(0), standstill)
    assert y_new[0] == pytest.approx(standstill + 1.5 * (y[0] - standstill))
    assert len(x_new) == pytest.approx(n / 1.5, abs=2)
    assert x_new[-1, 0] == pytest.approx(x[-1, 0], abs=0.01)  # the whole demonstration, sooner
    same_x, same_y = augmented(x, y, rate, STILL, np.random.default_rng(0), standstill)
    assert len(same_x) == n - 1  # read up to the last frame's start
    assert np.array_equal(same_x, x[: n - 1]) and np.array_equal(same_y, y[: n - 1])


def test_a_slow_pace_reads_the_whole_stream_in_more_frames():
    aug = dataclasses.replace(STILL, speed=(0.7, 1.4))
    for pace in (0.5, 0.625, 2.0):
        index = time_warp(500, 10.0, aug, np.random.default_rng(3), pace=pace)
        assert index[-1] >= 500 - 1 - 2 * 1.4 * pace  # to the end, whatever the speeds drawn
        assert np.all(np.diff(index) >= 0)
    even = time_warp(500, 10.0, STILL, np.random.default_rng(3), pace=0.5)
    assert len(even) == pytest.approx(2 * 499, abs=2)


def test_the_default_augmentation_draws_no_pace_and_no_falloff():
    """Off by default, without a random draw: the default library is the file it was before they existed
    (tests/test_library.py regenerates it); a pace or a falloff on changes the variation."""
    rng_x = np.random.default_rng(7)
    x, y = rng_x.random((300, 3)), rng_x.random((300, 2))
    plain = augmented(x, y, 10.0, Augmentation(), np.random.default_rng(1))
    again = augmented(x, y, 10.0, Augmentation(operator_gain=(1.0, 1.0)), np.random.default_rng(1))
    assert all(np.array_equal(a, b) for a, b in zip(plain, again, strict=True))
    for changed in (Augmentation(operator_gain=(0.8, 1.25)), Augmentation(falloff_power=(0.5, 2.0))):
        other = augmented(x, y, 10.0, changed, np.random.default_rng(1))
        assert plain[0].shape != other[0].shape or not np.array_equal(plain[0], other[0])


def test_standstill_is_where_a_raw_zero_scales_to():
    stream = EventStream(
        time_s=np.arange(3) / 10.0, x=np.array([[0.0], [10.0], [20.0]]),
        y=np.array([[-3.0, 0.0], [5.0, 0.04], [1.0, 0.02]]), sensor_names=("ir",),
        action_names=("left", "linear_x"), source=StreamSource(path="made.csv", format="csv"),
    )  # fmt: skip
    scaler = ChannelScaler.fit([stream], quantile=False)
    assert scaler.zero_levels() == pytest.approx([0.0, 0.375, 0.0])
