"""Putting every channel on [0, 1]: the scaler a skill library is fitted with and scales every log by.

The paper rescales every value to a number between 0 and 1 (section IV); how, decides whether a log in
other units (IR counts, metres of a Range message, another robot's ambient light) reads the same.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from brec_inspect.errors import BrecError
from brec_inspect.segmentation.quiet import NOISE_WIDTH, noise_level, rest_level
from brec_inspect.stream import EventStream

REST_ANCHORING = False
"""Whether `train` anchors every sensor's scaling at its rest level (`rest_anchor`; measured and not
made the default, docs/experiments.md "Ranges in metres on our own random domains")."""

QUANTILE_SCALING = False
"""Whether `train` fits the quantile scaler (`ChannelScaler` with knots: unit-free, the same for
counts and metres) rather than the paper's min–max. Measured (`bench.accuracy`, `bench.devset`, README):
with the recognizers' settings chosen for min–max scaling, quantile scaling with Context-Comparison lost
against min–max with the paper's three on our own draws (tuning tasks 97.8 % / F1 0.90 → 93.6 % / 0.70;
a library and tasks from random domains, draw 9001, 62.1 % / 0.47 → 44.6 % / 0.35; S-Comparison's σ
drowns in the noise floor, which the quantiles spread over most of [0, 1], and no frame stays quiet),
while it made the three formats of the independent set agree (frame accuracy spread 0.125 → 0.024). So
min–max stays the default until the recognizers and the quiet frames are tuned for quantile units."""

SCALER_KNOTS = 1025
"""How many quantiles of each channel's training values a ChannelScaler keeps: with fewer distinct values
than this (a Khepera's integer IR counts, keyboard wheel commands) every value the demonstrations held is
a knot, so the scaling is exactly invariant to any increasing change of unit on them."""


@dataclass(frozen=True)
class ChannelScaler:
    """Maps every channel onto [0, 1], fitted on a skill library's demonstrations and stored with it.

    Two kinds. Min–max (`knots` None, the paper's "rescaled to a number between 0 and 1", the library's
    default and every library written before quantiles): the range of the training values. Quantile
    (`knots` given): a value becomes the share of training values below it (the empirical CDF, ties at
    their mid-rank, linear between the stored quantiles), which depends only on the order of the values, so
    a log in other units (raw IR counts, metres of a Range message, an offset or gain on a sensor) scales
    the same as long as its library was trained in those units too. Values outside the training range take
    the level of the nearest end of it and are counted as clipped; the count is returned (an analysis warns
    with it, brec_inspect.analysis.clipping_warning). A constant channel reads 0.5 (quantile).

    Either kind may be *anchored at rest* (`anchor` given, see `rest_anchor`): an anchored channel is first
    read as how far beyond its noise band round its rest level it is, on the side where it sees
    something, `max(0, o · (x − rest) − band)`, and that distance is scaled. A count that rises with
    nearness and a range in metres that falls with it then both read 0 with nothing in sight, whatever
    the noise of the floor, and rise with what comes into sight.
    """

    channel_names: tuple[str, ...]
    low: np.ndarray
    high: np.ndarray
    knots: np.ndarray | None = None  # (n_channels, SCALER_KNOTS) quantiles, non-decreasing per row
    anchor: np.ndarray | None = None  # (3, n_channels): orientation (+1, -1; 0 not anchored), rest, band

    def __post_init__(self) -> None:
        n = len(self.channel_names)
        if self.low.shape != (n,) or self.high.shape != (n,):
            raise BrecError(f"a scaler for {n} channels needs {n} low and high values")
        if self.knots is not None and (
            self.knots.ndim != 2 or self.knots.shape[0] != n or np.any(np.diff(self.knots, axis=1) < 0)
        ):
            raise BrecError(f"a scaler's knots must be {n} non-decreasing rows, got shape {self.knots.shape}")
        if self.anchor is not None and (
            self.anchor.shape != (3, n)
            or not np.all(np.isin(self.anchor[0], (-1.0, 0.0, 1.0)))
            or not np.all(np.isfinite(self.anchor))
            or np.any(self.anchor[2] < 0)
        ):
            raise BrecError(
                f"a scaler's rest anchor must be 3 finite rows of {n} (orientation -1/0/1, rest, band ≥ 0)"
            )

    @classmethod
    def fit(
        cls,
        streams: Sequence[EventStream],
        n_knots: int = SCALER_KNOTS,
        quantile: bool = True,
        anchor: np.ndarray | None = None,
    ) -> ChannelScaler:
        """Fitted on the events of `streams`; `quantile` False: min–max of the raw values (the paper's);
        `anchor` (`rest_anchor`): the channels it anchors are scaled as distances beyond their rest."""
        if not streams:
            raise BrecError("cannot fit a scaler on no demonstrations")
        names = streams[0].channel_names
        for s in streams[1:]:
            if s.channel_names != names:
                raise BrecError(
                    f"demonstrations have different channels: {list(names)} vs {list(s.channel_names)}"
                )
        events = anchored(np.vstack([s.events for s in streams]), anchor)
        if not quantile:
            return cls(names, events.min(axis=0), events.max(axis=0), anchor=anchor)
        # "inverted_cdf" keeps every knot a value the demonstrations really held (see SCALER_KNOTS).
        knots = np.quantile(events, np.linspace(0.0, 1.0, n_knots), axis=0, method="inverted_cdf").T
        return cls(names, events.min(axis=0), events.max(axis=0), np.ascontiguousarray(knots), anchor)

    @property
    def is_quantile(self) -> bool:
        return self.knots is not None

    def same_as(self, other: ChannelScaler) -> bool:
        """Whether `other` scales every value exactly as this one does (same kind, same numbers)."""

        def same(a: np.ndarray | None, b: np.ndarray | None) -> bool:
            return (a is None) == (b is None) and (a is None or np.array_equal(a, b))

        return (
            self.channel_names == other.channel_names
            and same(self.low, other.low)
            and same(self.high, other.high)
            and same(self.knots, other.knots)
            and same(self.anchor, other.anchor)
        )

    def scale_values(self, events: np.ndarray) -> np.ndarray:
        """Raw events (T × n_channels, in the scaler's channel order) on [0, 1] (not clipped for min–max)."""
        return self._scale_anchored(anchored(np.asarray(events, dtype=np.float64), self.anchor))

    def _scale_anchored(self, events: np.ndarray) -> np.ndarray:
        """`scale_values` of events the anchor has already been applied to."""
        if self.knots is None:
            span = np.where(self.high > self.low, self.high - self.low, 1.0)
            return (events - self.low) / span
        out = np.empty_like(events)
        levels = np.linspace(0.0, 1.0, self.knots.shape[1])
        for c, row in enumerate(self.knots):
            values, index = np.unique(row, return_inverse=True)
            # a value held by many knots (a tie) sits at the middle of the share of values it holds
            mid = np.bincount(index, weights=levels) / np.bincount(index)
            if len(values) == 1:
                out[:, c] = 0.5
            else:
                out[:, c] = np.interp(events[:, c], values, mid)
        return out

    def zero_levels(self) -> np.ndarray:
        """Every channel's scaled level of a raw 0, on [0, 1]: for a velocity command (wheel speeds, a
        twist, in any unit), standing still."""
        return np.clip(self.scale_values(np.zeros((1, len(self.channel_names))))[0], 0.0, 1.0)

    def raw_values(self, levels: np.ndarray) -> np.ndarray:
        """The raw values that scale to `levels` (T × k, the first k channels): `scale_values` undone."""
        levels = np.atleast_2d(np.asarray(levels, dtype=np.float64))
        out = np.empty_like(levels)
        for c in range(levels.shape[1]):
            if self.knots is None:
                span = self.high[c] - self.low[c] if self.high[c] > self.low[c] else 1.0
                out[:, c] = self.low[c] + levels[:, c] * span
                continue
            values, index = np.unique(self.knots[c], return_inverse=True)
            mid = np.bincount(index, weights=np.linspace(0.0, 1.0, self.knots.shape[1])) / np.bincount(index)
            out[:, c] = np.interp(levels[:, c], mid, values) if len(values) > 1 else values[0]
        if self.anchor is not None:  # a distance beyond the band back to a reading (0: the rest level)
            o, rest, band = self.anchor[:, : out.shape[1]]
            beyond = np.where(out > 0, out + band, 0.0)
            out = np.where(o != 0, rest + o * beyond, out)
        return out

    def transform(self, stream: EventStream) -> tuple[EventStream, int]:
        """The scaled stream and how many values lay outside the training range (clipped into [0, 1])."""
        if stream.channel_names != self.channel_names:
            raise BrecError(
                f"{stream.source.path}: log channels {list(stream.channel_names)} do not match "
                f"the scaler's {list(self.channel_names)}"
            )
        events = anchored(stream.events, self.anchor)
        clipped = int(np.count_nonzero((events < self.low) | (events > self.high)))
        scaled = np.clip(self._scale_anchored(events), 0.0, 1.0)
        n_x = len(stream.sensor_names)
        return dataclasses.replace(stream, x=scaled[:, :n_x], y=scaled[:, n_x:]), clipped

    def to_dict(self) -> dict:
        out: dict = {
            "channel_names": list(self.channel_names),
            "low": [float(v) for v in self.low],
            "high": [float(v) for v in self.high],
        }
        if self.knots is not None:
            out["knots"] = self.knots.tolist()
        if self.anchor is not None:
            out["anchor"] = self.anchor.tolist()
        return out

    @classmethod
    def from_dict(cls, data: Mapping) -> ChannelScaler:
        knots, anchor = data.get("knots"), data.get("anchor")
        return cls(
            tuple(data["channel_names"]),
            np.asarray(data["low"], dtype=np.float64),
            np.asarray(data["high"], dtype=np.float64),
            None if knots is None else np.asarray(knots, dtype=np.float64),
            None if anchor is None else np.asarray(anchor, dtype=np.float64),
        )


def anchored(events: np.ndarray, anchor: np.ndarray | None) -> np.ndarray:
    """Events with every anchored channel read as its distance beyond its noise band, on the side where
    it sees something (0 at rest and on the other side); other channels as they are."""
    if anchor is None:
        return events
    o, rest, band = anchor
    distance = np.maximum(o * (events - rest) - band, 0.0)
    return np.where(o != 0, distance, events)


ORIENTATION_QUANTILES = (0.001, 0.999)
"""Where a sensor's range is taken to end when deciding on which side of its rest level it sees
something (not its extremes: one spike must not decide)."""


def rest_anchor(demonstrations: Mapping[str, Sequence[EventStream]]) -> np.ndarray:
    """The anchor (`ChannelScaler.anchor`) of every sensor of the demonstrations (raw units); actions are
    not anchored.

    A sensor's rest level and noise are the quiet frames' (brec_inspect.segmentation.quiet: its median
    over all demonstrations, and its robust spread in the skill that keeps it quietest), here in raw
    units, and its band is NOISE_WIDTH of those. It sees something on the side of its rest level where
    its range reaches further (a count rises towards 1023, a range falls towards 0).
    """
    streams = [s for items in demonstrations.values() for s in items]
    x = np.vstack([s.x for s in streams])
    rest = rest_level(streams)
    low, high = np.quantile(x, ORIENTATION_QUANTILES, axis=0)
    orientation = np.where(high - rest >= rest - low, 1.0, -1.0)
    band = NOISE_WIDTH * noise_level(demonstrations, rest)
    pad = np.zeros(len(streams[0].action_names))
    return np.vstack([np.concatenate([row, pad]) for row in (orientation, rest, band)])
