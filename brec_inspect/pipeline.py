"""One pipeline from a log file to an Analysis: read the log, read the user's labels, load the skill library,
analyse. Every command, the batch reports, the labeller, the paper figures and the Python API call
`analyse_log`, so an option (the import options, `max_gap_s`, the library's description) means the same
thing everywhere.

Progress is reported through `progress(stage)`, a context manager per stage ("Reading the log", ...):
the CLI shows it on a terminal, everything else passes nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from brec_inspect.analysis import DEFAULT_METHOD, analyse, load_library
from brec_inspect.errors import BrecError, LabelsError, LibraryError
from brec_inspect.importers import ImportOptions, load_log
from brec_inspect.results import Analysis, LibrarySummary, Segment
from brec_inspect.stream import EventStream

if TYPE_CHECKING:  # the library pulls in the recognizers (numba)
    from brec_inspect.interpretations import InterpretationParams
    from brec_inspect.models.library import SkillLibrary
    from brec_inspect.segmentation import SegmentationParams

READING = "Reading the log"
"""The first stage; the others are "Loading the skill library" and "Scoring the skills and segmenting"."""

Progress = Callable[[str], AbstractContextManager[object]]
"""`with progress("scoring"): ...` around each stage of the pipeline."""

DEFAULT_LIBRARY = "(default library)"
"""How the library shipped in the package is named in summaries, JSON and reports."""


def no_progress(stage: str) -> AbstractContextManager[object]:
    """The silent `Progress`: for the API, the tests and worker processes."""
    return nullcontext()


@dataclass(frozen=True)
class UserLabels:
    """The user's labelled segments of a log (None: the log has no labels file) and what to tell the user
    about them (a labels file made on another version of the log, or one that cannot be read)."""

    segments: tuple[Segment, ...] | None = None
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class LogAnalysis:
    """What the pipeline gives a command: the analysis (with the user's labels applied to its segments),
    the stream as the log holds it (its own clock and units), and the labels themselves."""

    analysis: Analysis
    stream: EventStream
    labels: UserLabels


def read_user_labels(
    log: str | Path, labels_path: str | Path | None = None, strict: bool = True
) -> UserLabels:
    """The one place labels are read for an analysis: LOG.labels.json beside the log, or `labels_path`.

    Args:
        strict: a labels file that cannot be read is an error (the commands); otherwise it becomes a note
            (the batch reports, where one log's labels must not stop the batch).
    Raises:
        BrecError: `labels_path` does not exist.
        LabelsError: (strict) the labels file cannot be read, or its labels belong to another version of
            the log (they are refused until `brec-inspect label LOG --relabel` binds them to it).
    """
    from brec_inspect.labels.store import open_labels

    if labels_path is not None and not Path(labels_path).is_file():
        raise BrecError(f"labels file {labels_path}: no such file")
    try:
        labels_file = open_labels(log, labels_path)
    except LabelsError as err:
        if strict:
            raise
        return UserLabels(notes=(f"labels not shown: {_one_line(str(err))}",))
    if not labels_file.exists:
        return UserLabels()
    note = labels_file.log_warning()
    if note:  # labels of another version of the log are never applied
        if strict:
            raise LabelsError(note)
        return UserLabels(notes=(_one_line(note),))
    return UserLabels(labels_file.labels.labeled_segments())


def resolve_library(skills: str | Path | SkillLibrary | None) -> tuple[SkillLibrary, str]:
    """The library to analyse with and how summaries name it: a `.brec` path as the user gave it, a
    loaded library ("" = not from a file), or None for the library shipped in the package.

    Raises:
        LibraryError: the file is missing, unsafe or not a library.
    """
    if skills is None:
        return load_library(None), DEFAULT_LIBRARY
    if isinstance(skills, str | Path):
        return load_library(skills), str(skills)
    return skills, ""


def analyse_log(
    log: str | Path,
    options: ImportOptions | None = None,
    library: str | Path | SkillLibrary | None = None,
    *,
    method: str = DEFAULT_METHOD,
    device: str = "cpu",
    params: SegmentationParams | None = None,
    search: InterpretationParams | None = None,
    labels: str | Path | None = None,
    read_labels: bool = True,
    strict_labels: bool = True,
    library_name: str | None = None,
    allow_unfit: bool = False,
    progress: Progress = no_progress,
) -> LogAnalysis:
    """Read a log and analyse it against a skill library.

    Args:
        options: how to read the log (channels, rate, `max_gap_s`); default ImportOptions(); channels it
            does not name are the ones the log's labels file remembers (`label --sensors/--actions`).
        library: a `.brec` path, a loaded SkillLibrary, or None (the library shipped in the package).
        method, device, params, search: as `brec_inspect.analysis.analyse`.
        labels, read_labels, strict_labels: the user's labels (`read_user_labels`); read_labels=False
            reads none (the labeller, which edits them itself).
        library_name: how summaries name the library, where the caller knows better (a cached library).
        allow_unfit: a log whose channels the library does not fit gives an analysis without activity
            (`unscored_analysis`) instead of an error: the viewer and the reports still show such a log.
    Raises:
        BrecError: the log, the labels or the library cannot be read, or they do not fit each other.
    """
    options = options or ImportOptions()
    if read_labels:  # the channels the log was labelled with, unless the options name them
        from brec_inspect.labels.store import labelled_import_options

        try:
            options = labelled_import_options(log, options, labels)
        except LabelsError:
            if strict_labels:
                raise
    with progress(READING):
        stream = load_log(log, options)
    user_labels = read_user_labels(log, labels, strict_labels) if read_labels else UserLabels()
    with progress("Loading the skill library"):
        skill_library, name = resolve_library(library)
    if allow_unfit:
        try:
            skill_library.check_compatible(stream)
        except LibraryError as err:
            return LogAnalysis(unscored_analysis(log, stream, library_name or name, err), stream, user_labels)
    with progress("Scoring the skills and segmenting"):
        analysis = analyse(
            stream, skill_library, method=method, device=device, library_path=library_name or name,
            params=params, search=search, max_gap_s=options.max_gap_s,
        )  # fmt: skip
    if user_labels.segments:
        analysis = analysis.with_labels(user_labels.segments)
    return LogAnalysis(analysis, stream, user_labels)


def unscored_analysis(log: str | Path, stream: EventStream, library_name: str, why: Exception) -> Analysis:
    """The log alone (sensors, actions, path), for a log that the skill library does not fit: it still
    opens, with one note saying why there is no activity and how to teach brec-inspect its skills."""
    note = (
        f"no activity panels, because {why}; to teach brec-inspect this robot's skills: "
        "brec-inspect train -o mine.brec SKILL=LOG ... and open the log with --skills mine.brec"
    )
    return Analysis(
        log=str(log), stream=stream, skills=(), activity={}, segmenting_method="", interpretations=(),
        library=LibrarySummary(library_name, ()), warnings=(note,),
    )  # fmt: skip


def _one_line(text: str) -> str:
    return " ".join(text.split())
