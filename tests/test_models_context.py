"""Context-Comparison: it sees what a single event cannot (turn alternation over seconds), and round-trips."""

from __future__ import annotations

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from brec_inspect.models.context import ContextComparison
from brec_inspect.models.window_features import window_features
from brec_inspect.stream import EventStream, StreamSource

RATE = 10.0
LEFT, RIGHT = (0.3, 0.7), (0.7, 0.3)


def turning_stream(n: int, period_s: float | None, seed: int) -> EventStream:
    """Four sensors at one noisy level throughout; wheels turning left steadily (`period_s` None) or
    alternating left and right every `period_s` seconds, starting left."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    left = np.ones(n, dtype=bool) if period_s is None else (np.floor(t / period_s) % 2 == 0)
    y = np.where(left[:, None], LEFT, RIGHT) + rng.normal(0, 0.01, (n, 2))
    x = 0.4 + rng.normal(0, 0.03, (n, 4))
    return EventStream(t, np.clip(x, 0, 1), np.clip(y, 0, 1), ("a", "b", "c", "d"), ("left", "right"),
                       StreamSource("hand-made", "test"))  # fmt: skip


@pytest.fixture(scope="module")
def model() -> ContextComparison:
    demos = {"ALTERNATE": [turning_stream(2000, 4.0, 1)], "STEADY": [turning_stream(2000, None, 2)]}
    return ContextComparison(epochs=15, copies=2).fit(demos)


def test_alternating_turns_are_told_from_one_steady_turn_even_while_turning_the_same_way(model):
    # another operator: slower alternation, other noise. Judged only on the frames that turn left, which
    # one event of either skill shows alike (same sensor levels, same wheel commands).
    test = turning_stream(1500, 6.0, 3)
    activity = model.activity(test)
    assert activity.shape == (1500, 2) and np.all((activity >= 0) & (activity <= 1))
    inner = (test.time_s > 6) & (test.time_s < test.time_s[-1] - 6)
    turning_left = test.y[:, 0] < test.y[:, 1]
    frames = inner & turning_left
    assert np.mean(np.argmax(activity[frames], axis=1) == 0) >= 0.9
    steady = model.activity(turning_stream(800, None, 4))
    assert np.mean(np.argmax(steady, axis=1) == 1) >= 0.9


def test_window_features_count_turn_alternation():
    alternating = turning_stream(600, 2.0, 5)
    steady = turning_stream(600, None, 6)
    median = np.array([0.5, 0.5, 0.0])
    for_alt = window_features(alternating.x, alternating.y, RATE, (12.0,), median)
    for_steady = window_features(steady.x, steady.y, RATE, (12.0,), median)
    n_channels = 6
    flip_rate = slice(2 * n_channels, 2 * n_channels + 3)  # after the means and spreads
    # a change every 2 s is 0.5 per second, in the middle of the stream
    assert for_alt[300, flip_rate][2] == pytest.approx(0.5, abs=0.1)
    assert for_steady[300, flip_rate][2] == 0.0


def test_state_round_trips_and_is_checked(model):
    again = ContextComparison.from_state(model.skills_, model.state_arrays())
    probe = turning_stream(300, 3.0, 7)
    np.testing.assert_allclose(again.activity(probe), model.activity(probe))
    arrays = model.state_arrays()
    with pytest.raises(BrecError, match="lacks"):
        ContextComparison.from_state(
            model.skills_, {k: v for k, v in arrays.items() if k != "context/turn_median"}
        )
    with pytest.raises(BrecError, match="does not fit"):
        ContextComparison.from_state(("A", "B", "C"), arrays)
