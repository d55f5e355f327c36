"""`brec-inspect [view] LOG`: analyse a log and show it in the Rerun viewer (the default command).

Everything that can fail because of the user's input (the log, the library, the --save target, the
labels) is checked before a viewer starts, so a bad input is one line and exit code 2, never a viewer
window with nothing in it. rerun is imported here, inside the command, so other commands start fast.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Annotated

import typer

from brec_inspect.cli import options as opt
from brec_inspect.errors import BrecError
from brec_inspect.importers.base import ImportOptions
from brec_inspect.results import Segment

if TYPE_CHECKING:
    from brec_inspect.results import Analysis

EXAMPLES = """
[bold]Examples[/bold]

  brec-inspect sample_logs/l_demonstration.csv

  brec-inspect sample_logs/l_demonstration.csv --save l_demo.rrd

  brec-inspect view run.mcap --sensors /scan --actions /cmd_vel --wheel-base 0.053 --web

  Without a display (no DISPLAY / WAYLAND_DISPLAY) the recording is written beside the log as LOG.rrd.
"""


def register(app: typer.Typer) -> None:
    app.command(
        "view",
        help="Analyse a log; show sensors, wheel speeds, activity levels and segments in the Rerun viewer.\n"
        + EXAMPLES,
    )(view)


@opt.with_log_options
def view(
    log: opt.LogArgument,
    skills: opt.Skills = None,
    method: opt.Method = "combined",
    save: Annotated[
        Path | None, typer.Option("--save", help="Write the recording to FILE.rrd and open no viewer.")
    ] = None,
    web: Annotated[
        bool, typer.Option("--web", help="Serve Rerun's web viewer on 127.0.0.1 and print its URL.")
    ] = False,
    labels: Annotated[
        Path | None, typer.Option("--labels", help="Labels file (default: LOG.labels.json beside the log).")
    ] = None,
    *,
    import_options: ImportOptions,
) -> None:
    options = import_options
    from brec_inspect.views import launch  # imports rerun: only this command pays for it

    # Where the recording goes is checked before the (slow) analysis, so a bad target fails at once.
    if save is not None:
        launch.check_rrd_target(save)
    elif not web and not launch.has_display():
        try:
            launch.check_rrd_target(launch.rrd_beside(log), what="no display, so the recording goes to")
        except BrecError as err:
            raise BrecError(f"{err}; choose another place with --save FILE.rrd") from err
    if labels is not None and not labels.is_file():
        raise BrecError(f"--labels {labels}: no such file")
    from brec_inspect.pipeline import analyse_log

    result = analyse_log(log, options, skills, method=method, labels=labels)
    for note in (*result.labels.notes, *result.analysis.warnings):
        typer.echo(f"brec-inspect: warning: {note}", err=True)
    analysis, user_labels = result.analysis, result.labels.segments

    show(analysis, user_labels, log, save=save, web=web)


def show(
    analysis: Analysis,
    user_labels: Sequence[Segment] | None,
    log: Path,
    save: Path | None = None,
    web: bool = False,
) -> Path | None:
    """Send the recording where the user asked: web viewer, file, native viewer, or (no display) a file
    beside the log. Returns the .rrd written, if any."""
    from brec_inspect.views import launch

    if web:
        _serve(launch, analysis, user_labels, save)
        return save
    if save is not None:
        launch.save_recording(analysis, save, user_labels)
        typer.echo(f"Wrote {save}")
        typer.echo(launch.open_instructions(save))
        return save
    if launch.has_display():
        launch.open_native_viewer(analysis, user_labels)
        typer.echo("Sent the recording to the Rerun viewer.")
        return None
    target = launch.rrd_beside(log)
    launch.save_recording(analysis, target, user_labels)
    typer.echo(f"No display (DISPLAY and WAYLAND_DISPLAY are unset): wrote {target} instead of a viewer.")
    typer.echo(launch.open_instructions(target))
    return target


def _serve(
    launch: ModuleType, analysis: Analysis, user_labels: Sequence[Segment] | None, save: Path | None
) -> None:
    """Serve the recording in the web viewer: from --save if given, else from a file deleted afterwards."""
    if save is not None:
        launch.save_recording(analysis, save, user_labels)
        typer.echo(f"Wrote {save}")
        launch.serve_web(save, announce=typer.echo)
        return
    with tempfile.TemporaryDirectory(prefix="brec-inspect-") as folder:
        rrd = launch.save_recording(analysis, Path(folder) / "recording.rrd", user_labels)
        launch.serve_web(rrd, announce=typer.echo)
