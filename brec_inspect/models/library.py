"""A skill library: the three recognizers trained on named skills, and the one file they are kept in.

The file (`.brec`) is a zip holding exactly two members: `manifest.json` (format version, skills, channels
and their roles, the fitted scaler, the rate, hyper-parameters, every training file with its sha256, the
brec-inspect version) and `arrays.npz` (the learned numbers: network weights, pattern trees). Nothing in it
is executed or unpickled, so a library from a stranger is as safe to open as a CSV: arrays are read with
`allow_pickle=False` and only numeric dtypes are accepted; every name, shape and type in the manifest is
checked before use, and anything unexpected is refused with a LibraryError saying what and where.
"""

from __future__ import annotations

import dataclasses
import io
import json
import re
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brec_inspect import __version__
from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.fileio import atomic_write_bytes, sha256_of
from brec_inspect.models import defaults
from brec_inspect.models.aann import ERROR_SCALE_QUANTILE, AANNComparison
from brec_inspect.models.base import ProgressFn
from brec_inspect.models.beta import BetaComparison
from brec_inspect.models.network_recognizer import fit_jointly
from brec_inspect.models.s_comparison import DEFAULT_CREATION_THRESHOLD, DEFAULT_ERROR_TOLERANCE, SComparison
from brec_inspect.results import LibrarySummary
from brec_inspect.segmentation.quiet import (
    DEFAULT_QUIET_TOLERANCE,
    DEFAULT_SIDE_QUIET_TOLERANCE,
    default_side_sensors,
    hold_seconds,
    sensor_tolerances,
)
from brec_inspect.stream import DEFAULT_RATE_HZ, ChannelScaler, EventStream, resample

FORMAT = "brec-skill-library"
FORMAT_VERSION = 1
MANIFEST = "manifest.json"
ARRAYS = "arrays.npz"
METHODS: tuple[str, ...] = ("beta", "aann", "s")
"""The recognizers every library holds, in the order `score` returns them by default."""

_RATE_TOLERANCE = 0.02
"""`score` refuses a stream whose rate is further than this fraction from the library's."""
_FIXED_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
"""Zip members get this date, so the same library always gives the same bytes."""
_MAX_MEMBER_BYTES = 1 << 30
"""A member that would unpack to more than this is refused (a library is kilobytes to a few megabytes)."""
_SKILL_NAME = re.compile(r"[^/\\\x00-\x1f]{1,100}")
"""A skill name: 1–100 characters, no slashes or control characters (names become array keys)."""


@dataclass(frozen=True)
class TrainingParams:
    """The hyper-parameters of a library (the `train` command's options).

    hidden / epochs: the β controllers' and AANNs' hidden nodes and training epochs (paper §IV: 5, 100).
    creation_threshold (H) / error_tolerance (σ): S-Comparison's Algorithm 1.
    rate_hz: the library clock; demonstrations and every scored log are resampled to it.
    seed: all random initialisation and shuffling. device: where the networks train ("cpu", "cuda").
    """

    hidden: int = defaults.HIDDEN
    epochs: int = defaults.EPOCHS
    creation_threshold: float = DEFAULT_CREATION_THRESHOLD
    error_tolerance: float = DEFAULT_ERROR_TOLERANCE
    rate_hz: float = DEFAULT_RATE_HZ
    seed: int = 0
    device: str = "cpu"

    def __post_init__(self) -> None:
        if not (isinstance(self.hidden, int) and self.hidden >= 1):
            raise BrecError(f"--hidden must be a whole number >= 1, got {self.hidden!r}")
        if not (isinstance(self.epochs, int) and self.epochs >= 1):
            raise BrecError(f"--epochs must be a whole number >= 1, got {self.epochs!r}")
        if not self.error_tolerance > 0:
            raise BrecError(f"--error-tolerance (σ) must be positive, got {self.error_tolerance}")
        if not np.isfinite(self.creation_threshold):
            raise BrecError(
                f"--creation-threshold (H) must be a finite number, got {self.creation_threshold}"
            )
        if not self.rate_hz > 0:
            raise BrecError(f"--rate must be positive, got {self.rate_hz}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping, where: str) -> TrainingParams:
        fields = {f.name: f.type for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - set(fields))
        if unknown:
            raise LibraryError(f"{where}: bad manifest: unknown training parameters {unknown}")
        kinds = {"hidden": int, "epochs": int, "seed": int, "device": str}
        values = {}
        for name in fields:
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


def default_library_path() -> Path:
    """The library trained on the sample skill demonstrations, shipped in the package."""
    return Path(__file__).resolve().parent.parent / "data" / "default.brec"


class SkillLibrary:
    """Named skills, each learned by all three recognizers, with the scaler and clock they were trained on.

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
        recognizers: Mapping[str, BetaComparison | AANNComparison | SComparison],
        version: str = __version__,
        training_samples: Sequence[int] = (),
        training_activity: Mapping[str, np.ndarray] | None = None,
        sensor_rest: np.ndarray | None = None,
        quiet_hold_s: Sequence[float] | None = None,
        side_sensors: Sequence[str] = (),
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
        """(n_sensors,) what each scaled sensor reads with nothing in sight: its median over all training
        demonstrations (most sensors see nothing most of the time, whatever the skill; an IR sensor's
        noise floor, a range sensor's maximum). Frames where every sensor is near it are *quiet*, see
        `quiet_frames`. None for libraries written before it was stored."""
        self.quiet_hold_s: tuple[float, ...] | None = (
            None if quiet_hold_s is None else tuple(float(h) for h in quiet_hold_s)
        )
        """Per skill, how long (s) its segments may hold a quiet run that follows them: the 90th
        percentile of the quiet runs' lengths in its demonstrations, at the default quiet tolerances
        (brec_inspect.segmentation.quiet). None for libraries written before it was stored."""
        self.side_sensors: tuple[str, ...] = _side_sensors_among(self.sensor_names, side_sensors)
        """The sensors that look sideways: on quiet frames they may read up to the segmentation's
        `side_quiet_tolerance` from rest (brec_inspect.segmentation.quiet). Empty for other robots and
        for libraries written before it was stored."""

    @property
    def channel_names(self) -> tuple[str, ...]:
        return self.sensor_names + self.action_names

    # Training ------------------------------------------------------------------------------------------
    @classmethod
    def train(
        cls,
        demos: Mapping[str, Sequence[EventStream]],
        params: TrainingParams | None = None,
        progress: bool = True,
        scaler: ChannelScaler | None = None,
        side_sensors: Sequence[str] | None = None,
    ) -> SkillLibrary:
        """Learn every skill from its demonstrations (raw units, each on its own clock).

        The demonstrations are resampled to `params.rate_hz`, one ChannelScaler is fitted on all of them
        (paper §IV: everything rescaled to [0, 1]), and the β controllers, AANNs (trained together in one
        batched run) and S pattern libraries are learned from the scaled streams. With `scaler` given
        (to extend an existing library, see `merged`) that scaler is used instead, clipping values outside
        its range, and the demonstrations' channels are put in its order. `side_sensors`: the sensors that
        look sideways (default: `default_side_sensors`, the Khepera's ir0 and ir5 or none).

        Raises:
            LibraryError: no skills, a skill without demonstrations, demonstrations whose channels differ,
                channels that do not fit the given scaler, or side sensors that are not sensor channels.
        """
        params = params or TrainingParams()
        _check_demos(demos)
        if scaler is not None:
            demos = {skill: [_align_to(s, scaler) for s in streams] for skill, streams in demos.items()}
        on_clock = {skill: [resample(s, params.rate_hz) for s in streams] for skill, streams in demos.items()}
        if scaler is None:
            scaler = ChannelScaler.fit([s for streams in on_clock.values() for s in streams])
        scaled = {skill: [scaler.transform(s)[0] for s in streams] for skill, streams in on_clock.items()}
        first = next(iter(demos.values()))[0]
        sides = _side_sensors_among(  # checked before hours of training, not after
            first.sensor_names,
            default_side_sensors(first.sensor_names) if side_sensors is None else side_sensors,
        )
        hyper = {
            "hidden": params.hidden,
            "epochs": params.epochs,
            "seed": params.seed,
            "device": params.device,
        }
        beta, aann = BetaComparison(**hyper), AANNComparison(**hyper)
        s = SComparison(params.creation_threshold, params.error_tolerance)
        with _progress_bars(progress) as bars:
            fit_jointly([beta, aann], scaled, bars("β controllers and AANNs (epochs)", params.epochs))
            s.fit(scaled, bars("S-Comparison pattern libraries (skills)", len(scaled)))
        files = [
            (skill, stream.source.path, _sha256_or_empty(stream.source.path))
            for skill, streams in demos.items()
            for stream in streams
        ]
        samples = [s.n_samples for streams in on_clock.values() for s in streams]
        library = cls(
            tuple(demos), first.sensor_names, first.action_names, scaler, params, files,
            {"beta": beta, "aann": aann, "s": s}, __version__, samples, side_sensors=sides,
        )  # fmt: skip
        library.training_activity = library._activity_on(on_clock)
        sensors = np.vstack([stream.x for streams in scaled.values() for stream in streams])
        library.sensor_rest = np.median(sensors, axis=0)
        library.quiet_hold_s = tuple(
            hold_seconds([library._quiet(stream.x) for stream in scaled[skill]], params.rate_hz)
            for skill in library.skills
        )
        return library

    @property
    def side_mask(self) -> np.ndarray:
        """(n_sensors,) bool: which sensors are side sensors."""
        return np.isin(np.asarray(self.sensor_names, dtype=object), self.side_sensors)

    def _quiet(
        self,
        scaled_x: np.ndarray,
        tolerance: float = DEFAULT_QUIET_TOLERANCE,
        side_tolerance: float = DEFAULT_SIDE_QUIET_TOLERANCE,
    ) -> np.ndarray:
        assert self.sensor_rest is not None
        limits = sensor_tolerances(self.side_mask, tolerance, side_tolerance)
        return np.all(np.abs(scaled_x - self.sensor_rest) <= limits, axis=1)

    def quiet_frames(
        self, stream: EventStream, tolerance: float, side_tolerance: float = DEFAULT_SIDE_QUIET_TOLERANCE
    ) -> np.ndarray | None:
        """Per sample of `stream` (raw units), whether the robot sees nothing: every scaled sensor within
        `tolerance` of its rest level (`sensor_rest`), the side sensors within `side_tolerance`. None
        when the library has no rest level or the tolerance is 0 (the segmentation then treats no frame
        as quiet)."""
        if self.sensor_rest is None or tolerance <= 0:
            return None
        return self._quiet(self.scale(stream)[0].x, tolerance, side_tolerance)

    def _activity_on(self, on_clock: Mapping[str, Sequence[EventStream]]) -> dict[str, np.ndarray]:
        """Mean activity of every skill's model over each skill's demonstrations (sample-weighted)."""
        out = {m: np.full((len(self.skills), len(self.skills)), np.nan) for m in METHODS}
        for i, skill in enumerate(self.skills):
            streams = on_clock.get(skill, ())
            if not streams:
                continue
            scores = [self.score(stream, device=self.params.device) for stream in streams]
            for method in METHODS:
                out[method][i] = np.vstack([sc[method] for sc in scores]).mean(axis=0)
        return out

    def merged(self, other: SkillLibrary) -> SkillLibrary:
        """A library with the skills of both (this one's first), e.g. a base library plus skills a user
        labeled. Every skill's models are independent, so this is sound when both were trained on the
        same channels, scaler, clock and hyper-parameters.

        Raises:
            LibraryError: one line naming what differs, or the skill that is in both.
        """
        if (self.sensor_names, self.action_names) != (other.sensor_names, other.action_names):
            raise LibraryError(
                f"cannot merge skill libraries with different channels: {list(self.channel_names)} vs "
                f"{list(other.channel_names)}"
            )
        if not (
            np.array_equal(self.scaler.low, other.scaler.low)
            and np.array_equal(self.scaler.high, other.scaler.high)
        ):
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
                f"{list(other.side_sensors)}"
            )
        both = sorted(set(self.skills) & set(other.skills))
        if both:
            raise LibraryError(f"cannot merge skill libraries: skill {both[0]!r} is in both")
        skills = self.skills + other.skills
        arrays = {**self.state_arrays(), **other.state_arrays()}
        arrays["aann/error_scale"] = np.concatenate(
            [self.state_arrays()["aann/error_scale"], other.state_arrays()["aann/error_scale"]]
        )
        recognizers = _recognizers_from_arrays(skills, self.action_names, arrays, self.params)
        n_self = len(self.training_samples) == len(self.training_files)
        n_other = len(other.training_samples) == len(other.training_files)
        return SkillLibrary(
            skills, self.sensor_names, self.action_names, self.scaler, self.params,
            self.training_files + other.training_files, recognizers, __version__,
            self.training_samples + other.training_samples if n_self and n_other else (),
            _merged_activity(self.training_activity, other.training_activity, len(self.skills),
                             len(other.skills)),
            _merged_rest(self, other),
            None if self.quiet_hold_s is None or other.quiet_hold_s is None
            else self.quiet_hold_s + other.quiet_hold_s,
            self.side_sensors,
        )  # fmt: skip

    # Scoring -------------------------------------------------------------------------------------------
    def check_compatible(self, stream: EventStream) -> None:
        """Raise LibraryError unless the log has this library's sensor and action channels (any order).

        The message names both channel lists, so the user can see what to `--map`.
        """
        self.align(stream)

    def align(self, stream: EventStream) -> EventStream:
        """The stream with its channels in the library's order (same names and roles required)."""
        if stream.sensor_names == self.sensor_names and stream.action_names == self.action_names:
            return stream
        if set(stream.sensor_names) != set(self.sensor_names) or set(stream.action_names) != set(
            self.action_names
        ):
            raise LibraryError(
                f"{stream.source.path}: the log's channels do not fit the skill library: log has sensors "
                f"{list(stream.sensor_names)} and actions {list(stream.action_names)}, the library was "
                f"trained on sensors {list(self.sensor_names)} and actions {list(self.action_names)} "
                "(rename with --map OLD=NEW or choose channels with --sensors/--actions)"
            )
        xi = [stream.sensor_names.index(n) for n in self.sensor_names]
        yi = [stream.action_names.index(n) for n in self.action_names]
        return dataclasses.replace(
            stream, x=stream.x[:, xi], y=stream.y[:, yi], sensor_names=self.sensor_names,
            action_names=self.action_names,
        )  # fmt: skip

    def scale(self, stream: EventStream) -> tuple[EventStream, int]:
        """The stream aligned to the library's channels and scaled to [0, 1] with its scaler (values
        outside the training range are clipped), and how many values were clipped."""
        return self.scaler.transform(self.align(stream))

    def score(
        self, stream: EventStream, methods: Sequence[str] = METHODS, device: str = "cpu"
    ) -> dict[str, np.ndarray]:
        """Activity levels α_t of every skill: method -> (T, n_skills) in [0, 1], columns in `skills` order.

        `stream` must be on the library clock (`resample(stream, library.params.rate_hz)`), in raw units.

        Raises:
            LibraryError: channels that do not fit, or a stream on another clock.
            BrecError: an unknown method.
        """
        unknown = [m for m in methods if m not in METHODS]
        if unknown:
            raise BrecError(f"unknown recognizer {unknown[0]!r}; choose from {', '.join(METHODS)}")
        rate = stream.rate_hz
        if stream.n_samples >= 2 and abs(rate - self.params.rate_hz) > _RATE_TOLERANCE * self.params.rate_hz:
            raise LibraryError(
                f"{stream.source.path}: the stream runs at {rate:.4g} Hz but the library at "
                f"{self.params.rate_hz:.4g} Hz; resample it first (brec_inspect.stream.resample)"
            )
        scaled, _ = self.scale(stream)
        out: dict[str, np.ndarray] = {}
        for method in methods:
            recognizer = self.recognizers[method]
            if isinstance(recognizer, SComparison):
                out[method] = recognizer.activity(scaled)
            else:
                out[method] = recognizer.activity(scaled, device=device)
        return out

    def summary(self, path: str | Path = "") -> LibrarySummary:
        return LibrarySummary(str(path), self.skills, self.training_files, self.version)

    # The file ------------------------------------------------------------------------------------------
    def manifest(self) -> dict:
        beta = self.recognizers["beta"]
        aann = self.recognizers["aann"]
        s = self.recognizers["s"]
        assert isinstance(beta, BetaComparison) and isinstance(aann, AANNComparison)
        assert isinstance(s, SComparison)
        wheels = None if beta.wheels_ is None else [self.action_names[i] for i in beta.wheels_]
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "brec_inspect_version": self.version,
            "skills": list(self.skills),
            "channels": [{"name": n, "role": "sensor"} for n in self.sensor_names]
            + [{"name": n, "role": "action"} for n in self.action_names],
            "scaler": {
                "low": [float(v) for v in self.scaler.low],
                "high": [float(v) for v in self.scaler.high],
            },
            "rate_hz": float(self.params.rate_hz),
            "params": self.params.to_dict(),
            "recognizers": {
                "beta": {**beta.hyper_parameters(), "turning_rate_wheels": wheels},
                "aann": {**aann.hyper_parameters(), "error_scale_quantile": ERROR_SCALE_QUANTILE},
                "s": {
                    "creation_threshold": s.creation_threshold,
                    "error_tolerance": s.error_tolerance,
                    "patterns": {k: lib.n_patterns for k, lib in zip(s.skills_, s.libraries_, strict=True)},
                },
            },
            "training_files": [
                {"skill": k, "file": f, "sha256": h, **({"samples": n} if n is not None else {})}
                for (k, f, h), n in zip(
                    self.training_files,
                    list(self.training_samples)
                    + [None] * (len(self.training_files) - len(self.training_samples)),
                    strict=True,
                )
            ],
        }

    def state_arrays(self) -> dict[str, np.ndarray]:
        arrays: dict[str, np.ndarray] = {}
        for method in METHODS:
            arrays.update(self.recognizers[method].state_arrays())
        return arrays

    def to_bytes(self) -> bytes:
        manifest = self.manifest()
        arrays = self.state_arrays()
        if self.training_activity is not None:
            arrays |= {f"{CALIBRATION}/{m}": a for m, a in self.training_activity.items()}
        if self.sensor_rest is not None:
            arrays[SENSOR_REST] = self.sensor_rest
        if self.quiet_hold_s is not None:
            arrays[QUIET_HOLD] = np.asarray(self.quiet_hold_s, dtype=np.float64)
        if self.side_sensors:
            arrays[SIDE_SENSORS] = self.side_mask.astype(np.uint8)
        manifest["arrays"] = sorted(arrays)
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(_member(MANIFEST), json.dumps(manifest, indent=1, ensure_ascii=False) + "\n")
            z.writestr(_member(ARRAYS), _npz_bytes(arrays))
        return buffer.getvalue()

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
        path = Path(path)
        where = str(path)
        if not path.is_file():
            raise LibraryError(f"{where}: no such skill library file")
        try:
            with zipfile.ZipFile(path) as z:
                names = z.namelist()
                if len(set(names)) != len(names):
                    raise LibraryError(f"{where}: not a brec-inspect skill library: a member appears twice")
                _check_sizes(z, where, "")
                extra = sorted(set(names) - {MANIFEST, ARRAYS})
                if extra:
                    raise LibraryError(
                        f"{where}: not a brec-inspect skill library: unexpected member {extra[0]!r} "
                        f"(a library holds only {MANIFEST} and {ARRAYS})"
                    )
                for member in (MANIFEST, ARRAYS):
                    if member not in names:
                        raise LibraryError(f"{where}: not a brec-inspect skill library: {member} is missing")
                manifest_bytes = z.read(MANIFEST)
                array_bytes = z.read(ARRAYS)
        except zipfile.BadZipFile as err:
            raise LibraryError(f"{where}: not a brec-inspect skill library (not a zip file: {err})") from err
        manifest = _parse_manifest(manifest_bytes, where)
        arrays = _read_arrays(array_bytes, where)
        return _from_parts(manifest, arrays, where)


# Reading, checked ----------------------------------------------------------------------------------------
def _parse_manifest(data: bytes, where: str) -> dict:
    try:
        manifest = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise LibraryError(f"{where}: bad manifest: {MANIFEST} is not JSON ({err})") from err
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise LibraryError(
            f"{where}: bad manifest: not a brec-inspect skill library (format is not {FORMAT!r})"
        )
    version = manifest.get("format_version")
    if version != FORMAT_VERSION:
        raise LibraryError(
            f"{where}: skill library format version {version!r}; this brec-inspect ({__version__}) reads "
            f"version {FORMAT_VERSION} (retrain it with `brec-inspect train`)"
        )
    _require(manifest, "skills", list, where)
    _require(manifest, "channels", list, where)
    _require(manifest, "scaler", dict, where)
    _require(manifest, "params", dict, where)
    _require(manifest, "recognizers", dict, where)
    _require(manifest, "training_files", list, where)
    _require(manifest, "arrays", list, where)
    skills = manifest["skills"]
    if (
        not skills
        or not all(isinstance(s, str) and _SKILL_NAME.fullmatch(s) for s in skills)
        or len(set(skills)) != len(skills)
    ):
        raise LibraryError(f"{where}: bad manifest: skills must be distinct non-empty names, got {skills!r}")
    for c in manifest["channels"]:
        if not (
            isinstance(c, dict) and isinstance(c.get("name"), str) and c.get("role") in ("sensor", "action")
        ):
            raise LibraryError(f"{where}: bad manifest: channel entry {c!r} needs a name and a role")
    n = len(manifest["channels"])
    for key in ("low", "high"):
        values = manifest["scaler"].get(key)
        if not (isinstance(values, list) and len(values) == n and all(_is_number(v) for v in values)):
            raise LibraryError(f"{where}: bad manifest: scaler {key!r} must be {n} numbers")
    for entry in manifest["training_files"]:
        if not (
            isinstance(entry, dict)
            and all(isinstance(entry.get(k), str) for k in ("skill", "file", "sha256"))
        ):
            raise LibraryError(f"{where}: bad manifest: training file entry {entry!r}")
    if not isinstance(manifest.get("brec_inspect_version", ""), str):
        raise LibraryError(f"{where}: bad manifest: brec_inspect_version is not a string")
    return manifest


def _read_arrays(data: bytes, where: str) -> dict[str, np.ndarray]:
    try:
        npz = np.load(io.BytesIO(data), allow_pickle=False)
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as err:
        raise LibraryError(f"{where}: {ARRAYS} is not a NumPy .npz archive ({err})") from err
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise LibraryError(f"{where}: {ARRAYS} is not a NumPy .npz archive")
    _check_sizes(npz.zip, where, f" in {ARRAYS}")
    arrays = {}
    with npz:
        for name in npz.files:
            try:
                a = npz[name]
            except ValueError as err:  # "Object arrays cannot be loaded when allow_pickle=False"
                raise LibraryError(
                    f"{where}: array {name!r} holds Python objects (pickled data); refused, libraries hold "
                    "only numbers"
                ) from err
            except Exception as err:
                raise LibraryError(f"{where}: array {name!r} cannot be read ({err})") from err
            if a.dtype.kind not in "fiu":
                raise LibraryError(f"{where}: array {name!r} has dtype {a.dtype}; only numbers are accepted")
            arrays[name] = a
    return arrays


def _from_parts(manifest: dict, arrays: dict[str, np.ndarray], where: str) -> SkillLibrary:
    skills = tuple(manifest["skills"])
    channels = manifest["channels"]
    sensors = tuple(c["name"] for c in channels if c["role"] == "sensor")
    actions = tuple(c["name"] for c in channels if c["role"] == "action")
    if not sensors or not actions:
        raise LibraryError(f"{where}: bad manifest: a library needs sensor and action channels")
    params = TrainingParams.from_dict(manifest["params"], where)
    listed = manifest["arrays"]
    missing = sorted(set(listed) - set(arrays))
    if missing:
        raise LibraryError(
            f"{where}: missing array {missing[0]!r} (the manifest lists it, {ARRAYS} lacks it)"
        )
    unlisted = sorted(set(arrays) - set(listed))
    if unlisted:
        raise LibraryError(f"{where}: array {unlisted[0]!r} is not listed in the manifest")
    n_x, n_y = len(sensors), len(actions)
    expected: dict[str, tuple[int | None, ...]] = {"aann/error_scale": (len(skills),)}
    h = params.hidden
    for s in skills:
        expected |= {
            f"beta/{s}/w1": (n_x, h), f"beta/{s}/b1": (h,), f"beta/{s}/w2": (h, n_y), f"beta/{s}/b2": (n_y,),
            f"aann/{s}/w1": (n_x + n_y, h), f"aann/{s}/b1": (h,), f"aann/{s}/w2": (h, n_x + n_y),
            f"aann/{s}/b2": (n_x + n_y,), f"s/{s}/parent": (None,), f"s/{s}/element": (None, n_x + n_y),
        }  # fmt: skip
    for name, shape in expected.items():
        if name not in arrays:
            raise LibraryError(f"{where}: missing array {name!r}")
        got = arrays[name].shape
        if len(got) != len(shape) or any(w is not None and w != g for w, g in zip(shape, got, strict=True)):
            raise LibraryError(f"{where}: array {name!r} has shape {got}, expected {shape}")
        if not np.all(np.isfinite(arrays[name])):
            raise LibraryError(f"{where}: array {name!r} holds NaN or infinite values")
    scaler = ChannelScaler(
        sensors + actions,
        np.asarray(manifest["scaler"]["low"], dtype=np.float64),
        np.asarray(manifest["scaler"]["high"], dtype=np.float64),
    )
    try:
        recognizers = _recognizers_from_arrays(skills, actions, arrays, params)
        for skill, lib in zip(skills, recognizers["s"].libraries_, strict=True):  # type: ignore[union-attr]
            if len(lib.parent) and lib.parent.min() < -1:
                raise BrecError(f"pattern tree of {skill!r} is inconsistent")
    except BrecError as err:
        raise LibraryError(f"{where}: {err}") from err
    training_activity = _read_calibration(arrays, len(skills), where)
    sensor_rest = _read_sensor_rest(arrays, len(sensors), where)
    quiet_hold = _read_quiet_hold(arrays, len(skills), where)
    side = _read_side_sensors(arrays, sensors, where)
    files = tuple((e["skill"], e["file"], e["sha256"]) for e in manifest["training_files"])
    samples = tuple(
        int(e["samples"]) for e in manifest["training_files"] if isinstance(e.get("samples"), int)
    )
    return SkillLibrary(
        skills, sensors, actions, scaler, params, files, recognizers,
        manifest.get("brec_inspect_version", ""), samples if len(samples) == len(files) else (),
        training_activity, sensor_rest, quiet_hold, side,
    )  # fmt: skip


SENSOR_REST = "rest/sensors"
"""Array: the sensors' rest level, `SkillLibrary.sensor_rest` (optional; older files lack it)."""


def _read_sensor_rest(arrays: Mapping[str, np.ndarray], n_sensors: int, where: str) -> np.ndarray | None:
    rest = arrays.get(SENSOR_REST)
    if rest is None:
        return None
    if rest.shape != (n_sensors,):
        raise LibraryError(f"{where}: array {SENSOR_REST!r} has shape {rest.shape}, expected ({n_sensors},)")
    if not np.all(np.isfinite(rest)) or np.any((rest < 0) | (rest > 1)):
        raise LibraryError(f"{where}: array {SENSOR_REST!r} holds values outside [0, 1]")
    return rest.astype(np.float64)


QUIET_HOLD = "rest/hold_s"
"""Array: per skill, how long it may hold a quiet run, `SkillLibrary.quiet_hold_s` (optional)."""


def _read_quiet_hold(arrays: Mapping[str, np.ndarray], n_skills: int, where: str) -> tuple[float, ...] | None:
    hold = arrays.get(QUIET_HOLD)
    if hold is None:
        return None
    if hold.shape != (n_skills,):
        raise LibraryError(f"{where}: array {QUIET_HOLD!r} has shape {hold.shape}, expected ({n_skills},)")
    if not np.all(np.isfinite(hold)) or np.any(hold < 0):
        raise LibraryError(f"{where}: array {QUIET_HOLD!r} must hold durations ≥ 0 s")
    return tuple(float(h) for h in hold)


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


SIDE_SENSORS = "rest/side"
"""Array: 1 for each side sensor, 0 for the others, `SkillLibrary.side_sensors` (optional; written when
there are any)."""


def _read_side_sensors(
    arrays: Mapping[str, np.ndarray], sensors: Sequence[str], where: str
) -> tuple[str, ...]:
    flags = arrays.get(SIDE_SENSORS)
    if flags is None:
        return ()
    if flags.shape != (len(sensors),):
        raise LibraryError(
            f"{where}: array {SIDE_SENSORS!r} has shape {flags.shape}, expected ({len(sensors)},)"
        )
    if not np.all(np.isin(flags, (0, 1))):
        raise LibraryError(f"{where}: array {SIDE_SENSORS!r} must hold 0 or 1 per sensor")
    return tuple(name for name, flag in zip(sensors, flags, strict=True) if flag)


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


CALIBRATION = "calibration"
"""Arrays `calibration/<method>`: the library's training activity (optional; older files lack it)."""


def _read_calibration(
    arrays: Mapping[str, np.ndarray], n_skills: int, where: str
) -> dict[str, np.ndarray] | None:
    names = {m: f"{CALIBRATION}/{m}" for m in METHODS}
    present = [m for m, name in names.items() if name in arrays]
    if not present:
        return None
    if len(present) != len(METHODS):
        missing = sorted(set(METHODS) - set(present))
        raise LibraryError(f"{where}: missing array {names[missing[0]]!r}")
    out = {}
    for method, name in names.items():
        a = arrays[name]
        if a.shape != (n_skills, n_skills):
            raise LibraryError(
                f"{where}: array {name!r} has shape {a.shape}, expected {(n_skills, n_skills)}"
            )
        if np.any(np.isinf(a)) or np.any((a < 0) | (a > 1)):
            raise LibraryError(f"{where}: array {name!r} holds values outside [0, 1]")
        out[method] = a.astype(np.float64)
    return out


def _merged_activity(
    mine: Mapping[str, np.ndarray] | None, theirs: Mapping[str, np.ndarray] | None, n_mine: int, n_theirs: int
) -> dict[str, np.ndarray] | None:
    """Both libraries' training activity on one matrix; the cross terms were never measured (NaN)."""
    if mine is None or theirs is None:
        return None
    n = n_mine + n_theirs
    out = {}
    for method in METHODS:
        m = np.full((n, n), np.nan)
        m[:n_mine, :n_mine] = mine[method]
        m[n_mine:, n_mine:] = theirs[method]
        out[method] = m
    return out


def _recognizers_from_arrays(
    skills: Sequence[str], actions: Sequence[str], arrays: Mapping[str, np.ndarray], params: TrainingParams
) -> dict[str, BetaComparison | AANNComparison | SComparison]:
    net_hyper = {"hidden": params.hidden, "epochs": params.epochs, "seed": params.seed, "device": "cpu"}
    return {
        "beta": BetaComparison.from_state(skills, actions, arrays, **net_hyper),
        "aann": AANNComparison.from_state(skills, arrays, **net_hyper),
        "s": SComparison.from_state(skills, arrays, params.creation_threshold, params.error_tolerance),
    }


def _align_to(stream: EventStream, scaler: ChannelScaler) -> EventStream:
    """The stream's channels in the scaler's order (same names, each keeping its role)."""
    if stream.channel_names == scaler.channel_names:
        return stream
    order = [n for n in scaler.channel_names if n in stream.sensor_names]
    acts = [n for n in scaler.channel_names if n in stream.action_names]
    if (
        tuple(order + acts) != scaler.channel_names
        or len(order) != len(stream.sensor_names)
        or len(acts) != len(stream.action_names)
    ):
        raise LibraryError(
            f"{stream.source.path}: channels {list(stream.channel_names)} do not fit the skill library's "
            f"{list(scaler.channel_names)}"
        )
    return dataclasses.replace(
        stream, x=stream.x[:, [stream.sensor_names.index(n) for n in order]],
        y=stream.y[:, [stream.action_names.index(n) for n in acts]], sensor_names=tuple(order),
        action_names=tuple(acts),
    )  # fmt: skip


def _check_sizes(z: zipfile.ZipFile, where: str, inside: str) -> None:
    for info in z.infolist():
        if info.file_size > _MAX_MEMBER_BYTES:
            raise LibraryError(
                f"{where}: member {info.filename!r}{inside} would unpack to {info.file_size} bytes; refused"
            )


def _require(manifest: dict, key: str, kind: type, where: str) -> None:
    if not isinstance(manifest.get(key), kind):
        raise LibraryError(f"{where}: bad manifest: {key!r} is missing or not a {kind.__name__}")


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and bool(np.isfinite(v))


# Writing ------------------------------------------------------------------------------------------------
def _member(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=_FIXED_ZIP_TIME)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    return info


def _npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """An .npz (a zip of .npy files) with fixed member dates, so the same arrays give the same bytes."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        for name in sorted(arrays):
            npy = io.BytesIO()
            np.lib.format.write_array(npy, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            z.writestr(_member(f"{name}.npy"), npy.getvalue())
    return buffer.getvalue()


def _check_demos(demos: Mapping[str, Sequence[EventStream]]) -> None:
    if not demos:
        raise LibraryError("a skill library needs at least one skill with a demonstration")
    reference: EventStream | None = None
    for skill, streams in demos.items():
        if not isinstance(skill, str) or not _SKILL_NAME.fullmatch(skill):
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


@contextmanager
def _progress_bars(enabled: bool) -> Iterator:
    """Yields make(description, total) -> ProgressFn | None: rich bars on stderr, or nothing."""
    if not enabled:
        yield lambda description, total: None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=Console(stderr=True), transient=False,
    ) as bars:  # fmt: skip

        def make(description: str, total: int) -> ProgressFn:
            task = bars.add_task(description, total=total)

            def update(done: int, _total: int) -> None:
                bars.update(task, completed=done)

            return update

        yield make
