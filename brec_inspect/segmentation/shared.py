"""What the searches of one analysis have in common, computed once.

The interpretations run about twenty searches of the same activity that differ in one parameter (the
switching cost, the lead-in) or in the skills they may use, and score every candidate with the same
default parameters. The state scores, the lead-in scores and the prefix sums the compiled search starts
from (`search.best_path`) are the same arrays for most of them; `SharedInputs` keeps each one the first
time it is computed. The values are the very arrays a search would compute for itself, so sharing them
changes no result.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Hashable, Sequence

import numpy as np


class SharedInputs:
    """Arrays derived from input arrays and a few parameters, kept while this object lives.

    An entry is keyed by what it is, the identity of the arrays it was computed from and the parameters.
    The input arrays are held with it, so their identities cannot be reused by new arrays while the entry
    exists. Callers must not modify an array they got from here (every search and score only reads them).
    """

    def __init__(self) -> None:
        self._entries: dict[tuple, tuple[tuple[object, ...], np.ndarray]] = {}
        self._made: set[int] = set()  # the values held here (never freed while this object lives)
        self._lock = threading.Lock()  # searches in other threads ask for prefix sums too

    def get(
        self,
        what: str,
        sources: Sequence[np.ndarray | None],
        parameters: tuple[Hashable, ...],
        make: Callable[[], np.ndarray],
    ) -> np.ndarray:
        """The value `make()` computes from `sources` with `parameters`, computed on the first call only."""
        key = (what, *(None if s is None else id(s) for s in sources), *parameters)
        with self._lock:
            entry = self._entries.get(key)
            if entry is None:
                entry = (tuple(sources), make())
                self._entries[key] = entry
                self._made.add(id(entry[1]))
        return entry[1]

    def prefix_sums(self, values: np.ndarray) -> np.ndarray:
        """(T + 1, C) prefix sums of a (T, C) matrix, row 0 zero (the search's P and L): kept for a
        matrix this object holds (one that other searches get from here too), made afresh for others."""
        with self._lock:
            kept = id(values) in self._made
        if not kept:
            return prefix_sums(values)
        return self.get("prefix", (values,), (), lambda: prefix_sums(values))


def prefix_sums(values: np.ndarray) -> np.ndarray:
    """(T + 1, C) cumulative sums of `values` down its rows, with a row of zeros first."""
    out = np.zeros((values.shape[0] + 1, values.shape[1]))
    np.cumsum(values, axis=0, out=out[1:])
    return out
