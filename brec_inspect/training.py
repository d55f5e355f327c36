"""Training a skill library as brec-inspect uses it: the recognizers, the quiet-frame statistics the
segmentation needs, the robot's side sensors, and each log's rest levels moved onto the library's.

Each part has its owner: `SkillLibrary.train` fits the recognizers (models), `quiet_statistics` and
`side_sensor_mask` describe the scaled demonstrations (segmentation). Models never import segmentation, so
the step that needs both lives here, above them; the CLI, the labels and the API call it. Nothing here
knows a robot: which sensors look sideways is learned from the demonstrations unless the user names them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from brec_inspect.pace_alignment import PaceAlignment
from brec_inspect.rest_alignment import DEFAULT_BAND
from brec_inspect.scaling import ChannelScaler
from brec_inspect.segmentation.quiet import quiet_statistics
from brec_inspect.sight_alignment import DEFAULT_FLOOR, SightAlignment
from brec_inspect.stream import EventStream, resample

if TYPE_CHECKING:
    from brec_inspect.models.base import TrainingProgress
    from brec_inspect.models.library import SkillLibrary, TrainingParams


def train_skill_library(
    demos: Mapping[str, Sequence[EventStream]],
    params: TrainingParams | None = None,
    progress: TrainingProgress | None = None,
    scaler: ChannelScaler | None = None,
    side_sensors: Sequence[str] | None = None,
    quantile_scaling: bool | None = None,
    methods: Sequence[str] | None = None,
    rest_anchoring: bool | None = None,
    rest_alignment: bool = True,
    sight_alignment: bool = True,
    pace_alignment: bool = True,
) -> SkillLibrary:
    """A library of every skill in `demos` (raw units, each on its own clock), with its quiet statistics.

    `params`, `progress`, `scaler`, `methods`: as `SkillLibrary.train`; `quantile_scaling` and
    `rest_anchoring` too (None: its defaults, min–max, not anchored). `side_sensors`: the sensors that look
    sideways; None: learned from the scaled demonstrations (`side_sensor_mask`). `rest_alignment`: whether
    the library moves each log's sensor rest levels onto its own before the recognizers read the log
    (brec_inspect.rest_alignment, `DEFAULT_BAND`); `sight_alignment`: whether it then maps each log's
    in-sight levels onto its demonstrations' (brec_inspect.sight_alignment); `pace_alignment`: whether it
    reads each log's actions at its demonstrations' pace first (brec_inspect.pace_alignment). The
    demonstrations are trained on as scaled either way.

    Raises:
        LibraryError: as `SkillLibrary.train`.
    """
    from brec_inspect.models.library import SkillLibrary  # torch: only when a library is trained

    options = {} if quantile_scaling is None else {"quantile_scaling": quantile_scaling}
    if rest_anchoring is not None:
        options["rest_anchoring"] = rest_anchoring
    named = () if side_sensors is None else side_sensors
    library = SkillLibrary.train(demos, params, progress, scaler, named, methods=methods, **options)
    scaled = {skill: [library.prepared(stream) for stream in demos[skill]] for skill in library.skills}
    statistics = quiet_statistics(
        scaled, None if side_sensors is None else library.side_mask, library.params.rate_hz
    )
    if side_sensors is None:  # learned from the demonstrations
        library.side_sensors = tuple(np.asarray(library.sensor_names, dtype=object)[statistics.side])
    library.sensor_rest, library.quiet_hold_s = statistics.rest, statistics.hold_s
    library.sensor_noise = statistics.noise
    library.rest_alignment = DEFAULT_BAND if rest_alignment else None
    if sight_alignment:
        library.sight_alignment = learned_sight_alignment(scaled, statistics.rest)
    if pace_alignment:  # the demonstrations on the library's clock and channels, as `scale` reads a log
        rate = library.params.rate_hz
        on_clock = [library.align(resample(s, rate)) for streams in demos.values() for s in streams]
        events = np.vstack([s.events for s in on_clock])
        library.pace_alignment = PaceAlignment.learned(library.scaler, events, len(library.sensor_names))
    return library


def learned_sight_alignment(
    scaled: Mapping[str, Sequence[EventStream]], rest: np.ndarray, floor: float = DEFAULT_FLOOR
) -> SightAlignment | None:
    """The sight alignment onto the demonstrations' in-sight quantiles, learned from them as scaled (as
    the recognizers were trained on them), pooled over every skill."""
    readings = np.vstack([s.x for streams in scaled.values() for s in streams])
    return SightAlignment.learned(readings, rest, floor=floor)
