"""The Viterbi search, the segmenter and the metrics, on activity matrices built to look like the paper's
figures 4–9: jagged, noisy, one skill's curve well below the others', gaps at the transitions."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from brec_inspect.results import UNKNOWN_SKILL, Segment
from brec_inspect.segmentation import SegmentationParams, segment_activity
from brec_inspect.segmentation.metrics import (
    argmax_labels,
    boundaries_of,
    boundary_f1,
    boundary_offsets,
    frame_accuracy,
    frame_labels,
)
from brec_inspect.segmentation.search import best_path, path_objective, runs_of

SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
RATE = 10.0


def paper_like_activity(
    truth: list[tuple[str, float]], seed: int, gap_s: float = 1.5
) -> tuple[np.ndarray, np.ndarray, list[Segment]]:
    """An activity matrix for a task made of (skill, duration_s) parts, and its truth.

    The true skill's level wanders around 0.55 (CORRIDOR's around 0.4, as AANN's low CORRIDOR in fig. 5),
    drops out now and then for a few samples; the other skills sit near 0.25 with spikes above the true
    one; after each transition every curve collapses for `gap_s` (figs. 6 and 9).
    """
    rng = np.random.default_rng(seed)
    n = round(sum(d for _, d in truth) * RATE)
    time_s = np.arange(n) / RATE
    activity = 0.25 + 0.12 * rng.standard_normal((n, len(SKILLS)))
    segments, start = [], 0
    for skill, duration in truth:
        stop = start + round(duration * RATE)
        level = 0.4 if skill == "CORRIDOR" else 0.55
        k = SKILLS.index(skill)
        activity[start:stop, k] = level + 0.15 * rng.standard_normal(stop - start)
        dropouts = rng.random(stop - start) < 0.08
        activity[start:stop, k][dropouts] = 0.05
        if start > 0:
            activity[start : start + round(gap_s * RATE)] *= 0.3
        segments.append(Segment(start / RATE, stop / RATE, skill, 1.0))
        start = stop
    spikes = rng.random(activity.shape) < 0.05
    activity[spikes] = 0.9
    return np.clip(activity, 0.0, 1.0), time_s, segments


L_TASK = [("FLW", 14.0), ("FRW", 7.5), ("CORRIDOR", 10.5), ("FLW", 7.0)]
SYNTHETIC = SegmentationParams(
    switch_cost_s=0.3, min_duration_s=2.0, unknown_min_duration_s=2.0, lead_in_s=0.0
)
"""For the synthetic curves here (whose margins are larger than the calibrated activity's), no lead-in."""


@pytest.mark.parametrize("lead_looks", [False, True])
def test_best_path_is_the_exact_optimum_of_brute_force(lead_looks: bool) -> None:
    """Every state sequence of tiny random cases, with minimum durations, excluded states and lead-ins
    scored by the state before (or by one look throughout): the search finds the exact optimum, and
    path_objective agrees."""
    rng = np.random.default_rng(1)
    for case in range(160):
        n_frames, n_states = int(rng.integers(1, 7)), int(rng.integers(1, 4))
        scores = rng.random((n_frames, n_states))
        cost = float(rng.random() * 1.5)
        durations = rng.integers(1, 4, size=n_states)
        allowed = rng.random(n_states) < 0.8
        allowed[rng.integers(n_states)] = True
        lead_frames = int(rng.integers(0, 4)) if case % 2 else 0
        leading = rng.random(n_states) < 0.7
        lead = rng.random((n_frames, int(rng.integers(1, 4)) if lead_looks else n_states + 1)) * 1.2
        terms = {
            "lead_scores": lead,
            "max_lead_frames": lead_frames,
            "leading": leading,
            "lead_looks": lead_looks,
        }
        if lead_looks:
            terms["min_led_frames"] = rng.integers(1, 5, size=n_states)
        feasible = [
            np.array(seq)
            for seq in itertools.product(np.flatnonzero(allowed), repeat=n_frames)
            if all(b - a >= min(durations[v], n_frames) for v, a, b in runs_of(np.array(seq)))
        ]
        best = max(path_objective(scores, seq, cost, min_frames=durations, **terms) for seq in feasible)
        path = best_path(scores, cost, durations, allowed, **terms)
        assert path.objective == pytest.approx(best, abs=1e-9)
        assert path_objective(scores, path.states, cost, min_frames=durations, **terms) == pytest.approx(
            path.objective, abs=1e-9
        )
        assert all(b - a >= min(durations[v], n_frames) and allowed[v] for v, a, b in path.runs)


def test_without_cost_or_minimum_the_search_is_the_frame_argmax() -> None:
    scores = np.random.default_rng(2).random((200, 4))
    assert np.array_equal(best_path(scores, 0.0, 1).states, np.argmax(scores, axis=1))


def test_a_short_burst_is_absorbed_and_a_long_one_kept() -> None:
    scores = np.zeros((60, 2))
    scores[:, 0] = 1.0
    scores[20:24, :] = [0.0, 1.0]  # 4 frames of state 1: shorter than the minimum of 5
    scores[40:50, :] = [0.0, 1.0]  # 10 frames: kept
    path = best_path(scores, switch_cost=2.0, min_frames=5)
    assert path.runs == [(0, 0, 40), (1, 40, 50), (0, 50, 60)]


def test_switching_cost_decides_whether_a_segment_pays_for_itself() -> None:
    scores = np.zeros((30, 2))
    scores[:, 0] = 0.5
    scores[10:20, 1] = 0.8  # 10 frames gaining 0.3 each: 3.0 in all
    assert len(best_path(scores, 1.4, 1).runs) == 3  # two switches cost 2.8 < 3.0
    assert len(best_path(scores, 1.6, 1).runs) == 1  # 3.2 > 3.0


def test_excluded_states_are_never_used() -> None:
    scores = np.random.default_rng(3).random((100, 3))
    states = best_path(scores, 0.2, 2, allowed=[True, False, True]).states
    assert 1 not in set(states.tolist())
    with pytest.raises(BrecError):
        best_path(scores, 0.2, 2, allowed=[False, False, False])


def test_paper_like_jagged_curves_are_segmented_like_the_truth() -> None:
    for seed in range(3):
        activity, time_s, truth = paper_like_activity(L_TASK, seed)
        found = segment_activity(activity, SKILLS, time_s, SYNTHETIC)
        predicted = frame_labels(found.segments, time_s)
        assert frame_accuracy(predicted, truth, time_s) >= 0.95
        assert [s.skill for s in found.segments] == [s for s, _ in L_TASK]
        assert boundary_f1(boundaries_of(found.segments), boundaries_of(truth)).f1 == 1.0
        # the frame-wise arg-max, by contrast, flickers
        assert len(runs_of(np.argmax(activity, axis=1))) > 10 * len(L_TASK)


def test_segments_are_contiguous_and_start_on_sample_times() -> None:
    activity, time_s, _ = paper_like_activity(L_TASK, 4)
    found = segment_activity(activity, SKILLS, time_s, SYNTHETIC)
    assert found.segments[0].start_s == time_s[0]
    assert found.segments[-1].end_s == pytest.approx(time_s[-1] + 1 / RATE)
    for a, b in itertools.pairwise(found.segments):
        assert a.end_s == b.start_s and a.skill != b.skill
        assert b.start_s in set(time_s.tolist())
    for seg in found.segments:
        frames = (time_s >= seg.start_s) & (time_s < seg.end_s)
        k = SKILLS.index(seg.skill)
        assert seg.score == pytest.approx(activity[frames, k].mean())


def test_no_active_skill_is_unknown() -> None:
    activity, time_s, _ = paper_like_activity([("FLW", 10.0), ("AVOID", 10.0)], 5)
    activity[30:70] = 0.02  # four seconds where nothing fits
    found = segment_activity(activity, SKILLS, time_s, dataclasses.replace(SYNTHETIC, unknown_level=0.3))
    assert [s.skill for s in found.segments] == ["FLW", UNKNOWN_SKILL, "FLW", "AVOID"]
    unknown = found.segments[1]
    assert unknown.start_s == pytest.approx(3.0, abs=0.2) and unknown.end_s == pytest.approx(7.0, abs=0.2)
    frames = (time_s >= unknown.start_s) & (time_s < unknown.end_s)
    assert unknown.score == pytest.approx(
        np.mean(1 - activity[frames].max(axis=1))
    )  # how surely none is active
    assert unknown.score > 0.9


def test_bad_input_is_refused_in_one_line() -> None:
    time_s = np.arange(10) / RATE
    with pytest.raises(BrecError, match="shape"):
        segment_activity(np.zeros((10, 2)), SKILLS, time_s)
    with pytest.raises(BrecError, match="not in the library"):
        segment_activity(np.zeros((10, 5)), SKILLS, time_s, allowed=["JUMP"])
    with pytest.raises(BrecError):
        SegmentationParams(switch_cost_s=-1)


def test_boundary_f1_matches_each_true_point_once() -> None:
    assert boundary_f1([10.0, 20.0], [10.5, 21.9]).f1 == 1.0
    score = boundary_f1([10.0, 10.4, 30.0], [10.2, 20.0])  # one match; 10.4 is a duplicate, 30 is off
    assert (score.matched, score.precision, score.recall) == (1, pytest.approx(1 / 3), 0.5)
    assert boundary_f1([], []).f1 == 1.0
    assert boundary_f1([5.0], []).f1 == 0.0
    assert boundary_f1([10.0], [12.5]).f1 == 0.0


def test_boundary_offsets_say_which_way_each_true_point_was_missed() -> None:
    truth = [Segment(0.0, 10.0, "SLALOM", 1.0), Segment(10.0, 20.0, "FRW", 1.0),
             Segment(20.0, 25.0, "FRW", 1.0), Segment(25.0, 40.0, "AVOID", 1.0)]  # fmt: skip
    found = [
        Segment(0.0, 6.5, "SLALOM", 1.0),
        Segment(6.5, 26.0, "FRW", 1.0),
        Segment(26.0, 40.0, "AVOID", 1.0),
    ]
    offsets = boundary_offsets(found, truth)  # 20.0 is no boundary: FRW goes on
    assert [(o.time_s, o.ending, o.starting) for o in offsets] == [
        (10.0, "SLALOM", "FRW"),
        (25.0, "FRW", "AVOID"),
    ]
    assert [o.offset_s for o in offsets] == [pytest.approx(-3.5), pytest.approx(1.0)]
    assert [o.offset_s for o in boundary_offsets([Segment(0.0, 40.0, "FRW", 1.0)], truth)] == [None, None]
    assert boundary_offsets(found, [Segment(0.0, 40.0, "FRW", 1.0)]) == []


def test_frame_accuracy_ignores_the_margin_around_true_boundaries() -> None:
    time_s = np.arange(100) / RATE
    truth = [Segment(0.0, 5.0, "FLW", 1.0), Segment(5.0, 10.0, "FRW", 1.0)]
    shifted = frame_labels([Segment(0.0, 5.8, "FLW", 1.0), Segment(5.8, 10.0, "FRW", 1.0)], time_s)
    assert frame_accuracy(shifted, truth, time_s, ignore_s=1.0) == 1.0
    assert frame_accuracy(shifted, truth, time_s, ignore_s=0.0) == pytest.approx(1 - 7 / 99)  # 5.0 is ignored
    activity = np.zeros((100, 2))
    activity[:, 1] = 1.0
    assert frame_accuracy(argmax_labels(activity, ["FLW", "FRW"]), truth, time_s, 0.0) == 49 / 99


def slalom_like_activity(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Five cones: SLALOM fairly active throughout, FLW and FRW taking turns (each a bit higher than
    SLALOM while it lasts), the other skills low — the two readings of the paper's Slalom-demonstration."""
    rng = np.random.default_rng(seed)
    n = 300
    time_s = np.arange(n) / RATE
    activity = 0.15 + 0.08 * rng.standard_normal((n, len(SKILLS)))
    activity[:, SKILLS.index("SLALOM")] = 0.5 + 0.1 * rng.standard_normal(n)
    for i, start in enumerate(range(0, n, 50)):
        k = SKILLS.index("FLW" if i % 2 == 0 else "FRW")
        activity[start : start + 50, k] = 0.58 + 0.1 * rng.standard_normal(min(50, n - start))
    return np.clip(activity, 0, 1), time_s


def test_interpretations_are_ranked_distinct_and_start_with_the_segments() -> None:
    from brec_inspect.interpretations import InterpretationParams, interpret

    for seed in range(3):
        activity, time_s = slalom_like_activity(seed)
        ranked = interpret(activity, SKILLS, time_s, SYNTHETIC)
        assert ranked[0].segments == segment_activity(activity, SKILLS, time_s, SYNTHETIC).segments
        assert [i.score for i in ranked] == sorted((i.score for i in ranked), reverse=True)
        readings = [i.skill_sequence for i in ranked[:3]]
        assert ("SLALOM",) in readings
        assert ("FLW", "FRW", "FLW", "FRW", "FLW", "FRW") in readings
        labels = [frame_labels(i.segments, time_s) for i in ranked]
        for a, b in itertools.combinations(labels, 2):
            assert np.mean(a != b) >= InterpretationParams().min_difference


def test_the_other_readings_can_come_from_another_combination_after_the_segments() -> None:
    """With `alternatives` the first reading is still the segmentation of the activity; the others are
    the alternatives' readings in their own order (a classifier that reads the slalom without SLALOM as
    AVOID throughout does not hide the alternation the per-skill models see)."""
    from brec_inspect.interpretations import interpret

    activity, time_s = slalom_like_activity(0)
    classifier_like = activity.copy()
    classifier_like[:, SKILLS.index("AVOID")] = 0.45  # the runner-up everywhere once SLALOM is left out
    classifier_like[:, [SKILLS.index("FLW"), SKILLS.index("FRW")]] = 0.05  # it keeps nothing for them
    alone = interpret(classifier_like, SKILLS, time_s, SYNTHETIC)
    assert ("FLW", "FRW", "FLW", "FRW", "FLW", "FRW") not in [i.skill_sequence for i in alone[:3]]
    ranked = interpret(classifier_like, SKILLS, time_s, SYNTHETIC, alternatives=activity)
    assert ranked[0].segments == segment_activity(classifier_like, SKILLS, time_s, SYNTHETIC).segments
    assert ranked[0].skill_sequence == ("SLALOM",)
    assert ("FLW", "FRW", "FLW", "FRW", "FLW", "FRW") in [i.skill_sequence for i in ranked[:3]]
    rest = [i.score for i in ranked[1:]]
    assert rest == sorted(rest, reverse=True)
    labels = [frame_labels(i.segments, time_s) for i in ranked]
    assert all(np.mean(labels[0] != other) > 0 for other in labels[1:])


def test_the_alternatives_count_every_recognizer_once_only_under_the_default_weights() -> None:
    from brec_inspect.segmentation.combine import (
        ALTERNATIVE_WEIGHTS,
        COMBINATION_WEIGHTS,
        alternatives_combination,
        combine,
    )

    rng = np.random.default_rng(0)
    activity = {m: rng.random((20, len(SKILLS))) for m in ("beta", "aann", "s", "context")}
    assert COMBINATION_WEIGHTS["context"] > ALTERNATIVE_WEIGHTS["context"]
    np.testing.assert_allclose(
        alternatives_combination(activity), np.mean([activity[m] for m in activity], axis=0)
    )
    assert not np.allclose(alternatives_combination(activity), combine(activity))
    assert alternatives_combination(activity, {"beta": 1.0, "context": 3.0}) is None  # given: used for both
    paper_only = {m: activity[m] for m in ("beta", "aann", "s")}  # a library without Context-Comparison
    assert alternatives_combination(paper_only) is None


def test_calibration_puts_every_skill_on_its_training_scale() -> None:
    from brec_inspect.segmentation.combine import MIN_SPREAD, calibrate

    training = np.array([[0.8, 0.7], [0.2, 0.9]])  # row: demo of skill i; column: model of skill j
    # on = (0.8, 0.9), off = (0.2, 0.7): a generous model (column 1) no longer outshines column 0
    assert calibrate(np.array([[0.5, 0.8]]), training) == pytest.approx(np.array([[0.5, 0.5]]))
    assert calibrate(np.array([[0.1, 1.0]]), training).tolist() == [[0.0, 1.0]]  # clipped to [0, 1]
    flat = np.array([[0.5, 0.5], [0.5, 0.5]])  # a model that tells nothing apart
    assert calibrate(np.array([[0.5 + MIN_SPREAD / 2, 0.5]]), flat) == pytest.approx(np.array([[0.5, 0.0]]))
    unknown = np.array([[0.8, np.nan], [np.nan, 0.9]])  # merged library: no off level known
    assert calibrate(np.array([[0.5, 0.8]]), unknown) == pytest.approx(np.array([[0.5, 0.8]]))
    with pytest.raises(BrecError, match="shape"):
        calibrate(np.zeros((3, 2)), np.zeros((3, 3)))


def test_combination_is_the_weighted_mean_of_the_calibrated_recognizers() -> None:
    from brec_inspect.segmentation.combine import combine

    activity = {"beta": np.full((4, 2), 0.9), "aann": np.full((4, 2), 0.3), "s": np.zeros((4, 2))}
    assert combine(activity, {"beta": 1.0, "aann": 3.0, "s": 0.0}) == pytest.approx(np.full((4, 2), 0.45))
    training = {"beta": np.array([[0.9, 0.8], [0.8, 0.9]])}  # β sits at 0.9 on its own, 0.8 elsewhere
    mixed = combine(activity, {"beta": 1.0, "aann": 1.0}, training)
    assert mixed == pytest.approx(np.full((4, 2), (1.0 + 0.3) / 2))
    with pytest.raises(BrecError, match="needs the activity"):
        combine({"beta": activity["beta"]}, {"beta": 1.0, "aann": 1.0})


def crossing_activity() -> tuple[np.ndarray, np.ndarray]:
    """FLW for 10 s, a 3-s crossing that looks like AVOID, FRW for 10 s (the truth: FRW from 10 s)."""
    time_s = np.arange(230) / RATE
    activity = np.full((230, len(SKILLS)), 0.1)
    activity[:100, SKILLS.index("FLW")] = 0.8
    activity[100:130, SKILLS.index("AVOID")] = 0.7
    activity[130:, SKILLS.index("FRW")] = 0.8
    return activity, time_s


def test_a_lead_in_gives_the_crossing_to_the_skill_that_follows() -> None:
    activity, time_s = crossing_activity()
    base = SegmentationParams(
        switch_cost_s=0.3, min_duration_s=2.0, lead_in_s=0.0, lead_in_min_evidence_s=0.0
    )
    literal = segment_activity(activity, SKILLS, time_s, base)
    assert [(s.skill, s.start_s) for s in literal.segments] == [("FLW", 0.0), ("AVOID", 10.0), ("FRW", 13.0)]
    led = segment_activity(activity, SKILLS, time_s, dataclasses.replace(base, lead_in_s=4.0))
    assert [(s.skill, s.start_s) for s in led.segments] == [("FLW", 0.0), ("FRW", 10.0)]
    short = segment_activity(activity, SKILLS, time_s, dataclasses.replace(base, lead_in_s=2.0))
    assert [s.skill for s in short.segments] == ["FLW", "AVOID", "FRW"]  # 3 s do not fit in a 2-s lead-in


def test_a_lead_in_needs_enough_evidence_after_it() -> None:
    """FRW shows 10 s of evidence after the crossing: enough for a 10-s minimum, not for a 12-s one."""
    activity, time_s = crossing_activity()
    base = SegmentationParams(switch_cost_s=0.3, min_duration_s=2.0, lead_in_s=4.0)
    enough = segment_activity(
        activity, SKILLS, time_s, dataclasses.replace(base, lead_in_min_evidence_s=10.0)
    )
    assert [(s.skill, s.start_s) for s in enough.segments] == [("FLW", 0.0), ("FRW", 10.0)]
    short = segment_activity(activity, SKILLS, time_s, dataclasses.replace(base, lead_in_min_evidence_s=12.0))
    assert [(s.skill, s.start_s) for s in short.segments] == [("FLW", 0.0), ("AVOID", 10.0), ("FRW", 13.0)]


def test_a_lead_in_keeps_one_look_and_cannot_swallow_a_short_segment() -> None:
    """FLW, a 3-s crossing that looks like AVOID, 4 s of FRW, then CORRIDOR (the L-demonstration's
    pattern): an 8-s lead-in of CORRIDOR would have to look like AVOID and then FRW, so the FRW segment
    stays and takes the crossing as its own approach."""
    activity, time_s = stepwise_activity(
        300,
        [(0, 100, "FLW", 0.8), (100, 130, "AVOID", 0.7), (130, 170, "FRW", 0.8), (170, 300, "CORRIDOR", 0.8)],
    )
    params = SegmentationParams(
        switch_cost_s=1.5, min_duration_s=2.0, lead_in_s=8.0, lead_in_min_evidence_s=0.0
    )
    found = segment_activity(activity, SKILLS, time_s, params)
    assert [(s.skill, s.start_s) for s in found.segments] == [("FLW", 0.0), ("FRW", 10.0), ("CORRIDOR", 17.0)]


def test_a_lead_in_never_eats_the_previous_skill() -> None:
    activity, time_s = crossing_activity()
    activity[100:130] = activity[99]  # no crossing: FLW right up to the switch at 13 s
    led = segment_activity(activity, SKILLS, time_s, SegmentationParams(switch_cost_s=0.3, lead_in_s=4.0))
    assert [(s.skill, s.start_s) for s in led.segments] == [("FLW", 0.0), ("FRW", 13.0)]


def after_avoid_activity() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """AVOID for 20 s, then the approach to a right wall with nothing in sight (quiet): a 1-s turn that
    reads as FRW, 5 s of straight crossing that reads as AVOID; then 20 s of FRW along the wall. The
    truth (as in the simulator and the paper's L-demonstration): FRW from 20 s, where the approach
    begins."""
    activity, time_s = stepwise_activity(
        460, [(0, 200, "AVOID", 0.9), (200, 210, "FRW", 0.9), (200, 210, "AVOID", 0.3),
              (210, 260, "AVOID", 0.9), (260, 460, "FRW", 0.9)],
    )  # fmt: skip
    quiet = np.zeros(len(time_s), dtype=bool)
    quiet[150:260] = True  # the end of the obstacle field is open floor too
    return activity, time_s, quiet


def stepwise_activity(n: int, spans: list[tuple[int, int, str, float]]) -> tuple[np.ndarray, np.ndarray]:
    """n frames at 0.1 for every skill, except `level` for `skill` on frames [start, stop) of each span."""
    activity = np.full((n, len(SKILLS)), 0.1)
    for start, stop, skill, level in spans:
        activity[start:stop, SKILLS.index(skill)] = level
    return activity, np.arange(n) / RATE


def test_on_quiet_frames_a_lead_in_may_begin_with_another_look() -> None:
    """Without quiet frames the approach after AVOID is AVOID (no single look beats staying in it);
    with them the FRW segment begins at the approach's first turn, not at the wall."""
    activity, time_s, quiet = after_avoid_activity()
    params = SegmentationParams(lead_in_s=8.0, lead_in_min_evidence_s=15.0)
    blind = segment_activity(activity, SKILLS, time_s, params)
    assert [(s.skill, s.start_s) for s in blind.segments] == [("AVOID", 0.0), ("FRW", 26.0)]
    seeing = segment_activity(activity, SKILLS, time_s, params, quiet=quiet)
    assert [(s.skill, s.start_s) for s in seeing.segments] == [("AVOID", 0.0), ("FRW", 20.0)]
    off = segment_activity(activity, SKILLS, time_s, dataclasses.replace(params, quiet_tolerance=0.0),
                           quiet=quiet)  # fmt: skip
    assert off.segments == blind.segments
    # the same frames with something in sight: the turn is not part of any single-look approach
    seen = segment_activity(activity, SKILLS, time_s, params, quiet=np.zeros_like(quiet))
    assert seen.segments == blind.segments


def test_with_quiet_frames_the_evidence_minimum_keeps_a_short_segment_after_a_crossing() -> None:
    """FLW, a quiet crossing, 4 s of FRW along a wall (not quiet), then 10 s of CORRIDOR (the
    L-demonstration's pattern). Quiet frames take any look, so a CORRIDOR lead-in could now cover the
    crossing and the FRW (one look would not); the minimum evidence after a lead-in (15 s, longer than
    the CORRIDOR) is what keeps the FRW a segment of its own."""
    activity, time_s = stepwise_activity(
        270,
        [(0, 100, "FLW", 0.8), (100, 130, "AVOID", 0.7), (130, 170, "FRW", 0.8), (170, 270, "CORRIDOR", 0.8)],
    )
    quiet = np.zeros(len(time_s), dtype=bool)
    quiet[100:130] = True
    params = SegmentationParams(switch_cost_s=1.5, min_duration_s=2.0, lead_in_s=8.0)
    found = segment_activity(activity, SKILLS, time_s, params, quiet=quiet)
    assert [(s.skill, s.start_s) for s in found.segments] == [
        ("FLW", 0.0), ("AVOID", 10.0), ("FRW", 13.0), ("CORRIDOR", 17.0)  # FRW too short to lead in
    ]  # fmt: skip
    unguarded = dataclasses.replace(params, lead_in_min_evidence_s=0.0)
    swallowed = segment_activity(activity, SKILLS, time_s, unguarded, quiet=quiet)
    assert [s.skill for s in swallowed.segments] == ["FLW", "CORRIDOR"]
    one_look = segment_activity(activity, SKILLS, time_s, unguarded)
    one_look_cuts = [(s.skill, s.start_s) for s in one_look.segments]
    assert one_look_cuts == [("FLW", 0.0), ("FRW", 10.0), ("CORRIDOR", 17.0)]
    with pytest.raises(BrecError, match="quiet frames have shape"):
        segment_activity(activity, SKILLS, time_s, params, quiet=quiet[:-1])
    with pytest.raises(BrecError, match="quiet tolerance"):
        SegmentationParams(quiet_tolerance=-0.1)
    with pytest.raises(BrecError, match="side sensors' quiet tolerance"):
        SegmentationParams(side_quiet_tolerance=1.5)


def test_ranking_drops_near_copies_but_keeps_another_sequence_of_skills():
    from brec_inspect.interpretations import InterpretationParams, rank
    from brec_inspect.results import Segment
    from brec_inspect.segmentation.segmenter import Segmentation

    def reading(states: list[int], cuts: list[tuple[float, float, str]], score: float) -> Segmentation:
        return Segmentation(np.array(states), tuple(Segment(a, b, k, 1.0) for a, b, k in cuts), score)

    coarse = reading([0] * 8 + [1] * 2, [(0, 0.8, "FLW"), (0.8, 1.0, "FRW")], 0.9)
    moved = reading([0] * 9 + [1], [(0, 0.9, "FLW"), (0.9, 1.0, "FRW")], 0.8)  # 10 % of frames differ
    finer = reading([0] * 8 + [1, 0], [(0, 0.8, "FLW"), (0.8, 0.9, "FRW"), (0.9, 1.0, "FLW")], 0.7)
    kept = rank([("coarse", coarse), ("moved", moved), ("finer", finer)], InterpretationParams())
    assert [i.name for i in kept] == ["coarse", "finer"]
