"""Labelling a robot no skill library knows: change-point proposals (`label --propose`), one span over the
whole log where the library does not fit, the clock a CSV without time was labelled on, and the
segmentation a new library derives from its demonstrations."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_clean_error, run_cli

from brec_inspect.labels.proposal import propose
from brec_inspect.labels.store import open_labels
from brec_inspect.segmentation import SegmentationParams
from brec_inspect.segmentation.calibration import scaled_to_demonstrations
from brec_inspect.segmentation.grid import param_candidates
from brec_inspect.stream import EventStream, StreamSource


def stream_of(x: np.ndarray, y: np.ndarray, rate_hz: float) -> EventStream:
    return EventStream(
        np.arange(len(x)) / rate_hz, x, y, tuple(f"s{i}" for i in range(x.shape[1])),
        tuple(f"a{i}" for i in range(y.shape[1])), StreamSource("made.csv", "test"),
    )  # fmt: skip


def piecewise(lengths: list[int], rate_hz: float, seed: int, channels: int = 8) -> tuple[EventStream, list]:
    """Sensor levels that jump at known samples, noisy actions that do not: (stream, true boundaries in s)."""
    rng = np.random.default_rng(seed)
    levels = rng.normal(0, 1, (len(lengths), channels))
    x = np.vstack([np.repeat(levels[i][None], n, axis=0) for i, n in enumerate(lengths)])
    x += rng.normal(0, 0.3, x.shape)
    y = rng.normal(0, 0.3, (len(x), 2))
    return stream_of(x, y, rate_hz), list(np.cumsum(lengths)[:-1] / rate_hz)


def matched(found, truth, tolerance_s: float) -> int:
    return sum(any(abs(f - b) <= tolerance_s for f in found) for b in truth)


@pytest.mark.parametrize("rate_hz", [10.0, 100.0])
def test_the_boundaries_of_an_obvious_piecewise_log_are_found(rate_hz):
    lengths = [int(rate_hz * s) for s in (30, 20, 45, 25, 35, 30)]
    stream, truth = piecewise(lengths, rate_hz, seed=int(rate_hz))
    found = propose(stream).boundaries_s
    assert matched(found, truth, 1.0) == len(truth)  # recall 1 within ±1 s
    assert len(found) == len(truth)  # and nothing else


@pytest.mark.parametrize(("rate_hz", "n", "channels"), [(10.0, 3000, 4), (100.0, 60000, 26)])
def test_a_stationary_log_stays_one_span(rate_hz, n, channels):
    rng = np.random.default_rng(7)
    x = rng.normal(0, 1, (n, channels))
    x[rng.integers(0, n, 20), 0] = 50.0  # glitches: robust scaling and clipping keep them from cutting
    x[rng.integers(0, n, 5), 1] = np.nan  # and a reading that is not a number
    y = rng.standard_t(3, (n, 2))
    assert len(propose(stream_of(x, y, rate_hz)).boundaries_s) <= 1


def test_a_long_log_is_searched_on_blocks_and_the_shortest_span_follows_the_rate():
    lengths = [12_500] * 8  # 100,000 samples at 100 Hz
    stream, truth = piecewise(lengths, 100.0, seed=3, channels=26)
    proposal = propose(stream)
    assert proposal.block_samples > 1 and stream.n_samples / proposal.block_samples <= 2000
    assert matched(proposal.boundaries_s, truth, 1.0) == len(truth)
    short, _ = piecewise([300, 300], 10.0, seed=1)
    fast, _ = piecewise([3000, 3000], 100.0, seed=1)
    assert propose(fast).min_span_s == pytest.approx(propose(short).min_span_s / 10)  # samples, not seconds


def test_a_log_too_short_to_propose_from_is_refused():
    short, _ = piecewise([20, 20], 10.0, seed=1)
    with pytest.raises(Exception, match="proposing spans needs at least"):
        propose(short)


ARM_HEADER = ",".join(["time", *(f"joint{j}" for j in range(20)), *(f"torque{j}" for j in range(6))])


def arm_csv(path: Path, seconds: float = 40.0, time_column: bool = True) -> Path:
    """A 100 Hz arm log whose posture jumps every 10 s (26 channels, no wheels)."""
    rng = np.random.default_rng(5)
    n = int(seconds * 100)
    posture = np.repeat(rng.normal(0, 1, (int(seconds // 10), 26)), 1000, axis=0)[:n]
    values = posture + rng.normal(0, 0.05, (n, 26))
    columns = [np.arange(n)[:, None] / 100.0, values] if time_column else [values]
    header = ARM_HEADER if time_column else ARM_HEADER.removeprefix("time,")
    np.savetxt(path, np.hstack(columns), delimiter=",", header=header, comments="", fmt="%.4f")
    return path


def test_a_log_no_library_fits_starts_from_one_span_and_is_labelled_by_hand(tmp_path):
    log = arm_csv(tmp_path / "arm.csv")
    listed = run_cli("label", log, "--list")
    assert listed.returncode == 0, listed.stderr
    notes = [line for line in listed.stderr.splitlines() if line.strip()]
    assert len(notes) == 1 and "do not fit the skill library" in notes[0] and "one unnamed span" in notes[0]
    assert "0.00   40.00" in listed.stdout  # one span, the whole log
    edited = run_cli("label", log, "--sensors", "joint*", "--actions", "torque*", "--split", "1@10",
                     "--rename", "1=REACH", "--rename", "2=WAVE")  # fmt: skip
    assert edited.returncode == 0, edited.stderr
    spans = [(s.start_s, s.end_s, s.name) for s in open_labels(log).labels.spans]
    assert spans == [(0.0, 10.0, "REACH"), (10.0, 40.0, "WAVE")]


def test_a_log_no_library_fits_is_labelled_in_the_interactive_session(tmp_path):
    from test_labels_cli import command, quit_session, spawn

    log = arm_csv(tmp_path / "arm.csv")
    child = spawn(log, "--sensors", "joint*", "--actions", "torque*")
    assert "one unnamed span over the whole log" in " ".join(child.before.split())
    command(child, "split 1@10")
    command(child, "rename 1=REACH")
    assert "saved 1 label" in command(child, "save")
    assert quit_session(child) == 0
    spans = [(s.start_s, s.end_s, s.name) for s in open_labels(log).labels.spans]
    assert spans == [(0.0, 10.0, "REACH"), (10.0, 40.0, None)]


def test_propose_cuts_the_log_where_its_channels_change(tmp_path):
    log = arm_csv(tmp_path / "arm.csv")
    done = run_cli("label", log, "--sensors", "joint*", "--actions", "torque*", "--propose", "--list")
    assert done.returncode == 0, done.stderr
    assert "proposed 4 spans at change points of the log's 26 channels (100 Hz" in done.stderr
    starts = [s.start_s for s in open_labels(log).labels.spans]
    assert [round(s) for s in starts] == [0, 10, 20, 30]
    named = run_cli("label", log, "--rename", "2=WAVE")  # the proposal was saved: numbers stay
    assert named.returncode == 0, named.stderr
    again = run_cli("label", log, "--propose")  # named spans stay, the others are proposed afresh
    assert again.returncode == 0, again.stderr
    assert [s.name for s in open_labels(log).labels.spans] == [None, "WAVE", None, None]
    assert_clean_error(run_cli("label", log, "--propose", "--suggest"), "--propose needs no skill library")


def test_the_clock_of_a_csv_without_time_is_remembered_for_training(tmp_path):
    log = arm_csv(tmp_path / "arm.csv", time_column=False)
    done = run_cli("label", log, "--sensors", "joint*", "--actions", "torque*", "--rate", "100",
                   "--propose")  # fmt: skip
    assert done.returncode == 0, done.stderr
    remembered = json.loads(Path(f"{log}.labels.json").read_text())["log"]
    assert remembered["rate_hz"] == 100.0
    assert [round(s.end_s) for s in open_labels(log).labels.spans] == [10, 20, 30, 40]  # seconds at 100 Hz
    bad = Path(f"{log}.labels.json")
    bad.write_text(bad.read_text().replace('"rate_hz": 100.0', '"rate_hz": -1'))
    assert_clean_error(run_cli("label", log, "--list"), '"rate_hz" must be in')


def test_a_library_of_short_skills_scales_the_default_segmentation():
    scaled = scaled_to_demonstrations([8.0, 8.0, 6.0, 12.0])
    defaults = SegmentationParams()
    assert scaled is not None and not scaled.logs
    assert scaled.params.min_duration_s == pytest.approx(defaults.min_duration_s * 8 / 30)
    assert scaled.params.lead_in_s == pytest.approx(defaults.lead_in_s * 8 / 30)
    assert scaled.params.unknown_level == defaults.unknown_level  # not a time: unchanged
    assert "scaled to the skills' demonstrations" in scaled.describe()
    assert scaled_to_demonstrations([2.0, 20.0, 20.0]).params.min_duration_s == pytest.approx(0.5)
    assert scaled_to_demonstrations([30.0, 45.0]) is None  # as long as the defaults': kept as they are
    # the calibration grid starts from such a library without scaling it twice
    grid = param_candidates(scaled.params, None, 8.0)
    assert {p.lead_in_min_evidence_s for p in grid} == {defaults.lead_in_min_evidence_s * 8 / 30}
