"""Damaged logs, tampered skill libraries and hostile labels files through the real command line.

For every format: N damaged logs (lab/damage.py, reproducible from the seed) through `info`, and the
first M of them through `segment`; then every tampered library (lab/tamper.py) through `segment` and every
hostile labels file through `segment --labels`. Each run is a forked child of this process (lab/forked_cli)
with a time limit and an address-space cap; the table gives the counts of exit 0 / exit 2 / anything else
(1 = internal error, -1 = no result within the limit, 128+N = killed by signal N) and the largest wall
time and peak resident memory any run reached.

    python -m bench.fuzz                       # 500 per format through info, 50 through segment
    python -m bench.fuzz --per-format 2000 --segment 200 --seed 7
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from collections import Counter
from pathlib import Path

from lab import damage, forked_cli, tamper

MIB = 1 << 20


class Tally:
    """Counts of exit codes and the worst time and memory of one group of runs."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.codes: Counter[int] = Counter()
        self.max_wall_s = 0.0
        self.max_rss = 0
        self.slowest = ""
        self.escaped: list[str] = []
        self.accepted: list[str] = []

    def add(self, what: str, outcome: forked_cli.Outcome) -> None:
        self.codes[outcome.exit_code] += 1
        if outcome.wall_s > self.max_wall_s:
            self.max_wall_s, self.slowest = outcome.wall_s, what
        self.max_rss = max(self.max_rss, outcome.max_rss_bytes)
        if outcome.exit_code == 0:
            self.accepted.append(what)
        clear = outcome.exit_code == 2 and len(outcome.stderr_lines) == 1
        if outcome.exit_code not in (0, 2) or (outcome.exit_code == 2 and not clear):
            last = outcome.stderr_lines[-1] if outcome.stderr_lines else ""
            self.escaped.append(f"{what}: exit {outcome.exit_code}: {last[:200]}")

    def row(self) -> str:
        other = sum(n for code, n in self.codes.items() if code not in (0, 2))
        return (
            f"{self.name:<28} {sum(self.codes.values()):>6} {self.codes[0]:>7} {self.codes[2]:>7} {other:>6} "
            f"{self.max_wall_s:>8.2f} {self.max_rss / MIB:>9.0f}   {self.slowest}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-format", type=int, default=500, help="damaged logs per format through info")
    parser.add_argument("--segment", type=int, default=50, help="of those, how many also through segment")
    parser.add_argument("--seed", type=int, default=20240101)
    parser.add_argument("--limit-s", type=float, default=60.0, help="time limit of one run")
    parser.add_argument("--memory-gib", type=float, default=4.0, help="address space one run may add")
    parser.add_argument("--formats", default=",".join(damage.FORMATS), help="comma-separated log formats")
    parser.add_argument("--no-libraries", action="store_true", help="skip the libraries and labels files")
    args = parser.parse_args()
    memory = int(args.memory_gib * (1 << 30))
    work = Path(tempfile.mkdtemp(prefix="brec-fuzz-"))
    try:
        originals = damage.write_originals(work / "originals")
        import brec_inspect.pipeline  # noqa: F401 - torch, the recognizers and the pipeline loaded once, before the forks

        forked_cli.run_cli(["segment", str(originals["csv"])], limit_s=args.limit_s)  # warm caches
        baseline = forked_cli.baseline_rss_bytes()
        tallies: list[Tally] = []

        def run(tally: Tally, what: str, argv: list[str]) -> None:
            tally.add(what, forked_cli.run_cli(argv, limit_s=args.limit_s, memory_limit_bytes=memory))

        for fmt in args.formats.split(","):
            info, seg = Tally(f"{fmt} info"), Tally(f"{fmt} segment")
            tallies += [info, seg]
            for i in range(args.per_format):
                case = damage.damaged_case(originals, fmt, i, args.seed, work / "cases")
                what = f"#{i} {case.kind}"
                run(info, what, ["info", str(case.path)])
                if i < args.segment:
                    run(seg, what, ["segment", str(case.path)])
                shutil.rmtree(work / "cases" / f"{fmt}_{i}")
            print(info.row(), flush=True)
            print(seg.row(), flush=True)

        libraries = Tally("tampered libraries")
        labels = Tally("hostile labels files")
        if not args.no_libraries:
            tallies += [libraries, labels]
            for name, path in tamper.write_tampered_libraries(work / "libraries"):
                run(libraries, name, ["segment", str(originals["csv"]), "--skills", str(path)])
            print(libraries.row(), flush=True)
            for name, path in tamper.write_hostile_labels(work / "labels", originals["csv"]):
                run(labels, name, ["segment", str(originals["csv"]), "--labels", str(path)])
            print(labels.row(), flush=True)

        print()
        print(f"{'group':<28} {'tried':>6} {'exit 0':>7} {'exit 2':>7} {'other':>6} {'max s':>8} "
              f"{'max MiB':>9}   slowest run")  # fmt: skip
        for tally in tallies:
            print(tally.row())
        print(f"(max MiB: the largest peak resident memory of one run; this process, which every run is "
              f"forked from, holds {baseline / MIB:.0f} MiB)")  # fmt: skip
        refused = libraries.codes[2]
        print(
            f"tampered libraries refused with a one-line error: {refused} of {sum(libraries.codes.values())}"
        )
        print(f"hostile labels files read without error: {labels.accepted}")
        escaped = [f"{t.name} {line}" for t in tallies for line in t.escaped]
        print(f"runs that ended in neither a result nor a one-line error: {len(escaped)}")
        for line in escaped[:40]:
            print("  " + line)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
