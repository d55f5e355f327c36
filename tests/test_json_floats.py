"""The bulk float formatting of the segment JSON is `json.dumps` byte for byte: on random arrays of every
magnitude, on the values JSON spells as words, and on the JSON of a long log's analysis."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import SAMPLE_LOGS

from brec_inspect.analysis import analyse, load_library
from brec_inspect.importers import load_log
from brec_inspect.json_floats import BULK_MIN_VALUES, float_array_json, float_arrays_json
from brec_inspect.stream import EventStream

N = 200_000


def _arrays() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(17)
    activity = rng.random(N)
    activity[rng.random(N) < 0.2] = 0.0  # what activities hold: many exact 0s and 1s
    activity[rng.random(N) < 0.1] = 1.0
    return {
        "activity levels": activity,
        "every bit pattern": rng.integers(-(2**63), 2**63 - 1, N, dtype=np.int64).view(np.float64),
        "log-uniform 1e-30..1e30": 10.0 ** rng.uniform(-30, 30, N) * rng.choice([-1.0, 1.0], N),
        "near the fixed-notation bounds": np.concatenate(
            [
                rng.uniform(0.5e-4, 2e-4, N // 4),
                rng.uniform(0.5e9, 2e10, N // 4),
                np.nextafter(1e-4, [0.0, 1.0]).repeat(N // 8),
                np.nextafter(1e9, [0.0, 2e9]).repeat(N // 8),
            ]
        ),
        "below 1e-4, subnormals too": 10.0 ** rng.uniform(-324, -4, N) * rng.choice([-1.0, 1.0], N),
        "where repr's exponent changes": np.nextafter(
            np.array([1e-4, 1e-5, 1e-6, 1e-7, 1e-10]).repeat(N // 5), np.tile([0.0, 1.0], N // 2)
        ),
        "softmax levels": np.exp(-rng.uniform(0, 60, N)),
        "integral values": np.round(10.0 ** rng.uniform(0, 18, N)) * rng.choice([-1.0, 1.0], N),
        "few digits": np.round(rng.random(N) * 1e6) / 10.0 ** rng.integers(0, 9, N),
        "powers of two": 2.0 ** rng.integers(-80, 80, N).astype(np.float64),
        "times at 10 Hz": np.round(np.arange(N) / 10.0, 6),
    }


@pytest.mark.parametrize("name", list(_arrays()))
def test_bulk_text_is_json_dumps(name: str) -> None:
    values = _arrays()[name]
    assert len(values) >= BULK_MIN_VALUES
    assert float_array_json(values) == json.dumps(values.tolist())


def test_words_signs_and_short_arrays_are_json_dumps() -> None:
    special = [0.0, -0.0, 1.0, -1.0, np.nan, np.inf, -np.inf, 5e-324, 1.7976931348623157e308, 1e-4, 1e9, 1e16]
    values = np.tile(np.array(special), BULK_MIN_VALUES)
    assert float_array_json(values) == json.dumps(values.tolist())
    for short in (np.array(special), np.zeros(0), np.arange(6.0).reshape(2, 3)):
        assert float_array_json(short) == json.dumps(short.tolist())


def test_a_long_logs_json_in_pieces_is_the_json_text() -> None:
    """Arrays long enough for the bulk path: the sample demonstrations end to end, six times."""
    library = load_library()
    pieces = [load_log(SAMPLE_LOGS / n) for n in ("l_demonstration.csv", "slalom_demonstration.csv")]
    x = np.tile(np.vstack([p.x for p in pieces]), (6, 1))
    y = np.tile(np.vstack([p.y for p in pieces]), (6, 1))
    first = pieces[0]
    stream = EventStream(np.arange(len(x)) / 10.0, x, y, first.sensor_names, first.action_names, first.source)
    analysis = analyse(stream, library)
    assert len(analysis.time_s) >= BULK_MIN_VALUES
    assert "".join(analysis.json_chunks()) == json.dumps(analysis.to_json())


def test_arrays_formatted_ahead_come_in_order_and_unchanged() -> None:
    rng = np.random.default_rng(5)
    arrays = [rng.random(BULK_MIN_VALUES * (1 + i % 3)) * 10.0 ** -(i % 9) for i in range(9)]
    arrays.insert(4, np.array([0.5, 1e-7]))  # a short one among them
    expected = [json.dumps(a.tolist()) for a in arrays]
    for ahead in (0, 1, 2, 4):
        assert list(float_arrays_json(arrays, ahead=ahead)) == expected
