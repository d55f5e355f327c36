"""The pipeline from a log to an Analysis: resample, score with all three recognizers, combine, segment,
interpret. The CLI, the viewer, the reports and notebooks all call `analyse`."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.interpretations import InterpretationParams, interpret
from brec_inspect.results import Analysis, Interpretation
from brec_inspect.segmentation import SegmentationParams
from brec_inspect.segmentation.combine import (
    COMBINED,
    RECOGNIZER_NAMES,
    RECOGNIZERS,
    combinations,
)
from brec_inspect.segmentation.quiet import quiet_frames as scaled_quiet_frames
from brec_inspect.stream import DEFAULT_MAX_GAP_S, EventStream, resample

if TYPE_CHECKING:  # the library pulls in the recognizers (numba): only when a library is really loaded
    from brec_inspect.models.library import SkillLibrary

METHODS: tuple[str, ...] = (*RECOGNIZERS, COMBINED)
"""What `--method` accepts: one recognizer's activity, or their combination (the default)."""

DEFAULT_METHOD = COMBINED


def load_library(path: str | Path | None = None) -> SkillLibrary:
    """A skill library from a `.brec` file, or the default library shipped in the package (None).

    Raises:
        LibraryError: the file is missing, unsafe or not a library.
    """
    from brec_inspect.models.library import SkillLibrary, default_library_path

    return SkillLibrary.load(default_library_path() if path is None else Path(path))


def training_activity(library: SkillLibrary) -> Mapping[str, np.ndarray] | None:
    """What each recognizer gives on the library's training demonstrations, for the calibrated
    combination (brec_inspect.segmentation.combine); None for a library file that does not record it."""
    return library.training_activity


def interpret_activity(
    activity: Mapping[str, np.ndarray],
    method: str,
    skills: Sequence[str],
    time_s: np.ndarray,
    params: SegmentationParams | None = None,
    search: InterpretationParams | None = None,
    quiet: np.ndarray | None = None,
    hold_s: Sequence[float] | None = None,
    alternatives: np.ndarray | None = None,
) -> tuple[Interpretation, ...]:
    """The ranked interpretations of `activity[method]`, with every other recognizer's own reading
    among the candidates (bench/accuracy.py calls this too, so it measures what `analyse` does);
    `quiet`: the frames with nothing in sight (`quiet_frames`), `hold_s`: how long each skill may hold
    them (`SkillLibrary.quiet_hold_s`), `alternatives`: the activity the other readings are searched on
    (`alternatives_combination` for the default combination; None: `activity[method]`)."""
    others = {RECOGNIZER_NAMES[m]: activity[m] for m in RECOGNIZERS if m != method and m in activity}
    return interpret(activity[method], skills, time_s, params, search, others, quiet, hold_s, alternatives)


def quiet_frames(
    stream: EventStream, library: SkillLibrary, params: SegmentationParams | None = None
) -> np.ndarray | None:
    """The frames of `stream` (on the library clock) with nothing in sight, at the segmentation's quiet
    tolerances; None where the library records no rest level (older files) or the tolerance is 0."""
    params = params or SegmentationParams()
    return scaled_quiet_frames(
        library.scale(stream)[0], library.sensor_rest, library.side_mask, params.quiet_tolerance,
        params.side_quiet_tolerance, library.sensor_noise,
    )  # fmt: skip


def clipping_warning(stream: EventStream, library: SkillLibrary) -> str | None:
    """A warning when values of `stream` (on the library clock) lie outside the range the library was
    trained on: they are clipped to it, so the recognizers judge them as the nearest trained value."""
    _, clipped = library.scale(stream)
    if not clipped:
        return None
    total = stream.n_samples * len(library.channel_names)
    return (
        f"{clipped} of {total} values ({100 * clipped / total:.2g} %) lie outside the range the skill "
        "library was trained on and were clipped to it"
    )


REST_SHIFT_NOTED = 0.05
"""A sensor whose rest level the library moves by at least this much (scaled units: several times a
resting sensor's noise) is named in the analysis' notes."""


def rest_alignment_note(stream: EventStream, library: SkillLibrary) -> str | None:
    """A note naming the sensors of `stream` (on the library clock) whose rest levels lay noticeably off
    the library's and were moved onto them (brec_inspect.rest_alignment): the user learns that this
    robot or day reads differently from the demonstrations, and by how much."""
    shifts = library.rest_shifts(stream)
    if shifts is None:
        return None
    moved = [f"{name} {shift:+.2f}" for name, shift in zip(library.sensor_names, shifts, strict=True)
             if abs(shift) >= REST_SHIFT_NOTED]  # fmt: skip
    if not moved:
        return None
    return (
        "sensors resting away from the skill library's rest levels were moved onto them (another robot's "
        f"ambient light or calibration): {', '.join(moved)} of their scaled range"
    )


def pace_alignment_note(stream: EventStream, library: SkillLibrary) -> str | None:
    """A note where `stream`'s actions (on the library clock) were read at another pace than recorded
    (brec_inspect.pace_alignment): the user learns that this operator drove faster or slower than the
    demonstrations did, and by how much the commands were scaled."""
    alignment = library.pace_alignment
    if alignment is None:
        return None
    ratio = alignment.speed_ratio(library.scaler, library.align(stream).events, len(library.sensor_names))
    pace = None if ratio is None else alignment.pace_at(ratio)
    if pace is None or pace == 1.0:
        return None
    return (
        f"the commands move the robot at {ratio:.2f} times the skill library's demonstrations' mean speed "
        f"(another operator's pace) and were read at 1/{pace:.2f} of their size"
    )


DEFAULT_SEGMENTATION = "default parameters"
GIVEN_SEGMENTATION = "given parameters"


def segmentation_for(
    library: SkillLibrary, params: SegmentationParams | None, weights: Mapping[str, float] | None
) -> tuple[SegmentationParams | None, Mapping[str, float] | None, str]:
    """The segmentation parameters and combination weights an analysis uses, and how summaries name
    them: what the caller gives wins; otherwise the library's calibration, where it has one; otherwise
    the defaults."""
    calibration = getattr(library, "calibration", None)
    if params is not None or weights is not None:
        return params, weights, GIVEN_SEGMENTATION
    if calibration is not None:
        return calibration.params, calibration.weights, calibration.describe()
    return None, None, DEFAULT_SEGMENTATION


def analyse(
    stream: EventStream,
    library: SkillLibrary,
    method: str = DEFAULT_METHOD,
    device: str = "cpu",
    library_path: str = "",
    params: SegmentationParams | None = None,
    search: InterpretationParams | None = None,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    weights: Mapping[str, float] | None = None,
) -> Analysis:
    """Score a log (raw units, its own clock, as `load_log` returns it) against a skill library.

    Args:
        method: the activity the segments come from: "beta", "aann", "s" or "combined".
        library_path: where the library came from, for the reports ("" = not from a file).
        params, search: segmentation and interpretation settings (None: the library's calibrated
            segmentation where it has one, `brec-inspect calibrate`, else the measured defaults).
        weights: the combination's weights (None: the calibrated ones with calibrated params, else the
            defaults).
    Returns:
        An Analysis on the library's clock (time from the log's first event) with the activity of all
        three recognizers and their combination, and the ranked interpretations ([0] = the segments).
    Raises:
        LibraryError: the log's channels do not fit the library.
        BrecError: an unknown method.
    """
    if method not in METHODS:
        raise BrecError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if method != COMBINED and method not in library.methods:
        raise BrecError(
            f"method {method}: this skill library holds no {RECOGNIZER_NAMES[method]} (it was trained "
            "before it existed, or merged from two libraries); retrain it with `brec-inspect train`"
        )
    library.check_compatible(stream)
    params, weights, used = segmentation_for(library, params, weights)
    on_clock = resample(stream, library.params.rate_hz, max_gap_s)
    activity = dict(library.score(on_clock, device=device))
    activity[COMBINED], alternatives = combinations(activity, weights, training_activity(library))
    if method != COMBINED:
        alternatives = None
    quiet = quiet_frames(on_clock, library, params)
    interpretations = interpret_activity(
        activity, method, library.skills, on_clock.time_s, params, search, quiet, library.quiet_hold_s,
        alternatives,
    )  # fmt: skip
    warnings = tuple(
        f"no new sample for {g.duration_s:.3g} s from t={g.start_s:.6g} s (values held)"
        for g in on_clock.gaps
    ) + tuple(
        w for w in [clipping_warning(on_clock, library), rest_alignment_note(on_clock, library),
                    pace_alignment_note(on_clock, library)] if w
    )  # fmt: skip
    return Analysis(
        log=stream.source.path,
        stream=on_clock,
        skills=tuple(library.skills),
        activity=activity,
        segmenting_method=method,
        interpretations=interpretations,
        library=dataclasses.replace(library.summary(library_path), segmentation=used),
        warnings=warnings,
        quiet=quiet,
    )
