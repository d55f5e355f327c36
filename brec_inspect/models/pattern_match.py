"""The compiled inner loop of S-Comparison's recognition (`s_comparison.similarity_max`): δ of every
pattern of a tree-shaped library at each t, from δ of its parent at t − 1.

One pass over t holds one row of δ per pattern (no distance matrices): the L1 distance of every pattern's
last element to e_t is summed dimension by dimension across all patterns at once (a loop the compiler
vectorizes), in the same order and with the same operations as the distance-matrix formulation, so δ is
the same to the last bit. numba compiles it (cached on disk); with NUMBA_DISABLE_JIT=1 it runs as Python.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def similarity_rows(elements_by_dim, parent, events, scale, dims, previous, best):
    """δ_max(t) into best[t] for each row t of `events`, carrying δ(t − 1) of every pattern in `previous`.

    Args:
        elements_by_dim: (d, n) the last element of each pattern, one row per dimension.
        parent: (n,) the parent of each pattern (−1: none); parents come before their children.
        events: (T, d) the events to score; scale: −1 / σ; dims: d as a float.
        previous: (n,) δ of each pattern at the event before events[0] (−inf: none yet); updated in place.
        best: (T,) out.
    """
    n_dims, n_patterns = elements_by_dim.shape
    distance = np.empty(n_patterns)
    current = np.empty(n_patterns)
    for t in range(events.shape[0]):
        distance[:] = 0.0
        for dim in range(n_dims):
            x = events[t, dim]
            row = elements_by_dim[dim]
            for i in range(n_patterns):
                distance[i] += abs(row[i] - x)
        top = -np.inf
        for i in range(n_patterns):
            delta = distance[i] * scale
            delta += dims
            p = parent[i]
            if p >= 0:
                delta += previous[p]
            current[i] = delta
            if delta > top:
                top = delta
        previous[:] = current
        best[t] = top
