"""The report figure: stacked panels on one time axis (sensors, wheels, each recognizer, segment bands).

The report figure is drawn straight onto a Figure (`reports.panels`: a few dozen artists instead of eight
Axes); the paper's activity figures use matplotlib's Axes. Either way only the object API on an Agg canvas
(never pyplot, never rcParams): no global state is touched, so it is safe in Dask's worker threads, and
the PNG bytes depend only on the analysis (no time stamp, no software tag).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from brec_inspect.colors import skill_color
from brec_inspect.reports.panels import Panel, StackedPanels, autoscale
from brec_inspect.reports.png import encode_png
from brec_inspect.reports.titles import METHOD_ORDER, METHOD_TITLES
from brec_inspect.reports.truth import TruthReading
from brec_inspect.results import Analysis, Segment


@dataclass(frozen=True)
class BandRow:
    """One row of the band panel: a name (e.g. "suggested", "labels", "truth: skills") and its spans."""

    name: str
    segments: tuple[Segment, ...]
    use_labels: bool = False  # show (and colour by) Segment.label instead of Segment.skill


def literal(text: str) -> str:
    """A user string (skill, label, file name) as matplotlib draws it literally: an unescaped pair of '$'
    would be typeset as math (and a lone one can raise). Escaping beats rcParams, which is process-global."""
    return text.replace("$", r"\$")


def rgb01(skill: str, skills: Sequence[str]) -> tuple[float, float, float]:
    r, g, b = skill_color(skill, skills)
    return (r / 255.0, g / 255.0, b / 255.0)


def ordered_methods(analysis: Analysis) -> list[str]:
    """The recognizers in the paper's order, then any other activity the analysis has."""
    known = [m for m in METHOD_ORDER if m in analysis.activity]
    return known + sorted(m for m in analysis.activity if m not in METHOD_ORDER)


def band_rows(
    analysis: Analysis, labels: Sequence[Segment] | None = None, truth: Sequence[TruthReading] = ()
) -> list[BandRow]:
    rows = [BandRow("suggested", analysis.segments)]
    if labels:
        rows.append(BandRow("labels", tuple(labels), use_labels=True))
    rows.extend(BandRow(f"truth: {reading.name}", reading.segments) for reading in truth)
    return rows


def render_report_figure(
    analysis: Analysis,
    labels: Sequence[Segment] | None = None,
    truth: Sequence[TruthReading] = (),
    width_in: float = 12.0,
    dpi: int = 100,
) -> bytes:
    """The PNG of one log's report: sensors, wheel speeds, one panel per recognizer, then the bands."""
    return report_figure(analysis, labels, truth, width_in, dpi).png()


def report_figure(
    analysis: Analysis,
    labels: Sequence[Segment] | None = None,
    truth: Sequence[TruthReading] = (),
    width_in: float = 12.0,
    dpi: int = 100,
) -> StackedPanels:
    """The report figure, laid out and not yet drawn (its artists are what the PNG will show)."""
    methods = ordered_methods(analysis)
    rows = band_rows(analysis, labels, truth)
    t = analysis.time_s
    stacked = StackedPanels(
        heights=[1.3, 0.8] + [1.0] * len(methods) + [0.1 + 0.28 * len(rows)], width_in=width_in, dpi=dpi,
        xlim=(float(t[0]) if len(t) else 0.0, float(t[-1]) if len(t) > 1 else 1.0),
        margins_in=(_LEFT_IN, _RIGHT_IN, _TOP_IN, _BOTTOM_IN), gap_in=_GAP_IN, tick_size=_TICK_SIZE,
    )  # fmt: skip
    *line_panels, band_panel = stacked.panels
    stream = analysis.stream
    _channel_panel(stacked, line_panels[0], t, stream.x, stream.sensor_names, "sensors", "viridis")
    _channel_panel(stacked, line_panels[1], t, stream.y, stream.action_names, "wheel speeds", "cividis")
    for panel, method in zip(line_panels[2:], methods, strict=True):
        title = METHOD_TITLES.get(method, literal(method))
        if method == analysis.segmenting_method:
            title += "  (segments from this activity)"
        _activity_panel(stacked, panel, t, analysis.activity[method], analysis.skills, title)
    _band_panel(stacked, band_panel, rows, analysis.skills)
    ticks = stacked.time_ticks()
    for panel in line_panels:
        stacked.time_grid(panel, ticks)
    stacked.time_axis(band_panel, ticks, "time [s]", _TEXT_SIZE)
    boundaries = analysis.interpretations[0].boundaries_s if analysis.interpretations else ()
    stacked.time_marks(boundaries, stacked.panels)
    names = _legend_skills(analysis, rows)
    stacked.patch_legend(names, [literal(n) for n in names], [rgb01(n, analysis.skills) for n in names],
                         _TEXT_SIZE, columns=min(len(names), 8))  # fmt: skip
    stacked.text(0.5, 1 - 0.1 / stacked.height_in, literal(analysis.log), 10, "center", "top")
    return stacked


# Fixed margins (inches): a layout solver would measure every text twice.
_LEFT_IN, _RIGHT_IN, _TOP_IN, _BOTTOM_IN, _GAP_IN = 1.15, 0.75, 0.45, 0.85, 0.32
_TEXT_SIZE, _TICK_SIZE, _SMALL_SIZE, _TITLE_SIZE = 8.0, 7.5, 6.5, 9.0


def _channel_panel(
    stacked: StackedPanels, panel: Panel, t: np.ndarray, values: np.ndarray, names: Sequence[str],
    title: str, cmap: str,
) -> None:  # fmt: skip
    """Sensor or wheel channels as curves, with a legend of their names right of the panel."""
    n = len(names)
    colors = _sequential_colors(cmap, n)
    panel.ylim = autoscale(values)
    stacked.curves(panel, t, values, colors[:n], linewidth=0.8)
    stacked.value_axis(panel)
    stacked.frame(panel)
    _panel_title(stacked, panel, title)
    if 0 < n <= 16:
        stacked.line_legend(panel, names, [literal(n) for n in names], colors[:n], _SMALL_SIZE,
                            columns=1 if n <= 8 else 2, handle_em=1.2, linewidth=0.8)  # fmt: skip


def _activity_panel(
    stacked: StackedPanels, panel: Panel, t: np.ndarray, levels: np.ndarray, skills: Sequence[str], title: str
) -> None:
    """A recognizer's activity level per skill, on the fixed range of an activity (0 to 1)."""
    panel.ylim = _ACTIVITY_RANGE
    stacked.curves(panel, t, levels, [rgb01(skill, skills) for skill in skills], linewidth=1.0)
    stacked.value_axis(panel, ticks=(0.0, 0.5, 1.0))
    stacked.frame(panel)
    _panel_title(stacked, panel, title)


def _band_panel(stacked: StackedPanels, panel: Panel, rows: Sequence[BandRow], skills: Sequence[str]) -> None:
    """Each row a strip of coloured spans, named with the skill (or the user's label) where it fits."""
    n = len(rows)
    panel.ylim = (0.0, float(max(n, 1)))
    x0, x1 = _span_of(rows)
    min_width = (x1 - x0) * 0.025  # a span narrower than this gets no text: it would be unreadable
    for i, row in enumerate(rows):
        y = n - 1 - i
        names = [(seg.label or seg.skill) if row.use_labels else seg.skill for seg in row.segments]
        stacked.spans(panel, [(seg.start_s, seg.end_s) for seg in row.segments], y + 0.1, 0.8,
                      [rgb01(name, skills) for name in names])  # fmt: skip
        for seg, name in zip(row.segments, names, strict=True):
            if seg.duration_s >= min_width:
                centre = float(stacked.x(seg.start_s + seg.duration_s / 2))
                stacked.text(centre, float(panel.y(y + 0.5)), literal(name), _SMALL_SIZE, "center", "center",
                             clip=panel)  # fmt: skip
    stacked.row_names(panel, [literal(r.name) for r in rows], [n - 1 - i + 0.5 for i in range(n)])
    stacked.frame(panel, bottom_only=True)


def _panel_title(stacked: StackedPanels, panel: Panel, title: str) -> None:
    stacked.text(panel.x0, panel.y1 + 0.03 * (panel.y1 - panel.y0), title, _TITLE_SIZE, "left", "bottom")


_ACTIVITY_RANGE = (-0.03, 1.05)


def render_activity_figure(
    analysis: Analysis,
    method: str,
    truth: Sequence[TruthReading] = (),
    title: str | None = None,
    width_in: float = 8.0,
    dpi: int = 110,
) -> bytes:
    """One recognizer's activity curves over a demonstration with the ground truth below (figures 4–9)."""
    rows = [BandRow(f"truth: {r.name}", r.segments) for r in truth] or [
        BandRow("suggested", analysis.segments)
    ]
    fig = Figure(figsize=(width_in, 3.0 + 0.3 * len(rows)), dpi=dpi, layout="constrained")
    ax, bands = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3.0, 0.3 + 0.3 * len(rows)]})
    t = analysis.time_s
    _draw_activity(ax, t, analysis.activity[method], analysis.skills, "")
    ax.set_ylabel("activity level α", fontsize=_TEXT_SIZE)
    _draw_bands(bands, rows, analysis.skills)
    for a in (ax, bands):
        a.set_xlim(float(t[0]), float(t[-1]))
        a.tick_params(labelsize=_TICK_SIZE)
    bands.set_xlabel("time [s]", fontsize=_TEXT_SIZE)
    _skill_legend(fig, _legend_skills(analysis, rows), analysis.skills)
    fig.suptitle(literal(title or f"{analysis.log}: {METHOD_TITLES.get(method, method)}"), fontsize=10)
    return _png(fig)


def _sequential_colors(cmap: str, n: int) -> list[tuple[float, ...]]:
    from matplotlib import colormaps

    colormap = colormaps[cmap]
    return [tuple(colormap(v)) for v in np.linspace(0.05, 0.85, max(n, 1))]


def _draw_activity(ax, t: np.ndarray, levels: np.ndarray, skills: Sequence[str], title: str) -> None:
    for j, skill in enumerate(skills):
        ax.plot(t, levels[:, j], color=rgb01(skill, skills), linewidth=1.0)
    ax.set_ylim(*_ACTIVITY_RANGE)
    ax.set_yticks([0.0, 0.5, 1.0])
    if title:
        ax.set_title(title, loc="left", fontsize=_TITLE_SIZE)
    ax.grid(True, alpha=0.25, linewidth=0.5)


def _draw_bands(ax, rows: Sequence[BandRow], skills: Sequence[str]) -> None:
    """Each row a strip of coloured spans, named with the skill (or the user's label) where it fits."""
    n = len(rows)
    x0, x1 = _span_of(rows)
    min_width = (x1 - x0) * 0.025  # a span narrower than this gets no text: it would be unreadable
    for i, row in enumerate(rows):
        y = n - 1 - i
        names = [(seg.label or seg.skill) if row.use_labels else seg.skill for seg in row.segments]
        if row.segments:  # one collection per row
            ax.broken_barh(
                [(seg.start_s, seg.duration_s) for seg in row.segments], (y + 0.1, 0.8),
                facecolors=[rgb01(name, skills) for name in names], edgecolor="white", linewidth=0.5,
                alpha=0.85,
            )  # fmt: skip
        for seg, name in zip(row.segments, names, strict=True):
            if seg.duration_s >= min_width:
                ax.text(
                    seg.start_s + seg.duration_s / 2, y + 0.5, literal(name), ha="center", va="center",
                    fontsize=_SMALL_SIZE, color="black", clip_on=True,
                )  # fmt: skip
    ax.set_ylim(0, max(n, 1))
    ax.set_yticks([n - 1 - i + 0.5 for i in range(n)], [literal(r.name) for r in rows])
    ax.tick_params(axis="y", length=0)
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)


def _span_of(rows: Sequence[BandRow]) -> tuple[float, float]:
    starts = [s.start_s for r in rows for s in r.segments]
    ends = [s.end_s for r in rows for s in r.segments]
    return (min(starts), max(ends)) if starts else (0.0, 1.0)


def _legend_skills(analysis: Analysis, rows: Sequence[BandRow]) -> list[str]:
    """The library's skills, then any other name drawn in a band (unknown, truth-only skills, labels)."""
    names = list(analysis.skills)
    for row in rows:
        for seg in row.segments:
            name = (seg.label or seg.skill) if row.use_labels else seg.skill
            if name not in names:
                names.append(name)
    return names


def _skill_legend(fig: Figure, names: Sequence[str], skills: Sequence[str]) -> None:
    handles = [Patch(facecolor=rgb01(n, skills), label=n) for n in names]
    # Explicit handles and labels: matplotlib would drop a skill whose name starts with "_" otherwise.
    loc = "outside lower center" if fig.get_layout_engine() is not None else "lower center"
    fig.legend(
        handles,
        [literal(n) for n in names],
        loc=loc,
        ncol=min(len(names), 8),
        frameon=False,
        fontsize=_TEXT_SIZE,
    )


def _png(fig: Figure) -> bytes:
    """Draw once on Agg at the figure's own dpi (savefig would set up a second renderer) and encode."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return encode_png(np.asarray(canvas.buffer_rgba()))
