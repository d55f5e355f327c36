"""The report figure: stacked panels on one time axis (sensors, wheels, each recognizer, segment bands).

Drawn with matplotlib's object API on an Agg canvas (never pyplot, never rcParams): no global state is
touched, so it is safe in Dask's worker threads, and the PNG bytes depend only on the analysis (no time
stamp, no software tag).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import NullLocator

from brec_inspect.colors import skill_color
from brec_inspect.models import registry
from brec_inspect.reports.truth import TruthReading
from brec_inspect.results import Analysis, Segment
from brec_inspect.segmentation.combine import COMBINED

METHOD_TITLES: dict[str, str] = {**registry.TITLES, COMBINED: COMBINED}
"""The paper's names for the recognizers, as panel titles."""

METHOD_ORDER: tuple[str, ...] = (*registry.NAMES, COMBINED)

_PNG_METADATA = {"Software": None}
"""Without it matplotlib writes its version into the PNG: pages must be byte-identical across machines."""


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
    methods = ordered_methods(analysis)
    rows = band_rows(analysis, labels, truth)
    heights = [1.3, 0.8] + [1.0] * len(methods) + [0.1 + 0.28 * len(rows)]
    fig, axes = _stacked_axes(heights, width_in, dpi)
    t = analysis.time_s
    stream = analysis.stream
    _draw_channels(axes[0], t, stream.x, stream.sensor_names, "sensors", "viridis")
    _draw_channels(axes[1], t, stream.y, stream.action_names, "wheel speeds", "cividis")
    for ax, method in zip(axes[2 : 2 + len(methods)], methods, strict=True):
        title = METHOD_TITLES.get(method, literal(method))
        if method == analysis.segmenting_method:
            title += "  (segments from this activity)"
        _draw_activity(ax, t, analysis.activity[method], analysis.skills, title)
    _draw_bands(axes[-1], rows, analysis.skills)
    boundaries = analysis.interpretations[0].boundaries_s if analysis.interpretations else ()
    span = (float(t[0]) if len(t) else 0.0, float(t[-1]) if len(t) > 1 else 1.0)
    for ax in axes:
        ax.set_xlim(*span)
        ax.tick_params(labelsize=_TICK_SIZE)
    grid = [x for x in axes[-1].xaxis.get_major_locator().tick_values(*span) if span[0] <= x <= span[1]]
    for ax in axes:
        if ax is not axes[-1]:
            # The panels above share the bottom axis's time ticks as grid lines only: one collection each
            # instead of a tick object (two marks, a grid line, two labels) per time tick per panel.
            ax.xaxis.set_major_locator(NullLocator())
            ax.vlines(grid, 0, 1, transform=ax.get_xaxis_transform(), colors=_GRID_COLOR, linewidth=0.5,
                      alpha=0.25)  # fmt: skip
        if boundaries:
            ax.vlines(boundaries, 0, 1, transform=ax.get_xaxis_transform(), colors="black", linewidth=0.8,
                      linestyles="--", alpha=0.55)  # fmt: skip
    axes[-1].set_xlabel("time [s]", fontsize=_TEXT_SIZE)
    _skill_legend(fig, _legend_skills(analysis, rows), analysis.skills)
    fig.suptitle(literal(analysis.log), fontsize=10, y=1 - 0.1 / fig.get_figheight(), va="top")
    return _png(fig, dpi)


# Fixed margins (inches) instead of constrained layout: the layout solver was 40% of a report's drawing time.
_LEFT_IN, _RIGHT_IN, _TOP_IN, _BOTTOM_IN, _GAP_IN = 1.15, 0.75, 0.45, 0.85, 0.32
_TEXT_SIZE, _TICK_SIZE, _SMALL_SIZE = 8.0, 7.5, 6.5
_GRID_COLOR = "#b0b0b0"  # matplotlib's default grid colour


def _stacked_axes(heights: Sequence[float], width_in: float, dpi: int) -> tuple[Figure, list]:
    """A figure of panels `heights` inches tall, stacked with room for each panel's title, one x axis."""
    total = sum(heights) + _GAP_IN * (len(heights) - 1) + _TOP_IN + _BOTTOM_IN
    fig = Figure(figsize=(width_in, total), dpi=dpi)
    axes = fig.subplots(  # not sharex: shared axes share one locator, and only the bottom one has ticks
        len(heights), 1,
        gridspec_kw={"height_ratios": list(heights), "hspace": _GAP_IN / (sum(heights) / len(heights))},
    )  # fmt: skip
    fig.subplots_adjust(
        left=_LEFT_IN / width_in,
        right=1 - _RIGHT_IN / width_in,
        top=1 - _TOP_IN / total,
        bottom=_BOTTOM_IN / total,
    )
    return fig, list(axes)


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
    return _png(fig, dpi)


def _draw_channels(
    ax, t: np.ndarray, values: np.ndarray, names: Sequence[str], title: str, cmap: str
) -> None:
    n = len(names)
    colors = _sequential_colors(cmap, n)
    for j in range(n):
        ax.plot(t, values[:, j], color=colors[j], linewidth=0.8)
    _panel_title(ax, title)
    if 0 < n <= 16:
        ax.legend(
            ax.get_lines(), [literal(n) for n in names], loc="upper left", bbox_to_anchor=(1.0, 1.0),
            fontsize=_SMALL_SIZE, frameon=False, ncol=1 if n <= 8 else 2, handlelength=1.2,
        )  # fmt: skip
    ax.grid(True, alpha=0.25, linewidth=0.5)


def _panel_title(ax, title: str) -> None:
    # Plain text above the panel: set_title re-measures every axis to place itself (a quarter of the time).
    ax.text(0.0, 1.03, title, transform=ax.transAxes, ha="left", va="bottom", fontsize=9.0)


def _sequential_colors(cmap: str, n: int) -> list[tuple[float, ...]]:
    from matplotlib import colormaps

    colormap = colormaps[cmap]
    return [tuple(colormap(v)) for v in np.linspace(0.05, 0.85, max(n, 1))]


def _draw_activity(ax, t: np.ndarray, levels: np.ndarray, skills: Sequence[str], title: str) -> None:
    for j, skill in enumerate(skills):
        ax.plot(t, levels[:, j], color=rgb01(skill, skills), linewidth=1.0)
    ax.set_ylim(-0.03, 1.05)
    ax.set_yticks([0.0, 0.5, 1.0])
    if title:
        _panel_title(ax, title)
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


def _png(fig: Figure, dpi: int) -> bytes:
    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, metadata=_PNG_METADATA)
    return buffer.getvalue()
