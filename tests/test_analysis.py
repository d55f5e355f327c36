"""The whole pipeline on the sample logs with the shipped library: analyse(), the JSON contract, the
Python API, labels flowing into the segments."""

from __future__ import annotations

import dataclasses
import itertools
import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import SAMPLE_LOGS

from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.reports.truth import read_truth
from brec_inspect.results import Segment
from brec_inspect.segmentation import segment_activity
from brec_inspect.segmentation.metrics import boundaries_of, boundary_f1, frame_accuracy, frame_labels

L_DEMO = SAMPLE_LOGS / "l_demonstration.csv"
SLALOM_DEMO = SAMPLE_LOGS / "slalom_demonstration.csv"
CONTRACT_KEYS = {"log", "skills", "rate_hz", "time_s", "activity", "segments", "interpretations"}


@pytest.fixture(scope="module")
def library():
    from brec_inspect.analysis import load_library

    return load_library()


@pytest.fixture(scope="module")
def l_analysis(library):
    from brec_inspect.analysis import analyse
    from brec_inspect.importers import load_log

    return analyse(load_log(L_DEMO), library, library_path="(default library)")


def test_import_brec_inspect_stays_light() -> None:
    code = "import sys, brec_inspect as bi; bi.Segment; print(sorted({'torch', 'rerun'} & set(sys.modules)))"

    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_analysis_has_every_recognizer_on_the_library_clock(l_analysis, library) -> None:
    a = l_analysis
    assert set(a.activity) == {"beta", "aann", "s", "context", "combined"}
    assert a.skills == tuple(library.skills)
    assert a.time_s[0] == 0.0 and a.rate_hz == pytest.approx(library.params.rate_hz)
    for levels in a.activity.values():
        assert levels.shape == (len(a.time_s), len(a.skills))
        assert np.all((levels >= 0) & (levels <= 1))
    assert a.segmenting_method == "combined"
    assert a.segments == a.interpretations[0].segments
    assert a.quiet is not None and a.quiet.shape == a.time_s.shape
    found = segment_activity(
        a.activity["combined"], a.skills, a.time_s, quiet=a.quiet, hold_s=library.quiet_hold_s
    )
    assert a.segments == found.segments


def test_segments_tile_the_log_and_interpretations_are_ranked(l_analysis) -> None:
    a = l_analysis
    for interpretation in a.interpretations:
        segs = interpretation.segments
        assert segs[0].start_s == 0.0
        assert segs[-1].end_s == pytest.approx(a.time_s[-1] + 1 / a.rate_hz)
        assert all(x.end_s == y.start_s for x, y in itertools.pairwise(segs))
        assert {s.start_s for s in segs} <= set(a.time_s.tolist())
    # the segments first (the test above); the others in the order of the objective they were searched on
    scores = [i.score for i in a.interpretations[1:]]
    assert scores == sorted(scores, reverse=True) and len(scores) >= 1


def test_l_demonstration_is_read_as_the_paper_says(l_analysis) -> None:
    truth = read_truth(L_DEMO)[0].segments
    predicted = frame_labels(l_analysis.segments, l_analysis.time_s)
    assert frame_accuracy(predicted, truth, l_analysis.time_s) >= 0.9
    assert boundary_f1(boundaries_of(l_analysis.segments), boundaries_of(truth)).f1 >= 0.85


def test_slalom_reads_as_slalom_first_and_as_alternating_wall_following_among_the_top_three(library) -> None:
    """The paper's point (§V–VII): the slalom is one SLALOM, or FLW, FRW, FLW, ... Both answers are among
    the top three interpretations: SLALOM first, matching its reading, and one without SLALOM that goes
    from one wall-following side to the other and back. How well that second answer's boundaries match
    the FLW/FRW reading is measured, not asserted here: 0.70 of the frames on this log (the best of the
    top three), 0.62 on average over 20 other demonstrators of the nominal robot (docs/experiments.md,
    "A switching cost of 1.0 s")."""
    from brec_inspect.analysis import analyse
    from brec_inspect.importers import load_log

    analysis = analyse(load_log(SLALOM_DEMO), library)
    slalom, _ = read_truth(SLALOM_DEMO)
    first = analysis.interpretations[0]
    assert (
        frame_accuracy(frame_labels(first.segments, analysis.time_s), slalom.segments, analysis.time_s) >= 0.9
    )
    sides = [
        [s.skill for s in i.segments if s.skill in ("FLW", "FRW")]
        for i in analysis.interpretations[1:3]
        if all(s.skill != "SLALOM" for s in i.segments)
    ]
    changes = [sum(a != b for a, b in itertools.pairwise(side)) for side in sides]
    assert max(changes, default=0) >= 2, [[s.skill for s in i.segments] for i in analysis.interpretations]


def test_json_contract(l_analysis) -> None:
    data = json.loads(json.dumps(l_analysis.to_json()))
    assert set(data) == CONTRACT_KEYS
    assert data["log"] == str(L_DEMO) and data["skills"] == list(l_analysis.skills)
    n = len(data["time_s"])
    assert n == len(l_analysis.time_s) and data["time_s"][0] == 0.0
    assert set(data["activity"]) == {"beta", "aann", "s", "context", "combined"}
    for method, per_skill in data["activity"].items():
        assert list(per_skill) == data["skills"]
        for j, values in enumerate(per_skill.values()):
            assert len(values) == n
            assert values == l_analysis.activity[method][:, j].tolist()  # full precision
    assert data["interpretations"][0]["segments"] == data["segments"]
    for seg in data["segments"]:
        assert set(seg) == {"start_s", "end_s", "skill", "score"}
        assert seg["start_s"] in data["time_s"]


def test_one_recognizer_can_be_chosen(library) -> None:
    from brec_inspect.analysis import analyse
    from brec_inspect.importers import load_log

    a = analyse(load_log(L_DEMO), library, method="aann")
    assert a.segmenting_method == "aann"
    found = segment_activity(
        a.activity["aann"], a.skills, a.time_s, quiet=a.quiet, hold_s=library.quiet_hold_s
    )
    assert a.segments == found.segments
    with pytest.raises(BrecError, match="method must be one of"):
        analyse(load_log(L_DEMO), library, method="gamma")


def test_labels_flow_into_the_segments(l_analysis) -> None:
    first = l_analysis.segments[0]
    labeled = (Segment(first.start_s, first.end_s, first.skill, first.score, label="along the left wall"),)
    data = l_analysis.with_labels(labeled).to_json()
    assert data["segments"][0]["label"] == "along the left wall"
    assert data["interpretations"][0]["segments"] == data["segments"]
    assert all("label" not in s for s in data["segments"][1:] if s["start_s"] >= first.end_s)


def test_a_log_with_other_channels_is_refused(library) -> None:
    from brec_inspect.analysis import analyse
    from brec_inspect.importers import load_log

    stream = load_log(L_DEMO)
    renamed = dataclasses.replace(stream, sensor_names=tuple(f"prox{i}" for i in range(8)))
    with pytest.raises(LibraryError):
        analyse(renamed, library)


def test_missing_library_is_a_library_error(tmp_path) -> None:
    from brec_inspect.analysis import load_library

    with pytest.raises(LibraryError):
        load_library(tmp_path / "nope.brec")


def test_python_api_runs_as_the_readme_shows() -> None:
    import brec_inspect as bi

    analysis = bi.analyse_log(L_DEMO)
    assert analysis.activity["aann"].shape == (len(analysis.time_s), len(analysis.skills))
    assert analysis.segments[0].skill == "FLW"
    assert analysis.interpretations[0].segments == analysis.segments


def test_a_library_trained_in_python_segments_with_its_own_skills(tmp_path) -> None:
    import brec_inspect as bi

    skills = SAMPLE_LOGS / "skills"
    library = bi.train_library(
        {"FLW": [skills / "FLW.csv"], "FRW": [skills / "FRW.csv"]}, bi.TrainingParams(epochs=5)
    )
    library.save(tmp_path / "two.brec")
    analysis = bi.analyse_log(L_DEMO, tmp_path / "two.brec", method="s")
    assert analysis.skills == ("FLW", "FRW") and analysis.segmenting_method == "s"
    assert {s.skill for s in analysis.segments} <= {"FLW", "FRW", "unknown"}
    assert analysis.library.path == str(tmp_path / "two.brec")


def test_values_outside_the_training_range_are_clipped_with_a_warning(library, l_analysis) -> None:
    """The sample log stays in the library's range (no warning); a sensor reading above its trained
    maximum throughout is clipped to the range, and the analysis says how many values were."""
    from brec_inspect.analysis import analyse
    from brec_inspect.importers import load_log

    assert not any("clipped" in w for w in l_analysis.warnings)
    stream = load_log(L_DEMO)
    x = stream.x.copy()
    x[:, stream.sensor_names.index("ir3")] = library.scaler.high[library.sensor_names.index("ir3")] + 1.0
    warned = [w for w in analyse(dataclasses.replace(stream, x=x), library).warnings if "clipped" in w]
    assert len(warned) == 1 and "outside the range the skill library was trained on" in warned[0]
    assert int(warned[0].split(" of ")[0]) == len(l_analysis.time_s)  # ir3's value in every sample
