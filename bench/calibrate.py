"""Does calibrating the segmentation to a few labelled logs carry to the user's other logs?

    .venv/bin/python -m bench.calibrate --data ../shared/devsets/independent_sim
    .venv/bin/python -m bench.calibrate --data DIR --skills dev_csv.brec --sim-tasks 10

1. The dev set (CSV): a library from its five demonstrations (or --skills); the truth of L_demo, task01
   and task02 put into labels with `brec-inspect label LOG --import-csv`, `brec-inspect calibrate` on those
   three logs, then the other eleven logs segmented with the library and with the calibrated library
   (`analyse`, as `segment` does) and scored as the dev set's README says (bench/devset.py's `score_log`):
   frame accuracy and boundary F1 per log, default vs calibrated.
2. Our simulator (bench/accuracy.py's reporting draw, the shipped library): calibrated on three of its
   composite tasks, the pooled figures of the others with the defaults and with the calibration.
3. With --splits N: the same calibration (`BehaviorSegmenter.fit`, as `calibrate` runs it) on N seeded
   random choices of three of the dev set's logs (no choice twice), each scored on the other eleven: how
   much of what one choice of three logs gains is that choice's luck.
"""

from __future__ import annotations

import argparse
import itertools
import json
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from bench.devset import covered_labels, read_truth, score_log
from brec_inspect.analysis import analyse, load_library
from brec_inspect.api import train_library
from brec_inspect.importers import load_log
from brec_inspect.results import Segment
from brec_inspect.segmentation.combine import combine
from brec_inspect.segmentation.estimator import BehaviorSegmenter
from brec_inspect.segmentation.metrics import boundaries_of, boundary_f1, boundary_offsets, frame_accuracy

CALIBRATION_LOGS = ("L_demo", "task01", "task02")


def cli(*args: str) -> str:
    """Run brec-inspect as a user would; its output."""
    done = subprocess.run([sys.executable, "-m", "brec_inspect", *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"brec-inspect {' '.join(args)} failed: {done.stderr.strip()}")
    return done.stdout


def truth_csv(truth_json: Path, out: Path) -> Path:
    """The truth's segments as the labels CSV `label --import-csv` reads."""
    segments = json.loads(truth_json.read_text(encoding="utf-8"))["segments"]
    rows = ["start_s,end_s,name,note"] + [f"{s['start_s']},{s['end_s']},{s['skill']}," for s in segments]
    out.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return out


def devset(data: Path, skills: Path | None, work: Path, console: Console) -> Path:
    """Part 1; the dev set's library (trained into `work` unless given)."""
    manifest = json.loads((data / "manifest.json").read_text(encoding="utf-8"))
    if skills is None:
        skills = work / "dev_csv.brec"
        started = time.perf_counter()
        train_library({k: [data / e["csv"]] for k, e in manifest["demos"].items()}).save(skills)
        console.print(
            f"library trained on the five CSV demonstrations in {time.perf_counter() - started:.0f} s"
        )
    logs, labels = [], []
    for name in CALIBRATION_LOGS:
        entry = manifest["tasks"][name]
        labels.append(work / f"{name}.labels.json")
        cli("label", str(data / entry["csv"]), "--skills", str(skills), "--labels", str(labels[-1]),
            "--import-csv", str(truth_csv(data / entry["truth"], work / f"{name}.truth.csv")))  # fmt: skip
        logs.append(str(data / entry["csv"]))
    calibrated_path = work / "calibrated.brec"
    started = time.perf_counter()
    out = cli("calibrate", "-o", str(calibrated_path), "--skills", str(skills), "-q", *logs,
              *(a for p in labels for a in ("--labels", str(p))))  # fmt: skip
    console.print(f"calibrate on {', '.join(CALIBRATION_LOGS)} ({time.perf_counter() - started:.0f} s):")
    console.print(out.rstrip(), markup=False, highlight=False)
    library, calibrated = load_library(skills), load_library(calibrated_path)
    table = Table(title="Dev set (CSV), the other logs: default vs calibrated", title_justify="left")
    for col in ("log", "frame acc default", "frame acc calibrated", "boundary F1 default",
                "boundary F1 calibrated"):  # fmt: skip
        table.add_column(col, justify="left" if col == "log" else "right")
    rows, offsets = [], []
    for name, entry in manifest["tasks"].items():
        if name in CALIBRATION_LOGS or "csv" not in entry:
            continue
        truth = read_truth(data / entry["truth"], name)
        stream = load_log(data / entry["csv"])
        fitted = analyse(stream, calibrated)
        d, c = score_log(analyse(stream, library), truth), score_log(fitted, truth)
        offsets += [
            o.offset_s for o in boundary_offsets(fitted.segments, truth.readings[0]) if o.offset_s is not None
        ]
        rows.append((d.accuracy, c.accuracy, d.f1, c.f1))
        table.add_row(name, *(f"{v:.3f}" for v in rows[-1]))
    mean = np.mean(rows, axis=0)
    table.add_row("mean", *(f"{v:.3f}" for v in mean))
    console.print(table)
    console.print(f"dev set, {len(rows)} other logs: frame accuracy {mean[0]:.3f} -> {mean[1]:.3f} "
                  f"({mean[1] - mean[0]:+.3f}), boundary F1 {mean[2]:.3f} -> {mean[3]:.3f} "
                  f"({mean[3] - mean[2]:+.3f})")  # fmt: skip
    if offsets:
        q1, median, q3 = np.percentile(offsets, [25, 50, 75])
        console.print(f"calibrated, nearest found boundary − true one over {len(offsets)} true boundaries: "
                      f"median {median:+.2f} s, quartiles {q1:+.2f} / {q3:+.2f} s, "
                      f"within ±2 s {np.mean(np.abs(offsets) <= 2):.0%}")  # fmt: skip
    return skills


def split_figures(segments, truth) -> tuple[float, float]:
    """Frame accuracy and boundary F1 of segments on the log's clock, as bench/devset.py's `score_log`
    counts them for a CSV log (whose clock is the truth's)."""
    labels = covered_labels(segments, truth.time_s)
    accs = [frame_accuracy(labels, r, truth.time_s) for r in truth.readings]
    k = int(np.argmax(accs))
    return accs[k], boundary_f1(boundaries_of(segments), boundaries_of(truth.readings[k])).f1


def splits(data: Path, skills: Path, n_splits: int, seed: int, console: Console) -> None:
    manifest = json.loads((data / "manifest.json").read_text(encoding="utf-8"))
    library = load_library(skills)
    names = [n for n, e in manifest["tasks"].items() if "csv" in e]
    truths = {n: read_truth(data / manifest["tasks"][n]["truth"], n) for n in names}
    segmenter = BehaviorSegmenter(library)
    streams = [load_log(data / manifest["tasks"][n]["csv"]) for n in names]
    prepared = dict(zip(names, segmenter.prepare(streams), strict=True))
    default = {n: split_figures(segmenter.predict(prepared[n]), truths[n]) for n in names}
    choices = random.Random(seed).sample(list(itertools.combinations(names, 3)), n_splits)
    deltas = []
    for chosen in choices:
        labels = [[Segment(s.start_s, s.end_s, s.skill, 1.0, label=s.skill) for s in truths[n].readings[0]]
                  for n in chosen]  # fmt: skip
        fitted = BehaviorSegmenter(library).fit([prepared[n] for n in chosen], labels)
        rest = [n for n in names if n not in chosen]
        before = np.mean([default[n] for n in rest], axis=0)
        after = np.mean([split_figures(fitted.predict(prepared[n]), truths[n]) for n in rest], axis=0)
        deltas.append(after - before)
        taken = "taken" if fitted.search_.chosen else "kept the defaults"
        console.print(f"  calibrated on {', '.join(chosen)} ({taken}): "
                      f"the other {len(rest)}: frame accuracy {before[0]:.3f} -> {after[0]:.3f}, "
                      f"boundary F1 {before[1]:.3f} -> {after[1]:.3f}")  # fmt: skip
    mean = np.mean(deltas, axis=0)
    gains = np.mean([(d[1] >= 0.10) & (d[0] >= 0) for d in deltas])
    console.print(f"{n_splits} random choices of three logs: mean change frame accuracy {mean[0]:+.3f}, "
                  f"boundary F1 {mean[1]:+.3f}; F1 +0.10 with frame accuracy not lower in "
                  f"{gains:.0%} of them")  # fmt: skip


def simulator(n_tasks: int, console: Console) -> None:
    from bench.accuracy import REPORT_SEED, build_tasks, evaluate, pooled, score_tasks

    library = load_library(None)
    tasks = build_tasks(REPORT_SEED, n_tasks, paper_seeds=None)
    composites = [i for i, t in enumerate(tasks) if t.kind == "composite"]
    fit_on = composites[:3]
    scored = score_tasks(tasks, library)
    segmenter = BehaviorSegmenter(library)
    started = time.perf_counter()
    segmenter.fit([tasks[i].stream for i in fit_on], [tasks[i].readings[0][1] for i in fit_on])
    console.print(f"simulator: calibrated on {len(fit_on)} composite tasks in "
                  f"{time.perf_counter() - started:.0f} s: {segmenter.params_}, "
                  f"weights {segmenter.weights_}")  # fmt: skip
    rest = [s for i, s in enumerate(scored) if i not in fit_on]
    default = evaluate(
        rest, lambda a, t: combine(a, None, t), BehaviorSegmenter(library).segmentation_params()
    )
    fitted = evaluate(rest, lambda a, t: combine(a, segmenter.weights_, t), segmenter.params_)
    (da, df), (ca, cf) = pooled(default.rows), pooled(fitted.rows)
    console.print(f"simulator, {len(default.rows)} other tasks (pooled): frame accuracy {da:.3f} -> {ca:.3f} "
                  f"({ca - da:+.3f}), boundary F1 {df:.3f} -> {cf:.3f} ({cf - df:+.3f}); slaloms with both "
                  f"readings in the top three {default.slalom_ok}/{default.slalom_tasks} -> "
                  f"{fitted.slalom_ok}/{fitted.slalom_tasks}")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="a folder laid out like independent_sim")
    parser.add_argument("--skills", type=Path, default=None, help="the dev set's library (default: train it)")
    parser.add_argument(
        "--sim-tasks", type=int, default=10, help="composite tasks of our simulator (0: none)"
    )
    parser.add_argument("--splits", type=int, default=0, help="random choices of three calibration logs")
    parser.add_argument("--seed", type=int, default=0, help="the seed of those choices")
    args = parser.parse_args(argv)
    console = Console(highlight=False, width=200)
    with tempfile.TemporaryDirectory(prefix="brec-calibrate-") as work:
        skills = devset(args.data, args.skills, Path(work), console)
        if args.splits:
            splits(args.data, skills, args.splits, args.seed, console)
    if args.sim_tasks:
        simulator(args.sim_tasks, console)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
