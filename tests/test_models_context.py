"""Context-Comparison: it sees what a single event cannot (turn alternation over seconds), and round-trips."""

from __future__ import annotations

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from brec_inspect.models.context import COUPLING_LEVEL, FOREST, ContextComparison
from brec_inspect.models.context_net import EXTRA_MEMBERS, member_seed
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


def alternate_and_steady(n: int = 2000) -> dict[str, list[EventStream]]:
    """Two skills' demonstrations of n frames: turns alternating every 4 s, and one steady turn."""
    return {"ALTERNATE": [turning_stream(n, 4.0, 1)], "STEADY": [turning_stream(n, None, 2)]}


@pytest.fixture(scope="module")
def model() -> ContextComparison:
    demos = alternate_and_steady()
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


def sighting_stream(n: int, seed: int, gain: float, offset: float) -> EventStream:
    """Sensor 0 sees something in 3 of every 10 s (its reading rises from rest), the others never; the
    sensor's gain and offset stand for another robot's."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    seen = (t % 10.0) < 3.0
    x = 0.05 + rng.normal(0, 0.005, (n, 3))
    x[:, 0] += np.where(seen, 0.5 * gain, 0.0) + offset
    y = np.full((n, 2), 0.5) + rng.normal(0, 0.01, (n, 2))
    return EventStream(t, np.clip(x, 0, 1), np.clip(y, 0, 1), ("a", "b", "c"), ("left", "right"),
                       StreamSource("hand-made", "test"))  # fmt: skip


def test_sight_features_are_each_sensors_share_of_frames_away_from_rest():
    median = np.array([0.5, 0.5, 0.0])
    rest = np.full(3, 0.05)
    for gain, offset in ((1.0, 0.0), (0.6, 0.02)):  # another gain and offset: the same shares
        stream = sighting_stream(1000, 8, gain, offset)
        z = window_features(stream.x, stream.y, RATE, (10.0,), median, rest, (0.1, 0.2))
        sight = z[:, 2 * 5 + 2 * 3 :]  # after the means, spreads, flip rates and mean signs
        assert sight.shape == (1000, 6)
        inner = slice(100, 900)
        np.testing.assert_allclose(sight[inner, 0], 0.3, atol=0.02)  # sensor 0, level 0.1
        np.testing.assert_allclose(sight[inner, 3], 0.3, atol=0.02)  # sensor 0, level 0.2
        assert np.all(sight[:, [1, 2, 4, 5]] == 0.0)  # the sensors that never see anything


def test_a_model_with_sight_levels_round_trips_and_one_without_them_still_loads():
    demos = alternate_and_steady(1000)
    sighted = ContextComparison(epochs=3, copies=1, sight_levels=(0.05, 0.15)).fit(demos)
    model = ContextComparison(epochs=3, copies=1, sight_levels=()).fit(demos)
    arrays = sighted.state_arrays()
    assert {"context/sight_levels", "context/sensor_rest"} <= set(arrays)
    probe = turning_stream(300, 3.0, 7)
    from_library = ContextComparison.from_library_state(sighted.skills_, ("left", "right"), arrays, None)
    for restored in (ContextComparison.from_state(sighted.skills_, arrays), from_library):
        assert restored.sight_levels == (0.05, 0.15)
        np.testing.assert_allclose(restored.activity(probe), sighted.activity(probe))
    # written before sight features: no such arrays, features without them, scored as trained
    assert "context/sight_levels" not in model.state_arrays()
    older = ContextComparison.from_library_state(model.skills_, ("left", "right"), model.state_arrays(), None)
    assert older.sight_levels == ()
    np.testing.assert_allclose(older.activity(probe), model.activity(probe))
    bad = {**arrays, "context/sensor_rest": arrays["context/sensor_rest"][:2]}
    with pytest.raises(BrecError, match="rest levels"):
        ContextComparison.from_library_state(sighted.skills_, ("left", "right"), bad, None)


@pytest.fixture(scope="module")
def ensemble() -> ContextComparison:
    demos = alternate_and_steady(1000)
    return ContextComparison(classifier="net", epochs=3, copies=1, members=3, seed=5).fit(demos)


def one_net(model: ContextComparison, member: int) -> ContextComparison:
    """One member of an ensemble alone, built from the arrays: its layers as a one-net recognizer's."""
    arrays = {k: v for k, v in model.state_arrays().items() if not k.startswith(EXTRA_MEMBERS)}
    for i, (w, b) in enumerate(model.members_[member]):
        arrays[f"context/w{i}"], arrays[f"context/b{i}"] = w, b
    return ContextComparison.from_state(model.skills_, arrays)


def test_an_ensembles_members_differ_and_its_activity_is_their_mean(ensemble):
    assert len(ensemble.members_) == 3
    firsts = [layers[0][0] for layers in ensemble.members_]
    assert not np.allclose(firsts[0], firsts[1]) and not np.allclose(firsts[1], firsts[2])
    probe = turning_stream(300, 3.0, 7)
    members = [one_net(ensemble, j).activity(probe) for j in range(3)]
    assert not np.allclose(members[0], members[1], atol=1e-3)  # they read the probe differently
    np.testing.assert_allclose(ensemble.activity(probe), np.mean(members, axis=0), rtol=0, atol=1e-12)
    for j in range(3):
        assert np.array_equal(ensemble.member(j).activity(probe), members[j])
        assert ensemble.member(j).seed == member_seed(5, j) and ensemble.member(j).members == 1
    np.testing.assert_allclose(ensemble.activity(probe).sum(axis=1), 1.0)
    # its first member is the one net of its seed; its others are no other seed's first member
    demos = alternate_and_steady(1000)
    single = ContextComparison(classifier="net", epochs=3, copies=1, seed=5).fit(demos)
    for (w, b), (w_single, b_single) in zip(ensemble.members_[0], single.members_[0], strict=True):
        assert np.array_equal(w, w_single) and np.array_equal(b, b_single)
    seeds = {member_seed(s, j) for s in range(50) for j in range(5)}
    assert len(seeds) == 250 and member_seed(5, 0) == 5


def test_an_ensemble_round_trips_through_its_arrays_and_the_library_check(ensemble):
    arrays = ensemble.state_arrays()
    assert arrays[f"{EXTRA_MEMBERS}w0"].shape == (2, *arrays["context/w0"].shape)
    assert arrays[f"{EXTRA_MEMBERS}b1"].shape == (2, 2)
    probe = turning_stream(300, 3.0, 7)
    from_library = ContextComparison.from_library_state(ensemble.skills_, ("left", "right"), arrays, None)
    for restored in (ContextComparison.from_state(ensemble.skills_, arrays), from_library):
        assert restored.members == 3 and restored.hyper_parameters()["members"] == 3
        assert np.array_equal(restored.activity(probe), ensemble.activity(probe))


@pytest.fixture(scope="module")
def net_model() -> ContextComparison:
    demos = alternate_and_steady()
    return ContextComparison(classifier="net", epochs=15, copies=2).fit(demos)


def test_a_one_net_recognizer_keeps_the_arrays_of_one_written_before_ensembles(net_model):
    model = net_model
    arrays = model.state_arrays()
    assert sorted(k for k in arrays if k.startswith(("context/w", "context/b"))) == [
        "context/b0", "context/b1", "context/w0", "context/w1"
    ]  # fmt: skip
    assert not any(k.startswith(EXTRA_MEMBERS) for k in arrays)
    probe = turning_stream(300, 3.0, 7)
    restored = ContextComparison.from_state(model.skills_, arrays)
    assert restored.members == 1 and np.array_equal(restored.activity(probe), model.activity(probe))
    # the one net's formula, as scored before ensembles: softmax(W2 · tanh(W1 · z + b1) + b2)
    z = window_features(probe.x, probe.y, model.rate_hz_, model.scales_s, model.turn_median_,
                        model.sensor_rest_, model.sight_levels, model.coupling_level)  # fmt: skip
    standardised = (z - arrays["context/feature_mean"]) / arrays["context/feature_scale"]
    h = np.tanh(standardised @ arrays["context/w0"] + arrays["context/b0"]) @ arrays["context/w1"]
    h = h + arrays["context/b1"]
    e = np.exp(h - h.max(axis=1, keepdims=True))
    np.testing.assert_allclose(model.activity(probe), e / e.sum(axis=1, keepdims=True), rtol=0, atol=1e-14)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: {**a, f"{EXTRA_MEMBERS}w0": a[f"{EXTRA_MEMBERS}w0"][:, :-1]}, "member's layer is"),
        (lambda a: {**a, f"{EXTRA_MEMBERS}b0": a[f"{EXTRA_MEMBERS}b0"][:1]}, "for 2 members"),
        (lambda a: {**a, f"{EXTRA_MEMBERS}w1": a[f"{EXTRA_MEMBERS}w1"][0]}, "member's layer is"),
        (lambda a: {k: v for k, v in a.items() if k != f"{EXTRA_MEMBERS}b1"}, "members hold"),
        (lambda a: {**a, f"{EXTRA_MEMBERS}w2": a[f"{EXTRA_MEMBERS}w1"]}, "members hold"),
    ],
)
def test_a_tampered_ensemble_is_refused_naming_its_members(ensemble, change, message):
    with pytest.raises(BrecError, match=message):
        ContextComparison.from_state(ensemble.skills_, change(ensemble.state_arrays()))


def reacting_stream(n: int, seed: int, away: bool) -> EventStream:
    """Sensor 0 sees something 3 of every 10 s, as in `sighting_stream`; the robot turns right while it
    does and left while nothing is in sight (`away`: an avoider), or the other way round (a follower
    that turns to what it sees and holds still otherwise). Both have the same sensor levels and turn
    right and left equally often."""
    stream = sighting_stream(n, seed, 1.0, 0.0)
    seen = (stream.time_s % 10.0) < 3.0
    right_now = seen if away else ~seen
    y = np.where(right_now[:, None], RIGHT, LEFT)
    return EventStream(stream.time_s, stream.x, y, stream.sensor_names, stream.action_names,
                       StreamSource("hand-made", "test"))  # fmt: skip


def test_coupling_features_tell_turning_away_from_what_is_seen_from_turning_to_it():
    median = np.array([0.5, 0.5, 0.0])
    rest = np.full(3, 0.05)
    avoider, follower = (reacting_stream(1000, 9, away) for away in (True, False))
    za, zf = (window_features(s.x, s.y, RATE, (10.0,), median, rest, (), 0.1) for s in (avoider, follower))
    plain = 2 * 5 + 2 * 3  # means, spreads, flip rates and mean signs: no sight levels here
    assert za.shape == (1000, plain + 3 * (3 + 1))
    inner = slice(100, 900)
    # the third turn signal (left − right wheel) while sensor 0 sees something (columns turn by turn,
    # sensors within): it turns right (the left wheel faster) for the avoider, left for the follower
    while_seen = plain + 2 * 3 + 0
    assert np.all(za[inner, while_seen] > 0.2) and np.all(zf[inner, while_seen] < -0.2)
    while_nothing = plain + 3 * 3 + 2  # then each turn signal while nothing is in sight
    assert np.all(za[inner, while_nothing] < -0.5) and np.all(zf[inner, while_nothing] > 0.5)
    # what the other features see is alike: the same sensor means
    np.testing.assert_allclose(za[inner, :3], zf[inner, :3])


def test_a_recognizer_without_coupling_features_loads_as_trained_and_one_with_them_is_checked():
    demos = alternate_and_steady(800)
    older = ContextComparison(epochs=3, copies=1, coupling_level=None).fit(demos)
    arrays = older.state_arrays()
    assert "context/coupling_level" not in arrays
    again = ContextComparison.from_library_state(older.skills_, ("left", "right"), arrays, None)
    assert again.coupling_level is None
    probe = turning_stream(300, 3.0, 7)
    np.testing.assert_array_equal(again.activity(probe), older.activity(probe))
    newer = ContextComparison(epochs=3, copies=1, coupling_level=COUPLING_LEVEL).fit(demos)
    arrays = newer.state_arrays()
    assert arrays["context/coupling_level"].tolist() == [0.05]
    del arrays["context/coupling_level"]  # a file that lost it: its features no longer fit
    with pytest.raises(BrecError, match=r"do not fit|sensor rest levels, expected"):
        ContextComparison.from_library_state(newer.skills_, ("left", "right"), arrays, None)


@pytest.fixture(scope="module")
def grown_in_three() -> tuple[ContextComparison, list[tuple[int, int]]]:
    """A forest of 10 trees grown on three augmentation draws, and its progress reports."""
    seen: list[tuple[int, int]] = []
    model = ContextComparison(copies=1, members=3, trees=10, seed=4).fit(
        alternate_and_steady(), lambda done, total: seen.append((done, total))
    )
    return model, seen


def test_a_forests_members_grow_its_trees_each_on_its_own_augmentation_draw(model, grown_in_three):
    assert model.members == 1 and f"{FOREST}members" not in model.state_arrays()  # as before the setting
    assert "members" not in model.manifest_entry()
    three, seen = grown_in_three
    one = ContextComparison(copies=1, members=1, trees=10, seed=4).fit(alternate_and_steady())
    assert seen == [(4, 10), (7, 10), (10, 10)]  # 4 + 3 + 3 trees: the first member grows the extra one
    assert len(three.forest_.roots) == 10 and len(one.forest_.roots) == 10
    # the first member learns from the draw a one-member forest learns from (the recognizer's own seed):
    # its 4 trees are that forest's first 4; the others grew on other draws
    first = slice(0, three.forest_.roots[4])
    assert np.array_equal(three.forest_.feature[first], one.forest_.feature[first])
    assert np.array_equal(three.forest_.threshold[first], one.forest_.threshold[first])
    later = slice(three.forest_.roots[4], None)
    assert len(three.forest_.feature[later]) != len(one.forest_.feature[later]) or not np.array_equal(
        three.forest_.threshold[later], one.forest_.threshold[later]
    )
    probe = turning_stream(300, 3.0, 7)
    restored = ContextComparison.from_state(three.skills_, three.state_arrays())
    assert restored.members == 3 and three.manifest_entry()["members"] == 3
    assert np.array_equal(restored.activity(probe), three.activity(probe))


def test_a_forest_without_its_member_count_loads_as_one_and_a_bad_count_is_refused(grown_in_three):
    three, _ = grown_in_three
    arrays = three.state_arrays()
    older = {k: v for k, v in arrays.items() if k != f"{FOREST}members"}
    probe = turning_stream(300, 3.0, 7)
    restored = ContextComparison.from_state(three.skills_, older)
    assert restored.members == 1 and np.array_equal(restored.activity(probe), three.activity(probe))
    for members in (0, 11):
        with pytest.raises(BrecError, match=f"a forest of 10 trees grown on {members} members"):
            ContextComparison.from_state(three.skills_, {**arrays, f"{FOREST}members": np.array([members])})
    with pytest.raises(BrecError, match="grows its 4 trees on 1 to 4 members, not 5"):
        ContextComparison(trees=4, members=5)
