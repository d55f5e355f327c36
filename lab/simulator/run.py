"""A simulated log: what the Khepera recorded, where it went, and what the human was really doing."""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from brec_inspect.fileio import atomic_write_text
from brec_inspect.results import Segment
from brec_inspect.stream import EventStream, StreamSource
from lab.simulator.geometry import Arena
from lab.simulator.sensors import SENSOR_NAMES

ACTION_NAMES = ("left", "right")
CSV_HEADER = ",".join(("time", *SENSOR_NAMES, *ACTION_NAMES))


class TruthReading(NamedTuple):
    """One way of reading a demonstration as skills, e.g. "skills" or, for the slalom, "SLALOM" and
    "FLW/FRW". Unpacks as (name, segments)."""

    name: str
    segments: list[Segment]


@dataclass(frozen=True)
class SimulatedRun:
    """One simulated demonstration at a fixed rate.

    `ir` (T × 8) raw 0..1023 and `wheels` (T × 2) raw commands are integers, as the Khepera logs them;
    `pose` (T × 3) is x, y (m) and heading (rad) in the arena frame. `readings` are the ground truth;
    their segments are contiguous and cover [0, T / rate_hz).
    """

    name: str
    time_s: np.ndarray
    ir: np.ndarray
    wheels: np.ndarray
    pose: np.ndarray
    readings: list[TruthReading]
    arena: Arena
    rate_hz: float = 10.0
    seed: int = 0
    touched: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    @property
    def n_samples(self) -> int:
        return len(self.time_s)

    @property
    def duration_s(self) -> float:
        return self.n_samples / self.rate_hz

    def to_stream(self, path: str = "") -> EventStream:
        """The run as an event stream in raw units (as the CSV importer would read it), with the pose."""
        channels = {name: name for name in (*SENSOR_NAMES, *ACTION_NAMES)}
        return EventStream(
            time_s=self.time_s.astype(np.float64),
            x=self.ir.astype(np.float64),
            y=self.wheels.astype(np.float64),
            sensor_names=SENSOR_NAMES,
            action_names=ACTION_NAMES,
            source=StreamSource(path=path or f"simulated:{self.name}", format="simulated", channels=channels),
            pose=self.pose.astype(np.float64),
        )

    def csv_text(self) -> str:
        """The canonical Khepera CSV: time with 3 decimals, IR and wheels as integers."""
        buffer = io.StringIO()
        buffer.write(CSV_HEADER + "\n")
        t = np.char.mod("%.3f", self.time_s)
        values = np.hstack([self.ir, self.wheels]).astype(np.int64).astype(str)
        rows = np.column_stack([t, values])
        buffer.write("\n".join(",".join(row) for row in rows))
        buffer.write("\n")
        return buffer.getvalue()

    def write_csv(self, path: str | Path) -> None:
        atomic_write_text(path, self.csv_text())

    def truth_dict(self, log_name: str) -> dict:
        """The truth JSON: {"log", "rate_hz", "readings": [{"name", "segments": [{start_s, end_s, skill}]}]}.

        Each segment also carries "score": 1.0, so `Segment.from_dict` reads it.
        """
        return {
            "log": log_name,
            "rate_hz": float(self.rate_hz),
            "readings": [
                {
                    "name": reading.name,
                    "segments": [
                        {
                            "start_s": round(s.start_s, 3),
                            "end_s": round(s.end_s, 3),
                            "skill": s.skill,
                            "score": 1.0,
                        }
                        for s in reading.segments
                    ],
                }
                for reading in self.readings
            ],
        }


def segments_from_labels(
    labels: np.ndarray, names: list[str] | tuple[str, ...], rate_hz: float
) -> list[Segment]:
    """Contiguous segments from a per-sample label index; the last one ends at T / rate."""
    change = np.flatnonzero(np.diff(labels)) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(labels)]])
    return [
        Segment(float(a) / rate_hz, float(b) / rate_hz, names[int(labels[a])], 1.0)
        for a, b in zip(starts, ends, strict=True)
    ]
