"""The ``porofilm`` command line: simulate, optimize, characterize, report, reproduce, demo."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from porofilm.errors import ClusterStartError, InputError, SchedulerUnreachableError, SimulationError
from porofilm.families import d_bar_help, family_names, n_unit_help

app = typer.Typer(
    help="porofilm: design porous scaffolds that steer biofilm growth.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _named_scenarios() -> str:
    from importlib import resources

    folder = resources.files("porofilm") / "scenarios"
    return ", ".join(sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml")))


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


@app.command()
def simulate(
    scenario: Annotated[str, typer.Option(help=f"named scenario ({_named_scenarios()}) or a TOML file")] = "unconfined",
    family: Annotated[Optional[str], typer.Option(help=f"{' | '.join(family_names())} | unconfined")] = None,
    n_unit: Annotated[Optional[int], typer.Option(help=n_unit_help() + " (with --family)")] = None,
    d_bar: Annotated[Optional[float], typer.Option(help=d_bar_help() + " (with --family)")] = None,
    scaffold: Annotated[Optional[Path], typer.Option(help="custom scaffold: .npy / .tif voxel image or .stl")] = None,
    voxel_size: Annotated[Optional[float], typer.Option(help="voxel size (m) of --scaffold; sampling step for .stl")] = None,
    steps: Annotated[Optional[int], typer.Option(help="number of 10 s steps, >= 1")] = None,
    seed: Annotated[Optional[int], typer.Option(help="random seed")] = None,
    nutrients: Annotated[Optional[str], typer.Option(help="nufeb | steady | uniform | linear")] = None,
    inoculum: Annotated[Optional[int], typer.Option(help="number of initial cells")] = None,
    out: Annotated[Optional[str], typer.Option(metavar="DIR", help="output directory (default runs/SCENARIO)")] = None,
    resume: Annotated[Optional[Path], typer.Option(help="continue the interrupted run in this directory")] = None,
    threads: Annotated[Optional[int], typer.Option(help=THREADS_HELP)] = None,
) -> None:
    """Run one biofilm simulation and write its outputs."""
    from porofilm.run_directory import prepare, with_overrides
    from porofilm.scenario import load_scenario
    from porofilm.sim.simulation import Simulation
    from porofilm.validation import check_int_range, check_output_dir

    if threads is not None:
        _check_threads(threads)
    if steps is not None:
        check_int_range("steps", steps, 1, 10**9)
    if resume is not None:
        if not (resume / "checkpoint.h5").exists():
            raise InputError("resume", str(resume), "must be a run directory holding checkpoint.h5")
        simulation = Simulation.resume(resume, threads=threads)
        target = steps if steps is not None else simulation.scenario.steps
        if target < simulation.step:
            raise InputError("steps", target, f"must be >= {simulation.step}, the step the run has reached")
    else:
        base = load_scenario(scenario)
        chosen = with_overrides(
            base, steps=steps, seed=seed, family=family, n_unit=n_unit, d_bar=d_bar,
            scaffold_file=str(scaffold) if scaffold else None, voxel_size_m=voxel_size,
            nutrient_mode=nutrients, inoculum_count=inoculum,
        )
        out_dir = check_output_dir("out", out if out is not None else Path("runs") / chosen.name)
        if (out_dir / "checkpoint.h5").exists():
            raise InputError("out", str(out_dir), "already holds a run: use --resume DIR or another --out")
        simulation = prepare(chosen, out_dir, threads=threads)
        target = chosen.steps
    summary = _run_with_progress(simulation, target)
    typer.echo(json.dumps(summary.to_dict(), indent=2))


THREADS_HELP = (
    "threads for the numba kernels, 1..cores (default: chosen from the particle count, 1 for small "
    "systems; results are the same on any count; a resumed run keeps its recorded setting)"
)
WORKERS_HELP = "simulations at once (default: one per available core, each on one thread)"


def _check_threads(threads: int) -> int:
    from porofilm.cpu import usable_threads
    from porofilm.validation import check_int_range

    return check_int_range("threads", threads, 1, usable_threads())


def _run_with_progress(simulation, target: int):
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    columns = (
        TextColumn("step {task.completed:>6.0f}/{task.total:.0f}"),
        BarColumn(),
        TextColumn("{task.fields[particles]:>8} particles"),
        TextColumn("{task.fields[rate]:>6.2f} M particle-steps/s"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
    )
    import time

    started = time.perf_counter()
    first_ps = simulation.particle_steps
    first_step = simulation.step
    bar = sys.stderr.isatty()
    lines = []
    with Progress(*columns, disable=not bar, transient=False) as progress:
        task = progress.add_task("run", total=target, completed=simulation.step, particles=simulation.state.count, rate=0.0)

        def update(step: int, particles: int, particle_steps: int) -> None:
            elapsed = max(time.perf_counter() - started, 1e-9)
            rate = (particle_steps - first_ps) / elapsed / 1e6
            progress.update(task, completed=step, particles=particles, rate=rate)
            tenth = (10 * (step - first_step)) // max(target - first_step, 1)
            if not bar and tenth > len(lines):  # a log file gets a line per tenth of the run
                lines.append(step)
                _say(f"step {step}/{target}: {particles} particles, {rate:.2f} M particle-steps/s, {elapsed:.1f} s")

        return simulation.run(until_step=target, progress=update)


@app.command()
def reproduce(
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
    from porofilm.reproduce import reproduce as run_reproduction
    from porofilm.validation import check_output_dir

    out_dir = check_output_dir("out", out)
    if threads is not None:
        _check_threads(threads)
    index = run_reproduction(
        scale, out_dir, workers=workers, threads=threads, dask_scheduler=dask_scheduler,
        budget_fraction=budget_fraction, say=_say,
    )
    typer.echo(f"report: {index}")


@app.command()
def demo(
    out: Annotated[str, typer.Option(metavar="DIR", help="output directory (rerun to resume)")] = "demo",
    budget: Annotated[int, typer.Option(help="trials of the membrane study, 2..10000")] = 10,
    workers: Annotated[Optional[int], typer.Option(help=STUDY_WORKERS_HELP)] = None,
    threads: Annotated[Optional[int], typer.Option(help=RUN_THREADS_HELP)] = None,
    steps: Annotated[Optional[int], typer.Option(help="steps per simulation, >= 1 (default: the quick scenario's 3500)")] = None,
) -> None:
    """A small membrane study on the quick scenario with SQLite storage, then its report
    (about a minute on two idle cores)."""
    from porofilm.reproduce import demo as run_demo
    from porofilm.validation import check_output_dir

    out_dir = check_output_dir("out", out)
    if threads is not None:
        _check_threads(threads)
    index = run_demo(out_dir, budget=budget, workers=workers, threads=threads, steps=steps, say=_say)
    typer.echo(f"report: {index}")


STUDY_WORKERS_HELP = (
    "simulations at once, 1..4096 (default 2 on any machine: the study's designs depend on it; "
    "the cores are divided among them)"
)
RUN_THREADS_HELP = "kernel threads of each simulation, 1..cores (default: the cores divided among the workers)"


def _say(message: str) -> None:
    typer.echo(f"[porofilm] {message}", err=True)


def _register_commands() -> None:
    from porofilm.analysis.command import characterize_command, report_command
    from porofilm.optimize.command import optimize_command

    app.command("optimize")(optimize_command)
    app.command("report")(report_command)
    app.command("characterize")(characterize_command)


_register_commands()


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
