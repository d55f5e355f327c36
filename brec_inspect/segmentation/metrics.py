"""How well a segmentation matches the truth: frame accuracy away from boundaries and boundary F1.

These are the figures bench/accuracy.py prints; tests use them too, so they live with the segmentation.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from brec_inspect.results import Segment


def frame_labels(segments: Sequence[Segment], time_s: np.ndarray, fill: str = "") -> np.ndarray:
    """The skill of every frame: frame t belongs to the segment with start_s ≤ t < end_s (the last
    segment also takes frames at or after its end, so a truth ending at the last sample covers it)."""
    labels = np.full(len(time_s), fill, dtype=object)
    ordered = sorted(segments, key=lambda s: s.start_s)
    for i, seg in enumerate(ordered):
        stop = np.inf if i == len(ordered) - 1 else seg.end_s
        labels[(time_s >= seg.start_s - 1e-9) & (time_s < stop - 1e-9)] = seg.skill
    return labels


def boundaries_of(segments: Sequence[Segment]) -> list[float]:
    """The segmentation points: where the skill changes from one segment to the next."""
    ordered = sorted(segments, key=lambda s: s.start_s)
    return [b.start_s for a, b in itertools.pairwise(ordered) if a.skill != b.skill]


def near_boundaries(time_s: np.ndarray, boundaries: Sequence[float], margin_s: float) -> np.ndarray:
    """True for frames within ±margin_s of any boundary."""
    mask = np.zeros(len(time_s), dtype=bool)
    for b in boundaries:
        mask |= np.abs(time_s - b) <= margin_s + 1e-9
    return mask


def frame_accuracy(
    predicted: np.ndarray, truth: Sequence[Segment], time_s: np.ndarray, ignore_s: float = 1.0
) -> float:
    """The fraction of frames whose predicted skill is the true one, ignoring frames within ±ignore_s of
    a true boundary (where the truth itself is a matter of judgement)."""
    true_labels = frame_labels(truth, time_s)
    keep = ~near_boundaries(time_s, boundaries_of(truth), ignore_s)
    if not keep.any():
        return float("nan")
    return float(np.mean(np.asarray(predicted, dtype=object)[keep] == true_labels[keep]))


@dataclass(frozen=True)
class BoundaryScore:
    precision: float
    recall: float
    f1: float
    matched: int


def boundary_f1(
    predicted: Sequence[float], truth: Sequence[float], tolerance_s: float = 2.0
) -> BoundaryScore:
    """Precision, recall and F1 of predicted segmentation points against the true ones, each true point
    matched at most once to a predicted point within ±tolerance_s (closest pairs first). With no true
    and no predicted points the score is perfect."""
    pairs = sorted(
        (abs(p - t), i, j)
        for i, p in enumerate(predicted)
        for j, t in enumerate(truth)
        if abs(p - t) <= tolerance_s + 1e-9
    )
    used_p: set[int] = set()
    used_t: set[int] = set()
    for _, i, j in pairs:
        if i not in used_p and j not in used_t:
            used_p.add(i)
            used_t.add(j)
    matched = len(used_p)
    if not predicted and not truth:
        return BoundaryScore(1.0, 1.0, 1.0, 0)
    precision = matched / len(predicted) if predicted else 1.0
    recall = matched / len(truth) if truth else 1.0
    f1 = 0.0 if matched == 0 else 2 * precision * recall / (precision + recall)
    return BoundaryScore(precision, recall, f1, matched)


@dataclass(frozen=True)
class BoundaryOffset:
    """A true segmentation point, the skills either side of it, and how far the nearest predicted point is
    (predicted − true, s; None when nothing was predicted)."""

    time_s: float
    ending: str
    starting: str
    offset_s: float | None


def boundary_offsets(predicted: Sequence[Segment], truth: Sequence[Segment]) -> list[BoundaryOffset]:
    """For every true segmentation point, the signed distance to the nearest predicted one. Unlike F1,
    which only says whether a point was found within the tolerance, this says *which way* the misses go:
    a skill whose ends are found consistently early or late shows it here."""
    found = np.asarray(boundaries_of(predicted), dtype=np.float64)
    ordered = sorted(truth, key=lambda s: s.start_s)
    offsets = []
    for a, b in itertools.pairwise(ordered):
        if a.skill == b.skill:
            continue
        offset = float(found[np.argmin(np.abs(found - b.start_s))] - b.start_s) if found.size else None
        offsets.append(BoundaryOffset(b.start_s, a.skill, b.skill, offset))
    return offsets


def argmax_labels(activity: np.ndarray, skills: Sequence[str]) -> np.ndarray:
    """Each frame's most active skill: the paper's "looking only at the maximum levels at each time"."""
    return np.asarray(skills, dtype=object)[np.argmax(activity, axis=1)]
