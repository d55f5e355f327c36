"""Import speed and memory of a large ROS2 bag, against the floor of reading and decoding it.

Writes a ROS2 mcap-storage bag with N messages (default 1,000,000: eight sensor_msgs/Range topics and
geometry_msgs/Twist on /cmd_vel at 10 Hz, plus /wheel_base) in a temporary folder, then measures side by side:
  floor:  rosbags AnyReader reading every message and deserializing it, keeping nothing;
  import: brec-inspect's ROS2 importer building the event stream (load_log);
  rerun:  `rerun mcap convert` of the same .mcap file to an .rrd (the Rerun binary bundled with the
          rerun-sdk package, else `rerun` on PATH; skipped when there is none), for comparison.
Targets (issue 4): import time <= 1.5 x floor; peak traced memory of the import <= 2 x the final arrays
+ the floor's own peak (the reader's baseline).

    .venv/bin/python -m bench.import [--messages N] [--repeat R] [--no-fast-path]
"""

from __future__ import annotations

import argparse
import gc
import shutil
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_typestore

from brec_inspect.importers import load_log
from brec_inspect.importers.base import ImportOptions

START_NS = 1_704_067_200_000_000_000
TOPICS = 9  # /ir0../ir7 and /cmd_vel per tick


def write_bag(path: Path, n_messages: int, seed: int = 0) -> int:
    """A bag like the sample logs, n_messages long; returns the number of event-clock ticks."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    ty = store.types
    rng = np.random.default_rng(seed)
    ticks = max(1, (n_messages - 1) // TOPICS)
    ir = rng.integers(0, 1024, size=(ticks, 8))
    wheels = rng.integers(-10, 11, size=(ticks, 2))
    rng_type = ty["sensor_msgs/msg/Range"]
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        ranges = [
            writer.add_connection(f"/ir{i}", "sensor_msgs/msg/Range", typestore=store) for i in range(8)
        ]
        cmd = writer.add_connection("/cmd_vel", "geometry_msgs/msg/Twist", typestore=store)
        base = writer.add_connection("/wheel_base", "std_msgs/msg/Float64", typestore=store)
        writer.write(
            base,
            START_NS,
            bytes(store.serialize_cdr(ty["std_msgs/msg/Float64"](data=6.625), "std_msgs/msg/Float64")),
        )
        for k in range(ticks):
            t = START_NS + k * 100_000_000
            stamp = ty["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9)
            for i, conn in enumerate(ranges):
                msg = rng_type(
                    header=ty["std_msgs/msg/Header"](stamp=stamp, frame_id=f"ir{i}"),
                    radiation_type=1,
                    field_of_view=0.5,
                    min_range=0.0,
                    max_range=1023.0,
                    range=float(ir[k, i]),
                )
                writer.write(conn, t, bytes(store.serialize_cdr(msg, "sensor_msgs/msg/Range")))
            left, right = float(wheels[k, 0]), float(wheels[k, 1])
            twist = ty["geometry_msgs/msg/Twist"](
                linear=ty["geometry_msgs/msg/Vector3"](x=(left + right) / 2, y=0.0, z=0.0),
                angular=ty["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=(right - left) / 6.625),
            )
            writer.write(cmd, t, bytes(store.serialize_cdr(twist, "geometry_msgs/msg/Twist")))
    return ticks


def floor(path: Path) -> int:
    """Read and deserialize every message with rosbags, doing nothing else."""
    n = 0
    with AnyReader([path]) as reader:
        deserialize = reader.deserialize
        for conn, _, raw in reader.messages():
            deserialize(raw, conn.msgtype)
            n += 1
    return n


def rerun_binary() -> Path | None:
    """The Rerun CLI binary: the one inside the rerun_cli package (rerun-sdk), else `rerun` on PATH."""
    try:
        import rerun_cli

        bundled = Path(rerun_cli.__file__).parent / "rerun"
        if bundled.is_file():
            return bundled
    except ImportError:
        pass
    found = shutil.which("rerun")
    return Path(found) if found else None


def rerun_convert(binary: Path, mcap: Path, rrd: Path) -> None:
    """`rerun mcap convert MCAP -o RRD`; raises if it fails."""
    subprocess.run(
        [str(binary), "mcap", "convert", str(mcap), "-o", str(rrd)], check=True, capture_output=True
    )


def brec_import(path: Path):
    return load_log(path, ImportOptions())


def timed(fn, *args) -> tuple[float, object]:
    gc.collect()
    t0 = time.perf_counter()
    result = fn(*args)
    return time.perf_counter() - t0, result


def traced_peak(fn, *args) -> int:
    gc.collect()
    tracemalloc.start()
    try:
        fn(*args)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=2, help="timing runs of each (the best is reported)")
    parser.add_argument(
        "--no-fast-path", action="store_true", help="decode every message generically (no cdr_fast batches)"
    )
    args = parser.parse_args(argv)
    if args.no_fast_path:
        from brec_inspect.importers import topic_log

        topic_log.FAST_TYPES = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench_bag"
        t0 = time.perf_counter()
        ticks = write_bag(path, args.messages)
        size = sum(p.stat().st_size for p in path.iterdir())
        print(
            f"wrote {ticks * TOPICS + 1:,} messages ({ticks:,} ticks, {size / 1e6:.1f} MB) in "
            f"{time.perf_counter() - t0:.1f} s"
        )
        binary = rerun_binary()
        mcap = next(path.glob("*.mcap"))
        floor_s, import_s, rerun_s = [], [], []
        stream = None
        for _ in range(args.repeat):  # interleaved, so machine load hits all alike
            dt, n = timed(floor, path)
            floor_s.append(dt)
            dt, stream = timed(brec_import, path)
            import_s.append(dt)
            if binary is not None:
                rerun_s.append(timed(rerun_convert, binary, mcap, Path(tmp) / "bench.rrd")[0])
        assert stream is not None
        final = (
            stream.time_s.nbytes
            + stream.x.nbytes
            + stream.y.nbytes
            + (0 if stream.pose is None else stream.pose.nbytes)
        )
        floor_peak = traced_peak(floor, path)
        n_events = stream.n_samples
        del stream
        import_peak = traced_peak(brec_import, path)
        f, i = min(floor_s), min(import_s)
        print(f"floor  (read + deserialize {n:,} messages): {f:.2f} s  ({f / n * 1e6:.2f} us/message)")
        print(f"import (load_log -> event stream):          {i:.2f} s  ({i / n * 1e6:.2f} us/message)")
        print(f"time ratio import / floor: {i / f:.2f}  (target <= 1.5)")
        if rerun_s:
            r = min(rerun_s)
            print(f"rerun mcap convert (same .mcap -> .rrd):    {r:.2f} s  ({binary})")
            print(f"time ratio import / rerun mcap convert: {i / r:.2f}")
        else:
            print("rerun mcap convert: no Rerun binary found (rerun-sdk's rerun_cli or `rerun` on PATH)")
        print(f"events {n_events:,} (one per step of the {ticks:,} written)")
        limit = 2 * final + floor_peak
        print(
            f"final arrays {final / 1e6:.1f} MB; floor peak {floor_peak / 1e6:.1f} MB; import peak "
            f"{import_peak / 1e6:.1f} MB; limit 2 x final + floor peak = {limit / 1e6:.1f} MB "
            f"(ratio {import_peak / limit:.2f}, target <= 1)"
        )
        return 0 if i <= 1.5 * f and import_peak <= limit else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
