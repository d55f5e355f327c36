"""The benchmarks' switches that read logs without one of the library's alignments, to compare with the
default: `--no-rest-alignment`, `--no-sight-alignment`, `--no-pace-alignment` (bench.accuracy,
bench.devset), and what each switches off (also bench.draws' `unaligned`, `unsighted`, `unpaced`)."""

from __future__ import annotations

import argparse
from collections.abc import Iterable

ALIGNMENTS = {
    "rest": "read every log as scaled, its rest levels not moved onto the library's, to compare",
    "sight": "read every log's in-sight levels as they are, not mapped onto the library's, to compare",
    "pace": "read every log's actions as they are, not at the library's pace, to compare",
}
"""Each alignment (`SkillLibrary.NAME_alignment`: brec_inspect.rest_alignment, sight_alignment,
pace_alignment) and what its `--no-NAME-alignment` switch does."""


def add_alignment_switches(parser: argparse.ArgumentParser) -> None:
    """`--no-NAME-alignment` for every alignment."""
    for name, help_text in ALIGNMENTS.items():
        parser.add_argument(f"--no-{name}-alignment", action="store_true", help=help_text)


def switched_off(args: argparse.Namespace) -> tuple[str, ...]:
    """The alignments whose `--no-NAME-alignment` switch is given."""
    return tuple(name for name in ALIGNMENTS if getattr(args, f"no_{name}_alignment"))


def without_alignments(library, names: Iterable[str]) -> None:
    """The library reads logs without these alignments, as it did before each was added."""
    for name in names:
        setattr(library, f"{name}_alignment", None)
