"""The ``porofilm`` command line: simulate, optimize, characterize, report, reproduce, demo."""

from __future__ import annotations

import typer

app = typer.Typer(
    help="porofilm: design porous scaffolds that steer biofilm growth.",
    no_args_is_help=True,
    add_completion=False,
)


@app.callback()
def main() -> None:
    """porofilm: design porous scaffolds that steer biofilm growth."""


if __name__ == "__main__":
    app()
