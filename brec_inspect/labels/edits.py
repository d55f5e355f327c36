"""The edits a user makes to the spans of one log, as pure functions: LabelSet in, new LabelSet out.

Segment numbers are the ones users see, starting at 1. An edit that cannot be done (a segment that does
not exist, a split outside the segment, an empty name, overlapping imports) raises LabelsError and the
caller keeps the LabelSet it had: nothing is half-applied. Every edit that changes something is recorded
in the history with the spans as they were, so `undo` can take it back (also after a restart, since the
history is saved with the labels).
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence

from brec_inspect.errors import LabelsError
from brec_inspect.labels.spans import (
    HISTORY_LIMIT,
    TOUCH_S,
    Edit,
    LabelSet,
    Span,
    check_name,
    check_spans,
    round_time,
)
from brec_inspect.results import UNKNOWN_SKILL, Segment


def accept(labels: LabelSet, numbers: Sequence[int] | None = None) -> LabelSet:
    """Name suggestions after their suggested skill: the given segments, or (None) every unnamed one
    with a skill. Accepting an `unknown` segment by number is refused: it needs a name of its own."""
    if numbers is None:
        chosen = [i for i, s in enumerate(labels.spans) if not s.named and s.skill != UNKNOWN_SKILL]
        description = "accept"
    else:
        chosen = [_index(labels, n) for n in numbers]
        for i in chosen:
            if labels.spans[i].skill == UNKNOWN_SKILL and not labels.spans[i].named:
                raise LabelsError(
                    f"segment {i + 1} was suggested as {UNKNOWN_SKILL!r}: name it with rename {i + 1}=NAME"
                )
        description = "accept " + " ".join(str(n) for n in numbers)
    spans = list(labels.spans)
    for i in chosen:
        if not spans[i].named:
            spans[i] = dataclasses.replace(spans[i], name=spans[i].skill)
    return _commit(labels, spans, description)


def rename(labels: LabelSet, number: int, name: str) -> LabelSet:
    """Give segment `number` the user's name (a suggestion becomes a label)."""
    i = _index(labels, number)
    cleaned = check_name(name)
    spans = list(labels.spans)
    spans[i] = dataclasses.replace(spans[i], name=cleaned)
    return _commit(labels, spans, f"rename {number}={cleaned}")


def set_note(labels: LabelSet, number: int, note: str) -> LabelSet:
    """Attach a free-text note to segment `number` (an empty note clears it)."""
    i = _index(labels, number)
    cleaned = " ".join(note.split())  # one line: the CSV and the table stay readable
    spans = list(labels.spans)
    spans[i] = dataclasses.replace(spans[i], note=cleaned)
    return _commit(labels, spans, f"note {number}")


def split(labels: LabelSet, number: int, at_s: float) -> LabelSet:
    """Cut segment `number` in two at `at_s`; both halves keep its name, suggestion and note."""
    i = _index(labels, number)
    span = labels.spans[i]
    at = round_time(at_s)
    if not (span.start_s + TOUCH_S < at < span.end_s - TOUCH_S):
        raise LabelsError(
            f"cannot split segment {number} at {at_s:g} s: it runs from {span.start_s:g} to {span.end_s:g} s"
        )
    spans = list(labels.spans)
    spans[i : i + 1] = [dataclasses.replace(span, end_s=at), dataclasses.replace(span, start_s=at)]
    return _commit(labels, spans, f"split {number}@{at:g}")


def merge(labels: LabelSet, first: int, last: int | None = None) -> LabelSet:
    """Join segments first..last (neighbours; `last` defaults to first + 1) into one.

    The result takes the first name among them, the suggested skill that covers most of the time, the
    time-weighted mean score, and all their notes. It spans any gap between them.
    """
    last = first + 1 if last is None else last
    if last <= first:
        raise LabelsError(f"merge takes two neighbouring segments, first before last: got {first}-{last}")
    i, j = _index(labels, first), _index(labels, last)
    parts = labels.spans[i : j + 1]
    names = [s.name for s in parts if s.named]
    cover: dict[str, float] = {}
    for s in parts:
        cover[s.skill] = cover.get(s.skill, 0.0) + s.duration_s
    total = sum(s.duration_s for s in parts)
    merged = Span(
        start_s=parts[0].start_s,
        end_s=parts[-1].end_s,
        skill=max(cover, key=cover.__getitem__),
        score=sum(s.score * s.duration_s for s in parts) / total,
        name=names[0] if names else None,
        note="; ".join(dict.fromkeys(s.note for s in parts if s.note)),
    )
    spans = list(labels.spans)
    spans[i : j + 1] = [merged]
    return _commit(labels, spans, f"merge {first}-{last}")


def move_boundary(labels: LabelSet, number: int, at_s: float) -> LabelSet:
    """Move the end of segment `number` to `at_s`, and the start of the next segment with it when the two
    touch. The boundary cannot pass the start of `number` nor the end of the next segment."""
    i = _index(labels, number)
    span = labels.spans[i]
    at = round_time(at_s)
    nxt = labels.spans[i + 1] if i + 1 < len(labels.spans) else None
    touching = nxt is not None and abs(nxt.start_s - span.end_s) <= TOUCH_S
    if touching:
        limit = nxt.end_s
    elif nxt is not None:
        limit = nxt.start_s + TOUCH_S  # a gap before the next segment: the end may grow up to its start
    else:
        limit = float("inf")
    if not (span.start_s + TOUCH_S < at < limit - TOUCH_S):
        upper = "" if nxt is None else f" and before {limit - (0 if touching else TOUCH_S):g} s"
        raise LabelsError(
            f"cannot move the end of segment {number} to {at_s:g} s: "
            f"it must stay after {span.start_s:g} s{upper}"
        )
    spans = list(labels.spans)
    spans[i] = dataclasses.replace(span, end_s=at)
    if touching:
        spans[i + 1] = dataclasses.replace(nxt, start_s=at)
    return _commit(labels, spans, f"move {number}@{at:g}")


def delete(labels: LabelSet, number: int) -> LabelSet:
    """Remove segment `number`: that stretch of the log is then neither labeled nor suggested."""
    i = _index(labels, number)
    spans = list(labels.spans)
    del spans[i]
    return _commit(labels, spans, f"delete {number}")


def undo(labels: LabelSet) -> LabelSet:
    """Take back the last edit (the spans return to how they were before it)."""
    if not labels.history:
        raise LabelsError("nothing to undo")
    last = labels.history[-1]
    return LabelSet(last.before, labels.history[:-1])


def import_labels(labels: LabelSet, imported: Sequence[Span], source: str) -> LabelSet:
    """Replace every named span with `imported` (named spans, e.g. read from a CSV).

    Imported spans must not overlap each other. Each takes the suggestion of the span it overlaps most,
    so a CSV round trip keeps where labels came from. Where no import covers the log, the suggestions stay
    (a label left out of the CSV falls back to the suggestion it came from, it does not vanish).
    """
    ordered = sorted(imported, key=lambda s: s.start_s)
    for a, b in itertools.pairwise(ordered):
        if b.start_s < a.end_s - TOUCH_S:
            raise LabelsError(
                f"{source}: {a.name!r} ({a.start_s:g}–{a.end_s:g} s) overlaps {b.name!r} "
                f"({b.start_s:g}–{b.end_s:g} s); nothing imported"
            )
    placed = []
    for span in ordered:
        if not span.named:
            raise LabelsError(f"{source}: a segment at {span.start_s:g} s has no name; nothing imported")
        best = _most_overlapping(labels.spans, span)
        if best is not None and span.skill == UNKNOWN_SKILL:
            span = dataclasses.replace(span, skill=best.skill, score=best.score)
        placed.append(span)
    check_spans(placed, source)
    suggestions = [dataclasses.replace(s, name=None) for s in labels.spans]
    return _commit(labels, _fill_gaps(placed, suggestions), f"import {source}")


def resuggest(labels: LabelSet, suggestions: Sequence[Segment]) -> LabelSet:
    """Replace the unnamed spans with fresh suggestions (e.g. from another skill library), clipped to the
    time no named span covers. Named spans are untouched."""
    fresh = LabelSet.from_suggestions(suggestions).spans
    return _commit(labels, _fill_gaps(list(labels.labels), [s for s in fresh if not s.named]), "suggest")


def _fill_gaps(kept: Sequence[Span], candidates: Sequence[Span]) -> list[Span]:
    """`kept` plus the parts of `candidates` that no kept span covers, in time order."""
    out = list(kept)
    for cand in candidates:
        pieces = [(cand.start_s, cand.end_s)]
        for k in kept:
            pieces = [
                piece
                for lo, hi in pieces
                for piece in ((lo, min(hi, k.start_s)), (max(lo, k.end_s), hi))
                if piece[1] - piece[0] > TOUCH_S
            ]
        out += [dataclasses.replace(cand, start_s=lo, end_s=hi) for lo, hi in pieces]
    return sorted(out, key=lambda s: s.start_s)


def _most_overlapping(spans: Sequence[Span], target: Span) -> Span | None:
    best, best_overlap = None, 0.0
    for s in spans:
        overlap = min(s.end_s, target.end_s) - max(s.start_s, target.start_s)
        if overlap > best_overlap:
            best, best_overlap = s, overlap
    return best


def _index(labels: LabelSet, number: int) -> int:
    n = len(labels.spans)
    if n == 0:
        raise LabelsError("there are no segments")
    if not 1 <= number <= n:
        raise LabelsError(f"there is no segment {number}: segments are numbered 1 to {n}")
    return number - 1


def _commit(labels: LabelSet, spans: Sequence[Span], description: str) -> LabelSet:
    """The new LabelSet with the edit recorded; unchanged (no history entry) when the edit changed nothing."""
    spans = tuple(spans)
    if spans == labels.spans:
        return labels
    check_spans(spans, description)
    history = (*labels.history, Edit(description, labels.spans))[-HISTORY_LIMIT:]
    return LabelSet(spans, history)
