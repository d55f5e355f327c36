"""The budgets of an untrusted `.brec` file, and the bounded readers that enforce them.

Every limit here is checked on what a file declares (zip directory entries, `.npy` headers, manifest
values) before the thing it describes is decompressed or allocated, so a library of a few kilobytes cannot
make brec-inspect allocate gigabytes or compute for minutes. `brec_format` reads every `.brec` through
these functions; its docstring states the guarantees.
"""

from __future__ import annotations

import ast
import io
import json
import math
import struct
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from brec_inspect.errors import LibraryError

MAX_FILE_BYTES = 64 << 20
"""The `.brec` file on disk (the shipped library is about 100 KB)."""
MAX_UNPACKED_BYTES = 256 << 20
"""All members together once unpacked: the two outer members plus every array inside `arrays.npz`."""
MAX_MANIFEST_BYTES = 4 << 20
MAX_MEMBERS = 4096
"""Entries of a zip directory (the outer zip or `arrays.npz`)."""
MAX_JSON_DEPTH = 16
"""Nesting of the manifest (the real one nests 4 deep)."""
MAX_INTEGER_DIGITS = 20
MAX_ABS_VALUE = 1e12
"""Every number in the manifest and in every array lies within ±this (weights, scaler ranges, patterns)."""
MAX_SKILLS = 256
MAX_CHANNELS = 1024
RATE_HZ_RANGE = (0.1, 1000.0)
"""The library clock: every scored log is resampled to it, so it bounds the work per second of log."""
HIDDEN_RANGE = (1, 1024)
EPOCHS_RANGE = (1, 1_000_000)
ERROR_TOLERANCE_RANGE = (1e-9, 1e6)
CREATION_THRESHOLD_RANGE = (-1e6, 1e6)
BATCH_SIZE_RANGE = (1, 1_000_000)
LEARNING_RATE_RANGE = (1e-12, 10.0)
QUANTILE_RANGE = (0.0, 1.0)
COPIES_RANGE = (1, 1024)
STRIDE_RANGE = (1, 1024)
MEMBERS_RANGE = (1, 1024)
"""Members of Context-Comparison's ensemble: nets (the manifest's record; the arrays hold them), or the
augmentation draws a forest's trees were grown on (`context/forest/members`)."""
SEED_RANGE = (0, 2**64 - 1)
SCALE_S_RANGE = (0.01, 3600.0)
"""Context-Comparison's window lengths (s): the feature windows are scale × rate samples long."""
SIGHT_LEVEL_RANGE = (0.0, 1.0)
"""Context-Comparison's sight levels: distances from a sensor's rest level, in scaled units."""
TREES_RANGE = (1, 10_000)
"""Trees of Context-Comparison's forest (brec_inspect.models.forest.MAX_TREES; its nodes: MAX_NODES)."""
LEAVES_RANGE = (2, 1_000_000)
MIN_LEAF_RANGE = (1, 1_000_000)
HOLD_S_RANGE = (0.0, 3600.0)
"""A skill's quiet hold (s; `rest/hold_s`, checked where it is read)."""
RECOGNIZER_RANGES: dict[str, tuple[float, float]] = {
    "hidden": HIDDEN_RANGE, "epochs": EPOCHS_RANGE, "seed": SEED_RANGE, "batch_size": BATCH_SIZE_RANGE,
    "learning_rate": LEARNING_RATE_RANGE, "error_scale_quantile": QUANTILE_RANGE,
    "creation_threshold": CREATION_THRESHOLD_RANGE, "error_tolerance": ERROR_TOLERANCE_RANGE,
    "copies": COPIES_RANGE, "stride": STRIDE_RANGE, "scales_s": SCALE_S_RANGE,
    "sight_levels": SIGHT_LEVEL_RANGE, "members": MEMBERS_RANGE, "coupling_level": SIGHT_LEVEL_RANGE,
    "trees": TREES_RANGE, "leaves": LEAVES_RANGE, "min_leaf": MIN_LEAF_RANGE,
}  # fmt: skip
"""The numbers of each recognizer's manifest entry (`recognizers.<name>.<key>`, lists element-wise)."""
STATE_RANGES: dict[str, tuple[float, float]] = {
    "context/rate_hz": RATE_HZ_RANGE, "context/scales_s": SCALE_S_RANGE,
    "context/sight_levels": SIGHT_LEVEL_RANGE, "context/coupling_level": SIGHT_LEVEL_RANGE,
}  # fmt: skip
"""Arrays whose every value is a setting with a range of its own (beyond ±MAX_ABS_VALUE)."""
CONTEXT_SETTINGS = (("epochs", EPOCHS_RANGE), ("copies", COPIES_RANGE), ("seed", SEED_RANGE),
                    ("stride", STRIDE_RANGE))  # fmt: skip
"""`context/settings`, in its order: whole numbers."""
FOREST_SETTINGS = (("leaves", LEAVES_RANGE), ("min_leaf", MIN_LEAF_RANGE))
"""`context/forest/settings`, in its order: whole numbers."""
FOREST_MEMBERS = (("members", MEMBERS_RANGE),)
"""`context/forest/members`: a whole number (at most the forest's trees, checked where it is read)."""
MAX_PATTERNS = 200_000
"""Patterns of one skill's S-Comparison tree (the shipped library has at most about 1,000)."""
MAX_PATTERN_DEPTH = 2_000
"""Longest pattern: recognition works one tree level at a time (the shipped library's is 57; a
demonstration of N samples makes patterns of at most about sqrt(2N) events)."""
NAN_ALLOWED = ("calibration/",)
"""Arrays that may hold NaN: a merged library's training activity between skills never trained together."""
_METHODS = {zipfile.ZIP_STORED: "stored", zipfile.ZIP_DEFLATED: "deflate"}
_NUMERIC_KINDS = "fiu"


class Budget:
    """What one file may still unpack: every declared member size is taken from it before reading."""

    def __init__(self, where: str, total: int = MAX_UNPACKED_BYTES) -> None:
        self.where = where
        self.left = total

    def take(self, size: int, what: str) -> None:
        if size > self.left:
            raise LibraryError(
                f"{self.where}: {what} would unpack to {size} bytes, past the library budget of "
                f"{MAX_UNPACKED_BYTES >> 20} MiB for all members together; refused"
            )
        self.left -= size


def open_zip(source: Path | bytes, where: str, inside: str = "") -> zipfile.ZipFile:
    """A zip whose directory is checked before zipfile parses it: its size on disk, entry count, no zip64
    beyond the limits, and then every entry's compression (stored or deflate) and encryption flag."""
    data_len = source.stat().st_size if isinstance(source, Path) else len(source)
    if isinstance(source, Path) and data_len > MAX_FILE_BYTES:
        raise LibraryError(
            f"{where}: {data_len} bytes; a skill library is at most {MAX_FILE_BYTES >> 20} MiB"
        )
    tail = _tail(source, data_len)
    at = tail.rfind(b"PK\x05\x06")
    if at < 0 or at + 22 > len(tail):
        raise LibraryError(f"{where}: not a brec-inspect skill library{inside} (not a zip file)")
    entries, directory_bytes = struct.unpack_from("<HI", tail, at + 10)
    if entries > MAX_MEMBERS or directory_bytes > MAX_MEMBERS * 1024:
        raise LibraryError(f"{where}{inside}: a zip directory of {entries} entries; refused")
    try:
        z = zipfile.ZipFile(source if isinstance(source, Path) else io.BytesIO(source))
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as err:
        raise LibraryError(
            f"{where}: not a brec-inspect skill library{inside} (not a zip file: {err})"
        ) from err
    infos = z.infolist()
    if len(infos) > MAX_MEMBERS:
        z.close()
        raise LibraryError(f"{where}{inside}: a zip directory of {len(infos)} entries; refused")
    for info in infos:
        problem = None
        if info.flag_bits & 0x1:
            problem = "is encrypted"
        elif info.compress_type not in _METHODS:
            problem = f"uses compression method {info.compress_type} (a library uses stored or deflate)"
        if problem:
            z.close()
            raise LibraryError(f"{where}: member {info.filename!r}{inside} {problem}; refused")
    return z


def _tail(source: Path | bytes, size: int) -> bytes:
    span = min(size, 22 + 0xFFFF)
    if isinstance(source, bytes):
        return source[size - span :]
    with source.open("rb") as f:
        f.seek(size - span)
        return f.read(span)


def take_declared(z: zipfile.ZipFile, budget: Budget, limits: Mapping[str, int], inside: str = "") -> None:
    """Every member's declared unpacked size, within its own limit and taken from the budget, before any
    member is read."""
    for info in z.infolist():
        limit = limits.get(info.filename, MAX_UNPACKED_BYTES)
        if info.file_size > limit:
            raise LibraryError(
                f"{budget.where}: member {info.filename!r}{inside} would unpack to {info.file_size} bytes "
                f"(at most {limit} for it); refused"
            )
        budget.take(info.file_size, f"member {info.filename!r}{inside}")


def read_member(z: zipfile.ZipFile, name: str, where: str, inside: str = "") -> bytes:
    """A member's bytes: zipfile stops at the declared size (checked by `take_declared`) and verifies the
    CRC, so a member that lies about its size is an error, never more memory."""
    info = z.getinfo(name)
    try:
        with z.open(info) as f:
            return f.read(info.file_size + 1)
    except Exception as err:  # BadZipFile (CRC), zlib.error (a damaged deflate stream), EOFError, ...
        raise LibraryError(f"{where}: member {name!r}{inside} cannot be unpacked ({err})") from err


def parse_manifest_json(data: bytes, where: str) -> dict:
    """The manifest as JSON with bounds: no NaN/Infinity, integers of at most 20 digits, nesting within
    MAX_JSON_DEPTH."""

    def bounded_int(text: str) -> int:
        if len(text.lstrip("-")) > MAX_INTEGER_DIGITS:
            raise LibraryError(f"{where}: bad manifest: an integer of {len(text)} digits; refused")
        return int(text)

    def no_constant(text: str) -> float:
        raise LibraryError(f"{where}: bad manifest: {text} is not a number a library may hold")

    try:
        manifest = json.loads(data.decode("utf-8"), parse_int=bounded_int, parse_constant=no_constant)
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise LibraryError(f"{where}: bad manifest: manifest.json is not JSON ({err})") from err
    except RecursionError as err:
        raise LibraryError(f"{where}: bad manifest: nested deeper than {MAX_JSON_DEPTH} levels") from err
    _check_values(manifest, where, 1)
    return manifest


def _check_values(value: object, where: str, depth: int) -> None:
    if depth > MAX_JSON_DEPTH:
        raise LibraryError(f"{where}: bad manifest: nested deeper than {MAX_JSON_DEPTH} levels")
    if isinstance(value, dict):
        for v in value.values():
            _check_values(v, where, depth + 1)
    elif isinstance(value, list):
        for v in value:
            _check_values(v, where, depth + 1)
    elif isinstance(value, float | int) and not isinstance(value, bool) and not abs(value) <= MAX_ABS_VALUE:
        raise LibraryError(f"{where}: bad manifest: the number {value:g} is outside ±{MAX_ABS_VALUE:g}")


def check_manifest_ranges(manifest: Mapping, where: str) -> None:
    """The manifest's numbers within their stated ranges (types are checked by the reader)."""
    params = manifest.get("params", {})
    _in_range(params.get("rate_hz"), RATE_HZ_RANGE, "rate_hz", where)
    if manifest.get("rate_hz", params.get("rate_hz")) != params.get("rate_hz"):
        raise LibraryError(f"{where}: bad manifest: rate_hz differs from params.rate_hz")
    _in_range(params.get("hidden"), HIDDEN_RANGE, "hidden", where)
    _in_range(params.get("epochs"), EPOCHS_RANGE, "epochs", where)
    _in_range(params.get("error_tolerance"), ERROR_TOLERANCE_RANGE, "error_tolerance", where)
    _in_range(params.get("creation_threshold"), CREATION_THRESHOLD_RANGE, "creation_threshold", where)
    seed = params.get("seed")
    if isinstance(seed, int) and not 0 <= seed < 1 << 64:
        raise LibraryError(f"{where}: bad manifest: seed {seed} is outside 0 … 2^64")
    for key, count, limit in (("skills", len(manifest.get("skills", ())), MAX_SKILLS),
                              ("channels", len(manifest.get("channels", ())), MAX_CHANNELS)):  # fmt: skip
        if count > limit:
            raise LibraryError(f"{where}: bad manifest: {count} {key}; a library holds at most {limit}")
    recognizers = manifest.get("recognizers", {})
    for method, entry in recognizers.items() if isinstance(recognizers, dict) else ():
        for key, value in entry.items() if isinstance(entry, dict) else ():
            bounds = RECOGNIZER_RANGES.get(key)
            for v in value if isinstance(value, list) else [value]:
                if bounds is not None:
                    _in_range(v, bounds, f"recognizers.{method}.{key}", where, "setting")
            if key == "patterns" and isinstance(value, dict):
                for skill, n in value.items():
                    _in_range(n, (0, MAX_PATTERNS), f"recognizers.{method}.patterns.{skill}", where, "count")
    scaler = manifest.get("scaler", {})
    low, high = scaler.get("low"), scaler.get("high")
    if isinstance(low, list) and isinstance(high, list) and len(low) == len(high):
        for j, (lo, hi) in enumerate(zip(low, high, strict=True)):
            if isinstance(lo, int | float) and isinstance(hi, int | float) and lo > hi:
                raise LibraryError(
                    f"{where}: bad manifest: scaler channel {j} has low {lo:g} above high {hi:g}"
                )


def _in_range(
    value: object, bounds: tuple[float, float], name: str, where: str, what: str = "training parameter"
) -> None:
    if isinstance(value, int | float) and not isinstance(value, bool):
        low, high = bounds
        if not (math.isfinite(value) and low <= value <= high):
            raise LibraryError(
                f"{where}: bad manifest: {what} {name!r} is {value:g}, outside {low:g} … {high:g}"
            )


def check_state_ranges(arrays: Mapping[str, np.ndarray], where: str) -> None:
    """The arrays that hold settings (rates, window lengths, holds, Context-Comparison's epochs, copies,
    seed and stride, its forest's leaves and frames per leaf) within their ranges, and feature scales
    positive: each bounds the work or the value range of scoring."""
    for name, (low, high) in STATE_RANGES.items():
        values = arrays.get(name)
        if values is not None and values.size and not (values.min() >= low and values.max() <= high):
            bad = float(values.max() if values.max() > high else values.min())
            raise LibraryError(f"{where}: array {name!r} holds {bad:g}, outside {low:g} … {high:g}")
    for name, layout in (
        ("context/settings", CONTEXT_SETTINGS),
        ("context/forest/settings", FOREST_SETTINGS),
        ("context/forest/members", FOREST_MEMBERS),
    ):
        settings = arrays.get(name)
        if settings is None or settings.size != len(layout):
            continue  # absent, or of a shape the reader refuses
        for value, (key, (low, high)) in zip(settings.reshape(-1).tolist(), layout, strict=True):
            if not (value == int(value) and low <= value <= high):
                raise LibraryError(
                    f"{where}: array {name!r} gives {key} {value:g}, not a whole number in {low:g} … {high:g}"
                )
    scale = arrays.get("context/feature_scale")
    if scale is not None and scale.size and not np.all(scale > 0):
        raise LibraryError(f"{where}: array 'context/feature_scale' must hold positive numbers")


def read_arrays(data: bytes, listed: Iterable[str], where: str, budget: Budget) -> dict[str, np.ndarray]:
    """The arrays of `arrays.npz`: member names checked against the manifest's list, then each `.npy`
    header parsed as a literal (never evaluated) and its shape × itemsize checked against the member's
    declared size and the budget before the array is read; numbers only, finite, within ±MAX_ABS_VALUE."""
    inside = " in arrays.npz"
    wanted = {f"{name}.npy": name for name in listed}
    with open_zip(data, where, inside) as z:
        names = z.namelist()
        if len(set(names)) != len(names):
            raise LibraryError(f"{where}: a member{inside} appears twice")
        for member in names:
            if member not in wanted:
                raise LibraryError(f"{where}: member {member!r}{inside} is not an array the manifest lists")
        take_declared(z, budget, {}, inside)
        return {wanted[member]: _npy(read_member(z, member, where, inside), wanted[member], where)
                for member in names}  # fmt: skip


def _npy(raw: bytes, name: str, where: str) -> np.ndarray:
    what = f"{where}: array {name!r}"
    if not raw.startswith(b"\x93NUMPY") or len(raw) < 10:
        raise LibraryError(
            f"{what} is not a NumPy .npy array (no .npy magic: pickled or other data); refused"
        )
    major = raw[6]
    if major == 1:
        (header_len,), start = struct.unpack_from("<H", raw, 8), 10
    elif major in (2, 3):
        (header_len,), start = struct.unpack_from("<I", raw, 8), 12
    else:
        raise LibraryError(f"{what}: .npy version {major} is not one NumPy writes")
    if header_len > 4096 or start + header_len > len(raw):
        raise LibraryError(f"{what}: .npy header is truncated or oversized")
    header_text = raw[start : start + header_len].decode("latin1")
    try:
        header = ast.literal_eval(header_text)
    except (ValueError, SyntaxError, MemoryError, RecursionError) as err:
        raise LibraryError(
            f"{what}: .npy header is not a plain literal (it holds code or garbage); refused"
        ) from err
    if not (isinstance(header, dict) and set(header) == {"descr", "fortran_order", "shape"}):
        raise LibraryError(f"{what}: .npy header must hold descr, fortran_order and shape")
    descr, fortran, shape = header["descr"], header["fortran_order"], header["shape"]
    if not (isinstance(shape, tuple) and all(isinstance(n, int) and 0 <= n < 1 << 40 for n in shape)):
        raise LibraryError(f"{what}: .npy shape {shape!r} is not a shape")
    if not isinstance(descr, str) or not isinstance(fortran, bool):
        raise LibraryError(f"{what}: .npy header holds a dtype NumPy cannot use for numbers")
    try:
        dtype = np.dtype(descr)
    except TypeError as err:
        raise LibraryError(f"{what}: .npy dtype {descr!r} is not a NumPy dtype") from err
    if dtype.kind not in _NUMERIC_KINDS or dtype.hasobject or dtype.itemsize > 8:
        raise LibraryError(f"{what} has dtype {dtype}; only numbers are accepted (no Python objects)")
    count = math.prod(shape)
    body = len(raw) - start - header_len
    if count * dtype.itemsize != body:
        raise LibraryError(
            f"{what}: the .npy header declares {shape} of {dtype} ({count * dtype.itemsize} bytes), the "
            f"member holds {body}; truncated or forged"
        )
    array = np.frombuffer(raw, dtype=dtype, count=count, offset=start + header_len)
    array = array.reshape(shape, order="F" if fortran else "C").astype(dtype.newbyteorder("="), copy=True)
    if array.dtype.kind == "f":
        if np.any(np.isinf(array)) or (not name.startswith(NAN_ALLOWED) and np.any(np.isnan(array))):
            raise LibraryError(f"{what} holds NaN or infinite values")
        if np.all(np.isnan(array)):
            return array
    if array.size and max(-float(np.nanmin(array)), float(np.nanmax(array))) > MAX_ABS_VALUE:
        raise LibraryError(f"{what} holds values outside ±{MAX_ABS_VALUE:g}")
    return array


def check_pattern_tree(parent: np.ndarray, skill: str, where: str) -> None:
    """One skill's S-Comparison tree within MAX_PATTERNS and MAX_PATTERN_DEPTH, parents before children."""
    n = len(parent)
    if n > MAX_PATTERNS:
        raise LibraryError(
            f"{where}: skill {skill!r} has {n} patterns; a library holds at most {MAX_PATTERNS}"
        )
    if parent.dtype.kind not in "iu":
        raise LibraryError(f"{where}: array 's/{skill}/parent' must hold whole numbers")
    parent = parent.astype(np.int64)
    if n and (parent.min() < -1 or np.any(parent >= np.arange(n))):
        raise LibraryError(f"{where}: pattern tree of {skill!r} is inconsistent (a parent after its child)")
    depth = np.zeros(n, dtype=np.int64)
    for i, p in enumerate(parent.tolist()):
        d = 1 if p < 0 else depth[p] + 1
        if d > MAX_PATTERN_DEPTH:
            raise LibraryError(
                f"{where}: skill {skill!r} has a pattern {MAX_PATTERN_DEPTH + 1} or more events long; a "
                f"library's patterns are at most {MAX_PATTERN_DEPTH}"
            )
        depth[i] = d


def check_error_scale(scale: np.ndarray, where: str) -> None:
    if scale.size and not np.all(scale > 0):
        raise LibraryError(
            f"{where}: array 'aann/error_scale' must hold positive numbers (AANN activity ∈ [0, 1])"
        )
