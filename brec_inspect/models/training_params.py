"""The hyper-parameters a skill library is trained with, and how they are read back from its manifest."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.models import defaults
from brec_inspect.stream import DEFAULT_RATE_HZ


@dataclass(frozen=True)
class TrainingParams:
    """The hyper-parameters of a library (the `train` command's options).

    hidden / epochs: the β controllers' and AANNs' hidden nodes and training epochs (paper §IV: 5, 100).
    creation_threshold (H) / error_tolerance (σ): S-Comparison's Algorithm 1.
    rate_hz: the library clock; demonstrations and every scored log are resampled to it.
    seed: all random initialisation and shuffling. device: where the networks train ("cpu", "cuda").
    beta_distance: how β-Comparison compares actions ("actions" or the paper's eq. 8, "turning"; see
    `defaults.BETA_DISTANCE`).

    Raises:
        BrecError: a value out of range, naming the parameter.
    """

    hidden: int = defaults.HIDDEN
    epochs: int = defaults.EPOCHS
    creation_threshold: float = defaults.CREATION_THRESHOLD
    error_tolerance: float = defaults.ERROR_TOLERANCE
    rate_hz: float = DEFAULT_RATE_HZ
    seed: int = 0
    device: str = "cpu"
    beta_distance: str = defaults.BETA_DISTANCE

    def __post_init__(self) -> None:
        if self.beta_distance not in defaults.BETA_DISTANCES:
            choices = ", ".join(defaults.BETA_DISTANCES)
            raise BrecError(f"beta_distance must be one of {choices}, got {self.beta_distance!r}")
        if not (isinstance(self.hidden, int) and self.hidden >= 1):
            raise BrecError(f"hidden must be a whole number >= 1, got {self.hidden!r}")
        if not (isinstance(self.epochs, int) and self.epochs >= 1):
            raise BrecError(f"epochs must be a whole number >= 1, got {self.epochs!r}")
        if not self.error_tolerance > 0:
            raise BrecError(f"error_tolerance (σ) must be positive, got {self.error_tolerance}")
        if not np.isfinite(self.creation_threshold):
            raise BrecError(f"creation_threshold (H) must be a finite number, got {self.creation_threshold}")
        if not self.rate_hz > 0:
            raise BrecError(f"rate_hz must be positive, got {self.rate_hz}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping, where: str) -> TrainingParams:
        """The parameters as a manifest lists them, every one present and of its type.

        Raises:
            LibraryError: an unknown, missing or mistyped parameter, or a value out of range.
        """
        fields = {f.name: f.type for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - set(fields))
        if unknown:
            raise LibraryError(f"{where}: bad manifest: unknown training parameters {unknown}")
        kinds = {"hidden": int, "epochs": int, "seed": int, "device": str, "beta_distance": str}
        values = {}
        for name in fields:
            if name == "beta_distance" and name not in data:
                values[name] = "turning"  # files written before the choice: eq. 8 where wheels are named
                continue
            if name not in data:
                raise LibraryError(f"{where}: bad manifest: training parameter {name!r} is missing")
            v = data[name]
            want = kinds.get(name, float)
            ok = isinstance(v, str) if want is str else isinstance(v, int | float) and not isinstance(v, bool)
            if want is int and not isinstance(v, int):
                ok = False
            if not ok:
                raise LibraryError(f"{where}: bad manifest: training parameter {name!r} is {v!r}")
            values[name] = v
        try:
            return cls(**values)
        except BrecError as err:
            raise LibraryError(f"{where}: bad manifest: {err}") from err
