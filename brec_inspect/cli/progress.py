"""What a long command is doing, shown on a terminal: a spinner while a step runs, a line once it is done,
and bars for the stages of training a skill library.

A step that took a second or more leaves one line on stderr (`  scoring and segmenting: 3.2 s`), so a user
sees where the time went; shorter steps leave nothing. Where stderr is not a terminal (a pipe, a file, CI),
nothing is shown at all, so scripts and JSON on stdout stay clean.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from contextlib import contextmanager

from rich.console import Console

from brec_inspect.models.base import TrainingProgress

SHOWN_AFTER_S = 1.0
"""Steps at least this long leave a line."""


class Progress:
    """The steps of one command; `with progress.step("Reading the log"): ...` around each slow part."""

    def __init__(self, console: Console | None = None, enabled: bool | None = None) -> None:
        self.console = console or Console(stderr=True, highlight=False)
        self.enabled = self.console.is_terminal if enabled is None else enabled

    @contextlib.contextmanager
    def step(self, what: str) -> Iterator[None]:
        """Show `what` while the block runs; afterwards, its time where it took SHOWN_AFTER_S or more."""
        if not self.enabled:
            yield
            return
        started = time.monotonic()
        with self.console.status(f"{what}…", spinner="dots"):
            yield
        elapsed = time.monotonic() - started
        if elapsed >= SHOWN_AFTER_S:
            self.console.print(f"  {what}: {elapsed:.1f} s", style="dim", markup=False, highlight=False)


def terminal_progress() -> Progress:
    """Progress on stderr, shown only where stderr is a terminal."""
    return Progress()


@contextmanager
def training_bars(enabled: bool = True) -> Iterator[TrainingProgress | None]:
    """Yields a `TrainingProgress` that draws one rich bar per training stage, or None when disabled."""
    if not enabled:
        yield None
        return
    from rich.progress import BarColumn, MofNCompleteColumn, TaskID, TextColumn, TimeElapsedColumn
    from rich.progress import Progress as Bars

    with Bars(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=Console(stderr=True), transient=False,
    ) as bars:  # fmt: skip
        tasks: dict[str, TaskID] = {}

        def update(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = bars.add_task(stage, total=total)
            bars.update(tasks[stage], completed=done, total=total)

        yield update
