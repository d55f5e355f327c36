"""Labeled spans as demonstrations: what a user has named becomes a new skill (the paper's future work).

`train --from-labels LOG ...` learns one skill per label name from the labeled spans of all the logs;
`--base LIB` adds those skills to an existing library. A new library's segmentation is scaled to the
labelled spans (`with_demonstrated_segmentation`): a robot whose skills last seconds is not segmented
with minimum durations tuned for a mobile robot's half-minute sections.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from brec_inspect.errors import LabelsError, LibraryError
from brec_inspect.importers.base import ImportOptions
from brec_inspect.labels.spans import TOUCH_S
from brec_inspect.labels.store import labelled_import_options, labels_path_for, read_labels
from brec_inspect.results import Segment
from brec_inspect.stream import EventStream, resample

if TYPE_CHECKING:
    from brec_inspect.models.base import TrainingProgress
    from brec_inspect.models.library import SkillLibrary, TrainingParams

MIN_SAMPLES = 2
"""A span with fewer samples of the log than this cannot show a skill (and trips the recognizers)."""


def demos_from_labels(
    log_paths: Sequence[str | Path],
    options: ImportOptions | None = None,
    labels_paths: Mapping[str | Path, str | Path] | None = None,
) -> dict[str, list[EventStream]]:
    """label name -> the labeled spans of every log as demonstrations (raw units, each re-based to 0 s).

    Neighbouring spans with the same name (a segment split in two, both halves kept) are one
    demonstration, so no sample is cut off from its past. Label names keep the order they first appear in.

    Raises:
        LabelsError: a log without labels or with no labeled segment, or a label holding no samples of
            its log (e.g. the log was shortened since it was labeled).
    """
    from brec_inspect.importers import load_log

    overrides = {str(Path(k)): v for k, v in (labels_paths or {}).items()}
    demos: dict[str, list[EventStream]] = {}
    for log in map(Path, log_paths):
        labels_path = overrides.get(str(log))
        labeled = read_labels(log, labels_path)
        where = labels_path or labels_path_for(log)
        if labeled is None:
            raise LabelsError(
                f"{log}: no labels ({where} does not exist); label it first: brec-inspect label {log}"
            )
        if not labeled:
            raise LabelsError(f"{where}: no segment is labeled yet (accept or rename some first)")
        stream = load_log(log, labelled_import_options(log, options, labels_path))
        for segment in _joined(labeled):
            demos.setdefault(segment.label, []).append(span_of(stream, segment, str(log)))
    return demos


def span_of(stream: EventStream, segment: Segment, where: str) -> EventStream:
    """The samples of `stream` in [start_s, end_s) of the segment (times from the log's first event)."""
    t = stream.time_s - (stream.time_s[0] if stream.n_samples else 0.0)
    start, stop = np.searchsorted(t, [segment.start_s - 1e-9, segment.end_s - 1e-9], side="left")
    if stop - start < MIN_SAMPLES:
        raise LabelsError(
            f"{where}: label {segment.label!r} ({segment.start_s:g}–{segment.end_s:g} s) holds "
            f"{stop - start} samples of the log, which runs from 0 to {stream.duration_s:g} s"
            "; fix or delete it"
        )
    return stream.slice(int(start), int(stop))


def train_from_labels(
    log_paths: Sequence[str | Path],
    params: TrainingParams | None = None,
    options: ImportOptions | None = None,
    base: SkillLibrary | None = None,
    progress: TrainingProgress | None = None,
) -> SkillLibrary:
    """A library with one skill per label name; with `base`, those skills added to the base library."""
    from brec_inspect.training import train_skill_library

    demos = demos_from_labels(log_paths, options)
    if base is None:
        return with_demonstrated_segmentation(train_skill_library(demos, params, progress=progress), demos)
    return extend_library(base, demos, progress=progress)


def with_demonstrated_segmentation(
    library: SkillLibrary, demos: Mapping[str, Sequence[EventStream]]
) -> SkillLibrary:
    """The library with its segmentation scaled to the durations of its demonstrations
    (`segmentation.calibration.scaled_to_demonstrations`), stored in it so that `segment` uses it; the
    library as it is where the demonstrations are as long as the spans the defaults were tuned on."""
    from brec_inspect.labels.proposal import log_end_s
    from brec_inspect.segmentation.calibration import scaled_to_demonstrations

    scaled = scaled_to_demonstrations([log_end_s(s) for streams in demos.values() for s in streams])
    return library if scaled is None else library.calibrated(scaled)


def extend_library(
    base: SkillLibrary,
    demos: Mapping[str, Sequence[EventStream]],
    progress: TrainingProgress | None = None,
) -> SkillLibrary:
    """The base library plus new skills learned from `demos` on the base library's scaler and settings,
    so the base skills score exactly as before. It holds the base's recognizers that keep one model per
    skill (brec_inspect.models.registry.mergeable): Context-Comparison is left out.

    The new skills learn their demonstrations as the base library reads them (`as_the_base_reads`: their
    sensors' rest levels moved onto the base's, brec_inspect.rest_alignment, and their in-sight levels,
    brec_inspect.sight_alignment, their actions read at the base's pace, brec_inspect.pace_alignment), and
    the extended library keeps the base's rest levels, in-sight quantiles and pace: a user's own robot,
    whose sensors rest elsewhere or respond otherwise, then reads alike to the base skills and the new
    ones.

    Raises:
        LibraryError: a label name that is already a skill of the base library, or channels that differ.
    """
    from brec_inspect.training import train_skill_library

    taken = [name for name in demos if name in base.skills]
    if taken:
        raise LibraryError(
            f"the base library already has skill(s) {', '.join(map(repr, taken))}; "
            "rename those labels (brec-inspect label LOG --rename N=NAME) or train without --base"
        )
    for streams in demos.values():
        for stream in streams:
            base.check_compatible(stream)
    from brec_inspect.models import registry

    read = {name: [as_the_base_reads(base, s) for s in streams] for name, streams in demos.items()}
    new = train_skill_library(
        read, base.params, progress=progress, scaler=base.scaler, side_sensors=base.side_sensors,
        methods=registry.mergeable(base.methods),  # what the merge keeps: the others are not trained
    )  # fmt: skip
    extended = base.merged(new)
    if base.aligns_logs:
        extended.sensor_rest = base.sensor_rest  # the new skills learned on it
    extended.sight_alignment = base.sight_alignment  # and on its in-sight levels
    extended.pace_alignment = base.pace_alignment  # and at its pace
    return extended


def as_the_base_reads(base: SkillLibrary, stream: EventStream) -> EventStream:
    """A demonstration on the base library's clock and channel order, its actions read at the base's
    pace, its sensors' rest levels and in-sight levels moved onto the base's as `SkillLibrary.scale` moves
    a log's (and clipped to the base's range as it clips), back in raw units; the stream as it is on that
    clock where the base reads logs as scaled."""
    on_clock = base.align(resample(stream, base.params.rate_hz))
    read = on_clock if base.pace_alignment is None else base.pace_alignment.aligned(on_clock, base.scaler)
    if not base.aligns_logs and base.sight_alignment is None:
        return read
    return dataclasses.replace(read, x=base.scaler.raw_values(base.scale(on_clock)[0].x))  # x: pace-free


def _joined(segments: Sequence[Segment]) -> list[Segment]:
    """Touching segments with the same label as one."""
    out: list[Segment] = []
    for seg in sorted(segments, key=lambda s: s.start_s):
        if out and out[-1].label == seg.label and abs(out[-1].end_s - seg.start_s) <= TOUCH_S:
            prev = out[-1]
            out[-1] = Segment(prev.start_s, seg.end_s, prev.skill, prev.score, prev.label)
        else:
            out.append(seg)
    return out
