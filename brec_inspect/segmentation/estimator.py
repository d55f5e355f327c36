"""`BehaviorSegmenter`: a skill library's segmentation in the scikit-learn estimator shape, fitted to a
user's labelled logs.

    seg = BehaviorSegmenter(library, switch_cost_s=1.5)   # hyper-parameters as given (get/set_params)
    seg.fit(streams, labels)                              # calibrates: params_, weights_, calibration_
    seg.predict(stream)                                   # -> segments
    seg.score(stream, labels)                             # (frame accuracy + boundary F1) / 2

Where a skill "begins" is a convention, and users differ there; `fit` chooses the segmentation parameters
(switching cost, minimum duration, lead-in, holds) and the combination's weights that reproduce the user's
labelled spans, by leave-one-log-out, so a setting that only fits one log is not taken. Scoring a log with
the recognizers is the expensive part and does not depend on these parameters, so every log is scored
once (`prepare`, a `PreparedLog`) and each candidate only re-runs the search.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from sklearn.base import BaseEstimator

from brec_inspect.errors import BrecError
from brec_inspect.results import Segment
from brec_inspect.segmentation.calibration import (
    Calibration,
    CalibrationLog,
    LogFigures,
    check_weights,
    default_weights,
)
from brec_inspect.segmentation.combine import RECOGNIZERS, combine
from brec_inspect.segmentation.fitting import (
    Candidate,
    LeaveOneOut,
    SettingsSearch,
    leave_one_log_out,
    leave_one_log_out_search,
)
from brec_inspect.segmentation.grid import param_candidates, weight_candidates
from brec_inspect.segmentation.labelled import (
    labelled_boundaries,
    labelled_figures,
    labelled_median_s,
    skill_of,
    span_limits,
    tolerance_for,
)
from brec_inspect.segmentation.quiet import sensor_tolerances, sight_distance
from brec_inspect.segmentation.segmenter import SegmentationParams, segment_activity
from brec_inspect.stream import DEFAULT_MAX_GAP_S, EventStream, resample

if TYPE_CHECKING:
    from brec_inspect.models.library import SkillLibrary

PARAM_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(SegmentationParams))
WEIGHT_NAMES: Mapping[str, str] = {f"weight_{m}": m for m in RECOGNIZERS}
"""The estimator's hyper-parameters for the combination: weight_beta, weight_aann, weight_s, weight_context
(one per registered recognizer; a library without an optional one leaves its weight out)."""

MIN_BOUNDARIES = 2
"""The fewest labelled boundaries (in all logs together) calibration accepts."""

Labels = Sequence[Segment]
"""A log's labelled spans (`Segment.label`, or its skill, names the skill)."""


@dataclass(frozen=True)
class PreparedLog:
    """A log scored once: what the search needs, whatever the parameters (the recognizers' activity on
    the library clock and each scaled sensor's distance from its rest level)."""

    path: str
    time_s: np.ndarray
    activity: Mapping[str, np.ndarray]
    rest_distance: np.ndarray | None


def prepare(stream: EventStream | PreparedLog, library: SkillLibrary, max_gap_s: float = DEFAULT_MAX_GAP_S,
            device: str = "cpu") -> PreparedLog:  # fmt: skip
    """Score a log (raw units, its own clock) with all three recognizers, once.

    Raises:
        LibraryError: the log's channels do not fit the library.
    """
    if isinstance(stream, PreparedLog):
        return stream
    library.check_compatible(stream)
    on_clock = resample(stream, library.params.rate_hz, max_gap_s)
    activity = library.score(on_clock, device=device)
    distance = None
    if library.sensor_rest is not None:
        distance = sight_distance(library.scale(on_clock)[0].x, library.sensor_rest)
    return PreparedLog(stream.source.path, on_clock.time_s, activity, distance)


def segment_prepared(
    log: PreparedLog, library: SkillLibrary, params: SegmentationParams, weights: Mapping[str, float]
) -> tuple[Segment, ...]:
    """The segments `brec_inspect.analysis.analyse` finds with these parameters and weights."""
    held = {m: w for m, w in weights.items() if m in log.activity}  # an older library lacks optional ones
    combined = combine(log.activity, held, training=library.training_activity)
    quiet = None
    if log.rest_distance is not None and params.quiet_tolerance > 0:
        limits = sensor_tolerances(
            library.side_mask, params.quiet_tolerance, params.side_quiet_tolerance, library.sensor_noise
        )
        quiet = np.all(log.rest_distance <= limits, axis=1)
    found = segment_activity(
        combined, library.skills, log.time_s, params, quiet=quiet, hold_s=library.quiet_hold_s
    )
    return found.segments


class BehaviorSegmenter(BaseEstimator):
    """Segments logs with a skill library; `fit` calibrates the segmentation to labelled logs.

    Hyper-parameters are `SegmentationParams`' fields, the combination's weights (`weight_beta`,
    `weight_aann`, `weight_s`, `weight_context`), `grid` (None: the default grid, `segmentation.grid`;
    `{}`: fit keeps the given parameters, for `GridSearchCV` to search them instead), `refine` (a
    coordinate search from the grid's best, `fitting.SettingsSearch.refine`), `tolerance_s`
    (the boundary tolerance of the figures; None: from the labelled spans, `labelled.tolerance_for`) and
    `max_gap_s`, `device` (as `analyse`). What fit learns: `params_`, `weights_`, `calibration_`,
    `search_` (every candidate's figures, a `LeaveOneOut`).

    Logs are EventStreams (raw units) or `PreparedLog`s (`prepare`, scored once and reused); labels are
    sequences of Segments naming skills of the library.
    """

    def __init__(
        self,
        library: SkillLibrary | None = None,
        *,
        switch_cost_s: float = SegmentationParams.switch_cost_s,
        min_duration_s: float = SegmentationParams.min_duration_s,
        unknown_level: float = SegmentationParams.unknown_level,
        unknown_min_duration_s: float = SegmentationParams.unknown_min_duration_s,
        lead_in_s: float = SegmentationParams.lead_in_s,
        lead_in_penalty: float = SegmentationParams.lead_in_penalty,
        lead_in_min_evidence_s: float = SegmentationParams.lead_in_min_evidence_s,
        quiet_tolerance: float = SegmentationParams.quiet_tolerance,
        side_quiet_tolerance: float = SegmentationParams.side_quiet_tolerance,
        quiet_hold: bool = SegmentationParams.quiet_hold,
        weight_beta: float = 1.0,
        weight_aann: float = 1.0,
        weight_s: float = 1.0,
        weight_context: float = 1.0,
        grid: Mapping[str, Sequence] | None = None,
        refine: bool = True,
        tolerance_s: float | None = None,
        max_gap_s: float = DEFAULT_MAX_GAP_S,
        device: str = "cpu",
    ) -> None:
        self.library = library
        self.switch_cost_s = switch_cost_s
        self.min_duration_s = min_duration_s
        self.unknown_level = unknown_level
        self.unknown_min_duration_s = unknown_min_duration_s
        self.lead_in_s = lead_in_s
        self.lead_in_penalty = lead_in_penalty
        self.lead_in_min_evidence_s = lead_in_min_evidence_s
        self.quiet_tolerance = quiet_tolerance
        self.side_quiet_tolerance = side_quiet_tolerance
        self.quiet_hold = quiet_hold
        self.weight_beta = weight_beta
        self.weight_aann = weight_aann
        self.weight_s = weight_s
        self.weight_context = weight_context
        self.grid = grid
        self.refine = refine
        self.tolerance_s = tolerance_s
        self.max_gap_s = max_gap_s
        self.device = device

    @classmethod
    def from_calibration(cls, library: SkillLibrary, calibration: Calibration, **kwargs) -> BehaviorSegmenter:
        """An estimator whose hyper-parameters are a calibration's."""
        weights = {f"weight_{m}": w for m, w in calibration.weights.items()}
        return cls(library, **dataclasses.asdict(calibration.params), **weights, **kwargs)

    # The given hyper-parameters ------------------------------------------------------------------------
    def segmentation_params(self) -> SegmentationParams:
        return SegmentationParams(**{name: getattr(self, name) for name in PARAM_NAMES})

    def combination_weights(self) -> dict[str, float]:
        weights = {m: float(getattr(self, name)) for name, m in WEIGHT_NAMES.items()}
        check_weights(weights)
        return weights

    def _library(self) -> SkillLibrary:
        if self.library is None:
            raise BrecError("BehaviorSegmenter needs a skill library")
        return self.library

    # Fitting -------------------------------------------------------------------------------------------
    def prepare(self, logs: Sequence[EventStream | PreparedLog]) -> list[PreparedLog]:
        """Score every log once; pass the result to fit, predict and score as often as needed."""
        return [prepare(log, self._library(), self.max_gap_s, self.device) for log in _as_list(logs)]

    def fit(
        self,
        logs: Sequence[EventStream | PreparedLog],
        labels: Sequence[Labels],
        paths: Sequence[tuple[str, str]] | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> BehaviorSegmenter:
        """Calibrate to labelled logs: the grid, its weightings and (with `refine`) a coordinate search
        from the best, each candidate scored on every log; chosen by leave-one-log-out
        (`fitting.leave_one_log_out_search`). `paths`: (path, sha256) per log for the record (default: the
        streams' paths, no digest); `progress(done, total)` is told as candidates are scored.

        Raises:
            BrecError: labels naming skills the library lacks, logs and labels that differ in number,
                fewer than two labelled boundaries in all (unless grid={}, which searches nothing);
                LibraryError: channels that do not fit.
        """
        library = self._library()
        logs, labels = _as_list(logs), [list(item) for item in _as_list(labels, nested=True)]
        if len(logs) != len(labels):
            raise BrecError(f"{len(logs)} logs but {len(labels)} label sets")
        check_labels(labels, library.skills, min_boundaries=0 if self.grid == {} else MIN_BOUNDARIES)
        prepared = self.prepare(logs)
        tolerance = self.tolerance_s or tolerance_for(labels)
        base = Candidate(self.segmentation_params(), self.combination_weights())
        stage1 = [base, *(Candidate(p, base.weights)
                          for p in param_candidates(base.params, self.grid, labelled_median_s(labels))
                          if p != base.params)]  # fmt: skip
        weightings = [w for w in weight_candidates(self.grid) if w != base.weights
                      and any(v > 0 for m, v in w.items() if m in library.methods)]  # fmt: skip

        def evaluate(candidate: Candidate) -> tuple[LogFigures, ...]:
            return tuple(
                labelled_figures(segment_prepared(log, library, candidate.params, candidate.weights),
                                 spans, log.time_s, tolerance)
                for log, spans in zip(prepared, labels, strict=True)
            )  # fmt: skip

        search = SettingsSearch(
            evaluate, len(prepared), progress, lambda chosen: span_limits([labels[i] for i in chosen])
        )
        refine = self.refine and self.grid != {}
        self.search_ = leave_one_log_out_search(search, stage1, weightings, refine)
        if progress is not None:
            progress(len(search.candidates), len(search.candidates))
        chosen = self.search_.candidates[self.search_.chosen]
        self.params_ = chosen.params
        self.weights_ = dict(chosen.weights)
        records = paths or [(log.path, "") for log in prepared]
        self.calibration_ = Calibration(self.params_, self.weights_, tuple(
            _record(path, digest, self.search_, i) for i, (path, digest) in enumerate(records)
        ))  # fmt: skip
        self.tolerance_ = tolerance
        return self

    # Using ---------------------------------------------------------------------------------------------
    def _fitted(self) -> tuple[SegmentationParams, Mapping[str, float]]:
        """The fitted parameters, or the given ones before fit (a segmenter with defaults segments too)."""
        if hasattr(self, "params_"):
            return self.params_, self.weights_
        return self.segmentation_params(), self.combination_weights()

    def predict(self, logs: EventStream | PreparedLog | Sequence) -> tuple[Segment, ...] | list:
        """The segments of one log, or a list of them for a sequence of logs."""
        params, weights = self._fitted()
        library = self._library()
        if isinstance(logs, EventStream | PreparedLog):
            return segment_prepared(self.prepare([logs])[0], library, params, weights)
        return [segment_prepared(log, library, params, weights) for log in self.prepare(logs)]

    def figures(self, log: EventStream | PreparedLog, labels: Labels) -> LogFigures:
        """Frame accuracy and boundary F1 of the segments against one log's labels."""
        prepared = self.prepare([log])[0]
        tolerance = self.tolerance_s or getattr(self, "tolerance_", None) or tolerance_for([labels])
        return labelled_figures(self.predict(prepared), labels, prepared.time_s, tolerance)

    def score(self, logs: EventStream | PreparedLog | Sequence, labels: Labels | Sequence[Labels]) -> float:
        """(frame accuracy + boundary F1) / 2 against the labels, averaged over the logs given."""
        if isinstance(logs, EventStream | PreparedLog):
            return self.figures(logs, labels).objective / 2  # type: ignore[arg-type]
        pairs = list(zip(_as_list(logs), _as_list(labels, nested=True), strict=True))
        return float(np.mean([self.figures(log, spans).objective / 2 for log, spans in pairs]))


def check_labels(labels: Sequence[Labels], skills: Sequence[str], min_boundaries: int = 2) -> None:
    """Refuse labels that name skills the library lacks, or that hold fewer than `min_boundaries`
    boundaries in all (with fewer, where a skill begins is not something the labels show).

    Raises:
        BrecError: naming the skills and the library's.
    """
    named = {skill_of(s) for spans in labels for s in spans}
    unknown = sorted(named - set(skills))
    if unknown:
        raise BrecError(
            f"the labels name skill(s) {', '.join(unknown)} that the library lacks (it has "
            f"{', '.join(skills)}); rename those labels, or train those skills first "
            "(brec-inspect train --from-labels)"
        )
    count = sum(len(labelled_boundaries(spans)) for spans in labels)
    if count < min_boundaries:
        raise BrecError(
            f"the labels hold {count} boundar{'y' if count == 1 else 'ies'} between touching segments of "
            f"different skills; calibration needs at least {'two' if min_boundaries == 2 else min_boundaries}"
        )


def _record(path: str, digest: str, search: LeaveOneOut, i: int) -> CalibrationLog:
    return CalibrationLog(path, digest, search.default(i), search.held_out(i))


def _as_list(items, nested: bool = False) -> list:
    """A sequence of logs (or label sets) as a list; sklearn's splitters may hand over numpy arrays."""
    if isinstance(items, np.ndarray):
        return list(items)
    if nested and items and isinstance(items[0], Segment):
        return [items]
    return list(items)


__all__ = [
    "BehaviorSegmenter",
    "PreparedLog",
    "check_labels",
    "default_weights",
    "leave_one_log_out",
    "prepare",
]
