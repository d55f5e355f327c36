"""A deterministic Khepera simulator: the source of the bundled sample logs and of never-seen test tasks."""

from lab.simulator.run import SimulatedRun, TruthReading
from lab.simulator.scenarios import (
    simulate_composite_task,
    simulate_l_demonstration,
    simulate_skill_demo,
    simulate_slalom_demonstration,
)

__all__ = [
    "SimulatedRun",
    "TruthReading",
    "simulate_composite_task",
    "simulate_l_demonstration",
    "simulate_skill_demo",
    "simulate_slalom_demonstration",
]
