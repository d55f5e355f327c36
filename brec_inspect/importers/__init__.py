"""Importers: log files (Khepera CSV, ROS1/ROS2 bags, MCAP) → event streams."""

from brec_inspect.importers.base import ImportOptions, LogDescription, TopicInfo
from brec_inspect.importers.registry import (
    Registry,
    describe_log,
    importer_for,
    load_log,
    register,
    registered,
)

__all__ = [
    "ImportOptions",
    "LogDescription",
    "Registry",
    "TopicInfo",
    "describe_log",
    "importer_for",
    "load_log",
    "register",
    "registered",
]
