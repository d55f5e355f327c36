"""The paired comparison the many-draws benchmark judges settings by (bench/draws.py)."""

import argparse
import dataclasses
import math

import numpy as np
import pytest

from bench.draws import (
    DRAW_STEP,
    EARLIER_SIGHT_FLOOR,
    FIRST_DRAW,
    DrawFigures,
    demonstration_views,
    paired_difference,
    parse_variant,
    summary,
    with_sight_floor,
)
from brec_inspect.importers import load_log
from brec_inspect.models.library import SkillLibrary, default_library_path
from brec_inspect.stream import resample
from lab.default_library import sample_skill_paths


def test_a_variant_joins_units_and_scaler_options():
    v = parse_variant("ros+anchor")
    assert (v.ros_units, v.rest_anchor, v.quantile) == (True, True, False)
    assert not parse_variant("counts").ros_units
    assert parse_variant("counts+net").net and not parse_variant("ros").net
    assert parse_variant("ros+forest5").forest5 and not parse_variant("ros").forest5
    assert parse_variant("counts+reseeded").reseeded and not parse_variant("counts+forest5").reseeded
    assert parse_variant("counts+operator").operator and parse_variant("ros+falloff").falloff
    assert parse_variant("counts+floor05").floor05 and not parse_variant("counts").floor05
    assert parse_variant("ros+rangenoise").range_noise and not parse_variant("ros").range_noise
    assert parse_variant("counts").task_parts is None and parse_variant("ros+demo-domain").task_parts == ()
    assert parse_variant("counts+own-curve+own-operator").task_parts == ("curve", "operator")
    bad_variants = (
        "counts+ros", "metres", "ros+", "counts+net+forest5", "counts+own-wheels", "counts+rangenoise",
    )  # fmt: skip
    for bad in bad_variants:
        with pytest.raises(argparse.ArgumentTypeError):
            parse_variant(bad)


def test_the_paired_difference_is_the_mean_of_the_draws_differences_with_its_standard_error():
    diff = paired_difference([0.7, 0.5, 0.9], [0.6, 0.6, 0.6])
    assert diff.mean == pytest.approx(0.1)
    # differences 0.1, -0.1, 0.3: sd 0.2, standard error 0.2 / sqrt(3)
    assert diff.standard_error == pytest.approx(0.2 / math.sqrt(3))
    assert (diff.better, diff.worse) == (2, 1)
    assert math.isnan(paired_difference([0.5], [0.4]).standard_error)
    with pytest.raises(ValueError):
        paired_difference([], [])


def test_the_default_draws_share_no_simulated_task():
    draws = [FIRST_DRAW + k * DRAW_STEP for k in range(20)]
    simulated = [{d + i for i in (1, 2, 3)} for d in draws]  # the L- and slalom tasks of each draw
    assert all(not (a & b) for i, a in enumerate(simulated) for b in simulated[i + 1 :])
    assert not set(draws) & {1001, 2002, 3003, 9001, 4242}


def test_the_summary_reports_each_variant_against_the_first():
    variants = [parse_variant("counts"), parse_variant("ros")]
    rows = [
        DrawFigures(d, v.text, acc, 0.4, 0.6, 1.0)
        for d, v, acc in [
            (1, variants[0], 0.8),
            (1, variants[1], 0.6),
            (2, variants[0], 0.7),
            (2, variants[1], 0.7),
        ]
    ]
    text = summary(rows, variants)
    assert "ros − counts" in text
    assert "frame accuracy: -0.100 ± 0.100 (0 up, 1 down)" in text


def test_a_refit_reads_the_demonstrations_as_training_did_and_leaves_the_library_aligning_logs():
    # Context-Comparison refitted in a trained library (the `net` and `forest5` variants) must learn from
    # the demonstrations as training read them, as scaled: not moved onto the library's rest levels, as
    # a log is. A demonstration under another robot's ambient light tells the two apart.
    library = SkillLibrary.load(default_library_path())
    stream = load_log(sample_skill_paths()["FLW"])
    ambient = np.array([0.0, 200.0, 200.0, 100.0, 200.0, 0.0, 120.0, 160.0])
    brighter = dataclasses.replace(stream, x=stream.x + ambient)
    _, scaled = demonstration_views(library, {"FLW": [brighter]})
    as_trained, _ = library.scaler.transform(library.align(resample(brighter, library.params.rate_hz)))
    np.testing.assert_array_equal(scaled["FLW"][0].x, as_trained.x)
    assert library.aligns_logs  # restored
    assert not np.allclose(library.prepared(brighter).x, as_trained.x, atol=0.02)  # a log is moved


def test_the_sight_alignment_is_learned_again_as_training_learned_it():
    """`floor05` learns the library's sight alignment again from its demonstrations: at the library's own
    floor that gives back the very quantiles training stored, so at 0.05 it is the earlier default."""
    library = SkillLibrary.load(default_library_path())
    demos = {skill: [load_log(path)] for skill, path in sample_skill_paths().items()}
    shipped = library.sight_alignment
    with_sight_floor(library, demos, shipped.floor)
    assert library.sight_alignment == shipped
    with_sight_floor(library, demos, EARLIER_SIGHT_FLOOR)
    assert library.sight_alignment.floor == 0.05 != shipped.floor
    assert library.sight_alignment.quantiles != shipped.quantiles


def test_tasks_are_simulated_in_the_domain_asked_for():
    """`demo-domain` and `own-PART` hand build_tasks the domain of every simulated task."""
    from bench.accuracy import build_tasks, composite_tasks, random_domain
    from lab.simulator.domain import Domain

    asked: list[int] = []

    def nominal_for(seed: int) -> Domain:
        asked.append(seed)
        return Domain.nominal()

    tasks = build_tasks(77, 1, paper_seeds=[5], randomized=True, domain_of=nominal_for)
    assert asked == [5, 5, composite_tasks(77, 1)[0][1]]  # L-demonstration, slalom, the composite task
    again = build_tasks(77, 1, paper_seeds=[5], randomized=True, domain_of=lambda seed: random_domain(seed))
    plain = build_tasks(77, 1, paper_seeds=[5], randomized=True)
    assert all(np.array_equal(a.stream.x, b.stream.x) for a, b in zip(again, plain, strict=True))
    assert not np.array_equal(tasks[-1].stream.x, plain[-1].stream.x[: len(tasks[-1].stream.x)])
