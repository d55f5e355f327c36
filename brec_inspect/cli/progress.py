"""Progress bars on stderr for the commands that train a skill library (the library itself draws nothing)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from brec_inspect.models.base import TrainingProgress


@contextmanager
def training_bars(enabled: bool = True) -> Iterator[TrainingProgress | None]:
    """Yields a `TrainingProgress` that draws one rich bar per training stage, or None when disabled."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TaskID, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=Console(stderr=True), transient=False,
    ) as bars:  # fmt: skip
        tasks: dict[str, TaskID] = {}

        def update(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = bars.add_task(stage, total=total)
            bars.update(tasks[stage], completed=done, total=total)

        yield update
