"""`brec-inspect label LOG`: name, fix and reuse the segments of a log, interactively or from a script.

Without edit options it opens the interactive session. With them (`--rename 2=door --split 3@12.5 ...`)
it applies the edits in the order they are given, all or nothing, saves once, and exits. The log is only
read (and the skill library only run) when suggestions are needed: when the log has no labels yet, or
with `--suggest`; once a labels file exists, edits work on it alone and are instant.

No skill library is needed to label a new robot: where the library's channels do not fit the log, the
labels start from one unnamed span over the whole log, and `--propose` starts from spans cut at the
change points of the log's own channels (`brec_inspect.labels.proposal`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import click
import typer
from rich.console import Console
from typer.core import TyperCommand

from brec_inspect.cli import options as opt
from brec_inspect.errors import BrecError, LabelsError
from brec_inspect.importers.base import ImportOptions
from brec_inspect.labels import edits
from brec_inspect.labels.commands import apply_edit
from brec_inspect.labels.spans import LabelSet
from brec_inspect.labels.store import (
    LabelsFile,
    labelled_import_options,
    open_labels,
    relabel,
    save_labels,
    with_channels,
)
from brec_inspect.labels.table import labels_table, plural, summary_line
from brec_inspect.labels.table_csv import export_csv, read_csv

EXAMPLES = """
[bold]Examples[/bold]

  brec-inspect label sample_logs/l_demonstration.csv          interactive: table + short commands (? = help)

  brec-inspect label run.csv --accept --rename 2=door --list   name all suggestions, then call #2 'door'

  brec-inspect label run.csv --split 3@12.5 --merge 4-5 --move-boundary 2@14.2

  brec-inspect label run.csv --export-csv run_labels.csv       edit in a spreadsheet, then --import-csv

  brec-inspect label arm.csv --propose --list                  a new robot: spans where its channels change

Labels are kept in LOG.labels.json beside the log (or --labels PATH); the previous version is kept as .bak.
Edits given together are applied in the order given; if one is refused, none is saved.
"""

_ORDER_KEY = "brec_inspect.label.order"
_EDIT_OPTIONS = (
    "accept",
    "rename",
    "split",
    "merge",
    "move_boundary",
    "delete",
    "note",
    "undo",
    "import_csv",
)
_VERB = {"move_boundary": "move"}


class _OrderedEditsCommand(TyperCommand):
    """Keeps the command-line order of the edit options: `--split 3@12 --rename 4=door` renames the
    segment that the split made number 4. Click gives each option's values, but not their interleaving."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        _, _, order = self.make_parser(ctx).parse_args(args=list(args))
        ctx.meta[_ORDER_KEY] = [param.name for param in order if param.name in _EDIT_OPTIONS]
        return super().parse_args(ctx, args)


def register(app: typer.Typer) -> None:
    summary = (
        "Name, fix and reuse the segments of a log: accept suggestions, rename, split, merge, move "
        "boundaries, undo; export/import CSV."
    )
    # A blank line before the examples: in rich markup, one newline joins them to the summary.
    app.command("label", cls=_OrderedEditsCommand, help=summary + "\n" + EXAMPLES, short_help=summary)(label)


_EDITS = "Edits (applied in the order given, then saved)"


@opt.with_log_options
def label(
    ctx: typer.Context,
    log: opt.LogArgument,
    skills: opt.Skills = None,
    labels: Annotated[
        Path | None, typer.Option("--labels", help="Labels file (default: LOG.labels.json beside the log).")
    ] = None,
    method: opt.Method = "combined",
    suggest: Annotated[
        bool,
        typer.Option(
            "--suggest",
            help="First replace the unnamed segments with fresh suggestions from --skills (named ones stay).",
            rich_help_panel=_EDITS,
        ),
    ] = False,
    propose: Annotated[
        bool,
        typer.Option(
            "--propose",
            help="Start from unnamed spans cut where the log's own sensor and action channels change "
            "(change points; no skill library needed, e.g. for a new robot); with labels already there, "
            "they replace the unnamed segments (named ones stay). Then --rename N=NAME them.",
            rich_help_panel=_EDITS,
        ),
    ] = False,
    accept: Annotated[
        bool,
        typer.Option("--accept", help="Name every suggestion after its skill.", rich_help_panel=_EDITS),
    ] = False,
    rename: Annotated[
        list[str] | None,
        typer.Option("--rename", metavar="N=NAME", help="Give segment N a name.", rich_help_panel=_EDITS),
    ] = None,
    split: Annotated[
        list[str] | None,
        typer.Option(
            "--split", metavar="N@SECONDS", help="Cut segment N at that time.", rich_help_panel=_EDITS
        ),
    ] = None,
    merge: Annotated[
        list[str] | None,
        typer.Option(
            "--merge", metavar="A-B", help="Join neighbouring segments A..B.", rich_help_panel=_EDITS
        ),
    ] = None,
    move_boundary: Annotated[
        list[str] | None,
        typer.Option(
            "--move-boundary",
            metavar="N@SECONDS",
            help="Move the boundary after segment N to that time.",
            rich_help_panel=_EDITS,
        ),
    ] = None,
    delete: Annotated[
        list[int] | None,
        typer.Option("--delete", metavar="N", help="Remove segment N.", rich_help_panel=_EDITS),
    ] = None,
    note: Annotated[
        list[str] | None,
        typer.Option("--note", metavar="N=TEXT", help="Attach a note to segment N.", rich_help_panel=_EDITS),
    ] = None,
    undo: Annotated[
        int,
        typer.Option(
            "--undo",
            count=True,
            metavar="",
            show_default=False,
            help="Take back the last edit; a flag, repeated to go further: --undo --undo takes back two.",
            rich_help_panel=_EDITS,
        ),
    ] = 0,
    import_csv: Annotated[
        Path | None,
        typer.Option(
            "--import-csv",
            metavar="FILE",
            help="Replace the labels with a CSV's (start_s,end_s,name,note).",
            rich_help_panel=_EDITS,
        ),
    ] = None,
    export_csv_path: Annotated[
        Path | None,
        typer.Option("--export-csv", metavar="FILE", help="Write the labels as CSV (after the edits)."),
    ] = None,
    list_table: Annotated[bool, typer.Option("--list", help="Print the segments table and exit.")] = False,
    relabel_log: Annotated[
        bool,
        typer.Option(
            "--relabel",
            help="The log has changed since it was labeled: keep the labels and bind them to the log as it "
            "is now (without it, such labels are refused).",
        ),
    ] = False,
    *,
    import_options: ImportOptions,
) -> None:
    options = import_options
    opt.existing_path(log)
    console = Console(highlight=False)
    err_console = Console(stderr=True, highlight=False, soft_wrap=True)  # one warning, one line
    labels_file = open_labels(log, labels)

    values = {
        "rename": list(rename or []), "split": list(split or []), "merge": list(merge or []),
        "move_boundary": list(move_boundary or []), "delete": [str(n) for n in delete or []],
        "note": list(note or []), "import_csv": [import_csv] if import_csv else [],
        "accept": [""] if accept else [], "undo": [""] * undo,
    }  # fmt: skip
    if propose and (suggest or skills is not None):
        raise BrecError("--propose needs no skill library: give it without --suggest and --skills")
    scripted = any(values.values()) or suggest or propose
    interactive = not (scripted or export_csv_path is not None or list_table or relabel_log)
    rebound = labels_file.log_changed and (relabel_log or (interactive and _confirm_relabel(labels_file)))
    if rebound:
        labels_file = relabel(labels_file)
        err_console.print(
            f"brec-inspect: note: the labels in {labels_file.path} are now bound to {log} as it is now "
            f"(sha256 {labels_file.log.sha256[:12]}…)",
            markup=False,
        )
    labels_file.check_bound()

    start = labels_file.labels
    if labels_file.exists and skills is not None and not suggest:
        err_console.print(
            f"brec-inspect: note: {labels_file.path} exists, so its segments are used; add --suggest to "
            "replace the unnamed ones with suggestions from --skills",
            markup=False,
        )
    if options.sensors is not None or options.actions is not None or options.rate_hz is not None:
        # remembered for train and calibrate (the clock too: the labels' seconds are counted on it)
        labels_file = with_channels(labels_file, options.sensors, options.actions, options.rate_hz)
    options = labelled_import_options(log, options, labels)
    order = ctx.meta.get(_ORDER_KEY, [])
    own_spans = not labels_file.exists and not (suggest or propose) and order[:1] == ["import_csv"]
    if own_spans:  # the user's own spans replace any suggestion: no skill library needed (a new robot)
        start = LabelSet()
    elif propose:
        proposed = _proposal(log, options, err_console)
        start = (
            edits.resuggest(start, proposed) if labels_file.exists else LabelSet.from_suggestions(proposed)
        )
    elif not labels_file.exists or suggest:
        # Only the library shipped in the package may not fit: a library the user names must.
        suggestions = _suggestions(
            log,
            options,
            skills,
            method,
            err_console,
            allow_unfit=skills is None and not labels_file.exists,
        )
        start = (
            edits.resuggest(start, suggestions)
            if labels_file.exists
            else LabelSet.from_suggestions(suggestions)
        )

    edited = _apply_in_order(start, order, values)
    if not interactive:
        _finish(labels_file, start, edited, scripted, export_csv_path, list_table, console, rebound, propose)
        return

    from brec_inspect.labels.interactive import run_session

    run_session(labels_file, console, start=start)


def _confirm_relabel(labels_file: LabelsFile) -> bool:
    """Ask, in a terminal, whether labels made on another version of the log should be kept for this one."""
    import sys

    if not sys.stdin.isatty():
        return False
    return typer.confirm(
        f"{labels_file.log_warning()}\nKeep these labels for the log as it is now?", default=False
    )


def _apply_in_order(start: LabelSet, order: list[str], values: dict[str, list]) -> LabelSet:
    """Every edit in command-line order; the first refusal stops all (nothing is saved)."""
    labels = start
    queues = {name: list(items) for name, items in values.items()}
    for name in order:
        if not queues.get(name):
            continue
        value = queues[name].pop(0)
        try:
            if name == "import_csv":
                labels = edits.import_labels(labels, read_csv(value), str(value))
            else:
                labels = apply_edit(labels, _VERB.get(name, name), value)
        except LabelsError as err:
            shown = f"--{name.replace('_', '-')} {value}".strip()
            raise LabelsError(f"{shown}: {err}; nothing saved") from err
    return labels


def _finish(
    labels_file: LabelsFile,
    start: LabelSet,
    edited: LabelSet,
    scripted: bool,
    export_path: Path | None,
    list_table: bool,
    console: Console,
    rebound: bool = False,
    proposed: bool = False,
) -> None:
    """Save what the edits changed (a new file only once something was edited or proposed; a rebound file,
    or one with new channels to remember, always), then export and list."""
    changed = rebound or (
        edited != labels_file.labels if labels_file.exists else (edited is not start or proposed)
    )
    stored = labels_file.stored_log
    if stored is not None and (stored.sensors, stored.actions, stored.rate_hz) != (
        labels_file.log.sensors,
        labels_file.log.actions,
        labels_file.log.rate_hz,
    ):
        changed = True  # new channels (or clock) to remember
    if changed:
        labels_file = save_labels(labels_file, edited)
        what = f"{plural(len(edited.labels), 'label')} ({plural(len(edited.spans), 'segment')})"
        console.print(f"saved {what} to {labels_file.path}")
    elif scripted:
        console.print("nothing to change")
    if export_path is not None:
        count = export_csv(edited.spans, export_path)
        console.print(f"wrote {plural(count, 'label')} to {export_path}")
    if list_table:
        console.print(labels_table(edited, title=str(labels_file.log_path)))
        console.print(summary_line(edited))


def _suggestions(
    log: Path,
    options: ImportOptions,
    skills: Path | None,
    method: str,
    err_console: Console,
    allow_unfit: bool = False,
) -> tuple:
    """The analysis' suggested segments, the starting point of a log's labels. With `allow_unfit`, a log
    whose channels the skill library does not fit (a new robot) starts from one unnamed span over the
    whole log instead, said in one line."""
    from brec_inspect.cli.progress import terminal_progress
    from brec_inspect.labels.proposal import whole_log
    from brec_inspect.pipeline import analyse_log

    analysed = analyse_log(
        log, options, skills, method=method, read_labels=False, allow_unfit=allow_unfit,
        progress=terminal_progress().step,
    )  # fmt: skip
    analysis = analysed.analysis
    if not analysis.skills:  # the library does not fit: no suggestions, the user's own spans
        err_console.print(
            f"brec-inspect: note: no suggestions, because the log's channels do not fit the skill library "
            f"({len(analysed.stream.channel_names)} channels); starting from one unnamed span over the whole "
            "log: --split and --rename it, or start from --propose",
            markup=False,
        )
        return whole_log(analysed.stream).segments()
    for warning in analysis.warnings:
        err_console.print(f"brec-inspect: warning: {warning}", markup=False)
    if analysis.library.segmentation:
        err_console.print(f"suggestions: segmentation {analysis.library.segmentation}", markup=False)
    return analysis.segments


def _proposal(log: Path, options: ImportOptions, err_console: Console) -> tuple:
    """Unnamed spans at the change points of the log's own channels (`--propose`), said in one line."""
    from brec_inspect.importers import load_log
    from brec_inspect.labels.proposal import propose

    stream = load_log(log, options)
    proposal = propose(stream)
    err_console.print(
        f"proposed {plural(len(proposal.boundaries_s) + 1, 'span')} at change points of the log's "
        f"{len(stream.channel_names)} channels ({stream.rate_hz:.3g} Hz, spans of at least "
        f"{proposal.min_span_s:.2g} s); name them with --rename N=NAME",
        markup=False,
    )
    return proposal.segments()
