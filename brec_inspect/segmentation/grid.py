"""The candidates calibration tries: the segmentation parameters that decide where a skill begins and
ends, and the combination's weights.

The default grid is written in seconds for skills whose spans last about `REFERENCE_SPAN_S` (the
sections of the mobile robot's tasks the defaults were tuned on) and scaled by the labelled spans' median
duration, so an arm whose reaches last three seconds gets a grid in tenths of seconds.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Mapping, Sequence

from brec_inspect.errors import BrecError
from brec_inspect.segmentation.segmenter import SegmentationParams

REFERENCE_SPAN_S = 30.0
"""The typical section length of the tasks the defaults were chosen on (our simulator's, bench/accuracy.py):
the grid's seconds are for spans this long and scale with a labelled log's median span."""

DEFAULT_GRID: Mapping[str, Sequence] = {
    "switch_cost_s": (0.5, 1.5, 3.0, 6.0),
    "min_duration_s": (1.5, 3.0, 6.0),
    "lead_in_s": (0.0, 4.0, 8.0, 12.0),
    "quiet_hold": (False, True),
}
"""Stage 1: every combination, at the starting weights."""

TIMED = ("switch_cost_s", "min_duration_s", "lead_in_s", "lead_in_min_evidence_s", "unknown_min_duration_s")
"""The parameters in seconds (the switching cost is activity·seconds), scaled with the spans."""

DEFAULT_WEIGHTS: tuple[tuple[float, ...], ...] = (
    (1.0, 1.0, 1.0, 1.0), (1.0, 0.5, 0.5, 1.0), (0.5, 1.0, 0.5, 1.0), (0.5, 0.5, 1.0, 1.0),
    (1.0, 1.0, 1.0, 0.0), (1.0, 1.0, 1.0, 1.5), (1.0, 1.0, 1.0, 2.0), (1.0, 1.0, 1.0, 3.0),
    (0.0, 0.0, 0.0, 1.0),
)  # fmt: skip
"""Stage 2: (β, AANN, S, Context) weights tried on the best settings of stage 1 (Context-Comparison, the
recognizer that reads the surroundings over several seconds, from off to alone)."""

DEFAULT_WEIGHT_ORDER = ("beta", "aann", "s", "context")
"""The recognizers DEFAULT_WEIGHTS' columns are for; any other registered recognizer keeps weight 1."""

WEIGHTS_KEY = "weights"
"""A grid's entry for the combination's weights: a sequence of one weight per registered recognizer."""


def param_candidates(
    base: SegmentationParams, grid: Mapping[str, Sequence] | None, median_span_s: float
) -> list[SegmentationParams]:
    """Stage 1: `base` with every combination of the grid's values. The default grid (None) is scaled by
    `median_span_s` / REFERENCE_SPAN_S (the lead-in's minimum evidence with it), and the unknown segments'
    minimum follows the skills'; a given grid is taken as it is.

    Raises:
        BrecError: a grid entry that is no segmentation parameter.
    """
    names = {f.name for f in dataclasses.fields(SegmentationParams)}
    given = {k: v for k, v in (DEFAULT_GRID if grid is None else grid).items() if k != WEIGHTS_KEY}
    unknown = sorted(set(given) - names)
    if unknown:
        raise BrecError(f"the calibration grid names {unknown}, which are not segmentation parameters")
    scale = median_span_s / REFERENCE_SPAN_S if grid is None and median_span_s > 0 else 1.0
    out = []
    for values in itertools.product(*given.values()):
        changes = dict(zip(given, values, strict=True))
        if grid is None:
            changes = {k: v * scale if k in TIMED else v for k, v in changes.items()}
            # From the defaults: a base already scaled to its skills (calibration.scaled_to_demonstrations)
            # is not scaled twice.
            changes["lead_in_min_evidence_s"] = SegmentationParams.lead_in_min_evidence_s * scale
            changes["unknown_min_duration_s"] = changes.get("min_duration_s", base.min_duration_s)
        out.append(dataclasses.replace(base, **changes))
    return list(dict.fromkeys(out))


def weight_candidates(grid: Mapping[str, Sequence] | None) -> list[dict[str, float]]:
    """Stage 2's weightings (none when a given grid has no `weights` entry)."""
    from brec_inspect.segmentation.combine import RECOGNIZERS

    if grid is None:
        out = []
        for row in DEFAULT_WEIGHTS:
            named = dict(zip(DEFAULT_WEIGHT_ORDER, row, strict=True))
            weights = {m: float(named.get(m, 1.0)) for m in RECOGNIZERS}
            if any(w > 0 for w in weights.values()):
                out.append(weights)
        return out
    out = []
    for row in grid.get(WEIGHTS_KEY, ()):
        if len(row) != len(RECOGNIZERS):
            raise BrecError(
                f"a grid weighting needs one weight per recognizer ({', '.join(RECOGNIZERS)}), got {row!r}"
            )
        out.append({m: float(w) for m, w in zip(RECOGNIZERS, row, strict=True)})
    return out
