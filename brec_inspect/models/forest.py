"""A forest of decision trees as plain arrays: trained with scikit-learn, stored as numbers, scored with NumPy
and numba, so a library file that holds one never runs code (no pickle) and scoring needs no scikit-learn.

Context-Comparison's classifier (brec_inspect.models.context). The trees are scikit-learn's
`ExtraTreesClassifier` (extremely randomised trees: each split's threshold drawn at random, the best of the
drawn ones kept), fitted on the window features, with class weights that make every skill count the same.
Once fitted, the forest is six arrays over all its nodes, tree after tree:

    feature[i], threshold[i]   the split of node i: go left when z[feature] <= threshold (z in float32,
                               as scikit-learn compares it); −1 and 0 for a leaf
    left[i], right[i]          its children, indices into the same arrays (−1 for a leaf)
    value[i, k]                a leaf's share of its training frames of skill k (class-weighted; zero
                               for split nodes)
    roots[j]                   the first node of tree j

and the probability of skill k for a frame is the mean over the trees of value[k] at the leaf the frame
reaches, which is what scikit-learn's `predict_proba` computes (tests/test_models_forest.py compares the
two). Every child comes after its parent, which `check_forest` enforces on load: a descent then always
ends, within the forest's deepest path, whatever a file holds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit

from brec_inspect.errors import BrecError
from brec_inspect.models.base import ProgressFn
from brec_inspect.models.brec_budget import TREES_RANGE

DEFAULT_TREES = 50
DEFAULT_LEAVES = 256
DEFAULT_MIN_LEAF = 5
"""50 trees of at most 256 leaves and 5 frames a leaf: measured as good as 150 unbounded trees on 8 random
draws (docs/experiments.md, "A forest for Context-Comparison"); the default library's forest has 25,550
nodes (the file is 508 KB)."""


class ForestError(BrecError):
    """Arrays that do not make a forest scoring can walk (what is wrong, in words)."""


MAX_NODES = 2_000_000
"""Nodes of one forest in a library file (the default forest has about 25,000)."""
MAX_DEPTH = 4_096
"""Longest root-to-leaf path: scoring costs a step per level, frame and tree (the default's: 23)."""
MAX_TREES = TREES_RANGE[1]
PROGRESS_TREES = 10
"""Trees grown between two progress reports."""


@dataclass(frozen=True)
class Forest:
    """The trees of a fitted forest over `n_features` features and `n_classes` classes (module docstring)."""

    feature: np.ndarray  # (n_nodes,) int32
    threshold: np.ndarray  # (n_nodes,) float64
    left: np.ndarray  # (n_nodes,) int32
    right: np.ndarray  # (n_nodes,) int32
    value: np.ndarray  # (n_nodes, n_classes) float64
    roots: np.ndarray  # (n_trees,) int32

    @property
    def n_classes(self) -> int:
        return self.value.shape[1]

    def probabilities(self, z: np.ndarray) -> np.ndarray:
        """(n, n_classes): the mean over the trees of the leaf shares each row of z (n, d) reaches."""
        out = np.zeros((len(z), self.n_classes))
        rows = np.ascontiguousarray(z, dtype=np.float32)
        _descend(rows, self.feature, self.threshold, self.left, self.right, self.value, self.roots, out)
        return out / len(self.roots)

    def arrays(self, prefix: str) -> dict[str, np.ndarray]:
        return {f"{prefix}{name}": getattr(self, name) for name in FOREST_ARRAYS}


FOREST_ARRAYS = ("feature", "threshold", "left", "right", "value", "roots")


def fit_forest(
    z: np.ndarray, labels: np.ndarray, n_classes: int, seed: int, trees: int = DEFAULT_TREES,
    leaves: int = DEFAULT_LEAVES, min_leaf: int = DEFAULT_MIN_LEAF, progress: ProgressFn | None = None,
) -> Forest:  # fmt: skip
    """Extremely randomised trees on features z (n, d) for labels in 0 … n_classes − 1, every class
    weighted the same (as `class_weight="balanced"` weighs them), as plain arrays.

    `progress(trees done, trees)` after every PROGRESS_TREES trees: the forest grows by warm start, which
    gives the trees one fit of all of them would (each tree's seed is drawn in turn from `seed`)."""
    from sklearn.ensemble import ExtraTreesClassifier  # only training needs it

    present, counts = np.unique(labels, return_counts=True)
    balanced = {int(c): len(labels) / (len(present) * n) for c, n in zip(present, counts, strict=True)}
    model = ExtraTreesClassifier(  # the weights of class_weight="balanced", fixed once for every warm start
        n_estimators=0, max_leaf_nodes=leaves, min_samples_leaf=min_leaf, class_weight=balanced,
        n_jobs=1, random_state=seed % 2**32, warm_start=True,
    )  # fmt: skip
    while model.n_estimators < trees:
        model.n_estimators = min(trees, model.n_estimators + PROGRESS_TREES)
        model.fit(z, labels)
        if progress is not None:
            progress(model.n_estimators, trees)
    columns = np.asarray(model.classes_, dtype=np.int64)  # a class without frames has no column
    parts = []
    for tree in (estimator.tree_ for estimator in model.estimators_):
        leaf = tree.children_left < 0
        shares = np.zeros((tree.node_count, n_classes))
        counts = tree.value[:, 0, :]
        shares[:, columns] = counts / np.maximum(counts.sum(axis=1, keepdims=True), 1e-300)
        shares[~leaf] = 0.0
        parts.append(Forest(
            feature=np.where(leaf, -1, tree.feature), threshold=np.where(leaf, 0.0, tree.threshold),
            left=np.where(leaf, -1, tree.children_left), right=np.where(leaf, -1, tree.children_right),
            value=shares, roots=np.zeros(1, dtype=np.int32),
        ))  # fmt: skip
    return joined(parts)


def joined(forests: Sequence[Forest]) -> Forest:
    """One forest of all the given forests' trees, in order (each one's nodes after the previous one's,
    its children and roots moved with them): its probabilities are the mean over all the trees, so each
    forest weighs as many trees as it has. `fit_forest` joins its trees so."""
    if not forests:
        raise ForestError("no forests to join")
    offsets = np.cumsum([0] + [len(f.feature) for f in forests[:-1]], dtype=np.int64)

    def moved(children: np.ndarray, by: int) -> np.ndarray:  # a leaf's −1 stays −1
        return np.where(children < 0, -1, children + by).astype(np.int32)

    return Forest(
        feature=np.concatenate([f.feature for f in forests]).astype(np.int32),
        threshold=np.concatenate([f.threshold for f in forests]).astype(np.float64),
        left=np.concatenate([moved(f.left, by) for f, by in zip(forests, offsets, strict=True)]),
        right=np.concatenate([moved(f.right, by) for f, by in zip(forests, offsets, strict=True)]),
        value=np.vstack([f.value for f in forests]),
        roots=np.concatenate([f.roots + by for f, by in zip(forests, offsets, strict=True)]).astype(np.int32),
    )


def forest_from_arrays(arrays: dict[str, np.ndarray], prefix: str, n_features: int, n_classes: int) -> Forest:
    """The forest `Forest.arrays(prefix)` wrote, checked (`check_forest`).

    Raises:
        BrecError: an array is missing or the forest is not one (what is wrong named).
    """
    try:
        forest = Forest(**{name: np.asarray(arrays[f"{prefix}{name}"]) for name in FOREST_ARRAYS})
    except KeyError as err:
        raise ForestError(f"the forest lacks {err}") from err
    check_forest(forest, n_features, n_classes)
    return Forest(
        feature=forest.feature.astype(np.int32), threshold=forest.threshold.astype(np.float64),
        left=forest.left.astype(np.int32), right=forest.right.astype(np.int32),
        value=forest.value.astype(np.float64), roots=forest.roots.astype(np.int32),
    )  # fmt: skip


def check_forest(forest: Forest, n_features: int, n_classes: int) -> None:
    """Whether `forest` is one that scoring can walk, within the budgets: whole-number node indices, every
    child after its parent and inside the forest, split features among the n_features, leaf shares in
    [0, 1] summing to 1, at most MAX_NODES nodes, MAX_TREES trees and MAX_DEPTH levels.

    Raises:
        BrecError: the first thing that is wrong.
    """
    n = len(forest.feature)
    if not 0 < n <= MAX_NODES:
        raise ForestError(f"the forest has {n} nodes; a library's holds 1 … {MAX_NODES}")
    for name in ("feature", "left", "right", "roots"):
        if getattr(forest, name).dtype.kind not in "iu":
            raise ForestError(f"the forest's {name} must hold whole numbers")
    for name in ("threshold", "left", "right"):
        if getattr(forest, name).shape != (n,):
            raise ForestError(f"the forest's {name} has shape {getattr(forest, name).shape}, expected ({n},)")
    if forest.value.shape != (n, n_classes):
        raise ForestError(f"the forest's value has shape {forest.value.shape}, expected ({n}, {n_classes})")
    roots = forest.roots.astype(np.int64)
    if not (0 < len(roots) <= MAX_TREES and roots.ndim == 1):
        raise ForestError(f"the forest has {len(roots)} trees; a library's holds 1 … {MAX_TREES}")
    if roots.min() < 0 or roots.max() >= n:
        raise ForestError("the forest's roots are not among its nodes")
    left, right = forest.left.astype(np.int64), forest.right.astype(np.int64)
    leaf = left < 0
    if np.any(leaf != (right < 0)):
        raise ForestError("the forest has a node with one child")
    index = np.arange(n)
    if np.any((~leaf) & ((left <= index) | (right <= index) | (left >= n) | (right >= n))):
        raise ForestError("the forest is inconsistent (a child before its parent, or outside the forest)")
    feature = forest.feature.astype(np.int64)
    if np.any((~leaf) & ((feature < 0) | (feature >= n_features))):
        raise ForestError(f"the forest splits on a feature outside the {n_features} it is given")
    shares = forest.value[leaf]
    if shares.size and (shares.min() < 0 or shares.max() > 1 or np.abs(shares.sum(axis=1) - 1).max() > 1e-6):
        raise ForestError("the forest's leaf shares must lie in [0, 1] and sum to 1")
    depth = _depths(left, right, leaf)
    if depth.max() > MAX_DEPTH:
        raise ForestError(
            f"the forest has a path {int(depth.max())} levels deep; a library's are at most {MAX_DEPTH}"
        )


def _depths(left: np.ndarray, right: np.ndarray, leaf: np.ndarray) -> np.ndarray:
    """Each node's longest distance from a root (children after parents: one pass in node order)."""
    depth = np.zeros(len(left), dtype=np.int64)
    for i in np.flatnonzero(~leaf).tolist():
        below = depth[i] + 1
        depth[left[i]] = max(depth[left[i]], below)
        depth[right[i]] = max(depth[right[i]], below)
    return depth


@njit(cache=True, nogil=True)
def _descend(rows, feature, threshold, left, right, value, roots, out):
    """out[r] += value at the leaf row r reaches, for every tree (children after parents: it ends)."""
    n_classes = value.shape[1]
    for root in roots:  # a tree's nodes stay in cache while every row walks it
        for r in range(rows.shape[0]):
            node = root
            while left[node] >= 0:
                node = left[node] if rows[r, feature[node]] <= threshold[node] else right[node]
            for k in range(n_classes):
                out[r, k] += value[node, k]
