"""The segments of one log as the table users read and refer to by number (starting at 1)."""

from __future__ import annotations

from rich import box
from rich.table import Table
from rich.text import Text

from brec_inspect.colors import skill_color_hex
from brec_inspect.labels.spans import LabelSet


def labels_table(labels: LabelSet, title: str = "") -> Table:
    """Named segments show the user's name in bold; unnamed ones are suggestions, shown dim with a '?'
    so the two can never be mistaken for each other, even without colour."""
    table = Table(title=title or None, box=box.SIMPLE_HEAD, title_justify="left", pad_edge=False)
    table.add_column("#", justify="right")
    table.add_column("start s", justify="right")
    table.add_column("end s", justify="right")
    table.add_column("length s", justify="right")
    table.add_column("label")
    table.add_column("suggested")
    table.add_column("score", justify="right")
    table.add_column("note")
    for number, span in enumerate(labels.spans, start=1):
        suggested = Text(span.skill, style=skill_color_hex(span.skill))
        label = Text(span.name, style="bold") if span.named else Text(f"{span.skill}?", style="dim italic")
        table.add_row(
            str(number),
            f"{span.start_s:.2f}",
            f"{span.end_s:.2f}",
            f"{span.duration_s:.2f}",
            label,
            suggested,
            f"{span.score:.2f}",
            span.note,
        )
    if not labels.spans:
        table.add_row("", "", "", "", Text("(no segments)", style="dim"), "", "", "")
    return table


def summary_line(labels: LabelSet) -> str:
    named = len(labels.labels)
    return (
        f"{plural(len(labels.spans), 'segment')}, {named} labeled, {len(labels.spans) - named} suggested "
        f"('?' = suggested, not named yet)"
    )


def plural(count: int, noun: str) -> str:
    return f"{count} {noun}" if count == 1 else f"{count} {noun}s"
