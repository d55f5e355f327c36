"""The compiled forward pass of the semi-Markov Viterbi search (`search.best_path` prepares its inputs and
follows the back-pointers this pass leaves).

One loop over frames with a handful of states: numba compiles it (cached on disk, so only the first run on a
machine pays for the compilation); with NUMBA_DISABLE_JIT=1 the same code runs as plain Python. The
lead-in maxima over the last A frames come from monotonic queues, one per (look, state) or per previous
state, so a frame costs O(K · C) whatever the lead-in length. Every value is computed with the same
floating-point operations in the same order as the recursion written out in `best_path`'s docstring, and
ties are broken the same way (lower state index, earlier switch, shorter lead-in), so the result does not
depend on how the loop is organised.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_FORBIDDEN = -np.inf

_POINTER = np.int32
"""The back-pointers' type: frame numbers up to 2 T + 2 (a look-led evidence start is coded past T + 1),
so a log of up to a billion frames; half the memory of int64 (six arrays of T × states)."""


@njit(cache=True, inline="always")
def _top_two(source):
    """The first maximum of source (the lowest index on ties) and the first maximum of the others: then
    max over j ≠ k of source[j], ties to the lowest j, is source[second] for k = first, else source[first]."""
    first = 0
    for j in range(1, source.shape[0]):
        if source[j] > source[first]:
            first = j
    second = 1 if first == 0 else 0
    for j in range(second + 1, source.shape[0]):
        if j != first and source[j] > source[second]:
            second = j
    return first, second


@njit(cache=True, inline="always")
def _ring_mask(reach):
    """The index mask of a ring that holds the last `reach` + 1 frames (a power of two rows)."""
    size = 1
    while size < reach + 1:
        size *= 2
    return size - 1


@njit(cache=True, nogil=True)
def forward(prefix, lead_prefix, switch_cost, durations, led_durations, usable, leads, n_lead, looks):
    """The forward pass of `best_path` (see its docstring for E, V, W and B).

    Args:
        prefix: (T + 1, K) prefix sums P of the scores; lead_prefix: (T + 1, C) prefix sums of the lead
            scores (C = K + 1 columns by previous state, or C looks with `looks`).
        durations, led_durations: (K,) shortest evidence without / with a lead-in (led only with looks).
        usable, leads: (K,) the states that may be used / may have a lead-in; n_lead: the longest lead-in A.
    Returns:
        final B[T, ·] and the back-pointers: evidence_from (where the best run ending at b has its
        evidence, + T + 1 when led in with a look), window_from / lead_start (the state before and the
        run's start of W[m, k]) and the same two for the look-led windows.
    """
    n_frames = prefix.shape[0] - 1
    n_states = prefix.shape[1]
    n_cols = lead_prefix.shape[1]
    start_col = n_states
    led_code = n_frames + 1
    has_lead = n_lead > 0
    looks = looks and has_lead
    # Back-pointers (frame or state numbers < 2 T + 2) for every frame and state, for the trace back.
    # W and the look-led windows are read only a minimum duration back, and the state before a look-led
    # window a lead-in back: those live in rings of the last frames (row b of frame b: ring[b & mask]).
    window_from = np.empty((n_frames + 1, n_states), dtype=_POINTER)
    lead_start = np.empty((n_frames + 1, n_states), dtype=_POINTER)
    window_led_from = np.zeros((n_frames + 1 if looks else 1, n_states), dtype=_POINTER)
    led_start = np.zeros((n_frames + 1 if looks else 1, n_states), dtype=_POINTER)
    evidence_from = np.zeros((n_frames + 1, n_states), dtype=_POINTER)
    w_mask = _ring_mask(durations.max())
    window = np.empty((w_mask + 1, n_states))
    l_mask = _ring_mask(led_durations.max() if looks else 0)
    window_led = np.full((l_mask + 1, n_states), _FORBIDDEN)
    o_mask = _ring_mask(n_lead if looks else 0)
    other_from = np.zeros((o_mask + 1, n_states), dtype=_POINTER)
    leaving = np.full(n_states + 1, _FORBIDDEN)  # E[m, ·] of the current frame
    leaving[start_col] = 0.0
    final = np.full(n_states, _FORBIDDEN)
    running = np.full(n_states, _FORBIDDEN)
    running_at = np.zeros(n_states, dtype=np.int64)
    other = np.empty(n_states)
    # the queues (rings of decreasing values: an entry leaves when a later one equals or beats it, as the
    # later s is the shorter lead-in, so the front is the window's maximum): per (look, state) over
    # s in [m − A, m − 1] with looks, per previous state over s in [m − A, m] without
    n_queues = n_cols * n_states if looks else n_states + 1
    cap = 1
    while cap < n_lead + 2:
        cap *= 2
    mask = cap - 1
    q_s = np.zeros((n_queues, cap), dtype=np.int64)
    q_v = np.zeros((n_queues, cap))
    q_head = np.zeros(n_queues, dtype=np.int64)
    q_tail = np.zeros(n_queues, dtype=np.int64)
    led = np.empty(n_states + 1)  # V[m, ·]
    led_from = np.zeros(n_states + 1, dtype=np.int64)
    queued = usable & leads  # the states a lead-in may precede (the others' led windows stay forbidden)

    for b in range(n_frames + 1):
        if b > 0:
            for k in range(n_states):
                candidate, code = _FORBIDDEN, 0
                m = b - durations[k]
                if m >= 0:
                    candidate, code = window[m & w_mask, k], m
                if looks:
                    m_led = b - led_durations[k]
                    led_window = window_led[m_led & l_mask, k] if m_led >= 0 else _FORBIDDEN
                    if led_window > candidate:  # ties: the run without a lead-in
                        candidate, code = led_window, m_led + led_code
                if candidate > running[k]:  # ties: the earlier switch
                    running[k], running_at[k] = candidate, code
                evidence_from[b, k] = running_at[k]
                best_end = running[k] + prefix[b, k]
                final[k] = best_end
                leaving[k] = best_end - switch_cost
            leaving[start_col] = _FORBIDDEN
        # W[b, ·] (and V, and the look-led windows) now that E[b, ·] is known
        if looks:
            first, second = _top_two(leaving)
            for k in range(n_states):
                at = second if k == first else first
                other[k] = leaving[at]
                other_from[b & o_mask, k] = at
                plain = other[k] - prefix[b, k]
                window[b & w_mask, k] = plain if usable[k] and np.isfinite(plain) else _FORBIDDEN
                window_from[b, k] = at
                lead_start[b, k] = b
                window_led[b & l_mask, k] = _FORBIDDEN
                if not queued[k]:
                    continue
                best, best_s = _FORBIDDEN, b - 1
                for c in range(n_cols):
                    q = c * n_states + k
                    head, tail = q_head[q], q_tail[q]
                    while head < tail and q_s[q, head & mask] < b - n_lead:
                        head += 1
                    q_head[q] = head
                    if head < tail:
                        peak = q_v[q, head & mask] + lead_prefix[b, c]
                        if c == 0 or peak > best:  # ties: the lower look
                            best, best_s = peak, q_s[q, head & mask]
                led_value = best - prefix[b, k]
                window_led[b & l_mask, k] = led_value if np.isfinite(led_value) else _FORBIDDEN
                window_led_from[b, k] = other_from[best_s & o_mask, k] if best_s >= 0 else 0
                led_start[b, k] = best_s
            for k in range(n_states):
                if not (queued[k] and np.isfinite(other[k])):
                    continue
                for c in range(n_cols):
                    q = c * n_states + k
                    value = other[k] - lead_prefix[b, c]
                    head, tail = q_head[q], q_tail[q]
                    while tail > head and q_v[q, (tail - 1) & mask] <= value:
                        tail -= 1
                    q_s[q, tail & mask] = b
                    q_v[q, tail & mask] = value
                    q_tail[q] = tail + 1
            continue
        source = leaving
        if has_lead:
            for j in range(n_states + 1):
                value = leaving[j] - lead_prefix[b, j]
                head, tail = q_head[j], q_tail[j]
                while head < tail and q_s[j, head & mask] < b - n_lead:
                    head += 1
                while tail > head and q_v[j, (tail - 1) & mask] <= value:
                    tail -= 1
                q_s[j, tail & mask] = b
                q_v[j, tail & mask] = value
                q_head[j], q_tail[j] = head, tail + 1
                led[j] = q_v[j, head & mask] + lead_prefix[b, j]
                led_from[j] = q_s[j, head & mask]
        first, second = _top_two(leaving)
        led_first, led_second = _top_two(led) if has_lead else (first, second)
        for k in range(n_states):
            if leads[k]:
                at = led_second if k == led_first else led_first
                plain = led[at] - prefix[b, k]
                lead_start[b, k] = led_from[at]
            else:
                at = second if k == first else first
                plain = source[at] - prefix[b, k]
                lead_start[b, k] = b
            window[b & w_mask, k] = plain if usable[k] and np.isfinite(plain) else _FORBIDDEN
            window_from[b, k] = at
    return final, evidence_from, window_from, lead_start, window_led_from, led_start
