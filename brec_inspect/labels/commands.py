"""The short edit commands users type (`rename 2=door`, `split 3@12.5`, `merge 4-5`), for the interactive
session and the command-line options alike, so both take exactly the same words."""

from __future__ import annotations

import re

from brec_inspect.errors import LabelsError
from brec_inspect.labels import edits
from brec_inspect.labels.spans import LabelSet

EDIT_VERBS = ("accept", "rename", "split", "merge", "move", "delete", "note", "undo")

ALIASES = {
    "a": "accept",
    "r": "rename",
    "name": "rename",
    "s": "split",
    "m": "merge",
    "b": "move",
    "move-boundary": "move",
    "boundary": "move",
    "d": "delete",
    "del": "delete",
    "rm": "delete",
    "n": "note",
    "u": "undo",
}

USAGE = {
    "accept": "accept [N ...|all]   name suggestions after their skill (default: all)",
    "rename": "rename N=NAME        give segment N your own name (or: rename N NAME)",
    "split": "split N@SECONDS      cut segment N in two at that time (or: split N S)",
    "merge": "merge A-B            join neighbours A to B (merge A: A with A+1)",
    "move": "move N@SECONDS       move the boundary after segment N to that time",
    "delete": "delete N             remove segment N (that stretch is then unlabeled)",
    "note": "note N=TEXT          attach a note to segment N (note N= clears it)",
    "undo": "undo                 take back the last edit (also after a restart)",
}
"""One line each, under 80 characters with the indent, so `?` reads well in any terminal."""

_INT = r"\s*(\d+)\s*"
_NUMBER = r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*s?\s*"


def canonical_verb(word: str) -> str:
    """The edit a typed word means ("r" -> "rename"), or the word itself when it is no alias."""
    word = word.strip().lower()
    return ALIASES.get(word, word)


def apply_edit(labels: LabelSet, verb: str, argument: str = "") -> LabelSet:
    """Apply one edit as typed; raises LabelsError (nothing changed) for bad words or refused edits."""
    verb = canonical_verb(verb)
    argument = argument.strip()
    if verb == "accept":
        if argument.lower() in ("", "all"):
            return edits.accept(labels)
        return edits.accept(labels, [_int(word, verb) for word in re.split(r"[\s,]+", argument)])
    if verb == "rename":
        number, name = _assignment(argument, verb)
        return edits.rename(labels, number, name)
    if verb == "note":
        number, text = _assignment(argument, verb, allow_empty=True)
        return edits.set_note(labels, number, text)
    if verb in ("split", "move"):
        number, at_s = _at(argument, verb)
        edit = edits.split if verb == "split" else edits.move_boundary
        return edit(labels, number, at_s)
    if verb == "merge":
        first, last = _range(argument, verb)
        return edits.merge(labels, first, last)
    if verb == "delete":
        return edits.delete(labels, _int(argument, verb))
    if verb == "undo":
        if argument:
            raise LabelsError(f"undo takes no argument, got {argument!r}")
        return edits.undo(labels)
    raise LabelsError(f"unknown edit {verb!r}; the edits are {', '.join(EDIT_VERBS)}")


def _usage(verb: str) -> str:
    return USAGE[verb].split("  ")[0].strip()


def _int(text: str, verb: str) -> int:
    match = re.fullmatch(_INT, text)
    if not match:
        raise LabelsError(f"{verb} takes a segment number, got {text!r} (usage: {_usage(verb)})")
    return int(match.group(1))


def _assignment(text: str, verb: str, allow_empty: bool = False) -> tuple[int, str]:
    match = re.fullmatch(r"\s*(\d+)\s*(?:(?:=|\s)(.*))?", text, flags=re.DOTALL)
    if not match:
        raise LabelsError(f"{verb} takes N=TEXT, got {text!r} (usage: {_usage(verb)})")
    value = (match.group(2) or "").strip()
    if not value and not allow_empty:
        raise LabelsError("a label name cannot be empty")
    return int(match.group(1)), value


def _at(text: str, verb: str) -> tuple[int, float]:
    match = re.fullmatch(_INT + r"(?:@|\s)" + _NUMBER, text)
    if not match:
        raise LabelsError(f"{verb} takes N@SECONDS, got {text!r} (usage: {_usage(verb)})")
    return int(match.group(1)), float(match.group(2))


def _range(text: str, verb: str) -> tuple[int, int | None]:
    match = re.fullmatch(_INT + r"(?:(?:-|\s|,)" + _INT + r")?", text)
    if not match:
        raise LabelsError(f"{verb} takes A-B, got {text!r} (usage: {_usage(verb)})")
    return int(match.group(1)), None if match.group(2) is None else int(match.group(2))
