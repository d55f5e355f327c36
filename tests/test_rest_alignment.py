"""Each log's sensor rest levels moved onto the library's: the estimate, the shift, and what it buys."""

from __future__ import annotations

import copy
import dataclasses
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from brec_inspect.analysis import analyse
from brec_inspect.errors import LibraryError
from brec_inspect.importers import load_log
from brec_inspect.models.library import SkillLibrary, default_library_path
from brec_inspect.rest_alignment import DEFAULT_BAND, MIN_FRAMES, aligned_to_rest, log_rest_levels
from brec_inspect.stream import resample

SAMPLES = Path(__file__).resolve().parents[1] / "sample_logs"
AMBIENT = np.array([0.0, 200.0, 200.0, 100.0, 200.0, 0.0, 120.0, 160.0])
"""Another robot's ambient light on the sample logs' IR sensors (raw counts), 0.13–0.23 of their scaled
range (within the band): enough to change what the default library reads in them. Not on the side
sensors ir0 and ir5: in the L-demonstration they see a wall for most of the log and never rest, so their
rest level cannot be found there (brec_inspect.rest_alignment: such a sensor is left as it is)."""


def _resting(n: int, rest: float, seen: float, share_seen: float, seed: int) -> np.ndarray:
    """One sensor's scaled readings: at `rest` (with noise) except for a share of frames where it sees
    something, spread over the 0.2 below `seen` (a wall at changing distances)."""
    rng = np.random.default_rng(seed)
    x = rest + rng.normal(0.0, 0.004, n)
    seeing = rng.random(n) < share_seen
    x[seeing] = seen - rng.uniform(0.0, 0.2, int(seeing.sum()))
    return np.clip(x, 0.0, 1.0)[:, None]


def test_the_log_rest_level_is_where_the_readings_pile_up_not_their_mean():
    """A sensor that rests 0.10 below the library's level and sees a wall on 40 % of the frames: its
    rest level is the resting readings' level (the mean would lie between rest and wall)."""
    x = _resting(600, 0.85, 0.70, 0.4, seed=1)
    level = log_rest_levels(x, np.array([0.95]))
    assert level[0] == pytest.approx(0.85, abs=0.005)
    moved = aligned_to_rest(x, np.array([0.95]))
    np.testing.assert_allclose(moved - x, 0.95 - level[0], atol=1e-12)
    assert moved.max() <= 1.0


def test_a_sensor_that_never_rests_near_the_library_level_is_left_as_it_is():
    """A corridor's side sensor: a wall the whole log, farther from rest than the band."""
    wall = _resting(600, 0.30, 0.25, 0.3, seed=2)
    rest = np.array([0.95])
    np.testing.assert_array_equal(log_rest_levels(wall, rest), rest)
    np.testing.assert_array_equal(aligned_to_rest(wall, rest), wall)


def test_a_short_log_is_left_as_it_is():
    x = _resting(MIN_FRAMES - 1, 0.80, 0.5, 0.0, seed=3)
    np.testing.assert_array_equal(aligned_to_rest(x, np.array([0.95])), x)


def test_each_sensor_is_moved_on_its_own_and_within_the_band_only():
    rest = np.array([0.02, 0.95, 0.50])
    x = np.hstack([
        _resting(500, 0.10, 0.60, 0.3, seed=4),  # rests 0.08 above the library's
        _resting(500, 0.95, 0.20, 0.3, seed=5),  # rests where the library's does
        _resting(500, 0.50 + DEFAULT_BAND + 0.1, 0.5, 0.0, seed=6),  # never within the band
    ])  # fmt: skip
    levels = log_rest_levels(x, rest)
    assert levels[0] == pytest.approx(0.10, abs=0.005)
    assert levels[1] == pytest.approx(0.95, abs=0.005)
    assert levels[2] == rest[2]


@pytest.fixture(scope="module")
def default_library() -> SkillLibrary:
    return SkillLibrary.load(default_library_path())


@pytest.mark.parametrize("skill", ["FLW", "FRW", "CORRIDOR", "AVOID", "SLALOM"])
def test_a_wall_followed_the_whole_log_is_not_taken_for_rest(default_library, skill):
    """The sample demonstrations come from the robot the default library was trained on: nothing to move.
    Their side sensors see a wall the whole log, within the band of rest, spread over many levels; taken
    for rest levels (the fullest bin without the pile rule) they split the corridor into a dozen segments."""
    stream = load_log(SAMPLES / "skills" / f"{skill}.csv")
    shifts = default_library.rest_shifts(resample(stream, default_library.params.rate_hz))
    assert np.abs(shifts).max() < 0.01
    assert [g.skill for g in analyse(stream, default_library).interpretations[0].segments] == [skill]


@pytest.mark.parametrize("log", ["l_demonstration", "slalom_demonstration"])
def test_another_robots_ambient_light_leaves_the_segments_as_they_were(default_library, log):
    """The sample logs with 100–200 counts of ambient light on six of their sensors segment as the logs
    themselves do; read as scaled, without the alignments, they do not (so this test can fail)."""
    stream = load_log(SAMPLES / f"{log}.csv")
    brighter = dataclasses.replace(stream, x=stream.x + AMBIENT)

    def segments(library: SkillLibrary, s) -> list[tuple[str, float]]:
        return [(g.skill, g.start_s) for g in analyse(s, library).interpretations[0].segments]

    assert default_library.rest_alignment == DEFAULT_BAND
    original, moved = segments(default_library, stream), segments(default_library, brighter)
    assert [k for k, _ in moved] == [k for k, _ in original]
    np.testing.assert_allclose([t for _, t in moved], [t for _, t in original], atol=0.5)
    unaligned = copy.copy(default_library)  # its in-sight levels still mapped (sight_alignment)
    unaligned.rest_alignment = None
    own = segments(unaligned, stream)  # the sample log's own levels are the library's (moved < 0.01)
    assert [k for k, _ in own] == [k for k, _ in original]
    np.testing.assert_allclose([t for _, t in own], [t for _, t in original], atol=0.5)
    unaligned.sight_alignment = None  # the in-sight map absorbs some of the light too: without both
    assert [k for k, _ in segments(unaligned, brighter)] != [k for k, _ in original]


def test_an_analysis_names_the_sensors_it_moved(default_library):
    stream = load_log(SAMPLES / "l_demonstration.csv")
    assert not any("rest levels" in w for w in analyse(stream, default_library).warnings)
    brighter = dataclasses.replace(stream, x=stream.x + AMBIENT)
    notes = [w for w in analyse(brighter, default_library).warnings if "rest levels" in w]
    assert len(notes) == 1
    named = {part.split()[0] for part in notes[0].split(": ", 1)[1].split(", ")}
    assert named == {"ir1", "ir2", "ir3", "ir4", "ir6", "ir7"}  # the six that got ambient light


def _members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {name: z.read(name) for name in z.namelist()}


def _rewritten(source: Path, target: Path, change) -> Path:
    members = _members(source)
    manifest = json.loads(members["manifest.json"])
    change(manifest)
    members["manifest.json"] = json.dumps(manifest).encode()
    with zipfile.ZipFile(target, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return target


def test_the_band_round_trips_and_a_library_without_it_reads_logs_as_scaled(default_library, tmp_path):
    saved = tmp_path / "aligned.brec"
    default_library.save(saved)
    assert SkillLibrary.load(saved).rest_alignment == DEFAULT_BAND
    older = SkillLibrary.load(_rewritten(saved, tmp_path / "older.brec", lambda m: m.pop("rest_alignment")))
    assert older.rest_alignment is None
    stream = load_log(SAMPLES / "l_demonstration.csv")
    brighter = dataclasses.replace(stream, x=stream.x + AMBIENT)
    plain = older.scaler.transform(brighter)[0].x  # its in-sight levels still mapped, from there
    np.testing.assert_array_equal(
        older.scale(brighter)[0].x, older.sight_alignment.aligned(plain, older.sensor_rest)
    )
    assert not np.array_equal(default_library.scale(brighter)[0].x, older.scale(brighter)[0].x)


@pytest.mark.parametrize("bad", [2.0, 0.0, -0.1, "wide", None, [0.3]])
def test_a_bad_band_is_refused_in_one_line(default_library, tmp_path, bad):
    saved = tmp_path / "aligned.brec"
    default_library.save(saved)
    path = _rewritten(saved, tmp_path / "bad.brec", lambda m: m.update({"rest_alignment": {"band": bad}}))
    with pytest.raises(LibraryError, match="rest_alignment") as err:
        SkillLibrary.load(path)
    assert "\n" not in str(err.value)
