"""A day of logging (1,000,000 samples at 10 Hz) through `brec-inspect segment` and `brec-inspect LOG
--save`, each a fresh process as a user runs it: wall-clock time, CPU time (user + system, all threads:
what the run costs on a busy machine, where wall-clock time includes the wait for a core) and peak memory
(the process's maximum resident set), from the kernel's accounting of the finished child.

The log is the sample logs end to end on one 10 Hz clock (as bench/view.py builds it). With
--compare-samples N the same two commands also run on the first N samples, side by side, so the cost per
sample can be compared across sizes. Targets: `segment` <= 45 s with peak memory <= 2 GB.

With --segment-only the viewer's recording is left out (it takes longer than `segment` itself). With
--before REV each command also runs on that revision (`git archive` of it into a temporary folder, its
numba cache warmed on a sample log first), right before this checkout's run of it.

    .venv/bin/python -m bench.million [--samples 1000000] [--compare-samples 100000] [--segment-only]
        [--before REV]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.view import concatenated_log

REPO = Path(__file__).resolve().parents[1]
TARGET_S, TARGET_GB = 45.0, 2.0


def load_average() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load {one:.1f} {five:.1f} {fifteen:.1f}"


def measured(command: list[str], checkout: Path = REPO) -> tuple[float, float, float]:
    """Wall-clock seconds, CPU seconds and peak resident memory (GB) of one fresh process of `checkout`."""
    with tempfile.TemporaryFile() as errors:
        start = time.perf_counter()
        env = {**os.environ, "PYTHONPATH": str(checkout)}
        proc = subprocess.Popen(command, cwd=checkout, env=env, stdout=subprocess.DEVNULL, stderr=errors)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped by wait4: tell Popen
        if proc.returncode != 0:
            errors.seek(0)
            message = errors.read().decode(errors="replace").strip()[-2000:]
            sys.exit(f"{' '.join(command[2:])} failed ({proc.returncode}): {message}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1e6  # ru_maxrss: KiB on Linux


def checkout_of(revision: str, folder: Path) -> Path:
    """The files of `revision` (git archive) under `folder`, to run as it was."""
    archive = subprocess.run(["git", "archive", revision], cwd=REPO, capture_output=True)
    if archive.returncode != 0:
        sys.exit(f"--before {revision}: {archive.stderr.decode().strip()}")
    folder.mkdir(parents=True)
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    return folder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--compare-samples", type=int, default=0, help="also run on this many samples")
    parser.add_argument("--segment-only", action="store_true", help="leave out `LOG --save out.rrd`")
    parser.add_argument("--before", metavar="REV", help="also run each command on this git revision")
    args = parser.parse_args()
    sizes = [n for n in (args.compare_samples, args.samples) if n > 0]
    with tempfile.TemporaryDirectory(prefix="brec-bench-million-") as tmp:
        folder = Path(tmp)
        checkouts = {"now": REPO}
        if args.before:
            checkouts = {f"before ({args.before})": checkout_of(args.before, folder / "before"), "now": REPO}
            warm = [sys.executable, "-m", "brec_inspect", "segment", "sample_logs/l_demonstration.csv"]
            measured([*warm, "-o", str(folder / "warm.json")], checkouts[f"before ({args.before})"])
        for n in sizes:
            log = folder / f"log{n}.csv"
            rows = concatenated_log(log, n)
            py = [sys.executable, "-m", "brec_inspect"]
            print(f"{rows:,} samples:")
            commands = [("segment -o out.json", ["segment", str(log), "-o", str(folder / f"seg{n}.json")])]
            if not args.segment_only:
                commands.append(("LOG --save out.rrd ", [str(log), "--save", str(folder / f"view{n}.rrd")]))
            for name, args_ in commands:
                for which, checkout in checkouts.items():
                    wall, cpu, peak = measured([*py, *args_], checkout)
                    verdict = ""
                    if name.startswith("segment") and rows >= 1_000_000:
                        met = wall <= TARGET_S and peak <= TARGET_GB
                        verdict = f"  [{'meets' if met else 'misses'} <= {TARGET_S:g} s, <= {TARGET_GB:g} GB]"
                    label = f"{name} ({which})" if len(checkouts) > 1 else name
                    per_sample = wall / rows * 1e6
                    print(f"  {label}: {wall:7.2f} s wall, {cpu:7.2f} s CPU, peak {peak:5.2f} GB  "
                          f"({per_sample:5.1f} us/sample wall; {load_average()}){verdict}")  # fmt: skip
        print(
            f"targets: segment of 1,000,000 samples <= {TARGET_S:g} s with peak memory <= {TARGET_GB:g} GB "
            "(wall-clock times count the wait for a core: see the load average and the CPU time)"
        )


if __name__ == "__main__":
    main()
