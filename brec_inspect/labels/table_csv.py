"""Labels as a spreadsheet: CSV with the columns `start_s,end_s,name,note`, one labeled segment per row."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from brec_inspect.errors import LabelsError
from brec_inspect.fileio import atomic_write_text
from brec_inspect.labels.spans import TIME_DECIMALS, Span, check_name
from brec_inspect.spreadsheet import from_cell, text_cell

COLUMNS = ("start_s", "end_s", "name", "note")
_DELIMITERS = ",;\t"
"""Spreadsheets in locales with decimal commas save CSV with ';' (or tabs): read all three."""


def labels_to_csv(spans: Sequence[Span]) -> str:
    """The named spans as CSV text (unnamed suggestions are not labels and are left out); names and notes
    that a spreadsheet would take for a formula are written as text (`brec_inspect.spreadsheet`)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for s in spans:
        if s.named:
            writer.writerow([_seconds(s.start_s), _seconds(s.end_s), text_cell(s.name), text_cell(s.note)])
    return out.getvalue()


def export_csv(spans: Sequence[Span], path: str | Path) -> int:
    """Write the named spans to `path`; returns how many rows were written."""
    atomic_write_text(path, labels_to_csv(spans))
    return sum(1 for s in spans if s.named)


def read_csv(path: str | Path) -> list[Span]:
    """The labeled segments of a CSV (any column order; other columns are ignored).

    Raises:
        LabelsError: naming the file and line of a missing column, a number that is not one, a segment
            that ends before it starts, or an empty name.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")  # Excel writes a byte-order mark
    except FileNotFoundError as err:
        raise LabelsError(f"{path}: no such file") from err
    except UnicodeDecodeError as err:
        raise LabelsError(f"{path}: not UTF-8 text (save the spreadsheet as CSV UTF-8)") from err
    return parse_csv(text, str(path))


def parse_csv(text: str, where: str) -> list[Span]:
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise LabelsError(f"{where}: empty; expected a header line {','.join(COLUMNS)}")
    header_line = lines[0]
    delimiter = max(_DELIMITERS, key=header_line.count)
    reader = csv.reader(io.StringIO(text), delimiter=delimiter)
    header = [h.strip().lower() for h in next(reader)]
    missing = [c for c in ("start_s", "end_s", "name") if c not in header]
    if missing:
        raise LabelsError(
            f"{where} line 1: missing column(s) {', '.join(missing)}; expected {','.join(COLUMNS)}"
        )
    col = {name: header.index(name) for name in COLUMNS if name in header}
    spans = []
    for row in reader:
        line = reader.line_num
        if not any(cell.strip() for cell in row):
            continue
        cell = {name: (row[i].strip() if i < len(row) else "") for name, i in col.items()}
        start = _number(cell["start_s"], where, line, "start_s", delimiter)
        end = _number(cell["end_s"], where, line, "end_s", delimiter)
        if end <= start:
            raise LabelsError(f"{where} line {line}: end_s {end:g} is not after start_s {start:g}")
        if start < 0:
            raise LabelsError(f"{where} line {line}: start_s {start:g} is before the log starts")
        name = check_name(from_cell(cell["name"]), f"{where} line {line}")
        note = " ".join(from_cell(cell.get("note", "")).split())
        spans.append(Span(start, end, name=name, note=note))
    return spans


def _seconds(t: float) -> str:
    """Seconds as a spreadsheet shows them: no exponent, no trailing zeros, to the microsecond."""
    return f"{t:.{TIME_DECIMALS}f}".rstrip("0").rstrip(".")


def _number(cell: str, where: str, line: int, column: str, delimiter: str) -> float:
    if delimiter != ",":
        cell = cell.replace(",", ".")  # a decimal comma, as such spreadsheets write numbers
    try:
        value = float(cell)
    except ValueError:
        raise LabelsError(f"{where} line {line}: {column} {cell!r} is not a number of seconds") from None
    if not math.isfinite(value):
        raise LabelsError(f"{where} line {line}: {column} {cell!r} is not a finite number")
    return value
