"""Tampered skill libraries (lab/tamper.py, one of every class): through the real `segment` command, each
is refused with one line naming its damage and exit 2, within a memory cap and a time limit, and none runs
code."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from brec_inspect.models import brec_budget
from brec_inspect.models.brec_format import read_library
from brec_inspect.models.library import default_library_path
from lab import damage, forked_cli, tamper

MEMORY_CAP_BYTES = 1 << 30
"""What one run may add to its address space: a library that needs more fails there (exit 1, not 2)."""
LIMIT_S = 60.0
NAMES = tamper.tampered_names()
REASONS = {
    "zip bomb: npz of 3 x 900 MB members": "'bomb0.npy' in arrays.npz is not an array the manifest lists",
    "zip bomb: 3 listed arrays of 900 MB": "would unpack to 943718400 bytes (at most 268435456 for it)",
    "zip bomb: 3 listed arrays of 100 MB, over the total": "past the library budget of 256 MiB",
    "zip bomb: a 900 MB manifest": "'manifest.json' would unpack to 943718400 bytes (at most 4194304",
    "pickled npz member": "'beta/FLW/w1' is not a NumPy .npy array (no .npy magic: pickled",
    "pickled object array": "'beta/FLW/b1' has dtype object; only numbers",
    "npy header with code": ".npy header is not a plain literal (it holds code",
    "npy declaring 16 GB": "declares (2147483648, 1) of float64 (17179869184 bytes), the member holds 64",
    "truncated npy": "declares (10, 5) of float32 (200 bytes), the member holds 193; truncated",
    "npy with a bad magic": "'aann/FLW/b1' is not a NumPy .npy array",
    "npy of strings": "has dtype <U1; only numbers",
    "npy of complex numbers": "has dtype complex128; only numbers",
    # A flipped byte in deflated data fails the CRC or the inflation itself, as the byte's place decides.
    "flipped byte in arrays.npz": "member 'arrays.npz' cannot be unpacked (",
    "flipped byte in manifest.json": "member 'manifest.json' cannot be unpacked (",
    "encrypted flag": "member 'arrays.npz' is encrypted",
    "unknown compression method": "uses compression method 99",
    "bzip2 member": "uses compression method 12",
    "manifest nested 200k deep": "nested deeper than 16 levels",
    "5000-digit integer": "an integer of 5000 digits",
    "NaN in the manifest": "NaN is not a number a library may hold",
    "manifest not a zip member of JSON": "manifest.json is not JSON",
    "rate_hz 10000": "'rate_hz' is 10000, outside 0.1 … 1000",
    "rate_hz 0.0001": "'rate_hz' is 0.0001, outside 0.1 … 1000",
    "seed -1": "seed -1 is outside",
    "hidden 10^9": "'hidden' is 1e+09, outside 1 … 1024",
    "epochs 10^12": "'epochs' is 1e+12, outside",
    "error_tolerance 1e-300": "'error_tolerance' is 1e-300, outside",
    "creation_threshold 1e300": "the number 1e+300 is outside ±1e+12",
    "scaler low above high": "scaler channel 0 has low 1023 above high 1",
    "scaler 1e308": "the number 1e+308 is outside ±1e+12",
    "negative aann/error_scale": "'aann/error_scale' must hold positive numbers",
    "zero aann/error_scale": "'aann/error_scale' must hold positive numbers",
    "zero S tolerance": "a pattern library's tolerances (σ per dimension) must be positive",
    "weights 1e300": "'beta/FLW/w1' holds values outside ±1e+12",
    "recognizers.beta.hidden 10^6": "'recognizers.beta.hidden' is 1e+06, outside 1 … 1024",
    "recognizers.beta.learning_rate -1": "'recognizers.beta.learning_rate' is -1, outside",
    "recognizers.beta.batch_size 0": "'recognizers.beta.batch_size' is 0, outside",
    "recognizers.aann.error_scale_quantile 5": "'recognizers.aann.error_scale_quantile' is 5, outside 0 … 1",
    "recognizers.s.patterns 10^9": "'recognizers.s.patterns.FLW' is 1e+09, outside 0 … 200000",
    "recognizers.context.scales_s 1e9": "'recognizers.context.scales_s' is 1e+09, outside 0.01 … 3600",
    "recognizers.context.copies 10^6": "'recognizers.context.copies' is 1e+06, outside 1 … 1024",
    "recognizers.context.stride 0": "'recognizers.context.stride' is 0, outside 1 … 1024",
    "recognizers.context.members 0": "'recognizers.context.members' is 0, outside 1 … 1024",
    "context/rate_hz 10^6": "'context/rate_hz' holds 1e+06, outside 0.1 … 1000",
    "context/scales_s 1e9": "'context/scales_s' holds 1e+09, outside 0.01 … 3600",
    "context/settings copies 10^6": "'context/settings' gives copies 1e+06, not a whole number in 1 … 1024",
    "context/settings stride 0.5": "'context/settings' gives stride 0.5, not a whole number",
    "recognizers.context.trees 10^9": "'recognizers.context.trees' is 1e+09, outside 1 … 10000",
    "context/forest/settings leaves 0": "'context/forest/settings' gives leaves 0, not a whole number in 2",
    "forest members 2.5": "'context/forest/members' gives members 2.5, not a whole number in 1",
    "forest members past its trees": "a forest of 50 trees grown on 1000 members",
    "forest child before its parent": "the forest is inconsistent (a child before its parent",
    "forest child outside the forest": "the forest is inconsistent (a child before its parent, or outside",
    "forest split on feature 10^6": "the forest splits on a feature outside the",
    "forest leaf shares of 2": "the forest's leaf shares must lie in [0, 1]",
    "forest path 5,000 deep": "the forest has a path 5000 levels deep; a library's are at most 4096",
    "forest of 2,100,000 nodes": "the forest has 2100001 nodes; a library's holds 1 … 2000000",
    "forest and net both": "Context-Comparison state holds both a forest and a net",
    "context/feature_scale 0": "'context/feature_scale' must hold positive numbers",
    "quiet hold 10^9 s": "'rest/hold_s' holds 1e+09 s, above 3600 s",
    "segmentation lead_in_s 10^9 s": "segmentation parameter 'lead_in_s' is 1e+09, outside 0 … 3600",
    "segmentation weight 10^9": "segmentation weight 'context' is 1e+09, outside 0 … 1e+06",
    "pattern chain 300,000 deep": "'recognizers.s.patterns.FLW' is 300000, outside 0 … 200000",
    "pattern chain 300,000 deep, declared 800": "'FLW' has 300000 patterns; a library holds at most",
    "pattern chain 5,000 deep": "a pattern 2001 or more events long",
    "pattern parent out of range": "pattern tree of 'FLW' is inconsistent",
    "pattern parent cycle": "pattern tree of 'FLW' is inconsistent",
    "2,000,000 patterns": "got (800,) and (2000000, 10)",
    "calibration 1e6 long": "'calibration/s' has shape (5, 1000000), expected (5, 5)",
    "quiet hold -1 s": "'rest/hold_s' must hold durations ≥ 0 s",
    "rest alignment band 2": "rest_alignment must be",
    "rest alignment band a string": "rest_alignment must be",
    "rest alignment not an object": "rest_alignment must be",
    "sight quantiles falling": "bad manifest: sight alignment quantiles must rise strictly",
    "sight levels a string": "bad manifest: sight alignment levels and quantiles must be lists of numbers",
    "sight alignment 10,000 levels": "bad manifest: sight alignment needs 1 to 99 levels",
    "pace reference 0": "bad manifest: pace alignment reference must be a number > 0",
    "pace bounds reversed": "bad manifest: pace alignment bounds must be numbers, 0 < low ≤ 1 ≤ high",
    "pace min_frames a string": "bad manifest: pace alignment min_frames must be a whole number ≥ 1",
    "50,000 npz members": "in arrays.npz: a zip directory of 50",  # 50,000 and the library's own arrays
    "member name ../escape": "unexpected member '../escape'",
    "member twice": "a member appears twice",
    "10,000 skills": "10000 skills; a library holds at most 256",
    "truncated zip": "not a brec-inspect skill library (not a zip file)",
    "empty file": "not a brec-inspect skill library (not a zip file)",
}
"""What each tampered library's one line says: the class of damage, not a generic refusal."""


def test_every_tampered_class_has_its_reason():
    assert sorted(REASONS) == sorted(NAMES)


@pytest.fixture(scope="module")
def log(tmp_path_factory) -> Path:
    return damage.write_originals(tmp_path_factory.mktemp("tamper_log"))["csv"]


@pytest.fixture(scope="module")
def libraries(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("tampered")


@pytest.mark.parametrize("name", NAMES)
def test_a_tampered_library_is_refused_in_one_line(name, log, libraries, monkeypatch):
    marker = libraries / f"ran-{NAMES.index(name)}"
    monkeypatch.setenv(tamper.MARKER_ENV, str(marker))
    written = tamper.write_tampered_libraries(libraries / str(NAMES.index(name)), only=(name,))
    name_, path = next(written)
    assert name_ == name
    outcome = forked_cli.run_cli(
        ["segment", str(log), "--skills", str(path)], limit_s=LIMIT_S, memory_limit_bytes=MEMORY_CAP_BYTES
    )
    path.unlink()
    assert outcome.exit_code == 2, (outcome.exit_code, outcome.stderr[-500:])
    assert len(outcome.stderr_lines) == 1 and "Traceback" not in outcome.stderr, outcome.stderr
    assert str(path) in outcome.stderr_lines[0]
    assert REASONS[name] in outcome.stderr_lines[0], outcome.stderr_lines[0]
    assert not marker.exists(), "a pickle or an .npy header ran code"


def test_the_shipped_library_is_within_every_budget():
    contents = read_library(default_library_path())
    assert default_library_path().stat().st_size < brec_budget.MAX_FILE_BYTES / 100
    assert brec_budget.RATE_HZ_RANGE[0] <= contents.params.rate_hz <= brec_budget.RATE_HZ_RANGE[1]
    for lib in contents.recognizers["s"].libraries_:
        assert lib.n_patterns < brec_budget.MAX_PATTERNS / 100
        assert lib.depth.max() < brec_budget.MAX_PATTERN_DEPTH / 10


def test_a_library_saved_by_train_reads_back(tmp_path):
    """The budgets refuse nothing `library_bytes` writes (here: the shipped library written again)."""
    from brec_inspect.models.library import SkillLibrary

    library = SkillLibrary.load(default_library_path())
    library.save(tmp_path / "again.brec")
    assert SkillLibrary.load(tmp_path / "again.brec").skills == library.skills
    assert os.path.getsize(tmp_path / "again.brec") == os.path.getsize(default_library_path())
