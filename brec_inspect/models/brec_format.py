"""The `.brec` file: how a skill library is written to bytes and read back, refusing anything unexpected.

A `.brec` is a zip holding exactly two members: `manifest.json` (format version, skills, channels and their
roles, the fitted scaler and its kind, the rate, hyper-parameters, every training file with its sha256, the
brec-inspect version) and `arrays.npz` (the learned numbers: network weights, pattern trees,
Context-Comparison's forest, and what the library stores for the calibration and the quiet frames, a
quantile scaler's knots and a scaler's rest anchor). The arrays of an optional recognizer
(brec_inspect.models.registry) may be absent, as in files written before it existed: the library then
goes without it; a file without knots scales min–max, and one without an anchor reads every channel as it
is, as it was trained. Member dates are fixed, so the same library always gives the same bytes.

What reading a `.brec` from anyone guarantees (`read_library`; the limits are in `brec_budget`):
- No code from the file runs: nothing is unpickled (an `.npy` header is parsed with `ast.literal_eval`,
  its dtype must be a plain integer or float of at most 8 bytes, a member without the `.npy` magic is
  refused) and the manifest is plain JSON.
- Memory is bounded before it is used: the file is at most MAX_FILE_BYTES (64 MiB); the zip directories
  are read from their end record and hold at most MAX_MEMBERS entries; members must be stored or deflate
  (no bzip2/lzma, no encryption); the manifest declares at most 4 MiB, and the declared sizes of all
  members, outer and inside `arrays.npz`, together at most MAX_UNPACKED_BYTES (128 MiB), all checked
  before the first byte is unpacked. A member that declares less than it holds stops at its declared size
  and fails its CRC. Each `.npy` declares shape × itemsize equal to its member's size, so a header
  claiming 16 GB, or a truncated array, is refused before anything is allocated.
- Names before contents: exactly `manifest.json` and `arrays.npz`, no duplicates, and every array member
  one that the manifest lists.
- Every number in range: the manifest nests at most 16 levels, its integers have at most 20 digits, no
  NaN or Infinity, every number within ±10^12; rate_hz 0.1–1000 Hz (the same in `params`), hidden 1–1024,
  epochs 1–10^6, σ 10^-9–10^6, H within ±10^6, scaler low ≤ high; at most 256 skills and 1024 channels;
  arrays finite and within ±10^12, of the shapes the skills and channels imply; the AANN error scale
  positive (so activity stays in [0, 1]); each skill's pattern tree at most 200,000 patterns, parents
  before children, patterns at most 2,000 events (recognition time grows with that depth);
  Context-Comparison's forest at most 2,000,000 nodes in 10,000 trees, every child after its parent
  and inside the forest, paths at most 4,096 splits deep (scoring walks each path), split features among
  the features, leaf shares in [0, 1] summing to 1, and a net or a forest, never both; calibration
  in [0, 1], rest and noise levels in [0, 1], holds 0–3600 s; every recognizer setting of the manifest and
  every settings array (Context-Comparison's rate, windows 0.01–3600 s, epochs, copies, seed, stride)
  within the range `brec_budget` states, feature scales positive.
Anything else is a LibraryError of one line naming the file and what is wrong.
"""

from __future__ import annotations

import io
import json
import re
import reprlib
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from brec_inspect import __version__
from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.json_values import is_finite_number
from brec_inspect.models import brec_budget as budget_of
from brec_inspect.models import registry
from brec_inspect.models.training_params import TrainingParams
from brec_inspect.pace_alignment import PaceAlignment
from brec_inspect.scaling import ChannelScaler
from brec_inspect.segmentation.calibration import Calibration
from brec_inspect.sight_alignment import SightAlignment

if TYPE_CHECKING:
    from brec_inspect.models.base import Recognizer
    from brec_inspect.models.library import SkillLibrary

FORMAT = "brec-skill-library"
FORMAT_VERSION = 1
MANIFEST = "manifest.json"
ARRAYS = "arrays.npz"

_FIXED_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
"""Zip members get this date, so the same library always gives the same bytes."""
SKILL_NAME = re.compile(r"[^/\\\x00-\x1f]{1,100}")
"""A skill name: 1–100 characters, no slashes or control characters (names become array keys)."""

CALIBRATION = "calibration"
"""Arrays `calibration/<method>`: the library's training activity (optional; older files lack it)."""
SENSOR_REST = "rest/sensors"
"""Array: the sensors' rest level, `SkillLibrary.sensor_rest` (optional; older files lack it)."""
QUIET_HOLD = "rest/hold_s"
"""Array: per skill, how long it may hold a quiet run, `SkillLibrary.quiet_hold_s` (optional)."""
SEGMENTATION = "segmentation"
"""Manifest section: the calibrated segmentation (`brec_inspect.segmentation.calibration`; optional,
a library without it is not calibrated). The recognizers' arrays do not change with it."""
REST_ALIGNMENT = "rest_alignment"
"""Manifest section {"band": b}: each log's sensors have their rest levels moved onto the library's,
looked for within b of it (`SkillLibrary.rest_alignment`, brec_inspect.rest_alignment; optional, a
library without it reads logs as scaled, as every library written before it did)."""
SIGHT_ALIGNMENT = "sight_alignment"
"""Manifest section {"levels", "quantiles", "floor", "min_values"}: each log's in-sight levels are mapped
onto the library's quantiles (`SkillLibrary.sight_alignment`, brec_inspect.sight_alignment; optional, a
library without it reads them as they are, as every library written before it did)."""
PACE_ALIGNMENT = "pace_alignment"
"""Manifest section {"reference", "moving_floor", "min_frames", "bounds", "tolerance"}: each log's actions
are read at the library's pace (`SkillLibrary.pace_alignment`, brec_inspect.pace_alignment; optional, a
library without it reads them as they are, as every library written before it did)."""
SCALER_KNOTS = "scaler/knots"
"""Array: the quantile scaler's knots (n_channels × knots); libraries without it scale min–max."""
SCALER_ANCHOR = "scaler/anchor"
"""Array: the scaler's rest anchor (3 × n_channels: orientation, rest, band; `ChannelScaler.anchor`);
libraries without it scale every channel as it is."""
SENSOR_NOISE = "rest/noise"
"""Array: the sensors' noise level round their rest, `SkillLibrary.sensor_noise` (optional)."""
SIDE_SENSORS = "rest/side"
"""Array: 1 for each side sensor, 0 for the others, `SkillLibrary.side_sensors` (optional; written when
there are any)."""


@dataclass(frozen=True)
class LibraryContents:
    """Everything a `.brec` file holds, checked: the arguments of `SkillLibrary(...)`, by name."""

    skills: tuple[str, ...]
    sensor_names: tuple[str, ...]
    action_names: tuple[str, ...]
    scaler: ChannelScaler
    params: TrainingParams
    training_files: tuple[tuple[str, str, str], ...]
    recognizers: dict[str, Recognizer]
    version: str
    training_samples: tuple[int, ...]
    training_activity: dict[str, np.ndarray] | None
    sensor_rest: np.ndarray | None
    quiet_hold_s: tuple[float, ...] | None
    side_sensors: tuple[str, ...]
    calibration: Calibration | None = None
    sensor_noise: np.ndarray | None = None
    rest_alignment: float | None = None
    sight_alignment: SightAlignment | None = None
    pace_alignment: PaceAlignment | None = None

    def as_arguments(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


# Writing ------------------------------------------------------------------------------------------------
def manifest_of(library: SkillLibrary) -> dict:
    """The manifest `library_bytes` writes (without its "arrays" list)."""
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "brec_inspect_version": library.version,
        "skills": list(library.skills),
        "channels": [{"name": n, "role": "sensor"} for n in library.sensor_names]
        + [{"name": n, "role": "action"} for n in library.action_names],
        "scaler": {
            "low": [float(v) for v in library.scaler.low],
            "high": [float(v) for v in library.scaler.high],
            "kind": "quantile" if library.scaler.is_quantile else "min-max",
        },
        "rate_hz": float(library.params.rate_hz),
        "params": library.params.to_dict(),
        "recognizers": {name: library.recognizers[name].manifest_entry() for name in library.methods},
        "training_files": [
            {"skill": k, "file": f, "sha256": h, **({"samples": n} if n is not None else {})}
            for (k, f, h), n in zip(
                library.training_files,
                list(library.training_samples)
                + [None] * (len(library.training_files) - len(library.training_samples)),
                strict=True,
            )
        ],
    }


def library_bytes(library: SkillLibrary) -> bytes:
    """The `.brec` file of a library: the same library always gives the same bytes."""
    manifest = manifest_of(library)
    arrays = library.state_arrays()
    if library.training_activity is not None:
        arrays |= {f"{CALIBRATION}/{m}": a for m, a in library.training_activity.items()}
    if library.sensor_rest is not None:
        arrays[SENSOR_REST] = library.sensor_rest
    if library.quiet_hold_s is not None:
        arrays[QUIET_HOLD] = np.asarray(library.quiet_hold_s, dtype=np.float64)
    if library.side_sensors:
        arrays[SIDE_SENSORS] = library.side_mask.astype(np.uint8)
    if library.sensor_noise is not None:
        arrays[SENSOR_NOISE] = library.sensor_noise
    if library.scaler.knots is not None:
        arrays[SCALER_KNOTS] = library.scaler.knots
    if library.scaler.anchor is not None:
        arrays[SCALER_ANCHOR] = library.scaler.anchor
    manifest["arrays"] = sorted(arrays)
    if library.calibration is not None:
        manifest[SEGMENTATION] = library.calibration.to_dict()
    if library.rest_alignment is not None:
        manifest[REST_ALIGNMENT] = {"band": library.rest_alignment}
    if library.sight_alignment is not None:
        manifest[SIGHT_ALIGNMENT] = library.sight_alignment.to_dict()
    if library.pace_alignment is not None:
        manifest[PACE_ALIGNMENT] = library.pace_alignment.to_dict()
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(_member(MANIFEST), json.dumps(manifest, indent=1, ensure_ascii=False) + "\n")
        z.writestr(_member(ARRAYS), _npz_bytes(arrays))
    return buffer.getvalue()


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


# Reading, checked ----------------------------------------------------------------------------------------
def read_library(path: str | Path) -> LibraryContents:
    """Read a `.brec` file, refusing anything that is not exactly what `library_bytes` writes, within the
    budgets of `brec_budget` (checked on what the file declares, before anything is unpacked).

    Raises:
        LibraryError: not a zip, unexpected or missing members, a member or the whole past its budget,
            encrypted or unknown-compression members, a bad manifest, a wrong format version, a number out
            of its range, arrays that are not plain numbers, missing or mis-shaped arrays.
    """
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise LibraryError(f"{where}: no such skill library file")
    budget = budget_of.Budget(where)
    with budget_of.open_zip(path, where) as z:
        names = z.namelist()
        if len(set(names)) != len(names):
            raise LibraryError(f"{where}: not a brec-inspect skill library: a member appears twice")
        extra = sorted(set(names) - {MANIFEST, ARRAYS})
        if extra:
            raise LibraryError(
                f"{where}: not a brec-inspect skill library: unexpected member {extra[0]!r} "
                f"(a library holds only {MANIFEST} and {ARRAYS})"
            )
        for member in (MANIFEST, ARRAYS):
            if member not in names:
                raise LibraryError(f"{where}: not a brec-inspect skill library: {member} is missing")
        budget_of.take_declared(z, budget, {MANIFEST: budget_of.MAX_MANIFEST_BYTES})
        manifest = _parse_manifest(budget_of.read_member(z, MANIFEST, where), where)
        array_bytes = budget_of.read_member(z, ARRAYS, where)
    arrays = budget_of.read_arrays(array_bytes, manifest["arrays"], where, budget)
    return _from_parts(manifest, arrays, where)


def _parse_manifest(data: bytes, where: str) -> dict:
    manifest = budget_of.parse_manifest_json(data, where)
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
        or not all(isinstance(s, str) and SKILL_NAME.fullmatch(s) for s in skills)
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
        if not (isinstance(values, list) and len(values) == n and all(is_finite_number(v) for v in values)):
            raise LibraryError(f"{where}: bad manifest: scaler {key!r} must be {n} numbers")
    for entry in manifest["training_files"]:
        if not (
            isinstance(entry, dict)
            and all(isinstance(entry.get(k), str) for k in ("skill", "file", "sha256"))
        ):
            raise LibraryError(f"{where}: bad manifest: training file entry {entry!r}")
    if not isinstance(manifest.get("brec_inspect_version", ""), str):
        raise LibraryError(f"{where}: bad manifest: brec_inspect_version is not a string")
    if not all(isinstance(name, str) for name in manifest["arrays"]):
        raise LibraryError(f"{where}: bad manifest: 'arrays' must list array names")
    budget_of.check_manifest_ranges(manifest, where)
    return manifest


def _from_parts(manifest: dict, arrays: dict[str, np.ndarray], where: str) -> LibraryContents:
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
    methods = registry.held(arrays)
    expected = registry.array_shapes(skills, len(sensors), len(actions), params, methods)
    later = registry.later_arrays(methods, skills)
    for name, shape in expected.items():
        if name not in arrays and name in later:
            continue  # a file written before this array existed
        if name not in arrays:
            raise LibraryError(f"{where}: missing array {name!r}")
        got = arrays[name].shape
        if len(got) != len(shape) or any(w is not None and w != g for w, g in zip(shape, got, strict=True)):
            raise LibraryError(f"{where}: array {name!r} has shape {got}, expected {shape}")
        if not np.all(np.isfinite(arrays[name])):
            raise LibraryError(f"{where}: array {name!r} holds NaN or infinite values")
    if "aann/error_scale" in arrays:
        budget_of.check_error_scale(arrays["aann/error_scale"], where)
    budget_of.check_state_ranges(arrays, where)
    for s in skills:
        if f"s/{s}/parent" in arrays:
            budget_of.check_pattern_tree(arrays[f"s/{s}/parent"], s, where)
    scaler = _read_scaler(manifest["scaler"], arrays, sensors + actions, where)
    try:
        recognizers = registry.restored(skills, actions, arrays, params, methods)
    except BrecError as err:
        raise LibraryError(f"{where}: {err}") from err
    training_activity = _read_calibration(arrays, len(skills), methods, where)
    sensor_rest = _read_sensor_rest(arrays, len(sensors), where)
    quiet_hold = _read_quiet_hold(arrays, len(skills), where)
    side = _read_side_sensors(arrays, sensors, where)
    noise = _read_sensor_rest(arrays, len(sensors), where, SENSOR_NOISE)
    calibration = None
    if SEGMENTATION in manifest:
        try:
            calibration = Calibration.from_dict(manifest[SEGMENTATION], "bad manifest")
        except BrecError as err:
            raise LibraryError(f"{where}: {err}") from err
    files = tuple((e["skill"], e["file"], e["sha256"]) for e in manifest["training_files"])
    samples = tuple(
        int(e["samples"]) for e in manifest["training_files"] if isinstance(e.get("samples"), int)
    )
    return LibraryContents(
        skills, sensors, actions, scaler, params, files, recognizers,
        manifest.get("brec_inspect_version", ""), samples if len(samples) == len(files) else (),
        training_activity, sensor_rest, quiet_hold, side, calibration, noise,
        _read_rest_alignment(manifest, where), _read_sight_alignment(manifest, sensor_rest, where),
        _read_pace_alignment(manifest, where),
    )  # fmt: skip


def _read_rest_alignment(manifest: Mapping, where: str) -> float | None:
    """The rest alignment's band, a number in (0, 1]; None where the manifest has no such section."""
    if REST_ALIGNMENT not in manifest:
        return None
    entry = manifest[REST_ALIGNMENT]
    band = entry.get("band") if isinstance(entry, dict) else None
    if not (is_finite_number(band) and 0.0 < band <= 1.0):
        raise LibraryError(
            f'{where}: bad manifest: {REST_ALIGNMENT} must be {{"band": a number in (0, 1]}}, '
            f"got {reprlib.repr(entry)}"
        )
    return float(band)


def _read_sight_alignment(manifest: Mapping, rest: np.ndarray | None, where: str) -> SightAlignment | None:
    """The sight alignment; None where the manifest has no such section. It reads signals from the rest
    level, so a file with one and without `rest/sensors` is refused."""
    if SIGHT_ALIGNMENT not in manifest:
        return None
    try:
        alignment = SightAlignment.from_dict(manifest[SIGHT_ALIGNMENT])
    except BrecError as err:
        raise LibraryError(f"{where}: bad manifest: {err}") from err
    if rest is None:
        raise LibraryError(f"{where}: bad manifest: {SIGHT_ALIGNMENT} without the array {SENSOR_REST!r}")
    return alignment


def _read_pace_alignment(manifest: Mapping, where: str) -> PaceAlignment | None:
    """The pace alignment; None where the manifest has no such section."""
    if PACE_ALIGNMENT not in manifest:
        return None
    try:
        return PaceAlignment.from_dict(manifest[PACE_ALIGNMENT])
    except BrecError as err:
        raise LibraryError(f"{where}: bad manifest: {err}") from err


def _read_scaler(
    entry: Mapping, arrays: Mapping[str, np.ndarray], channels: tuple[str, ...], where: str
) -> ChannelScaler:
    """The scaler: min–max from the manifest's low and high, quantile where the knots are stored,
    anchored at rest where the anchor is."""
    knots = arrays.get(SCALER_KNOTS)
    if knots is not None and (knots.ndim != 2 or knots.shape[0] != len(channels) or knots.shape[1] < 2):
        raise LibraryError(f"{where}: array {SCALER_KNOTS!r} has shape {knots.shape}, not (channels, knots)")
    anchor = arrays.get(SCALER_ANCHOR)
    kind = "min-max" if knots is None else "quantile"
    if entry.get("kind", kind) != kind:  # older files do not say; the knots decide
        raise LibraryError(
            f"{where}: bad manifest: scaler kind {entry['kind']!r}, but the arrays hold a {kind} scaler"
        )
    try:
        return ChannelScaler(
            channels,
            np.asarray(entry["low"], dtype=np.float64),
            np.asarray(entry["high"], dtype=np.float64),
            None if knots is None else np.asarray(knots, dtype=np.float64),
            None if anchor is None else np.asarray(anchor, dtype=np.float64),
        )
    except BrecError as err:
        raise LibraryError(f"{where}: {err}") from err


def _read_sensor_rest(
    arrays: Mapping[str, np.ndarray], n_sensors: int, where: str, name: str = SENSOR_REST
) -> np.ndarray | None:
    """A per-sensor level in scaled units (the rest level, the noise level), or None where absent."""
    rest = arrays.get(name)
    if rest is None:
        return None
    if rest.shape != (n_sensors,):
        raise LibraryError(f"{where}: array {name!r} has shape {rest.shape}, expected ({n_sensors},)")
    if not np.all(np.isfinite(rest)) or np.any((rest < 0) | (rest > 1)):
        raise LibraryError(f"{where}: array {name!r} holds values outside [0, 1]")
    return rest.astype(np.float64)


def _read_quiet_hold(arrays: Mapping[str, np.ndarray], n_skills: int, where: str) -> tuple[float, ...] | None:
    hold = arrays.get(QUIET_HOLD)
    if hold is None:
        return None
    if hold.shape != (n_skills,):
        raise LibraryError(f"{where}: array {QUIET_HOLD!r} has shape {hold.shape}, expected ({n_skills},)")
    low, high = budget_of.HOLD_S_RANGE
    if not np.all(np.isfinite(hold)) or np.any(hold < low):
        raise LibraryError(f"{where}: array {QUIET_HOLD!r} must hold durations ≥ 0 s")
    if np.any(hold > high):
        raise LibraryError(f"{where}: array {QUIET_HOLD!r} holds {float(hold.max()):g} s, above {high:g} s")
    return tuple(float(h) for h in hold)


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


def _read_calibration(
    arrays: Mapping[str, np.ndarray], n_skills: int, methods: Sequence[str], where: str
) -> dict[str, np.ndarray] | None:
    """The training activity of every recognizer `methods` names (the ones the file holds), or None."""
    names = {m: f"{CALIBRATION}/{m}" for m in methods}
    present = [m for m, name in names.items() if name in arrays]
    if not present:
        return None
    if len(present) != len(names):
        missing = sorted(set(names) - set(present))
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


def _require(manifest: dict, key: str, kind: type, where: str) -> None:
    if not isinstance(manifest.get(key), kind):
        raise LibraryError(f"{where}: bad manifest: {key!r} is missing or not a {kind.__name__}")
