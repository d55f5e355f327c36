"""Labels to and from spreadsheets: `start_s,end_s,name,note`."""

from __future__ import annotations

from pathlib import Path

import pytest

from brec_inspect.errors import LabelsError
from brec_inspect.labels import edits
from brec_inspect.labels.spans import LabelSet
from brec_inspect.labels.table_csv import export_csv, read_csv
from brec_inspect.results import Segment


@pytest.fixture
def labeled() -> LabelSet:
    labels = LabelSet.from_suggestions(
        [
            Segment(0.0, 10.0, "FLW", 0.8),
            Segment(10.0, 18.25, "AVOID", 0.6),
            Segment(18.25, 22.0, "unknown", 0.0),
            Segment(22.0, 1234.567891, "FRW", 0.7),
        ]
    )
    labels = edits.rename(labels, 1, "wall, left side")  # a comma: quoted in the CSV
    labels = edits.rename(labels, 2, 'the "door"')
    labels = edits.set_note(labels, 2, "slow; robot hesitated")
    return edits.rename(labels, 4, "long stretch")


def test_round_trip_keeps_times_names_notes_and_suggestions(labeled, tmp_path):
    path = tmp_path / "labels.csv"
    assert export_csv(labeled.spans, path) == 3
    text = path.read_text()
    assert text.splitlines()[0] == "start_s,end_s,name,note"
    assert text.splitlines()[1] == '0,10,"wall, left side",'
    assert "1234.567891" in text  # no exponent, no lost digits
    back = read_csv(path)
    assert [(s.start_s, s.end_s, s.name, s.note) for s in back] == [
        (s.start_s, s.end_s, s.name, s.note) for s in labeled.labels
    ]
    imported = edits.import_labels(labeled, back, str(path))
    assert imported.spans == labeled.spans  # the unnamed 'unknown' span and the suggestions survive


def test_spreadsheet_dialects_are_read(tmp_path):
    path = tmp_path / "excel.csv"
    path.write_bytes("\ufeffName;Start_s;End_s;extra\ndoor;1,5;3,25;x\n\nwall;3,25;9;y\n".encode())
    spans = read_csv(path)
    assert [(s.start_s, s.end_s, s.name, s.note) for s in spans] == [
        (1.5, 3.25, "door", ""),
        (3.25, 9.0, "wall", ""),
    ]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("", "empty; expected a header line"),
        ("start_s,end_s\n1,2\n", "line 1: missing column.s. name"),
        ("start_s,end_s,name\n1,2,door\nx,3,wall\n", "line 3: start_s 'x' is not a number"),
        ("start_s,end_s,name\n5,2,door\n", "line 2: end_s 2 is not after start_s 5"),
        ("start_s,end_s,name\n1,2,\n", "line 2: a label name cannot be empty"),
        ("start_s,end_s,name\n1,inf,door\n", "line 2: end_s 'inf' is not a finite number"),
        ("start_s,end_s,name\n-1,2,door\n", "line 2: start_s -1 is before the log starts"),
    ],
)
def test_bad_csv_is_refused_naming_file_and_line(tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(LabelsError, match=message) as err:
        read_csv(path)
    assert str(err.value).startswith(str(path))


def test_overlapping_rows_are_refused_on_import_and_nothing_changes(labeled, tmp_path):
    path = tmp_path / "overlap.csv"
    path.write_text("start_s,end_s,name,note\n0,12,wall,\n11,20,door,\n")
    with pytest.raises(LabelsError, match="overlaps 'door'"):
        edits.import_labels(labeled, read_csv(path), str(path))


def test_missing_csv_is_one_line(tmp_path):
    with pytest.raises(LabelsError, match="no such file"):
        read_csv(Path(tmp_path / "nope.csv"))
