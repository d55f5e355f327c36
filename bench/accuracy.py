"""How well brec-inspect finds the skills of demonstrations it has never seen, against simulated truth.

    .venv/bin/python -m bench.accuracy            the figures quoted in the README (reporting seeds)
    .venv/bin/python -m bench.accuracy --tune     the grid the defaults were chosen from (tuning seeds)
    .venv/bin/python -m bench.accuracy --draw 4242 --tasks 20
                                                  the same report on another draw of never-seen tasks
    .venv/bin/python -m bench.accuracy --randomized 9001
                                                  a family of robots: a library trained on
                                                  demonstrations of one random domain (lab.simulator.domain),
                                                  every task from a never-seen domain of its own
    .venv/bin/python -m bench.accuracy --randomized 9001 --ros-units
                                                  the same logs as a ROS driver publishes them (ranges in
                                                  metres, a twist): units must not change the figures

Tasks: the L- and Slalom-demonstrations, and composite tasks from lab.simulator
(random sequences of skills, 1500–3000 samples, new geometry, a new demonstrator and new noise; never used
for training). Reporting and tuning use disjoint seeds, so the reported figures are not tuned on: the
report runs the sample logs' L- and Slalom-demonstrations and 10 composites drawn from REPORT_SEED; the
tuning runs three other demonstrators of each paper case (TUNE_PAPER_SEEDS) and 10 composites drawn
from TUNE_SEED.

Per task and overall: frame accuracy of the default segmentation (ignoring ±1 s around true boundaries),
boundary F1 (±2 s) with a 95 % bootstrap interval over the tasks, the number of segments found vs the
truth, each recognizer's frame-wise arg-max accuracy and the accuracy of segmenting each recognizer's
activity alone; per skill, how its true ends were found (within ±2 s, early or late, the median offset)
and how its quiet frames and its frames with something in sight read (bench.quiet_breakdown);
for the Slalom-demonstration, which interpretations among the top three match each of its two readings.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from bench.alignments import add_alignment_switches, switched_off, without_alignments
from bench.label_errors import LabelSplit, task_split
from bench.quiet_breakdown import quiet_confusion, quiet_table
from brec_inspect.analysis import (
    analyse,
    interpret_activity,
    load_library,
    quiet_frames,
    training_activity,
)
from brec_inspect.importers import load_log
from brec_inspect.reports.truth import read_truth
from brec_inspect.results import Segment
from brec_inspect.segmentation import SegmentationParams, segment_activity
from brec_inspect.segmentation.combine import (
    COMBINATION_WEIGHTS,
    RECOGNIZERS,
    combinations,
    combine,
)
from brec_inspect.segmentation.metrics import (
    BoundaryOffset,
    argmax_labels,
    boundaries_of,
    boundary_f1,
    boundary_offsets,
    frame_accuracy,
    frame_labels,
    near_boundaries,
)
from brec_inspect.segmentation.quiet import sensor_tolerances, sight_distance
from brec_inspect.stream import EventStream
from lab.simulator import (
    simulate_composite_task,
    simulate_l_demonstration,
    simulate_skill_demo,
    simulate_slalom_demonstration,
)
from lab.simulator.domain import Domain
from lab.simulator.ros_units import in_ros_units

ROOT = Path(__file__).resolve().parents[1]

REPORT_SEED = 20240601
"""Draws the reported composite tasks (sequences and simulator seeds)."""
TUNE_SEED = 777
"""Draws the tuning tasks; disjoint from the reporting ones (checked below)."""
TUNE_PAPER_SEEDS = (777, 778, 779)
"""New demonstrators and noise for the L- and Slalom-demonstrations while tuning (the sample logs, which
are reported, use the simulator's default seeds)."""
SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
READING_MATCH = 0.8
"""An interpretation "is" a reading when it agrees with it on this fraction of frames (±1 s ignored)."""
TOP = 3


@dataclass(frozen=True)
class Task:
    name: str
    kind: str  # "L", "slalom" or "composite"
    stream: EventStream
    readings: tuple[tuple[str, tuple[Segment, ...]], ...]  # (name, segments); [0] is the one scored


def composite_tasks(seed: int, count: int) -> list[tuple[list[str], int, int]]:
    """(skill sequence, simulator seed, target samples) for `count` tasks drawn from `seed`."""
    rng = np.random.default_rng(seed)
    tasks = []
    for _ in range(count):
        n = int(rng.integers(4, 8))
        sequence = [str(rng.choice(SKILLS))]
        while len(sequence) < n:
            skill = str(rng.choice(SKILLS))
            if skill != sequence[-1]:
                sequence.append(skill)
        tasks.append((sequence, int(rng.integers(10_000, 1_000_000)), int(rng.integers(1500, 2900))))
    return tasks


DomainOf = Callable[[int], Domain]
"""The domain a task simulated from a seed is simulated in."""


def random_domain(seed: int) -> Domain:
    """The domain (robot, operator, arena family member) of `seed`'s draw."""
    return Domain.sample(np.random.default_rng([seed, 0xD0]))


def randomized_demos(seed: int, ros_units: bool = False) -> dict[str, list[EventStream]]:
    """SKILL -> its demonstration in the random domain of `seed` (raw units; `ros_units`: as ranges in
    metres and a twist, lab.simulator.ros_units), what `randomized_library` trains on."""
    domain = random_domain(seed)
    demos = {skill: [simulate_skill_demo(skill, seed, domain=domain).to_stream()] for skill in SKILLS}
    if ros_units:
        demos = {skill: [in_ros_units(s) for s in streams] for skill, streams in demos.items()}
    return demos


def trained_on(demos: Mapping[str, Sequence[EventStream]], quantile: bool = False, rest_anchor: bool = False):
    """A library trained on `demos` with the default training settings (`quantile`: with the quantile
    scaler instead of min–max, `rest_anchor`: sensors anchored at rest, for comparison)."""
    from brec_inspect.models.library import TrainingParams
    from brec_inspect.training import train_skill_library

    return train_skill_library(demos, TrainingParams(), quantile_scaling=quantile, rest_anchoring=rest_anchor)


def randomized_library(seed: int, quantile: bool = False, ros_units: bool = False, rest_anchor: bool = False):
    """A library trained on the five skills demonstrated in the random domain of `seed` (see
    `randomized_demos` and `trained_on`)."""
    return trained_on(randomized_demos(seed, ros_units), quantile, rest_anchor)


def paper_tasks(
    paper_seeds: Sequence[int] | None, randomized: bool = False, domain_of: DomainOf | None = None
) -> list[Task]:
    """The paper's two test cases: the sample logs and their truth (`paper_seeds` None), or simulated
    anew with other demonstrators and noise, one pair per seed (for tuning); `randomized`: each in the
    random domain of its seed (`domain_of(seed)` where given, else `random_domain`)."""
    domain_of = domain_of or random_domain
    tasks = []
    cases = (("L-demonstration", "L", "l_demonstration", simulate_l_demonstration),
             ("Slalom", "slalom", "slalom_demonstration", simulate_slalom_demonstration))  # fmt: skip
    for name, kind, stem, make in cases:
        log = ROOT / "sample_logs" / f"{stem}.csv"
        if paper_seeds is None and log.exists():
            readings = tuple((r.name, r.segments) for r in read_truth(log))
            tasks.append(Task(name, kind, load_log(log), readings))
            continue
        for seed in paper_seeds or [None]:
            run = make() if seed is None else make(seed, domain=domain_of(seed) if randomized else None)
            label = name if seed is None else f"{name} (seed {seed})"
            tasks.append(
                Task(label, kind, run.to_stream(), tuple((r.name, tuple(r.segments)) for r in run.readings))
            )
    return tasks


def build_tasks(
    seed: int,
    count: int,
    paper_seeds: Sequence[int] | None,
    randomized: bool = False,
    domain_of: DomainOf | None = None,
) -> list[Task]:
    """The paper's two test cases and `count` composite tasks drawn from `seed` (`randomized`: each in
    the random domain of its simulator seed, or `domain_of(seed)` where given, with a new demonstrator
    per task)."""
    tasks = paper_tasks(paper_seeds, randomized, domain_of)
    domain_of = domain_of or random_domain
    for sequence, sim_seed, samples in composite_tasks(seed, count):
        domain = domain_of(sim_seed) if randomized else None
        run = simulate_composite_task(
            sequence, sim_seed, target_samples=samples, max_samples=3000, domain=domain,
            demonstrator=None if randomized else 0,
        )  # fmt: skip
        readings = tuple((r.name, tuple(r.segments)) for r in run.readings)
        tasks.append(Task("-".join(sequence), "composite", run.to_stream(), readings))
    return tasks


@dataclass
class Scored:
    task: Task
    time_s: np.ndarray
    skills: tuple[str, ...]
    activity: dict[str, np.ndarray]  # the recognizers' (not the combination)
    training: Mapping[str, np.ndarray] | None  # the library's training activity, for calibration
    rest_distance: np.ndarray | None  # (T, n_sensors): quiet.sight_distance of the scaled sensors
    side: np.ndarray  # (n_sensors,) bool: the library's side sensors
    hold_s: tuple[float, ...] | None  # how long each skill may hold a quiet run (the library's)
    noise: np.ndarray | None = None  # (n_sensors,) the sensors' noise level (the library's)


def quiet_at(s: Scored, params: SegmentationParams) -> np.ndarray | None:
    """The quiet frames of a scored task at `params`' quiet tolerances (what `analyse` would use)."""
    if s.rest_distance is None or params.quiet_tolerance <= 0:
        return None
    limits = sensor_tolerances(s.side, params.quiet_tolerance, params.side_quiet_tolerance, s.noise)
    return np.all(s.rest_distance <= limits, axis=1)


def score_tasks(tasks: Sequence[Task], library) -> list[Scored]:
    out = []
    for task in tasks:
        a = analyse(task.stream, library)
        activity = {m: np.asarray(a.activity[m]) for m in RECOGNIZERS if m in a.activity}
        distance = None
        if library.sensor_rest is not None:
            distance = sight_distance(library.scale(a.stream)[0].x, library.sensor_rest)
        training = training_activity(library)
        scored = Scored(task, a.time_s, a.skills, activity, training, distance, library.side_mask,
                        library.quiet_hold_s, library.sensor_noise)  # fmt: skip
        assert distance is None or np.array_equal(quiet_at(scored, SegmentationParams()),
                                                  quiet_frames(a.stream, library))  # fmt: skip
        out.append(scored)
    return out


@dataclass
class Figures:
    accuracy: float
    f1: float
    matched: int
    n_predicted_boundaries: int
    n_true_boundaries: int
    n_segments: int
    n_truth: int
    frames_right: int
    frames_counted: int


def figures(segments: Sequence[Segment], truth: Sequence[Segment], time_s: np.ndarray) -> Figures:
    labels = frame_labels(segments, time_s)
    acc = frame_accuracy(labels, truth, time_s)
    pb, tb = boundaries_of(segments), boundaries_of(truth)
    b = boundary_f1(pb, tb)
    keep = ~near_boundaries(time_s, tb, 1.0)
    right = int(np.sum(labels[keep] == frame_labels(truth, time_s)[keep]))
    return Figures(acc, b.f1, b.matched, len(pb), len(tb), len(segments), len(truth), right, int(keep.sum()))


def pooled(rows: Sequence[Figures]) -> tuple[float, float]:
    """Frame accuracy over all counted frames, and F1 over all boundaries, of several tasks together."""
    acc = sum(r.frames_right for r in rows) / max(sum(r.frames_counted for r in rows), 1)
    p = sum(r.matched for r in rows) / max(sum(r.n_predicted_boundaries for r in rows), 1)
    r = sum(r.matched for r in rows) / max(sum(r.n_true_boundaries for r in rows), 1)
    return acc, (2 * p * r / (p + r) if p + r else 0.0)


def bootstrap_interval(
    rows: Sequence[Figures], draws: int = 2000, level: float = 0.95, seed: int = 0
) -> tuple[tuple[float, float], tuple[float, float]]:
    """How much the pooled figures depend on which tasks were drawn: the central `level` interval of the
    pooled frame accuracy and boundary F1 over `draws` resamplings of the tasks with replacement."""
    rng = np.random.default_rng(seed)
    samples = np.array(
        [pooled([rows[i] for i in rng.integers(0, len(rows), len(rows))]) for _ in range(draws)]
    )
    low, high = np.percentile(samples, [50 * (1 - level), 50 * (1 + level)], axis=0)
    return (float(low[0]), float(high[0])), (float(low[1]), float(high[1]))


Combination = Callable[[dict[str, np.ndarray], Mapping[str, np.ndarray] | None], np.ndarray]


@dataclass
class Evaluation:
    rows: list[Figures]  # every L and composite task, in order
    l_accuracy: float  # the worst L-demonstration's frame accuracy
    slalom_ok: int  # slalom tasks with both readings among the top three
    slalom_tasks: int


def evaluate(scored: Sequence[Scored], combination: Combination, params: SegmentationParams) -> Evaluation:
    """Figures of every L and composite task; for each slalom, whether both readings are in the top three."""
    rows, l_accuracy, slalom_ok, slaloms = [], 1.0, 0, 0
    for s in scored:
        activity = combination(s.activity, s.training)
        if s.task.kind == "slalom":
            ranked = interpret_activity(
                {**s.activity, "combined": activity}, "combined", s.skills, s.time_s, params,
                quiet=quiet_at(s, params), hold_s=s.hold_s,
            )  # fmt: skip
            slaloms += 1
            slalom_ok += all(reading_rank(ranked, segs, s.time_s) is not None for _, segs in s.task.readings)
            continue
        found = segment_activity(
            activity, s.skills, s.time_s, params, quiet=quiet_at(s, params), hold_s=s.hold_s
        )
        rows.append(figures(found.segments, s.task.readings[0][1], s.time_s))
        if s.task.kind == "L":
            l_accuracy = min(l_accuracy, rows[-1].accuracy)
    return Evaluation(rows, l_accuracy, slalom_ok, slaloms)


def reading_rank(ranked, truth: Sequence[Segment], time_s: np.ndarray) -> int | None:
    """The 1-based rank of the first of the top interpretations that matches `truth`, or None."""
    for i, interpretation in enumerate(ranked[:TOP], 1):
        if frame_accuracy(frame_labels(interpretation.segments, time_s), truth, time_s) >= READING_MATCH:
            return i
    return None


def default_reading(s: Scored) -> tuple[dict[str, np.ndarray], tuple]:
    """The recognizers' activity with their default combination ("combined"), and the ranked
    interpretations of the combination: exactly what `analyse` does ([0] is the default segmentation)."""
    combined, alternatives = combinations(s.activity, training=s.training)
    activity = {**s.activity, "combined": combined}
    ranked = interpret_activity(
        activity, "combined", s.skills, s.time_s, quiet=quiet_at(s, SegmentationParams()), hold_s=s.hold_s,
        alternatives=alternatives,
    )  # fmt: skip
    return activity, ranked


def argmax_frames(activity: np.ndarray, s: Scored, counted: int) -> tuple[int, int]:
    """(frames right, frames counted) of the frame-wise arg-max of `activity` on task `s`, counted as its
    frame accuracy counts them (±1 s around true boundaries ignored); pooled over tasks as sums."""
    accuracy = frame_accuracy(argmax_labels(activity, s.skills), s.task.readings[0][1], s.time_s)
    return round(accuracy * counted), counted


def report(scored: Sequence[Scored], console: Console) -> None:
    """The per-task table, the overall figures and the slalom's interpretations, for the defaults."""
    table = Table(
        title="Default segmentation (combined activity) on never-seen demonstrations", title_justify="left"
    )
    methods = [m for m in RECOGNIZERS if m in scored[0].activity]
    for col in ("task", "samples", "frame acc", "boundary F1", "segments/truth", "best of top 3",
                *(f"argmax {m}" for m in (*methods, "comb.")), *(f"seg {m}" for m in methods)):  # fmt: skip
        table.add_column(col, justify="left" if col == "task" else "right")
    composite_rows: list[Figures] = []
    offsets: list[BoundaryOffset] = []
    best_offered: list[Figures] = []
    per_method: dict[str, list[Figures]] = {m: [] for m in methods}
    argmax_right: dict[str, list[tuple[int, int]]] = {m: [] for m in (*methods, "combined")}
    by_sight: Counter = Counter()
    labels = LabelSplit()
    for s in scored:
        if s.task.kind == "slalom":
            continue
        truth = s.task.readings[0][1]
        activity, ranked = default_reading(s)
        quiet = quiet_at(s, SegmentationParams())
        row = figures(ranked[0].segments, truth, s.time_s)
        composite_rows.append(row)
        labels += task_split(ranked[0].segments, truth, s.time_s)
        offsets += boundary_offsets(ranked[0].segments, truth)
        if quiet is not None:
            keep = ~near_boundaries(s.time_s, boundaries_of(truth), 1.0)
            found = frame_labels(ranked[0].segments, s.time_s)
            by_sight += quiet_confusion(frame_labels(truth, s.time_s)[keep], found[keep], quiet[keep])
        offered = max((figures(i.segments, truth, s.time_s) for i in ranked[:TOP]), key=lambda f: f.accuracy)
        best_offered.append(offered)
        cells = [f"{offered.accuracy:.1%}"]
        for m in (*methods, "combined"):
            right, counted = argmax_frames(activity[m], s, row.frames_counted)
            argmax_right[m].append((right, counted))
            cells.append(f"{right / max(counted, 1):.1%}")
        for m in methods:
            alone = figures(
                segment_activity(activity[m], s.skills, s.time_s, quiet=quiet, hold_s=s.hold_s).segments,
                truth,
                s.time_s,
            )
            per_method[m].append(alone)
            cells.append(f"{alone.accuracy:.1%}")
        table.add_row(s.task.name, str(len(s.time_s)), f"{row.accuracy:.1%}", f"{row.f1:.2f}",
                      f"{row.n_segments}/{row.n_truth}", *cells)  # fmt: skip
    acc, f1 = pooled(composite_rows)
    offered_cell = f"{pooled(best_offered)[0]:.1%}"
    argmax_cells = [f"{sum(r for r, _ in v) / sum(n for _, n in v):.1%}" for v in argmax_right.values()]
    seg_cells = [f"{pooled(v)[0]:.1%}" for v in per_method.values()]
    n_seg = sum(r.n_segments for r in composite_rows)
    n_truth = sum(r.n_truth for r in composite_rows)
    samples = sum(len(s.time_s) for s in scored if s.task.kind != "slalom")
    totals = (f"[bold]{acc:.1%}[/bold]", f"[bold]{f1:.2f}[/bold]", f"{n_seg}/{n_truth}", offered_cell)
    table.add_row("[bold]overall (pooled)[/bold]", str(samples), *totals, *argmax_cells, *seg_cells)
    console.print(table)
    mean_acc = float(np.mean([r.accuracy for r in composite_rows]))
    mean_f1 = float(np.mean([r.f1 for r in composite_rows]))
    console.print(f"mean over tasks: frame accuracy {mean_acc:.1%}, boundary F1 {mean_f1:.2f}")
    (acc_low, acc_high), (f1_low, f1_high) = bootstrap_interval(composite_rows)
    console.print(f"95 % bootstrap interval over these {len(composite_rows)} tasks: frame accuracy "
                  f"{acc_low:.1%}–{acc_high:.1%}, boundary F1 {f1_low:.2f}–{f1_high:.2f}")  # fmt: skip
    console.print(offset_table(offsets))
    console.print(f"label and boundary errors: {labels.summary()}")
    if by_sight:
        console.print(quiet_table(by_sight, "Composite tasks per true skill: quiet frames, frames in sight"))
    console.print(f"target frame accuracy ≥ 95 %: {'met' if acc >= 0.95 else 'NOT met'} ({acc:.1%}); "
                  f"target boundary F1 ≥ 0.9: {'met' if f1 >= 0.9 else 'NOT met'} ({f1:.2f})")  # fmt: skip
    slalom = next(s for s in scored if s.task.kind == "slalom")
    ranked = default_reading(slalom)[1]
    table = Table(title="Slalom-demonstration: interpretations (best first)", title_justify="left")
    for col in ("rank", "score", "found as", "skills", *(f"vs {name}" for name, _ in slalom.task.readings)):
        table.add_column(col, justify="right" if col in ("rank", "score") else "left", overflow="fold")
    for i, interpretation in enumerate(ranked, 1):
        accs = [frame_accuracy(frame_labels(interpretation.segments, slalom.time_s), segs, slalom.time_s)
                for _, segs in slalom.task.readings]  # fmt: skip
        table.add_row(str(i), f"{interpretation.score:.3f}", interpretation.name,
                      " ".join(interpretation.skill_sequence), *(f"{a:.1%}" for a in accs))  # fmt: skip
    console.print(table)
    for name, segs in slalom.task.readings:
        rank = reading_rank(ranked, segs, slalom.time_s)
        where = f"rank {rank}" if rank else f"NOT among the top {TOP}"
        console.print(f"slalom reading {name!r} (≥ {READING_MATCH:.0%} of frames): {where}")


def offset_table(offsets: Sequence[BoundaryOffset], tolerance_s: float = 2.0) -> Table:
    """Per skill, how the true ends of its segments were found: within ±tolerance_s, early or late by more
    (the nearest found boundary), and the median offset. F1 counts the misses; this says which way they go."""
    table = Table(title="Where each skill's true ends were found (nearest found boundary, found − true)",
                  title_justify="left")  # fmt: skip
    for col in (
        "skill ending",
        "true ends",
        f"within ±{tolerance_s:g} s",
        "early",
        "late",
        "median offset s",
    ):
        table.add_column(col, justify="left" if col == "skill ending" else "right")
    for skill in sorted({o.ending for o in offsets}):
        values = np.asarray([o.offset_s for o in offsets if o.ending == skill and o.offset_s is not None])
        n = sum(o.ending == skill for o in offsets)
        within = int(np.sum(np.abs(values) <= tolerance_s + 1e-9))
        early, late = int(np.sum(values < -tolerance_s - 1e-9)), int(np.sum(values > tolerance_s + 1e-9))
        median = f"{np.median(values):+.1f}" if values.size else "-"
        table.add_row(skill, str(n), f"{within} ({within / n:.0%})", str(early), str(late), median)
    return table


def tune(scored: Sequence[Scored], console: Console) -> None:
    """Grid over the combination weights and the segmentation parameters, on the tuning tasks.

    Stage 1 ranks the weightings (at three switching costs, since scaling the weights acts like scaling
    the cost); stage 2 grids the segmentation parameters for the best three weightings and ranks the
    settings that keep both slalom readings in the top three and the L-demonstration ≥ 95 % first, then
    by pooled frame accuracy + boundary F1.
    """
    methods = [m for m in RECOGNIZERS if m in scored[0].activity]
    weight_grid = sorted(
        {tuple(float(v) for v in np.round(np.asarray(w) / max(w), 3))
         for w in itertools.product((0.0, 0.5, 1.0, 2.0), repeat=len(methods)) if any(w)}
    )  # fmt: skip
    kinds = [s.task.kind for s in scored]
    n_composite, n_l, n_slalom = (kinds.count(k) for k in ("composite", "L", "slalom"))
    console.print(f"tuning tasks: {n_composite} composite, {n_l} L-, {n_slalom} Slalom-demonstrations")
    stage1 = []
    for w in weight_grid:
        weights = dict(zip(methods, w, strict=True))
        for cost in (0.3, 1.0, 3.0):
            params = SegmentationParams(switch_cost_s=cost)
            e = evaluate(scored, lambda a, t, weights=weights: combine(a, weights, t), params)
            stage1.append((*pooled(e.rows), f"{e.slalom_ok}/{e.slalom_tasks}", w, cost, e.l_accuracy))
    stage1.sort(key=lambda r: -(r[0] + r[1]))  # the weightings; stage 2 applies the paper-case constraints
    table = Table(title="Stage 1: weights (β, AANN, S) × switching cost", title_justify="left")
    for col in (
        "weights",
        "switch cost s",
        "frame acc",
        "boundary F1",
        "slaloms with both readings",
        "worst L",
    ):
        table.add_column(col)
    for acc, f1, ok, w, cost, l_acc in stage1[:12]:
        table.add_row(str(w), f"{cost:g}", f"{acc:.1%}", f"{f1:.2f}", ok, f"{l_acc:.1%}")
    console.print(table)
    grid = {
        "switch_cost_s": (1.5, 2.0),
        "min_duration_s": (3.0,),
        "lead_in_s": (6.0, 8.0, 10.0),
        "lead_in_penalty": (0.02, 0.05),
        "lead_in_min_evidence_s": (12.0, 15.0),
        "quiet_tolerance": (0.02, 0.03),
        "side_quiet_tolerance": (0.03, 0.06),
        "quiet_hold": (False, True),
    }
    best_weights = list(dict.fromkeys(r[3] for r in stage1))[:3]
    stage2 = []
    for w in best_weights:
        weights = dict(zip(methods, w, strict=True))
        for values in itertools.product(*grid.values()):
            params = SegmentationParams(**dict(zip(grid, values, strict=True)))
            params = dataclasses.replace(params, unknown_min_duration_s=params.min_duration_s)
            e = evaluate(scored, lambda a, t, weights=weights: combine(a, weights, t), params)
            paper_ok = e.slalom_ok == e.slalom_tasks and e.l_accuracy >= 0.95
            stage2.append(
                (*pooled(e.rows), paper_ok, w, values, e.l_accuracy, f"{e.slalom_ok}/{e.slalom_tasks}")
            )
    # the paper's test cases must stay right (both slalom readings, every L-demo ≥ 95 %), then accuracy + F1
    stage2.sort(key=lambda r: (not r[2], -(r[0] + r[1])))
    table = Table(
        title="Stage 2: segmentation parameters for the best three weightings", title_justify="left"
    )
    for col in ("weights", *grid, "frame acc", "boundary F1", "slaloms", "worst L"):
        table.add_column(col)
    for acc, f1, _, w, values, l_acc, slaloms in stage2[:20]:
        table.add_row(str(w), *(f"{v:g}" for v in values), f"{acc:.1%}", f"{f1:.2f}", slaloms, f"{l_acc:.1%}")
    console.print(table)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tune", action="store_true", help="grid-search on the tuning seeds instead")
    parser.add_argument("--tasks", type=int, default=10, help="composite tasks (default 10)")
    parser.add_argument("--skills", type=Path, default=None, help="skill library (default: the shipped one)")
    parser.add_argument(
        "--draw",
        type=int,
        default=None,
        help="report on composites drawn from this seed and paper cases simulated with the next three seeds "
        "(default: the reporting draw and the sample logs)",
    )
    parser.add_argument(
        "--randomized",
        type=int,
        default=None,
        metavar="SEED",
        help="train a library in the random domain of SEED and report on tasks drawn from SEED, each in a "
        "never-seen random domain (robot, operator, arena) of its own",
    )
    parser.add_argument("--quantile", action="store_true", help="with --randomized: the quantile scaler")
    parser.add_argument(
        "--rest-anchor", action="store_true", help="with --randomized: sensors anchored at rest"
    )
    add_alignment_switches(parser)
    parser.add_argument(
        "--ros-units",
        action="store_true",
        help="with --randomized: every log as a ROS driver publishes it (ranges in metres, a twist)",
    )
    args = parser.parse_args(argv)
    if (args.quantile or args.rest_anchor or args.ros_units) and args.randomized is None:
        parser.error("--quantile, --rest-anchor and --ros-units go with --randomized")
    if args.randomized is not None and (args.draw is not None or args.tune):
        parser.error("--randomized draws its own tasks: leave out --draw and --tune")
    if args.randomized is not None:
        args.draw = args.randomized
    console = Console(highlight=False, width=200)
    report_seed = REPORT_SEED if args.draw is None else args.draw
    report_draws = {seed for _, seed, _ in composite_tasks(report_seed, args.tasks)}
    tune_draws = {seed for _, seed, _ in composite_tasks(TUNE_SEED, args.tasks)}
    assert not report_draws & tune_draws, "tuning and reporting tasks must differ"
    if args.draw is not None and {args.draw + i for i in (1, 2, 3)} & set(TUNE_PAPER_SEEDS):
        parser.error(f"--draw {args.draw} would reuse the tuning seeds {TUNE_PAPER_SEEDS}")
    started = time.perf_counter()
    if args.randomized is not None:
        library = randomized_library(args.randomized, args.quantile, args.ros_units, args.rest_anchor)
        console.print(f"library trained in the random domain of {args.randomized} in "
                      f"{time.perf_counter() - started:.1f} s")  # fmt: skip
    else:
        library = load_library(args.skills)
    without_alignments(library, switched_off(args))
    started = time.perf_counter()
    if args.tune:
        tasks = build_tasks(TUNE_SEED, args.tasks, paper_seeds=TUNE_PAPER_SEEDS)
    elif args.draw is None:
        tasks = build_tasks(REPORT_SEED, args.tasks, paper_seeds=None)
    else:
        tasks = build_tasks(args.draw, args.tasks, paper_seeds=[args.draw + i for i in (1, 2, 3)],
                            randomized=args.randomized is not None)  # fmt: skip
    if args.ros_units:
        tasks = [dataclasses.replace(t, stream=in_ros_units(t.stream)) for t in tasks]
    scored = score_tasks(tasks, library)
    console.print(f"{len(tasks)} tasks simulated and scored in {time.perf_counter() - started:.1f} s")
    calibrated = "calibrated on the library's training activity" if training_activity(library) else "raw"
    console.print(
        f"defaults: combination weights {dict(COMBINATION_WEIGHTS)} ({calibrated}), {SegmentationParams()}"
    )
    (tune if args.tune else report)(scored, console)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
