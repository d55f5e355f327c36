"""The log-reading options every command that reads a log shares (`info`, `train`, `segment`, `report`,
the viewer), declared once so they mean the same thing everywhere."""

from __future__ import annotations

import functools
import inspect
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

from brec_inspect.errors import BrecError
from brec_inspect.importers.base import ImportOptions
from brec_inspect.segmentation.combine import COMBINED, RECOGNIZERS

_LOG = "Reading the log"

LogArgument = Annotated[
    Path, typer.Argument(help="A log: Khepera CSV, ROS1 .bag, ROS2 bag (folder, .db3 or .mcap), MCAP file.")
]
Skills = Annotated[
    Path | None,
    typer.Option("--skills", help="Skill library (.brec). Default: the library shipped in the package."),
]


METHOD_CHOICES = (COMBINED, *RECOGNIZERS)
"""What --method takes, the default first (the order `--help` shows them in)."""


def _known_method(value: str) -> str:
    # A callback rather than click.Choice: a wrong value is then one line, not click's usage box.
    if value not in METHOD_CHOICES:
        raise BrecError(f"--method must be one of {', '.join(METHOD_CHOICES)}, got {value!r}")
    return value


Method = Annotated[
    str,
    typer.Option(
        "--method",
        callback=_known_method,
        metavar="[" + "|".join(METHOD_CHOICES) + "]",
        help="Activity the segments come from: combined (every recognizer, the default), beta, aann, s, "
        "context.",
    ),
]

Sensors = Annotated[
    str | None,
    typer.Option(
        "--sensors",
        help="Sensor channels: CSV column names or globs ('prox*'), or ROS/MCAP topics and fields "
        "('/proximity', '/odom:twist.twist.angular.z'), comma-separated. Default: auto-detect.",
        rich_help_panel=_LOG,
    ),
]
Actions = Annotated[
    str | None,
    typer.Option(
        "--actions",
        help="Action channels, same syntax as --sensors ('motor_l,motor_r', '/cmd_vel'). "
        "Default: auto-detect.",
        rich_help_panel=_LOG,
    ),
]
Rate = Annotated[
    float | None,
    typer.Option(
        "--rate",
        help="Resample topic logs onto this clock in Hz (default: one event per sensor step); "
        "also the clock of CSVs without a time column.",
        rich_help_panel=_LOG,
    ),
]
Delimiter = Annotated[
    str | None,
    typer.Option("--delimiter", help="CSV delimiter (default: sniffed).", rich_help_panel=_LOG),
]
TimeColumn = Annotated[
    str | None,
    typer.Option(
        "--time-column",
        help="CSV column holding time in seconds, or 'none' to use --rate (default: 'time' if present).",
        rich_help_panel=_LOG,
    ),
]
NoHeader = Annotated[
    bool,
    typer.Option(
        "--no-header", help="The CSV has no header row (columns are named c0, c1, ...).", rich_help_panel=_LOG
    ),
]
RosDistro = Annotated[
    str,
    typer.Option(
        "--ros-distro", help="Typestore for ROS2 bags without message definitions.", rich_help_panel=_LOG
    ),
]
TimeSource = Annotated[
    str,
    typer.Option(
        "--time", help="'log' (bag receive time) or 'header' (header stamps).", rich_help_panel=_LOG
    ),
]
WheelBase = Annotated[
    float | None,
    typer.Option(
        "--wheel-base",
        help="Distance between the wheels, in the length unit of the Twist's linear speed (metres for "
        "m/s): Twist commands become left/right wheel speeds. Default: the bag's /wheel_base topic, if any.",
        rich_help_panel=_LOG,
    ),
]
LaserSectors = Annotated[
    int,
    typer.Option(
        "--laser-sectors",
        help="LaserScan topics become this many sectors (minimum range in each).",
        rich_help_panel=_LOG,
    ),
]
MaxGap = Annotated[
    float,
    typer.Option(
        "--max-gap",
        help="Report holds of the last value longer than this many seconds.",
        rich_help_panel=_LOG,
    ),
]
ChannelMap = Annotated[
    list[str] | None,
    typer.Option(
        "--map",
        help="Rename a log channel to fit a skill library: OLD=NEW (repeatable).",
        rich_help_panel=_LOG,
    ),
]


def split_list(value: str | None) -> tuple[str, ...] | None:
    if value is None:
        return None
    items = tuple(v.strip() for v in value.split(",") if v.strip())
    if not items:
        raise BrecError(f"empty channel list: {value!r}")
    return items


def parse_map(pairs: list[str] | None) -> dict[str, str]:
    mapping: dict[str, str] = {}
    for pair in pairs or []:
        old, sep, new = pair.partition("=")
        if not sep or not old.strip() or not new.strip():
            raise BrecError(f"--map takes OLD=NEW, got {pair!r}")
        mapping[old.strip()] = new.strip()
    return mapping


def make_import_options(
    sensors: str | None = None,
    actions: str | None = None,
    rate: float | None = None,
    delimiter: str | None = None,
    time_column: str | None = None,
    no_header: bool = False,
    ros_distro: str = "humble",
    time_source: str = "log",
    wheel_base: float | None = None,
    max_gap: float = 1.0,
    channel_map: list[str] | None = None,
    laser_sectors: int = 8,
) -> ImportOptions:
    if time_source not in ("log", "header"):
        raise BrecError(f"--time takes 'log' or 'header', got {time_source!r}")
    if rate is not None and rate <= 0:
        raise BrecError(f"--rate must be positive, got {rate}")
    if laser_sectors < 1:
        raise BrecError(f"--laser-sectors must be at least 1, got {laser_sectors}")
    return ImportOptions(
        sensors=split_list(sensors),
        actions=split_list(actions),
        rate_hz=rate,
        delimiter=delimiter,
        time_column=time_column,
        has_header=False if no_header else None,
        ros_distro=ros_distro,
        time_source=time_source,  # type: ignore[arg-type]
        wheel_base_m=wheel_base,
        max_gap_s=max_gap,
        channel_map=parse_map(channel_map),
        laser_sectors=laser_sectors,
    )


def existing_path(path: Path) -> Path:
    if not path.exists():
        raise BrecError(f"{path}: no such file or folder")
    return path


_LOG_OPTIONS: tuple[tuple[str, Any, Any], ...] = (
    ("sensors", Sensors, None),
    ("actions", Actions, None),
    ("rate", Rate, None),
    ("delimiter", Delimiter, None),
    ("time_column", TimeColumn, None),
    ("no_header", NoHeader, False),
    ("ros_distro", RosDistro, "humble"),
    ("time_source", TimeSource, "log"),
    ("wheel_base", WheelBase, None),
    ("max_gap", MaxGap, 1.0),
    ("channel_map", ChannelMap, None),
    ("laser_sectors", LaserSectors, 8),
)


def with_log_options(command: Callable[..., Any]) -> Callable[..., Any]:
    """Give a command every shared log-reading option, and hand it one `import_options: ImportOptions`.

    The command declares a keyword parameter `import_options`; typer sees, in its place, the options
    above (same names, help and defaults in every command), and the wrapper builds the ImportOptions.
    """
    signature = inspect.signature(command)
    if "import_options" not in signature.parameters:
        raise TypeError(f"{command.__name__} needs an `import_options` parameter")
    # Resolved here (the command's module may use `from __future__ import annotations`), extras kept:
    # the typer.Option/Argument inside Annotated[...] is what typer reads.
    resolved = typing.get_type_hints(command, include_extras=True)
    own = [
        p.replace(annotation=resolved.get(p.name, p.annotation))
        for p in signature.parameters.values()
        if p.name != "import_options"
    ]
    shared = [
        inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=default, annotation=annotation)
        for name, annotation, default in _LOG_OPTIONS
    ]

    @functools.wraps(command)
    def wrapper(**kwargs: Any) -> Any:
        log_kwargs = {name: kwargs.pop(name) for name, _, _ in _LOG_OPTIONS}
        return command(**kwargs, import_options=make_import_options(**log_kwargs))

    del wrapper.__wrapped__  # typer must read the signature below, not the command's own
    wrapper.__signature__ = signature.replace(parameters=own + shared)  # type: ignore[attr-defined]
    wrapper.__annotations__ = {p.name: p.annotation for p in own} | {n: a for n, a, _ in _LOG_OPTIONS}
    return wrapper
