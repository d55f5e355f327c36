"""Stacked panels on one time axis, drawn straight onto a matplotlib Figure without Axes.

An Axes brings two Axis objects with five artists per tick, four spines and, for a legend, a tree of
offset boxes: for the report's eight panels that was most of a figure's drawing time. Here a panel is a
box in figure coordinates; every curve, tick, grid line and frame is placed in those coordinates and each
kind of line is one collection for the whole figure, so a figure is a few dozen artists. Ticks, margins
and legend spacing follow matplotlib's defaults, so the figure reads as before.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.ticker import MaxNLocator, ScalarFormatter
from matplotlib.transforms import Bbox, TransformedBbox

from brec_inspect.reports.glyphs import CachedTextRenderer
from brec_inspect.reports.png import encode_png

Color = tuple[float, ...]

TICK_PT, TICK_PAD_PT, LABEL_PAD_PT, FRAME_WIDTH = 3.5, 3.5, 4.0, 0.8  # matplotlib's defaults
MARGIN = 0.05  # matplotlib's axes.ymargin: data never touches the frame
GRID_COLOR, GRID_ALPHA, GRID_WIDTH = "#b0b0b0", 0.25, 0.5
_STEPS = (1, 2, 2.5, 5, 10)  # AutoLocator's


@dataclass
class Panel:
    """One panel: its box in figure fractions and its value range (ylim)."""

    x0: float
    y0: float
    x1: float
    y1: float
    ylim: tuple[float, float] = (0.0, 1.0)

    def y(self, values: np.ndarray | float) -> np.ndarray:
        lo, hi = self.ylim
        return self.y0 + (np.asarray(values, dtype=float) - lo) / (hi - lo) * (self.y1 - self.y0)


@dataclass
class StackedPanels:
    """A Figure of panels `heights` inches tall, top to bottom, sharing the time range `xlim`.

    Drawing calls queue lines into per-kind lists; `png_pixels()` turns each kind into one collection
    and draws the figure once.
    """

    heights: Sequence[float]
    width_in: float
    dpi: int
    xlim: tuple[float, float]
    margins_in: tuple[float, float, float, float]  # left, right, top, bottom
    gap_in: float
    tick_size: float
    panels: list[Panel] = field(init=False)
    _grid: list[np.ndarray] = field(init=False, default_factory=list)
    _ticks: list[np.ndarray] = field(init=False, default_factory=list)
    _frames: list[np.ndarray] = field(init=False, default_factory=list)

    def __post_init__(self) -> None:
        left, right, top, bottom = self.margins_in
        self.height_in = sum(self.heights) + self.gap_in * (len(self.heights) - 1) + top + bottom
        self.fig = Figure(figsize=(self.width_in, self.height_in), dpi=self.dpi)
        self.canvas = _SharedRendererCanvas(self.fig)
        lo, hi = self.xlim
        self.xlim = (lo, hi) if hi > lo else (lo, lo + 1.0)
        self.panels = []
        y = self.height_in - top
        for h in self.heights:
            self.panels.append(
                Panel(left / self.width_in, (y - h) / self.height_in, 1 - right / self.width_in,
                      y / self.height_in)
            )  # fmt: skip
            y -= h + self.gap_in

    # ---------------------------------------------------------------------------------------- geometry

    def x(self, t: np.ndarray | float) -> np.ndarray:
        lo, hi = self.xlim
        p = self.panels[0]
        return p.x0 + (np.asarray(t, dtype=float) - lo) / (hi - lo) * (p.x1 - p.x0)

    def dx(self, points: float) -> float:
        return points / 72.0 / self.width_in

    def dy(self, points: float) -> float:
        return points / 72.0 / self.height_in

    def time_ticks(self) -> list[float]:
        """The time axis's ticks, as matplotlib's AutoLocator would place them on this width."""
        width_pt = (self.panels[0].x1 - self.panels[0].x0) * self.width_in * 72.0
        return _ticks(*self.xlim, _nbins(width_pt, self.tick_size * 3))

    # ----------------------------------------------------------------------------------------- drawing

    def curves(
        self, panel: Panel, t: np.ndarray, values: np.ndarray, colors: Sequence[Color], linewidth: float
    ) -> None:
        """One curve per column of `values` (T, k), in one collection clipped to the panel; more samples
        than pixel columns are reduced to what each column shows (`column_extremes`)."""
        columns = int(np.ceil((panel.x1 - panel.x0) * self.width_in * self.dpi))
        t, values = column_extremes(np.asarray(t, dtype=float), np.asarray(values, dtype=float), columns)
        x = self.x(t)
        segments = [np.column_stack((x, panel.y(values[:, j]))) for j in range(values.shape[1])]
        lines = LineCollection(
            segments, colors=list(colors), linewidths=linewidth, capstyle="projecting", joinstyle="round",
            transform=self.fig.transFigure, zorder=2,
        )  # fmt: skip
        lines.set_clip_box(self.clip_box(panel))
        self.fig.add_artist(lines)

    def value_axis(self, panel: Panel, ticks: Sequence[float] | None = None, grid: bool = True) -> None:
        """Ticks, labels and (with `grid`) grid lines for the panel's values; `ticks` None: automatic."""
        lo, hi = panel.ylim
        if ticks is None:
            height_pt = (panel.y1 - panel.y0) * self.height_in * 72.0
            ticks = _ticks(lo, hi, _nbins(height_pt, self.tick_size * 2))
        labels, offset = _tick_labels(ticks, lo, hi)
        ys = panel.y(np.asarray(ticks, dtype=float))
        for y, label in zip(ys, labels, strict=True):
            self._ticks.append(np.array([[panel.x0 - self.dx(TICK_PT), y], [panel.x0, y]]))
            self.text(panel.x0 - self.dx(TICK_PT + TICK_PAD_PT), y, label, self.tick_size, "right",
                      "center_baseline")  # fmt: skip
            if grid:
                self._grid.append(np.array([[panel.x0, y], [panel.x1, y]]))
        if offset:
            self.text(panel.x0, panel.y1 + self.dy(1.0), offset, self.tick_size, "left", "bottom")

    def row_names(self, panel: Panel, names: Sequence[str], centres: Sequence[float]) -> None:
        """Names beside rows of a panel (no tick marks), as a band panel labels its rows."""
        for name, value in zip(names, centres, strict=True):
            self.text(panel.x0 - self.dx(TICK_PAD_PT), float(panel.y(value)), name, self.tick_size, "right",
                      "center_baseline")  # fmt: skip

    def time_axis(self, panel: Panel, ticks: Sequence[float], label: str, label_size: float) -> None:
        """Ticks and labels of the time axis below `panel`, and the axis label under them."""
        labels, _ = _tick_labels(ticks, *self.xlim)
        top = panel.y0 - self.dy(TICK_PT + TICK_PAD_PT)
        for x, text in zip(self.x(np.asarray(ticks, dtype=float)), labels, strict=True):
            self._ticks.append(np.array([[x, panel.y0 - self.dy(TICK_PT)], [x, panel.y0]]))
            self.text(float(x), top, text, self.tick_size, "center", "top")
        label_top = top - self.dy(self.tick_size * 1.2 + LABEL_PAD_PT)
        self.text((panel.x0 + panel.x1) / 2, label_top, label, label_size, "center", "top")

    def time_grid(self, panel: Panel, ticks: Sequence[float]) -> None:
        for x in self.x(np.asarray(ticks, dtype=float)):
            self._grid.append(np.array([[x, panel.y0], [x, panel.y1]]))

    def frame(self, panel: Panel, bottom_only: bool = False) -> None:
        corners = [(panel.x0, panel.y0), (panel.x1, panel.y0)]
        if not bottom_only:
            corners += [(panel.x1, panel.y1), (panel.x0, panel.y1), (panel.x0, panel.y0)]
        self._frames.append(np.array(corners))

    def time_marks(self, times: Sequence[float], panels: Sequence[Panel]) -> None:
        """Dashed vertical lines at `times` through every panel (the interpretation's boundaries)."""
        if not times:
            return
        x = self.x(np.asarray(times, dtype=float))
        segments = [np.array([[xi, p.y0], [xi, p.y1]]) for p in panels for xi in x]
        self.fig.add_artist(LineCollection(
            segments, colors="black", linewidths=0.8, linestyles="--", alpha=0.55,
            transform=self.fig.transFigure, zorder=2.2,
        ))  # fmt: skip

    def spans(
        self, panel: Panel, spans: Sequence[tuple[float, float]], bottom: float, height: float,
        colors: Sequence[Color],
    ) -> None:  # fmt: skip
        """Coloured rectangles from start to end time, `bottom` to `bottom + height` in panel values."""
        if not spans:
            return
        y0, y1 = float(panel.y(bottom)), float(panel.y(bottom + height))
        boxes = []
        for start, end in spans:
            a, b = self.x(np.array([start, end], dtype=float))
            boxes.append(np.array([[a, y0], [b, y0], [b, y1], [a, y1]]))
        bars = PolyCollection(
            boxes, facecolors=list(colors), edgecolors="white", linewidths=0.5, alpha=0.85,
            transform=self.fig.transFigure, zorder=1,
        )  # fmt: skip
        bars.set_clip_box(self.clip_box(panel))
        self.fig.add_artist(bars)

    def text(
        self, x: float, y: float, text: str, size: float, ha: str = "left", va: str = "baseline",
        clip: Panel | None = None,
    ) -> None:  # fmt: skip
        artist = self.fig.text(x, y, text, fontsize=size, ha=ha, va=va, zorder=3)
        if clip is not None:
            artist.set_clip_box(self.clip_box(clip))
            artist.set_clip_on(True)

    def clip_box(self, panel: Panel) -> TransformedBbox:
        return TransformedBbox(Bbox([[panel.x0, panel.y0], [panel.x1, panel.y1]]), self.fig.transFigure)

    def text_width(self, text: str, size: float) -> float:
        """The width of `text` drawn at `size` points, in figure fractions."""
        return _text_width_px(text, size, self.dpi) / self.dpi / self.width_in

    # ---------------------------------------------------------------------------------------- legends

    def line_legend(
        self, panel: Panel, names: Sequence[str], shown: Sequence[str], colors: Sequence[Color], size: float,
        columns: int, handle_em: float, linewidth: float,
    ) -> None:  # fmt: skip
        """A legend right of the panel, top-aligned, column by column: a short line and a name per entry.

        `names` are the texts as measured, `shown` as drawn (escaped for matplotlib)."""
        rows = -(-len(names) // columns)
        row_pitch = self.dy(size * 1.5)
        left = panel.x1 + self.dx(size * 0.9)  # borderaxespad + borderpad
        top = panel.y1 - self.dy(size * 0.9)
        handles = []
        for c in range(columns):
            column = range(c * rows, min((c + 1) * rows, len(names)))
            for r, i in enumerate(column):
                y = top - (r + 0.5) * row_pitch
                handles.append(np.array([[left, y], [left + self.dx(size * handle_em), y]]))
                text_x = left + self.dx(size * (handle_em + 0.8))
                self.text(text_x, y, shown[i], size, "left", "center_baseline")
            if column:
                widest = max(self.text_width(names[i], size) for i in column)
                left += self.dx(size * (handle_em + 0.8 + 2.0)) + widest
        self.fig.add_artist(LineCollection(
            handles, colors=list(colors), linewidths=linewidth, transform=self.fig.transFigure, zorder=2,
        ))  # fmt: skip

    def patch_legend(
        self, names: Sequence[str], shown: Sequence[str], colors: Sequence[Color], size: float, columns: int
    ) -> None:
        """A legend centred at the bottom of the figure: a colour patch and a name per entry, row by row."""
        handle_w, handle_h = self.dx(size * 2.0), self.dy(size * 0.7)
        pad, spacing = self.dx(size * 0.8), self.dx(size * 2.0)
        row_pitch = self.dy(size * 1.5)
        boxes = []
        n_rows = -(-len(names) // columns)
        for r in range(n_rows):
            row = range(r * columns, min((r + 1) * columns, len(names)))
            widths = [handle_w + pad + self.text_width(names[i], size) for i in row]
            x = 0.5 - (sum(widths) + spacing * (len(widths) - 1)) / 2
            y = self.dy(size * 0.9) + (n_rows - r - 0.5) * row_pitch
            for i, width in zip(row, widths, strict=True):
                boxes.append(np.array([[x, y - handle_h / 2], [x + handle_w, y - handle_h / 2],
                                       [x + handle_w, y + handle_h / 2], [x, y + handle_h / 2]]))  # fmt: skip
                self.text(x + handle_w + pad, y, shown[i], size, "left", "center_baseline")
                x += width + spacing
        self.fig.add_artist(PolyCollection(
            boxes, facecolors=list(colors), edgecolors="none", transform=self.fig.transFigure, zorder=2,
        ))  # fmt: skip

    # ----------------------------------------------------------------------------------------- output

    def png(self) -> bytes:
        """Draw the figure once and encode its pixels."""
        for segments, color, alpha, width, zorder in (
            (self._grid, GRID_COLOR, GRID_ALPHA, GRID_WIDTH, 1.5),
            (self._ticks, "black", 1.0, FRAME_WIDTH, 2.5),
            (self._frames, "black", 1.0, FRAME_WIDTH, 2.5),
        ):
            if segments:
                self.fig.add_artist(LineCollection(
                    segments, colors=color, alpha=alpha, linewidths=width, capstyle="projecting",
                    joinstyle="miter", transform=self.fig.transFigure, zorder=zorder,
                ))  # fmt: skip
        self.canvas.draw()
        return encode_png(np.asarray(self.canvas.buffer_rgba()))


class _SharedRendererCanvas(FigureCanvasAgg):
    """An Agg canvas that draws with this thread's renderer for the figure's size, kept between figures.

    The renderer is cleared before each draw, so the pixels do not depend on what was drawn before; keeping
    it keeps matplotlib's text-metrics cache (one per renderer) warm for the names and tick labels that
    recur from log to log, and saves allocating a pixel buffer per figure. Thread-local: Dask runs tasks
    in threads, and a renderer is not safe to share between them.
    """

    _local = threading.local()
    _KEPT = 4  # figure sizes kept per thread (a batch has one or two: the band rows vary)

    def get_renderer(self) -> RendererAgg:
        width, height = self.get_width_height(physical=True)
        key = (width, height, self.figure.dpi)
        kept: dict = self._local.__dict__.setdefault("renderers", {})
        if key not in kept:
            if len(kept) >= self._KEPT:
                kept.pop(next(iter(kept)))
            kept[key] = CachedTextRenderer(width, height, self.figure.dpi)
        self.renderer = kept[key]
        return self.renderer


@functools.lru_cache(maxsize=4096)
def _text_width_px(text: str, size: float, dpi: float) -> float:
    width, _, _ = RendererAgg(1, 1, dpi).get_text_width_height_descent(text, FontProperties(size=size), False)
    return width


def column_extremes(t: np.ndarray, values: np.ndarray, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """The samples of curves `values` (T, k) over sorted times `t` that decide what `columns` pixel columns
    show: per column the first, lowest, highest and last value (at the column's first and last time), so the
    drawn strokes cover the same pixels. Unchanged when there are few samples per column.

    Collections are not simplified by Agg as single lines are: without this a day-long log's figure
    would draw millions of points per curve."""
    if len(t) <= 4 * columns or not t[-1] > t[0]:
        return t, values
    column = np.minimum(((t - t[0]) / (t[-1] - t[0]) * columns).astype(np.int64), columns - 1)
    starts = np.flatnonzero(np.r_[True, column[1:] != column[:-1]])
    ends = np.r_[starts[1:], len(t)] - 1
    low = np.minimum.reduceat(values, starts, axis=0)
    high = np.maximum.reduceat(values, starts, axis=0)
    times = np.repeat(np.column_stack((t[starts], t[ends])), 2, axis=1).reshape(-1)
    picked = np.stack((values[starts], low, high, values[ends]), axis=1).reshape(-1, values.shape[1])
    return times, picked


def autoscale(values: np.ndarray) -> tuple[float, float]:
    """The value range matplotlib would give these values: finite data plus a 5 % margin each side."""
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    lo, hi = MaxNLocator().nonsingular(lo, hi)  # a constant channel gets a range around its value
    margin = (hi - lo) * MARGIN
    return lo - margin, hi + margin


def _nbins(length_pt: float, label_pt: float) -> int:
    return int(np.clip(np.floor(length_pt / label_pt), 1, 9))


def _ticks(lo: float, hi: float, nbins: int) -> list[float]:
    values = MaxNLocator(nbins=nbins, steps=list(_STEPS)).tick_values(lo, hi)
    tolerance = (hi - lo) * 1e-10
    return [float(v) for v in values if lo - tolerance <= v <= hi + tolerance]


def _tick_labels(ticks: Sequence[float], lo: float, hi: float) -> tuple[list[str], str]:
    """Tick labels as matplotlib's default formatter writes them, and its offset text ("1e6", "+1.5e3")."""
    formatter = ScalarFormatter()
    formatter.create_dummy_axis()
    formatter.axis.set_view_interval(lo, hi)
    labels = formatter.format_ticks(list(ticks))
    return labels, formatter.get_offset()
