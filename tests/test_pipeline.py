"""The one pipeline every command goes through: the same options reach every command, labels are read in
one place, and stages are reported to a progress hook."""

from __future__ import annotations

import json
from contextlib import contextmanager
from pathlib import Path

import pytest
from conftest import SAMPLE_LOGS, run_cli

from brec_inspect.errors import LabelsError
from brec_inspect.pipeline import DEFAULT_LIBRARY, analyse_log, read_user_labels

L_DEMO = SAMPLE_LOGS / "l_demonstration.csv"


@pytest.fixture(scope="module")
def log_with_a_gap(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The L-demonstration with 2 s of rows removed (from 10 s to 12 s)."""
    lines = L_DEMO.read_text().splitlines()
    kept = [lines[0]] + [ln for ln in lines[1:] if not 10.0 < float(ln.split(",")[0]) < 12.0]
    path = tmp_path_factory.mktemp("gap") / "gap.csv"
    path.write_text("\n".join(kept) + "\n")
    return path


@pytest.mark.parametrize("command", ["segment", "view"])
def test_max_gap_reaches_every_command(command: str, log_with_a_gap: Path, tmp_path: Path) -> None:
    extra = ["--save", str(tmp_path / "x.rrd")] if command == "view" else []
    default = run_cli(command, log_with_a_gap, *extra)
    assert default.returncode == 0, default.stderr
    assert "no new sample for" in default.stdout + default.stderr
    wide = run_cli(command, log_with_a_gap, *extra, "--max-gap", "5")
    assert wide.returncode == 0, wide.stderr
    assert "no new sample for" not in wide.stdout + wide.stderr


def test_stages_are_reported_in_order() -> None:
    seen: list[str] = []

    @contextmanager
    def progress(stage: str):
        seen.append(stage)
        yield

    result = analyse_log(L_DEMO, read_labels=False, progress=progress)
    assert seen == ["Reading the log", "Loading the skill library", "Scoring the skills and segmenting"]
    assert result.analysis.library.path == DEFAULT_LIBRARY
    assert len(result.stream.time_s) == len(result.analysis.time_s)


def test_labels_are_applied_and_unreadable_ones_become_a_note_only_when_not_strict(tmp_path: Path) -> None:
    log = tmp_path / "run.csv"
    log.write_bytes(L_DEMO.read_bytes())
    assert run_cli("label", log, "--rename", "1=first wall").returncode == 0
    labelled = analyse_log(log)
    assert labelled.labels.segments is not None
    assert labelled.analysis.segments[0].label == "first wall"

    (tmp_path / "run.csv.labels.json").write_text("{ not json")
    with pytest.raises(LabelsError, match=r"run\.csv\.labels\.json"):
        read_user_labels(log)
    lenient = read_user_labels(log, strict=False)
    assert lenient.segments is None
    assert lenient.notes and "labels not shown" in lenient.notes[0]


def test_segment_json_is_the_pipeline_result(tmp_path: Path) -> None:
    out = tmp_path / "l.json"
    assert run_cli("segment", L_DEMO, "-o", out).returncode == 0
    expected = json.loads(json.dumps(analyse_log(L_DEMO).analysis.to_json()))
    assert json.loads(out.read_text()) == expected
