"""How well a segmentation matches a user's labelled spans, where the labels may cover only part of a log.

The figures are the dev set's (frame accuracy away from boundaries, boundary F1 one-to-one within a
tolerance), counted only where the user said something: frames inside a labelled span, boundaries
between labelled spans that touch, and predicted boundaries inside the labelled stretches (not near the
open edge of a span, where the unlabelled rest of the log may begin anything).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from brec_inspect.results import Segment
from brec_inspect.segmentation.calibration import LogFigures
from brec_inspect.segmentation.metrics import boundaries_of, boundary_f1, frame_labels, near_boundaries

BOUNDARY_TOLERANCE_S = 2.0
"""The dev set's boundary tolerance (±2 s); frames within half of it of a boundary are left out."""
TOLERANCE_SHARE = 0.1
"""For skills that last seconds rather than half a minute, the tolerance is this share of the labelled
spans' median duration instead (a 3-s reach is found to ±0.3 s), so the figures mean the same for an
arm at 100 Hz as for a mobile robot at 10 Hz."""
TOUCH_S = 1e-3
"""Two labelled spans closer than this touch: the skill changes there."""


def skill_of(segment: Segment) -> str:
    """The skill a labelled span names: the user's label, else its skill."""
    return segment.label or segment.skill


def labelled_boundaries(spans: Sequence[Segment]) -> list[float]:
    """Where the labelled skill changes between touching spans."""
    ordered = sorted(spans, key=lambda s: s.start_s)
    return [b.start_s for a, b in itertools.pairwise(ordered)
            if abs(b.start_s - a.end_s) <= TOUCH_S and skill_of(a) != skill_of(b)]  # fmt: skip


def labelled_median_s(labels: Sequence[Sequence[Segment]]) -> float:
    """The median duration of the labelled spans (touching spans of one skill joined)."""
    durations = []
    for spans in labels:
        joined: list[list[float]] = []
        for s in sorted(spans, key=lambda s: s.start_s):
            if joined and abs(s.start_s - joined[-1][1]) <= TOUCH_S and skill_of(s) == joined[-1][2]:
                joined[-1][1] = s.end_s
            else:
                joined.append([s.start_s, s.end_s, skill_of(s)])
        durations += [b - a for a, b, _ in joined]
    return float(np.median(durations)) if durations else 0.0


SHORTEST_SPAN_SHARE = 0.25
"""Calibration's minimum durations stay within this share of the shortest labelled span."""
SHORTEST_SPAN_ADVANTAGE = 0.4
"""The activity margin (on the combination's 0–1 scale) a span as short as the shortest labelled one is
assumed to have over its neighbours: its two switches may cost at most that margin × its duration. The
defaults keep within it: our L-demonstration's 7.5-s FRW allows 0.4 × 7.5 s / 2 = 1.5 s, and their
switching cost is 1.0 s."""


def span_limits(labels: Sequence[Sequence[Segment]]) -> dict[str, float]:
    """The largest minimum duration and switching cost calibration may choose for these labels, so that
    the shortest labelled span can still be found: a minimum duration of SHORTEST_SPAN_SHARE of it, a
    switching cost that SHORTEST_SPAN_ADVANTAGE over it pays twice (entering and leaving). Logs other
    than the labelled ones may hold short spans too, which no figure on the labelled ones shows."""
    durations = [s.end_s - s.start_s for spans in labels for s in _joined(spans)]
    if not durations:
        return {}
    shortest = min(durations)
    return {"min_duration_s": SHORTEST_SPAN_SHARE * shortest,
            "switch_cost_s": SHORTEST_SPAN_ADVANTAGE * shortest / 2}  # fmt: skip


def _joined(spans: Sequence[Segment]) -> list[Segment]:
    """The labelled spans with touching spans of one skill joined."""
    out: list[Segment] = []
    for s in sorted(spans, key=lambda s: s.start_s):
        if out and abs(s.start_s - out[-1].end_s) <= TOUCH_S and skill_of(s) == skill_of(out[-1]):
            out[-1] = Segment(out[-1].start_s, s.end_s, out[-1].skill, out[-1].score, label=out[-1].label)
        else:
            out.append(s)
    return out


def tolerance_for(labels: Sequence[Sequence[Segment]]) -> float:
    """The boundary tolerance for these labels: the dev set's ±2 s, or less for short skills."""
    median = labelled_median_s(labels)
    return BOUNDARY_TOLERANCE_S if median <= 0 else min(BOUNDARY_TOLERANCE_S, TOLERANCE_SHARE * median)


def labelled_figures(
    segments: Sequence[Segment], spans: Sequence[Segment], time_s: np.ndarray, tolerance_s: float
) -> LogFigures:
    """Frame accuracy and boundary F1 of `segments` against the labelled `spans` (same clock)."""
    time_s = np.asarray(time_s, dtype=np.float64)
    truth = np.full(len(time_s), "", dtype=object)
    covered = np.zeros(len(time_s), dtype=bool)
    for s in spans:
        inside = (time_s >= s.start_s - 1e-9) & (time_s < s.end_s - 1e-9)
        truth[inside] = skill_of(s)
        covered |= inside
    true_b = labelled_boundaries(spans)
    keep = covered & ~near_boundaries(time_s, true_b, tolerance_s / 2)
    predicted = frame_labels(segments, time_s)
    accuracy = float(np.mean(predicted[keep] == truth[keep])) if keep.any() else 0.0
    found = [b for b in boundaries_of(segments) if _counted(b, spans, tolerance_s)]
    return LogFigures(accuracy, boundary_f1(found, true_b, tolerance_s).f1)


def _counted(boundary: float, spans: Sequence[Segment], tolerance_s: float) -> bool:
    """A predicted boundary counts inside a labelled span, but not within the tolerance of an open edge
    (a span edge no other span touches)."""
    starts = {round(s.start_s, 3) for s in spans}
    ends = {round(s.end_s, 3) for s in spans}
    for s in spans:
        low = s.start_s if round(s.start_s, 3) in ends else s.start_s + tolerance_s
        high = s.end_s if round(s.end_s, 3) in starts else s.end_s - tolerance_s
        if low - 1e-9 <= boundary <= high + 1e-9:
            return True
    return False
