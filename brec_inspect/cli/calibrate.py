"""`brec-inspect calibrate -o OUT.brec --skills LIB LOG [LOG ...]`: fit the segmentation to labelled logs.

Each LOG's labels (LOG.labels.json, or `--labels FILE` per log, in the order of the logs) name skills of
LIB. The segmentation parameters and the combination's weights are chosen by leave-one-log-out
(`brec_inspect.segmentation.estimator.BehaviorSegmenter`), and OUT is LIB with them and the record of the
logs (path, sha256, figures); the recognizers are unchanged. `segment`, `view`, `report` and `label` then
use the calibrated parameters with that library.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from brec_inspect.cli import options as opt
from brec_inspect.errors import BrecError
from brec_inspect.importers.base import ImportOptions

EXAMPLES = """
[bold]Examples[/bold]

  brec-inspect calibrate -o mine.brec --skills skills.brec run1.csv run2.csv run3.csv

  brec-inspect calibrate -o mine.brec --skills skills.brec a.csv b.csv --labels a.json --labels b.json

Label the logs first (brec-inspect label LOG); the labels' names must be skills of --skills.
"""


def register(app: typer.Typer) -> None:
    summary = "Fit the segmentation (where skills begin and end) to your labelled logs."
    app.command("calibrate", help=summary + EXAMPLES, short_help=summary)(calibrate)


@opt.with_log_options
def calibrate(
    logs: Annotated[list[Path], typer.Argument(help="Labelled logs (two or more boundaries in all).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The calibrated library to write (.brec).")],
    skills: Annotated[Path, typer.Option("--skills", help="The skill library to calibrate (.brec).")],
    labels: Annotated[
        list[Path] | None,
        typer.Option("--labels", help="Labels file per log, in the logs' order (default: LOG.labels.json)."),
    ] = None,
    device: Annotated[str, typer.Option("--device", help="Torch device for the recognizers.")] = "cpu",
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    *,
    import_options: ImportOptions,
) -> None:
    from brec_inspect.fileio import sha256_of
    from brec_inspect.importers import load_log
    from brec_inspect.labels.store import labelled_import_options
    from brec_inspect.pipeline import read_user_labels, resolve_library
    from brec_inspect.segmentation.estimator import BehaviorSegmenter, check_labels

    console = Console(highlight=False)
    if labels and len(labels) != len(logs):
        raise BrecError(f"--labels given {len(labels)} times for {len(logs)} logs; give one per log or none")
    library, _ = resolve_library(opt.existing_path(skills))
    spans = []
    for i, log in enumerate(logs):
        opt.existing_path(log)
        user = read_user_labels(log, labels[i] if labels else None)
        if not user.segments:
            where = f"--labels {labels[i]}" if labels else f"{log}"
            raise BrecError(f"{where}: no labelled segments; label the log first: brec-inspect label {log}")
        spans.append(list(user.segments))
    check_labels(spans, library.skills)
    settings = {"max_gap_s": import_options.max_gap_s, "device": device}
    segmenter = (  # from the library's own segmentation (e.g. scaled to its skills' demonstrations)
        BehaviorSegmenter(library, **settings)
        if library.calibration is None
        else BehaviorSegmenter.from_calibration(library, library.calibration, **settings)
    )
    from brec_inspect.cli.progress import training_bars

    with training_bars(not quiet) as progress:
        bar = progress or (lambda stage, done, total: None)
        prepared = []
        for i, log in enumerate(logs):
            bar("scoring the logs", len(prepared), len(logs))
            stream = load_log(
                log, labelled_import_options(log, import_options, labels[i] if labels else None)
            )
            try:
                library.check_compatible(stream)
            except BrecError as err:
                raise BrecError(f"{log}: the log's channels do not fit the skill library ({err})") from err
            prepared.append(segmenter.prepare([stream])[0])
        bar("scoring the logs", len(logs), len(logs))
        records = [(str(log), sha256_of(log) if log.is_file() else "") for log in logs]
        segmenter.fit(prepared, spans, paths=records,
                      progress=lambda done, total: bar("trying segmentations", done, total))  # fmt: skip
    calibration = segmenter.calibration_
    library.calibrated(calibration).save(output)
    console.print(held_out_table(calibration, segmenter.tolerance_))
    start = "the defaults" if library.calibration is None else "the library's segmentation"
    kept = "" if segmenter.search_.chosen else f" (kept {start}: no setting helped the held-out logs)"
    console.print(f"wrote {output}: {calibration.describe()}{kept}; {_changes(calibration)}")


def held_out_table(calibration, tolerance_s: float) -> Table:
    """Per log: the defaults' figures, and the calibration's chosen without that log."""
    table = Table(
        title="Held-out figures: each log scored with the parameters chosen on the others "
        f"(boundaries ±{tolerance_s:.2g} s)",
        title_justify="left",
    )
    for column in ("log", "frame acc default", "frame acc calibrated", "boundary F1 default",
                   "boundary F1 calibrated"):  # fmt: skip
        table.add_column(column, justify="left" if column == "log" else "right")
    for log in calibration.logs:
        table.add_row(Path(log.path).name, f"{log.default.frame_accuracy:.3f}",
                      f"{log.calibrated.frame_accuracy:.3f}", f"{log.default.boundary_f1:.2f}",
                      f"{log.calibrated.boundary_f1:.2f}")  # fmt: skip
    n = max(len(calibration.logs), 1)
    means = [sum(getattr(getattr(log, which), key) for log in calibration.logs) / n
             for key in ("frame_accuracy", "boundary_f1") for which in ("default", "calibrated")]  # fmt: skip
    table.add_row("mean", f"{means[0]:.3f}", f"{means[1]:.3f}", f"{means[2]:.2f}", f"{means[3]:.2f}")
    return table


def _changes(calibration) -> str:
    """The fitted values that differ from the defaults, in one line."""
    import dataclasses

    from brec_inspect.segmentation import SegmentationParams
    from brec_inspect.segmentation.calibration import default_weights
    from brec_inspect.segmentation.combine import RECOGNIZER_NAMES

    default = dataclasses.asdict(SegmentationParams())
    fitted = dataclasses.asdict(calibration.params)
    changed = [f"{k}={v:.3g}" if not isinstance(v, bool) else f"{k}={v}"
               for k, v in fitted.items() if v != default[k]]  # fmt: skip
    if dict(calibration.weights) != default_weights():
        weights = calibration.weights.items()
        changed.append("weights " + ", ".join(f"{RECOGNIZER_NAMES[m]} {w:.3g}" for m, w in weights))
    return ", ".join(changed) or "no parameter changed"
