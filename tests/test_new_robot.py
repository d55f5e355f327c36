"""A new robot starts from nothing: a 100 Hz arm log of 26 channels (no wheels) is labelled without any
skill library, trained from its labels at its own rate, calibrated, and segmented with what it learned."""

from __future__ import annotations

import json
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from brec_inspect.models.library import SkillLibrary
from tests.conftest import run_cli

SKILLS = ("REACH", "WAVE", "PLACE")
RATE_HZ = 100.0


def arm_log(path: Path, order: list[str], seed: int, span_s: float | Sequence[float] = 8.0) -> Path:
    """An arm's log: 20 joint readings (sines of a skill's own frequency) and 6 torques (the skill's own
    map of the joints), one span per skill in `order` (`span_s` long, or as long as its entry there); its
    spans as a labels CSV beside it."""
    rng = np.random.default_rng(seed)
    lengths = [
        round(d * RATE_HZ) for d in (span_s if isinstance(span_s, Sequence) else [span_s] * len(order))
    ]
    maps = {k: np.random.default_rng(100 + i).normal(size=(20, 6)) / 4 for i, k in enumerate(SKILLS)}
    frequency = {"REACH": 0.3, "WAVE": 1.5, "PLACE": 0.7}
    rows, spans, start = [], [], 0
    for skill, n in zip(order, lengths, strict=True):
        t = np.arange(n) / RATE_HZ
        x = 0.5 + 0.4 * np.sin(2 * np.pi * frequency[skill] * t[:, None] + rng.uniform(0, 6.3, 20))
        x += rng.normal(0, 0.02, x.shape)
        y = np.tanh(x @ maps[skill]) + rng.normal(0, 0.02, (n, 6))
        rows.append(np.hstack([(start + np.arange(n))[:, None] / RATE_HZ, x, y]))
        spans.append(f"{start / RATE_HZ:g},{(start + n) / RATE_HZ:g},{skill},")
        start += n
    header = ",".join(["time", *(f"joint{j}" for j in range(20)), *(f"torque{j}" for j in range(6))])
    np.savetxt(path, np.vstack(rows), delimiter=",", header=header, comments="", fmt="%.5f")
    Path(f"{path}.spans.csv").write_text("start_s,end_s,name,note\n" + "\n".join(spans) + "\n")
    return path


def truth_of(log: Path) -> list[tuple[float, float, str]]:
    """The spans `arm_log` wrote beside the log."""
    rows = Path(f"{log}.spans.csv").read_text().splitlines()[1:]
    return [(float(a), float(b), name) for a, b, name, _ in (row.split(",") for row in rows)]


@pytest.mark.slow
def test_an_arm_is_labelled_trained_calibrated_and_segmented_from_nothing(tmp_path) -> None:
    logs = [arm_log(tmp_path / "a.csv", ["REACH", "WAVE", "PLACE", "REACH"], 1),
            arm_log(tmp_path / "b.csv", ["WAVE", "PLACE", "REACH", "WAVE"], 2)]  # fmt: skip
    for log in logs:  # no library fits this robot: the user's own spans, channels chosen by hand
        done = run_cli("label", log, "--import-csv", f"{log}.spans.csv", "--sensors", "joint*",
                       "--actions", "torque*")  # fmt: skip
        assert done.returncode == 0, done.stderr
        remembered = json.loads(Path(f"{log}.labels.json").read_text())["log"]
        assert remembered["sensors"] == ["joint*"] and remembered["actions"] == ["torque*"]
    library = tmp_path / "arm.brec"
    done = run_cli("train", "--from-labels", *logs, "-o", library, "--epochs", "20", "-q", timeout=900)
    assert done.returncode == 0, done.stderr
    trained = SkillLibrary.load(library)
    assert trained.params.rate_hz == RATE_HZ  # the log's own rate, not the mobile robot's 10 Hz
    assert set(trained.skills) == set(SKILLS) and len(trained.channel_names) == 26
    calibrated = tmp_path / "arm_calibrated.brec"
    done = run_cli("calibrate", "-o", calibrated, "--skills", library, *logs, "-q", timeout=900)
    assert done.returncode == 0, done.stderr
    assert "boundaries ±0.8 s" in done.stdout  # a tenth of the 8-s spans, not the mobile robot's 2 s
    assert "calibrated on 2 labelled logs" in done.stdout
    assert SkillLibrary.load(calibrated).calibration is not None
    with zipfile.ZipFile(library) as a, zipfile.ZipFile(calibrated) as b:
        assert a.read("arrays.npz") == b.read("arrays.npz")
    shown = run_cli("segment", logs[0], "--skills", calibrated, "-o", tmp_path / "a.json")
    assert shown.returncode == 0, shown.stderr
    found = json.loads((tmp_path / "a.json").read_text())
    assert found["rate_hz"] == pytest.approx(RATE_HZ)
    assert [s["skill"] for s in found["segments"]] == ["REACH", "WAVE", "PLACE", "REACH"]
    assert [round(s["start_s"]) for s in found["segments"]] == [0, 8, 16, 24]


def label_from_the_proposal(log: Path) -> float:
    """`label --propose`, then each proposed span named as a user who knows the log would (after the skill
    it mostly covers); returns the proposal's boundary recall (±0.5 s)."""
    done = run_cli("label", log, "--sensors", "joint*", "--actions", "torque*", "--propose")
    assert done.returncode == 0, done.stderr
    proposed = json.loads(Path(f"{log}.labels.json").read_text())["segments"]
    truth = truth_of(log)
    renames = []
    for number, span in enumerate(proposed, start=1):
        overlap = {name: 0.0 for _, _, name in truth}
        for a, b, name in truth:
            overlap[name] += max(0.0, min(b, span["end_s"]) - max(a, span["start_s"]))
        renames += ["--rename", f"{number}={max(overlap, key=overlap.get)}"]
    named = run_cli("label", log, *renames)
    assert named.returncode == 0, named.stderr
    starts = [span["start_s"] for span in proposed[1:]]
    return float(np.mean([any(abs(s - a) <= 0.5 for s in starts) for a, _, _ in truth[1:]]))


def frame_accuracy(segments: list[dict], truth: list[tuple[float, float, str]]) -> float:
    t = np.arange(int(truth[-1][1] * RATE_HZ)) / RATE_HZ
    found, true = np.full(len(t), "", dtype=object), np.full(len(t), "", dtype=object)
    for s in segments:
        found[(t >= s["start_s"]) & (t < s["end_s"])] = s["skill"]
    for a, b, name in truth:
        true[(t >= a) & (t < b)] = name
    return float(np.mean(found == true))


@pytest.mark.slow
def test_an_arm_labelled_from_change_points_segments_a_log_it_never_saw(tmp_path) -> None:
    """Several minutes of a 100 Hz arm per log, spans of 10–20 s: labelled from the change-point proposal
    without any library, trained, calibrated on two logs, and a third segmented at 100 Hz."""
    rng = np.random.default_rng(11)
    logs = []
    for k, name in enumerate(("a", "b", "c")):
        order = [str(rng.choice(SKILLS))]
        while len(order) < 12:  # a new skill at every boundary
            order.append(str(rng.choice([skill for skill in SKILLS if skill != order[-1]])))
        logs.append(
            arm_log(tmp_path / f"{name}.csv", order, 20 + k, rng.uniform(10, 20, 12).round(2).tolist())
        )
    recall = [label_from_the_proposal(log) for log in logs[:2]]
    print(f"proposal's boundary recall (±0.5 s): {recall}")
    assert min(recall) >= 0.9
    library = tmp_path / "arm.brec"
    done = run_cli("train", "--from-labels", *logs[:2], "-o", library, "--epochs", "20", "-q", timeout=1200)
    assert done.returncode == 0, done.stderr
    assert "100 Hz" in done.stderr and "segmentation: scaled to the skills' demonstrations" in done.stderr
    trained = SkillLibrary.load(library)
    assert trained.params.rate_hz == RATE_HZ and trained.calibration is not None
    assert trained.calibration.params.min_duration_s < 3.0  # not the mobile robot's 3 s
    calibrated = tmp_path / "arm_calibrated.brec"
    done = run_cli("calibrate", "-o", calibrated, "--skills", library, *logs[:2], "-q", timeout=1200)
    assert done.returncode == 0, done.stderr
    assert "calibrated on 2 labelled logs" in done.stdout
    out = tmp_path / "c.json"
    shown = run_cli("segment", logs[2], "--skills", calibrated, "--sensors", "joint*", "--actions", "torque*",
                    "-o", out, timeout=600)  # fmt: skip
    assert shown.returncode == 0, shown.stderr
    found = json.loads(out.read_text())
    assert found["rate_hz"] == pytest.approx(RATE_HZ)
    accuracy = frame_accuracy(found["segments"], truth_of(logs[2]))
    print(f"frame accuracy on the unseen log: {accuracy:.3f}")
    assert accuracy >= 0.8
