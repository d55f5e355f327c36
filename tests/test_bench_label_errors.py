"""The benchmarks' split of the frames read wrong into label errors (a whole segment carries another
skill) and boundary errors (a segment ends in the wrong place) (bench/label_errors.py)."""

import math

import numpy as np
import pytest

from bench.label_errors import UNCOVERED, LabelSplit, label_split, segment_index, task_split
from brec_inspect.results import Segment
from brec_inspect.segmentation.metrics import frame_labels


def spans(*items: tuple[float, float, str]) -> list[Segment]:
    return [Segment(start, end, skill, 1.0) for start, end, skill in items]


TIME = np.arange(0.05, 30.0, 0.1)  # no frame exactly 1 s from a true boundary
TRUTH = spans((0.0, 10.0, "FLW"), (10.0, 20.0, "CORRIDOR"), (20.0, 30.0, "FRW"))


def test_a_late_boundary_is_a_boundary_error_and_a_wrong_segment_a_label_error() -> None:
    # FLW's end found 3 s late; CORRIDOR's frames all read as SLALOM; FRW right
    found = spans((0.0, 13.0, "FLW"), (13.0, 20.0, "SLALOM"), (20.0, 30.0, "FRW"))
    split = task_split(found, TRUTH, TIME)
    # ±1 s round the true boundaries (10 and 20 s) is not counted: 300 − 2 × 20 frames
    assert split.counted == 260
    # wrong: FLW's run-on over 11–13 s (20 frames) and SLALOM over 13–19 s (60 frames)
    assert split.wrong == 80
    assert split.in_mislabelled == 60 and split.pairs == {("CORRIDOR", "SLALOM"): 60}
    assert split.mislabelled_share == pytest.approx(0.75)
    # relabelling can mend the SLALOM segment, not FLW's late end
    assert split.best_accuracy == pytest.approx(240 / 260)
    assert "80 of 260 frames read wrong; 75% of them" in split.summary()
    assert "CORRIDOR as SLALOM 0.75" in split.summary()


def test_a_right_segmentation_has_nothing_to_split() -> None:
    split = task_split(TRUTH, TRUTH, TIME)
    assert split.wrong == 0 and split.best_accuracy == 1.0
    assert math.isnan(split.mislabelled_share)


def test_a_segment_mostly_right_is_not_mislabelled() -> None:
    # a segment over FLW and CORRIDOR's first 4 s: mostly FLW, so those 4 s are boundary errors
    found = spans((0.0, 14.0, "FLW"), (14.0, 20.0, "CORRIDOR"), (20.0, 30.0, "FRW"))
    split = task_split(found, TRUTH, TIME)
    assert split.wrong == 30 and split.in_mislabelled == 0
    assert split.best_accuracy == pytest.approx((260 - 30) / 260)


def test_segments_cover_the_frames_that_frame_labels_gives_them() -> None:
    found = spans((5.0, 12.0, "FLW"), (0.0, 5.0, "AVOID"))  # out of order, ends early
    index = segment_index(found, TIME)
    labels = frame_labels(found, TIME)
    assert set(labels[index == 0]) == {"AVOID"} and set(labels[index == 1]) == {"FLW"}
    assert (index[TIME >= 12.0] == 1).all()  # the last runs on, as frame_labels lets it
    assert (segment_index(found, TIME, run_on=False)[TIME >= 12.0] == UNCOVERED).all()


def test_uncovered_frames_stay_wrong_and_splits_add_up() -> None:
    true = np.array(["FLW"] * 10)
    found = np.array(["FLW"] * 6 + [""] * 4)
    segment = np.array([0] * 6 + [UNCOVERED] * 4)
    split = label_split(true, found, segment)
    assert (split.wrong, split.in_mislabelled, split.best_right) == (4, 0, 6)
    total = split + LabelSplit(10, 10, 10, 10, {("FRW", "SLALOM"): 10})
    assert (total.counted, total.wrong, total.in_mislabelled, total.best_right) == (20, 14, 10, 16)
    with pytest.raises(ValueError, match="same frames"):
        label_split(true, found[:5], segment)
