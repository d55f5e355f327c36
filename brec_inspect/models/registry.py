"""The recognizers a skill library holds: one entry each, the only place their names are listed.

Everything that lists recognizers (the library and its file, the combination, the viewer, the reports, the
benchmarks) reads `ENTRIES`. A new recognizer is one module with a class that follows
`brec_inspect.models.base.Recognizer` plus one entry here. The classes are imported only when a library is
built or loaded, so reading names and titles costs no torch or SciPy import (the CLI lists them in
`--help`).

No entry has a colour: every panel colours activity by skill (brec_inspect.colors), never by recognizer.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from brec_inspect.errors import BrecError

if TYPE_CHECKING:
    import numpy as np

    from brec_inspect.models.base import Recognizer
    from brec_inspect.models.training_params import TrainingParams


@dataclass(frozen=True)
class RecognizerEntry:
    """One recognizer: `name` in the CLI, the segment JSON and the library file; `title` the paper's name;
    the class as module and attribute, imported by `load`."""

    name: str
    title: str
    module: str
    class_name: str

    def load(self) -> type[Recognizer]:
        return getattr(importlib.import_module(self.module), self.class_name)


ENTRIES: tuple[RecognizerEntry, ...] = (
    RecognizerEntry("beta", "β-Comparison", "brec_inspect.models.beta", "BetaComparison"),
    RecognizerEntry("aann", "AANN-Comparison", "brec_inspect.models.aann", "AANNComparison"),
    RecognizerEntry("s", "S-Comparison", "brec_inspect.models.s_comparison", "SComparison"),
)
"""The paper's three recognizers (§III A–C), in the paper's order: the order of every listing."""

NAMES: tuple[str, ...] = tuple(e.name for e in ENTRIES)
"""Every recognizer's name, in order: the keys of every activity mapping."""

TITLES: Mapping[str, str] = {e.name: e.title for e in ENTRIES}
"""name -> the paper's name, for titles and legends."""


def entry(name: str) -> RecognizerEntry:
    """The entry of one recognizer.

    Raises:
        BrecError: no recognizer has that name (the known ones listed).
    """
    for e in ENTRIES:
        if e.name == name:
            return e
    raise BrecError(f"unknown recognizer {name!r}; choose from {', '.join(NAMES)}")


def untrained(params: TrainingParams) -> dict[str, Recognizer]:
    """name -> every recognizer, untrained, with the library's hyper-parameters."""
    return {e.name: e.load().from_params(params) for e in ENTRIES}


def array_shapes(
    skills: Sequence[str], n_sensors: int, n_actions: int, params: TrainingParams
) -> dict[str, tuple[int | None, ...]]:
    """Every array the recognizers keep for these skills and channels, with its shape (None: any)."""
    shapes: dict[str, tuple[int | None, ...]] = {}
    for e in ENTRIES:
        shapes |= e.load().array_shapes(skills, n_sensors, n_actions, params)
    return shapes


def restored(
    skills: Sequence[str],
    action_names: Sequence[str],
    arrays: Mapping[str, np.ndarray],
    params: TrainingParams,
) -> dict[str, Recognizer]:
    """name -> every recognizer back from the arrays of a library file or a merge.

    Raises:
        BrecError: arrays that do not make a consistent recognizer.
    """
    return {e.name: e.load().from_library_state(skills, action_names, arrays, params) for e in ENTRIES}
