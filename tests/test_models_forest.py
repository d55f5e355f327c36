"""The forest as plain arrays: it scores as scikit-learn's own forest does, and arrays that do not make a
forest (a child before its parent, a split on a feature it is not given, shares that are not shares, a
path past the budget) are refused by name."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.ensemble import ExtraTreesClassifier

from brec_inspect.models import forest as trees
from brec_inspect.models.forest import Forest, ForestError, check_forest, fit_forest, forest_from_arrays
from lab.tamper import forest_chain


def problem(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Three classes that no single feature separates (a product of two features decides one of them)."""
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(n, 8))
    labels = (z[:, 0] * z[:, 1] > 0).astype(int) + 2 * (z[:, 2] > 1.0)
    return z, np.minimum(labels, 2)


@pytest.fixture(scope="module")
def fitted() -> Forest:
    z, labels = problem(3000, 0)
    return fit_forest(z, labels, 3, seed=7, trees=25, leaves=64, min_leaf=3)


def test_it_scores_as_scikit_learns_forest_and_its_shares_sum_to_one(fitted):
    z, labels = problem(3000, 0)
    reference = ExtraTreesClassifier(
        n_estimators=25, max_leaf_nodes=64, min_samples_leaf=3, class_weight="balanced", n_jobs=1,
        random_state=7,
    ).fit(z, labels)  # fmt: skip
    probe, _ = problem(2000, 1)
    ours = fitted.probabilities(probe)
    np.testing.assert_allclose(ours, reference.predict_proba(probe), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours.sum(axis=1), 1.0, atol=1e-12)
    assert len(fitted.roots) == 25 and np.all(np.diff(fitted.roots) > 0)


def test_it_grows_in_steps_reported_as_progress_and_a_class_without_frames_scores_zero():
    z, labels = problem(1000, 2)
    seen = []
    forest = fit_forest(
        z, labels, 4, seed=1, trees=25, progress=lambda done, total: seen.append((done, total))
    )
    assert seen == [(10, 25), (20, 25), (25, 25)]
    assert np.all(forest.probabilities(z)[:, 3] == 0.0)  # class 3 has no frames
    np.testing.assert_array_equal(
        forest.probabilities(z), fit_forest(z, labels, 4, seed=1, trees=25).probabilities(z)
    )


def test_its_arrays_round_trip(fitted):
    again = forest_from_arrays(fitted.arrays("f/"), "f/", 8, 3)
    probe, _ = problem(500, 3)
    np.testing.assert_array_equal(again.probabilities(probe), fitted.probabilities(probe))


def _edited(forest: Forest, **arrays: np.ndarray) -> Forest:
    return Forest(**{name: arrays.get(name, getattr(forest, name)) for name in trees.FOREST_ARRAYS})


def _first_split(forest: Forest) -> int:
    return int(np.flatnonzero(forest.left >= 0)[0])


def chain(depth: int) -> Forest:
    """One tree: a path `depth` splits long on the one feature (lab.tamper.forest_chain)."""
    return forest_chain(depth, 2)


def test_a_path_within_the_budget_scores_and_one_past_it_is_refused():
    check_forest(chain(100), 1, 2)
    assert chain(100).probabilities(np.full((3, 1), -1.0))[:, 0].tolist() == [1.0, 1.0, 1.0]
    with pytest.raises(ForestError, match=f"levels deep; a library's are at most {trees.MAX_DEPTH}"):
        check_forest(chain(trees.MAX_DEPTH + 1), 1, 2)


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda f: {"left": np.where(np.arange(len(f.left)) == _first_split(f), 0, f.left)}, "child before"),
        (
            lambda f: {
                "right": np.where(np.arange(len(f.right)) == _first_split(f), len(f.right) + 5, f.right)
            },
            "outside the",
        ),
        (lambda f: {"right": np.where(np.arange(len(f.right)) == _first_split(f), -1, f.right)}, "one child"),
        (lambda f: {"feature": np.where(f.left >= 0, 8, -1).astype(np.int32)}, "feature outside the 8"),
        (lambda f: {"value": f.value * 2}, "shares must lie in"),
        (lambda f: {"value": -f.value}, "shares must lie in"),
        (lambda f: {"roots": f.roots + 10**7}, "roots are not among"),
        (lambda f: {"left": f.left.astype(float)}, "left must hold whole numbers"),
        (lambda f: {"value": f.value[:, :2]}, "value has shape"),
        (lambda f: {"threshold": f.threshold[:-1]}, "threshold has shape"),
    ],
)
def test_arrays_that_are_not_a_forest_are_refused_by_name(fitted, damage, message):
    with pytest.raises(ForestError, match=message):
        check_forest(_edited(fitted, **damage(fitted)), 8, 3)


def test_a_forest_past_the_node_budget_is_refused(monkeypatch, fitted):
    monkeypatch.setattr(trees, "MAX_NODES", len(fitted.feature) - 1)
    with pytest.raises(ForestError, match="nodes; a library's holds 1"):
        check_forest(fitted, 8, 3)
    with pytest.raises(ForestError, match="lacks"):
        forest_from_arrays({}, "f/", 8, 3)


def test_scoring_the_default_library_needs_neither_scikit_learn_nor_torch() -> None:
    """Only training imports them: a log is analysed with the forest from its arrays alone."""
    import subprocess
    import sys

    from conftest import SAMPLE_LOGS

    code = (
        "import sys; from brec_inspect.analysis import analyse, load_library;"
        "from brec_inspect.importers import load_log;"
        f"analyse(load_log({str(SAMPLE_LOGS / 'l_demonstration.csv')!r}), load_library());"
        "print(sorted(m for m in ('sklearn', 'torch') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert done.stdout.strip() == "[]"


def test_joined_forests_score_the_mean_over_all_their_trees_and_pass_the_check(fitted):
    z, labels = problem(1500, 4)
    other = fit_forest(z, labels, 3, seed=8, trees=5, leaves=32)
    both = trees.joined([fitted, other])
    assert len(both.roots) == 30 and len(both.feature) == len(fitted.feature) + len(other.feature)
    probe, _ = problem(500, 5)
    mean = (25 * fitted.probabilities(probe) + 5 * other.probabilities(probe)) / 30
    np.testing.assert_allclose(both.probabilities(probe), mean, rtol=0, atol=1e-12)
    again = forest_from_arrays(both.arrays("f/"), "f/", 8, 3)  # checked: children after parents, inside
    np.testing.assert_array_equal(again.probabilities(probe), both.probabilities(probe))
    with pytest.raises(ForestError, match="no forests"):
        trees.joined([])
