"""Context-Comparison as a seed ensemble, measured on random-domain tuning draws of our simulator.

    .venv/bin/python -m bench.context_members --jobs 3 --members-alone
                                                  every variant, draws 1001 2002 3003, seeds 0 1
    .venv/bin/python -m bench.context_members --variants 1x30 3x10 --draws 1001 --seeds 0
    .venv/bin/python -m bench.context_members --variants 1x30 --seeds 0 1 2 3 4 --coupling 0.05
                                                  one net with the coupling features
    .venv/bin/python -m bench.context_members --training   each variant's training time
    .venv/bin/python -m bench.context_members --scoring    scoring cost on a 100,000-sample stream

Per draw: the library trained as `bench.accuracy --randomized DRAW` trains it (`randomized_library`), its
tasks (`build_tasks`: the draw's three L- and Slalom-demonstrations and `--tasks` composites, each in a
never-seen random domain) scored once with it; then for every variant MEMBERSxEPOCHS and training seed only
Context-Comparison is refitted on the library's scaled demonstrations (with its training activity for the
calibrated combination), the other three recognizers and everything else of the library kept. A variant
with M members and seed s is `ContextComparison(classifier="net", members=M, epochs=E, seed=s)`: its members
start from `context_net.member_seed(s, j)` (the first from s itself, so "1x30" with seed 0 is the net
`bench.draws.with_net` puts in the library in place of its forest, checked).

Printed per fit and per variant (mean and sd over the fits, i.e. draws × seeds; for the arg-max also
the sd over the seeds within a draw, what the seed alone moves): Context-Comparison's frame-wise arg-max
accuracy, the default segmentation's frame accuracy and boundary F1 with the default combination (equal
weights), pooled over the draw's composite and L-tasks as `bench.accuracy` pools them, and the fit's time
against the one-net fit's of the same draw and seed (a rough figure: with `--jobs` the draws compete for
the cores, and the load changes between fits; `--training` times them one after another alone).
`--members-alone`: also every ensemble's members scored
alone ("MxE alone"), one-net fits of as many seeds as there are members, at no extra training.

`--training`: each variant's training on the default library's sample demonstrations, taking turns in
one process, best of `--repeats`, against one net's. `--scoring`: ContextComparison.activity on a
100,000-sample stream (`bench.speed.long_stream`, scaled for the default library) for the default
library's recognizer and for ensembles of 3 and 5 members trained on the sample skill demonstrations,
taking turns, best of `--repeats`; the ratio to one net.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from bench.accuracy import (
    Scored,
    argmax_frames,
    build_tasks,
    default_reading,
    figures,
    pooled,
    randomized_demos,
    score_tasks,
    trained_on,
)
from bench.label_errors import LabelSplit, task_split
from brec_inspect.models.context import ContextComparison
from brec_inspect.stream import DEFAULT_MAX_GAP_S, EventStream, resample

DRAWS = (1001, 2002, 3003)
SEEDS = (0, 1)
VARIANTS = ("1x30", "3x30", "5x30", "3x10", "3x15", "5x6")
"""MEMBERSxEPOCHS: one net as today; ensembles of 3 and 5; and ensembles of about today's training cost
(3x10, 5x6) or of the most the default library's 30-s training budget leaves room for (3x15)."""


@dataclass(frozen=True)
class Fit:
    draw: int
    seed: int
    variant: str
    argmax: float  # Context-Comparison's frame-wise arg-max accuracy, pooled over the tasks
    accuracy: float  # the default segmentation's pooled frame accuracy
    f1: float  # its pooled boundary F1
    fit_s: float


def parse_variant(text: str) -> tuple[int, int]:
    """MEMBERSxEPOCHS, e.g. 3x10 -> (3 members, 10 epochs each)."""
    members, _, epochs = text.partition("x")
    try:
        return int(members), int(epochs)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a variant is MEMBERSxEPOCHS, e.g. 3x10; got {text!r}") from None


def context_training_activity(library, on_clock: Mapping[str, Sequence[EventStream]]) -> np.ndarray:
    """Context-Comparison's mean activity over each skill's demonstrations, as the library records it
    for the calibrated combination (`SkillLibrary.train`: the demonstrations as scaled, not moved onto
    the library's rest levels), for its current recognizer."""
    as_trained = library.reading_logs_as_scaled()
    return np.vstack(
        [np.vstack([as_trained.score(s, ["context"])["context"] for s in on_clock[skill]]).mean(axis=0)
         for skill in library.skills]
    )  # fmt: skip


@dataclass(frozen=True)
class Headline:
    """What `bench.draws` reports of one draw's scored tasks (`headline_figures`)."""

    context_argmax: float
    accuracy: float
    f1: float
    labels: LabelSplit  # the frames read wrong, split into label and boundary errors (bench.label_errors)


def headline_figures(scored: Sequence[Scored]) -> Headline:
    """Context-Comparison's arg-max, the default segmentation's frame accuracy and F1, and its frames'
    label split, pooled over the L- and composite tasks (as `bench.accuracy.report` pools them)."""
    rows, right, counted, labels = [], 0, 0, LabelSplit()
    for s in scored:
        if s.task.kind == "slalom":
            continue
        activity, ranked = default_reading(s)
        truth = s.task.readings[0][1]
        row = figures(ranked[0].segments, truth, s.time_s)
        rows.append(row)
        labels += task_split(ranked[0].segments, truth, s.time_s)
        r, n = argmax_frames(activity["context"], s, row.frames_counted)
        right, counted = right + r, counted + n
    accuracy, f1 = pooled(rows)
    return Headline(right / max(counted, 1), accuracy, f1, labels)


def headline(scored: Sequence[Scored]) -> tuple[float, float, float]:
    """Context-Comparison's arg-max, the default segmentation's frame accuracy and F1 (`headline_figures`)."""
    h = headline_figures(scored)
    return h.context_argmax, h.accuracy, h.f1


def refitted_tasks(
    library, scored: Sequence[Scored], task_streams: Sequence[EventStream], on_clock
) -> list[Scored]:
    """The scored tasks with the library's current Context-Comparison: its activity on every task and
    its training activity for the calibrated combination; the other recognizers' as scored."""
    training = {**library.training_activity, "context": context_training_activity(library, on_clock)}
    return [
        dataclasses.replace(
            s, activity={**s.activity, "context": library.score(stream, ["context"])["context"]},
            training=training,
        )
        for s, stream in zip(scored, task_streams, strict=True)
    ]  # fmt: skip


def alone_fits(library, model: ContextComparison, scored, task_streams, on_clock, draw: int, variant: str):
    """Each member of the ensemble `model` scored alone, as one net (variant "MxE alone"): one-net fits
    of as many seeds as the ensembles have members."""
    out = []
    for j in range(model.members):
        library.recognizers["context"] = model.member(j)
        argmax, accuracy, f1 = headline(refitted_tasks(library, scored, task_streams, on_clock))
        out.append(Fit(draw, model.seed, f"{variant} alone", argmax, accuracy, f1, float("nan")))
    library.recognizers["context"] = model
    return out


def draw_fits(
    draw: int, tasks: int, seeds: Sequence[int], variants: Sequence[str], members_alone: bool = False,
    coupling: float | None = None,
) -> list[Fit]:  # fmt: skip
    """Every variant and seed refitted in one draw's library and scored on its tasks (`members_alone`:
    each ensemble's members also alone; `coupling`: with the coupling features at that level)."""
    from bench.draws import demonstration_views, with_net

    demos = randomized_demos(draw)
    library = trained_on(demos)
    rate = library.params.rate_hz
    with_net(library, demos)  # the nets' baseline: the library as it was before the forest
    on_clock, scaled = demonstration_views(library, demos)
    task_list = build_tasks(draw, tasks, paper_seeds=[draw + i for i in (1, 2, 3)], randomized=True)
    scored = score_tasks(task_list, library)
    task_streams = [resample(t.stream, rate, DEFAULT_MAX_GAP_S) for t in task_list]
    shipped = library.recognizers["context"]
    fits = []
    for seed in seeds:
        one_net_s = None
        for variant in variants:
            members, epochs = parse_variant(variant)
            started = time.perf_counter()
            model = ContextComparison(
                classifier="net", seed=seed, rate_hz=rate, members=members, epochs=epochs,
                coupling_level=coupling,
            ).fit(scaled)  # fmt: skip
            fit_s = time.perf_counter() - started
            library.recognizers["context"] = model
            refitted = refitted_tasks(library, scored, task_streams, on_clock)
            if (members, epochs, seed, coupling) == (1, 30, 0, None):  # the library's own, refitted
                same = (np.array_equal(a.activity["context"], b.activity["context"])
                        for a, b in zip(refitted, scored, strict=True))  # fmt: skip
                assert all(same), "the one net refitted with seed 0 differs from the library's net"
            argmax, accuracy, f1 = headline(refitted)
            fits.append(Fit(draw, seed, variant, argmax, accuracy, f1, fit_s))
            if members > 1 and members_alone:
                fits += alone_fits(library, model, scored, task_streams, on_clock, draw, variant)
            one_net_s = fit_s if members == 1 and epochs == 30 else one_net_s
            ratio = f"{fit_s / one_net_s:.2f}x one net" if one_net_s else ""
            print(f"draw {draw} seed {seed} {variant:>5}: arg-max {argmax:.3f}, "
                  f"frame accuracy {accuracy:.3f}, F1 {f1:.3f}, fit {fit_s:.1f} s {ratio}",
                  flush=True)  # fmt: skip
    library.recognizers["context"] = shipped
    return fits


def seed_spread(rows: Sequence[Fit]) -> float:
    """What the training seed alone moves Context-Comparison's arg-max: the sd over the seeds within each
    draw, as a root mean square over the draws (the sd over all fits also holds the draws' differences)."""
    draws = sorted({f.draw for f in rows})
    per_draw = [np.var([f.argmax for f in rows if f.draw == d], ddof=1) for d in draws
                if sum(f.draw == d for f in rows) > 1]  # fmt: skip
    return float(np.sqrt(np.mean(per_draw))) if per_draw else 0.0


def summary(fits: Sequence[Fit], variants: Sequence[str]) -> None:
    """Per variant: mean and sd over the fits, the sd over seeds within a draw, and the fit time against
    the one net's (same draw, seed)."""
    one = {(f.draw, f.seed): f.fit_s for f in fits if f.variant == "1x30"}
    header = ("variant", "fits", "arg-max", "sd", "seed sd", "frame acc", "sd", "F1", "sd", "fit vs 1x30")
    print("\n" + "  ".join(f"{h:>11}" if i == 0 else f"{h:>9}" for i, h in enumerate(header)))
    for variant in [v for base in variants for v in (base, f"{base} alone")]:
        rows = [f for f in fits if f.variant == variant]
        if not rows:
            continue
        columns = [np.array([getattr(f, k) for f in rows]) for k in ("argmax", "accuracy", "f1")]
        mean_sd = [(c.mean(), c.std(ddof=1) if len(c) > 1 else 0.0) for c in columns]
        timed = [f for f in rows if (f.draw, f.seed) in one and np.isfinite(f.fit_s)]
        ratios = [f.fit_s / one[(f.draw, f.seed)] for f in timed]
        cost = f"{np.mean(ratios):.2f}x" if ratios else "-"
        (a, a_sd), (acc, acc_sd), (f1, f1_sd) = mean_sd
        seed_sd = seed_spread(rows)
        cells = (variant, len(rows), *(f"{v:.3f}" for v in (a, a_sd, seed_sd, acc, acc_sd, f1, f1_sd)), cost)
        print("  ".join(f"{c:>11}" if i == 0 else f"{c:>9}" for i, c in enumerate(cells)))
    print("\nper draw (mean over seeds): arg-max / frame accuracy / F1")
    for variant in [v for base in variants for v in (base, f"{base} alone")]:
        cells = []
        for draw in sorted({f.draw for f in fits}):
            rows = [f for f in fits if f.variant == variant and f.draw == draw]
            if rows:
                means = [np.mean([getattr(f, k) for f in rows]) for k in ("argmax", "accuracy", "f1")]
                cells.append(f"{draw}: " + " / ".join(f"{m:.3f}" for m in means))
        if cells:
            print(f"{variant:>11}  " + "   ".join(cells))


def scoring_cost(repeats: int, member_counts: Sequence[int] = (3, 5)) -> None:
    """ContextComparison.activity on 100,000 samples: the default library's recognizer (its forest)
    against net ensembles with the same features (trained on the sample skill demonstrations)."""
    from bench.speed import N_STREAM, long_stream

    library, demos = default_demos()
    stream = library.scale(resample(long_stream(N_STREAM), library.params.rate_hz))[0]
    one = library.recognizers["context"]
    models = {"the default library's": one}
    for m in member_counts:
        models[f"{m} members"] = ContextComparison(
            classifier="net", rate_hz=one.rate_hz_, members=m, epochs=3
        ).fit(demos)
    best = {name: np.inf for name in models}
    for _ in range(repeats):
        for name, model in models.items():  # taking turns, so a busy spell hits every one alike
            started = time.perf_counter()
            model.activity(stream)
            best[name] = min(best[name], time.perf_counter() - started)
    base = best["the default library's"]
    print(f"ContextComparison.activity on {stream.n_samples} samples, best of {repeats}:")
    for name, seconds in best.items():
        print(f"  {name:>24}: {seconds:.3f} s  ({seconds / base:.2f}x, +{seconds - base:.3f} s)")


def default_demos():
    """The default library and its sample skill demonstrations, scaled as it trains on them."""
    from brec_inspect.importers import load_log
    from brec_inspect.models.library import SkillLibrary, default_library_path
    from lab.default_library import sample_skill_paths

    library = SkillLibrary.load(default_library_path())
    demos = {skill: [library.prepared(load_log(path))] for skill, path in sample_skill_paths().items()}
    return library, demos


def training_cost(variants: Sequence[str], repeats: int) -> None:
    """Context-Comparison's training on the default library's demonstrations, per variant, taking turns
    in one process after a warm-up fit (torch's import), best of `repeats`; the ratio to one net of 30
    epochs (the default library's other recognizers take the rest of `python -m lab.default_library`'s
    time, unchanged)."""
    library, demos = default_demos()
    rate = library.params.rate_hz
    ContextComparison(classifier="net", rate_hz=rate, epochs=1, copies=1).fit(demos)
    names = list(dict.fromkeys(["1x30", *variants]))
    best = {name: np.inf for name in names}
    for _ in range(repeats):
        for variant in names:
            members, epochs = parse_variant(variant)
            started = time.perf_counter()
            ContextComparison(classifier="net", rate_hz=rate, members=members, epochs=epochs).fit(demos)
            best[variant] = min(best[variant], time.perf_counter() - started)
    print(f"Context-Comparison's training on the sample skill demonstrations, best of {repeats}:")
    for variant, seconds in best.items():
        print(f"  {variant:>5}: {seconds:.1f} s  ({seconds / best['1x30']:.2f}x one net)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, nargs="+", default=list(DRAWS), help="tuning draws")
    parser.add_argument("--tasks", type=int, default=6, help="composite tasks per draw (default 6)")
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS), help="training seeds")
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), help="MEMBERSxEPOCHS each")
    parser.add_argument("--jobs", type=int, default=1, help="draws measured at once (processes)")
    parser.add_argument("--members-alone", action="store_true", help="also each ensemble member alone")
    parser.add_argument("--scoring", action="store_true", help="only the scoring cost on 100,000 samples")
    parser.add_argument("--repeats", type=int, default=5, help="with --scoring or --training: timings each")
    parser.add_argument("--training", action="store_true", help="only each variant's training time")
    parser.add_argument(
        "--coupling", type=float, default=None, metavar="LEVEL",
        help="every variant with the coupling features at LEVEL (window_features)",
    )  # fmt: skip
    args = parser.parse_args(argv)
    for v in args.variants:
        parse_variant(v)
    if args.scoring:
        scoring_cost(args.repeats)
        return 0
    if args.training:
        training_cost(args.variants, args.repeats)
        return 0
    work = [(d, args.tasks, args.seeds, args.variants, args.members_alone, args.coupling) for d in args.draws]
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            results = list(pool.map(draw_fits, *zip(*work, strict=True)))
    else:
        results = [draw_fits(*w) for w in work]
    summary([f for fits in results for f in fits], args.variants)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
