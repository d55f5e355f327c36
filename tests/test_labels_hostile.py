"""Hostile labels files (lab/tamper.py) end in one line and exit 2; CSV exports cannot run formulas."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import pytest
from conftest import assert_clean_error, run_cli

from brec_inspect.errors import LabelsError
from brec_inspect.labels.spans import LabelSet, Span
from brec_inspect.labels.store import labels_path_for, open_labels, parse_labels, save_labels
from brec_inspect.labels.table_csv import labels_to_csv, parse_csv
from brec_inspect.reports.batch import segments_csv
from brec_inspect.results import Segment
from lab import tamper

HEADER = "time,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right\n"
HOSTILE = [name for name, _ in tamper.hostile_labels(Path(__file__))]
FORMULAS = ('=HYPERLINK("http://x","y")', "+cmd|' /C calc'!A0", "-2+3", "@SUM(A1)", "\tx", "\rx")


@pytest.fixture
def log(tmp_path: Path) -> Path:
    path = tmp_path / "run1.csv"
    path.write_text(HEADER + "".join(f"{k / 10:.1f},1,2,3,4,5,6,7,8,5,-5\n" for k in range(300)))
    return path


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_a_hostile_labels_file_is_read_safely_or_refused_in_one_line(name, tmp_path):
    """Every class of the bench's hostile labels: a LabelsError of one line, or labels that are sane."""
    log = tmp_path / "log.csv"
    log.write_text(HEADER + "0.0,1,2,3,4,5,6,7,8,5,-5\n")
    data = dict(tamper.hostile_labels(log))[name]
    try:
        _, labels = parse_labels(data, "hostile.labels.json")
    except LabelsError as err:
        assert "\n" not in str(err) and str(err).startswith("hostile.labels.json")
    else:
        assert all(0 <= s.start_s < s.end_s <= 1e9 for s in labels.spans), name


@pytest.mark.parametrize(
    ("name", "needle"),
    [("nested 200k deep", "nested too deep"), ("5000-digit integer", "an integer of 5000 digits"),
     ("end_s 1e300", "within 0"), ("end_s Infinity", "Infinity is not a number")],
)  # fmt: skip
def test_the_issues_hostile_labels_are_one_line_errors_on_the_command_line(log, name, needle):
    labels_path_for(log).write_bytes(dict(tamper.hostile_labels(log))[name])
    assert_clean_error(run_cli("label", log, "--list"), str(labels_path_for(log)), needle)


def test_label_export_neutralizes_formulas_and_reads_them_back(log, tmp_path):
    spans = tuple(Span(k, k + 1, name=f, note=f) for k, f in enumerate(FORMULAS[:4]))
    save_labels(open_labels(log), LabelSet(spans))
    out = tmp_path / "labels.csv"
    assert run_cli("label", log, "--export-csv", out).returncode == 0
    rows = list(csv.reader(io.StringIO(out.read_text())))[1:]
    assert [r[2] for r in rows] == ["'" + f for f in FORMULAS[:4]]
    assert all(not cell.startswith(tamper_starts) for r in rows for cell in r[2:] for tamper_starts in "=+-@")
    assert [(s.start_s, s.name, s.note) for s in parse_csv(out.read_text(), "x")] == [
        (float(k), f, f) for k, f in enumerate(FORMULAS[:4])
    ]


def test_csv_exports_keep_negative_numbers_as_numbers():
    text = segments_csv([Segment(0.0, 1.5, "-FLW", -0.25, label="=1+1"), Segment(1.5, 3.0, "FRW", 0.5)])
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[1] == ["0", "1.5", "1.5", "'-FLW", "-0.25", "'=1+1"]
    assert rows[2] == ["1.5", "3", "1.5", "FRW", "0.5", ""]
    labels = labels_to_csv([Span(0.0, 2.0, name="@me", note="+1 dB"), Span(2.0, 3.0, name="door")])
    assert list(csv.reader(io.StringIO(labels)))[1:] == [["0", "2", "'@me", "'+1 dB"], ["2", "3", "door", ""]]
