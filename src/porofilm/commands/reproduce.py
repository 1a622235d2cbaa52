"""``porofilm reproduce`` and ``porofilm demo``: the whole design study, or a small one, then a report."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from porofilm.commands.options import RUN_THREADS_HELP, STUDY_WORKERS_HELP, check_threads, say


def reproduce_command(
    scale: Annotated[str, typer.Option(help="quick (minutes, a scaled box) or paper (the paper's budgets and runs)")] = "quick",
    workers: Annotated[Optional[int], typer.Option(help=STUDY_WORKERS_HELP)] = None,
    threads: Annotated[Optional[int], typer.Option(help=RUN_THREADS_HELP)] = None,
    dask_scheduler: Annotated[Optional[str], typer.Option(help="Dask scheduler address tcp://HOST:PORT")] = None,
    out: Annotated[str, typer.Option(metavar="DIR", help="output directory (rerun to resume)")] = "reproduction",
    budget_fraction: Annotated[
        float, typer.Option(help="share of the scale's study budgets to run, in (0, 1]; rerun with more to extend")
    ] = 1.0,
) -> None:
    """Reproduce the design study: studies, sweeps, unconfined references, then one report."""
    from porofilm.reproduce import reproduce
    from porofilm.validation import check_output_dir

    out_dir = check_output_dir("out", out)
    if threads is not None:
        check_threads(threads)
    index = reproduce(
        scale, out_dir, workers=workers, threads=threads, dask_scheduler=dask_scheduler,
        budget_fraction=budget_fraction, say=say,
    )
    typer.echo(f"report: {index}")


def demo_command(
    out: Annotated[str, typer.Option(metavar="DIR", help="output directory (rerun to resume)")] = "demo",
    budget: Annotated[int, typer.Option(help="trials of the membrane study, 2..10000")] = 10,
    workers: Annotated[Optional[int], typer.Option(help=STUDY_WORKERS_HELP)] = None,
    threads: Annotated[Optional[int], typer.Option(help=RUN_THREADS_HELP)] = None,
    steps: Annotated[Optional[int], typer.Option(help="steps per simulation, >= 1 (default: the quick scenario's)")] = None,
) -> None:
    """A small membrane study on the quick scenario with SQLite storage, then its report
    (about a minute on two idle cores)."""
    from porofilm.reproduce import demo
    from porofilm.validation import check_output_dir

    out_dir = check_output_dir("out", out)
    if threads is not None:
        check_threads(threads)
    index = demo(out_dir, budget=budget, workers=workers, threads=threads, steps=steps, say=say)
    typer.echo(f"report: {index}")
