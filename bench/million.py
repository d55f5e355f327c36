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
import sys
import tempfile
from pathlib import Path

from bench.processes import REPO, checkout_of, fresh_process
from bench.view import concatenated_log

TARGET_S, TARGET_GB = 45.0, 2.0


def load_average() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load {one:.1f} {five:.1f} {fifteen:.1f}"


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
            fresh_process([*warm, "-o", str(folder / "warm.json")], checkouts[f"before ({args.before})"])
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
                    cost = fresh_process([*py, *args_], checkout)
                    wall, cpu, peak = cost.wall_s, cost.cpu_s, cost.peak_gb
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
