"""Context-Comparison: which skill the last and the next seconds look like, at several time scales.

Not in the paper. β and AANN judge one event e_t, S short patterns of recent events; none sees that a slalom
alternates its turns over several seconds while a wall follower keeps one side. This recognizer scores each
skill on windows of events around t at several time scales (brec_inspect.models.window_features: means,
spread, turn alternation and side balance of every channel, and how much of the window each sensor sees
something) with one classifier for all skills, so the activities of one frame sum to 1 (the other
recognizers score each skill on its own; the calibrated combination, brec_inspect.segmentation.combine,
puts them on one footing).

The classifier is a forest of extremely randomised trees (brec_inspect.models.forest: scikit-learn trains
it, it is stored as plain arrays and scored in NumPy and numba), α_t(β) the mean over its trees of β's
share of the training frames at the leaf z_t reaches. It replaced a small torch net
(brec_inspect.models.context_net, still `classifier="net"`, and what libraries written before the forest
hold) because it measured better on 8 never-seen random draws: Context-Comparison's arg-max higher on
every draw (+0.12 in counts, +0.07 in a ROS driver's units), the segmentation +0.07 / +0.05 frame accuracy
on average (docs/experiments.md, "A forest for Context-Comparison").

It learns only from the skills' demonstrations, but not from them as they are: every demonstration is
varied `copies` times (brec_inspect.models.augment: sensor gain, offset, response curve, noise and spikes;
operator speed as a time-warp and reaction delay), and the variations are cut into stretches and spliced
in random order, so the classifier also sees windows that span two skills, as every boundary of a task
has them.

`members` > 1 is an ensemble over the augmentation: each member learns from its own varied and spliced
copies of the demonstrations (`member_seed`), all on the first member's feature standardisation. With the
net, each member is a net with its own start, and α_t is the mean of the members' softmax. With the
forest, each member grows its share of the forest's trees, stored as one forest, so α_t is again the mean
over all the trees and scoring costs what one forest of as many trees costs. The default is one member:
five members of 10 trees, against one of 50, gained in ROS units and lost in counts on 16 random draws
(frame accuracy +0.021 ± 0.011 and −0.018 ± 0.011; docs/experiments.md, "A forest grown on several
augmentation draws (not kept)"). A one-member recognizer writes the arrays and manifest entry it wrote
before the setting.

A library may go without it (registry entry "context": optional, not mergeable): files written before it
existed, and libraries merged from two (`SkillLibrary.merged`, e.g. a base library extended with labelled
skills), since one classifier over all skills cannot be joined from two classifiers.
"""

from __future__ import annotations

import copy as copying
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.models import forest as forests
from brec_inspect.models.augment import Augmentation, augmented, spliced
from brec_inspect.models.base import ProgressFn, TrainingProgress, stage
from brec_inspect.models.context_net import (
    EXTRA_MEMBERS,
    NET_ARRAYS,
    Layers,
    member_seed,
    net_arrays,
    net_probabilities,
    nets_from_arrays,
    train_net,
)
from brec_inspect.models.window_features import WindowFeatures, turn_signals, window_features
from brec_inspect.stream import DEFAULT_RATE_HZ, EventStream

if TYPE_CHECKING:
    from brec_inspect.models.training_params import TrainingParams

SCORING_BLOCK = 16384
"""Frames scored at once: it bounds the features held at a time to a block's (10 MB) instead of a whole
log's (600 MB for a million frames). Every step is row by row; only a net's matrix products may differ from
products over the whole log, in the last bits (1e-16) of some rows: the BLAS splits a product's rows among
its threads and computes each thread's rows in groups, so a row's bits depend on where the split falls,
in a product over the whole log as in a block (the sample logs and logs of 100,000 and 1,000,000 frames
get the same bits either way). A forest's descent is the same for every row wherever it falls."""

DEFAULT_SCALES_S = (1.0, 4.0, 12.0)
"""Window lengths: one turn (1 s), a manoeuvre (4 s), and long enough to hold a slalom's alternation
(its turns change side every 4–8 s)."""

DEFAULT_SIGHT_LEVELS = (0.05, 0.15, 0.3)
"""How far from its rest level a sensor reads when something is faintly, clearly or closely in sight
(scaled units): each window's share of such frames per sensor is a feature (window_features). A gain,
a response curve or an ambient offset of another robot moves a sensor's mean level; whether it sees
something at all moves far less. Measured on random domains of our simulator (docs/experiments.md,
"Context-Comparison on random domains")."""

COUPLING_LEVEL = 0.05
"""How far from rest (scaled units) a sensor reads to count as seeing something for the coupling features
(window_features: how the robot turns at what it sees), where they are asked for; off by default: better
on the tuning draws, worse on every check (docs/experiments.md, "How the robot turns at what it sees")."""

CLASSIFIERS = ("forest", "net")
FOREST = "context/forest/"
"""Where a forest's arrays are stored (`context/forest/feature` …, brec_inspect.models.forest), with
`context/forest/settings`: its leaves and frames per leaf (its tree count is its roots'), and
`context/forest/members`: how many augmentation draws its trees were grown on (only where more than
one; files written before that was a setting lack it too)."""
FOREST_ARRAYS = tuple(f"{FOREST}{name}" for name in (*forests.FOREST_ARRAYS, "settings", "members"))


class ContextComparison:
    """Context-Comparison for all skills: fit(demonstrations) → self, activity(stream) → (T, K)."""

    name = "context"
    training_group = "context"
    later_arrays: tuple[str, ...] = (
        "context/sight_levels", "context/sensor_rest", "context/coupling_level", *NET_ARRAYS, *FOREST_ARRAYS,
    )  # fmt: skip
    """Arrays that files written before the sight (or coupling) features lack (those load and score
    without them), and the arrays of the classifier a recognizer does not hold: a forest's nodes, or a
    net's layers (and a further ensemble member's, which a one-net recognizer lacks). `from_state` asks
    for one classifier, whole."""

    def __init__(
        self,
        scales_s: Sequence[float] = DEFAULT_SCALES_S,
        hidden: int = 32,
        epochs: int = 30,
        copies: int = 4,
        seed: int = 0,
        piece_s: tuple[float, float] = (8.0, 40.0),
        stride: int = 2,
        augmentation: Augmentation | None = None,
        batch_size: int = 512,
        rate_hz: float | None = None,
        sight_levels: Sequence[float] = DEFAULT_SIGHT_LEVELS,
        members: int = 1,
        coupling_level: float | None = None,
        classifier: str = "forest",
        trees: int = forests.DEFAULT_TREES,
        leaves: int = forests.DEFAULT_LEAVES,
        min_leaf: int = forests.DEFAULT_MIN_LEAF,
        action_standstill: Sequence[float] | None = None,
    ) -> None:
        if classifier not in CLASSIFIERS:
            known = ", ".join(CLASSIFIERS)
            raise BrecError(f"Context-Comparison's classifier is one of {known}, not {classifier!r}")
        if classifier == "forest" and not 1 <= members <= trees:
            raise BrecError(
                f"Context-Comparison's forest grows its {trees} trees on 1 to {trees} members, not {members}"
            )
        self.classifier = classifier
        """"forest" (brec_inspect.models.forest) or "net" (brec_inspect.models.context_net)."""
        self.scales_s = tuple(float(s) for s in scales_s)
        self.sight_levels = tuple(float(v) for v in sight_levels)
        """How far from its rest level a sensor must read to count as seeing something (scaled units;
        window_features); none: no such features (libraries written before them)."""
        self.rate_hz = rate_hz
        """The clock the demonstrations are on (the library's); None: their median rate."""
        self.hidden = hidden
        self.epochs = epochs
        self.copies = copies
        self.seed = seed
        self.piece_s = piece_s
        self.stride = stride
        self.augmentation = augmentation or Augmentation()
        self.batch_size = batch_size
        self.members = members
        """The ensemble's members, each trained on its own augmentation draw (1: one): nets (`hidden`,
        `epochs` and `batch_size` are each net's), or groups of the forest's `trees`."""
        self.coupling_level = None if coupling_level is None else float(coupling_level)
        """The coupling features' level (window_features); None: none (files written before them)."""
        self.trees, self.leaves, self.min_leaf = trees, leaves, min_leaf
        """The forest's trees, its most leaves a tree and fewest frames a leaf."""
        self.action_standstill = None if action_standstill is None else np.asarray(action_standstill, float)
        """Each action's scaled level at rest, which the augmentation's operator pace scales the actions
        about (augment.augmented; training only, not stored)."""

    @classmethod
    def from_params(cls, params: TrainingParams) -> ContextComparison:
        """Untrained, seeded from the library's seed, on the library's clock; its other settings are its
        own (classifier, copies, scales, sight levels: the defaults above), stored with its state."""
        return cls(seed=params.seed, rate_hz=params.rate_hz)

    @classmethod
    def fit_group(
        cls,
        recognizers: Sequence[ContextComparison],
        demonstrations: Mapping[str, Sequence[EventStream]],
        progress: TrainingProgress | None = None,
    ) -> None:
        """Each on its own, one progress stage counted in trees (a forest) or epochs (nets)."""
        for r in recognizers:
            unit = "trees" if r.classifier == "forest" else "epochs"
            r.fit(demonstrations, stage(progress, f"Context-Comparison ({unit})"))

    # ------------------------------------------------------------------------------------------------
    def fit(
        self, demonstrations: Mapping[str, Sequence[EventStream]], progress: ProgressFn | None = None
    ) -> ContextComparison:
        """Learn the classifier from varied, spliced copies of every skill's scaled demonstrations."""
        if not demonstrations or any(not streams for streams in demonstrations.values()):
            raise BrecError("Context-Comparison needs at least one demonstration of every skill")
        if self.members < 1:
            raise BrecError(f"Context-Comparison needs at least one member, got {self.members}")
        self.skills_ = tuple(demonstrations)
        streams = [(s, k) for k, items in enumerate(demonstrations.values()) for s in items]
        # The library's clock, not a rate estimated from the times: those are the log's own, a step's
        # jitter and all (brec_inspect.stream.resample).
        self.rate_hz_ = self.rate_hz or streams[0][0].rate_hz or DEFAULT_RATE_HZ
        self.turn_median_ = np.median(turn_signals(np.vstack([s.y for s, _ in streams])), axis=0)
        self.sensor_rest_ = np.median(np.vstack([s.x for s, _ in streams]), axis=0)
        self.members_: list[Layers] = []
        self.forest_: forests.Forest | None = None
        groves: list[forests.Forest] = []
        for member in range(self.members):
            seed = member_seed(self.seed, member)
            z, labels = self._training_set(streams, np.random.default_rng(seed))
            if member == 0:  # every member's inputs on the first one's standardisation
                self.feature_mean_ = z.mean(axis=0)
                self.feature_scale_ = np.maximum(z.std(axis=0), 1e-6)
            z = (z - self.feature_mean_) / self.feature_scale_
            k = len(self.skills_)
            if self.classifier == "forest":
                groves.append(self._grove(z, labels, k, seed, member, progress))
                continue
            done = member * self.epochs
            member_progress = None if progress is None else (
                lambda epoch, _total, done=done: progress(done + epoch, self.members * self.epochs)
            )  # fmt: skip
            self.members_.append(
                train_net(z, labels, k, self.hidden, self.epochs, self.batch_size, seed, member_progress)
            )
        if groves:
            self.forest_ = forests.joined(groves)
        return self

    def _grove(
        self, z: np.ndarray, labels: np.ndarray, k: int, seed: int, member: int, progress: ProgressFn | None
    ) -> forests.Forest:
        """Member `member`'s share of the forest's trees, grown on its own training set (the first
        members grow one more where the trees do not divide evenly), progress counted over all trees."""
        share, extra = divmod(self.trees, self.members)
        done = member * share + min(member, extra)
        grove_progress = None if progress is None else (
            lambda grown, _total: progress(done + grown, self.trees)
        )  # fmt: skip
        trees = share + (member < extra)
        return forests.fit_forest(z, labels, k, seed, trees, self.leaves, self.min_leaf, grove_progress)

    def _training_set(
        self, streams: Sequence[tuple[EventStream, int]], rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """Window features and skill labels of the demonstrations and `copies` varied, spliced copies."""
        features, labels = [], []
        options = self._feature_options()
        for copy in range(self.copies + 1):
            pieces = []
            for s, k in streams:
                x, y = self._varied(s, rng) if copy else (s.x, s.y)
                pieces.append((x, y, k))
            x, y, skill = spliced(pieces, self.rate_hz_, self.piece_s, rng)
            z = window_features(x, y, self.rate_hz_, self.scales_s, self.turn_median_, *options)
            start = int(rng.integers(0, self.stride))
            features.append(z[start :: self.stride])
            labels.append(skill[start :: self.stride])
        return np.vstack(features), np.concatenate(labels)

    def _varied(self, s: EventStream, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """One augmented copy of a scaled demonstration (augment.augmented), about the actions'
        standstill and the sensors' training rest levels."""
        return augmented(
            s.x, s.y, self.rate_hz_, self.augmentation, rng, self.action_standstill, self.sensor_rest_
        )  # fmt: skip

    # ------------------------------------------------------------------------------------------------
    def activity(self, stream: EventStream, device: str | None = None) -> np.ndarray:
        """α_t for every sample and skill, (T, K), each row summing to 1 (on the CPU, whatever `device`
        says)."""
        if stream.n_samples == 0:
            return np.zeros((0, len(self.skills_)))
        features = WindowFeatures(
            stream.x, stream.y, self.rate_hz_, self.scales_s, self.turn_median_, *self._feature_options()
        )
        out = np.empty((stream.n_samples, len(self.skills_)))
        for start in range(0, stream.n_samples, SCORING_BLOCK):
            stop = min(start + SCORING_BLOCK, stream.n_samples)
            out[start:stop] = self._classify(features.rows(start, stop))
        return out

    def member(self, j: int) -> ContextComparison:
        """Member j of a net ensemble alone: a one-net recognizer with the same features and
        standardisation, seeded as that member was. A forest holds its members' trees as one forest: it
        is its only member."""
        if self.forest_ is not None:
            if j != 0:
                raise BrecError("Context-Comparison's forest holds its members' trees as one forest")
            return self
        alone = copying.copy(self)
        alone.members_, alone.members, alone.seed = [self.members_[j]], 1, member_seed(self.seed, j)
        return alone

    def _feature_options(self) -> tuple[np.ndarray | None, tuple[float, ...], float | None]:
        """The sensors' rest levels, sight levels and coupling level, as window_features takes them."""
        return self.sensor_rest_ if self.uses_rest else None, self.sight_levels, self.coupling_level

    @property
    def uses_rest(self) -> bool:
        """Whether its features read the sensors' rest levels (sight or coupling features)."""
        return bool(self.sight_levels) or self.coupling_level is not None

    def _classify(self, z: np.ndarray) -> np.ndarray:
        """Every skill's probability for window features z (n, n_features), row by row."""
        standardised = (z - self.feature_mean_) / self.feature_scale_
        if self.forest_ is not None:
            return self.forest_.probabilities(standardised)
        return net_probabilities(self.members_, standardised)

    def hyper_parameters(self) -> dict[str, float | int | str | list[float]]:
        coupling = {} if self.coupling_level is None else {"coupling_level": self.coupling_level}
        shared = {"scales_s": list(self.scales_s), "copies": self.copies, "seed": self.seed,
                  "stride": self.stride, "sight_levels": list(self.sight_levels), **coupling}  # fmt: skip
        if self.classifier == "forest":
            return {"classifier": "forest", "trees": self.trees, "leaves": self.leaves,
                    "min_leaf": self.min_leaf, **shared, "members": self.members}  # fmt: skip
        return {"hidden": self.hidden, "epochs": self.epochs, **shared, "members": self.members}

    def manifest_entry(self) -> dict:
        """The settings, less `members` where there is one: a one-net or one-member forest library writes
        the file it wrote before ensembles (and before forests), byte for byte."""
        entry = self.hyper_parameters()
        if self.members == 1:
            del entry["members"]
        return entry

    def state_arrays(self) -> dict[str, np.ndarray]:
        arrays = {
            "context/scales_s": np.asarray(self.scales_s, dtype=np.float64),
            "context/rate_hz": np.asarray([self.rate_hz_], dtype=np.float64),
            "context/turn_median": self.turn_median_,
            "context/feature_mean": self.feature_mean_,
            "context/feature_scale": self.feature_scale_,
            "context/settings": np.asarray([self.epochs, self.copies, self.seed, self.stride], float),
        }
        if self.sight_levels:
            arrays["context/sight_levels"] = np.asarray(self.sight_levels, dtype=np.float64)
        if self.coupling_level is not None:
            arrays["context/coupling_level"] = np.asarray([self.coupling_level], dtype=np.float64)
        if self.uses_rest:
            arrays["context/sensor_rest"] = self.sensor_rest_
        if self.forest_ is not None:
            arrays |= self.forest_.arrays(FOREST)
            arrays[f"{FOREST}settings"] = np.asarray([self.leaves, self.min_leaf], dtype=np.int64)
            if self.members > 1:
                arrays[f"{FOREST}members"] = np.asarray([self.members], dtype=np.int64)
            return arrays
        return arrays | net_arrays(self.members_)

    @classmethod
    def array_shapes(
        cls, skills: Sequence[str], n_sensors: int, n_actions: int, params: TrainingParams
    ) -> dict[str, tuple[int | None, ...]]:
        """The arrays of one trained as `from_params` builds it and of one with a net (one hidden layer,
        the further members' layers where it is an ensemble); the feature width depends on its scales and
        sight levels (stored with it), a forest's node count on its training and the members' layers on
        the first one's: `from_state` checks them."""
        k = len(skills)
        n_turn = n_actions + n_actions * (n_actions - 1) // 2
        return {
            "context/scales_s": (None,), "context/rate_hz": (1,), "context/turn_median": (n_turn,),
            "context/feature_mean": (None,), "context/feature_scale": (None,), "context/settings": (4,),
            "context/w0": (None, None), "context/b0": (None,), "context/w1": (None, k), "context/b1": (k,),
            "context/sight_levels": (None,), "context/sensor_rest": (n_sensors,),
            "context/coupling_level": (1,),
            f"{EXTRA_MEMBERS}w0": (None, None, None), f"{EXTRA_MEMBERS}b0": (None, None),
            f"{EXTRA_MEMBERS}w1": (None, None, k), f"{EXTRA_MEMBERS}b1": (None, k),
            f"{FOREST}feature": (None,), f"{FOREST}threshold": (None,), f"{FOREST}left": (None,),
            f"{FOREST}right": (None,), f"{FOREST}value": (None, k), f"{FOREST}roots": (None,),
            f"{FOREST}settings": (2,), f"{FOREST}members": (1,),
        }  # fmt: skip

    @classmethod
    def from_library_state(
        cls, skills: Sequence[str], action_names: Sequence[str], arrays: Mapping[str, np.ndarray],
        params: TrainingParams,
    ) -> ContextComparison:  # fmt: skip
        """`from_state`, also checking that the features fit the library's channels: per scale, means and
        spreads of every channel and two figures per turn signal."""
        model = cls.from_state(skills, arrays)
        n_actions = len(action_names)
        n_turn = n_actions + n_actions * (n_actions - 1) // 2
        if model.turn_median_.shape != (n_turn,):
            raise BrecError(
                f"Context-Comparison state: {len(model.turn_median_)} turn signals, expected {n_turn}"
            )
        per_scale, rest = divmod(len(model.feature_mean_), max(len(model.scales_s), 1))
        levels = len(model.sight_levels)
        coupled = n_turn if model.coupling_level is not None else 0  # per sensor, and once for no sensor
        sensors = (per_scale - 2 * n_turn - 2 * n_actions - coupled) / (2 + levels + coupled)
        if rest or not model.scales_s or sensors < 1 or sensors != int(sensors):
            raise BrecError("Context-Comparison state: its features do not fit the library's channels")
        if model.uses_rest and model.sensor_rest_.shape != (int(sensors),):
            raise BrecError(
                f"Context-Comparison state: {model.sensor_rest_.size} sensor rest levels, expected "
                f"{int(sensors)}"
            )
        return model

    @classmethod
    def from_state(cls, skills: Sequence[str], arrays: Mapping[str, np.ndarray]) -> ContextComparison:
        """The recognizer `state_arrays` describes: a forest where the arrays hold one, else a net.

        Raises:
            BrecError: an array is missing, its shape does not fit the others, both classifiers or
                neither are there, or the forest is not one scoring can walk (forest.check_forest).
        """
        has_forest = any(name.startswith(FOREST) for name in arrays)
        has_net = any(name in arrays for name in NET_ARRAYS)
        if has_forest == has_net:
            held = "both a forest and a net" if has_forest else "no classifier"
            raise BrecError(f"Context-Comparison state holds {held}")
        try:
            levels = arrays.get("context/sight_levels", np.zeros(0))  # none before sight features
            coupling = arrays.get("context/coupling_level")  # none before coupling features
            model = cls(
                scales_s=tuple(float(v) for v in arrays["context/scales_s"]),
                sight_levels=tuple(float(v) for v in np.asarray(levels).reshape(-1)),
                coupling_level=None if coupling is None else float(np.asarray(coupling).reshape(-1)[0]),
                classifier="forest" if has_forest else "net",
            )
            if model.uses_rest:
                model.sensor_rest_ = np.asarray(arrays["context/sensor_rest"], dtype=np.float64).reshape(-1)
            model.skills_ = tuple(skills)
            model.rate_hz_ = float(np.asarray(arrays["context/rate_hz"]).reshape(-1)[0])
            model.turn_median_ = np.asarray(arrays["context/turn_median"], dtype=np.float64)
            model.feature_mean_ = np.asarray(arrays["context/feature_mean"], dtype=np.float64)
            model.feature_scale_ = np.asarray(arrays["context/feature_scale"], dtype=np.float64)
            epochs, copies, seed, stride = (int(v) for v in np.asarray(arrays["context/settings"]).reshape(4))
            model.epochs, model.copies, model.seed, model.stride = epochs, copies, seed, stride
            if model.feature_scale_.shape != model.feature_mean_.shape:
                raise BrecError("Context-Comparison state: feature scales and means differ in shape")
            width, k = len(model.feature_mean_), len(skills)
            model.members_, model.forest_ = [], None
            if has_forest:
                if np.asarray(arrays[f"{FOREST}value"]).shape[1:] != (k,):
                    raise BrecError(f"Context-Comparison state does not fit {k} skills")
                model.forest_ = forests.forest_from_arrays(arrays, FOREST, width, k)
                model.trees = len(model.forest_.roots)
                settings = np.asarray(arrays[f"{FOREST}settings"]).reshape(2)
                model.leaves, model.min_leaf = (int(v) for v in settings)
                members = arrays.get(f"{FOREST}members")  # none before the forest had members: one
                model.members = 1 if members is None else int(np.asarray(members).reshape(-1)[0])
                if not 1 <= model.members <= model.trees:
                    raise BrecError(
                        f"Context-Comparison state: a forest of {model.trees} trees grown on "
                        f"{model.members} members"
                    )
            else:
                model.members_ = nets_from_arrays(arrays, width, k)
                first = model.members_[0]
                model.hidden = first[0][0].shape[1] if len(first) > 1 else 0
                model.members = len(model.members_)
        except KeyError as err:
            raise BrecError(f"Context-Comparison state lacks {err}") from err
        except ValueError as err:
            raise BrecError(f"Context-Comparison state is malformed: {err}") from err
        except forests.ForestError as err:
            raise BrecError(f"Context-Comparison state: {err}") from err
        return model
