"""The step aligner that holds every message until `finish`: the reference the tests hold
`brec_inspect.importers.steps.StepAligner` against (same events, values, gaps and errors for any input).

What follows is its rule, which both implement:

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
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from brec_inspect.errors import LogReadError
from brec_inspect.importers.alignment import Aligned, Slot, _merge, _stale_runs
from brec_inspect.importers.steps import _clock_topics, _period  # the clock rule, which did not change

SAME_STEP = 0.25
"""Messages closer than this fraction of the median period belong to one step."""
_BLOCK = 1 << 16
"""Sensor topics within this factor of the slowest one's period are clock topics."""


class HoldingStepAligner:
    """Collects batches of (time, values) per topic, then builds one event per step; see the docstring."""

    def __init__(self, where: str, slots: Sequence[Slot], widths: dict[str, int], max_gap_s: float) -> None:
        self.where = where
        self.slots = list(slots)
        self.widths = dict(widths)
        self.max_gap_ns = max_gap_s * 1e9
        self._times: list[list[np.ndarray]] = [[] for _ in self.slots]
        self._values: list[list[np.ndarray]] = [[] for _ in self.slots]
        self.period_ns = 0.0
        """The clock topics' median period (set by `finish`)."""

    def add(self, slot_index: int, t_ns: np.ndarray, values: np.ndarray) -> None:
        """One batch of a topic's messages: times (int64 ns, any order) and an (n, width) value matrix."""
        if len(t_ns):
            self._times[slot_index].append(np.asarray(t_ns, dtype=np.int64))
            self._values[slot_index].append(np.asarray(values, dtype=np.float64))

    def _topic(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """A topic's messages sorted by time (stable: of equal times, the one that came last is last)."""
        times = np.concatenate(self._times[i]) if self._times[i] else np.zeros(0, np.int64)
        values = np.concatenate(self._values[i]) if self._values[i] else np.zeros((0, self.slots[i].width))
        self._times[i], self._values[i] = [], []
        if len(times) > 1 and not bool(np.all(times[1:] >= times[:-1])):
            order = np.argsort(times, kind="stable")
            times, values = times[order], values[order]
        return times, values

    def finish(self) -> Aligned:
        """The events, trimmed to the steps where every required topic has a value."""
        required = [i for i, s in enumerate(self.slots) if s.required]
        missing = [self.slots[i].topic for i in required if not self._times[i]]
        if missing:
            raise LogReadError(f"{self.where}: no messages on {', '.join(missing)}")
        if not required:
            raise LogReadError(f"{self.where}: no messages to build an event stream from")
        topics = {i: self._topic(i) for i in range(len(self.slots))}
        clock = _clock_topics(self.slots, required, {i: t for i, (t, _) in topics.items()})
        self.period_ns = float(np.median([_period(topics[i][0]) for i in clock]))
        starts, ends = _steps([topics[i][0] for i in clock], self.period_ns)
        # Other topics: up to half a period after the step's end, but never into the next step.
        never = np.iinfo(np.int64).max
        after = ends + int(self.period_ns / 2) if np.isfinite(self.period_ns) else np.full_like(ends, never)
        reach = np.minimum(after, np.r_[starts[1:] - 1, never])
        limits = {i: ends if i in clock else reach for i in topics}
        # The first step at which a topic has a value: the first whose limit reaches its first message.
        first = max(int(np.searchsorted(limits[i], topics[i][0][0], side="left")) for i in required)
        if first >= len(starts):
            raise LogReadError(f"{self.where}: no moment when every selected topic has a value")
        starts = starts[first:]
        t0 = int(starts[0])
        matrices = {m: np.zeros((len(starts), w), dtype=np.float64) for m, w in self.widths.items()}
        gaps = []
        stale: dict[str, int] = {}
        present = set()
        for i, slot in enumerate(self.slots):
            times, values = topics.pop(i)
            if not len(times):
                continue
            present.add(slot.topic)
            idx = np.searchsorted(times, limits.pop(i)[first:], side="right") - 1
            if not slot.required:
                idx[idx < 0] = 0  # the pose before its first message: its first value
            matrices[slot.matrix][:, slot.column : slot.column + slot.width] = values[idx]
            if slot.required:
                held_since = times[idx]
                is_stale = (starts - held_since) > self.max_gap_ns
                stale[slot.topic] = int(np.count_nonzero(is_stale))
                gaps.extend(_stale_runs(is_stale, held_since, starts, t0))
            del times, values, idx
        return Aligned(
            time_s=(starts - t0) / 1e9,
            matrices=matrices,
            start_time_ns=t0,
            gaps=_merge(gaps),
            stale=stale,
            present=frozenset(present),
        )


def _steps(times: Sequence[np.ndarray], period_ns: float) -> tuple[np.ndarray, np.ndarray]:
    """(first, last) message time of each step, from the clock topics' sorted message times.

    Messages less than SAME_STEP periods apart form one step, except that a topic's second message at
    another time starts a new step (one message per topic and step); equal times of one topic are one
    message logged twice. Temporaries stay one clock-message array long (a 1M-message bag).
    """
    if len(times) == 1:
        t = times[0]
    else:
        t = np.concatenate(times)
        t.sort()
    window = SAME_STEP * period_ns if np.isfinite(period_ns) else 0.0
    # Step boundaries block by block, so no temporary is as long as the messages.
    last = len(t) - 1
    first = np.concatenate(
        [np.zeros(0, np.int64)]
        + [
            np.flatnonzero((t[j + 1 : min(j + _BLOCK, last) + 1] - t[j : min(j + _BLOCK, last)]) >= window)
            + j
            + 1
            for j in range(0, last, _BLOCK)
        ]
    )
    starts = np.r_[t[0], t[first]]
    ends = np.r_[t[first - 1], t[-1]]
    del t, first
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
