"""Text cells of the CSV files brec-inspect writes, made safe to open in a spreadsheet.

A cell that begins with `=`, `+`, `-`, `@`, a tab or a carriage return is a formula to Excel, LibreOffice
and Google Sheets (`=HYPERLINK(...)`, `+cmd|' /C calc'!A0`): a label or skill name typed by anyone would run
as one on the machine of whoever opens the export. Such text cells get a leading apostrophe, which the
spreadsheets show as text and which `from_cell` takes off again when the CSV is read back. Numbers are
written by the caller as numbers and never pass through here, so a negative time stays a number.
"""

from __future__ import annotations

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
_QUOTE = "'"


def text_cell(text: str) -> str:
    """`text` as a CSV cell that no spreadsheet evaluates."""
    return _QUOTE + text if text.startswith(FORMULA_STARTS) else text


def from_cell(cell: str) -> str:
    """The text `text_cell` was given (a leading apostrophe before a formula character is removed)."""
    if cell.startswith(_QUOTE) and cell[1:].startswith(FORMULA_STARTS):
        return cell[1:]
    return cell
