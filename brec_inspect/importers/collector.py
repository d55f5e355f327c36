"""One topic's messages on their way into the event stream: rows built and checked in small batches (the
raw CDR bytes decoded in one call where a fast path exists) and handed, with their stamps, to the aligner."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from brec_inspect.errors import LogReadError
from brec_inspect.importers.alignment import Aligner, times_ns
from brec_inspect.importers.fields import header_stamp_getter
from brec_inspect.importers.messages import TopicPlan
from brec_inspect.importers.steps import StepAligner

BATCH = 1024
"""Messages per batch: large enough for vectorized decoding, small enough to keep memory flat."""


def _no_fast_path(raws: list[bytes]) -> None:
    return None


def _raw_bytes(raw: bytes | np.ndarray) -> bytes:
    return raw if isinstance(raw, bytes) else raw.tobytes()


class TopicCollector:
    """Rows of one topic, batched: checks them and hands each batch to the aligner."""

    def __init__(
        self,
        where: str,
        plan: TopicPlan,
        slot: int,
        aligner: Aligner | StepAligner,
        first: Any,
        header_time: bool,
        t0_ns: int,
        fast: tuple[Callable, Callable] | None = None,
    ) -> None:
        """`fast`: (batch decoder from cdr_fast, generic decoder): the rows are then raw CDR messages."""
        self.where = where
        self.fast = fast
        self.t0_ns = t0_ns
        self.plan = plan
        self.slot = slot
        self.aligner = aligner
        self.times: list[int] = []
        self.rows: list[Any] = []
        self.flushed = 0
        self.stamp = header_stamp_getter(first) if header_time and first is not None else None
        self.last_stamp: int | None = None
        self.progress: Callable[[int], None] | None = None
        row = plan.extraction.row
        times, rows = self.times, self.rows
        times_append, rows_append = times.append, rows.append
        stamp = self.stamp
        flush = self.flush

        if fast is not None:

            def add_raw(t: int, raw: bytes) -> None:
                rows_append(raw)
                times_append(t)
                if len(times) >= BATCH:
                    flush()

            self.add = add_raw
            return

        def fail(err: Exception) -> LogReadError:
            del rows[len(times) :]
            return LogReadError(
                f"{where}: {plan.topic} message {self.seen}: "
                f"cannot read {', '.join(plan.extraction.fields)}: "
                f"{type(err).__name__}: {err}"
            )

        if stamp is None:

            def add(t: int, msg: Any) -> None:
                try:
                    rows_append(row(msg))
                except Exception as err:  # the message lacks the field, or it has the wrong type
                    raise fail(err) from err
                times_append(t)
                if len(times) >= BATCH:
                    flush()

        else:

            def add(t: int, msg: Any) -> None:
                try:
                    rows_append(row(msg))
                    times_append(stamp(msg))
                except Exception as err:
                    raise fail(err) from err
                if len(times) >= BATCH:
                    flush()

        self.add = add

    @property
    def seen(self) -> int:
        return self.flushed + len(self.times)

    def flush(self) -> None:
        if not self.times:
            return
        plan = self.plan
        rows = self._decode_raw() if self.fast is not None else self.rows
        try:
            values = plan.extraction.to_matrix(rows)
        except (ValueError, TypeError, IndexError) as err:
            text = str(err)
            if text.startswith("row "):
                i, _, rest = text[4:].partition(":")
                text = f"message {self.flushed + int(i)}:{rest}" if i.isdigit() else text
            raise LogReadError(f"{self.where}: {plan.topic}: {text}") from err
        times = times_ns(self.times, lambda i: f"{self.where}: {plan.topic} message {self.flushed + i}")
        bad = ~np.isfinite(values)
        if bad.any():
            i, j = (int(v) for v in np.argwhere(bad)[0])
            raise LogReadError(
                f"{self.where}: {plan.topic} message {self.flushed + i} ({self._clock(times[i])}): "
                f"{plan.extraction.names[j]} is {values[i, j]}"
            )
        if self.stamp is not None:
            self._check_stamps(times)
        self.add_values(times, values)
        self.times.clear()
        self.rows.clear()

    def decode_rows(
        self, raws: np.ndarray | list[bytes], decode: Callable[[bytes], Any] | None = None
    ) -> np.ndarray | None:
        """The values of a batch of raw CDR messages (an (n, length) uint8 matrix, or a list of bytes: a
        topic's share of an MCAP chunk), for `add_values`: the fast batch decoder's where its layout fits
        and its first message agrees with the generic decoder (as in `flush`), else the generic decoder's
        (this collector's, else `decode`) message by message. None where a message does not decode or its
        row does not fit, or the times are header stamps: the reader's path then names the problem."""
        if self.stamp is not None or not len(raws):
            return None
        extraction = self.plan.extraction
        generic = decode if self.fast is None else self.fast[1]
        if self.fast is not None:
            fast = self.fast[0](raws)
            if fast is not None:
                try:
                    if self._fast_agrees(fast, generic(_raw_bytes(raws[0]))):
                        return extraction.to_matrix(fast)
                except Exception:
                    return None
        if generic is None:
            return None
        try:
            return extraction.to_matrix([extraction.row(generic(_raw_bytes(raw))) for raw in raws])
        except Exception:  # the reader's path names the message and the reason
            return None

    def add_values(self, times: np.ndarray, values: np.ndarray) -> None:
        """A batch of `decode_rows` values (finite) and their int64 log times, straight to the aligner."""
        self.aligner.add(self.slot, times, values)
        self.flushed += len(times)
        if self.progress is not None:
            self.progress(len(times))

    def _decode_raw(self) -> Any:
        """Rows from a batch of raw messages: the fast batch decoder where its layout fits and its first
        message agrees with the generic decoder, else the generic decoder message by message."""
        assert self.fast is not None
        batch, decode = self.fast
        raws = self.rows
        extraction = self.plan.extraction
        fast = batch(raws)
        if fast is not None:
            if self._fast_agrees(fast, self._decode_one(decode, raws[0], 0)):
                return fast
            # A type that only shares the name: the generic decoder from now on (the rows stay raw bytes).
            self.fast = (_no_fast_path, decode)
        rows = []
        for i, raw in enumerate(raws):
            msg = self._decode_one(decode, raw, i)
            try:
                rows.append(extraction.row(msg))
            except Exception as err:
                raise LogReadError(
                    f"{self.where}: {self.plan.topic} message {self.flushed + i}: cannot read "
                    f"{', '.join(extraction.fields)}: {type(err).__name__}: {err}"
                ) from err
        return rows

    def _fast_agrees(self, fast: Any, first_message: Any) -> bool:
        """Whether the fast batch decoder's first row is the generic decoder's row of the first message (a
        type that only shares the name with the one the fast decoder knows gives other values)."""
        extraction = self.plan.extraction
        expected = extraction.to_matrix([extraction.row(first_message)])
        return np.array_equal(extraction.to_matrix(fast[:1]), expected, equal_nan=True)

    def _decode_one(self, decode: Callable, raw: bytes, i: int) -> Any:
        try:
            return decode(raw)
        except Exception as err:
            raise LogReadError(
                f"{self.where}: {self.plan.topic} message {self.flushed + i} ({self._clock(self.times[i])}): "
                f"does not decode: {type(err).__name__}: {' '.join(str(err).split())[:200]}"
            ) from err

    def _check_stamps(self, times: np.ndarray) -> None:
        zero = np.flatnonzero(times <= 0)
        if zero.size:
            i = int(zero[0])
            raise LogReadError(
                f"{self.where}: {self.plan.topic} message {self.flushed + i}: "
                f"header stamp is {int(times[i])} "
                "(unset); use --time log"
            )
        previous = np.r_[self.last_stamp if self.last_stamp is not None else times[0], times[:-1]]
        back = np.flatnonzero(times < previous)
        if back.size:
            i = int(back[0])
            raise LogReadError(
                f"{self.where}: {self.plan.topic} message {self.flushed + i}: header time goes backwards "
                f"({self._clock(previous[i])} -> {self._clock(times[i])}); use --time log"
            )
        self.last_stamp = int(times[-1])

    def _clock(self, t_ns: int | np.integer) -> str:
        """A message time for error messages: seconds from the log's start (log time), else absolute."""
        t = int(t_ns)
        if self.stamp is None and self.t0_ns and t >= self.t0_ns:
            return f"t={(t - self.t0_ns) / 1e9:.3f} s"
        return f"stamp {t / 1e9:.9f} s"
