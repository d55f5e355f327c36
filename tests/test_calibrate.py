"""Calibrating the segmentation to labelled logs: the estimator, its use in GridSearchCV, the library's
`segmentation` section and the `calibrate` command."""

from __future__ import annotations

import io
import json
import shutil
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV, LeaveOneOut

from brec_inspect.analysis import analyse, load_library
from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.importers import load_log
from brec_inspect.models.library import SkillLibrary
from brec_inspect.reports.truth import read_truth
from brec_inspect.results import Segment
from brec_inspect.segmentation import SegmentationParams
from brec_inspect.segmentation.calibration import Calibration, CalibrationLog, LogFigures
from brec_inspect.segmentation.estimator import BehaviorSegmenter, check_labels, leave_one_log_out
from brec_inspect.segmentation.fitting import Candidate, SettingsSearch, carries, leave_one_log_out_search
from brec_inspect.segmentation.grid import weight_candidates
from brec_inspect.segmentation.labelled import labelled_figures, span_limits
from lab.simulator import simulate_composite_task
from tests.conftest import SAMPLE_LOGS, assert_clean_error, run_cli

SMALL_GRID = {"switch_cost_s": (0.5, 3.0), "lead_in_s": (0.0, 8.0), "weights": ((1.0, 0.5, 0.5, 1.0),)}
LOGS = ("l_demonstration", "slalom_demonstration")


@pytest.fixture(scope="module")
def library() -> SkillLibrary:
    return load_library(None)


@pytest.fixture(scope="module")
def logs(library):
    """The two sample logs, scored once, with their truth (the skills reading) as labels."""
    segmenter = BehaviorSegmenter(library)
    streams = [load_log(SAMPLE_LOGS / f"{name}.csv") for name in LOGS]
    truths = [list(read_truth(SAMPLE_LOGS / f"{name}.csv")[0].segments) for name in LOGS]
    run = simulate_composite_task(["FLW", "AVOID", "FRW"], seed=5, target_samples=900, max_samples=1200)
    streams.append(run.to_stream())
    truths.append(list(run.readings[0].segments))
    return segmenter.prepare(streams), truths, streams


def test_the_estimator_has_the_scikit_learn_shape(library, logs) -> None:
    segmenter = BehaviorSegmenter(library, switch_cost_s=2.0, quiet_hold=False)
    params = segmenter.get_params()
    assert params["switch_cost_s"] == 2.0 and params["quiet_hold"] is False and params["library"] is library
    copy = clone(segmenter)
    assert copy.get_params()["switch_cost_s"] == 2.0 and not hasattr(copy, "params_")
    assert segmenter.set_params(min_duration_s=4.0) is segmenter and segmenter.min_duration_s == 4.0
    prepared, truths, streams = logs
    fitted = BehaviorSegmenter(library, grid=SMALL_GRID, refine=False).fit(prepared, truths)
    assert fitted.params_.switch_cost_s in (0.5, SegmentationParams().switch_cost_s, 3.0)  # grid, default
    # the starting point, stage 1, stage 2's weighting on the best three of each subset chosen on
    assert 1 + 4 + 3 <= len(fitted.search_.candidates) <= 1 + 4 + 5
    assert [log.path for log in fitted.calibration_.logs] == [s.source.path for s in streams]


def test_the_coordinate_search_goes_on_from_the_grid(library, logs) -> None:
    prepared, truths, _ = logs
    seen = []
    fitted = BehaviorSegmenter(library, grid=SMALL_GRID).fit(
        prepared, truths, progress=lambda done, total: seen.append((done, total))
    )
    search = fitted.search_
    assert len(search.candidates) > 1 + 4 + 3 and len({c.key for c in search.candidates}) == len(
        search.candidates
    )
    assert all(len(row) == len(prepared) for row in search.figures)  # every candidate on every log
    objective = [np.mean([f.objective for f in row]) for row in search.figures]
    grid_best = max(objective[: 1 + 4 + 3])
    if search.chosen:  # what was taken is at least the grid's best on all logs
        assert objective[search.chosen] >= grid_best
    assert seen[-1][0] == seen[-1][1] == len(search.candidates) and all(d <= t for d, t in seen)


def test_refinement_finds_a_value_between_the_grid_points() -> None:
    """Three logs that all peak at a switching cost of 2.25 s (1.5 × 1.5, not a grid point) get it; where
    two logs peak low and the third high, what the two agree on is not taken: held out, the third
    log loses by it."""
    base = Candidate(
        SegmentationParams(switch_cost_s=1.5), {"beta": 1.0, "aann": 1.0, "s": 1.0, "context": 1.0}
    )
    stage1 = [base, *(Candidate(SegmentationParams(switch_cost_s=v), base.weights) for v in (0.5, 3.0, 6.0))]

    def peaked(at: Sequence[float]):
        def evaluate(candidate: Candidate) -> tuple[LogFigures, ...]:
            cost = candidate.params.switch_cost_s
            return tuple(LogFigures(max(0.0, 1 - abs(cost - a) / 10), 0.5) for a in at)

        return evaluate

    found = leave_one_log_out_search(SettingsSearch(peaked([2.25] * 3), 3), stage1, [], refine=True)
    assert found.candidates[found.chosen].params.switch_cost_s == pytest.approx(2.25)
    assert found.held_out_choice == (found.chosen,) * 3
    disagree = leave_one_log_out_search(SettingsSearch(peaked([9.0, 0.2, 0.2]), 3), stage1, [], refine=True)
    assert disagree.chosen == 0 and disagree.held_out_choice[0] != 0


def test_the_shortest_labelled_span_bounds_durations_and_switching_cost() -> None:
    spans = [Segment(0, 30, "FLW", 1.0), Segment(30, 34, "FLW", 1.0), Segment(34, 42, "FRW", 1.0)]
    assert span_limits([spans]) == pytest.approx({"min_duration_s": 2.0, "switch_cost_s": 1.6})  # FRW's 8 s
    weights = {"beta": 1.0, "aann": 1.0, "s": 1.0, "context": 1.0}
    stage1 = [Candidate(SegmentationParams(switch_cost_s=v), weights) for v in (0.8, 3.0, 9.0)]

    def evaluate(candidate: Candidate) -> tuple[LogFigures, ...]:  # every log would like 9 s
        return (LogFigures(max(0.0, 1 - abs(candidate.params.switch_cost_s - 9) / 10), 0.5),) * 3

    wide = SettingsSearch(evaluate, 3)  # only the ranges a library may hold: 9 s is reached
    assert wide.candidates[wide.choose([0, 1, 2], stage1, [])].params.switch_cost_s == 9.0
    search = SettingsSearch(evaluate, 3, limits=lambda logs: {"switch_cost_s": 1.0})
    found = leave_one_log_out_search(search, stage1, [], refine=True)
    assert found.candidates[found.chosen].params.switch_cost_s == pytest.approx(0.8 * 1.22)  # ≤ 1.0
    assert all(found.candidates[c].params.switch_cost_s <= 1.0 for c in found.held_out_choice)


def test_the_search_stays_within_the_ranges_a_library_may_hold() -> None:
    stage1 = [Candidate(SegmentationParams(lead_in_s=1000.0), {"beta": 1.0, "aann": 1.0, "s": 1.0})]

    def evaluate(candidate: Candidate) -> tuple[LogFigures, ...]:  # longer lead-ins and more β: better
        score = min(1.0, candidate.params.lead_in_s / 1e5 + candidate.weights["beta"] / 1e8)
        return (LogFigures(score, 0.0),) * 2

    found = leave_one_log_out_search(SettingsSearch(evaluate, 2), stage1, [], refine=True)
    assert all(c.params.lead_in_s <= 3600 and max(c.weights.values()) <= 1e6 for c in found.candidates)
    assert found.candidates[found.chosen].params.lead_in_s > 1000.0


def test_a_choice_carries_where_the_held_out_logs_gain_on_average() -> None:
    default = [LogFigures(0.8, 0.5), LogFigures(0.6, 0.4)]
    assert carries([LogFigures(0.8, 0.6), LogFigures(0.6, 0.4)], default)
    assert carries([LogFigures(0.9, 0.9), LogFigures(0.5, 0.3)], default)  # one log loses, the mean gains
    assert not carries([LogFigures(0.9, 0.5), LogFigures(0.5, 0.4)], default)  # a tie keeps the defaults
    assert not carries(default, default)


def test_the_default_weightings_try_context_comparison_from_off_to_alone() -> None:
    weightings = weight_candidates(None)
    assert {w["context"] / max(w.values()) for w in weightings} >= {0.0, 1.0}
    assert (
        any(w["context"] > 1 for w in weightings)
        and {"beta": 0.0, "aann": 0.0, "s": 0.0, "context": 1.0} in weightings
    )
    same = Candidate(SegmentationParams(), {"beta": 2.0, "aann": 2.0, "s": 2.0, "context": 2.0})
    assert (
        same.key == Candidate(SegmentationParams(), {"beta": 1.0, "aann": 1.0, "s": 1.0, "context": 1.0}).key
    )


def test_predict_is_what_analyse_finds(library, logs) -> None:
    prepared, _, streams = logs
    params = SegmentationParams(switch_cost_s=0.7, lead_in_s=4.0)
    weights = {"beta": 1.0, "aann": 0.5, "s": 0.0, "context": 1.0}
    segmenter = BehaviorSegmenter(library, switch_cost_s=0.7, lead_in_s=4.0, weight_s=0.0, weight_aann=0.5)
    expected = analyse(streams[0], library, params=params, weights=weights).segments
    assert segmenter.predict(prepared[0]) == expected
    assert segmenter.predict(streams[0]) == expected  # a stream is scored on the way
    assert segmenter.predict(prepared[:2]) == [expected, segmenter.predict(prepared[1])]


def test_grid_search_cv_searches_the_parameters(library, logs) -> None:
    prepared, truths, _ = logs
    search = GridSearchCV(
        BehaviorSegmenter(library, grid={}), {"switch_cost_s": [0.3, 1.5, 6.0]}, cv=LeaveOneOut()
    )
    search.fit(prepared, truths)
    assert search.best_params_["switch_cost_s"] in (0.3, 1.5, 6.0)
    scores = search.cv_results_["mean_test_score"]
    assert np.all((scores >= 0) & (scores <= 1)) and len(set(np.round(scores, 6))) > 1
    best = search.best_estimator_
    assert best.params_.switch_cost_s == search.best_params_["switch_cost_s"]  # grid={}: fit keeps them
    figures = labelled_figures(best.predict(prepared[0]), truths[0], prepared[0].time_s, best.tolerance_)
    assert best.score(prepared[0], truths[0]) == pytest.approx(figures.objective / 2)


def test_leave_one_log_out_does_not_take_what_one_log_memorises() -> None:
    memorised = np.array([[1.0, 1.0, 1.0], [2.0, 0.5, 0.5]])  # candidate 1 wins on log 0 only
    choices, chosen = leave_one_log_out(memorised)
    assert choices == (0, 1, 1) and chosen == 0
    carries = np.array([[1.0, 1.0, 1.0], [1.2, 1.1, 1.3]])
    assert leave_one_log_out(carries) == ((1, 1, 1), 1)


def test_labels_are_checked_before_anything_is_scored(library) -> None:
    flw, frw = Segment(0, 10, "FLW", 1.0), Segment(10, 20, "FRW", 1.0)
    with pytest.raises(BrecError, match="DOOR that the library lacks"):
        check_labels([[flw, Segment(10, 20, "?", 1.0, label="DOOR")]], library.skills)
    with pytest.raises(BrecError, match=r"1 boundary .* at least two"):
        check_labels([[flw, frw]], library.skills)
    with pytest.raises(BrecError, match="0 boundaries"):
        check_labels([[flw, Segment(12, 20, "FRW", 1.0)]], library.skills)  # a gap: no boundary
    check_labels([[flw, frw], [frw, Segment(20, 30, "FLW", 1.0)]], library.skills)


def test_labelled_figures_count_only_what_was_labelled() -> None:
    time_s = np.arange(0, 60, 0.1)
    labels = [Segment(10, 20, "FLW", 1.0, "FLW"), Segment(20, 30, "FRW", 1.0, "FRW")]
    found = [Segment(0, 5, "AVOID", 1.0), Segment(5, 20.5, "FLW", 1.0), Segment(20.5, 60, "FRW", 1.0)]
    figures = labelled_figures(found, labels, time_s, 2.0)
    assert figures.frame_accuracy == 1.0 and figures.boundary_f1 == 1.0  # the boundary at 5 s is unlabelled
    wrong = [Segment(0, 15, "FLW", 1.0), Segment(15, 60, "FRW", 1.0)]
    assert labelled_figures(wrong, labels, time_s, 2.0).boundary_f1 == 0.0


def test_a_calibrated_library_keeps_its_recognizers_byte_for_byte(library, tmp_path) -> None:
    figures = LogFigures(0.8, 0.5)
    logs = (CalibrationLog("a.csv", "ab" * 32, figures, LogFigures(0.9, 0.7)),)
    calibration = Calibration(
        SegmentationParams(switch_cost_s=0.5, quiet_hold=False), {"beta": 1.0, "aann": 0.5, "s": 0.5}, logs
    )
    plain, calibrated = tmp_path / "plain.brec", tmp_path / "calibrated.brec"
    library.save(plain)
    library.calibrated(calibration).save(calibrated)
    members = [zipfile.ZipFile(p).read("arrays.npz") for p in (plain, calibrated)]
    assert members[0] == members[1]
    assert SkillLibrary.load(plain).calibration is None  # an older file: not calibrated
    loaded = SkillLibrary.load(calibrated).calibration
    assert loaded == calibration and loaded.describe() == "calibrated on 1 labelled log"
    assert analyse(
        load_log(SAMPLE_LOGS / "l_demonstration.csv"), SkillLibrary.load(calibrated)
    ).library.segmentation == ("calibrated on 1 labelled log")


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda s: s["params"].update(switch_cost_s="high"), "'switch_cost_s' has a bad value"),
        (lambda s: s["params"].update(speed=1.0), "unknown segmentation parameter 'speed'"),
        (lambda s: s["weights"].update(beta=0.0, aann=0.0, s=0.0, context=0.0), "at least one > 0"),
        (lambda s: s["logs"][0].pop("sha256"), "needs a path and a sha256"),
        (lambda s: s["params"].update(min_duration_s=1e7), r"'min_duration_s' is 1e\+07, outside 0 … 3600"),
        (lambda s: s["params"].update(lead_in_penalty=2.0), "'lead_in_penalty' is 2, outside 0 … 1"),
        (lambda s: s["weights"].update(context=1e7), r"weight 'context' is 1e\+07, outside 0 … 1e\+06"),
    ],
)
def test_a_bad_segmentation_section_is_refused(library, tmp_path, change, needle) -> None:
    calibration = Calibration(SegmentationParams(), {"beta": 1.0, "aann": 1.0, "s": 1.0},
                              (CalibrationLog("a.csv", "", LogFigures(1, 1), LogFigures(1, 1)),))  # fmt: skip
    good = tmp_path / "good.brec"
    library.calibrated(calibration).save(good)
    with zipfile.ZipFile(good) as z:
        manifest, arrays = json.loads(z.read("manifest.json")), z.read("arrays.npz")
    change(manifest["segmentation"])
    bad = tmp_path / "bad.brec"
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as z:
        z.writestr("manifest.json", json.dumps(manifest))
        z.writestr("arrays.npz", arrays)
    bad.write_bytes(buffer.getvalue())
    with pytest.raises(LibraryError, match=needle):
        SkillLibrary.load(bad)


def _labelled_copy(tmp_path: Path, name: str) -> Path:
    """A sample log copied, with its truth put into labels by `label --import-csv`."""
    log = tmp_path / f"{name}.csv"
    shutil.copy(SAMPLE_LOGS / f"{name}.csv", log)
    rows = ["start_s,end_s,name,note"]
    rows += [f"{s.start_s},{s.end_s},{s.skill}," for s in read_truth(SAMPLE_LOGS / f"{name}.csv")[0].segments]
    (tmp_path / f"{name}.truth.csv").write_text("\n".join(rows) + "\n")
    result = run_cli("label", log, "--import-csv", tmp_path / f"{name}.truth.csv")
    assert result.returncode == 0, result.stderr
    return log


@pytest.mark.slow
def test_calibrate_writes_a_library_that_segment_uses(tmp_path) -> None:
    logs = [_labelled_copy(tmp_path, name) for name in LOGS]
    default = SAMPLE_LOGS.parent / "brec_inspect" / "data" / "default.brec"
    out = tmp_path / "mine.brec"
    result = run_cli("calibrate", "-o", out, "--skills", default, *logs, timeout=600)
    assert result.returncode == 0, result.stderr
    assert "Held-out figures" in result.stdout and "l_demonstration.csv" in result.stdout
    assert "calibrated on 2 labelled logs" in result.stdout
    calibration = SkillLibrary.load(out).calibration
    assert [Path(log.path).name for log in calibration.logs] == [log.name for log in logs]
    assert all(len(log.sha256) == 64 for log in calibration.logs)
    shown = run_cli("segment", logs[0], "--skills", out)
    assert shown.returncode == 0 and "segmentation: calibrated on 2 labelled logs" in shown.stdout
    plain = run_cli("segment", logs[0])
    assert "segmentation: default parameters" in plain.stdout


def test_calibrate_refuses_what_it_cannot_use(tmp_path) -> None:
    default = SAMPLE_LOGS.parent / "brec_inspect" / "data" / "default.brec"
    log = _labelled_copy(tmp_path, "l_demonstration")
    out = tmp_path / "x.brec"
    labels = json.loads((tmp_path / "l_demonstration.csv.labels.json").read_text())
    door = json.loads(json.dumps(labels))
    for span in door["segments"]:
        if span.get("name") == "CORRIDOR":
            span["name"] = "DOOR"
    (tmp_path / "door.json").write_text(json.dumps(door))
    assert_clean_error(
        run_cli("calibrate", "-q", "-o", out, "--skills", default, log, "--labels", tmp_path / "door.json"),
        "DOOR",
        "the library lacks",
    )
    labels["segments"] = [s for s in labels["segments"] if s.get("name") in ("FLW", "FRW")][:2]
    (tmp_path / "one.json").write_text(json.dumps(labels))
    assert_clean_error(
        run_cli("calibrate", "-q", "-o", out, "--skills", default, log, "--labels", tmp_path / "one.json"),
        "1 boundary",
        "at least two",
    )
    other = tmp_path / "arm.csv"
    other.write_text("time,j0,j1,u0\n" + "".join(f"{i / 10},{i % 7},{i % 5},{i % 3}\n" for i in range(50)))
    shutil.copy(tmp_path / "l_demonstration.csv.labels.json", tmp_path / "arm.csv.labels.json")
    relabelled = run_cli("label", other, "--relabel", "--sensors", "j0,j1", "--actions", "u0")
    assert relabelled.returncode == 0, relabelled.stderr  # the copied labels now belong to arm.csv
    assert_clean_error(
        run_cli(
            "calibrate", "-q", "-o", out, "--skills", default, other, "--sensors", "j0,j1", "--actions", "u0"
        ),
        "arm.csv",
        "channels do not fit the skill library",
    )
    assert not out.exists()
