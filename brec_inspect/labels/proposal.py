"""Spans to start labelling from when no skill library knows the robot: change points of the log's own
sensor and action channels (`brec-inspect label LOG --propose`).

Every channel is standardised robustly (median and interquartile range, clipped), so one outlier or one
channel in large units does not decide where the behaviour changes. The log is cut into short blocks
whose mean value and mean step size per channel are the features: the first sees a posture or a reading
change, the second a change of motion (a joint that starts to oscillate, wheels that speed up). Kernel
change-point detection with a Gaussian kernel (ruptures' `KernelCPD`, PELT) finds where the features'
distribution changes. A frame costs at most 1 under that kernel whatever the channel count (the kernel's
width, the median distance between frames, grows with the channels instead), so the penalty per change
grows with the log's length (BIC's log n) and a stationary log stays one span. The shortest span is a
number of the log's own samples, so a 100 Hz arm may change ten times sooner than a 10 Hz mobile robot,
and blocks keep a 100,000-sample log to a few thousand frames (about a second of search).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from brec_inspect.errors import LabelsError
from brec_inspect.results import UNKNOWN_SKILL, Segment
from brec_inspect.stream import EventStream

MAX_FRAMES = 2000
"""The most blocks the search sees: longer logs get longer blocks (the kernel search is quadratic)."""
MIN_SPAN_SAMPLES = 30
"""The shortest proposed span, in samples of the log's own clock (3 s at 10 Hz, 0.3 s at 100 Hz)."""
MAX_SPANS = 400
"""At most this many spans per log: on a very long log the shortest span is the log's length / this."""
MIN_SPAN_BLOCKS = 3
"""The shortest span in blocks, whatever the log's length: the features of one block are noisy."""
CLIP = 5.0
"""Standardised values beyond ± this many interquartile ranges are clipped (outliers, glitches)."""
PENALTY = 0.5
"""The penalty per change point is PENALTY × log(blocks). A real change gains about its spans' length in
blocks times their kernel distance (tens for the spans of a skill); a change in a stationary log gains
about 1, whatever its length or channel count."""


@dataclass(frozen=True)
class Proposal:
    """Where the proposed spans change (seconds from the log's first event) and how they were found."""

    boundaries_s: tuple[float, ...]
    end_s: float
    block_samples: int
    min_span_s: float

    def segments(self) -> tuple[Segment, ...]:
        """The proposal as segments of no skill covering the whole log (unnamed spans to start from)."""
        edges = (0.0, *self.boundaries_s, self.end_s)
        return tuple(Segment(a, b, UNKNOWN_SKILL, 0.0) for a, b in itertools.pairwise(edges) if b > a)


def log_end_s(stream: EventStream) -> float:
    """Where a span covering the log's last sample ends: one sample period after it (seconds from the
    log's first event)."""
    if stream.n_samples == 0:
        return 0.0
    period = 1.0 / stream.rate_hz if stream.rate_hz > 0 else 0.0
    return float(stream.time_s[-1] - stream.time_s[0] + period)


def whole_log(stream: EventStream) -> Proposal:
    """One span over the whole log: where labels start when nothing can suggest or propose spans."""
    return Proposal((), log_end_s(stream), 1, 0.0)


def robust_standardised(values: np.ndarray) -> np.ndarray:
    """Each column minus its median, over its interquartile range (its standard deviation where the IQR
    is zero), clipped to ±CLIP; a value that is not a number reads as the median, and constant columns
    are dropped."""
    values = np.where(np.isfinite(values), values, np.nan).astype(np.float64)
    keep = ~np.all(np.isnan(values), axis=0)
    values = values[:, keep]
    median = np.nanmedian(values, axis=0)
    q1, q3 = np.nanpercentile(values, [25, 75], axis=0)
    spread = np.where(q3 - q1 > 0, q3 - q1, np.nanstd(values, axis=0))
    keep = spread > 1e-12
    scaled = (values[:, keep] - median[keep]) / spread[keep]
    return np.clip(np.nan_to_num(scaled, nan=0.0), -CLIP, CLIP)


def block_features(values: np.ndarray, block: int) -> np.ndarray:
    """Per block of `block` samples: each channel's mean value and mean absolute step (level and motion)."""
    steps = np.abs(np.diff(values, axis=0, prepend=values[:1]))
    n_blocks = len(values) // block
    shape = (n_blocks, block, values.shape[1])
    level = values[: n_blocks * block].reshape(shape).mean(axis=1)
    motion = steps[: n_blocks * block].reshape(shape).mean(axis=1)
    return np.hstack([level, motion])


def propose(stream: EventStream) -> Proposal:
    """Change points of the log's sensor and action channels, as the boundaries of unnamed spans.

    Raises:
        LabelsError: a log too short to propose anything from (fewer than two shortest spans).
    """
    import ruptures

    n = stream.n_samples
    t = stream.time_s - (stream.time_s[0] if n else 0.0)
    period = 1.0 / stream.rate_hz if stream.rate_hz > 0 else 0.0
    end_s = log_end_s(stream)
    min_span = max(MIN_SPAN_SAMPLES, math.ceil(n / MAX_SPANS))
    block = max(1, min(math.ceil(n / MAX_FRAMES), min_span // MIN_SPAN_BLOCKS))
    min_blocks = max(MIN_SPAN_BLOCKS, math.ceil(min_span / block))
    where = stream.source.path
    if n < 2 * min_span:
        raise LabelsError(
            f"{where}: {n} samples; proposing spans needs at least {2 * min_span} (two spans of "
            f"{min_span} samples)"
        )
    values = robust_standardised(stream.events)
    if values.shape[1] == 0:
        return Proposal((), end_s, block, min_span * period)
    features = robust_standardised(block_features(values, block))
    if features.shape[1] == 0:
        return Proposal((), end_s, block, min_span * period)
    n_blocks = len(features)
    penalty = PENALTY * math.log(n_blocks)
    found = ruptures.KernelCPD(kernel="rbf", min_size=min_blocks).fit(features).predict(pen=penalty)
    boundaries = tuple(float(t[k * block]) for k in found[:-1] if 0 < k * block < n)
    return Proposal(boundaries, end_s, block, min_span * period)
