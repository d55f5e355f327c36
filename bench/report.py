"""Benchmark `brec-inspect report`: a batch of sample-sized logs with --jobs 2 against --jobs 1, in one run.

Each batch runs as a user runs it (a fresh `brec-inspect report` process, start-up and imports included),
and prints the wall-clock ratio and where a log's time goes (import, scoring, plotting, writing, from
the batch's timings.json), so the slow part is visible. Also checks both batches wrote the same pages.

    .venv/bin/python -m bench.report [--logs 40] [--jobs 2] [--skills LIB]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEMOS = ("l_demonstration", "slalom_demonstration")
PHASES = ("import", "scoring", "plotting", "writing")


def make_logs(folder: Path, n: int) -> None:
    """n copies of the two sample demonstrations (with their truth files), alternating."""
    for i in range(n):
        demo = DEMOS[i % len(DEMOS)]
        shutil.copy(REPO / "sample_logs" / f"{demo}.csv", folder / f"{demo}_{i:03d}.csv")
        truth = REPO / "sample_logs" / f"{demo}.truth.json"
        if truth.is_file():
            shutil.copy(truth, folder / f"{demo}_{i:03d}.truth.json")


def run_report(logs: Path, out: Path, jobs: int, skills: str | None) -> float:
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
    proc = subprocess.run(
        command,
        capture_output=True, text=True, cwd=REPO,
    )  # fmt: skip
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(
            f"brec-inspect report --jobs {jobs} failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}"
        )
    return wall


def phase_means(out: Path) -> dict[str, float]:
    logs = json.loads((out / "timings.json").read_text())["logs"]
    return {p: sum(log[f"{p}_s"] for log in logs) / len(logs) for p in PHASES}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=int, default=40, help="how many logs in the batch (default 40)")
    parser.add_argument("--jobs", type=int, default=2, help="processes of the parallel run (default 2)")
    parser.add_argument("--skills", default=None, help="skill library (default: the built-in one)")
    args = parser.parse_args()
    if not (REPO / "sample_logs" / f"{DEMOS[0]}.csv").is_file():
        sys.exit("sample_logs/ is missing: run .venv/bin/python sample_logs/generate.py first")
    with tempfile.TemporaryDirectory(prefix="brec-bench-report-") as tmp:
        root = Path(tmp)
        logs = root / "logs"
        logs.mkdir()
        make_logs(logs, args.logs)
        load_before = os.getloadavg()[0]
        serial = run_report(logs, root / "serial", 1, args.skills)
        parallel = run_report(logs, root / "parallel", args.jobs, args.skills)
        pages_1 = {p.name: p.read_bytes() for p in (root / "serial").glob("*.html")}
        pages_n = {p.name: p.read_bytes() for p in (root / "parallel").glob("*.html")}
        split_1, split_n = phase_means(root / "serial"), phase_means(root / "parallel")
        load_after = os.getloadavg()[0]

    print(f"brec-inspect report, {args.logs} sample-sized logs (each run a fresh process, imports included)")
    print(
        f"  {os.cpu_count()} cores; load average {load_before:.1f} before, {load_after:.1f} after "
        "(other work on the machine shrinks the speed-up: a ratio is only meaningful when both were low)"
    )
    print(f"  --jobs 1: {serial:7.2f} s  ({serial / args.logs * 1000:6.0f} ms per log)")
    print(f"  --jobs {args.jobs}: {parallel:7.2f} s  ({parallel / args.logs * 1000:6.0f} ms per log)")
    print(f"  speed-up --jobs {args.jobs} / --jobs 1: {serial / parallel:.2f}x  (target >= 1.7x on 2 cores)")
    print(f"  pages identical: {pages_1 == pages_n} ({len(pages_1)} pages)")
    print("  per-log time split (mean ms)   " + "  ".join(f"{p:>9}" for p in PHASES) + "      total")
    for name, split in ((" --jobs 1", split_1), (f" --jobs {args.jobs}", split_n)):
        total = sum(split.values())
        cells = "  ".join(f"{split[p] * 1000:9.1f}" for p in PHASES)
        print(f"  {name:<29} {cells}  {total * 1000:9.1f}")
    shares = sum(split_1.values()) or 1.0
    print(
        "  share of a log's time (--jobs 1): " + ", ".join(f"{p} {split_1[p] / shares:.0%}" for p in PHASES)
    )


if __name__ == "__main__":
    main()
