"""AANN-Comparison: the error-to-activity map, reconstruction of its own skill, determinism, independence."""

from __future__ import annotations

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from brec_inspect.models.aann import AANNComparison, activity_from_error
from brec_inspect.models.nets import NetTask, train_networks
from brec_inspect.stream import EventStream, StreamSource


def _stream(e: np.ndarray) -> EventStream:
    return EventStream(
        np.arange(len(e)) / 10.0, e[:, :4], e[:, 4:], ("s0", "s1", "s2", "s3"), ("left", "right"),
        StreamSource("mem", "test"),
    )  # fmt: skip


def _skill(seed: int, direction: np.ndarray, n: int = 500) -> np.ndarray:
    """Events on a line through sensory-motor space (a 1-D manifold in 6-D), slightly noisy."""
    rng = np.random.default_rng(seed)
    s = rng.random((n, 1))
    return np.clip(0.5 + (s - 0.5) * direction[None, :] + rng.normal(0, 0.01, (n, 6)), 0, 1)


A = np.array([0.9, 0.9, 0.0, 0.0, 0.9, -0.9])
B = np.array([0.0, 0.0, 0.9, 0.9, -0.9, 0.9])


def test_activity_map_by_hand():
    # 1 at a perfect reconstruction, 1/2 at the skill's own error unit, 1/(1 + k) at k units.
    np.testing.assert_allclose(
        activity_from_error(np.array([0.0, 0.1, 0.3, 0.9]), 0.1), [1.0, 0.5, 0.25, 0.1]
    )
    e = np.linspace(0, 5, 50)
    assert np.all(np.diff(activity_from_error(e, 0.2)) < 0)  # monotone: more error, less activity


def test_an_aann_reconstructs_its_own_skill_better_than_another():
    model = AANNComparison(epochs=20, seed=0).fit(
        {"A": [_stream(_skill(1, A))], "B": [_stream(_skill(2, B))]}
    )
    on_a, on_b = _stream(_skill(3, A)), _stream(_skill(4, B))
    err_a, err_b = model.reconstruction_errors(on_a), model.reconstruction_errors(on_b)
    assert err_a[:, 0].mean() * 3 < err_a[:, 1].mean()  # A's net on A's data vs B's net on A's data
    assert err_b[:, 1].mean() * 3 < err_b[:, 0].mean()
    act_a = model.activity(on_a)
    assert act_a.shape == (500, 2)
    assert np.all((act_a > 0) & (act_a <= 1))
    # ε_β is the median of the skill's own training errors: about half of new data of its kind scores
    # above 1/2; the other skill's net scores it far lower.
    assert 0.3 < np.mean(act_a[:, 0] > 0.5) < 0.7
    assert np.median(act_a[:, 1]) < 0.25 < np.median(act_a[:, 0])


def test_training_is_deterministic_and_each_net_is_independent_of_the_others():
    a, b = _stream(_skill(1, A)), _stream(_skill(2, B))
    one = AANNComparison(epochs=3, seed=5).fit({"A": [a], "B": [b]}).state_arrays()
    two = AANNComparison(epochs=3, seed=5).fit({"A": [a], "B": [b]}).state_arrays()
    for k in one:
        np.testing.assert_array_equal(one[k], two[k])
    alone = AANNComparison(epochs=3, seed=5).fit({"A": [a]}).state_arrays()
    swapped = AANNComparison(epochs=3, seed=5).fit({"B": [b], "A": [a]}).state_arrays()
    # A's net is the same whether trained alone, first or second (floating-point rounding aside).
    np.testing.assert_allclose(alone["aann/A/w1"], one["aann/A/w1"], atol=1e-5)
    np.testing.assert_allclose(swapped["aann/A/w1"], one["aann/A/w1"], atol=1e-5)


def test_batched_training_handles_nets_of_different_sizes_and_lengths():
    rng = np.random.default_rng(0)
    x = rng.random((100, 3))
    tasks = [NetTask(x, x, 1), NetTask(x[:37, :2], x[:37, 2:], 2)]
    weights = train_networks(tasks, hidden=4, epochs=2)
    assert weights[0].w1.shape == (3, 4) and weights[0].w2.shape == (4, 3)
    assert weights[1].w1.shape == (2, 4) and weights[1].w2.shape == (4, 1) and weights[1].b2.shape == (1,)
    with pytest.raises(BrecError, match="no samples"):
        train_networks([NetTask(x[:0], x[:0], 1)], hidden=4, epochs=1)


def test_a_missing_gpu_is_a_clear_error():
    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has a GPU")
    with pytest.raises(BrecError, match="CUDA"):
        AANNComparison(epochs=1, device="cuda").fit({"A": [_stream(_skill(1, A, 50))]})
