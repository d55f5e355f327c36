"""Robots other than the Khepera train and segment with no robot-specific option: a ring of 16 range
sensors in metres (CSV) and a laser scanner (ROS2 LaserScan, read as sectors).

Both are made from the sample logs: each Khepera IR reading becomes a range by a monotone decreasing map
(near walls read small, open floor large), the 16-sensor ring puts a sensor between each two neighbours
(the mean of their ranges), and the laser spreads the ring over 96 beams. Nothing tells brec-inspect which
sensors look sideways or where they rest: the library learns it from the demonstrations. The logs keep the
sample logs' skills and truth, so the segments are scored against it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import SAMPLE_LOGS, run_cli
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.typesys import Stores, get_typestore

from brec_inspect.models.library import SkillLibrary
from brec_inspect.reports.truth import read_truth
from brec_inspect.results import Segment
from brec_inspect.segmentation.metrics import frame_accuracy, frame_labels

SKILLS = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
RING = (0, 1, 2, 3, 4, 5, 6, 7)
"""The Khepera's IR sensors in order round the body: 0 left (90°), 1, 2, 3 ahead, 4, 5 right (−90°), 6, 7
behind."""
BEAMS_PER_SENSOR = 12
ROS2 = get_typestore(Stores.ROS2_HUMBLE)
T0 = 1_700_000_000_000_000_000


def _read(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    return table[:, 0], table[:, 1:9], table[:, 9:11]


def _ranges(ir: np.ndarray) -> np.ndarray:
    """Raw IR counts → metres: 0.25 m with nothing in sight, about 2 cm from a wall the IR reads 550."""
    return 0.25 / (1.0 + np.asarray(ir, dtype=np.float64) / 50.0)


def _ring16(ir: np.ndarray) -> np.ndarray:
    """(T, 16): each ring sensor's range, then the mean of it and the next one round the ring."""
    r = _ranges(ir)[:, RING]
    between = 0.5 * (r + np.roll(r, -1, axis=1))
    return np.stack([r, between], axis=2).reshape(len(r), 16)


def _write_ring_csv(source: Path, target: Path) -> Path:
    t, ir, wheels = _read(source)
    names = [f"range_{k:02d}" for k in range(16)]
    table = np.column_stack([t, _ring16(ir), wheels])
    np.savetxt(target, table, delimiter=",", header=",".join(["time", *names, "left", "right"]),
               comments="", fmt="%.6f")  # fmt: skip
    return target


def _write_laser_bag(source: Path, target: Path) -> Path:
    """A rosbag2 (mcap) with /scan (LaserScan: the ring spread over 96 beams, one in eight a dropout read
    as inf) and /cmd_vel (Twist) 2 ms after each scan."""
    t, ir, wheels = _read(source)
    ranges = np.repeat(_ranges(ir)[:, RING], BEAMS_PER_SENSOR, axis=1).astype(np.float32)
    ranges[:, 5::8] = np.inf  # dropouts: the sector's minimum ignores them
    n_beams = ranges.shape[1]
    scan_type, twist_type = "sensor_msgs/msg/LaserScan", "geometry_msgs/msg/Twist"
    with Ros2Writer(target, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        scan_conn = writer.add_connection("/scan", scan_type, typestore=ROS2)
        cmd_conn = writer.add_connection("/cmd_vel", twist_type, typestore=ROS2)
        for k, time_s in enumerate(t):
            stamp_ns = T0 + round(time_s * 1e9)
            sec, nsec = divmod(stamp_ns, 10**9)
            header = ROS2.types["std_msgs/msg/Header"](
                stamp=ROS2.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id="laser"
            )
            scan = ROS2.types[scan_type](
                header=header, angle_min=-np.pi, angle_max=np.pi, angle_increment=2 * np.pi / n_beams,
                time_increment=0.0, scan_time=0.1, range_min=0.005, range_max=0.3,
                ranges=ranges[k], intensities=np.zeros(0, np.float32),
            )  # fmt: skip
            writer.write(scan_conn, stamp_ns, bytes(ROS2.serialize_cdr(scan, scan_type)))
            left, right = wheels[k] * 0.008
            vector = ROS2.types["geometry_msgs/msg/Vector3"]
            twist = ROS2.types[twist_type](
                linear=vector(x=(left + right) / 2, y=0.0, z=0.0),
                angular=vector(x=0.0, y=0.0, z=(right - left) / 0.053),
            )
            writer.write(cmd_conn, stamp_ns + 2_000_000, bytes(ROS2.serialize_cdr(twist, twist_type)))
    return target


def _train_and_segment(tmp_path: Path, demos: dict[str, Path], log: Path) -> tuple[SkillLibrary, dict]:
    library_path = tmp_path / "robot.brec"
    trained = run_cli("train", "-o", library_path, *(f"{s}={p}" for s, p in demos.items()), "--quiet",
                      timeout=600)  # fmt: skip
    assert trained.returncode == 0, trained.stderr
    out = tmp_path / "segments.json"
    segmented = run_cli("segment", log, "--skills", library_path, "-o", out, timeout=300)
    assert segmented.returncode == 0, segmented.stderr
    return SkillLibrary.load(library_path), json.loads(out.read_text())


def _accuracy(document: dict) -> float:
    truth = read_truth(SAMPLE_LOGS / "l_demonstration.csv")[0].segments
    segments = [Segment(s["start_s"], s["end_s"], s["skill"], s["score"]) for s in document["segments"]]
    frames = np.arange(0, truth[-1].end_s, 0.1)
    return frame_accuracy(frame_labels(segments, frames), truth, frames)


@pytest.mark.parametrize("layout", ["ring16_csv", "laser_ros2"])
def test_other_sensor_layouts_train_and_segment_without_options(tmp_path, layout):
    sources = {skill: SAMPLE_LOGS / "skills" / f"{skill}.csv" for skill in SKILLS}
    if layout == "ring16_csv":
        write, suffix = _write_ring_csv, ".csv"
        left, ahead, right = "range_00", ("range_04", "range_06"), "range_10"
    else:
        write, suffix = _write_laser_bag, ""
        left, ahead, right = "scan.sector0", ("scan.sector2", "scan.sector3"), "scan.sector5"
    demos = {skill: write(path, tmp_path / f"{skill}{suffix}") for skill, path in sources.items()}
    log = write(SAMPLE_LOGS / "l_demonstration.csv", tmp_path / f"l_demonstration{suffix}")
    library, document = _train_and_segment(tmp_path, demos, log)
    # Learned, not told: the sensors that look straight left and right are side sensors, those ahead not.
    assert {left, right} <= set(library.side_sensors), library.side_sensors
    assert not set(ahead) & set(library.side_sensors), library.side_sensors
    assert library.sensor_rest is not None and any(h > 0 for h in library.quiet_hold_s)
    # The L-demonstration (FLW 14 s → FRW 8 s → CORRIDOR 10 s → FLW 7 s). With the Khepera's wheel speeds
    # as actions it is read as the Khepera's own log is; with a Twist (speed and turn rate) instead, the
    # short FRW reads as CORRIDOR (0.83 of the frames right when this test was written).
    skills = [s["skill"] for s in document["segments"]]
    if layout == "ring16_csv":
        assert skills == ["FLW", "FRW", "CORRIDOR", "FLW"]
        assert _accuracy(document) >= 0.9
    else:
        assert skills[0] == skills[-1] == "FLW" and "CORRIDOR" in skills
        assert _accuracy(document) >= 0.8
