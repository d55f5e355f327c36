"""The values a labels file holds: spans of a log, each named by the user or still only a suggestion."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from brec_inspect.errors import LabelsError
from brec_inspect.results import UNKNOWN_SKILL, Segment

TIME_DECIMALS = 6
"""Times are kept to the microsecond: exact enough for any log, and the file does not show float noise."""

SCORE_DECIMALS = 4

TOUCH_S = 1e-6
"""Two spans closer than this touch (share a boundary)."""

HISTORY_LIMIT = 20
"""How many edits `undo` can take back; kept short because each holds a snapshot of the spans."""

MAX_NAME_LENGTH = 80

MAX_TIME_S = 1e9
"""Span times are at most this many seconds from the log's first event (about 31 years)."""


def round_time(t: float) -> float:
    return round(float(t), TIME_DECIMALS)


@dataclass(frozen=True)
class Span:
    """A stretch [start_s, end_s) of the log, seconds from its first event.

    `name` is the user's own name for it ("passing the door"); None while the user has not named it, in
    which case the span is only the suggestion of skill `skill` with `score`. A named span keeps the
    suggestion it came from, so a report can show both and training can say where a label began.
    """

    start_s: float
    end_s: float
    skill: str = UNKNOWN_SKILL
    score: float = 0.0
    name: str | None = None
    note: str = ""

    def __post_init__(self) -> None:
        # Rounded here, once, so a span in memory is exactly the span read back from the file.
        object.__setattr__(self, "start_s", round_time(self.start_s))
        object.__setattr__(self, "end_s", round_time(self.end_s))
        object.__setattr__(self, "score", round(float(self.score), SCORE_DECIMALS))

    @property
    def named(self) -> bool:
        return self.name is not None

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    def to_segment(self) -> Segment:
        """The span as the Segment every view takes (Segment.label = the user's name)."""
        return Segment(self.start_s, self.end_s, self.skill, self.score, label=self.name)

    def to_dict(self) -> dict:
        return {
            "start_s": self.start_s,
            "end_s": self.end_s,
            "name": self.name,
            "skill": self.skill,
            "score": self.score,
            "note": self.note,
        }

    @classmethod
    def from_dict(cls, data: object, where: str) -> Span:
        """Raises LabelsError naming `where` (file and segment) for a missing field or a wrong type."""
        if not isinstance(data, Mapping):
            raise LabelsError(f"{where}: a segment must be an object, got {type(data).__name__}")
        try:
            start, end = float(data["start_s"]), float(data["end_s"])
            score = float(data.get("score", 0.0))
        except KeyError as err:
            raise LabelsError(f"{where}: missing {err.args[0]!r}") from err
        except (TypeError, ValueError, OverflowError) as err:
            raise LabelsError(f"{where}: start_s, end_s and score must be numbers") from err
        if not all(math.isfinite(v) and abs(v) <= MAX_TIME_S for v in (start, end)):
            raise LabelsError(f"{where}: start_s and end_s must be within 0 … {MAX_TIME_S:g} s")
        if not math.isfinite(score):
            raise LabelsError(f"{where}: score must be a finite number")
        name, skill, note = data.get("name"), data.get("skill", UNKNOWN_SKILL), data.get("note", "")
        if name is not None and not isinstance(name, str):
            raise LabelsError(f"{where}: name must be a string or null, got {name!r}")
        if not isinstance(skill, str) or not isinstance(note, str):
            raise LabelsError(f"{where}: skill and note must be strings")
        if name is not None:
            name = check_name(name, where)
        return cls(start, end, skill, score, name, note)


@dataclass(frozen=True)
class Edit:
    """One entry of the undo history: what was done, and the spans as they were before it."""

    description: str
    before: tuple[Span, ...]


@dataclass(frozen=True)
class LabelSet:
    """The spans of one log in time order (never overlapping; gaps allowed) and the recent edits."""

    spans: tuple[Span, ...] = ()
    history: tuple[Edit, ...] = ()

    @property
    def labels(self) -> tuple[Span, ...]:
        """The spans the user has named."""
        return tuple(s for s in self.spans if s.named)

    def labeled_segments(self) -> tuple[Segment, ...]:
        return tuple(s.to_segment() for s in self.labels)

    @classmethod
    def from_suggestions(cls, segments: Sequence[Segment]) -> LabelSet:
        """Start from an analysis' suggested segments, none of them named yet."""
        spans = tuple(
            Span(s.start_s, s.end_s, s.skill, s.score, s.label)
            for s in sorted(segments, key=lambda s: s.start_s)
            if s.end_s > s.start_s
        )
        check_spans(spans, "suggestions")
        return cls(spans)


def check_name(name: str, where: str = "") -> str:
    """The name stripped of surrounding blanks; refuses empty, multi-line, reserved or very long names."""
    prefix = f"{where}: " if where else ""
    cleaned = name.strip()
    if not cleaned:
        raise LabelsError(f"{prefix}a label name cannot be empty")
    if any(ord(c) < 32 or ord(c) == 127 for c in cleaned):
        raise LabelsError(f"{prefix}a label name cannot hold control characters (tab, newline): {name!r}")
    if cleaned == UNKNOWN_SKILL:
        raise LabelsError(f"{prefix}{UNKNOWN_SKILL!r} is reserved for spans where no skill is active")
    if len(cleaned) > MAX_NAME_LENGTH:
        raise LabelsError(f"{prefix}a label name is at most {MAX_NAME_LENGTH} characters, got {len(cleaned)}")
    return cleaned


def check_spans(spans: Sequence[Span], where: str) -> None:
    """Refuse spans that are empty, not finite, out of time order or overlapping (1-based numbers)."""
    for i, span in enumerate(spans, start=1):
        if not (math.isfinite(span.start_s) and math.isfinite(span.end_s)):
            raise LabelsError(f"{where}: segment {i} has a time that is not a finite number")
        if span.end_s > MAX_TIME_S:
            raise LabelsError(f"{where}: segment {i} ends at {span.end_s:g} s, after {MAX_TIME_S:g} s")
        if span.end_s - span.start_s < TOUCH_S:
            raise LabelsError(
                f"{where}: segment {i} ends ({span.end_s:g} s) before or where it starts ({span.start_s:g} s)"
            )
        if span.start_s < 0:
            raise LabelsError(f"{where}: segment {i} starts before the log ({span.start_s:g} s)")
        if i > 1:
            prev = spans[i - 2]
            if span.start_s < prev.start_s:
                raise LabelsError(
                    f"{where}: segment {i} starts before segment {i - 1}; segments must be in time order"
                )
            if span.start_s < prev.end_s - TOUCH_S:
                raise LabelsError(
                    f"{where}: segment {i} ({span.start_s:g}–{span.end_s:g} s) overlaps segment {i - 1} "
                    f"({prev.start_s:g}–{prev.end_s:g} s)"
                )
