"""The bundled sample logs: which simulated runs they are, and writing them (sample_logs/generate.py).

Kept in the package so other writers of the same logs (the ROS/MCAP copies) and the tests get exactly
the runs behind the shipped CSVs, pose included.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from brec_inspect.fileio import atomic_write_text
from lab.simulator.driver import SKILLS
from lab.simulator.run import SimulatedRun
from lab.simulator.scenarios import (
    simulate_l_demonstration,
    simulate_skill_demo,
    simulate_slalom_demonstration,
)

SAMPLE_SEED = 0
"""Seed of every skill demonstration; demonstrator 0 (one person) demonstrates everything."""


@dataclass(frozen=True)
class SampleLog:
    """One shipped log: its path under sample_logs/, whether a truth JSON goes beside it, and its run."""

    relative_path: str
    with_truth: bool
    make: Callable[[], SimulatedRun]

    @property
    def truth_path(self) -> str:
        return self.relative_path.removesuffix(".csv") + ".truth.json"


def sample_logs() -> tuple[SampleLog, ...]:
    """Every shipped log, in the order they are written."""
    demos = tuple(
        SampleLog(f"skills/{skill}.csv", False, _demo(skill)) for skill in SKILLS
    )  # one demonstration per skill, ~4000 samples each
    return (
        *demos,
        SampleLog("l_demonstration.csv", True, simulate_l_demonstration),
        SampleLog("slalom_demonstration.csv", True, simulate_slalom_demonstration),
    )


def generate(out_dir: str | Path) -> Iterator[tuple[SampleLog, SimulatedRun]]:
    """Simulate and write every sample log (CSV, and truth JSON where there is one) under `out_dir`.

    Yields each log and its run as it is written, so a caller can report progress or reuse the run.
    """
    out = Path(out_dir)
    for log in sample_logs():
        run = log.make()
        run.write_csv(out / log.relative_path)
        _readable(out / log.relative_path)
        if log.with_truth:
            truth = run.truth_dict(Path(log.relative_path).name)
            atomic_write_text(out / log.truth_path, json.dumps(truth, indent=2) + "\n")
            _readable(out / log.truth_path)
        yield log, run


def _readable(path: Path) -> None:
    """Shipped data is world-readable (the atomic writer's temporary file starts as 0600)."""
    path.chmod(0o644)


def _demo(skill: str) -> Callable[[], SimulatedRun]:
    return lambda: simulate_skill_demo(skill, SAMPLE_SEED, demonstrator=0)
