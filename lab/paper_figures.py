"""Regenerate the paper's figures 4–9 under docs/: each recognizer's activity curves on the L- and the
Slalom-demonstration, with the ground truth below, and print how well each recognizer did.

    .venv/bin/python -m lab.paper_figures [--logs sample_logs] [--out docs] [--skills LIB]

The numbers printed are what the paper describes in words: how often the most active skill is the true
one, how active the skills that are not in the demonstration get (noise and confusion), how far each
recognizer's own segmentation points lie from the true ones, and how much of the demonstration has no
skill active at all (the gaps at transitions).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.fileio import atomic_write_bytes
from brec_inspect.models import registry
from brec_inspect.reports.truth import TruthReading, read_truth
from brec_inspect.results import Analysis, Segment

RECOGNIZERS = registry.NAMES
FIGURES: tuple[tuple[int, str, str, str], ...] = (
    (4, "l_demonstration", "beta", "L-demonstration"),
    (5, "l_demonstration", "aann", "L-demonstration"),
    (6, "l_demonstration", "s", "L-demonstration"),
    (7, "slalom_demonstration", "beta", "Slalom-demonstration"),
    (8, "slalom_demonstration", "aann", "Slalom-demonstration"),
    (9, "slalom_demonstration", "s", "Slalom-demonstration"),
)
"""(paper figure number, sample log, recognizer, the paper's name for the demonstration)."""

INACTIVE_LEVEL = 0.2
"""Below this no skill counts as active (what the paper's plots show as a gap)."""


@dataclass(frozen=True)
class Findings:
    """How one recognizer did on one demonstration, against one truth reading."""

    demo: str
    method: str
    reading: str
    accuracy: float  # share of samples where the most active skill is the true one
    false_alarm: float  # mean of the highest activity among skills not in the reading
    boundary_error_s: float  # mean distance of a true segmentation point to the nearest found one
    points: tuple[int, int]  # segmentation points found by the recognizer's own segmentation, and true ones
    inactive: float  # share of samples where no skill reaches INACTIVE_LEVEL


def truth_at(time_s: np.ndarray, segments: Sequence[Segment]) -> list[str | None]:
    labels: list[str | None] = [None] * len(time_s)
    for seg in segments:
        for i in np.flatnonzero((time_s >= seg.start_s) & (time_s < seg.end_s)):
            labels[i] = seg.skill
    return labels


def findings(demo: str, method: str, analysis: Analysis, reading: TruthReading) -> Findings:
    """Compare one recognizer's activity and its own segmentation (`analysis` segmented with `method`)."""
    levels = analysis.activity[method]
    skills = list(analysis.skills)
    truth = truth_at(analysis.time_s, reading.segments)
    known = [i for i, s in enumerate(truth) if s is not None and s in skills]
    best = levels.argmax(axis=1)
    accuracy = float(np.mean([skills[best[i]] == truth[i] for i in known])) if known else float("nan")
    absent = [j for j, s in enumerate(skills) if s not in {seg.skill for seg in reading.segments}]
    false_alarm = float(levels[:, absent].max(axis=1).mean()) if absent else 0.0
    true_points = [seg.start_s for seg in reading.segments[1:]]
    found_points = np.asarray(analysis.interpretations[0].boundaries_s if analysis.interpretations else ())
    if true_points and found_points.size:
        boundary_error = float(np.mean([np.abs(found_points - p).min() for p in true_points]))
    else:
        boundary_error = float("nan")
    inactive = float(np.mean(levels.max(axis=1) < INACTIVE_LEVEL))
    points = (int(found_points.size), len(true_points))
    return Findings(demo, method, reading.name, accuracy, false_alarm, boundary_error, points, inactive)


def regenerate(logs: Path, out: Path, skills: str | None = None) -> list[Findings]:
    """Write docs/fig4_…png … fig9_…png and return the findings behind them."""
    from brec_inspect.pipeline import analyse_log, resolve_library
    from brec_inspect.reports.figure import METHOD_TITLES, render_activity_figure

    library, name = resolve_library(skills)
    analyses: dict[tuple[str, str], Analysis] = {}
    truths: dict[str, tuple[TruthReading, ...]] = {}
    for demo in dict.fromkeys(f[1] for f in FIGURES):
        path = logs / f"{demo}.csv"
        if not path.is_file():
            raise BrecError(f"{path}: missing; run `.venv/bin/python -m lab.generate_samples` first")
        truths[demo] = read_truth(path)
        for method in RECOGNIZERS:  # each recognizer segments on its own activity
            analyses[demo, method] = analyse_log(
                path, library=library, method=method, read_labels=False, library_name=name
            ).analysis
    for number, demo, method, name in FIGURES:
        title = f"Figure {number}: recognition of the {name} using {METHOD_TITLES[method]}"
        png = render_activity_figure(analyses[demo, method], method, truths[demo], title=title)
        atomic_write_bytes(out / f"fig{number}_{demo.split('_')[0]}_{method}.png", png)
    return [
        findings(demo, method, analyses[demo, method], reading)
        for demo in truths
        for method in RECOGNIZERS
        for reading in truths[demo]
    ]


def format_findings(rows: Sequence[Findings]) -> str:
    head = (
        f"{'demonstration':<22}{'recognizer':<11}{'truth':<10}{'argmax = truth':>15}{'absent skills':>15}"
        f"{'boundary err':>14}{'points':>9}{'no skill':>10}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        boundary = "-" if np.isnan(r.boundary_error_s) else f"{r.boundary_error_s:.1f} s"
        lines.append(
            f"{r.demo:<22}{r.method:<11}{r.reading:<10}{r.accuracy:>15.0%}{r.false_alarm:>15.2f}"
            f"{boundary:>14}{f'{r.points[0]}/{r.points[1]}':>9}{r.inactive:>10.0%}"
        )
    lines.append(
        "argmax = truth: share of samples where the most active skill is the true one; "
        "absent skills: mean of the highest activity of skills not in the demonstration; "
        "boundary err: mean distance from a true segmentation point to the recognizer's nearest one; "
        "points: segmentation points found / true; "
        f"no skill: share of samples with all α < {INACTIVE_LEVEL}"
    )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Regenerate the paper's figures 4-9 under docs/.")
    parser.add_argument("--logs", type=Path, default=Path("sample_logs"), help="folder of the demonstrations")
    parser.add_argument("--out", type=Path, default=Path("docs"), help="where the PNGs go (default docs/)")
    parser.add_argument("--skills", default=None, help="skill library (default: the built-in one)")
    args = parser.parse_args(argv)
    try:
        rows = regenerate(args.logs, args.out, args.skills)
    except BrecError as err:
        print(f"paper_figures: error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {len(FIGURES)} figures to {args.out}/ (fig4..fig9)")
    print(format_findings(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
