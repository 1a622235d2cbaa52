"""``python -m porofilm``: the command line."""

from porofilm.cli import main

main()
