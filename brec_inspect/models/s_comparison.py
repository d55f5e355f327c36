"""S-Comparison (paper §III-C, Algorithm 1, eq. 7): how well the recent past matches a skill's patterns.

Training (Algorithm 1) builds a pattern library λ per skill from its demonstrations θ_β. Starting from the
front of θ, every pattern ρ ∈ λ is compared with the first |ρ| events of what is left of θ,

    δ(ρ, θ) = Σ_{k=1}^{|ρ|} Σ_{dims} (1 − |ρ(k) − θ(k)| / σ),

and the best pattern ρ_max with δ > H (the creation threshold) is extended by the next event of θ:
ρ_new = ρ_max ‖ θ(|ρ_max| + 1); without such a pattern ρ_new = θ(1) starts a new one. ρ_new is added to λ
and its |ρ_new| events are removed from θ, until θ is used up. The error tolerance σ is how far apart two
values may be and still count as alike (each dimension adds 1 − |Δ|/σ, positive only for |Δ| < σ).

Because every new pattern is an old one plus one event, λ is a tree: each pattern is stored as its parent
and its last element. At recognition time each pattern is compared with the most recent |ρ| events ending
at t, and then

    δ_ρ(t) = δ_parent(ρ)(t − 1) + Σ_{dims} (1 − |ρ(|ρ|) − e_t| / σ),

so δ of all patterns of one tree level over all t is one distance matrix plus one shifted row gather of
the level above: a few NumPy operations per level instead of re-summing every pattern at every t.
Activity (eq. 7): α_t = (2/π) · arctan(δ_max(t) / d) where δ_max(t) > 0, else 0; d is the number of
dimensions of e_t. A pattern needs |ρ| events of history, so it is not compared before t = |ρ| − 1.

Defaults H = 5 and σ = 0.025 were chosen by measurement; the table and the reasoning are in
brec_inspect.models.defaults (`bench/tune_recognizers.py` reproduces them).

**One σ per sensor, at least the paper's (beyond the paper).** The paper has one σ for every dimension,
which reads the same on every channel only where the channels are equally noisy. Scaled to [0, 1], an IR
count's noise at rest is a few thousandths of its range, a range in metres spreads up to a tenth or more
(a driver turns a few counts of ambient light into centimetres): with σ = 0.025 two readings of the same
empty floor in metres differ by more than σ, no pattern matches, and S reads every skill as absent (its
arg-max on independent_sim's ROS2 logs 0.23, on the same logs in IR counts 0.47). So each sensor's σ_d
is the larger of σ and `NOISE_WIDTH` (3) times that sensor's noise at rest in the demonstrations, the
noise the quiet frames are judged with (brec_inspect.segmentation.quiet.noise_level: a robust standard
deviation round its rest level, in the skill that keeps it quietest). Two readings then count as alike
where they differ by no more than their sensor's noise, in whatever unit it was logged; every term is
1 − |Δ_d| / σ_d, and eq. 7 is unchanged. The actions keep σ: they are commands, and measured that way
the spread of an action whose skills drive at different steady levels would be read as noise. Where no
sensor is that noisy (the default library's IR counts) every σ_d is σ and S is the paper's, bit for bit.

What it costs: a sensor that sees something in every skill (one never at rest) has its spread in its
steadiest skill taken for noise, so S compares it more loosely. The σ_d are stored per skill with its
patterns (`s/<skill>/tolerances`); a library written before them matches with σ everywhere, as it did.
Measured on 16 random-domain draws and checked on independent_sim in docs/experiments.md ("One σ per
sensor for S-Comparison").
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.models import defaults
from brec_inspect.models.base import ProgressFn, TrainingProgress, demonstration_events, events_of, stage
from brec_inspect.segmentation.quiet import NOISE_WIDTH, noise_level, rest_level
from brec_inspect.stream import EventStream

if TYPE_CHECKING:
    from brec_inspect.models.training_params import TrainingParams

DEFAULT_CREATION_THRESHOLD = defaults.CREATION_THRESHOLD
DEFAULT_ERROR_TOLERANCE = defaults.ERROR_TOLERANCE

RECOGNITION_THREADS = max(1, min(4, os.cpu_count() or 1))
"""Skills matched at once (each skill's library is matched on its own; the compiled pass releases the GIL)."""

RECOGNITION_CHUNK = 2048
"""Samples scored at once; bounds memory to (patterns of one level) × chunk floats (measured: 2048 is a
little faster than 512 or 8192, the arrays staying nearer the cache)."""


@dataclass(frozen=True)
class PatternLibrary:
    """λ for one skill, as a tree: pattern i is pattern parent[i] followed by element[i].

    parent[i] = -1 marks a pattern of one element (its parent is the empty pattern); parents always
    come before their children, and depth[i] = |ρ_i|. `tolerance`: σ_d per dimension, or None for the
    recognizer's one σ on every dimension (libraries written before per-sensor tolerances).
    """

    parent: np.ndarray  # (n,) int64
    element: np.ndarray  # (n, d) float64
    tolerance: np.ndarray | None = None  # (d,) float64

    def __post_init__(self) -> None:
        if self.parent.ndim != 1 or self.element.ndim != 2 or len(self.parent) != len(self.element):
            raise BrecError(
                f"a pattern library needs parent (n,) and element (n, d); got {self.parent.shape} "
                f"and {self.element.shape}"
            )
        if len(self.parent) and np.any(self.parent >= np.arange(len(self.parent))):
            raise BrecError("a pattern library lists a pattern before its parent")
        if self.tolerance is not None and self.tolerance.shape != (self.element.shape[1],):
            raise BrecError(
                f"a pattern library over {self.element.shape[1]} dimensions needs as many tolerances, got "
                f"shape {self.tolerance.shape}"
            )
        if self.tolerance is not None and not np.all(self.tolerance > 0):
            raise BrecError("a pattern library's tolerances (σ per dimension) must be positive")

    @property
    def n_patterns(self) -> int:
        return len(self.parent)

    @property
    def depth(self) -> np.ndarray:
        depth = np.zeros(self.n_patterns, dtype=np.int64)
        for i, p in enumerate(self.parent):
            depth[i] = 1 if p < 0 else depth[p] + 1
        return depth

    def pattern(self, i: int) -> np.ndarray:
        """ρ_i as a (|ρ_i|, d) array, first element first."""
        chain = []
        while i >= 0:
            chain.append(i)
            i = int(self.parent[i])
        return self.element[chain[::-1]]

    def levels(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per depth L = 1, 2, ...: the pattern indices at that depth, and for each the position of its
        parent in the previous level's index array (unused, all -1, at L = 1)."""
        depth = self.depth
        out: list[tuple[np.ndarray, np.ndarray]] = []
        position = np.full(self.n_patterns, -1, dtype=np.int64)
        for level in range(1, int(depth.max(initial=0)) + 1):
            members = np.flatnonzero(depth == level)
            position[members] = np.arange(len(members))
            parents = self.parent[members]
            out.append((members, position[parents] if level > 1 else np.full(len(members), -1)))
        return out


def sensor_tolerances(
    demonstrations: Mapping[str, Sequence[EventStream]], error_tolerance: float
) -> np.ndarray:
    """(d,) σ_d for the events (sensors, then actions) of these scaled demonstrations ({skill: [stream,
    ...]}): each sensor's the larger of σ and NOISE_WIDTH times its noise at rest, each action's σ (see
    the module docstring)."""
    streams = [s for items in demonstrations.values() for s in items]
    noise = noise_level(demonstrations, rest_level(streams))
    n_actions = streams[0].y.shape[1]
    return np.concatenate(
        [np.maximum(float(error_tolerance), NOISE_WIDTH * noise), np.full(n_actions, float(error_tolerance))]
    )


def tolerance_weights(tolerance: np.ndarray | None, error_tolerance: float) -> np.ndarray | None:
    """(d,) σ / σ_d: scaled by these, values compare with the one σ as they would with each σ_d
    (|Δ_d| / σ_d = |w_d Δ_d| / σ); exactly 1 where σ_d = σ. None without per-dimension tolerances."""
    return None if tolerance is None else float(error_tolerance) / tolerance


def train_pattern_library(
    demonstrations: Sequence[np.ndarray],
    creation_threshold: float,
    error_tolerance: float,
    tolerances: np.ndarray | None = None,
) -> PatternLibrary:
    """Algorithm 1 over every demonstration (events (N, d), scaled) in turn, one shared λ.

    A pattern never spans two demonstrations. Patterns are compared in the order they were created and
    the first one with the highest δ wins, exactly as the algorithm's loop over λ does. The empty pattern
    of step 1 has δ = 0, so H < 0 behaves as H = 0. `tolerances`: σ_d per dimension (None: σ on every
    one), kept with the library; the events are compared on the scale of `tolerance_weights`.
    """
    _check_tolerance(error_tolerance)
    tolerance = None if tolerances is None else np.asarray(tolerances, dtype=np.float64)
    weights = tolerance_weights(tolerance, error_tolerance)
    if weights is not None:
        demonstrations = [theta * weights for theta in demonstrations]
    d = demonstrations[0].shape[1]
    capacity = 256
    parent = np.empty(capacity, dtype=np.int64)
    element = np.empty((capacity, d))
    depth = np.empty(capacity, dtype=np.int64)
    # path[i, k] = index of pattern i's k-th prefix (its ancestor at depth k + 1), -1 past its depth.
    path = np.full((capacity, 8), -1, dtype=np.int64)
    n = 0
    threshold = max(float(creation_threshold), 0.0)
    for theta in demonstrations:
        if theta.shape[1] != d:
            raise BrecError(f"demonstrations have {d} and {theta.shape[1]} dimensions")
        pos = 0
        total = len(theta)
        while pos < total:
            remaining = total - pos
            best = -1
            if n:
                # δ of every pattern against θ's next events: the term of each pattern's own last element,
                # summed along its path from the root. Patterns too long for what is left are skipped.
                dep = depth[:n]
                usable = dep < remaining
                at = pos + np.minimum(dep, remaining) - 1
                terms = d - np.abs(element[:n] - theta[at]).sum(axis=1) / error_tolerance
                padded = np.append(np.where(usable, terms, 0.0), 0.0)  # index -1 -> 0
                delta = padded[path[:n, : int(dep.max())]].sum(axis=1)
                delta[~usable] = -np.inf
                i = int(np.argmax(delta))
                if delta[i] > threshold:
                    best = i
            if n == capacity:
                capacity *= 2
                parent, element, depth = (
                    _grow(parent, capacity),
                    _grow(element, capacity),
                    _grow(depth, capacity),
                )
                path = _grow(path, capacity, fill=-1)
            new_depth = 1 if best < 0 else int(depth[best]) + 1
            if new_depth > path.shape[1]:
                path = np.hstack([path, np.full((capacity, path.shape[1]), -1, dtype=np.int64)])
            parent[n] = best
            element[n] = theta[pos + new_depth - 1]
            depth[n] = new_depth
            if best >= 0:
                path[n, : new_depth - 1] = path[best, : new_depth - 1]
            path[n, new_depth - 1] = n
            n += 1
            pos += new_depth
    elements = element[:n].copy() if weights is None else element[:n] / weights  # back in scaled units
    return PatternLibrary(parent[:n].copy(), elements, tolerance)


def similarity_max(
    library: PatternLibrary, events: np.ndarray, error_tolerance: float, chunk: int = RECOGNITION_CHUNK
) -> np.ndarray:
    """δ_max(t) over all patterns of λ, each compared with the most recent |ρ| events ending at t.

    -inf where no pattern fits into the history yet (only before the first event). One compiled pass
    over t (`pattern_match.similarity_rows`): δ_ρ(t) = δ_parent(ρ)(t − 1) + term(t) for every pattern,
    `chunk` samples per call with δ(t − 1) carried between calls. With the library's per-dimension
    tolerances, events and elements are compared on the scale of `tolerance_weights`.
    """
    from brec_inspect.models.pattern_match import similarity_rows

    _check_tolerance(error_tolerance)
    n_t, d = events.shape
    out = np.full(n_t, -np.inf)
    if library.n_patterns == 0 or n_t == 0:
        return out
    weights = tolerance_weights(library.tolerance, error_tolerance)
    elements = library.element if weights is None else library.element * weights
    elements_by_dim = np.ascontiguousarray(elements.T, dtype=np.float64)
    parent = np.ascontiguousarray(library.parent, dtype=np.int64)
    events = np.ascontiguousarray(events if weights is None else events * weights, dtype=np.float64)
    previous = np.full(library.n_patterns, -np.inf)
    scale = -1.0 / error_tolerance
    step = max(int(chunk), 1)
    for start in range(0, n_t, step):
        rows = slice(start, min(start + step, n_t))
        similarity_rows(elements_by_dim, parent, events[rows], scale, float(d), previous, out[rows])
    return out


def activity_from_similarity(delta_max: np.ndarray, dimensions: int) -> np.ndarray:
    """Eq. 7: α = (2/π) arctan(δ_max / d) where δ_max > 0, else 0."""
    with np.errstate(invalid="ignore"):
        alpha = (2.0 / np.pi) * np.arctan(np.where(delta_max > 0, delta_max, 0.0) / dimensions)
    return alpha


class SComparison:
    """S-Comparison for every skill of a library: fit(demonstrations) → self, activity(stream) → (T, K)."""

    name = "s"
    training_group = "s"
    later_arrays: tuple[str, ...] = ("s/{skill}/tolerances",)
    """Arrays that files written before per-sensor tolerances lack ({skill}: each skill's name); those
    match with σ on every channel."""

    def __init__(
        self,
        creation_threshold: float = DEFAULT_CREATION_THRESHOLD,
        error_tolerance: float = DEFAULT_ERROR_TOLERANCE,
    ) -> None:
        self.creation_threshold = creation_threshold
        self.error_tolerance = error_tolerance

    @classmethod
    def from_params(cls, params: TrainingParams) -> SComparison:
        return cls(params.creation_threshold, params.error_tolerance)

    @classmethod
    def fit_group(
        cls,
        recognizers: Sequence[SComparison],
        demonstrations: Mapping[str, Sequence[EventStream]],
        progress: TrainingProgress | None = None,
    ) -> None:
        """Each on its own, one progress stage counted in skills."""
        for r in recognizers:
            r.fit(demonstrations, stage(progress, "S-Comparison pattern libraries (skills)"))

    def fit(
        self, demonstrations: Mapping[str, Sequence[EventStream]], progress: ProgressFn | None = None
    ) -> SComparison:
        """Algorithm 1 per skill on its (scaled) demonstrations, with σ per sensor learned from all of
        them (`sensor_tolerances`)."""
        self.skills_ = tuple(demonstrations)
        self.libraries_ = []
        tolerances = sensor_tolerances(demonstrations, self.error_tolerance)
        for i, skill in enumerate(self.skills_):
            events = demonstration_events(demonstrations[skill])
            self.libraries_.append(
                train_pattern_library(events, self.creation_threshold, self.error_tolerance, tolerances)
            )
            if progress is not None:
                progress(i + 1, len(self.skills_))
        return self

    def activity(self, stream: EventStream, device: str | None = None) -> np.ndarray:
        """α_t per skill (T, K) for a scaled stream on the library clock (pattern matching runs on the
        CPU, whatever `device` says)."""
        events = events_of(stream)
        if not self.libraries_:
            return np.zeros((len(events), 0))
        threads = min(RECOGNITION_THREADS, len(self.libraries_))
        with ThreadPoolExecutor(max_workers=threads) as pool:  # one skill per thread, without the GIL
            deltas = list(
                pool.map(lambda lib: similarity_max(lib, events, self.error_tolerance), self.libraries_)
            )
        return np.column_stack([activity_from_similarity(delta, events.shape[1]) for delta in deltas])

    def state_arrays(self) -> dict[str, np.ndarray]:
        arrays: dict[str, np.ndarray] = {}
        for skill, lib in zip(self.skills_, self.libraries_, strict=True):
            arrays[f"s/{skill}/parent"] = lib.parent
            arrays[f"s/{skill}/element"] = lib.element
            if lib.tolerance is not None:
                arrays[f"s/{skill}/tolerances"] = lib.tolerance
        return arrays

    def manifest_entry(self) -> dict:
        return {
            "creation_threshold": self.creation_threshold,
            "error_tolerance": self.error_tolerance,
            "patterns": {k: lib.n_patterns for k, lib in zip(self.skills_, self.libraries_, strict=True)},
        }

    @classmethod
    def array_shapes(
        cls, skills: Sequence[str], n_sensors: int, n_actions: int, params: TrainingParams
    ) -> dict[str, tuple[int | None, ...]]:
        shapes: dict[str, tuple[int | None, ...]] = {}
        for s in skills:
            shapes |= {
                f"s/{s}/parent": (None,), f"s/{s}/element": (None, n_sensors + n_actions),
                f"s/{s}/tolerances": (n_sensors + n_actions,),
            }  # fmt: skip
        return shapes

    @classmethod
    def from_library_state(
        cls, skills: Sequence[str], action_names: Sequence[str], arrays: Mapping[str, np.ndarray],
        params: TrainingParams,
    ) -> SComparison:  # fmt: skip
        model = cls.from_state(skills, arrays, params.creation_threshold, params.error_tolerance)
        for skill, lib in zip(skills, model.libraries_, strict=True):
            if len(lib.parent) and lib.parent.min() < -1:
                raise BrecError(f"pattern tree of {skill!r} is inconsistent")
        return model

    @classmethod
    def from_state(
        cls, skills: Sequence[str], arrays: Mapping[str, np.ndarray], creation_threshold: float,
        error_tolerance: float,
    ) -> SComparison:  # fmt: skip
        model = cls(creation_threshold, error_tolerance)
        model.skills_ = tuple(skills)
        model.libraries_ = [
            PatternLibrary(
                np.asarray(arrays[f"s/{s}/parent"], dtype=np.int64),
                np.asarray(arrays[f"s/{s}/element"], dtype=np.float64),
                _stored_tolerances(arrays, s),
            )
            for s in skills
        ]
        return model


def _stored_tolerances(arrays: Mapping[str, np.ndarray], skill: str) -> np.ndarray | None:
    """A skill's σ per dimension from a library's arrays; None in files written before them."""
    name = f"s/{skill}/tolerances"
    return np.asarray(arrays[name], dtype=np.float64).reshape(-1) if name in arrays else None


def _check_tolerance(error_tolerance: float) -> None:
    if not error_tolerance > 0:
        raise BrecError(f"error_tolerance (σ) must be positive, got {error_tolerance}")


def _grow(a: np.ndarray, capacity: int, fill: int | None = None) -> np.ndarray:
    shape = (capacity, *a.shape[1:])
    out = np.empty(shape, dtype=a.dtype) if fill is None else np.full(shape, fill, dtype=a.dtype)
    out[: len(a)] = a
    return out
