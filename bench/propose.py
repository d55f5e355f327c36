"""How fast and how right is `label --propose` as logs grow?

    .venv/bin/python -m bench.propose
    .venv/bin/python -m bench.propose --samples 10000 100000 300000 --channels 26

Each log is a made-up 100 Hz robot with `--channels` channels whose levels and motion change every 20 s
(a random posture plus a sine of a random frequency per span, noise on top). For each length: the time
of `brec_inspect.labels.proposal.propose` (best of --repeat), its ratio to the shortest log's, the block
size it searched on, and the boundary recall and precision within ±0.5 s.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from brec_inspect.labels.proposal import propose
from brec_inspect.stream import EventStream, StreamSource

RATE_HZ = 100.0
SPAN_S = 20.0
TOLERANCE_S = 0.5


def made_log(n_samples: int, channels: int, seed: int) -> tuple[EventStream, list[float]]:
    """A log whose behaviour changes every SPAN_S seconds, and those change times."""
    rng = np.random.default_rng(seed)
    span = int(SPAN_S * RATE_HZ)
    pieces = []
    for start in range(0, n_samples, span):
        n = min(span, n_samples - start)
        t = np.arange(n)[:, None] / RATE_HZ
        posture = rng.normal(0, 1, channels)
        frequency = rng.uniform(0.2, 2.0)
        motion = 0.5 * np.sin(2 * np.pi * frequency * t + rng.uniform(0, 6.3, channels))
        pieces.append(posture + motion + rng.normal(0, 0.05, (n, channels)))
    values = np.vstack(pieces)
    half = channels // 2
    stream = EventStream(
        np.arange(n_samples) / RATE_HZ, values[:, :half], values[:, half:],
        tuple(f"joint{i}" for i in range(half)), tuple(f"torque{i}" for i in range(channels - half)),
        StreamSource("made.csv", "bench"),
    )  # fmt: skip
    return stream, [k * SPAN_S for k in range(1, len(pieces))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, nargs="+", default=[10_000, 100_000])
    parser.add_argument("--channels", type=int, default=26)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    propose(made_log(4000, args.channels, 0)[0])  # imports ruptures once, outside the timings
    table = Table(title=f"label --propose on {args.channels} channels at {RATE_HZ:g} Hz, a change every "
                  f"{SPAN_S:g} s")  # fmt: skip
    for column in ("samples", "seconds", "× shortest", "block", "recall", "precision"):
        table.add_column(column, justify="right")
    first = None
    for n in args.samples:
        stream, truth = made_log(n, args.channels, seed=n)
        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            proposal = propose(stream)
            times.append(time.perf_counter() - start)
        best = min(times)
        first = first or best
        found = proposal.boundaries_s
        recall = np.mean([any(abs(f - b) <= TOLERANCE_S for f in found) for b in truth]) if truth else 1.0
        precision = np.mean([any(abs(f - b) <= TOLERANCE_S for b in truth) for f in found]) if found else 1.0
        table.add_row(f"{n:,}", f"{best:.2f}", f"{best / first:.1f}", str(proposal.block_samples),
                      f"{recall:.2f}", f"{precision:.2f}")  # fmt: skip
    Console().print(table)


if __name__ == "__main__":
    main()
