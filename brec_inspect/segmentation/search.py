"""The best segmentation of a score matrix: an exact Viterbi search over states with a switching cost, a
minimum duration per state and an optional lead-in at the start of each run (a semi-Markov search)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.segmentation.shared import prefix_sums as _prefix

MAX_FRAMES = 1_000_000_000
"""The longest search (the compiled pass keeps its back-pointers as 32-bit frame numbers up to 2 T + 2)."""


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
    prefix_sums: Callable[[np.ndarray], np.ndarray] | None = None,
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
    One compiled pass over the frames (`viterbi.forward`) keeps the maxima over the last A frames in
    monotonic queues: O(T · K · C) arithmetic, whatever the lead-in length.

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
        prefix_sums: where the prefix sums of the scores and of the lead scores come from (default:
            computed here); `shared.SharedInputs.prefix_sums` computes them once for many searches.
    Returns:
        The best Path. Ties go to the lower state index, the earlier switch and the shorter lead-in.
    """
    scores, durations, usable, lead_len, lead = _checked(
        scores, switch_cost, min_frames, allowed, lead_scores, max_lead_frames, leading, lead_looks
    )
    n_frames = scores.shape[0]
    if n_frames == 0:
        return Path(np.zeros(0, dtype=np.int64), 0.0)
    if n_frames > MAX_FRAMES:
        raise BrecError(f"the search takes at most {MAX_FRAMES:,} frames, got {n_frames:,}")
    led_durations = _led_durations(durations, min_led_frames, n_frames)
    led_code = n_frames + 1  # evidence_from ≥ this: the run's evidence starts at code − led_code, led in
    from brec_inspect.segmentation.viterbi import forward  # numba: imported (and loaded) on first search

    prefix = prefix_sums or _prefix
    final, evidence_from, window_from, lead_start, window_led_from, led_start = forward(
        prefix(scores), prefix(lead), float(switch_cost), durations, led_durations, usable,
        lead_len > 0, int(lead_len.max()), bool(lead_looks),
    )  # fmt: skip
    return trace_back(final, evidence_from, window_from, lead_start, window_led_from, led_start, led_code)


def trace_back(
    final: np.ndarray,
    evidence_from: np.ndarray,
    window_from: np.ndarray,
    lead_start: np.ndarray,
    window_led_from: np.ndarray,
    led_start: np.ndarray,
    led_code: int,
) -> Path:
    """The best path from the search's back-pointers: from the best final state, each run's evidence start
    (≥ `led_code`: led in), the state before it and where its lead-in starts, back to the log's start.

    Raises:
        BrecError: no path satisfies the minimum durations (every final score is −∞).
    """
    n_frames, n_states = len(evidence_from) - 1, final.shape[0]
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
        if before == n_states:  # the virtual state "before the log"
            break
        state, b = before, s
    return Path(states, objective)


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
