"""Train from labels: what a user named in one demonstration is recognised in another log."""

from __future__ import annotations

import dataclasses
import os
import sys
from pathlib import Path

import numpy as np
import pexpect
import pytest
from conftest import REPO, SAMPLE_LOGS, assert_clean_error, run_cli

from brec_inspect.errors import LabelsError
from brec_inspect.labels import edits
from brec_inspect.labels.spans import LabelSet, Span
from brec_inspect.labels.store import open_labels, save_labels
from brec_inspect.labels.training import demos_from_labels
from brec_inspect.results import Segment

USER_NAMES = {"FLW": "left wall", "FRW": "right wall", "CORRIDOR": "corridor"}
"""The user calls the paper's skills by names of their own."""


def l_demonstration(folder: Path) -> tuple[Path, list[Segment]]:
    """The sample L-demonstration and its truth spans (regenerated with the simulator when the sample
    logs have not been generated; the simulator is seeded, so it is the same log)."""
    from lab.simulator import simulate_l_demonstration

    run = simulate_l_demonstration()
    sample = SAMPLE_LOGS / "l_demonstration.csv"
    log = folder / "l_demonstration.csv"
    if sample.is_file():
        log.write_bytes(sample.read_bytes())
    else:
        run.write_csv(log)
    return log, list(run.readings[0].segments)


def label_by_hand(log: Path, truth: list[Segment]) -> None:
    """What a user does in `brec-inspect label`: name each stretch of the demonstration."""
    named = [Span(s.start_s, s.end_s, name=USER_NAMES[s.skill]) for s in truth]
    save_labels(open_labels(log), edits.import_labels(LabelSet(), named, "by hand"))


def test_demos_are_the_labeled_spans_sliced_from_the_log(tmp_path):
    log, truth = l_demonstration(tmp_path)
    label_by_hand(log, truth)
    demos = demos_from_labels([log])
    assert list(demos) == ["left wall", "right wall", "corridor"]
    assert len(demos["left wall"]) == 2  # FLW at the start and at the end: two demonstrations of one skill
    first = demos["left wall"][0]
    rate = 10.0
    assert first.n_samples == pytest.approx(truth[0].duration_s * rate, abs=1)
    assert first.time_s[0] == 0.0 and first.channel_names[-2:] == ("left", "right")
    assert sum(d.n_samples for streams in demos.values() for d in streams) == pytest.approx(
        truth[-1].end_s * rate, abs=4
    )


def test_split_halves_with_one_name_are_one_demonstration(tmp_path):
    log, truth = l_demonstration(tmp_path)
    label_by_hand(log, truth)
    labels_file = open_labels(log)
    split = edits.split(labels_file.labels, 1, 5.0)
    save_labels(labels_file, split)
    assert len(demos_from_labels([log])["left wall"]) == 2


def test_logs_without_labels_or_with_impossible_spans_are_refused(tmp_path):
    log, _ = l_demonstration(tmp_path)
    with pytest.raises(LabelsError, match=r"no labels .* label it first: brec-inspect label"):
        demos_from_labels([log])
    save_labels(open_labels(log), edits.import_labels(LabelSet(), [Span(500.0, 510.0, name="late")], "x"))
    with pytest.raises(LabelsError, match=r"label 'late' \(500–510 s\) holds 0 samples of the log"):
        demos_from_labels([log])


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """A library trained with `train --from-labels` on the hand-labeled L-demonstration.

    With the default 100 epochs (about 10 s here) every span of six composite tasks (seeds 1–6) is
    recognised, 89–93 % of samples; with 20 or 50 epochs some seeds fell to 66–75 %, too close to call.
    """
    folder = tmp_path_factory.mktemp("trained")
    log, truth = l_demonstration(folder)
    label_by_hand(log, truth)
    library_path = folder / "mine.brec"
    result = run_cli("train", "-o", library_path, "--from-labels", log, "-q")
    assert result.returncode == 0, result.stderr
    assert "3 skills" in result.stderr
    return library_path


def other_log(folder: Path):
    from lab.simulator import simulate_composite_task

    other = simulate_composite_task(["FLW", "FRW", "CORRIDOR", "FLW"], seed=1)  # new geometry, new noise
    path = folder / "composite.csv"
    other.write_csv(path)
    return other, path


@pytest.mark.slow
def test_train_from_labels_recognises_the_same_spans_in_another_log(trained, tmp_path):
    from brec_inspect.analysis import analyse, load_library
    from brec_inspect.importers import load_log

    library = load_library(trained)
    assert library.skills == ("left wall", "right wall", "corridor")
    other, path = other_log(tmp_path)
    analysis = analyse(load_log(path), library)
    t = analysis.time_s
    predicted = np.full(len(t), "", dtype=object)
    for s in analysis.segments:
        predicted[(t >= s.start_s) & (t < s.end_s)] = s.skill
    agreement = []
    for s in other.readings[0].segments:
        inside = (t >= s.start_s) & (t < s.end_s)
        names, counts = np.unique(predicted[inside].astype(str), return_counts=True)
        assert names[np.argmax(counts)] == USER_NAMES[s.skill], (s, dict(zip(names, counts, strict=True)))
        agreement.append(predicted[inside] == USER_NAMES[s.skill])
    assert np.mean(np.concatenate(agreement)) >= 0.8


def test_train_from_a_log_without_labels_is_one_line(tmp_path):
    log, _ = l_demonstration(tmp_path)
    result = run_cli("train", "-o", tmp_path / "x.brec", "--from-labels", log, "-q")
    assert_clean_error(result, "no labels", "label it first")


@pytest.mark.slow
def test_labeling_a_new_log_starts_from_the_users_own_skills(trained, tmp_path):
    """The loop closes: suggestions for a new log come from the skills learned from labels."""
    _, path = other_log(tmp_path)
    listed = run_cli("label", path, "--skills", trained, "--list")
    assert listed.returncode == 0, listed.stderr
    assert "right wall?" in listed.stdout and "corridor?" in listed.stdout
    assert not (tmp_path / "composite.csv.labels.json").exists()  # only looking: nothing written

    env = {**os.environ, "NO_COLOR": "1", "COLUMNS": "120"}
    child = pexpect.spawn(
        sys.executable, ["-m", "brec_inspect", "label", str(path), "--skills", str(trained)], cwd=str(REPO),
        env=env, encoding="utf-8", timeout=120, dimensions=(50, 120),
    )  # fmt: skip
    child.expect("label> ")
    child.sendline("accept")
    child.expect("label> ")
    child.sendline("save")
    child.expect("saved .* labels? to")
    child.sendline("q")
    child.expect(pexpect.EOF)
    labeled = open_labels(path).labels.labels
    assert {s.name for s in labeled} >= {"left wall", "right wall", "corridor"}
    assert all(s.name == s.skill for s in labeled)


@pytest.mark.slow
def test_base_library_is_extended_with_the_labeled_skills_and_its_own_skills_stay(tmp_path):
    from brec_inspect.models.library import SkillLibrary, TrainingParams
    from brec_inspect.stream import resample
    from lab.simulator import simulate_skill_demo

    demos = {k: [simulate_skill_demo(k, seed=0, n_samples=600).to_stream()] for k in ("AVOID", "SLALOM")}
    base_path = tmp_path / "base.brec"
    SkillLibrary.train(demos, TrainingParams(epochs=10)).save(base_path)
    log, truth = l_demonstration(tmp_path)
    label_by_hand(log, truth)
    out = tmp_path / "extended.brec"
    result = run_cli("train", "-o", out, "--from-labels", log, "--base", base_path, "--epochs", "10", "-q")
    assert result.returncode == 0, result.stderr
    base, extended = SkillLibrary.load(base_path), SkillLibrary.load(out)
    assert extended.skills == ("AVOID", "SLALOM", "left wall", "right wall", "corridor")
    other, _ = other_log(tmp_path)
    stream = resample(other.to_stream(), base.params.rate_hz)
    # base skills unchanged; Context-Comparison, one classifier over all skills, is not carried over
    assert extended.methods == ("beta", "aann", "s")
    scores = base.score(stream)
    for method in extended.methods:
        np.testing.assert_array_equal(extended.score(stream)[method][:, :2], scores[method])
    clash = run_cli("train", "-o", out, "--from-labels", log, "--base", out, "-q")
    assert_clean_error(clash, "already has skill(s) 'left wall', 'right wall', 'corridor'")


def test_an_extension_learns_its_demonstrations_as_the_base_reads_them():
    """A user's robot whose sensors rest elsewhere: the new skill is learned from its demonstration moved
    onto the base library's rest levels, the extended library keeps those levels, and the base skills
    score exactly as before, aligned as the base aligns."""
    from brec_inspect.labels.training import as_the_base_reads, extend_library
    from brec_inspect.models.library import TrainingParams
    from brec_inspect.rest_alignment import HISTOGRAM_BIN
    from brec_inspect.stream import resample
    from brec_inspect.training import train_skill_library
    from lab.simulator import simulate_skill_demo

    params = TrainingParams(epochs=10)
    demos = {k: [simulate_skill_demo(k, seed=0, n_samples=600).to_stream()] for k in ("AVOID", "SLALOM")}
    base = train_skill_library(demos, params, methods=("beta", "aann", "s"))
    assert base.rest_alignment is not None
    wall = simulate_skill_demo("FLW", seed=1, n_samples=600).to_stream()
    brighter = dataclasses.replace(wall, x=wall.x + np.array([0, 0, 90, 90, 0, 0, 0, 0.0]))
    on_clock = resample(brighter, base.params.rate_hz)
    moved = base.rest_shifts(on_clock)
    assert np.all(np.abs(moved[[2, 3]]) >= 0.05)  # the front sensors rest 90 counts up
    read = as_the_base_reads(base, brighter)
    # as the base reads it: on its rest levels, to within the estimate's one histogram bin
    assert np.all(np.abs(base.rest_shifts(read)) < HISTOGRAM_BIN)
    extended = extend_library(base, {"wall": [brighter]})
    assert extended.skills == ("AVOID", "SLALOM", "wall")
    np.testing.assert_array_equal(extended.sensor_rest, base.sensor_rest)
    assert extended.rest_alignment == base.rest_alignment
    assert extended.sight_alignment is not None and extended.sight_alignment == base.sight_alignment
    assert extended.pace_alignment is not None and extended.pace_alignment == base.pace_alignment
    for method, levels in base.score(on_clock).items():
        np.testing.assert_array_equal(extended.score(on_clock)[method][:, :2], levels)
    # a wall followed twice as fast is read at the base's pace before the new skill learns it
    faster = dataclasses.replace(brighter, y=brighter.y * 2.0)
    pace = base.pace_alignment.pace(base.scaler, base.align(on_clock).events, len(base.sensor_names))
    fast_pace = base.pace_alignment.pace(
        base.scaler, base.align(resample(faster, base.params.rate_hz)).events, len(base.sensor_names)
    )
    assert fast_pace > pace
    np.testing.assert_allclose(as_the_base_reads(base, faster).y, read.y * 2.0 * pace / fast_pace)
