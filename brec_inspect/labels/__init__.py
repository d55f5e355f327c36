"""User labels: the user's own names for stretches of a log, kept in a sidecar file that never loses one.

spans (the values), edits (pure edit functions), commands (the words users type), store (the JSON file),
table_csv (spreadsheet export/import), table (the rich table), interactive (the session), training
(labeled spans as demonstrations for new skills).
"""

from brec_inspect.labels.store import labels_path_for, read_labels

__all__ = ["labels_path_for", "read_labels"]
