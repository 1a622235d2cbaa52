"""The ``porofilm`` command line: simulate, optimize, characterize, report, reproduce, demo.

The verbs live in :mod:`porofilm.commands`; this module puts them on one typer app and turns
the library's errors into exit codes.
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from porofilm.commands.characterize import characterize_command
from porofilm.commands.report import report_command
from porofilm.commands.optimize import optimize_command
from porofilm.commands.reproduce import demo_command, reproduce_command
from porofilm.commands.simulate import simulate_command
from porofilm.errors import ClusterStartError, InputError, SchedulerUnreachableError, SimulationError

app = typer.Typer(
    help="porofilm: design porous scaffolds that steer biofilm growth.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        from porofilm import __version__

        typer.echo(f"porofilm {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """porofilm: design porous scaffolds that steer biofilm growth."""


for _name, _command in (
    ("simulate", simulate_command),
    ("reproduce", reproduce_command),
    ("demo", demo_command),
    ("optimize", optimize_command),
    ("report", report_command),
    ("characterize", characterize_command),
):
    app.command(_name)(_command)


def main() -> None:
    """Entry point: bad input exits with code 2, a run that blew up or a cluster that never
    started with code 1."""
    try:
        app()
    except InputError as error:
        typer.echo(f"error: {error}", err=True)
        sys.exit(2)
    except SimulationError as error:
        typer.echo(f"simulation stopped: {error}", err=True)
        sys.exit(1)
    except ClusterStartError as error:
        typer.echo(f"cluster did not start: {error}", err=True)
        sys.exit(1)
    except SchedulerUnreachableError as error:
        typer.echo(f"error: {error}", err=True)
        sys.exit(1)


if __name__ == "__main__":
    main()
