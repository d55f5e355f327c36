"""`brec-inspect segment LOG`: suggested segments and alternative interpretations, as a table or as JSON."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from brec_inspect.cli import options as opt
from brec_inspect.importers.base import ImportOptions
from brec_inspect.results import Analysis, Interpretation

EXAMPLES = """
[bold]Examples[/bold]

  brec-inspect segment sample_logs/l_demonstration.csv

  brec-inspect segment run.csv --skills skills.brec --method aann -o run.segments.json
"""

JSON_HELP = (
    "Write the analysis as JSON (the contract other tools read: log, skills, rate_hz, time_s, activity, "
    "segments, interpretations) instead of printing tables."
)


def register(app: typer.Typer) -> None:
    summary = "Suggest segments (which skill was active when) and alternative readings."
    # A blank line before the examples: in rich markup, one newline joins them to the summary.
    app.command("segment", help=summary + "\n" + EXAMPLES, short_help=summary)(segment)


OutputOpt = Annotated[Path | None, typer.Option("-o", "--output", help=JSON_HELP)]
LabelsOpt = Annotated[
    Path | None,
    typer.Option("--labels", help="Labels file (default: LOG.labels.json beside the log, if there)."),
]
DeviceOpt = Annotated[str, typer.Option("--device", help="Torch device for the recognizers: cpu, cuda, ...")]


@opt.with_log_options
def segment(
    log: opt.LogArgument,
    skills: opt.Skills = None,
    method: opt.Method = "combined",
    output: OutputOpt = None,
    labels: LabelsOpt = None,
    device: DeviceOpt = "cpu",
    *,
    import_options: ImportOptions,
) -> None:
    from brec_inspect.fileio import atomic_write_chunks
    from brec_inspect.pipeline import analyse_log

    if labels is not None:
        opt.existing_path(labels)
    console = Console(highlight=False, stderr=output is not None)  # with -o, stdout stays free for pipes
    from brec_inspect.cli.progress import terminal_progress

    result = analyse_log(log, import_options, skills, method=method, device=device, labels=labels,
                         progress=terminal_progress().step)  # fmt: skip
    from brec_inspect.cli.info import print_notes

    print_notes(result.analysis.stream)
    for note in result.labels.notes:  # e.g. a labels file made on another version of the log
        console.print(f"[yellow]warning:[/yellow] {note}")
    analysis = result.analysis
    if output is not None:
        text = itertools.chain(analysis.json_chunks(), ["\n"])  # json.dumps(to_json()) + "\n", in pieces
        atomic_write_chunks(output, (piece.encode("utf-8") for piece in text))
        console.print(f"wrote {output} ({len(analysis.segments)} segments, "
                      f"{len(analysis.interpretations)} interpretations)")  # fmt: skip
        return
    print_analysis(console, analysis)


def print_analysis(console: Console, analysis: Analysis) -> None:
    """The suggested segments, then every interpretation as one line of skills with its boundaries."""
    console.print(
        f"[bold]{analysis.log}[/bold]: {len(analysis.time_s)} samples at {analysis.rate_hz:.3g} Hz, "
        f"segmented on the {analysis.segmenting_method} activity of {len(analysis.skills)} skills "
        f"({', '.join(analysis.skills)})"
        + (f", segmentation: {analysis.library.segmentation}" if analysis.library.segmentation else "")
    )
    for warning in analysis.warnings:
        console.print(f"[yellow]warning:[/yellow] {warning}")
    has_labels = any(s.label for s in analysis.segments)
    table = Table(title="Suggested segments", title_justify="left")
    for column in (
        "#",
        "start s",
        "end s",
        "duration s",
        "skill",
        "score",
        *(["label"] if has_labels else []),
    ):
        table.add_column(column, justify="right" if column not in ("skill", "label") else "left")
    for i, seg in enumerate(analysis.segments, 1):
        row = [str(i), f"{seg.start_s:.1f}", f"{seg.end_s:.1f}", f"{seg.duration_s:.1f}", seg.skill,
               f"{seg.score:.2f}"]  # fmt: skip
        if has_labels:
            row.append(seg.label or "")
        table.add_row(*row)
    console.print(table)
    ranked = Table(title="Interpretations (best first)", title_justify="left")
    for column in ("rank", "score", "found as", "reading"):
        ranked.add_column(column, justify="right" if column in ("rank", "score") else "left", overflow="fold")
    for i, interpretation in enumerate(analysis.interpretations, 1):
        ranked.add_row(str(i), f"{interpretation.score:.3f}", interpretation.name, reading(interpretation))
    console.print(ranked)


def reading(interpretation: Interpretation) -> str:
    """`FLW 0–14 · FRW 14–21.5 · ...`: skills with their spans in seconds."""
    return " · ".join(f"{s.skill} {s.start_s:.1f}–{s.end_s:.1f}" for s in interpretation.segments)
