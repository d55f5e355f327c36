"""Each log's operator pace mapped onto the library's (brec_inspect/pace_alignment.py)."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.importers import load_log
from brec_inspect.models.library import SkillLibrary, default_library_path
from brec_inspect.pace_alignment import DEFAULT_TOLERANCE, PaceAlignment, action_speeds, moving_speed
from brec_inspect.scaling import ChannelScaler
from brec_inspect.stream import EventStream, StreamSource
from tests.conftest import SAMPLE_LOGS
from tests.conftest import rewritten_library as rewritten

SENSORS, ACTIONS = ("ir0", "ir1"), ("left", "right")
L_DEMO = SAMPLE_LOGS / "l_demonstration.csv"


def driven(seed: int, pace: float = 1.0, n: int = 2000, still: float = 0.2) -> EventStream:
    """Two sensors and two wheel commands of a robot that cruises, turns now and then and stands still a
    share `still` of the time, every command × `pace` (raw units, 10 Hz)."""
    rng = np.random.default_rng(seed)
    cruise = rng.normal(5.0, 0.5, n)
    turn = np.where(rng.random(n) < 0.3, rng.normal(0.0, 3.0, n), 0.0)
    moving = rng.random(n) >= still
    y = pace * np.column_stack([cruise + turn, cruise - turn]) * moving[:, None]
    x = rng.uniform(0, 1023, (n, 2))
    return EventStream(np.arange(n) / 10.0, x, y, SENSORS, ACTIONS, StreamSource(f"driven{seed}", "test"))


def scaler_of(stream: EventStream) -> ChannelScaler:
    """The library's default scaler, min–max (the quantile scaler's speeds are not linear in the
    commands)."""
    return ChannelScaler.fit([stream], quantile=False)


def test_a_faster_operator_is_read_at_the_demonstrations_pace():
    demo = driven(0)
    scaler = scaler_of(demo)
    alignment = PaceAlignment.learned(scaler, demo.events, len(SENSORS))
    assert alignment is not None
    faster = driven(1, pace=1.6)  # read as 1.6 less the tolerance
    assert alignment.pace(scaler, faster.events, 2) == pytest.approx(1.6 / (1 + DEFAULT_TOLERANCE), rel=0.03)
    read = alignment.aligned(faster, scaler)
    assert alignment.pace(scaler, read.events, 2) == 1.0  # now within the tolerance
    exact = dataclasses.replace(alignment, tolerance=0.0)
    assert exact.pace(scaler, exact.aligned(faster, scaler).events, 2) == pytest.approx(1.0, rel=1e-9)
    assert np.array_equal(read.x, faster.x)  # sensors untouched
    # one factor for every command: standstill stays standstill, signs and order are kept
    ratio = read.y[faster.y != 0] / faster.y[faster.y != 0]
    assert np.allclose(ratio, ratio[0])
    assert np.array_equal(read.y == 0, faster.y == 0)
    # the same log in other units (a twist instead of wheel commands would be another scaler; here the
    # commands × 1000) gets the same pace against a library trained in those units
    milli = dataclasses.replace(demo, y=demo.y * 1000)
    milli_alignment = PaceAlignment.learned(scaler_of(milli), milli.events, 2)
    milli_faster = dataclasses.replace(faster, y=faster.y * 1000)
    assert milli_alignment.pace(scaler_of(milli), milli_faster.events, 2) == pytest.approx(
        alignment.pace(scaler, faster.events, 2), rel=1e-9
    )


def test_the_pace_is_bounded_and_a_log_that_hardly_moves_is_left_as_it_is():
    demo = driven(0)
    scaler = scaler_of(demo)
    alignment = PaceAlignment.learned(scaler, demo.events, 2)
    assert alignment.pace(scaler, driven(2, pace=5.0).events, 2) == 2.0
    assert alignment.pace(scaler, driven(3, pace=0.1).events, 2) == 0.5
    # within the tolerance, as recorded; beyond it, continuously from 1
    for pace in (0.95, 1.0, 1.05):
        assert alignment.pace(scaler, driven(6, pace=pace).events, 2) == 1.0
    assert 1.0 < alignment.pace(scaler, driven(6, pace=1.15).events, 2) < 1.1
    parked = driven(4, still=0.97)  # about 60 moving frames, fewer than min_frames
    assert alignment.pace(scaler, parked.events, 2) is None
    assert alignment.aligned(parked, scaler) is parked
    assert PaceAlignment.learned(scaler, driven(5, still=1.0).events, 2) is None


def test_speed_is_the_distance_from_a_raw_zero():
    demo = driven(0)
    scaler = scaler_of(demo)
    events = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 3.0, 4.0]])
    span = scaler.high[2:] - scaler.low[2:]
    assert action_speeds(scaler, events, 2) == pytest.approx([0.0, np.hypot(3.0 / span[0], 4.0 / span[1])])


@pytest.mark.parametrize(
    "change",
    [
        {"reference": 0.0},
        {"reference": float("nan")},
        {"moving_floor": -0.1},
        {"min_frames": 0},
        {"min_frames": True},
        {"bounds": (1.5, 2.0)},
        {"bounds": (0.5, 0.9)},
        {"tolerance": -0.1},
        {"tolerance": 1.0},
    ],
)
def test_bad_settings_are_refused(change: dict):
    good = {"reference": 0.7, "moving_floor": 0.02, "min_frames": 100, "bounds": (0.5, 2.0), "tolerance": 0.1}
    with pytest.raises(BrecError, match="pace alignment"):
        PaceAlignment(**{**good, **change})


def test_the_default_library_reads_logs_at_its_pace_and_round_trips(tmp_path: Path):
    library = SkillLibrary.load(default_library_path())
    assert library.pace_alignment is not None
    library.save(tmp_path / "again.brec")
    assert SkillLibrary.load(tmp_path / "again.brec").pace_alignment == library.pace_alignment
    assert library.reading_logs_as_scaled().pace_alignment is None
    # the library's own operator is read as recorded; a log driven 1.6 times as fast, at 1.6 less the
    # tolerance, so it reads as the log itself driven 1.1 times as fast
    log = library.align(load_log(L_DEMO))
    alignment, n = library.pace_alignment, len(log.sensor_names)
    assert alignment.pace(library.scaler, log.events, n) == 1.0
    assert np.array_equal(library.scale(log)[0].y, library.reading_logs_as_scaled().scale(log)[0].y)
    own = moving_speed(action_speeds(library.scaler, log.events, n), alignment.moving_floor, 1)
    faster = dataclasses.replace(log, y=log.y * 1.6)
    expected = 1.6 * own / alignment.reference / (1 + alignment.tolerance)
    assert alignment.pace(library.scaler, faster.events, n) == pytest.approx(expected, rel=1e-9)
    as_if = dataclasses.replace(log, y=log.y * 1.6 / expected)
    unpaced = copy.copy(library)
    unpaced.pace_alignment = None
    assert np.allclose(library.scale(faster)[0].y, unpaced.scale(as_if)[0].y)


def test_a_library_written_before_the_pace_alignment_loads_and_reads_actions_as_they_are(tmp_path: Path):
    older = rewritten(default_library_path(), tmp_path / "older.brec", lambda m: m.pop("pace_alignment"))
    library = SkillLibrary.load(older)
    assert library.pace_alignment is None
    log = library.align(load_log(L_DEMO))
    faster = dataclasses.replace(log, y=log.y * 1.5)
    assert not np.allclose(library.scale(faster)[0].y, library.scale(log)[0].y)


def test_a_bad_pace_alignment_in_a_file_is_refused_in_one_line(tmp_path: Path):
    def bad_bounds(manifest: dict) -> None:
        manifest["pace_alignment"]["bounds"] = [2.0, 0.5]

    bad = rewritten(default_library_path(), tmp_path / "bad.brec", bad_bounds)
    with pytest.raises(LibraryError, match="bad manifest: pace alignment bounds") as err:
        SkillLibrary.load(bad)
    assert "\n" not in str(err.value)


def test_an_analysis_names_another_operators_pace_in_its_notes():
    from brec_inspect.analysis import analyse

    library = SkillLibrary.load(default_library_path())
    log = load_log(L_DEMO)
    assert not [w for w in analyse(log, library).warnings if "pace" in w]  # the library's own operator
    faster = dataclasses.replace(log, y=log.y * 1.6)
    notes = [w for w in analyse(faster, library).warnings if "pace" in w]
    assert len(notes) == 1 and "another operator's pace" in notes[0] and "\n" not in notes[0]
    pace = library.pace_alignment.pace(library.scaler, library.align(faster).events, len(log.sensor_names))
    assert f"1/{pace:.2f}" in notes[0]


def test_a_huge_bad_field_is_refused_in_a_short_line():
    good = {"reference": 0.7, "moving_floor": 0.02, "min_frames": 100, "bounds": [0.5, 2.0], "tolerance": 0.1}
    huge = ({"bounds": list(range(100_000))}, {"reference": "x" * 1_000_000}, {"min_frames": "9" * 10**5})
    for bad in huge:
        with pytest.raises(BrecError, match="pace alignment") as err:
            PaceAlignment.from_dict({**good, **bad})
        assert len(str(err.value)) < 200
