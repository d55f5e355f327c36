"""Per true skill: how its frames read where nothing is in sight and where something is.

On a quiet frame (every sensor at the library's rest level, `brec_inspect.segmentation.quiet`) the
sensors carry nothing; the recognizers can tell the skills apart only by how the robot moves. A wall
follower whose wall lies beyond its sensors' reach, a corridor wider than they see across, the open floor
between two cones all look alike there. This table splits each true skill's frames into quiet and in sight,
so a benchmark shows how much of its error lies where the sensors saw nothing (docs/experiments.md,
"Where nothing is in sight").
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable

from rich.table import Table

UNCOVERED = "(uncovered)"


def quiet_confusion(true: Iterable[str], found: Iterable[str], quiet: Iterable[bool]) -> Counter:
    """(true skill, found skill, quiet) → frames, from one log's labels of the same frames."""
    return Counter((str(t), str(f), bool(q)) for t, f, q in zip(true, found, quiet, strict=True))


def quiet_table(confusion: Counter, title: str) -> Table:
    """One row per true skill: its frames, the share of them that are quiet, the share read right on
    quiet frames (and what the commonest other reading there is) and on the frames with something in
    sight."""
    table = Table(title=title, title_justify="left")
    for col in ("skill", "frames", "quiet", "right when quiet", "quiet read as", "right in sight"):
        table.add_column(col, justify="left" if col in ("skill", "quiet read as") else "right")
    for skill in sorted({t for t, _, _ in confusion}):
        quiet = Counter({f: n for (t, f, q), n in confusion.items() if t == skill and q})
        seen = Counter({f: n for (t, f, q), n in confusion.items() if t == skill and not q})
        n_quiet, n_seen = sum(quiet.values()), sum(seen.values())
        others = sorted(((n, f or UNCOVERED) for f, n in quiet.items() if f != skill), reverse=True)[:2]
        table.add_row(
            skill,
            str(n_quiet + n_seen),
            f"{n_quiet / max(n_quiet + n_seen, 1):.2f}",
            f"{quiet[skill] / n_quiet:.2f}" if n_quiet else "–",
            ", ".join(f"{f} {n / n_quiet:.2f}" for n, f in others),
            f"{seen[skill] / n_seen:.2f}" if n_seen else "–",
        )
    right = sum(n for (t, f, _), n in confusion.items() if t == f)
    wrong_quiet = sum(n for (t, f, q), n in confusion.items() if t != f and q)
    wrong = sum(confusion.values()) - right
    table.caption = f"quiet frames hold {wrong_quiet / max(wrong, 1):.0%} of the {wrong} frames read wrong"
    return table
