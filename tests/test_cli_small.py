"""Small things a user trips on in `--help` and in bad options: each checked through the real entry point
(`brec_inspect.cli.main.run`, the console script's function), in-process so that they stay quick."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import SAMPLE_LOGS

from brec_inspect.cli.main import run


def _run(args: list[str], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("COLUMNS", "160")
    with pytest.raises(SystemExit) as done:
        run(args)
    out = capsys.readouterr()
    return done.value.code, out.out, out.err


@pytest.mark.parametrize("command", ["segment", "view", "report", "label"])
def test_method_help_lists_its_choices(command, capsys, monkeypatch) -> None:
    code, out, _ = _run([command, "--help"], capsys, monkeypatch)
    assert code == 0
    line = next(ln for ln in out.splitlines() if ln.lstrip(" │").startswith("--method"))
    assert "[combined|beta|aann|s|context]" in line and "<str>" not in line


@pytest.mark.parametrize("command", ["segment", "label"])
def test_examples_stand_apart_from_the_description(command, capsys, monkeypatch) -> None:
    _, out, _ = _run([command, "--help"], capsys, monkeypatch)
    lines = [ln.strip(" │") for ln in out.splitlines()]
    k = lines.index("Examples")
    assert lines[k - 1].strip() == "", "'Examples' is glued onto the description"


def test_undo_is_shown_as_the_flag_it_is(capsys, monkeypatch) -> None:
    _, out, _ = _run(["label", "--help"], capsys, monkeypatch)
    line = next(ln for ln in out.splitlines() if ln.lstrip(" │").startswith("--undo"))
    assert "<int>" not in line and "default: 0" not in out.split("--undo")[1].split("--import-csv")[0]
    assert "--undo --undo" in " ".join(out.split("--undo", 1)[1].split("--import-csv")[0].split())


def test_wheel_base_help_does_not_claim_metres_only(capsys, monkeypatch) -> None:
    _, out, _ = _run(["info", "--help"], capsys, monkeypatch)
    text = " ".join(out.split("--wheel-base", 1)[1].split("--max-gap")[0].replace("│", " ").split())
    assert "length unit of the Twist's linear speed" in text and "/wheel_base" in text


def test_report_refuses_a_file_that_is_no_library(tmp_path: Path, capsys, monkeypatch) -> None:
    fake = tmp_path / "random.brec"
    fake.write_bytes(bytes(range(256)) * 20)
    log, out_dir = SAMPLE_LOGS / "l_demonstration.csv", tmp_path / "r"
    code, _, err = _run(
        ["report", str(log), "--skills", str(fake), "--out", str(out_dir)], capsys, monkeypatch
    )
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "random.brec" in lines[0] and "not a brec-inspect skill library" in lines[0]
    assert not out_dir.exists()


def test_info_on_a_csv_with_a_text_cell_prints_only_the_error(tmp_path: Path, capsys, monkeypatch) -> None:
    log = tmp_path / "text.csv"
    log.write_text("time,ir0,ir1,left,right\n0,1,2,3,4\n0.1,1,abc,3,4\n0.2,1,2,3,4\n")
    code, out, err = _run(["info", str(log)], capsys, monkeypatch)
    assert code == 2
    assert "numeric" not in out, "the table calls the column numeric before the error says it is not"
    assert "line 3" in err and "'ir1'" in err and "abc" in err
