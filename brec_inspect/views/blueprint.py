"""The viewer layout for an analysis, built in code: what the user sees first when the viewer opens.

Two columns. The wide one stacks what shares the timeline, top to bottom: sensors, wheel speeds
(actions), the activity of the recognizers as tabs (the segmenting one open, the others one click away)
and the lanes of the suggested segments, the user's labels and where nothing is in sight. The narrow one
holds the robot's path (when the log has one), the alternative readings as lanes, the segmentation
points and the log's summary. Panel heights are the pixels each needs at 1280 × 800 (~764 px below
the top bar; a legend row is ~23 px, a lane ~40 px); a larger window scales them all. Every time axis
runs from the log's start to past its end, so the legends sit in the empty strip on the right instead
of over the curves.
"""

from __future__ import annotations

from dataclasses import dataclass

import rerun.blueprint as rrb

from brec_inspect.results import Analysis
from brec_inspect.views import rerun_recording as rec

TITLE_PX = 24
"""A panel's title bar (or tab bar)."""
LEGEND_ROW_PX = 23
LEGEND_SHARE = 0.82
"""A legend takes at most about this share of its plot's height; rows beyond it are cut (measured in
the web viewer: 7 of 8 rows in a 207 px plot, all 8 in a 236 px one)."""
LANE_PX = 40
"""A lane with its name above it."""
LANES_AXIS_PX = 36
"""The lane panel's time axis and margins, below its title bar."""
TEXT_ROW_PX = 20
POINTS_HEADER_PX = 56
"""The points table's column header and margins."""
PLOT_WIDTH_PX = 840
"""The wide column's plot width at 1280 px, which the legend strip is sized for."""
WIDE_SHARE = 0.7
PANELS_PX = 764
"""The height Rerun leaves for panels in an 800 px window (below its top bar; the time panel hidden)."""


@dataclass(frozen=True)
class Panel:
    """A view (or tab container) and the height it needs, in pixels at 1280 × 800."""

    view: rrb.View | rrb.Container
    height_px: int
    fixed: bool = False
    """Lanes and tables keep their height when a column is over PANELS_PX; plots give way."""


def method_order(analysis: Analysis) -> list[str]:
    """The segmenting recognizer first, then the others in the analysis's order."""
    methods = list(analysis.activity)
    if analysis.segmenting_method in methods:
        methods.remove(analysis.segmenting_method)
        methods.insert(0, analysis.segmenting_method)
    return methods


def activity_view_name(method: str, segmenting_method: str) -> str:
    title = rec.METHOD_TITLES.get(method, method)
    return f"Activity: {title}" + (" (segments)" if method == segmenting_method else "")


def legend_margin_s(analysis: Analysis) -> float:
    """Seconds of empty time axis after the log's end, wide enough for the widest legend (~7 px a
    character plus the colour swatch)."""
    stream = analysis.stream
    names = [rec.series_name(n, stream.source.channels.get(n, "")) for n in stream.channel_names]
    names += [*analysis.skills, rec.POINT_SERIES] if analysis.skills else []
    widest_px = 7 * max((len(n) for n in names), default=8) + 45
    return analysis.stream.duration_s * min(widest_px / (PLOT_WIDTH_PX - widest_px), 0.6)


def whole_log_axis(analysis: Analysis | None = None) -> rrb.TimeAxis:
    """A time axis over the whole log and its legend strip (without an analysis: whatever was logged)."""
    if analysis is None:
        start, end = rrb.TimeRangeBoundary.infinite(), rrb.TimeRangeBoundary.infinite()
    else:
        start = rrb.TimeRangeBoundary.absolute(
            seconds=float(analysis.time_s[0]) if analysis.time_s.size else 0
        )
        end = rrb.TimeRangeBoundary.absolute(seconds=analysis.stream.duration_s + legend_margin_s(analysis))
    everything = rrb.TimeRange(start=start, end=end)
    return rrb.TimeAxis(link=rrb.components.LinkAxis.Independent, view_range=everything)


def build_blueprint(analysis: Analysis, has_labels: bool = False) -> rrb.Blueprint:
    """The blueprint for the recording `rerun_recording.log_analysis(analysis, labels)` makes."""
    wide = _timeline_panels(analysis, has_labels)
    narrow = _side_panels(analysis)
    layout: rrb.Container = _stack(wide)
    if narrow:
        layout = rrb.Horizontal(layout, _stack(narrow), column_shares=[WIDE_SHARE, 1.0 - WIDE_SHARE])
    return rrb.Blueprint(
        layout,
        # The time panel hidden: the plots' own axes show time, and its ~30 px go to the legends (the
        # button at the top right brings it back).
        rrb.TimePanel(timeline=rec.TIME, state="hidden"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        auto_views=False,
        collapse_panels=True,
    )


def _stack(panels: list[Panel]) -> rrb.Container:
    """A column whose shares are the panels' heights; where they add up to more than PANELS_PX, the
    plots shrink so that every lane keeps its room."""
    total = sum(p.height_px for p in panels)
    fixed = sum(p.height_px for p in panels if p.fixed)
    squeeze = 1.0
    if total > PANELS_PX and total > fixed:
        squeeze = max(PANELS_PX - fixed, 0.5 * (total - fixed)) / (total - fixed)
    shares = [float(p.height_px) if p.fixed else p.height_px * squeeze for p in panels]
    return rrb.Vertical(*(p.view for p in panels), row_shares=shares)


def _timeline_panels(analysis: Analysis, has_labels: bool) -> list[Panel]:
    stream = analysis.stream
    panels = []
    if stream.sensor_names:
        panels.append(_plot(analysis, rec.SENSORS, "Sensors", len(stream.sensor_names), floor_px=110))
    if stream.action_names:
        panels.append(_plot(analysis, rec.ACTIONS, "Wheel speeds (actions)", len(stream.action_names)))
    methods = method_order(analysis)
    if methods:
        tabs = [
            _plot(
                analysis,
                rec.activity_entity(m),
                activity_view_name(m, analysis.segmenting_method),
                len(analysis.skills) + 1,
                contents=["$origin/**", rec.POINTS],
                floor_px=150,
                axis_y=rrb.ScalarAxis(range=(-0.02, 1.02), zoom_lock=True),
            )
            for m in methods
        ]
        container = rrb.Tabs(*(t.view for t in tabs), active_tab=0, name="Activity levels")
        panels.append(Panel(container, max(t.height_px for t in tabs)))
    has_quiet = bool(rec.nothing_in_sight(analysis))
    lanes = rec.lane_entities(analysis)[:1] + ([rec.LABELS] if has_labels else [])
    lanes += [rec.QUIET] if has_quiet else []
    if lanes:
        name = "Segments: suggested" + (", your labels" if has_labels else "")
        name += ", where nothing is in sight" if has_quiet else ""
        panels.append(_lanes(analysis, lanes, name))
    return panels


def _side_panels(analysis: Analysis) -> list[Panel]:
    panels = []
    if analysis.stream.pose is not None:
        panels.append(Panel(_path_view(analysis), 200))
    alternatives = rec.lane_entities(analysis)[1:]
    if alternatives:
        panels.append(_lanes(analysis, alternatives, "Alternative readings, best first"))
    if len(analysis.segments) > 1:
        n_rows = min(len(analysis.segments) - 1, 8)
        panels.append(Panel(_points_view(), TITLE_PX + POINTS_HEADER_PX + TEXT_ROW_PX * n_rows, fixed=True))
    summary = rrb.TextDocumentView(origin=rec.SUMMARY, name="Summary")
    panels.append(Panel(summary, TITLE_PX + 7 * TEXT_ROW_PX))
    return panels


def _plot(analysis: Analysis, origin: str, name: str, n_series: int, floor_px: int = 60,
          **kwargs: object) -> Panel:  # fmt: skip
    """A time-series panel tall enough for its legend (one row a series) and at least `floor_px`."""
    view = rrb.TimeSeriesView(
        origin=origin,
        name=name,
        axis_x=whole_log_axis(analysis),
        plot_legend=rrb.PlotLegend(rrb.components.Corner2D.RightTop, visible=True),
        **kwargs,
    )
    legend_px = LEGEND_ROW_PX * n_series / LEGEND_SHARE + 8
    return Panel(view, TITLE_PX + 20 + max(floor_px, round(legend_px)))


def _lanes(analysis: Analysis, entities: list[str], name: str) -> Panel:
    view = rrb.StateTimelineView(origin="/", contents=entities, name=name, time_view=whole_log_axis(analysis))
    return Panel(view, TITLE_PX + LANES_AXIS_PX + LANE_PX * len(entities), fixed=True)


def _points_view() -> rrb.TextLogView:
    """The segmentation points, one line each (the line says when: no time columns, so it fits)."""
    return rrb.TextLogView(
        origin=rec.POINT_LOG,
        name="Segmentation points",
        columns=rrb.TextLogColumns(
            timeline_columns=[
                rrb.encodings.TimelineColumn(rec.TIME, visible=False),
                rrb.encodings.TimelineColumn(rec.SAMPLE, visible=False),
            ],
            text_log_columns=[
                rrb.encodings.TextLogColumn("body"),
                rrb.encodings.TextLogColumn("entitypath", visible=False),
                rrb.encodings.TextLogColumn("loglevel", visible=False),
            ],
        ),
    )


def _path_view(analysis: Analysis) -> rrb.Spatial2DView:
    """The path, framed with a margin (Rerun's 2D view would otherwise put it on the view's edges)."""
    pose = analysis.stream.pose
    assert pose is not None
    low, high = rec.path_points(pose).min(axis=0), rec.path_points(pose).max(axis=0)
    margin = 0.08 * float(max(high - low).max() or 1.0)
    bounds = rrb.VisualBounds2D(
        x_range=(float(low[0]) - margin, float(high[0]) + margin),
        y_range=(float(low[1]) - margin, float(high[1]) + margin),
    )
    return rrb.Spatial2DView(
        origin=rec.PATH, name="Robot path, coloured by suggested skill", visual_bounds=bounds
    )
