"""Each log's in-sight sensor levels mapped onto the library's (brec_inspect/sight_alignment.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import rewritten_library as rewritten

from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.models.augment import falloff
from brec_inspect.models.library import SkillLibrary, default_library_path
from brec_inspect.sight_alignment import DEFAULT_FLOOR, SightAlignment, log_quantiles, sight_signal

REST = np.array([0.04, 0.05, 0.96])  # two counts that rise with nearness, a range that falls with it


def readings(seed: int = 0, n: int = 3000) -> np.ndarray:
    """Scaled readings that rest most of the time and see something, at spread levels, the rest."""
    rng = np.random.default_rng(seed)
    x = np.tile(REST, (n, 1)) + rng.normal(0.0, 0.005, (n, 3))
    seen = rng.random((n, 3)) < 0.4
    signal = rng.beta(2.0, 3.0, (n, 3))
    toward = np.where(REST < 0.5, 1.0 - REST, -REST)
    return np.clip(np.where(seen, REST + signal * toward, x), 0.0, 1.0)


def test_a_log_through_another_response_is_mapped_back_onto_the_library():
    library_x = readings(0)
    alignment = SightAlignment.learned(library_x, REST)
    assert alignment is not None
    log_x = readings(1)
    warped = falloff(log_x, REST, 1.8, 1.3)  # another sensor's falloff with distance
    before = np.abs(warped - log_x).mean()
    aligned = alignment.aligned(warped, REST)
    # three knots map a curve back piecewise linearly: closer, not exactly (and the warp's noise below
    # rest stays, as noise)
    assert np.abs(aligned - log_x).mean() < 0.6 * before
    own = log_quantiles(aligned, REST, alignment.levels, alignment.floor, alignment.min_values)
    assert own == pytest.approx(alignment.quantiles, abs=0.01)
    # every sensor's readings keep their order, and rest and the noise round it stay where they were
    for j in range(3):
        order = np.argsort(warped[:, j], kind="stable")
        assert np.all(np.diff(aligned[order, j]) >= -1e-12)
    quiet = sight_signal(warped, REST)[2] <= DEFAULT_FLOOR
    assert np.array_equal(aligned[quiet], warped[quiet])


def test_a_log_that_sees_too_little_is_left_as_it_is():
    alignment = SightAlignment.learned(readings(0), REST)
    few = readings(2, n=200)  # about 240 readings in sight, fewer than min_values
    assert alignment.aligned(few, REST) is few
    resting = np.tile(REST, (5000, 1))
    assert SightAlignment.learned(resting, REST) is None


def test_bad_settings_are_refused():
    good = {"levels": [0.25, 0.5, 0.75], "quantiles": [0.2, 0.3, 0.5], "floor": 0.05, "min_values": 300}
    assert SightAlignment.from_dict(good).to_dict() == good
    for bad in (
        {**good, "quantiles": [0.3, 0.2, 0.5]},
        {**good, "quantiles": [0.2, 0.3]},
        {**good, "levels": [0.0, 0.5, 0.75]},
        {**good, "quantiles": [0.01, 0.3, 0.5]},  # below the floor
        {**good, "quantiles": [0.2, 0.3, 1.0]},
        {**good, "min_values": 0},
        {**good, "min_values": 2.5},
        {**good, "floor": "low"},
        {**good, "extra": 1},
        [0.2, 0.3],
    ):
        with pytest.raises(BrecError):
            SightAlignment.from_dict(bad)


def test_the_default_library_aligns_in_sight_levels_and_round_trips(tmp_path: Path):
    library = SkillLibrary.load(default_library_path())
    assert library.sight_alignment is not None and library.sensor_rest is not None
    library.save(tmp_path / "again.brec")
    assert SkillLibrary.load(tmp_path / "again.brec").sight_alignment == library.sight_alignment
    assert library.reading_logs_as_scaled().sight_alignment is None


def test_a_library_written_before_the_sight_alignment_loads_and_reads_levels_as_they_are(tmp_path: Path):
    older = rewritten(default_library_path(), tmp_path / "older.brec", lambda m: m.pop("sight_alignment"))
    library = SkillLibrary.load(older)
    assert library.sight_alignment is None
    shipped = SkillLibrary.load(default_library_path())
    x = readings(3, n=2000)[:, [0, 1, 2, 0, 1, 2, 0, 1]][:, : len(shipped.sensor_names)]
    assert np.array_equal(shipped.reading_logs_as_scaled().sight_alignment is None, True)
    aligned = shipped.sight_alignment.aligned(x, shipped.sensor_rest)
    assert not np.allclose(aligned, x)


def test_a_bad_sight_alignment_in_a_file_is_refused_in_one_line(tmp_path: Path):
    def bad_quantiles(manifest: dict) -> None:
        manifest["sight_alignment"]["quantiles"] = [0.5, 0.4, 0.3]

    bad = rewritten(default_library_path(), tmp_path / "bad.brec", bad_quantiles)
    with pytest.raises(LibraryError, match="bad manifest: sight alignment quantiles") as err:
        SkillLibrary.load(bad)
    assert "\n" not in str(err.value)
