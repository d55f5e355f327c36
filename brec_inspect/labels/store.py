"""The labels file: a JSON sidecar beside the log (`LOG.labels.json`) that must never lose a label.

It holds a schema version, the log it belongs to (path and sha256), the spans in time order and a short
undo history, written with sorted keys and indentation so that it reads and diffs well. Saving goes
through a temporary file, flush and rename (the previous version kept as `.bak`), refuses to overwrite a
file that changed on disk since it was loaded (two editors). The labels are bound to the log's sha256:
labels of another version of the log are refused (read, applied or saved) until the user rebinds them
(`brec-inspect label LOG --relabel`, or yes in the interactive labeller), and until then the file keeps the
hash it was made on.

A labels file is data from anywhere: it is read with bounds (size, nesting, integer digits, times), so a
hostile one ends in a one-line LabelsError.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from brec_inspect.errors import LabelsError
from brec_inspect.fileio import atomic_write_text, sha256_of
from brec_inspect.importers.base import ImportOptions
from brec_inspect.labels.spans import Edit, LabelSet, Span, check_spans
from brec_inspect.results import Segment

SCHEMA = "brec-inspect/labels"
SCHEMA_VERSION = 1
SUFFIX = ".labels.json"
MAX_FILE_BYTES = 64 << 20
"""A labels file larger than this is refused (a log with 100,000 labeled segments needs about 15 MB)."""
MAX_RATE_HZ = 1e6
"""The highest `--rate` a labels file may remember."""
MAX_INTEGER_DIGITS = 20
"""Integers in a labels file have at most this many digits (version numbers, times in whole seconds)."""


@dataclass(frozen=True)
class LogIdentity:
    """Which log a labels file belongs to. `path` is relative to the labels file's folder when it can be,
    so a folder of logs and labels can be moved or shared as a whole. `sensors` / `actions`: the channels
    the log was labelled with (`label --sensors/--actions`, as given), so that training and calibration
    read it the same way without a skill library to say which channels a robot has (None: auto-detect).
    `rate_hz`: the `--rate` it was labelled with (the clock of a CSV without a time column, in which the
    labels' seconds are counted; None: the log's own clock)."""

    path: str
    sha256: str
    sensors: tuple[str, ...] | None = None
    actions: tuple[str, ...] | None = None
    rate_hz: float | None = None


@dataclass(frozen=True)
class LabelsFile:
    """A labels file as loaded: where it is, the log, the labels, and what was on disk when it was read.

    `loaded_digest` is the sha256 of the file's bytes when it was read (None: there was no file), so a
    save can tell whether someone else wrote it in the meantime. `stored_log` is what the file says about
    the log; `log` is the log as it is now.
    """

    path: Path
    log_path: Path
    log: LogIdentity
    labels: LabelSet
    stored_log: LogIdentity | None = None
    loaded_digest: str | None = None

    @property
    def exists(self) -> bool:
        return self.loaded_digest is not None

    @property
    def log_changed(self) -> bool:
        return self.stored_log is not None and self.stored_log.sha256 != self.log.sha256

    def log_warning(self) -> str | None:
        """One line saying why these labels are not applied: the log is not the one that was labeled (its
        content changed, or it is missing). None when the labels belong to the log."""
        if not self.log_changed:
            return None
        assert self.stored_log is not None
        if not self.log.sha256:
            return f"{self.log_path}: the log these labels belong to ({self.path}) is not there"
        return (
            f"{self.log_path}: the log has changed since it was labeled (sha256 {self.log.sha256[:12]}… "
            f"differs from {self.stored_log.sha256[:12]}… in {self.path}); labels not applied: check they "
            f"still fit, then bind them to the log as it is now with `brec-inspect label {self.log_path} "
            "--relabel`"
        )

    def check_bound(self) -> None:
        """Raises LabelsError (the one line of `log_warning`) when the labels belong to another log."""
        message = self.log_warning()
        if message:
            raise LabelsError(message)


def relabel(labels_file: LabelsFile) -> LabelsFile:
    """The labels bound to the log as it is now: the next save records the log's current sha256."""
    return dataclasses.replace(labels_file, stored_log=labels_file.log)


def labels_path_for(log_path: str | Path) -> Path:
    """The sidecar beside the log: `run1.csv` -> `run1.csv.labels.json` (a ROS2 bag folder `bag/` ->
    `bag.labels.json` beside the folder)."""
    log_path = Path(log_path)
    return log_path.with_name(log_path.name + SUFFIX)


def open_labels(log_path: str | Path, labels_path: str | Path | None = None) -> LabelsFile:
    """Load the labels of `log_path` (an empty LabelSet when there is no labels file yet).

    Raises:
        LabelsError: the file is not valid JSON, not a labels file, from a newer brec-inspect, or its
            segments are invalid (overlapping, out of order), naming the file and the segment.
    """
    log_path = Path(log_path)
    path = Path(labels_path) if labels_path is not None else labels_path_for(log_path)
    log = LogIdentity(_relative_to(log_path, path.parent), sha256_of(log_path) if log_path.exists() else "")
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return LabelsFile(path, log_path, log, LabelSet())
    except OSError as err:
        raise LabelsError(f"{path}: cannot read the labels file: {err.strerror}") from err
    stored_log, labels = parse_labels(data, str(path))
    log = dataclasses.replace(
        log, sensors=stored_log.sensors, actions=stored_log.actions, rate_hz=stored_log.rate_hz
    )
    return LabelsFile(path, log_path, log, labels, stored_log, hashlib.sha256(data).hexdigest())


def with_channels(
    labels_file: LabelsFile,
    sensors: tuple[str, ...] | None,
    actions: tuple[str, ...] | None,
    rate_hz: float | None = None,
) -> LabelsFile:
    """The labels file remembering the channels (and clock) the user chose (None keeps what it remembers)."""
    log = labels_file.log
    return dataclasses.replace(labels_file, log=dataclasses.replace(
        log, sensors=log.sensors if sensors is None else tuple(sensors),
        actions=log.actions if actions is None else tuple(actions),
        rate_hz=log.rate_hz if rate_hz is None else float(rate_hz),
    ))  # fmt: skip


def remembered_channels(log_path: str | Path, labels_path: str | Path | None = None) -> LogIdentity | None:
    """What a log's labels file says about the log (its channels included), or None without one.

    Raises:
        LabelsError: the labels file cannot be read.
    """
    path = Path(labels_path) if labels_path is not None else labels_path_for(log_path)
    if not path.is_file():
        return None
    return parse_labels(path.read_bytes(), str(path))[0]


def save_labels(labels_file: LabelsFile, labels: LabelSet) -> LabelsFile:
    """Write `labels` and return the LabelsFile as it now is on disk.

    The previous version is kept as `.bak`; a crash at any moment leaves either it or the new one, whole.

    Raises:
        LabelsError: the labels belong to another version of the log (`relabel` first); the file changed
            on disk since it was loaded (another editor saved, or it was deleted). Nothing is written, so
            neither version is lost.
    """
    labels_file.check_bound()
    path = labels_file.path
    text = labels_to_text(labels_file.log, labels)
    with _writer_lock(path.parent):
        on_disk = _digest_or_none(path)
        if on_disk != labels_file.loaded_digest:
            what = "changed"
            if on_disk is None:
                what = "was deleted"
            elif labels_file.loaded_digest is None:
                what = "was created"
            raise LabelsError(
                f"{path}: the labels file {what} on disk since it was loaded (another editor?); "
                "not overwriting it: your edits are not saved there (save them to another file, or reload)"
            )
        _remove_stale_temporaries(path)
        atomic_write_text(path, text, keep_backup=True)
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
    return dataclasses.replace(labels_file, labels=labels, stored_log=labels_file.log, loaded_digest=digest)


def save_labels_as(labels_file: LabelsFile, labels: LabelSet, path: str | Path) -> LabelsFile:
    """Save to another path (e.g. after a refused save, so the edits are not lost); refuses to replace a
    labels file that is already there."""
    path = Path(path)
    if path.exists():
        raise LabelsError(f"{path}: already exists; not overwriting it")
    log = LogIdentity(_relative_to(labels_file.log_path, path.parent), labels_file.log.sha256)
    target = dataclasses.replace(labels_file, path=path, log=log, stored_log=None, loaded_digest=None)
    return save_labels(target, labels)


def read_labels(log_path: str | Path, labels_path: str | Path | None = None) -> tuple[Segment, ...] | None:
    """The user's labeled segments of a log (Segment.label = the user's name, skill/score = the suggestion
    it came from), or None when the log has no labels file. The viewer, reports and `segment` call this.

    Raises:
        LabelsError: the labels file cannot be read, or its labels belong to another version of the log.
    """
    labels_file = open_labels(log_path, labels_path)
    if not labels_file.exists:
        return None
    labels_file.check_bound()
    return labels_file.labels.labeled_segments()


def labels_to_text(log: LogIdentity, labels: LabelSet) -> str:
    """The file's text: sorted keys, two-space indentation, one segment field per line, final newline."""
    document = {
        "schema": SCHEMA,
        "version": SCHEMA_VERSION,
        "log": {
            "path": log.path,
            "sha256": log.sha256,
            **{k: list(v) for k, v in (("sensors", log.sensors), ("actions", log.actions)) if v},
            **({"rate_hz": log.rate_hz} if log.rate_hz is not None else {}),
        },
        "segments": [s.to_dict() for s in labels.spans],
        "undo": [
            {"edit": e.description, "segments_before": [s.to_dict() for s in e.before]}
            for e in labels.history
        ],
    }
    return json.dumps(document, indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def parse_labels(data: bytes | str, where: str) -> tuple[LogIdentity, LabelSet]:
    """Read a labels file's content; every refusal names `where` and what is wrong."""
    if len(data) > MAX_FILE_BYTES:
        raise LabelsError(f"{where}: {len(data)} bytes; a labels file is at most {MAX_FILE_BYTES >> 20} MiB")
    try:
        document = json.loads(data, parse_int=_bounded_int(where), parse_constant=_no_constant(where))
    except UnicodeDecodeError as err:
        raise LabelsError(f"{where}: not a labels file (not UTF-8 text)") from err
    except json.JSONDecodeError as err:
        raise LabelsError(
            f"{where}: not valid JSON at line {err.lineno} column {err.colno}: {err.msg}"
        ) from err
    except RecursionError as err:
        raise LabelsError(f"{where}: not a labels file (JSON nested too deep)") from err
    if not isinstance(document, dict) or document.get("schema") != SCHEMA:
        raise LabelsError(f'{where}: not a brec-inspect labels file (no "schema": "{SCHEMA}")')
    version = document.get("version")
    if not isinstance(version, int) or version < 1:
        raise LabelsError(f"{where}: the labels file has no valid version number")
    if version > SCHEMA_VERSION:
        raise LabelsError(
            f"{where}: written by a newer brec-inspect (labels version {version}; this one reads up to "
            f"{SCHEMA_VERSION}); upgrade brec-inspect"
        )
    log = document.get("log")
    if (
        not isinstance(log, dict)
        or not isinstance(log.get("path"), str)
        or not isinstance(log.get("sha256"), str)
    ):
        raise LabelsError(f'{where}: "log" must hold the log\'s "path" and "sha256"')
    spans = _spans(document.get("segments"), f"{where}: segments")
    history = []
    undo = document.get("undo", [])
    if not isinstance(undo, list):
        raise LabelsError(f'{where}: "undo" must be a list')
    for k, entry in enumerate(undo, start=1):
        if not isinstance(entry, dict) or not isinstance(entry.get("edit"), str):
            raise LabelsError(f'{where}: undo entry {k} must hold "edit" and "segments_before"')
        history.append(Edit(entry["edit"], _spans(entry.get("segments_before"), f"{where}: undo entry {k}")))
    channels = {}
    for role in ("sensors", "actions"):
        names = log.get(role)
        if names is not None and not (
            isinstance(names, list) and names and all(isinstance(n, str) and n for n in names)
        ):
            raise LabelsError(f'{where}: "log"."{role}" must be a list of channel names')
        channels[role] = tuple(names) if names else None
    rate = log.get("rate_hz")
    if rate is not None and not (
        isinstance(rate, int | float) and not isinstance(rate, bool) and 0 < rate <= MAX_RATE_HZ
    ):
        raise LabelsError(f'{where}: "log"."rate_hz" must be in (0, {MAX_RATE_HZ:g}] Hz, got {rate!r}')
    channels["rate_hz"] = None if rate is None else float(rate)
    return LogIdentity(log["path"], log["sha256"], **channels), LabelSet(spans, tuple(history))


def _bounded_int(where: str):
    def parse(text: str) -> int:
        if len(text.lstrip("-")) > MAX_INTEGER_DIGITS:
            raise LabelsError(f"{where}: an integer of {len(text)} digits; refused")
        return int(text)

    return parse


def _no_constant(where: str):
    def parse(text: str) -> float:
        raise LabelsError(f"{where}: {text} is not a number a labels file may hold")

    return parse


def _spans(items: object, where: str) -> tuple[Span, ...]:
    if not isinstance(items, list):
        raise LabelsError(f"{where}: must be a list")
    spans = tuple(Span.from_dict(item, f"{where} {i}") for i, item in enumerate(items, start=1))
    check_spans(spans, where)
    return spans


def _relative_to(path: Path, folder: Path) -> str:
    try:
        return os.path.relpath(path.resolve(), folder.resolve())
    except ValueError:  # another drive (Windows)
        return str(path.resolve())


def _digest_or_none(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except FileNotFoundError:
        return None


def _remove_stale_temporaries(path: Path) -> None:
    """Temporary files left by a writer that was killed mid-save (only called under the writer lock, so no
    other brec-inspect is writing one right now)."""
    for tmp in path.parent.glob(f".{path.name}.*.tmp"):
        with contextlib.suppress(OSError):
            tmp.unlink()


@contextlib.contextmanager
def _writer_lock(folder: Path) -> Iterator[None]:
    """Serialize brec-inspect writers of one folder, so the check "unchanged since loaded" and the rename
    happen as one step. An advisory lock on the folder itself: no lock file is left beside the user's logs,
    and the lock goes away with a killed process. Where there is no flock (Windows) the check still runs."""
    try:
        import fcntl
    except ImportError:
        yield
        return
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder, os.O_RDONLY)
    try:
        with contextlib.suppress(OSError):  # a file system without locks (some network mounts): check only
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing releases the lock


def labelled_import_options(
    log_path: str | Path, options: ImportOptions | None, labels_path: str | Path | None = None
) -> ImportOptions:
    """`options` with the channels (and `--rate`) the log's labels file remembers, where the options name
    none (what the user gives on the command line wins).

    Raises:
        LabelsError: the labels file cannot be read.
    """
    options = options or ImportOptions()
    if options.sensors is not None and options.actions is not None and options.rate_hz is not None:
        return options
    stored = remembered_channels(log_path, labels_path)
    if stored is None:
        return options
    return dataclasses.replace(
        options,
        sensors=options.sensors if options.sensors is not None else stored.sensors,
        actions=options.actions if options.actions is not None else stored.actions,
        rate_hz=options.rate_hz if options.rate_hz is not None else stored.rate_hz,
    )
