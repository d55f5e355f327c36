"""brec-inspect: which previously learned skill was active when, in a robot demonstration log."""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_API = (
    "METHODS", "Analysis", "EventStream", "ImportOptions", "Interpretation", "InterpretationParams",
    "Segment", "SegmentationParams", "analyse", "analyse_log", "load_library", "load_log", "train_library",
)  # fmt: skip
_LIBRARY = ("SkillLibrary", "TrainingParams")  # these import the recognizers (numba)


def __getattr__(name: str) -> object:
    """`brec_inspect.analyse_log` etc. come from brec_inspect.api (the skill-library types from
    brec_inspect.models.library) on first use, so `import brec_inspect` stays light (no torch, no rerun)
    for the CLI and for tools that only read results."""
    if name in _API:
        return getattr(importlib.import_module("brec_inspect.api"), name)
    if name in _LIBRARY:
        return getattr(importlib.import_module("brec_inspect.models.library"), name)
    raise AttributeError(f"module 'brec_inspect' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API, *_LIBRARY])
