"""Alternative interpretations of one demonstration, ranked by score, best first.

The paper's point (§V–VII): "there is no reason to claim that a sequence of FLW, FRW, FLW, ... is more, or
less 'correct' than the SLALOM skill". So besides the best segmentation we search for other readings:
the same activity segmented more coarsely (higher switching cost) or with / without lead-ins; each
recognizer's own reading (segmenting its activity alone, as the paper's figures 4–9 compare them); and
the best reading that does without the skills the best one uses (without SLALOM, the slalom becomes
FLW/FRW/...; without FLW and FRW, it is a SLALOM) or without one of its minor skills. That other answer
may itself be one skill that hides a third: a slalom without SLALOM often reads as AVOID (a slalom is
avoiding its cones), and only without SLALOM and AVOID as FLW/FRW/... So the question is asked once more
(`further_answers`): the best reading without every skill of the best one and of the other answer. On 24
slaloms of 8 random-domain draws of our simulator this raised the FLW/FRW reading's best frame accuracy
among the top three from 0.23 to 0.46 on average (10 up, none down; docs/experiments.md). Every candidate is
scored with the *default* objective, so the ranking is fair and the default segmentation, being that
objective's exact optimum, always comes first. Where the default combination counts Context-Comparison
twice, the other readings are searched and ranked on the combination that counts every recognizer once
(`alternatives`; segmentation/combine.py, ALTERNATIVE_WEIGHTS says why), after the default segmentation.
Candidates that differ from a better-ranked one in less than a fifth of the frames are the same reading and
are dropped.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from brec_inspect.results import UNKNOWN_SKILL, Interpretation
from brec_inspect.segmentation import Segmentation, SegmentationParams, make_segmentation, segment_activity
from brec_inspect.segmentation.search import best_path
from brec_inspect.segmentation.segmenter import held_activity, rate_of, search_terms, state_scores
from brec_inspect.segmentation.shared import SharedInputs

SEARCH_THREADS = max(1, min(4, os.cpu_count() or 1))
"""Searches run at once: they are independent, and the compiled search runs without the GIL."""


@dataclass(frozen=True)
class InterpretationParams:
    """How the alternatives are searched for.

    granularity: switching-cost multipliers for the coarser / finer readings (1 is the default one).
    exclude_skills: also search for the best reading without some of the skills the best reading uses
        (see `exclusions`).
    further_answers: how many times to ask once more what else the log could be: the best reading
        without every skill of the best one and of the answers found so far.
    minor_share: a skill covering less than this share of the best reading is minor.
    min_difference: the fraction of frames an interpretation must differ in from every better-ranked one
        to count as another reading.
    max_interpretations: how many to keep (the best first).
    lead_in_s, lead_in_penalty: the lead-in of the alternative reading in which each segment may begin
        with its approach, used only when the segmentation parameters have none (the defaults do: then
        the literal reading without lead-ins is the alternative).
    """

    granularity: tuple[float, ...] = (4.0, 16.0, 64.0)
    exclude_skills: bool = True
    further_answers: int = 1
    minor_share: float = 1 / 3
    min_difference: float = 0.2
    max_interpretations: int = 5
    lead_in_s: float = 8.0
    lead_in_penalty: float = 0.05


def interpret(
    activity: np.ndarray,
    skills: Sequence[str],
    time_s: np.ndarray,
    params: SegmentationParams | None = None,
    search: InterpretationParams | None = None,
    other_activity: Mapping[str, np.ndarray] | None = None,
    quiet: np.ndarray | None = None,
    hold_s: Sequence[float] | None = None,
    alternatives: np.ndarray | None = None,
) -> tuple[Interpretation, ...]:
    """The ranked interpretations of one activity matrix; [0] is the default segmentation.

    Args:
        alternatives: another activity matrix the other readings are searched and ranked on (None:
            `activity`; brec_inspect.segmentation.combine.ALTERNATIVE_WEIGHTS says why the default
            combination has one). [0] stays the default segmentation of `activity`; the others follow
            it in the order of their own objective, and its score is `activity`'s objective, theirs
            the alternatives'.
        quiet: the frames with nothing in sight (see `segment_activity`), used by every search.
        hold_s: how long each skill may hold a quiet run (see `segment_activity`). The holds of the
            default segmentation make the activity every reading is searched and scored on, so all
            are ranked by one objective, whose exact optimum is the default segmentation.
        other_activity: other recognizers' activity ({"AANN-Comparison": T × n_skills, ...}); each one's best
            segmentation becomes a candidate too (the paper's figures: AANN reads the slalom as FRW,
            FLW, FRW, ..., where other methods see one skill), scored like every other on `activity`.
    """
    params = params or SegmentationParams()
    search = search or InterpretationParams()
    first = None
    if alternatives is not None:
        first = segment_activity(activity, skills, time_s, params, quiet=quiet, hold_s=hold_s)
        activity = alternatives
    activity = held_activity(activity, skills, time_s, params, quiet, hold_s)

    rate = rate_of(time_s)
    shared = SharedInputs()  # what the searches and scores below have in common, computed once
    with ThreadPoolExecutor(max_workers=SEARCH_THREADS) as pool:

        def segment(levels, parameters, allowed=None) -> Future[np.ndarray]:
            """The states of the best segmentation of `levels` under `parameters`, searched in the pool
            (the compiled search releases the GIL): the search alone, as the candidate is scored once,
            with the default parameters, by `add`. The inputs of searches of `activity` are shared;
            those of another recognizer's activity or of fewer skills serve one search and are made and
            dropped in it, so that no more of them are held at a time than there are searches running."""

            def run() -> np.ndarray:
                usable = np.array([allowed is None or s in allowed for s in skills], dtype=bool)
                own = np.asarray(levels, dtype=np.float64)
                scores = state_scores(own, parameters.unknown_level, shared if levels is activity else None)
                common = shared if levels is activity and allowed is None else None
                terms = search_terms(own, rate, parameters, usable, quiet, common)
                path = best_path(scores, allowed=[*usable, True], prefix_sums=shared.prefix_sums, **terms)
                return path.states

            return pool.submit(run)

        pending: list[tuple[str, Future[np.ndarray]]] = []

        def add(name: str, states: Future[np.ndarray]) -> None:
            pending.append((name, states))

        add("best", segment(activity, params))
        for factor in search.granularity:
            alt = dataclasses.replace(params, switch_cost_s=params.switch_cost_s * factor)
            add(f"{'coarser' if factor > 1 else 'finer'} (switching cost ×{factor:g})",
                segment(activity, alt))  # fmt: skip
        # A long lead-in can swallow a short segment whole; the literal reading (each segment starts
        # where its evidence does) is searched too, alone and with every exclusion. When the parameters
        # have none, the reading where approaches belong to the skill that follows is an alternative.
        literal = dataclasses.replace(params, lead_in_s=0.0) if params.lead_in_s > 0 else None
        if literal is not None:
            add("without lead-ins", segment(activity, literal))
        elif search.lead_in_s > 0:
            led = dataclasses.replace(
                params, lead_in_s=search.lead_in_s, lead_in_penalty=search.lead_in_penalty
            )
            add(f"with {search.lead_in_s:g}-s lead-ins", segment(activity, led))
        for method, levels in (other_activity or {}).items():
            add(f"as {method} reads it", segment(levels, params))
        best = make_segmentation(pending[0][1].result(), activity, skills, time_s, params, quiet, shared)
        if search.exclude_skills:
            sets = exclusions(best, search.minor_share)
            found: dict[tuple[str, ...], Future[np.ndarray]] = {}
            for excluded in sets:
                allowed = [s for s in skills if s not in excluded]
                if not allowed:
                    continue  # the best reading uses every skill: nothing else to read it as
                found[tuple(excluded)] = segment(activity, params, allowed)
                add(f"without {', '.join(excluded)}", found[tuple(excluded)])
                if literal is not None:
                    add(f"without {', '.join(excluded)} and lead-ins",
                        segment(activity, literal, allowed))  # fmt: skip
            # the other answer (without all the best reading's skills, the last set), asked again
            excluded = list(sets[-1]) if sets else []
            answer = found.get(tuple(excluded))
            for _ in range(search.further_answers if answer is not None else 0):
                other = make_segmentation(answer.result(), activity, skills, time_s, params, quiet, shared)
                excluded += [s for s in skill_shares(other) if s not in excluded]
                allowed = [s for s in skills if s not in excluded]
                if not allowed:
                    break
                answer = segment(activity, params, allowed)
                add(f"without {', '.join(excluded)}", answer)
        candidates = [("best", best)] + [
            (name, make_segmentation(states.result(), activity, skills, time_s, params, quiet, shared))
            for name, states in pending[1:]
        ]
    if first is not None:
        candidates = [("best", first), ("best of the alternatives' combination", best), *candidates[1:]]
    return rank(candidates, search, first_fixed=first is not None)


def exclusions(best: Segmentation, minor_share: float) -> list[list[str]]:
    """The skill sets to search without: each minor skill of the best reading alone (does the reading
    hold without this detour?), and all its skills at once, last (what else the demonstration could be:
    without FLW and FRW, the slalom is a SLALOM). A major skill is not dropped alone: the best reading
    without it is a patchwork of the two readings above, not a reading of its own."""
    share = skill_shares(best)
    sets = [[skill] for skill in minor_skills(best, minor_share)]
    if share and list(share) not in sets:
        sets.append(list(share))
    return sets


def skill_shares(reading: Segmentation) -> dict[str, float]:
    """Each skill's share of the reading's time, in order of first appearance (`unknown` left out)."""
    total = sum(seg.duration_s for seg in reading.segments) or 1.0
    share: dict[str, float] = {}
    for seg in reading.segments:
        if seg.skill != UNKNOWN_SKILL:
            share[seg.skill] = share.get(seg.skill, 0.0) + seg.duration_s / total
    return share


def minor_skills(reading: Segmentation, minor_share: float) -> list[str]:
    """The skills that cover less than `minor_share` of the reading: its detours."""
    return [skill for skill, part in skill_shares(reading).items() if part < minor_share]


def rescore(
    found: Segmentation, activity: np.ndarray, skills: Sequence[str], time_s: np.ndarray,
    params: SegmentationParams, quiet: np.ndarray | None = None,
) -> Segmentation:  # fmt: skip
    """The same states, scored with the default parameters."""
    return make_segmentation(found.states, activity, skills, time_s, params, quiet)


def rank(
    candidates: Sequence[tuple[str, Segmentation]], search: InterpretationParams, first_fixed: bool = False
) -> tuple[Interpretation, ...]:
    """Best first (the first candidate wins ties; with `first_fixed` it comes first whatever its score),
    dropping those too close to a better one: the same sequence of skills with boundaries that differ in
    fewer than `min_difference` of the frames. A reading with another sequence of skills is another
    reading, however close (the slalom's FLW FRW FLW FRW FLW is not the same answer as FLW FRW FLW)."""
    fixed = [0] if first_fixed else []
    order = fixed + sorted(range(len(fixed), len(candidates)), key=lambda i: (-candidates[i][1].score, i))
    kept: list[tuple[str, Segmentation]] = []
    for i in order:
        name, seg = candidates[i]
        sequence = tuple(s.skill for s in seg.segments)
        if all(
            np.mean(seg.states != other.states) >= search.min_difference
            or sequence != tuple(s.skill for s in other.segments)
            for _, other in kept
        ):
            kept.append((name, seg))
        if len(kept) == search.max_interpretations:
            break
    return tuple(Interpretation(seg.score, seg.segments, name) for name, seg in kept)
