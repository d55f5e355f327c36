"""The protocol the three recognizers share, so that a fourth one is one new module.

Each recognizer holds one model per skill and works on whole libraries at once (its networks or pattern
trees for all skills are trained and evaluated together, which is where the speed comes from):

    recognizer.fit({skill: [scaled demonstration, ...]}) -> recognizer
    recognizer.activity(scaled_stream, device=None) -> ndarray (T, n_skills), α_t ∈ [0, 1], skill order

Column j of `activity` is the paper's f_β(θ, t) (eq. 3) for the j-th skill. Streams given to a recognizer
are already on the library clock and scaled to [0, 1] by the library's ChannelScaler (paper §IV: "all
values were rescaled to a number between 0 and 1"); `SkillLibrary` does that, and stores what was learned
through `state_arrays()` / `from_library_state(...)` (plain arrays, no pickle).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, ClassVar, Protocol

import numpy as np

from brec_inspect.stream import EventStream

if TYPE_CHECKING:
    from brec_inspect.models.training_params import TrainingParams

ProgressFn = Callable[[int, int], None]
"""Called as progress(done, total) while a recognizer trains (epochs, or skills)."""

TrainingProgress = Callable[[str, int, int], None]
"""Called as progress(stage, done, total) while a library trains; the stage says what is counted (e.g.
"S-Comparison pattern libraries (skills)"). The library draws nothing: a caller may draw bars."""


def stage(progress: TrainingProgress | None, description: str) -> ProgressFn | None:
    """The recognizer-level progress of one training stage, reported to `progress` under `description`
    (None, or False as callers of the former on/off switch pass: nothing is reported)."""
    if not progress:
        return None
    return lambda done, total: progress(description, done, total)


class Recognizer(Protocol):
    """What the library, its file, the CLI and the views rely on; nothing else of a recognizer is public
    to them. A class that has these, plus an entry in `brec_inspect.models.registry`, is a recognizer."""

    name: ClassVar[str]
    """The method name used on the command line and in the segment JSON: "beta", "aann", "s"."""

    training_group: ClassVar[str]
    """Recognizers with the same group are trained together by `fit_group` (the β controllers and the
    AANNs share one batched network run)."""

    skills_: tuple[str, ...]
    """The skills learned by `fit`, in column order."""

    @classmethod
    def from_params(cls, params: TrainingParams) -> Recognizer:
        """An untrained recognizer with the library's hyper-parameters."""
        ...

    @classmethod
    def fit_group(
        cls,
        recognizers: Sequence[Recognizer],
        demonstrations: Mapping[str, Sequence[EventStream]],
        progress: TrainingProgress | None = None,
    ) -> None:
        """Fit every recognizer of one `training_group` on the scaled demonstrations, reporting stages."""
        ...

    def fit(
        self, demonstrations: Mapping[str, Sequence[EventStream]], progress: ProgressFn | None = None
    ) -> Recognizer:
        """Learn one model per skill from its scaled demonstrations θ_β."""
        ...

    def activity(self, stream: EventStream, device: str | None = None) -> np.ndarray:
        """α_t for every sample and skill of a scaled stream, shape (T, n_skills), values in [0, 1];
        `device` says where networks run (None: where they were trained; ignored without networks)."""
        ...

    def state_arrays(self) -> dict[str, np.ndarray]:
        """What was learned, as named numeric arrays (saved in the library file). Each name starts with
        the recognizer's; one that names no skill holds one row per skill (a merge of two libraries
        concatenates it)."""
        ...

    @classmethod
    def array_shapes(
        cls, skills: Sequence[str], n_sensors: int, n_actions: int, params: TrainingParams
    ) -> dict[str, tuple[int | None, ...]]:
        """The arrays `state_arrays` gives for these skills and channels, with their shapes (None: any
        length), so a library file is checked before anything is built from it."""
        ...

    @classmethod
    def from_library_state(
        cls,
        skills: Sequence[str],
        action_names: Sequence[str],
        arrays: Mapping[str, np.ndarray],
        params: TrainingParams,
    ) -> Recognizer:
        """The trained recognizer back from `state_arrays` (checked shapes; CPU).

        Raises:
            BrecError: the arrays are inconsistent.
        """
        ...

    def manifest_entry(self) -> dict:
        """What the library file's manifest says about this recognizer (hyper-parameters, sizes)."""
        ...


def events_of(stream: EventStream) -> np.ndarray:
    """e_t = (x_t, y_t) as float64 (T, d) (paper, eq. 1)."""
    return np.ascontiguousarray(stream.events, dtype=np.float64)


def demonstration_events(streams: Sequence[EventStream]) -> list[np.ndarray]:
    """The events of every demonstration of one skill, each kept whole (patterns must not span two)."""
    return [events_of(s) for s in streams]
