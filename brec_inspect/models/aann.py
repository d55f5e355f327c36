"""AANN-Comparison (paper §III-B, eq. 6): how well the skill's auto-associative net reconstructs e_t.

Per skill an auto-associative network maps e_t = (x_t, y_t) onto itself through one hidden layer of 5 nodes
(paper §IV), trained 100 epochs on that skill's demonstrations. Its reconstruction τ_t of a new event is
good where the event looks like the skill's own sensory-motor data and poor elsewhere.

Eq. 6 as printed, f = 1/(1 − ‖τ_t − e_t‖), is not in [0, 1] (it exceeds 1 for any error in (0, 1) and is
negative above 1); the evident intent is an activity of 1 for a perfect reconstruction that falls as the
error grows. We keep that form and fix the sign, with the error measured in units of the skill's own
training error:

    f_β(θ, t) = 1 / (1 + ‖τ_t − e_t‖ / ε_β),   ε_β = ERROR_SCALE_QUANTILE of ‖τ − e‖ on θ_β.

So f = 1 at a perfect reconstruction, f = 1/2 where the error equals ε_β (the skill's own median: half of
its own demonstration scores above 1/2), and f falls like ε_β / error for events unlike the skill.
Measuring the error against each skill's own training error makes the skills comparable: skills differ in
how well a 5-node net fits even their own data (median training error 0.013 for SLALOM, 0.032 for AVOID,
0.054–0.058 for FLW and FRW on the sample demonstrations), so raw errors favour the simplest skills
everywhere; dividing by ε_β asks "is this as good as on the skill's own data?" instead. The norm is
Euclidean over all scaled channels, as in the paper.

Measured (`bench/tune_recognizers.py`, tuning tasks, arg-max accuracy, 3 seeds): the printed form with the
sign fixed and no unit, 1/(1 + ‖τ − e‖), gives 0.52–0.57 and no contrast (true skill 0.92 on average, best
wrong skill 0.93); with ε_β = the 25th / 50th / 75th / 90th percentile of the skill's training errors,
0.649–0.652 / 0.641–0.649 / 0.637–0.643 / 0.635–0.638. The unit is what matters; among the quantiles the
differences are within a point, and the median gives the plainest reading of f = 1/2.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.models.net_weights import NetWeights, predict
from brec_inspect.models.network_recognizer import NetworkRecognizer
from brec_inspect.stream import EventStream

if TYPE_CHECKING:
    from brec_inspect.models.training_params import TrainingParams

ERROR_SCALE_QUANTILE = 0.5
"""Which quantile of a skill's training reconstruction errors is its error unit ε_β (measured: see above)."""


def reconstruction_error(net: NetWeights, events: np.ndarray, device: str = "cpu") -> np.ndarray:
    """‖τ_t − e_t‖ per sample (Euclidean over all channels)."""
    tau = predict(net, events, device)
    return np.sqrt(((tau - events) ** 2).sum(axis=1))


def activity_from_error(error: np.ndarray, error_scale: float) -> np.ndarray:
    """Eq. 6 with the sign fixed and the error in units of the skill's own training error (see module)."""
    return 1.0 / (1.0 + error / error_scale)


class AANNComparison(NetworkRecognizer):
    """AANN-Comparison for every skill of a library: fit(demonstrations) → self, activity(stream) → (T, K)."""

    name = "aann"
    stage_name = "AANNs"

    def net_data(self, stream: EventStream) -> tuple[np.ndarray, np.ndarray]:
        return stream.events, stream.events  # auto-associative: e_t → e_t

    def adopt_networks(
        self, demonstrations: Mapping[str, Sequence[EventStream]], weights: Sequence[NetWeights]
    ) -> None:
        self.skills_ = tuple(demonstrations)
        self.networks_ = list(weights)
        scales = []
        for net, streams in zip(self.networks_, demonstrations.values(), strict=True):
            err = reconstruction_error(net, np.vstack([s.events for s in streams]), self.device)
            # A floor keeps a perfectly reconstructed (e.g. constant) demonstration from dividing by zero.
            scales.append(max(float(np.quantile(err, ERROR_SCALE_QUANTILE)), 1e-6))
        self.error_scale_ = np.asarray(scales)

    def reconstruction_errors(self, stream: EventStream, device: str | None = None) -> np.ndarray:
        """‖τ_t − e_t‖ per sample and skill (T, K), for a scaled stream."""
        events = np.asarray(stream.events, dtype=np.float64)
        if not self.networks_:
            return np.zeros((len(events), 0))
        return np.column_stack(
            [reconstruction_error(n, events, device or self.device) for n in self.networks_]
        )

    def activity(self, stream: EventStream, device: str | None = None) -> np.ndarray:
        """f_β per skill (T, K) in (0, 1], for a scaled stream."""
        return activity_from_error(self.reconstruction_errors(stream, device), self.error_scale_[None, :])

    def state_arrays(self) -> dict[str, np.ndarray]:
        arrays: dict[str, np.ndarray] = {"aann/error_scale": self.error_scale_}
        for skill, net in zip(self.skills_, self.networks_, strict=True):
            arrays.update(net.arrays(f"aann/{skill}"))
        return arrays

    def manifest_entry(self) -> dict:
        return {**self.hyper_parameters(), "error_scale_quantile": ERROR_SCALE_QUANTILE}

    @classmethod
    def array_shapes(
        cls, skills: Sequence[str], n_sensors: int, n_actions: int, params: TrainingParams
    ) -> dict[str, tuple[int | None, ...]]:
        h, d = params.hidden, n_sensors + n_actions
        shapes: dict[str, tuple[int | None, ...]] = {"aann/error_scale": (len(skills),)}
        for s in skills:
            shapes |= {f"aann/{s}/w1": (d, h), f"aann/{s}/b1": (h,), f"aann/{s}/w2": (h, d),
                       f"aann/{s}/b2": (d,)}  # fmt: skip
        return shapes

    @classmethod
    def from_library_state(
        cls, skills: Sequence[str], action_names: Sequence[str], arrays: Mapping[str, np.ndarray],
        params: TrainingParams,
    ) -> AANNComparison:  # fmt: skip
        return cls.from_state(skills, arrays, **cls._restore_hyper(params))

    @classmethod
    def from_state(
        cls, skills: Sequence[str], arrays: Mapping[str, np.ndarray], **hyper: int | float | str
    ) -> AANNComparison:
        model = cls(**hyper)  # type: ignore[arg-type]
        model.skills_ = tuple(skills)
        model.networks_ = [NetWeights.from_arrays(dict(arrays), f"aann/{s}") for s in skills]
        model.error_scale_ = np.asarray(arrays["aann/error_scale"], dtype=np.float64)
        if model.error_scale_.shape != (len(skills),):
            raise BrecError(
                f"aann/error_scale has shape {model.error_scale_.shape}, expected ({len(skills)},)"
            )
        return model
