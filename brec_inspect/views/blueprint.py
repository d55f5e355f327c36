"""The viewer layout for an analysis, built in code: what the user sees first when the viewer opens.

One column stacks everything on the shared timeline, top to bottom: sensors, wheel speeds (actions), one
activity panel per recognizer (the segmenting one first), the segment lanes and the text log of the
segmentation points. The robot's path, when the log has one, sits in a narrow column beside it. Every
time-series panel shows the whole log (Rerun's default is a window around the time cursor) and the side
panels start collapsed, so the plots get the screen.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from brec_inspect.results import Analysis
from brec_inspect.views import rerun_recording as rec


def whole_log_axis() -> rrb.TimeAxis:
    """A time axis that spans the whole log, whatever the timeline (timestamp, duration or sample)."""
    everything = rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite())
    return rrb.TimeAxis(link=rrb.components.LinkAxis.Independent, view_range=everything)


def method_order(analysis: Analysis) -> list[str]:
    """The segmenting recognizer first, then the others in the analysis's order."""
    methods = list(analysis.activity)
    if analysis.segmenting_method in methods:
        methods.remove(analysis.segmenting_method)
        methods.insert(0, analysis.segmenting_method)
    return methods


def activity_view_name(method: str, segmenting_method: str) -> str:
    title = rec.METHOD_TITLES.get(method, method)
    suffix = " — segments come from this one" if method == segmenting_method else ""
    return f"Activity: {title}{suffix}"


def build_blueprint(analysis: Analysis, has_labels: bool = False) -> rrb.Blueprint:
    """The blueprint for the recording `rerun_recording.log_analysis(analysis, labels)` makes."""
    plots: list[tuple[rrb.View, int]] = []
    if analysis.stream.sensor_names:
        plots.append((_plot(rec.SENSORS, "Sensors"), 175))
    if analysis.stream.action_names:
        plots.append((_plot(rec.ACTIONS, "Wheel speeds (actions)"), 85))
    for k, method in enumerate(method_order(analysis)):
        # Only the first activity panel has a legend: the skills have the same colours in all of them,
        # and five legend rows would cover most of a panel this high.
        name = activity_view_name(method, analysis.segmenting_method) + ("" if k == 0 else " (same colours)")
        view = _plot(
            rec.activity_entity(method),
            name,
            legend=k == 0,
            contents=["$origin/**", rec.POINTS],
            axis_y=rrb.ScalarAxis(range=(-0.02, 1.02), zoom_lock=True),
        )
        plots.append((view, 205 if k == 0 else 110))
    has_quiet = bool(rec.nothing_in_sight(analysis))
    n_lanes = len(analysis.interpretations) + int(has_labels) + int(has_quiet)
    lanes = rrb.StateTimelineView(
        origin="/",
        contents=[rec.SEGMENTS + "/**"]
        + ([rec.LABELS] if has_labels else [])
        + ([rec.QUIET] if has_quiet else []),
        name="Segments: suggested, then alternatives"
        + (", then your labels" if has_labels else "")
        + (", then where nothing is in sight" if has_quiet else ""),
        time_view=whole_log_axis(),
    )
    points = rrb.TextLogView(
        origin=rec.POINT_LOG,
        name="Segmentation points",
        columns=rrb.TextLogColumns(
            timeline_columns=[
                rrb.encodings.TimelineColumn(rec.TIME),
                rrb.encodings.TimelineColumn(rec.SAMPLE, visible=False),
            ],
            text_log_columns=[
                rrb.encodings.TextLogColumn("body"),
                rrb.encodings.TextLogColumn("entitypath", visible=False),
                rrb.encodings.TextLogColumn("loglevel", visible=False),
            ],
        ),
    )
    views = [v for v, _ in plots] + [lanes, points]
    # Shares are the heights (px) each panel wants in a ~1150 px high viewer: a lane with its title is
    # ~40 px, a text-log row ~20 px (up to six shown; it scrolls); a taller window scales them all.
    n_points = max(len(analysis.segments) - 1, 1)
    shares = [s for _, s in plots] + [60 + 40 * n_lanes, 80 + 20 * min(n_points, 6)]
    layout: rrb.Container = rrb.Vertical(*views, row_shares=shares)
    if analysis.stream.pose is not None:
        layout = rrb.Horizontal(layout, _path_view(analysis), column_shares=[3.0, 1.0])
    return rrb.Blueprint(
        layout,
        rrb.TimePanel(timeline=rec.TIME, state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        auto_views=False,
        collapse_panels=True,
    )


def _plot(origin: str, name: str, legend: bool = True, **kwargs: object) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(
        origin=origin,
        name=name,
        axis_x=whole_log_axis(),
        plot_legend=rrb.PlotLegend(rrb.components.Corner2D.RightTop, visible=legend),
        **kwargs,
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
