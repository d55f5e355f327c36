"""Library settings side by side on many never-seen random-domain draws of our simulator, paired.

    .venv/bin/python -m bench.draws --jobs 2
                        counts against ROS units (the formats' gap) on 8 draws of 6 tasks
    .venv/bin/python -m bench.draws --variants counts counts+anchor ros ros+anchor --draws 8 --jobs 2
    .venv/bin/python -m bench.draws --seeds 1001 2002 3003 --variants counts counts+quantile

One draw of six tasks decides nothing: one setting more or less moves a draw's pooled boundary F1 by
0.1-0.15 and its frame accuracy by up to 0.25, whole skills flipping (docs/experiments.md). So a setting
is measured here on many draws at once, every variant on the same draws, and judged on the paired
differences: their mean, its standard error (sd / sqrt(draws)) and how many draws each way.

A draw is what `bench.accuracy --randomized DRAW --tasks N` measures: a library trained on the five skills
demonstrated in the random domain of DRAW, the draw's three L- and slalom-demonstrations and N composite
tasks, each in a never-seen random domain of its own. Figures per draw: the default segmentation's frame
accuracy and boundary F1 pooled over the L- and composite tasks, Context-Comparison's frame-wise arg-max
(bench.context_members.headline_figures), the share of the slalom tasks with both readings in the top
three, and how the frames read wrong split into label and boundary errors (bench.label_errors): the frame
accuracy with every found segment given the skill most of its frames truly are ("best labels"), and the
share of the wrong frames in segments labelled otherwise ("wrong in mislabelled"). A variant is a
`+`-joined set of:

- `counts` or `ros`: the logs and demonstrations as the simulator writes them (IR counts, wheel speeds)
  or as a ROS driver publishes them (ranges in metres, a twist; lab.simulator.ros_units). Two variants
  that differ only here measure the formats' gap on our own family of robots.
- `rangenoise` (with `ros`): every range in metres, of the demonstrations and of each task, with a
  ranger's own noise on top of what the driver's inversion makes of the counts' (a share of the distance
  drawn per stream, lab.simulator.ros_units.with_range_noise).
- `anchor`: sensors anchored at rest (`SkillLibrary.train(rest_anchoring=True)`).
- `quantile`: the quantile scaler (`SkillLibrary.train(quantile_scaling=True)`).
- `unaligned`: every log read as scaled, its sensors' rest levels not moved onto the library's
  (`SkillLibrary.rest_alignment` None; brec_inspect.rest_alignment), as before that step.
- `unsighted`: every log's in-sight levels read as they are, not mapped onto the library's
  (`SkillLibrary.sight_alignment` None; brec_inspect.sight_alignment), as before that step.
- `unpaced`: every log's actions read as they are, not at the library's pace (`SkillLibrary.pace_alignment`
  None; brec_inspect.pace_alignment), as before that step.
- `floor05`: the sight alignment learned with its earlier floor, 0.05 (`EARLIER_SIGHT_FLOOR`), from the
  demonstrations as training reads them: the defaults before the floor was lowered to 0.02.
- `net`: Context-Comparison's classifier the torch net it had before the forest
  (`ContextComparison(classifier="net")`) in place of the forest, refitted in the trained library on the
  same scaled demonstrations with the same features, augmentation and seed (with its training activity
  for the calibrated combination).
- `forest5`: Context-Comparison's forest grown on five augmentation draws of the demonstrations, 10 of
  its 50 trees on each (`ContextComparison(members=5)`), refitted the same way.
- `reseeded`: Context-Comparison (with `net`, the net; with `forest5`, that forest) refitted the same way
  with the library's seed + 1 (its augmentation, splice and tree draws), its settings unchanged: what the
  seed alone moves, the spread a setting's difference must stand out of.
- `operator`: Context-Comparison refitted the same way with another operator's pace in its augmentation
  (`Augmentation(operator_gain=OPERATOR_GAIN)`: the actions scaled about standstill, the stream read
  as much faster or slower).
- `falloff`: refitted with another sensor falloff in its augmentation (`Augmentation(**FALLOFF)`, see
  brec_inspect.models.augment.falloff).
- `demo-domain`: every task simulated in the demonstrations' own random domain (robot, operator,
  arenas; still a new demonstrator per task), not its own: what is left when the domain does not shift.
- `own-PART` (`own-sensors`, `own-operator`, `own-geometry`, or a part of the sensors: `own-curve`,
  `own-gain`, `own-ambient`, `own-noise`): the demonstrations' domain with that part of the task's own
  (lab.simulator.domain.Domain.with_parts_of; several may be joined). Against `demo-domain`, what that
  part's shift costs.

The first variant is the baseline every other is compared with. The default draws are spaced (DRAW_STEP)
so that no two share the L- and slalom tasks `--randomized` simulates from DRAW + 1 to DRAW + 3, and
differ from the tuning draws (1001, 2002, 3003) and the README's reporting draws (9001, 4242).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from bench.alignments import without_alignments
from brec_inspect.models.augment import Augmentation
from brec_inspect.models.context import ContextComparison
from brec_inspect.stream import EventStream, resample
from brec_inspect.training import learned_sight_alignment
from lab.simulator.domain import PARTS

FIRST_DRAW = 11_001
DRAW_STEP = 1_009
"""Draw k is FIRST_DRAW + k · DRAW_STEP: far enough apart that no two draws share a simulated task."""

OPTIONS = (
    "counts", "ros", "anchor", "quantile", "net", "unaligned", "forest5", "reseeded", "operator", "falloff",
    "unsighted", "unpaced", "floor05", "demo-domain", "rangenoise", *(f"own-{part}" for part in PARTS),
)  # fmt: skip
FALLOFF = {"falloff_scale": (0.33, 3.0), "falloff_power": (0.5, 2.0)}
"""The `falloff` variant's ranges of another sensor response (Augmentation.falloff_scale, falloff_power)."""
OPERATOR_GAIN = (0.625, 1.6)
"""The `operator` variant's range of another operator's pace (Augmentation.operator_gain)."""

EARLIER_SIGHT_FLOOR = 0.05
"""The sight alignment's floor before it was lowered to 0.02 (`floor05`; docs/experiments.md, "A lower
floor for the in-sight levels")."""


@dataclass(frozen=True)
class Variant:
    """One library setting: the units of every log, and the scaler options."""

    text: str
    ros_units: bool
    rest_anchor: bool
    quantile: bool
    net: bool = False
    unaligned: bool = False
    forest5: bool = False
    reseeded: bool = False
    operator: bool = False
    falloff: bool = False
    unsighted: bool = False
    unpaced: bool = False
    floor05: bool = False
    range_noise: bool = False
    task_parts: tuple[str, ...] | None = None
    """None: every task in its own random domain; else in the demonstrations' domain with these parts of
    its own (`demo-domain`, `own-...`; lab.simulator.domain.Domain.with_parts_of)."""


def parse_variant(text: str) -> Variant:
    """`counts`, `ros+anchor`, ...: see the module docstring."""
    words = text.split("+")
    unknown = [w for w in words if w not in OPTIONS]
    if (
        unknown or ("counts" in words and "ros" in words) or ("net" in words and "forest5" in words)
        or ("rangenoise" in words and "ros" not in words)
    ):  # fmt: skip
        raise argparse.ArgumentTypeError(
            f"a variant joins {', '.join(OPTIONS)} with '+' (counts or ros, not both; net or forest5, not "
            f"both; rangenoise only with ros); got {text!r}"
        )
    own = tuple(w.removeprefix("own-") for w in words if w.startswith("own-"))
    shifted = own or "demo-domain" in words
    return Variant(
        text, "ros" in words, "anchor" in words, "quantile" in words, "net" in words, "unaligned" in words,
        "forest5" in words, "reseeded" in words, "operator" in words, "falloff" in words,
        "unsighted" in words, "unpaced" in words, "floor05" in words, "rangenoise" in words,
        own if shifted else None,
    )  # fmt: skip


@dataclass(frozen=True)
class DrawFigures:
    draw: int
    variant: str
    accuracy: float  # pooled frame accuracy of the default segmentation
    f1: float  # its pooled boundary F1
    context_argmax: float  # Context-Comparison's frame-wise arg-max accuracy
    seconds: float
    slaloms: float = math.nan  # share of the draw's slalom tasks with both readings among the top three
    best_labels: float = math.nan  # frame accuracy with every found segment given its commonest true skill
    mislabelled: float = math.nan  # share of the frames read wrong that lie in mislabelled segments


def demonstration_views(
    library, demos: Mapping[str, Sequence[EventStream]]
) -> tuple[dict[str, list[EventStream]], dict[str, list[EventStream]]]:
    """The library's demonstrations (raw units, as it was trained on them) on its clock, and scaled as
    its recognizers train on them (as scaled, not moved onto the library's rest levels, as
    brec_inspect.training reads them): what refitting Context-Comparison in it needs."""
    rate = library.params.rate_hz
    on_clock = {skill: [resample(s, rate) for s in streams] for skill, streams in demos.items()}
    as_trained = library.reading_logs_as_scaled()
    scaled = {skill: [as_trained.prepared(s) for s in streams] for skill, streams in demos.items()}
    return on_clock, scaled


def with_sight_floor(library, demos: Mapping[str, Sequence[EventStream]], floor: float) -> None:
    """The library's sight alignment learned again with this floor, from its demonstrations as training
    reads them (brec_inspect.training)."""
    _, scaled = demonstration_views(library, demos)
    library.sight_alignment = learned_sight_alignment(scaled, library.sensor_rest, floor)


def with_net(library, demos: Mapping[str, Sequence[EventStream]]) -> None:
    """Replace the library's Context-Comparison by one with the net for its classifier, fitted on its
    demonstrations, with its training activity for the combination (`with_context`)."""
    with_context(library, demos, classifier="net")


def with_context(library, demos: Mapping[str, Sequence[EventStream]], **settings) -> None:
    """Replace the library's Context-Comparison by one with these settings (its own defaults otherwise,
    the library's clock, and its seed unless `seed` is given), fitted on the library's demonstrations
    and its training activity recorded, both as training does them: on the demonstrations as scaled, not
    moved onto the library's rest levels (brec_inspect.training)."""
    from bench.context_members import context_training_activity

    on_clock, scaled = demonstration_views(library, demos)
    settings = {"seed": library.params.seed, **settings}
    model = ContextComparison(rate_hz=library.params.rate_hz, **settings)
    library.recognizers["context"] = model.fit(scaled)
    library.training_activity = {
        **library.training_activity, "context": context_training_activity(library, on_clock)
    }  # fmt: skip


def measure(draw: int, variant: Variant, tasks: int) -> DrawFigures:
    """One draw in one variant, end to end (library training, simulation, scoring)."""
    from bench.accuracy import build_tasks, random_domain, randomized_demos, score_tasks, trained_on
    from bench.context_members import headline_figures
    from lab.simulator.ros_units import in_ros_units, with_range_noise

    started = time.perf_counter()
    demos = randomized_demos(draw, variant.ros_units)
    if variant.range_noise:
        rng = np.random.default_rng([draw, 0])
        demos = {skill: [with_range_noise(s, rng) for s in streams] for skill, streams in demos.items()}
    library = trained_on(demos, variant.quantile, variant.rest_anchor)
    seed = library.params.seed + variant.reseeded
    if variant.net:
        with_context(library, demos, classifier="net", seed=seed)
    elif variant.forest5 or variant.reseeded or variant.operator or variant.falloff:
        paced = {"operator_gain": OPERATOR_GAIN} if variant.operator else {}
        curve = FALLOFF if variant.falloff else {}
        standstill = library.scaler.zero_levels()[len(library.sensor_names) :]
        with_context(library, demos, members=5 if variant.forest5 else 1, seed=seed,
                     augmentation=Augmentation(**paced, **curve), action_standstill=standstill)  # fmt: skip
    if variant.floor05:
        with_sight_floor(library, demos, EARLIER_SIGHT_FLOOR)
    off = {"rest": variant.unaligned, "sight": variant.unsighted, "pace": variant.unpaced}
    without_alignments(library, [name for name, is_off in off.items() if is_off])
    domain_of = None
    if variant.task_parts is not None:
        demo_domain = random_domain(draw)
        domain_of = lambda seed: demo_domain.with_parts_of(random_domain(seed), variant.task_parts)  # noqa: E731
    paper_seeds = [draw + i for i in (1, 2, 3)]
    task_list = build_tasks(draw, tasks, paper_seeds, randomized=True, domain_of=domain_of)
    if variant.ros_units:
        task_list = [dataclasses.replace(t, stream=in_ros_units(t.stream)) for t in task_list]
    if variant.range_noise:  # each task's ranger its own
        task_list = [
            dataclasses.replace(t, stream=with_range_noise(t.stream, np.random.default_rng([draw, 1 + i])))
            for i, t in enumerate(task_list)
        ]
    scored = score_tasks(task_list, library)
    h = headline_figures(scored)
    seconds = time.perf_counter() - started
    return DrawFigures(draw, variant.text, h.accuracy, h.f1, h.context_argmax, seconds, slalom_share(scored),
                       h.labels.best_accuracy, h.labels.mislabelled_share)  # fmt: skip


def slalom_share(scored) -> float:
    """The share of the slalom tasks whose two readings (one SLALOM, and FLW/FRW/...) are both among the
    top three interpretations of the default reading, as `bench.accuracy` counts them; nan without any."""
    from bench.accuracy import default_reading, reading_rank

    both = []
    for s in (s for s in scored if s.task.kind == "slalom"):
        ranked = default_reading(s)[1]
        both.append(all(reading_rank(ranked, segs, s.time_s) is not None for _, segs in s.task.readings))
    return float(np.mean(both)) if both else math.nan


@dataclass(frozen=True)
class PairedDifference:
    """A variant minus the baseline over the same draws."""

    mean: float
    standard_error: float  # sd of the differences / sqrt(n); nan with one draw
    better: int  # draws where the variant is higher
    worse: int

    def __str__(self) -> str:
        spread = "" if math.isnan(self.standard_error) else f" ± {self.standard_error:.3f}"
        return f"{self.mean:+.3f}{spread} ({self.better} up, {self.worse} down)"


def paired_difference(variant: Sequence[float], baseline: Sequence[float]) -> PairedDifference:
    """Mean, standard error and sign counts of variant − baseline, draw by draw."""
    d = np.asarray(variant, dtype=np.float64) - np.asarray(baseline, dtype=np.float64)
    if d.size == 0:
        raise ValueError("no draws to compare")
    se = float(d.std(ddof=1) / math.sqrt(d.size)) if d.size > 1 else math.nan
    return PairedDifference(float(d.mean()), se, int(np.sum(d > 0)), int(np.sum(d < 0)))


METRICS = (
    ("frame accuracy", "accuracy"), ("boundary F1", "f1"), ("context arg-max", "context_argmax"),
    ("slaloms, both readings", "slaloms"), ("best labels", "best_labels"),
    ("wrong in mislabelled", "mislabelled"),
)  # fmt: skip


def summary(rows: Sequence[DrawFigures], variants: Sequence[Variant]) -> str:
    """Per draw, per variant mean and sd, and every variant's paired difference from the first."""
    draws = sorted({r.draw for r in rows})
    by = {(r.draw, r.variant): r for r in rows}
    lines = ["per draw: " + " / ".join(name for name, _ in METRICS)]
    for draw in draws:
        cells = [f"{v.text}: " + " / ".join(f"{getattr(by[draw, v.text], k):.3f}" for _, k in METRICS)
                 for v in variants]  # fmt: skip
        lines.append(f"  {draw}: " + "   ".join(cells))
    lines.append(f"\nover {len(draws)} draws (mean ± sd)")
    for v in variants:
        cells = []
        for name, key in METRICS:
            values = np.array([getattr(by[d, v.text], key) for d in draws])
            sd = values.std(ddof=1) if len(values) > 1 else 0.0
            cells.append(f"{name} {values.mean():.3f} ± {sd:.3f}")
        lines.append(f"  {v.text:>16}: " + ", ".join(cells))
    base = variants[0].text
    for v in variants[1:]:
        lines.append(f"\n{v.text} − {base}, paired over the draws (mean ± standard error):")
        for name, key in METRICS:
            diff = paired_difference([getattr(by[d, v.text], key) for d in draws],
                                     [getattr(by[d, base], key) for d in draws])  # fmt: skip
            lines.append(f"  {name:>16}: {diff}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", type=parse_variant, nargs="+",
                        default=[parse_variant("counts"), parse_variant("ros")],
                        help="the first is the baseline (default: counts ros)")  # fmt: skip
    parser.add_argument("--draws", type=int, default=8, help="how many spaced draws (default 8)")
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help="these draws instead")
    parser.add_argument("--tasks", type=int, default=6, help="composite tasks per draw (default 6)")
    parser.add_argument("--jobs", type=int, default=1, help="draws measured at once (processes)")
    args = parser.parse_args(argv)
    if args.draws < 1 or args.tasks < 0:
        parser.error("--draws must be at least 1 and --tasks not negative")
    if len({v.text for v in args.variants}) != len(args.variants):
        parser.error("a variant is named twice")
    seeds = args.seeds or [FIRST_DRAW + k * DRAW_STEP for k in range(args.draws)]
    jobs = [(seed, v) for seed in seeds for v in args.variants]
    print(f"{len(seeds)} draws × {len(args.variants)} variants, {args.tasks} composite tasks each")
    rows: list[DrawFigures] = []
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(measure, seed, v, args.tasks) for seed, v in jobs]
        for done, future in enumerate(futures, 1):
            r = future.result()
            rows.append(r)
            print(f"[{done}/{len(jobs)}] draw {r.draw} {r.variant}: frame accuracy {r.accuracy:.3f}, "
                  f"F1 {r.f1:.3f}, context arg-max {r.context_argmax:.3f}, slaloms {r.slaloms:.2f}, "
                  f"best labels {r.best_labels:.3f}, wrong in mislabelled {r.mislabelled:.2f} "
                  f"({r.seconds:.0f} s)",
                  flush=True)  # fmt: skip
    print("\n" + summary(rows, args.variants))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
