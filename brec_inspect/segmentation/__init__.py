"""Suggested segments from activity levels: the combination of the recognizers, the Viterbi search over
skills + `unknown`, and the metrics that measure it against the truth."""

from brec_inspect.segmentation.segmenter import (
    Segmentation,
    SegmentationParams,
    make_segmentation,
    segment_activity,
)

__all__ = ["Segmentation", "SegmentationParams", "make_segmentation", "segment_activity"]
