"""What was made faster or leaner gives the very values it gave before: Context-Comparison scored block by
block, the JSON written one array at a time, the interpretations' searches and S-Comparison's skills run in
threads and sharing their inputs."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from conftest import SAMPLE_LOGS, assert_documents_close, run_cli

from brec_inspect import interpretations
from brec_inspect.analysis import analyse, load_library
from brec_inspect.errors import BrecError
from brec_inspect.fileio import atomic_write_chunks
from brec_inspect.importers import load_log
from brec_inspect.models import context, s_comparison
from brec_inspect.models.window_features import WindowFeatures, window_features
from brec_inspect.segmentation.search import MAX_FRAMES, best_path
from brec_inspect.stream import EventStream, resample

LOGS = ("l_demonstration.csv", "slalom_demonstration.csv")


@pytest.fixture(scope="module")
def library():
    return load_library()


@pytest.fixture(scope="module")
def long_scaled(library) -> EventStream:
    """The two sample demonstrations end to end, five times: 3,950 frames, scaled for the library."""
    pieces = [library.scale(resample(load_log(SAMPLE_LOGS / name), 10.0))[0] for name in LOGS]
    x = np.tile(np.vstack([p.x for p in pieces]), (5, 1))
    y = np.tile(np.vstack([p.y for p in pieces]), (5, 1))
    first = pieces[0]
    return EventStream(np.arange(len(x)) / 10.0, x, y, first.sensor_names, first.action_names, first.source)


def whole_log_context_activity(model: context.ContextComparison, stream: EventStream) -> np.ndarray:
    """Context-Comparison as a formula over the whole log at once: every feature of every frame, then
    the classifier on all of them (a forest's trees walked for all frames together, level by level, in
    NumPy; a net's layers as matrix products)."""
    rest = model.sensor_rest_ if model.sight_levels or model.coupling_level is not None else None
    z = window_features(
        stream.x, stream.y, model.rate_hz_, model.scales_s, model.turn_median_, rest, model.sight_levels,
        model.coupling_level,
    )  # fmt: skip
    standardised = (z - model.feature_mean_) / model.feature_scale_
    if model.forest_ is not None:
        return forest_formula(model.forest_, standardised)
    softmax = []
    for layers in model.members_:  # the mean of the members' softmax
        h = standardised
        for i, (w, b) in enumerate(layers):
            h = h @ w + b
            if i < len(layers) - 1:
                h = np.tanh(h)
        e = np.exp(h - h.max(axis=1, keepdims=True))
        softmax.append(e / e.sum(axis=1, keepdims=True))
    return sum(softmax[1:], softmax[0]) / len(softmax)


def forest_formula(forest, z: np.ndarray) -> np.ndarray:
    """The mean over the trees of the leaf shares every row reaches: each tree walked by all rows at
    once, a level per step, comparing in float32 as the forest was trained."""
    rows = np.arange(len(z))
    z32 = z.astype(np.float32)
    total = np.zeros((len(z), forest.value.shape[1]))
    for root in forest.roots:
        node = np.full(len(z), root, dtype=np.int64)
        while np.any(forest.left[node] >= 0):
            inner = forest.left[node] >= 0
            at = node[inner]
            go_left = z32[rows[inner], forest.feature[at]] <= forest.threshold[at]
            node[inner] = np.where(go_left, forest.left[at], forest.right[at])
        total += forest.value[node]
    return total / len(forest.roots)


@pytest.mark.parametrize("block", [1, 97, 1024, context.SCORING_BLOCK])
def test_context_scored_in_blocks_is_the_whole_log_formula(library, long_scaled, block, monkeypatch) -> None:
    model = library.recognizers["context"]
    odd = long_scaled.slice(0, long_scaled.n_samples - 1)  # a length the row groups do not divide
    monkeypatch.setattr(context, "SCORING_BLOCK", block)
    for stream in (long_scaled, odd):
        blocks, whole = model.activity(stream), whole_log_context_activity(model, stream)
        # the same up to where the BLAS's threads split a product's rows (see SCORING_BLOCK)
        assert np.max(np.abs(blocks - whole)) <= 1e-12
        assert np.array_equal(np.argmax(blocks, axis=1), np.argmax(whole, axis=1))
    if block >= 1000:
        short = long_scaled.slice(0, 1000)  # one block: the whole-log products themselves
        assert np.array_equal(model.activity(short), whole_log_context_activity(model, short))


def test_window_features_of_any_rows_are_those_rows_of_the_whole(long_scaled) -> None:
    median = np.array([0.5, 0.5, 0.0])
    whole = window_features(long_scaled.x, long_scaled.y, 10.0, (1.0, 4.0, 12.0), median)
    features = WindowFeatures(long_scaled.x, long_scaled.y, 10.0, (1.0, 4.0, 12.0), median)
    n = features.n_frames
    for start, stop in ((0, 1), (0, 59), (3, 400), (n - 61, n), (n - 1, n), (0, n)):
        assert np.array_equal(features.rows(start, stop), whole[start:stop]), (start, stop)


def test_s_comparison_threads_change_no_value(library, long_scaled, monkeypatch) -> None:
    model = library.recognizers["s"]
    threaded = model.activity(long_scaled)
    monkeypatch.setattr(s_comparison, "RECOGNITION_THREADS", 1)
    assert np.array_equal(threaded, model.activity(long_scaled))


@pytest.mark.parametrize("log", LOGS)
def test_interpretations_are_the_same_in_one_thread_and_in_several(library, log, monkeypatch) -> None:
    stream = load_log(SAMPLE_LOGS / log)
    monkeypatch.setattr(interpretations, "SEARCH_THREADS", 4)
    several = analyse(stream, library).interpretations
    monkeypatch.setattr(interpretations, "SEARCH_THREADS", 1)
    one = analyse(stream, library).interpretations
    assert several == one and len(one) >= 2


@pytest.mark.parametrize("log", LOGS)
def test_json_in_pieces_is_the_json_text(library, log) -> None:
    analysis = analyse(load_log(SAMPLE_LOGS / log), library)
    assert "".join(analysis.json_chunks()) == json.dumps(analysis.to_json())
    # values json writes as words, a log name that needs escapes, a method without skills' values
    levels = analysis.activity["combined"].copy()
    levels[:3, 0] = [np.nan, np.inf, -np.inf]
    odd = dataclasses.replace(
        analysis, log='run "7"\\ \u00e9t\u00e9.csv', activity={**analysis.activity, "combined": levels}
    )
    assert "".join(odd.json_chunks()) == json.dumps(odd.to_json())


def test_segment_writes_the_json_of_its_analysis(library, tmp_path) -> None:
    log = SAMPLE_LOGS / "l_demonstration.csv"
    out = tmp_path / "out.json"
    done = run_cli("segment", log, "-o", out)
    assert done.returncode == 0, done.stderr
    expected = analyse(load_log(log), library).to_json()
    # The same document, every number to 1e-12: to the last bits only where both processes split their
    # BLAS products alike (a test before this one may leave this process another thread count).
    assert_documents_close(json.loads(out.read_text()), expected)
    assert out.read_text().endswith("}\n")


def test_chunks_are_written_whole_or_not_at_all(tmp_path) -> None:
    path = tmp_path / "out.json"
    atomic_write_chunks(path, (piece.encode() for piece in ("[1, ", "2", "]\n")))
    assert path.read_text() == "[1, 2]\n"

    def failing():
        yield b"[3, "
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        atomic_write_chunks(path, failing())
    assert path.read_text() == "[1, 2]\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temporary file left


def test_a_search_longer_than_its_back_pointers_hold_is_refused() -> None:
    scores = np.broadcast_to(np.ones(2), (MAX_FRAMES + 1, 2))  # a view: nothing allocated
    with pytest.raises(BrecError, match="at most 1,000,000,000 frames"):
        best_path(scores, 1.0)
