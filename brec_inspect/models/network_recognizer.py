"""What β- and AANN-Comparison share: one small network per skill, trained with brec_inspect.models.nets.

A recognizer of this kind says which nets it needs (`network_tasks`) and what to do once they are trained
(`adopt_networks`); `fit` does both. A skill library trains the nets of both recognizers in one batched
run (`fit_jointly`), which costs about as much as training one of them.
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.models import defaults
from brec_inspect.models.base import ProgressFn, TrainingProgress, stage
from brec_inspect.models.net_weights import BATCH_SIZE, LEARNING_RATE, NetTask, NetWeights
from brec_inspect.stream import EventStream

if TYPE_CHECKING:
    from brec_inspect.models.training_params import TrainingParams


def net_seed(seed: int, method: str, skill: str) -> int:
    """A seed per (library seed, recognizer, skill), so each net's training is independent of the others
    and of the order of the skills."""
    words = [int(seed) & 0xFFFFFFFF, zlib.crc32(method.encode()), zlib.crc32(skill.encode())]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


class NetworkRecognizer:
    """Base for recognizers built on one network per skill (β controllers, AANNs)."""

    name: ClassVar[str] = ""
    training_group: ClassVar[str] = "networks"
    stage_name: ClassVar[str] = ""
    """What the training progress calls this recognizer's nets ("β controllers")."""

    def __init__(
        self, hidden: int = defaults.HIDDEN, epochs: int = defaults.EPOCHS, seed: int = 0,
        device: str = "cpu", batch_size: int = BATCH_SIZE, learning_rate: float = LEARNING_RATE,
    ) -> None:  # fmt: skip
        self.hidden = hidden
        self.epochs = epochs
        self.seed = seed
        self.device = device
        self.batch_size = batch_size
        self.learning_rate = learning_rate

    @classmethod
    def from_params(cls, params: TrainingParams) -> NetworkRecognizer:
        return cls(hidden=params.hidden, epochs=params.epochs, seed=params.seed, device=params.device)

    @classmethod
    def fit_group(
        cls,
        recognizers: Sequence[NetworkRecognizer],
        demonstrations: Mapping[str, Sequence[EventStream]],
        progress: TrainingProgress | None = None,
    ) -> None:
        """All their nets in one batched run (`fit_jointly`), as one progress stage counted in epochs."""
        description = " and ".join(type(r).stage_name for r in recognizers) + " (epochs)"
        fit_jointly(recognizers, demonstrations, stage(progress, description))

    @staticmethod
    def _restore_hyper(params: TrainingParams) -> dict[str, int | float | str]:
        """The constructor arguments of a recognizer read back from a library file (it runs on CPU)."""
        return {"hidden": params.hidden, "epochs": params.epochs, "seed": params.seed, "device": "cpu"}

    # What a subclass defines -------------------------------------------------------------------------
    def net_data(self, stream: EventStream) -> tuple[np.ndarray, np.ndarray]:
        """What a skill's net learns from one demonstration: (inputs, targets), a row per sample."""
        raise NotImplementedError

    def adopt_networks(
        self, demonstrations: Mapping[str, Sequence[EventStream]], weights: Sequence[NetWeights]
    ) -> None:
        """Keep the trained nets (one per skill, in skill order) and whatever is derived from them."""
        raise NotImplementedError

    # The shared protocol -----------------------------------------------------------------------------
    def network_tasks(self, demonstrations: Mapping[str, Sequence[EventStream]]) -> list[NetTask]:
        """One net per skill, trained on all its demonstrations' `net_data` together."""
        tasks = []
        for skill, streams in demonstrations.items():
            if not streams:
                raise BrecError(f"skill {skill!r} has no demonstrations")
            inputs, targets = zip(*(self.net_data(s) for s in streams), strict=True)
            tasks.append(NetTask(np.vstack(inputs), np.vstack(targets), self._seed_for(skill)))
        return tasks

    def fit(
        self, demonstrations: Mapping[str, Sequence[EventStream]], progress: ProgressFn | None = None
    ) -> NetworkRecognizer:
        fit_jointly([self], demonstrations, progress)
        return self

    def hyper_parameters(self) -> dict[str, float | int]:
        return {
            "hidden": self.hidden,
            "epochs": self.epochs,
            "seed": self.seed,
            "batch_size": self.batch_size,
            "learning_rate": self.learning_rate,
        }

    def _seed_for(self, skill: str) -> int:
        return net_seed(self.seed, self.name, skill)


def fit_jointly(
    recognizers: Sequence[NetworkRecognizer],
    demonstrations: Mapping[str, Sequence[EventStream]],
    progress: ProgressFn | None = None,
) -> None:
    """Train the nets of several recognizers in one batched run (they must agree on the training settings)."""
    if not recognizers:
        return
    first = recognizers[0]
    settings = (first.hidden, first.epochs, first.device, first.batch_size, first.learning_rate)
    for r in recognizers[1:]:
        if (r.hidden, r.epochs, r.device, r.batch_size, r.learning_rate) != settings:
            raise ValueError(
                "recognizers trained jointly must share hidden, epochs, device and batch settings"
            )
    from brec_inspect.models.nets import train_networks  # torch: only training needs it

    per_recognizer = [r.network_tasks(demonstrations) for r in recognizers]
    tasks = [t for group in per_recognizer for t in group]
    weights = train_networks(
        tasks, first.hidden, first.epochs, first.device, first.batch_size, first.learning_rate, progress
    )
    start = 0
    for r, group in zip(recognizers, per_recognizer, strict=True):
        r.adopt_networks(demonstrations, weights[start : start + len(group)])
        start += len(group)
