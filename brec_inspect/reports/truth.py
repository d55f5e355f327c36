"""Ground truth beside a log (`LOG.truth.json`, as the simulator writes it), read for display only."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from brec_inspect.errors import LogReadError
from brec_inspect.results import Segment


@dataclass(frozen=True)
class TruthReading:
    """One way the demonstration is known to be composed (the Slalom-demonstration has two)."""

    name: str
    segments: tuple[Segment, ...]


def truth_path_for(log_path: str | Path) -> Path:
    """`sample_logs/l_demonstration.csv` -> `sample_logs/l_demonstration.truth.json`."""
    path = Path(log_path)
    return (
        path.with_name(path.stem + ".truth.json")
        if path.suffix
        else path.with_name(path.name + ".truth.json")
    )


def read_truth(log_path: str | Path) -> tuple[TruthReading, ...]:
    """The ground-truth readings for a log, or () when no truth file lies beside it.

    Raises:
        LogReadError: the truth file exists but is not the simulator's format (names the file and the key).
    """
    path = truth_path_for(log_path)
    if not path.is_file():
        return ()
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        readings = []
        for reading in data["readings"]:
            segments = tuple(
                Segment(float(s["start_s"]), float(s["end_s"]), str(s["skill"]), float(s.get("score", 1.0)))
                for s in reading["segments"]
            )
            readings.append(TruthReading(str(reading.get("name", "truth")), segments))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise LogReadError(f"{path}: cannot read the ground truth: {err}") from err
    except (KeyError, TypeError, ValueError) as err:
        raise LogReadError(f"{path}: not a ground-truth file (bad or missing {err})") from err
    return tuple(readings)
