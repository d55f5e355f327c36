"""One colour per skill, the same in every viewer panel and every report page."""

from __future__ import annotations

from collections.abc import Sequence

from brec_inspect.results import UNKNOWN_SKILL

# Colour-blind-safe (Okabe–Ito) first for the paper's five skills, then Tableau for users' own skills.
_FIXED: dict[str, tuple[int, int, int]] = {
    "FLW": (0, 114, 178),  # blue
    "FRW": (213, 94, 0),  # vermillion
    "AVOID": (0, 158, 115),  # bluish green
    "CORRIDOR": (204, 121, 167),  # reddish purple
    "SLALOM": (230, 159, 0),  # orange
    UNKNOWN_SKILL: (150, 150, 150),  # grey
}
_PALETTE: tuple[tuple[int, int, int], ...] = (
    (86, 180, 233), (240, 228, 66), (148, 103, 189), (140, 86, 75), (23, 190, 207),
    (188, 189, 34), (227, 119, 194), (44, 160, 44), (214, 39, 40), (31, 119, 180),
)  # fmt: skip


def skill_color(skill: str, skills: Sequence[str] = ()) -> tuple[int, int, int]:
    """RGB 0–255 for `skill`. Unnamed skills take palette colours in the order of `skills` (the library's
    order), so the same library always gives the same colours; a skill outside it falls back to a hash."""
    if skill in _FIXED:
        return _FIXED[skill]
    others = [s for s in skills if s not in _FIXED]
    if skill in others:
        return _PALETTE[others.index(skill) % len(_PALETTE)]
    return _PALETTE[sum(skill.encode()) % len(_PALETTE)]


def skill_color_hex(skill: str, skills: Sequence[str] = ()) -> str:
    r, g, b = skill_color(skill, skills)
    return f"#{r:02x}{g:02x}{b:02x}"
