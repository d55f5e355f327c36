"""The measurements the recognizers' defaults were chosen from (S-Comparison's H and σ, the AANN error unit).

    .venv/bin/python -m bench.tune_recognizers [--tasks 8]

Trains on the sample skill demonstrations (as the default library does) and scores never-seen tasks drawn
from bench/accuracy.py's *tuning* seeds (the L- and Slalom-demonstrations simulated anew with another
demonstrator, and composite tasks), never its reporting seeds, so the figures it reports are not tuned on.
Per setting it prints each recognizer's frame-wise arg-max accuracy (±1 s around true boundaries ignored,
a frame where every activity is 0 counts as wrong), the mean activity of the true skill and of the
strongest wrong skill (how restrained the recognizer is), and the cost (patterns, µs per sample).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from bench.accuracy import TUNE_SEED, build_tasks
from brec_inspect.importers import load_log
from brec_inspect.models.aann import AANNComparison
from brec_inspect.models.s_comparison import SComparison
from brec_inspect.scaling import ChannelScaler
from brec_inspect.segmentation.metrics import boundaries_of, frame_labels, near_boundaries
from brec_inspect.stream import resample
from lab.default_library import SKILLS, sample_skill_paths

ROOT = Path(__file__).resolve().parents[1]

S_GRID = [(h, s) for s in (0.02, 0.025, 0.03, 0.05, 0.1, 0.2) for h in (0.0, 5.0)] + [(10.0, 0.1)]
"""(H, σ). H >= d (= 10 here) never extends a pattern: S-Comparison becomes a 1-nearest-neighbour on single
events, listed for comparison (it is slow: one pattern per training sample)."""
AANN_QUANTILES = (None, 0.25, 0.5, 0.75, 0.9)
"""None = the raw reconstruction error (no per-skill unit)."""


def truth_frames(task, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per frame the index of the true skill (first reading) and which frames to score."""
    segments = task.readings[0][1]
    labels = frame_labels(segments, time_s)
    index = np.array([SKILLS.index(k) if k in SKILLS else -1 for k in labels])
    keep = (index >= 0) & ~near_boundaries(time_s, boundaries_of(segments), 1.0)
    return index, keep


def summarize(activities, truths) -> tuple[float, float, float]:
    right = total = 0
    true_level, wrong_level = [], []
    for a, (index, keep) in zip(activities, truths, strict=True):
        rows = np.flatnonzero(keep)
        best = a[rows].argmax(axis=1)
        right += int(np.sum((best == index[rows]) & (a[rows].max(axis=1) > 0)))
        total += len(rows)
        true_level.append(a[rows, index[rows]])
        other = a[rows].copy()
        other[np.arange(len(rows)), index[rows]] = -1
        wrong_level.append(other.max(axis=1))
    return right / total, float(np.concatenate(true_level).mean()), float(np.concatenate(wrong_level).mean())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=8, help="composite tasks (tuning seeds)")
    args = parser.parse_args()
    demos = {skill: [resample(load_log(p), 10.0)] for skill, p in sample_skill_paths().items()}
    scaler = ChannelScaler.fit([d[0] for d in demos.values()])
    scaled = {k: [scaler.transform(s)[0] for s in streams] for k, streams in demos.items()}
    tasks = build_tasks(TUNE_SEED, args.tasks, paper_seeds=(TUNE_SEED,))
    streams = [scaler.transform(resample(t.stream, 10.0))[0] for t in tasks]
    truths = [truth_frames(t, s.time_s) for t, s in zip(tasks, streams, strict=True)]
    n_samples = sum(s.n_samples for s in streams)
    scored = sum(int(k.sum()) for _, k in truths)
    print(f"{len(tasks)} tuning tasks, {n_samples} samples ({scored} frames scored)")

    print("\n== S-Comparison: H (creation threshold), σ (error tolerance)")
    print("   H      σ   arg-max acc   α true  α best wrong   patterns  max |ρ|  train s  µs/sample")
    for h, sigma in S_GRID:
        start = time.perf_counter()
        model = SComparison(h, sigma).fit(scaled)
        train_s = time.perf_counter() - start
        start = time.perf_counter()
        acts = [model.activity(s) for s in streams]
        us = (time.perf_counter() - start) / n_samples * 1e6
        acc, true_level, wrong_level = summarize(acts, truths)
        patterns = sum(lib.n_patterns for lib in model.libraries_)
        depth = max(int(lib.depth.max()) for lib in model.libraries_)
        print(f"{h:5.1f} {sigma:6.3f}   {acc:10.3f}   {true_level:6.2f}  {wrong_level:12.2f}   {patterns:8d}"
              f"  {depth:7d}  {train_s:7.2f}  {us:9.1f}", flush=True)  # fmt: skip

    print("\n== AANN-Comparison: the skill's error unit ε_β (quantile of its own training errors), 3 seeds")
    for seed in range(3):
        model = AANNComparison(seed=seed).fit(scaled)
        own = [model.reconstruction_errors(v[0])[:, j] for j, v in enumerate(scaled.values())]
        errors = [model.reconstruction_errors(s) for s in streams]
        line = f"seed {seed}:"
        for q in AANN_QUANTILES:
            unit = np.ones(len(own)) if q is None else np.array([np.quantile(e, q) for e in own])
            acc, true_level, wrong_level = summarize([1.0 / (1.0 + e / unit) for e in errors], truths)
            label = "raw" if q is None else f"q{q:g}"
            line += f"  {label}: {acc:.3f} (α {true_level:.2f}/{wrong_level:.2f})"
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
