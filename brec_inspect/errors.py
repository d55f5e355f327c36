"""The error types the CLI turns into one line and exit code 2."""

from __future__ import annotations


class BrecError(Exception):
    """Anything the user can fix: a bad file, a bad option, a mismatched library.

    The message is one line that says what is wrong and where (file, column, line, topic, time).
    """


class LogReadError(BrecError):
    """A log cannot be read or turned into an event stream."""


class LibraryError(BrecError):
    """A skill library cannot be read, is not safe, or does not fit the log."""


class LabelsError(BrecError):
    """A labels file or a label edit is invalid."""
