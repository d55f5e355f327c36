"""The report figure's content (its panels, curves, bands, names and colours, read from the laid-out figure
before it is drawn), its PNG bytes (the same whatever was drawn before, in any thread) and the PNG
encoder."""

from __future__ import annotations

import io
import threading

import numpy as np
import pytest
from matplotlib.collections import LineCollection, PolyCollection
from PIL import Image
from test_reports import SKILLS, make_analysis

from brec_inspect.reports.figure import METHOD_TITLES, report_figure, rgb01
from brec_inspect.reports.png import encode_png
from brec_inspect.reports.truth import TruthReading
from brec_inspect.results import Segment


def collections(figure, kind):
    return [a for a in figure.fig.artists if type(a) is kind]


def colours(collection, face: bool = False) -> list[tuple[float, float, float]]:
    rgba = collection.get_facecolor() if face else collection.get_edgecolor()
    return [tuple(np.round(c[:3], 6)) for c in rgba]


def test_figure_has_every_panel_curve_band_and_name() -> None:
    analysis = make_analysis()
    labels = (Segment(0.0, 10.0, "FLW", 1.0, "along the wall"),)
    truth = (TruthReading("skills", analysis.segments),)
    figure = report_figure(analysis, labels=labels, truth=truth)
    methods = ["beta", "aann", "s", "combined"]
    assert len(figure.panels) == 2 + len(methods) + 1  # sensors, wheels, a panel per recognizer, bands
    texts = [t.get_text() for t in figure.fig.texts]
    titles = ["sensors", "wheel speeds", *(METHOD_TITLES[m] for m in methods[:-1])]
    titles.append("combined  (segments from this activity)")
    for expected in (*titles, "demo.csv", "time [s]", "suggested", "labels", "truth: skills",
                     *analysis.stream.sensor_names, *analysis.stream.action_names):  # fmt: skip
        assert expected in texts, expected
    for skill in ("FLW", "FRW", "CORRIDOR", "SLALOM"):  # legend; the bands name the segments they show
        assert texts.count(skill) >= 1, skill
    assert texts.count("along the wall") == 2  # the labels band names the span by it, and the legend
    for tick in ("0.0", "0.5", "1.0"):
        assert texts.count(tick) == len(methods), tick

    lines = collections(figure, LineCollection)
    skill_colours = [rgb01(s, SKILLS) for s in SKILLS]
    activity = [c for c in lines if colours(c) == [tuple(np.round(x, 6)) for x in skill_colours]]
    assert len(activity) == len(methods)
    assert all(len(c.get_segments()) == len(SKILLS) for c in activity)
    assert all(len(seg) == analysis.stream.n_samples for c in activity for seg in c.get_segments())
    counts = sorted(len(c.get_segments()) for c in lines)
    assert 8 in counts and 2 in counts  # the sensor and wheel curves (and their legend handles)

    boundaries = analysis.interpretations[0].boundaries_s
    dashed = [c for c in lines if c.get_linestyle()[0][1] is not None]
    assert len(dashed) == 1 and len(dashed[0].get_segments()) == len(boundaries) * len(figure.panels)

    bands = collections(figure, PolyCollection)
    spans = [b for b in bands if len(b.get_paths()) in (len(analysis.segments), len(labels))]
    suggested = [rgb01(s.skill, SKILLS) for s in analysis.segments]
    assert [tuple(np.round(c, 6)) for c in suggested] in [colours(b, face=True) for b in spans]
    legend = [b for b in bands if len(b.get_paths()) == len(SKILLS) + 1]  # the skills, then the label
    expected = [*skill_colours, rgb01("along the wall", SKILLS)]
    assert [colours(b, face=True) for b in legend] == [[tuple(np.round(c, 6)) for c in expected]]


def test_curves_and_frames_are_drawn_in_their_panels() -> None:
    analysis = make_analysis()
    figure = report_figure(analysis)
    png = figure.png()
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    height = pixels.shape[0]
    for panel in figure.panels[:-1]:
        top, bottom = round((1 - panel.y1) * height), round((1 - panel.y0) * height)
        left, right = round(panel.x0 * pixels.shape[1]), round(panel.x1 * pixels.shape[1])
        inside = pixels[top + 3 : bottom - 3, left + 3 : right - 3]
        assert (np.abs(inside - 255).sum(axis=2) > 120).mean() > 0.01  # curves inside the frame
        frame_row = pixels[top - 1 : top + 2, left + 10 : right - 10].min(axis=0)
        assert (frame_row.sum(axis=1) < 200).mean() > 0.9  # a dark frame line along the top


def test_figure_bytes_do_not_depend_on_what_was_drawn_before() -> None:
    analysis = make_analysis()
    first = report_figure(analysis).png()
    other = make_analysis(log="other.csv", skills=("A", "B", "C", "D", "E"))
    report_figure(other, truth=(TruthReading("skills", other.segments),)).png()  # another size
    assert report_figure(analysis).png() == first
    in_thread: list[bytes] = []
    worker = threading.Thread(target=lambda: in_thread.append(report_figure(analysis).png()))
    worker.start()
    worker.join()
    assert in_thread == [first]


def test_png_encoder_round_trips_rgb_and_rgba() -> None:
    rng = np.random.default_rng(3)
    opaque = rng.integers(0, 256, (17, 23, 4), dtype=np.uint8)
    opaque[..., 3] = 255
    png = encode_png(opaque)
    decoded = Image.open(io.BytesIO(png))
    assert decoded.mode == "RGB" and np.array_equal(np.asarray(decoded), opaque[..., :3])
    translucent = opaque.copy()
    translucent[0, 0, 3] = 7
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(encode_png(translucent)))), translucent)
    assert b"Software" not in png and b"tIME" not in png
    with pytest.raises(ValueError, match="uint8"):
        encode_png(opaque.astype(np.float32))


def test_long_curves_keep_what_each_pixel_column_shows() -> None:
    from brec_inspect.reports.panels import column_extremes

    rng = np.random.default_rng(5)
    t = np.sort(rng.uniform(0.0, 100.0, 20_000))
    values = np.cumsum(rng.normal(size=(len(t), 3)), axis=0)
    columns = 500
    times, kept = column_extremes(t, values, columns)
    assert len(times) == len(kept) <= 4 * columns and np.all(np.diff(times) >= 0)

    def column_of(x: np.ndarray) -> np.ndarray:
        return np.minimum(((x - t[0]) / (t[-1] - t[0]) * columns).astype(int), columns - 1)

    column, kept_column = column_of(t), column_of(times)
    for c in rng.choice(columns, 25, replace=False):
        inside = values[column == c]
        shown = kept[kept_column == c]
        np.testing.assert_array_equal(shown.min(axis=0), inside.min(axis=0))
        np.testing.assert_array_equal(shown.max(axis=0), inside.max(axis=0))
    assert kept[0].tolist() == values[0].tolist() and kept[-1].tolist() == values[-1].tolist()
    short_t, short = column_extremes(t[:1000], values[:1000], columns)
    assert np.array_equal(short_t, t[:1000]) and np.array_equal(short, values[:1000])  # few: all kept


def _pixels(renderer_class, texts) -> np.ndarray:
    from matplotlib.font_manager import FontProperties

    renderer = renderer_class(320, 120, 100)
    gc = renderer.new_gc()
    gc.set_foreground((0.2, 0.1, 0.6))
    for x, y, text, size, angle in texts:
        renderer.draw_text(gc, x, y, text, FontProperties(size=size), angle)
    return np.asarray(renderer.buffer_rgba()).copy()


def test_kept_glyphs_draw_exactly_what_matplotlib_draws() -> None:
    from matplotlib.backends.backend_agg import RendererAgg

    from brec_inspect.reports.glyphs import CachedTextRenderer

    rng = np.random.default_rng(11)
    strings = ["time [s]", "β-Comparison", "truth: FLW/FRW", "0.5", "Tür $5", "AVOID"]
    texts = [
        (float(rng.uniform(0, 200)), float(rng.uniform(20, 110)), strings[i % len(strings)],
         (6.5, 7.5, 9.0)[i % 3], 0.0)
        for i in range(40)
    ]  # fmt: skip
    texts += [(40.25, 60.5, "rotated", 8.0, 90.0)]  # drawn by matplotlib itself
    expected = _pixels(RendererAgg, texts)
    assert (expected[..., 3] > 0).sum() > 2000  # the texts were drawn at all
    for _ in range(2):  # the second time every layout and glyph comes from what the first kept
        np.testing.assert_array_equal(_pixels(CachedTextRenderer, texts), expected)
    moved = [(x + 0.3, y - 0.7, s, size, angle) for x, y, s, size, angle in texts]
    np.testing.assert_array_equal(_pixels(CachedTextRenderer, moved), _pixels(RendererAgg, moved))
    shifted = [(x - 0.45, y + 0.2, s + "!", size, angle) for x, y, s, size, angle in texts]  # new glyphs
    drawn: list[np.ndarray] = []
    threads = [threading.Thread(target=lambda: drawn.append(_pixels(CachedTextRenderer, shifted)))
               for _ in range(3)]  # fmt: skip
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(drawn) == 3
    for pixels in drawn:  # rendered at once in three threads, each with its own font objects
        np.testing.assert_array_equal(pixels, _pixels(RendererAgg, shifted))


def test_kept_glyphs_step_aside_where_they_would_not_draw_matplotlibs_pixels(monkeypatch) -> None:
    """A matplotlib whose internals render glyphs otherwise is caught by the probe: every text is then
    drawn by matplotlib itself."""
    from matplotlib.backends.backend_agg import RendererAgg

    from brec_inspect.reports import glyphs

    assert glyphs._glyphs_agree()  # this matplotlib: the kept glyphs are exact
    real_render = glyphs._render

    def off_by_one(*args):
        buffer, left, top = real_render(*args)
        return buffer, left + 1, top

    monkeypatch.setattr(glyphs, "_render", off_by_one)
    monkeypatch.setattr(glyphs, "_bitmaps", {})
    glyphs._glyphs_agree.cache_clear()
    try:
        assert not glyphs._glyphs_agree()
        texts = [(12.3, 40.6, "β-Comparison", 8.0, 0.0), (80.0, 90.0, "AVOID", 7.5, 0.0)]
        np.testing.assert_array_equal(_pixels(glyphs.CachedTextRenderer, texts), _pixels(RendererAgg, texts))
    finally:
        glyphs._glyphs_agree.cache_clear()
