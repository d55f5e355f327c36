"""From activity levels to suggested segments: the skills (plus `unknown`) as states of a Viterbi search."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.results import UNKNOWN_SKILL, Segment
from brec_inspect.segmentation.quiet import DEFAULT_QUIET_TOLERANCE, DEFAULT_SIDE_QUIET_TOLERANCE, hold_quiet
from brec_inspect.segmentation.search import best_path, path_objective, runs_of
from brec_inspect.segmentation.shared import SharedInputs
from brec_inspect.stream import DEFAULT_RATE_HZ


@dataclass(frozen=True)
class SegmentationParams:
    """How readily the search opens a new segment. The defaults were chosen on draws of our own simulator
    only (`python -m bench.accuracy --tune` on tuning draws; the switching cost, 1.0 s rather than 1.5 s,
    on 16 spaced random draws with `python -m bench.draws`; findings in docs/experiments.md).

    switch_cost_s: activity·seconds a new segment must gain over staying in the current one (the search
        uses switch_cost_s × rate per switch, so it does not depend on the frame rate).
    min_duration_s: the shortest evidence of a skill's segment; shorter bursts are absorbed.
    unknown_level: the activity a skill must beat for a span to be that skill rather than `unknown`.
    unknown_min_duration_s: the shortest `unknown` segment (gaps between skills may be brief).
    lead_in_s: how long a segment may run before its skill's evidence begins. The approach to a wall or a
        corridor belongs to the skill that follows, but that skill's demonstration never shows it (every
        recognizer reads open floor as AVOID). A lead-in looks like one skill throughout, except on quiet
        frames, and scores that skill's activity less `lead_in_penalty` (see `search_terms`).
    lead_in_penalty: activity per frame a lead-in gives up against a real segment of the skill it looks like.
    lead_in_min_evidence_s: the shortest evidence of a segment that begins with a lead-in (≥ min_duration_s),
        so that two short segments in a row stay two skills instead of the first becoming an approach.
    quiet_tolerance: how far beyond its rest level (the library's `sensor_rest`, scaled), on the side where
        it sees something, any sensor may read on a quiet frame (nothing in sight; segmentation/quiet.py).
        On quiet frames a lead-in scores the best activity of any skill, so an approach can begin with a
        turn that reads as another skill. 0 turns quiet frames off; do so for a library whose
        demonstrations see something most of the time.
    side_quiet_tolerance: the same for the library's side sensors (`SkillLibrary.side_sensors`): a wall
        beside the robot, further off than any skill follows it, is still nothing in sight.
    quiet_hold: a segment may hold the first seconds of a quiet run after it, as long as its skill's own
        demonstrations stay quiet that long (the library's `quiet_hold_s`): a skill such as a slalom is not
        over when the last obstacle goes out of sight.
    """

    switch_cost_s: float = 1.0
    min_duration_s: float = 3.0
    unknown_level: float = 0.1
    unknown_min_duration_s: float = 3.0
    lead_in_s: float = 8.0
    lead_in_penalty: float = 0.02
    lead_in_min_evidence_s: float = 15.0
    quiet_tolerance: float = DEFAULT_QUIET_TOLERANCE
    side_quiet_tolerance: float = DEFAULT_SIDE_QUIET_TOLERANCE
    quiet_hold: bool = True

    def __post_init__(self) -> None:
        if self.switch_cost_s < 0:
            raise BrecError(f"the switching cost must be ≥ 0, got {self.switch_cost_s}")
        if (
            min(self.min_duration_s, self.unknown_min_duration_s, self.lead_in_s, self.lead_in_min_evidence_s)
            < 0
        ):
            raise BrecError("minimum durations and the lead-in must be ≥ 0 s")
        if not 0 <= self.quiet_tolerance <= 1:
            raise BrecError(f"the quiet tolerance must be in [0, 1], got {self.quiet_tolerance}")
        if not 0 <= self.side_quiet_tolerance <= 1:
            raise BrecError(
                f"the side sensors' quiet tolerance must be in [0, 1], got {self.side_quiet_tolerance}"
            )
        if not 0 <= self.unknown_level <= 1:
            raise BrecError(f"the unknown level must be in [0, 1], got {self.unknown_level}")


@dataclass(frozen=True)
class Segmentation:
    """One segmentation of a log: a state per frame (skill index, or len(skills) for `unknown`), the
    segments it makes, and its score (the search's objective per frame, comparable across segmentations
    scored with the same activity and parameters)."""

    states: np.ndarray
    segments: tuple[Segment, ...]
    score: float


def state_scores(
    activity: np.ndarray, unknown_level: float, shared: SharedInputs | None = None
) -> np.ndarray:
    """The per-frame score of every state: a skill's activity, and a constant level for `unknown`
    (computed once per activity and level with `shared`)."""
    activity = np.asarray(activity, dtype=np.float64)
    if shared is not None:
        return shared.get(
            "states", (activity,), (unknown_level,), lambda: state_scores(activity, unknown_level)
        )
    unknown = np.full((activity.shape[0], 1), unknown_level)
    return np.hstack([activity, unknown])


def frames_for(seconds: float, rate_hz: float) -> int:
    return max(1, round(seconds * rate_hz))


def segment_activity(
    activity: np.ndarray,
    skills: Sequence[str],
    time_s: np.ndarray,
    params: SegmentationParams | None = None,
    allowed: Sequence[str] | None = None,
    quiet: np.ndarray | None = None,
    hold_s: Sequence[float] | None = None,
) -> Segmentation:
    """The best segmentation of one activity matrix (T × n_skills, columns in `skills` order).

    Args:
        allowed: the skills the search may use (default all); `unknown` is always allowed.
        quiet: (T,) bool, the frames with nothing in sight (`SkillLibrary.quiet_frames`; None: none).
        hold_s: per skill, how long its segments may hold a quiet run that follows them
            (`SkillLibrary.quiet_hold_s`; None: no holds). With holds the search runs twice: the
            first finds which segment is in progress when each quiet run begins, the second searches
            the activity that `held_activity` makes of it.
    """
    params = params or SegmentationParams()
    activity, time_s, usable = _checked(activity, skills, time_s, allowed)
    quiet = _checked_quiet(quiet, len(time_s))
    activity = held_activity(activity, skills, time_s, params, quiet, hold_s, allowed)
    states = _search(activity, time_s, params, usable, quiet)
    return make_segmentation(states, activity, skills, time_s, params, quiet)


def held_activity(
    activity: np.ndarray,
    skills: Sequence[str],
    time_s: np.ndarray,
    params: SegmentationParams,
    quiet: np.ndarray | None,
    hold_s: Sequence[float] | None,
    allowed: Sequence[str] | None = None,
) -> np.ndarray:
    """The activity the search scores once segments hold the quiet runs that follow them (see
    brec_inspect.segmentation.quiet): each quiet run's first hold_s[k] seconds score as the best skill
    for k, the skill of the segment the search (without holds) has in progress when the run begins.
    Unchanged without quiet frames, holds, or with `params.quiet_hold` off."""
    activity, time_s, usable = _checked(activity, skills, time_s, allowed)
    if quiet is None or hold_s is None or not params.quiet_hold or params.quiet_tolerance <= 0:
        return activity
    if len(hold_s) != len(skills):
        raise BrecError(f"{len(hold_s)} hold times for {len(skills)} skills {list(skills)}")
    rate = rate_of(time_s)
    hold_frames = [round(max(float(h), 0.0) * rate) for h in hold_s]
    if not any(hold_frames):
        return activity
    quiet = _checked_quiet(quiet, len(time_s))
    states = _search(activity, time_s, params, usable, quiet)
    return hold_quiet(activity, states, quiet, hold_frames)


def _checked(
    activity: np.ndarray, skills: Sequence[str], time_s: np.ndarray, allowed: Sequence[str] | None
) -> tuple[np.ndarray, np.ndarray, list[bool]]:
    """The activity and clock as float arrays, and the states the search may use (skills + unknown)."""
    activity = np.asarray(activity, dtype=np.float64)
    time_s = np.asarray(time_s, dtype=np.float64)
    if activity.ndim != 2 or activity.shape != (len(time_s), len(skills)):
        raise BrecError(
            f"activity has shape {activity.shape}, expected ({len(time_s)}, {len(skills)}) "
            f"for skills {list(skills)}"
        )
    usable = [True] * (len(skills) + 1)
    if allowed is not None:
        unknown_names = sorted(set(allowed) - set(skills) - {UNKNOWN_SKILL})
        if unknown_names:
            raise BrecError(f"skills {unknown_names} are not in the library {list(skills)}")
        usable = [s in allowed for s in skills] + [True]
    return activity, time_s, usable


def _search(
    activity: np.ndarray,
    time_s: np.ndarray,
    params: SegmentationParams,
    usable: list[bool],
    quiet: np.ndarray | None,
) -> np.ndarray:
    terms = search_terms(activity, rate_of(time_s), params, np.asarray(usable[:-1]), quiet)
    return best_path(state_scores(activity, params.unknown_level), allowed=usable, **terms).states


def _checked_quiet(quiet: np.ndarray | None, n_frames: int) -> np.ndarray | None:
    if quiet is None:
        return None
    quiet = np.asarray(quiet, dtype=bool)
    if quiet.shape != (n_frames,):
        raise BrecError(f"the quiet frames have shape {quiet.shape}, expected ({n_frames},)")
    return quiet


def search_terms(
    activity: np.ndarray,
    rate: float,
    params: SegmentationParams,
    usable: np.ndarray | None = None,
    quiet: np.ndarray | None = None,
    shared: SharedInputs | None = None,
) -> dict:
    """The switching cost, minimum durations and lead-in of the search, in frames at `rate` (the lead-in
    scores computed once per activity, usable skills and penalty with `shared`).

    A lead-in looks like one usable skill throughout (`best_path`'s `lead_looks`) and scores that skill's
    activity less the penalty: the approach (crossing open floor, lining up with a corridor) is one
    manoeuvre that resembles some skill, so a lead-in cannot join the crossing and the short evidence of
    another skill after it into one approach (the L-demonstration's 7.5-s FRW segment survives an 8-s
    lead-in). Looking like the skill being left never pays (staying in it scores the same without the
    penalty), so a lead-in never eats the previous segment's evidence.

    On `quiet` frames (nothing in sight, see `SegmentationParams.quiet_tolerance`) every look scores the
    best usable skill's activity less the penalty: a lead-in may then begin with a turn that reads as
    another skill (the first turn towards a wall after AVOID) and go on as a crossing that reads as
    AVOID. Where anything is in sight the lead-in keeps its one look. A quiet crossing followed by a short
    segment of another skill can thus form one lead-in where, without quiet frames, the crossing's look
    would have stopped it; the minimum evidence after a lead-in (`lead_in_min_evidence_s`) is what keeps
    such a short segment (the L-demonstration's FRW) a segment of its own.
    """
    n_skills = activity.shape[1]
    usable = np.ones(n_skills, dtype=bool) if usable is None else np.asarray(usable, dtype=bool)
    durations = [frames_for(params.min_duration_s, rate)] * n_skills
    durations.append(frames_for(params.unknown_min_duration_s, rate))
    terms: dict = {"switch_cost": params.switch_cost_s * rate, "min_frames": durations}
    lead_frames = round(params.lead_in_s * rate)
    if lead_frames == 0 or not usable.any():
        return terms
    on_quiet = quiet is not None and params.quiet_tolerance > 0

    def looks() -> np.ndarray:
        lead = activity[:, usable] - params.lead_in_penalty
        if on_quiet:
            best = lead.max(axis=1, keepdims=True)
            lead = np.where(np.asarray(quiet, dtype=bool)[:, None], best, lead)
        return lead

    if shared is None:
        lead = looks()
    else:
        sources = (activity, quiet if on_quiet else None)
        lead = shared.get("looks", sources, (*usable.tolist(), params.lead_in_penalty), looks)
    terms.update(
        lead_scores=lead, max_lead_frames=lead_frames, leading=[True] * n_skills + [False], lead_looks=True,
        min_led_frames=frames_for(params.lead_in_min_evidence_s, rate),
    )  # fmt: skip
    return terms


def make_segmentation(
    states: np.ndarray,
    activity: np.ndarray,
    skills: Sequence[str],
    time_s: np.ndarray,
    params: SegmentationParams,
    quiet: np.ndarray | None = None,
    shared: SharedInputs | None = None,
) -> Segmentation:
    """Segments and score of a given state sequence, scored with `params` and the `quiet` frames (so
    any segmentation, however it was found, can be ranked against the others); `shared`: the scores and
    lead-in scores of earlier calls with the same activity, parameters and quiet frames."""
    quiet = _checked_quiet(quiet, len(states))
    levels = np.asarray(activity, dtype=np.float64)
    if shared is None:
        rate = rate_of(time_s)
    else:  # a median over the whole clock: once per analysis, not twice per interpretation
        rate = float(shared.get("rate", (time_s,), (), lambda: np.asarray(rate_of(time_s))))
    terms = search_terms(levels, rate, params, quiet=quiet, shared=shared)
    objective = path_objective(state_scores(levels, params.unknown_level, shared), states, **terms)
    score = objective / max(len(states), 1)
    return Segmentation(np.asarray(states), segments_of(states, activity, skills, time_s, rate), score)


def segments_of(
    states: np.ndarray, activity: np.ndarray, skills: Sequence[str], time_s: np.ndarray,
    rate: float | None = None,
) -> tuple[Segment, ...]:  # fmt: skip
    """The runs of `states` as Segments. Boundaries fall on sample times: a segment starts at its first
    sample and ends where the next one starts; the last ends one sample period after the last sample, so
    [start_s, end_s) covers exactly the segment's samples. A skill segment's score is the skill's mean
    activity over it; an `unknown` segment's is the mean of 1 − the highest activity (how surely no
    skill is active). `rate`: rate_of(time_s), where the caller has it."""
    names = [*skills, UNKNOWN_SKILL]
    rate = rate_of(time_s) if rate is None else rate
    segments = []
    for state, a, b in runs_of(np.asarray(states)):
        end = float(time_s[b]) if b < len(time_s) else float(time_s[-1]) + (1.0 / rate if rate > 0 else 0.0)
        if state < len(skills):
            score = float(np.mean(activity[a:b, state]))
        else:
            score = float(np.mean(1.0 - activity[a:b].max(axis=1))) if activity.shape[1] else 1.0
        segments.append(Segment(float(time_s[a]), end, names[state], score))
    return tuple(segments)


def rate_of(time_s: np.ndarray) -> float:
    """The sampling rate of an (evenly sampled) clock; the paper's 10 Hz for a single sample, which has
    no clock of its own (its segment then lasts one sample period of that rate)."""
    if len(time_s) < 2:
        return DEFAULT_RATE_HZ
    dt = float(np.median(np.diff(time_s)))
    if dt <= 0:
        raise BrecError("the analysis clock must increase")
    return 1.0 / dt
