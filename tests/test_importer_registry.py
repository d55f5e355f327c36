"""The importer registry: plugins add formats, never remove the built-ins; a same-named plugin replaces one
only when asked; a third-party package adds a format through the `brec_inspect.importers` entry points."""

from __future__ import annotations

import os
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import SAMPLE_LOGS, run_cli

from brec_inspect.importers import Registry
from brec_inspect.importers.base import ImportOptions, LogDescription
from brec_inspect.stream import EventStream, StreamSource

BUILTINS = ["ros1-bag", "ros2-bag", "mcap", "csv"]

PLUGIN = '''
"""A third-party importer: '# tiny-log' files, one line per event: time, sensor, action."""
from pathlib import Path

import numpy as np

from brec_inspect.importers.base import LogDescription, TopicInfo
from brec_inspect.stream import EventStream, StreamSource


class TinyLogImporter:
    name = "tiny-log"
    extensions = (".tiny",)

    def sniff(self, path: Path) -> bool:
        return path.is_file() and path.read_bytes().startswith(b"# tiny-log")

    def _rows(self, path: Path) -> np.ndarray:
        return np.loadtxt(path, comments="#", ndmin=2)

    def describe(self, path, options):
        n = len(self._rows(path))
        return LogDescription(
            str(path), self.name, (TopicInfo("s", "float", n, "sensor"), TopicInfo("a", "float", n, "action"))
        )

    def read(self, path, options):
        rows = self._rows(path)
        return EventStream(
            time_s=rows[:, 0], x=rows[:, 1:2], y=rows[:, 2:3], sensor_names=("s",), action_names=("a",),
            source=StreamSource(str(path), self.name),
        )
'''


class NamedImporter:
    """An importer that claims nothing, to see where it lands in the registry."""

    extensions = (".never",)

    def __init__(self, name: str) -> None:
        self.name = name

    def sniff(self, path: Path) -> bool:
        return False

    def describe(self, path: Path, options: ImportOptions) -> LogDescription:
        return LogDescription(str(path), self.name, ())

    def read(self, path: Path, options: ImportOptions) -> EventStream:
        empty = np.zeros((1, 0))
        return EventStream(np.zeros(1), empty, empty, (), (), StreamSource(str(path), "x"))


def names(registry: Registry) -> list[str]:
    return [i.name for i in registry.registered()]


def test_registering_before_first_use_adds_to_the_builtins():
    registry = Registry(entry_point_group=None)
    registry.register(NamedImporter("my"))
    assert names(registry) == ["my", *BUILTINS]
    # The built-in formats still read their files.
    assert registry.importer_for(SAMPLE_LOGS / "l_demonstration.csv").name == "csv"
    assert registry.importer_for(SAMPLE_LOGS / "ros" / "l_demonstration.bag").name == "ros1-bag"


def test_a_same_named_plugin_replaces_only_when_asked():
    registry = Registry(entry_point_group=None)
    with pytest.raises(ValueError, match="'csv' is already registered; pass replace=True"):
        registry.register(NamedImporter("csv"))
    assert names(registry) == BUILTINS
    mine = registry.register(NamedImporter("csv"), replace=True)
    assert names(registry) == BUILTINS and registry.registered()[3] is mine
    registry.register(NamedImporter("my"))
    other = registry.register(NamedImporter("my"), replace=True)
    assert names(registry) == ["my", *BUILTINS] and registry.registered()[0] is other


def write_plugin_package(root: Path, value: str = "tiny_plugin:TinyLogImporter") -> None:
    """An installed distribution (dist-info with an entry point) and its module, on a folder of sys.path."""
    (root / "tiny_plugin.py").write_text(textwrap.dedent(PLUGIN))
    info = root / "tiny_plugin-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tiny-plugin\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[brec_inspect.importers]\ntiny-log = {value}\n")


def test_an_entry_point_adds_a_format_the_cli_reads(tmp_path, monkeypatch):
    plugins = tmp_path / "site"
    plugins.mkdir()
    write_plugin_package(plugins)
    log = tmp_path / "run.tiny"
    log.write_text("# tiny-log\n0.0 1.5 -1\n0.1 2.5 1\n0.2 3.5 1\n")
    monkeypatch.syspath_prepend(str(plugins))
    registry = Registry()
    assert names(registry)[0] == "tiny-log" and names(registry)[1:] == BUILTINS
    stream = registry.importer_for(log).read(log, ImportOptions())
    assert np.array_equal(stream.x[:, 0], [1.5, 2.5, 3.5])
    # The real CLI finds it the same way.
    env = {"PYTHONPATH": os.pathsep.join([str(plugins), os.environ.get("PYTHONPATH", "")])}
    result = run_cli("info", log, env=env)
    assert result.returncode == 0, result.stderr
    assert "(tiny-log)" in result.stdout and "3 samples" in result.stdout


def test_a_broken_entry_point_is_skipped_with_a_warning(tmp_path, monkeypatch):
    write_plugin_package(tmp_path, value="tiny_plugin:NoSuchImporter")
    monkeypatch.syspath_prepend(str(tmp_path))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert names(Registry()) == BUILTINS
    assert any("importer plugin 'tiny-log'" in str(w.message) for w in caught)
