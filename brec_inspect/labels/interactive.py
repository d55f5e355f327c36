"""The interactive labeling session: a table of the segments and a prompt for short commands.

A plain read-a-line loop (with readline editing where Python has it) so it runs in any terminal, over
ssh, and under a test's pty. Edits stay in memory until `save`; leaving with unsaved edits asks first,
and end of input (Ctrl-D, a closed pipe) saves them rather than losing them.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass

from rich.console import Console

from brec_inspect.errors import LabelsError
from brec_inspect.labels.commands import EDIT_VERBS, USAGE, apply_edit, canonical_verb
from brec_inspect.labels.spans import LabelSet
from brec_inspect.labels.store import LabelsFile, save_labels, save_labels_as
from brec_inspect.labels.table import labels_table, plural, summary_line

PROMPT = "label> "

HELP = "\n".join(
    [
        "Segments are numbered from 1, as in the table; times are in seconds.",
        *(f"  {USAGE[verb]}" for verb in EDIT_VERBS),
        "  list                 show the table again",
        "  save [PATH]          write the labels (with PATH: to another file)",
        "  quit                 leave (asks if unsaved); quit! leaves without saving",
        "  ?                    this help",
        "Short forms: a r s m b d n u l w q.",
    ]
)

_LIST = ("list", "l", "ls", "table")
_SAVE = ("save", "w", "write")
_QUIT = ("quit", "q", "exit")
_FORCE_QUIT = ("quit!", "q!", "exit!")
_HELP = ("?", "help", "h")


@dataclass
class _Session:
    labels_file: LabelsFile
    labels: LabelSet
    console: Console
    saved: LabelSet  # what a save would not change: as loaded, as started, or as last saved

    @property
    def dirty(self) -> bool:
        return self.labels != self.saved

    def show(self) -> None:
        self.console.print(labels_table(self.labels, title=str(self.labels_file.log_path)))
        state = " [yellow](unsaved edits)[/yellow]" if self.dirty else ""
        self.console.print(
            f"{summary_line(self.labels)}{state}. Type ? for help.", markup=True, highlight=False
        )

    def save(self, path: str = "") -> bool:
        try:
            if path:
                self.labels_file = save_labels_as(self.labels_file, self.labels, path)
            else:
                self.labels_file = save_labels(self.labels_file, self.labels)
        except LabelsError as err:
            self.console.print(f"[red]not saved:[/red] {err}", highlight=False)
            if not path:
                self.console.print("Your edits are still here: `save OTHER_PATH` keeps them in another file.")
            return False
        self.saved = self.labels
        self.console.print(
            f"saved {plural(len(self.labels.labels), 'label')} to {self.labels_file.path}", highlight=False
        )
        return True


def run_session(
    labels_file: LabelsFile,
    console: Console | None = None,
    read_line: Callable[[str], str] = input,
    start: LabelSet | None = None,
) -> LabelsFile:
    """Run the session until quit; returns the labels file as it is on disk afterwards.

    `start` is the set to edit (e.g. fresh suggestions when the log has no labels yet); by default the
    labels the file holds.
    """
    console = console or Console(highlight=False)
    _enable_line_editing()
    labels = labels_file.labels if start is None else start
    # Fresh suggestions for a log without labels are nothing to save yet; anything else that differs
    # from the file (e.g. `--suggest`) is.
    saved = labels_file.labels if labels_file.exists else labels
    session = _Session(labels_file, labels, console, saved=saved)
    session.show()
    while True:
        try:
            line = read_line(PROMPT)
        except EOFError:
            console.print()
            if session.dirty:
                console.print("end of input: saving your edits")
                if not session.save():
                    raise LabelsError(f"{labels_file.path}: edits not saved (see above)") from None
            return session.labels_file
        except KeyboardInterrupt:
            console.print()
            line = "quit"
        word, _, argument = line.strip().partition(" ")
        if not word:
            continue
        if word.lower() in _HELP:
            console.print(HELP, highlight=False, markup=False)
        elif word.lower() in _LIST:
            session.show()
        elif word.lower() in _SAVE:
            session.save(argument.strip())
        elif word.lower() in _FORCE_QUIT:
            return session.labels_file
        elif word.lower() in _QUIT:
            if not session.dirty or _confirm_quit(session, read_line):
                return session.labels_file
        else:
            _edit(session, word, argument)


def _edit(session: _Session, word: str, argument: str) -> None:
    verb = canonical_verb(word)
    if verb not in EDIT_VERBS:
        session.console.print(f"[red]unknown command[/red] {word!r}: type ? for help", highlight=False)
        return
    try:
        changed = apply_edit(session.labels, verb, argument)
    except LabelsError as err:
        session.console.print(f"[red]refused:[/red] {err} (nothing changed)", highlight=False)
        return
    if changed is session.labels:
        session.console.print("nothing to change")
        return
    session.labels = changed
    session.show()


def _confirm_quit(session: _Session, read_line: Callable[[str], str]) -> bool:
    """Ask what to do with unsaved edits; True means leave now."""
    while True:
        try:
            answer = read_line(f"save your edits to {session.labels_file.path} first? [y]es/[n]o/[c]ancel: ")
        except (EOFError, KeyboardInterrupt):
            answer = "c"
        answer = answer.strip().lower()[:1]
        if answer == "y":
            return session.save()
        if answer == "n":
            return True
        if answer == "c":
            return False


def _enable_line_editing() -> None:
    """Arrow keys and history at the prompt, where Python has readline."""
    with contextlib.suppress(ImportError):
        import readline  # noqa: F401
