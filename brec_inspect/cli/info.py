"""`brec-inspect info LOG`: what the importer finds in a log, and the event stream it would build."""

from __future__ import annotations

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from brec_inspect.cli import options as opt
from brec_inspect.errors import BrecError
from brec_inspect.importers import describe_log, load_log
from brec_inspect.importers.base import ImportOptions, LogDescription
from brec_inspect.stream import EventStream, find_gaps

EXAMPLES = """
[bold]Examples[/bold]

  brec-inspect info sample_logs/l_demonstration.csv

  brec-inspect info robot.csv --sensors 'prox*' --actions 'motor_l,motor_r' --rate 20

  brec-inspect info run.mcap --sensors /scan --actions /cmd_vel --wheel-base 0.053
"""


def register(app: typer.Typer) -> None:
    summary = "Show the channels, samples, duration, rate, value ranges and gaps of a log."
    app.command("info", help=summary + "\n" + EXAMPLES, short_help=summary)(info)


@opt.with_log_options
def info(
    log: opt.LogArgument,
    *,
    import_options: ImportOptions,
) -> None:
    options = import_options
    console = Console(highlight=False)
    description = describe_log(log, options)
    if nothing_mapped(description, options):
        # info describes, it does not judge: the commands that need channels refuse such a log.
        print_description(console, description)
        console.print(
            "No event stream: nothing in this log maps to sensors or actions by itself; name channels with "
            "--sensors / --actions TOPIC or TOPIC:FIELD"
        )
        return
    try:
        stream = load_log(log, options)
    except BrecError:
        # A bag's or MCAP file's topics come from its own index and still help to choose --sensors; a
        # CSV's column types are a guess from its first rows, which the error has just proved wrong.
        if description.format != "csv":
            print_description(console, description)
        raise
    print_description(console, description)
    print_notes(stream)
    print_stream(console, stream, options.max_gap_s)


def print_notes(stream: EventStream) -> None:
    """The importer's notes on what it read and left out, on stderr (`info` and `segment` alike)."""
    err = Console(stderr=True, highlight=False, soft_wrap=True)
    for note in stream.source.notes:
        err.print(f"brec-inspect: note: {note}", markup=False)


def nothing_mapped(description: LogDescription, options: ImportOptions) -> bool:
    """A log with messages in which the auto-mapping finds no sensor or action, and none was named."""
    return (
        options.sensors is None
        and options.actions is None
        and bool(description.topics)
        and description.message_count != 0
        and not any(t.role in ("sensor", "action") for t in description.topics)
    )


def print_description(console: Console, description: LogDescription) -> None:
    console.print(f"[bold]{description.path}[/bold]  ({description.format})")
    for note in description.notes:
        console.print(f"  {note}")
    table = Table(title="Found in the log (proposed mapping)", title_justify="left")
    for column in ("topic / column", "type", "messages", "role", "detail"):
        table.add_column(column, overflow="fold")
    for topic in description.topics:
        table.add_row(topic.name, topic.type, str(topic.count), topic.role or "-", topic.detail)
    console.print(table)


def print_stream(console: Console, stream: EventStream, max_gap_s: float) -> None:
    # Holds the importer saw (stale topics on the event clock) and gaps between the log's own samples.
    gaps = sorted({*stream.gaps, *find_gaps(stream.time_s, max_gap_s)}, key=lambda g: g.start_s)
    console.print(
        f"Event stream: {stream.n_samples} samples, {stream.duration_s:.3f} s, "
        f"{stream.rate_hz:.3g} Hz (median), {len(stream.sensor_names)} sensors, "
        f"{len(stream.action_names)} actions"
    )
    table = Table(title="Channels", title_justify="left")
    for column in ("channel", "role", "from", "min", "max", "mean"):
        table.add_column(column, overflow="fold")
    for matrix, names, role in ((stream.x, stream.sensor_names, "sensor"), (stream.y, stream.action_names,
                                                                             "action")):  # fmt: skip
        for j, name in enumerate(names):
            values = matrix[:, j]
            table.add_row(
                name, role, stream.source.channels.get(name, ""),
                f"{np.min(values):.6g}", f"{np.max(values):.6g}", f"{np.mean(values):.6g}",
            )  # fmt: skip
    console.print(table)
    if gaps:
        console.print(f"[yellow]{len(gaps)} gap(s) longer than {max_gap_s:g} s:[/yellow]")
        for gap in gaps[:20]:
            console.print(f"  {gap.start_s:.3f} s -> {gap.end_s:.3f} s ({gap.duration_s:.3f} s)")
        if len(gaps) > 20:
            console.print(f"  ... and {len(gaps) - 20} more")
    else:
        console.print(f"No gaps longer than {max_gap_s:g} s.")
