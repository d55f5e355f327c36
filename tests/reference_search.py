"""The reference the compiled search is held against: the same semi-Markov Viterbi search written with
NumPy steps over blocks of frames (cumulative maxima, windows split into suffix and prefix maxima), an
independent formulation of the recursion in `brec_inspect.segmentation.search.best_path`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from brec_inspect.errors import BrecError

_FORBIDDEN = -np.inf


@dataclass(frozen=True)
class Path:
    """A state per frame and the objective it reaches."""

    states: np.ndarray  # (T,) int
    objective: float

    @property
    def runs(self) -> list[tuple[int, int, int]]:
        """(state, first frame, frame after the last) for each run of equal states."""
        return runs_of(self.states)


def runs_of(states: np.ndarray) -> list[tuple[int, int, int]]:
    """The runs of equal values in a 1-D integer array as (value, start, stop)."""
    if len(states) == 0:
        return []
    change = np.flatnonzero(np.diff(states)) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change, [len(states)]])
    return [(int(states[a]), int(a), int(b)) for a, b in zip(starts, stops, strict=True)]


def best_path(
    scores: np.ndarray,
    switch_cost: float,
    min_frames: int | Sequence[int] = 1,
    allowed: Sequence[bool] | None = None,
    lead_scores: np.ndarray | None = None,
    max_lead_frames: int = 0,
    leading: Sequence[bool] | None = None,
    lead_looks: bool = False,
    min_led_frames: int | Sequence[int] | None = None,
) -> Path:
    """The state sequence maximising Σ_t score_t − switch_cost · (number of state changes).

    A run of state k scores scores[t, k] per frame, except that a run of a `leading` state may begin
    with a lead-in of up to `max_lead_frames` frames, scored lead_scores[t, j] where j is the state of
    the run before (column K: the log's start); the rest of the run (its evidence) must last at least
    `min_frames` frames. Without a lead-in this is the classic Viterbi search with a switching cost and
    minimum durations.

    Why this search: the activity curves are jagged and have gaps at transitions (paper, figs. 4–9), so the
    frame-wise arg-max flickers. A switching cost says "a new segment must pay for itself", the minimum
    duration rules out segments too short to be a skill, and the lead-in lets a segment begin before its
    skill's evidence does (the approach to a wall or a corridor belongs to the skill that follows).
    Scoring a lead-in by the run before it lets it say "looks like neither skill", so that it never
    takes frames that the previous skill explains best. The search is exact, not greedy.

    The recursion, with prefix sums P of the scores and L_j of the lead scores after state j:
        E[s, j] = B[s, j] − C: the best of [0, s) ending with a run of j, and a switch (E[0, K] = 0);
        V[m, j] = L_j[m] + max_{m − A ≤ s ≤ m} (E[s, j] − L_j[s]): left j, then led in up to m;
        W[m, k] = max_{j ≠ k} V[m, j] − P[m, k]: the evidence of k starts at m (A = 0 if k doesn't lead);
        B[b, k] = P[b, k] + max_{m ≤ b − D_k} W[m, k].
    B at b needs W only up to b − min D, so the search advances a block of min D frames at a time with
    cumulative maxima: O(T · K · (1 + A)) arithmetic in O(T / min D) NumPy steps.

    With `lead_looks`, the columns of `lead_scores` are instead *looks* (T × C, any C ≥ 1): a lead-in
    takes one look for its whole length, whatever the run before was. An approach is one thing (crossing
    open floor looks like one skill throughout), so a lead-in cannot string together the evidence of two
    different skills (the crossing *and* a short segment after it) into one approach.

    Args:
        scores: (T, K) per-frame score of each state (higher = better fit).
        switch_cost: subtracted once per change of state (≥ 0).
        min_frames: the shortest evidence part of a run, per state or for all; clipped to T.
        allowed: states that may be used (default all); at least one must be allowed.
        lead_scores: (T, K + 1) lead-in score per frame and state before (needed with a lead-in).
        max_lead_frames: the longest lead-in (0: none).
        leading: the states whose runs may have a lead-in (default all).
        lead_looks: score a lead-in by one column of `lead_scores` throughout (see above).
        min_led_frames: with `lead_looks`, the shortest evidence of a run that has a lead-in, per state
            or for all (at least `min_frames`; default `min_frames`).
    Returns:
        The best Path. Ties go to the lower state index, the earlier switch and the shorter lead-in.
    """
    scores, durations, usable, lead_len, lead = _checked(
        scores, switch_cost, min_frames, allowed, lead_scores, max_lead_frames, leading, lead_looks
    )
    n_frames, n_states = scores.shape
    if n_frames == 0:
        return Path(np.zeros(0, dtype=np.int64), 0.0)
    led_durations = _led_durations(durations, min_led_frames, n_frames)
    led_code = n_frames + 1  # evidence_from ≥ this: the run's evidence starts at code − led_code, led in
    start_col = n_states  # the virtual state "before the log"
    prefix = _prefix(scores)
    lead_prefix = _prefix(lead)  # (T + 1, K + 1)
    leaving = np.full((n_frames + 1, n_states + 1), _FORBIDDEN)  # E[s, j]
    leaving[0, start_col] = 0.0
    led = np.full((n_frames + 1, n_states + 1), _FORBIDDEN)  # V[m, j]
    led_from = np.zeros((n_frames + 1, n_states + 1), dtype=np.int64)  # its s
    window = np.full((n_frames + 1, n_states), _FORBIDDEN)  # W[m, k]
    window_from = np.zeros((n_frames + 1, n_states), dtype=np.int64)  # its j
    evidence_from = np.zeros((n_frames + 1, n_states), dtype=np.int64)  # m of the best run ending at b
    best_end = np.full((n_frames + 1, n_states), _FORBIDDEN)  # B[b, k]
    running = np.full(n_states, _FORBIDDEN)
    running_at = np.zeros(n_states, dtype=np.int64)
    columns = np.arange(n_states)
    lead_start = np.zeros((n_frames + 1, n_states), dtype=np.int64)  # where the run with evidence at m starts
    # with lead_looks: W[m, k] of the runs led in (their evidence must last led_durations)
    window_led = np.full((n_frames + 1, n_states), _FORBIDDEN)
    window_led_from = np.zeros((n_frames + 1, n_states), dtype=np.int64)
    led_start = np.zeros((n_frames + 1, n_states), dtype=np.int64)
    fill = _WindowFiller(
        lead_len,
        usable,
        leaving,
        lead_prefix,
        prefix,
        led,
        led_from,
        window,
        window_from,
        lead_start,
        lead_looks,
    )
    fill.led_window = (window_led, window_led_from, led_start)
    fill(np.array([0]))

    block = int(min(durations.min(), led_durations.min()))
    for b0 in range(1, n_frames + 1, block):
        ends = np.arange(b0, min(b0 + block, n_frames + 1))
        m = ends[:, None] - durations[None, :]
        candidate = np.where(m >= 0, window[np.maximum(m, 0), columns], _FORBIDDEN)
        if lead_looks:
            m_led = ends[:, None] - led_durations[None, :]
            led_candidate = np.where(m_led >= 0, window_led[np.maximum(m_led, 0), columns], _FORBIDDEN)
            better = led_candidate > candidate  # ties: the run without a lead-in
            candidate = np.where(better, led_candidate, candidate)
            m = np.where(better, m_led + led_code, m)
        values = np.vstack([running[None, :], candidate])
        peak = np.maximum.accumulate(values, axis=0)
        rows = np.arange(len(values))[:, None]
        rises = np.vstack([np.ones((1, n_states), dtype=bool), values[1:] > peak[:-1]])
        last_rise = np.maximum.accumulate(np.where(rises, rows, 0), axis=0)
        at = np.take_along_axis(np.vstack([running_at[None, :], m]), last_rise, axis=0)
        running, running_at = peak[-1], at[-1]
        evidence_from[ends] = at[1:]
        best_end[ends] = peak[1:] + prefix[ends]
        leaving[ends, :n_states] = best_end[ends] - switch_cost
        fill(ends)

    final = best_end[n_frames]
    state = int(np.argmax(final))
    objective = float(final[state])
    if not np.isfinite(objective):
        raise BrecError("no segmentation satisfies the minimum durations")
    states = np.empty(n_frames, dtype=np.int64)
    b = n_frames
    while b > 0:
        m = int(evidence_from[b, state])
        if m >= led_code:
            m -= led_code
            before, s = int(window_led_from[m, state]), int(led_start[m, state])
        else:
            before, s = int(window_from[m, state]), int(lead_start[m, state])
        states[s:b] = state
        if before == start_col:
            break
        state, b = before, s
    return Path(states, objective)


class _WindowFiller:
    """Computes V[m, ·] and W[m, ·] for given frames m, once E is known up to them."""

    def __init__(
        self, lead_len, usable, leaving, lead_prefix, prefix, led, led_from, window, window_from, lead_start,
        looks=False,
    ):  # fmt: skip
        self.offsets = np.arange(int(lead_len.max()) + 1)
        self.lead_start, self.looks = lead_start, looks
        self.groups = [
            (ks, leads, usable[ks])
            for leads in (True, False)
            if (ks := np.flatnonzero((lead_len > 0) == leads)).size
        ]
        self.leaving, self.lead_prefix, self.prefix = leaving, lead_prefix, prefix
        self.led, self.led_from, self.window, self.window_from = led, led_from, window, window_from
        self.all_columns = np.arange(leaving.shape[1])
        self.usable, self.leads = usable, lead_len > 0

    def __call__(self, frames: np.ndarray) -> None:
        n = len(frames)
        rows = np.arange(n)
        self.lead_start[frames] = frames[:, None]
        if self.looks and len(self.offsets) > 1:
            self._fill_looks(frames)
            return
        if len(self.offsets) > 1:
            s = frames[:, None] - self.offsets[None, :]  # (n, A + 1)
            safe = np.maximum(s, 0)
            gathered = self.leaving[safe] - self.lead_prefix[safe]  # (n, A + 1, K + 1)
            gathered[s < 0] = _FORBIDDEN
            best = np.argmax(gathered, axis=1)  # the first maximum: the shortest lead-in
            self.led_from[frames] = s[rows[:, None], best]
            peak = gathered[rows[:, None], best, self.all_columns[None, :]]
            self.led[frames] = peak + self.lead_prefix[frames]
        for ks, leads, ks_usable in self.groups:
            source = self.led[frames] if leads else self.leaving[frames]  # (n, K + 1); A = 0: s = m
            first = np.argmax(source, axis=1)
            first_value = source[rows, first]
            source[rows, first] = _FORBIDDEN  # (a copy: fancy indexing above)
            second = np.argmax(source, axis=1)
            second_value = source[rows, second]
            is_first = ks[None, :] == first[:, None]  # k is its own best predecessor: take the second best
            best_other = np.where(is_first, second_value[:, None], first_value[:, None])
            value = best_other - self.prefix[frames[:, None], ks[None, :]]  # −inf: nothing may precede k
            value[~(ks_usable[None, :] & np.isfinite(value))] = _FORBIDDEN
            self.window[frames[:, None], ks[None, :]] = value
            self.window_from[frames[:, None], ks[None, :]] = np.where(
                is_first, second[:, None], first[:, None]
            )
            if leads:
                before = self.window_from[frames[:, None], ks[None, :]]
                self.lead_start[frames[:, None], ks[None, :]] = self.led_from[frames[:, None], before]

    def _fill_looks(self, frames: np.ndarray) -> None:
        """W[m, k] when a lead-in takes one look c throughout, for consecutive frames m: without a
        lead-in F_k[m] − P[m, k], with one max over s in [m − A, m − 1] and c of
        F_k[s] − LP_c[s] + LP_c[m] − P[m, k], where F_k[s] = max_{j ≠ k} E[s, j].

        The windows of consecutive m overlap, so their maxima come from one suffix maximum over the
        A frames before the first m and one prefix maximum over the frames of the block: O((A + n) · C · K)
        per block of n ≤ A frames rather than O(n · A · C · K). Ties go to the shortest lead-in."""
        n_lead = len(self.offsets) - 1
        if len(frames) > n_lead:  # one window split per chunk of at most A frames
            for at in range(0, len(frames), n_lead):
                self._fill_looks(frames[at : at + n_lead])
            return
        f0, n = int(frames[0]), len(frames)
        n_states = self.window.shape[1]
        ks = np.arange(n_states)
        s = np.arange(f0 - n_lead, f0 + n)  # every s any m of the block looks back to, and the m
        safe = np.maximum(s, 0)
        leaving = self.leaving[safe]  # (L, K + 1)
        first = np.argmax(leaving, axis=1)
        rows = np.arange(len(s))
        first_value = leaving[rows, first]
        leaving[rows, first] = _FORBIDDEN  # (a copy: fancy indexing above)
        second = np.argmax(leaving, axis=1)
        second_value = leaving[rows, second]
        is_first = ks[None, :] == first[:, None]  # (L, K)
        other = np.where(is_first, second_value[:, None], first_value[:, None])
        other = np.where((s >= 0)[:, None], other, _FORBIDDEN)
        other_from = np.where(is_first, second[:, None], first[:, None])
        own = self.prefix[frames[:, None], ks[None, :]]
        plain = other[n_lead:] - own  # no lead-in: s = m
        plain[~(self.usable[None, :] & np.isfinite(plain))] = _FORBIDDEN
        self.window[frames] = plain
        self.window_from[frames] = other_from[n_lead:]
        x = other[:-1, None, :] - self.lead_prefix[safe[:-1]][..., None]  # (A + n − 1, C, K), s < f0 + n − 1
        # m = f0 + i looks back to rows i .. i + A − 1 of x: rows i .. A − 1 (a suffix of the first A)
        # and rows A .. A + i − 1 (a prefix of the rest)
        head = x[:n_lead][::-1]  # from s = f0 − 1 down: a strict rise keeps the later s on ties
        head_max = np.maximum.accumulate(head, axis=0)
        idx = np.arange(n_lead)[:, None, None]
        rise = np.concatenate([np.ones_like(head[:1], dtype=bool), head[1:] > head_max[:-1]])
        head_at = np.maximum.accumulate(np.where(rise, idx, 0), axis=0)
        head_max, head_at = head_max[::-1][:n], (n_lead - 1 - head_at[::-1])[:n]  # rows of x, i = 0 .. n − 1
        tail = x[n_lead:]  # (n − 1, C, K)
        best, best_at = head_max, head_at
        if len(tail):
            tail_max = np.maximum.accumulate(tail, axis=0)
            idx = np.arange(len(tail))[:, None, None]
            rise = np.concatenate([np.ones_like(tail[:1], dtype=bool), tail[1:] >= tail_max[:-1]])
            tail_at = np.maximum.accumulate(np.where(rise, idx, 0), axis=0) + n_lead
            later = np.concatenate([np.zeros_like(tail_max[:1], dtype=bool), tail_max >= head_max[1:]])
            padded_max = np.concatenate([head_max[:1], tail_max])
            padded_at = np.concatenate([head_at[:1], tail_at])
            best = np.where(later, padded_max, head_max)
            best_at = np.where(later, padded_at, head_at)
        peak = best + self.lead_prefix[frames][..., None]  # (n, C, K)
        best_c = np.argmax(peak, axis=1)  # (n, K)
        value = np.take_along_axis(peak, best_c[:, None], axis=1)[:, 0] - own
        at = np.take_along_axis(best_at, best_c[:, None], axis=1)[:, 0]  # rows of x, (n, K)
        value[~(self.usable[None, :] & self.leads[None, :] & np.isfinite(value))] = _FORBIDDEN
        window_led, window_led_from, led_start = self.led_window
        window_led[frames] = value
        window_led_from[frames] = other_from[at, ks[None, :]]
        led_start[frames] = s[at]


def path_objective(
    scores: np.ndarray,
    states: np.ndarray,
    switch_cost: float,
    lead_scores: np.ndarray | None = None,
    max_lead_frames: int = 0,
    leading: Sequence[bool] | None = None,
    min_frames: int | Sequence[int] = 1,
    lead_looks: bool = False,
    min_led_frames: int | Sequence[int] | None = None,
) -> float:
    """The objective `best_path` maximises, for any state sequence (to rank other segmentations): each
    run takes its best lead-in that leaves at least `min_frames` of evidence."""
    checked = _checked(
        scores, switch_cost, min_frames, None, lead_scores, max_lead_frames, leading, lead_looks
    )
    scores, durations, _, lead_len, lead = checked
    led_durations = _led_durations(durations, min_led_frames if lead_looks else None, scores.shape[0])
    states = np.asarray(states, dtype=np.int64)
    total = float(scores[np.arange(len(states)), states].sum())
    before = scores.shape[1]  # the log's start
    for state, a, b in runs_of(states):
        longest = min(int(lead_len[state]), b - a - int(led_durations[state]))
        if longest > 0:
            looks = lead[a : a + longest] if lead_looks else lead[a : a + longest, before : before + 1]
            gain = np.cumsum(looks - scores[a : a + longest, state, None], axis=0)
            total += max(0.0, float(gain.max()))
        before = state
    return total - switch_cost * float(np.count_nonzero(np.diff(states)))


def _led_durations(durations: np.ndarray, min_led_frames, n_frames: int) -> np.ndarray:
    """The shortest evidence of a run with a lead-in: at least its plain minimum, clipped to T."""
    if min_led_frames is None:
        return durations
    led = np.broadcast_to(np.asarray(min_led_frames, dtype=np.int64), durations.shape)
    return np.maximum(durations, np.minimum(led, max(n_frames, 1)))


def _prefix(values: np.ndarray) -> np.ndarray:
    out = np.zeros((values.shape[0] + 1, values.shape[1]))
    np.cumsum(values, axis=0, out=out[1:])
    return out


def _checked(
    scores: np.ndarray,
    switch_cost: float,
    min_frames: int | Sequence[int],
    allowed: Sequence[bool] | None,
    lead_scores: np.ndarray | None,
    max_lead_frames: int,
    leading: Sequence[bool] | None,
    lead_looks: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Validated inputs: scores, durations (clipped to T), usable states, lead-in length per state and
    the lead scores (T × (K + 1))."""
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim != 2 or scores.shape[1] == 0:
        raise BrecError(f"scores must be a T × K matrix with K ≥ 1, got shape {scores.shape}")
    if switch_cost < 0:
        raise BrecError(f"the switching cost must be ≥ 0, got {switch_cost}")
    n_frames, n_states = scores.shape
    durations = np.broadcast_to(np.asarray(min_frames, dtype=np.int64), (n_states,)).copy()
    if np.any(durations < 1):
        raise BrecError(f"minimum durations must be ≥ 1 frame, got {list(durations)}")
    durations = np.minimum(durations, max(n_frames, 1))
    usable = np.ones(n_states, dtype=bool) if allowed is None else np.asarray(allowed, dtype=bool)
    if usable.shape != (n_states,) or not usable.any():
        raise BrecError("at least one state must be allowed")
    if max_lead_frames < 0:
        raise BrecError(f"the lead-in must be ≥ 0 frames, got {max_lead_frames}")
    may_lead = np.ones(n_states, dtype=bool) if leading is None else np.asarray(leading, dtype=bool)
    lead_len = np.where(may_lead, int(max_lead_frames), 0).astype(np.int64)
    if lead_scores is None:
        if lead_len.any():
            raise BrecError("a lead-in needs lead scores")
        lead = np.zeros((n_frames, n_states + 1))
    else:
        lead = np.asarray(lead_scores, dtype=np.float64)
        if lead_looks and lead.ndim == 2 and lead.shape[0] == n_frames and lead.shape[1] >= 1:
            pass
        elif lead.shape != (n_frames, n_states + 1):
            raise BrecError(f"lead scores must have shape ({n_frames}, {n_states + 1}), got {lead.shape}")
        if not np.all(np.isfinite(lead)):
            raise BrecError("lead scores must be finite (use a low score for a lead-in never to take)")
    return scores, durations, usable, lead_len, lead
