"""`brec-inspect label`: the scripted edits and the interactive session, run as a user runs them."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pexpect
import pytest
from conftest import REPO, assert_clean_error, run_cli

from brec_inspect.labels.spans import LabelSet
from brec_inspect.labels.store import labels_path_for, open_labels, save_labels
from brec_inspect.results import Segment

HEADER = "time,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right\n"


@pytest.fixture
def log(tmp_path: Path) -> Path:
    """A log whose labels file already holds four suggestions (so no skill library is needed)."""
    path = tmp_path / "run1.csv"
    path.write_text(HEADER + "".join(f"{k / 10:.1f},1,2,3,4,5,6,7,8,5,-5\n" for k in range(300)))
    suggestions = [
        Segment(0.0, 10.0, "FLW", 0.8),
        Segment(10.0, 18.0, "AVOID", 0.6),
        Segment(18.0, 22.0, "unknown", 0.0),
        Segment(22.0, 29.9, "FRW", 0.7),
    ]
    save_labels(open_labels(path), LabelSet.from_suggestions(suggestions))
    return path


def spans(log: Path) -> list[tuple]:
    return [(s.start_s, s.end_s, s.name) for s in open_labels(log).labels.spans]


def test_scripted_edits_apply_in_the_order_given(log):
    result = run_cli("label", log, "--split", "1@4.5", "--rename", "2=door", "--merge", "3-4", "--accept")
    assert result.returncode == 0, result.stderr
    assert "saved 4 labels (4 segments)" in result.stdout
    assert spans(log) == [(0.0, 4.5, "FLW"), (4.5, 10.0, "door"), (10.0, 22.0, "AVOID"), (22.0, 29.9, "FRW")]
    again = run_cli("label", log, "--rename", "1=wall", "--move-boundary", "1@6", "--list")
    assert again.returncode == 0, again.stderr
    assert spans(log)[:2] == [(0.0, 6.0, "wall"), (6.0, 10.0, "door")]
    assert "wall" in again.stdout and "door" in again.stdout and "AVOID" in again.stdout


def test_a_refused_edit_saves_nothing_and_says_why_in_one_line(log):
    before = labels_path_for(log).read_bytes()
    for args, needle in [
        (["--rename", "1=wall", "--split", "9@3"], "--split 9@3: there is no segment 9"),
        (["--split", "1@12.5"], "cannot split segment 1 at 12.5 s"),
        (["--rename", "2="], "a label name cannot be empty"),
        (["--merge", "4-5"], "no segment 5"),
        (["--delete", "7"], "no segment 7"),
        (["--undo"], "nothing to undo"),
    ]:
        result = run_cli("label", log, *args)
        assert_clean_error(result, needle, "nothing saved")
        assert labels_path_for(log).read_bytes() == before


def test_undo_after_restart_and_delete(log):
    assert run_cli("label", log, "--rename", "2=door").returncode == 0
    assert run_cli("label", log, "--delete", "1").returncode == 0
    assert spans(log)[0] == (10.0, 18.0, "door")
    assert run_cli("label", log, "--undo").returncode == 0  # a new process: the history is in the file
    assert spans(log)[:2] == [(0.0, 10.0, None), (10.0, 18.0, "door")]
    assert run_cli("label", log, "--undo").returncode == 0
    assert spans(log)[1] == (10.0, 18.0, None)
    interleaved = run_cli("label", log, "--rename", "1=a", "--undo", "--rename", "3=b", "--undo", "--undo")
    assert interleaved.returncode == 2 and "--undo: nothing to undo" in interleaved.stderr
    assert run_cli("label", log, "--rename", "1=a", "--undo", "--rename", "3=b").returncode == 0
    assert [s[2] for s in spans(log)] == [None, None, "b", None]


def test_csv_export_and_import_through_the_command(log, tmp_path):
    assert run_cli("label", log, "--accept", "--note", "2=slow here").returncode == 0
    out = tmp_path / "labels.csv"
    result = run_cli("label", log, "--export-csv", out)
    assert result.returncode == 0 and "wrote 3 labels" in result.stdout
    assert out.read_text().splitlines()[:3] == [
        "start_s,end_s,name,note",
        "0,10,FLW,",
        "10,18,AVOID,slow here",
    ]
    out.write_text(out.read_text().replace("10,18,AVOID", "10,18,passing the door").replace("0,10,FLW,", ""))
    assert run_cli("label", log, "--import-csv", out).returncode == 0
    assert spans(log) == [(0.0, 10.0, None), (10.0, 18.0, "passing the door"), (18.0, 22.0, None),
                          (22.0, 29.9, "FRW")]  # fmt: skip
    out.write_text("start_s,end_s,name\n0,12,wall\n11,20,door\n")
    assert_clean_error(run_cli("label", log, "--import-csv", out), "overlaps", "nothing imported")


def test_labels_of_a_changed_log_are_refused_until_relabel(log):
    stored = json.loads(labels_path_for(log).read_text())["log"]["sha256"]
    with log.open("a") as f:
        f.write("30.0,1,2,3,4,5,6,7,8,5,-5\n")
    assert_clean_error(
        run_cli("label", log, "--list"), "the log has changed since it was labeled", "--relabel"
    )
    assert_clean_error(run_cli("label", log, "--rename", "1=x"), "--relabel")
    assert_clean_error(run_cli("segment", log), "the log has changed since it was labeled")
    # Refused edits leave the file on the hash it was made on; --relabel binds it to the log as it is now.
    assert json.loads(labels_path_for(log).read_text())["log"]["sha256"] == stored
    result = run_cli("label", log, "--relabel", "--rename", "1=x")
    assert result.returncode == 0, result.stderr
    assert "now bound to" in result.stderr
    assert json.loads(labels_path_for(log).read_text())["log"]["sha256"] != stored
    assert run_cli("label", log, "--list").returncode == 0


def test_a_broken_labels_file_is_one_line(log):
    labels_path_for(log).write_text("{broken")
    assert_clean_error(run_cli("label", log, "--list"), "not valid JSON")


# --- the interactive session, typed into a terminal ---------------------------------------------------


def spawn(log: Path, *args: str) -> pexpect.spawn:
    env = {**os.environ, "NO_COLOR": "1", "COLUMNS": "120", "LINES": "50", "TERM": "xterm"}
    child = pexpect.spawn(
        sys.executable, ["-m", "brec_inspect", "label", str(log), *args], cwd=str(REPO), env=env,
        encoding="utf-8", timeout=60, dimensions=(50, 120),
    )  # fmt: skip
    child.expect("label> ")
    return child


def command(child: pexpect.spawn, line: str, expect: str = "label> ") -> str:
    child.sendline(line)
    child.expect(expect)
    return " ".join(child.before.split())  # the terminal wraps long lines


def quit_session(child: pexpect.spawn) -> int:
    """Quit the labeller and wait for it to end; its exit status."""
    child.sendline("quit")
    child.expect(pexpect.EOF)
    child.close()
    return child.exitstatus


def test_interactive_session_in_a_terminal(log):
    child = spawn(log)
    assert "FLW?" in child.before and "Type ? for help" in child.before
    assert "split N@SECONDS" in command(child, "?")
    assert "passing the door" in command(child, "rename 2 passing the door")
    assert "refused: cannot split segment 1 at 12 s" in command(child, "split 1@12")
    command(child, "s 1 4.5")
    assert "6 segments" not in command(child, "merge 3-4")
    shown = command(child, "undo")
    assert "5 segments" in shown and "(unsaved edits)" in shown
    assert "unknown command" in command(child, "frobnicate")
    command(child, "accept")
    assert "saved 4 labels" in command(child, "save")
    assert quit_session(child) == 0
    assert spans(log) == [(0.0, 4.5, "FLW"), (4.5, 10.0, "FLW"), (10.0, 18.0, "passing the door"),
                          (18.0, 22.0, None), (22.0, 29.9, "FRW")]  # fmt: skip


def test_quitting_with_unsaved_edits_asks_and_end_of_input_saves(log):
    child = spawn(log)
    command(child, "rename 1=wall")
    command(child, "quit", expect=r"save your edits to .* first\? \[y\]es/\[n\]o/\[c\]ancel: ")
    command(child, "c")  # back to the prompt, nothing lost
    command(child, "quit", expect=r"\[c\]ancel: ")
    child.sendline("n")
    child.expect(pexpect.EOF)
    assert spans(log)[0] == (0.0, 10.0, None)  # left without saving, as asked

    child = spawn(log)
    command(child, "rename 1=wall")
    child.sendeof()  # Ctrl-D: the edits are saved, not lost
    child.expect("saving your edits")
    child.expect(pexpect.EOF)
    assert spans(log)[0] == (0.0, 10.0, "wall")


def test_two_editors_the_later_save_is_refused_and_can_go_elsewhere(log, tmp_path):
    child = spawn(log)
    command(child, "rename 1=mine")
    assert run_cli("label", log, "--rename", "2=theirs").returncode == 0  # another editor saves first
    refused = command(child, "save")
    assert "not saved:" in refused and "changed on disk since it was loaded" in refused
    elsewhere = tmp_path / "mine.labels.json"
    assert f"saved 1 label to {elsewhere}" in command(child, f"save {elsewhere}")
    child.sendline("quit")
    child.expect(pexpect.EOF)
    assert spans(log)[:2] == [(0.0, 10.0, None), (10.0, 18.0, "theirs")]  # theirs kept, not overwritten
    assert json.loads(elsewhere.read_text())["segments"][0]["name"] == "mine"


@pytest.mark.parametrize("answer", ["y", "n"])
def test_the_interactive_labeller_asks_before_keeping_labels_of_a_changed_log(log, answer):
    stored = json.loads(labels_path_for(log).read_text())["log"]["sha256"]
    with log.open("a") as f:
        f.write("30.0,1,2,3,4,5,6,7,8,5,-5\n")
    env = {**os.environ, "NO_COLOR": "1", "COLUMNS": "120", "LINES": "50", "TERM": "xterm"}
    child = pexpect.spawn(
        sys.executable, ["-m", "brec_inspect", "label", str(log)], cwd=str(REPO), env=env,
        encoding="utf-8", timeout=60, dimensions=(50, 120),
    )  # fmt: skip
    child.expect("Keep these labels for the log as it is now")
    child.sendline(answer)
    if answer == "n":
        child.expect(pexpect.EOF)
        child.close()
        assert child.exitstatus == 2 and "--relabel" in " ".join(child.before.split())
        assert json.loads(labels_path_for(log).read_text())["log"]["sha256"] == stored
        return
    child.expect("label> ")
    command(child, "rename 1 wall")
    assert "saved" in command(child, "save")
    quit_session(child)
    assert json.loads(labels_path_for(log).read_text())["log"]["sha256"] != stored
