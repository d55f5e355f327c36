"""The compiled search against the block-wise NumPy reference (tests/reference_search.py): the same states
and objectives on random score matrices (with ties, lead-ins by previous state and by look, unusable
states) and on the sample logs, for every search the interpretations run."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import reference_search
from conftest import REPO, SAMPLE_LOGS

from brec_inspect import interpretations
from brec_inspect.analysis import analyse, load_library
from brec_inspect.importers import load_log
from brec_inspect.segmentation import segmenter
from brec_inspect.segmentation.search import best_path


def random_problem(rng: np.random.Generator, mode: str) -> tuple[tuple, dict]:
    """A random search: scores (rounded half the time, so that ties occur), durations, allowed states and,
    by mode, no lead-in, lead-ins scored by the previous state, or lead-ins by look."""
    n_frames, n_states = int(rng.integers(1, 150)), int(rng.integers(1, 6))
    scores = rng.random((n_frames, n_states))
    if rng.random() < 0.5:
        scores = np.round(scores, 1)
    allowed = rng.random(n_states) < 0.8
    allowed[rng.integers(n_states)] = True
    args = (scores, float(rng.choice([0.0, 0.3, 2.0])), rng.integers(1, 7, n_states), allowed)
    if mode == "none":
        return args, {}
    columns = n_states + 1 if mode == "previous" else int(rng.integers(1, 4))
    terms = {
        "lead_scores": np.round(rng.random((n_frames, columns)), 1),
        "max_lead_frames": int(rng.integers(1, 12)),
        "leading": rng.random(n_states) < 0.7,
    }
    if mode == "looks":
        terms.update(lead_looks=True, min_led_frames=int(rng.integers(1, 10)))
    return args, terms


def outcome(search, args: tuple, terms: dict) -> tuple[np.ndarray, float] | str:
    try:
        path = search(*args, **terms)
    except Exception as err:  # the same refusal (no feasible path) counts as the same result
        return f"{type(err).__name__}: {err}"
    return path.states, path.objective


@pytest.mark.parametrize("mode", ["none", "previous", "looks"])
def test_compiled_search_matches_the_reference_on_random_scores(mode: str) -> None:
    rng = np.random.default_rng({"none": 1, "previous": 2, "looks": 3}[mode])
    for _ in range(120):
        args, terms = random_problem(rng, mode)
        ours = outcome(best_path, args, terms)
        theirs = outcome(reference_search.best_path, args, terms)
        if isinstance(theirs, str):
            assert ours == theirs
            continue
        assert np.array_equal(ours[0], theirs[0]), (args, terms)
        assert abs(ours[1] - theirs[1]) <= 1e-9


@pytest.fixture(scope="module")
def library():
    return load_library()


@pytest.mark.parametrize("log", ["l_demonstration.csv", "slalom_demonstration.csv"])
def test_every_search_of_a_sample_log_matches_the_reference(log: str, library, monkeypatch) -> None:
    """Each search the analysis runs (the default one, the holds, every interpretation) is run by both
    implementations on the same inputs; the analysis then goes on with the reference's answer."""
    calls: list[int] = []

    def both(*args, prefix_sums=None, **terms):
        ours = best_path(*args, prefix_sums=prefix_sums, **terms)
        theirs = reference_search.best_path(*args, **terms)  # its own prefix sums
        assert np.array_equal(ours.states, theirs.states)
        assert abs(ours.objective - theirs.objective) <= 1e-9
        calls.append(len(ours.states))
        return theirs

    monkeypatch.setattr(segmenter, "best_path", both)
    monkeypatch.setattr(interpretations, "best_path", both)
    analysis = analyse(load_log(SAMPLE_LOGS / log), library)
    assert len(calls) >= 10  # the default search, the holds and the interpretations' searches
    assert len(analysis.interpretations) >= 2


def test_the_search_runs_without_the_compiler() -> None:
    """With NUMBA_DISABLE_JIT=1 the same code runs as Python and gives the reference's answer."""
    code = (
        "import numpy as np, sys; sys.path.insert(0, 'tests'); import reference_search as r;"
        "from brec_inspect.segmentation.search import best_path;"
        "s = np.random.default_rng(5).random((200, 4)); lead = np.round(s[:, :2], 1);"
        "kw = dict(lead_scores=lead, max_lead_frames=9, lead_looks=True, min_led_frames=4);"
        "a, b = best_path(s, 0.4, 3, **kw), r.best_path(s, 0.4, 3, **kw);"
        "assert np.array_equal(a.states, b.states) and abs(a.objective - b.objective) <= 1e-9;"
        "print(len(a.runs))"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) >= 1
