"""The labels file: format, undo after a restart, two editors, a changed log, and a writer killed mid-save."""

from __future__ import annotations

import json
import multiprocessing
import os
import random
import signal
import time
from pathlib import Path

import pytest

from brec_inspect.errors import LabelsError
from brec_inspect.labels import edits
from brec_inspect.labels.spans import LabelSet, Span
from brec_inspect.labels.store import (
    SCHEMA_VERSION,
    labels_path_for,
    labels_to_text,
    open_labels,
    read_labels,
    relabel,
    save_labels,
    save_labels_as,
)
from brec_inspect.results import Segment

HEADER = "time,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right\n"


@pytest.fixture
def log(tmp_path: Path) -> Path:
    path = tmp_path / "run1.csv"
    path.write_text(HEADER + "".join(f"{k / 10:.1f},1,2,3,4,5,6,7,8,5,-5\n" for k in range(300)))
    return path


def suggestions() -> LabelSet:
    return LabelSet.from_suggestions(
        [
            Segment(0.0, 10.0, "FLW", 0.81234),
            Segment(10.0, 18.0, "AVOID", 0.6),
            Segment(18.0, 29.9, "FRW", 0.7),
        ]
    )


def test_labels_path_is_a_sidecar_beside_the_log(tmp_path):
    assert labels_path_for(tmp_path / "run1.csv") == tmp_path / "run1.csv.labels.json"
    assert labels_path_for(tmp_path / "bag_folder") == tmp_path / "bag_folder.labels.json"


def test_file_is_versioned_sorted_indented_and_names_the_log(log):
    labels_file = open_labels(log)
    assert not labels_file.exists and read_labels(log) is None
    save_labels(labels_file, edits.rename(suggestions(), 2, "door"))
    text = labels_path_for(log).read_text()
    document = json.loads(text)
    assert document["schema"] == "brec-inspect/labels" and document["version"] == SCHEMA_VERSION
    assert document["log"] == {"path": "run1.csv", "sha256": labels_file.log.sha256}
    assert len(document["log"]["sha256"]) == 64
    assert document["segments"][1] == {
        "start_s": 10.0, "end_s": 18.0, "name": "door", "skill": "AVOID", "score": 0.6, "note": "",
    }  # fmt: skip
    assert document["segments"][0]["name"] is None and document["segments"][0]["score"] == 0.8123
    assert text == json.dumps(document, indent=2, sort_keys=True, ensure_ascii=False) + "\n"
    assert read_labels(log) == (Segment(10.0, 18.0, "AVOID", 0.6, label="door"),)


def test_undo_works_after_a_restart(log):
    labels_file = open_labels(log)
    first = edits.rename(suggestions(), 1, "wall")
    second = edits.split(first, 1, 5.0)
    save_labels(labels_file, second)
    reopened = open_labels(log)  # a new process would see exactly this
    assert reopened.labels == second
    assert [e.description for e in reopened.labels.history] == ["rename 1=wall", "split 1@5"]
    undone = edits.undo(reopened.labels)
    assert undone == first
    save_labels(reopened, undone)
    assert edits.undo(open_labels(log).labels).spans == suggestions().spans


def test_previous_version_is_kept_as_bak(log):
    labels_file = save_labels(open_labels(log), edits.rename(suggestions(), 1, "first"))
    old_text = labels_path_for(log).read_text()
    save_labels(labels_file, edits.rename(labels_file.labels, 1, "second"))
    assert Path(str(labels_path_for(log)) + ".bak").read_text() == old_text


def test_two_editors_the_second_save_is_refused_and_nothing_is_lost(log):
    alice = open_labels(log)
    bob = open_labels(log)
    alice = save_labels(alice, edits.rename(suggestions(), 1, "alice's name"))
    alice_text = labels_path_for(log).read_text()
    with pytest.raises(
        LabelsError, match=r"created on disk since it was loaded .another editor.*not overwriting"
    ):
        save_labels(bob, edits.rename(suggestions(), 1, "bob's name"))
    assert labels_path_for(log).read_text() == alice_text
    carol = open_labels(log)
    save_labels(alice, edits.rename(alice.labels, 2, "alice again"))  # alice's own file: she may save again
    with pytest.raises(LabelsError, match="changed on disk since it was loaded"):
        save_labels(carol, edits.rename(carol.labels, 3, "carol's"))
    saved_elsewhere = save_labels_as(
        carol, edits.rename(carol.labels, 3, "carol's"), log.parent / "carol.json"
    )
    assert read_labels(log, saved_elsewhere.path)[-1].label == "carol's"
    assert [s.label for s in read_labels(log)] == ["alice's name", "alice again"]
    with pytest.raises(LabelsError, match="already exists"):
        save_labels_as(carol, carol.labels, log.parent / "carol.json")


def test_a_deleted_labels_file_is_not_silently_recreated(log):
    labels_file = save_labels(open_labels(log), edits.accept(suggestions()))
    labels_path_for(log).unlink()
    with pytest.raises(LabelsError, match="was deleted on disk"):
        save_labels(labels_file, edits.rename(labels_file.labels, 1, "x"))


def test_labels_of_a_changed_log_are_refused_until_relabeled(log):
    save_labels(open_labels(log), edits.accept(suggestions()))
    assert open_labels(log).log_warning() is None
    original_hash = json.loads(labels_path_for(log).read_text())["log"]["sha256"]
    with log.open("a") as f:
        f.write("30.0,1,2,3,4,5,6,7,8,5,-5\n")
    reopened = open_labels(log)
    assert reopened.log_changed
    assert "the log has changed since it was labeled" in reopened.log_warning()
    with pytest.raises(LabelsError, match=r"run1.csv: the log has changed since it was labeled.*--relabel"):
        read_labels(log)
    with pytest.raises(LabelsError, match="--relabel"):
        save_labels(reopened, edits.rename(reopened.labels, 1, "x"))
    assert json.loads(labels_path_for(log).read_text())["log"]["sha256"] == original_hash
    rebound = save_labels(relabel(reopened), edits.rename(reopened.labels, 1, "x"))
    assert (
        json.loads(labels_path_for(log).read_text())["log"]["sha256"] == rebound.log.sha256 != original_hash
    )
    assert len(read_labels(log)) == 3


def test_labels_file_may_live_elsewhere_and_points_back_to_the_log(log, tmp_path):
    elsewhere = tmp_path / "labels" / "mine.json"
    save_labels(open_labels(log, elsewhere), edits.accept(suggestions()))
    assert json.loads(elsewhere.read_text())["log"]["path"] == os.path.join("..", "run1.csv")
    assert not labels_path_for(log).exists()
    assert len(read_labels(log, elsewhere)) == 3


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{not json", "not valid JSON at line 1 column 2"),
        ('{"segments": []}', "not a brec-inspect labels file"),
        ('{"schema": "brec-inspect/labels", "version": 99}', "newer brec-inspect .labels version 99"),
        ('{"schema": "brec-inspect/labels", "version": 1, "log": {}}', "must hold the log's"),
    ],
)
def test_broken_labels_files_are_refused_with_one_line(log, content, message):
    labels_path_for(log).write_text(content)
    with pytest.raises(LabelsError, match=message) as err:
        open_labels(log)
    assert "\n" not in str(err.value) and str(labels_path_for(log)) in str(err.value)


def test_overlapping_or_bad_segments_in_a_file_are_refused(log):
    text = labels_to_text(open_labels(log).log, suggestions())
    document = json.loads(text)
    document["segments"][1]["start_s"] = 9.0
    labels_path_for(log).write_text(json.dumps(document))
    with pytest.raises(LabelsError, match=r"segments: segment 2 \(9–18 s\) overlaps segment 1"):
        open_labels(log)
    document["segments"][1]["start_s"] = "ten"
    labels_path_for(log).write_text(json.dumps(document))
    with pytest.raises(LabelsError, match="segments 2: start_s, end_s and score must be numbers"):
        open_labels(log)
    document["segments"][1].update(start_s=10.0, name="")
    labels_path_for(log).write_text(json.dumps(document))
    with pytest.raises(LabelsError, match="segments 2: a label name cannot be empty"):
        open_labels(log)


def _racer(log: str, name: str, go, results) -> None:
    labels_file = open_labels(log)
    go.wait()
    try:
        save_labels(labels_file, edits.rename(labels_file.labels, 1, name))
        results.put(("saved", name))
    except LabelsError:
        results.put(("refused", name))
    except Exception as err:  # reported, so the test fails at once instead of waiting for the queue
        results.put(("crashed", f"{name}: {err!r}"))


def test_editors_saving_at_the_same_moment_exactly_one_wins(log):
    save_labels(open_labels(log), suggestions())
    context = multiprocessing.get_context("fork")
    go, results = context.Event(), context.Queue()
    racers = [context.Process(target=_racer, args=(str(log), f"editor {k}", go, results)) for k in range(6)]
    for racer in racers:
        racer.start()
    time.sleep(0.3)  # all have loaded the same version
    go.set()
    outcomes = [results.get(timeout=30) for _ in racers]
    for racer in racers:
        racer.join(10)
    winners = [name for outcome, name in outcomes if outcome == "saved"]
    assert len(winners) == 1, outcomes
    assert open_labels(log).labels.spans[0].name == winners[0]


# --- a writer killed mid-save -------------------------------------------------------------------------


def _big_version(tag: str, n: int = 200) -> LabelSet:
    """Label sets large enough (half a MB of JSON, mostly notes) that writing takes a good part of each save,
    so that many of the random kills land inside a write."""
    spans = tuple(
        Span(k * 0.1, (k + 1) * 0.1, "FLW", 0.5, name=f"{tag} {k}", note=f"{tag}{k} " * 500) for k in range(n)
    )
    return LabelSet(spans)


def _writer(log: str, versions: dict[str, LabelSet]) -> None:
    """Save version A, B, A, B, ... as fast as it can, as an editor that saves after every edit does."""
    current = open_labels(log)
    while True:
        name = "B" if current.labels.spans[0].name.startswith("A") else "A"
        current = save_labels(current, versions[name])


KILL_ROUNDS = 200


def _temporaries(path: Path) -> list[Path]:
    return list(path.parent.glob(f".{path.name}*.tmp"))


def test_a_writer_killed_at_random_moments_leaves_old_or_new_whole(log):
    """200 writers killed at random moments; after each, the file and its backup are whole versions, and
    the next save (another editor's) leaves no temporary file behind."""
    versions = {"A": _big_version("A"), "B": _big_version("B")}
    texts = {labels_to_text(open_labels(log).log, v) for v in versions.values()}
    save_labels(open_labels(log), versions["A"])
    path = labels_path_for(log)
    bak = Path(str(path) + ".bak")
    context = multiprocessing.get_context("fork")  # the child starts in milliseconds, modules already loaded
    rng = random.Random(7)
    # The kills fall anywhere in the writer's first few saves, however loaded the machine is: the window
    # is measured here, as the time to open the file and save it twice.
    started = time.monotonic()
    save_labels(save_labels(open_labels(log), versions["B"]), versions["A"])
    window_s = time.monotonic() - started
    killed_mid_write, seen, backup_was_current = 0, set(), 0
    for _ in range(KILL_ROUNDS):
        writer = context.Process(target=_writer, args=(str(log), versions), daemon=True)
        writer.start()
        time.sleep(rng.uniform(0.0, 2.0 * window_s))
        os.kill(writer.pid, signal.SIGKILL)
        writer.join(5)
        assert writer.exitcode == -signal.SIGKILL
        killed_mid_write += bool(_temporaries(path))  # a save was cut short
        on_disk = path.read_text()
        assert on_disk in texts, "the labels file is neither the old nor the new version"
        seen.add(json.loads(on_disk)["segments"][0]["name"][0])
        if bak.exists():
            assert bak.read_text() in texts, "the backup is not a whole version"
            backup_was_current += os.path.samefile(path, bak)  # killed between the backup and the rename
        current = open_labels(log)
        assert current.labels in versions.values()
        save_labels(current, current.labels)  # the next editor's save
        assert not _temporaries(path), f"a save after a killed writer left {_temporaries(path)}"
    print(f"{killed_mid_write} of {KILL_ROUNDS} kills landed inside a save, {backup_was_current} after the "
          "backup and before the rename")  # fmt: skip
    assert seen == {"A", "B"}, "the writer never got a save done: the test proves nothing"
    assert killed_mid_write > 0, "no kill landed inside a save: the test proves nothing"


def test_a_backup_that_already_is_the_file_leaves_no_temporary(log):
    """A writer killed after the backup and before its rename leaves `.bak` as a second link of the file;
    renaming another link over it does nothing on POSIX, so the save must not leave its link behind."""
    save_labels(open_labels(log), suggestions())
    path = labels_path_for(log)
    bak = Path(str(path) + ".bak")
    bak.unlink(missing_ok=True)
    os.link(path, bak)
    before = path.read_text()
    saved = save_labels(open_labels(log), edits.rename(open_labels(log).labels, 1, "door"))
    assert not _temporaries(path), _temporaries(path)
    assert bak.read_text() == before and not os.path.samefile(path, bak)
    assert open_labels(log).labels == saved.labels
