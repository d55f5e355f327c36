"""The viewer's layout reads at 1280 × 800: its structure, and the pixels each panel gets at that size.

The heights are worked out from the blueprint's own row shares over the ~764 px that Rerun leaves for
panels in an 800 px window (below its top bar; the time panel is hidden); the browser test looks at the
same layout in a real viewer.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from test_viewer import make_analysis

from brec_inspect.results import Interpretation, Segment

rr = pytest.importorskip("rerun")

from brec_inspect.views import blueprint as bp  # noqa: E402
from brec_inspect.views import rerun_recording as recording  # noqa: E402

PANELS_PX_AT_800 = 764  # measured: 800 px less the 36 px top bar


def _analysis(n_interpretations: int = 5, pose: bool = True):
    """Like the sample L-demonstration: eight sensors, five readings, labels, quiet frames."""
    import numpy as np

    analysis = make_analysis(pose=pose)
    end = analysis.segments[-1].end_s
    extra = tuple(
        Interpretation(0.6 - k / 20, (Segment(0.0, 10 + k, "FLW", 0.5), Segment(10 + k, end, "SLALOM", 0.4)),
                       f"alternative {k}")
        for k in range(n_interpretations - len(analysis.interpretations))
    )  # fmt: skip
    quiet = np.zeros(len(analysis.time_s), dtype=bool)
    quiet[140:150] = True
    return replace(analysis, interpretations=analysis.interpretations + extra, quiet=quiet)


def _heights(container, total_px: float) -> list[tuple[object, float]]:
    shares = list(container.row_shares)
    return [
        (view, total_px * share / sum(shares)) for view, share in zip(container.contents, shares, strict=True)
    ]


def test_two_columns_timeline_left_and_the_rest_right() -> None:
    analysis = _analysis()
    root = bp.build_blueprint(analysis, has_labels=True).root_container
    assert root.kind == rr.blueprint.components.ContainerKind.Horizontal
    wide, narrow = root.contents
    assert root.column_shares[0] >= 0.65  # the timeline gets most of the width
    assert [getattr(v, "name", None) for v in wide.contents] == [
        "Sensors", "Wheel speeds (actions)", "Activity levels",
        "Segments: suggested, your labels, where nothing is in sight",
    ]  # fmt: skip
    tabs = wide.contents[2]
    assert tabs.kind == rr.blueprint.components.ContainerKind.Tabs and tabs.active_tab == 0
    assert [v.name for v in tabs.contents] == [
        "Activity: combined (segments)", "Activity: β-Comparison", "Activity: AANN-Comparison",
        "Activity: S-Comparison",
    ]  # fmt: skip
    assert list(wide.contents[3].contents) == ["/segments/1_suggested", recording.LABELS, recording.QUIET]
    assert [v.name for v in narrow.contents] == [
        "Robot path, coloured by suggested skill", "Alternative readings, best first", "Segmentation points",
        "Summary",
    ]  # fmt: skip
    assert list(narrow.contents[1].contents) == recording.lane_entities(analysis)[1:]


def test_the_segmenting_recognizer_is_the_open_tab() -> None:
    analysis = replace(_analysis(), segmenting_method="aann")
    tabs = bp.build_blueprint(analysis).root_container.contents[0].contents[2]
    assert tabs.active_tab == 0 and tabs.contents[0].name == "Activity: AANN-Comparison (segments)"


@pytest.mark.parametrize("pose", [True, False])
def test_every_panel_has_the_pixels_it_needs_at_1280x800(pose: bool) -> None:
    """The sample L-demonstration as `make demo` opens it: eight sensors, five readings, quiet frames."""
    analysis = _analysis(pose=pose)
    wide, narrow = bp.build_blueprint(analysis).root_container.contents
    heights = dict((getattr(v, "name", None), px) for v, px in _heights(wide, PANELS_PX_AT_800))

    # A plot's legend shows every series: one row of ~23 px each, within ~80 % of the plot's height.
    def legend_fits(px: float, n_series: int) -> bool:
        plot_px = px - bp.TITLE_PX - 20  # the title bar, the time axis's labels
        return bp.LEGEND_ROW_PX * n_series <= bp.LEGEND_SHARE * plot_px

    assert legend_fits(heights["Sensors"], 8), heights
    assert legend_fits(heights["Wheel speeds (actions)"], 2), heights
    assert legend_fits(heights["Activity levels"], len(analysis.skills) + 1), heights
    lanes = heights["Segments: suggested, where nothing is in sight"]
    assert lanes >= bp.TITLE_PX + bp.LANES_AXIS_PX + 2 * bp.LANE_PX - 1
    side = dict((v.name, px) for v, px in _heights(narrow, PANELS_PX_AT_800))
    assert side["Alternative readings, best first"] >= bp.TITLE_PX + bp.LANES_AXIS_PX + 4 * bp.LANE_PX - 1
    assert side["Segmentation points"] >= bp.TITLE_PX + bp.POINTS_HEADER_PX + 2 * bp.TEXT_ROW_PX - 1  # both
    assert side["Summary"] >= bp.TITLE_PX + 5 * bp.TEXT_ROW_PX


def test_legends_sit_in_a_strip_after_the_log_end() -> None:
    analysis = _analysis()
    margin = bp.legend_margin_s(analysis)
    # "segmentation point", the widest legend entry here, at ~7 px a character, of an 840 px plot.
    assert margin >= analysis.stream.duration_s * (7 * len(recording.POINT_SERIES) + 20) / bp.PLOT_WIDTH_PX
    assert margin <= 0.6 * analysis.stream.duration_s


def test_a_log_without_activity_or_segments_still_lays_out() -> None:
    analysis = replace(_analysis(pose=False), interpretations=(), activity={}, quiet=None)
    wide, narrow = bp.build_blueprint(analysis).root_container.contents
    assert [v.name for v in wide.contents] == ["Sensors", "Wheel speeds (actions)"]
    assert [v.name for v in narrow.contents] == ["Summary"]


def test_with_labels_every_lane_still_has_its_room_at_1280x800() -> None:
    analysis = _analysis()
    wide, _ = bp.build_blueprint(analysis, has_labels=True).root_container.contents
    heights = dict((getattr(v, "name", None), px) for v, px in _heights(wide, PANELS_PX_AT_800))
    lanes = heights["Segments: suggested, your labels, where nothing is in sight"]
    assert lanes >= bp.TITLE_PX + bp.LANES_AXIS_PX + 3 * bp.LANE_PX - 1
    assert min(heights.values()) >= 100, heights
