"""`brec-inspect segment` as a user runs it: tables, the JSON contract written atomically, labels, and
one-line errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from conftest import REPO, SAMPLE_LOGS, assert_clean_error, assert_documents_close, run_cli

L_DEMO = SAMPLE_LOGS / "l_demonstration.csv"


def test_prints_segments_and_interpretations() -> None:
    result = run_cli("segment", L_DEMO)
    assert result.returncode == 0, result.stderr
    assert "Suggested segments" in result.stdout and "Interpretations (best first)" in result.stdout
    for skill in ("FLW", "FRW", "CORRIDOR"):
        assert skill in result.stdout


def test_writes_the_json_contract(tmp_path: Path) -> None:
    out = tmp_path / "out" / "l.segments.json"
    result = run_cli("segment", L_DEMO, "-o", out)
    assert result.returncode == 0, result.stderr
    assert result.stdout == ""  # the summary goes to stderr, so stdout can be piped
    data = json.loads(out.read_text())
    assert set(data) == {"log", "skills", "rate_hz", "time_s", "activity", "segments", "interpretations"}
    n = len(data["time_s"])
    assert set(data["activity"]) == {"beta", "aann", "s", "context", "combined"}
    assert all(len(v) == n for per_skill in data["activity"].values() for v in per_skill.values())
    assert data["interpretations"][0]["segments"] == data["segments"]
    assert [p.name for p in out.parent.iterdir()] == [out.name]  # no temporary file left behind


def test_the_json_is_what_the_python_api_returns(tmp_path: Path) -> None:
    import brec_inspect as bi

    out = tmp_path / "aann.json"
    assert run_cli("segment", L_DEMO, "--method", "aann", "-o", out).returncode == 0
    expected = json.loads(json.dumps(bi.analyse_log(L_DEMO, method="aann").to_json()))
    assert_documents_close(json.loads(out.read_text()), expected)


def test_labels_beside_the_log_are_carried(tmp_path: Path) -> None:
    from brec_inspect.labels.spans import LabelSet, Span
    from brec_inspect.labels.store import open_labels, save_labels

    log = tmp_path / "l.csv"
    shutil.copy(L_DEMO, log)
    save_labels(open_labels(log), LabelSet((Span(0.0, 10.0, "FLW", 0.5, name="left wall"),)))
    out = tmp_path / "l.json"
    result = run_cli("segment", log, "-o", out)
    assert result.returncode == 0, result.stderr
    first = json.loads(out.read_text())["segments"][0]
    assert first["label"] == "left wall"
    table = run_cli("segment", log)
    assert "left wall" in table.stdout


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--method", "gamma"), "--method"),
        (("--skills", "no_such.brec"), "no_such.brec"),
        (("--labels", "no_such.labels.json"), "no_such.labels.json"),
    ],
)
def test_bad_options_are_one_line_errors(args: tuple[str, ...], needle: str) -> None:
    assert_clean_error(run_cli("segment", L_DEMO, *args), needle)


def test_a_log_of_another_robot_is_refused_naming_the_channels(real_logs: Path) -> None:
    assert_clean_error(run_cli("segment", real_logs / "csv" / "epuck_IRsensors.csv"), "ir0")


def test_labels_of_a_changed_log_are_refused_until_relabel(tmp_path: Path) -> None:
    from brec_inspect.labels.spans import LabelSet, Span
    from brec_inspect.labels.store import open_labels, save_labels

    log = tmp_path / "l.csv"
    shutil.copy(L_DEMO, log)
    save_labels(open_labels(log), LabelSet((Span(0.0, 10.0, "FLW", 0.5, name="left wall"),)))
    lines = log.read_text().splitlines()
    last = lines[-1].split(",")
    lines.append(",".join([f"{float(last[0]) + 0.1:.3f}", *last[1:]]))  # one more sample: another sha256
    log.write_text("\n".join(lines) + "\n")
    assert_clean_error(run_cli("segment", log), "the log has changed since it was labeled", "--relabel")
    assert run_cli("label", log, "--relabel").returncode == 0
    result = run_cli("segment", log)
    assert result.returncode == 0, result.stderr
    assert "left wall" in result.stdout and "warning" not in result.stdout


def test_segment_on_the_cpu_imports_no_torch_matplotlib_or_rerun(tmp_path: Path) -> None:
    """Their imports were most of the command's start-up; scoring on the CPU needs none of them."""
    import subprocess
    import sys

    seen = tmp_path / "modules.json"
    code = (
        "import atexit, json, sys\n"
        "from brec_inspect.cli.main import run\n"
        "atexit.register(lambda: open(sys.argv[1], 'w').write(json.dumps(sorted(sys.modules))))\n"
        "run(sys.argv[2:])\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, seen, "segment", L_DEMO, "-o", tmp_path / "l.json"],
        capture_output=True, text=True, timeout=120, cwd=REPO,  # this checkout's code
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    modules = set(json.loads(seen.read_text()))
    assert "brec_inspect.models.beta" in modules and "numba" in modules  # it really scored the log
    heavy = {m.split(".")[0] for m in modules} & {"torch", "matplotlib", "rerun"}
    assert not heavy, heavy
