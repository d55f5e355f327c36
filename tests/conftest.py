"""Shared test fixtures: where the sample and real logs are, and running the real CLI."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SAMPLE_LOGS = REPO / "sample_logs"
REAL_LOGS = REPO.parent / "shared" / "real_logs"
ARTIFACTS = REPO / "artifacts"


@dataclass(frozen=True)
class CliResult:
    returncode: int
    stdout: str
    stderr: str


def run_cli(*args: str | os.PathLike, timeout: float = 120, cwd: Path | None = None,
            env: dict[str, str] | None = None) -> CliResult:  # fmt: skip
    """Run `brec-inspect ARGS` as a user would: a new process, the real console script entry point."""
    full_env = {**os.environ, "COLUMNS": "200", **(env or {})}
    proc = subprocess.run(
        [sys.executable, "-m", "brec_inspect", *map(str, args)],
        capture_output=True, text=True, timeout=timeout, cwd=cwd or REPO, env=full_env,
    )  # fmt: skip
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


def assert_clean_error(result: CliResult, *needles: str) -> None:
    """Exit code 2, one line on stderr naming what is wrong, and no traceback."""
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


@pytest.fixture
def real_logs() -> Path:
    if not REAL_LOGS.is_dir():
        pytest.skip(f"real logs not found at {REAL_LOGS}")
    return REAL_LOGS


@pytest.fixture
def artifacts() -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels() -> None:
    """Compile the search and S-Comparison (numba) once, before any test starts a CLI process: every
    process then loads them from numba's on-disk cache instead of compiling its own copy inside a test's
    time limit, which on a fresh checkout would otherwise fall to whichever tests run first."""
    if (SAMPLE_LOGS / "l_demonstration.csv").is_file():
        from brec_inspect.api import analyse_log

        analyse_log(SAMPLE_LOGS / "l_demonstration.csv")


def rewritten_library(source: Path, target: Path, change) -> Path:
    """A copy of a library file with its manifest changed by `change(manifest)` (an older or a tampered
    file, for the tests of what the reader does with it)."""
    import json
    import zipfile

    with zipfile.ZipFile(source) as z:
        manifest = json.loads(z.read("manifest.json"))
        arrays = z.read("arrays.npz")
    change(manifest)
    with zipfile.ZipFile(target, "w") as z:
        z.writestr("manifest.json", json.dumps(manifest))
        z.writestr("arrays.npz", arrays)
    return target


def assert_documents_close(written, expected, where: str = "") -> None:
    """The same JSON structure, keys, strings and segment boundaries; numbers within 1e-12: to the last
    bits only where both processes split their BLAS products alike (a test before may leave this process
    another thread count than a fresh CLI process gets)."""
    assert type(written) is type(expected) or {type(written), type(expected)} <= {int, float}, where
    if isinstance(expected, dict):
        assert written.keys() == expected.keys(), where
        for key, value in expected.items():
            assert_documents_close(written[key], value, f"{where}/{key}")
    elif isinstance(expected, list):
        assert len(written) == len(expected), where
        for i, value in enumerate(expected):
            assert_documents_close(written[i], value, f"{where}[{i}]")
    elif isinstance(expected, float | int) and not isinstance(expected, bool):
        assert abs(written - expected) <= 1e-12, (where, written, expected)
    else:
        assert written == expected, where
