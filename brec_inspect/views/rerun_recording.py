"""Turns an analysis of one log into a Rerun recording (data only; the layout is in `blueprint.py`).

Everything is logged in bulk with `send_columns` (one call per entity), on two timelines: `time` (the
time since the log's first event, whatever its clock: a wall-clock date on every tick would crowd out the
seconds; the absolute start is in the summary) and `sample` (the index on the analysis clock).
This module knows nothing about file formats or recognizers:
it draws what `brec_inspect.results.Analysis` holds.

Entities (a series per channel or skill inside one entity: one row per sample holds all of them, which
writes 3x faster and 2.4x smaller than an entity per series):
    /sensors, /actions                         the event stream in the log's own units, a series per channel
    /activity/<method>                         activity levels α_t ∈ [0, 1], a series per skill, skill colours
    /segmentation/points                       vertical markers at the segmentation points
    /segmentation/log                          one text-log entry per segmentation point
    /segments/<lane>                           suggested segments, then the alternatives, best first
    /labels/user                               the user's labels (their own lane)
    /sight/nothing_in_sight                    the spans with nothing in sight (quiet frames), a lane
    /path/trail, /path/robot                   the robot's path in 2D, when the log has one
    /summary                                   what the log is, when it started, what it was scored with
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import rerun as rr

from brec_inspect.colors import skill_color
from brec_inspect.models import registry
from brec_inspect.results import Analysis, Interpretation, Segment
from brec_inspect.segmentation.combine import COMBINED
from brec_inspect.segmentation.quiet import quiet_runs
from brec_inspect.stream import EventStream

TIME = "time"
"""The timeline on the log's clock."""
SAMPLE = "sample"
"""The timeline of sample indices on the analysis clock."""

SENSORS = "/sensors"
ACTIONS = "/actions"
ACTIVITY = "/activity"
POINTS = "/segmentation/points"
POINT_LOG = "/segmentation/log"
SEGMENTS = "/segments"
LABELS = "/labels/user"
QUIET = "/sight/nothing_in_sight"
PATH = "/path"
SUMMARY = "/summary"
POINT_SERIES = "segmentation point"
"""The markers' name in the activity panels' legends."""

METHOD_TITLES = {**registry.TITLES, COMBINED: COMBINED}
"""Display names of the recognizers (the paper's names)."""

_MARKER_COLOR = (40, 40, 40)
_CHANNEL_PALETTE: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
)  # fmt: skip
"""Channels are not skills, so they take a neutral categorical palette (Tableau 10), never a skill colour."""

_UNITS = (
    (".linear.", "m/s"), (".angular.", "rad/s"), ("angular_velocity", "rad/s"),
    ("linear_acceleration", "m/s²"), ("range", "m"),
)  # fmt: skip
"""Units of the ROS message fields a channel can come from (REP 103: SI units); other channels are raw.
Wheel speeds made from a Twist with --wheel-base are in the wheel base's unit per second: not known."""


def entity(*parts: str) -> str:
    """An entity path from raw names (channel names may hold '/' or ':', as ROS topics do)."""
    return str(rr.new_entity_path([p.strip("/") if i == 0 else p for i, p in enumerate(parts)]))


def activity_entity(method: str) -> str:
    return entity(ACTIVITY, method)


def lane_entities(analysis: Analysis) -> list[str]:
    """The lane of each interpretation, in the analysis's order (best first)."""
    return [entity(SEGMENTS, _lane_name(k, interp)) for k, interp in enumerate(analysis.interpretations)]


def _lane_name(k: int, interp: Interpretation) -> str:
    # The rank first, so the lanes sort best first where a viewer sorts them by name; plain characters
    # only, because the viewer shows the entity path as the lane's title (escaped, if it had spaces).
    what = "suggested" if k == 0 else re.sub(r"[^0-9A-Za-z]+", "_", interp.name).strip("_") or "alternative"
    return f"{k + 1}_{what}"


@dataclass(frozen=True)
class Clock:
    """Maps seconds on the analysis clock to the values of both timelines."""

    time_s: np.ndarray
    start_time_ns: int

    @classmethod
    def of(cls, stream: EventStream) -> Clock:
        return cls(np.asarray(stream.time_s, dtype=np.float64), int(stream.start_time_ns))

    def index_of(self, t_s: np.ndarray) -> np.ndarray:
        """The sample at or just before each time (the sample a segment starting at t_s starts on)."""
        i = np.searchsorted(self.time_s, np.asarray(t_s, dtype=np.float64) + 1e-9, side="right") - 1
        return np.clip(i, 0, max(len(self.time_s) - 1, 0)).astype(np.int64)

    def columns(
        self, t_s: np.ndarray, samples: np.ndarray | None = None, offset_ns: np.ndarray | None = None
    ) -> list[rr.TimeColumn]:
        """Index columns for rows at `t_s` seconds (`offset_ns` nudges rows apart on the time timeline)."""
        ns = np.round(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.int64)
        if offset_ns is not None:
            ns = ns + offset_ns
        samples = self.index_of(t_s) if samples is None else samples
        return [
            rr.TimeColumn(TIME, duration=ns.astype("timedelta64[ns]")),
            rr.TimeColumn(SAMPLE, sequence=np.asarray(samples, dtype=np.int64)),
        ]


def log_analysis(
    rec: rr.RecordingStream, analysis: Analysis, labels: Sequence[Segment] | None = None
) -> None:
    """Log everything the viewer shows of `analysis` (and the user's `labels`, if any) to `rec`."""
    stream = analysis.stream
    clock = Clock.of(stream)
    every_sample = clock.columns(stream.time_s, np.arange(stream.n_samples))
    _log_channels(rec, every_sample, SENSORS, stream.sensor_names, stream.x, stream.source.channels)
    _log_channels(rec, every_sample, ACTIONS, stream.action_names, stream.y, stream.source.channels)
    for method, levels in analysis.activity.items():
        _log_activity(rec, every_sample, method, analysis.skills, levels)
    _log_segmentation_points(rec, clock, analysis)
    for lane, interp in zip(lane_entities(analysis), analysis.interpretations, strict=True):
        log_segment_lane(rec, clock, lane, interp.segments, analysis.skills, by="skill")
    if labels:
        log_segment_lane(rec, clock, LABELS, labels, analysis.skills, by="label")
    quiet_spans = nothing_in_sight(analysis)
    if quiet_spans:
        log_segment_lane(rec, clock, QUIET, quiet_spans, analysis.skills)
    if stream.pose is not None:
        _log_path(rec, every_sample, stream.pose, analysis.segments, clock, analysis.skills)
    rec.log(SUMMARY, rr.TextDocument(summary_text(analysis), media_type=rr.MediaType.MARKDOWN), static=True)


def summary_text(analysis: Analysis) -> str:
    """The summary panel: the log, its absolute start (the timelines count from it), its size, and what
    the activity was scored with."""
    stream = analysis.stream
    lines = [f"**{Path(analysis.log).name or analysis.log}** ({stream.source.format})", ""]
    if stream.start_time_ns:
        start = datetime.fromtimestamp(stream.start_time_ns / 1e9, tz=UTC)
        lines.append(f"Started {start:%Y-%m-%d %H:%M:%S.%f}"[:-3] + " UTC; times are seconds from there.")
    lines.append(
        f"{stream.duration_s:.1f} s, {stream.n_samples} samples at {stream.rate_hz:.3g} Hz; "
        f"{len(stream.sensor_names)} sensors, {len(stream.action_names)} actions."
    )
    if analysis.skills:
        library = Path(analysis.library.path).name or "the default library"
        method = METHOD_TITLES.get(analysis.segmenting_method, analysis.segmenting_method)
        lines += [
            "",
            f"Skills ({library}): {', '.join(analysis.skills)}.",
            f"Segments from the {method} activity.",
        ]
    lines += [f"**Note:** {warning}" for warning in analysis.warnings]
    return "\n\n".join(line for line in lines if line) + "\n"  # a paragraph each


def series_name(channel: str, source: str = "", values: np.ndarray | None = None) -> str:
    """The channel's name with its unit where the message field says what it is ('v_left [m/s]').

    A range field holding only whole numbers is raw sensor counts put in a range message (metres are
    never all whole), so it gets no unit.
    """
    where = source.lower()
    for needle, unit in _UNITS:
        if needle in where:
            if unit == "m" and values is not None and _whole_numbers(values):
                return channel
            return f"{channel} [{unit}]"
    return channel


def _whole_numbers(values: np.ndarray) -> bool:
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    return bool(finite.size) and bool(np.all(finite == np.round(finite)))


def _log_channels(
    rec: rr.RecordingStream,
    indexes: list[rr.TimeColumn],
    path: str,
    names: Sequence[str],
    values: np.ndarray,
    sources: Mapping[str, str],
) -> None:
    if not names:
        return
    colors = [_CHANNEL_PALETTE[j % len(_CHANNEL_PALETTE)] for j in range(len(names))]
    labels = [series_name(name, sources.get(name, ""), values[:, j]) for j, name in enumerate(names)]
    rec.log(path, rr.SeriesLines(names=labels, colors=colors), static=True)
    rec.send_columns(
        path, indexes=indexes, columns=rr.Scalars.columns(scalars=np.asarray(values, np.float64))
    )


def _log_activity(
    rec: rr.RecordingStream,
    indexes: list[rr.TimeColumn],
    method: str,
    skills: Sequence[str],
    levels: np.ndarray,
) -> None:
    path = activity_entity(method)
    colors = [skill_color(skill, skills) for skill in skills]
    rec.log(path, rr.SeriesLines(names=list(skills), colors=colors, widths=[1.5] * len(skills)), static=True)
    rec.send_columns(
        path, indexes=indexes, columns=rr.Scalars.columns(scalars=np.asarray(levels, np.float64))
    )


def marker_rows(boundaries_s: Sequence[float], low: float = 0.0, high: float = 1.0):
    """Rows that draw a vertical line at each boundary in a time-series plot.

    A plot joins consecutive points, so each marker is three rows: (t, low), (t + 1 ns, high), (t + 2 ns,
    NaN); the NaN breaks the line before the next marker. Returns (seconds, ns offsets, values).
    """
    t = np.repeat(np.asarray(boundaries_s, dtype=np.float64), 3)
    offset = np.tile(np.array([0, 1, 2], dtype=np.int64), len(boundaries_s))
    values = np.tile(np.array([low, high, np.nan]), len(boundaries_s))
    return t, offset, values


def _log_segmentation_points(rec: rr.RecordingStream, clock: Clock, analysis: Analysis) -> None:
    segments = analysis.segments
    if len(segments) < 2:
        return
    boundaries = [s.start_s for s in segments[1:]]
    t, offset, values = marker_rows(boundaries)
    rec.log(
        POINTS,
        rr.SeriesLines(
            names=POINT_SERIES, colors=[_MARKER_COLOR], widths=[1.0],
            aggregation_policy=rr.components.AggregationPolicy.Off,
        ),
        static=True,
    )  # fmt: skip
    rec.send_columns(
        POINTS, indexes=clock.columns(t, offset_ns=offset), columns=rr.Scalars.columns(scalars=values)
    )
    texts = [point_text(before, after) for before, after in itertools.pairwise(segments)]
    rec.send_columns(
        POINT_LOG,
        indexes=clock.columns(np.asarray(boundaries)),
        columns=rr.TextLog.columns(text=texts, level=["INFO"] * len(texts)),
    )


def point_text(before: Segment, after: Segment) -> str:
    """The text-log line of one segmentation point: when, which skills, how sure."""
    return (
        f"{after.start_s:.2f} s: {before.skill} → {after.skill}  "
        f"(score {before.score:.2f} → {after.score:.2f})"
    )


def log_segment_lane(
    rec: rr.RecordingStream,
    clock: Clock,
    path: str,
    segments: Sequence[Segment],
    skills: Sequence[str],
    by: str = "skill",
) -> None:
    """One lane of labelled, coloured spans: the state changes at every segment start, a reset at the end.

    `by="skill"` names spans by their skill (suggestions), `by="label"` by the user's label (falling back to
    the skill). Rerun marks `StateChange`/`StateConfiguration` unstable: this is the one function that uses
    them, so an API change upstream is one edit here.
    """
    if not segments:
        return
    names = [(s.label or s.skill) if by == "label" else s.skill for s in segments]
    values: list[str] = list(dict.fromkeys(names))
    colors = []
    for value in values:
        first = segments[names.index(value)]
        colors.append(skill_color(value if value in skills else first.skill, skills))
    rec.log(path, rr.StateConfiguration(values=values, labels=values, colors=colors), static=True)
    # Where a segment does not start where the previous ended, reset the lane so the gap shows as a gap.
    t, states = [], []
    for k, (seg, name) in enumerate(zip(segments, names, strict=True)):
        if k and seg.start_s > segments[k - 1].end_s + 1e-9:
            t.append(segments[k - 1].end_s)
            states.append("")
        t.append(seg.start_s)
        states.append(name)
    t.append(segments[-1].end_s)
    states.append("")
    rec.send_columns(path, indexes=clock.columns(np.asarray(t)), columns=rr.StateChange.columns(state=states))


QUIET_STATE = "nothing in sight"


def nothing_in_sight(analysis: Analysis) -> tuple[Segment, ...]:
    """The runs of quiet samples as spans (each ends where the next sample starts), so the lane shows
    where a suggested segment may have begun with an approach that looks like any skill."""
    if analysis.quiet is None or not np.any(analysis.quiet):
        return ()
    t = analysis.time_s
    period = 1.0 / analysis.rate_hz if len(t) > 1 else 0.1
    ends = np.append(t[1:], t[-1] + period)
    runs = quiet_runs(analysis.quiet)
    return tuple(Segment(float(t[a]), float(ends[b - 1]), QUIET_STATE, 1.0) for a, b in runs)


def path_points(pose: np.ndarray) -> np.ndarray:
    """(x, y) of the pose as drawn: y negated (Rerun's 2D view points y down, odometry points it up)."""
    return np.stack([pose[:, 0], -pose[:, 1]], axis=1).astype(np.float64)


def _log_path(
    rec: rr.RecordingStream,
    indexes: list[rr.TimeColumn],
    pose: np.ndarray,
    segments: Sequence[Segment],
    clock: Clock,
    skills: Sequence[str],
) -> None:
    """The whole path as static strips coloured by the suggested skill, and the robot moving along it."""
    xy = path_points(pose)
    strips, colors = [], []
    if segments:
        for seg in segments:
            i0, i1 = clock.index_of(np.array([seg.start_s, seg.end_s]))
            strips.append(xy[i0 : max(i1 + 1, i0 + 2)])
            colors.append(skill_color(seg.skill, skills))
    else:
        strips, colors = [xy], [_MARKER_COLOR]
    rec.log(entity(PATH, "trail"), rr.LineStrips2D(strips, colors=colors, radii=[-1.5]), static=True)
    robot = entity(PATH, "robot")
    rec.log(robot, rr.Points2D.from_fields(colors=[_MARKER_COLOR], radii=[-5.0]), static=True)
    rec.send_columns(robot, indexes=indexes, columns=rr.Points2D.columns(positions=xy))
