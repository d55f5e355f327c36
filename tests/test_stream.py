"""The event stream's operations against values worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from brec_inspect.errors import BrecError, LogReadError
from brec_inspect.stream import ChannelScaler, EventStream, StreamSource, resample, validate, with_lags


def make_stream(time_s, x, y=None, names=None) -> EventStream:
    x = np.asarray(x, dtype=float).reshape(len(time_s), -1)
    y = np.zeros((len(time_s), 0)) if y is None else np.asarray(y, dtype=float).reshape(len(time_s), -1)
    names = names or tuple(f"s{j}" for j in range(x.shape[1]))
    return EventStream(
        time_s=np.asarray(time_s, dtype=float), x=x, y=y, sensor_names=tuple(names),
        action_names=tuple(f"a{j}" for j in range(y.shape[1])), source=StreamSource("mem", "test"),
    )  # fmt: skip


def test_resample_holds_the_last_value_on_a_fixed_clock():
    # samples at 0, 0.25, 0.31, 0.72 s; a 10 Hz clock reads the latest sample at or before each tick
    stream = make_stream([0.0, 0.25, 0.31, 0.72], [1, 2, 3, 4])
    out = resample(stream, rate_hz=10)
    np.testing.assert_allclose(out.time_s, np.arange(8) / 10)
    #               t= 0.0 0.1 0.2 0.3 0.4 0.5 0.6 0.7
    assert out.x[:, 0].tolist() == [1, 1, 1, 2, 3, 3, 3, 3]
    assert out.gaps == ()


def test_resample_rebases_time_and_keeps_the_absolute_start():
    stream = make_stream([5.0, 5.5, 6.0], [1, 2, 3])
    stream = EventStream(**{**stream.__dict__, "start_time_ns": 1_000_000_000})
    out = resample(stream, rate_hz=2)
    assert out.time_s.tolist() == [0.0, 0.5, 1.0]
    assert out.x[:, 0].tolist() == [1, 2, 3]
    assert out.start_time_ns == 6_000_000_000


def test_gaps_longer_than_the_limit_are_reported_not_hidden():
    stream = make_stream([0.0, 0.1, 3.1, 3.2], [1, 2, 3, 4])
    out = resample(stream, rate_hz=10, max_gap_s=1.0)
    assert [(g.start_s, g.end_s) for g in out.gaps] == [(0.1, 3.1)]
    assert out.x[10, 0] == 2  # held through the gap, but the gap is listed


def test_scaler_maps_training_range_to_unit_interval_and_counts_clipping():
    train = make_stream([0, 1, 2], [[0, 10], [5, 20], [10, 30]])
    scaler = ChannelScaler.fit([train])
    assert scaler.low.tolist() == [0, 10] and scaler.high.tolist() == [10, 30]
    log = make_stream([0, 1], [[5, 40], [-5, 15]])
    scaled, clipped = scaler.transform(log)
    # (5-0)/10 = 0.5; (40-10)/20 = 1.5 -> 1; (-5-0)/10 = -0.5 -> 0; (15-10)/20 = 0.25
    np.testing.assert_allclose(scaled.x, [[0.5, 1.0], [0.0, 0.25]])
    assert clipped == 2


def test_scaler_round_trips_through_a_dict_and_refuses_other_channels():
    scaler = ChannelScaler.fit([make_stream([0, 1], [[0, 1], [2, 3]])])
    again = ChannelScaler.from_dict(scaler.to_dict())
    np.testing.assert_array_equal(again.low, scaler.low)
    with pytest.raises(BrecError, match="do not match"):
        again.transform(make_stream([0], [[1, 2]], names=("p", "q")))


def test_constant_channel_scales_without_dividing_by_zero():
    scaler = ChannelScaler.fit([make_stream([0, 1], [[3], [3]])])
    scaled, _ = scaler.transform(make_stream([0], [[3]]))
    assert scaled.x.tolist() == [[0.0]]


def test_lags_and_differences_are_appended_to_x():
    stream = make_stream([0, 1, 2, 3], [1, 3, 6, 10])
    out = with_lags(stream, lags=(1, 2), differences=True)
    assert out.sensor_names == ("s0", "s0[t-1]", "s0[t-2]", "d_s0")
    assert out.x[:, 1].tolist() == [1, 1, 3, 6]
    assert out.x[:, 2].tolist() == [1, 1, 1, 3]
    assert out.x[:, 3].tolist() == [0, 2, 3, 4]


def test_validate_names_the_channel_and_sample_of_a_nan():
    stream = make_stream([0, 1, 2], [1, np.nan, 3])
    with pytest.raises(LogReadError, match=r"'s0' is nan at sample 1"):
        validate(stream)


def test_validate_refuses_time_going_backwards():
    with pytest.raises(LogReadError, match="backwards at sample 2"):
        validate(make_stream([0, 1, 0.5], [1, 2, 3]))


def test_slice_rebases_time():
    stream = make_stream([0, 1, 2, 3], [1, 2, 3, 4])
    part = stream.slice(1, 3)
    assert part.time_s.tolist() == [0, 1] and part.x[:, 0].tolist() == [2, 3]
    assert part.start_time_ns == 1_000_000_000
