"""Damaged logs in every format (Khepera CSV, ROS1 bag, ROS2 mcap and .db3 bags, JSON MCAP): cut, flipped
and overwritten bytes, and format-aware damage (lab/damage.py: CSV cells, headers, time columns and
encodings; bag and MCAP records, CDR payloads, sqlite rows, metadata.yaml). Every variant must end in a
valid event stream or a one-line BrecError (exit 2 on the command line), never another exception, never a
hang.

The files are the sample copies' format, written by lab/write_ros.py from the simulator's
L-demonstration, shortened to 40 samples so that hundreds of variants run in seconds.
"""

from __future__ import annotations

import shutil
import signal
import sqlite3
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import CliResult, assert_clean_error

from brec_inspect.errors import BrecError
from brec_inspect.importers import ImportOptions, describe_log, load_log
from lab import damage, forked_cli, write_ros
from lab.simulator import simulate_l_demonstration

VARIANTS_PER_FORMAT = 75
CASE_LIMIT_S = 5.0
"""CPU seconds one case may take (ITIMER_PROF): a case that loops uses CPU, while a machine busy with
other work only stretches the wall time of a case that takes a fraction of a second."""
SEED = 20240101


class _Hang(Exception):
    pass


@pytest.fixture(scope="module", autouse=True)
def _pipeline_loaded() -> None:
    """torch, the recognizers and the pipeline imported once, so every forked `segment` starts warm."""
    import brec_inspect.pipeline  # noqa: F401


def run_cli(*args: str | Path) -> CliResult:
    """`brec-inspect ARGS` through the real entry point (its error mapping and exit codes), forked from
    this process (lab/forked_cli) instead of a new interpreter, which would start torch again each time."""
    outcome = forked_cli.run_cli([str(a) for a in args], limit_s=120)
    return CliResult(outcome.exit_code, "", outcome.stderr)


def _notes(result: CliResult) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.startswith("brec-inspect: note:")]


def _alarm(signum, frame):
    raise _Hang()


@pytest.fixture(scope="module")
def originals(tmp_path_factory) -> dict[str, Path]:
    run = simulate_l_demonstration()
    n = 40
    out = tmp_path_factory.mktemp("fuzz_originals")
    paths = write_ros.write_ros_copies(out, "l", run.time_s[:n], run.ir[:n], run.wheels[:n], run.pose[:n])
    return dict(zip(write_ros.FORMATS, paths, strict=True))


def _target(path: Path) -> Path:
    """The file whose bytes are damaged: the file itself, or a bag folder's storage file."""
    if path.is_dir():
        return next(p for p in sorted(path.iterdir()) if p.suffix in (".mcap", ".db3"))
    return path


def test_damaged_files_end_in_a_stream_or_a_clear_error(originals, tmp_path):
    rng = np.random.default_rng(SEED)
    outcomes = {"stream": 0, "error": 0}
    failures = []
    slowest = 0.0
    previous = signal.signal(signal.SIGPROF, _alarm)
    started = time.perf_counter()
    try:
        for fmt, original in originals.items():
            target = _target(original)
            data = target.read_bytes()
            for i in range(VARIANTS_PER_FORMAT):
                case = tmp_path / f"{fmt}_{i}"
                if original.is_dir():
                    shutil.copytree(original, case)
                    damaged = case / target.name
                else:
                    case.mkdir()
                    damaged = case / original.name
                kind, bad = damage.damage_bytes(data, rng)
                damaged.write_bytes(bad)
                log = case if original.is_dir() else damaged
                t0 = time.perf_counter()
                signal.setitimer(signal.ITIMER_PROF, CASE_LIMIT_S)
                try:
                    describe_log(log)
                    stream = load_log(log)
                    assert stream.n_samples > 0 and np.isfinite(stream.events).all()
                    outcomes["stream"] += 1
                except BrecError as err:
                    text = str(err)
                    if "\n" in text or not text.strip():
                        failures.append((fmt, i, kind, f"not one line: {text!r}"))
                    outcomes["error"] += 1
                except _Hang:
                    failures.append((fmt, i, kind, f"no result within {CASE_LIMIT_S} s of CPU"))
                except Exception as err:  # this is what the test looks for
                    failures.append((fmt, i, kind, f"{type(err).__name__}: {err}"))
                finally:
                    signal.setitimer(signal.ITIMER_PROF, 0)
                slowest = max(slowest, time.perf_counter() - t0)
                shutil.rmtree(case)
    finally:
        signal.signal(signal.SIGPROF, previous)
    total = sum(outcomes.values())
    assert not failures, f"{len(failures)} of {total} variants escaped: {failures[:10]}"
    assert total == VARIANTS_PER_FORMAT * len(originals)
    # Both outcomes occur: the damage is not all fatal (a flipped value) nor all harmless.
    assert outcomes["stream"] > 20 and outcomes["error"] > 80, outcomes
    print(f"{total} variants in {time.perf_counter() - started:.1f} s: {outcomes}, slowest {slowest:.2f} s")


# ------------------------------------------------------------------ format-aware damage (lab/damage.py)
# CI runs a fixed subset of the seeded set (the same indices every run); `python -m bench.fuzz` runs 500
# and more per format through the command line and reports counts, time and memory.
FORMAT_AWARE_PER_FORMAT = 500
CLI_INFO_PER_FORMAT = 16
CLI_SEGMENT_PER_FORMAT = 4


@pytest.fixture(scope="module")
def all_originals(tmp_path_factory) -> dict[str, Path]:
    return damage.write_originals(tmp_path_factory.mktemp("damage_originals"))


@pytest.mark.parametrize("fmt", damage.FORMATS)
def test_format_aware_damage_ends_in_a_stream_or_a_clear_error(all_originals, tmp_path, fmt):
    outcomes = {"stream": 0, "error": 0}
    failures = []
    previous = signal.signal(signal.SIGPROF, _alarm)
    try:
        for i in range(FORMAT_AWARE_PER_FORMAT):
            case = damage.damaged_case(all_originals, fmt, i, SEED, tmp_path)
            signal.setitimer(signal.ITIMER_PROF, CASE_LIMIT_S)
            try:
                describe_log(case.path)
                stream = load_log(case.path)
                assert stream.n_samples > 0 and np.isfinite(stream.events).all()
                outcomes["stream"] += 1
            except BrecError as err:
                if "\n" in str(err) or not str(err).strip():
                    failures.append((i, case.kind, f"not one line: {err!r}"))
                outcomes["error"] += 1
            except _Hang:
                failures.append((i, case.kind, f"no result within {CASE_LIMIT_S} s of CPU"))
            except Exception as err:  # this is what the test looks for
                failures.append((i, case.kind, f"{type(err).__name__}: {err}"))
            finally:
                signal.setitimer(signal.ITIMER_PROF, 0)
            shutil.rmtree(tmp_path / f"{fmt}_{i}")
    finally:
        signal.signal(signal.SIGPROF, previous)
    assert not failures, f"{len(failures)} of {FORMAT_AWARE_PER_FORMAT} {fmt} escaped: {failures[:8]}"
    assert outcomes["stream"] > 5 and outcomes["error"] > 5, outcomes


@pytest.mark.parametrize("fmt", damage.FORMATS)
def test_damaged_logs_through_the_command_line_exit_0_or_2(all_originals, tmp_path, fmt):
    """The real entry point (forked): exit 0, or exit 2 with one line on stderr, never 1 or a hang."""
    escaped = []
    for i in range(CLI_INFO_PER_FORMAT):
        case = damage.damaged_case(all_originals, fmt, i, SEED + 1, tmp_path)
        commands = [["info"], ["segment"]] if i < CLI_SEGMENT_PER_FORMAT else [["info"]]
        for command in commands:
            outcome = forked_cli.run_cli([*command, str(case.path)], limit_s=60)
            clear = outcome.exit_code == 0 or (outcome.exit_code == 2 and len(outcome.stderr_lines) == 1)
            if not clear or "Traceback" in outcome.stderr:
                escaped.append((i, case.kind, command[0], outcome.exit_code, outcome.stderr[-300:]))
        shutil.rmtree(tmp_path / f"{fmt}_{i}")
    assert not escaped, escaped


def _csv_log(folder: Path, times, name: str = "log.csv") -> Path:
    rows = ["time," + ",".join(f"ir{i}" for i in range(8)) + ",left,right"]
    rows += [f"{float(t)!r}," + ",".join(["10"] * 8) + ",5,5" for t in times]
    path = folder / name
    path.write_text("\n".join(rows) + "\n")
    return path


def test_csv_cell_over_the_field_limit_is_a_clear_error(tmp_path):
    log = _csv_log(tmp_path, np.arange(5) / 10)
    text = log.read_text().splitlines()
    text[3] = '0.2,"' + "x" * (damage.CSV_FIELD_LIMIT + 10) + '",1,1,1,1,1,1,1,5,5'
    log.write_text("\n".join(text) + "\n")
    assert_clean_error(run_cli("info", log), "line 4", "field longer than 128 KiB")


def test_csv_whose_times_are_all_zero_is_refused_not_one_segment(tmp_path):
    log = _csv_log(tmp_path, np.zeros(388))
    assert_clean_error(run_cli("segment", log), "'time' holds 0 in every row", "--time-column none")
    assert run_cli("info", log, "--time-column", "none").returncode == 0


def test_csv_in_milliseconds_is_refused_not_upsampled(tmp_path):
    log = _csv_log(tmp_path, np.arange(388) * 100.0)
    result = run_cli("segment", log)
    assert_clean_error(result, "0.01 Hz", "387001 samples", "milliseconds", "convert them to seconds")


def test_mcap_log_time_past_int64_is_a_clear_error(all_originals, tmp_path):
    log = tmp_path / "l.mcap"
    messages = damage._read_mcap(all_originals["mcap-json"])
    messages[7].log_time = (1 << 63) + 5
    damage._write_mcap(log, messages, profile="")
    for command in ("info", "segment"):
        assert_clean_error(run_cli(command, log), "message", "not a whole number of nanoseconds")


def test_db3_row_with_a_text_timestamp_is_a_clear_error(all_originals, tmp_path):
    bag = tmp_path / "bag"
    shutil.copytree(all_originals["ros2-db3"], bag)
    con = sqlite3.connect(damage.storage_file(bag))
    con.execute("UPDATE messages SET timestamp = 'noon' WHERE id = 5")
    con.commit()
    con.close()
    assert_clean_error(run_cli("info", bag), "its time 'noon'")


@pytest.mark.parametrize("count", [0, -3])
def test_metadata_message_count_zero_or_negative_does_not_drop_the_topic(all_originals, tmp_path, count):
    bag = tmp_path / "bag"
    shutil.copytree(all_originals["ros2-mcap"], bag)
    meta = bag / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    for topic in doc["rosbag2_bagfile_information"]["topics_with_message_count"]:
        if topic["topic_metadata"]["name"] == "/cmd_vel":
            topic["message_count"] = count
    meta.write_text(yaml.safe_dump(doc))
    stream = load_log(bag)
    assert stream.action_names == ("left", "right")
    assert stream.n_samples == load_log(all_originals["ros2-mcap"]).n_samples
    note = f"note: /cmd_vel: metadata.yaml lists {count} messages; counted from the storage file"
    for command in ("info", "segment"):
        result = run_cli(command, bag)
        assert result.returncode == 0, result.stderr
        assert note in result.stderr


def _bag_whose_metadata_says(original: Path, folder: Path, change) -> Path:
    bag = folder / "bag"
    shutil.copytree(original, bag)
    meta = bag / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    change(doc["rosbag2_bagfile_information"])
    meta.write_text(yaml.safe_dump(doc))
    return bag


def _set_count(topic: str, count: int):
    def change(info: dict) -> None:
        for entry in info["topics_with_message_count"]:
            if entry["topic_metadata"]["name"] == topic:
                entry["message_count"] = count

    return change


METADATA_LIES = {
    "message_count 0": lambda info: info.update(message_count=0),
    "duration 0": lambda info: info.update(duration={"nanoseconds": 0}),
    "start 1 s late": lambda info: info["starting_time"].update(
        nanoseconds_since_epoch=info["starting_time"]["nanoseconds_since_epoch"] + 10**9
    ),
    "a topic's count 5 too high": _set_count("/cmd_vel", 45),
}


@pytest.mark.parametrize("fmt", ["ros2-mcap", "ros2-db3"])
@pytest.mark.parametrize("lie", sorted(METADATA_LIES))
def test_metadata_yaml_is_not_trusted_for_the_time_range_or_counts(all_originals, tmp_path, fmt, lie):
    """Every sample is kept (on the --rate clock too, which starts at the first message), the counts are
    the storage's, and a note says which figure of metadata.yaml was not used."""
    original = all_originals[fmt]
    bag = _bag_whose_metadata_says(original, tmp_path, METADATA_LIES[lie])
    for options in (ImportOptions(), ImportOptions(rate_hz=10.0)):
        stream, expected = load_log(bag, options), load_log(original, options)
        assert stream.n_samples == expected.n_samples
        assert stream.start_time_ns == expected.start_time_ns
        np.testing.assert_array_equal(stream.events, expected.events)
    description = describe_log(bag)
    assert [t.count for t in description.topics] == [t.count for t in describe_log(original).topics]
    note = (
        "/cmd_vel: metadata.yaml lists 45 messages; counted from the storage file instead (40)"
        if lie.startswith("a topic")
        else "the storage's time range is used"
    )
    assert any(note in n for n in stream.source.notes), stream.source.notes
    assert not any(note in n for n in load_log(original).source.notes)


@pytest.mark.parametrize("fmt", ["ros2-mcap", "ros2-db3"])
def test_info_and_segment_print_the_same_notes_for_distrusted_metadata(all_originals, tmp_path, fmt):
    bag = _bag_whose_metadata_says(all_originals[fmt], tmp_path, METADATA_LIES["message_count 0"])
    info, segment = run_cli("info", bag), run_cli("segment", bag)
    assert info.returncode == segment.returncode == 0, (info.stderr, segment.stderr)
    assert any("metadata.yaml gives 0 messages" in n for n in _notes(info)), info.stderr
    assert _notes(info) == _notes(segment)


def test_counts_of_topics_not_read_are_said_to_be_unchecked(all_originals):
    """An MCAP summary or a bag index promises counts; those of topics nobody reads are shown as listed and
    said to be unchecked. A .db3 counts its rows: nothing to say there."""
    note = "brec-inspect: note: message counts of /wheel_base are what the log's index lists, not checked"
    for fmt in ("mcap-json", "ros1", "ros2-mcap"):
        info, segment = run_cli("info", all_originals[fmt]), run_cli("segment", all_originals[fmt])
        assert info.returncode == segment.returncode == 0, (info.stderr, segment.stderr)
        assert any(n.startswith(note) for n in _notes(info)), (fmt, info.stderr)
        assert _notes(info) == _notes(segment)
    assert not any("not checked" in n for n in _notes(run_cli("info", all_originals["ros2-db3"])))


def test_a_count_the_damaged_storage_cannot_give_is_said_to_be_unknown(all_originals, tmp_path):
    """metadata.yaml's count of /cmd_vel is 0, so it is counted in the storage, whose last chunk is
    damaged: the topic's count is unknown and a note says why (not a blank); reading then fails in one
    line."""
    from mcap.reader import make_reader

    bag = _bag_whose_metadata_says(all_originals["ros2-mcap"], tmp_path, _set_count("/cmd_vel", 0))
    storage = damage.storage_file(bag)
    damage._write_mcap(storage, damage._read_mcap(storage), profile="ros2")  # small chunks
    with storage.open("rb") as f:
        last = make_reader(f).get_summary().chunk_indexes[-1]
    data = bytearray(storage.read_bytes())
    records = last.chunk_start_offset + last.chunk_length - last.compressed_size
    data[records : records + last.compressed_size] = b"\xff" * last.compressed_size
    storage.write_bytes(bytes(data))
    description = describe_log(bag)
    assert {t.name: t.count for t in description.topics}["/cmd_vel"] == -1
    assert "/cmd_vel: metadata.yaml lists 0 messages; the storage file cannot be read to count them" in (
        " ".join(description.notes)
    )
    assert_clean_error(run_cli("info", bag), "cannot read the ROS2 bag", "Chunk checksum mismatch")


def test_metadata_yaml_nested_too_deep_is_refused_before_parsing(all_originals, tmp_path):
    bag = tmp_path / "bag"
    shutil.copytree(all_originals["ros2-db3"], bag)
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: " + "[" * 50_000 + "]" * 50_000 + "\n")
    assert_clean_error(run_cli("info", bag), "metadata.yaml", "nested more than 64 levels deep")


def test_info_and_segment_print_the_same_notes_for_skipped_csv_rows(tmp_path):
    log = _csv_log(tmp_path, np.arange(100) / 10)
    lines = log.read_text().splitlines()
    lines[10:10] = [""]
    lines[40:40] = [",,,,,,,,,,"]
    log.write_text("\n".join(lines) + "\n")
    info, segment = run_cli("info", log), run_cli("segment", log)
    assert info.returncode == segment.returncode == 0, (info.stderr, segment.stderr)
    assert _notes(info) == ["brec-inspect: note: 2 empty row(s) skipped (line 11, 41)"]
    assert _notes(segment) == _notes(info)


def test_info_and_segment_print_the_same_notes_on_stderr(tmp_path):
    log = _csv_log(tmp_path, np.arange(100) / 10)
    lines = log.read_text().splitlines()
    lines = [lines[0] + ",comment,extra"] + [line + ",hello,3" for line in lines[1:]]
    log.write_text("\n".join(lines) + "\n")
    info, segment = run_cli("info", log), run_cli("segment", log)
    assert info.returncode == segment.returncode == 0, (info.stderr, segment.stderr)
    assert _notes(info) == [
        "brec-inspect: note: text column 'comment' is not read",
        "brec-inspect: note: column(s) 'extra' not used as sensors or actions",
    ]
    assert _notes(segment) == _notes(info)
