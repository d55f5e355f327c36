"""The event stream: the one value type every part of brec-inspect passes around.

A demonstration θ = (e_1, ..., e_N) with e_t = (x_t, y_t) (paper, eq. 1–2): per sample a time, the sensor
vector x_t and the action vector y_t, plus the channel names and where each channel came from.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from brec_inspect.errors import BrecError, LogReadError

DEFAULT_RATE_HZ = 10.0
"""The paper logs 'at about 10 Hz' (section IV)."""

DEFAULT_MAX_GAP_S = 1.0
"""A hold of the last value longer than this is reported as a gap."""


SAME_RATE_TOLERANCE = 0.1
"""A log whose median rate is within 10 % of the clock's is taken as logged at that rate (see resample)."""


@dataclass(frozen=True)
class Gap:
    """A stretch of the log with no new sample for longer than the gap limit."""

    start_s: float
    end_s: float

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


@dataclass(frozen=True)
class StreamSource:
    """Where a stream came from: the file, its format, per channel the column or topic/field, and the
    importer's notes on what it read and what it left out (a topic it could not decode, a text column, a
    count it did not trust), which every command that reads the log prints on stderr."""

    path: str
    format: str
    channels: Mapping[str, str] = field(default_factory=dict)
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class EventStream:
    """A demonstration θ: times, sensor matrix x (T × n_sensors) and action matrix y (T × n_actions).

    `time_s` counts seconds from the log's first event; `start_time_ns` is that event's absolute time
    (nanoseconds since the Unix epoch, 0 when the log has no absolute clock). `pose` is the robot's path
    (T × 3: x, y, heading) when the log has one; it is shown, never scored.
    """

    time_s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    sensor_names: tuple[str, ...]
    action_names: tuple[str, ...]
    source: StreamSource
    start_time_ns: int = 0
    pose: np.ndarray | None = None
    gaps: tuple[Gap, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.time_s)
        if self.x.shape != (n, len(self.sensor_names)):
            raise ValueError(f"x has shape {self.x.shape}, expected ({n}, {len(self.sensor_names)})")
        if self.y.shape != (n, len(self.action_names)):
            raise ValueError(f"y has shape {self.y.shape}, expected ({n}, {len(self.action_names)})")
        if self.pose is not None and self.pose.shape[0] != n:
            raise ValueError(f"pose has {self.pose.shape[0]} rows, expected {n}")

    @property
    def n_samples(self) -> int:
        return len(self.time_s)

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0]) if self.n_samples else 0.0

    @property
    def rate_hz(self) -> float:
        """The median sampling rate (0 for fewer than two samples)."""
        if self.n_samples < 2:
            return 0.0
        dt = float(np.median(np.diff(self.time_s)))
        return 1.0 / dt if dt > 0 else 0.0

    @property
    def events(self) -> np.ndarray:
        """e_t = (x_t, y_t) as one T × (n_sensors + n_actions) matrix."""
        return np.hstack([self.x, self.y])

    @property
    def channel_names(self) -> tuple[str, ...]:
        return self.sensor_names + self.action_names

    def slice(self, start: int, stop: int) -> EventStream:
        """Samples [start, stop), times re-based so the slice starts at 0."""
        t = self.time_s[start:stop]
        t0 = float(t[0]) if len(t) else 0.0
        t1 = float(t[-1]) if len(t) else 0.0
        return dataclasses.replace(
            self,
            time_s=t - t0,
            x=self.x[start:stop],
            y=self.y[start:stop],
            pose=None if self.pose is None else self.pose[start:stop],
            start_time_ns=self.start_time_ns + round(t0 * 1e9),
            gaps=tuple(
                Gap(g.start_s - t0, g.end_s - t0) for g in self.gaps if g.end_s > t0 and g.start_s < t1
            ),
        )


def validate(stream: EventStream) -> EventStream:
    """Refuse what no recognizer can use: no samples, NaN/inf values, time going backwards.

    Raises:
        LogReadError: naming the file, the channel and the sample index of the first bad value.
    """
    where = stream.source.path
    if stream.n_samples == 0:
        raise LogReadError(f"{where}: the log holds no samples")
    if not np.all(np.isfinite(stream.time_s)):
        i = int(np.flatnonzero(~np.isfinite(stream.time_s))[0])
        raise LogReadError(f"{where}: time is not a finite number at sample {i}")
    backwards = np.flatnonzero(np.diff(stream.time_s) < 0)
    if backwards.size:
        i = int(backwards[0]) + 1
        raise LogReadError(
            f"{where}: time goes backwards at sample {i} "
            f"({stream.time_s[i - 1]:.6g} s -> {stream.time_s[i]:.6g} s)"
        )
    for matrix, names in ((stream.x, stream.sensor_names), (stream.y, stream.action_names)):
        bad = ~np.isfinite(matrix)
        if bad.any():
            i, j = (int(v) for v in np.argwhere(bad)[0])
            raise LogReadError(
                f"{where}: channel {names[j]!r} is {matrix[i, j]} at sample {i} (t={stream.time_s[i]:.6g} s)"
            )
    return stream


def resample(
    stream: EventStream, rate_hz: float = DEFAULT_RATE_HZ, max_gap_s: float = DEFAULT_MAX_GAP_S
) -> EventStream:
    """Put the stream on a fixed clock t_k = k / rate, holding the last value seen by t_k.

    Holding (rather than interpolating) is what a controller reading its sensors at that clock would see,
    and it never invents values between two keyboard commands. Stretches with no new sample for longer
    than `max_gap_s` are still held (a recognizer needs a value) but are listed in `gaps`, so the caller
    can report them instead of bridging them silently.

    "Seen by t_k" is "at or before t_k" for a log at another rate. A log already logged at this rate
    (median step within `SAME_RATE_TOLERANCE` of 1 / rate) is already on the clock, its steps jittering
    by a few ms (which add up to a drift against fixed ticks): there each step of the log advances the
    clock by its own length rounded to whole ticks, so an event is one tick, none is dropped or doubled by
    the jitter, and only a missing step (two periods) is held. There each tick keeps its step's own time
    (a held tick: its step's time plus whole periods), so times stay the log's: a log whose steps are 4 %
    longer than the period does not drift 40 s from its own clock over 1000 s.
    """
    if rate_hz <= 0:
        raise BrecError(f"rate_hz must be positive, got {rate_hz}")
    if stream.n_samples == 0:
        return stream
    t = stream.time_s - stream.time_s[0]
    ticks = None
    if same_rate(stream, rate_hz):
        ticks = np.r_[0, np.cumsum(np.rint(np.diff(t) * rate_hz).astype(np.int64))]
        n_out = int(ticks[-1]) + 1
    else:
        n_out = int(np.floor(t[-1] * rate_hz + 1e-9)) + 1
    check_resampling(stream, rate_hz, n_out)  # before anything of that length is allocated
    if ticks is not None:
        index = np.searchsorted(ticks, np.arange(n_out), side="right") - 1
    else:
        index = np.searchsorted(t, np.arange(n_out, dtype=np.float64) / rate_hz + 1e-9, side="right") - 1
    clock = np.arange(n_out, dtype=np.float64) / rate_hz
    index = np.clip(index, 0, stream.n_samples - 1)
    if ticks is not None:  # the log's own times (see above), not the fixed ticks
        clock = t[index] + (np.arange(n_out) - ticks[index]) / rate_hz
    return dataclasses.replace(
        stream,
        time_s=clock,
        x=stream.x[index],
        y=stream.y[index],
        pose=None if stream.pose is None else stream.pose[index],
        start_time_ns=stream.start_time_ns + round(float(stream.time_s[0]) * 1e9),
        gaps=_merge_gaps(
            [Gap(g.start_s - float(stream.time_s[0]), g.end_s - float(stream.time_s[0])) for g in stream.gaps]
            + find_gaps(t, max_gap_s)
        ),
    )


MAX_UPSAMPLING = 50
"""The fixed clock may hold at most this many samples per sample of the log: more would be values invented by
holding (a log in milliseconds read as seconds, a clock that jumps by days), not a log put on a clock."""


def check_resampling(stream: EventStream, rate_hz: float, n_out: int) -> None:
    """Refuse a resampling that would invent far more samples than the log holds.

    Raises:
        LogReadError: naming the log, its median rate, the target rate and what to do.
    """
    if n_out <= MAX_UPSAMPLING * max(stream.n_samples, 1) + 1:
        return
    steps = np.diff(stream.time_s)
    median = float(np.median(steps))
    longest = float(steps.max())
    if median * rate_hz > 10:
        why = (
            f"the log's median step is {median:.4g} s ({1 / median:.3g} Hz); if its times are milliseconds "
            "or microseconds, convert them to seconds (or read it with --time-column none --rate HZ)"
        )
    else:
        why = f"the clock jumps by {longest:.4g} s between two samples; cut the log at the jump"
    raise LogReadError(
        f"{stream.source.path}: putting its {stream.n_samples} samples on the {rate_hz:g} Hz clock would "
        f"make {n_out} samples ({n_out / max(stream.n_samples, 1):.0f}x as many): {why}; refused"
    )


def same_rate(stream: EventStream, rate_hz: float) -> bool:
    """True when the stream's median step is 1 / rate_hz within SAME_RATE_TOLERANCE (see `resample`)."""
    return stream.n_samples >= 2 and abs(stream.rate_hz / rate_hz - 1.0) <= SAME_RATE_TOLERANCE


def _merge_gaps(gaps: Sequence[Gap]) -> tuple[Gap, ...]:
    """Gaps the stream already knew (an importer's stale topics) together with the resampling's own."""
    out: list[Gap] = []
    for g in sorted(gaps, key=lambda g: (g.start_s, g.end_s)):
        if out and g.start_s <= out[-1].end_s:
            out[-1] = Gap(out[-1].start_s, max(out[-1].end_s, g.end_s))
        else:
            out.append(g)
    return tuple(out)


def find_gaps(time_s: np.ndarray, max_gap_s: float) -> list[Gap]:
    """Every interval between consecutive samples longer than `max_gap_s`."""
    dt = np.diff(time_s)
    return [Gap(float(time_s[i]), float(time_s[i + 1])) for i in np.flatnonzero(dt > max_gap_s)]


def with_lags(stream: EventStream, lags: Sequence[int] = (), differences: bool = False) -> EventStream:
    """Append lagged sensor values x_{t-k} and/or first differences x_t − x_{t-1} to x (paper, section II).

    "By adding lagged state variables to the sensor vector, the behaviors can be viewed as purely
    reactive while still being able to handle dynamical models." The first samples, which have no past,
    repeat the first value (so a difference there is 0).
    """
    columns = [stream.x]
    names = list(stream.sensor_names)
    for k in lags:
        if k <= 0:
            raise BrecError(f"a lag must be a positive number of samples, got {k}")
        idx = np.maximum(np.arange(stream.n_samples) - k, 0)
        columns.append(stream.x[idx])
        names += [f"{n}[t-{k}]" for n in stream.sensor_names]
    if differences:
        prev = stream.x[np.maximum(np.arange(stream.n_samples) - 1, 0)]
        columns.append(stream.x - prev)
        names += [f"d_{n}" for n in stream.sensor_names]
    return dataclasses.replace(stream, x=np.hstack(columns), sensor_names=tuple(names))
