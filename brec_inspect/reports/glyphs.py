"""An Agg renderer that keeps the glyph bitmaps and text layouts it has rendered, for figure after figure.

matplotlib's Agg lays every text out with FreeType (and its shaping engine) and renders every glyph again
on each draw: about a millisecond per text, most of a report figure's drawing time. A batch draws the
same names, titles and tick labels on every page, so both are kept here:

- a text's layout (its glyphs and their offsets), keyed by the font files, size, dpi and string;
- a glyph's bitmap, keyed by font file, size, dpi, glyph and the 1/64-pixel fraction of its position.
  FreeType renders a glyph moved by whole pixels to the same bitmap, moved, so a kept bitmap placed at
  its whole-pixel offset gives exactly the pixels matplotlib would have drawn.

Only plain text (no mathtext, no TeX) at angle 0 is drawn from the caches; everything else goes through
matplotlib's own `draw_text`. The glyph-level calls used here are matplotlib's internals (3.11): a
matplotlib without them, or one whose pixels for a probe text differ from its own `draw_text`'s (checked
once per process, `_glyphs_agree`), draws every text its own way.
"""

from __future__ import annotations

import functools
import threading

import numpy as np
from matplotlib.backends import backend_agg
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.font_manager import fontManager, get_font

try:
    from matplotlib.ft2font import FT2Font, RenderMode

    _GLYPH_LEVEL = all(hasattr(FT2Font, name) for name in ("_layout", "_render_glyph", "_set_transform"))
except ImportError:  # an older matplotlib draws whole strings: nothing to keep per glyph
    _GLYPH_LEVEL = False

_MAX_ENTRIES = 50_000
"""Kept layouts and bitmaps (each a few hundred bytes) before the caches start over: a bound for a
long-lived process drawing ever new strings, far above what a batch's recurring texts need."""

Layout = tuple[tuple[str, int, float, float], ...]
"""A laid-out text: per glyph its font file, glyph index and offset (right, up) in pixels from the origin."""

_IDENTITY = np.array([[0x10000, 0], [0, 0x10000]])
_lock = threading.Lock()
_layouts: dict[tuple, Layout] = {}
_bitmaps: dict[tuple, tuple[np.ndarray, int, int]] = {}


class CachedTextRenderer(RendererAgg):
    """RendererAgg whose plain, unrotated texts are drawn from kept layouts and glyph bitmaps."""

    def draw_text(self, gc, x, y, s, prop, angle, ismath=False, mtext=None):
        # docstring inherited
        if ismath or angle or not _glyphs_agree():
            return super().draw_text(gc, x, y, s, prop, angle, ismath=ismath, mtext=mtext)
        _draw_kept(self, gc, x, y, s, prop, angle, mtext)


def _draw_kept(renderer: RendererAgg, gc, x, y, s, prop, angle, mtext=None) -> None:
    """Draw the plain, unrotated text s at (x, y) on renderer from the kept layouts and bitmaps."""
    flags = backend_agg.get_hinting_flag()
    size = prop.get_size_in_points()
    features = mtext.get_fontfeatures() if mtext is not None else None
    language = mtext.get_language() if mtext is not None else None
    antialiased = bool(gc.get_antialiased())
    glyphs = _layout(s, prop, size, renderer.dpi, flags, features, language)
    height = renderer.height
    for file, glyph, dx, dy in glyphs:  # dy is upwards, as in matplotlib's own loop
        px, py = round(0x40 * (x + dx)), round(0x40 * (height - y + dy))
        key = (file, size, renderer.dpi, glyph, flags, antialiased, px & 0x3F, py & 0x3F)
        kept = _bitmaps.get(key)
        if kept is None:
            kept = _render(file, size, renderer.dpi, glyph, flags, antialiased, px & 0x3F, py & 0x3F)
            _keep(_bitmaps, key, kept)
        buffer, left, top = kept
        # draw_text_image's y is downwards and names the bitmap's bottom row.
        renderer._renderer.draw_text_image(
            buffer, left + (px >> 6), int(height) - (top + (py >> 6)) + buffer.shape[0], 0, gc
        )


def _layout(s, prop, size, dpi, flags, features, language) -> Layout:
    """The text's glyphs (font, glyph index, offset right and up in pixels), laid out once."""
    paths = tuple(fontManager._find_fonts_by_props(prop))
    key = (paths, size, dpi, s, flags, features and tuple(features), language)
    glyphs = _layouts.get(key)
    if glyphs is None:
        font = get_font(paths)
        font.clear()
        font.set_size(size, dpi)
        items = font._layout(s, flags=flags, features=features, language=language)
        glyphs = tuple((item.ft_object.fname, item.glyph_index, item.x, item.y) for item in items)
        _keep(_layouts, key, glyphs)
    return glyphs


@functools.cache
def _glyphs_agree() -> bool:
    """Whether the kept glyphs draw exactly matplotlib's pixels here: a probe of sizes, sub-pixel
    positions and non-ASCII text drawn both ways (a few milliseconds, once per process)."""
    if not _GLYPH_LEVEL:
        return False
    from matplotlib.font_manager import FontProperties

    probes = [
        (3.3, 12.6, "time [s] 0.5", 7.5),
        (41.7, 30.2, "β-Comparison Tür", 9.0),
        (5.0, 44.0, "AVOID", 6.5),
    ]
    pixels = []
    for draw in (RendererAgg.draw_text, _draw_kept):
        renderer = RendererAgg(160, 56, 100)
        gc = renderer.new_gc()
        try:
            for x, y, text, size in probes:
                draw(renderer, gc, x, y, text, FontProperties(size=size), 0.0)
        except (AttributeError, TypeError, ValueError, RuntimeError):
            return False  # the internals changed their calls
        pixels.append(np.asarray(renderer.buffer_rgba()).copy())
    return bool((pixels[0][..., 3] > 0).any() and np.array_equal(pixels[0], pixels[1]))


def _render(
    file: str, size: float, dpi: float, glyph: int, flags, antialiased: bool, fx: int, fy: int
) -> tuple[np.ndarray, int, int]:
    """The glyph's bitmap at sub-pixel offset (fx, fy) in 1/64 pixel, and its left and top edges there.

    Rendered with this thread's font object for the file (matplotlib keeps one per thread: a font's
    size and transform are state that two threads must not share)."""
    font = get_font(file)
    font.set_size(size, dpi)
    font._set_transform(_IDENTITY, [fx, fy])
    bitmap = font._render_glyph(glyph, flags, RenderMode.NORMAL if antialiased else RenderMode.MONO)
    buffer = np.array(bitmap.buffer, dtype=np.uint8)  # a copy the font will not overwrite
    if not antialiased:
        buffer *= 0xFF
    return buffer, bitmap.left, bitmap.top


def _keep(cache: dict, key: tuple, value: object) -> None:
    with _lock:
        if len(cache) >= _MAX_ENTRIES:
            cache.clear()
        cache[key] = value
