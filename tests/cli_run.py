"""Running ``porofilm ARGS`` in the test process."""

import sys

from porofilm import cli


def run_cli(monkeypatch, capsys, *args):
    """(exit code, captured stdout and stderr) of ``porofilm ARGS``."""
    monkeypatch.setattr(sys, "argv", ["porofilm", *map(str, args)])
    code = 0
    try:
        cli.main()
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else 1
    return code, capsys.readouterr()
