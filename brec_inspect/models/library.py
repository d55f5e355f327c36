"""A skill library: every registered recognizer trained on named skills, scored on logs, merged.

The library module trains, scores and merges; the `.brec` file is `brec_format`, the hyper-parameters are
`training_params`, channel order is `channels`, the recognizers are listed in `registry`. `TrainingParams`
and `default_library_path` are re-exported here, where callers import them from.

The library also stores what the segmentation computed from its training demonstrations about quiet frames
(`sensor_rest`, `quiet_hold_s`, see brec_inspect.segmentation.quiet) but does not compute it: models never
compute segmentation, so `brec_inspect.training.train_skill_library` (above both) trains the recognizers
here, then has the segmentation describe the scaled demonstrations (`prepared`) and stores the result.
Likewise it carries the segmentation parameters that `calibrate` fitted to labelled logs as the
segmentation's own value type (`segmentation.calibration.Calibration`), the one thing models import from
segmentation. Once it has the rest levels, `scale` reads every log with its sensors' own rest levels moved
onto them (`rest_alignment`, brec_inspect.rest_alignment), what each recognizer sees.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from brec_inspect import __version__
from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.fileio import atomic_write_bytes, sha256_of
from brec_inspect.models import brec_format, registry
from brec_inspect.models.base import Recognizer, TrainingProgress
from brec_inspect.models.brec_format import SKILL_NAME
from brec_inspect.models.channels import align_channels, roles_in_order
from brec_inspect.models.training_params import TrainingParams
from brec_inspect.pace_alignment import PaceAlignment
from brec_inspect.rest_alignment import aligned_to_rest, rest_shifts
from brec_inspect.results import LibrarySummary
from brec_inspect.scaling import QUANTILE_SCALING, REST_ANCHORING, ChannelScaler, rest_anchor
from brec_inspect.segmentation.calibration import Calibration  # the value type only (module docstring)
from brec_inspect.sight_alignment import SightAlignment
from brec_inspect.stream import EventStream, resample

__all__ = ["METHODS", "SkillLibrary", "TrainingParams", "default_library_path"]

METHODS: tuple[str, ...] = registry.NAMES
"""Every recognizer a library may hold, in the order `score` returns them; `SkillLibrary.methods` says
which one library holds."""

_RATE_TOLERANCE = 0.02
"""`score` refuses a stream whose rate is further than this fraction from the library's."""


def default_library_path() -> Path:
    """The library trained on the sample skill demonstrations, shipped in the package."""
    return Path(__file__).resolve().parent.parent / "data" / "default.brec"


class SkillLibrary:
    """Named skills, each learned by every recognizer the library holds (`methods`), with the scaler and
    clock they were trained on.

    Build one with `SkillLibrary.train(...)` or `SkillLibrary.load(path)`; score a log with `score`.
    """

    def __init__(
        self,
        skills: Sequence[str],
        sensor_names: Sequence[str],
        action_names: Sequence[str],
        scaler: ChannelScaler,
        params: TrainingParams,
        training_files: Sequence[tuple[str, str, str]],
        recognizers: Mapping[str, Recognizer],
        version: str = __version__,
        training_samples: Sequence[int] = (),
        training_activity: Mapping[str, np.ndarray] | None = None,
        sensor_rest: np.ndarray | None = None,
        quiet_hold_s: Sequence[float] | None = None,
        side_sensors: Sequence[str] = (),
        calibration: Calibration | None = None,
        sensor_noise: np.ndarray | None = None,
        rest_alignment: float | None = None,
        sight_alignment: SightAlignment | None = None,
        pace_alignment: PaceAlignment | None = None,
    ) -> None:
        self.skills: tuple[str, ...] = tuple(skills)
        self.sensor_names: tuple[str, ...] = tuple(sensor_names)
        self.action_names: tuple[str, ...] = tuple(action_names)
        self.scaler = scaler
        self.params = params
        self.training_files: tuple[tuple[str, str, str], ...] = tuple(tuple(t) for t in training_files)  # type: ignore[misc]
        self.recognizers = dict(recognizers)
        self.version = version
        self.training_samples = tuple(training_samples)
        self.training_activity: dict[str, np.ndarray] | None = (
            None
            if training_activity is None
            else {m: np.asarray(a, float) for m, a in training_activity.items()}
        )
        """method -> (n_skills, n_skills): M[i, j] = mean activity of skill j's model over skill i's training
        demonstrations. Raw activity levels are not comparable across skills (one model rates everything
        higher than another); the combination calibrates each column against this. NaN where unknown
        (merged libraries: a base skill's model was never run on the new skills' demonstrations)."""
        self.sensor_rest: np.ndarray | None = None if sensor_rest is None else np.asarray(sensor_rest, float)
        """(n_sensors,) what each scaled sensor reads with nothing in sight (segmentation.quiet.rest_level
        of the training demonstrations). None for libraries trained without it or written before it
        was stored."""
        self.quiet_hold_s: tuple[float, ...] | None = (
            None if quiet_hold_s is None else tuple(float(h) for h in quiet_hold_s)
        )
        """Per skill, how long (s) its segments may hold a quiet run that follows them
        (segmentation.quiet.hold_seconds of its demonstrations). None like `sensor_rest`."""
        self.side_sensors: tuple[str, ...] = _side_sensors_among(self.sensor_names, side_sensors)
        """The sensors that look sideways: on quiet frames they may read up to the segmentation's
        `side_quiet_tolerance` from rest (brec_inspect.segmentation.quiet). Empty for other robots and
        for libraries written before it was stored."""
        self.sensor_noise: np.ndarray | None = (
            None if sensor_noise is None else np.asarray(sensor_noise, float)
        )
        """(n_sensors,) each scaled sensor's noise round its rest level (segmentation.quiet.noise_level):
        on quiet frames a sensor may read anywhere in its noise band. None like `sensor_rest`."""
        self.rest_alignment: float | None = None if rest_alignment is None else float(rest_alignment)
        """The band (scaled units) within which each log's own sensor rest levels are looked for and
        moved onto `sensor_rest` before the recognizers read it (brec_inspect.rest_alignment); None: logs
        are read as scaled (libraries written before it, or trained without it)."""
        self.sight_alignment: SightAlignment | None = sight_alignment
        """The training demonstrations' in-sight quantiles, onto which each log's are mapped after its
        rest alignment (brec_inspect.sight_alignment); None: not (libraries written before it, trained
        without it, or that saw too little). It needs `sensor_rest`."""
        self.pace_alignment: PaceAlignment | None = pace_alignment
        """The training demonstrations' moving speed, onto which each log's actions are scaled before
        anything else reads them (brec_inspect.pace_alignment); None: not (libraries written before it,
        trained without it, or whose demonstrations hardly move)."""
        self.calibration: Calibration | None = calibration
        """The segmentation fitted to the user's labelled logs (`brec-inspect calibrate`); None: not
        calibrated, the defaults apply."""

    @property
    def channel_names(self) -> tuple[str, ...]:
        return self.sensor_names + self.action_names

    @property
    def methods(self) -> tuple[str, ...]:
        """The recognizers this library holds, in registry order: every one when trained, less an optional
        one that its file is older than or that a merge cannot keep (brec_inspect.models.registry)."""
        return tuple(m for m in METHODS if m in self.recognizers)

    # Training ------------------------------------------------------------------------------------------
    @classmethod
    def train(
        cls,
        demos: Mapping[str, Sequence[EventStream]],
        params: TrainingParams | None = None,
        progress: TrainingProgress | None = None,
        scaler: ChannelScaler | None = None,
        side_sensors: Sequence[str] = (),
        quantile_scaling: bool = QUANTILE_SCALING,
        methods: Sequence[str] | None = None,
        rest_anchoring: bool = REST_ANCHORING,
    ) -> SkillLibrary:
        """Learn every skill from its demonstrations (raw units, each on its own clock).

        The demonstrations are resampled to `params.rate_hz`, one ChannelScaler is fitted on all of them
        (paper §IV: everything rescaled to [0, 1]; min–max, or quantiles with `quantile_scaling`, see
        brec_inspect.scaling.QUANTILE_SCALING; anchored at rest with `rest_anchoring`), and every
        registered recognizer is learned from the scaled streams (one training group together: the β
        controllers and AANNs in one batched run). With `scaler` given (to extend an
        existing library, see `merged`) that scaler is used instead, clipping values outside its range, and
        the demonstrations' channels are put in its order. `side_sensors`: the sensors that look sideways
        (kept for the quiet frames). `progress` is told each training stage's progress (the CLI draws bars
        from it). `methods`: the recognizers to train (default: every registered one; the optional ones may
        be left out). The quiet statistics are left None: see the module docstring.

        Raises:
            LibraryError: no skills, a skill without demonstrations, demonstrations whose channels differ,
                channels that do not fit the given scaler, or side sensors that are not sensor channels.
            BrecError: `methods` names an unknown recognizer or leaves out a required one.
        """
        params = params or TrainingParams()
        if methods is not None:
            _check_methods(methods)
        _check_demos(demos)
        if scaler is not None:
            demos = {
                skill: [align_channels(s, *roles_in_order(scaler.channel_names, s)) for s in streams]
                for skill, streams in demos.items()
            }
        on_clock = {skill: [resample(s, params.rate_hz) for s in streams] for skill, streams in demos.items()}
        if scaler is None:
            streams = [s for items in on_clock.values() for s in items]
            anchor = rest_anchor(on_clock) if rest_anchoring else None
            scaler = ChannelScaler.fit(streams, quantile=quantile_scaling, anchor=anchor)
        scaled = {skill: [scaler.transform(s)[0] for s in streams] for skill, streams in on_clock.items()}
        first = next(iter(demos.values()))[0]
        sides = _side_sensors_among(first.sensor_names, side_sensors)  # before hours of training, not after
        recognizers = registry.untrained(params, registry.NAMES if methods is None else methods)
        groups: dict[str, list[Recognizer]] = {}
        for recognizer in recognizers.values():
            groups.setdefault(type(recognizer).training_group, []).append(recognizer)
        for group in groups.values():
            type(group[0]).fit_group(group, scaled, progress)
        files = [
            (skill, stream.source.path, _sha256_or_empty(stream.source.path))
            for skill, streams in demos.items()
            for stream in streams
        ]
        samples = [s.n_samples for streams in on_clock.values() for s in streams]
        library = cls(
            tuple(demos), first.sensor_names, first.action_names, scaler, params, files,
            recognizers, __version__, samples, side_sensors=sides,
        )  # fmt: skip
        library.training_activity = library._activity_on(on_clock)
        return library

    def prepared(self, stream: EventStream) -> EventStream:
        """A log or demonstration (raw units, its own clock) as the recognizers see it: on the library
        clock, in the library's channel order, scaled to [0, 1] (clipped)."""
        return self.scale(resample(stream, self.params.rate_hz))[0]

    @property
    def side_mask(self) -> np.ndarray:
        """(n_sensors,) bool: which sensors are side sensors."""
        return np.isin(np.asarray(self.sensor_names, dtype=object), self.side_sensors)

    def _activity_on(self, on_clock: Mapping[str, Sequence[EventStream]]) -> dict[str, np.ndarray]:
        """Mean activity of every skill's model over each skill's demonstrations (sample-weighted)."""
        out = {m: np.full((len(self.skills), len(self.skills)), np.nan) for m in self.methods}
        for i, skill in enumerate(self.skills):
            streams = on_clock.get(skill, ())
            if not streams:
                continue
            scores = [self.score(stream, device=self.params.device) for stream in streams]
            for method in self.methods:
                out[method][i] = np.vstack([sc[method] for sc in scores]).mean(axis=0)
        return out

    def merged(self, other: SkillLibrary) -> SkillLibrary:
        """A library with the skills of both (this one's first), e.g. a base library plus skills a user
        labeled. Every skill's models are independent, so this is sound when both were trained on the
        same channels, scaler, clock and hyper-parameters. It holds the recognizers both hold that keep
        one model per skill (`registry.mergeable`); one with a single model over all skills of its library
        is not kept (retrain on all skills to have it). Its rest level lies between the two (`_merged_rest`);
        it aligns logs to that level where both align them (`rest_alignment`), so a log may read a little
        differently to the old skills' models than through this library alone; it maps in-sight levels
        where both hold the same quantiles (`sight_alignment`; `extend_library` keeps the base's), its
        pace alignment likewise.

        Raises:
            LibraryError: one line naming what differs, or the skill that is in both.
        """
        if (self.sensor_names, self.action_names) != (other.sensor_names, other.action_names):
            raise LibraryError(
                f"cannot merge skill libraries with different channels: {list(self.channel_names)} vs "
                f"{list(other.channel_names)}"
            )
        if not self.scaler.same_as(other.scaler):
            raise LibraryError("cannot merge skill libraries scaled differently (train the new skills with "
                               "scaler=base.scaler)")  # fmt: skip
        mine = dataclasses.replace(self.params, device="cpu")
        theirs = dataclasses.replace(other.params, device="cpu")
        if mine != theirs:
            diff = [k for k, v in mine.to_dict().items() if theirs.to_dict()[k] != v]
            raise LibraryError(f"cannot merge skill libraries trained with different {', '.join(diff)}")
        if self.side_sensors != other.side_sensors:
            raise LibraryError(
                f"cannot merge skill libraries with different side sensors: {list(self.side_sensors)} vs "
                f"{list(other.side_sensors)} (train the new skills with side_sensors=base.side_sensors)"
            )
        both = sorted(set(self.skills) & set(other.skills))
        if both:
            raise LibraryError(f"cannot merge skill libraries: skill {both[0]!r} is in both")
        skills = self.skills + other.skills
        kept = registry.mergeable([m for m in self.methods if m in other.methods])
        mine, theirs = self.state_arrays(kept), other.state_arrays(kept)
        arrays = {**mine, **theirs}
        for name in set(mine) & set(theirs):  # one row per skill (see Recognizer.state_arrays)
            arrays[name] = np.concatenate([mine[name], theirs[name]])
        recognizers = registry.restored(skills, self.action_names, arrays, self.params, kept)
        n_self = len(self.training_samples) == len(self.training_files)
        n_other = len(other.training_samples) == len(other.training_files)
        return SkillLibrary(
            skills, self.sensor_names, self.action_names, self.scaler, self.params,
            self.training_files + other.training_files, recognizers, __version__,
            self.training_samples + other.training_samples if n_self and n_other else (),
            _merged_activity(self.training_activity, other.training_activity, len(self.skills),
                             len(other.skills), kept),
            _merged_rest(self, other),
            None if self.quiet_hold_s is None or other.quiet_hold_s is None
            else self.quiet_hold_s + other.quiet_hold_s,
            self.side_sensors,
            sensor_noise=_merged_noise(self, other),
            rest_alignment=self.rest_alignment if self.rest_alignment == other.rest_alignment else None,
            sight_alignment=self.sight_alignment if self.sight_alignment == other.sight_alignment else None,
            pace_alignment=self.pace_alignment if self.pace_alignment == other.pace_alignment else None,
        )  # fmt: skip

    def calibrated(self, calibration: Calibration | None) -> SkillLibrary:
        """This library with another calibration (None: not calibrated); the recognizers are shared."""
        return self._with(calibration=calibration)

    def reading_logs_as_scaled(self) -> SkillLibrary:
        """This library reading every log as scaled, its sensors' rest levels not moved onto the
        library's (`rest_alignment` None) nor its in-sight levels (`sight_alignment` None), its actions not
        read at the library's pace (`pace_alignment` None): as training reads the demonstrations. The
        recognizers are shared."""
        return self._with(rest_alignment=None, sight_alignment=None, pace_alignment=None)

    def _with(self, **changes) -> SkillLibrary:
        """A library of this one's contents (the recognizers shared) with some constructor arguments
        changed."""
        contents = {name: getattr(self, name) for name in _ARGUMENTS}
        return SkillLibrary(**{**contents, "calibration": self.calibration, **changes})

    # Scoring -------------------------------------------------------------------------------------------
    def check_compatible(self, stream: EventStream) -> None:
        """Raise LibraryError unless the log has this library's sensor and action channels (any order).

        The message names both channel lists, so the user can see what to rename.
        """
        self.align(stream)

    def align(self, stream: EventStream) -> EventStream:
        """The stream with its channels in the library's order (same names and roles required)."""
        return align_channels(stream, self.sensor_names, self.action_names)

    @property
    def aligns_logs(self) -> bool:
        """Whether `scale` moves each log's sensor rest levels onto `sensor_rest` (`rest_alignment`)."""
        return self.rest_alignment is not None and self.sensor_rest is not None

    def scale(self, stream: EventStream) -> tuple[EventStream, int]:
        """The stream aligned to the library's channels, its actions read at the library's pace
        (`pace_alignment`), scaled to [0, 1] with its scaler (values outside the training range are
        clipped), its sensors' rest levels moved onto the library's where it says so (`rest_alignment`),
        then its in-sight levels (`sight_alignment`), and how many values the scaler clipped."""
        aligned = self.align(stream)
        if self.pace_alignment is not None:
            aligned = self.pace_alignment.aligned(aligned, self.scaler)
        scaled, clipped = self.scaler.transform(aligned)
        x = scaled.x
        if self.aligns_logs:
            x = aligned_to_rest(x, self.sensor_rest, self.rest_alignment)
        if self.sight_alignment is not None and self.sensor_rest is not None:
            x = self.sight_alignment.aligned(x, self.sensor_rest)
        return (scaled, clipped) if x is scaled.x else (dataclasses.replace(scaled, x=x), clipped)

    def rest_shifts(self, stream: EventStream) -> np.ndarray | None:
        """(n_sensors,) how far (scaled units) `scale` moves each sensor of this log to put its rest level
        on the library's (brec_inspect.rest_alignment); None where the library reads logs as scaled."""
        if not self.aligns_logs:
            return None
        scaled, _ = self.scaler.transform(self.align(stream))
        return rest_shifts(scaled.x, self.sensor_rest, self.rest_alignment)

    def score(
        self, stream: EventStream, methods: Sequence[str] | None = None, device: str = "cpu"
    ) -> dict[str, np.ndarray]:
        """Activity levels α_t of every skill: method -> (T, n_skills) in [0, 1], columns in `skills` order,
        for `methods` (default: every one the library holds, `methods`).

        `stream` must be on the library clock (`resample(stream, library.params.rate_hz)`), in raw units.

        Raises:
            LibraryError: channels that do not fit, or a stream on another clock.
            BrecError: an unknown method.
        """
        methods = self.methods if methods is None else methods
        unknown = [m for m in methods if m not in self.methods]
        if unknown:
            raise BrecError(f"unknown recognizer {unknown[0]!r}; choose from {', '.join(self.methods)}")
        rate = stream.rate_hz
        if stream.n_samples >= 2 and abs(rate - self.params.rate_hz) > _RATE_TOLERANCE * self.params.rate_hz:
            raise LibraryError(
                f"{stream.source.path}: the stream runs at {rate:.4g} Hz but the library at "
                f"{self.params.rate_hz:.4g} Hz; resample it first (brec_inspect.stream.resample)"
            )
        scaled, _ = self.scale(stream)
        return {method: self.recognizers[method].activity(scaled, device=device) for method in methods}

    def summary(self, path: str | Path = "") -> LibrarySummary:
        return LibrarySummary(str(path), self.skills, self.training_files, self.version)

    # The file ------------------------------------------------------------------------------------------
    def manifest(self) -> dict:
        """What the `.brec` file's manifest.json says about this library (see `brec_format`)."""
        return brec_format.manifest_of(self)

    def state_arrays(self, methods: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        """The learned arrays of the recognizers `methods` (default: every one the library holds)."""
        arrays: dict[str, np.ndarray] = {}
        for method in self.methods if methods is None else methods:
            arrays.update(self.recognizers[method].state_arrays())
        return arrays

    def to_bytes(self) -> bytes:
        """The `.brec` file's bytes (the same library always gives the same bytes)."""
        return brec_format.library_bytes(self)

    def save(self, path: str | Path) -> None:
        """Write the library atomically (a crash leaves the old file or the new one, whole)."""
        atomic_write_bytes(path, self.to_bytes())

    @classmethod
    def load(cls, path: str | Path) -> SkillLibrary:
        """Read a `.brec` file, refusing anything that is not exactly what `save` writes.

        Raises:
            LibraryError: not a zip, unexpected or missing members, a bad manifest, a wrong format
                version, arrays holding Python objects, missing or mis-shaped arrays.
        """
        return cls(**brec_format.read_library(path).as_arguments())


_ARGUMENTS = (
    "skills", "sensor_names", "action_names", "scaler", "params", "training_files", "recognizers", "version",
    "training_samples", "training_activity", "sensor_rest", "quiet_hold_s", "side_sensors", "sensor_noise",
    "rest_alignment", "sight_alignment", "pace_alignment",
)  # fmt: skip
"""SkillLibrary's constructor arguments, each kept as an attribute of the same name."""


def _check_methods(methods: Sequence[str]) -> None:
    for name in methods:
        registry.entry(name)  # an unknown name is refused, naming the known ones
    left_out = [e.name for e in registry.ENTRIES if not e.optional and e.name not in methods]
    if left_out:
        raise BrecError(
            f"every skill library holds {', '.join(left_out)}; only optional recognizers may be left out"
        )


def _side_sensors_among(sensor_names: Sequence[str], side_sensors: Sequence[str]) -> tuple[str, ...]:
    """The side sensors in the library's channel order.

    Raises:
        LibraryError: a name that is not one of the sensor channels (both lists named).
    """
    unknown = sorted(set(side_sensors) - set(sensor_names))
    if unknown:
        raise LibraryError(
            f"side sensors {unknown} are not sensor channels of the library {list(sensor_names)}"
        )
    return tuple(name for name in sensor_names if name in set(side_sensors))


def _merged_rest(mine: SkillLibrary, theirs: SkillLibrary) -> np.ndarray | None:
    """The rest level of two libraries together: their levels averaged, weighted by training samples
    where both know them (the median of the pooled samples is not recoverable; the two levels are
    normally within the sensors' noise of each other)."""
    if mine.sensor_rest is None or theirs.sensor_rest is None:
        return None
    weights = [float(sum(mine.training_samples)), float(sum(theirs.training_samples))]
    if min(weights) <= 0:
        weights = [1.0, 1.0]
    return np.average(np.vstack([mine.sensor_rest, theirs.sensor_rest]), axis=0, weights=weights)


def _merged_noise(mine: SkillLibrary, theirs: SkillLibrary) -> np.ndarray | None:
    """The noise level of two libraries together: each is the spread in its quietest skill, so the
    smaller of the two is exactly that of all their skills (None where either lacks it)."""
    if mine.sensor_noise is None or theirs.sensor_noise is None:
        return None
    return np.minimum(mine.sensor_noise, theirs.sensor_noise)


def _merged_activity(
    mine: Mapping[str, np.ndarray] | None,
    theirs: Mapping[str, np.ndarray] | None,
    n_mine: int,
    n_theirs: int,
    methods: Sequence[str],
) -> dict[str, np.ndarray] | None:
    """Both libraries' training activity of `methods` on one matrix; the cross terms were never measured
    (NaN)."""
    if mine is None or theirs is None:
        return None
    n = n_mine + n_theirs
    out = {}
    for method in methods:
        m = np.full((n, n), np.nan)
        m[:n_mine, :n_mine] = mine[method]
        m[n_mine:, n_mine:] = theirs[method]
        out[method] = m
    return out


def _check_demos(demos: Mapping[str, Sequence[EventStream]]) -> None:
    if not demos:
        raise LibraryError("a skill library needs at least one skill with a demonstration")
    reference: EventStream | None = None
    for skill, streams in demos.items():
        if not isinstance(skill, str) or not SKILL_NAME.fullmatch(skill):
            raise LibraryError(
                f"a skill name is 1-100 characters without slashes or control characters, got {skill!r}"
            )
        if not streams:
            raise LibraryError(f"skill {skill!r} has no demonstrations")
        for s in streams:
            if s.n_samples == 0:
                raise LibraryError(f"{s.source.path}: the demonstration of {skill!r} holds no samples")
            if not s.sensor_names or not s.action_names:
                raise LibraryError(f"{s.source.path}: a demonstration needs sensor and action channels")
            if reference is None:
                reference = s
            elif (s.sensor_names, s.action_names) != (reference.sensor_names, reference.action_names):
                raise LibraryError(
                    f"{s.source.path}: channels {list(s.channel_names)} differ from "
                    f"{reference.source.path}'s {list(reference.channel_names)}; all demonstrations of a "
                    "library need the same sensors and actions"
                )


def _sha256_or_empty(path: str) -> str:
    p = Path(path)
    return sha256_of(p) if path and p.exists() else ""
