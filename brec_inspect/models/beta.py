"""β-Comparison (paper §III-A, eq. 5 and 8): does the skill's controller do what the demonstrator did?

Per skill a controller β: x → y, a network with one hidden layer of 5 nodes (paper §IV) trained on that
skill's demonstrations (sensors in, actions out, all scaled to [0, 1]). The activity is

    f_β(θ, t) = 1 − d(β(x_t), y_t)                                         (eq. 5)

clipped to [0, 1]. For a two-wheeled robot d is the absolute difference in turning rate (eq. 8):
d = |w_t − v_t| with w_t = right − left of β(x_t) and v_t = right − left of y_t, on the scaled wheel
speeds (so d ∈ [0, 2] and f hits 0 once the turning rates differ by one scaled unit). Swapping the two
wheels leaves d unchanged, so only the pair has to be found, not which is which.

Robots whose actions are not a left/right wheel pair (e.g. a Twist, an arm) have no turning rate; there
d falls back to the mean absolute difference over all scaled action channels, d = mean_j |β(x_t)_j − y_t,j|,
which is also in [0, 1] and 0 only for identical actions.

Which of the two applies is the library's `beta_distance`: "turning" is the paper's eq. 8 wherever the
action channels are named as a wheel pair; "actions", the default, is the mean absolute difference for
every robot. Eq. 8 hangs on channel names, so the same log as a CSV (columns left, right) and as a bag (an
unnamed two-element array) would be scored differently, and on our own random domains it measured lower
(`defaults.BETA_DISTANCE`). Libraries written before the choice keep eq. 8.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from brec_inspect.models.net_weights import NetWeights, predict
from brec_inspect.models.network_recognizer import NetworkRecognizer
from brec_inspect.stream import EventStream

if TYPE_CHECKING:
    from brec_inspect.models.training_params import TrainingParams

_LEFT = re.compile(r"left|(^|[^a-z])l($|[^a-z])|^l(?=wheel|motor|_)", re.IGNORECASE)
_RIGHT = re.compile(r"right|(^|[^a-z])r($|[^a-z])|^r(?=wheel|motor|_)", re.IGNORECASE)


def wheel_pair(action_names: Sequence[str]) -> tuple[int, int] | None:
    """(left, right) column indices when the actions are exactly a left and a right wheel, else None.

    Recognizes 'left'/'right', 'wheel_left', 'motor_l'/'motor_r', 'l_speed', ... by name.
    """
    if len(action_names) != 2:
        return None
    left = [i for i, n in enumerate(action_names) if _LEFT.search(n) and not _RIGHT.search(n)]
    right = [i for i, n in enumerate(action_names) if _RIGHT.search(n) and not _LEFT.search(n)]
    if len(left) == 1 and len(right) == 1 and left != right:
        return left[0], right[0]
    return None


def action_distance(predicted: np.ndarray, observed: np.ndarray, pair: tuple[int, int] | None) -> np.ndarray:
    """d(β(x_t), y_t) per sample: |turning-rate difference| for a wheel pair (eq. 8), else the mean
    absolute difference of the action vectors."""
    if pair is not None:
        left, right = pair
        w = predicted[:, right] - predicted[:, left]
        v = observed[:, right] - observed[:, left]
        return np.abs(w - v)
    return np.abs(predicted - observed).mean(axis=1)


class BetaComparison(NetworkRecognizer):
    """β-Comparison for every skill of a library: fit(demonstrations) → self, activity(stream) → (T, K)."""

    name = "beta"
    stage_name = "β controllers"

    def __init__(self, *args: Any, distance: str = "actions", **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.distance = distance
        """"actions" or "turning" (eq. 8): see the module docstring."""

    @classmethod
    def from_params(cls, params: TrainingParams) -> BetaComparison:
        return cls(
            hidden=params.hidden, epochs=params.epochs, seed=params.seed, device=params.device,
            distance=params.beta_distance,
        )  # fmt: skip

    def net_data(self, stream: EventStream) -> tuple[np.ndarray, np.ndarray]:
        return stream.x, stream.y  # the controller β: x → y

    def adopt_networks(
        self, demonstrations: Mapping[str, Sequence[EventStream]], weights: Sequence[NetWeights]
    ) -> None:
        self.skills_ = tuple(demonstrations)
        self.controllers_ = list(weights)
        first = next(iter(demonstrations.values()))[0]
        self.action_names_ = first.action_names
        self.wheels_ = self._wheels(first.action_names)

    def _wheels(self, action_names: Sequence[str]) -> tuple[int, int] | None:
        """The wheel pair eq. 8 compares, or None: the mean absolute difference of all actions."""
        return wheel_pair(action_names) if self.distance == "turning" else None

    def controller(self, skill: str, x: np.ndarray, device: str | None = None) -> np.ndarray:
        """β(x) of one skill: the scaled actions its controller proposes for scaled sensors x (T, n_x)."""
        return predict(self.controllers_[self.skills_.index(skill)], x, device or self.device)

    def activity(self, stream: EventStream, device: str | None = None) -> np.ndarray:
        """f = clip(1 − d(β(x_t), y_t), 0, 1) per skill, shape (T, K), for a scaled stream."""
        columns = []
        for net in self.controllers_:
            proposed = predict(net, stream.x, device or self.device)
            columns.append(1.0 - action_distance(proposed, stream.y, self.wheels_))
        if not columns:
            return np.zeros((stream.n_samples, 0))
        return np.clip(np.column_stack(columns), 0.0, 1.0)

    def state_arrays(self) -> dict[str, np.ndarray]:
        arrays: dict[str, np.ndarray] = {}
        for skill, net in zip(self.skills_, self.controllers_, strict=True):
            arrays.update(net.arrays(f"beta/{skill}"))
        return arrays

    def manifest_entry(self) -> dict:
        wheels = None if self.wheels_ is None else [self.action_names_[i] for i in self.wheels_]
        return {**self.hyper_parameters(), "distance": self.distance, "turning_rate_wheels": wheels}

    @classmethod
    def array_shapes(
        cls, skills: Sequence[str], n_sensors: int, n_actions: int, params: TrainingParams
    ) -> dict[str, tuple[int | None, ...]]:
        h, n_x, n_y = params.hidden, n_sensors, n_actions
        shapes: dict[str, tuple[int | None, ...]] = {}
        for s in skills:
            shapes |= {f"beta/{s}/w1": (n_x, h), f"beta/{s}/b1": (h,), f"beta/{s}/w2": (h, n_y),
                       f"beta/{s}/b2": (n_y,)}  # fmt: skip
        return shapes

    @classmethod
    def from_library_state(
        cls, skills: Sequence[str], action_names: Sequence[str], arrays: Mapping[str, np.ndarray],
        params: TrainingParams,
    ) -> BetaComparison:  # fmt: skip
        hyper = {**cls._restore_hyper(params), "distance": params.beta_distance}
        return cls.from_state(skills, action_names, arrays, **hyper)

    @classmethod
    def from_state(
        cls, skills: Sequence[str], action_names: Sequence[str], arrays: Mapping[str, np.ndarray],
        **hyper: int | float | str,
    ) -> BetaComparison:  # fmt: skip
        model = cls(**hyper)  # type: ignore[arg-type]
        model.skills_ = tuple(skills)
        model.controllers_ = [NetWeights.from_arrays(dict(arrays), f"beta/{s}") for s in skills]
        model.action_names_ = tuple(action_names)
        model.wheels_ = model._wheels(action_names)
        return model
