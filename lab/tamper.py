"""Tampered skill libraries and hostile labels files, one of every class an attacker or a broken tool makes.

A `.brec` is a zip of `manifest.json` and `arrays.npz` (itself a zip of `.npy` files). The tampered copies
start from the shipped default library and break one thing each: the zip containers (bombs per member
and in total, encrypted or unknown-compression members, a flipped byte, traversal names), the arrays (a
pickle where an `.npy` belongs, an `.npy` header holding code, a truncated array, one declaring 16 GB),
the manifest (nesting 200,000 deep, a 5000-digit integer, NaN) and the numbers (pattern trees 300,000
deep, rates of 10 kHz, a negative AANN error scale, every recognizer setting and every settings array out
of its range). None of them may run code, exhaust the machine, or end in anything but a
one-line error.

The pickle payloads are written as bytes here and never loaded: if one ran, it would create the file
named by `MARKER_ENV` (the tests check it never appears).
"""

from __future__ import annotations

import io
import json
import struct
import warnings
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from brec_inspect.models.library import default_library_path

MANIFEST = "manifest.json"
ARRAYS = "arrays.npz"
MARKER_ENV = "BREC_TAMPER_MARKER"
BOMB_MEMBER_BYTES = 900 * (1 << 20)
"""Each member of the bomb unpacks to this (under a per-member limit of 1 GiB)."""


def default_parts() -> tuple[dict, dict[str, np.ndarray]]:
    """The shipped library's manifest and arrays (trusted: it is the package's own file)."""
    with zipfile.ZipFile(default_library_path()) as z:
        manifest = json.loads(z.read(MANIFEST))
        with np.load(io.BytesIO(z.read(ARRAYS)), allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    return manifest, arrays


def npy_bytes(array: np.ndarray) -> bytes:
    out = io.BytesIO()
    np.lib.format.write_array(out, np.ascontiguousarray(array), allow_pickle=False)
    return out.getvalue()


def zip_bytes(members: dict[str, bytes], method: int = zipfile.ZIP_DEFLATED) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", method) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return out.getvalue()


def npz_bytes(arrays: dict[str, np.ndarray], raw: dict[str, bytes] | None = None) -> bytes:
    members = {f"{name}.npy": npy_bytes(a) for name, a in arrays.items()}
    return zip_bytes(members | (raw or {}))


def library_bytes(manifest: dict | bytes, arrays: dict[str, np.ndarray] | bytes) -> bytes:
    m = manifest if isinstance(manifest, bytes) else json.dumps(manifest).encode()
    a = arrays if isinstance(arrays, bytes) else npz_bytes(arrays)
    return zip_bytes({MANIFEST: m, ARRAYS: a})


def _pickle_payload() -> bytes:
    """A protocol-0 pickle that would run `touch $BREC_TAMPER_MARKER` if anyone unpickled it."""
    return b"cos\nsystem\n(S'touch \"$" + MARKER_ENV.encode() + b"\"'\ntR."


def _npy_with_header(header: str, body: bytes = b"") -> bytes:
    text = header.encode("latin1")
    pad = 64 - (10 + len(text) + 1) % 64
    text += b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text + body


def _patch_headers(data: bytes, member: str, flag: int | None = None, method: int | None = None) -> bytes:
    """Set a member's general-purpose flag bits or compression method in its local and central headers."""
    b = bytearray(data)
    name = member.encode()
    for signature, flag_at, method_at, name_len_at, name_at in (
        (b"PK\x03\x04", 6, 8, 26, 30),
        (b"PK\x01\x02", 8, 10, 28, 46),
    ):
        pos = b.find(signature)
        while pos >= 0:
            (n,) = struct.unpack_from("<H", b, pos + name_len_at)
            if bytes(b[pos + name_at : pos + name_at + n]) == name:
                if flag is not None:
                    (old,) = struct.unpack_from("<H", b, pos + flag_at)
                    struct.pack_into("<H", b, pos + flag_at, old | flag)
                if method is not None:
                    struct.pack_into("<H", b, pos + method_at, method)
            pos = b.find(signature, pos + 4)
    return bytes(b)


def _flip_in_member(data: bytes, member: str) -> bytes:
    """One flipped bit in the middle of a member's compressed bytes."""
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        info = z.getinfo(member)
    (name_len, extra_len) = struct.unpack_from("<HH", data, info.header_offset + 26)
    start = info.header_offset + 30 + name_len + extra_len
    b = bytearray(data)
    b[start + info.compress_size // 2] ^= 0x10
    return bytes(b)


def _deep_json(depth: int) -> str:
    return "[" * depth + "]" * depth


def bomb_npz(
    names: tuple[str, ...] = ("bomb0", "bomb1", "bomb2"),
    member_bytes: int = BOMB_MEMBER_BYTES,
    rest: dict[str, np.ndarray] | None = None,
) -> bytes:
    """An npz of honest zero arrays (valid `.npy` headers, correct sizes), each unpacking to `member_bytes`
    from about a thousandth of that; written in 1 MiB pieces so building it needs no memory. `rest`: other
    arrays stored as they are."""
    out = io.BytesIO()
    chunk = bytes(1 << 20)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        for name, a in (rest or {}).items():
            z.writestr(f"{name}.npy", npy_bytes(a))
        for name in names:
            count = (member_bytes - 128) // 8
            header = _npy_with_header(f"{{'descr': '<f8', 'fortran_order': False, 'shape': ({count},), }}")
            with z.open(f"{name}.npy", "w", force_zip64=True) as member:
                member.write(header)
                left = count * 8
                while left > 0:
                    piece = chunk[: min(len(chunk), left)]
                    member.write(piece)
                    left -= len(piece)
    return out.getvalue()


def _tampered() -> Iterator[tuple[str, Callable[[], bytes]]]:
    """(name, builder) for every tampered library; builders run lazily (the bomb takes seconds)."""
    manifest, arrays = default_parts()
    good = library_bytes(manifest, arrays)

    def with_manifest(**changes) -> bytes:
        m = json.loads(json.dumps(manifest))
        for path, value in changes.items():
            node = m
            keys = path.split("__")
            for key in keys[:-1]:
                node = node[key]
            node[keys[-1]] = value
        return library_bytes(m, arrays)

    def with_array(name: str, value: np.ndarray) -> bytes:
        return library_bytes(manifest, arrays | {name: value})

    def with_raw_member(name: str, data: bytes) -> bytes:
        rest = {k: v for k, v in arrays.items() if k != name}
        return library_bytes(manifest, npz_bytes(rest, {f"{name}.npy": data}))

    def chain(n: int, declared: int | None = None) -> bytes:
        """One skill's patterns as a single chain n deep; the manifest declares `declared` (default n)."""
        skill = manifest["skills"][0]
        width = arrays[f"s/{skill}/element"].shape[1]
        parent = np.arange(-1, n - 1, dtype=np.int64)
        element = np.zeros((n, width)) + np.linspace(0, 1, n)[:, None]
        m = json.loads(json.dumps(manifest))
        m["recognizers"]["s"]["patterns"][skill] = n if declared is None else declared
        return library_bytes(m, arrays | {f"s/{skill}/parent": parent, f"s/{skill}/element": element})

    first = manifest["skills"][0]
    yield "zip bomb: npz of 3 x 900 MB members", lambda: library_bytes(manifest, bomb_npz())
    bombed = tuple(f"s/{skill}/element" for skill in manifest["skills"][:3])
    yield (
        "zip bomb: 3 listed arrays of 900 MB",
        lambda: library_bytes(
            manifest, bomb_npz(bombed, rest={k: v for k, v in arrays.items() if k not in bombed})
        ),
    )
    yield (
        "zip bomb: 3 listed arrays of 100 MB, over the total",
        lambda: library_bytes(
            manifest,
            bomb_npz(bombed, 100 << 20, rest={k: v for k, v in arrays.items() if k not in bombed}),
        ),
    )
    yield (
        "zip bomb: a 900 MB manifest",
        lambda: _spaces_manifest(npz_bytes(arrays)),
    )
    yield "pickled npz member", lambda: with_raw_member(f"beta/{first}/w1", _pickle_payload())
    yield (
        "pickled object array",
        lambda: with_raw_member(
            f"beta/{first}/b1",
            _npy_with_header("{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", _pickle_payload()),
        ),
    )
    yield (
        "npy header with code",
        lambda: with_raw_member(
            f"beta/{first}/b1",
            _npy_with_header(f"{{'descr': __import__('os').system('touch ${MARKER_ENV}'), 'shape': (5,), }}"),
        ),
    )
    yield (
        "npy declaring 16 GB",
        lambda: with_raw_member(
            f"beta/{first}/w1",
            _npy_with_header(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (2147483648, 1), }", bytes(64)
            ),
        ),
    )
    yield (
        "truncated npy",
        lambda: with_raw_member(f"aann/{first}/w1", npy_bytes(arrays[f"aann/{first}/w1"])[:-7]),
    )
    yield "npy with a bad magic", lambda: with_raw_member(f"aann/{first}/b1", b"\x93NUMPX" + bytes(100))
    yield "npy of strings", lambda: with_array(f"aann/{first}/b1", np.array(["a"] * 5))
    yield "npy of complex numbers", lambda: with_array(f"aann/{first}/b1", np.zeros(5, np.complex128))
    yield "flipped byte in arrays.npz", lambda: _flip_in_member(good, ARRAYS)
    yield "flipped byte in manifest.json", lambda: _flip_in_member(good, MANIFEST)
    yield "encrypted flag", lambda: _patch_headers(good, ARRAYS, flag=0x1)
    yield "unknown compression method", lambda: _patch_headers(good, MANIFEST, method=99)
    yield (
        "bzip2 member",
        lambda: zip_bytes(
            {MANIFEST: json.dumps(manifest).encode(), ARRAYS: npz_bytes(arrays)}, zipfile.ZIP_BZIP2
        ),
    )
    yield (
        "manifest nested 200k deep",
        lambda: library_bytes(
            json.dumps(manifest)[:-1].encode() + b', "deep": ' + _deep_json(200_000).encode() + b"}", arrays
        ),
    )
    yield (
        "5000-digit integer",
        lambda: library_bytes(
            json.dumps(manifest).replace('"seed": 0', '"seed": ' + "9" * 5000, 1).encode(), arrays
        ),
    )
    yield "NaN in the manifest", lambda: with_manifest(params__creation_threshold=float("nan"))
    yield "manifest not a zip member of JSON", lambda: library_bytes(b"\xff\xfe not json", arrays)
    yield "rate_hz 10000", lambda: with_manifest(params__rate_hz=10_000.0, rate_hz=10_000.0)
    yield "rate_hz 0.0001", lambda: with_manifest(params__rate_hz=0.0001, rate_hz=0.0001)
    yield "seed -1", lambda: with_manifest(params__seed=-1)
    yield "hidden 10^9", lambda: with_manifest(params__hidden=10**9)
    yield "epochs 10^12", lambda: with_manifest(params__epochs=10**12)
    yield "error_tolerance 1e-300", lambda: with_manifest(params__error_tolerance=1e-300)
    yield "creation_threshold 1e300", lambda: with_manifest(params__creation_threshold=1e300)
    yield (
        "scaler low above high",
        lambda: with_manifest(scaler={"low": manifest["scaler"]["high"], "high": manifest["scaler"]["low"]}),
    )
    yield "scaler 1e308", lambda: with_manifest(scaler__high=[1e308] * len(manifest["scaler"]["high"]))
    yield (
        "negative aann/error_scale",
        lambda: with_array("aann/error_scale", -np.abs(arrays["aann/error_scale"])),
    )
    yield (
        "zero aann/error_scale",
        lambda: with_array("aann/error_scale", np.zeros_like(arrays["aann/error_scale"])),
    )
    yield (
        "zero S tolerance",
        lambda: with_array(f"s/{first}/tolerances", np.zeros_like(arrays[f"s/{first}/tolerances"])),
    )
    yield (
        "weights 1e300",
        lambda: with_array(f"beta/{first}/w1", np.full(arrays[f"beta/{first}/w1"].shape, 1e300)),
    )
    yield "recognizers.beta.hidden 10^6", lambda: with_manifest(recognizers__beta__hidden=10**6)
    yield "recognizers.beta.learning_rate -1", lambda: with_manifest(recognizers__beta__learning_rate=-1.0)
    yield "recognizers.beta.batch_size 0", lambda: with_manifest(recognizers__beta__batch_size=0)
    yield (
        "recognizers.aann.error_scale_quantile 5",
        lambda: with_manifest(recognizers__aann__error_scale_quantile=5.0),
    )
    yield (
        "recognizers.s.patterns 10^9",
        lambda: with_manifest(**{f"recognizers__s__patterns__{first}": 10**9}),
    )
    yield "recognizers.context.scales_s 1e9", lambda: with_manifest(recognizers__context__scales_s=[1e9])
    yield "recognizers.context.copies 10^6", lambda: with_manifest(recognizers__context__copies=10**6)
    yield "recognizers.context.stride 0", lambda: with_manifest(recognizers__context__stride=0)
    yield "recognizers.context.members 0", lambda: with_manifest(recognizers__context__members=0)
    yield "context/rate_hz 10^6", lambda: with_array("context/rate_hz", np.full(1, 1e6))
    yield (
        "context/scales_s 1e9",
        lambda: with_array("context/scales_s", np.full_like(arrays["context/scales_s"], 1e9)),
    )
    yield "context/settings copies 10^6", lambda: with_array("context/settings", np.array([30, 1e6, 0, 2.0]))
    yield "context/settings stride 0.5", lambda: with_array("context/settings", np.array([30, 4, 0, 0.5]))
    yield "recognizers.context.trees 10^9", lambda: with_manifest(recognizers__context__trees=10**9)
    yield "context/forest/settings leaves 0", lambda: with_array("context/forest/settings", np.array([0, 5]))
    members = "context/forest/members"  # a one-member forest's file has none: added, and listed
    yield "forest members 2.5", lambda: _listed(manifest, arrays, {members: np.array([2.5])})
    yield "forest members past its trees", lambda: _listed(manifest, arrays, {members: np.array([1000])})
    left, right = arrays["context/forest/left"], arrays["context/forest/right"]
    split = int(np.flatnonzero(left >= 0)[0])
    yield (
        "forest child before its parent",
        lambda: with_array("context/forest/left", np.where(np.arange(len(left)) == split, 0, left)),
    )
    yield (
        "forest child outside the forest",
        lambda: with_array("context/forest/right", np.where(np.arange(len(right)) == split, 10**8, right)),
    )
    yield (
        "forest split on feature 10^6",
        lambda: with_array("context/forest/feature", np.where(left >= 0, 10**6, -1).astype(np.int32)),
    )
    yield (
        "forest leaf shares of 2",
        lambda: with_array("context/forest/value", arrays["context/forest/value"] * 2),
    )
    yield "forest path 5,000 deep", lambda: _forest_chain(manifest, arrays, 5_000)
    yield "forest of 2,100,000 nodes", lambda: _forest_chain(manifest, arrays, 1_050_000)
    yield "forest and net both", lambda: _listed(manifest, arrays, {"context/w0": np.zeros((2, 2))})
    yield (
        "context/feature_scale 0",
        lambda: with_array("context/feature_scale", np.zeros_like(arrays["context/feature_scale"])),
    )
    yield "quiet hold 10^9 s", lambda: with_array("rest/hold_s", np.full_like(arrays["rest/hold_s"], 1e9))
    yield "segmentation lead_in_s 10^9 s", lambda: with_manifest(segmentation=_segmentation(lead_in_s=1e9))
    yield "segmentation weight 10^9", lambda: with_manifest(segmentation=_segmentation(context=1e9))
    yield "pattern chain 300,000 deep", lambda: chain(300_000)
    yield "pattern chain 300,000 deep, declared 800", lambda: chain(300_000, declared=800)
    yield "pattern chain 5,000 deep", lambda: chain(5_000)
    yield (
        "pattern parent out of range",
        lambda: with_array(f"s/{first}/parent", np.full_like(arrays[f"s/{first}/parent"], 10**6)),
    )
    yield (
        "pattern parent cycle",
        lambda: with_array(f"s/{first}/parent", np.roll(np.arange(len(arrays[f"s/{first}/parent"])), 1)),
    )
    yield (
        "2,000,000 patterns",
        lambda: with_array(
            f"s/{first}/element", np.zeros((2_000_000, arrays[f"s/{first}/element"].shape[1]))
        ),
    )
    yield (
        "calibration 1e6 long",
        lambda: with_array("calibration/s", np.zeros((len(manifest["skills"]), 10**6))),
    )
    yield "quiet hold -1 s", lambda: with_array("rest/hold_s", -np.ones_like(arrays["rest/hold_s"]))
    yield "rest alignment band 2", lambda: with_manifest(rest_alignment={"band": 2.0})
    yield "rest alignment band a string", lambda: with_manifest(rest_alignment={"band": "wide"})
    yield "rest alignment not an object", lambda: with_manifest(rest_alignment=[0.3])
    sight = {"levels": [0.25, 0.5, 0.75], "quantiles": [0.2, 0.3, 0.5], "floor": 0.05, "min_values": 300}
    yield (
        "sight quantiles falling",
        lambda: with_manifest(sight_alignment={**sight, "quantiles": [0.5, 0.3, 0.2]}),
    )
    yield "sight levels a string", lambda: with_manifest(sight_alignment={**sight, "levels": "quartiles"})
    many = [float(v) for v in np.linspace(0.01, 0.99, 10_000)]
    yield (
        "sight alignment 10,000 levels",
        lambda: with_manifest(sight_alignment={**sight, "levels": many, "quantiles": many}),
    )
    pace = {"reference": 0.7, "moving_floor": 0.02, "min_frames": 100, "bounds": [0.5, 2.0], "tolerance": 0.1}
    yield "pace reference 0", lambda: with_manifest(pace_alignment={**pace, "reference": 0})
    yield "pace bounds reversed", lambda: with_manifest(pace_alignment={**pace, "bounds": [2.0, 0.5]})
    yield "pace min_frames a string", lambda: with_manifest(pace_alignment={**pace, "min_frames": "100"})
    yield (
        "50,000 npz members",
        lambda: library_bytes(manifest, npz_bytes(arrays, {f"x{k}.npy": b"" for k in range(50_000)})),
    )
    yield (
        "member name ../escape",
        lambda: zip_bytes(
            {MANIFEST: json.dumps(manifest).encode(), ARRAYS: npz_bytes(arrays), "../escape": b"x"}
        ),
    )
    yield "member twice", lambda: _duplicate_member(manifest, arrays)
    yield "10,000 skills", lambda: with_manifest(skills=[f"s{k}" for k in range(10_000)])
    yield "truncated zip", lambda: good[: len(good) // 2]
    yield "empty file", lambda: b""


def _listed(manifest: dict, arrays: dict[str, np.ndarray], extra: dict[str, np.ndarray]) -> bytes:
    """The library with arrays added (or replaced), each listed in its manifest."""
    m = json.loads(json.dumps(manifest))
    m["arrays"] = sorted(set(m["arrays"]) | set(extra))
    return library_bytes(m, arrays | extra)


def forest_chain(depth: int, n_classes: int):
    """One tree: a path `depth` splits long (2 · depth + 1 nodes) on feature 0, each split's other child
    a leaf of class 0; a well-formed forest but for its depth or its size."""
    from brec_inspect.models.forest import Forest

    n = 2 * depth + 1
    left = np.full(n, -1, np.int32)
    right = np.full(n, -1, np.int32)
    left[:depth] = np.arange(1, depth + 1)
    right[:depth] = np.arange(depth + 1, n)
    value = np.zeros((n, n_classes))
    value[depth:, 0] = 1.0
    feature = np.where(left >= 0, 0, -1).astype(np.int32)
    return Forest(feature, np.zeros(n), left, right, value, np.zeros(1, np.int32))


def _forest_chain(manifest: dict, arrays: dict[str, np.ndarray], depth: int) -> bytes:
    """The library with Context-Comparison's forest replaced by `forest_chain(depth)`."""
    chain = forest_chain(depth, len(manifest["skills"]))
    return _listed(manifest, arrays, chain.arrays("context/forest/"))


def _segmentation(**changes: float) -> dict:
    """A calibrated segmentation section with some parameters or weights replaced."""
    from brec_inspect.segmentation.calibration import Calibration, default_weights
    from brec_inspect.segmentation.segmenter import SegmentationParams

    section = Calibration(SegmentationParams(), default_weights()).to_dict()
    for name, value in changes.items():
        section["params" if name in section["params"] else "weights"][name] = value
    return section


def _spaces_manifest(arrays_npz: bytes, size: int = BOMB_MEMBER_BYTES) -> bytes:
    """A library whose manifest is `size` bytes of blanks (streamed: building it needs no memory)."""
    out = io.BytesIO()
    chunk = b" " * (1 << 20)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        with z.open(MANIFEST, "w", force_zip64=True) as member:
            for _ in range(size // len(chunk)):
                member.write(chunk)
        z.writestr(ARRAYS, arrays_npz)
    return out.getvalue()


def _duplicate_member(manifest: dict, arrays: dict[str, np.ndarray]) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "Duplicate name": the point of this library
        z.writestr(MANIFEST, json.dumps(manifest))
        z.writestr(ARRAYS, npz_bytes(arrays))
        z.writestr(MANIFEST, json.dumps(manifest | {"skills": ["X"]}))
    return out.getvalue()


def tampered_names() -> list[str]:
    return [name for name, _ in _tampered()]


def write_tampered_libraries(
    folder: Path, skip: tuple[str, ...] = (), only: tuple[str, ...] | None = None
) -> Iterator[tuple[str, Path]]:
    """Write each tampered library (or those named in `only`) to `folder`, one at a time, and yield it."""
    folder.mkdir(parents=True, exist_ok=True)
    for k, (name, build) in enumerate(_tampered()):
        if name in skip or (only is not None and name not in only):
            continue
        path = folder / f"tampered_{k}.brec"
        path.write_bytes(build())
        yield name, path
        path.unlink(missing_ok=True)


# ------------------------------------------------------------------------------------------------ labels
def _labels_document(log: Path, segments: list) -> dict:
    from brec_inspect.fileio import sha256_of

    return {
        "schema": "brec-inspect/labels",
        "version": 1,
        "log": {"path": log.name, "sha256": sha256_of(log)},
        "segments": segments,
        "undo": [],
    }


def _segment(start: object = 0.0, end: object = 1.0, name: object = "door") -> dict:
    return {"start_s": start, "end_s": end, "name": name, "skill": "FLW", "score": 0.5, "note": ""}


def hostile_labels(log: Path) -> Iterator[tuple[str, bytes]]:
    """(name, file bytes) of labels files that must each end in a one-line error (or be read safely)."""

    def doc(segments: list, **extra) -> bytes:
        return json.dumps(_labels_document(log, segments) | extra).encode()

    yield (
        "nested 200k deep",
        b'{"schema": "brec-inspect/labels", "version": 1, "x": ' + _deep_json(200_000).encode() + b"}",
    )
    yield "5000-digit integer", doc([_segment(start=0, end=123456789)]).replace(b"123456789", b"9" * 5000)
    yield "5000-digit version", doc([], version=123456789).replace(b"123456789", b"1" * 5000)
    yield "end_s 1e300", doc([_segment(end=1e300)])
    yield "end_s 1e20", doc([_segment(end=1e20)])
    yield "end_s Infinity", json.dumps(_labels_document(log, [_segment(end=float("inf"))])).encode()
    yield "start_s NaN", json.dumps(_labels_document(log, [_segment(start=float("nan"))])).encode()
    yield "start_s negative", doc([_segment(start=-5.0)])
    yield "end before start", doc([_segment(start=3.0, end=1.0)])
    yield "name 1 MB", doc([_segment(name="x" * 1_000_000)])
    yield "name with control characters", doc([_segment(name="a\x1b[31mred\x00")])
    yield "name a number", doc([_segment(name=5)])
    yield "100,000 segments", doc([_segment(k, k + 0.5) for k in range(100_000)])
    yield "overlapping", doc([_segment(0, 2), _segment(1, 3)])
    yield "undo 10,000 deep", doc([], undo=[{"edit": "x", "segments_before": []}] * 10_000)
    yield "undo not a list", doc([], undo={"a": 1})
    yield "schema wrong", json.dumps({"schema": "other"}).encode()
    yield "not utf-8", b"\xff\xfe\x00{"
    yield "empty", b""
    yield "a JSON string", b'"labels"'
    yield (
        "sha256 1 MB",
        json.dumps(_labels_document(log, []) | {"log": {"path": "x", "sha256": "a" * 10**6}}).encode(),
    )


def write_hostile_labels(folder: Path, log: Path) -> Iterator[tuple[str, Path]]:
    folder.mkdir(parents=True, exist_ok=True)
    for k, (name, data) in enumerate(hostile_labels(log)):
        path = folder / f"hostile_{k}.labels.json"
        path.write_bytes(data)
        yield name, path
        path.unlink()
