"""The scaler anchored at rest: counts that rise with nearness and ranges that fall with it both read 0 with
nothing in sight, it round-trips through a library file, and a tampered anchor is refused."""

from __future__ import annotations

import dataclasses
import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from brec_inspect.errors import BrecError, LibraryError
from brec_inspect.importers import load_log
from brec_inspect.models.library import SkillLibrary, TrainingParams
from brec_inspect.scaling import ChannelScaler, anchored, rest_anchor
from brec_inspect.stream import EventStream
from lab.simulator.ros_units import ranges_m

ROOT = Path(__file__).resolve().parents[1]
SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")


@pytest.fixture(scope="module")
def demos() -> dict[str, list[EventStream]]:
    return {s: [load_log(ROOT / "sample_logs" / "skills" / f"{s}.csv").slice(0, 1500)] for s in SKILLS}


def in_metres(stream: EventStream) -> EventStream:
    """The IR counts as a ROS driver's ranges (falling with nearness, a wide noisy floor near 0.06 m)."""
    return dataclasses.replace(stream, x=ranges_m(stream.x))


def test_counts_are_anchored_upwards_ranges_downwards_and_actions_not_at_all(demos):
    counts, metres = rest_anchor(demos), rest_anchor({k: [in_metres(s) for s in v] for k, v in demos.items()})
    n_x = len(demos["FLW"][0].sensor_names)
    assert np.all(counts[0, :n_x] == 1.0) and np.all(metres[0, :n_x] == -1.0)
    assert np.all(counts[0, n_x:] == 0.0) and np.all(metres[0, n_x:] == 0.0)
    assert np.all(counts[2, :n_x] > 0.0) and np.all(metres[2, :n_x] >= 0.0)


def test_with_nothing_in_sight_both_units_read_zero_and_rise_with_what_comes_into_sight(demos):
    streams = [s for v in demos.values() for s in v]
    metres = {k: [in_metres(s) for s in v] for k, v in demos.items()}
    by_counts = ChannelScaler.fit(streams, quantile=False, anchor=rest_anchor(demos))
    by_metres = ChannelScaler.fit(
        [s for v in metres.values() for s in v], quantile=False, anchor=rest_anchor(metres)
    )
    log = load_log(ROOT / "sample_logs" / "l_demonstration.csv")
    a = by_counts.transform(log)[0].x
    b = by_metres.transform(in_metres(log))[0].x
    far = log.x <= np.median(np.vstack([s.x for s in streams]), axis=0)  # at or below the rest level
    assert np.all(a[far] == 0.0) and np.mean(b[far] == 0.0) > 0.9
    near = log.x > 300  # a wall a few centimetres away
    assert np.all(a[near] > 0.2) and np.all(b[near] > 0.2)
    # nearer reads higher in both units
    for c in range(log.x.shape[1]):
        order = np.argsort(log.x[:, c], kind="stable")
        assert np.all(np.diff(a[order, c]) >= -1e-12)
        assert np.all(np.diff(b[order, c]) >= -1e-9)


def test_raw_values_undo_the_anchored_scaling_beyond_the_band(demos):
    streams = [s for v in demos.values() for s in v]
    scaler = ChannelScaler.fit(streams, quantile=False, anchor=rest_anchor(demos))
    events = np.vstack([s.events for s in streams])
    levels = scaler.scale_values(events)
    seen = levels > 0
    np.testing.assert_allclose(scaler.raw_values(levels)[seen], events[seen], rtol=1e-9, atol=1e-9)
    rest = scaler.anchor[1]
    np.testing.assert_array_equal(scaler.raw_values(np.zeros((1, len(rest))))[0, :8], rest[:8])


def test_anchored_leaves_unanchored_channels_as_they_are():
    events = np.array([[5.0, -3.0], [1.0, 7.0]])
    anchor = np.array([[1.0, 0.0], [2.0, 0.0], [1.0, 0.0]])
    np.testing.assert_array_equal(anchored(events, anchor), [[2.0, -3.0], [0.0, 7.0]])


def test_an_anchored_library_round_trips_through_its_file(demos, tmp_path):
    library = SkillLibrary.train(demos, TrainingParams(epochs=3), rest_anchoring=True)
    assert library.scaler.anchor is not None
    path = tmp_path / "anchored.brec"
    path.write_bytes(library.to_bytes())
    loaded = SkillLibrary.load(path)
    np.testing.assert_array_equal(loaded.scaler.anchor, library.scaler.anchor)
    probe = load_log(ROOT / "sample_logs" / "l_demonstration.csv").slice(0, 300)
    for method, levels in library.score(probe).items():
        np.testing.assert_array_equal(loaded.score(probe)[method], levels)
    assert loaded.to_bytes() == library.to_bytes()


@pytest.mark.parametrize(
    ("row", "value"), [(0, 2.0), (2, -1.0), (1, np.nan)], ids=["orientation 2", "negative band", "NaN rest"]
)
def test_a_tampered_anchor_is_refused_with_a_clear_message(demos, tmp_path, row, value):
    library = SkillLibrary.train(demos, TrainingParams(epochs=1), rest_anchoring=True)
    with zipfile.ZipFile(io.BytesIO(library.to_bytes())) as z:
        manifest = json.loads(z.read("manifest.json"))
        with np.load(io.BytesIO(z.read("arrays.npz")), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    arrays["scaler/anchor"][row, 0] = value
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path = tmp_path / "tampered.brec"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("manifest.json", json.dumps(manifest))
        z.writestr("arrays.npz", buffer.getvalue())
    with pytest.raises((LibraryError, BrecError), match=r"scaler's rest anchor|NaN|not finite"):
        SkillLibrary.load(path)


def test_the_ros_driver_units_of_our_simulator_fall_with_nearness_and_clip_at_max_range():
    from lab.simulator.ros_units import MAX_RANGE_M, body_twist

    counts = np.tile(np.array([[0.0], [15.0], [100.0], [500.0], [1023.0]]), (1, 8))
    metres = ranges_m(counts)
    assert np.all(np.diff(metres, axis=0) <= 0) and np.all(metres[0] == MAX_RANGE_M)
    assert np.all((metres > 0) & (metres <= MAX_RANGE_M))
    np.testing.assert_allclose(body_twist(np.array([[10.0, 10.0], [-5.0, 5.0]])),
                               [[0.08, 0.0], [0.0, 10 * 0.008 / 0.053]])  # fmt: skip
