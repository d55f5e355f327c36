"""`brec-inspect train -o skills.brec NAME=LOG ...`: learn a skill library from demonstrations of skills."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.console import Console

from brec_inspect.cli import options as opt
from brec_inspect.errors import BrecError
from brec_inspect.importers.base import ImportOptions
from brec_inspect.models import defaults
from brec_inspect.stream import DEFAULT_RATE_HZ

EXAMPLES = """
[bold]Examples[/bold]

  brec-inspect train -o skills.brec FLW=flw.csv FRW=frw.csv AVOID=avoid.csv

  brec-inspect train -o skills.brec FLW=flw1.csv FLW=flw2.csv CORRIDOR=corr.bag --epochs 150

  brec-inspect segment demo.csv --skills skills.brec

  brec-inspect train -o mine.brec --from-labels run1.csv run2.csv     one skill per label name

  brec-inspect train -o more.brec --from-labels run1.csv --base skills.brec
"""

_MODEL = "Recognizers"


def register(app: typer.Typer) -> None:
    summary = "Train a skill library (β-, AANN- and S-Comparison) from demonstrations of each skill."
    app.command("train", help=summary + "\n" + EXAMPLES, short_help=summary)(train)


def parse_side_sensors(value: str | None) -> tuple[str, ...] | None:
    """--side-sensors: None (learned from the demonstrations), "none" (no side sensors) or NAME,NAME."""
    if value is None:
        return None
    if value.strip().lower() == "none":
        return ()
    names = tuple(n.strip() for n in value.split(",") if n.strip())
    if not names:
        raise BrecError("--side-sensors takes sensor names separated by commas (e.g. ir0,ir5), or none")
    return names


def parse_demonstrations(pairs: list[str]) -> list[tuple[str, Path]]:
    """NAME=PATH arguments, in order; the same NAME may appear several times (several demonstrations)."""
    demos = []
    for pair in pairs:
        name, sep, path = pair.partition("=")
        name, path = name.strip(), path.strip()
        if not sep or not name or not path:
            raise BrecError(f"a demonstration is given as SKILL=LOG (e.g. FLW=flw.csv), got {pair!r}")
        demos.append((name, Path(path)))
    return demos


@opt.with_log_options
def train(
    demonstrations: Annotated[
        list[str],
        typer.Argument(
            help="SKILL=LOG pairs; repeat a SKILL for several demonstrations of it. "
            "With --from-labels: labeled LOGs."
        ),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="The skill library file to write (.brec).")],
    hidden: Annotated[
        int,
        typer.Option("--hidden", help="Hidden nodes of the β controllers and AANNs.", rich_help_panel=_MODEL),
    ] = defaults.HIDDEN,
    epochs: Annotated[
        int, typer.Option("--epochs", help="Training epochs of the networks.", rich_help_panel=_MODEL)
    ] = defaults.EPOCHS,
    creation_threshold: Annotated[
        float,
        typer.Option(
            "--creation-threshold",
            help="S-Comparison's creation threshold H (measured default).",
            rich_help_panel=_MODEL,
        ),
    ] = defaults.CREATION_THRESHOLD,
    error_tolerance: Annotated[
        float,
        typer.Option(
            "--error-tolerance",
            help="S-Comparison's error tolerance σ (measured default).",
            rich_help_panel=_MODEL,
        ),
    ] = defaults.ERROR_TOLERANCE,
    seed: Annotated[
        int, typer.Option("--seed", help="Seed of all random initialisation.", rich_help_panel=_MODEL)
    ] = 0,
    device: Annotated[
        str,
        typer.Option(
            "--device", help="Where the networks train: cpu, cuda, cuda:1, mps.", rich_help_panel=_MODEL
        ),
    ] = "cpu",
    beta_distance: Annotated[
        str,
        typer.Option(
            "--beta-distance",
            help="How β-Comparison compares actions: 'actions' (mean absolute difference, any robot) or "
            "'turning' (the paper's eq. 8: turning rate, where the actions are named left/right wheels).",
            rich_help_panel=_MODEL,
        ),
    ] = defaults.BETA_DISTANCE,
    side_sensors: Annotated[
        str | None,
        typer.Option(
            "--side-sensors",
            help="Sensors that look sideways, comma-separated: on frames with nothing in sight they may "
            "read a faint wall beside the robot. Default: learned from the demonstrations (the sensors "
            "some skill keeps in sight for a long unbroken stretch); 'none' for none.",
            rich_help_panel=_MODEL,
        ),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bars.")] = False,
    from_labels: Annotated[
        bool,
        typer.Option(
            "--from-labels",
            help="The arguments are logs labeled with `brec-inspect label`: learn one skill per label name "
            "from the labeled spans of all of them.",
        ),
    ] = False,
    base: Annotated[
        Path | None,
        typer.Option("--base", help="Add the new skills to this library (its own skills stay as they are)."),
    ] = None,
    *,
    import_options: ImportOptions,
) -> None:
    # Imported here: torch is only paid for by the commands that need it.
    from brec_inspect.importers import load_log
    from brec_inspect.models.library import SkillLibrary, TrainingParams

    options = import_options
    sides = parse_side_sensors(side_sensors)
    if base is not None and sides is not None:
        raise BrecError("--side-sensors cannot be given with --base: new skills take the base library's")
    console = Console(stderr=True, highlight=False)
    demos: dict[str, list] = {}
    if from_labels:
        from brec_inspect.labels.training import demos_from_labels

        demos = demos_from_labels([opt.existing_path(Path(log)) for log in demonstrations], options)
    else:
        for skill, path in parse_demonstrations(demonstrations):
            demos.setdefault(skill, []).append(load_log(opt.existing_path(path), options))
    params = TrainingParams(
        hidden=hidden,
        epochs=epochs,
        rate_hz=options.rate_hz or own_rate([s for streams in demos.values() for s in streams]),
        seed=seed,
        device=device,
        creation_threshold=creation_threshold,
        error_tolerance=error_tolerance,
        beta_distance=beta_distance,
    )
    from brec_inspect.cli.progress import training_bars
    from brec_inspect.training import train_skill_library

    with training_bars(not quiet) as progress:
        if base is not None:
            from brec_inspect.labels.training import extend_library

            library = extend_library(SkillLibrary.load(opt.existing_path(base)), demos, progress=progress)
        else:
            library = train_skill_library(demos, params, progress=progress, side_sensors=sides)
            if from_labels:  # the segmentation of a robot whose skills are short scales with them
                from brec_inspect.labels.training import with_demonstrated_segmentation

                library = with_demonstrated_segmentation(library, demos)
    library.save(output)
    counts = ", ".join(f"{skill} ({len(streams)})" for skill, streams in demos.items())
    console.print(f"wrote {output}: {len(demos)} skills: {counts}; {library.params.rate_hz:g} Hz")
    if library.calibration is not None and base is None:
        console.print(f"segmentation: {library.calibration.describe()}")


def own_rate(streams: list) -> float:
    """The demonstrations' own sampling rate (their median, to two significant digits, so a 10 Hz log
    whose steps jitter by a few ms trains at 10 Hz): a 100 Hz arm is not resampled to a mobile robot's
    10 Hz unless --rate says so. The paper's 10 Hz where no demonstration has a clock of its own."""
    import math

    rates = [s.rate_hz for s in streams if s.rate_hz > 0]
    if not rates:
        return DEFAULT_RATE_HZ
    rate = float(np.median(rates))
    return round(rate, 1 - math.floor(math.log10(rate)))
