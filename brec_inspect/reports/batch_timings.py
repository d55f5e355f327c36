"""timings.json: where a batch's time went, per log (its phases) and per process (start-up, work, waiting).

A parallel batch is only as fast as its serial parts let it be: the processes' start-up before their
first log, the wait for the slowest process at the end, and the index written after all of them. Each
log's record says which process reported it and when (`LogResult.span`), so the file shows those parts
beside the per-log work, in seconds from the start of the batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol


class _Reported(Protocol):
    log: str
    timings_s: dict[str, float]
    span: tuple[int, float, float]


def batch_timings(
    runner: str, phases: Sequence[str], started_at: float, wall_s: float, index_s: float,
    results: Sequence[_Reported],
) -> dict:  # fmt: skip
    """The timings.json document of a batch that started at epoch `started_at` and ran `wall_s` seconds
    (the logs) plus `index_s` (the index and its files)."""
    processes: dict[int, list[tuple[float, float]]] = {}
    for r in results:
        pid, start, end = r.span
        if pid:
            processes.setdefault(pid, []).append((start - started_at, end - started_at))
    per_process = [
        {
            "first_log_at_s": round(min(s for s, _ in spans), 4),
            "last_log_done_s": round(max(e for _, e in spans), 4),
            "busy_s": round(sum(e - s for s, e in spans), 4),
            "logs": len(spans),
        }
        for spans in processes.values()
    ]
    per_process.sort(key=lambda p: p["first_log_at_s"])
    return {
        "runner": runner,
        "wall_s": round(wall_s, 4),  # rounded as the spans are: rounding keeps busy_s <= wall_s
        "index_s": round(index_s, 4),
        "processes": per_process,
        "logs": [
            {"log": r.log, **{f"{p}_s": r.timings_s.get(p, 0.0) for p in phases}, "process": r.span[0]}
            for r in results
        ],
    }
