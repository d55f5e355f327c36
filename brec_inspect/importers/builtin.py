"""The built-in importers, in the order their `sniff` is tried (most specific magic bytes first)."""

from brec_inspect.importers import csv_khepera, mcap_file, rosbag
from brec_inspect.importers.registry import register

register(rosbag.Ros1BagImporter())
register(rosbag.Ros2BagImporter())
register(mcap_file.McapImporter())
register(csv_khepera.KheperaCsvImporter())
