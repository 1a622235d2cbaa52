"""The command line's verbs, above the library: each module parses and checks one verb's
options, then calls the library (``porofilm.cli`` registers them on the typer app).

Nothing in the library imports this package. A verb imports what it runs inside its function,
so that ``porofilm --help`` and a refused option load neither numba, torch nor matplotlib.
"""
