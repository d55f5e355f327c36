"""Reports for many logs: the per-log task, and running it inline, in local processes or on a Dask cluster.

`report_log(task, options)` is a pure function of the log and the options: it writes the log's files into
the output folder and returns a small record (no exception escapes it: a log that cannot be reported
gives a record with its one-line error, so one bad log never stops a batch). The three runners only
differ in where that function runs; the index is always written here, from the records in the order the
logs were given, so a batch gives the same pages whichever runner ran it.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from brec_inspect.errors import BrecError
from brec_inspect.fileio import atomic_write_bytes, atomic_write_text
from brec_inspect.importers.base import ImportOptions
from brec_inspect.reports.batch_logs import LogTask, longest_first, make_tasks
from brec_inspect.reports.batch_timings import batch_timings
from brec_inspect.spreadsheet import text_cell

PHASES: tuple[str, ...] = ("import", "scoring", "plotting", "writing")
"""Where a log's time goes, as `timings.json` and bench/report.py report it."""


@dataclass(frozen=True)
class ReportOptions:
    """Everything the per-log task needs besides the log. Plain values only: it travels to other
    processes and to Dask workers."""

    out_dir: str
    library: str | None = None  # --skills; None: the default library shipped with brec-inspect
    method: str = "combined"
    import_options: ImportOptions = field(default_factory=ImportOptions)
    rrd: bool = False
    device: str = "cpu"


@dataclass(frozen=True)
class LogResult:
    """What the task reports back: enough for the index row, the exit code and the timings file."""

    log: str
    stem: str
    error: str | None = None
    duration_s: float = 0.0
    skill_sequence: tuple[str, ...] = ()
    files: tuple[str, ...] = ()
    timings_s: dict[str, float] = field(default_factory=dict)
    span: tuple[int, float, float] = (0, 0.0, 0.0)
    """The process that reported the log and when it started and ended (epoch seconds): how the batch's
    wall time divides into start-up, work and waiting (`timings.json`)."""

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def page(self) -> str | None:
        return f"{self.stem}.html" if self.ok else None

    def to_dict(self) -> dict:
        """The record as index.json lists it (timings left out: they differ run to run)."""
        return {
            "log": self.log,
            "status": "ok" if self.ok else "failed",
            "error": self.error,
            "duration_s": self.duration_s,
            "segments": len(self.skill_sequence),
            "skill_sequence": list(self.skill_sequence),
            "files": list(self.files),
        }


@dataclass(frozen=True)
class BatchResult:
    results: tuple[LogResult, ...]
    wall_s: float
    index_path: Path

    @property
    def failed(self) -> tuple[LogResult, ...]:
        return tuple(r for r in self.results if not r.ok)


# ----------------------------------------------------------------------------------------------- the task


def report_log(task: LogTask, options: ReportOptions) -> LogResult:
    """Report one log: read it, score it, draw it, write its page and files. Never raises."""
    timings: dict[str, float] = {}
    start = time.time()
    try:
        result = _report_log(task, options, timings)
    except BrecError as err:
        result = LogResult(task.log, task.stem, error=_one_line(str(err)), timings_s=timings)
    except Exception as err:  # a bug, not the log's fault: say so, and let the batch go on
        result = LogResult(
            task.log,
            task.stem,
            error=_one_line(f"internal error: {type(err).__name__}: {err}"),
            timings_s=timings,
        )
    return dataclasses.replace(result, span=(os.getpid(), start, time.time()))


def _report_log(task: LogTask, options: ReportOptions, timings: dict[str, float]) -> LogResult:
    from brec_inspect.pipeline import analyse_log
    from brec_inspect.reports.figure import render_report_figure
    from brec_inspect.reports.page import LinkedFile, render_log_page
    from brec_inspect.reports.truth import read_truth

    clock = _PhaseClock(timings)
    with clock("scoring"):
        library, library_name = _library(options.library)
    _single_threaded_torch()
    result = analyse_log(
        task.log, options.import_options, library, method=options.method, device=options.device,
        strict_labels=False, library_name=library_name, allow_unfit=True, progress=clock.stage,
    )  # fmt: skip
    with clock("import"):
        truth = read_truth(task.log)
    stream, labels = result.stream, result.labels.segments
    analysis = result.analysis
    if result.labels.notes:
        analysis = dataclasses.replace(analysis, warnings=(*analysis.warnings, *result.labels.notes))
    with clock("plotting"):
        png = render_report_figure(analysis, labels=labels, truth=truth)
    with clock("writing"):
        out = Path(options.out_dir)
        names = {
            "png": f"{task.stem}.png",
            "json": f"{task.stem}.segments.json",
            "csv": f"{task.stem}.segments.csv",
            "html": f"{task.stem}.html",
        }
        linked = [
            LinkedFile(names["json"], "segments, alternative interpretations and activity levels (JSON)"),
            LinkedFile(names["csv"], "the suggested segments (CSV)"),
            LinkedFile(names["png"], "the figure (PNG)"),
        ]
        if options.rrd:
            names["rrd"] = f"{task.stem}.rrd"
            from brec_inspect.views.launch import save_recording  # rerun is imported only with --rrd

            save_recording(analysis, out / names["rrd"], labels)
            linked.append(LinkedFile(names["rrd"], "the Rerun recording: open it with `rerun FILE`"))
        atomic_write_bytes(out / names["png"], png)
        atomic_write_text(out / names["json"], json.dumps(analysis.to_json(), indent=1) + "\n")
        atomic_write_text(out / names["csv"], segments_csv(analysis.segments))
        page = render_log_page(
            analysis, name=Path(task.log).name, path=task.log, figure_png=png, files=linked, truth=truth
        )
        atomic_write_text(out / names["html"], page)
    return LogResult(
        task.log,
        task.stem,
        duration_s=round(stream.duration_s, 6),
        skill_sequence=tuple(s.skill for s in analysis.segments),
        files=tuple(names.values()),
        timings_s=timings,
    )


def segments_csv(segments: Sequence) -> str:
    """The suggested segments as CSV: start_s, end_s, duration_s, skill, score, label (text cells safe to
    open in a spreadsheet: `brec_inspect.spreadsheet`)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["start_s", "end_s", "duration_s", "skill", "score", "label"])
    for s in segments:
        writer.writerow([f"{s.start_s:.6g}", f"{s.end_s:.6g}", f"{s.duration_s:.6g}", text_cell(s.skill),
                         f"{s.score:.6g}", text_cell(s.label or "")])  # fmt: skip
    return buffer.getvalue()


class _PhaseClock:
    """`with clock("scoring"): ...` adds the seconds spent to timings["scoring"]."""

    def __init__(self, timings: dict[str, float]) -> None:
        self.timings = timings
        self.phase = ""

    def __call__(self, phase: str) -> _PhaseClock:
        self.phase = phase
        return self

    def __enter__(self) -> None:
        self.start = time.perf_counter()

    def __exit__(self, *exc: object) -> None:
        self.timings[self.phase] = self.timings.get(self.phase, 0.0) + time.perf_counter() - self.start

    def stage(self, stage: str) -> _PhaseClock:
        """The pipeline's progress hook: its stages timed as this page's phases."""
        from brec_inspect.pipeline import READING

        return self("import" if stage == READING else "scoring")


_LIBRARIES: dict[tuple[str, float], tuple[object, str]] = {}
"""Libraries already loaded in this process (a worker reports many logs with the same library)."""


def _library(path: str | None) -> tuple[object, str]:
    """The library and how the pages name it, loaded once per process and file version."""
    from brec_inspect.models.library import default_library_path
    from brec_inspect.pipeline import resolve_library

    resolved = Path(path) if path else default_library_path()
    try:
        key = (str(resolved.resolve()), resolved.stat().st_mtime)
    except OSError:
        key = (str(resolved), 0.0)  # resolve_library says what is wrong with it
    if key not in _LIBRARIES:
        _LIBRARIES[key] = resolve_library(path)
    return _LIBRARIES[key]


def _single_threaded_torch() -> None:
    """One torch thread per task, where the analysis uses torch at all (it is imported with the library's
    recognizers that need it, never for this): workers already fill the cores, and one thread gives the
    same floats (and so the same pages) however the batch is run."""
    torch = sys.modules.get("torch")
    if torch is not None and torch.get_num_threads() != 1:
        torch.set_num_threads(1)


def _one_line(text: str) -> str:
    return " ".join(text.split())


# -------------------------------------------------------------------------------------------- the runners

Runner = Callable[[Sequence[LogTask], ReportOptions], Iterator[LogResult]]

WORKER_PRELOAD = ("brec_inspect.reports.worker_start",)
"""What a report worker needs before its first log: done once by the fork server, not once per worker."""


def run_inline(tasks: Sequence[LogTask], options: ReportOptions) -> Iterator[LogResult]:
    for task in tasks:
        yield report_log(task, options)


def process_runner(jobs: int) -> Runner:
    """Run tasks in `jobs` fresh processes, never forked from this one (it may hold torch's or the progress
    bar's threads). Where the platform has it, a fork server does the workers' start-up once
    (`reports.worker_start`: the imports, numba's compiler context, one BLAS thread per worker) and forks
    them from that clean, single-threaded process, so each starts warm instead of paying it again."""

    def run(tasks: Sequence[LogTask], options: ReportOptions) -> Iterator[LogResult]:
        context = _worker_context()
        with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
            futures = {pool.submit(report_log, task, options): task for task in longest_first(tasks)}
            for future in as_completed(futures):
                task = futures[future]
                try:
                    yield future.result()
                except Exception as err:  # the worker died (killed, out of memory): that log failed
                    yield LogResult(task.log, task.stem, error=_one_line(f"worker failed: {err!r}"))

    return run


def _worker_context() -> multiprocessing.context.BaseContext:
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(WORKER_PRELOAD))
    return context


def start_workers(jobs: int | None, scheduler: str | None, n_tasks: int) -> None:
    """Start the fork server of a batch that will run in local processes, before the batch itself: its
    start-up (`reports.worker_start`) then runs on another core while this process checks the options
    and sets the batch up. A no-op for an inline or Dask batch, or where there is no fork server."""
    if scheduler or runner_jobs(jobs, n_tasks) <= 1:
        return
    if _worker_context().get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()


def dask_runner(address: str) -> Runner:
    """Send the same tasks to a Dask distributed scheduler; its workers must see the logs and --out.

    Connects at once, so an unreachable scheduler is one error line before any work starts.
    """
    from dask.distributed import Client

    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as err:
        raise BrecError(f"--scheduler {address}: cannot reach the Dask scheduler: {err}") from err

    def run(tasks: Sequence[LogTask], options: ReportOptions) -> Iterator[LogResult]:
        from dask.distributed import as_completed as dask_completed

        with client:
            ordered = longest_first(tasks)
            futures = client.map(report_log, ordered, options=options, pure=False)
            by_key = {f.key: t for f, t in zip(futures, ordered, strict=True)}
            for future in dask_completed(futures):
                task = by_key[future.key]
                try:
                    yield future.result()
                except Exception as err:
                    yield LogResult(task.log, task.stem, error=_one_line(f"dask worker failed: {err!r}"))

    return run


def runner_for(jobs: int | None, scheduler: str | None, n_tasks: int) -> Runner:
    if scheduler:
        return dask_runner(scheduler)
    jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    if jobs < 1:
        raise BrecError(f"--jobs must be at least 1, got {jobs}")
    jobs = min(jobs, n_tasks)
    return run_inline if jobs <= 1 else process_runner(jobs)


# ------------------------------------------------------------------------------------------------ a batch


def run_batch(
    logs: Sequence[str],
    options: ReportOptions,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> BatchResult:
    """Report every log, then write index.html, index.json and timings.json into `options.out_dir`.

    The pages are imported after the logs ran: in a parallel batch this process only waits for the
    workers, and importing them first would hold the workers' start back."""
    tasks = make_tasks(logs)
    out = Path(options.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    options = dataclasses.replace(options, out_dir=str(out.resolve()))
    runner = runner_for(jobs, scheduler, len(tasks))
    start_workers(jobs, scheduler, len(tasks))
    # The workers stamp each log's span in epoch time, the one clock that processes share by definition;
    # the batch's own times are read off the same clock, or a process's busy time (a sum of its spans) can
    # exceed the batch's wall time when the system clock is stepped or slewed against the monotonic one.
    started_at = time.time()
    by_stem: dict[str, LogResult] = {}
    with _progress(progress, len(tasks)) as advance:
        for result in runner(tasks, options):
            by_stem[result.stem] = result
            advance(result)
    wall_s = time.time() - started_at
    results = tuple(by_stem[t.stem] for t in tasks)

    from brec_inspect.reports.page import IndexEntry, render_index

    entries = [
        IndexEntry(
            r.log, page=r.page, duration_s=r.duration_s, skill_sequence=r.skill_sequence, error=r.error
        )
        for r in results
    ]
    library_name = options.library or "default library"
    index = render_index(
        entries,
        title=f"brec-inspect report: {len(results)} logs",
        method=options.method,
        library=library_name,
    )
    index_path = out / "index.html"
    atomic_write_text(index_path, index)
    atomic_write_text(out / "index.json", json.dumps([r.to_dict() for r in results], indent=1) + "\n")
    runner_name = f"dask {scheduler}" if scheduler else f"--jobs {runner_jobs(jobs, len(tasks))}"
    index_s = time.time() - started_at - wall_s
    timings = batch_timings(runner_name, PHASES, started_at, wall_s, index_s, results)
    atomic_write_text(out / "timings.json", json.dumps(timings, indent=1) + "\n")
    return BatchResult(results, wall_s, index_path)


def runner_jobs(jobs: int | None, n_tasks: int) -> int:
    return max(1, min(jobs if jobs is not None else (os.cpu_count() or 1), n_tasks))


class _progress:
    """A rich progress bar over logs on stderr (or nothing), with a callback per finished log."""

    def __init__(self, enabled: bool, total: int) -> None:
        self.enabled = enabled
        self.total = total

    def __enter__(self) -> Callable[[LogResult], None]:
        if not self.enabled:
            return lambda result: None
        from rich.console import Console
        from rich.markup import escape
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        self.bar = Progress(
            TextColumn("[bold]report[/bold]"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
            TextColumn("{task.description}"), console=Console(stderr=True),
        )  # fmt: skip
        self.bar.__enter__()
        self.task = self.bar.add_task("", total=self.total)

        def advance(result: LogResult) -> None:
            mark = "" if result.ok else " [red](failed)[/red]"
            self.bar.update(self.task, advance=1, description=f"{escape(Path(result.log).name)}{mark}")

        return advance

    def __exit__(self, *exc: object) -> None:
        if self.enabled:
            self.bar.__exit__(*exc)
