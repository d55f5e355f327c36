"""Topics → one event per step of the log: the log's own clock is its sensor messages.

The clock topics are the sensor topics (the action topics when there are none) at the slowest rate among
them, so every event carries a fresh value of every sensor. Their messages, sorted by time, form steps:
one clock topic gives one step per message; a group of per-sensor topics (/ir0 ... /ir7, one message each
per step) one step per group of messages less than a quarter of the median period apart, where a topic's
second message starts the next step. The window comes from the data (the clock topics' median period),
not from a configured rate. A message logged twice (same topic, same time) is one message.

Each step's time is its first message; its end is its last. A clock topic gives the latest of its messages
at or before the step's end; every other topic the latest message at or before the end plus half the
median period (an action stamped a few ms after its sensors belongs to them), never one from the next
step. A value older than the gap limit at its step is counted as stale and reported as a gap. Messages
may come in any order (MCAP files need not be sorted by log time); a duplicated message is one event.

Memory: the rule needs the whole clock (its median period decides which messages form one step), so no
event is final before the last message. The aligner keeps every message's time (8 bytes) and writes its
values straight into the final matrices, a topic's k-th message in row k of its columns, moving them to
their steps' rows in `finish` one topic at a time: the final arrays, the times and one topic's column
block, not every value beside the final arrays. A topic much faster than the clock keeps its values in an
array of its own instead of growing every matrix's rows.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from brec_inspect.errors import LogReadError
from brec_inspect.importers.alignment import Aligned, Slot, _merge, _stale_runs

SAME_STEP = 0.25
"""Messages closer than this fraction of the median period belong to one step."""
_BLOCK = 1 << 12
CLOCK_RATE_RATIO = 1.5
"""Sensor topics within this factor of the slowest one's period are clock topics."""
GROWTH = 1.125
"""Buffers grow by this factor (in place), so they end at most this much larger than their messages."""
FIRST_ROWS = 1024
SPILL_RATIO = 1.5
SPILL_SLACK = 4096
"""A topic whose messages outnumber SPILL_RATIO × a typical clock-like topic's + SPILL_SLACK (rows a batch
or an MCAP chunk apart) keeps its values apart rather than growing every matrix's rows."""


class StepAligner:
    """Collects batches of (time, values) per topic, then builds one event per step; see the docstring."""

    def __init__(
        self,
        where: str,
        slots: Sequence[Slot],
        widths: dict[str, int],
        max_gap_s: float,
        expected: Sequence[int | None] = (),
    ) -> None:
        """`expected`: per slot, the message count the log's index lists (None where it lists none): a
        buffer grows to it and no further while it holds the messages, so a right count leaves no growth
        room and a wrong one costs nothing."""
        self.where = where
        self.slots = list(slots)
        self.widths = dict(widths)
        self.max_gap_ns = max_gap_s * 1e9
        self._rows = {m: np.zeros((0, w), dtype=np.float64) for m, w in self.widths.items()}
        """Per matrix, the values as they came: a topic's k-th message in row k of its columns."""
        self._own: list[np.ndarray | None] = [None] * len(self.slots)
        """The values of a topic much faster than the clock, kept apart (else None)."""
        self._times = [np.zeros(0, dtype=np.int64) for _ in self.slots]
        self._counts = [0] * len(self.slots)
        self._expected = [c if c is not None and c > 0 else None for c in expected] or [None] * len(slots)
        self._in_order = [True] * len(self.slots)
        required = [i for i, s in enumerate(self.slots) if s.required]
        self._clock_like = [i for i in required if self.slots[i].matrix == "x"] or required
        self.period_ns = 0.0
        """The clock topics' median period (set by `finish`)."""

    def add(self, slot_index: int, t_ns: np.ndarray, values: np.ndarray) -> None:
        """One batch of a topic's messages: times (int64 ns, any order) and an (n, width) value matrix."""
        n = len(t_ns)
        if not n:
            return
        i = slot_index
        slot = self.slots[i]
        t_ns = np.asarray(t_ns, dtype=np.int64)
        k = self._counts[i]
        end = k + n
        times = self._times[i] = _room(self._times[i], end, self._expected[i])
        if self._in_order[i] and (
            (k and t_ns[0] < times[k - 1]) or (n > 1 and not bool(np.all(t_ns[1:] >= t_ns[:-1])))
        ):
            self._in_order[i] = False
        times[k:end] = t_ns
        cols = slice(slot.column, slot.column + slot.width)
        rows = self._rows[slot.matrix]
        if self._own[i] is None and end > len(rows) and end > self._row_limit(i):
            self._keep_apart(i)
        own = self._own[i]
        if own is None:
            if end > len(rows):
                rows = self._rows[slot.matrix] = _room(rows, end, self._rows_expected(slot.matrix))
            rows[k:end, cols] = values
        else:
            self._own[i] = _room(own, end, self._expected[i])
            self._own[i][k:end] = values
        self._counts[i] = end

    def _row_limit(self, i: int) -> float:
        """How far a topic's messages may grow the shared rows: SPILL_RATIO times the message count of a
        typical clock-like topic (sensors, else actions; the lower median of those that have started, so
        neither one that stopped early nor a fast one sets it), plus room for the batches of topics at one
        rate arriving a chunk apart; beyond it, its values are kept apart."""
        started = sorted(self._counts[j] for j in self._clock_like if j != i and self._counts[j])
        return SPILL_RATIO * started[(len(started) - 1) // 2] + SPILL_SLACK if started else float("inf")

    def _keep_apart(self, i: int) -> None:
        """Moves a topic's values out of the shared rows into an array of its own, and gives the rows
        back that no other topic of the matrix fills."""
        slot = self.slots[i]
        rows = self._rows[slot.matrix]
        self._own[i] = rows[: self._counts[i], slot.column : slot.column + slot.width].copy()
        used = [self._counts[j] for j in self._shared(slot.matrix)]
        if max(used, default=0) < len(rows):
            rows.resize((max(used, default=0), rows.shape[1]), refcheck=False)

    def _shared(self, matrix: str) -> list[int]:
        """The topics whose values are in `matrix`'s shared rows."""
        return [i for i, s in enumerate(self.slots) if s.matrix == matrix and self._own[i] is None]

    def _rows_expected(self, matrix: str) -> int | None:
        """The most messages the index lists for a topic whose values are in `matrix`'s shared rows."""
        counts = [self._expected[i] for i in self._shared(matrix)]
        return None if not counts or None in counts else max(c for c in counts if c is not None)

    def _topic(self, i: int) -> tuple[np.ndarray, np.ndarray | None]:
        """A topic's message times sorted (stable: of equal times, the one that came last is last), and
        where each sorted message's values are (its arrival row; None when they came in order)."""
        times = self._times[i]
        self._times[i] = np.zeros(0, dtype=np.int64)
        times.resize(self._counts[i], refcheck=False)  # the growth room back before the temporaries
        if self._in_order[i]:
            return times, None
        order = np.argsort(times, kind="stable")
        return times[order], order

    def finish(self) -> Aligned:
        """The events, trimmed to the steps where every required topic has a value."""
        required = [i for i, s in enumerate(self.slots) if s.required]
        missing = [self.slots[i].topic for i in required if not self._counts[i]]
        if missing:
            raise LogReadError(f"{self.where}: no messages on {', '.join(missing)}")
        if not required:
            raise LogReadError(f"{self.where}: no messages to build an event stream from")
        for i, own in enumerate(self._own):
            if own is not None:
                own.resize((self._counts[i], own.shape[1]), refcheck=False)
        for m, rows in self._rows.items():
            used = max([self._counts[i] for i in self._shared(m)], default=0)
            rows.resize((min(len(rows), used), rows.shape[1]), refcheck=False)
        topics = {i: self._topic(i) for i in range(len(self.slots))}
        clock = _clock_topics(self.slots, required, {i: t for i, (t, _) in topics.items()})
        self.period_ns = float(np.median([_period(topics[i][0]) for i in clock]))
        starts, ends = _steps([topics[i][0] for i in clock], self.period_ns)
        # Other topics: up to half a period after the step's end, but never into the next step.
        never = np.iinfo(np.int64).max
        after = ends + int(self.period_ns / 2) if np.isfinite(self.period_ns) else np.full_like(ends, never)
        reach = np.minimum(after, np.r_[starts[1:] - 1, never])
        del after
        limits = {i: ends if i in clock else reach for i in topics}
        # The first step at which a topic has a value: the first whose limit reaches its first message.
        first = max(int(np.searchsorted(limits[i], topics[i][0][0], side="left")) for i in required)
        if first >= len(starts):
            raise LogReadError(f"{self.where}: no moment when every selected topic has a value")
        starts = starts[first:]
        t0 = int(starts[0])
        n_events = len(starts)
        for m in self._rows:
            if len(self._rows[m]) < n_events:
                self._rows[m].resize((n_events, self._rows[m].shape[1]), refcheck=False)
        gaps = []
        stale: dict[str, int] = {}
        present = set()
        for i, slot in enumerate(self.slots):
            times, order = topics.pop(i)
            if not len(times):
                continue
            present.add(slot.topic)
            idx = np.searchsorted(times, limits.pop(i)[first:], side="right") - 1
            if not slot.required:
                idx[idx < 0] = 0  # the pose before its first message: its first value
            if slot.required:
                held_since = times[idx]
                is_stale = (starts - held_since) > self.max_gap_ns
                stale[slot.topic] = int(np.count_nonzero(is_stale))
                gaps.extend(_stale_runs(is_stale, held_since, starts, t0))
                del held_since, is_stale
            del times
            self._to_events(i, idx if order is None else order[idx], n_events)
            del idx, order
        del limits, ends, reach
        matrices = self._rows
        self._rows = {}
        for rows in matrices.values():
            rows.resize((n_events, rows.shape[1]), refcheck=False)
        return Aligned(
            time_s=(starts - t0) / 1e9,
            matrices=matrices,
            start_time_ns=t0,
            gaps=_merge(gaps),
            stale=stale,
            present=frozenset(present),
        )

    def _to_events(self, i: int, arrival: np.ndarray, n_events: int) -> None:
        """Topic i's value at each event (the rows `arrival` where its messages came) into the first
        n_events rows of its columns: read out whole before those rows are overwritten."""
        slot = self.slots[i]
        cols = slice(slot.column, slot.column + slot.width)
        own = self._own[i]
        values = own[arrival] if own is not None else self._rows[slot.matrix][arrival, cols]
        self._own[i] = None
        del own
        self._rows[slot.matrix][:n_events, cols] = values


def _room(buffer: np.ndarray, rows: int, expected: int | None = None) -> np.ndarray:
    """`buffer` with room for `rows` rows, grown in place by GROWTH at least (realloc: no second copy is
    held) but not past `expected` rows while they suffice. No view of a buffer outlives the statement that
    made it, so the resize cannot strand one."""
    if rows > len(buffer):
        grown = max(rows, int(len(buffer) * GROWTH), FIRST_ROWS)
        if expected is not None and expected >= rows:
            grown = min(grown, expected)
        buffer.resize((grown, *buffer.shape[1:]), refcheck=False)
    return buffer


def _period(times: np.ndarray) -> float:
    """A topic's median step between distinct message times, in ns (inf with fewer than two)."""
    steps = np.diff(times)
    steps = steps[steps > 0]
    return float(np.median(steps)) if steps.size else float("inf")


def _clock_topics(slots: Sequence[Slot], required: list[int], times: dict[int, np.ndarray]) -> list[int]:
    """The required sensor topics (else action topics) whose period is within CLOCK_RATE_RATIO of the
    slowest one's, ignoring topics with fewer than two distinct times where others have more."""
    sensors = [i for i in required if slots[i].matrix == "x"] or required
    periods = {i: _period(times[i]) for i in sensors}
    finite = {i: p for i, p in periods.items() if np.isfinite(p)}
    if not finite:
        return sensors
    slowest = max(finite.values())
    return [i for i, p in finite.items() if p * CLOCK_RATE_RATIO >= slowest]


def _runs(times: Sequence[np.ndarray], window: float) -> tuple[np.ndarray, np.ndarray]:
    """(first, last) time of each run of the topics' merged sorted times where neighbours are less than
    `window` apart. Merged a block of the longest topic's span at a time, so no temporary holds every
    clock message (eight /ir topics of a 1M-message bag)."""
    lead = max(times, key=len)
    cuts = lead[_BLOCK::_BLOCK].tolist()
    lo = [0] * len(times)
    starts: list[np.ndarray] = []
    ends: list[np.ndarray] = []
    previous: np.ndarray | None = None  # the last time before the block, as a one-element array
    for cut in [*cuts, None]:
        hi = [len(x) if cut is None else int(np.searchsorted(x, cut, side="left")) for x in times]
        block = np.concatenate([x[a:b] for x, a, b in zip(times, lo, hi, strict=True)])
        lo = hi
        if not len(block):
            continue
        block.sort()
        if previous is None:
            starts.append(block[:1])
        else:
            block = np.concatenate([previous, block])
        new = np.flatnonzero((block[1:] - block[:-1]) >= window) + 1
        starts.append(block[new])
        ends.append(block[new - 1])
        previous = block[-1:]
    assert previous is not None
    ends.append(previous)
    return np.concatenate(starts), np.concatenate(ends)


def _steps(times: Sequence[np.ndarray], period_ns: float) -> tuple[np.ndarray, np.ndarray]:
    """(first, last) message time of each step, from the clock topics' sorted message times.

    Messages less than SAME_STEP periods apart form one step, except that a topic's second message at
    another time starts a new step (one message per topic and step); equal times of one topic are one
    message logged twice.
    """
    window = SAME_STEP * period_ns if np.isfinite(period_ns) else 0.0
    starts, ends = _runs(times, window)
    # Steps where a topic has two messages at different times are split message by message.
    flagged: set[int] = set()
    for x in times:
        g = np.searchsorted(starts, x, side="right") - 1
        flagged.update(np.unique(g[1:][(g[1:] == g[:-1]) & (x[1:] != x[:-1])]).tolist())
    if not flagged:
        return starts, ends
    split_starts, split_ends = [], []
    for gi in sorted(flagged):
        members = sorted(
            (int(v), k)
            for k, x in enumerate(times)
            for v in x[np.searchsorted(x, starts[gi], "left") : np.searchsorted(x, ends[gi], "right")]
        )
        seen: dict[int, int] = {}
        begin = members[0][0]
        previous = begin
        for v, k in members:
            if k in seen and seen[k] != v:
                split_starts.append(begin)
                split_ends.append(previous)
                begin, seen = v, {}
            seen[k] = v
            previous = v
        split_starts.append(begin)
        split_ends.append(previous)
    keep = np.ones(len(starts), dtype=bool)
    keep[sorted(flagged)] = False
    starts = np.sort(np.r_[starts[keep], np.asarray(split_starts, dtype=np.int64)])
    ends = np.sort(np.r_[ends[keep], np.asarray(split_ends, dtype=np.int64)])
    return starts, ends
