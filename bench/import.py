"""Import speed and memory of a large ROS2 bag, against the floor of reading it and `rerun mcap convert`.

Writes a ROS2 mcap-storage bag with N messages (default 1,000,000: eight sensor_msgs/Range topics and
geometry_msgs/Twist on /cmd_vel at 10 Hz, plus /wheel_base) in a temporary folder, then measures side by side:
  floor:   rosbags AnyReader reading every message and deserializing it, keeping nothing;
  import:  brec-inspect's ROS2 importer building the event stream (load_log), whole MCAP chunks at a time
           (importers/mcap_chunks.py);
  reader:  the same importer with the chunk path taken off, so every message comes through rosbags' reader
           (what it falls back to; the streams of the two must be identical, and are compared);
  rerun:   `rerun mcap convert` of the same .mcap file to an .rrd (the Rerun binary bundled with the
           rerun-sdk package, else `rerun` on PATH; skipped when there is none);
  cold:    a new Python process running load_log once (interpreter, imports, numba's cached code and the
           import), against the rerun process, wall time and peak RSS of each.
In-process times are the best of --repeat runs, interleaved. Targets (issues 4 and 17): import <= 1.5 x
floor and <= 1.0 x rerun; peak traced memory of the import <= 2 x the final arrays + the floor's own peak.

    .venv/bin/python -m bench.import [--messages N] [--repeat R] [--no-fast-path]
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import os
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
from brec_inspect.importers.rosbag import RosbagSource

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


def rerun_command(binary: Path, mcap: Path, rrd: Path) -> list[str]:
    """`rerun mcap convert MCAP -o RRD`."""
    return [str(binary), "mcap", "convert", str(mcap), "-o", str(rrd)]


def rerun_convert(binary: Path, mcap: Path, rrd: Path) -> None:
    """Runs `rerun mcap convert`; raises if it fails."""
    subprocess.run(rerun_command(binary, mcap, rrd), check=True, capture_output=True)


def brec_import(path: Path):
    return load_log(path, ImportOptions())


@contextlib.contextmanager
def reader_path():
    """The importer without its chunk path: every message through rosbags' reader."""
    chunked = RosbagSource.stream_chunks
    del RosbagSource.stream_chunks
    try:
        yield
    finally:
        RosbagSource.stream_chunks = chunked


def reader_import(path: Path):
    with reader_path():
        return brec_import(path)


COLD_IMPORT = (
    "import sys; from pathlib import Path; from brec_inspect.importers import load_log; "
    "load_log(Path(sys.argv[1]))"
)


RSS_PROBE = (
    "import os, sys\n"
    "pid = os.fork()\n"
    "if pid == 0:\n"
    "    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)\n"
    "    os.execv(sys.argv[1], sys.argv[1:])\n"
    "_, status, usage = os.wait4(pid, 0)\n"
    "print(usage.ru_maxrss)\n"
    "sys.exit(os.waitstatus_to_exitcode(status))\n"
)
"""Runs a command as its child and prints the child's peak RSS (KiB). Linux counts the memory of the process
that forked a child into its peak, so this small `python -S` forks it, not the benchmark (hundreds of MB)."""


def child(command: list[str]) -> tuple[float, int]:
    """Wall seconds and peak RSS (bytes) of a new process running `command`; raises if it fails."""
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-S", "-c", RSS_PROBE, *command], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode:
        raise RuntimeError(f"{command[0]} failed ({done.returncode}): {done.stderr[-400:]}")
    return wall, int(done.stdout.split()[-1]) * 1024


def same_stream(a, b) -> bool:
    return (
        np.array_equal(a.time_s, b.time_s)
        and np.array_equal(a.x, b.x)
        and np.array_equal(a.y, b.y)
        and a.source == b.source
        and a.gaps == b.gaps
        and a.start_time_ns == b.start_time_ns
    )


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


def load() -> str:
    return "load average " + ", ".join(f"{v:.2f}" for v in os.getloadavg())


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=2, help="timing runs of each (the best is reported)")
    parser.add_argument(
        "--no-fast-path",
        action="store_true",
        help="decode every message generically (no cdr_fast batches; chunks still walked whole)",
    )
    args = parser.parse_args(argv)
    if args.no_fast_path:
        from brec_inspect.importers import topic_log

        topic_log.FAST_TYPES = {}
    print(load())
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
        rrd = Path(tmp) / "bench.rrd"
        first_s, stream = timed(brec_import, path)  # numba's code loaded from its cache, typestores built
        floor_s, import_s, reader_s, rerun_s = [], [], [], []
        slow = None
        for _ in range(args.repeat):  # interleaved, so machine load hits all alike
            dt, n = timed(floor, path)
            floor_s.append(dt)
            dt, stream = timed(brec_import, path)
            import_s.append(dt)
            dt, slow = timed(reader_import, path)
            reader_s.append(dt)
            if binary is not None:
                rerun_s.append(timed(rerun_convert, binary, mcap, rrd)[0])
        assert stream is not None and slow is not None
        identical = same_stream(stream, slow)
        del slow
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
        with reader_path():
            reader_peak = traced_peak(brec_import, path)
        cold = child([sys.executable, "-c", COLD_IMPORT, str(path)])  # wall includes the probe's start
        cold_rerun = child(rerun_command(binary, mcap, rrd)) if binary is not None else None
        f, i, s = min(floor_s), min(import_s), min(reader_s)
        print(f"floor  (read + deserialize {n:,} messages): {f:.2f} s  ({f / n * 1e6:.2f} us/message)")
        print(f"import (load_log -> event stream):          {i:.2f} s  ({i / n * 1e6:.2f} us/message)")
        print(f"import, first call in this process:         {first_s:.2f} s")
        print(f"import through rosbags' reader (fallback):  {s:.2f} s  ({s / n * 1e6:.2f} us/message)")
        print(f"time ratio import / floor: {i / f:.2f}  (target <= 1.5)")
        print(f"time ratio import / reader path: {i / s:.2f}; event streams identical: {identical}")
        ok = i <= 1.5 * f and identical
        if rerun_s and cold_rerun is not None:
            r = min(rerun_s)
            print(f"rerun mcap convert (same .mcap -> .rrd):    {r:.2f} s  ({binary})")
            print(f"time ratio import / rerun mcap convert: {i / r:.2f}  (target <= 1.0)")
            print(
                f"cold processes: import {cold[0]:.2f} s, peak RSS {cold[1] / 1e6:.0f} MB; "
                f"rerun mcap convert {cold_rerun[0]:.2f} s, peak RSS {cold_rerun[1] / 1e6:.0f} MB; "
                f"time ratio {cold[0] / cold_rerun[0]:.2f}"
            )
            ok = ok and i <= r
        else:
            print("rerun mcap convert: no Rerun binary found (rerun-sdk's rerun_cli or `rerun` on PATH)")
            print(f"cold process: import {cold[0]:.2f} s, peak RSS {cold[1] / 1e6:.0f} MB")
        print(f"events {n_events:,} (one per step of the {ticks:,} written)")
        limit = 2 * final + floor_peak
        print(
            f"final arrays {final / 1e6:.1f} MB; floor peak {floor_peak / 1e6:.1f} MB; import peak "
            f"{import_peak / 1e6:.1f} MB (reader path {reader_peak / 1e6:.1f} MB); limit 2 x final + floor "
            f"peak = {limit / 1e6:.1f} MB (ratio {import_peak / limit:.2f}, target <= 1)"
        )
        print(load())
        return 0 if ok and import_peak <= limit else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
