"""HTML report pages: one self-contained page per log (figure embedded) and an index over a batch.

Templates live in reports/templates/ and are rendered with autoescaping on, so every string that came
from a user (log and file names, skill names, labels, error messages) is shown literally. The pages hold
no time stamps or timings, so the same inputs always give the same bytes.
"""

from __future__ import annotations

import base64
import functools
import urllib.parse
from collections.abc import Sequence
from dataclasses import dataclass

import jinja2

from brec_inspect import __version__
from brec_inspect.colors import skill_color_hex
from brec_inspect.reports.titles import METHOD_TITLES
from brec_inspect.reports.truth import TruthReading
from brec_inspect.results import Analysis, Segment


@dataclass(frozen=True)
class LinkedFile:
    """A file written beside the page, linked from it."""

    name: str  # file name inside the output folder
    what: str  # one line for people: "segments and activity levels (JSON)"

    @property
    def href(self) -> str:
        return urllib.parse.quote(self.name)


@dataclass(frozen=True)
class IndexEntry:
    """One row of index.html: a log that was reported, or one that failed and why."""

    name: str
    page: str | None = None  # the page's file name in the output folder
    duration_s: float = 0.0
    skill_sequence: tuple[str, ...] = ()
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


@functools.cache
def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("brec_inspect.reports", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,  # a typo in a template fails loudly instead of printing nothing
        keep_trailing_newline=True,
    )


def render_log_page(
    analysis: Analysis,
    *,
    name: str,
    path: str,
    figure_png: bytes,
    files: Sequence[LinkedFile] = (),
    truth: Sequence[TruthReading] = (),
) -> str:
    """The HTML page of one log. `name` is the title (the log's file name), `path` the log as given."""
    skills = analysis.skills
    stream = analysis.stream
    library = analysis.library
    context = {
        "version": __version__,
        "name": name,
        "path": path,
        "method_title": METHOD_TITLES.get(analysis.segmenting_method, analysis.segmenting_method),
        "warnings": list(analysis.warnings),
        "png_base64": base64.b64encode(figure_png).decode("ascii"),
        "segments": [_segment_row(s, skills) for s in analysis.segments],
        "interpretations": [
            {"name": i.name, "score": _num(i.score, 3), "chips": _chips(i.segments, skills)}
            for i in analysis.interpretations
        ],
        "truth": [{"name": r.name, "chips": _chips(r.segments, skills)} for r in truth],
        "summary": {
            "format": stream.source.format,
            "duration": _num(stream.duration_s, 1),
            "samples": stream.n_samples,
            "rate": _num(stream.rate_hz, 2),
            "sensors": ", ".join(stream.sensor_names),
            "actions": ", ".join(stream.action_names),
            "gaps": "; ".join(f"{_num(g.start_s, 1)}–{_num(g.end_s, 1)} s" for g in stream.gaps),
        },
        "library": {
            "path": library.path,
            "version": library.version,
            "segmentation": library.segmentation,
            "chips": [{"skill": s, "color": skill_color_hex(s, skills)} for s in library.skills or skills],
            "training_files": [
                {"skill": skill, "file": file, "sha256": digest, "sha256_short": digest[:12]}
                for skill, file, digest in library.training_files
            ],
        },
        "files": files,
    }
    return _environment().get_template("log.html").render(context)


def render_index(
    entries: Sequence[IndexEntry], *, title: str, method: str, library: str, skills: Sequence[str] = ()
) -> str:
    """index.html over a batch, rows in the order the logs were given (not the order they finished)."""
    rows = [
        {
            "ok": e.ok,
            "name": e.name,
            "href": urllib.parse.quote(e.page) if e.page else None,
            "duration": _num(e.duration_s, 1),
            "n_segments": len(e.skill_sequence),
            "chips": [{"skill": s, "color": skill_color_hex(s, skills)} for s in e.skill_sequence],
            "error": e.error,
        }
        for e in entries
    ]
    n_failed = sum(1 for e in entries if not e.ok)
    context = {
        "version": __version__,
        "title": title,
        "entries": rows,
        "n_ok": len(entries) - n_failed,
        "n_failed": n_failed,
        "method_title": METHOD_TITLES.get(method, method),
        "library": library,
    }
    return _environment().get_template("index.html").render(context)


def _segment_row(segment: Segment, skills: Sequence[str]) -> dict:
    return {
        "start": _num(segment.start_s, 1),
        "end": _num(segment.end_s, 1),
        "duration": _num(segment.duration_s, 1),
        "skill": segment.skill,
        "color": skill_color_hex(segment.skill, skills),
        "score": _num(segment.score, 3),
        "label": segment.label or "",
    }


def _chips(segments: Sequence[Segment], skills: Sequence[str]) -> list[dict]:
    return [
        {
            "skill": s.skill,
            "color": skill_color_hex(s.skill, skills),
            "start": _num(s.start_s, 1),
            "end": _num(s.end_s, 1),
        }
        for s in segments
    ]


def _num(value: float, digits: int) -> str:
    """Fixed decimals; "-0.0" is shown as "0.0"."""
    text = f"{float(value):.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text
