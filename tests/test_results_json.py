"""The JSON contract holds times and rates without float noise (`38.800000000000004` -> `38.8`)."""

from __future__ import annotations

import json

import numpy as np

from brec_inspect.results import Analysis, Interpretation, LibrarySummary, Segment, json_time
from brec_inspect.stream import EventStream, StreamSource


def _analysis() -> Analysis:
    n = 388
    t = np.cumsum(np.full(n, 0.1)) - 0.1  # a sum of 0.1 s steps: 38.800000000000004 at the end
    assert repr(float(t[-1] + 0.1)) != "38.8"
    stream = EventStream(
        time_s=t, x=np.zeros((n, 1)), y=np.zeros((n, 1)), sensor_names=("ir0",), action_names=("left",),
        source=StreamSource("run.csv", "csv", {}),
    )  # fmt: skip
    segments = (
        Segment(0.0, float(t[200]), "FLW", 0.8123456789),
        Segment(float(t[200]), t[-1] + 0.1, "FRW", 0.5),
    )
    levels = np.random.default_rng(1).uniform(0, 1, (n, 2))
    return Analysis(
        log="run.csv", stream=stream, skills=("FLW", "FRW"), activity={"combined": levels},
        segmenting_method="combined", interpretations=(Interpretation(0.7, segments, "best"),),
        library=LibrarySummary("lib.brec", ("FLW", "FRW")),
    )  # fmt: skip


def test_times_and_rate_are_rounded_to_microseconds() -> None:
    analysis = _analysis()
    text = json.dumps(analysis.to_json())
    document = json.loads(text)
    assert document["segments"][-1]["end_s"] == 38.8
    assert document["segments"][0]["end_s"] == 20.0
    assert document["rate_hz"] == round(analysis.rate_hz, 6)
    assert document["time_s"] == [round(v, 6) for v in analysis.time_s.tolist()]
    assert max(len(repr(v).split(".")[-1]) for v in document["time_s"]) <= 6
    assert "00000000" not in text.split('"activity"')[0] and "99999999" not in text.split('"activity"')[0]
    # Every segment starts on a sample, as before rounding.
    assert all(s["start_s"] in document["time_s"] for s in document["segments"])


def test_activity_and_scores_are_kept_as_computed() -> None:
    analysis = _analysis()
    document = analysis.to_json()
    np.testing.assert_array_equal(
        document["activity"]["combined"]["FLW"], analysis.activity["combined"][:, 0]
    )
    assert document["segments"][0]["score"] == 0.8123456789


def test_json_time_never_writes_negative_zero() -> None:
    assert repr(json_time(-0.0)) == "0.0" and json_time(9.999999999999991) == 10.0
