"""The event stream's operations against values worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from brec_inspect.errors import BrecError, LogReadError
from brec_inspect.scaling import ChannelScaler
from brec_inspect.stream import EventStream, StreamSource, resample, validate, with_lags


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


def test_scaler_is_the_empirical_cdf_of_the_training_values_and_counts_clipping():
    train = make_stream([0, 1, 2], [[0, 10], [5, 20], [10, 30]])
    scaler = ChannelScaler.fit([train])
    assert scaler.low.tolist() == [0, 10] and scaler.high.tolist() == [10, 30]
    log = make_stream([0, 1], [[5, 40], [-5, 15]])
    scaled, clipped = scaler.transform(log)
    # each training value holds a third of the 1025 knots: 0 → knots 0..341 (mean level 170.5/1024),
    # 5 → 342..682 (512/1024), 10 → 683..1024 (853.5/1024); 15 lies halfway between 10 and 20
    low, mid, high = 170.5 / 1024, 0.5, 853.5 / 1024
    np.testing.assert_allclose(scaled.x, [[mid, high], [low, (low + mid) / 2]])
    assert clipped == 2


def test_scaling_does_not_depend_on_the_unit():
    rng = np.random.default_rng(0)
    train = rng.integers(0, 300, (3000, 3)).astype(float)
    log = rng.integers(0, 300, (500, 3)).astype(float)
    times = np.arange(3000) / 10
    scaled = ChannelScaler.fit([make_stream(times, train)]).transform(make_stream(times[:500], log))[0].x

    def in_other_unit(v: np.ndarray) -> np.ndarray:  # any increasing map: an offset, a gain, a curve
        return 0.06 * np.log1p(v) ** 1.5 + 3.0

    other = ChannelScaler.fit([make_stream(times, in_other_unit(train))])
    np.testing.assert_allclose(other.transform(make_stream(times[:500], in_other_unit(log)))[0].x, scaled)
    # a decreasing unit (a range in metres for a reflected-light count) reverses the order
    flipped = ChannelScaler.fit([make_stream(times, 1.0 / (train + 1))])
    reversed_ = flipped.transform(make_stream(times[:500], 1.0 / (log + 1)))[0].x
    np.testing.assert_allclose(reversed_, 1 - scaled, atol=2e-3)


def test_scaler_round_trips_through_a_dict_and_refuses_other_channels():
    scaler = ChannelScaler.fit([make_stream([0, 1], [[0, 1], [2, 3]])])
    again = ChannelScaler.from_dict(scaler.to_dict())
    np.testing.assert_array_equal(again.low, scaler.low)
    np.testing.assert_array_equal(again.knots, scaler.knots)
    with pytest.raises(BrecError, match="do not match"):
        again.transform(make_stream([0], [[1, 2]], names=("p", "q")))


def test_a_scaler_without_knots_scales_min_max_as_older_libraries_were_trained():
    old = ChannelScaler.from_dict({"channel_names": ["s0", "s1"], "low": [0, 10], "high": [10, 30]})
    assert not old.is_quantile
    scaled, clipped = old.transform(make_stream([0, 1], [[5, 40], [-5, 15]]))
    np.testing.assert_allclose(scaled.x, [[0.5, 1.0], [0.0, 0.25]])
    assert clipped == 2


def test_constant_channel_scales_without_dividing_by_zero():
    scaler = ChannelScaler.fit([make_stream([0, 1], [[3], [3]])])
    scaled, _ = scaler.transform(make_stream([0], [[3]]))
    assert scaled.x.tolist() == [[0.5]]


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
