"""`brec-inspect report LOG... --out DIR`: a PNG figure and an HTML page per log, and an index over them."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from brec_inspect.cli import options as opt
from brec_inspect.cli.progress import terminal_progress
from brec_inspect.errors import BrecError
from brec_inspect.importers.base import ImportOptions

EXAMPLES = """
[bold]Examples[/bold]

  brec-inspect report sample_logs/ --out report/            every log in a folder (recursively)

  brec-inspect report 'runs/**/*.csv' --skills my.brec --out report/ --jobs 8

  brec-inspect report runs/*.bag --out report/ --scheduler tcp://10.0.0.5:8786   on a Dask cluster

Exit code 0 when every log was reported, 1 when some failed (the index shows why), 2 on bad options.
"""


def register(app: typer.Typer) -> None:
    summary = "Write a PNG figure and a self-contained HTML page for each log, and index.html over them."
    app.command("report", help=summary + "\n" + EXAMPLES, short_help=summary)(report)


@opt.with_log_options
def report(
    logs: Annotated[
        list[str],
        typer.Argument(
            help="Logs, folders of logs (searched recursively) or quoted glob patterns ('runs/*.csv')."
        ),
    ],
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder to write the pages into (created).")],
    skills: opt.Skills = None,
    method: opt.Method = "combined",
    jobs: Annotated[
        int | None,
        typer.Option("--jobs", "-j", help="Logs reported in parallel processes (default: CPU cores)."),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            help="Dask scheduler address (tcp://HOST:8786): run the logs on that cluster instead. "
            "Its workers must see the logs and --out at the same paths.",
        ),
    ] = None,
    rrd: Annotated[bool, typer.Option("--rrd", help="Also write a Rerun recording (.rrd) per log.")] = False,
    *,
    import_options: ImportOptions,
) -> None:
    from brec_inspect.reports.batch import ReportOptions, run_batch, start_workers
    from brec_inspect.reports.batch_logs import expand_logs

    if skills is not None:
        opt.existing_path(skills)
    if out.exists() and not out.is_dir():
        raise BrecError(f"--out {out}: exists and is not a folder")
    found = expand_logs(logs, exclude=out)
    start_workers(jobs, scheduler, len(found))  # their start-up overlaps the checks below
    if skills is not None:
        from brec_inspect.analysis import load_library

        load_library(opt.existing_path(skills))  # not a library: a bad option, not every log failing
    options = ReportOptions(
        out_dir=str(out),
        library=str(skills) if skills is not None else None,
        method=method,
        import_options=import_options,
        rrd=rrd,
    )
    with terminal_progress().step(f"Reporting {len(found)} log{'s' if len(found) != 1 else ''}"):
        batch = run_batch(found, options, jobs=jobs, scheduler=scheduler)
    n_ok = len(batch.results) - len(batch.failed)
    typer.echo(f"reported {n_ok} of {len(batch.results)} logs: {batch.index_path}")
    for failed in batch.failed:
        error = failed.error or ""
        typer.echo(f"  failed: {error if failed.log in error else f'{failed.log}: {error}'}", err=True)
    if batch.failed:
        raise typer.Exit(1)
