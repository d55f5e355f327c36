"""Choosing a segmentation for labelled logs: a coarse grid, the combination's weightings on its best
settings, then a coordinate search from the best; leave-one-log-out decides whether the choice carries.

Every candidate is scored on every log once (`SettingsSearch.figures`), so choosing on a subset of the
logs (the others, with one held out) costs only the candidates that subset's search visits first. A log's
held-out figures are those of the candidate the whole procedure chooses without it, refinement included,
so the held-out table says what calibration does for a log it has not seen.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from brec_inspect.segmentation.calibration import SEGMENTATION_RANGES, WEIGHT_RANGE, LogFigures, with_values
from brec_inspect.segmentation.segmenter import SegmentationParams

STAGE2_SETTINGS = 3
"""How many of stage 1's best settings get stage 2's weightings."""
REFINED_PARAMS: tuple[str, ...] = ("switch_cost_s", "min_duration_s", "lead_in_s")
"""The settings the coordinate search moves (the positive ones; a lead-in of 0 stays off)."""
REFINE_STEPS: tuple[float, ...] = (1.5, 1.22)
"""The coordinate search's factors: each setting and weight × and ÷ the first until nothing improves,
then the same with the second."""
MAX_ROUNDS = 4
"""Rounds over all coordinates per factor, at most (a round ends the search when nothing moved)."""
MAX_LINE_STEPS = 6
"""Steps one coordinate may take in one direction within a round."""
MIN_GAIN = 1e-9
"""A move must raise the mean objective by more than this (ties keep the earlier candidate)."""


@dataclass(frozen=True)
class Candidate:
    """Segmentation parameters and combination weights."""

    params: SegmentationParams
    weights: Mapping[str, float]

    @property
    def key(self) -> tuple:
        """What makes two candidates the same segmentation: the combination is a weighted mean, so
        weights that differ by one factor are one candidate."""
        total = sum(self.weights.values()) or 1.0
        return self.params, tuple(sorted((m, round(w / total, 9)) for m, w in self.weights.items()))


@dataclass(frozen=True)
class LeaveOneOut:
    """The candidates' figures (candidate × log), which candidate each held-out log got (chosen on the
    others), and the one chosen on all logs."""

    candidates: tuple[Candidate, ...]
    figures: tuple[tuple[LogFigures, ...], ...]
    held_out_choice: tuple[int, ...]
    chosen: int

    def held_out(self, log: int) -> LogFigures:
        return self.figures[self.held_out_choice[log]][log]

    def default(self, log: int) -> LogFigures:
        return self.figures[0][log]


def carries(held_out: Sequence[LogFigures], default: Sequence[LogFigures]) -> bool:
    """Whether a choice carries to logs it was not chosen on: the held-out logs (each scored with what
    was chosen without it) beat the starting parameters on the same logs in mean objective. A mean, so
    one log that loses does not veto what the others gain; ties keep the starting parameters."""
    gains = [h.objective - d.objective for h, d in zip(held_out, default, strict=True)]
    return bool(gains) and float(np.mean(gains)) > 0


def leave_one_log_out(figures: np.ndarray) -> tuple[tuple[int, ...], int]:
    """For an objective table (candidate × log; candidate 0 = the starting parameters): the candidate
    each log gets when it is held out (the best mean over the other logs), and the final choice: the best
    mean over all logs where the held-out logs' mean beats the starting parameters', else the starting
    parameters. Ties go to the earlier candidate, the starting parameters first."""
    n_logs = figures.shape[1]
    if n_logs < 2:
        return (int(np.argmax(figures[:, 0])),) if n_logs else (), int(np.argmax(figures.mean(axis=1)))
    choices = tuple(int(np.argmax(np.delete(figures, i, axis=1).mean(axis=1))) for i in range(n_logs))
    held_out = np.mean([figures[c, i] for i, c in enumerate(choices)])
    chosen = int(np.argmax(figures.mean(axis=1))) if held_out > figures[0].mean() else 0
    return choices, chosen


class SettingsSearch:
    """The candidates tried so far and their figures on every log.

    `evaluate(candidate)` scores one candidate on every log; `progress(done, total)` is told as
    candidates are scored (`total` grows with the coordinate search, which cannot know its length);
    `limits(logs)`: the largest value of some settings when choosing on those logs (from their labels
    only, so a held-out log's labels do not steer its own choice; the starting point is always tried).
    """

    def __init__(
        self,
        evaluate: Callable[[Candidate], tuple[LogFigures, ...]],
        n_logs: int,
        progress: Callable[[int, int], None] | None = None,
        limits: Callable[[Sequence[int]], Mapping[str, float]] | None = None,
    ) -> None:
        self.evaluate = evaluate
        self.n_logs = n_logs
        self.progress = progress
        self.limits = limits
        self._limits: Mapping[str, float] = {}
        self.candidates: list[Candidate] = []
        self.figures: list[tuple[LogFigures, ...]] = []
        self.expected = 0
        self._index: dict[tuple, int] = {}

    def score(self, candidate: Candidate) -> int:
        """The candidate's index, scoring it on every log the first time it is seen."""
        key = candidate.key
        if key not in self._index:
            self._index[key] = len(self.candidates)
            self.candidates.append(candidate)
            self.figures.append(self.evaluate(candidate))
            self.expected = max(self.expected, len(self.candidates))
            if self.progress is not None:
                self.progress(len(self.candidates), self.expected)
        return self._index[key]

    def allowed(self, candidate: Candidate) -> bool:
        """Whether the candidate's settings are within the limits of the logs being chosen on, and
        within the ranges a library may hold (`calibration.SEGMENTATION_RANGES`, `WEIGHT_RANGE`)."""
        params = candidate.params
        return (
            all(getattr(params, name) <= high for name, high in self._limits.items())
            and all(low <= getattr(params, name) <= high for name, (low, high) in SEGMENTATION_RANGES.items())
            and all(WEIGHT_RANGE[0] <= w <= WEIGHT_RANGE[1] for w in candidate.weights.values())
        )

    def objective(self, index: int, logs: Sequence[int]) -> float:
        """The mean objective (frame accuracy + boundary F1) of a candidate over some logs."""
        return float(np.mean([self.figures[index][i].objective for i in logs]))

    def choose(
        self,
        logs: Sequence[int],
        stage1: Sequence[Candidate],
        weightings: Sequence[Mapping[str, float]],
        refine: bool = True,
    ) -> int:
        """The best candidate on `logs`: stage 1 (stage1[0] is the starting point), stage 2 (the
        weightings on stage 1's STAGE2_SETTINGS best), then the coordinate search from the best."""
        self._limits = self.limits(logs) if self.limits is not None else {}
        first = [self.score(c) for c in stage1[:1]] + [self.score(c) for c in stage1[1:] if self.allowed(c)]
        ranked = sorted(first, key=lambda i: -self.objective(i, logs))[:STAGE2_SETTINGS]
        second = [self.score(Candidate(self.candidates[i].params, w)) for i in ranked for w in weightings]
        best = self._best(first + second, logs)
        return self.refine(best, logs) if refine else best

    def refine(self, start: int, logs: Sequence[int]) -> int:
        """Coordinate search from `start`: each positive setting of REFINED_PARAMS and each positive
        weight multiplied (or divided) by a factor of REFINE_STEPS as long as that raises the mean
        objective on `logs`, one coordinate after the other."""
        current = start
        for factor in REFINE_STEPS:
            for _ in range(MAX_ROUNDS):
                before = current
                for coordinate in coordinates(self.candidates[current]):
                    for f in (factor, 1 / factor):
                        moved = False
                        for _ in range(MAX_LINE_STEPS):
                            move = moved_by(self.candidates[current], coordinate, f)
                            if not self.allowed(move):
                                break
                            self.expected = max(self.expected, len(self.candidates) + 1)
                            j = self.score(move)
                            if not self.objective(j, logs) > self.objective(current, logs) + MIN_GAIN:
                                break
                            current, moved = j, True
                        if moved:
                            break
                if current == before:
                    break
        return current

    def _best(self, indices: Sequence[int], logs: Sequence[int]) -> int:
        """The best of `indices` on `logs`; ties go to the earlier one."""
        return max(indices, key=lambda i: (self.objective(i, logs), -indices.index(i)))


def coordinates(candidate: Candidate) -> list[str]:
    """What the coordinate search may move: the positive settings of REFINED_PARAMS and the positive
    weights (`weight_<recognizer>`)."""
    params = [name for name in REFINED_PARAMS if getattr(candidate.params, name) > 0]
    return params + [f"weight_{m}" for m, w in candidate.weights.items() if w > 0]


def moved_by(candidate: Candidate, coordinate: str, factor: float) -> Candidate:
    """The candidate with one coordinate (`coordinates`) multiplied by `factor`."""
    if coordinate.startswith("weight_"):
        method = coordinate.removeprefix("weight_")
        return Candidate(candidate.params, {**candidate.weights, method: candidate.weights[method] * factor})
    value = getattr(candidate.params, coordinate) * factor
    return Candidate(with_values(candidate.params, {coordinate: value}), candidate.weights)


def leave_one_log_out_search(
    search: SettingsSearch,
    stage1: Sequence[Candidate],
    weightings: Sequence[Mapping[str, float]],
    refine: bool = True,
) -> LeaveOneOut:
    """The whole choice made once per held-out log (on the others) and once on all logs; the latter is
    taken where the held-out logs show that it `carries`, else the starting point (stage1[0])."""
    every = list(range(search.n_logs))
    search.expected = len(stage1) + STAGE2_SETTINGS * len(weightings)
    start = search.score(stage1[0])
    if search.n_logs < 2:
        chosen = search.choose(every, stage1, weightings, refine)
        choices: tuple[int, ...] = (chosen,) * search.n_logs
    else:
        choices = tuple(
            search.choose([j for j in every if j != i], stage1, weightings, refine) for i in every
        )
        chosen = search.choose(every, stage1, weightings, refine)
        held_out = [search.figures[c][i] for i, c in enumerate(choices)]
        if not carries(held_out, [search.figures[start][i] for i in every]):
            chosen = start
    return LeaveOneOut(tuple(search.candidates), tuple(search.figures), choices, chosen)
