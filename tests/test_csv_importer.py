"""The CSV importer on real files: the canonical Khepera header, other headers, the real CSVs' quirks, and
broken CSVs (each a one-line error with exit code 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import assert_clean_error, run_cli

from brec_inspect.errors import LogReadError
from brec_inspect.importers import ImportOptions, load_log

CANONICAL = "time,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right\n"


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_canonical_khepera_csv(tmp_path):
    path = write(tmp_path, "k.csv", CANONICAL + "0.0,1,2,3,4,5,6,7,8,-3,3\n0.1,9,9,9,9,9,9,9,1023,5,5\n")
    stream = load_log(path)
    assert stream.sensor_names == tuple(f"ir{i}" for i in range(8))
    assert stream.action_names == ("left", "right")
    assert stream.x[1, 7] == 1023 and stream.y[0].tolist() == [-3, 3]
    assert stream.time_s.tolist() == [0.0, 0.1]


def test_other_headers_with_globs_and_a_delimiter(tmp_path):
    text = "t;prox_1;prox_2;prox_10;motor_l;motor_r;battery\n0;1;2;3;4;5;99\n0.5;6;7;8;9;10;98\n"
    path = write(tmp_path, "other.txt", text)
    stream = load_log(path, ImportOptions(sensors=("prox*",), actions=("motor_l", "motor_r"), delimiter=";"))
    assert stream.sensor_names == ("prox_1", "prox_2", "prox_10")  # natural order
    assert stream.action_names == ("motor_l", "motor_r")
    assert stream.x[1].tolist() == [6, 7, 8] and stream.time_s.tolist() == [0.0, 0.5]


def test_delimiter_is_sniffed(tmp_path):
    path = write(tmp_path, "tabs.tsv", CANONICAL.replace(",", "\t") + "\t".join(["0"] * 11) + "\n")
    assert load_log(path).n_samples == 1


def test_missing_time_column_uses_the_rate(tmp_path):
    path = write(tmp_path, "k.csv", "ir0,left\n1,2\n3,4\n5,6\n")
    stream = load_log(path, ImportOptions(rate_hz=4))
    assert stream.time_s.tolist() == [0.0, 0.25, 0.5]
    assert stream.action_names == ("left",)


def test_unix_time_column_gives_an_absolute_start(tmp_path):
    path = write(tmp_path, "k.csv", "time,ir0,left\n1700000000.5,1,2\n1700000001.0,3,4\n")
    stream = load_log(path)
    assert stream.start_time_ns == 1_700_000_000_500_000_000
    assert stream.time_s.tolist() == [0.0, 0.5]


def test_real_uci_wall_following_no_header_crlf_text_label(real_logs):
    # 5456 rows, no header, CRLF, no final newline, a text label column, 9 Hz (PROVENANCE.md item 13)
    stream = load_log(real_logs / "csv" / "sensor_readings_4.data", ImportOptions(rate_hz=9))
    assert stream.n_samples == 5456
    assert stream.sensor_names == ("c0", "c1", "c2", "c3")  # the label column c4 is text: left out
    assert stream.x[0].tolist() == pytest.approx([1.687, 0.445, 2.332, 0.429])
    assert stream.duration_s == pytest.approx(5455 / 9)


def test_real_uci_label_column_cannot_be_a_channel(real_logs):
    result = run_cli("info", real_logs / "csv" / "sensor_readings_4.data", "--sensors", "c0,c4")
    assert_clean_error(result, "sensor_readings_4.data", "'c4' is not numeric")


def test_real_epuck_trailing_comma_and_step_index(real_logs):
    # header `step,ps0..ps7,` with a trailing comma on every row; step index instead of time
    stream = load_log(real_logs / "csv" / "epuck_IRsensors.csv", ImportOptions(rate_hz=20))
    assert stream.n_samples == 200
    assert stream.sensor_names == tuple(f"ps{i}" for i in range(8))
    assert stream.action_names == ()
    np.testing.assert_allclose(np.diff(stream.time_s), 1 / 20)


def test_real_epuck_spaces_in_column_names(real_logs):
    path = real_logs / "csv" / "epuck_logPID_ecke.csv"
    stream = load_log(
        path, ImportOptions(sensors=("P", "I", "D", "ds"), actions=("left speed", "right speed"))
    )
    assert stream.n_samples == 1117
    assert stream.action_names == ("left speed", "right speed")
    auto = load_log(path)  # by name: the speed columns are actions, the rest (not the step) sensors
    assert auto.action_names == ("left speed", "right speed")
    assert "step" not in auto.sensor_names and "T_I" in auto.sensor_names


@pytest.mark.parametrize(
    ("name", "text", "needles"),
    [
        ("empty.csv", "", ["empty.csv", "empty"]),
        ("blank.csv", "\n\n  \n", ["blank.csv", "empty"]),
        ("header_only.csv", CANONICAL, ["header_only.csv", "no data rows"]),
        ("text_cell.csv", CANONICAL + "0,1,2,3,4,5,6,7,8,1,1\n0.1,1,2,x,4,5,6,7,8,1,1\n",
         ["text_cell.csv, line 3", "'ir2'", "'x'"]),
        ("ragged.csv", CANONICAL + "0,1,2,3,4,5,6,7,8,1,1\n0.1,1,2,3\n", ["ragged.csv, line 3", "4 fields"]),
        ("nan.csv", CANONICAL + "0,1,2,3,4,5,6,7,8,1,1\n0.1,1,2,3,4,nan,6,7,8,1,1\n",
         ["nan.csv, line 3", "'ir4'", "nan"]),
        ("empty_cell.csv", CANONICAL + "0,1,2,3,4,5,6,7,8,1,\n", ["line 2", "'right'", "empty cell"]),
        ("backwards.csv", CANONICAL + "0,1,2,3,4,5,6,7,8,1,1\n0.2,1,2,3,4,5,6,7,8,1,1\n"
         "0.1,1,2,3,4,5,6,7,8,1,1\n",
         ["backwards.csv, line 4", "backwards"]),
        ("no_such_column.csv", "time,a,b\n0,1,2\n", ["--sensors 'ir*' matches no column"]),
    ],
)  # fmt: skip
def test_broken_csvs_give_one_clear_line_and_exit_2(tmp_path, name, text, needles):
    path = write(tmp_path, name, text)
    extra = ["--sensors", "ir*"] if name == "no_such_column.csv" else []
    assert_clean_error(run_cli("info", path, *extra), *needles)


def test_binary_file_with_a_csv_name_is_refused(tmp_path):
    path = tmp_path / "fake.csv"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR")
    with pytest.raises(LogReadError, match=r"not a log format|binary"):
        load_log(path)
    assert_clean_error(run_cli("info", path), "fake.csv")


def test_foreign_file_and_missing_file(tmp_path):
    foreign = tmp_path / "notes.docx"
    foreign.write_bytes(b"PK\x03\x04 not a log")
    assert_clean_error(run_cli("info", foreign), "notes.docx", "not a log format")
    assert_clean_error(run_cli("info", tmp_path / "nope.csv"), "nope.csv", "no such file")


def test_debug_shows_the_traceback(tmp_path):
    result = run_cli("--debug", "info", tmp_path / "nope.csv")
    assert result.returncode != 0 and "Traceback" in result.stderr


def test_info_describes_a_log(tmp_path):
    path = write(tmp_path, "k.csv", CANONICAL + "0.0,1,2,3,4,5,6,7,8,-3,3\n0.1,9,9,9,9,9,9,9,1023,5,5\n"
                 "2.5,0,0,0,0,0,0,0,0,0,0\n")  # fmt: skip
    result = run_cli("info", path)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "3 samples" in out and "2.500 s" in out and "8 sensors" in out and "2 actions" in out
    assert "1023" in out  # value ranges
    assert "1 gap(s)" in out and "0.100 s -> 2.500 s" in out
