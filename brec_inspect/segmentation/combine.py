"""The combination of the recognizers' activity levels that the default segmentation uses.

Each recognizer's levels mean different things per skill: β's SLALOM controller agrees with most turning
(≈0.75 on every skill's demonstration), an AANN's own skill may sit at 0.45 and the others at 0.1.
Comparing raw levels across skills therefore favours the generous models. When the library knows what
each model gives on the training demonstrations (`SkillLibrary.training_activity`), every column is first
put on one scale: 0 where the model sits on the *other* skills' demonstrations, 1 where it sits on its
own. The combination is then the weighted mean over recognizers (`COMBINATION_WEIGHTS`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.models import registry

RECOGNIZERS: tuple[str, ...] = registry.NAMES
"""The recognizers' names (brec_inspect.models.registry), the keys of an activity mapping (a library
older than an optional recognizer, or merged from two, holds fewer: `SkillLibrary.methods`)."""

RECOGNIZER_NAMES: Mapping[str, str] = registry.TITLES

COMBINED = "combined"

COMBINATION_WEIGHTS: Mapping[str, float] = {e.name: e.weight for e in registry.ENTRIES}
"""How much each recognizer counts in the combination (`RecognizerEntry.weight`): the paper's three once
each, Context-Comparison twice. β, AANN and S were weighed against each other with `python -m
bench.accuracy --tune` on tuning draws and checked on two further draws: equal. Context-Comparison's
forest counting twice was measured on 16 spaced random-domain draws in IR counts and in ROS units
(`bench.draws`, docs/experiments.md, "Context-Comparison counts twice"). Where a recognizer is missing
(an older or merged library) the others keep their weights."""

ALTERNATIVE_WEIGHTS: Mapping[str, float] = dict.fromkeys(RECOGNIZERS, 1.0)
"""The weights the other readings of a log (brec_inspect.interpretations) are searched and ranked with
when the segmentation uses the defaults: every recognizer once. Context-Comparison is a classifier whose
probabilities share one unit over the skills, so a search without its best skill hands that skill's
share to its runner-up (a slalom without SLALOM reads as AVOID); β, AANN and S judge each skill on its
own, which is what "what else could it be" asks. Counting Context-Comparison twice there too, the
nominal robot's slalom demonstrations had a reading that alternates between the wall sides among the
top three in 6 of 20 instead of 13 (docs/experiments.md, "Context-Comparison counts twice")."""

MIN_SPREAD = 0.05
"""The smallest on − off gap a column is divided by (a model that tells its skill apart by less than this
on its own training data is not magnified into a confident one)."""


def calibrate(levels: np.ndarray, training: np.ndarray) -> np.ndarray:
    """One recognizer's activity (T × n_skills) rescaled per skill j: (α − off_j) / (on_j − off_j),
    clipped to [0, 1], where on_j = training[j, j] and off_j is the mean of training[i, j] over the other
    skills i (training[i, j]: mean activity of skill j's model on skill i's training demonstrations).
    NaN entries (unknown, e.g. in merged libraries) are left out; a column without an off level is kept.

    Raises:
        BrecError: the training matrix does not fit the activity's skills.
    """
    levels = np.asarray(levels, dtype=np.float64)
    training = np.asarray(training, dtype=np.float64)
    n = levels.shape[1]
    if training.shape != (n, n):
        raise BrecError(f"training activity has shape {training.shape}, expected ({n}, {n})")
    on = np.diag(training).copy()
    known = np.isfinite(training) & ~np.eye(n, dtype=bool)
    counts = known.sum(axis=0)
    off = np.where(counts > 0, np.where(known, training, 0.0).sum(axis=0) / np.maximum(counts, 1), np.nan)
    usable = np.isfinite(on) & np.isfinite(off)
    off = np.where(usable, off, 0.0)
    spread = np.where(usable, np.maximum(on - off, MIN_SPREAD), 1.0)
    return np.clip((levels - off) / spread, 0.0, 1.0)


def combine(
    activity: Mapping[str, np.ndarray],
    weights: Mapping[str, float] | None = None,
    training: Mapping[str, np.ndarray] | None = None,
) -> np.ndarray:
    """The weighted mean of the recognizers' activity matrices (each T × n_skills, in [0, 1]), each first
    calibrated with `training[method]` where given (see `calibrate`).

    With the default weights, recognizers the activity lacks (an optional one that an older or a merged
    library does not hold, see brec_inspect.models.registry) are left out.

    Raises:
        BrecError: a weighted recognizer is missing, or the matrices differ in shape.
    """
    used = _used_weights(activity, weights)
    return _weighted_mean(_calibrated(activity, used, training), used)


def combinations(
    activity: Mapping[str, np.ndarray],
    weights: Mapping[str, float] | None = None,
    training: Mapping[str, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """`combine` and `alternatives_combination` of the same activity, what an analysis segments and
    what it searches the other readings on, calibrating each recognizer's levels once for both."""
    used = _used_weights(activity, weights)
    other = _alternative_weights(activity, weights)
    levels = _calibrated(activity, {**used, **(other or {})}, training)
    return _weighted_mean(levels, used), None if other is None else _weighted_mean(levels, other)


def alternatives_combination(
    activity: Mapping[str, np.ndarray],
    weights: Mapping[str, float] | None = None,
    training: Mapping[str, np.ndarray] | None = None,
) -> np.ndarray | None:
    """The combination the other readings are searched on (`ALTERNATIVE_WEIGHTS`) where the
    segmentation combines with the default weights (`weights` None) and that differs from it; None
    otherwise (given or calibrated weights serve both, as does a library without Context-Comparison)."""
    other = _alternative_weights(activity, weights)
    return None if other is None else combine(activity, other, training)


def _alternative_weights(
    activity: Mapping[str, np.ndarray], weights: Mapping[str, float] | None
) -> dict[str, float] | None:
    """`ALTERNATIVE_WEIGHTS` over the recognizers the activity holds, where `alternatives_combination`
    has a combination of its own; None where it has none."""
    if weights is not None:
        return None
    present = [m for m in RECOGNIZERS if m in activity]
    if all(ALTERNATIVE_WEIGHTS[m] == COMBINATION_WEIGHTS[m] for m in present):
        return None
    return {m: ALTERNATIVE_WEIGHTS[m] for m in present}


def _used_weights(
    activity: Mapping[str, np.ndarray], weights: Mapping[str, float] | None
) -> dict[str, float]:
    """The positive weights of a combination (the defaults where None), checked against the activity.

    Raises:
        BrecError: no positive weight, a weighted recognizer is missing, or the matrices differ in shape.
    """
    if weights is None:
        weights = {m: w for m, w in COMBINATION_WEIGHTS.items() if m in activity}
    used = {m: float(w) for m, w in dict(weights).items() if w > 0}
    if not used:
        raise BrecError("the combination needs at least one recognizer with a positive weight")
    missing = sorted(set(used) - set(activity))
    if missing:
        raise BrecError(f"the combination needs the activity of {missing}; have {sorted(activity)}")
    shapes = {np.shape(activity[m]) for m in used}
    if len(shapes) != 1:
        raise BrecError(f"the recognizers' activity matrices differ in shape: {sorted(shapes)}")
    return used


def _calibrated(
    activity: Mapping[str, np.ndarray], methods: Iterable[str], training: Mapping[str, np.ndarray] | None
) -> dict[str, np.ndarray]:
    """Each named recognizer's levels, on its training scale where `training` has its matrix."""
    training = training or {}
    out = {}
    for method in methods:
        levels = np.asarray(activity[method], dtype=np.float64)
        if training.get(method) is not None:
            levels = calibrate(levels, training[method])
        out[method] = levels
    return out


def _weighted_mean(levels: Mapping[str, np.ndarray], used: Mapping[str, float]) -> np.ndarray:
    total = sum(used.values())
    return sum(weight * levels[method] for method, weight in used.items()) / total
