"""Training a skill library as brec-inspect uses it: the recognizers, the quiet-frame statistics the
segmentation needs, and the robot's side sensors.

Each part has its owner: `SkillLibrary.train` fits the recognizers (models), `quiet_statistics` describes
the scaled demonstrations (segmentation), `default_side_sensors` knows the Khepera (its importer). Models
never import segmentation, so the step that needs both lives here, above them; the CLI, the labels and
the API call it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from brec_inspect.importers.csv_khepera import default_side_sensors
from brec_inspect.segmentation.quiet import quiet_statistics
from brec_inspect.stream import ChannelScaler, EventStream

if TYPE_CHECKING:
    from brec_inspect.models.base import TrainingProgress
    from brec_inspect.models.library import SkillLibrary, TrainingParams


def train_skill_library(
    demos: Mapping[str, Sequence[EventStream]],
    params: TrainingParams | None = None,
    progress: TrainingProgress | None = None,
    scaler: ChannelScaler | None = None,
    side_sensors: Sequence[str] | None = None,
) -> SkillLibrary:
    """A library of every skill in `demos` (raw units, each on its own clock), with its quiet statistics.

    `params`, `progress`, `scaler`: as `SkillLibrary.train`. `side_sensors`: the sensors that look
    sideways; None: `default_side_sensors` of the demonstrations' sensors (the Khepera's ir0 and ir5, none
    for other robots).

    Raises:
        LibraryError: as `SkillLibrary.train`.
    """
    from brec_inspect.models.library import SkillLibrary  # torch: only when a library is trained

    if side_sensors is None:
        first = next(iter(demos.values()), ())
        side_sensors = default_side_sensors(first[0].sensor_names) if first else ()
    library = SkillLibrary.train(demos, params, progress, scaler, side_sensors)
    scaled = {skill: [library.prepared(stream) for stream in demos[skill]] for skill in library.skills}
    statistics = quiet_statistics(scaled, library.side_mask, library.params.rate_hz)
    library.sensor_rest, library.quiet_hold_s = statistics.rest, statistics.hold_s
    return library
