"""S-Comparison against cases worked out on paper, and the fast recognition against the plain definition."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLE_LOGS

from brec_inspect.errors import BrecError
from brec_inspect.models.s_comparison import (
    PatternLibrary,
    SComparison,
    activity_from_similarity,
    similarity_max,
    train_pattern_library,
)
from brec_inspect.stream import EventStream, StreamSource, resample


def alpha(delta: float, d: int = 1) -> float:
    return float(2 / np.pi * np.arctan(delta / d)) if delta > 0 else 0.0


def test_algorithm_1_on_a_sequence_worked_by_hand():
    # θ = 0 0 1 0 0 1 0 0 1 0, one dimension, σ = 0.5, H = 0 (each element adds 1 − |Δ|/0.5):
    #  pos 0: λ empty                   -> ρ1 = (0)                    consumes 1
    #  pos 1: δ(ρ1) = 1                  -> ρ2 = ρ1‖θ(2) = (0, 1)      consumes 2
    #  pos 3: δ(ρ1) = 1, δ(ρ2) = 1 − 1 = 0 -> ρ3 = ρ1‖0 = (0, 0)        consumes 2
    #  pos 5: δ(ρ1) = −1, δ(ρ2) = −2, δ(ρ3) = 0, none > H -> ρ4 = (1) consumes 1
    #  pos 6: δ(ρ1) = 1, δ(ρ2) = 0, δ(ρ3) = 2, δ(ρ4) = −1 -> ρ5 = ρ3‖1 = (0, 0, 1), consumes 3
    #  pos 9: one event left, no pattern short enough to extend -> ρ6 = (0)
    theta = np.array([0, 0, 1, 0, 0, 1, 0, 0, 1, 0], dtype=float)[:, None]
    lib = train_pattern_library([theta], creation_threshold=0.0, error_tolerance=0.5)
    assert lib.parent.tolist() == [-1, 0, 0, -1, 2, -1]
    assert lib.element[:, 0].tolist() == [0, 1, 0, 1, 1, 0]
    assert lib.depth.tolist() == [1, 2, 2, 1, 3, 1]
    assert lib.pattern(4)[:, 0].tolist() == [0, 0, 1]


def test_a_high_creation_threshold_only_creates_new_patterns():
    theta = np.array([0, 0, 1, 0, 0, 1], dtype=float)[:, None]
    # A one-element pattern scores at most d = 1, so with H = 1 nothing is ever extended.
    lib = train_pattern_library([theta], creation_threshold=1.0, error_tolerance=0.5)
    assert lib.parent.tolist() == [-1] * 6
    assert lib.element[:, 0].tolist() == theta[:, 0].tolist()


def test_patterns_never_span_two_demonstrations():
    a = np.zeros((3, 1))
    lib = train_pattern_library([a, a], creation_threshold=0.0, error_tolerance=0.5)
    # First demo: (0), (0,0). Second demo starts over: (0,0) matches (δ = 2) but needs 3 events, 3 left:
    # extended to (0,0,0), which uses the whole demonstration.
    assert lib.depth.tolist() == [1, 2, 3]


def test_recognition_with_three_patterns_worked_by_hand():
    # λ = {ρ0 = (0), ρ1 = (0, 1), ρ2 = (1)}, σ = 0.5, d = 1; stream 0, 1, 1, 0.25:
    #  t=0: δ(ρ0) = 1, δ(ρ2) = −1, ρ1 needs two events                     -> δ_max = 1
    #  t=1: δ(ρ0) = −1, δ(ρ2) = 1, δ(ρ1) = (1 − 0) + (1 − 0) = 2            -> δ_max = 2
    #  t=2: δ(ρ0) = −1, δ(ρ2) = 1, δ(ρ1) = (1 − 2) + (1 − 0) = 0            -> δ_max = 1
    #  t=3: δ(ρ0) = 0.5, δ(ρ2) = −0.5, δ(ρ1) = (1 − 2) + (1 − 1.5) = −1.5   -> δ_max = 0.5
    lib = PatternLibrary(np.array([-1, 0, -1]), np.array([[0.0], [1.0], [1.0]]))
    events = np.array([0, 1, 1, 0.25])[:, None]
    delta = similarity_max(lib, events, error_tolerance=0.5)
    np.testing.assert_allclose(delta, [1, 2, 1, 0.5])
    np.testing.assert_allclose(activity_from_similarity(delta, 1), [alpha(1), alpha(2), alpha(1), alpha(0.5)])
    assert activity_from_similarity(delta, 1)[1] == pytest.approx(2 / np.pi * np.arctan(2))


def test_no_positive_similarity_means_zero_activity():
    lib = PatternLibrary(np.array([-1, 0, -1]), np.array([[0.0], [1.0], [1.0]]))
    delta = similarity_max(lib, np.array([[0.5]]), error_tolerance=0.5)  # every δ is exactly 0
    assert delta.tolist() == [0.0]
    assert activity_from_similarity(delta, 1).tolist() == [0.0]


def test_similarity_sums_over_dimensions():
    # One pattern of one 2-D element (0, 1); event (0.1, 0.7), σ = 0.5: (1 − 0.2) + (1 − 0.6) = 1.2.
    lib = PatternLibrary(np.array([-1]), np.array([[0.0, 1.0]]))
    delta = similarity_max(lib, np.array([[0.1, 0.7]]), error_tolerance=0.5)
    assert delta[0] == pytest.approx(1.2)
    assert activity_from_similarity(delta, 2)[0] == pytest.approx(alpha(1.2, 2))


def reference_similarity_max(lib: PatternLibrary, events: np.ndarray, sigma: float) -> np.ndarray:
    """The definition, summed pattern by pattern at every t."""
    patterns = [lib.pattern(i) for i in range(lib.n_patterns)]
    out = np.full(len(events), -np.inf)
    for t in range(len(events)):
        for p in patterns:
            if len(p) <= t + 1:
                window = events[t + 1 - len(p) : t + 1]
                out[t] = max(out[t], float(np.sum(1 - np.abs(p - window) / sigma)))
    return out


@pytest.mark.parametrize("chunk", [5, 64, 10_000])
def test_vectorized_recognition_equals_the_definition(chunk):
    rng = np.random.default_rng(3)
    walk = np.clip(0.5 + np.cumsum(rng.normal(0, 0.08, (400, 3)), axis=0) * 0.3, 0, 1)
    lib = train_pattern_library([walk[:300]], creation_threshold=0.5, error_tolerance=0.3)
    assert lib.depth.max() >= 3  # the tree really has depth, so the parent recursion is exercised
    events = walk[250:]
    fast = similarity_max(lib, events, 0.3, chunk=chunk)
    slow = reference_similarity_max(lib, events, 0.3)
    np.testing.assert_allclose(fast, slow, atol=1e-9)


def test_recognition_with_one_sigma_per_dimension_equals_the_definition():
    rng = np.random.default_rng(4)
    walk = np.clip(0.5 + np.cumsum(rng.normal(0, 0.08, (400, 3)), axis=0) * 0.3, 0, 1)
    sigma = np.array([0.3, 0.9, 0.3])  # the middle dimension three times as loose
    lib = train_pattern_library([walk[:300]], creation_threshold=0.5, error_tolerance=0.3, tolerances=sigma)
    np.testing.assert_array_equal(lib.tolerance, sigma)
    assert lib.depth.max() >= 3
    # the patterns are stored in the scaled units of the events, not in the tolerances' units
    nearest = np.abs(lib.element[:, None, :] - walk[None, :300, :]).max(axis=2).min(axis=1)
    assert nearest.max() < 1e-12
    events = walk[250:]
    np.testing.assert_allclose(
        similarity_max(lib, events, 0.3), reference_similarity_max(lib, events, sigma), atol=1e-9
    )


def _stream(events: np.ndarray) -> EventStream:
    n = len(events)
    return EventStream(
        np.arange(n) / 10.0,
        events[:, :2],
        events[:, 2:],
        ("a", "b"),
        ("left", "right"),
        StreamSource("mem", "test"),
    )


def test_each_skill_is_most_active_on_its_own_data():
    rng = np.random.default_rng(0)
    t = np.arange(600)
    wave = np.column_stack(
        [0.5 + 0.4 * np.sin(t / 6), 0.5 + 0.4 * np.cos(t / 6), np.full(600, 0.8), np.full(600, 0.2)]
    )
    ramp = np.column_stack([(t % 40) / 40, 1 - (t % 40) / 40, np.full(600, 0.2), np.full(600, 0.8)])
    noisy = lambda a: np.clip(a + rng.normal(0, 0.02, a.shape), 0, 1)  # noqa: E731
    model = SComparison(creation_threshold=0.0, error_tolerance=0.2).fit(
        {"WAVE": [_stream(noisy(wave[:400]))], "RAMP": [_stream(noisy(ramp[:400]))]}
    )
    on_wave = model.activity(_stream(noisy(wave[400:])))
    on_ramp = model.activity(_stream(noisy(ramp[400:])))
    assert on_wave.shape == (200, 2)
    assert on_wave[:, 0].mean() > on_wave[:, 1].mean() + 0.2
    assert on_ramp[:, 1].mean() > on_ramp[:, 0].mean() + 0.2
    assert np.all((on_wave >= 0) & (on_wave <= 1))
    restored = SComparison.from_state(model.skills_, model.state_arrays(), 0.0, 0.2)
    probe = _stream(noisy(wave[400:]))
    np.testing.assert_array_equal(restored.activity(probe), model.activity(probe))


def test_bad_tolerance_and_bad_trees_are_refused():
    with pytest.raises(BrecError, match="σ"):
        train_pattern_library([np.zeros((3, 1))], 0.0, 0.0)
    with pytest.raises(BrecError, match="before its parent"):
        PatternLibrary(np.array([1, -1]), np.zeros((2, 1)))


def distance_matrix_similarity_max(lib: PatternLibrary, events: np.ndarray, sigma: float) -> np.ndarray:
    """The per-level formulation: one distance matrix per tree level, plus the level above shifted by one
    event (the same sums in the same order as the compiled pass, so the same bits)."""
    from scipy.spatial.distance import cdist

    best = np.full(len(events), -np.inf)
    previous = None
    for members, parent_position in lib.levels():
        delta = cdist(lib.element[members], events, "cityblock")
        delta *= -1.0 / sigma
        delta += events.shape[1]
        if previous is not None:
            delta[:, 1:] += previous[parent_position, :-1]
            delta[:, 0] = -np.inf
        np.maximum(best, delta.max(axis=0), out=best)
        previous = delta
    return best


def test_compiled_recognition_is_bit_identical_to_the_distance_matrices():
    from brec_inspect.analysis import load_library
    from brec_inspect.importers import load_log

    library = load_library()
    model = library.recognizers["s"]
    stream = resample(load_log(SAMPLE_LOGS / "slalom_demonstration.csv"), library.params.rate_hz)
    scaled, _ = library.scale(stream)
    events = np.asarray(scaled.events, dtype=np.float64)
    for lib in model.libraries_:
        ours = similarity_max(lib, events, model.error_tolerance, chunk=100)
        assert np.array_equal(ours, distance_matrix_similarity_max(lib, events, model.error_tolerance))


def noisy_range_stream(n: int, seed: int, turn: tuple[float, float]) -> EventStream:
    """Sensors a, b: ranges in metres with nothing in sight, resting at 0.9 of their scale with a noise of
    0.08 (as a driver's inversion makes of an IR count's ambient light); the actions one steady turn."""
    rng = np.random.default_rng(seed)
    x = 0.9 + rng.normal(0, 0.08, (n, 2))
    y = np.tile(turn, (n, 1)) + rng.normal(0, 0.01, (n, 2))
    return _stream(np.clip(np.hstack([x, y]), 0, 1))


def test_a_noisy_sensor_gets_its_own_tolerance_and_the_skills_still_match():
    left, right = (0.3, 0.7), (0.7, 0.3)
    demos = {"LEFT": [noisy_range_stream(400, 1, left)], "RIGHT": [noisy_range_stream(400, 2, right)]}
    model = SComparison(creation_threshold=0.0, error_tolerance=0.025).fit(demos)
    tolerance = model.libraries_[0].tolerance
    np.testing.assert_allclose(tolerance[:2], 3 * 0.08, rtol=0.2)  # three noise widths of each range
    np.testing.assert_array_equal(tolerance[2:], 0.025)  # the actions keep σ
    probe = noisy_range_stream(200, 3, left)
    on_left = model.activity(probe)
    assert on_left[:, 0].mean() > 0.5 and on_left[:, 0].mean() > on_left[:, 1].mean() + 0.2
    # the paper's one σ on every dimension: the ranges' noise costs much of what the actions match
    events = {k: [v[0].events] for k, v in demos.items()}
    one_sigma = [train_pattern_library(events[k], 0.0, 0.025) for k in model.skills_]
    alike = [activity_from_similarity(similarity_max(lib, probe.events, 0.025), 4) for lib in one_sigma]
    assert alike[0].mean() < on_left[:, 0].mean() - 0.3


def test_per_dimension_tolerances_round_trip_and_are_checked():
    demos = {
        "LEFT": [noisy_range_stream(200, 1, (0.3, 0.7))],
        "RIGHT": [noisy_range_stream(200, 2, (0.7, 0.3))],
    }
    model = SComparison(creation_threshold=0.0, error_tolerance=0.025).fit(demos)
    arrays = model.state_arrays()
    assert {"s/LEFT/tolerances", "s/RIGHT/tolerances"} <= set(arrays)
    restored = SComparison.from_state(model.skills_, arrays, 0.0, 0.025)
    probe = noisy_range_stream(100, 9, (0.3, 0.7))
    np.testing.assert_array_equal(restored.activity(probe), model.activity(probe))
    for bad, message in (
        (arrays["s/LEFT/tolerances"][:3], "needs as many tolerances"),
        (np.r_[0.0, arrays["s/LEFT/tolerances"][1:]], "must be positive"),
    ):
        with pytest.raises(BrecError, match=message):
            SComparison.from_state(model.skills_, {**arrays, "s/LEFT/tolerances": bad}, 0.0, 0.025)
