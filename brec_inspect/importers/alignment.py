"""Topics at different rates → one event stream on a fixed event clock, holding each topic's last value.

The clock ticks at t_k = origin + k / rate (origin: the log's first message). Every message goes into the
bucket of the first tick at or after it (1 ns tolerance, as `stream.resample`); a bucket keeps the latest
message. After the last message, empty buckets take the value of the bucket before (hold), and ticks
where a topic's held value is older than the staleness limit are reported as gaps. The buckets *are* the
output rows, so memory is the final arrays plus one small offset per topic and tick, whatever the topics'
rates are, and messages may arrive in any order (MCAP files need not be sorted by log time).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from brec_inspect.errors import LogReadError
from brec_inspect.stream import Gap

MAX_CELLS = 1 << 27
"""At most this many values (ticks × channels, 1 GiB of float64) in one aligned stream."""
_INITIAL_TICKS = 1 << 20


@dataclass(frozen=True)
class Slot:
    """Where one topic's values go: matrix ("x", "y" or "pose"), first column, width."""

    topic: str
    matrix: str
    column: int
    width: int
    required: bool = True
    """The stream starts at the first tick where every required topic has a value (pose is not required)."""


@dataclass(frozen=True)
class Aligned:
    time_s: np.ndarray
    matrices: dict[str, np.ndarray]
    start_time_ns: int
    gaps: tuple[Gap, ...]
    stale: dict[str, int]
    """Per topic, how many ticks held a value older than the staleness limit."""
    present: frozenset[str]
    """The topics that gave a value in the stream's span."""


class Aligner:
    """Collects batches of (time, values) per topic into event-clock buckets; see the module docstring."""

    def __init__(
        self,
        where: str,
        slots: Sequence[Slot],
        widths: dict[str, int],
        rate_hz: float,
        max_gap_s: float,
        origin_ns: int | None = None,
        end_ns: int | None = None,
    ) -> None:
        if rate_hz <= 0:
            raise LogReadError(f"rate_hz must be positive, got {rate_hz}")
        self.where = where
        self.slots = list(slots)
        self.widths = dict(widths)
        self.rate_hz = float(rate_hz)
        self.period = 1e9 / self.rate_hz
        self.max_gap_ns = max_gap_s * 1e9
        self.origin = origin_ns
        self._end_hint = end_ns
        small = self.period < 2**31 - 2
        self._off_dtype = np.int32 if small else np.int64
        self._empty = int(np.iinfo(self._off_dtype).min)
        self._lo = 0  # bucket index of row 0
        self._cap = 0
        self._mats: dict[str, np.ndarray] = {}
        self._offs: list[np.ndarray] = []
        self._t_max: int | None = None
        self._counts = [0] * len(self.slots)

    # ---------------------------------------------------------------------------------------------- storage

    def _columns(self) -> int:
        return max(1, sum(self.widths.values()) + len(self.slots) // 2)

    def _allocate(self, lo: int, cap: int) -> None:
        if cap * self._columns() > MAX_CELLS:
            span = cap / self.rate_hz
            raise LogReadError(
                f"{self.where}: the messages span about {span:.4g} s, {cap} ticks of a {self.rate_hz:g} Hz "
                f"event clock: too long to hold (check --time and --rate, or the file's timestamps)"
            )
        mats = {m: np.zeros((cap, w), dtype=np.float64) for m, w in self.widths.items()}
        offs = [np.full(cap, self._empty, dtype=self._off_dtype) for _ in self.slots]
        if self._cap:
            shift = self._lo - lo
            for m, old in self._mats.items():
                mats[m][shift : shift + self._cap] = old
            for new, old in zip(offs, self._offs, strict=True):
                new[shift : shift + self._cap] = old
        self._mats, self._offs, self._lo, self._cap = mats, offs, lo, cap

    def _ensure(self, b_min: int, b_max: int) -> None:
        if self._cap and self._lo <= b_min and b_max < self._lo + self._cap:
            return
        if not self._cap:
            hint = 1024
            if self._end_hint is not None and self.origin is not None:
                hint = int((self._end_hint - self.origin) / self.period) + 2
            hint = min(max(hint, b_max - b_min + 1, 16), _INITIAL_TICKS)
            self._allocate(min(b_min, 0), max(hint, b_max - min(b_min, 0) + 1))
            return
        lo = min(self._lo, b_min)
        hi = max(self._lo + self._cap, b_max + 1)
        grow = max(hi - lo, 2 * self._cap)
        if b_min < self._lo:  # growing at the front: leave room there too
            lo = min(lo, hi - grow)
        self._allocate(lo, grow)

    def _tick_ns(self, b: np.ndarray | int) -> np.ndarray:
        assert self.origin is not None
        return self.origin + np.round(np.asarray(b, dtype=np.float64) * self.period).astype(np.int64)

    # ---------------------------------------------------------------------------------------------- input

    def add(self, slot_index: int, t_ns: np.ndarray, values: np.ndarray) -> None:
        """One batch of a topic's messages: times (int64 ns, any order) and an (n, width) value matrix."""
        n = len(t_ns)
        if n == 0:
            return
        slot = self.slots[slot_index]
        t_ns = np.asarray(t_ns, dtype=np.int64)
        if self.origin is None:
            self.origin = int(t_ns.min())
        b = np.ceil(((t_ns - self.origin).astype(np.float64) - 1.0) / self.period).astype(np.int64)
        self._ensure(int(b.min()), int(b.max()))
        off = t_ns - self._tick_ns(b)
        # Keep, per bucket, the latest message (ties: the one that came last).
        if n > 1 and not bool(np.all(t_ns[1:] >= t_ns[:-1])):
            order = np.lexsort((np.arange(n), t_ns, b))
            b, off, values = b[order], off[order], values[order]
        last = np.ones(n, dtype=bool)
        last[:-1] = b[1:] != b[:-1]
        rows = b[last] - self._lo
        off = off[last]
        offsets = self._offs[slot_index]
        current = offsets[rows]
        newer = (current == self._empty) | (off >= current)
        rows = rows[newer]
        offsets[rows] = off[newer]
        self._mats[slot.matrix][rows, slot.column : slot.column + slot.width] = values[last][newer]
        t_max = int(t_ns.max())
        self._t_max = t_max if self._t_max is None else max(self._t_max, t_max)
        self._counts[slot_index] += n

    # ---------------------------------------------------------------------------------------------- output

    def finish(self) -> Aligned:
        """Hold values over empty ticks, trim to the span where every required topic has a value."""
        required = [i for i, s in enumerate(self.slots) if s.required]
        missing = [self.slots[i].topic for i in required if self._counts[i] == 0]
        if missing:
            raise LogReadError(f"{self.where}: no messages on {', '.join(missing)}")
        if not required or self._t_max is None or self.origin is None:
            raise LogReadError(f"{self.where}: no messages to build an event stream from")
        assert self.origin is not None
        k_end = int(np.floor((self._t_max - self.origin + 1) / self.period)) - self._lo
        firsts: dict[int, int | None] = {}
        for i in range(len(self.slots)):
            hits = np.flatnonzero(self._offs[i][: k_end + 1] != self._empty)
            firsts[i] = int(hits[0]) if hits.size else None
        never = [self.slots[i].topic for i in required if firsts[i] is None]
        if never:
            raise LogReadError(
                f"{self.where}: no moment when every selected topic has a value "
                f"({', '.join(never)} only after the event clock's last tick)"
            )
        k0 = max(firsts[i] for i in required)  # type: ignore[type-var]
        t0 = int(self._tick_ns(k0 + self._lo))
        n = k_end - k0 + 1
        ticks = self._tick_ns(np.arange(k0, k_end + 1) + self._lo)
        gaps: list[Gap] = []
        stale: dict[str, int] = {}
        for i, slot in enumerate(self.slots):
            if firsts[i] is None:
                continue
            # One topic at a time, so the temporaries stay one column long.
            offsets = self._offs[i][: k_end + 1]
            idx = np.where(offsets != self._empty, np.arange(k_end + 1), -1)
            np.maximum.accumulate(idx, out=idx)
            idx = idx[k0:]
            if not slot.required:
                idx[idx < 0] = firsts[i]  # the pose before its first message: its first value
            cols = slice(slot.column, slot.column + slot.width)
            matrix = self._mats[slot.matrix]
            matrix[k0 : k_end + 1, cols] = matrix[idx, cols]
            if slot.required:
                held_since = self._tick_ns(idx + self._lo) + offsets[idx]
                is_stale = (ticks - held_since) > self.max_gap_ns
                stale[slot.topic] = int(np.count_nonzero(is_stale))
                gaps.extend(_stale_runs(is_stale, held_since, ticks, t0))
            self._offs[i] = offsets[:0]
        matrices = {}
        for m, matrix in self._mats.items():
            view = matrix[k0 : k_end + 1]
            matrices[m] = view.copy() if n < 0.75 * len(matrix) else view
        self._mats, self._offs = {}, []
        return Aligned(
            time_s=np.arange(n, dtype=np.float64) / self.rate_hz,
            matrices=matrices,
            start_time_ns=t0,
            gaps=_merge(gaps),
            stale=stale,
            present=frozenset(self.slots[i].topic for i in range(len(self.slots)) if firsts[i] is not None),
        )


def _stale_runs(is_stale: np.ndarray, held_since: np.ndarray, ticks: np.ndarray, t0: int) -> list[Gap]:
    """Each run of stale ticks as a Gap from the held message to the next message (seconds from t0)."""
    if not is_stale.any():
        return []
    edges = np.flatnonzero(np.diff(np.r_[False, is_stale, False].astype(np.int8)))
    out = []
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        begin = held_since[start]
        end = held_since[stop] if stop < len(held_since) else ticks[stop - 1]
        out.append(Gap((int(begin) - t0) / 1e9, (int(end) - t0) / 1e9))
    return out


def _merge(gaps: list[Gap]) -> tuple[Gap, ...]:
    out: list[Gap] = []
    for g in sorted(gaps, key=lambda g: g.start_s):
        if out and g.start_s <= out[-1].end_s:
            out[-1] = Gap(out[-1].start_s, max(out[-1].end_s, g.end_s))
        else:
            out.append(g)
    return tuple(out)


def times_ns(times: Sequence[object], where: Callable[[int], str]) -> np.ndarray:
    """Message times as int64 ns. A time that is not a whole number within int64 (a text timestamp in a
    .db3 row, an MCAP log_time ≥ 2^63) is a LogReadError naming the message (`where(i)`)."""
    try:
        return np.asarray(times, dtype=np.int64)
    except (OverflowError, ValueError, TypeError):
        for i, t in enumerate(times):
            if not (isinstance(t, int | np.integer) and -(2**63) <= int(t) < 2**63):
                shown = repr(t) if len(repr(t)) <= 40 else repr(t)[:40] + "…"
                raise LogReadError(
                    f"{where(i)}: its time {shown} is not a whole number of nanoseconds within ±2^63; "
                    "the log is damaged"
                ) from None
        raise
