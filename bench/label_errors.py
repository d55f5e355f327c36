"""How much of a segmentation's error is the skill it gives whole segments, and how much is where it puts
their ends.

A frame can be read wrong for two reasons: its segment ends in the wrong place (the frame belongs to the
neighbouring skill), or the whole segment carries the wrong skill. The two call for different work (the
boundaries, or the recognizers' evidence), so the benchmarks split them. A found segment is *mislabelled*
where most of its counted frames are truly another skill; its wrong frames are then a label error, and the
others' wrong frames are boundary errors. Giving every found segment the skill most of its frames truly
are, its boundaries kept, gives the frame accuracy those boundaries allow at best (docs/experiments.md,
"Where the frame errors are: whole segments read as another skill").
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from brec_inspect.results import Segment
from brec_inspect.segmentation.metrics import boundaries_of, frame_labels, near_boundaries

UNCOVERED = -1
"""The segment index of a frame no found segment covers."""


def segment_index(segments: Sequence[Segment], time_s: np.ndarray, run_on: bool = True) -> np.ndarray:
    """(T,) which found segment covers each frame, as `frame_labels` assigns them (start_s ≤ t < end_s,
    the segments in order of their start; `run_on`: the last also takes the frames after its end, as
    `frame_labels` lets it), UNCOVERED where none does."""
    index = np.full(len(time_s), UNCOVERED, dtype=np.int64)
    ordered = sorted(segments, key=lambda s: s.start_s)
    for i, segment in enumerate(ordered):
        stop = np.inf if run_on and i == len(ordered) - 1 else segment.end_s
        index[(time_s >= segment.start_s - 1e-9) & (time_s < stop - 1e-9)] = i
    return index


@dataclass(frozen=True)
class LabelSplit:
    """One or more logs' counted frames, split by why they are read wrong (see the module docstring)."""

    counted: int = 0
    wrong: int = 0
    in_mislabelled: int = 0  # wrong frames in segments whose skill is not the one most of their frames are
    best_right: int = 0  # frames right with every found segment given its frames' commonest true skill
    pairs: Counter = field(default_factory=Counter)  # (true skill, found skill) → frames in_mislabelled

    def __add__(self, other: LabelSplit) -> LabelSplit:
        return LabelSplit(
            self.counted + other.counted, self.wrong + other.wrong,
            self.in_mislabelled + other.in_mislabelled, self.best_right + other.best_right,
            Counter(self.pairs) + Counter(other.pairs),
        )  # fmt: skip

    @property
    def mislabelled_share(self) -> float:
        """The share of the wrong frames that lie in mislabelled segments (nan without wrong frames)."""
        return self.in_mislabelled / self.wrong if self.wrong else float("nan")

    @property
    def best_accuracy(self) -> float:
        """Frame accuracy with every found segment labelled as most of its frames truly are."""
        return self.best_right / self.counted if self.counted else float("nan")

    def summary(self, commonest: int = 3) -> str:
        """One line: the wrong frames, the share in mislabelled segments and their commonest readings,
        and the best frame accuracy the found boundaries allow."""
        pairs = ", ".join(
            f"{t} as {f} {n / max(self.wrong, 1):.2f}" for (t, f), n in self.pairs.most_common(commonest)
        )
        return (
            f"{self.wrong} of {self.counted} frames read wrong; {self.mislabelled_share:.0%} of them in "
            f"whole segments labelled otherwise than most of their frames ({pairs or 'none'}); every found "
            f"segment labelled as most of its frames are: frame accuracy {self.best_accuracy:.1%}"
        )


def label_split(true: np.ndarray, found: np.ndarray, segment: np.ndarray) -> LabelSplit:
    """The split of one log's counted frames: their true and found skills and the found segment each lies
    in (`segment_index`, the same frames: those the frame accuracy counts)."""
    true, found, segment = np.asarray(true), np.asarray(found), np.asarray(segment)
    if not len(true) == len(found) == len(segment):
        raise ValueError("true, found and segment must label the same frames")
    wrong = true != found
    in_mislabelled, best_right, pairs = 0, 0, Counter()
    for i in np.unique(segment):
        if i == UNCOVERED:  # no segment to relabel: every such frame stays wrong
            continue
        frames = segment == i
        skills, counts = np.unique(true[frames], return_counts=True)
        commonest = str(skills[np.argmax(counts)])
        best_right += int(counts.max())
        found_skills, found_counts = np.unique(found[frames], return_counts=True)
        label = str(found_skills[np.argmax(found_counts)])  # the segment's skill (one per segment)
        if commonest != label:
            n = int(np.sum(wrong & frames))
            in_mislabelled += n
            pairs[commonest, label] += n
    return LabelSplit(len(true), int(wrong.sum()), in_mislabelled, best_right, pairs)


def task_split(segments: Sequence[Segment], truth: Sequence[Segment], time_s: np.ndarray) -> LabelSplit:
    """The split of one log's frames as its frame accuracy counts them (±1 s round true boundaries left
    out, `bench.accuracy.figures`)."""
    keep = ~near_boundaries(time_s, boundaries_of(truth), 1.0)
    true, found = frame_labels(truth, time_s), frame_labels(segments, time_s)
    return label_split(true[keep], found[keep], segment_index(segments, time_s)[keep])
