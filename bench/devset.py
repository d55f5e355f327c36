"""How well brec-inspect recognizes skills on logs laid out like `independent_sim` (another simulator).

    .venv/bin/python -m bench.devset --data ../shared/devsets/independent_sim
    .venv/bin/python -m bench.devset --data DIR --formats csv --per-log

The layout and the metrics are the set's README's: `manifest.json` names, per skill, the demonstration in
every format and, per task, its logs and `truth/NAME.json` (`segments`, and for `slalom_demo` an
`alternative` reading). One library per format is trained from that format's five demonstrations
(`brec_inspect.api.train_library`, default settings) and every task of the format is analysed with it
(`brec_inspect.analysis.analyse`, default settings), exactly as a user would.

Scored at the truth's clock (`n_samples` frames at `rate_hz`, aligned by the logs' absolute start time
where they have one):
- frame accuracy: frames within ±1 s of a true boundary left out, frames no segment covers wrong; mean
  over logs;
- boundary F1: skill changes between consecutive segments (same-skill neighbours merged) matched
  one-to-one to the true ones within ±2 s; mean over logs (and pooled over all boundaries);
- arg-max accuracy of every recognizer (and the combination): the same frame accuracy for each frame's
  most active skill;
- slalom_demo: scored against both readings, the better one kept; whether any interpretation matches the
  other reading (frame accuracy ≥ 0.75), and the rank of each reading among the interpretations;
- per true skill, the share of its frames the segments label right and what the rest are labelled, and
  the same on the quiet frames (nothing in sight) and on the others (bench.quiet_breakdown).
The metrics themselves are brec_inspect.segmentation.metrics, as in bench/accuracy.py.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from bench.alignments import add_alignment_switches, switched_off, without_alignments
from bench.label_errors import LabelSplit, label_split, segment_index
from bench.quiet_breakdown import UNCOVERED, quiet_confusion, quiet_table
from brec_inspect.analysis import analyse
from brec_inspect.api import train_library
from brec_inspect.importers import load_log
from brec_inspect.models.library import TrainingParams
from brec_inspect.results import Analysis, Segment
from brec_inspect.segmentation.metrics import (
    argmax_labels,
    boundaries_of,
    boundary_f1,
    frame_accuracy,
    frame_labels,
    near_boundaries,
)
from brec_inspect.training import train_skill_library

FORMATS = ("csv", "ros1", "ros2")
OTHER_READING_MATCH = 0.75
"""The README's bar for "an interpretation matches the other reading"."""
TOP = 3


@dataclass(frozen=True)
class Truth:
    name: str
    time_s: np.ndarray  # the truth's frames, seconds from its first sample
    start_ns: int  # absolute time of its first sample (0: unknown)
    readings: tuple[tuple[Segment, ...], ...]  # [0] the segments, [1] the alternative (slalom_demo)


@dataclass
class LogScore:
    """One log of one format: the figures the README asks for."""

    task: str
    samples: int
    accuracy: float
    f1: float
    matched: int
    n_found: int
    n_true: int
    segments: int
    true_segments: int
    argmax: dict[str, float]
    reading: int = 0  # which reading was kept (slalom_demo)
    other_matched: bool | None = None  # slalom_demo: any interpretation matches the other reading
    reading_ranks: tuple[int | None, ...] = ()  # slalom_demo: each reading's rank among the interpretations
    confusion: Counter = field(default_factory=Counter)  # (true skill, found skill, quiet) -> frames
    labels: LabelSplit = field(default_factory=LabelSplit)  # its wrong frames: label or boundary errors


def read_truth(path: Path, name: str) -> Truth:
    data = json.loads(path.read_text(encoding="utf-8"))

    def segments(items: Sequence[Mapping]) -> tuple[Segment, ...]:
        return tuple(Segment(float(s["start_s"]), float(s["end_s"]), str(s["skill"]), 1.0) for s in items)

    readings = [segments(data["segments"])]
    if data.get("alternative"):
        readings.append(segments(data["alternative"]))
    rate = float(data.get("rate_hz", 10.0))
    time_s = np.arange(int(data["n_samples"]), dtype=np.float64) / rate
    return Truth(name, time_s, int(data.get("start_epoch_ns", 0)), tuple(readings))


def offset_s(analysis: Analysis, truth: Truth) -> float:
    """Where the analysis clock's 0 lies on the truth's clock: the logs' absolute starts where both have
    one (a bag's first message can come a step after the truth's first sample), else 0."""
    start = analysis.stream.start_time_ns
    if start and truth.start_ns:
        return (start - truth.start_ns) / 1e9
    return 0.0


def shifted(segments: Sequence[Segment], by_s: float) -> list[Segment]:
    return [Segment(s.start_s + by_s, s.end_s + by_s, s.skill, s.score) for s in segments]


def covered_labels(segments: Sequence[Segment], time_s: np.ndarray) -> np.ndarray:
    """Each frame's segment skill; frames outside every segment get "" (and count as wrong)."""
    labels = frame_labels(segments, time_s)
    if segments:
        last_end = max(s.end_s for s in segments)
        labels[time_s > last_end + 1e-9] = ""  # frame_labels lets the last segment run on
    return labels


def at_truth_frames(analysis: Analysis, truth: Truth, by_s: float) -> np.ndarray:
    """For every truth frame, the index of the analysis frame nearest it (`by_s`: `offset_s`)."""
    t = analysis.stream.time_s
    return np.clip(np.searchsorted(t, truth.time_s - by_s - 0.05), 0, len(t) - 1)


def activity_labels(analysis: Analysis, method: str, truth: Truth, by_s: float) -> np.ndarray:
    """The arg-max skill of `method`'s activity at each truth frame (the nearest analysis frame)."""
    labels = argmax_labels(np.asarray(analysis.activity[method]), analysis.skills)
    t = analysis.stream.time_s
    out = labels[at_truth_frames(analysis, truth, by_s)]
    out[(truth.time_s - by_s < t[0] - 0.1) | (truth.time_s - by_s > t[-1] + 0.1)] = ""
    return out


def score_log(analysis: Analysis, truth: Truth) -> LogScore:
    by = offset_s(analysis, truth)
    found = shifted(analysis.segments, by)
    labels = covered_labels(found, truth.time_s)
    accs = [frame_accuracy(labels, r, truth.time_s) for r in truth.readings]
    k = int(np.argmax(accs))
    reading = truth.readings[k]
    true_b = boundaries_of(reading)
    b = boundary_f1(boundaries_of(found), true_b)
    argmax = {
        m: frame_accuracy(activity_labels(analysis, m, truth, by), reading, truth.time_s)
        for m in analysis.activity
    }
    keep = ~near_boundaries(truth.time_s, true_b, 1.0)
    true_labels = frame_labels(reading, truth.time_s)
    quiet = np.zeros(len(truth.time_s), dtype=bool)
    if analysis.quiet is not None:
        quiet = np.asarray(analysis.quiet, dtype=bool)[at_truth_frames(analysis, truth, by)]
    confusion = quiet_confusion(true_labels[keep], labels[keep], quiet[keep])
    segment = segment_index(found, truth.time_s, run_on=False)  # covered_labels: no run-on
    split = label_split(true_labels[keep], labels[keep], segment[keep])
    score = LogScore(truth.name, len(analysis.stream.time_s), accs[k], b.f1, b.matched,
                     len(boundaries_of(found)), len(true_b), len(found), len(reading), argmax, k,
                     confusion=confusion, labels=split)  # fmt: skip
    if len(truth.readings) > 1:
        other = truth.readings[1 - k] if len(truth.readings) == 2 else truth.readings[0]
        per_interpretation = [
            [frame_accuracy(covered_labels(shifted(i.segments, by), truth.time_s), r, truth.time_s)
             for r in truth.readings]
            for i in analysis.interpretations
        ]  # fmt: skip
        score.other_matched = any(
            frame_accuracy(covered_labels(shifted(i.segments, by), truth.time_s), other, truth.time_s)
            >= OTHER_READING_MATCH
            for i in analysis.interpretations
        )
        score.reading_ranks = tuple(
            next((n for n, row in enumerate(per_interpretation, 1) if row[j] >= OTHER_READING_MATCH), None)
            for j in range(len(truth.readings))
        )
    return score


@dataclass
class FormatScore:
    fmt: str
    logs: list[LogScore]
    train_s: float
    analyse_s: float

    def mean(self, key: str) -> float:
        return float(np.mean([getattr(s, key) for s in self.logs]))

    def confusion(self) -> Counter:
        """(true skill, found skill, quiet) → frames, over every log."""
        return sum((s.confusion for s in self.logs), Counter())

    def label_split(self) -> LabelSplit:
        """Every log's frames read wrong, split into label and boundary errors (bench.label_errors)."""
        return sum((s.labels for s in self.logs), LabelSplit())

    def mean_argmax(self, method: str) -> float:
        return float(np.mean([s.argmax[method] for s in self.logs if method in s.argmax]))

    def pooled_f1(self) -> float:
        matched = sum(s.matched for s in self.logs)
        p = matched / max(sum(s.n_found for s in self.logs), 1)
        r = matched / max(sum(s.n_true for s in self.logs), 1)
        return 2 * p * r / (p + r) if p + r else 0.0

    @property
    def methods(self) -> list[str]:
        return list(dict.fromkeys(m for s in self.logs for m in s.argmax))


def score_format(
    data: Path, manifest: Mapping, fmt: str, console: Console, quantile: bool = False,
    rest_anchor: bool = False, without: Sequence[str] = (),
) -> FormatScore:  # fmt: skip
    """One format's library trained and its logs scored (`without`: alignments the library reads logs
    without, to compare; bench.alignments)."""
    started = time.perf_counter()
    demos = {skill: [data / entry[fmt]] for skill, entry in manifest["demos"].items() if fmt in entry}
    if quantile or rest_anchor:  # another scaler, for comparison with the default
        streams = {skill: [load_log(p) for p in paths] for skill, paths in demos.items()}
        library = train_skill_library(
            streams, TrainingParams(), quantile_scaling=quantile, rest_anchoring=rest_anchor
        )
    else:
        library = train_library(demos)
    without_alignments(library, without)
    trained = time.perf_counter()
    logs = []
    for name, entry in manifest["tasks"].items():
        if fmt not in entry:
            continue
        truth = read_truth(data / entry["truth"], name)
        logs.append(score_log(analyse(load_log(data / entry[fmt]), library), truth))
    done = time.perf_counter()
    console.print(f"{fmt}: library trained in {trained - started:.1f} s, {len(logs)} logs analysed in "
                  f"{done - trained:.1f} s")  # fmt: skip
    return FormatScore(fmt, logs, trained - started, done - trained)


def log_table(result: FormatScore) -> Table:
    table = Table(title=f"{result.fmt}: per log", title_justify="left")
    methods = result.methods
    for col in ("log", "samples", "frame acc", "boundary F1", "found/true bounds", "segments/truth",
                *(f"argmax {m}" for m in methods), "note"):  # fmt: skip
        table.add_column(col, justify="left" if col in ("log", "note") else "right")
    for s in result.logs:
        note = ""
        if s.other_matched is not None:
            ranks = ", ".join(f"{'segments' if j == 0 else 'alternative'} rank {r or '-'}"
                              for j, r in enumerate(s.reading_ranks))  # fmt: skip
            kept = "segments" if s.reading == 0 else "alternative"
            note = f"kept {kept}; other matched: {'yes' if s.other_matched else 'no'}; {ranks}"
        bounds = f"{s.matched}/{s.n_found}/{s.n_true}"
        argmax = (f"{s.argmax.get(m, float('nan')):.3f}" for m in methods)
        table.add_row(s.task, str(s.samples), f"{s.accuracy:.3f}", f"{s.f1:.2f}", bounds,
                      f"{s.segments}/{s.true_segments}", *argmax, note)  # fmt: skip
    return table


def skill_table(result: FormatScore) -> Table:
    """Per true skill: the share of its frames the segments label right, and the two commonest errors."""
    confusion = result.confusion()
    table = Table(title=f"{result.fmt}: per true skill (frames ±1 s off boundaries)", title_justify="left")
    for col in ("skill", "frames", "right", "labelled instead as"):
        table.add_column(col, justify="left" if col != "frames" else "right")
    for skill in sorted({t for t, _, _ in confusion}):
        row: Counter = Counter()
        for (t, f, _), n in confusion.items():
            if t == skill:
                row[f] += n
        total = sum(row.values())
        wrong = sorted(((n, f or UNCOVERED) for f, n in row.items() if f != skill), reverse=True)[:3]
        table.add_row(skill, str(total), f"{row.get(skill, 0) / total:.2f}",
                      ", ".join(f"{f} {n / total:.2f}" for n, f in wrong))  # fmt: skip
    return table


def summary_table(results: Sequence[FormatScore]) -> Table:
    methods = list(dict.fromkeys(m for r in results for m in r.methods))
    table = Table(title="Per format (mean over logs; slalom_demo against its better reading)",
                  title_justify="left")  # fmt: skip
    for col in ("format", "logs", "frame acc", "boundary F1", "F1 pooled", "segments/truth",
                *(f"argmax {m}" for m in methods), "slalom other", "train s", "analyse s"):  # fmt: skip
        table.add_column(col, justify="left" if col == "format" else "right")
    for r in results:
        slalom = [s for s in r.logs if s.other_matched is not None]
        other = ", ".join("yes" if s.other_matched else "no" for s in slalom) or "-"
        segs = f"{sum(s.segments for s in r.logs)}/{sum(s.true_segments for s in r.logs)}"
        table.add_row(r.fmt, str(len(r.logs)), f"{r.mean('accuracy'):.3f}", f"{r.mean('f1'):.2f}",
                      f"{r.pooled_f1():.2f}", segs, *(f"{r.mean_argmax(m):.3f}" for m in methods), other,
                      f"{r.train_s:.1f}", f"{r.analyse_s:.1f}")  # fmt: skip
    return table


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="a folder laid out like independent_sim")
    parser.add_argument("--formats", default=",".join(FORMATS), help="comma-separated (default all three)")
    parser.add_argument("--per-log", action="store_true", help="also print every log's figures")
    parser.add_argument("--quantile", action="store_true", help="train with the quantile scaler, to compare")
    parser.add_argument(
        "--rest-anchor", action="store_true", help="train with sensors anchored at rest, to compare"
    )
    add_alignment_switches(parser)
    args = parser.parse_args(argv)
    console = Console(highlight=False, width=220)
    manifest_path = args.data / "manifest.json"
    if not manifest_path.is_file():
        parser.error(f"{manifest_path} does not exist")
    manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    unknown = sorted(set(formats) - set(FORMATS))
    if unknown:
        parser.error(f"unknown formats {unknown}; choose from {list(FORMATS)}")
    results = []
    for fmt in formats:  # each format's tables as soon as it is scored
        results.append(score_format(
            args.data, manifest, fmt, console, args.quantile, args.rest_anchor, switched_off(args),
        ))  # fmt: skip
        if args.per_log:
            console.print(log_table(results[-1]))
        console.print(skill_table(results[-1]))
        title = f"{results[-1].fmt}: per true skill, quiet frames and in sight"
        console.print(quiet_table(results[-1].confusion(), title))
        console.print(f"{results[-1].fmt}: label and boundary errors: {results[-1].label_split().summary()}")
        console.print(summary_table(results[-1:]))
    console.print(summary_table(results))
    accs = [r.mean("accuracy") for r in results]
    if len(accs) > 1:
        console.print(f"spread of frame accuracy across formats: {max(accs) - min(accs):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
