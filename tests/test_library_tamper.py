"""Tampered skill libraries (lab/tamper.py, one of every class): through the real `segment` command, each
is refused with one line and exit 2, within a memory cap and a time limit, and none runs code."""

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
