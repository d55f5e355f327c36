"""A deterministic Khepera simulator: the source of the bundled sample logs and of never-seen test tasks."""

from brec_inspect.simulator.run import SimulatedRun, TruthReading
from brec_inspect.simulator.scenarios import (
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
