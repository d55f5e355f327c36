"""Regenerate every bundled sample log from the seeded Khepera simulator (deterministic, a few seconds).

.venv/bin/python -m lab.generate_samples            # writes sample_logs/
.venv/bin/python -m lab.generate_samples --out DIR  # writes elsewhere (the tests compare the two)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from lab.simulator.samples import generate
from lab.write_ros import write_ros_copies


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    default_out = Path(__file__).resolve().parents[1] / "sample_logs"
    parser.add_argument("--out", type=Path, default=default_out, help="output folder")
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
