"""Regenerate every bundled sample log from the seeded Khepera simulator (deterministic, a few seconds).

.venv/bin/python sample_logs/generate.py            # writes beside this script
.venv/bin/python sample_logs/generate.py --out DIR  # writes elsewhere (the tests compare the two)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from write_ros import write_ros_copies  # beside this script: ROS1/ROS2/MCAP copies of the demonstrations

from brec_inspect.simulator.samples import generate


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent, help="output folder")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    for log, run in generate(args.out):
        truth = f" + {Path(log.truth_path).name}" if log.with_truth else ""
        print(f"{log.relative_path}{truth}: {run.n_samples} samples, {run.duration_s:.1f} s")
        if log.with_truth:  # the two demonstrations also ship as ROS1, ROS2 (mcap, db3) and JSON-MCAP
            stem = Path(log.relative_path).stem
            for path in write_ros_copies(args.out / "ros", stem, run.time_s, run.ir, run.wheels, run.pose):
                print(f"  {path.relative_to(args.out)}")
    print(f"done in {time.perf_counter() - start:.1f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
