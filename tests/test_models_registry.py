"""The recognizer registry: every entry is a full recognizer, and nothing else lists them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from brec_inspect.errors import BrecError
from brec_inspect.importers import load_log
from brec_inspect.models import registry
from brec_inspect.models.base import Recognizer
from brec_inspect.models.library import SkillLibrary, TrainingParams

SKILLS = Path(__file__).resolve().parents[1] / "sample_logs" / "skills"
PACKAGE = Path(registry.__file__).resolve().parents[1]
PROTOCOL = [n for n in Recognizer.__dict__ if not n.startswith("_")] + ["name", "training_group"]


@pytest.fixture(scope="module")
def library() -> SkillLibrary:
    demos = {skill: [load_log(SKILLS / f"{skill}.csv")] for skill in ("FLW", "SLALOM")}
    return SkillLibrary.train(demos, TrainingParams(epochs=2))


@pytest.mark.parametrize("entry", registry.ENTRIES, ids=registry.NAMES)
def test_every_entry_is_a_recognizer_of_its_name(entry: registry.RecognizerEntry) -> None:
    cls = entry.load()
    assert cls.name == entry.name
    missing = [member for member in PROTOCOL if not hasattr(cls, member)]
    assert not missing, missing


def test_the_registry_lists_every_array_a_library_keeps(library: SkillLibrary) -> None:
    arrays = library.state_arrays()
    shapes = registry.array_shapes(library.skills, len(library.sensor_names), len(library.action_names),
                                   library.params)  # fmt: skip
    # every array it keeps; beyond them only arrays a library may go without (an ensemble's further members)
    later = registry.later_arrays(skills=library.skills)
    assert set(arrays) <= set(shapes) and set(shapes) - set(arrays) <= later
    for name, shape in shapes.items():
        if name not in arrays:
            continue
        assert len(shape) == arrays[name].ndim
        assert all(w is None or w == g for w, g in zip(shape, arrays[name].shape, strict=True)), name


def test_restored_recognizers_score_as_the_trained_ones(library: SkillLibrary) -> None:
    restored = registry.restored(library.skills, library.action_names, library.state_arrays(), library.params)
    scaled = library.scale(load_log(SKILLS / "FLW.csv"))[0]
    for name in registry.NAMES:
        np.testing.assert_array_equal(
            restored[name].activity(scaled, device="cpu"), library.recognizers[name].activity(scaled)
        )


def test_an_unknown_recognizer_is_refused_naming_the_known_ones() -> None:
    with pytest.raises(Exception, match=r"unknown recognizer 'x'; choose from beta, aann, s, context$"):
        registry.entry("x")


def test_an_optional_recognizer_may_be_absent_from_a_library_file(library: SkillLibrary) -> None:
    """Context-Comparison is optional: a file written before it holds the paper's three only."""
    optional = tuple(e.name for e in registry.ENTRIES if e.optional)
    assert optional == ("context",)
    arrays = library.state_arrays()
    assert registry.held(arrays) == registry.NAMES
    older = {k: v for k, v in arrays.items() if not k.startswith(tuple(f"{n}/" for n in optional))}
    assert registry.held(older) == ("beta", "aann", "s")
    restored = registry.restored(library.skills, library.action_names, older, library.params)
    assert tuple(restored) == ("beta", "aann", "s")


def test_a_recognizer_that_cannot_be_merged_is_optional_and_a_merge_leaves_it_out() -> None:
    """One classifier over all skills of a library (Context-Comparison) cannot be joined from two:
    a merged library (e.g. a base library extended with labelled skills) goes without it."""
    assert registry.mergeable(registry.NAMES) == ("beta", "aann", "s")
    assert all(e.optional for e in registry.ENTRIES if not e.mergeable)
    with pytest.raises(BrecError, match="'x': one that cannot be merged must be optional"):
        registry.RecognizerEntry("x", "X", "brec_inspect.models.x", "X", mergeable=False)


def test_the_names_cost_no_torch_import() -> None:
    code = (
        "import sys, brec_inspect.models.registry, brec_inspect.segmentation.combine;"
        "assert 'torch' not in sys.modules and 'scipy' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("module", ["models/library.py", "models/brec_format.py", "segmentation/combine.py"])
def test_no_recognizer_is_spelled_out_outside_its_module_and_the_registry(module: str) -> None:
    """A fourth recognizer is one module and one registry entry: the library, its file and the
    combination loop over the registry instead of naming the three."""
    source = (PACKAGE / module).read_text(encoding="utf-8")
    for entry in registry.ENTRIES:
        assert f'"{entry.name}"' not in source and entry.class_name not in source, (module, entry.name)
