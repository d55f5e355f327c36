"""Training the default library's small networks: autograd + torch.optim.Adam against the hand-written step.

Both train the same ten nets (a β controller and an AANN per skill of the default library, on
sample_logs/skills/*.csv prepared as `SkillLibrary.train` prepares them: resampled, scaled to [0, 1]) with
the same seeds and hyper-parameters (paper §IV: 5 hidden nodes, 100 epochs; mini-batches of 32, Adam 0.01):
the product's trainer (brec_inspect.models.nets.train_batched, gradients and Adam written out by hand) and
the same training with autograd and torch.optim.Adam (nets.train_batched_autograd). They run alternately
REPEATS times each in one process; printed are the median seconds of each (wall clock, and CPU time of the
training thread, which a busy machine disturbs less), the ratios autograd / hand-written and the largest
difference between the two sets of trained weights; then the same with each run in a new process, as
`brec-inspect train` runs (one-time costs of the process included, imports of the code and data loading
excluded). Last, the whole default library (`default_library.build`: reading the CSVs, nets, S-Comparison)
is trained once with the product's trainer, for the figure users see.

Run: .venv/bin/python -m bench.train_nets [--repeats N] [--epochs N]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from brec_inspect.importers import load_log
from brec_inspect.models import defaults, nets
from brec_inspect.models.aann import AANNComparison
from brec_inspect.models.beta import BetaComparison
from brec_inspect.scaling import ChannelScaler
from brec_inspect.stream import DEFAULT_RATE_HZ, resample
from lab.default_library import build, sample_skill_paths

ROOT = Path(__file__).resolve().parents[1]


def library_tasks(epochs: int) -> list[nets.NetTask]:
    """The nets the default library trains, in its order (β controllers, then AANNs)."""
    demos = {skill: [resample(load_log(p), DEFAULT_RATE_HZ)] for skill, p in sample_skill_paths(ROOT).items()}
    scaler = ChannelScaler.fit([s for streams in demos.values() for s in streams])
    scaled = {skill: [scaler.transform(s)[0] for s in streams] for skill, streams in demos.items()}
    recognizers = (BetaComparison(epochs=epochs), AANNComparison(epochs=epochs))
    return [t for r in recognizers for t in r.network_tasks(scaled)]


def trainers(epochs: int) -> dict[str, Callable[[nets.Batched], torch.Tensor]]:
    return {
        "hand-written": lambda net: nets.train_batched(net, epochs, nets.LEARNING_RATE),
        "autograd": lambda net: nets.train_batched_autograd(net, epochs, nets.LEARNING_RATE),
    }


def train_once(
    name: str, tasks: list[nets.NetTask], epochs: int
) -> tuple[float, float, list[nets.NetWeights]]:
    """Wall and thread CPU seconds of one training with trainer `name`, and the trained weights."""
    start, start_cpu = time.perf_counter(), time.thread_time()
    net = nets.batched(tasks, defaults.HIDDEN, nets.BATCH_SIZE, torch.device("cpu"))
    weights = net.weights(trainers(epochs)[name](net), tasks)
    return time.perf_counter() - start, time.thread_time() - start_cpu, weights


def fresh_processes(repeats: int, epochs: int) -> None:
    """Each trainer once per new process, as `brec-inspect train` runs it: one-time costs included (the
    first torch.optim optimizer of a process imports torch._dynamo)."""
    runs: dict[str, list[tuple[float, float]]] = {name: [] for name in trainers(epochs)}
    for _ in range(repeats):
        for name in runs:
            cmd = [sys.executable, "-m", "bench.train_nets", "--child", name, "--epochs", str(epochs)]
            out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=ROOT).stdout.split()
            runs[name].append((float(out[0]), float(out[1])))
    report(
        "fresh process",
        {name: [w for w, _ in r] for name, r in runs.items()},
        {name: [c for _, c in r] for name, r in runs.items()},
    )


def report(title: str, wall: dict[str, list[float]], cpu: dict[str, list[float]]) -> None:
    print(f"== {title}")
    for clock, runs_of in (("wall", wall), ("cpu", cpu)):
        for name, runs in runs_of.items():
            listed = ", ".join(f"{s:.2f}" for s in runs)
            print(f"  {clock:>4} {name:>12}: median {statistics.median(runs):.2f} s  (runs {listed})")
        ratio = statistics.median(runs_of["autograd"]) / statistics.median(runs_of["hand-written"])
        print(
            f"  {clock:>4} autograd / hand-written: {ratio:.2f}x (hand-written stays the default above 1.5x)"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs of each trainer")
    parser.add_argument("--epochs", type=int, default=defaults.EPOCHS)
    parser.add_argument("--child", choices=("hand-written", "autograd"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    torch.set_num_threads(1)  # as nets.train_networks trains on the CPU
    tasks = library_tasks(args.epochs)
    if args.child:
        wall, cpu, _ = train_once(args.child, tasks, args.epochs)
        print(wall, cpu)
        return 0
    sizes = ", ".join(f"{len(t.inputs)}x{t.inputs.shape[1]}->{t.targets.shape[1]}" for t in tasks)
    print(f"== {len(tasks)} nets, {args.epochs} epochs, hidden {defaults.HIDDEN}: {sizes}")
    seconds: dict[str, list[float]] = {name: [] for name in trainers(args.epochs)}
    cpu: dict[str, list[float]] = {name: [] for name in seconds}
    trained: dict[str, list[nets.NetWeights]] = {}
    for _ in range(args.repeats):
        for name in seconds:
            wall_s, cpu_s, trained[name] = train_once(name, tasks, args.epochs)
            seconds[name].append(wall_s)
            cpu[name].append(cpu_s)
    report(f"in one process, {args.repeats} runs each", seconds, cpu)
    diff = max(
        float(np.abs(getattr(a, k) - getattr(m, k)).max())
        for a, m in zip(trained["autograd"], trained["hand-written"], strict=True)
        for k in ("w1", "b1", "w2", "b2")
    )
    print(f"  largest difference between the two trainers' weights: {diff:.2e}")
    fresh_processes(args.repeats, args.epochs)
    start = time.perf_counter()
    build(ROOT, progress=False)
    print(f"== the whole default library (default_library.build): {time.perf_counter() - start:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
