"""The step aligner (importers/steps.py) against the one that holds every message (tests/reference_steps.py):
the same events, values, gaps, stale counts and errors on irregular logs (jitter, missing, duplicated and
out-of-order messages, topics that stop early or start late, topics faster and slower than the clock,
batches of any size), and a traced peak memory of the final arrays plus the message times, not of every
message's values held beside them."""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable

import numpy as np
import pytest
from reference_steps import HoldingStepAligner

from brec_inspect.errors import LogReadError
from brec_inspect.importers.alignment import Slot
from brec_inspect.importers.steps import StepAligner

T0 = 1_700_000_000_000_000_000
PERIOD = 100_000_000

Batches = list[tuple[int, np.ndarray, np.ndarray]]


def _layout(widths: list[tuple[str, int]]) -> tuple[list[Slot], dict[str, int]]:
    slots, columns = [], {"x": 0, "y": 0}
    for k, (matrix, width) in enumerate(widths):
        slots.append(Slot(f"/t{k}", matrix, columns.get(matrix, 0), width, required=matrix != "pose"))
        columns[matrix] = columns.get(matrix, 0) + width
    return slots, columns


def _topic_times(rng: np.random.Generator, n_steps: int, rate: float, offset_ns: int) -> np.ndarray:
    n = max(1, int(n_steps * rate))
    jitter = rng.uniform(-0.05, 0.05, n) * PERIOD / rate
    return (T0 + offset_ns + np.arange(n) * (PERIOD / rate) + jitter).astype(np.int64)


def _irregular(seed: int) -> tuple[list[Slot], dict[str, int], Batches]:
    """A random log: 1-9 sensor topics, 0-2 action topics and maybe a pose, each with its own rate,
    offset, gaps, duplicates, early end or late start, cut into batches of random sizes in random order."""
    rng = np.random.default_rng(seed)
    long = rng.random() < 0.1  # long enough for a fast topic to keep its values apart
    n_steps = int(rng.integers(3000, 6000) if long else rng.integers(1, 400))
    widths = [("x", int(rng.integers(1, 4))) for _ in range(int(rng.integers(1, 10)))]
    widths += [("y", int(rng.integers(1, 3))) for _ in range(int(rng.integers(0, 3)))]
    if rng.random() < 0.4:
        widths.append(("pose", 3))
    slots, columns = _layout(widths)
    batches: Batches = []
    for i, slot in enumerate(slots):
        rate = float(rng.choice([1.0, 1.0, 1.0, 0.3, 0.5, 2.0, 3.0, 5.0])) if slot.matrix != "x" else 1.0
        if slot.matrix == "x" and rng.random() < 0.15:
            rate = float(rng.choice([0.5, 2.0, 4.0]))
        times = _topic_times(rng, n_steps, rate, int(rng.integers(0, 3_000_000)))
        if rng.random() < 0.5:  # missing messages
            times = times[rng.random(len(times)) > 0.1] if len(times) > 2 else times
        if rng.random() < 0.3 and len(times) > 4:  # stops early, or starts late
            cut = int(rng.integers(1, len(times)))
            times = times[:cut] if rng.random() < 0.5 else times[cut:]
        if rng.random() < 0.3 and len(times):  # logged twice, with other values
            times = np.sort(np.r_[times, rng.choice(times, size=1 + len(times) // 20)])
        if rng.random() < 0.1:  # a topic of one distinct time
            times = np.full(max(1, len(times) // 50), times[0] if len(times) else T0)
        values = rng.normal(size=(len(times), slot.width))
        if rng.random() < 0.4:  # out of order (an MCAP file need not be sorted)
            order = np.arange(len(times))
            swaps = rng.integers(0, len(times), size=(len(times) // 5 + 1, 2)) if len(times) else []
            for a, b in swaps:
                order[a], order[b] = order[b], order[a]
            times, values = times[order], values[order]
        start = 0
        while start < len(times):
            size = int(rng.choice([1, 7, 64, 1024, 5000]))
            batches.append((i, times[start : start + size], values[start : start + size]))
            start += size
    if rng.random() < 0.5:
        batches = [batches[k] for k in rng.permutation(len(batches))]
    else:  # roughly in log-time order, as a reader yields them
        batches.sort(key=lambda b: int(b[1].min()))
    return slots, columns, batches


def _outcome(
    make: Callable, slots: list[Slot], columns: dict[str, int], batches: Batches, *expected: int | None
) -> tuple:
    aligner = make("log", slots, columns, 0.35, *([list(expected)] if expected else []))
    for i, t, v in batches:
        aligner.add(i, t.copy(), v.copy())
    try:
        out = aligner.finish()
    except LogReadError as err:
        return ("error", str(err))
    return (
        out.time_s.tobytes(),
        {m: (a.shape, a.tobytes()) for m, a in out.matrices.items()},
        out.start_time_ns,
        out.gaps,
        out.stale,
        out.present,
        aligner.period_ns,
    )


@pytest.mark.parametrize("seed", range(300))
def test_irregular_logs_give_what_the_holding_aligner_gives(seed: int) -> None:
    """Also with the index's message counts as capacity hints: right, wrong (a damaged index) or none."""
    slots, columns, batches = _irregular(seed)
    counts = [sum(len(t) for j, t, _ in batches if j == i) for i in range(len(slots))]
    rng = np.random.default_rng(seed)
    hints = {
        0: counts,
        1: [int(c * rng.choice([0.5, 0.9, 1.1, 3.0, 1e6])) for c in counts],
        2: [None if rng.random() < 0.5 else c for c in counts],
    }[seed % 3]
    assert _outcome(StepAligner, slots, columns, batches, *hints) == _outcome(
        HoldingStepAligner, slots, columns, batches
    )


def _cases() -> dict[str, tuple[list[Slot], dict[str, int], Batches]]:
    slots, columns = _layout([("x", 1), ("x", 1), ("y", 2), ("pose", 3)])
    one = np.ones((1, 1))
    t = np.array([T0], dtype=np.int64)
    return {
        "a required topic without messages": (slots, columns, [(0, t, one), (3, t, np.ones((1, 3)))]),
        "only a pose": (*_layout([("pose", 3)]), [(0, t, np.ones((1, 3)))]),
        "one message each, at one time": (
            slots,
            columns,
            [(0, t, one), (1, t, one), (2, t, np.ones((1, 2)))],
        ),
        "the action only after the last step": (
            slots,
            columns,
            [(0, t, one), (1, t, one), (2, t + 10 * PERIOD, np.ones((1, 2)))],
        ),
    }


@pytest.mark.parametrize("case", list(_cases()))
def test_edge_cases_give_what_the_holding_aligner_gives(case: str) -> None:
    slots, columns, batches = _cases()[case]
    assert _outcome(StepAligner, slots, columns, batches) == _outcome(
        HoldingStepAligner, slots, columns, batches
    )


def _peak_and_final(make: Callable, n_steps: int, stops_early: bool = False) -> tuple[int, int, int]:
    """(traced peak, final arrays' bytes, message times' bytes) of aligning eight 4-wide sensor topics
    and a 2-wide action, n_steps messages each (the first sensor only a tenth of them where
    `stops_early`), fed in 1024-message batches in log-time order."""
    slots, columns = _layout([("x", 4)] * 8 + [("y", 2)])
    rng = np.random.default_rng(0)
    batch = 1024
    messages = 0
    tracemalloc.start()
    try:
        aligner = make("log", slots, columns, 0.35)
        for start in range(0, n_steps, batch):
            k = np.arange(start, min(start + batch, n_steps))
            for i, slot in enumerate(slots):
                if stops_early and i == 0 and start >= n_steps // 10:
                    continue
                t = T0 + k * PERIOD + 400_000 * i + rng.integers(-2_000_000, 2_000_000, len(k))
                aligner.add(i, t, rng.normal(size=(len(k), slot.width)))
                messages += len(k)
        out = aligner.finish()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    final = out.time_s.nbytes + sum(a.nbytes for a in out.matrices.values())
    assert len(out.time_s) == n_steps
    return peak, final, 8 * messages


@pytest.mark.parametrize("stops_early", [False, True], ids=["every topic", "a sensor stops early"])
def test_peak_memory_is_the_final_arrays_and_the_times_not_every_value(stops_early: bool) -> None:
    """The old aligner held every message's values beside the final arrays (about 2 × final + times);
    this one writes them into the final rows: final + times + one topic's block, well under 1.6 × final
    + times, also where a sensor topic stops early (the others still share the final rows)."""
    n_steps = 40_000
    peak, final, times = _peak_and_final(StepAligner, n_steps, stops_early)
    assert peak <= 1.6 * final + times, (peak, final, times)
    held, _, _ = _peak_and_final(HoldingStepAligner, n_steps, stops_early)
    assert held > 1.6 * final + times, (held, final, times)  # the bound tells the two apart
