"""Every label edit, and every refusal leaving the labels exactly as they were."""

from __future__ import annotations

import pytest

from brec_inspect.errors import LabelsError
from brec_inspect.labels import edits
from brec_inspect.labels.commands import apply_edit
from brec_inspect.labels.spans import HISTORY_LIMIT, LabelSet, Span
from brec_inspect.results import Segment


@pytest.fixture
def suggested() -> LabelSet:
    return LabelSet.from_suggestions(
        [
            Segment(0.0, 10.0, "FLW", 0.8),
            Segment(10.0, 18.0, "AVOID", 0.6),
            Segment(18.0, 22.0, "unknown", 0.0),
            Segment(22.0, 30.0, "FRW", 0.7),
        ]
    )


def rows(labels: LabelSet) -> list[tuple]:
    return [(s.start_s, s.end_s, s.name, s.skill) for s in labels.spans]


def test_accept_all_names_suggestions_after_their_skill_but_not_unknown(suggested):
    out = edits.accept(suggested)
    assert [s.name for s in out.spans] == ["FLW", "AVOID", None, "FRW"]
    assert out.history[-1].before == suggested.spans
    assert edits.accept(out) is out  # nothing left to accept: no edit, no history entry


def test_accept_by_number_and_refusals(suggested):
    out = edits.accept(suggested, [2])
    assert [s.name for s in out.spans] == [None, "AVOID", None, None]
    with pytest.raises(LabelsError, match="'unknown': name it with rename 3=NAME"):
        edits.accept(suggested, [3])
    with pytest.raises(LabelsError, match="no segment 5: segments are numbered 1 to 4"):
        edits.accept(suggested, [5])
    with pytest.raises(LabelsError, match="no segment 0"):
        edits.accept(suggested, [0])


def test_rename_gives_a_suggestion_the_users_name_and_keeps_the_suggestion(suggested):
    out = edits.rename(suggested, 3, "  passing the door ")
    assert out.spans[2] == Span(18.0, 22.0, "unknown", 0.0, "passing the door")
    assert out.spans[2].to_segment().label == "passing the door"
    assert out.labeled_segments() == (Segment(18.0, 22.0, "unknown", 0.0, "passing the door"),)


@pytest.mark.parametrize(
    ("number", "name", "message"),
    [
        (1, "", "cannot be empty"),
        (1, "   ", "cannot be empty"),
        (1, "two\nlines", "control characters"),
        (1, "unknown", "reserved"),
        (1, "x" * 81, "at most 80"),
        (7, "door", "no segment 7"),
    ],
)
def test_rename_refusals_change_nothing(suggested, number, name, message):
    before = suggested
    with pytest.raises(LabelsError, match=message):
        edits.rename(suggested, number, name)
    assert suggested == before and rows(suggested)[0] == (0.0, 10.0, None, "FLW")


def test_split_cuts_a_segment_in_two_halves_that_keep_name_and_suggestion(suggested):
    named = edits.rename(suggested, 1, "wall")
    out = edits.split(named, 1, 4.25)
    assert rows(out)[:2] == [(0.0, 4.25, "wall", "FLW"), (4.25, 10.0, "wall", "FLW")]
    assert len(out.spans) == 5
    assert out.history[-1].description == "split 1@4.25"


@pytest.mark.parametrize("at_s", [0.0, 10.0, -1.0, 12.0, 10.0000001])
def test_split_outside_the_segment_is_refused(suggested, at_s):
    with pytest.raises(LabelsError, match=r"cannot split segment 1 at .* it runs from 0 to 10 s"):
        edits.split(suggested, 1, at_s)


def test_merge_neighbours_takes_first_name_dominant_skill_weighted_score_and_notes(suggested):
    labeled = edits.set_note(edits.rename(suggested, 2, "door"), 3, "robot stopped")
    labeled = edits.set_note(labeled, 2, "slow")
    out = edits.merge(labeled, 2, 3)
    merged = out.spans[1]
    assert (merged.start_s, merged.end_s, merged.name, merged.skill) == (10.0, 22.0, "door", "AVOID")
    assert merged.score == pytest.approx((0.6 * 8 + 0.0 * 4) / 12)
    assert merged.note == "slow; robot stopped"
    assert len(out.spans) == 3
    whole = edits.merge(suggested, 1, 4)
    assert rows(whole) == [(0.0, 30.0, None, "FLW")]  # FLW covers 10 s, more than any other skill


@pytest.mark.parametrize(
    ("first", "last", "message"),
    [(2, 2, "first before last"), (3, 2, "first before"), (4, None, "no segment 5"), (0, 1, "no segment 0")],
)
def test_merge_refusals(suggested, first, last, message):
    with pytest.raises(LabelsError, match=message):
        edits.merge(suggested, first, last)


def test_move_boundary_moves_the_end_and_the_touching_next_start(suggested):
    out = edits.move_boundary(suggested, 2, 14.2)
    assert rows(out)[1:3] == [(10.0, 14.2, None, "AVOID"), (14.2, 22.0, None, "unknown")]
    later = edits.move_boundary(suggested, 1, 17.5)
    assert rows(later)[:2] == [(0.0, 17.5, None, "FLW"), (17.5, 18.0, None, "AVOID")]
    last = edits.move_boundary(suggested, 4, 35.0)  # the last segment may grow
    assert rows(last)[-1] == (22.0, 35.0, None, "FRW")


@pytest.mark.parametrize("at_s", [10.0, 9.0, 22.0, 25.0])
def test_move_boundary_cannot_pass_the_segment_start_or_the_next_end(suggested, at_s):
    with pytest.raises(LabelsError, match=r"cannot move the end of segment 2 .* after 10 s and before 22 s"):
        edits.move_boundary(suggested, 2, at_s)


def test_move_boundary_into_a_gap_stops_at_the_next_start(suggested):
    gapped = edits.delete(suggested, 3)  # 10–18 AVOID, then a gap, then 22–30 FRW
    grown = edits.move_boundary(gapped, 2, 21.0)
    assert rows(grown)[1:] == [(10.0, 21.0, None, "AVOID"), (22.0, 30.0, None, "FRW")]
    with pytest.raises(LabelsError, match="cannot move"):
        edits.move_boundary(gapped, 2, 23.0)


def test_delete_removes_the_segment_and_refuses_a_missing_one(suggested):
    out = edits.delete(suggested, 1)
    assert rows(out)[0] == (10.0, 18.0, None, "AVOID") and len(out.spans) == 3
    with pytest.raises(LabelsError, match="no segment 4"):
        edits.delete(out, 4)
    with pytest.raises(LabelsError, match="there are no segments"):
        edits.delete(LabelSet(), 1)


def test_undo_takes_back_each_edit_in_reverse_order(suggested):
    a = edits.rename(suggested, 1, "wall")
    b = edits.split(a, 1, 5.0)
    c = edits.merge(b, 3, 4)
    assert edits.undo(c) == b
    assert edits.undo(edits.undo(c)) == a
    assert edits.undo(edits.undo(edits.undo(c))) == suggested
    with pytest.raises(LabelsError, match="nothing to undo"):
        edits.undo(suggested)


def test_history_is_short(suggested):
    labels = suggested
    for k in range(HISTORY_LIMIT + 5):
        labels = edits.rename(labels, 1, f"name {k}")
    assert len(labels.history) == HISTORY_LIMIT
    assert labels.history[0].before[0].name == "name 4"


def test_import_replaces_labels_keeps_suggestions_in_uncovered_time_and_provenance(suggested):
    labeled = edits.rename(suggested, 4, "old label")
    imported = [Span(12.0, 20.0, name="door", note="n"), Span(0.0, 9.0, name="wall")]
    out = edits.import_labels(labeled, imported, "x.csv")
    assert rows(out) == [
        (0.0, 9.0, "wall", "FLW"),  # took the suggestion it overlaps most
        (9.0, 10.0, None, "FLW"),  # what is left of the suggestion
        (10.0, 12.0, None, "AVOID"),
        (12.0, 20.0, "door", "AVOID"),
        (20.0, 22.0, None, "unknown"),
        (22.0, 30.0, None, "FRW"),  # "old label" is not in the import: back to its suggestion
    ]
    assert out.spans[3].note == "n"
    assert edits.undo(out) == labeled


def test_overlapping_imports_are_refused_and_change_nothing(suggested):
    imported = [Span(0.0, 12.0, name="wall"), Span(11.0, 20.0, name="door")]
    with pytest.raises(
        LabelsError, match=r"x.csv: 'wall' \(0–12 s\) overlaps 'door' \(11–20 s\); nothing imported"
    ):
        edits.import_labels(suggested, imported, "x.csv")


def test_resuggest_replaces_unnamed_spans_around_named_ones(suggested):
    labeled = edits.rename(suggested, 2, "door")
    fresh = [Segment(0.0, 15.0, "CORRIDOR", 0.9), Segment(15.0, 30.0, "SLALOM", 0.5)]
    out = edits.resuggest(labeled, fresh)
    assert rows(out) == [
        (0.0, 10.0, None, "CORRIDOR"),
        (10.0, 18.0, "door", "AVOID"),
        (18.0, 30.0, None, "SLALOM"),
    ]


def test_typed_commands_mean_the_same_edits(suggested):
    assert apply_edit(suggested, "rename", "2=door") == edits.rename(suggested, 2, "door")
    assert apply_edit(suggested, "r", "2 passing the door") == edits.rename(suggested, 2, "passing the door")
    assert apply_edit(suggested, "split", "3@19.5") == edits.split(suggested, 3, 19.5)
    assert apply_edit(suggested, "s", "3 19.5s") == edits.split(suggested, 3, 19.5)
    assert apply_edit(suggested, "merge", "1-2") == edits.merge(suggested, 1, 2)
    assert apply_edit(suggested, "m", "1") == edits.merge(suggested, 1, 2)
    assert apply_edit(suggested, "move-boundary", "2@14.2") == edits.move_boundary(suggested, 2, 14.2)
    assert apply_edit(suggested, "accept", "1, 2") == edits.accept(suggested, [1, 2])
    assert apply_edit(suggested, "d", "4") == edits.delete(suggested, 4)
    assert apply_edit(suggested, "note", "1=looks odd").spans[0].note == "looks odd"
    for verb, argument, message in [
        ("split", "3", "takes N@SECONDS"),
        ("split", "x@1", "takes N@SECONDS"),
        ("rename", "2", "cannot be empty"),
        ("rename", "door", "takes N=TEXT"),
        ("merge", "1-x", "takes A-B"),
        ("delete", "", "takes a segment number"),
        ("undo", "3", "takes no argument"),
        ("frobnicate", "", "unknown edit"),
    ]:
        with pytest.raises(LabelsError, match=message):
            apply_edit(suggested, verb, argument)
