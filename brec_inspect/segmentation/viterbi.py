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


@njit(cache=True)
def _best_other(source, k):
    """max over j ≠ k of source[j] (ties: the lowest j), and that j (−inf and −1 when nothing else)."""
    best, at = _FORBIDDEN, -1
    for j in range(source.shape[0]):
        if j != k and (at < 0 or source[j] > best):
            best, at = source[j], j
    return best, at


@njit(cache=True)
def _push(q_s, q_v, head, tail, s, value):
    """Append (s, value) to a queue of decreasing values: drop the entries that it equals or beats (on ties
    the later s is the shorter lead-in), so the front is the window's maximum. Returns the new tail."""
    cap = q_s.shape[0]
    while tail > head and q_v[(tail - 1) % cap] <= value:
        tail -= 1
    q_s[tail % cap] = s
    q_v[tail % cap] = value
    return tail + 1


@njit(cache=True)
def _evict(q_s, head, tail, oldest):
    """The new head once entries before frame `oldest` have left the window."""
    cap = q_s.shape[0]
    while head < tail and q_s[head % cap] < oldest:
        head += 1
    return head


@njit(cache=True)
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
    window = np.full((n_frames + 1, n_states), _FORBIDDEN)
    window_from = np.zeros((n_frames + 1, n_states), dtype=np.int64)
    lead_start = np.zeros((n_frames + 1, n_states), dtype=np.int64)
    window_led = np.full((n_frames + 1 if looks else 1, n_states), _FORBIDDEN)
    window_led_from = np.zeros((n_frames + 1 if looks else 1, n_states), dtype=np.int64)
    led_start = np.zeros((n_frames + 1 if looks else 1, n_states), dtype=np.int64)
    other_from = np.zeros((n_frames + 1 if looks else 1, n_states), dtype=np.int64)
    evidence_from = np.zeros((n_frames + 1, n_states), dtype=np.int64)
    leaving = np.full(n_states + 1, _FORBIDDEN)  # E[m, ·] of the current frame
    leaving[start_col] = 0.0
    final = np.full(n_states, _FORBIDDEN)
    running = np.full(n_states, _FORBIDDEN)
    running_at = np.zeros(n_states, dtype=np.int64)
    other = np.empty(n_states)
    # the queues: per (look, state) over s in [m − A, m − 1] with looks, per previous state over
    # s in [m − A, m] without
    n_queues = n_cols * n_states if looks else n_states + 1
    cap = n_lead + 2
    q_s = np.zeros((max(n_queues, 1), cap), dtype=np.int64)
    q_v = np.zeros((max(n_queues, 1), cap))
    q_head = np.zeros(max(n_queues, 1), dtype=np.int64)
    q_tail = np.zeros(max(n_queues, 1), dtype=np.int64)
    led = np.empty(n_states + 1)  # V[m, ·]
    led_from = np.zeros(n_states + 1, dtype=np.int64)

    for b in range(n_frames + 1):
        if b > 0:
            for k in range(n_states):
                candidate, code = _FORBIDDEN, 0
                m = b - durations[k]
                if m >= 0:
                    candidate, code = window[m, k], m
                if looks:
                    m_led = b - led_durations[k]
                    if m_led >= 0 and window_led[m_led, k] > candidate:  # ties: the run without a lead-in
                        candidate, code = window_led[m_led, k], m_led + led_code
                if candidate > running[k]:  # ties: the earlier switch
                    running[k], running_at[k] = candidate, code
                evidence_from[b, k] = running_at[k]
                best_end = running[k] + prefix[b, k]
                final[k] = best_end
                leaving[k] = best_end - switch_cost
            leaving[start_col] = _FORBIDDEN
        # W[b, ·] (and V, and the look-led windows) now that E[b, ·] is known
        if looks:
            for k in range(n_states):
                value, at = _best_other(leaving, k)
                other[k] = value
                other_from[b, k] = at
                plain = value - prefix[b, k]
                window[b, k] = plain if usable[k] and np.isfinite(plain) else _FORBIDDEN
                window_from[b, k] = at
                lead_start[b, k] = b
                best, best_s = _FORBIDDEN, b - 1
                for c in range(n_cols):
                    q = c * n_states + k
                    q_head[q] = _evict(q_s[q], q_head[q], q_tail[q], b - n_lead)
                    peak, peak_s = _FORBIDDEN, b - 1
                    if q_head[q] < q_tail[q]:
                        peak = q_v[q, q_head[q] % cap] + lead_prefix[b, c]
                        peak_s = q_s[q, q_head[q] % cap]
                    if c == 0 or peak > best:  # ties: the lower look
                        best, best_s = peak, peak_s
                led_value = best - prefix[b, k]
                ok = usable[k] and leads[k] and np.isfinite(led_value)
                window_led[b, k] = led_value if ok else _FORBIDDEN
                window_led_from[b, k] = other_from[best_s, k] if best_s >= 0 else 0
                led_start[b, k] = best_s
            for k in range(n_states):
                if np.isfinite(other[k]):
                    for c in range(n_cols):
                        q = c * n_states + k
                        look = other[k] - lead_prefix[b, c]
                        q_tail[q] = _push(q_s[q], q_v[q], q_head[q], q_tail[q], b, look)
            continue
        if has_lead:
            for j in range(n_states + 1):
                q_head[j] = _evict(q_s[j], q_head[j], q_tail[j], b - n_lead)
                q_tail[j] = _push(q_s[j], q_v[j], q_head[j], q_tail[j], b, leaving[j] - lead_prefix[b, j])
                led[j] = q_v[j, q_head[j] % cap] + lead_prefix[b, j]
                led_from[j] = q_s[j, q_head[j] % cap]
        for k in range(n_states):
            if leads[k]:
                value, at = _best_other(led, k)
            else:
                value, at = _best_other(leaving, k)
            plain = value - prefix[b, k]
            window[b, k] = plain if usable[k] and np.isfinite(plain) else _FORBIDDEN
            window_from[b, k] = at
            lead_start[b, k] = led_from[at] if leads[k] else b
    return final, evidence_from, window_from, lead_start, window_led_from, led_start
