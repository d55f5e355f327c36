"""Checks of values read from JSON files the user or someone else wrote (a library's manifest, its
calibration): one rule for what counts as a number, wherever such a file is read."""

from __future__ import annotations

import math


def is_finite_number(value: object) -> bool:
    """A JSON number that is finite: an int or a float, not a bool (which Python counts as an int), not
    NaN or ±inf (which Python's json reads from `NaN` and `Infinity`)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
