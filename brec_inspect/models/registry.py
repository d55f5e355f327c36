"""The recognizers a skill library holds: one entry each, the only place their names are listed.

Everything that lists recognizers (the library and its file, the combination, the viewer, the reports, the
benchmarks) reads `ENTRIES`. A new recognizer is one module with a class that follows
`brec_inspect.models.base.Recognizer` plus one entry here. The classes are imported only when a library is
built or loaded, so reading names and titles costs no torch or SciPy import (the CLI lists them in
`--help`).

A library holds every required recognizer; an `optional` one may be absent: from a file written before it
existed, and from a merge of two libraries where it is not `mergeable` (one model over all skills cannot
be joined from two; see `SkillLibrary.merged`). `SkillLibrary.methods` names what a library holds.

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
    optional: bool = False
    """A library may go without it (its arrays absent from the file)."""
    mergeable: bool = True
    """Its state is one model per skill, so `SkillLibrary.merged` joins two libraries' arrays; False: a
    merged library goes without it (the entry must then be optional)."""
    weight: float = 1.0
    """How much it counts in the default combination of the segmentation
    (brec_inspect.segmentation.combine.COMBINATION_WEIGHTS); the other readings count every one once."""

    def __post_init__(self) -> None:
        if not (self.mergeable or self.optional):
            raise BrecError(f"recognizer {self.name!r}: one that cannot be merged must be optional")

    def load(self) -> type[Recognizer]:
        return getattr(importlib.import_module(self.module), self.class_name)


ENTRIES: tuple[RecognizerEntry, ...] = (
    RecognizerEntry("beta", "β-Comparison", "brec_inspect.models.beta", "BetaComparison"),
    RecognizerEntry("aann", "AANN-Comparison", "brec_inspect.models.aann", "AANNComparison"),
    RecognizerEntry("s", "S-Comparison", "brec_inspect.models.s_comparison", "SComparison"),
    RecognizerEntry(
        "context", "Context-Comparison", "brec_inspect.models.context", "ContextComparison",
        optional=True, mergeable=False, weight=2.0,
    ),
)  # fmt: skip
"""The paper's three recognizers (§III A–C), in the paper's order, then Context-Comparison (not in the
paper: temporal context, brec_inspect.models.context): the order of every listing. Context-Comparison
counts twice in the segmentation's combination: on 16 spaced random draws +0.021 ± 0.008 frame accuracy in
IR counts, +0.013 ± 0.010 in ROS units against once; four times lost boundary F1 (docs/experiments.md,
"Context-Comparison counts twice")."""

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


def held(arrays: Mapping[str, np.ndarray]) -> tuple[str, ...]:
    """The recognizers whose state `arrays` (of a library file or a merge) holds, in order: every required
    one, and an optional one where some array is named after it (see `Recognizer.state_arrays`)."""
    return tuple(e.name for e in ENTRIES if not e.optional or any(k.startswith(f"{e.name}/") for k in arrays))


def mergeable(names: Sequence[str]) -> tuple[str, ...]:
    """Of the recognizers `names`, those that a merge of two libraries keeps, in order."""
    return tuple(e.name for e in ENTRIES if e.name in names and e.mergeable)


def untrained(params: TrainingParams, names: Sequence[str] = NAMES) -> dict[str, Recognizer]:
    """name -> the recognizers `names` (default: every one), untrained, with the library's
    hyper-parameters."""
    return {e.name: e.load().from_params(params) for e in ENTRIES if e.name in names}


def array_shapes(
    skills: Sequence[str],
    n_sensors: int,
    n_actions: int,
    params: TrainingParams,
    names: Sequence[str] = NAMES,
) -> dict[str, tuple[int | None, ...]]:
    """Every array the recognizers `names` (default: every one) keep for these skills and channels, with
    its shape (None: any)."""
    shapes: dict[str, tuple[int | None, ...]] = {}
    for e in ENTRIES:
        if e.name in names:
            shapes |= e.load().array_shapes(skills, n_sensors, n_actions, params)
    return shapes


def later_arrays(names: Sequence[str] = NAMES, skills: Sequence[str] = ()) -> frozenset[str]:
    """Arrays of the recognizers `names` that files written before them lack (a recognizer's
    `later_arrays`, where "{skill}" stands for each of `skills`): such a file loads, and the recognizer
    goes without what they hold."""
    names_of: set[str] = set()
    for e in ENTRIES:
        if e.name in names:
            for a in getattr(e.load(), "later_arrays", ()):
                names_of |= {a.format(skill=skill) for skill in skills} if "{skill}" in a else {a}
    return frozenset(names_of)


def restored(
    skills: Sequence[str],
    action_names: Sequence[str],
    arrays: Mapping[str, np.ndarray],
    params: TrainingParams,
    names: Sequence[str] | None = None,
) -> dict[str, Recognizer]:
    """name -> the recognizers `names` (default: those the arrays hold, `held`) back from the arrays of a
    library file or a merge.

    Raises:
        BrecError: arrays that do not make a consistent recognizer.
    """
    names = held(arrays) if names is None else names
    return {
        e.name: e.load().from_library_state(skills, action_names, arrays, params)
        for e in ENTRIES
        if e.name in names
    }
