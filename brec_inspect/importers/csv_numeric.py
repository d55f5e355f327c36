"""The CSV importer's fast path: a long, plain, all-numeric CSV body parsed by Arrow's C++ reader.

Python's csv module and `float` per cell cost about a second per 100,000 rows of a Khepera log. Most logs
are plain: every cell a number, no quotes, no blank lines, "\\n" or "\\r\\n" line ends. For those Arrow
parses the body into float64 columns with the same values (both read a decimal number to the nearest
float). Anything else (a quote, a carriage return not ending a line, a blank or short row, a cell Arrow
cannot read as a number, a value that is not finite, a line longer than the csv module's field limit)
makes `numeric_cells` return None, and the importer reads the file cell by cell as before, with its
one-line errors. tests/test_csv_fast_path.py checks both paths give the same streams and errors on
damaged logs.
"""

from __future__ import annotations

import csv

import numpy as np

FAST_MIN_BYTES = 256 * 1024
"""Smaller files are read cell by cell: below a few thousand rows that costs less than importing pyarrow."""

_PLAIN_DELIMITERS = ",;\t|"
"""Delimiters both readers split alike (a space delimiter with the csv module's skipinitialspace does not)."""


def is_plain(text: str, delimiter: str) -> bool:
    """Whether `text` may take the fast path: long enough, no quotes, carriage returns only in "\\r\\n"."""
    if len(text) < FAST_MIN_BYTES or delimiter not in _PLAIN_DELIMITERS or '"' in text:
        return False
    return "\r" not in text or text.count("\r") == text.count("\r\n")


def numeric_cells(text: str, delimiter: str, skip_lines: int, width: int) -> np.ndarray | None:
    """Every cell of the lines after the first `skip_lines` as float64, (rows, width); None where any line is
    not `width` finite numbers or anything else needs the cell-by-cell reader (see the module)."""
    import pyarrow as pa
    import pyarrow.csv as pa_csv

    data = text.encode("utf-8")
    line_ends = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) == ord("\n"))
    longest_line = int(np.diff(np.concatenate(([-1], line_ends, [len(data)]))).max()) - 1
    if longest_line > csv.field_size_limit():  # the csv module refuses such a field: let it say so
        return None
    names = [f"c{j}" for j in range(width)]
    try:
        table = pa_csv.read_csv(
            pa.py_buffer(data),
            read_options=pa_csv.ReadOptions(skip_rows=skip_lines, column_names=names, use_threads=False),
            parse_options=pa_csv.ParseOptions(
                delimiter=delimiter, quote_char=False, escape_char=False, newlines_in_values=False,
                ignore_empty_lines=False,
            ),
            convert_options=pa_csv.ConvertOptions(
                column_types=dict.fromkeys(names, pa.float64()), null_values=[], true_values=[],
                false_values=[], strings_can_be_null=False, quoted_strings_can_be_null=False,
            ),
        )  # fmt: skip
    except (pa.ArrowException, ValueError):
        return None
    if table.num_rows == 0 or table.num_columns != width:
        return None
    values = np.column_stack([column.to_numpy() for column in table.columns]).astype(np.float64, copy=False)
    return values if np.isfinite(values).all() else None
