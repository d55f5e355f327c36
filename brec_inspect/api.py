"""The Python API: the same pipeline the CLI runs, in a few lines of a notebook.

    import brec_inspect as bi
    analysis = bi.analyse_log("sample_logs/l_demonstration.csv")   # the shipped library
    analysis.activity["aann"]          # T × n_skills numpy array, columns in analysis.skills order
    analysis.segments                  # (Segment(start_s, end_s, skill, score), ...)
    analysis.interpretations           # ranked alternative readings, best first

Everything here is a re-export or a thin wrapper of what the CLI itself calls.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from brec_inspect import pipeline
from brec_inspect.analysis import METHODS, analyse, load_library
from brec_inspect.importers import ImportOptions, load_log
from brec_inspect.interpretations import InterpretationParams
from brec_inspect.results import Analysis, Interpretation, Segment
from brec_inspect.segmentation import SegmentationParams
from brec_inspect.stream import EventStream

if TYPE_CHECKING:
    from brec_inspect.models.base import TrainingProgress
    from brec_inspect.models.library import SkillLibrary, TrainingParams

__all__ = [
    "METHODS",
    "Analysis",
    "EventStream",
    "ImportOptions",
    "Interpretation",
    "InterpretationParams",
    "Segment",
    "SegmentationParams",
    "analyse",
    "analyse_log",
    "load_library",
    "load_log",
    "train_library",
]


def train_library(
    demos: Mapping[str, Sequence[str | Path | EventStream]],
    params: TrainingParams | None = None,
    options: ImportOptions | None = None,
    progress: TrainingProgress | None = None,
) -> SkillLibrary:
    """Train a skill library from demonstrations: {skill: [log path or EventStream, ...]}.

    Paths are read with `load_log(path, options)`; `params` defaults to the paper's settings;
    `progress(stage, done, total)` is told how training goes.
    """
    from brec_inspect.models.library import TrainingParams
    from brec_inspect.training import train_skill_library

    streams = {
        skill: [d if isinstance(d, EventStream) else load_log(d, options) for d in items]
        for skill, items in demos.items()
    }
    return train_skill_library(streams, params or TrainingParams(), progress=progress)


def analyse_log(
    log: str | Path,
    skills: str | Path | SkillLibrary | None = None,
    method: str = "combined",
    options: ImportOptions | None = None,
    device: str = "cpu",
    params: SegmentationParams | None = None,
) -> Analysis:
    """Read a log and analyse it: `skills` is a library file, a loaded SkillLibrary, or None (the default
    library). The result is what `brec-inspect segment LOG -o OUT.json` writes (`Analysis.to_json()`),
    the user's labels (LOG.labels.json) applied."""
    return pipeline.analyse_log(log, options, skills, method=method, device=device, params=params).analysis
