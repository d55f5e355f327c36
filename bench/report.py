"""Benchmark the reports: the figure drawn as before against now, and `report --jobs 2` against `--jobs 1`.

1. The figure of each sample log, drawn by the renderer as it was at `--before` (read from git: its
   figure, panels, glyph and PNG modules, where it had them) and by this checkout's, alternately in one
   process, `--figures` times each: wall and CPU ms per figure and the ratio (target: <= 150 ms per
   figure). Also checks that each log's page is the same bytes outside the embedded figure, that the same
   texts are drawn, and whether the pixels and the PNG bytes are the same. Then the PNG encoders on one
   figure's pixels (this one at three zlib levels, Pillow at the level matplotlib's savefig uses).
2. A batch of `--logs` sample-sized logs with --jobs 1 and with --jobs 2, each a fresh
   `brec-inspect report` process as a user runs it (start-up and imports included), `--repeats` times,
   alternating which goes first; with `--batch-before REV` also the package as it was at REV, side by
   side. Per run: wall time, the load average before it, the ratio (target: >= 1.7x on 2 cores) and where
   the wall time went (timings.json): before the batch (interpreter, CLI), until each process's first log
   (the workers' start-up), busy per process, waiting for the last, the index. Then the serial part of
   the --jobs 1 run and the speed-up it leaves at best, and where a log's time goes.

Other work on the machine shrinks the speed-up; the load average says how much there was.

    .venv/bin/python -m bench.report [--logs 16] [--repeats 3] [--figures 5] [--skills LIB] [--before REV]
        [--batch-before REV] [--skip-batch]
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


def time_encoders(repeats: int, skills: str | None) -> None:
    """The PNG encoders on one report figure's pixels: ms CPU and KB, median of `repeats`."""
    from PIL import Image

    from brec_inspect.pipeline import analyse_log
    from brec_inspect.reports import png
    from brec_inspect.reports.figure import report_figure
    from brec_inspect.reports.truth import read_truth

    log = REPO / "sample_logs" / f"{DEMOS[1]}.csv"
    result = analyse_log(log, library=skills, allow_unfit=True, strict_labels=False)
    figure = report_figure(result.analysis, result.labels.segments, read_truth(log))
    figure.png()
    pixels = np.asarray(figure.canvas.buffer_rgba()).copy()
    rgb = np.ascontiguousarray(pixels[..., :3])

    def pillow(level: int) -> bytes:
        buffer = io.BytesIO()
        Image.fromarray(rgb).save(buffer, "PNG", compress_level=level)  # as matplotlib's savefig does
        return buffer.getvalue()

    ways = {
        "this encoder, zlib level 1 (the report's)": lambda: png.encode_png(pixels),
        "this encoder, zlib level 3": lambda: png.encode_png(pixels, level=3),
        "this encoder, zlib level 6": lambda: png.encode_png(pixels, level=6),
        "Pillow, compress_level 1": lambda: pillow(1),
        "Pillow, compress_level 6 (matplotlib's savefig)": lambda: pillow(6),
    }
    print(f"  PNG encoders on the {DEMOS[1]} figure's pixels ({pixels.shape[1]}x{pixels.shape[0]}), "
          f"median of {repeats}:")  # fmt: skip
    for name, encode in ways.items():
        times = []
        for _ in range(repeats):
            start = time.process_time()
            data = encode()
            times.append(time.process_time() - start)
        print(f"    {name:<48} {statistics.median(times) * 1000:6.1f} ms CPU  {len(data) // 1024:5d} KB")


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


def run_report(code: Path, logs: Path, out: Path, jobs: int, skills: str | None) -> float:
    """Wall seconds of one `brec-inspect report` process running the code in the folder `code`."""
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
    proc = subprocess.run(command, capture_output=True, text=True, cwd=code)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(
            f"brec-inspect report --jobs {jobs} failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}"
        )
    return wall


def export_code(revision: str, folder: Path) -> Path:
    """The package as it was at `revision`, unpacked into `folder`, to run beside this checkout's."""
    folder.mkdir()
    archive = subprocess.run(["git", "archive", revision, "brec_inspect"], capture_output=True, cwd=REPO)
    if archive.returncode != 0:
        sys.exit(f"--batch-before {revision}: {archive.stderr.decode(errors='replace').strip()}")
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    return folder


def phase_means(out: Path) -> dict[str, float]:
    logs = json.loads((out / "timings.json").read_text())["logs"]
    return {p: sum(log[f"{p}_s"] for log in logs) / len(logs) for p in PHASES}


def parts(wall: float, out: Path) -> str:
    """Where one run's wall time went, from its timings.json: before the batch (interpreter, CLI, finding
    the logs), until the first log started in each process, the logs, and the index after them."""
    timings = json.loads((out / "timings.json").read_text())
    processes = timings.get("processes")
    if not processes:  # a revision whose timings.json has no per-process record
        return f"batch {timings['wall_s']:.2f} s, {wall - timings['wall_s']:.2f} s before and after it"
    index = timings.get("index_s", 0.0)
    before = wall - timings["wall_s"] - index
    first = ", ".join(f"{p['first_log_at_s']:.2f}" for p in processes)
    busy = " / ".join(f"{p['busy_s']:.2f} ({p['logs']})" for p in processes)
    waiting = timings["wall_s"] - max(p["last_log_done_s"] for p in processes)
    return (
        f"{before:.2f} s before the batch, first log at {first} s, busy {busy} s (logs), "
        f"{waiting:.2f} s waiting, {index:.2f} s index"
    )


def time_batches(n_logs: int, jobs: int, repeats: int, skills: str | None, before: str | None) -> None:
    with tempfile.TemporaryDirectory(prefix="brec-bench-report-") as tmp:
        root = Path(tmp)
        logs = root / "logs"
        logs.mkdir()
        make_logs(logs, n_logs)
        codes = {"now": REPO}
        if before:
            codes = {"before": export_code(before, root / "before"), **codes}
            run_report(codes["before"], logs, root / "warm", 1, skills)  # its numba kernels compile once
        print(f"2. brec-inspect report, {n_logs} sample-sized logs, {os.cpu_count()} cores "
              f"(each run a fresh process, imports included; before: {before or '-'})")  # fmt: skip
        ratios: dict[str, list[float]] = {way: [] for way in codes}
        splits: dict[tuple[str, int], dict[str, float]] = {}
        serial: list[tuple[float, float]] = []
        for r in range(repeats):
            for way, code in codes.items():
                times, loads, described = {}, {}, {}
                for j in (1, jobs) if r % 2 == 0 else (jobs, 1):
                    out = root / f"{way}{j}"
                    loads[j] = os.getloadavg()[0]
                    times[j] = run_report(code, logs, out, j, skills)
                    splits[way, j] = phase_means(out)
                    described[j] = parts(times[j], out)
                pages_1 = {p.name: p.read_bytes() for p in (root / f"{way}1").glob("*.html")}
                pages_n = {p.name: p.read_bytes() for p in (root / f"{way}{jobs}").glob("*.html")}
                ratios[way].append(times[1] / times[jobs])
                print(f"  run {r + 1} {way:>6}: --jobs 1 {times[1]:6.2f} s (load {loads[1]:.1f}), "
                      f"--jobs {jobs} {times[jobs]:6.2f} s (load {loads[jobs]:.1f}): {ratios[way][-1]:.2f}x; "
                      f"pages identical: {pages_1 == pages_n}")  # fmt: skip
                for j in (1, jobs):
                    print(f"      --jobs {j}: {described[j]}")
                if way == "now":
                    serial.append((serial_part(times[1], root / "now1"), times[1]))
        if before:
            now = {p.name: p.read_bytes() for p in (root / "now1").glob("*.html")}
            was = {p.name: p.read_bytes() for p in (root / "before1").glob("*.html")}
            print(f"  pages of now identical to before's: {now == was}")
        for way in codes:
            median = statistics.median(ratios[way])
            print(f"  speed-up --jobs {jobs} / --jobs 1, {way}: median {median:.2f}x, "
                  f"best {max(ratios[way]):.2f}x (target >= 1.7x on 2 cores)")  # fmt: skip
        s = statistics.median(part for part, _ in serial)
        ideal = statistics.median(t1 / (part + (t1 - part) / jobs) for part, t1 in serial)
        print(f"  serial part of --jobs 1 now: median {s:.2f} s (its wall less the logs after the first, "
              f"each at the median log's time); with it the ideal on {jobs} free cores is "
              f"{ideal:.2f}x")  # fmt: skip
        print(
            "  per-log time split (mean ms, last run)  "
            + "  ".join(f"{p:>9}" for p in PHASES)
            + "      total"
        )
        for (way, j), split in splits.items():
            total = sum(split.values())
            cells = "  ".join(f"{split[p] * 1000:9.1f}" for p in PHASES)
            print(f"   {way:>6} --jobs {j:<23} {cells}  {total * 1000:9.1f}")


def serial_part(wall: float, out: Path) -> float:
    """Seconds of a --jobs 1 run that more processes cannot share: all but the logs after the first,
    each counted at the median log's time (the first log also pays the imports and first-use costs)."""
    logs = json.loads((out / "timings.json").read_text())["logs"]
    per_log = statistics.median(sum(log[f"{p}_s"] for p in PHASES) for log in logs)
    return wall - per_log * (len(logs) - 1)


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
    parser.add_argument(
        "--batch-before", default=None, metavar="REV",
        help="also run the batches with the package as it was at this git revision, side by side",
    )  # fmt: skip
    parser.add_argument("--skip-batch", action="store_true", help="only the figure comparison")
    args = parser.parse_args()
    if not (REPO / "sample_logs" / f"{DEMOS[0]}.csv").is_file():
        sys.exit("sample_logs/ is missing: run .venv/bin/python sample_logs/generate.py first")
    time_figures(args.before, args.figures, args.skills)
    time_encoders(max(args.figures, 5), args.skills)
    if not args.skip_batch:
        time_batches(args.logs, args.jobs, args.repeats, args.skills, args.batch_before)


if __name__ == "__main__":
    main()
