"""The built-in importers, in the order their `sniff` is tried (most specific magic bytes first)."""

from __future__ import annotations

from brec_inspect.importers import csv_khepera, mcap_file, rosbag
from brec_inspect.importers.base import Importer


def builtin_importers() -> list[Importer]:
    """A fresh instance of every built-in importer, in sniffing order."""
    return [
        rosbag.Ros1BagImporter(),
        rosbag.Ros2BagImporter(),
        mcap_file.McapImporter(),
        csv_khepera.KheperaCsvImporter(),
    ]
