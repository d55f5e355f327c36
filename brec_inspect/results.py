"""What an analysis of one log produces: activity levels, suggested segments, alternative interpretations.

These plain values are all the views (Rerun viewer, reports) and the labels need; they know nothing of
file formats or of how the recognizers work. `Analysis.to_json` is the `segment` command's JSON contract.
"""

from __future__ import annotations

import json
import re
import secrets
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from brec_inspect.json_floats import float_arrays_json
from brec_inspect.stream import EventStream

UNKNOWN_SKILL = "unknown"
"""The skill of a segment where no skill of the library is active."""

TIME_DECIMALS = 6
"""Times and rates in the JSON are rounded to microseconds: finer than any log's clock, and rid of the
float noise of sums and quotients (`38.800000000000004` s, `9.999999999999991` Hz)."""


def json_time(value: float) -> float:
    """A time (s) or rate (Hz) as the JSON holds it."""
    return round(float(value), TIME_DECIMALS) + 0.0  # + 0.0: never "-0.0"


@dataclass(frozen=True)
class Segment:
    """A contiguous span [start_s, end_s) of the log attributed to one skill (or `unknown`).

    `label` is the user's own name for the span (labeling), None where the user has not named it.
    """

    start_s: float
    end_s: float
    skill: str
    score: float
    label: str | None = None

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    def to_dict(self) -> dict:
        d = {
            "start_s": json_time(self.start_s),
            "end_s": json_time(self.end_s),
            "skill": self.skill,
            "score": float(self.score),
        }
        if self.label is not None:
            d["label"] = self.label
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> Segment:
        return cls(float(d["start_s"]), float(d["end_s"]), str(d["skill"]), float(d["score"]), d.get("label"))


@dataclass(frozen=True)
class Interpretation:
    """One reading of the whole demonstration: a sequence of segments and how well it fits (higher = better).

    `name` says how it was found (e.g. "fine", "coarse", "without SLALOM"), for people reading a report.
    `score` is the search's objective per frame: of the segmentation's combination for the first reading
    of an analysis, and of the combination the other readings were searched on for the others, which
    follow in its order (brec_inspect.interpretations; the two are the same unless the segmentation
    counts Context-Comparison twice, as it does by default).
    """

    score: float
    segments: tuple[Segment, ...]
    name: str = ""

    @property
    def skill_sequence(self) -> tuple[str, ...]:
        return tuple(s.skill for s in self.segments)

    @property
    def boundaries_s(self) -> tuple[float, ...]:
        """The segmentation points: every start time but the first."""
        return tuple(s.start_s for s in self.segments[1:])

    def to_dict(self) -> dict:
        d = {"score": float(self.score), "segments": [s.to_dict() for s in self.segments]}
        if self.name:
            d["name"] = self.name
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> Interpretation:
        return cls(float(d["score"]), tuple(Segment.from_dict(s) for s in d["segments"]), d.get("name", ""))


@dataclass(frozen=True)
class LibrarySummary:
    """What a report says about the skill library used: where it is, what it was trained on."""

    path: str
    skills: tuple[str, ...]
    training_files: tuple[tuple[str, str, str], ...] = ()  # (skill, file, sha256)
    version: str = ""
    segmentation: str = ""  # which segmentation parameters the analysis used (see `analyse`)


@dataclass(frozen=True)
class Analysis:
    """The result of scoring one log against a skill library.

    `stream` is the log on the analysis clock (resampled, in the log's own units, for display);
    `activity[method]` is a T × n_skills matrix of activity levels α_t ∈ [0, 1], columns in `skills` order,
    rows aligned with `stream.time_s`. `segmenting_method` names the activity the segments came from.
    `interpretations[0].segments == segments`. `quiet` marks the samples with nothing in sight (every
    sensor at the library's rest level; None when the library records none), where a segment's lead-in
    may look like any skill (`SegmentationParams.quiet_tolerance`); the viewer shows them as a lane.
    """

    log: str
    stream: EventStream
    skills: tuple[str, ...]
    activity: Mapping[str, np.ndarray]
    segmenting_method: str
    interpretations: tuple[Interpretation, ...]
    library: LibrarySummary
    warnings: tuple[str, ...] = field(default_factory=tuple)
    quiet: np.ndarray | None = None

    @property
    def segments(self) -> tuple[Segment, ...]:
        return self.interpretations[0].segments if self.interpretations else ()

    @property
    def time_s(self) -> np.ndarray:
        return self.stream.time_s

    @property
    def rate_hz(self) -> float:
        return self.stream.rate_hz

    def with_labels(self, labeled: Sequence[Segment]) -> Analysis:
        """The same analysis where each suggested segment carries the label of the labeled span that
        overlaps it most (labels flow into the JSON, the viewer and the reports)."""
        from dataclasses import replace

        def label_for(seg: Segment) -> str | None:
            best, best_overlap = None, 0.0
            for lab in labeled:
                overlap = min(seg.end_s, lab.end_s) - max(seg.start_s, lab.start_s)
                if overlap > best_overlap and lab.label:
                    best, best_overlap = lab.label, overlap
            return best

        first = self.interpretations[0]
        relabeled = replace(first, segments=tuple(replace(s, label=label_for(s)) for s in first.segments))
        return replace(self, interpretations=(relabeled, *self.interpretations[1:]))

    def to_json(self) -> dict:
        """The `segment -o OUT.json` contract (see the README); times and the rate rounded to TIME_DECIMALS,
        activity levels and scores as computed."""
        return self._json_document(_float_list)

    def json_chunks(self) -> Iterator[str]:
        """`json.dumps(self.to_json())` in pieces, one array at a time: the same text without holding
        every value of a long log as a Python float at once (a million frames: 26 million of them)."""
        token = f"@array-{secrets.token_hex(8)}-"
        arrays: list[np.ndarray] = []

        def placeholder(values: np.ndarray) -> str:
            arrays.append(values)
            return f"{token}{len(arrays) - 1}@"

        text = json.dumps(self._json_document(placeholder))
        pieces = re.split(f'"{re.escape(token)}([0-9]+)@"', text)
        formatted = float_arrays_json([arrays[int(piece)] for piece in pieces[1::2]])
        for i, piece in enumerate(pieces):
            yield next(formatted) if i % 2 else piece

    def _json_document(self, array: Callable[[np.ndarray], object]) -> dict:
        """The JSON document, each long array as `array(values)` makes it."""
        return {
            "log": self.log,
            "skills": list(self.skills),
            "rate_hz": json_time(self.rate_hz),
            "time_s": array(np.round(np.asarray(self.time_s, dtype=np.float64), TIME_DECIMALS)),
            "activity": {
                method: {skill: array(levels[:, j]) for j, skill in enumerate(self.skills)}
                for method, levels in self.activity.items()
            },
            "segments": [s.to_dict() for s in self.segments],
            "interpretations": [i.to_dict() for i in self.interpretations],
        }


def _float_list(values: np.ndarray) -> list[float]:
    """The values as Python floats (what `float(v)` gives for each)."""
    return np.asarray(values, dtype=np.float64).tolist()
