"""A typer app holding only the `optimize` command, for the CLI tests of the study."""

from __future__ import annotations

import typer

from porofilm.commands.optimize import optimize_command


def optimize_app() -> typer.Typer:
    app = typer.Typer()
    app.command("optimize")(optimize_command)

    @app.callback()
    def main():
        pass

    return app
