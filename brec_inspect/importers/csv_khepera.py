"""Khepera CSV logs (and other robots' CSVs) → event streams.

The canonical header is `time,ir0,...,ir7,left,right`. Other CSVs read with `--sensors` / `--actions`
(names or glob patterns), `--delimiter`, `--no-header` (columns become c0, c1, ...) and, without a time
column, `--rate` (a `step`/`index` column counts samples at that rate).
"""

from __future__ import annotations

import csv
import dataclasses
import fnmatch
import io
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brec_inspect.errors import LogReadError
from brec_inspect.importers import csv_numeric
from brec_inspect.importers.base import ImportOptions, LogDescription, TopicInfo
from brec_inspect.stream import DEFAULT_RATE_HZ, EventStream, StreamSource

CANONICAL_SENSORS = tuple(f"ir{i}" for i in range(8))
CANONICAL_ACTIONS = ("left", "right")
TIME_NAMES = ("time", "time_s", "t", "timestamp", "stamp", "seconds")
"""Columns holding seconds."""
INDEX_NAMES = ("step", "index", "frame", "sample", "idx")
"""Columns counting samples: time = value / rate."""
ACTION_PATTERNS = ("left", "right", "*wheel*", "*motor*", "*speed*", "cmd*", "*velocity*")
"""Names that mark a column as an action when the user names none (wheel speeds, motor commands)."""
EPOCH_SECONDS_FLOOR = 1e8
"""A first time value above this (1973) is taken as Unix seconds."""
_DELIMITERS = ",;\t| "
_SNIFF_BYTES = 64 * 1024


@dataclass(frozen=True)
class _Table:
    """The CSV parsed into columns: names, file line numbers, and the raw cells.

    `numbers` holds every cell as a float where the fast path (csv_numeric) read the whole body; `rows`
    then holds the first row's cells only (what the column roles are judged on)."""

    names: tuple[str, ...]
    rows: list[list[str]]
    lines: Sequence[int]  # file line number of each row (1-based)
    has_header: bool
    delimiter: str
    empty_lines: tuple[int, ...] = ()  # empty rows between the first and the last row, skipped
    numbers: np.ndarray | None = None

    @property
    def n_rows(self) -> int:
        return len(self.lines)


class KheperaCsvImporter:
    """Reads delimited text logs: one row per sample, one column per channel."""

    name = "csv"
    extensions = (".csv", ".tsv", ".txt", ".data", ".log")

    def sniff(self, path: Path) -> bool:
        # Text has no magic bytes: claim a file only by its name, and only if it is text.
        if not path.is_file() or not path.name.lower().endswith(self.extensions):
            return False
        with path.open("rb") as f:
            head = f.read(4096)
        return b"\0" not in head

    def describe(self, path: Path, options: ImportOptions) -> LogDescription:
        table = _read_table(path, options)
        selection = _select(path, table, options)
        topics = []
        for j, name in enumerate(table.names):
            role = selection.roles.get(name, "")
            kind = "text" if j in selection.text_columns else "numeric"
            detail = "ignored (text)" if kind == "text" else ""
            if name == selection.time_column:
                role, detail = "time", selection.time_detail
            topics.append(TopicInfo(name=name, type=kind, count=table.n_rows, role=role, detail=detail))
        notes = [f"delimiter {table.delimiter!r}", "header row" if table.has_header else "no header row"]
        if selection.time_column is None:
            notes.append(f"no time column: clock from --rate ({selection.rate_hz:g} Hz)")
        return LogDescription(
            path=str(path), format=self.name, topics=tuple(topics), message_count=table.n_rows,
            notes=tuple(notes),
        )  # fmt: skip

    def read(self, path: Path, options: ImportOptions) -> EventStream:
        table = _read_table(path, options)
        selection = _select(path, table, options)
        x = _numeric_matrix(path, table, selection.sensors)
        y = _numeric_matrix(path, table, selection.actions)
        time_s = _time_axis(path, table, selection)
        t0 = _first_time(table, selection)
        channels = {name: f"column {name!r}" for name in (*selection.sensors, *selection.actions)}
        return EventStream(
            time_s=time_s,
            x=x,
            y=y,
            sensor_names=tuple(selection.sensors),
            action_names=tuple(selection.actions),
            source=StreamSource(str(path), self.name, channels, _left_out(table, selection)),
            # A time column that holds Unix seconds gives the log an absolute clock.
            start_time_ns=round(t0 * 1e9) if t0 > EPOCH_SECONDS_FLOOR else 0,
        )


def _left_out(table: _Table, selection: _Selection) -> tuple[str, ...]:
    """What the stream leaves out: text columns, numeric columns that are no channel, empty rows."""
    used = {*selection.sensors, *selection.actions, selection.time_column}
    text = [table.names[j] for j in sorted(selection.text_columns) if table.names[j] not in used]
    unused = [n for j, n in enumerate(table.names) if n not in used and j not in selection.text_columns]
    notes = [f"text column {n!r} is not read" for n in text]
    if unused:
        notes.append(f"column(s) {', '.join(map(repr, unused))} not used as sensors or actions")
    if table.empty_lines:
        lines = ", ".join(map(str, table.empty_lines[:5])) + (", ..." if len(table.empty_lines) > 5 else "")
        notes.append(f"{len(table.empty_lines)} empty row(s) skipped (line {lines})")
    return tuple(notes)


def _read_table(path: Path, options: ImportOptions) -> _Table:
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise LogReadError(f"{path}: cannot read: {err.strerror}") from err
    if b"\0" in raw[:_SNIFF_BYTES]:
        raise LogReadError(f"{path}: not a text CSV (binary content)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise LogReadError(f"{path}: not UTF-8 text (byte {err.start})") from err
    if not text.strip():
        raise LogReadError(f"{path}: the file is empty")
    delimiter = options.delimiter or _sniff_delimiter(text)
    if csv_numeric.is_plain(text, delimiter):
        table = _plain_numeric_table(text, delimiter, options)
        if table is not None:
            return table
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter, skipinitialspace=True)
    records: list[tuple[int, list[str]]] = []
    empty: list[int] = []
    try:
        for row in reader:
            if row and any(cell.strip() for cell in row):
                records.append((reader.line_num, [cell.strip() for cell in row]))
            else:
                empty.append(reader.line_num)
    except csv.Error as err:
        line = reader.line_num
        if "field larger than field limit" in str(err):
            limit = csv.field_size_limit() // 1024
            raise LogReadError(
                f"{path}, line {line}: a field longer than {limit} KiB (an unclosed quote?); refused"
            ) from None
        raise LogReadError(f"{path}, line {line}: not a readable CSV row ({err})") from None
    has_header = options.has_header if options.has_header is not None else _looks_like_header(records)
    if has_header:
        names = records[0][1]
        body = records[1:]
    else:
        names = [f"c{j}" for j in range(len(records[0][1]))]
        body = records
    names = _drop_trailing_empty_column(names, body)
    if not body:
        raise LogReadError(f"{path}: the CSV has a header but no data rows")
    width = len(names)
    for line, row in body:
        if len(row) == width + 1 and row[-1] == "":
            row.pop()  # a trailing delimiter on every row (e-puck logs)
        if len(row) != width:
            raise LogReadError(f"{path}, line {line}: {len(row)} fields, the header has {width}")
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise LogReadError(f"{path}: duplicate column names {duplicates}")
    return _Table(
        names=tuple(names), rows=[r for _, r in body], lines=[ln for ln, _ in body],
        has_header=has_header, delimiter=delimiter,
        empty_lines=tuple(n for n in empty if records[0][0] < n < records[-1][0]),
    )  # fmt: skip


def _plain_numeric_table(text: str, delimiter: str, options: ImportOptions) -> _Table | None:
    """The table of a plain numeric CSV read by the fast path, or None: read it cell by cell. The first two
    lines are read as the cell-by-cell reader reads them (header or not, the column names)."""
    first_two = "\n".join(text.split("\n", 2)[:2])
    reader = csv.reader(io.StringIO(first_two, newline=""), delimiter=delimiter, skipinitialspace=True)
    head = [[cell.strip() for cell in row] for row in reader]
    if len(head) < 2 or not all(any(head_row) for head_row in head):
        return None
    has_header = options.has_header if options.has_header is not None else _looks_like_header(
        [(1, head[0]), (2, head[1])]
    )  # fmt: skip
    names = head[0] if has_header else [f"c{j}" for j in range(len(head[0]))]
    if not names or names[-1] == "" or len(set(names)) != len(names):
        return None  # a trailing delimiter or duplicate names: the cell-by-cell reader's cases
    numbers = csv_numeric.numeric_cells(text, delimiter, int(has_header), len(names))
    if numbers is None:
        return None
    first_line = 1 + int(has_header)
    return _Table(
        names=tuple(names), rows=[head[int(has_header)]], lines=range(first_line, first_line + len(numbers)),
        has_header=has_header, delimiter=delimiter, numbers=numbers,
    )  # fmt: skip


def _sniff_delimiter(text: str) -> str:
    sample = "\n".join(text.splitlines()[:50])
    try:
        return csv.Sniffer().sniff(sample, delimiters=_DELIMITERS).delimiter
    except csv.Error:
        return ","


def _drop_trailing_empty_column(names: list[str], body: list[tuple[int, list[str]]]) -> list[str]:
    if names and names[-1] == "" and all(len(r) < len(names) or r[len(names) - 1] == "" for _, r in body):
        for _, row in body:
            if len(row) == len(names):
                row.pop()
        return names[:-1]
    return names


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _looks_like_header(records: Sequence[tuple[int, list[str]]]) -> bool:
    """A first row is a header if it has text where the next row has numbers (a text label column, as in
    the UCI wall-following data, is text in every row and says nothing)."""
    first = records[0][1]
    if len(records) == 1:
        return not all(_is_number(c) for c in first if c != "")
    second = records[1][1]
    return any(
        not _is_number(a) and _is_number(b) for a, b in zip(first, second, strict=False) if a != ""
    ) or not any(_is_number(c) for c in first)


@dataclass(frozen=True)
class _Selection:
    sensors: list[str]
    actions: list[str]
    time_column: str | None
    time_is_index: bool
    rate_hz: float
    text_columns: frozenset[int]
    roles: dict[str, str]

    @property
    def time_detail(self) -> str:
        return f"sample index at {self.rate_hz:g} Hz" if self.time_is_index else "seconds"


def _select(path: Path, table: _Table, options: ImportOptions) -> _Selection:
    """Which columns are time, sensors and actions: the user's patterns, else the canonical names, else
    by name (action-like names are actions, every other numeric column is a sensor)."""
    first = table.rows[0]  # the first row's cells, on either path
    text_columns = frozenset(j for j, cell in enumerate(first) if cell != "" and not _is_number(cell))
    numeric = [n for j, n in enumerate(table.names) if j not in text_columns]

    time_column, time_is_index = _find_time_column(path, table, options)
    # `--time-column none` says the time column is unusable as a clock; it is not a channel either.
    unused_time = _find_time_column(path, table, dataclasses.replace(options, time_column=None))[0]
    candidates = [n for n in numeric if n not in (time_column, unused_time)]

    if options.sensors is not None:
        sensors = _match(path, table.names, options.sensors, "--sensors")
    elif all(n in table.names for n in CANONICAL_SENSORS):
        sensors = list(CANONICAL_SENSORS)
    else:
        sensors = None
    if options.actions is not None:
        actions = _match(path, table.names, options.actions, "--actions")
    elif all(n in table.names for n in CANONICAL_ACTIONS):
        actions = list(CANONICAL_ACTIONS)
    else:
        actions = [n for n in candidates if any(fnmatch.fnmatch(n.lower(), p) for p in ACTION_PATTERNS)]
        if sensors is not None:
            actions = [a for a in actions if a not in sensors]
    if sensors is None:
        sensors = [n for n in candidates if n not in actions]

    for name in (*sensors, *actions):
        j = table.names.index(name)
        if j in text_columns:
            raise LogReadError(
                f"{path}, line {table.lines[0]}: column {name!r} is not numeric ({first[j]!r})"
            )
    overlap = sorted(set(sensors) & set(actions))
    if overlap:
        raise LogReadError(f"{path}: columns {overlap} are selected as both sensors and actions")
    if time_column in sensors or time_column in actions:
        raise LogReadError(f"{path}: the time column {time_column!r} cannot also be a channel")
    if not sensors and not actions:
        raise LogReadError(f"{path}: no numeric channels found; columns are {list(table.names)}")
    roles = {n: "sensor" for n in sensors} | {n: "action" for n in actions}
    rate = options.rate_hz or DEFAULT_RATE_HZ
    return _Selection(sensors, actions, time_column, time_is_index, rate, text_columns, roles)


def _find_time_column(path: Path, table: _Table, options: ImportOptions) -> tuple[str | None, bool]:
    """The time column and whether it counts samples (step index) rather than seconds."""
    if options.time_column is not None:
        if options.time_column.lower() == "none":
            return None, False
        if options.time_column not in table.names:
            raise LogReadError(
                f"{path}: no time column {options.time_column!r}; columns are {list(table.names)}"
            )
        return options.time_column, options.time_column.lower() in INDEX_NAMES
    lowered = {n.lower(): n for n in table.names}
    for name in TIME_NAMES:
        if name in lowered:
            return lowered[name], False
    for name in INDEX_NAMES:
        if name in lowered:
            return lowered[name], True
    return None, False


def _match(path: Path, names: Sequence[str], patterns: Sequence[str], option: str) -> list[str]:
    """Column names matching each pattern (exact name or glob), in the order the patterns are given;
    within one glob, natural order (ir2 before ir10)."""
    chosen: list[str] = []
    for pattern in patterns:
        hits = [n for n in names if n == pattern] or sorted(fnmatch.filter(names, pattern), key=natural_key)
        if not hits:
            raise LogReadError(f"{path}: {option} {pattern!r} matches no column; columns are {list(names)}")
        chosen += [h for h in hits if h not in chosen]
    return chosen


def natural_key(name: str) -> list[object]:
    """Sort key that puts ir2 before ir10."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]


def _numeric_matrix(path: Path, table: _Table, columns: Sequence[str]) -> np.ndarray:
    out = np.empty((table.n_rows, len(columns)), dtype=np.float64)
    for k, name in enumerate(columns):
        j = table.names.index(name)
        out[:, k] = _column_values(path, table, j)
    return out


def _column_values(path: Path, table: _Table, j: int) -> np.ndarray:
    if table.numbers is not None:
        return table.numbers[:, j].copy()
    name = table.names[j]
    values = np.empty(len(table.rows), dtype=np.float64)
    for i, row in enumerate(table.rows):
        cell = row[j]
        try:
            value = float(cell)
        except ValueError:
            what = "an empty cell" if cell == "" else f"text {cell!r}"
            raise LogReadError(f"{path}, line {table.lines[i]}: column {name!r} has {what}") from None
        if not math.isfinite(value):
            raise LogReadError(f"{path}, line {table.lines[i]}: column {name!r} is {cell!r}")
        values[i] = value
    return values


def _first_time(table: _Table, selection: _Selection) -> float:
    if selection.time_column is None or selection.time_is_index:
        return 0.0
    try:
        return float(table.rows[0][table.names.index(selection.time_column)])
    except ValueError:
        return 0.0


def _time_axis(path: Path, table: _Table, selection: _Selection) -> np.ndarray:
    if selection.time_column is None:
        return np.arange(table.n_rows, dtype=np.float64) / selection.rate_hz
    j = table.names.index(selection.time_column)
    values = _column_values(path, table, j)
    if selection.time_is_index:
        values = values / selection.rate_hz
    backwards = np.flatnonzero(np.diff(values) < 0)
    if backwards.size:
        i = int(backwards[0]) + 1
        raise LogReadError(
            f"{path}, line {table.lines[i]}: time goes backwards in column {selection.time_column!r} "
            f"({values[i - 1]:g} -> {values[i]:g})"
        )
    if len(values) > 1 and values[-1] == values[0]:
        raise LogReadError(
            f"{path}: column {selection.time_column!r} holds {values[0]:g} in every row, so it is no clock; "
            "read the log with --time-column none --rate HZ"
        )
    relative = values - values[0]
    if len(values) > 1 and not np.isfinite(relative[-1]):
        raise LogReadError(f"{path}: column {selection.time_column!r} spans more seconds than a float holds")
    return relative
