"""β-Comparison: the turning-rate distance by hand, an exact controller, and trained controllers."""

from __future__ import annotations

import numpy as np
import pytest

from brec_inspect.models.beta import BetaComparison, action_distance, wheel_pair
from brec_inspect.models.nets import NetWeights
from brec_inspect.stream import EventStream, StreamSource

SENSORS = ("ir0", "ir1", "ir2")


def _stream(x: np.ndarray, y: np.ndarray, actions=("left", "right")) -> EventStream:
    return EventStream(np.arange(len(x)) / 10.0, x, y, SENSORS, tuple(actions), StreamSource("mem", "test"))


@pytest.mark.parametrize(
    ("names", "pair"),
    [
        (("left", "right"), (0, 1)),
        (("right", "left"), (1, 0)),
        (("motor_l", "motor_r"), (0, 1)),
        (("wheel_left", "wheel_right"), (0, 1)),
        (("l_speed", "r_speed"), (0, 1)),
        (("linear.x", "angular.z"), None),
        (("left", "right", "arm"), None),
        (("u",), None),
    ],
)
def test_wheel_pair_is_found_by_name(names, pair):
    assert wheel_pair(names) == pair


def test_turning_rate_distance_by_hand():
    predicted = np.array([[0.2, 0.6], [0.5, 0.5]])
    observed = np.array([[0.5, 0.5], [0.9, 0.1]])
    # Row 0: w = 0.6 − 0.2 = 0.4, v = 0 -> 0.4.  Row 1: w = 0, v = 0.1 − 0.9 = −0.8 -> 0.8.
    np.testing.assert_allclose(action_distance(predicted, observed, (0, 1)), [0.4, 0.8])
    # Same speed on both wheels, faster or slower, is the same turning rate: distance 0 (eq. 8).
    np.testing.assert_allclose(action_distance(np.array([[0.9, 0.9]]), np.array([[0.1, 0.1]]), (0, 1)), [0.0])
    # Without a wheel pair: the mean absolute difference, (0.3 + 0.1) / 2 and (0.4 + 0.4) / 2.
    np.testing.assert_allclose(action_distance(predicted, observed, None), [0.2, 0.4])


def _constant_controller(action: tuple[float, float]) -> NetWeights:
    """β(x) = action for every x: zero weights, the action as output bias."""
    return NetWeights(
        np.zeros((3, 5), np.float32), np.zeros(5, np.float32), np.zeros((5, 2), np.float32),
        np.asarray(action, np.float32),
    )  # fmt: skip


def test_a_controller_exact_for_one_skill_gives_full_activity():
    model = BetaComparison()
    model.skills_ = ("STRAIGHT", "RIGHT_TURN")
    model.controllers_ = [_constant_controller((0.5, 0.5)), _constant_controller((0.8, 0.2))]
    model.wheels_ = (0, 1)
    x = np.random.default_rng(0).random((20, 3))
    straight = _stream(x, np.tile([0.7, 0.7], (20, 1)))  # straight ahead, faster than the controller
    activity = model.activity(straight)
    # STRAIGHT's turning rate is exact (0 = 0); RIGHT_TURN proposes w = 0.2 − 0.8 = −0.6, so f = 0.4.
    np.testing.assert_allclose(activity[:, 0], 1.0, atol=1e-6)
    np.testing.assert_allclose(activity[:, 1], 0.4, atol=1e-6)
    hard_left = _stream(x, np.tile([0.0, 1.0], (20, 1)))  # v = 1: RIGHT_TURN differs by 1.6 -> clipped to 0
    np.testing.assert_allclose(model.activity(hard_left)[:, 1], 0.0)


def _reactive_demos(seed: int) -> dict[str, list[EventStream]]:
    """Two skills with the same sensors but opposite reactions: TOWARD turns toward ir0, AWAY from it."""
    rng = np.random.default_rng(seed)
    x = rng.random((400, 3))
    turn = 0.4 * (x[:, 0] - 0.5)
    toward = np.column_stack([0.5 - turn, 0.5 + turn])
    away = np.column_stack([0.5 + turn, 0.5 - turn])
    return {"TOWARD": [_stream(x, toward)], "AWAY": [_stream(x, away)]}


def test_trained_controllers_recognize_their_own_skill():
    demos = _reactive_demos(1)
    model = BetaComparison(epochs=15, seed=0).fit(demos)
    test = _reactive_demos(2)
    on_toward = model.activity(test["TOWARD"][0])
    on_away = model.activity(test["AWAY"][0])
    assert on_toward.shape == (400, 2)
    assert on_toward[:, 0].mean() > 0.95 and on_away[:, 1].mean() > 0.95
    assert on_toward[:, 1].mean() < on_toward[:, 0].mean() - 0.1
    assert on_away[:, 0].mean() < on_away[:, 1].mean() - 0.1


def test_training_is_deterministic_for_a_seed():
    demos = _reactive_demos(1)
    a = BetaComparison(epochs=3, seed=7).fit(demos).state_arrays()
    b = BetaComparison(epochs=3, seed=7).fit(demos).state_arrays()
    c = BetaComparison(epochs=3, seed=8).fit(demos).state_arrays()
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert any(not np.array_equal(a[k], c[k]) for k in a)


def test_actions_without_wheels_use_the_fallback_distance():
    demos = _reactive_demos(1)
    renamed = {k: [_stream(s.x, s.y, ("linear.x", "angular.z")) for s in v] for k, v in demos.items()}
    model = BetaComparison(epochs=3).fit(renamed)
    assert model.wheels_ is None
    activity = model.activity(renamed["TOWARD"][0])
    assert np.all((activity >= 0) & (activity <= 1))


def test_the_default_distance_does_not_hang_on_the_action_channels_names():
    """The same demonstrations with wheels named left/right and as an unnamed pair (a bag's array) give
    the same activity with the default distance; eq. 8 ("turning") sees the names."""
    demos = _reactive_demos(1)
    unnamed = {
        k: [_stream(s.x, s.y, ("wheel_speeds0", "wheel_speeds1")) for s in v] for k, v in demos.items()
    }
    named_model = BetaComparison(epochs=3, seed=1).fit(demos)
    unnamed_model = BetaComparison(epochs=3, seed=1).fit(unnamed)
    assert named_model.distance == "actions" and named_model.wheels_ is None
    probe = _reactive_demos(2)["TOWARD"][0]
    np.testing.assert_array_equal(
        named_model.activity(probe),
        unnamed_model.activity(_stream(probe.x, probe.y, unnamed["AWAY"][0].action_names)),
    )
    paper = BetaComparison(epochs=3, seed=1, distance="turning").fit(demos)
    assert paper.wheels_ == (0, 1)
    assert BetaComparison(epochs=3, seed=1, distance="turning").fit(unnamed).wheels_ is None
    assert not np.allclose(paper.activity(probe), named_model.activity(probe))


def test_libraries_record_their_distance_and_older_ones_keep_eq_8():
    from brec_inspect.errors import BrecError
    from brec_inspect.models.training_params import TrainingParams

    params = TrainingParams()
    assert params.beta_distance == "actions"
    stored = params.to_dict()
    assert TrainingParams.from_dict(stored, "x.brec") == params
    older = {k: v for k, v in stored.items() if k != "beta_distance"}
    assert TrainingParams.from_dict(older, "x.brec").beta_distance == "turning"
    with pytest.raises(BrecError, match="beta_distance must be one of actions, turning, got 'l1'"):
        TrainingParams(beta_distance="l1")
