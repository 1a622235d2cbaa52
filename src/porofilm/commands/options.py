"""What several verbs share: help texts, the thread-count check and the progress line."""

from __future__ import annotations

import typer

THREADS_HELP = (
    "threads for the numba kernels, 1..cores (default: chosen from the particle count, 1 for small "
    "systems; results are the same on any count; a resumed run keeps its recorded setting)"
)
STUDY_WORKERS_HELP = (
    "simulations at once, 1..4096 (default 2 on any machine: the study's designs depend on it; "
    "the cores are divided among them)"
)
RUN_THREADS_HELP = "kernel threads of each simulation, 1..cores (default: the cores divided among the workers)"


def check_threads(threads: int) -> int:
    """A kernel thread count given on the command line, 1..the usable cores."""
    from porofilm.cpu import usable_threads
    from porofilm.validation import check_int_range

    return check_int_range("threads", threads, 1, usable_threads())


def say(message: str) -> None:
    """A progress line on stderr."""
    typer.echo(f"[porofilm] {message}", err=True)
