"""The recognizers' names as the reports show them, without matplotlib: the pages and the index need the
titles, and the process that writes the index of a parallel batch never draws a figure."""

from __future__ import annotations

from brec_inspect.models import registry
from brec_inspect.segmentation.combine import COMBINED

METHOD_TITLES: dict[str, str] = {**registry.TITLES, COMBINED: COMBINED}
"""The paper's names for the recognizers, as panel titles."""

METHOD_ORDER: tuple[str, ...] = (*registry.NAMES, COMBINED)
"""The recognizers in the paper's order, then the combination."""
