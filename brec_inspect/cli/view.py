"""`brec-inspect [view] LOG`: analyse a log and show it in the Rerun viewer (the default command).

Everything that can fail because of the user's input (the log, the library, the --save target, the
labels) is checked before a viewer starts, so a bad input is one line and exit code 2, never a viewer
window with nothing in it. rerun is imported here, inside the command, so other commands start fast.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Annotated

import typer

from brec_inspect.cli import options as opt
from brec_inspect.cli.progress import Progress, terminal_progress
from brec_inspect.errors import BrecError
from brec_inspect.importers.base import ImportOptions
from brec_inspect.results import Analysis, Segment

if TYPE_CHECKING:
    pass

EXAMPLES = """
[bold]Examples[/bold]

  brec-inspect sample_logs/l_demonstration.csv

  brec-inspect sample_logs/l_demonstration.csv --save l_demo.rrd

  brec-inspect view run.mcap --sensors /scan --actions /cmd_vel --wheel-base 0.053 --web

  Where the viewer cannot open a window (no display, a display that is gone) the recording is written
  beside the log as LOG.rrd, with how to open it.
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
    port: Annotated[
        int,
        typer.Option(
            "--port",
            help="Port of the native viewer on 127.0.0.1; a viewer already there gets the recording beside "
            "the ones it shows.",
        ),
    ] = 9876,
    *,
    import_options: ImportOptions,
) -> None:
    options = import_options
    from brec_inspect.views import launch  # imports rerun: only this command pays for it

    # Where the recording goes is checked before the (slow) analysis, so a bad target fails at once; with
    # a display the file beside the log is where the recording goes if the viewer cannot open a window.
    if save is not None:
        launch.check_rrd_target(save)
    elif not web:
        _check_fallback_target(launch, log)
    if labels is not None and not labels.is_file():
        raise BrecError(f"--labels {labels}: no such file")
    from brec_inspect.pipeline import analyse_log

    progress = terminal_progress()
    result = analyse_log(log, options, skills, method=method, labels=labels, allow_unfit=True,
                         progress=progress.step)  # fmt: skip
    for note in (*result.labels.notes, *result.analysis.warnings):
        typer.echo(f"brec-inspect: warning: {note}", err=True)
    analysis, user_labels = result.analysis, result.labels.segments
    if analysis.library.segmentation:
        typer.echo(f"segmentation: {analysis.library.segmentation}", err=True)

    show(analysis, user_labels, log, save=save, web=web, port=port, progress=progress)


def show(
    analysis: Analysis,
    user_labels: Sequence[Segment] | None,
    log: Path,
    save: Path | None = None,
    web: bool = False,
    port: int = 9876,
    progress: Progress | None = None,
) -> Path | None:
    """Send the recording where the user asked: web viewer, file, native viewer, or (no display) a file
    beside the log. Returns the .rrd written, if any."""
    from brec_inspect.views import launch

    progress = progress or Progress(enabled=False)
    if web:
        _serve(launch, analysis, user_labels, save, progress)
        return save
    if save is not None:
        with progress.step("Writing the recording"):
            launch.save_recording(analysis, save, user_labels)
        typer.echo(f"Wrote {save}")
        typer.echo(launch.open_instructions(save))
        return save
    target = launch.rrd_beside(log)
    if launch.has_display():
        try:
            with progress.step("Sending the recording to the viewer"):
                launch.open_native_viewer(analysis, user_labels, port=port)
        except launch.ViewerUnavailable as err:
            why = f"The Rerun viewer could not open a window ({err})"
            try:
                launch.check_rrd_target(target, what="the recording would go to")
            except BrecError as bad:
                raise BrecError(f"{why}, and {bad}; choose another place with --save FILE.rrd") from bad
        else:
            typer.echo("Sent the recording to the Rerun viewer.")
            return None
    else:
        why = "No display (DISPLAY and WAYLAND_DISPLAY are unset)"
    with progress.step("Writing the recording"):
        launch.save_recording(analysis, target, user_labels)
    typer.echo(f"{why}: wrote {target} instead.")
    typer.echo(launch.open_instructions(target))
    return target


def _check_fallback_target(launch: ModuleType, log: Path) -> None:
    """Refuse, before any work, a log whose folder cannot take LOG.rrd when that is where it would go."""
    try:
        launch.check_rrd_target(launch.rrd_beside(log), what="the recording would go to")
    except BrecError as err:
        if launch.has_display():
            return  # only needed if the viewer fails; then the error comes with the reason
        raise BrecError(f"{err} (no display); choose another place with --save FILE.rrd") from err


def _serve(
    launch: ModuleType,
    analysis: Analysis,
    user_labels: Sequence[Segment] | None,
    save: Path | None,
    progress: Progress,
) -> None:
    """Serve the recording in the web viewer: from --save if given, else from a file deleted afterwards."""
    if save is not None:
        with progress.step("Writing the recording"):
            launch.save_recording(analysis, save, user_labels)
        typer.echo(f"Wrote {save}")
        launch.serve_web(save, announce=typer.echo)
        return
    from brec_inspect.views.child_process import temporary_folder

    with temporary_folder("recording") as folder:
        with progress.step("Writing the recording"):
            rrd = launch.save_recording(analysis, folder / "recording.rrd", user_labels)
        launch.serve_web(rrd, announce=typer.echo)
