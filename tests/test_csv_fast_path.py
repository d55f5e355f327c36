"""The CSV importer's fast path (brec_inspect/importers/csv_numeric.py) gives what reading cell by cell
gives: the same stream, or the same one-line error, on damaged logs, odd cells and long random logs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from brec_inspect.importers import ImportOptions, csv_khepera, csv_numeric, describe_log, load_log
from lab import damage

SEED = 20240101
HEADER = "time," + ",".join(f"ir{i}" for i in range(8)) + ",left,right"


def _outcome(path: Path, fast: bool, monkeypatch: pytest.MonkeyPatch, options: ImportOptions | None = None):
    """What reading the log gives with the fast path on or off: its stream and description, or its error."""
    monkeypatch.setattr(csv_numeric, "FAST_MIN_BYTES", 0 if fast else 10**15)
    options = options or ImportOptions()
    try:
        stream = load_log(path, options)
        description = describe_log(path, options)
    except BrecError as err:
        return ("error", str(err))
    arrays = (stream.time_s, stream.x, stream.y)
    return ("stream", [a.tobytes() for a in arrays], stream.sensor_names, stream.action_names, stream.source,
            stream.start_time_ns, description)  # fmt: skip


def _took_the_fast_path(path: Path, monkeypatch: pytest.MonkeyPatch) -> bool:
    monkeypatch.setattr(csv_numeric, "FAST_MIN_BYTES", 0)
    try:
        return csv_khepera._read_table(path, ImportOptions()).numbers is not None
    except BrecError:
        return False


@pytest.fixture(scope="module")
def originals(tmp_path_factory) -> dict[str, Path]:
    return damage.write_originals(tmp_path_factory.mktemp("fast_path_originals"))


def test_damaged_csvs_read_alike_on_both_paths(originals, tmp_path, monkeypatch):
    fast_cases = 0
    for i in range(300):
        case = damage.damaged_case(originals, "csv", i, SEED, tmp_path)
        fast = _outcome(case.path, True, monkeypatch)
        assert fast == _outcome(case.path, False, monkeypatch), (i, case.kind)
        fast_cases += _took_the_fast_path(case.path, monkeypatch)
    rng = np.random.default_rng(SEED)
    data = originals["csv"].read_bytes()
    for i in range(100):
        kind, bad = damage.damage_bytes(data, rng)
        path = tmp_path / f"bytes_{i}.csv"
        path.write_bytes(bad)
        assert _outcome(path, True, monkeypatch) == _outcome(path, False, monkeypatch), (i, kind)
        fast_cases += _took_the_fast_path(path, monkeypatch)
    assert fast_cases > 50  # the comparison really ran the fast path on many of them


ODD_CELLS = ("1_0", "+1", ".5", "5.", "-.5", "1e5", "1E-5", " 2", "2 ", "inf", "nan", "-inf", "Infinity",
             "1e400", "1e-400", "", " ", "0x10", "1e", ".", "-", "1,5", "١", "1.5f", "007", "1 000",
             "9007199254740993", "0.1000000000000000055511151231257827", "TRUE", "null", "NA")  # fmt: skip


@pytest.mark.parametrize("cell", ODD_CELLS)
def test_an_odd_cell_reads_alike_on_both_paths(tmp_path, monkeypatch, cell):
    rows = [HEADER, *(f"{k / 10:.1f},1,2,3,4,5,6,7,8,0.5,0.25" for k in range(30))]
    rows[17] = rows[17].replace(",5,", f",{cell},", 1)
    path = tmp_path / "odd.csv"
    path.write_text("\n".join(rows) + "\n")
    assert _outcome(path, True, monkeypatch) == _outcome(path, False, monkeypatch)


@pytest.mark.parametrize(
    "layout", ["plain", "no header", "semicolons", "tabs", "no final newline", "blank line inside",
               "trailing delimiter", "crlf", "quoted", "unix seconds", "time backwards"],
)  # fmt: skip
def test_layouts_read_alike_on_both_paths(tmp_path, monkeypatch, layout):
    """Random 17-digit values (every bit counts) in the layouts a log comes in."""
    rng = np.random.default_rng(3)
    values = rng.random((3000, 10)) * 10.0 ** rng.integers(-3, 4, (3000, 10))
    time_s = np.arange(3000) / 10.0 + (1.7e9 if layout == "unix seconds" else 0.0)
    if layout == "time backwards":
        time_s[2000] = time_s[1990]
    lines = [
        ",".join([repr(float(t)), *(f"{v:.17g}" for v in row)]) for t, row in zip(time_s, values, strict=True)
    ]
    header = HEADER
    if layout == "no header":
        header = None
    delimiter = {"semicolons": ";", "tabs": "\t"}.get(layout, ",")
    if layout == "trailing delimiter":
        lines = [line + "," for line in lines]
        header += ","
    if layout == "quoted":
        lines[5] = '"' + lines[5].replace(",", '","') + '"'
    if layout == "blank line inside":
        lines.insert(100, "")
    text = "\n".join(([header] if header else []) + lines).replace(",", delimiter)
    text += "" if layout == "no final newline" else "\n"
    if layout == "crlf":
        text = text.replace("\n", "\r\n")
    path = tmp_path / "log.csv"
    path.write_text(text, newline="")
    options = (
        ImportOptions(sensors=("c1", "c2"), actions=("c3",)) if layout == "no header" else ImportOptions()
    )
    fast = _outcome(path, True, monkeypatch, options)
    assert fast == _outcome(path, False, monkeypatch, options)
    plain = layout in ("plain", "no header", "semicolons", "tabs", "no final newline", "unix seconds",
                       "time backwards", "crlf")  # fmt: skip
    assert _took_the_fast_path(path, monkeypatch) == plain
    assert fast[0] == ("error" if layout == "time backwards" else "stream")


def test_a_long_log_takes_the_fast_path_by_default(tmp_path):
    rows = [HEADER, *(f"{k / 10:.1f},1,2,3,4,5,6,7,8,0.5,0.25" for k in range(30000))]
    path = tmp_path / "long.csv"
    path.write_text("\n".join(rows) + "\n")
    assert path.stat().st_size >= csv_numeric.FAST_MIN_BYTES
    assert csv_khepera._read_table(path, ImportOptions()).numbers is not None
    assert load_log(path).n_samples == 30000
