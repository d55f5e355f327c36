"""Cut, flipped and overwritten bytes in the sample-log formats (ROS1 bag, ROS2 mcap and .db3 bags, JSON
MCAP): every variant must end in a valid event stream or a one-line BrecError, never another exception,
never a hang.

The files are the sample copies' format, written by lab/write_ros.py from the simulator's
L-demonstration, shortened to 40 samples so that hundreds of variants run in seconds.
"""

from __future__ import annotations

import shutil
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from brec_inspect.importers import describe_log, load_log
from lab import write_ros
from lab.simulator import simulate_l_demonstration

VARIANTS_PER_FORMAT = 75
CASE_LIMIT_S = 5.0
SEED = 20240101


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang()


@pytest.fixture(scope="module")
def originals(tmp_path_factory) -> dict[str, Path]:
    run = simulate_l_demonstration()
    n = 40
    out = tmp_path_factory.mktemp("fuzz_originals")
    paths = write_ros.write_ros_copies(out, "l", run.time_s[:n], run.ir[:n], run.wheels[:n], run.pose[:n])
    return dict(zip(write_ros.FORMATS, paths, strict=True))


def _target(path: Path) -> Path:
    """The file whose bytes are damaged: the file itself, or a bag folder's storage file."""
    if path.is_dir():
        return next(p for p in sorted(path.iterdir()) if p.suffix in (".mcap", ".db3"))
    return path


def _damage(data: bytes, rng: np.random.Generator) -> tuple[str, bytes]:
    kind = rng.choice(["cut", "flip", "overwrite", "zero", "cut+flip"])
    b = bytearray(data)
    if kind in ("cut", "cut+flip"):
        b = b[: int(rng.integers(0, len(b)))]
    if kind in ("flip", "cut+flip") and b:
        for i in rng.integers(0, len(b), size=int(rng.integers(1, 9))):
            b[i] ^= 1 << int(rng.integers(0, 8))
    if kind in ("overwrite", "zero") and b:
        start = int(rng.integers(0, len(b)))
        length = int(rng.integers(1, 65))
        span = (
            rng.integers(0, 256, size=length, dtype=np.uint8).tobytes()
            if kind == "overwrite"
            else bytes(length)
        )
        b[start : start + length] = span[: len(b) - start]
    return str(kind), bytes(b)


def test_damaged_files_end_in_a_stream_or_a_clear_error(originals, tmp_path):
    rng = np.random.default_rng(SEED)
    outcomes = {"stream": 0, "error": 0}
    failures = []
    slowest = 0.0
    previous = signal.signal(signal.SIGALRM, _alarm)
    started = time.perf_counter()
    try:
        for fmt, original in originals.items():
            target = _target(original)
            data = target.read_bytes()
            for i in range(VARIANTS_PER_FORMAT):
                case = tmp_path / f"{fmt}_{i}"
                if original.is_dir():
                    shutil.copytree(original, case)
                    damaged = case / target.name
                else:
                    case.mkdir()
                    damaged = case / original.name
                kind, bad = _damage(data, rng)
                damaged.write_bytes(bad)
                log = case if original.is_dir() else damaged
                t0 = time.perf_counter()
                signal.setitimer(signal.ITIMER_REAL, CASE_LIMIT_S)
                try:
                    describe_log(log)
                    stream = load_log(log)
                    assert stream.n_samples > 0 and np.isfinite(stream.events).all()
                    outcomes["stream"] += 1
                except BrecError as err:
                    text = str(err)
                    if "\n" in text or not text.strip():
                        failures.append((fmt, i, kind, f"not one line: {text!r}"))
                    outcomes["error"] += 1
                except _Hang:
                    failures.append((fmt, i, kind, f"no result within {CASE_LIMIT_S} s"))
                except Exception as err:  # this is what the test looks for
                    failures.append((fmt, i, kind, f"{type(err).__name__}: {err}"))
                finally:
                    signal.setitimer(signal.ITIMER_REAL, 0)
                slowest = max(slowest, time.perf_counter() - t0)
                shutil.rmtree(case)
    finally:
        signal.signal(signal.SIGALRM, previous)
    total = sum(outcomes.values())
    assert not failures, f"{len(failures)} of {total} variants escaped: {failures[:10]}"
    assert total == VARIANTS_PER_FORMAT * len(originals)
    # Both outcomes occur: the damage is not all fatal (a flipped value) nor all harmless.
    assert outcomes["stream"] > 20 and outcomes["error"] > 80, outcomes
    print(f"{total} variants in {time.perf_counter() - started:.1f} s: {outcomes}, slowest {slowest:.2f} s")
