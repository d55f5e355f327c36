"""A float array as JSON text, exactly as `json.dumps(values.tolist())` writes it, made in bulk.

`json.dumps` formats every float with Python's repr (the shortest digits that read back as the same
float), one Python float at a time: for the segment JSON of a long log (26 arrays of a million values) that
is most of the command's time. Arrow's float-to-string cast writes the same shortest digits in C++
(double-conversion), and where repr writes fixed notation, 1e-4 ≤ |x| < 1e9, its text is repr's, with
".0" added to integral values (0.0 and 1.0 are common activity levels). Below 1e-4, where repr writes
exponents with at least two digits (`1.5e-05`), Arrow's text has the same digits in another spelling
(`0.000015` down to 1e-6, `1.5e-7` below), respelt with regular expressions; a softmax's levels
(Context-Comparison's) are mostly there. Every other value (huge, NaN and ±inf, which JSON spells NaN,
Infinity, -Infinity) is written by `json.dumps` itself, so the text is the same byte for byte
(tests/test_json_floats.py compares both on millions of values across all magnitudes).
"""

from __future__ import annotations

import json
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

BULK_MIN_VALUES = 4096
"""Shorter arrays go through `json.dumps` directly: the bulk path would cost more in importing pyarrow than
it saves (the sample logs' arrays are a few hundred values)."""

_FIXED_LOW, _FIXED_HIGH = 1e-4, 1e9
"""Magnitudes where repr and Arrow's cast both write fixed notation (repr keeps it up to 1e16; Arrow turns
to exponents from 1e10 on, so the bound stays below that)."""

_SMALL_SPELLINGS = (
    (r"^(-?)0\.00000([1-9])$", r"\1\2e-06"),  # 0.000005 → 5e-06
    (r"^(-?)0\.00000([1-9])([0-9]+)$", r"\1\2.\3e-06"),  # 0.0000015 → 1.5e-06
    (r"^(-?)0\.0000([1-9])$", r"\1\2e-05"),  # 0.00005 → 5e-05
    (r"^(-?)0\.0000([1-9])([0-9]+)$", r"\1\2.\3e-05"),  # 0.000015 → 1.5e-05
    (r"e-([1-9])$", r"e-0\1"),  # 1.5e-7 → 1.5e-07
)
"""Arrow's spellings of 0 < |x| < 1e-4 → repr's (the same digits): fixed down to 1e-6, one-digit
exponents below."""


def float_array_json(values: np.ndarray) -> str:
    """`json.dumps(np.asarray(values, dtype=np.float64).tolist())` of a 1-D array, byte for byte."""
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 1 or v.size < BULK_MIN_VALUES:
        return json.dumps(v.tolist())
    import pyarrow as pa
    import pyarrow.compute as pc

    magnitude = np.abs(v)
    with np.errstate(invalid="ignore"):  # NaN and inf are neither fixed nor integral: json.dumps writes them
        integral = (np.trunc(v) == v) & (magnitude < _FIXED_HIGH)
        fixed = (magnitude >= _FIXED_LOW) & (magnitude < _FIXED_HIGH) & ~integral
        small = (magnitude > 0.0) & (magnitude < _FIXED_LOW)
    text = pc.cast(pa.array(v), pa.string())
    if small.any():
        spelt = text.filter(pa.array(small))
        for pattern, replacement in _SMALL_SPELLINGS:
            spelt = pc.replace_substring_regex(spelt, pattern, replacement)
        text = pc.replace_with_mask(text, pa.array(small), spelt)
    if integral.any():  # Arrow writes 1.0 as "1", repr as "1.0"
        text = pc.if_else(pa.array(integral), pc.binary_join_element_wise(text, ".0", ""), text)
    others = ~(fixed | integral | small)
    if others.any():
        written = json.dumps(v[others].tolist())[1:-1].split(", ")  # no float's text holds ", "
        text = pc.replace_with_mask(text, pa.array(others), pa.array(written, pa.string()))
    whole = pa.ListArray.from_arrays(pa.array([0, len(v)], pa.int32()), text)
    return "[" + pc.binary_join(whole, ", ")[0].as_py() + "]"


def float_arrays_json(arrays: Sequence[np.ndarray], ahead: int = 2) -> Iterator[str]:
    """`float_array_json` of each array, in order, the next `ahead` formatted meanwhile in other threads
    (Arrow's casts and NumPy's passes release the GIL: on 2 cores a long log's 26 arrays take about half
    the time); at most `ahead` + 1 texts are held at once, so a million-frame log's JSON stays in pieces."""
    long_ones = sum(np.size(a) >= BULK_MIN_VALUES for a in arrays)
    if ahead < 1 or long_ones < 2:
        yield from (float_array_json(a) for a in arrays)
        return
    with ThreadPoolExecutor(max_workers=ahead) as pool:
        pending: deque[Future[str]] = deque()
        for values in arrays:
            pending.append(pool.submit(float_array_json, values))
            if len(pending) > ahead:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
