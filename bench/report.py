"""Benchmark the reports: the figure drawn as before against now, and `report --jobs 2` against `--jobs 1`.

1. The figure of each sample log, drawn by the renderer as it was at `--before` (read from git: eight
   Axes, Pillow's PNG) and by this checkout's, alternately in one process, `--figures` times each: wall
   and CPU ms per figure and the ratio (target: <= 150 ms per figure). Also checks that each log's page
   is the same bytes outside the embedded figure, and that the same things are drawn (the texts).
2. A batch of `--logs` sample-sized logs with --jobs 1 and with --jobs 2, each a fresh
   `brec-inspect report` process as a user runs it (start-up and imports included), `--repeats` times,
   alternating which goes first: wall time, the load average before each run, and the ratio (target:
   >= 1.7x on 2 cores). Where a log's time goes (from the batch's timings.json) and the start-up cost that
   no number of processes shortens: the wall time minus the per-log work divided among the processes.

Other work on the machine shrinks the speed-up; the load average says how much there was.

    .venv/bin/python -m bench.report [--logs 16] [--repeats 3] [--figures 5] [--skills LIB] [--before REV]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DEMOS = ("l_demonstration", "slalom_demonstration")
PHASES = ("import", "scoring", "plotting", "writing")
BEFORE = "f9b5642"
"""The last commit whose report figure was drawn with Axes and Pillow's PNG encoder."""
_FIGURE_IN_PAGE = re.compile(r"data:image/png;base64,[A-Za-z0-9+/=]*")


# ------------------------------------------------------------------------------------------ 1. the figure


_RENDERER_MODULES = ("png", "glyphs", "panels", "figure")
"""The modules that draw the report figure, in import order: those a revision has are read from it."""


def figure_before(revision: str) -> types.ModuleType:
    """brec_inspect/reports/figure.py as it was at `revision`, importable beside today's, drawing with that
    revision's panels, glyphs and PNG encoder where it had them (not today's)."""
    today = {name: sys.modules.get(f"brec_inspect.reports.{name}") for name in _RENDERER_MODULES}
    module = None
    try:
        for name in _RENDERER_MODULES:
            path = f"brec_inspect/reports/{name}.py"
            source = subprocess.run(
                ["git", "show", f"{revision}:{path}"], capture_output=True, text=True, cwd=REPO
            )
            if source.returncode != 0:
                if name == "figure":
                    sys.exit(f"--before {revision}: cannot read {path} from git: {source.stderr.strip()}")
                continue
            module = types.ModuleType(f"{name}_before")
            sys.modules[module.__name__] = module  # dataclasses look their module up
            sys.modules[f"brec_inspect.reports.{name}"] = module  # what the next ones import
            exec(compile(source.stdout, f"{revision}:{path}", "exec"), module.__dict__)
    finally:
        for name, loaded in today.items():
            if loaded is None:
                sys.modules.pop(f"brec_inspect.reports.{name}", None)
            else:
                sys.modules[f"brec_inspect.reports.{name}"] = loaded
    return module


def same_pixels(png_a: bytes, png_b: bytes) -> bool:
    from PIL import Image

    a, b = (np.asarray(Image.open(io.BytesIO(png)).convert("RGBA")) for png in (png_a, png_b))
    return a.shape == b.shape and bool((a == b).all())


def time_figures(revision: str, repeats: int, skills: str | None) -> None:
    from brec_inspect.pipeline import analyse_log
    from brec_inspect.reports import figure as figure_now
    from brec_inspect.reports.page import render_log_page
    from brec_inspect.reports.truth import read_truth

    before = figure_before(revision)
    cases = []
    for demo in DEMOS:
        log = REPO / "sample_logs" / f"{demo}.csv"
        result = analyse_log(log, library=skills, allow_unfit=True, strict_labels=False)
        cases.append((demo, result.analysis, result.labels.segments, read_truth(log)))
    ways = {"before": before.render_report_figure, "now": figure_now.render_report_figure}
    for render in ways.values():  # first figures load fonts and caches: not what a batch pays per log
        for _, analysis, labels, truth in cases:
            render(analysis, labels=labels, truth=truth)
    wall: dict[str, list[float]] = {way: [] for way in ways}
    cpu: dict[str, list[float]] = {way: [] for way in ways}
    load = os.getloadavg()[0]
    for _ in range(repeats):
        for way, render in ways.items():
            for _, analysis, labels, truth in cases:
                start, start_cpu = time.perf_counter(), time.process_time()
                render(analysis, labels=labels, truth=truth)
                wall[way].append(time.perf_counter() - start)
                cpu[way].append(time.process_time() - start_cpu)
    print(f"1. report figure, {len(cases)} sample logs x {repeats} (before: {revision}; "
          f"load average {load:.1f} before, {os.getloadavg()[0]:.1f} after)")  # fmt: skip
    for way in ways:
        print(f"  {way:>6}: median {statistics.median(wall[way]) * 1000:6.0f} ms wall, "
              f"{statistics.median(cpu[way]) * 1000:6.0f} ms CPU per figure "
              f"(fastest {min(wall[way]) * 1000:.0f} ms)")  # fmt: skip
    ratio = statistics.median(wall["before"]) / statistics.median(wall["now"])
    ratio_cpu = statistics.median(cpu["before"]) / statistics.median(cpu["now"])
    print(f"  now is {ratio:.2f}x faster (wall), {ratio_cpu:.2f}x (CPU); target <= 150 ms per figure")
    for demo, analysis, labels, truth in cases:
        old_png = before.render_report_figure(analysis, labels=labels, truth=truth)
        new_png = figure_now.render_report_figure(analysis, labels=labels, truth=truth)
        pages = [
            _FIGURE_IN_PAGE.sub(
                "", render_log_page(analysis, name=demo, path=demo, figure_png=png, truth=truth)
            )
            for png in (old_png, new_png)
        ]
        texts = [drawn_texts(w, analysis, labels=labels, truth=truth) for w in ways.values()]
        print(f"  {demo}: page outside the figure identical: {pages[0] == pages[1]}; "
              f"the same {len(texts[1])} texts drawn: {texts[0] == texts[1]}; "
              f"same pixels: {same_pixels(old_png, new_png)}, same PNG bytes: {old_png == new_png}; "
              f"PNG {len(old_png) // 1024} KB before, {len(new_png) // 1024} KB now")  # fmt: skip
        if texts[0] != texts[1]:
            only = sorted(set(texts[0]) ^ set(texts[1]))
            print(f"    texts in one only: {only}")


def drawn_texts(render, *args: object, **kwargs: object) -> list[str]:
    """Every string an Agg renderer draws while `render` runs (titles, ticks, names, legends), sorted.

    Recorded at RendererAgg.draw_text and at the report renderer's own draw_text (it draws kept glyphs),
    once per text whichever of them a call passes through."""
    from matplotlib.backends.backend_agg import RendererAgg

    from brec_inspect.reports.glyphs import CachedTextRenderer

    drawn: list[str] = []
    depth = [0]
    originals = {c: c.__dict__["draw_text"] for c in (RendererAgg, CachedTextRenderer)}

    def recorder(original):
        def record(self, gc, x, y, s, *rest, **options):
            if depth[0] == 0:
                drawn.append(s)
            depth[0] += 1
            try:
                return original(self, gc, x, y, s, *rest, **options)
            finally:
                depth[0] -= 1

        return record

    for renderer, original in originals.items():
        renderer.draw_text = recorder(original)
    try:
        render(*args, **kwargs)
    finally:
        for renderer, original in originals.items():
            renderer.draw_text = original
    return sorted(drawn)


# --------------------------------------------------------------------------------------------- 2. a batch


def make_logs(folder: Path, n: int) -> None:
    """n copies of the two sample demonstrations (with their truth files), alternating."""
    for i in range(n):
        demo = DEMOS[i % len(DEMOS)]
        shutil.copy(REPO / "sample_logs" / f"{demo}.csv", folder / f"{demo}_{i:03d}.csv")
        truth = REPO / "sample_logs" / f"{demo}.truth.json"
        if truth.is_file():
            shutil.copy(truth, folder / f"{demo}_{i:03d}.truth.json")


def run_report(logs: Path, out: Path, jobs: int, skills: str | None) -> float:
    if out.exists():
        shutil.rmtree(out)
    command = [
        sys.executable,
        "-m",
        "brec_inspect",
        "report",
        str(logs),
        "--out",
        str(out),
        "--jobs",
        str(jobs),
    ]
    command += ["--skills", skills] if skills else []
    start = time.perf_counter()
    proc = subprocess.run(command, capture_output=True, text=True, cwd=REPO)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(
            f"brec-inspect report --jobs {jobs} failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}"
        )
    return wall


def phase_means(out: Path) -> dict[str, float]:
    logs = json.loads((out / "timings.json").read_text())["logs"]
    return {p: sum(log[f"{p}_s"] for log in logs) / len(logs) for p in PHASES}


def time_batches(n_logs: int, jobs: int, repeats: int, skills: str | None) -> None:
    with tempfile.TemporaryDirectory(prefix="brec-bench-report-") as tmp:
        root = Path(tmp)
        logs = root / "logs"
        logs.mkdir()
        make_logs(logs, n_logs)
        print(f"2. brec-inspect report, {n_logs} sample-sized logs, {os.cpu_count()} cores "
              "(each run a fresh process, imports included)")  # fmt: skip
        ratios = []
        splits: dict[int, dict[str, float]] = {}
        for r in range(repeats):
            times = {}
            order = (1, jobs) if r % 2 == 0 else (jobs, 1)
            loads = {}
            for j in order:
                loads[j] = os.getloadavg()[0]
                times[j] = run_report(logs, root / f"jobs{j}", j, skills)
                splits[j] = phase_means(root / f"jobs{j}")
            pages_1 = {p.name: p.read_bytes() for p in (root / "jobs1").glob("*.html")}
            pages_n = {p.name: p.read_bytes() for p in (root / f"jobs{jobs}").glob("*.html")}
            ratios.append(times[1] / times[jobs])
            starts = [startup(times[j], j, splits[j], n_logs) for j in (1, jobs)]
            print(
                f"  run {r + 1}: --jobs 1 {times[1]:6.2f} s (load {loads[1]:.1f}), --jobs {jobs} "
                f"{times[jobs]:6.2f} s (load {loads[jobs]:.1f}): {ratios[-1]:.2f}x; "
                f"pages identical: {pages_1 == pages_n}; start-up {starts[0]:.1f} s / {starts[1]:.1f} s"
            )
        print(f"  speed-up --jobs {jobs} / --jobs 1: median {statistics.median(ratios):.2f}x, best "
              f"{max(ratios):.2f}x (target >= 1.7x on 2 cores)")  # fmt: skip
        print(
            "  per-log time split (mean ms, last run)  "
            + "  ".join(f"{p:>9}" for p in PHASES)
            + "      total"
        )
        for j in (1, jobs):
            total = sum(splits[j].values())
            cells = "  ".join(f"{splits[j][p] * 1000:9.1f}" for p in PHASES)
            print(f"   --jobs {j:<31} {cells}  {total * 1000:9.1f}")
        print(
            "  start-up: wall minus the per-log work shared among the processes (interpreter, imports, "
            "numba's compiled kernels, the library): paid once per run whatever --jobs is"
        )


def startup(wall: float, jobs: int, split: dict[str, float], n_logs: int) -> float:
    return wall - sum(split.values()) * n_logs / jobs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=int, default=16, help="how many logs in the batch (default 16)")
    parser.add_argument("--jobs", type=int, default=2, help="processes of the parallel run (default 2)")
    parser.add_argument("--repeats", type=int, default=3, help="batch runs of each kind (default 3)")
    parser.add_argument("--figures", type=int, default=5, help="figures per log and way (default 5)")
    parser.add_argument("--skills", default=None, help="skill library (default: the built-in one)")
    parser.add_argument(
        "--before", default=BEFORE, help=f"git revision of the figure before (default {BEFORE})"
    )
    parser.add_argument("--skip-batch", action="store_true", help="only the figure comparison")
    args = parser.parse_args()
    if not (REPO / "sample_logs" / f"{DEMOS[0]}.csv").is_file():
        sys.exit("sample_logs/ is missing: run .venv/bin/python sample_logs/generate.py first")
    time_figures(args.before, args.figures, args.skills)
    if not args.skip_batch:
        time_batches(args.logs, args.jobs, args.repeats, args.skills)


if __name__ == "__main__":
    main()
