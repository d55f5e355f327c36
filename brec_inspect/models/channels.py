"""Putting a stream's channels in a skill library's order: the one place that maps names to columns."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from brec_inspect.errors import LibraryError
from brec_inspect.stream import EventStream


def align_channels(
    stream: EventStream, sensor_names: Sequence[str], action_names: Sequence[str]
) -> EventStream:
    """The stream with its sensors and actions in the given order (same names and roles required).

    Raises:
        LibraryError: the stream's sensors or actions are not exactly the given ones; the message names
            both lists, so the user can see what to rename.
    """
    sensors, actions = tuple(sensor_names), tuple(action_names)
    if stream.sensor_names == sensors and stream.action_names == actions:
        return stream
    if set(stream.sensor_names) != set(sensors) or set(stream.action_names) != set(actions):
        raise LibraryError(
            f"{stream.source.path}: the log's channels do not fit the skill library: log has sensors "
            f"{list(stream.sensor_names)} and actions {list(stream.action_names)}, the library was "
            f"trained on sensors {list(sensors)} and actions {list(actions)} "
            "(rename with --map OLD=NEW or choose channels with --sensors/--actions)"
        )
    return dataclasses.replace(
        stream, x=stream.x[:, [stream.sensor_names.index(n) for n in sensors]],
        y=stream.y[:, [stream.action_names.index(n) for n in actions]], sensor_names=sensors,
        action_names=actions,
    )  # fmt: skip


def roles_in_order(
    channel_names: Sequence[str], like: EventStream
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """`channel_names` (e.g. a scaler's, sensors first) split into sensors and actions by the roles the
    channels have in `like`.

    Raises:
        LibraryError: the names are not `like`'s channels with its sensors first.
    """
    names = tuple(channel_names)
    sensors = tuple(n for n in names if n in like.sensor_names)
    actions = tuple(n for n in names if n in like.action_names)
    if (
        sensors + actions != names
        or len(sensors) != len(like.sensor_names)
        or len(actions) != len(like.action_names)
    ):
        raise LibraryError(
            f"{like.source.path}: channels {list(like.channel_names)} do not fit the skill library's "
            f"{list(names)}"
        )
    return sensors, actions
