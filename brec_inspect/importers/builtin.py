"""The built-in importers, in the order their `sniff` is tried (most specific magic bytes first)."""

from brec_inspect.importers import csv_khepera
from brec_inspect.importers.registry import register

register(csv_khepera.KheperaCsvImporter())
