"""`brec-inspect`: the entry point, the default command (`brec-inspect LOG` opens the viewer) and errors.

Every command module defines `register(app)`. The command modules themselves are light: each imports what
is heavy (torch, rerun, matplotlib) inside its command, so `brec-inspect info` does not pay for rerun.
"""

from __future__ import annotations

import functools
import importlib
import sys
import warnings

import click
import typer
from typer.core import TyperGroup

from brec_inspect import __version__
from brec_inspect.errors import BrecError

COMMAND_MODULES: tuple[str, ...] = ("view", "info", "train", "segment", "report", "label", "calibrate")
"""Modules under brec_inspect.cli, each with a `register(app)` that adds its command(s)."""

ROOT_FLAGS = ("--debug",)
"""Global flags that stand before the command."""

DEFAULT_COMMAND = "view"
"""`brec-inspect LOG ...` means `brec-inspect view LOG ...` (when that command exists)."""


class _DefaultCommandGroup(TyperGroup):
    """A group where an argument that names no command is a log for the default command."""

    def parse_args(self, ctx: typer.Context, args: list[str]) -> list[str]:
        first = 0
        while first < len(args) and args[first] in ROOT_FLAGS:
            first += 1  # `brec-inspect --debug info LOG` names a command after the global flags
        rest = args[first:]
        if (
            rest
            and DEFAULT_COMMAND in self.commands
            and rest[0] not in self.commands
            and rest[0] not in ("--help", "-h", "--version")
        ):
            args = [*args[:first], DEFAULT_COMMAND, *rest]
        return super().parse_args(ctx, args)

    def list_commands(self, ctx: typer.Context) -> list[str]:
        return list(self.commands)  # in the order they were registered, not alphabetical


app = typer.Typer(
    cls=_DefaultCommandGroup,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="rich",
    context_settings={"help_option_names": ["-h", "--help"]},
    help=(
        "Which skill was active when: behaviour recognition for robot Learning-from-Demonstration logs.\n\n"
        "[bold]Examples[/bold]\n\n"
        "  brec-inspect sample_logs/l_demonstration.csv      open the Rerun viewer on a log\n\n"
        "  brec-inspect info sample_logs/l_demonstration.csv  what the importer finds in a log\n\n"
        "Add --debug before the command to see tracebacks."
    ),
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"brec-inspect {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version."
    ),
    debug: bool = typer.Option(False, "--debug", help="Show the full traceback of errors."),
) -> None:
    """Global options (they go before the command)."""


def build_app() -> typer.Typer:
    for name in COMMAND_MODULES:
        importlib.import_module(f"brec_inspect.cli.{name}").register(app)
    return app


@functools.cache
def cli_command() -> click.Command:
    """The click command of the whole app, built once per process (typer rebuilds it on every call,
    which costs more than `info` on a small log when the same process runs many commands)."""
    return typer.main.get_command(build_app())


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings meant for the user (e.g. a labels file made on another version of the log) as one line."""
    typer.echo(f"brec-inspect: warning: {message}", err=True)


def run(argv: list[str] | None = None) -> None:
    """Console-script entry point: one line and exit code 2 for every error the user can fix."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    if not debug:
        warnings.showwarning = _one_line_warning
    try:
        # standalone_mode: click itself reports usage errors (exit 2) and handles --help / Exit;
        # everything else propagates to here.
        cli_command().main(args=argv, prog_name="brec-inspect", standalone_mode=True)
    except BrecError as err:
        if debug:
            raise
        typer.echo(f"brec-inspect: error: {err}", err=True)
        sys.exit(2)
    except Exception as err:  # a bug, not the user's fault: still one line unless --debug
        if debug:
            raise
        typer.echo(
            f"brec-inspect: internal error: {type(err).__name__}: {err} (run with --debug for the traceback)",
            err=True,
        )
        sys.exit(1)


if __name__ == "__main__":
    run()
