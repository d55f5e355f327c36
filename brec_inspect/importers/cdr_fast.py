"""Batch decoding of the two message types the sample bags are full of (Range, Twist), straight from CDR.

Deserializing a message into an object costs more than reading it from the file; for a fixed-layout type
one numpy view over a batch of equally long messages gives the few numbers the event stream needs. The
layout is checked per batch (encapsulation, lengths, string length); a batch that does not fit returns
None and goes through the generic decoder, and the caller compares the first message of each batch with
the generic decoder, so a custom type that happens to share the name cannot be misread.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

_LE = b"\x00\x01"  # CDR little-endian encapsulation (what every ROS2 middleware writes on x86/ARM)


def _stack(raws: list[bytes] | np.ndarray) -> np.ndarray | None:
    """Equal-length little-endian CDR messages (a list, or already an (n, length) uint8 matrix: whole MCAP
    chunks) as an (n, length) uint8 matrix, else None."""
    n = len(raws)
    if not n:
        return None
    if isinstance(raws, np.ndarray):
        if raws.ndim != 2 or raws.dtype != np.uint8 or raws.shape[1] < 8:
            return None
        rows = raws
    else:
        length = len(raws[0])
        if length < 8:
            return None
        blob = b"".join(raws)
        if len(blob) != n * length:
            return None
        rows = np.frombuffer(blob, dtype=np.uint8).reshape(n, length)
    if not (np.all(rows[:, 0] == 0) and np.all(rows[:, 1] == 1)):
        return None
    return rows


def _f32(rows: np.ndarray, offset: int) -> np.ndarray:
    return np.ascontiguousarray(rows[:, offset : offset + 4]).view("<f4").reshape(-1).astype(np.float64)


def _f64(rows: np.ndarray, offset: int) -> np.ndarray:
    return np.ascontiguousarray(rows[:, offset : offset + 8]).view("<f8").reshape(-1)


def range_batch(raws: list[bytes] | np.ndarray) -> np.ndarray | None:
    """sensor_msgs/msg/Range → (n, 1) range, REP 117's ±inf mapped to max_range / min_range (as messages.py).

    Layout after the 4-byte encapsulation: stamp (int32, uint32), frame_id (uint32 length incl. NUL, bytes),
    radiation_type (uint8), padding to 4, field_of_view, min_range, max_range, range (float32) [, variance].
    """
    rows = _stack(raws)
    if rows is None or rows.shape[1] < 16:
        return None
    name_len = np.ascontiguousarray(rows[:, 12:16]).view("<u4").reshape(-1)
    if not np.all(name_len == name_len[0]):
        return None
    body = 12 + int(name_len[0]) + 1  # payload bytes up to radiation_type
    start = 4 + ((body + 3) // 4) * 4  # field_of_view, in the raw message
    size = rows.shape[1]
    if size not in (start + 16, start + 20):  # Humble..Iron, or Jazzy+ with `variance`
        return None
    lo, hi, r = _f32(rows, start + 4), _f32(rows, start + 8), _f32(rows, start + 12)
    r = np.where(r == np.inf, hi, np.where(r == -np.inf, lo, r))
    return r.reshape(-1, 1)


def twist_batch(raws: list[bytes] | np.ndarray) -> np.ndarray | None:
    """geometry_msgs/msg/Twist → (n, 2) linear.x, angular.z (six float64 after the encapsulation)."""
    rows = _stack(raws)
    if rows is None or rows.shape[1] != 4 + 48:
        return None
    return np.column_stack([_f64(rows, 4), _f64(rows, 4 + 40)])


FAST_TYPES: dict[str, Callable[[list[bytes] | np.ndarray], np.ndarray | None]] = {
    "sensor_msgs/Range": range_batch,
    "geometry_msgs/Twist": twist_batch,
}
"""Normalized type → batch decoder returning what the generic path's `row` values would give."""
