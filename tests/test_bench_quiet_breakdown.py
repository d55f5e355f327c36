"""The benchmarks' split of each true skill's frames into quiet ones and ones with something in sight
(bench/quiet_breakdown.py)."""

from rich.console import Console

from bench.quiet_breakdown import quiet_confusion, quiet_table


def rendered(table) -> str:
    console = Console(record=True, width=200)
    console.print(table)
    return console.export_text()


def row(text: str, skill: str) -> list[str]:
    """The cells of `skill`'s row of a rendered table."""
    line = next(line for line in text.splitlines() if line.startswith(f"│ {skill} "))
    return [cell.strip() for cell in line.split("│")[1:-1]]


def test_each_skill_is_split_into_its_quiet_frames_and_the_others() -> None:
    true = ["FLW"] * 20 + ["SLALOM"] * 4
    found = ["FLW"] * 6 + ["SLALOM"] * 4 + ["FLW"] * 9 + ["FRW"] + ["SLALOM"] * 4
    quiet = [True] * 10 + [False] * 10 + [True] * 4
    confusion = quiet_confusion(true, found, quiet)
    assert confusion[("FLW", "SLALOM", True)] == 4 and confusion[("FLW", "FRW", False)] == 1
    text = rendered(quiet_table(confusion, "t"))
    assert row(text, "FLW") == ["FLW", "20", "0.50", "0.60", "SLALOM 0.40", "0.90"]
    assert row(text, "SLALOM") == ["SLALOM", "4", "1.00", "1.00", "", "–"]  # never in sight: no share to give
    assert "quiet frames hold 80% of the 5 frames read wrong" in text


def test_uncovered_frames_are_named_and_a_log_without_quiet_frames_reads_all_in_sight() -> None:
    confusion = quiet_confusion(["AVOID"] * 4, ["", "", "AVOID", "AVOID"], [True, True, False, False])
    assert "(uncovered) 1.00" in rendered(quiet_table(confusion, "t"))
    text = rendered(quiet_table(quiet_confusion(["FRW"] * 3, ["FRW"] * 3, [False] * 3), "t"))
    assert row(text, "FRW") == ["FRW", "3", "0.00", "–", "", "1.00"]
