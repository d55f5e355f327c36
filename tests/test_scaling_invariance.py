"""Units must not matter (with the quantile scaler): demonstrations and log in another unit, same segments."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from brec_inspect.analysis import analyse
from brec_inspect.importers import load_log
from brec_inspect.models.library import SkillLibrary, TrainingParams
from brec_inspect.stream import EventStream

ROOT = Path(__file__).resolve().parents[1]
SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")


def in_other_unit(stream: EventStream) -> EventStream:
    """The sensor channels through an increasing, nonlinear map with an offset (another sensor unit)."""
    return dataclasses.replace(stream, x=0.002 * (stream.x + 5.0) ** 1.3 + 40.0)


def test_a_monotone_change_of_sensor_unit_leaves_the_segments_unchanged():
    demos = {s: [load_log(ROOT / "sample_logs" / "skills" / f"{s}.csv").slice(0, 1500)] for s in SKILLS}
    log = load_log(ROOT / "sample_logs" / "l_demonstration.csv")
    params = TrainingParams(epochs=5)
    library = SkillLibrary.train(demos, params, quantile_scaling=True)
    changed = {s: [in_other_unit(d) for d in ds] for s, ds in demos.items()}
    other = SkillLibrary.train(changed, params, quantile_scaling=True)
    np.testing.assert_allclose(other.scale(in_other_unit(log))[0].x, library.scale(log)[0].x, atol=1e-3)
    found = analyse(log, library).segments
    again = analyse(in_other_unit(log), other).segments
    assert [s.skill for s in again] == [s.skill for s in found]
    assert np.allclose([s.start_s for s in again], [s.start_s for s in found], atol=0.5)
