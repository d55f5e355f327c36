"""A new robot starts from nothing: a 100 Hz arm log of 26 channels (no wheels) is labelled without any
skill library, trained from its labels at its own rate, calibrated, and segmented with what it learned."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from brec_inspect.models.library import SkillLibrary
from tests.conftest import run_cli

SKILLS = ("REACH", "WAVE", "PLACE")
RATE_HZ = 100.0


def arm_log(path: Path, order: list[str], seed: int, span_s: float = 8.0) -> Path:
    """An arm's log: 20 joint readings (sines of a skill's own frequency) and 6 torques (the skill's own
    map of the joints), one span of `span_s` per skill in `order`; its spans as a labels CSV beside it."""
    rng = np.random.default_rng(seed)
    n = int(span_s * RATE_HZ)
    maps = {k: np.random.default_rng(100 + i).normal(size=(20, 6)) / 4 for i, k in enumerate(SKILLS)}
    frequency = {"REACH": 0.3, "WAVE": 1.5, "PLACE": 0.7}
    rows, spans = [], []
    for i, skill in enumerate(order):
        t = np.arange(n) / RATE_HZ
        x = 0.5 + 0.4 * np.sin(2 * np.pi * frequency[skill] * t[:, None] + rng.uniform(0, 6.3, 20))
        x += rng.normal(0, 0.02, x.shape)
        y = np.tanh(x @ maps[skill]) + rng.normal(0, 0.02, (n, 6))
        rows.append(np.hstack([(i * n + np.arange(n))[:, None] / RATE_HZ, x, y]))
        spans.append(f"{i * span_s},{(i + 1) * span_s},{skill},")
    header = ",".join(["time", *(f"joint{j}" for j in range(20)), *(f"torque{j}" for j in range(6))])
    np.savetxt(path, np.vstack(rows), delimiter=",", header=header, comments="", fmt="%.5f")
    Path(f"{path}.spans.csv").write_text("start_s,end_s,name,note\n" + "\n".join(spans) + "\n")
    return path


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
