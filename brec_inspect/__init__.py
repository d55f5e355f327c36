"""brec-inspect: which previously learned skill was active when, in a robot demonstration log."""

__version__ = "0.1.0"
