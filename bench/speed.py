"""Speed of the recognizers, measured side by side in one run.

1. S-Comparison recognition of a 100,000-sample stream against the five-skill default library: the
   vectorized tree recursion (brec_inspect.models.s_comparison.similarity_max) against the straightforward
   reference kept here (a loop over t and patterns, summing each pattern over its |ρ| most recent events).
   The reference runs on the first REFERENCE_SAMPLES samples only (it would take the better part of an hour
   on all of them); its cost is per sample and grows only with t up to the deepest pattern, so the ratio is
   taken per sample: (reference s / reference samples) / (vectorized s / 100,000 samples). Both give the
   same activities there (max abs difference printed, must be < 1e-6). Target: >= 50x.
2. Training time of the whole default library on the sample skill demonstrations (target <= 30 s).
3. The segmentation search on the 100,000-sample stream (the default search of its analysis): the
   compiled search (brec_inspect.segmentation.search.best_path) against the block-wise NumPy search kept
   in tests/reference_search.py, same inputs, same states and objective (printed); target >= 20x. Also
   the compiler's first-call cost: a fresh process with an empty numba cache, then one with the cache.
4. `brec-inspect segment` on the L-demonstration and on the 100,000-sample stream: in-process `analyse`
   and the command end to end (a fresh process of this checkout: imports, reading the CSV, scoring,
   segmenting, writing the JSON) (target <= 5 s for the 100k stream end to end), with a breakdown:
   start-up (`brec-inspect --version`: the interpreter and the CLI's imports; the L-demonstration end to
   end: also the pipeline's imports and loading numba's compiled kernels) and the 100k stream's stages in
   one process (reading the CSV, analyse, writing the JSON). With --before REV the same commands also run
   on that revision (`git archive` of it into a temporary folder, its numba cache warmed first), taking
   turns with this checkout, and the two JSON outputs of each log are compared.

Run: .venv/bin/python -m bench.speed [--reference-samples N] [--segment-only] [--before REV]
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.processes import checkout_of, fresh_process
from brec_inspect.importers import load_log
from brec_inspect.models.library import SkillLibrary, default_library_path
from brec_inspect.models.s_comparison import SComparison, activity_from_similarity
from brec_inspect.stream import EventStream, StreamSource, resample
from lab.default_library import build, sample_skill_paths

ROOT = Path(__file__).resolve().parents[1]

N_STREAM = 100_000
REFERENCE_SAMPLES = 400
SAMPLES = ROOT / "sample_logs"


def reference_s_activity(model: SComparison, events: np.ndarray) -> np.ndarray:
    """The plain definition: at every t, every pattern against its |ρ| most recent events, summed (each
    dimension over its own σ where the library holds one per sensor)."""
    d = events.shape[1]
    out = np.zeros((len(events), len(model.libraries_)))
    for j, lib in enumerate(model.libraries_):
        sigma = model.error_tolerance if lib.tolerance is None else lib.tolerance
        patterns = [lib.pattern(i) for i in range(lib.n_patterns)]
        for t in range(len(events)):
            best = -np.inf
            for p in patterns:
                m = len(p)
                if m <= t + 1:
                    delta = np.sum(1.0 - np.abs(p - events[t + 1 - m : t + 1]) / sigma)
                    best = max(best, delta)
            out[t, j] = activity_from_similarity(np.array([best]), d)[0]
    return out


def long_stream(n: int) -> EventStream:
    """n samples at 10 Hz: the held-out demonstrations (L, Slalom, composite tasks) one after another.

    Composite tasks come from the simulator (new geometry and noise, never used for training) where it
    offers them; the sample logs alone are repeated otherwise.
    """
    paper = ("l_demonstration.csv", "slalom_demonstration.csv")
    pieces = [resample(load_log(SAMPLES / f), 10.0) for f in paper]
    try:
        from lab.simulator import simulate_composite_task

        skills = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
        for seed in range(3):
            order = [skills[(seed + k * 2) % 5] for k in range(4)]
            pieces.append(resample(simulate_composite_task(order, seed=100 + seed).to_stream(), 10.0))
    except (ImportError, TypeError, AttributeError) as err:
        print(f"  (no composite tasks from the simulator: {err}; repeating the sample demonstrations)")
    x = np.vstack([p.x for p in pieces])
    y = np.vstack([p.y for p in pieces])
    reps = int(np.ceil(n / len(x)))
    x, y = np.tile(x, (reps, 1))[:n], np.tile(y, (reps, 1))[:n]
    first = pieces[0]
    return EventStream(
        np.arange(n) / 10.0, x, y, first.sensor_names, first.action_names, StreamSource("bench-100k", "bench")
    )


def write_csv(stream: EventStream, path: Path) -> None:
    header = ",".join(("time", *stream.sensor_names, *stream.action_names))
    np.savetxt(path, np.column_stack([stream.time_s, stream.x, stream.y]), delimiter=",", header=header,
               comments="", fmt="%.6g")  # fmt: skip


def timed(fn, *args, **kwargs):
    start = time.perf_counter()
    result = fn(*args, **kwargs)
    return result, time.perf_counter() - start


def search_side_by_side(stream: EventStream, library: SkillLibrary) -> bool:
    """The default search of the stream's analysis, compiled and reference, best of 3 each."""
    from brec_inspect import interpretations
    from brec_inspect.analysis import analyse
    from tests import reference_search  # the search as it was before it was compiled

    captured: list[tuple[np.ndarray, dict]] = []
    compiled = interpretations.best_path
    threads = interpretations.SEARCH_THREADS

    def capture(scores, prefix_sums=None, **terms):  # the reference computes its own prefix sums
        captured.append((scores, terms))
        return compiled(scores, prefix_sums=prefix_sums, **terms)

    interpretations.best_path = capture
    interpretations.SEARCH_THREADS = 1  # the searches in their order: the default one first
    try:
        analyse(stream, library)
    finally:
        interpretations.best_path = compiled
        interpretations.SEARCH_THREADS = threads
    scores, terms = captured[0]  # the default search; the others are the alternative readings
    ours = [timed(compiled, scores, **terms) for _ in range(3)]
    theirs = [timed(reference_search.best_path, scores, **terms) for _ in range(3)]
    fast, slow = min(t for _, t in ours), min(t for _, t in theirs)
    same = np.array_equal(ours[0][0].states, theirs[0][0].states)
    gap = abs(ours[0][0].objective - theirs[0][0].objective)
    print(f"  compiled search:  {fast * 1000:7.1f} ms  ({len(scores):,} frames x {scores.shape[1]} states, "
          f"{len(captured) + 1} searches per analysis)")  # fmt: skip
    print(f"  reference search: {slow * 1000:7.1f} ms")
    print(f"  same states: {same}, objective difference {gap:.1e}; "
          f"speed-up {slow / fast:.0f}x (target >= 20x)")  # fmt: skip
    code = (
        "import numpy as np; from brec_inspect.segmentation.search import best_path;"
        "best_path(np.ones((9, 2)), 1.0)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
        for what in ("compile (empty cache)", "load from the cache"):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, check=True)
            print(f"  first call in a fresh process, {what}: {time.perf_counter() - start:.2f} s "
                  "(interpreter, imports and the call)")  # fmt: skip
    return same and gap <= 1e-9


def compare_outputs(before: Path, now: Path) -> str:
    """Whether two segment JSON files are the same bytes, else how far apart they are."""
    if before.read_bytes() == now.read_bytes():
        return "identical bytes"
    a, b = json.loads(before.read_text()), json.loads(now.read_text())
    spans = [[(s["skill"], s["start_s"], s["end_s"]) for s in i["segments"]] for i in a["interpretations"]]
    spans_now = [
        [(s["skill"], s["start_s"], s["end_s"]) for s in i["segments"]] for i in b["interpretations"]
    ]
    gap = max(
        float(np.max(np.abs(np.asarray(levels, dtype=float) - np.asarray(b["activity"][m][k], dtype=float))))
        for m, by_skill in a["activity"].items() for k, levels in by_skill.items()
    )  # fmt: skip
    same = sum(x == y for x, y in zip(spans, spans_now, strict=False))
    return (f"bytes differ: activity within {gap:.1e}, default segments "
            f"{'the same' if spans[0] == spans_now[0] else 'DIFFERENT'}, {same} of {len(spans)} "
            "interpretations the same spans")  # fmt: skip


def segment_end_to_end(stream: EventStream, library: SkillLibrary, before: str | None) -> None:
    """Section 4: start-up and the 100k stream's stages, end to end, this checkout (and `before`)."""
    from brec_inspect.analysis import analyse
    from brec_inspect.fileio import atomic_write_chunks

    l_demo = load_log(SAMPLES / "l_demonstration.csv")
    _, l_s = timed(analyse, l_demo, library)
    _, big_s = timed(analyse, stream, library)
    print(f"  in-process analyse: L-demonstration {l_s:.2f} s, {N_STREAM:,}-sample stream {big_s:.2f} s")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        big_csv = folder / "stream100k.csv"
        write_csv(stream, big_csv)
        read, read_s = timed(load_log, big_csv)
        analysis, analyse_s = timed(analyse, read, library)

        def write_json() -> None:  # the formatting happens as the chunks are drawn, inside the timing
            pieces = itertools.chain(analysis.json_chunks(), ["\n"])
            atomic_write_chunks(folder / "inproc.json", (piece.encode() for piece in pieces))

        _, write_s = timed(write_json)
        print(f"  {N_STREAM:,}-sample CSV in one process: read {read_s:.2f} s, analyse {analyse_s:.2f} s, "
              f"write the JSON {write_s:.2f} s ({load_average()})")  # fmt: skip
        checkouts = {"now": ROOT}
        if before:
            checkouts = {"before": checkout_of(before, folder / "before"), "now": ROOT}
            py = [sys.executable, "-m", "brec_inspect"]
            fresh_process([*py, "segment", str(SAMPLES / "l_demonstration.csv")], checkouts["before"])
        runs = {
            "start-up: `brec-inspect --version`": ["--version"],
            "`segment l_demonstration.csv -o out.json`": ["segment", str(SAMPLES / "l_demonstration.csv")],
            f"`segment {big_csv.name} -o out.json`": ["segment", str(big_csv)],
        }
        for what, args_ in runs.items():
            walls: dict[str, list[tuple[float, float]]] = {name: [] for name in checkouts}
            for _ in range(2):  # taking turns, best of two: the machine is shared
                for name, cwd in checkouts.items():
                    out = folder / f"{name}-{len(args_)}-{args_[-1].split('/')[-1]}.json"
                    command = [sys.executable, "-m", "brec_inspect", *args_]
                    cost = fresh_process(command + (["-o", str(out)] if len(args_) > 1 else []), cwd)
                    walls[name].append((cost.wall_s, cost.cpu_s))
            best = {name: min(w) for name, w in walls.items()}  # the run with the least wall-clock time
            figures = ", ".join(f"{name} {w:.2f} s (CPU {cpu:.2f} s)" for name, (w, cpu) in best.items())
            ratio = ""
            if before:
                ratio = (f" (before/now {best['before'][0] / best['now'][0]:.2f}x wall, "
                         f"{best['before'][1] / best['now'][1]:.2f}x CPU)")  # fmt: skip
            print(f"  {what} end to end: {figures}{ratio} ({load_average()})")
            if before and len(args_) > 1:
                name = args_[-1].split("/")[-1]
                outputs = (folder / f"before-2-{name}.json", folder / f"now-2-{name}.json")
                print(f"    output: {compare_outputs(*outputs)}")
    print("  (target <= 5 s for the 100k stream end to end)")


def load_average() -> str:
    """The machine's load (1, 5, 15 min) and cores, printed beside the figures: on a shared machine every
    wall-clock time is inflated by the other processes."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


def main() -> int:
    parser = argparse.ArgumentParser(description="brec-inspect speed benchmark")
    parser.add_argument("--reference-samples", type=int, default=REFERENCE_SAMPLES)
    parser.add_argument("--segment-only", action="store_true", help="only section 4 (segment end to end)")
    parser.add_argument("--before", metavar="REV", help="also run section 4 on this git revision")
    args = parser.parse_args()
    sample_skill_paths()  # a clear error if the sample logs are missing
    print(f"({load_average()})")
    if args.segment_only:
        library = SkillLibrary.load(default_library_path())
        print(f"== segment end to end, {N_STREAM:,}-sample stream")
        segment_end_to_end(long_stream(N_STREAM), library, args.before)
        return 0

    print("== training the whole five-skill library on sample_logs/skills/*.csv")
    trained, train_s = timed(build)
    print(f"  training: {train_s:.1f} s (target <= 30 s)")
    trees = trained.recognizers["s"].libraries_
    patterns = {skill: lib.n_patterns for skill, lib in zip(trained.skills, trees, strict=True)}
    print(f"  S-Comparison patterns per skill: {patterns}")
    library = SkillLibrary.load(default_library_path()) if default_library_path().exists() else trained

    print(f"== S-Comparison recognition, {N_STREAM:,} samples x {len(library.skills)} skills")
    stream = long_stream(N_STREAM)
    scaled, _ = library.scale(stream)
    model = library.recognizers["s"]
    fast, fast_s = timed(model.activity, scaled)
    n_ref = min(args.reference_samples, N_STREAM)
    events = np.asarray(scaled.events, dtype=np.float64)
    slow, slow_s = timed(reference_s_activity, model, events[:n_ref])
    diff = float(np.max(np.abs(fast[:n_ref] - slow)))
    ratio = (slow_s / n_ref) / (fast_s / N_STREAM)
    print(f"  vectorized: {fast_s:.2f} s for {N_STREAM:,} samples ({fast_s / N_STREAM * 1e6:.1f} us/sample)")
    print(f"  reference:  {slow_s:.2f} s for the first {n_ref} samples ({slow_s / n_ref * 1e6:.0f} us/sample)"
          )  # fmt: skip
    print(f"  same values: max abs difference {diff:.2e} (must be < 1e-6)")
    print(f"  speed-up per sample: {ratio:.0f}x (target >= 50x; reference extrapolated from {n_ref} samples)")

    print(f"== the segmentation search, {N_STREAM:,}-sample stream")
    search_ok = search_side_by_side(stream, library)

    print("== segment (analyse: resample, three recognizers, combination, segments, interpretations)")
    segment_end_to_end(stream, library, args.before)
    return 0 if diff < 1e-6 and search_ok else 1


if __name__ == "__main__":
    sys.exit(main())
