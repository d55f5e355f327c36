"""Benchmark the viewer's recording, in one run, side by side.

1. A 1,000,000-sample analysis (8 sensors, 2 wheels, 4 activities × 5 skills, a segment every ~15 s,
   two alternative interpretations, user labels): the time `save_recording` takes to build and write the
   whole recording, against the floor: the same 30 scalar series written to an .rrd with one bare
   `send_columns` each and nothing else. Target: <= 1.3x the floor.
2. `brec-inspect LOG --save` on a 100,000-sample log (the sample demonstrations concatenated end to end
   on one clock), a fresh process as a user runs it: import, analysis and recording included.
   Target: < 25 s.

    .venv/bin/python -m bench.view [--samples 1000000] [--cli-samples 100000] [--repeat 3] [--skills LIB]
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rerun as rr

from brec_inspect.models import registry
from brec_inspect.results import Analysis, Interpretation, LibrarySummary, Segment
from brec_inspect.segmentation.combine import COMBINED
from brec_inspect.stream import EventStream, StreamSource
from brec_inspect.views import rerun_recording
from brec_inspect.views.launch import save_recording

REPO = Path(__file__).resolve().parents[1]

SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
METHODS = (*registry.NAMES, COMBINED)


def synthetic_analysis(n: int, seed: int = 0) -> tuple[Analysis, tuple[Segment, ...]]:
    """An analysis of `n` samples at 10 Hz with a skill change every 10–20 s (activity that says so)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n, dtype=np.float64) / 10.0
    x = rng.uniform(0, 1023, (n, 8))
    y = rng.uniform(-20, 20, (n, 2))
    cuts = np.cumsum(rng.uniform(10, 20, int(t[-1] / 10) + 2))
    cuts = np.concatenate([[0.0], cuts[cuts < t[-1]], [t[-1] + 0.1]])
    skills = rng.integers(0, len(SKILLS), len(cuts) - 1)
    segments = tuple(
        Segment(float(a), float(b), SKILLS[k], float(rng.uniform(0.5, 1)))
        for a, b, k in zip(cuts[:-1], cuts[1:], skills, strict=True)
    )
    owner = np.searchsorted(cuts, t, side="right") - 1
    activity = {}
    for _ in METHODS:
        levels = rng.uniform(0, 0.3, (n, len(SKILLS)))
        levels[np.arange(n), skills[owner]] += 0.6
        activity[_] = levels
    coarse = tuple(Segment(s.start_s, s.end_s, "FLW", s.score) for s in segments[::2])
    stream = EventStream(t, x, y, tuple(f"ir{i}" for i in range(8)), ("left", "right"),
                         StreamSource("bench.csv", "khepera-csv", {}))  # fmt: skip
    analysis = Analysis(
        log="bench.csv", stream=stream, skills=SKILLS, activity=activity, segmenting_method="combined",
        interpretations=(Interpretation(0.9, segments, "fine"), Interpretation(0.8, coarse, "coarse"),
                         Interpretation(0.7, segments[1:], "late start")),
        library=LibrarySummary("bench", SKILLS),
    )  # fmt: skip
    labels = tuple(Segment(s.start_s, s.end_s, s.skill, s.score, label=f"{s.skill} (mine)") for s in segments)
    return analysis, labels


def floor_save(analysis: Analysis, path: Path) -> None:
    """Only the raw scalars: the same matrices the recording holds (sensors, actions, one activity matrix
    per method), one bare send_columns each on the same two timelines, to a file. Nothing else."""
    rec = rr.RecordingStream("brec-inspect-bench", send_properties=False)
    rec.save(path)
    clock = rerun_recording.Clock.of(analysis.stream)
    indexes = clock.columns(analysis.time_s, np.arange(analysis.stream.n_samples))
    matrices = [analysis.stream.x, analysis.stream.y, *analysis.activity.values()]
    for k, values in enumerate(matrices):
        rec.send_columns(f"/series/{k}", indexes=indexes, columns=rr.Scalars.columns(scalars=values))
    rec.flush()
    rec.disconnect()


def best_of(repeat: int, fn) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def concatenated_log(path: Path, n_samples: int) -> int:
    """The sample logs end to end on one 10 Hz clock until `n_samples` rows (as the recognizers' bench)."""
    demos = [REPO / "sample_logs" / f"{name}.csv" for name in ("l_demonstration", "slalom_demonstration")]
    sources = [p for p in (*sorted((REPO / "sample_logs" / "skills").glob("*.csv")), *demos) if p.is_file()]
    if not sources:
        sys.exit("sample_logs/ is missing: run .venv/bin/python sample_logs/generate.py first")
    written = 0
    with path.open("w", newline="") as out:
        writer = csv.writer(out)
        header = None
        while written < n_samples:
            for source in sources:
                with source.open(newline="") as f:
                    reader = csv.reader(f)
                    head = next(reader)
                    if header is None:
                        header = head
                        writer.writerow(header)
                    for row in reader:
                        if written >= n_samples:
                            break
                        writer.writerow([f"{written / 10.0:.1f}", *row[1:]])
                        written += 1
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--cli-samples", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=3, help="best of N for the 1M comparison")
    parser.add_argument(
        "--skills", type=Path, help="skill library for the CLI run (default: the bundled one)"
    )
    args = parser.parse_args()
    analysis, labels = synthetic_analysis(args.samples)
    n_series = 10 + len(METHODS) * len(SKILLS)
    with tempfile.TemporaryDirectory(prefix="brec-bench-view-") as tmp:
        folder = Path(tmp)
        floor = best_of(args.repeat, lambda: floor_save(analysis, folder / "floor.rrd"))
        full = best_of(args.repeat, lambda: save_recording(analysis, folder / "full.rrd", labels))
        floor_mb = (folder / "floor.rrd").stat().st_size / 1e6
        full_mb = (folder / "full.rrd").stat().st_size / 1e6
        print(
            f"Recording of {args.samples:,} samples ({n_series} series, {len(analysis.segments):,} segments, "
            f"{len(analysis.interpretations)} interpretations + labels), best of {args.repeat}:"
        )
        print(f"  floor: raw scalars with send_columns only   {floor:7.2f} s  ({floor_mb:6.1f} MB)")
        print(f"  save_recording: whole recording + blueprint {full:7.2f} s  ({full_mb:6.1f} MB)")
        print(f"  ratio whole / floor: {full / floor:.2f}x  (target <= 1.3x)")

        log = folder / "long.csv"
        rows = concatenated_log(log, args.cli_samples)
        start = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-m", "brec_inspect", str(log), "--save", str(folder / "long.rrd"),
             *(["--skills", str(args.skills)] if args.skills else [])],
            capture_output=True, text=True, cwd=REPO,
        )  # fmt: skip
        wall = time.perf_counter() - start
        if proc.returncode != 0:
            sys.exit(f"brec-inspect LOG --save failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}")
        print(f"brec-inspect LOG --save on a {rows:,}-sample log (fresh process, imports included): "
              f"{wall:.2f} s  (target < 25 s)")  # fmt: skip


if __name__ == "__main__":
    main()
