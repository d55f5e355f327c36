"""Does a log give the same events whatever its format? Measured on the independent dev set.

Per log of ../shared/devsets/independent_sim (README.md there): the events of the CSV, the ROS1 bag (the
CSV's numbers) and the ROS2 bag (Range in metres, so only its count and times can match), the ROS1 rows
whose sensors or actions differ from the CSV row, and the largest time offset from the CSV. With
`--skills LIB.brec` (a library trained on the dev set's CSV demonstrations) it also segments the CSV and
the ROS1 bag and says whether their segments are identical.

    .venv/bin/python -m brec_inspect train -o dev.brec FLW=csv/demo_FLW.csv ...   # the five demos
    .venv/bin/python -m bench.import_equivalence [--skills dev.brec] [--logs L_demo task01 ...]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from brec_inspect.analysis import analyse, load_library
from brec_inspect.importers import load_log
from brec_inspect.importers.registry import rename_channels
from brec_inspect.stream import EventStream

DEV_SET = Path(__file__).resolve().parents[2] / "shared" / "devsets" / "independent_sim"
ROS1_NAMES = {
    **{f"proximity{i}": f"ir{i}" for i in range(8)},
    "wheel_speeds0": "left",
    "wheel_speeds1": "right",
}
"""The ROS1 copies' channel names → the CSV's (as `--map` would rename them)."""


def differing_rows(a: EventStream, b: EventStream) -> tuple[int, int]:
    """Rows (of the common length) whose sensors, and whose actions, differ."""
    n = min(a.n_samples, b.n_samples)
    return int((a.x[:n] != b.x[:n]).any(axis=1).sum()), int((a.y[:n] != b.y[:n]).any(axis=1).sum())


def max_offset_ms(a: EventStream, b: EventStream) -> float:
    n = min(a.n_samples, b.n_samples)
    return float(np.abs(a.time_s[:n] - b.time_s[:n]).max() * 1e3) if n else float("nan")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dev-set", type=Path, default=DEV_SET)
    parser.add_argument("--skills", type=Path, help="segment CSV and ROS1 with this library and compare")
    parser.add_argument("--logs", nargs="*", help="log names (default: every log of the manifest)")
    args = parser.parse_args(argv)
    manifest = json.loads((args.dev_set / "manifest.json").read_text())
    entries = {**manifest["demos"], **manifest["tasks"]}
    names = args.logs or sorted(entries, key=lambda n: (n not in manifest["tasks"], n))
    library = load_library(args.skills) if args.skills else None
    print(
        f"{'log':14} {'CSV':>6} {'ROS1':>6} {'ROS2':>6} {'x differ':>9} {'y differ':>9} "
        f"{'ROS1 dt ms':>10} {'ROS2 dt ms':>10}" + ("  segments CSV = ROS1" if library else "")
    )
    failures = 0
    for name in names:
        key = name.removeprefix("demo_")
        entry = entries.get(key, entries.get(name))
        csv = load_log(args.dev_set / entry["csv"])
        ros1 = rename_channels(load_log(args.dev_set / entry["ros1"]), ROS1_NAMES)
        ros2 = load_log(args.dev_set / entry["ros2"])
        dx, dy = differing_rows(csv, ros1)
        same = csv.n_samples == ros1.n_samples == ros2.n_samples and dx == dy == 0
        line = (
            f"{name:14} {csv.n_samples:6d} {ros1.n_samples:6d} {ros2.n_samples:6d} {dx:9d} {dy:9d} "
            f"{max_offset_ms(csv, ros1):10.3f} {max_offset_ms(csv, ros2):10.3f}"
        )
        if library is not None:
            a, b = analyse(csv, library), analyse(ros1, library)
            identical = a.segments == b.segments and all(
                np.array_equal(a.activity[m], b.activity[m]) for m in a.activity
            )
            same = same and identical
            line += f"  {'identical' if identical else 'DIFFERENT'} ({len(a.segments)} segments)"
        failures += not same
        print(line)
    print(f"{len(names) - failures} of {len(names)} logs give the same events in every format")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
