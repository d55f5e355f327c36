"""A library's calibrated segmentation: the parameters and combination weights fitted to a user's labelled
logs, and the record of what they were fitted on (each log's path and sha256, and its figures with the
defaults and with the calibration, measured on that log while it was held out).

It is stored as the optional `segmentation` section of a `.brec` file's manifest (`brec_format`); a library
without it is "not calibrated" and segments with the defaults. A library trained from the labels of a
robot whose skills are shorter than the defaults' (`scaled_to_demonstrations`) holds the defaults scaled
to its demonstrations, with no logs, until `calibrate` fits them. The JSON contract:

    {"params": {SegmentationParams field: value, ...},      # every field, by name
     "weights": {"beta": w, "aann": w, "s": w},              # the combination's weights (≥ 0, one > 0)
     "logs": [{"path": str, "sha256": str,
               "default": {"frame_accuracy": f, "boundary_f1": f},
               "calibrated": {"frame_accuracy": f, "boundary_f1": f}}, ...]}
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from brec_inspect.errors import BrecError
from brec_inspect.json_values import is_finite_number
from brec_inspect.segmentation.combine import COMBINATION_WEIGHTS, RECOGNIZERS
from brec_inspect.segmentation.grid import REFERENCE_SPAN_S, TIMED
from brec_inspect.segmentation.segmenter import SegmentationParams

DURATION_RANGE_S = (0.0, 3600.0)
"""A duration setting's range: the search's work grows with it (a lead-in or a minimum duration in
frames), so a library cannot ask for hours-long ones."""
SEGMENTATION_RANGES: Mapping[str, tuple[float, float]] = {
    "switch_cost_s": (0.0, 1e6), "min_duration_s": DURATION_RANGE_S, "unknown_level": (0.0, 1.0),
    "unknown_min_duration_s": DURATION_RANGE_S, "lead_in_s": DURATION_RANGE_S, "lead_in_penalty": (0.0, 1.0),
    "lead_in_min_evidence_s": DURATION_RANGE_S, "quiet_tolerance": (0.0, 1.0),
    "side_quiet_tolerance": (0.0, 1.0),
}  # fmt: skip
"""The range of every numeric segmentation setting a library may hold (read back from its manifest)."""
WEIGHT_RANGE = (0.0, 1e6)
"""The range of a combination weight a library may hold."""

SHORTEST_SHARE = 0.25
"""A library's minimum durations are at most this share of its shortest demonstration, so no skill is
too short for the segmentation to find."""


@dataclass(frozen=True)
class LogFigures:
    """How well a segmentation matches a log's labels: frame accuracy (frames within the tolerance of a
    labelled boundary left out) and boundary F1 (one-to-one within the tolerance)."""

    frame_accuracy: float
    boundary_f1: float

    @property
    def objective(self) -> float:
        """What calibration maximises: frame accuracy + boundary F1 (each in [0, 1])."""
        return self.frame_accuracy + self.boundary_f1

    def to_dict(self) -> dict:
        return {"frame_accuracy": float(self.frame_accuracy), "boundary_f1": float(self.boundary_f1)}

    @classmethod
    def from_dict(cls, data: object, where: str) -> LogFigures:
        if not isinstance(data, Mapping) or not all(
            _is_fraction(data.get(k)) for k in ("frame_accuracy", "boundary_f1")
        ):
            raise BrecError(f"{where}: figures need frame_accuracy and boundary_f1 in [0, 1], got {data!r}")
        return cls(float(data["frame_accuracy"]), float(data["boundary_f1"]))


@dataclass(frozen=True)
class CalibrationLog:
    """One labelled log a calibration was fitted on, and its held-out figures."""

    path: str
    sha256: str
    default: LogFigures
    calibrated: LogFigures

    def to_dict(self) -> dict:
        return {"path": self.path, "sha256": self.sha256, "default": self.default.to_dict(),
                "calibrated": self.calibrated.to_dict()}  # fmt: skip

    @classmethod
    def from_dict(cls, data: object, where: str) -> CalibrationLog:
        if not isinstance(data, Mapping) or not all(isinstance(data.get(k), str) for k in ("path", "sha256")):
            raise BrecError(f"{where}: a calibration log needs a path and a sha256, got {data!r}")
        return cls(data["path"], data["sha256"], LogFigures.from_dict(data.get("default"), where),
                   LogFigures.from_dict(data.get("calibrated"), where))  # fmt: skip


@dataclass(frozen=True)
class Calibration:
    """The segmentation a library was calibrated to: parameters, combination weights and the logs."""

    params: SegmentationParams
    weights: Mapping[str, float]
    logs: tuple[CalibrationLog, ...] = ()

    def __post_init__(self) -> None:
        check_weights(self.weights)
        object.__setattr__(self, "weights", {m: float(self.weights.get(m, 0.0)) for m in RECOGNIZERS})

    def describe(self) -> str:
        """One line for the commands' summaries."""
        if not self.logs:
            shortest = self.params.min_duration_s
            return f"scaled to the skills' demonstrations (minimum duration {shortest:.2g} s)"
        return f"calibrated on {len(self.logs)} labelled log{'s' if len(self.logs) != 1 else ''}"

    def to_dict(self) -> dict:
        return {
            "params": dataclasses.asdict(self.params),
            "weights": dict(self.weights),
            "logs": [log.to_dict() for log in self.logs],
        }

    @classmethod
    def from_dict(cls, data: object, where: str) -> Calibration:
        """The calibration a manifest's `segmentation` section describes.

        Raises:
            BrecError: a missing or unknown parameter, a value of the wrong type, bad weights or logs.
        """
        if not isinstance(data, Mapping):
            raise BrecError(f"{where}: the segmentation section is not an object")
        params = _params_from(data.get("params"), where)
        weights = data.get("weights")
        if not isinstance(weights, Mapping) or not all(is_finite_number(v) for v in weights.values()):
            raise BrecError(f"{where}: segmentation weights must be numbers per recognizer, got {weights!r}")
        for method, value in weights.items():
            _check_range(value, WEIGHT_RANGE, f"segmentation weight {method!r}", where)
        try:
            check_weights(weights)
        except BrecError as err:
            raise BrecError(f"{where}: {err}") from err
        logs = data.get("logs", [])
        if not isinstance(logs, list):
            raise BrecError(f"{where}: segmentation logs must be a list")
        return cls(params, dict(weights), tuple(CalibrationLog.from_dict(e, where) for e in logs))


def scaled_to_demonstrations(durations_s: Sequence[float]) -> Calibration | None:
    """The default segmentation for skills demonstrated in spans of these durations (seconds): the
    parameters in seconds (`grid.TIMED`) scaled by the median span over `REFERENCE_SPAN_S`, the spans the
    defaults were tuned on, and the minimum durations kept within SHORTEST_SHARE of the shortest span.
    None (the defaults as they are) where the median span is that long or longer.
    """
    durations = [float(d) for d in durations_s if d > 0]
    if not durations:
        return None
    scale = statistics.median(durations) / REFERENCE_SPAN_S
    if scale >= 1.0:
        return None
    defaults = SegmentationParams()
    values = {name: getattr(defaults, name) * scale for name in TIMED}
    shortest = SHORTEST_SHARE * min(durations)
    for name in ("min_duration_s", "unknown_min_duration_s"):
        values[name] = min(values[name], shortest)
    values["lead_in_min_evidence_s"] = max(values["lead_in_min_evidence_s"], values["min_duration_s"])
    return Calibration(dataclasses.replace(defaults, **values), default_weights())


def check_weights(weights: Mapping[str, float]) -> None:
    """Raise BrecError unless the weights name only recognizers, are finite and ≥ 0, and one is > 0."""
    unknown = sorted(set(weights) - set(RECOGNIZERS))
    if unknown:
        raise BrecError(f"combination weights for unknown recognizers {unknown}; have {list(RECOGNIZERS)}")
    values = [float(v) for v in weights.values()]
    if any(not math.isfinite(v) or v < 0 for v in values) or not any(v > 0 for v in values):
        raise BrecError(f"combination weights must be ≥ 0 with at least one > 0, got {dict(weights)}")


def default_weights() -> dict[str, float]:
    return {m: float(COMBINATION_WEIGHTS[m]) for m in RECOGNIZERS}


def _params_from(data: object, where: str) -> SegmentationParams:
    fields = {f.name: f for f in dataclasses.fields(SegmentationParams)}
    if not isinstance(data, Mapping):
        raise BrecError(f"{where}: segmentation params must be an object")
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise BrecError(f"{where}: unknown segmentation parameter {unknown[0]!r}")
    values = {}
    for name, value in data.items():
        wants_bool = isinstance(getattr(SegmentationParams(), name), bool)
        if wants_bool != isinstance(value, bool) or not (wants_bool or is_finite_number(value)):
            raise BrecError(f"{where}: segmentation parameter {name!r} has a bad value {value!r}")
        if name in SEGMENTATION_RANGES:
            _check_range(value, SEGMENTATION_RANGES[name], f"segmentation parameter {name!r}", where)
        values[name] = value
    return SegmentationParams(**values)


def _check_range(value: float, bounds: tuple[float, float], name: str, where: str) -> None:
    low, high = bounds
    if not low <= float(value) <= high:
        raise BrecError(f"{where}: {name} is {value:g}, outside {low:g} … {high:g}")


def _is_fraction(value: object) -> bool:
    return is_finite_number(value) and 0.0 <= float(value) <= 1.0  # type: ignore[arg-type]


def with_values(params: SegmentationParams, values: Mapping[str, object]) -> SegmentationParams:
    """`params` with some fields replaced (the unknown segments' minimum follows the skills' minimum when
    only that is given, as in the defaults' tuning)."""
    values = dict(values)
    if "min_duration_s" in values and "unknown_min_duration_s" not in values:
        values["unknown_min_duration_s"] = values["min_duration_s"]
    return dataclasses.replace(params, **values)
